//! Linear-quadratic regulators about an equilibrium, on the library's own linearisation
//! ([`crate::statespace::linearize`]).
//!
//! ```text
//! δẋ = A δx + B δτ                 x = (q1, q2, q̇1, q̇2), δx = x − x_eq (angles wrapped)
//! J  = ∫ δxᵀ Q δx + δτᵀ R δτ dt    Q ≥ 0 (4×4), R > 0 (2×2)
//! continuous (CARE):  Aᵀ S + S A − S B R⁻¹ Bᵀ S + Q = 0,      K = R⁻¹ Bᵀ S
//! discrete  (DARE):   Adᵀ S Ad − S − Adᵀ S Bd (R + Bdᵀ S Bd)⁻¹ Bdᵀ S Ad + Q = 0,
//!                     K = (R + Bdᵀ S Bd)⁻¹ Bdᵀ S Ad
//! law:                τ = τ_eq − K δx,  τ_eq = g(q_eq)
//! ```
//!
//! A passive joint (acrobot, pendubot) has its column of `B` set to zero; its row of `K` is
//! then exactly zero and its weight in `R` does not matter (it is set to 1).
//!
//! Solvers. CARE: the matrix sign function of the Hamiltonian
//! `H = [[A, −G], [−Q, −Aᵀ]]` (`G = B R⁻¹ Bᵀ`), Newton's iteration with determinant
//! scaling, gives a stabilising `S` from `(sign H + I) [I; S] = 0`; Newton–Kleinman steps then
//! refine it to working precision. DARE: the structure-preserving doubling algorithm, then
//! Hewer's (discrete Newton) steps. Every iteration runs to convergence within a bound and
//! reports failure; the answer is checked by its relative residual. Before solving, the pair
//! `(A, B)` is checked for stabilisability (a Kalman decomposition): a mode with `Re λ ≥ 0`
//! (or `|z| ≥ 1`) that no input reaches is [`Error::Unstabilizable`] with that mode.
//!
//! Everything is on fixed-size stack arrays (4×4, 6×6, 8×8, 16×16); nothing allocates. The
//! CARE is in `continuous`, the DARE and the zero-order hold in `discrete`, the checks before
//! either in `checks`; the matrix and eigenvalue code they share is in [`crate::linalg`].

// Index loops mirror the matrix formulas they compute; negated comparisons (`!(x < y)`) are
// deliberate, so that a NaN counts as a failure.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use crate::arm::Arm;
use crate::dynamics::gravity;
use crate::error::{Error, Result};
use crate::linalg::dense::{frobenius, sub, symmetrize};
use crate::linalg::Vec2;
use crate::statespace::{linearize, Linearization, State};

mod checks;
mod continuous;
mod discrete;

/// The angle wrap of the regulators' errors, `[−π, π]` (it lives in [`crate::angles`]).
pub use crate::angles::wrap;
pub use crate::linalg::{eigenvalues4, Complex};
pub use continuous::{care, care_residual};
pub use discrete::{dare, dare_residual, discretize_zoh};

/// A 4×4 matrix, row-major, rows and columns ordered `q1, q2, q̇1, q̇2`.
pub type Mat4 = [[f64; 4]; 4];
/// An input matrix `B` (4×2): one column per joint torque.
pub type Mat4x2 = [[f64; 2]; 4];
/// A gain `K` (2×4): one row per joint torque (a passive joint's row is zero).
pub type Mat2x4 = [[f64; 4]; 2];

/// The relative residual an accepted Riccati solution must meet. Weights in the usual range
/// (say 1e-2 to 1e2) reach 1e-10 or better; weights spread over many decades make the
/// equation ill-conditioned, and a solution that misses this is an error, never a gain.
pub const RESIDUAL_TOLERANCE: f64 = 1e-8;
/// The most iterations any solver here takes before it reports failure.
pub const MAX_ITERATIONS: usize = 200;

/// A solved Riccati equation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Riccati {
    /// The stabilising solution `S` (symmetric, positive semi-definite).
    pub s: Mat4,
    /// The optimal gain `K` (2×4).
    pub k: Mat2x4,
    /// Relative residual `‖Res(S)‖_F / (sum of the norms of its terms)`.
    pub residual: f64,
    /// Iterations taken (sign function or doubling, plus Newton refinement).
    pub iterations: usize,
    /// Eigenvalues of the closed loop `A − B K` (continuous, all `Re λ < 0`) or `Ad − Bd K`
    /// (discrete, all `|z| < 1`), as the solver checked them.
    pub closed_loop_eigenvalues: [Complex; 4],
}

/// LQR weights: `Q = diag(q)` on `(q1, q2, q̇1, q̇2)` (units 1/rad², 1/(rad/s)²), `R = diag(r)`
/// on the joint torques (1/(N·m)²). A passive joint's `r` is ignored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// Diagonal state weights `[q1, q2, q̇1, q̇2]`, each `≥ 0`.
    pub q: [f64; 4],
    /// Torque weights per joint, each `> 0` at an actuated joint.
    pub r: Vec2,
}

impl Default for Weights {
    /// Drake's acrobot example (`spong_controller.h`): `Q = diag(10, 10, 1, 1)`, `R = 1`.
    fn default() -> Self {
        Weights {
            q: [10.0, 10.0, 1.0, 1.0],
            r: [1.0, 1.0],
        }
    }
}

impl Weights {
    /// Weights for `arm` from `q` and the torque weights as a user gives them: one value for
    /// every actuated joint, or one per actuated joint in joint order (a passive joint's entry
    /// is set to 1 and not used).
    ///
    /// Errors: [`Error::InvalidSetting`] when `r` has neither 1 entry nor one per actuated joint.
    pub fn for_arm(arm: &Arm, q: [f64; 4], r: &[f64]) -> Result<Weights> {
        let act = arm.actuated();
        let n = arm.actuated_count();
        let mut out = [1.0, 1.0];
        match r.len() {
            1 => {
                for i in 0..2 {
                    if act[i] {
                        out[i] = r[0];
                    }
                }
            }
            len if len == n => {
                let mut given = r.iter();
                for i in 0..2 {
                    if act[i] {
                        out[i] = given.next().copied().unwrap_or(1.0);
                    }
                }
            }
            len => {
                return Err(Error::InvalidSetting {
                    name: "number of r weights",
                    value: len as f64,
                    rule: "must be 1 (for all actuated joints) or one per actuated joint",
                })
            }
        }
        Ok(Weights { q, r: out })
    }
}

/// An LQR designed about an equilibrium.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrDesign {
    /// The equilibrium `q_eq` (rad); `q̇_eq = 0`.
    pub equilibrium: Vec2,
    /// The torque that holds it, `τ_eq = g(q_eq)` (N·m); zero at a passive joint.
    pub tau_eq: Vec2,
    /// Which joints the gain drives.
    pub actuated: [bool; 2],
    /// The linearisation's `A` (continuous time).
    pub a: Mat4,
    /// Its `B`, with a passive joint's column zero.
    pub b: Mat4x2,
    /// The Riccati solution and gain (`K` in N·m per rad or per rad/s).
    pub riccati: Riccati,
    /// The control period for a discrete-time design (s), or `None` for continuous time.
    pub dt: Option<f64>,
    /// Eigenvalues of the closed loop: `A − B K` (continuous, all `Re λ < 0`) or
    /// `Ad − Bd K` (discrete, all `|z| < 1`), sorted by real part then imaginary part.
    pub closed_loop_eigenvalues: [Complex; 4],
}

impl LqrDesign {
    /// The gain `K` (2×4).
    pub fn k(&self) -> &Mat2x4 {
        &self.riccati.k
    }
    /// The cost-to-go matrix `S`.
    pub fn s(&self) -> &Mat4 {
        &self.riccati.s
    }
    /// `δx = x − x_eq` with both angle errors wrapped into `[−π, π]`.
    #[inline]
    pub fn error(&self, x: &State) -> [f64; 4] {
        [
            wrap(x.q[0] - self.equilibrium[0]),
            wrap(x.q[1] - self.equilibrium[1]),
            x.qd[0],
            x.qd[1],
        ]
    }
    /// Cost-to-go `δxᵀ S δx` of a state (angles wrapped).
    #[inline]
    pub fn cost(&self, x: &State) -> f64 {
        let e = self.error(x);
        let s = &self.riccati.s;
        let mut c = 0.0;
        for i in 0..4 {
            let mut row = 0.0;
            for j in 0..4 {
                row += s[i][j] * e[j];
            }
            c += e[i] * row;
        }
        c
    }
    /// The law `τ = τ_eq − K δx` (N·m), before saturation.
    #[inline]
    pub fn torque(&self, x: &State) -> Vec2 {
        let e = self.error(x);
        let k = &self.riccati.k;
        let mut tau = self.tau_eq;
        for (t, row) in tau.iter_mut().zip(k) {
            *t -= row[0] * e[0] + row[1] * e[1] + row[2] * e[2] + row[3] * e[3];
        }
        tau
    }
}

/// The upright pose `q = (π/2, 0)` (rad), the usual balancing equilibrium.
pub const UPRIGHT: Vec2 = [std::f64::consts::FRAC_PI_2, 0.0];

/// Design an LQR for `arm` about the equilibrium `q = at`, `q̇ = 0`: continuous-time with
/// `dt = None`, otherwise discrete-time for a controller sampled every `dt` seconds with a
/// zero-order hold (`Ad = e^{A dt}`, `Bd = ∫₀^dt e^{A s} ds B`).
///
/// Errors: [`Error::InvalidSetting`] for bad weights, `dt`, or a pose a passive joint cannot
/// hold (its gravity torque is not zero there); [`Error::Unstabilizable`] when a mode with
/// `Re λ ≥ 0` cannot be reached by the motors (e.g. a passive joint without gravity);
/// [`Error::Riccati`] when a solver does not converge or its answer fails the residual check.
///
/// ```
/// use elbow::lqr::{design, Weights, UPRIGHT};
/// let acrobot = elbow::Arm::spong_acrobot().with_actuated([false, true])?;
/// let lqr = design(&acrobot, UPRIGHT, &Weights::default(), None)?;
/// assert!(lqr.closed_loop_eigenvalues.iter().all(|l| l[0] < 0.0));
/// assert_eq!(lqr.k()[0], [0.0; 4]); // the passive shoulder gets no gain
/// # Ok::<(), elbow::Error>(())
/// ```
pub fn design(arm: &Arm, at: Vec2, weights: &Weights, dt: Option<f64>) -> Result<LqrDesign> {
    crate::error::check_finite("equilibrium", at)?;
    let act = arm.actuated();
    check_design_settings(weights, act, dt)?;
    let tau_eq = holding_torque(arm, at, act)?;
    let lin = linearize(arm, &State::new(at, [0.0, 0.0]), tau_eq)?;
    let (a, b, q, r) = weighted_problem(&lin, weights, act);
    let riccati = match dt {
        None => care(&a, &b, &q, &r)?,
        Some(dt) => {
            let (ad, bd) = discretize_zoh(&a, &b, dt)?;
            dare(&ad, &bd, &q, &r)?
        }
    };
    let mut eig = riccati.closed_loop_eigenvalues;
    eig.sort_by(|x, y| x[0].total_cmp(&y[0]).then(x[1].total_cmp(&y[1])));
    Ok(LqrDesign {
        equilibrium: at,
        tau_eq,
        actuated: act,
        a,
        b,
        riccati,
        dt,
        closed_loop_eigenvalues: eig,
    })
}

/// [`design`]'s checks of the weights (`q ≥ 0`, `r > 0` at an actuated joint, all finite) and
/// of the control period (`dt > 0`, finite).
fn check_design_settings(weights: &Weights, act: [bool; 2], dt: Option<f64>) -> Result<()> {
    for (i, q) in weights.q.iter().enumerate() {
        if !(q.is_finite() && *q >= 0.0) {
            return Err(Error::InvalidSetting {
                name: ["q[0]", "q[1]", "q[2]", "q[3]"][i],
                value: *q,
                rule: "state weights must be finite and >= 0",
            });
        }
    }
    for i in 0..2 {
        let r = weights.r[i];
        if act[i] && !(r.is_finite() && r > 0.0) {
            return Err(Error::InvalidSetting {
                name: ["r[0]", "r[1]"][i],
                value: r,
                rule: "torque weights must be finite and > 0",
            });
        }
    }
    if let Some(dt) = dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::InvalidSetting {
                name: "dt",
                value: dt,
                rule: "the control period must be finite and > 0 (s)",
            });
        }
    }
    Ok(())
}

/// The torque that holds the pose `at`, `τ_eq = g(at)` (N·m), zero at a passive joint, which
/// must need none (else the pose is no equilibrium of the arm).
fn holding_torque(arm: &Arm, at: Vec2, act: [bool; 2]) -> Result<Vec2> {
    let g = gravity(arm, at);
    let scale = arm.k.g1.abs() + arm.k.g2.abs();
    let mut tau_eq = g;
    for i in 0..2 {
        if !act[i] {
            // 1e-6 of the gravity scale: a pose typed to 7 or 8 digits on the curve counts (the
            // LQR then holds it with a residual torque of that size left to the feedback).
            if g[i].abs() > 1e-6 * scale {
                return Err(Error::InvalidSetting {
                    name: if i == 0 {
                        "passive shoulder's gravity torque at the requested pose (N m)"
                    } else {
                        "passive elbow's gravity torque at the requested pose (N m)"
                    },
                    value: g[i],
                    rule: if i == 0 {
                        "is not zero, so the pose is not an equilibrium of this arm; \
                         an acrobot rests where its centre of mass is straight above or below the shoulder, \
                         G1 cos q1 + G2 cos(q1 + q2) = 0, e.g. upright"
                    } else {
                        "is not zero, so the pose is not an equilibrium of this arm; \
                         a pendubot rests where link 2 is vertical, cos(q1 + q2) = 0, e.g. upright"
                    },
                });
            }
            tau_eq[i] = 0.0;
        }
    }
    Ok(tau_eq)
}

/// The problem the Riccati solver is given: `A`, `B` with a passive joint's column zeroed,
/// `Q = diag(q)` and `R = diag(r)` (a passive joint's weight 1).
fn weighted_problem(
    lin: &Linearization,
    weights: &Weights,
    act: [bool; 2],
) -> (Mat4, Mat4x2, Mat4, [[f64; 2]; 2]) {
    let a = lin.a;
    let mut b = lin.b;
    let mut r = [[0.0; 2]; 2];
    for i in 0..2 {
        if act[i] {
            r[i][i] = weights.r[i];
        } else {
            r[i][i] = 1.0;
            for row in b.iter_mut() {
                row[i] = 0.0;
            }
        }
    }
    let mut q = [[0.0; 4]; 4];
    for i in 0..4 {
        q[i][i] = weights.q[i];
    }
    (a, b, q, r)
}

/// Newton steps `S ← step(S)` (symmetrised) while the residual falls, until the relative
/// change is at round-off; the best `S` and its residual.
fn refine(
    mut s: Mat4,
    iterations: &mut usize,
    residual: impl Fn(&Mat4) -> f64,
    step: impl Fn(&Mat4) -> Option<Mat4>,
) -> (Mat4, f64) {
    let mut res = residual(&s);
    for _ in 0..MAX_ITERATIONS {
        let Some(next) = step(&s) else { break };
        let next = symmetrize(&next);
        let r_next = residual(&next);
        *iterations += 1;
        if !(r_next < res) {
            break;
        }
        let moved = frobenius(&sub(&next, &s)) / frobenius(&next).max(f64::MIN_POSITIVE);
        s = next;
        res = r_next;
        if moved <= 1e-15 {
            break;
        }
    }
    (s, res)
}

/// An [`Error::Riccati`] for `equation` (`"continuous"` or `"discrete"`).
fn riccati_error(equation: &'static str, reason: &str, iterations: usize, residual: f64) -> Error {
    Error::Riccati {
        equation,
        reason: reason.to_string(),
        iterations,
        residual,
    }
}
