//! `[controller.trajectory]`: joint polynomials and Cartesian paths.

use super::spec::{Locator, TrajectorySpec};
use crate::error::{Error, Result};
use elbow::control::Reference;
use elbow::trajectory::{CartesianPath, CartesianTrajectory, Interpolation, JointTrajectory};
use elbow::Arm;
use toml::Spanned;

/// One `[controller.trajectory]` table, with its kind, for the builders' messages.
struct Table<'a> {
    loc: &'a Locator<'a>,
    t: &'a Spanned<TrajectorySpec>,
    kind: &'a str,
}

impl Table<'_> {
    fn need(&self, what: &str) -> Error {
        self.loc.err(
            self.t.span(),
            format!("trajectory kind = \"{}\" needs {what}", self.kind),
        )
    }
    /// Refuse the first key present that this kind does not take.
    fn reject(&self, present: &[(&str, bool)]) -> Result<()> {
        match present.iter().find(|(_, p)| *p) {
            Some((k, _)) => self.loc.at(
                self.t.span(),
                format!("trajectory.{k} does not apply to kind = \"{}\"", self.kind),
            ),
            None => Ok(()),
        }
    }
}

/// The reference a `[controller.trajectory]` table describes.
pub fn build(loc: &Locator, t: &Spanned<TrajectorySpec>, arm: &Arm) -> Result<Reference> {
    let s = t.get_ref();
    let table = Table {
        loc,
        t,
        kind: s.kind.get_ref().as_str(),
    };
    match table.kind {
        "cubic" | "quintic" => joint(&table).map(Reference::Joint),
        "line" | "circle" => cartesian(&table, arm).map(Reference::Cartesian),
        other => loc.at(
            s.kind.span(),
            format!("trajectory kind = \"{other}\": use cubic, quintic, line or circle"),
        ),
    }
}

/// `kind = "cubic"` or `"quintic"`: joint polynomials through `points` at `times`.
fn joint(table: &Table) -> Result<JointTrajectory> {
    let (s, loc) = (table.t.get_ref(), table.loc);
    table.reject(&[
        ("from", s.from.is_some()),
        ("to", s.to.is_some()),
        ("center", s.center.is_some()),
        ("radius", s.radius.is_some()),
        ("period", s.period.is_some()),
        ("phase", s.phase.is_some()),
        ("duration", s.duration.is_some()),
        ("branch", s.branch.is_some()),
    ])?;
    let (Some(times), Some(points)) = (&s.times, &s.points) else {
        return Err(table.need("times = [...] and points = [[q1, q2], ...]"));
    };
    let interp = if table.kind == "cubic" {
        Interpolation::Cubic
    } else {
        Interpolation::Quintic
    };
    loc.lib(
        points.span(),
        JointTrajectory::new(
            times.get_ref().clone(),
            points
                .get_ref()
                .iter()
                .map(|p| [p.0[0] * loc.angle, p.0[1] * loc.angle])
                .collect(),
            interp,
        ),
    )
}

/// `kind = "line"` or `"circle"`: a tip path, followed on one elbow branch.
fn cartesian(table: &Table, arm: &Arm) -> Result<CartesianTrajectory> {
    let (s, loc) = (table.t.get_ref(), table.loc);
    table.reject(&[("times", s.times.is_some()), ("points", s.points.is_some())])?;
    let path = if table.kind == "line" {
        table.reject(&[
            ("center", s.center.is_some()),
            ("radius", s.radius.is_some()),
            ("period", s.period.is_some()),
            ("phase", s.phase.is_some()),
        ])?;
        let (Some(from), Some(to), Some(d)) = (&s.from, &s.to, &s.duration) else {
            return Err(table.need("from, to and duration"));
        };
        CartesianPath::Line {
            from: loc.finite2("from", from)?,
            to: loc.finite2("to", to)?,
            duration: *d.get_ref(),
        }
    } else {
        table.reject(&[
            ("from", s.from.is_some()),
            ("to", s.to.is_some()),
            ("duration", s.duration.is_some()),
        ])?;
        let (Some(c), Some(r), Some(p)) = (&s.center, &s.radius, &s.period) else {
            return Err(table.need("center, radius and period"));
        };
        CartesianPath::Circle {
            center: loc.finite2("center", c)?,
            radius: *r.get_ref(),
            period: *p.get_ref(),
            phase: s.phase.as_ref().map_or(0.0, |v| *v.get_ref() * loc.angle),
        }
    };
    let b = super::branch(loc, &s.branch)?;
    loc.lib(table.t.span(), CartesianTrajectory::new(arm, path, b))
}
