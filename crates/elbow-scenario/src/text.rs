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

/// Where in a text a byte offset is, as 1-based line and column.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// A TOML error as `FILE:LINE:COL: message`, on one line.
pub fn toml_error(name: &str, text: &str, e: &toml::de::Error) -> Error {
    let msg = crate::scenario::friendly(e.message());
    match e.span() {
        Some(span) => {
            let (l, c) = line_col(text, span.start);
            Error::input(format!("{name}:{l}:{c}: {msg}"))
        }
        None => Error::input(format!("{name}: {msg}")),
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
