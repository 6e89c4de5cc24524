//! State-space form `s = (q, q̇)`, `ṡ = f(s, τ) = (q̇, M⁻¹(τ − C q̇ − τ_g − F(q̇)))`, its
//! linearisation and the equilibria under gravity.

use crate::arm::Arm;
use crate::dynamics::{forward_dynamics, friction_slope, mass_matrix};
use crate::error::Result;
use crate::linalg::Vec2;
use std::f64::consts::FRAC_PI_2;

/// The arm's state: joint angles `q` (rad, relative) and rates `qd` (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Joint angles `q` (rad).
    pub q: Vec2,
    /// Joint rates `q̇` (rad/s).
    pub qd: Vec2,
}

impl State {
    /// A state from angles and rates.
    pub const fn new(q: Vec2, qd: Vec2) -> State {
        State { q, qd }
    }
    /// `[q1, q2, q̇1, q̇2]`.
    pub fn to_array(&self) -> [f64; 4] {
        [self.q[0], self.q[1], self.qd[0], self.qd[1]]
    }
    /// From `[q1, q2, q̇1, q̇2]`.
    pub fn from_array(x: [f64; 4]) -> State {
        State {
            q: [x[0], x[1]],
            qd: [x[2], x[3]],
        }
    }
    /// Whether all four components are finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

/// `ṡ = f(s, τ) = [q̇1, q̇2, q̈1, q̈2]` at the state `s = x`, inputs checked ([`crate::Error::NonFinite`]).
pub fn state_derivative(arm: &Arm, x: &State, tau: Vec2) -> Result<[f64; 4]> {
    let qdd = forward_dynamics(arm, x.q, x.qd, tau)?;
    Ok([x.qd[0], x.qd[1], qdd[0], qdd[1]])
}

/// Linearisation of `ṡ = f(s, τ)` about `(s, τ)`: `δṡ ≈ A δs + Γ δτ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearization {
    /// `A = ∂f/∂s` (4×4, row-major; rows and columns ordered `q1, q2, q̇1, q̇2`).
    pub a: [[f64; 4]; 4],
    /// `Γ = ∂f/∂τ` (4×2): `[0; M⁻¹]`.
    pub b: [[f64; 2]; 4],
}

/// Analytic linearisation of the dynamics at `(s, τ)` (the state `s` passed as `x`).
///
/// Differentiating `M q̈ = τ − n(q, q̇)` with `n = C q̇ + τ_g + F(q̇)`:
/// `∂q̈/∂s_j = M⁻¹ (−(∂M/∂x_j) q̈ − ∂n/∂s_j)`, `∂q̈/∂τ = M⁻¹`. Only `q2` enters `M` and
/// `C`: `∂M/∂q2 = −b s2 [[2, 1], [1, 0]]` (the rotors add constants). The friction is
/// diagonal, `∂F_i/∂q̇_i` = [`friction_slope`]: at rest the smoothed Coulomb term acts as a
/// viscous one of `(2/π) c / v`, which is what an LQR design about an equilibrium sees.
pub fn linearize(arm: &Arm, x: &State, tau: Vec2) -> Result<Linearization> {
    let qdd = forward_dynamics(arm, x.q, x.qd, tau)?;
    let k = &arm.k;
    let fr = friction_slope(arm, x.qd);
    let [q1, q2] = x.q;
    let [w1, w2] = x.qd;
    let (s2, c2) = q2.sin_cos();
    let s1 = q1.sin();
    let s12 = (q1 + q2).sin();
    let h = k.b * s2;
    // ∂n/∂x_j, one column per state component.
    let dn_dq1 = [-k.g1 * s1 - k.g2 * s12, -k.g2 * s12];
    let dn_dq2 = [
        k.b * c2 * -(2.0 * w1 * w2 + w2 * w2) - k.g2 * s12,
        k.b * c2 * w1 * w1 - k.g2 * s12,
    ];
    let dn_dw1 = [-2.0 * h * w2 + fr[0], 2.0 * h * w1];
    let dn_dw2 = [-2.0 * h * (w1 + w2), fr[1]];
    // (∂M/∂q2) q̈.
    let dm_q2 = [-k.b * s2 * (2.0 * qdd[0] + qdd[1]), -k.b * s2 * qdd[0]];
    let m = mass_matrix(arm, x.q);
    let minv = m.inverse().unwrap_or(crate::linalg::Mat2::ZERO);
    let col = |r: Vec2| minv.mul_vec([-r[0], -r[1]]);
    let c_q1 = col(dn_dq1);
    let c_q2 = col([dm_q2[0] + dn_dq2[0], dm_q2[1] + dn_dq2[1]]);
    let c_w1 = col(dn_dw1);
    let c_w2 = col(dn_dw2);
    let mi = minv.0;
    Ok(Linearization {
        a: [
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [c_q1[0], c_q2[0], c_w1[0], c_w2[0]],
            [c_q1[1], c_q2[1], c_w1[1], c_w2[1]],
        ],
        b: [
            [0.0, 0.0],
            [0.0, 0.0],
            [mi[0][0], mi[0][1]],
            [mi[1][0], mi[1][1]],
        ],
    })
}

/// The four equilibria of the unforced arm under gravity (rad): `τ_g(q) = 0` needs
/// `cos q1 = 0` and `cos(q1 + q2) = 0` (when `G1, G2 ≠ 0`). In order: both links down
/// (the stable one), link 1 down and link 2 up, link 1 up and link 2 down, both up.
/// With `g = 0` or `lc2 = 0` every pose, or every `q2`, is an equilibrium as well.
pub fn gravity_equilibria() -> [Vec2; 4] {
    use std::f64::consts::PI;
    [
        [-FRAC_PI_2, 0.0],
        [-FRAC_PI_2, PI],
        [FRAC_PI_2, PI],
        [FRAC_PI_2, 0.0],
    ]
}
