//! Stage 1 of a scenario: the file's shape (serde, with spans), and the typed reading of
//! its values with errors located at the value and phrased in the file's own words.

use crate::error::CliError;
use crate::files::line_col;
pub use crate::files::Pair;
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
    pub fn err(&self, span: Range<usize>, msg: impl std::fmt::Display) -> CliError {
        let (l, c) = line_col(self.text, span.start);
        CliError::input(format!("{}:{l}:{c}: {msg}", self.name))
    }
    pub fn at<T>(&self, span: Range<usize>, msg: impl std::fmt::Display) -> Result<T, CliError> {
        Err(self.err(span, msg))
    }
    /// Map a library error to the place that caused it.
    pub fn lib<T>(&self, span: Range<usize>, r: elbow::Result<T>) -> Result<T, CliError> {
        r.or_else(|e| self.at(span, e))
    }

    /// A pair of finite numbers.
    pub fn finite2(&self, what: &str, v: &Spanned<Pair>) -> Result<Vec2, CliError> {
        let x = v.get_ref().0;
        if x.iter().all(|c| c.is_finite()) {
            Ok(x)
        } else {
            self.at(v.span(), format!("{what} must be finite"))
        }
    }

    /// An angle pair (or rate pair) as written, in radians.
    pub fn angles2(&self, what: &str, v: &Spanned<Pair>) -> Result<Vec2, CliError> {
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
    v.to_string()
}

impl Locator<'_> {
    /// A finite number.
    pub fn scalar(&self, key: &str, v: &Spanned<toml::Value>) -> Result<f64, CliError> {
        match number(v.get_ref()) {
            Some(x) if x.is_finite() => Ok(x),
            _ => self.at(
                v.span(),
                format!("{key} = {}: must be a finite number", shown(v.get_ref())),
            ),
        }
    }

    /// Exactly two finite numbers.
    pub fn pair(&self, key: &str, v: &Spanned<toml::Value>) -> Result<Vec2, CliError> {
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
    pub fn gain2(&self, key: &str, v: &Spanned<toml::Value>) -> Result<Vec2, CliError> {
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

    /// A gain matrix: a number `k` (`k I`), a diagonal `[a, b]` or a full `[[a, b], [c, d]]`.
    pub fn gain_matrix(&self, key: &str, v: &Spanned<toml::Value>) -> Result<Mat2, CliError> {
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
    pub fn boolean(&self, key: &str, v: &Spanned<toml::Value>) -> Result<bool, CliError> {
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
    // Integer overflow in the TOML reader names Rust's integer types.
    if msg.contains("i128") || msg.contains("i64") || msg.contains("u64") {
        return "the number is too large for this key".to_string();
    }
    msg
}
