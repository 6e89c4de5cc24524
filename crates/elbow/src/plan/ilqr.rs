//! iLQR with box constraints on the torques (box-DDP, Tassa, Mansard & Todorov 2014).
//!
//! Per iteration, about the current trajectory `(x_k, τ_k)`:
//!
//! ```text
//! backward:  V_x, V_xx ← ∂ℓ_f, ∂²ℓ_f at x_N; for k = N−1 … 0 with A = ∂Φ/∂x, B = ∂Φ/∂τ:
//!   Q_x = ℓ_x + Aᵀ V_x        Q_u = ℓ_u + Bᵀ V_x
//!   Q_xx = ℓ_xx + Aᵀ V_xx A   Q_uu = ℓ_uu + Bᵀ V_xx B + μ I   Q_ux = Bᵀ V_xx A
//!   δτ* = argmin ½ δτᵀ Q_uu δτ + Q_uᵀ δτ  over  lo − τ_k ≤ δτ ≤ hi − τ_k   (exact, 2-D box QP)
//!   K = −Q_uu,ff⁻¹ Q_ux,f on the free torques, 0 on the clamped ones
//!   V_x = Q_x + Kᵀ Q_uu δτ* + Kᵀ Q_u + Q_uxᵀ δτ*,   V_xx = Q_xx + Kᵀ Q_uu K + Kᵀ Q_ux + Q_uxᵀ K
//! forward:   τ̂_k = clamp(τ_k + α δτ*_k + K_k (x̂_k − x_k)),  x̂_{k+1} = Φ(x̂_k, τ̂_k)
//! ```
//! The step `α ∈ {1, ½, ¼, …}` is accepted when the actual decrease is at least a tenth of
//! the predicted `−(α ΔV₁ + α² ΔV₂)`; with [`Options::extend_steps`], a full step (`α = 1`)
//! that beats the prediction is extended to `α = 2, 4, 8, 16` while each lowers the cost
//! further (far from a minimum the Gauss–Newton model underestimates the decrease: the
//! 300-knot swing-ups take a quarter fewer iterations). `μ` (Levenberg–Marquardt) falls after an accepted step
//! and grows tenfold after a failed one; past [`Options::max_regularisation`] the solver
//! stops. [`Regularisation::Crocoddyl`] applies and schedules `μ` as crocoddyl's `SolverDDP`
//! does instead (`μ` also on `V_xx`, lowered only after full steps). The derivatives of `Φ` are exact ([`crate::derivatives::step`]). A passive joint
//! has the bounds `[0, 0]`: its torque is exactly 0 in every rollout.

// Index loops mirror the matrix formulas they compute.
#![allow(clippy::needless_range_loop)]

use super::boxqp;
use super::problem::Problem;
use crate::arm::Arm;
use crate::derivatives::step;
use crate::error::Result;
use crate::integrate::Integrator;
use crate::linalg::{Mat2, Vec2};
use crate::lqr::{Mat2x4, Mat4, Mat4x2};
use crate::statespace::State;

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The most iterations (each one backward and one forward pass with its line search).
    pub max_iterations: usize,
    /// Converged when an accepted step lowers the cost by less than `tolerance · J`.
    pub tolerance: f64,
    /// The final error `‖e_N‖₂` (rad and rad/s mixed) within which the goal counts as reached.
    pub goal_tolerance: f64,
    /// The initial Levenberg–Marquardt term `μ` added to `Q_uu`.
    pub initial_regularisation: f64,
    /// The largest `μ` before the solver gives up.
    pub max_regularisation: f64,
    /// Extend a full step that beats the model's predicted decrease (`α = 2, 4, 8, 16`).
    /// Off by default: it changes which local minimum a solve ends in.
    pub extend_steps: bool,
    /// Where `μ` is added and how it changes between iterations.
    pub regularisation: Regularisation,
}

/// How the Levenberg–Marquardt term `μ` is applied and scheduled. Both floor `μ` at
/// [`Options::initial_regularisation`] and grow it tenfold after a failed line search. The
/// scheme decides which local minimum a solve from a poor guess ends in: on the 300-knot
/// DFKI acrobot swing-up from zero torques (docs/performance.md) `Control` ends at
/// `J = 27.40`, `Crocoddyl` at `23.26`, crocoddyl's own box-DDP's minimum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Regularisation {
    /// `Q_uu + μ I` only; `μ` starts at [`Options::initial_regularisation`] and falls tenfold
    /// after every accepted step. The default.
    Control,
    /// crocoddyl's `SolverDDP` scheme: `Q_uu + μ I` and `V_xx + μ I` at every knot (the
    /// terminal one too), the value update and the predicted decrease taken with the
    /// regularised `Q_uu`; `μ` starts at `start`, falls tenfold only after a full step
    /// (`α = 1`), grows tenfold after an accepted `α ≤ 0.01`, and else stays. A large `start`
    /// (crocoddyl reaches 1 after its first rejected steps) makes the first steps short,
    /// gradient-like ones.
    Crocoddyl {
        /// The first iteration's `μ` (≥ 0).
        start: f64,
    },
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_iterations: 300,
            tolerance: 1e-7,
            goal_tolerance: 1e-2,
            initial_regularisation: 1e-6,
            max_regularisation: 1e10,
            extend_steps: false,
            regularisation: Regularisation::Control,
        }
    }
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// The cost stopped falling and the goal is reached.
    Converged,
    /// The cost stopped falling but the final state misses the goal: the limits are too
    /// tight or the horizon too short for it.
    GoalMissed {
        /// `‖e_N‖₂`.
        final_error: f64,
    },
    /// The iteration budget ran out.
    MaxIterations,
    /// No step lowered the cost even with the largest regularisation.
    Stalled,
    /// The rollout left the finite numbers (an exploding initial guess).
    NonFinite,
}

impl Stop {
    /// A sentence saying why (for reports).
    pub fn reason(&self) -> String {
        match self {
            Stop::Converged => "converged: the cost stopped falling with the goal reached".into(),
            Stop::GoalMissed { final_error } => format!(
                "the cost stopped falling {final_error:.3e} from the goal: the torque limits are \
                 too tight or the horizon too short to reach it"
            ),
            Stop::MaxIterations => "the iteration limit was reached before convergence".into(),
            Stop::Stalled => "no step lowers the cost even at the largest regularisation".into(),
            Stop::NonFinite => "the rollout became non-finite; start from a gentler guess".into(),
        }
    }
}

/// A plan: `N + 1` states, `N` torques and feedback gains, and how the solve went.
///
/// Row `k`'s torque is held over `[t_k, t_{k+1}]`, and `states[k + 1]` is one integrator step
/// of `states[k]` under `torques[k]`. The feedback law along the plan is
/// `τ = clamp(τ_k − K_k (x − x_k))` (the LQR's sign convention).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// `x_0 … x_N`.
    pub states: Vec<State>,
    /// `τ_0 … τ_{N−1}` (N·m), within the bounds.
    pub torques: Vec<Vec2>,
    /// `K_0 … K_{N−1}` (2×4; N·m per rad, per rad/s), zero rows where a torque was clamped.
    pub gains: Vec<Mat2x4>,
    /// The cost `J` of the plan.
    pub cost: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Why it stopped.
    pub stop: Stop,
    /// `‖e_N‖₂`, the final state's distance from the goal.
    pub final_error: f64,
}

impl Solution {
    /// Whether the solve converged with the goal reached.
    pub fn converged(&self) -> bool {
        self.stop == Stop::Converged
    }
}

/// Solve `problem` from the initial torques `init` (a warm start; zeros when `None`, held
/// at the last value when shorter than the horizon, clamped into the bounds).
///
/// Always returns a plan (the best found) unless the problem cannot be rolled out at all;
/// `stop` says how it ended. The work is bounded by `max_iterations` line searches.
///
/// Errors: none today beyond those of [`crate::derivatives::step`] (already excluded by
/// [`Problem::new`]); kept a `Result` for future constraint types.
pub fn solve(problem: &Problem, init: Option<&[Vec2]>, options: &Options) -> Result<Solution> {
    let mut solver = Solver::new(problem.knots());
    solver.solve(problem, init, options)
}

/// A plan to warm-start from, followed with its gains ([`Solver::solve_tracking`]):
/// states `x_k`, torques `τ_k` (N·m) and gains `K_k` (the sign of [`Solution::gains`],
/// `τ = τ_k − K_k (x − x_k)`), knot by knot. The three may differ in length; knot `k` uses
/// entry `min(k, len − 1)` of each, and an empty one makes the guess zero torques.
#[derive(Debug, Clone, Copy)]
pub struct Tracking<'a> {
    /// `x_k`.
    pub states: &'a [State],
    /// `τ_k` (N·m).
    pub torques: &'a [Vec2],
    /// `K_k` (N·m per rad, per rad/s).
    pub gains: &'a [Mat2x4],
}

impl Tracking<'_> {
    fn knot(&self, k: usize) -> Option<(&State, Vec2, &Mat2x4)> {
        let at = |len: usize| len.checked_sub(1).map(|last| k.min(last));
        let x = self.states.get(at(self.states.len())?)?;
        let u = *self.torques.get(at(self.torques.len())?)?;
        let g = self.gains.get(at(self.gains.len())?)?;
        Some((x, u, g))
    }
}

/// Scratch memory of the solver, reusable across solves of the same size (receding horizon).
#[derive(Debug, Clone, Default)]
pub struct Solver {
    xs: Vec<State>,
    us: Vec<Vec2>,
    xs_new: Vec<State>,
    us_new: Vec<Vec2>,
    xs_try: Vec<State>,
    us_try: Vec<Vec2>,
    fx: Vec<Mat4>,
    fu: Vec<Mat4x2>,
    kff: Vec<Vec2>,
    gain: Vec<Mat2x4>,
    /// Whether `μ` is also added to `V_xx` (and the value update uses `Q_uu + μ I`).
    state_regularised: bool,
}

impl Solver {
    /// Buffers for `knots` steps.
    pub fn new(knots: usize) -> Solver {
        let mut s = Solver::default();
        s.resize(knots);
        s
    }

    fn resize(&mut self, n: usize) {
        self.xs.resize(n + 1, State::default());
        self.xs_new.resize(n + 1, State::default());
        self.us.resize(n, [0.0; 2]);
        self.us_new.resize(n, [0.0; 2]);
        self.xs_try.resize(n + 1, State::default());
        self.us_try.resize(n, [0.0; 2]);
        self.fx.resize(n, [[0.0; 4]; 4]);
        self.fu.resize(n, [[0.0; 2]; 4]);
        self.kff.resize(n, [0.0; 2]);
        self.gain.resize(n, [[0.0; 4]; 2]);
    }

    /// [`solve`] with this solver's buffers.
    ///
    /// Errors: as [`solve`].
    pub fn solve(
        &mut self,
        problem: &Problem,
        init: Option<&[Vec2]>,
        options: &Options,
    ) -> Result<Solution> {
        let n = problem.knots();
        self.resize(n);
        for k in 0..n {
            let guess = init.and_then(|u| u.get(k).or(u.last())).copied();
            self.us[k] = problem.clamp(guess.unwrap_or([0.0; 2]));
        }
        let cost = self.rollout_initial(problem)?;
        self.iterate(problem, cost, options)
    }

    /// [`Solver::solve`] warm-started from a plan followed with its feedback gains: the
    /// first rollout is `τ̂_k = clamp(τ_k − K_k (x̂_k − x_k))` from the problem's start
    /// (angle errors wrapped), where `(x_k, τ_k, K_k)` is knot `k` of `warm` (its last knot
    /// repeated past its end). On an unstable arm an open-loop warm start diverges from a
    /// start a little off the old plan's, the more the longer the horizon; the closed loop
    /// keeps the guess near the old plan (receding-horizon control, [`crate::control::mpc`]).
    ///
    /// Errors: as [`solve`].
    pub fn solve_tracking(
        &mut self,
        problem: &Problem,
        warm: &Tracking<'_>,
        options: &Options,
    ) -> Result<Solution> {
        self.resize(problem.knots());
        let cost = self.rollout_tracking(problem, warm)?;
        self.iterate(problem, cost, options)
    }

    /// The iterations from the rolled-out initial guess of cost `cost` (module docs).
    fn iterate(&mut self, problem: &Problem, mut cost: f64, options: &Options) -> Result<Solution> {
        if !cost.is_finite() {
            return Ok(self.report(problem, cost, 0, Stop::NonFinite));
        }
        let floor = options.initial_regularisation;
        let mut mu = match options.regularisation {
            Regularisation::Control => floor,
            Regularisation::Crocoddyl { start } => start.max(floor),
        };
        self.state_regularised = matches!(options.regularisation, Regularisation::Crocoddyl { .. });
        let mut iterations = 0;
        // Whether fx, fu belong to the current trajectory (a rejected step keeps them).
        let mut linearised = false;
        let stop = loop {
            if iterations >= options.max_iterations {
                break Stop::MaxIterations;
            }
            iterations += 1;
            if !linearised {
                self.linearise(problem)?;
                linearised = true;
            }
            let Some(expected) = self.backward_until_definite(problem, &mut mu, options) else {
                break Stop::Stalled;
            };
            match self.line_search(problem, cost, expected, options.extend_steps)? {
                Some((new_cost, alpha)) => {
                    let drop = cost - new_cost;
                    std::mem::swap(&mut self.xs, &mut self.xs_new);
                    std::mem::swap(&mut self.us, &mut self.us_new);
                    linearised = false;
                    cost = new_cost;
                    mu = next_regularisation(options, mu, alpha);
                    if drop <= options.tolerance * cost.max(f64::MIN_POSITIVE) {
                        break self.judge(problem, options);
                    }
                }
                None => {
                    // Gradient flat enough that no step helps: a local minimum.
                    if expected.0.abs() <= options.tolerance * cost.max(f64::MIN_POSITIVE) {
                        break self.judge(problem, options);
                    }
                    mu *= 10.0;
                    if mu > options.max_regularisation {
                        break Stop::Stalled;
                    }
                }
            }
        };
        // The gains must belong to the returned trajectory: one more backward pass about it.
        if !linearised {
            self.linearise(problem)?;
        }
        // The gains belong to the unregularised value (state regularisation is a solver aid).
        self.state_regularised = false;
        let mut mu_final = options.initial_regularisation;
        let _ = self.backward_until_definite(problem, &mut mu_final, options);
        Ok(self.report(problem, cost, iterations, stop))
    }

    fn judge(&self, problem: &Problem, options: &Options) -> Stop {
        let final_error = norm4(&problem.error(&self.xs[problem.knots()]));
        if final_error <= options.goal_tolerance {
            Stop::Converged
        } else {
            Stop::GoalMissed { final_error }
        }
    }

    fn report(&self, problem: &Problem, cost: f64, iterations: usize, stop: Stop) -> Solution {
        let final_error = norm4(&problem.error(&self.xs[problem.knots()]));
        Solution {
            states: self.xs.clone(),
            torques: self.us.clone(),
            gains: self.gain.iter().map(neg2x4).collect(),
            cost,
            iterations,
            stop,
            final_error,
        }
    }

    /// Roll the initial torques out from the start; the cost.
    fn rollout_initial(&mut self, problem: &Problem) -> Result<f64> {
        let (arm, integ, dt) = (problem.arm(), problem.integrator(), problem.dt());
        self.xs[0] = problem.start();
        let mut cost = 0.0;
        for k in 0..problem.knots() {
            cost += problem.running_cost(&self.xs[k], self.us[k]);
            self.xs[k + 1] = advance(arm, integ, &self.xs[k], self.us[k], dt)?;
        }
        Ok(cost + problem.final_cost(&self.xs[problem.knots()]))
    }

    /// The closed-loop initial rollout of [`Solver::solve_tracking`]; its cost.
    fn rollout_tracking(&mut self, problem: &Problem, warm: &Tracking<'_>) -> Result<f64> {
        let (arm, integ, dt) = (problem.arm(), problem.integrator(), problem.dt());
        self.xs[0] = problem.start();
        let mut cost = 0.0;
        for k in 0..problem.knots() {
            let u = match warm.knot(k) {
                Some((xr, ur, kr)) => crate::control::tvlqr::follow(xr, ur, kr, &self.xs[k]),
                None => [0.0; 2],
            };
            self.us[k] = problem.clamp(u);
            cost += problem.running_cost(&self.xs[k], self.us[k]);
            self.xs[k + 1] = advance(arm, integ, &self.xs[k], self.us[k], dt)?;
        }
        Ok(cost + problem.final_cost(&self.xs[problem.knots()]))
    }

    fn linearise(&mut self, problem: &Problem) -> Result<()> {
        let (arm, integ, dt) = (problem.arm(), problem.integrator(), problem.dt());
        for k in 0..problem.knots() {
            let j = step(arm, integ, &self.xs[k], self.us[k], dt)?.1;
            self.fx[k] = j.a;
            self.fu[k] = j.b;
        }
        Ok(())
    }

    /// Backward passes with growing `μ` until every `Q_uu` is positive definite; the
    /// predicted decrease terms `(ΔV₁, ΔV₂)`, or `None` past the largest `μ`.
    fn backward_until_definite(
        &mut self,
        problem: &Problem,
        mu: &mut f64,
        options: &Options,
    ) -> Option<(f64, f64)> {
        loop {
            if let Some(dv) = self.backward(problem, *mu) {
                return Some(dv);
            }
            *mu = (*mu * 10.0).max(1e-8);
            if *mu > options.max_regularisation {
                return None;
            }
        }
    }

    /// One backward pass (module docs); `None` when a `Q_uu + μ I` is not positive definite.
    fn backward(&mut self, problem: &Problem, mu: f64) -> Option<(f64, f64)> {
        let n = problem.knots();
        let (lo, hi) = problem.bounds();
        let w = problem.cost();
        let e = problem.error(&self.xs[n]);
        let mut vx: [f64; 4] = std::array::from_fn(|i| 2.0 * w.terminal[i] * e[i]);
        let mu_x = if self.state_regularised { mu } else { 0.0 };
        let mut vxx: Mat4 = diag4(std::array::from_fn(|i| 2.0 * w.terminal[i] + mu_x));
        let (mut dv1, mut dv2) = (0.0, 0.0);
        for k in (0..n).rev() {
            let (a, b) = (&self.fx[k], &self.fu[k]);
            let u = self.us[k];
            let l = problem.running_derivatives(&self.xs[k], u);
            let qx: [f64; 4] =
                std::array::from_fn(|i| l.lx[i] + (0..4).map(|r| a[r][i] * vx[r]).sum::<f64>());
            let qu: Vec2 =
                std::array::from_fn(|i| l.lu[i] + (0..4).map(|r| b[r][i] * vx[r]).sum::<f64>());
            let va = mat_mul(&vxx, a); // V_xx A (4×4)
            let vb = mat_mul(&vxx, b); // V_xx B (4×2)
            let mut qxx = tr_mul(a, &va);
            for i in 0..4 {
                for j in 0..4 {
                    qxx[i][j] += l.lxx[i][j];
                }
            }
            let qux: Mat2x4 = transpose_4x2(&tr_mul(&va, b)); // Bᵀ V_xx A
            let buu = tr_mul(b, &vb);
            let off = 0.5 * (buu[0][1] + buu[1][0]);
            let quu = Mat2([[buu[0][0] + l.luu[0], off], [off, buu[1][1] + l.luu[1]]]);
            let quu_reg = quu.add(&Mat2::diag(mu, mu));
            let box_lo = [lo[0] - u[0], lo[1] - u[1]];
            let box_hi = [hi[0] - u[0], hi[1] - u[1]];
            let sol = boxqp::solve(&quu_reg, qu, box_lo, box_hi)?;
            let kk = free_gain(&quu_reg, &qux, sol.free)?;
            let d = sol.delta;
            self.kff[k] = d;
            self.gain[k] = kk;
            dv1 += d[0] * qu[0] + d[1] * qu[1];
            let quu = if self.state_regularised { quu_reg } else { quu };
            let qd = quu.mul_vec(d);
            dv2 += 0.5 * (d[0] * qd[0] + d[1] * qd[1]);
            // V_x = Q_x + Kᵀ Q_uu d + Kᵀ Q_u + Q_uxᵀ d;  V_xx = Q_xx + Kᵀ Q_uu K + Kᵀ Q_ux + Q_uxᵀ K.
            for i in 0..4 {
                vx[i] = qx[i]
                    + (0..2)
                        .map(|r| kk[r][i] * (qd[r] + qu[r]) + qux[r][i] * d[r])
                        .sum::<f64>();
            }
            let qk = quu.0;
            for i in 0..4 {
                for j in 0..4 {
                    let mut s = qxx[i][j];
                    for r in 0..2 {
                        s += kk[r][i] * qux[r][j] + qux[r][i] * kk[r][j];
                        for c in 0..2 {
                            s += kk[r][i] * qk[r][c] * kk[c][j];
                        }
                    }
                    vxx[i][j] = s;
                }
            }
            symmetrize(&mut vxx);
            for i in 0..4 {
                vxx[i][i] += mu_x;
            }
        }
        Some((dv1, dv2))
    }

    /// Backtracking over `α`; the new cost and the accepted `α` (before any extension) when a
    /// step is accepted (the new trajectory is in `xs_new`, `us_new`). With `extend`, a full step that does better than the model
    /// predicted is extended (`α = 2, 4, 8, 16`) while that keeps lowering the cost.
    fn line_search(
        &mut self,
        problem: &Problem,
        cost: f64,
        dv: (f64, f64),
        extend: bool,
    ) -> Result<Option<(f64, f64)>> {
        let mut alpha = 1.0;
        for _ in 0..12 {
            let new_cost = self.rollout(problem, alpha, false)?;
            let expected = -(alpha * dv.0 + alpha * alpha * dv.1);
            let actual = cost - new_cost;
            if new_cost.is_finite() && actual > 0.0 && (expected <= 0.0 || actual >= 0.1 * expected)
            {
                let better = extend && alpha == 1.0 && actual > EXTEND_RATIO * expected;
                let new_cost = if better {
                    self.extend(problem, new_cost)?
                } else {
                    new_cost
                };
                return Ok(Some((new_cost, alpha)));
            }
            alpha *= 0.5;
        }
        Ok(None)
    }

    /// Try `α = 2, 4, 8, 16` after an accepted full step of cost `best`; keep the lowest cost in
    /// `xs_new`, `us_new`.
    fn extend(&mut self, problem: &Problem, mut best: f64) -> Result<f64> {
        for alpha in [2.0, 4.0, 8.0, 16.0] {
            let c = self.rollout(problem, alpha, true)?;
            if !(c.is_finite() && c < best) {
                break;
            }
            best = c;
            std::mem::swap(&mut self.xs_new, &mut self.xs_try);
            std::mem::swap(&mut self.us_new, &mut self.us_try);
        }
        Ok(best)
    }

    /// The closed-loop rollout `τ̂_k = clamp(τ_k + α δτ_k + K_k (x̂_k − x_k))` into
    /// `xs_new`/`us_new` (or `xs_try`/`us_try`); its cost.
    fn rollout(&mut self, problem: &Problem, alpha: f64, trial: bool) -> Result<f64> {
        let (arm, integ, dt) = (problem.arm(), problem.integrator(), problem.dt());
        let n = problem.knots();
        let (xs_out, us_out) = if trial {
            (&mut self.xs_try, &mut self.us_try)
        } else {
            (&mut self.xs_new, &mut self.us_new)
        };
        xs_out[0] = problem.start();
        let mut new_cost = 0.0;
        for k in 0..n {
            let dx = sub4(&xs_out[k].to_array(), &self.xs[k].to_array());
            let g = &self.gain[k];
            let u = [0, 1].map(|i| {
                self.us[k][i]
                    + alpha * self.kff[k][i]
                    + (0..4).map(|j| g[i][j] * dx[j]).sum::<f64>()
            });
            let u = problem.clamp(u);
            us_out[k] = u;
            new_cost += problem.running_cost(&xs_out[k], u);
            xs_out[k + 1] = advance(arm, integ, &xs_out[k], u, dt)?;
        }
        Ok(new_cost + problem.final_cost(&xs_out[n]))
    }
}

/// `μ` after an accepted step of length `alpha` ([`Regularisation`]).
fn next_regularisation(options: &Options, mu: f64, alpha: f64) -> f64 {
    let floor = options.initial_regularisation;
    match options.regularisation {
        Regularisation::Control => (mu * 0.1).max(floor),
        Regularisation::Crocoddyl { .. } if alpha >= 1.0 => (mu * 0.1).max(floor),
        Regularisation::Crocoddyl { .. } if alpha <= 0.01 => mu * 10.0,
        Regularisation::Crocoddyl { .. } => mu,
    }
}

/// A full step whose actual decrease exceeds the predicted one by this factor is extended.
const EXTEND_RATIO: f64 = 1.05;

/// One step of the dynamics under a held torque, value only (the rollouts need no
/// derivatives): the integrator's own step, which [`step`] matches bit for bit.
#[inline]
fn advance(arm: &Arm, integ: Integrator, x: &State, u: Vec2, dt: f64) -> Result<State> {
    crate::derivatives::advance_held(arm, integ, x, u, dt)
}

/// `K = −Q_uu,ff⁻¹ Q_ux,f` on the free torques (rows of clamped torques zero), in the
/// solver's `δτ = K δx` convention; `None` if the free block is singular.
fn free_gain(quu: &Mat2, qux: &Mat2x4, free: [bool; 2]) -> Option<Mat2x4> {
    let h = quu.0;
    let mut k = [[0.0; 4]; 2];
    match free {
        [true, true] => {
            let inv = quu.inverse()?;
            for j in 0..4 {
                let r = inv.mul_vec([qux[0][j], qux[1][j]]);
                k[0][j] = -r[0];
                k[1][j] = -r[1];
            }
        }
        [true, false] => k[0] = qux[0].map(|v| -v / h[0][0]),
        [false, true] => k[1] = qux[1].map(|v| -v / h[1][1]),
        [false, false] => {}
    }
    Some(k)
}

fn norm4(e: &[f64; 4]) -> f64 {
    e.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn sub4(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    std::array::from_fn(|i| a[i] - b[i])
}

fn neg2x4(k: &Mat2x4) -> Mat2x4 {
    k.map(|row| row.map(|v| if v == 0.0 { 0.0 } else { -v }))
}

fn diag4(d: [f64; 4]) -> Mat4 {
    std::array::from_fn(|i| std::array::from_fn(|j| if i == j { d[i] } else { 0.0 }))
}

/// `X Y` for a 4×4 `X` and a 4×C `Y`.
#[inline]
fn mat_mul<const C: usize>(x: &Mat4, y: &[[f64; C]; 4]) -> [[f64; C]; 4] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|m| x[i][m] * y[m][j]).sum()))
}

/// `Xᵀ Y` for a 4×R `X` and a 4×C `Y`.
#[inline]
fn tr_mul<const R: usize, const C: usize>(x: &[[f64; R]; 4], y: &[[f64; C]; 4]) -> [[f64; C]; R] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|m| x[m][i] * y[m][j]).sum()))
}

fn transpose_4x2(x: &[[f64; 2]; 4]) -> Mat2x4 {
    std::array::from_fn(|i| std::array::from_fn(|j| x[j][i]))
}

fn symmetrize(m: &mut Mat4) {
    for i in 0..4 {
        for j in i + 1..4 {
            let s = 0.5 * (m[i][j] + m[j][i]);
            m[i][j] = s;
            m[j][i] = s;
        }
    }
}
