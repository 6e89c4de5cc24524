//! The arm file format (TOML) and how a `--arm` argument is resolved.
//!
//! ```toml
//! gravity = 9.81          # m/s^2, optional (default 9.81)
//! friction = [0.0, 0.0]   # N m s/rad, optional viscous joint friction
//! torque_limit = [50, 20] # N m, optional symmetric limits
//! actuated = [true, true] # optional: which joints have a motor ([false, true]: acrobot)
//! [link1]
//! mass = 1.0              # kg
//! length = 1.0            # m
//! com = 0.5               # m from joint 1, optional (default length/2)
//! inertia = 0.0833        # kg m^2 about the centre of mass, optional (default m l^2/12)
//! [link2]
//! mass = 0.8
//! length = 0.7
//! ```
//! Unknown keys are errors; every error names the file, line and column.

use crate::error::{CliError, CliResult};
use elbow::{Arm, Link};
use serde::Deserialize;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    pub mass: Spanned<f64>,
    pub length: Spanned<f64>,
    pub com: Option<Spanned<f64>>,
    pub inertia: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    pub gravity: Option<Spanned<f64>>,
    pub friction: Option<Spanned<[f64; 2]>>,
    pub torque_limit: Option<Spanned<[f64; 2]>>,
    pub actuated: Option<Spanned<[bool; 2]>>,
    pub link1: Spanned<LinkSpec>,
    pub link2: Spanned<LinkSpec>,
}

/// Where in a text a byte offset is, as 1-based line and column.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// A TOML error as `FILE:LINE:COL: message`, on one line.
pub fn toml_error(name: &str, text: &str, e: &toml::de::Error) -> CliError {
    let msg = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let (l, c) = line_col(text, span.start);
            CliError::input(format!("{name}:{l}:{c}: {msg}"))
        }
        None => CliError::input(format!("{name}: {msg}")),
    }
}

impl ArmSpec {
    /// Build the validated arm; a rule broken points at the value's line and column.
    pub fn to_arm(&self, name: &str, text: &str) -> CliResult<Arm> {
        let link = |s: &LinkSpec| {
            let (m, l) = (*s.mass.get_ref(), *s.length.get_ref());
            let rod = Link::uniform_rod(m, l);
            Link {
                mass: m,
                length: l,
                com: s.com.as_ref().map_or(rod.com, |v| *v.get_ref()),
                inertia: s.inertia.as_ref().map_or(rod.inertia, |v| *v.get_ref()),
            }
        };
        let g = self.gravity.as_ref().map_or(9.81, |v| *v.get_ref());
        let built = Arm::new(link(self.link1.get_ref()), link(self.link2.get_ref()), g)
            .and_then(|a| match &self.friction {
                Some(f) => a.with_friction(*f.get_ref()),
                None => Ok(a),
            })
            .and_then(|a| a.with_torque_limits(self.torque_limit.as_ref().map(|t| *t.get_ref())))
            .and_then(|a| match &self.actuated {
                Some(v) => a.with_actuated(*v.get_ref()),
                None => Ok(a),
            });
        built.map_err(|e| {
            let span = match &e {
                elbow::Error::InvalidParameter { field, .. } => self.span_of(field),
                _ => None,
            };
            match span {
                Some(s) => {
                    let (l, c) = line_col(text, s.start);
                    CliError::input(format!("{name}:{l}:{c}: {e}"))
                }
                None => CliError::input(format!("{name}: {e}")),
            }
        })
    }

    fn span_of(&self, field: &str) -> Option<Range<usize>> {
        let link_span = |s: &Spanned<LinkSpec>, f: &str| {
            let l = s.get_ref();
            Some(match f {
                "mass" => l.mass.span(),
                "length" => l.length.span(),
                "com" => l.com.as_ref().map_or(l.length.span(), |v| v.span()),
                _ => l.inertia.as_ref().map_or(l.mass.span(), |v| v.span()),
            })
        };
        match field.split_once('.') {
            Some(("link1", f)) => link_span(&self.link1, f),
            Some(("link2", f)) => link_span(&self.link2, f),
            _ if field == "gravity" => self.gravity.as_ref().map(|g| g.span()),
            _ if field.starts_with("friction") => self.friction.as_ref().map(|g| g.span()),
            _ if field.starts_with("torque_limit") => self.torque_limit.as_ref().map(|g| g.span()),
            _ if field == "actuated" => self.actuated.as_ref().map(|g| g.span()),
            _ => None,
        }
    }
}

/// Parse an arm file's text.
pub fn parse_arm(name: &str, text: &str) -> CliResult<Arm> {
    let spec: ArmSpec = toml::from_str(text).map_err(|e| toml_error(name, text, &e))?;
    spec.to_arm(name, text)
}

/// Resolve `--arm`: a preset name (when no such file exists) or a file path; absent: the default.
pub fn resolve_arm(arg: Option<&str>) -> CliResult<Arm> {
    let Some(arg) = arg else {
        return Ok(Arm::default());
    };
    let path = Path::new(arg);
    if !path.exists() {
        if let Some(arm) = Arm::preset_named(arg) {
            return Ok(arm);
        }
        return Err(CliError::input(format!(
            "--arm {arg}: no such file, and not a preset (presets: {})",
            Arm::PRESET_NAMES.join(", ")
        )));
    }
    let text = read_text(path)?;
    parse_arm(arg, &text)
}

/// Read a whole text file, with a one-line error naming it.
pub fn read_text(path: &Path) -> CliResult<String> {
    std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("cannot read {}: {e}", path.display())))
}

/// Write a file whole or not at all: into a temporary sibling, then rename over the target.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.partial-{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}
