//! Rigid-body dynamics of the arm, in closed form (derivation: `docs/derivation.md`).
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + τ_g(q) + F(q̇) = τ
//!
//! M11 = a + 2 b c2     a = J1 + J2 + m2 l1² + n1² Ir1 + Ir2     J1 = I1 + m1 lc1²
//! M12 = e + b c2       b = m2 l1 lc2,  e = J2 + n2 Ir2          J2 = I2 + m2 lc2²
//! M22 = d              d = J2 + n2² Ir2
//! C   = h [[−q̇2, −(q̇1 + q̇2)], [q̇1, 0]]            h = b sin q2   (Christoffel form)
//! C q̇ = h [−(2 q̇1 q̇2 + q̇2²), q̇1²]
//! τ_g = [G1 c1 + G2 c12, G2 c12]   G1 = g (m1 lc1 + m2 l1),  G2 = g m2 lc2
//! F_i = b_i q̇_i + c_i (2/π) atan(q̇_i / v)   (viscous and smoothed Coulomb joint friction)
//! ```
//! `I` are the inertias about the centres of mass, `J` about the joints; `Ir`, `n` the
//! rotors' inertias and gear ratios ([`Arm::with_rotors`]), whose kinetic energy `M` holds.
//!
//! `C` is built from the Christoffel symbols of `M`, so `Ṁ − 2C` is skew-symmetric.
//! Energies: `T = ½ q̇ᵀ M q̇` (links and rotors), `V = g (m1 y_c1 + m2 y_c2)`, zero with the links level with
//! the base. The absolute-angle form of the source notes is in [`absolute`].

use crate::arm::Arm;
use crate::error::{check_finite, Error, Result};
use crate::kinematics::jacobian;
use crate::linalg::{Mat2, Vec2};
use crate::trig::sin_cos;

/// Mass (inertia) matrix `M(q)` (kg·m²), symmetric positive definite.
#[inline]
pub fn mass_matrix(arm: &Arm, q: Vec2) -> Mat2 {
    mass_matrix_from_cos(arm, sin_cos(q[1]).1)
}

/// [`mass_matrix`] from `c2 = cos q2`: `[[a + 2 b c2, e + b c2], [e + b c2, d]]` (kg·m²), for
/// callers that already have the cosine.
#[inline(always)]
pub(crate) fn mass_matrix_from_cos(arm: &Arm, c2: f64) -> Mat2 {
    let k = &arm.k;
    let bc = k.b * c2;
    let m12 = k.e + bc;
    Mat2([[k.a + 2.0 * bc, m12], [m12, k.d]])
}

/// Coriolis/centrifugal matrix `C(q, q̇)` (kg·m²/s) in Christoffel form:
/// `h [[−q̇2, −(q̇1 + q̇2)], [q̇1, 0]]` with `h = m2 l1 lc2 sin q2`, so `Ṁ − 2C` is skew.
#[inline]
pub fn coriolis_matrix(arm: &Arm, q: Vec2, qd: Vec2) -> Mat2 {
    let h = arm.k.b * sin_cos(q[1]).0;
    Mat2([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]])
}

/// Coriolis and centrifugal torques `C(q, q̇) q̇ = h [−(2 q̇1 q̇2 + q̇2²), q̇1²]` (N·m).
#[inline]
pub fn coriolis(arm: &Arm, q: Vec2, qd: Vec2) -> Vec2 {
    let h = arm.k.b * sin_cos(q[1]).0;
    [
        -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
        h * qd[0] * qd[0],
    ]
}

/// Gravity torques `τ_g(q) = ∂V/∂q = [G1 c1 + G2 c12, G2 c12]` (N·m).
#[inline]
pub fn gravity(arm: &Arm, q: Vec2) -> Vec2 {
    let k = &arm.k;
    let t2 = k.g2 * sin_cos(q[0] + q[1]).1;
    [k.g1 * sin_cos(q[0]).1 + t2, t2]
}

/// Joint friction torques `F(q̇)` (N·m), opposing the motion: viscous `b_i q̇_i` plus the
/// smoothed Coulomb `c_i (2/π) atan(q̇_i / v)` ([`Arm::with_coulomb`]).
#[inline]
pub fn friction(arm: &Arm, qd: Vec2) -> Vec2 {
    let b = arm.friction();
    let viscous = [b[0] * qd[0], b[1] * qd[1]];
    if !arm.has_coulomb() {
        return viscous;
    }
    let (c, v) = (arm.k.coulomb, arm.coulomb_speed());
    [
        viscous[0] + c[0] * (qd[0] / v).atan(),
        viscous[1] + c[1] * (qd[1] / v).atan(),
    ]
}

/// Joint friction torques `f(q̇, q̈)` (N·m) with the Coulomb switch widened by the
/// acceleration ([`Arm::with_coulomb_time`]): `b_i q̇_i + c_i (2/π) atan(q̇_i / (v + κ |q̈_i|))`.
/// With `κ = 0` (the default) it is [`friction`], which is also its value at `q̈ = 0`.
#[inline]
pub fn friction_at(arm: &Arm, qd: Vec2, qdd: Vec2) -> Vec2 {
    let kappa = arm.coulomb_time();
    if kappa == 0.0 {
        return friction(arm, qd);
    }
    let (b, c, v) = (arm.friction(), arm.k.coulomb, arm.coulomb_speed());
    let f = |i: usize| b[i] * qd[i] + c[i] * (qd[i] / (v + kappa * qdd[i].abs())).atan();
    [f(0), f(1)]
}

/// `∂f_i/∂q̈_i = −c_i (2/π) κ sgn(q̈_i) x / ((1 + x²) w)`, `w = v + κ |q̈_i|`, `x = q̇_i / w`
/// (kg·m²) of [`friction_at`]; 0 without a Coulomb time.
fn friction_acceleration_slope(arm: &Arm, qd: Vec2, qdd: Vec2) -> Vec2 {
    let (kappa, c, v) = (arm.coulomb_time(), arm.k.coulomb, arm.coulomb_speed());
    let slope = |i: usize| {
        let w = v + kappa * qdd[i].abs();
        let x = qd[i] / w;
        -c[i] * kappa * qdd[i].signum() * x / ((1.0 + x * x) * w)
    };
    [slope(0), slope(1)]
}

/// The slopes `∂F_i/∂q̇_i = b_i + c_i (2/π) / (v (1 + (q̇_i / v)²))` (N·m·s/rad) of
/// [`friction`]; `F` is diagonal (each joint's friction depends on its own rate only).
#[inline]
pub fn friction_slope(arm: &Arm, qd: Vec2) -> Vec2 {
    let b = arm.friction();
    if !arm.has_coulomb() {
        return b;
    }
    let (c, v) = (arm.k.coulomb, arm.coulomb_speed());
    let slope = |i: usize| {
        let x = qd[i] / v;
        b[i] + c[i] / (v * (1.0 + x * x))
    };
    [slope(0), slope(1)]
}

/// Bias torques `C q̇ + g + F(q̇)` (N·m): what `τ` must supply at `q̈ = 0`.
///
/// Equivalent to [`inverse_dynamics_unchecked`] with `q̈ = 0`.
#[inline]
pub fn bias(arm: &Arm, q: Vec2, qd: Vec2) -> Vec2 {
    let (c, g, f) = (coriolis(arm, q, qd), gravity(arm, q), friction(arm, qd));
    [c[0] + g[0] + f[0], c[1] + g[1] + f[1]]
}

/// Forward dynamics `q̈ = M⁻¹ (τ − C q̇ − g − F(q̇))` (rad/s²), inputs checked.
///
/// Errors: [`Error::NonFinite`] for a non-finite `q`, `qd` or `tau`.
#[inline]
pub fn forward_dynamics(arm: &Arm, q: Vec2, qd: Vec2, tau: Vec2) -> Result<Vec2> {
    check_finite("q", q)?;
    check_finite("qd", qd)?;
    check_finite("tau", tau)?;
    Ok(forward_dynamics_unchecked(arm, q, qd, tau))
}

/// [`forward_dynamics`] without the input checks, for inner loops that check the state
/// themselves. Non-finite inputs give non-finite outputs; a validated arm never makes `M`
/// singular (validation checks `det M > 0` at every `q2`).
///
/// With a Coulomb time `κ > 0` the friction depends on `q̈` too: `M q̈ + f(q̇, q̈) = τ − C q̇ − g`
/// is solved by Newton's method from the `κ = 0` solution (unique: [`Arm::with_coulomb_time`]).
#[inline]
pub fn forward_dynamics_unchecked(arm: &Arm, q: Vec2, qd: Vec2, tau: Vec2) -> Vec2 {
    if arm.k.viscous_only {
        let b = arm.friction();
        return forward_dynamics_with_friction(arm, q, qd, tau, [b[0] * qd[0], b[1] * qd[1]]);
    }
    forward_dynamics_nonviscous(arm, q, qd, tau)
}

/// [`forward_dynamics_unchecked`] with Coulomb friction, rate-only or widened by `κ`: out of
/// line, so that the viscous path inlined into every integrator stage stays straight-line.
#[inline(never)]
fn forward_dynamics_nonviscous(arm: &Arm, q: Vec2, qd: Vec2, tau: Vec2) -> Vec2 {
    if arm.coulomb_time() > 0.0 {
        return forward_dynamics_widened(arm, q, qd, tau);
    }
    forward_dynamics_rate_law(arm, q, qd, tau)
}

/// Newton's method on `r(q̈) = M q̈ + C q̇ + g + f(q̇, q̈) − τ`, Jacobian `M + diag(∂f/∂q̈)`,
/// from the rate-only solution, to a step below `1e-14 (1 + |q̈|)` (a few iterations: the
/// friction's `q̈`-dependence is weak against `M`, which well-posedness guarantees).
#[cold]
#[inline(never)]
fn forward_dynamics_widened(arm: &Arm, q: Vec2, qd: Vec2, tau: Vec2) -> Vec2 {
    let mut a = forward_dynamics_rate_law(arm, q, qd, tau);
    let m = mass_matrix(arm, q);
    for _ in 0..50 {
        let t = inverse_dynamics_unchecked(arm, q, qd, a);
        let r = [t[0] - tau[0], t[1] - tau[1]];
        let s = friction_acceleration_slope(arm, qd, a);
        let (j11, j12, j22) = (m.0[0][0] + s[0], m.0[0][1], m.0[1][1] + s[1]);
        let det = j11 * j22 - j12 * j12;
        let step = [
            (j22 * r[0] - j12 * r[1]) / det,
            (j11 * r[1] - j12 * r[0]) / det,
        ];
        a = [a[0] - step[0], a[1] - step[1]];
        let size = step[0].abs() + step[1].abs();
        if size <= 1e-14 * (1.0 + a[0].abs() + a[1].abs()) || !size.is_finite() {
            break;
        }
    }
    a
}

/// [`forward_dynamics_unchecked`] with the rate-only friction `F(q̇)` (`κ = 0`).
#[inline(always)]
fn forward_dynamics_rate_law(arm: &Arm, q: Vec2, qd: Vec2, tau: Vec2) -> Vec2 {
    forward_dynamics_with_friction(arm, q, qd, tau, friction(arm, qd))
}

/// `q̈ = M⁻¹ (τ − C q̇ − g − f)` for a given friction torque `f` (N·m).
#[inline(always)]
fn forward_dynamics_with_friction(arm: &Arm, q: Vec2, qd: Vec2, tau: Vec2, f: Vec2) -> Vec2 {
    acceleration_from_sines(arm, sin_cos(q[0]), sin_cos(q[1]), qd, tau, f)
}

/// `q̈ = M⁻¹ (τ − C q̇ − g − f)` (rad/s²) from `(sin q1, cos q1)`, `(sin q2, cos q2)`, the
/// rates, the torques and the friction torque `f` (N·m): the one formula behind
/// [`forward_dynamics_unchecked`], shared with the derivatives, which reuse the sines.
#[inline(always)]
pub(crate) fn acceleration_from_sines(
    arm: &Arm,
    (s1, c1): (f64, f64),
    (s2, c2): (f64, f64),
    qd: Vec2,
    tau: Vec2,
    f: Vec2,
) -> Vec2 {
    let k = &arm.k;
    // cos(q1 + q2) from the two pairs: one trigonometric evaluation fewer.
    let c12 = c1 * c2 - s1 * s2;
    let h = k.b * s2;
    let bc = k.b * c2;
    // Right-hand side τ − C q̇ − g − f.
    let t2g = k.g2 * c12;
    let r1 = tau[0] + h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]) - k.g1 * c1 - t2g - f[0];
    let r2 = tau[1] - h * qd[0] * qd[0] - t2g - f[1];
    // M⁻¹ by Cramer: det M = (a + 2bc) d − (e + bc)² = p1 d − (b c2 + r)², r = e − d.
    let m11 = k.a + 2.0 * bc;
    let m12 = k.e + bc;
    let m12_abs = bc + k.r;
    let inv_det = 1.0 / (k.p1 * k.d - m12_abs * m12_abs);
    [
        (k.d * r1 - m12 * r2) * inv_det,
        (m11 * r2 - m12 * r1) * inv_det,
    ]
}

/// Inverse dynamics `τ = M q̈ + C q̇ + g + f(q̇, q̈)` (N·m), inputs checked ([`friction_at`];
/// `F(q̇)` without a Coulomb time).
pub fn inverse_dynamics(arm: &Arm, q: Vec2, qd: Vec2, qdd: Vec2) -> Result<Vec2> {
    check_finite("q", q)?;
    check_finite("qd", qd)?;
    check_finite("qdd", qdd)?;
    Ok(inverse_dynamics_unchecked(arm, q, qd, qdd))
}

/// [`inverse_dynamics`] without the input checks.
#[inline]
pub fn inverse_dynamics_unchecked(arm: &Arm, q: Vec2, qd: Vec2, qdd: Vec2) -> Vec2 {
    let m = mass_matrix(arm, q).mul_vec(qdd);
    let n = bias(arm, q, qd);
    if arm.coulomb_time() > 0.0 {
        // The bias holds F(q̇) = f(q̇, 0); the widened law replaces it.
        let (f0, f) = (friction(arm, qd), friction_at(arm, qd, qdd));
        return [m[0] + n[0] + f[0] - f0[0], m[1] + n[1] + f[1] - f0[1]];
    }
    [m[0] + n[0], m[1] + n[1]]
}

/// Kinetic energy `T = ½ q̇ᵀ M(q) q̇` (J), the rotors' included.
#[inline]
pub fn kinetic_energy(arm: &Arm, q: Vec2, qd: Vec2) -> f64 {
    let mqd = mass_matrix(arm, q).mul_vec(qd);
    0.5 * (qd[0] * mqd[0] + qd[1] * mqd[1])
}

/// Potential energy `V = g (m1 y_c1 + m2 y_c2) = G1 sin q1 + G2 sin(q1 + q2)` (J), zero with
/// both centres of mass at the base's height.
#[inline]
pub fn potential_energy(arm: &Arm, q: Vec2) -> f64 {
    arm.k.g1 * sin_cos(q[0]).0 + arm.k.g2 * sin_cos(q[0] + q[1]).0
}

/// Kinetic, potential and total energy (J).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// `T = ½ q̇ᵀ M q̇` (J).
    pub kinetic: f64,
    /// `V = g (m1 y_c1 + m2 y_c2)` (J).
    pub potential: f64,
    /// `T + V` (J).
    pub total: f64,
}

/// All three energies (J) at state `(q, q̇)`.
pub fn energy(arm: &Arm, q: Vec2, qd: Vec2) -> Energy {
    let kinetic = kinetic_energy(arm, q, qd);
    let potential = potential_energy(arm, q);
    Energy {
        kinetic,
        potential,
        total: kinetic + potential,
    }
}

/// Time derivative of the mass matrix `Ṁ(q, q̇) = −b sin q2 q̇2 [[2, 1], [1, 0]]` (kg·m²/s).
#[inline]
pub fn mass_matrix_dot(arm: &Arm, q: Vec2, qd: Vec2) -> Mat2 {
    let r = -arm.k.b * sin_cos(q[1]).0 * qd[1];
    Mat2([[2.0 * r, r], [r, 0.0]])
}

/// Operational-space (Cartesian) inertia at the tip `Λ = (J M⁻¹ Jᵀ)⁻¹` (kg): the mass the
/// tip presents to a force.
///
/// Errors: [`Error::Singular`] where `J` is singular (`Λ` is unbounded along the arm there),
/// judged by `|sin q2| <` [`crate::SINGULARITY_TOLERANCE`]; [`Error::NonFinite`].
pub fn operational_space_inertia(arm: &Arm, q: Vec2) -> Result<Mat2> {
    let q = check_finite("q", q)?;
    let j = jacobian(arm, q);
    let singular = || Error::Singular {
        what: "operational-space inertia",
        q,
        det: j.det(),
    };
    if crate::kinematics::is_singular(q) {
        return Err(singular());
    }
    // Λ = J⁻ᵀ M J⁻¹: avoids inverting M and then inverting again.
    let jinv = j.inverse().ok_or_else(singular)?;
    Ok(jinv.transpose().mul(&mass_matrix(arm, q)).mul(&jinv))
}

/// The dynamics in the source notes' absolute angles `θ = [q1, q1 + q2]`.
///
/// ```text
/// M_abs(θ) θ̈ + c_abs(θ, θ̇) + g_abs(θ) + Sᵀ F(S θ̇) = τ_abs = [τ1 − τ2, τ2]
/// M_abs = [[p1, b cos(θ2 − θ1) + r], [b cos(θ2 − θ1) + r, d]]   p1 = J1 + m2 l1² (+ rotors)
/// c_abs = b sin(θ2 − θ1) [−θ̇2², θ̇1²]
/// g_abs = [G1 cos θ1, G2 cos θ2]
/// ```
/// `M_abs = Sᵀ M S` with `q = S θ`, `S = [[1, 0], [−1, 1]]`; `r = n2 (1 − n2) Ir2` is 0
/// without rotors.
pub mod absolute {
    use super::*;
    use crate::angles::{to_relative, torque_to_absolute};

    /// Mass matrix in absolute angles `M_abs(θ)` (kg·m²).
    #[inline]
    pub fn mass_matrix(arm: &Arm, theta: Vec2) -> Mat2 {
        let k = &arm.k;
        let m12 = k.b * (theta[1] - theta[0]).cos() + k.r;
        Mat2([[k.p1, m12], [m12, k.d]])
    }

    /// Velocity-product terms `b sin(θ2 − θ1) [−θ̇2², θ̇1²]` (N·m).
    #[inline]
    pub fn coriolis(arm: &Arm, theta: Vec2, thetad: Vec2) -> Vec2 {
        let h = arm.k.b * (theta[1] - theta[0]).sin();
        [-h * thetad[1] * thetad[1], h * thetad[0] * thetad[0]]
    }

    /// Gravity generalised forces `[G1 cos θ1, G2 cos θ2]` (N·m).
    #[inline]
    pub fn gravity(arm: &Arm, theta: Vec2) -> Vec2 {
        [arm.k.g1 * theta[0].cos(), arm.k.g2 * theta[1].cos()]
    }

    /// Friction generalised forces `Sᵀ F(S θ̇)` (N·m): joint friction acts on the relative
    /// joint rates `q̇ = [θ̇1, θ̇2 − θ̇1]`.
    #[inline]
    pub fn friction(arm: &Arm, thetad: Vec2) -> Vec2 {
        torque_to_absolute(super::friction(arm, to_relative(thetad)))
    }

    /// Forward dynamics in absolute angles: `θ̈ = M_abs⁻¹ (τ_abs − c_abs − g_abs − friction)`
    /// (rad/s²), where `tau_abs = [τ1 − τ2, τ2]` (see [`crate::angles::torque_to_absolute`]).
    pub fn forward_dynamics(arm: &Arm, theta: Vec2, thetad: Vec2, tau_abs: Vec2) -> Result<Vec2> {
        check_finite("theta", theta)?;
        check_finite("thetad", thetad)?;
        check_finite("tau", tau_abs)?;
        let c = coriolis(arm, theta, thetad);
        let g = gravity(arm, theta);
        let f = friction(arm, thetad);
        let rhs = [
            tau_abs[0] - c[0] - g[0] - f[0],
            tau_abs[1] - c[1] - g[1] - f[1],
        ];
        mass_matrix(arm, theta)
            .solve(rhs)
            .ok_or_else(|| Error::Singular {
                what: "mass matrix",
                q: to_relative(theta),
                det: mass_matrix(arm, theta).det(),
            })
    }
}
