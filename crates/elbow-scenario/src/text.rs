//! Text helpers shared by the file formats: exactly two numbers (`[a, b]`), positions in a
//! text (`NAME:LINE:COL`), and numbers written for files and for people.

use crate::error::Error;
use elbow::Vec2;
use serde::Deserialize;

/// Exactly two numbers `[a, b]` in a file; three or one is an error, never cut or padded.
#[derive(Debug, Clone, Copy)]
pub struct Pair(pub Vec2);

impl<'de> Deserialize<'de> for Pair {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Pair, D::Error> {
        use serde::de::Error;
        let v: Vec<f64> =
            Vec::deserialize(d).map_err(|_| D::Error::custom("expected two numbers [a, b]"))?;
        match v[..] {
            [a, b] => Ok(Pair([a, b])),
            _ => Err(D::Error::custom(format!(
                "expected two numbers [a, b], got {} number{}",
                v.len(),
                if v.len() == 1 { "" } else { "s" }
            ))),
        }
    }
}

/// Exactly two flags `[a, b]` in a file (one per joint); three or one is an error, never cut
/// (serde's `[bool; 2]` ignored a third).
#[derive(Debug, Clone, Copy)]
pub struct Flags(pub [bool; 2]);

impl<'de> Deserialize<'de> for Flags {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Flags, D::Error> {
        use serde::de::Error;
        let v: Vec<bool> = Vec::deserialize(d)
            .map_err(|_| D::Error::custom("expected two flags [a, b] (true or false)"))?;
        match v[..] {
            [a, b] => Ok(Flags([a, b])),
            _ => Err(D::Error::custom(format!(
                "invalid length {}, expected an array of length 2",
                v.len()
            ))),
        }
    }
}

/// Where in a text a byte offset is, as 1-based line and column.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// A TOML error as `FILE:LINE:COL: message`, on one line.
/// A wrong-length array's message names its key and what the key holds.
pub fn toml_error(name: &str, text: &str, e: &toml::de::Error) -> Error {
    let mut msg = crate::scenario::friendly(e.message());
    match e.span() {
        Some(span) => {
            let (l, c) = line_col(text, span.start);
            if let Some(key) = wrong_length_key(&msg, text, span.start) {
                msg = format!("`{key}`: {msg}{}", what_a_key_holds(&key));
            }
            Error::input(format!("{name}:{l}:{c}: {msg}"))
        }
        None => Error::input(format!("{name}: {msg}")),
    }
}

/// The key whose value starts at `offset` (the text before `=` on its line), when `msg`
/// says an array has the wrong length: serde's message names neither the key nor its
/// meaning.
fn wrong_length_key(msg: &str, text: &str, offset: usize) -> Option<String> {
    if !(msg.contains("invalid length") || msg.contains("expected two numbers")) {
        return None;
    }
    let start = text[..offset.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    let key = key.trim().trim_matches('"');
    (!key.is_empty() && !key.contains('[')).then(|| key.to_string())
}

/// What a two-element key holds, for its error message (empty for a key not listed).
fn what_a_key_holds(key: &str) -> &'static str {
    let last = key.rsplit('.').next().unwrap_or(key);
    match last {
        "actuated" => " (one flag per joint, shoulder then elbow, e.g. [false, true])",
        "friction" | "coulomb" | "torque_limit" | "rotor_inertia" | "gear_ratio" | "q" | "qd"
        | "tau" | "kp" | "kd" | "effort" => " (one value per joint, shoulder then elbow)",
        "target" | "x0" | "force" | "point" | "normal" | "position" => " (x then y)",
        _ => "",
    }
}

/// Round-trip safe text for a number: shortest digits, like JSON; an exponent for very
/// large or small magnitudes (`1e308`, not 309 digits).
pub fn num(v: f64) -> String {
    let debug = format!("{v:?}");
    let s = if debug.contains('e') {
        debug
    } else {
        format!("{v}")
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// A number for people: 6 significant digits, no trailing zeros, no `-0`
/// (`72.0783`, not `72.07826307453591`); JSON keeps full precision.
pub fn sig(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    let s = if (-5..6).contains(&e) {
        let decimals = (5 - e).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.5e}");
        match s.split_once('e') {
            Some((m, x)) if m.contains('.') => {
                format!("{}e{x}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Replace every `-0.0` in a JSON value by `0.0` (people read "-0" as a sign error).
pub fn no_negative_zero(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n)
            if n.as_f64() == Some(0.0) && n.to_string().starts_with('-') =>
        {
            *v = serde_json::json!(0.0);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(no_negative_zero),
        serde_json::Value::Object(o) => o.values_mut().for_each(no_negative_zero),
        _ => {}
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::toml_error;

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Flags {
        actuated: [bool; 2],
        #[serde(default)]
        friction: Option<super::Pair>,
    }

    fn message(text: &str) -> String {
        let e = toml::from_str::<Flags>(text).unwrap_err();
        toml_error("arm.toml", text, &e).message
    }

    #[test]
    fn a_wrong_length_array_names_its_key_and_what_it_holds() {
        let m = message("actuated = [false]\n");
        assert!(m.starts_with("arm.toml:1:12: `actuated`: "), "{m}");
        assert!(m.contains("one flag per joint, shoulder then elbow"), "{m}");
        let m = message("actuated = [true, true]\nfriction = [0.1]\n");
        assert!(m.contains("`friction`: expected two numbers"), "{m}");
        assert!(m.contains("one value per joint"), "{m}");
        // Other errors are left as they are.
        let m = message("actuated = 3\n");
        assert!(!m.contains("`actuated`:"), "{m}");
    }
}
