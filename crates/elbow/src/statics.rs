//! Statics: joint torques that hold a pose while the tip pushes with a force, and back.
//!
//! By virtual work, a tip force `F` (N) that the tip exerts **on its surroundings** (a wall,
//! say) needs joint torques `τ·δq = F·δp = F·J δq` for every `δq`, so
//!
//! ```text
//! τ = Jᵀ(q) F            (+ τ_g(q) to also hold the links up against gravity)
//! ```
//!
//! The surroundings push back on the tip with `N = −F`. In absolute angles the same virtual
//! work gives the generalised forces `J_absᵀ F = [τ1 − τ2, τ2]`.

use crate::arm::Arm;
use crate::dynamics::gravity;
use crate::error::{check_finite, Error, Result};
use crate::kinematics::{is_singular, jacobian, jacobian_absolute};
use crate::linalg::{add, sub, Vec2};

/// Joint torques (N·m) balancing a tip force `force` (N) exerted by the tip on its
/// surroundings: `τ = Jᵀ F`, plus the gravity load `τ_g(q)` when `with_gravity`.
pub fn joint_torques(arm: &Arm, q: Vec2, force: Vec2, with_gravity: bool) -> Result<Vec2> {
    let q = check_finite("q", q)?;
    let force = check_finite("force", force)?;
    let tau = jacobian(arm, q).tr_mul_vec(force);
    Ok(if with_gravity {
        add(tau, gravity(arm, q))
    } else {
        tau
    })
}

/// Generalised forces conjugate to the absolute angles `θ` for a tip force (N):
/// `J_abs(θ)ᵀ F = [τ1 − τ2, τ2]` (N·m), plus the absolute-form gravity load when asked.
pub fn joint_torques_absolute(
    arm: &Arm,
    theta: Vec2,
    force: Vec2,
    with_gravity: bool,
) -> Result<Vec2> {
    let theta = check_finite("theta", theta)?;
    let force = check_finite("force", force)?;
    let tau = jacobian_absolute(arm, theta).tr_mul_vec(force);
    Ok(if with_gravity {
        add(tau, crate::dynamics::absolute::gravity(arm, theta))
    } else {
        tau
    })
}

/// The tip force (N) that joint torques `tau` (N·m) exert on the surroundings in a static
/// pose: `F = J⁻ᵀ (τ − τ_g(q))` when `with_gravity`, else `F = J⁻ᵀ τ`.
///
/// Errors: [`Error::Singular`] at `sin q2 ≈ 0`, where some torques produce no tip force and
/// some forces need no torque.
pub fn tip_force(arm: &Arm, q: Vec2, tau: Vec2, with_gravity: bool) -> Result<Vec2> {
    let q = check_finite("q", q)?;
    let tau = check_finite("tau", tau)?;
    let j = jacobian(arm, q);
    let singular = || Error::Singular {
        what: "jacobian",
        q,
        det: j.det(),
    };
    if is_singular(q) {
        return Err(singular());
    }
    let rhs = if with_gravity {
        sub(tau, gravity(arm, q))
    } else {
        tau
    };
    j.transpose().solve(rhs).ok_or_else(singular)
}
