//! The two angle conventions and the maps between them.
//!
//! - **Relative** (the default everywhere): `q1` from +x, `q2` of link 2 relative to link 1.
//! - **Absolute** (the source notes' convention): `θ1 = q1`, `θ2 = q1 + q2`, link 2's angle
//!   from +x.
//!
//! The map is linear, `q = S θ` with `S = [[1, 0], [−1, 1]]`, so velocities and
//! accelerations map the same way. Generalised forces map by virtual work
//! `τ·δq = τ_abs·δθ`, giving `τ_abs = Sᵀ τ = [τ1 − τ2, τ2]`: in absolute angles the first
//! generalised force is *not* the shoulder motor torque.

use crate::linalg::Vec2;
use std::f64::consts::{PI, TAU};

/// Relative → absolute angles (rad): `θ = [q1, q1 + q2]`. Also maps velocities and accelerations.
#[inline]
pub fn to_absolute(q: Vec2) -> Vec2 {
    [q[0], q[0] + q[1]]
}

/// Absolute → relative angles (rad): `q = [θ1, θ2 − θ1]`. Also maps velocities and accelerations.
#[inline]
pub fn to_relative(theta: Vec2) -> Vec2 {
    [theta[0], theta[1] - theta[0]]
}

/// Joint torques (relative convention, N·m) → generalised forces conjugate to the absolute
/// angles: `τ_abs = [τ1 − τ2, τ2]`.
#[inline]
pub fn torque_to_absolute(tau: Vec2) -> Vec2 {
    [tau[0] - tau[1], tau[1]]
}

/// Generalised forces of the absolute angles → joint torques (N·m): `τ = [τ_abs1 + τ_abs2, τ_abs2]`.
#[inline]
pub fn torque_to_relative(tau_abs: Vec2) -> Vec2 {
    [tau_abs[0] + tau_abs[1], tau_abs[1]]
}

/// Wrap an angle (rad) into `(−π, π]`.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let r = a.rem_euclid(2.0 * PI); // [0, 2π)
    if r > PI {
        r - 2.0 * PI
    } else {
        r
    }
}

/// An angle wrapped into `[−π, π]` (rad): `a − 2π round(a / 2π)` (a rounding, not a division
/// remainder: this runs in every controller call). Unlike [`wrap_angle`] an odd multiple of
/// `π` may land on either end; the regulators and the task metrics use this one.
#[inline]
pub fn wrap(a: f64) -> f64 {
    a - TAU * (a * (1.0 / TAU)).round()
}

/// Degrees → radians.
#[inline]
pub fn deg_to_rad(d: f64) -> f64 {
    d.to_radians()
}

/// Radians → degrees.
#[inline]
pub fn rad_to_deg(r: f64) -> f64 {
    r.to_degrees()
}
