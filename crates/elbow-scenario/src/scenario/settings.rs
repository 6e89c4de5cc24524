//! A scenario's run settings: the integrator and the [`SimConfig`]. The rules are the
//! library's ([`SimConfig::validate`]); this file only says a broken one in the file's words,
//! at the value that broke it.

use super::spec::{Locator, ScenarioSpec};
use crate::error::Result;
use crate::text::num;
use elbow::{Integrator, SimConfig};
use toml::Spanned;

/// `integrator`, with `rtol`/`atol` for `dopri45` (and only for it).
fn integrator(loc: &Locator, s: &ScenarioSpec<()>) -> Result<Integrator> {
    let integrator = match &s.integrator {
        None => Integrator::Rk4,
        Some(n) => match Integrator::from_name(n.get_ref()) {
            Some(Integrator::DormandPrince45(tol)) => {
                let rtol = s.rtol.as_ref().map_or(tol.rtol, |v| *v.get_ref());
                let atol = s.atol.as_ref().map_or(tol.atol, |v| *v.get_ref());
                let span = s.rtol.as_ref().or(s.atol.as_ref()).map_or(n.span(), |v| v.span());
                loc.lib(span, Integrator::dormand_prince(rtol, atol))?
            }
            Some(i) => i,
            None => {
                return loc.at(
                    n.span(),
                    format!("integrator = \"{}\": use \"euler\", \"semi_implicit_euler\", \"rk4\" or \"dopri45\"", n.get_ref()),
                )
            }
        },
    };
    if !matches!(integrator, Integrator::DormandPrince45(_)) {
        if let Some(r) = s.rtol.as_ref().or(s.atol.as_ref()) {
            return loc.at(
                r.span(),
                "rtol and atol apply only to integrator = \"dopri45\"",
            );
        }
    }
    Ok(integrator)
}

/// The run settings as written: `dt`, `duration`, `control_rate` (Hz, the period's
/// inverse), `max_rate`, `[output] record_every`, checked by [`SimConfig::validate`].
pub(super) fn config(loc: &Locator, s: &ScenarioSpec<()>) -> Result<SimConfig> {
    let integrator = integrator(loc, s)?;
    // A file's duration and max_rate are finite (the library also allows open-ended runs
    // and no rate limit): an infinite one goes to the check as NaN, refused in its turn.
    let finite = |x: f64| if x.is_finite() { x } else { f64::NAN };
    let record_every = s.output.as_ref().and_then(|o| o.record_every.as_ref());
    let config = SimConfig {
        integrator,
        dt: *s.dt.get_ref(),
        duration: finite(*s.duration.get_ref()),
        control_period: s.control_rate.as_ref().map(|hz| 1.0 / *hz.get_ref()),
        max_rate: s
            .max_rate
            .as_ref()
            .map_or(SimConfig::DEFAULT_MAX_RATE, |r| finite(*r.get_ref())),
        record_every: match record_every {
            None => 1,
            Some(r) if *r.get_ref() >= 1 => usize::try_from(*r.get_ref()).unwrap_or(usize::MAX),
            Some(_) => 0,
        },
    };
    let Err(e) = config.validate() else {
        return Ok(config);
    };
    let name = match &e {
        elbow::Error::InvalidSetting { name, .. } => *name,
        _ => "",
    };
    let positive = |v: &Spanned<f64>, key: &str| {
        loc.at(
            v.span(),
            format!("{key} = {}: must be a finite number > 0", num(*v.get_ref())),
        )
    };
    let (dt, duration) = (config.dt, config.duration);
    match (name, &s.control_rate, &s.max_rate, record_every) {
        ("dt", ..) if dt.is_finite() && dt > 0.0 => loc.at(
            s.dt.span(),
            format!(
                "dt = {} gives {:.1e} steps; use a larger dt",
                num(dt),
                duration / dt
            ),
        ),
        ("dt", ..) => positive(&s.dt, "dt"),
        ("duration", ..) => positive(&s.duration, "duration"),
        ("control_period", Some(hz), ..) => positive(hz, "control_rate"),
        ("max_rate", _, Some(r), _) => positive(r, "max_rate"),
        ("record_every", .., Some(r)) => loc.at(r.span(), "record_every must be >= 1"),
        _ => loc.lib(s.dt.span(), Err(e)),
    }
}
