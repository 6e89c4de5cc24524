//! The scenario controller kinds `lqr` and `swing_up`: their keys, defaults and builders.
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

use elbow::lqr::{design, Weights, UPRIGHT};
use elbow::underactuated::{Lqr, SwingUp, SwingUpGains};
use elbow::{Arm, Vec2};

/// The keys `kind = "lqr"` takes.
pub const LQR_KEYS: &[&str] = &["q", "r", "at"];
/// The keys `kind = "swing_up"` takes.
pub const SWING_UP_KEYS: &[&str] = &["q", "r", "at", "k_e", "k_p", "k_d", "threshold"];

/// What a scenario gave for these kinds (absent keys take their defaults).
#[derive(Debug, Clone, Default)]
pub struct Keys {
    /// State weights.
    pub q: Option<[f64; 4]>,
    /// Torque weights: one for all actuated joints or one per actuated joint.
    pub r: Option<Vec<f64>>,
    /// The equilibrium (rad, relative).
    pub at: Option<Vec2>,
    /// Swing-up gains.
    pub k_e: Option<f64>,
    /// Swing-up gains.
    pub k_p: Option<f64>,
    /// Swing-up gains.
    pub k_d: Option<f64>,
    /// Hand-over cost.
    pub threshold: Option<f64>,
}

fn lqr_design(
    arm: &Arm,
    k: &Keys,
    control_period: Option<f64>,
) -> elbow::Result<elbow::lqr::LqrDesign> {
    let d = Weights::default();
    let w = Weights::for_arm(arm, k.q.unwrap_or(d.q), k.r.as_deref().unwrap_or(&[1.0]))?;
    design(arm, k.at.unwrap_or(UPRIGHT), &w, control_period)
}

/// `kind = "lqr"`.
pub fn build_lqr(arm: &Arm, k: &Keys, control_period: Option<f64>) -> elbow::Result<Lqr> {
    Ok(Lqr::new(lqr_design(arm, k, control_period)?))
}

/// `kind = "swing_up"`.
pub fn build_swing_up(arm: &Arm, k: &Keys, control_period: Option<f64>) -> elbow::Result<SwingUp> {
    let d = SwingUpGains::for_arm(arm);
    let gains = SwingUpGains {
        k_e: k.k_e.unwrap_or(d.k_e),
        k_p: k.k_p.unwrap_or(d.k_p),
        k_d: k.k_d.unwrap_or(d.k_d),
        threshold: k.threshold.unwrap_or(d.threshold),
    };
    SwingUp::new(arm, lqr_design(arm, k, control_period)?, gains)
}
