//! Exact Jacobians of the dynamics and of one integrator step, in closed form, heap-free.
//!
//! ```text
//! ẋ = f(x, τ) = [q̇; q̈],   M(q) q̈ = τ − n(q, q̇),   n = C(q, q̇) q̇ + τ_g(q) + τ_f(q̇)
//!
//! ∂q̈/∂q_j = M⁻¹ (−(∂M/∂q_j) q̈ − ∂n/∂q_j)     only q2 enters M: ∂M/∂q2 = −b s2 [[2, 1], [1, 0]]
//! ∂q̈/∂q̇_j = −M⁻¹ ∂n/∂q̇_j                     ∂q̈/∂τ = M⁻¹
//! A = ∂f/∂x = [[0, I], [P, V]]                 B = ∂f/∂τ = [[0], [M⁻¹]]
//! ```
//! with `P = ∂q̈/∂q`, `V = ∂q̈/∂q̇` (2×2 each), `h = b s2`, `b = m2 l1 lc2`:
//!
//! ```text
//! ∂n/∂q1 = [−G1 s1 − G2 s12, −G2 s12]
//! ∂n/∂q2 = [−b c2 (2 q̇1 q̇2 + q̇2²) − G2 s12, b c2 q̇1² − G2 s12]
//! ∂n/∂q̇1 = [−2 h q̇2 + ∂τ_f1/∂q̇1, 2 h q̇1]
//! ∂n/∂q̇2 = [−2 h (q̇1 + q̇2), ∂τ_f2/∂q̇2]
//! ```
//!
//! One step `x⁺ = Φ(x, τ)` (torque held over the step) is differentiated by the chain rule
//! through its stages ([`step`]): for RK4 with stage values `k_i = f(x_i, τ)`,
//! `∂k_i/∂x = A_i ∂x_i/∂x`, `∂x_{i+1}/∂x = I + c_i h ∂k_i/∂x`, and
//! `∂x⁺/∂x = I + h/6 (∂k1 + 2 ∂k2 + 2 ∂k3 + ∂k4)/∂x` (likewise for `τ`, with `+ B_i`).
//! The semi-implicit Euler step is implicit in its rate; its derivatives follow from the
//! implicit-function theorem (see [`step`]).
//!
//! **Seam for friction and rotor models.** Joint friction enters only through
//! [`friction_rate_derivative`] (`∂τ_f/∂q̇`, diagonal), and the mass matrix only through
//! [`crate::dynamics::mass_matrix`] (constant rotor terms leave `∂M/∂q` unchanged). The
//! smoothed Coulomb term `c (2/π) atan(q̇ / v)` adds `(2/π) c / (v (1 + (q̇/v)²))` to the former
//! and nothing else.

// Index loops mirror the matrix formulas they compute.
#![allow(clippy::needless_range_loop)]

use crate::arm::Arm;
use crate::dynamics::{
    acceleration_from_sines, forward_dynamics_unchecked, friction, mass_matrix,
    mass_matrix_from_cos,
};
use crate::error::{Error, Result};
use crate::integrate::{axpy, rk4, semi_implicit_euler, Integrator};
use crate::linalg::{Mat2, Vec2};
use crate::lqr::{Mat4, Mat4x2};
use crate::statespace::State;
use crate::trig::sin_cos;

/// Jacobians of a map of the state `x = (q1, q2, q̇1, q̇2)` and the torques `τ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jacobians {
    /// `∂(output)/∂x` (4×4, rows and columns ordered `q1, q2, q̇1, q̇2`).
    pub a: Mat4,
    /// `∂(output)/∂τ` (4×2; units of the output per N·m).
    pub b: Mat4x2,
}

/// The acceleration's derivatives at one state: `P = ∂q̈/∂q` (1/s²), `V = ∂q̈/∂q̇` (1/s),
/// `M⁻¹ = ∂q̈/∂τ` (1/(kg·m²)), and `q̈` itself (rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelerationJacobians {
    /// `q̈ = M⁻¹ (τ − n)` (rad/s²), bit for bit [`forward_dynamics_unchecked`].
    pub qdd: Vec2,
    /// `∂q̈/∂q` (1/s²), column `j` for `q_j`.
    pub p: Mat2,
    /// `∂q̈/∂q̇` (1/s), column `j` for `q̇_j`.
    pub v: Mat2,
    /// `∂q̈/∂τ = M⁻¹` (1/(kg·m²)).
    pub minv: Mat2,
}

impl AccelerationJacobians {
    /// The state-space form `A = [[0, I], [P, V]]`, `B = [[0], [M⁻¹]]` of `ẋ = f(x, τ)`.
    pub fn state_space(&self) -> Jacobians {
        let (p, v, mi) = (self.p.0, self.v.0, self.minv.0);
        Jacobians {
            a: [
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
                [p[0][0], p[0][1], v[0][0], v[0][1]],
                [p[1][0], p[1][1], v[1][0], v[1][1]],
            ],
            b: [[0.0, 0.0], [0.0, 0.0], mi[0], mi[1]],
        }
    }

    /// `A X` for a 4×N matrix `X`, using the block structure of `A` (half the products).
    #[inline]
    fn a_mul<const N: usize>(&self, x: &[[f64; N]; 4]) -> [[f64; N]; 4] {
        let (p, v) = (self.p.0, self.v.0);
        let mut out = [[0.0; N]; 4];
        out[0] = x[2];
        out[1] = x[3];
        for r in 0..2 {
            for c in 0..N {
                out[2 + r][c] =
                    p[r][0] * x[0][c] + p[r][1] * x[1][c] + v[r][0] * x[2][c] + v[r][1] * x[3][c];
            }
        }
        out
    }
}

/// `∂τ_f/∂q̇` (N·m·s/rad), the diagonal of the friction torques' derivative:
/// `b_i + (2/π) c_i / (v (1 + (q̇_i / v)²))` for viscous plus smoothed Coulomb friction
/// ([`crate::dynamics::friction_slope`]). The one place a friction model's derivative lives.
#[inline]
pub fn friction_rate_derivative(arm: &Arm, qd: Vec2) -> Vec2 {
    crate::dynamics::friction_slope(arm, qd)
}

/// The acceleration and its exact derivatives at `(x, τ)` (module docs for the formulas).
/// Non-finite inputs give non-finite outputs; nothing is checked, nothing allocates.
///
/// With the rate-only friction (`coulomb_time = 0`, every arm a plan accepts) one set of
/// sines and one mass matrix serve both `q̈` and its derivatives ([`fused`]); `q̈` is bit for
/// bit [`forward_dynamics_unchecked`] either way.
#[inline]
pub fn acceleration(arm: &Arm, x: &State, tau: Vec2) -> AccelerationJacobians {
    if arm.coulomb_time() > 0.0 {
        let qdd = forward_dynamics_unchecked(arm, x.q, x.qd, tau);
        return derivatives_at(arm, x, qdd, sin_cos(x.q[0]), sin_cos(x.q[1]));
    }
    fused(arm, x, tau)
}

/// [`acceleration`] for the rate-only friction law: `q̈ = M⁻¹ (τ − C q̇ − g − F(q̇))` by the
/// forward dynamics' own formula (`dynamics::acceleration_from_sines`, so the value is the
/// same to the bit: `fused_acceleration_is_the_forward_dynamics_bit_for_bit`), then the
/// derivatives from the same `sin`/`cos`.
#[inline(always)]
fn fused(arm: &Arm, x: &State, tau: Vec2) -> AccelerationJacobians {
    let (sc1, sc2) = (sin_cos(x.q[0]), sin_cos(x.q[1]));
    let qdd = acceleration_from_sines(arm, sc1, sc2, x.qd, tau, friction(arm, x.qd));
    derivatives_at(arm, x, qdd, sc1, sc2)
}

/// `P`, `V`, `M⁻¹` at `x` given `q̈` and the sines and cosines of `q1`, `q2`.
#[inline(always)]
fn derivatives_at(
    arm: &Arm,
    x: &State,
    qdd: Vec2,
    (s1, c1): (f64, f64),
    (s2, c2): (f64, f64),
) -> AccelerationJacobians {
    let k = &arm.k;
    let [w1, w2] = x.qd;
    let s12 = s1 * c2 + c1 * s2;
    let h = k.b * s2;
    let fr = friction_rate_derivative(arm, x.qd);
    let g12 = k.g2 * s12;
    // −∂n/∂q and −(∂M/∂q2) q̈, one column per coordinate.
    let dq1 = [k.g1 * s1 + g12, g12];
    let dq2 = [
        k.b * c2 * (2.0 * w1 * w2 + w2 * w2) + g12 + h * (2.0 * qdd[0] + qdd[1]),
        -k.b * c2 * w1 * w1 + g12 + h * qdd[0],
    ];
    let dw1 = [2.0 * h * w2 - fr[0], -2.0 * h * w1];
    let dw2 = [2.0 * h * (w1 + w2), -fr[1]];
    let minv = mass_inverse_at(arm, c2);
    let col = |r: Vec2| minv.mul_vec(r);
    let (p1, p2, v1, v2) = (col(dq1), col(dq2), col(dw1), col(dw2));
    AccelerationJacobians {
        qdd,
        p: Mat2([[p1[0], p2[0]], [p1[1], p2[1]]]),
        v: Mat2([[v1[0], v2[0]], [v1[1], v2[1]]]),
        minv,
    }
}

/// `M(q)⁻¹` by the adjugate. A validated arm's `M` is positive definite, so `det M > 0`.
#[inline]
fn mass_inverse(arm: &Arm, q: Vec2) -> Mat2 {
    mass_inverse_at(arm, sin_cos(q[1]).1)
}

/// [`mass_inverse`] from `cos q2` (`M` by `dynamics::mass_matrix_from_cos`, the one
/// formula [`mass_matrix`] uses).
#[inline(always)]
fn mass_inverse_at(arm: &Arm, c2: f64) -> Mat2 {
    let m = mass_matrix_from_cos(arm, c2).0;
    let inv_det = 1.0 / (m[0][0] * m[1][1] - m[0][1] * m[1][0]);
    Mat2([
        [m[1][1] * inv_det, -m[0][1] * inv_det],
        [-m[1][0] * inv_det, m[0][0] * inv_det],
    ])
}

/// `ẋ = f(x, τ)` and its Jacobians `A = ∂f/∂x`, `B = ∂f/∂τ` (units 1/s and per N·m·s).
///
/// ```
/// let arm = elbow::Arm::spong_acrobot();
/// let x = elbow::State::new([0.3, -0.4], [1.0, 2.0]);
/// let (xdot, j) = elbow::derivatives::dynamics(&arm, &x, [0.5, -0.2]);
/// assert_eq!(xdot[0], 1.0);          // q̇1
/// assert_eq!(j.a[0][2], 1.0);        // ∂q̇1/∂q̇1
/// # let _ = j.b;
/// ```
pub fn dynamics(arm: &Arm, x: &State, tau: Vec2) -> ([f64; 4], Jacobians) {
    let d = acceleration(arm, x, tau);
    ([x.qd[0], x.qd[1], d.qdd[0], d.qdd[1]], d.state_space())
}

/// One step of `integrator` over `dt` (s) under the torque `tau` (N·m) held over the step:
/// `x⁺ = Φ(x, τ)` and its exact Jacobians `∂x⁺/∂x`, `∂x⁺/∂τ`. `x⁺` is bit for bit what
/// [`Integrator::advance`] returns under a constant torque.
///
/// - Euler: `x⁺ = x + dt f`, `∂x⁺/∂x = I + dt A`, `∂x⁺/∂τ = dt B`.
/// - RK4: the chain rule through the four stages (module docs).
/// - Semi-implicit Euler: with the implicit rate `v` solving
///   `R = M(q)(v − q̇) − dt (τ − B v − τ_g(q) + ∂T/∂q(q, v)) = 0`,
///   `dv = −R_v⁻¹ (R_q dq + R_q̇ dq̇ + R_τ dτ)` (`R_q̇ = −M`, `R_τ = −dt I`), then
///   `q⁺ = q + dt v`, `p⁺ = M(q) v`, `q̇⁺ = M(q⁺)⁻¹ p⁺`.
///
/// Errors: [`Error::InvalidSetting`] for `dt ≤ 0` or non-finite, and for Dormand–Prince
/// (an adaptive step has no fixed stage structure to differentiate).
pub fn step(
    arm: &Arm,
    integrator: Integrator,
    x: &State,
    tau: Vec2,
    dt: f64,
) -> Result<(State, Jacobians)> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidSetting {
            name: "dt",
            value: dt,
            rule: "time step must be finite and > 0 (s)",
        });
    }
    match integrator {
        Integrator::Euler => Ok(euler_step(arm, x, tau, dt)),
        Integrator::Rk4 => Ok(rk4_step(arm, x, tau, dt)),
        Integrator::SemiImplicitEuler => Ok(semi_implicit_step(arm, x, tau, dt)),
        Integrator::DormandPrince45(_) => Err(Error::InvalidSetting {
            name: "integrator",
            value: f64::NAN,
            rule: "step derivatives exist for euler, semi_implicit_euler and rk4, not dopri45",
        }),
    }
}

const I4: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

fn euler_step(arm: &Arm, x: &State, tau: Vec2, dt: f64) -> (State, Jacobians) {
    let d = acceleration(arm, x, tau);
    let y = x.to_array();
    let k = [y[2], y[3], d.qdd[0], d.qdd[1]];
    let next: [f64; 4] = std::array::from_fn(|i| y[i] + dt * k[i]);
    let j = d.state_space();
    let a = std::array::from_fn(|r| std::array::from_fn(|c| I4[r][c] + dt * j.a[r][c]));
    let b = std::array::from_fn(|r| std::array::from_fn(|c| dt * j.b[r][c]));
    (State::from_array(next), Jacobians { a, b })
}

/// One RK4 stage: `k = f(x_s, τ)` and `∂k/∂x = A_s Sx`, `∂k/∂τ = A_s Su + B_s`, where
/// `Sx, Su` are the stage state's derivatives.
#[inline]
fn rk4_stage(
    arm: &Arm,
    y: &[f64; 4],
    tau: Vec2,
    sx: &Mat4,
    su: &Mat4x2,
) -> ([f64; 4], Mat4, Mat4x2) {
    let d = acceleration(arm, &State::from_array(*y), tau);
    let k = [y[2], y[3], d.qdd[0], d.qdd[1]];
    let kx = d.a_mul(sx);
    let mut ku = d.a_mul(su);
    for r in 0..2 {
        for c in 0..2 {
            ku[2 + r][c] += d.minv.0[r][c];
        }
    }
    (k, kx, ku)
}

/// `I + h Kx` and `h Ku`: the next stage state's derivatives.
#[inline]
fn stage_state(h: f64, kx: &Mat4, ku: &Mat4x2) -> (Mat4, Mat4x2) {
    (
        std::array::from_fn(|r| std::array::from_fn(|c| I4[r][c] + h * kx[r][c])),
        std::array::from_fn(|r| std::array::from_fn(|c| h * ku[r][c])),
    )
}

fn rk4_step(arm: &Arm, x: &State, tau: Vec2, dt: f64) -> (State, Jacobians) {
    let y = x.to_array();
    let h2 = 0.5 * dt;
    // The first stage's derivatives are A and B themselves (its state is x).
    let d1 = acceleration(arm, x, tau);
    let k1 = [y[2], y[3], d1.qdd[0], d1.qdd[1]];
    let Jacobians { a: k1x, b: k1u } = d1.state_space();
    let (sx, su) = stage_state(h2, &k1x, &k1u);
    let (k2, k2x, k2u) = rk4_stage(arm, &axpy(&y, h2, &k1), tau, &sx, &su);
    let (sx, su) = stage_state(h2, &k2x, &k2u);
    let (k3, k3x, k3u) = rk4_stage(arm, &axpy(&y, h2, &k2), tau, &sx, &su);
    let (sx, su) = stage_state(dt, &k3x, &k3u);
    let (k4, k4x, k4u) = rk4_stage(arm, &axpy(&y, dt, &k3), tau, &sx, &su);
    let w = dt / 6.0;
    // The same expression as `integrate::rk4`, so the value matches it bit for bit.
    let next: [f64; 4] =
        std::array::from_fn(|i| y[i] + w * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
    let a = std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            I4[r][c] + w * (k1x[r][c] + 2.0 * (k2x[r][c] + k3x[r][c]) + k4x[r][c])
        })
    });
    let b = std::array::from_fn(|r| {
        std::array::from_fn(|c| w * (k1u[r][c] + 2.0 * (k2u[r][c] + k3u[r][c]) + k4u[r][c]))
    });
    (State::from_array(next), Jacobians { a, b })
}

/// `x⁺ = Φ(x, τ)` alone, bit for bit [`Integrator::advance`] under the held torque `tau`
/// (N·m) over `dt` (s), for callers that step many times and need no derivatives (the
/// planner's rollouts): RK4 without the integrator's dispatch and checks, the others through
/// [`Integrator::advance`]. `dt` must be finite and > 0 (the caller has checked it).
#[inline]
pub(crate) fn advance_held(
    arm: &Arm,
    integrator: Integrator,
    x: &State,
    tau: Vec2,
    dt: f64,
) -> Result<State> {
    if let Integrator::Rk4 = integrator {
        if arm.coulomb_time() == 0.0 {
            let mut qdd = |_, s: &State| forward_dynamics_unchecked(arm, s.q, s.qd, tau);
            return Ok(rk4(&mut qdd, 0.0, x, dt));
        }
    }
    let mut hint = dt;
    integrator.advance(arm, |_, _| Ok(tau), 0.0, x, dt, &mut hint)
}

/// `(∂M/∂q2) v = −b s2 [2 v1 + v2, v1]`.
#[inline]
fn dm_dq2_mul(arm: &Arm, q2: f64, v: Vec2) -> Vec2 {
    let r = -arm.k.b * sin_cos(q2).0;
    [r * (2.0 * v[0] + v[1]), r * v[0]]
}

fn semi_implicit_step(arm: &Arm, x: &State, tau: Vec2, dt: f64) -> (State, Jacobians) {
    let next = semi_implicit_euler(arm, tau, x, dt);
    let k = &arm.k;
    // The step's implicit rate, v = Δq / dt (as `advance_accounted` recovers it).
    let v = [(next.q[0] - x.q[0]) / dt, (next.q[1] - x.q[1]) / dt];
    let m = mass_matrix(arm, x.q);
    let (s1, c1) = sin_cos(x.q[0]);
    let (s2, c2) = sin_cos(x.q[1]);
    let s12 = s1 * c2 + c1 * s2;
    let fr = friction_rate_derivative(arm, v);
    let hb = -k.b * s2; // ∂T/∂q2 = hb (v1² + v1 v2)
    let vv = v[0] * v[0] + v[0] * v[1];
    // R_v = M + dt B − dt ∂(∂T/∂q)/∂v.
    let rv = Mat2([
        [m.0[0][0] + dt * fr[0], m.0[0][1]],
        [
            m.0[1][0] - dt * hb * (2.0 * v[0] + v[1]),
            m.0[1][1] + dt * fr[1] - dt * hb * v[0],
        ],
    ]);
    let rv_inv = rv.inverse().unwrap_or(Mat2::ZERO);
    // R_q columns: (∂M/∂q_j)(v − q̇) + dt ∂τ_g/∂q_j − dt ∂(∂T/∂q)/∂q_j.
    let g12 = k.g2 * s12;
    let rq1 = [dt * (-k.g1 * s1 - g12), dt * -g12];
    let dm = dm_dq2_mul(arm, x.q[1], [v[0] - x.qd[0], v[1] - x.qd[1]]);
    let rq2 = [dm[0] - dt * g12, dm[1] - dt * g12 + dt * k.b * c2 * vv];
    // dv/dθ = −R_v⁻¹ R_θ; R_q̇ = −M and R_τ = −dt I.
    let neg = |r: Vec2| {
        let s = rv_inv.mul_vec(r);
        [-s[0], -s[1]]
    };
    let dv: [Vec2; 6] = [
        neg(rq1),
        neg(rq2),
        rv_inv.mul_vec([m.0[0][0], m.0[1][0]]),
        rv_inv.mul_vec([m.0[0][1], m.0[1][1]]),
        rv_inv.mul_vec([dt, 0.0]),
        rv_inv.mul_vec([0.0, dt]),
    ];
    let m_next_inv = mass_inverse(arm, next.q);
    let dmv = dm_dq2_mul(arm, x.q[1], v);
    let mut a = [[0.0; 4]; 4];
    let mut b = [[0.0; 2]; 4];
    for (j, dvj) in dv.iter().enumerate() {
        // dq⁺ = dq + dt dv
        let dq = [
            if j == 0 { 1.0 } else { 0.0 } + dt * dvj[0],
            if j == 1 { 1.0 } else { 0.0 } + dt * dvj[1],
        ];
        // dp⁺ = (∂M/∂q2) v dq2 + M dv;   dq̇⁺ = M(q⁺)⁻¹ (dp⁺ − (∂M/∂q2)(q⁺) q̇⁺ dq2⁺)
        let dq2_in = if j == 1 { 1.0 } else { 0.0 };
        let mdv = m.mul_vec(*dvj);
        let dmn = dm_dq2_mul(arm, next.q[1], next.qd);
        let rhs = [
            dmv[0] * dq2_in + mdv[0] - dmn[0] * dq[1],
            dmv[1] * dq2_in + mdv[1] - dmn[1] * dq[1],
        ];
        let dqd = m_next_inv.mul_vec(rhs);
        let col = [dq[0], dq[1], dqd[0], dqd[1]];
        for r in 0..4 {
            if j < 4 {
                a[r][j] = col[r];
            } else {
                b[r][j - 4] = col[r];
            }
        }
    }
    (next, Jacobians { a, b })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Arms with no friction, viscous friction, and viscous plus smoothed Coulomb friction.
    fn arms() -> Vec<Arm> {
        let base = [Arm::default(), Arm::spong_acrobot(), Arm::dfki_pendubot()];
        let mut out = Vec::new();
        for arm in base {
            let viscous = arm.clone().with_friction([0.1, 0.05]).unwrap();
            let coulomb = viscous.clone().with_coulomb([0.2, 0.1], 0.05).unwrap();
            out.extend([arm, viscous, coulomb]);
        }
        out
    }

    /// Pseudo-random states (a fixed linear congruential sequence), rates up to ±8 rad/s.
    fn states() -> impl Iterator<Item = (State, Vec2)> {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        (0..200).map(move |_| {
            let x = State::new([4.0 * next(), 4.0 * next()], [8.0 * next(), 8.0 * next()]);
            (x, [3.0 * next(), 3.0 * next()])
        })
    }

    /// The fused `q̈` is the forward dynamics' to the bit, friction of every kind included.
    #[test]
    fn fused_acceleration_is_the_forward_dynamics_bit_for_bit() {
        for arm in arms() {
            for (x, tau) in states() {
                let d = acceleration(&arm, &x, tau);
                let f = forward_dynamics_unchecked(&arm, x.q, x.qd, tau);
                assert_eq!(d.qdd.map(f64::to_bits), f.map(f64::to_bits), "{x:?}");
                let m = mass_matrix(&arm, x.q).inverse().unwrap();
                for (r, row) in d.minv.0.iter().enumerate() {
                    for (c, v) in row.iter().enumerate() {
                        assert!((v - m.0[r][c]).abs() <= 1e-12 * m.0[r][c].abs().max(1.0));
                    }
                }
            }
        }
    }

    /// The rollouts' value-only step is `Integrator::advance` to the bit, for every
    /// fixed-step integrator.
    #[test]
    fn held_step_is_the_integrators_step_bit_for_bit() {
        let integrators = [
            Integrator::Rk4,
            Integrator::Euler,
            Integrator::SemiImplicitEuler,
        ];
        for arm in arms() {
            for (x, tau) in states() {
                for integ in integrators {
                    let mut hint = 0.01;
                    let own = integ.advance(&arm, |_, _| Ok(tau), 0.0, &x, 0.01, &mut hint);
                    let held = advance_held(&arm, integ, &x, tau, 0.01).unwrap();
                    let bits = |s: State| s.to_array().map(f64::to_bits);
                    assert_eq!(bits(held), bits(own.unwrap()), "{integ:?} {x:?}");
                }
            }
        }
    }
}
