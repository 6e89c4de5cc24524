//! Stage 1 of a scenario: the file's shape (serde, with spans), and the typed reading of
//! its values with errors located at the value and phrased in the file's own words.

use crate::error::Error;
pub use crate::text::Pair;
use crate::text::{line_col, num};
use elbow::{Mat2, Vec2};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    pub q: Option<Spanned<Pair>>,
    pub qd: Option<Spanned<Pair>>,
    pub tip: Option<Spanned<Pair>>,
    pub branch: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    pub kind: Spanned<String>,
    pub times: Option<Spanned<Vec<f64>>>,
    pub points: Option<Spanned<Vec<Pair>>>,
    pub from: Option<Spanned<Pair>>,
    pub to: Option<Spanned<Pair>>,
    pub duration: Option<Spanned<f64>>,
    pub center: Option<Spanned<Pair>>,
    pub radius: Option<Spanned<f64>>,
    pub period: Option<Spanned<f64>>,
    pub phase: Option<Spanned<f64>>,
    pub branch: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    pub point: Spanned<Pair>,
    pub normal: Spanned<Pair>,
    pub stiffness: Spanned<f64>,
    pub damping: Option<Spanned<f64>>,
    pub friction: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    pub record_every: Option<Spanned<i64>>,
    /// `"acrobot"` or `"pendubot"`: also write the run in the RealAIGym leaderboard's format.
    pub realaigym: Option<Spanned<String>>,
}

/// The `[controller]` table as written: every key with its value and position. Which keys a
/// kind takes, and what they mean, is the controller table's business
/// ([`super::controller::KINDS`]).
pub type ControllerTable = BTreeMap<Spanned<String>, Spanned<toml::Value>>;

/// The whole file. `A` is how the `arm` key is read: a path/preset string or an inline table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec<A> {
    pub name: Option<String>,
    pub description: Option<String>,
    pub duration: Spanned<f64>,
    pub dt: Spanned<f64>,
    pub integrator: Option<Spanned<String>>,
    pub rtol: Option<Spanned<f64>>,
    pub atol: Option<Spanned<f64>>,
    pub control_rate: Option<Spanned<f64>>,
    pub max_rate: Option<Spanned<f64>>,
    pub angles: Option<Spanned<String>>,
    pub arm: Option<A>,
    pub initial: Option<Spanned<InitialSpec>>,
    pub controller: Option<Spanned<ControllerTable>>,
    pub wall: Option<Spanned<WallSpec>>,
    pub output: Option<OutputSpec>,
}

/// A second, typed look at `[controller.trajectory]` only (the controller table itself is
/// read generically, which would lose the positions inside the sub-table).
#[derive(Debug, Deserialize)]
pub struct TrajectoryPass {
    pub controller: Option<ControllerTrajectory>,
}

#[derive(Debug, Deserialize)]
pub struct ControllerTrajectory {
    pub trajectory: Option<Spanned<TrajectorySpec>>,
}

/// Errors located in the scenario text, and the file's angle unit.
pub struct Locator<'a> {
    pub name: &'a str,
    pub text: &'a str,
    /// Radians per unit of the angles written in the file (1, or π/180 with `angles = "deg"`).
    pub angle: f64,
}

impl Locator<'_> {
    pub fn err(&self, span: Range<usize>, msg: impl std::fmt::Display) -> Error {
        let (l, c) = line_col(self.text, span.start);
        Error::input(format!("{}:{l}:{c}: {msg}", self.name))
    }
    pub fn at<T>(&self, span: Range<usize>, msg: impl std::fmt::Display) -> Result<T, Error> {
        Err(self.err(span, msg))
    }
    /// Map a library error to the place that caused it.
    pub fn lib<T>(&self, span: Range<usize>, r: elbow::Result<T>) -> Result<T, Error> {
        r.or_else(|e| self.at(span, e))
    }

    /// A pair of finite numbers.
    pub fn finite2(&self, what: &str, v: &Spanned<Pair>) -> Result<Vec2, Error> {
        let x = v.get_ref().0;
        if x.iter().all(|c| c.is_finite()) {
            Ok(x)
        } else {
            self.at(v.span(), format!("{what} must be finite"))
        }
    }

    /// An angle pair (or rate pair) as written, in radians.
    pub fn angles2(&self, what: &str, v: &Spanned<Pair>) -> Result<Vec2, Error> {
        let x = self.finite2(what, v)?;
        Ok([x[0] * self.angle, x[1] * self.angle])
    }
}

/// A number from a generic TOML value (integers are exact up to 2^53).
fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// How a value is written, for messages: `[1, 2, 3]`, `"text"`.
pub fn shown(v: &toml::Value) -> String {
    match v {
        // Shortest digits, with an exponent for large ones: `1e308`, as it was written.
        toml::Value::Float(f) => num(*f),
        toml::Value::Array(a) => {
            format!("[{}]", a.iter().map(shown).collect::<Vec<_>>().join(", "))
        }
        other => other.to_string(),
    }
}

impl Locator<'_> {
    /// A finite number.
    pub fn scalar(&self, key: &str, v: &Spanned<toml::Value>) -> Result<f64, Error> {
        match number(v.get_ref()) {
            Some(x) if x.is_finite() => Ok(x),
            _ => self.at(
                v.span(),
                format!("{key} = {}: must be a finite number", shown(v.get_ref())),
            ),
        }
    }

    /// Exactly two finite numbers.
    pub fn pair(&self, key: &str, v: &Spanned<toml::Value>) -> Result<Vec2, Error> {
        let bad = || {
            self.at(
                v.span(),
                format!(
                    "{key} = {}: must be two finite numbers [a, b]",
                    shown(v.get_ref())
                ),
            )
        };
        let Some(a) = v.get_ref().as_array() else {
            return bad();
        };
        match a
            .iter()
            .map(number)
            .collect::<Option<Vec<f64>>>()
            .as_deref()
        {
            Some(&[x, y]) if x.is_finite() && y.is_finite() => Ok([x, y]),
            _ => bad(),
        }
    }

    /// A gain per joint or axis: a number for both, or `[a, b]`.
    pub fn gain2(&self, key: &str, v: &Spanned<toml::Value>) -> Result<Vec2, Error> {
        match number(v.get_ref()) {
            Some(_) => self.scalar(key, v).map(|x| [x, x]),
            None => self.pair(key, v).map_err(|_| {
                self.err(
                    v.span(),
                    format!(
                        "{key} = {}: give a number (both joints) or [a, b]",
                        shown(v.get_ref())
                    ),
                )
            }),
        }
    }

    /// A joint gain: a number (both joints) or `[a, b]` (one per joint), read as [`Self::gain2`]
    /// reads them (same checks, same messages), or a full `[[a, b], [c, d]]` read as
    /// [`Self::gain_matrix`] reads it.
    pub fn joint_gain(&self, key: &str, v: &Spanned<toml::Value>) -> Result<Mat2, Error> {
        let per_joint = number(v.get_ref()).is_some()
            || v.get_ref()
                .as_array()
                .is_some_and(|a| a.iter().all(|x| number(x).is_some()));
        if per_joint {
            let [a, b] = self.gain2(key, v)?;
            Ok(Mat2::diag(a, b))
        } else {
            self.gain_matrix(key, v)
        }
    }

    /// A gain matrix: a number `k` (`k I`), a diagonal `[a, b]` or a full `[[a, b], [c, d]]`;
    /// a negative diagonal or an overflowing determinant is refused here, in the words the
    /// user wrote (the library would report the determinant, not the value).
    pub fn gain_matrix(&self, key: &str, v: &Spanned<toml::Value>) -> Result<Mat2, Error> {
        let m = self.gain_matrix_as_written(key, v)?;
        let a = m.0;
        if a[0][0] < 0.0 || a[1][1] < 0.0 {
            return self.at(
                v.span(),
                format!(
                    "{key} = {}: a gain must not be negative (the matrix must be positive semi-definite)",
                    shown(v.get_ref())
                ),
            );
        }
        if !m.det().is_finite() {
            return self.at(
                v.span(),
                format!(
                    "{key} = {}: too large (the gains overflow); give values of a physical size",
                    shown(v.get_ref())
                ),
            );
        }
        Ok(m)
    }

    fn gain_matrix_as_written(&self, key: &str, v: &Spanned<toml::Value>) -> Result<Mat2, Error> {
        let bad = || {
            self.err(
                v.span(),
                format!(
                    "{key} = {}: give a number, a diagonal [a, b] or a matrix [[a, b], [c, d]]",
                    shown(v.get_ref())
                ),
            )
        };
        if number(v.get_ref()).is_some() {
            let k = self.scalar(key, v)?;
            return Ok(Mat2::diag(k, k));
        }
        let rows = v.get_ref().as_array().ok_or_else(bad)?;
        if rows.iter().all(|r| number(r).is_some()) {
            let [a, b] = self.pair(key, v).map_err(|_| bad())?;
            return Ok(Mat2::diag(a, b));
        }
        let mut m = [[0.0; 2]; 2];
        if rows.len() != 2 {
            return Err(bad());
        }
        for (i, r) in rows.iter().enumerate() {
            let r = r.as_array().ok_or_else(bad)?;
            match r
                .iter()
                .map(number)
                .collect::<Option<Vec<f64>>>()
                .as_deref()
            {
                Some(&[x, y]) if x.is_finite() && y.is_finite() => m[i] = [x, y],
                _ => return Err(bad()),
            }
        }
        Ok(Mat2(m))
    }

    /// A boolean.
    pub fn boolean(&self, key: &str, v: &Spanned<toml::Value>) -> Result<bool, Error> {
        v.get_ref().as_bool().map_or_else(
            || {
                self.at(
                    v.span(),
                    format!("{key} = {}: must be true or false", shown(v.get_ref())),
                )
            },
            Ok,
        )
    }
}

/// The closest of `candidates` to a misspelt `word` (edit distance ≤ 2, or a prefix), for
/// "did you mean" hints.
pub fn nearest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    fn distance(a: &str, b: &str) -> usize {
        let b: Vec<char> = b.chars().collect();
        let mut row: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut prev = row[0];
            row[0] = i + 1;
            for (j, cb) in b.iter().enumerate() {
                let cur = row[j + 1];
                row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
                prev = cur;
            }
        }
        row[b.len()]
    }
    candidates
        .iter()
        .map(|c| (distance(word, c), *c))
        .filter(|(d, c)| *d <= (word.len() / 3).max(1) || (word.len() >= 3 && c.starts_with(word)))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// A serde/TOML message in the file's words: no internal type names, and a suggestion for
/// a misspelt key (`unknown field `dampin`, expected one of ...`).
pub fn friendly(msg: &str) -> String {
    let msg = msg.trim().replace('\n', " ");
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        if let Some((word, tail)) = rest.split_once('`') {
            let expected: Vec<&str> = tail
                .split('`')
                .skip(1)
                .step_by(2)
                .filter(|s| !s.is_empty())
                .collect();
            let hint = nearest(word, &expected)
                .map(|n| format!("; did you mean `{n}`?"))
                .unwrap_or_default();
            let list = if expected.is_empty() {
                "this table takes no keys".to_string()
            } else {
                format!("allowed: {}", expected.join(", "))
            };
            return format!("unknown key `{word}`{hint} ({list})");
        }
    }
    // serde's "invalid type: sequence, expected f64" in the file's words.
    let rest = msg
        .strip_prefix("invalid type: ")
        .or_else(|| msg.strip_prefix("invalid value: "));
    if let Some((found, expected)) = rest.and_then(|r| r.rsplit_once(", expected ")) {
        // An integer past 64 bits: "integer `18446744073709551616` as i128".
        let big = found
            .strip_prefix("integer `")
            .and_then(|r| r.split_once('`'))
            .filter(|(_, tail)| tail.trim_start().starts_with("as "))
            .map(|(n, _)| n);
        if let Some(n) = big {
            let approx = n
                .parse::<f64>()
                .map_or(String::new(), |x| format!(" (e.g. {x:e})"));
            return format!(
                "the whole number {n} is too large to read; write it with an exponent{approx}"
            );
        }
        return format!(
            "expected {}, found {}",
            type_words(expected),
            value_words(found)
        );
    }
    // Integer overflow in the TOML reader names Rust's integer types.
    if ["i128", "i64", "u64", "i32", "u32", "usize"]
        .iter()
        .any(|t| msg.contains(t))
    {
        return "the number is too large for this key".to_string();
    }
    msg
}

/// A serde "expected" in words: `f64` is a number, `i64` a whole number.
fn type_words(t: &str) -> String {
    match t.trim() {
        "f64" | "f32" => "a number".into(),
        "i64" | "u64" | "i32" | "u32" | "i128" | "u128" | "usize" | "isize" => {
            "a whole number".into()
        }
        "a sequence" => "an array".into(),
        "a map" | "struct" => "a table".into(),
        other => other.replace("sequence", "array").replace(" map", " table"),
    }
}

/// A serde "invalid type: ..." value in words.
fn value_words(v: &str) -> String {
    match v.trim() {
        "sequence" => "an array".into(),
        "map" => "a table".into(),
        other => other
            .replace("floating point `", "the number `")
            .replace("integer `", "the number `")
            .replace("boolean `", "`")
            .replace("string \"", "the text \""),
    }
}
