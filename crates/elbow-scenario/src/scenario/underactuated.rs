//! The controller kinds `lqr` and `swing_up` (two entries of [`super::controller::KINDS`]):
//! their builders.
//!
//! ```toml
//! [controller]
//! kind = "lqr"              # τ = τ_eq − K (x − x_eq), K from elbow::lqr::design
//! q = [10, 10, 1, 1]        # optional: diagonal state weights (q1, q2, q̇1, q̇2)
//! r = 1.0                   # optional: torque weight(s), one for all or one per actuated joint
//! at = [90, 0]              # optional: the equilibrium, in the file's angle unit (default upright)
//!
//! kind = "swing_up"         # the same three keys for its LQR, and
//! k_e = 5.0                 # optional: energy pumping gain
//! k_p = 50.0                # optional: PFL stiffness (1/s²)
//! k_d = 5.0                 # optional: PFL damping (1/s)
//! threshold = 1e3           # optional: hand-over cost xᵀ S x
//! ```
//! Gain defaults: Drake's acrobot example (`k_e, k_p, k_d = 5, 50, 5`) for an acrobot, and
//! `10, 20, 5` for a pendubot ([`SwingUpGains::for_arm`]). With `control_rate` the LQR is the
//! discrete-time design for that period (zero-order hold), otherwise the continuous one.

use super::controller::{Built, Params};
use super::spec::shown;
use crate::error::Result;
use elbow::lqr::{design, LqrDesign, Weights, UPRIGHT};
use elbow::underactuated::{Lqr, SwingUp, SwingUpGains};
use std::ops::Range;

/// The keys `kind = "lqr"` takes.
pub const LQR_KEYS: &[&str] = &["q", "r", "at"];
/// The keys `kind = "swing_up"` takes.
pub const SWING_UP_KEYS: &[&str] = &["q", "r", "at", "k_e", "k_p", "k_d", "threshold"];

/// One or more finite numbers: `x` or `[x, y, …]`.
pub(super) fn numbers(p: &Params, key: &str) -> Result<Option<Vec<f64>>> {
    let Some(v) = p.get(key) else {
        return Ok(None);
    };
    let one = |x: &toml::Value| match x {
        toml::Value::Float(f) if f.is_finite() => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let got = match v.get_ref() {
        toml::Value::Array(a) => a.iter().map(one).collect::<Option<Vec<f64>>>(),
        x => one(x).map(|x| vec![x]),
    };
    match got {
        Some(list) if !list.is_empty() => Ok(Some(list)),
        _ => p.loc.at(
            v.span(),
            format!(
                "controller.{key} = {}: must be finite numbers",
                shown(v.get_ref())
            ),
        ),
    }
}

fn scalar(p: &Params, key: &str) -> Result<Option<f64>> {
    p.get(key)
        .map(|v| p.loc.scalar(&format!("controller.{key}"), v))
        .transpose()
}

/// The position to blame for a library error: the key it names, else the table.
fn blame(p: &Params, e: &elbow::Error) -> Range<usize> {
    let key = match e {
        elbow::Error::InvalidSetting { name, .. } => match *name {
            n if n.starts_with("q[") => "q",
            n if n.starts_with("r[") || n == "number of r weights" => "r",
            "equilibrium" => "at",
            n => n,
        },
        _ => "",
    };
    p.span_of(key)
}

fn lqr_design(p: &Params) -> Result<LqrDesign> {
    let d = Weights::default();
    let q = match numbers(p, "q")? {
        None => d.q,
        Some(v) => match v.as_slice() {
            &[a, b, c, e] => [a, b, c, e],
            _ => {
                return p.loc.at(
                    p.span_of("q"),
                    "controller.q: give the 4 state weights [q1, q2, qd1, qd2]",
                )
            }
        },
    };
    let r = numbers(p, "r")?.unwrap_or_else(|| vec![1.0]);
    let at = match p.get("at") {
        Some(_) => p.angles("at")?,
        None => UPRIGHT,
    };
    let built =
        Weights::for_arm(p.arm, q, &r).and_then(|w| design(p.arm, at, &w, p.control_period));
    built.or_else(|e| p.loc.at(blame(p, &e), e))
}

/// `kind = "lqr"`.
pub fn lqr(p: &Params) -> Result<Built> {
    let d = lqr_design(p)?;
    Ok(Built {
        equilibrium: Some(d.equilibrium),
        ..Built::of(Lqr::new(d))?
    })
}

/// `kind = "swing_up"`.
pub fn swing_up(p: &Params) -> Result<Built> {
    let d = SwingUpGains::for_arm(p.arm);
    let gains = SwingUpGains {
        k_e: scalar(p, "k_e")?.unwrap_or(d.k_e),
        k_p: scalar(p, "k_p")?.unwrap_or(d.k_p),
        k_d: scalar(p, "k_d")?.unwrap_or(d.k_d),
        threshold: scalar(p, "threshold")?.unwrap_or(d.threshold),
    };
    let lqr = lqr_design(p)?;
    match SwingUp::new(p.arm, lqr, gains) {
        Ok(c) => Ok(Built {
            equilibrium: Some(lqr.equilibrium),
            ..Built::of(c)?
        }),
        Err(e) => p.loc.at(blame(p, &e), e),
    }
}
