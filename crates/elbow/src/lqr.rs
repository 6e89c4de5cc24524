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
//! Everything is on fixed-size stack arrays (4×4, 6×6, 8×8, 16×16); nothing allocates.

// Index loops mirror the matrix formulas they compute; negated comparisons (`!(x < y)`) are
// deliberate, so that a NaN counts as a failure.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use crate::arm::Arm;
use crate::dynamics::gravity;
use crate::error::{Error, Result};
use crate::linalg::Vec2;
use crate::statespace::{linearize, State};
use std::f64::consts::{PI, TAU};

/// A 4×4 matrix, row-major, rows and columns ordered `q1, q2, q̇1, q̇2`.
pub type Mat4 = [[f64; 4]; 4];
/// An input matrix `B` (4×2): one column per joint torque.
pub type Mat4x2 = [[f64; 2]; 4];
/// A gain `K` (2×4): one row per joint torque (a passive joint's row is zero).
pub type Mat2x4 = [[f64; 4]; 2];
/// A complex number `[re, im]` (an eigenvalue).
pub type Complex = [f64; 2];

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

/// An angle wrapped into `[−π, π]` (rad): `a − 2π round(a / 2π)` (a rounding, not a division
/// remainder: this runs in every controller call).
#[inline]
pub fn wrap(a: f64) -> f64 {
    a - TAU * (a * (1.0 / TAU)).round()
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
    // The torque that holds the pose; a passive joint must need none.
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
    let lin = linearize(arm, &State::new(at, [0.0, 0.0]), tau_eq)?;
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

// ---------------------------------------------------------------------------------------
// The continuous-time algebraic Riccati equation.

/// Solve the CARE `Aᵀ S + S A − S B R⁻¹ Bᵀ S + Q = 0` for its stabilising solution, and
/// `K = R⁻¹ Bᵀ S`. `Q` symmetric positive semi-definite, `R` symmetric positive definite.
///
/// Method: sign function of the Hamiltonian with determinant scaling (converged to a relative
/// step below 1e-12), then Newton–Kleinman steps while the residual falls.
///
/// Errors: [`Error::InvalidSetting`] for a non-finite input, an `R` that is not positive
/// definite or a `Q` that is not symmetric; [`Error::Unstabilizable`] with the mode no input
/// reaches; [`Error::Riccati`] when an iteration does not converge within
/// [`MAX_ITERATIONS`] or the relative residual exceeds [`RESIDUAL_TOLERANCE`], or when the
/// closed loop `A − B K` is not stable.
pub fn care(a: &Mat4, b: &Mat4x2, q: &Mat4, r: &[[f64; 2]; 2]) -> Result<Riccati> {
    let rinv = check_inputs(a, b, q, r)?;
    check_stabilizable(a, b, false)?;
    let g = mul(&mul(b, &rinv), &transpose(b));
    // Hamiltonian H = [[A, −G], [−Q, −Aᵀ]].
    let mut z = [[0.0; 8]; 8];
    for i in 0..4 {
        for j in 0..4 {
            z[i][j] = a[i][j];
            z[i][j + 4] = -g[i][j];
            z[i + 4][j] = -q[i][j];
            z[i + 4][j + 4] = -a[j][i];
        }
    }
    let mut iterations = 0;
    let mut converged = false;
    let mut last_step = f64::INFINITY;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let Some((zi, det)) = inverse(&z) else {
            return Err(riccati_error(
                "continuous",
                "the Hamiltonian has eigenvalues on the imaginary axis (singular in the sign iteration); \
                 give positive state weights",
                iterations,
                f64::NAN,
            ));
        };
        // Determinant scaling c = |det Z|^(1/8) makes the iteration converge in a few steps.
        let c = det.abs().powf(1.0 / 8.0);
        let c = if c.is_finite() && c > 0.0 { c } else { 1.0 };
        let mut step = 0.0;
        let mut size = 0.0;
        for i in 0..8 {
            for j in 0..8 {
                let new = 0.5 * (z[i][j] / c + c * zi[i][j]);
                step += (new - z[i][j]).abs();
                size += new.abs();
                z[i][j] = new;
            }
        }
        // Quadratic convergence ends at round-off: stop there, or when the steps stop
        // shrinking once they are already small.
        if step <= 1e-12 * size || (step <= 1e-8 * size && step >= last_step) {
            converged = true;
            break;
        }
        last_step = step;
    }
    if !converged {
        return Err(riccati_error(
            "continuous",
            "the sign iteration did not converge",
            iterations,
            f64::NAN,
        ));
    }
    // The stable invariant subspace [I; S] satisfies (W + I)[I; S] = 0:
    // [W12; W22 + I] S = −[W11 + I; W21], solved in the least-squares sense.
    let mut lhs = [[0.0; 4]; 8];
    let mut rhs = [[0.0; 4]; 8];
    for i in 0..4 {
        for j in 0..4 {
            let id = if i == j { 1.0 } else { 0.0 };
            lhs[i][j] = z[i][j + 4];
            lhs[i + 4][j] = z[i + 4][j + 4] + id;
            rhs[i][j] = -(z[i][j] + id);
            rhs[i + 4][j] = -z[i + 4][j];
        }
    }
    let lt = transpose(&lhs);
    let Some(s0) = solve(&mul(&lt, &lhs), &mul(&lt, &rhs)) else {
        return Err(riccati_error(
            "continuous",
            "the stable invariant subspace has no graph form [I; S]",
            iterations,
            f64::NAN,
        ));
    };
    // Newton–Kleinman: (A − G S)ᵀ S' + S' (A − G S) = −(Q + S G S).
    let (s, res) = refine(
        symmetrize(&s0),
        &mut iterations,
        |s| care_residual(a, &g, q, s),
        |s| lyapunov(&sub(a, &mul(&g, s)), &add(q, &mul(&mul(s, &g), s))),
    );
    if !(res <= RESIDUAL_TOLERANCE) {
        return Err(riccati_error(
            "continuous",
            "the solution fails the residual check",
            iterations,
            res,
        ));
    }
    let k = mul(&mul(&rinv, &transpose(b)), &s);
    let eig = eigenvalues4(&sub(a, &mul(b, &k)));
    if let Some(l) = eig.iter().find(|l| !(l[0] < 0.0)) {
        return Err(riccati_error(
            "continuous",
            &format!(
                "the closed loop A - B K is not stable (eigenvalue {} + {}i)",
                l[0], l[1]
            ),
            iterations,
            res,
        ));
    }
    Ok(Riccati {
        s,
        k,
        residual: res,
        iterations,
        closed_loop_eigenvalues: eig,
    })
}

/// Relative residual of the CARE: `‖Aᵀ S + S A − S G S + Q‖_F` over the sum of the terms' norms.
pub fn care_residual(a: &Mat4, g: &Mat4, q: &Mat4, s: &Mat4) -> f64 {
    let ats = mul(&transpose(a), s);
    let sa = mul(s, a);
    let sgs = mul(&mul(s, g), s);
    let res = add(&sub(&add(&ats, &sa), &sgs), q);
    let scale = frobenius(&ats) + frobenius(&sa) + frobenius(&sgs) + frobenius(q);
    frobenius(&res) / scale.max(f64::MIN_POSITIVE)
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

/// Solve the Lyapunov equation `Acᵀ X + X Ac = −W` (16 unknowns, Gaussian elimination).
fn lyapunov(ac: &Mat4, w: &Mat4) -> Option<Mat4> {
    let mut l = [[0.0; 16]; 16];
    let mut rhs = [[0.0; 1]; 16];
    for i in 0..4 {
        for j in 0..4 {
            let row = 4 * i + j;
            for k in 0..4 {
                // (Acᵀ X)_ij = Σ_k Ac_ki X_kj;  (X Ac)_ij = Σ_k X_ik Ac_kj.
                l[row][4 * k + j] += ac[k][i];
                l[row][4 * i + k] += ac[k][j];
            }
            rhs[row][0] = -w[i][j];
        }
    }
    unvec(&solve(&l, &rhs)?)
}

// ---------------------------------------------------------------------------------------
// The discrete-time algebraic Riccati equation.

/// Solve the DARE `Aᵀ S A − S − Aᵀ S B (R + Bᵀ S B)⁻¹ Bᵀ S A + Q = 0` for its stabilising
/// solution, and `K = (R + Bᵀ S B)⁻¹ Bᵀ S A`.
///
/// Method: structure-preserving doubling (`A ← A (I + G H)⁻¹ A`,
/// `G ← G + A (I + G H)⁻¹ G Aᵀ`, `H ← H + Aᵀ H (I + G H)⁻¹ A`, `H → S`), converged to a
/// relative step below 1e-13, then Hewer's Newton steps while the residual falls.
///
/// Errors: as [`care`], with `|z| ≥ 1` in place of `Re λ ≥ 0`.
pub fn dare(a: &Mat4, b: &Mat4x2, q: &Mat4, r: &[[f64; 2]; 2]) -> Result<Riccati> {
    let rinv = check_inputs(a, b, q, r)?;
    check_stabilizable(a, b, true)?;
    let mut ak = *a;
    let mut gk = mul(&mul(b, &rinv), &transpose(b));
    let mut hk = *q;
    let mut iterations = 0;
    let mut converged = false;
    let mut last_step = f64::INFINITY;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let w = add(&eye(), &mul(&gk, &hk));
        let Some((wi, _)) = inverse(&w) else {
            return Err(riccati_error(
                "discrete",
                "I + G H became singular in the doubling iteration",
                iterations,
                f64::NAN,
            ));
        };
        let awi = mul(&ak, &wi);
        let a1 = mul(&awi, &ak);
        let g1 = add(&gk, &mul(&mul(&awi, &gk), &transpose(&ak)));
        let h1 = add(&hk, &mul(&mul(&mul(&transpose(&ak), &hk), &wi), &ak));
        let step = frobenius(&sub(&h1, &hk));
        let size = frobenius(&h1);
        ak = a1;
        gk = symmetrize(&g1);
        hk = symmetrize(&h1);
        if !size.is_finite() {
            break;
        }
        if step <= 1e-13 * size || (step <= 1e-8 * size && step >= last_step) {
            converged = true;
            break;
        }
        last_step = step;
    }
    if !converged {
        return Err(riccati_error(
            "discrete",
            "the doubling iteration did not converge",
            iterations,
            f64::NAN,
        ));
    }
    // Hewer: K from S, then S' = Acᵀ S' Ac + Q + Kᵀ R K.
    let (s, res) = refine(
        hk,
        &mut iterations,
        |s| dare_residual(a, b, q, r, s),
        |s| {
            let k = dare_gain(a, b, r, s)?;
            let ac = sub(a, &mul(b, &k));
            stein(&ac, &add(q, &mul(&mul(&transpose(&k), r), &k)))
        },
    );
    if !(res <= RESIDUAL_TOLERANCE) {
        return Err(riccati_error(
            "discrete",
            "the solution fails the residual check",
            iterations,
            res,
        ));
    }
    let Some(k) = dare_gain(a, b, r, &s) else {
        return Err(riccati_error(
            "discrete",
            "R + B' S B is singular",
            iterations,
            res,
        ));
    };
    let (zs, stable) = discrete_eigenvalues(&sub(a, &mul(b, &k)));
    if !stable {
        // The one furthest out (its |z| may round to 1 even when it is outside).
        let l = zs
            .iter()
            .max_by(|x, y| x[0].hypot(x[1]).total_cmp(&y[0].hypot(y[1])))
            .unwrap_or(&zs[0]);
        return Err(riccati_error(
            "discrete",
            &format!(
                "the closed loop Ad - Bd K is not stable (eigenvalue {} + {}i)",
                l[0], l[1]
            ),
            iterations,
            res,
        ));
    }
    Ok(Riccati {
        s,
        k,
        residual: res,
        iterations,
        closed_loop_eigenvalues: zs,
    })
}

/// `K = (R + Bᵀ S B)⁻¹ Bᵀ S A`.
fn dare_gain(a: &Mat4, b: &Mat4x2, r: &[[f64; 2]; 2], s: &Mat4) -> Option<Mat2x4> {
    let bts = mul(&transpose(b), s);
    let m = add(r, &mul(&bts, b));
    solve(&m, &mul(&bts, a))
}

/// Relative residual of the DARE: `‖Aᵀ S A − S − Aᵀ S B (R + Bᵀ S B)⁻¹ Bᵀ S A + Q‖_F` over
/// the sum of the terms' norms.
pub fn dare_residual(a: &Mat4, b: &Mat4x2, q: &Mat4, r: &[[f64; 2]; 2], s: &Mat4) -> f64 {
    let atsa = mul(&mul(&transpose(a), s), a);
    let Some(k) = dare_gain(a, b, r, s) else {
        return f64::INFINITY;
    };
    let corr = mul(&mul(&mul(&transpose(a), s), b), &k);
    let res = add(&sub(&sub(&atsa, s), &corr), q);
    let scale = frobenius(&atsa) + frobenius(s) + frobenius(&corr) + frobenius(q);
    frobenius(&res) / scale.max(f64::MIN_POSITIVE)
}

/// The 4×4 matrix of a row-major 16-vector.
fn unvec(x: &[[f64; 1]; 16]) -> Option<Mat4> {
    Some(std::array::from_fn(|i| {
        std::array::from_fn(|j| x[4 * i + j][0])
    }))
}

/// Solve the Stein equation `X − Acᵀ X Ac = W`.
fn stein(ac: &Mat4, w: &Mat4) -> Option<Mat4> {
    let mut l = [[0.0; 16]; 16];
    let mut rhs = [[0.0; 1]; 16];
    for i in 0..4 {
        for j in 0..4 {
            let row = 4 * i + j;
            l[row][row] += 1.0;
            // (Acᵀ X Ac)_ij = Σ_kl Ac_ki X_kl Ac_lj.
            for k in 0..4 {
                for m in 0..4 {
                    l[row][4 * k + m] -= ac[k][i] * ac[m][j];
                }
            }
            rhs[row][0] = w[i][j];
        }
    }
    unvec(&solve(&l, &rhs)?)
}

/// Zero-order-hold discretisation over `dt` (s): `[[Ad, Bd], [0, I]] = exp([[A, B], [0, 0]] dt)`
/// (scaling and squaring, Taylor series summed to convergence).
///
/// Errors: [`Error::InvalidSetting`] for a non-finite or non-positive `dt`, or a non-finite result.
pub fn discretize_zoh(a: &Mat4, b: &Mat4x2, dt: f64) -> Result<(Mat4, Mat4x2)> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidSetting {
            name: "dt",
            value: dt,
            rule: "must be finite and > 0 (s)",
        });
    }
    let mut m = [[0.0; 6]; 6];
    for i in 0..4 {
        for j in 0..4 {
            m[i][j] = a[i][j] * dt;
        }
        m[i][4] = b[i][0] * dt;
        m[i][5] = b[i][1] * dt;
    }
    let e = expm(&m).ok_or(Error::InvalidSetting {
        name: "dt",
        value: dt,
        rule: "gives a non-finite matrix exponential; use a smaller control period",
    })?;
    let mut ad = [[0.0; 4]; 4];
    let mut bd = [[0.0; 2]; 4];
    for i in 0..4 {
        ad[i].copy_from_slice(&e[i][..4]);
        bd[i] = [e[i][4], e[i][5]];
    }
    Ok((ad, bd))
}

fn expm<const N: usize>(m: &[[f64; N]; N]) -> Option<[[f64; N]; N]> {
    let norm = norm1(m);
    if !norm.is_finite() {
        return None;
    }
    // Scale by 2^-s so that ‖M‖₁ ≤ 1/2; the Taylor series then converges fast.
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    if s > 1000 {
        return None;
    }
    let ms = scale(m, 0.5f64.powi(s));
    let mut sum = eye::<N>();
    let mut term = eye::<N>();
    for k in 1..=60 {
        term = scale(&mul(&term, &ms), 1.0 / k as f64);
        sum = add(&sum, &term);
        if norm1(&term) <= f64::EPSILON * 1e-2 * norm1(&sum) {
            break;
        }
    }
    for _ in 0..s {
        sum = mul(&sum, &sum);
    }
    sum.iter().flatten().all(|v| v.is_finite()).then_some(sum)
}

// ---------------------------------------------------------------------------------------
// Input checks and stabilisability.

fn check_inputs(a: &Mat4, b: &Mat4x2, q: &Mat4, r: &[[f64; 2]; 2]) -> Result<[[f64; 2]; 2]> {
    let finite = a.iter().flatten().all(|v| v.is_finite())
        && b.iter().flatten().all(|v| v.is_finite())
        && q.iter().flatten().all(|v| v.is_finite())
        && r.iter().flatten().all(|v| v.is_finite());
    if !finite {
        return Err(Error::InvalidSetting {
            name: "riccati",
            value: f64::NAN,
            rule: "A, B, Q and R must be finite",
        });
    }
    for i in 0..4 {
        for j in 0..i {
            if (q[i][j] - q[j][i]).abs() > 1e-12 * (q[i][j].abs() + q[j][i].abs()) {
                return Err(Error::InvalidSetting {
                    name: "Q",
                    value: q[i][j] - q[j][i],
                    rule: "must be symmetric",
                });
            }
        }
    }
    let det = r[0][0] * r[1][1] - r[0][1] * r[1][0];
    if !(r[0][0] > 0.0 && det > 0.0) || (r[0][1] - r[1][0]).abs() > 1e-12 * r[0][1].abs() {
        return Err(Error::InvalidSetting {
            name: "R",
            value: det,
            rule: "must be symmetric positive definite",
        });
    }
    Ok([
        [r[1][1] / det, -r[0][1] / det],
        [-r[1][0] / det, r[0][0] / det],
    ])
}

/// Kalman decomposition: the controllable subspace is the range of `C = [B, AB, A²B, A³B]`
/// (with `A − I` for a discrete system; columns normalised; rank by the eigenvalues of `C Cᵀ` above 1e-12 of the largest, i.e.
/// singular values above 1e-6 of the largest). On its orthogonal complement `U`, `Uᵀ A U`
/// holds the modes no input reaches; any with `Re λ ≥ 0` (`|z| ≥ 1` for a discrete system)
/// is an error naming it.
fn check_stabilizable(a: &Mat4, b: &Mat4x2, discrete: bool) -> Result<()> {
    // A discrete system sampled fast has Ad ≈ I, which makes [Bd, Ad Bd, …] nearly
    // collinear; Ad − I spans the same Krylov subspaces and keeps them apart.
    let mut f = *a;
    if discrete {
        for (i, row) in f.iter_mut().enumerate() {
            row[i] -= 1.0;
        }
    }
    let mut c = [[0.0; 8]; 4];
    let mut blk = *b;
    for k in 0..4 {
        for j in 0..2 {
            let norm = (0..4).map(|i| blk[i][j] * blk[i][j]).sum::<f64>().sqrt();
            for i in 0..4 {
                c[i][2 * k + j] = if norm > 0.0 { blk[i][j] / norm } else { 0.0 };
            }
        }
        blk = mul(&f, &blk);
    }
    let w = mul(&c, &transpose(&c));
    let (vals, vecs) = symmetric_eigen(&w);
    let top = vals.iter().cloned().fold(0.0, f64::max);
    let mut basis = [[0.0; 4]; 4]; // columns: the uncontrollable directions
    let mut d = 0;
    for (i, v) in vals.iter().enumerate() {
        if *v <= 1e-12 * top {
            for row in 0..4 {
                basis[row][d] = vecs[row][i];
            }
            d += 1;
        }
    }
    if d == 0 {
        return Ok(());
    }
    // Uᵀ A U, in the top-left d×d block.
    let au = mul(&transpose(&basis), &mul(a, &basis));
    let mut block = [[0.0; 4]; 4];
    for i in 0..d {
        block[i][..d].copy_from_slice(&au[i][..d]);
    }
    let modes = eigenvalues(&block, d);
    for l in modes.iter().take(d) {
        let bad = if discrete {
            l[0].hypot(l[1]) >= 1.0 - 1e-9
        } else {
            l[0] >= -1e-9
        };
        if bad {
            // A mode at the origin comes out of the eigen-solver as ±1e-15: report it as 0
            // (it is within the tolerance that made it count), not as a "negative" mode.
            let snap = |x: f64| if x.abs() < 1e-9 { 0.0 } else { x };
            return Err(Error::Unstabilizable {
                mode: [snap(l[0]), snap(l[1])],
                controllable_rank: 4 - d,
                discrete,
            });
        }
    }
    Ok(())
}

fn riccati_error(equation: &'static str, reason: &str, iterations: usize, residual: f64) -> Error {
    Error::Riccati {
        equation,
        reason: reason.to_string(),
        iterations,
        residual,
    }
}

// ---------------------------------------------------------------------------------------
// Small dense linear algebra on stack arrays.

fn mul<const R: usize, const K: usize, const C: usize>(
    a: &[[f64; K]; R],
    b: &[[f64; C]; K],
) -> [[f64; C]; R] {
    let mut out = [[0.0; C]; R];
    for i in 0..R {
        for k in 0..K {
            let aik = a[i][k];
            for j in 0..C {
                out[i][j] += aik * b[k][j];
            }
        }
    }
    out
}

fn transpose<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> [[f64; R]; C] {
    let mut out = [[0.0; R]; C];
    for i in 0..R {
        for j in 0..C {
            out[j][i] = a[i][j];
        }
    }
    out
}

fn add<const R: usize, const C: usize>(a: &[[f64; C]; R], b: &[[f64; C]; R]) -> [[f64; C]; R] {
    let mut out = *a;
    for i in 0..R {
        for j in 0..C {
            out[i][j] += b[i][j];
        }
    }
    out
}

fn sub<const R: usize, const C: usize>(a: &[[f64; C]; R], b: &[[f64; C]; R]) -> [[f64; C]; R] {
    let mut out = *a;
    for i in 0..R {
        for j in 0..C {
            out[i][j] -= b[i][j];
        }
    }
    out
}

fn scale<const R: usize, const C: usize>(a: &[[f64; C]; R], s: f64) -> [[f64; C]; R] {
    let mut out = *a;
    for v in out.iter_mut().flatten() {
        *v *= s;
    }
    out
}

fn eye<const N: usize>() -> [[f64; N]; N] {
    let mut out = [[0.0; N]; N];
    for (i, row) in out.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    out
}

fn symmetrize(a: &Mat4) -> Mat4 {
    let mut out = *a;
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] = 0.5 * (a[i][j] + a[j][i]);
        }
    }
    out
}

fn frobenius<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> f64 {
    a.iter().flatten().map(|v| v * v).sum::<f64>().sqrt()
}

/// The 1-norm (largest column sum).
fn norm1<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> f64 {
    (0..C)
        .map(|j| (0..R).map(|i| a[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Gauss–Jordan elimination with partial pivoting: `X` with `A X = B`, or `None` when a pivot
/// vanishes.
fn solve<const N: usize, const C: usize>(
    a: &[[f64; N]; N],
    b: &[[f64; C]; N],
) -> Option<[[f64; C]; N]> {
    let (x, _) = eliminate(a, b)?;
    Some(x)
}

/// `A⁻¹` and `det A`.
fn inverse<const N: usize>(a: &[[f64; N]; N]) -> Option<([[f64; N]; N], f64)> {
    eliminate(a, &eye::<N>())
}

fn eliminate<const N: usize, const C: usize>(
    a: &[[f64; N]; N],
    b: &[[f64; C]; N],
) -> Option<([[f64; C]; N], f64)> {
    let mut m = *a;
    let mut x = *b;
    let mut det = 1.0;
    let size = norm1(a);
    for col in 0..N {
        let mut p = col;
        for r in col + 1..N {
            if m[r][col].abs() > m[p][col].abs() {
                p = r;
            }
        }
        let pivot = m[p][col];
        // Only an exact zero (or a non-finite value) stops it: badly scaled weights make small
        // pivots legitimately, and every answer is judged by its residual afterwards.
        if !(pivot.abs() > f64::MIN_POSITIVE * size) || !pivot.is_finite() {
            return None;
        }
        if p != col {
            m.swap(p, col);
            x.swap(p, col);
            det = -det;
        }
        det *= pivot;
        let inv = 1.0 / pivot;
        for r in 0..N {
            if r == col {
                continue;
            }
            let f = m[r][col] * inv;
            if f == 0.0 {
                continue;
            }
            for k in col..N {
                m[r][k] -= f * m[col][k];
            }
            for k in 0..C {
                x[r][k] -= f * x[col][k];
            }
        }
    }
    for r in 0..N {
        let inv = 1.0 / m[r][r];
        for k in 0..C {
            x[r][k] *= inv;
        }
    }
    Some((x, det))
}

/// Eigenvalues and eigenvectors (columns) of a symmetric 4×4 matrix, by cyclic Jacobi
/// rotations until the off-diagonal part vanishes (at most [`MAX_ITERATIONS`] sweeps).
fn symmetric_eigen(a: &Mat4) -> ([f64; 4], Mat4) {
    let mut m = *a;
    let mut v = eye::<4>();
    for _ in 0..MAX_ITERATIONS {
        let off: f64 = (0..4)
            .flat_map(|i| (0..4).filter(move |j| *j != i).map(move |j| (i, j)))
            .map(|(i, j)| m[i][j] * m[i][j])
            .sum();
        let diag: f64 = (0..4).map(|i| m[i][i] * m[i][i]).sum();
        if off <= 1e-32 * diag || off == 0.0 {
            break;
        }
        for p in 0..4 {
            for q in p + 1..4 {
                if m[p][q] == 0.0 {
                    continue;
                }
                let theta = (m[q][q] - m[p][p]) / (2.0 * m[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..4 {
                    let (mkp, mkq) = (m[k][p], m[k][q]);
                    m[k][p] = c * mkp - s * mkq;
                    m[k][q] = s * mkp + c * mkq;
                }
                for k in 0..4 {
                    let (mpk, mqk) = (m[p][k], m[q][k]);
                    m[p][k] = c * mpk - s * mqk;
                    m[q][k] = s * mpk + c * mqk;
                }
                for k in 0..4 {
                    let (vkp, vkq) = (v[k][p], v[k][q]);
                    v[k][p] = c * vkp - s * vkq;
                    v[k][q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ([m[0][0], m[1][1], m[2][2], m[3][3]], v)
}

/// Eigenvalues of a real 4×4 matrix, `[re, im]` each.
pub fn eigenvalues4(a: &Mat4) -> [Complex; 4] {
    eigenvalues(a, 4)
}

/// Eigenvalues `z` of a discrete-time closed loop `Ad − Bd K`, computed as `1 + eig(Ad − Bd K − I)`
/// and returned with whether every one is inside the unit circle. At short periods `Ad ≈ I`
/// and the `z` crowd at 1 (`z ≈ 1 + h λ`): the shifted matrix keeps their small distances to 1
/// to full relative precision, and `|z|² < 1` is tested as `2 Re w + |w|² < 0` on `w = z − 1`,
/// where forming `|z|` first would round those distances away.
fn discrete_eigenvalues(ac: &Mat4) -> ([Complex; 4], bool) {
    let w = eigenvalues4(&sub(ac, &eye()));
    let stable = w
        .iter()
        .all(|l| 2.0 * l[0] + l[0] * l[0] + l[1] * l[1] < 0.0);
    (w.map(|l| [1.0 + l[0], l[1]]), stable)
}

/// Eigenvalues of the top-left `n×n` block (`n ≤ 4`): balanced, then the characteristic
/// polynomial by the Faddeev–LeVerrier recursion, its roots by the Aberth–Ehrlich iteration (to convergence,
/// at most [`MAX_ITERATIONS`] sweeps), each polished by Newton steps. Unused entries are 0.
fn eigenvalues(a: &Mat4, n: usize) -> [Complex; 4] {
    let mut out = [[0.0; 2]; 4];
    if n == 0 {
        return out;
    }
    // Balance the scale: eigenvalues of A/σ, times σ.
    let mut sigma = 0.0f64;
    for row in a.iter().take(n) {
        for v in row.iter().take(n) {
            sigma = sigma.max(v.abs());
        }
    }
    if sigma == 0.0 {
        return out;
    }
    let mut m = [[0.0; 4]; 4];
    for i in 0..n {
        for j in 0..n {
            m[i][j] = a[i][j] / sigma;
        }
    }
    balance(&mut m, n);
    // Faddeev–LeVerrier: p(λ) = λⁿ + c[n−1] λⁿ⁻¹ + … + c[0].
    let mut c = [0.0; 5];
    c[n] = 1.0;
    let mut mk = [[0.0; 4]; 4];
    for k in 1..=n {
        // M_k = A M_{k−1} + c_{n−k+1} I; c_{n−k} = −tr(A M_k) / k.
        let mut next = mul(&m, &mk);
        for (i, row) in next.iter_mut().enumerate().take(n) {
            row[i] += c[n - k + 1];
        }
        mk = next;
        let am = mul(&m, &mk);
        let tr: f64 = (0..n).map(|i| am[i][i]).sum();
        c[n - k] = -tr / k as f64;
    }
    let eval = |z: Complex| -> (Complex, Complex) {
        // Horner for p and p'.
        let mut p = [1.0, 0.0];
        let mut dp = [0.0, 0.0];
        for k in (0..n).rev() {
            dp = cadd(cmul(dp, z), p);
            p = cadd(cmul(p, z), [c[k], 0.0]);
        }
        (p, dp)
    };
    let mut z = [[0.0; 2]; 4];
    for (k, zk) in z.iter_mut().enumerate().take(n) {
        let angle = 2.0 * PI * k as f64 / n as f64 + 0.4;
        *zk = [1.3 * angle.cos(), 1.3 * angle.sin()];
    }
    for _ in 0..MAX_ITERATIONS {
        let mut moved = 0.0f64;
        for i in 0..n {
            let (p, dp) = eval(z[i]);
            if p == [0.0, 0.0] {
                continue;
            }
            let ratio = cdiv(p, dp);
            let mut sum = [0.0, 0.0];
            for j in 0..n {
                if j != i {
                    sum = cadd(sum, cdiv([1.0, 0.0], csub(z[i], z[j])));
                }
            }
            let denom = csub([1.0, 0.0], cmul(ratio, sum));
            let w = cdiv(ratio, denom);
            if w[0].is_finite() && w[1].is_finite() {
                z[i] = csub(z[i], w);
                moved = moved.max(w[0].hypot(w[1]));
            }
        }
        if moved <= 1e-15 {
            break;
        }
    }
    for (o, zi) in out.iter_mut().zip(z.iter()).take(n) {
        let mut zi = *zi;
        for _ in 0..3 {
            let (p, dp) = eval(zi);
            let w = cdiv(p, dp);
            if w[0].is_finite() && w[1].is_finite() {
                zi = csub(zi, w);
            }
        }
        // A real eigenvalue of a real matrix: drop the round-off imaginary part.
        if zi[1].abs() <= 1e-10 * zi[0].abs().max(1e-3) {
            zi[1] = 0.0;
        }
        *o = [zi[0] * sigma, zi[1] * sigma];
    }
    // A real matrix has conjugate pairs: make each pair exact (the mean of the two found).
    for i in 0..n {
        if out[i][1] <= 0.0 {
            continue;
        }
        let partner = (0..n)
            .filter(|j| *j != i && out[*j][1] < 0.0)
            .min_by(|x, y| {
                let d = |j: usize| (out[j][0] - out[i][0]).hypot(out[j][1] + out[i][1]);
                d(*x).total_cmp(&d(*y))
            });
        if let Some(j) = partner {
            let (re, im) = (0.5 * (out[i][0] + out[j][0]), 0.5 * (out[i][1] - out[j][1]));
            out[i] = [re, im];
            out[j] = [re, -im];
        }
    }
    out
}

/// Parlett–Reinsch balancing of the top-left `n×n` block: a diagonal similarity by powers of
/// two (exact, eigenvalues unchanged) that evens out each row's and column's size, so that
/// the characteristic polynomial of a badly scaled matrix keeps its small roots.
fn balance(m: &mut Mat4, n: usize) {
    for _ in 0..MAX_ITERATIONS {
        let mut changed = false;
        for i in 0..n {
            let c: f64 = (0..n).filter(|j| *j != i).map(|j| m[j][i].abs()).sum();
            let r: f64 = (0..n).filter(|j| *j != i).map(|j| m[i][j].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 {
                f *= 2.0;
                cc *= 2.0;
                rr /= 2.0;
            }
            while cc > rr * 2.0 {
                f /= 2.0;
                cc /= 2.0;
                rr *= 2.0;
            }
            if (cc + rr) < 0.95 * (c + r) {
                changed = true;
                for j in 0..n {
                    m[i][j] /= f;
                    m[j][i] *= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
}

fn cadd(a: Complex, b: Complex) -> Complex {
    [a[0] + b[0], a[1] + b[1]]
}
fn csub(a: Complex, b: Complex) -> Complex {
    [a[0] - b[0], a[1] - b[1]]
}
fn cmul(a: Complex, b: Complex) -> Complex {
    [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]]
}
fn cdiv(a: Complex, b: Complex) -> Complex {
    let d = b[0] * b[0] + b[1] * b[1];
    [
        (a[0] * b[0] + a[1] * b[1]) / d,
        (a[1] * b[0] - a[0] * b[1]) / d,
    ]
}
