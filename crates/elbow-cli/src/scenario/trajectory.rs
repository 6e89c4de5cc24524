//! `[controller.trajectory]`: joint polynomials and Cartesian paths.

use super::spec::{Locator, TrajectorySpec};
use crate::error::CliResult;
use elbow::control::Reference;
use elbow::trajectory::{CartesianPath, CartesianTrajectory, Interpolation, JointTrajectory};
use elbow::Arm;
use toml::Spanned;

/// The reference a `[controller.trajectory]` table describes.
pub fn build(loc: &Locator, t: &Spanned<TrajectorySpec>, arm: &Arm) -> CliResult<Reference> {
    let s = t.get_ref();
    let kind = s.kind.get_ref().as_str();
    let need = |what: &str| {
        loc.err(
            t.span(),
            format!("trajectory kind = \"{kind}\" needs {what}"),
        )
    };
    let reject = |present: &[(&str, bool)]| -> CliResult<()> {
        for (k, p) in present {
            if *p {
                return loc.at(
                    t.span(),
                    format!("trajectory.{k} does not apply to kind = \"{kind}\""),
                );
            }
        }
        Ok(())
    };
    match kind {
        "cubic" | "quintic" => {
            reject(&[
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
                return Err(need("times = [...] and points = [[q1, q2], ...]"));
            };
            let interp = if kind == "cubic" {
                Interpolation::Cubic
            } else {
                Interpolation::Quintic
            };
            let j = loc.lib(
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
            )?;
            Ok(Reference::Joint(j))
        }
        "line" | "circle" => {
            reject(&[("times", s.times.is_some()), ("points", s.points.is_some())])?;
            let path = if kind == "line" {
                reject(&[
                    ("center", s.center.is_some()),
                    ("radius", s.radius.is_some()),
                    ("period", s.period.is_some()),
                    ("phase", s.phase.is_some()),
                ])?;
                let (Some(from), Some(to), Some(d)) = (&s.from, &s.to, &s.duration) else {
                    return Err(need("from, to and duration"));
                };
                CartesianPath::Line {
                    from: loc.finite2("from", from)?,
                    to: loc.finite2("to", to)?,
                    duration: *d.get_ref(),
                }
            } else {
                reject(&[
                    ("from", s.from.is_some()),
                    ("to", s.to.is_some()),
                    ("duration", s.duration.is_some()),
                ])?;
                let (Some(c), Some(r), Some(p)) = (&s.center, &s.radius, &s.period) else {
                    return Err(need("center, radius and period"));
                };
                CartesianPath::Circle {
                    center: loc.finite2("center", c)?,
                    radius: *r.get_ref(),
                    period: *p.get_ref(),
                    phase: s.phase.as_ref().map_or(0.0, |v| *v.get_ref() * loc.angle),
                }
            };
            let b = super::branch(loc, &s.branch)?;
            Ok(Reference::Cartesian(
                loc.lib(t.span(), CartesianTrajectory::new(arm, path, b))?,
            ))
        }
        other => loc.at(
            s.kind.span(),
            format!("trajectory kind = \"{other}\": use cubic, quintic, line or circle"),
        ),
    }
}
