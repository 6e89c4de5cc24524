//! Model-predictive control: receding-horizon iLQR, warm-started from the last solution.
//!
//! ```text
//! every control update at time t with state x:
//!   solve  min Σ_{k<H} dt_p (e_kᵀ Q e_k + τ_kᵀ R τ_k) + e_Hᵀ Q_f e_H   from x_0 = x
//!          (iLQR / box-DDP, crate::plan), warm-started with the last plan shifted by the
//!          knots elapsed and followed with its gains from x (its last knot repeated):
//!          τ̂_k = clamp(τ_{s+k} − K_{s+k} (x̂_k − x_{s+k}))
//! between updates:  τ = τ_k − K_k (x − x_r(t)),  k the plan's knot at t   (iLQR's own gains)
//!                   x_r(t) = x_k + (t − t_k)/dt_p (x_{k+1} − x_k)
//! ```
//! Each solve is capped at [`MpcSettings::iterations`] iterations, so that its time is
//! bounded; [`Mpc::timing`] reports the solve times (worst and mean) to compare with the
//! control period. An update allocates (the new plan); the torque between updates does not.
//!
//! Why the closed-loop warm start: the arm is unstable at the goal, and an open-loop guess
//! from a start a little off the old plan drifts away from it exponentially over the
//! horizon (over 1 s of the DFKI acrobot, to a cost a thousand times the plan's), more than a
//! few iterations repair; followed with the old gains it stays near the old plan.

use crate::arm::Arm;
use crate::control::tvlqr::follow;
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::linalg::Vec2;
use crate::plan::{CostWeights, Options, Problem, Solution, Solver, Tracking};
use crate::statespace::State;

/// What the controller optimises, and how hard.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcSettings {
    /// Knot spacing of the plan `dt_p` (s).
    pub plan_dt: f64,
    /// Horizon in knots `H` (the horizon is `H dt_p` seconds).
    pub knots: usize,
    /// The integrator of the plan's model.
    pub integrator: Integrator,
    /// The goal state.
    pub goal: State,
    /// The cost weights.
    pub cost: CostWeights,
    /// Iterations per solve at each update.
    pub iterations: usize,
    /// Iterations of the first solve (at construction), from a cold start.
    pub first_iterations: usize,
}

/// Solve times (s) of the updates so far.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveTiming {
    /// Number of solves.
    pub solves: usize,
    /// The longest solve (s).
    pub worst_s: f64,
    /// Total solve time (s).
    pub total_s: f64,
}

impl SolveTiming {
    /// Mean solve time (s), 0 before the first.
    pub fn mean_s(&self) -> f64 {
        if self.solves == 0 {
            0.0
        } else {
            self.total_s / self.solves as f64
        }
    }
}

/// The first guess of a solve.
enum Warm<'a> {
    /// Torques, rolled out open-loop (the first solve).
    Torques(Option<&'a [Vec2]>),
    /// The current plan from its knot `k` on, followed with its gains.
    Shifted(usize),
}

/// The receding-horizon controller (module docs).
#[derive(Debug, Clone)]
pub struct Mpc {
    model: Arm,
    settings: MpcSettings,
    solver: Solver,
    plan: Solution,
    plan_start: f64,
    timing: SolveTiming,
}

impl Mpc {
    /// Plan from `x0` at `t = 0` on the model `model` (its limits and motors bound the
    /// torques), warm-started with `init` when given.
    ///
    /// Errors: [`Error::InvalidSetting`] for a bad horizon, spacing or weights (from
    /// [`Problem::new`]) or zero iterations.
    pub fn new(model: Arm, settings: MpcSettings, x0: State, init: Option<&[Vec2]>) -> Result<Mpc> {
        if settings.iterations == 0 || settings.first_iterations == 0 {
            return Err(Error::InvalidSetting {
                name: "iterations",
                value: 0.0,
                rule: "each solve needs at least one iteration",
            });
        }
        let mut mpc = Mpc {
            solver: crate::plan::Solver::new(settings.knots),
            plan: Solution {
                states: vec![x0],
                torques: Vec::new(),
                gains: Vec::new(),
                cost: f64::NAN,
                iterations: 0,
                stop: crate::plan::Stop::MaxIterations,
                final_error: f64::NAN,
            },
            model,
            settings,
            plan_start: 0.0,
            timing: SolveTiming::default(),
        };
        mpc.replan(0.0, x0, Warm::Torques(init), settings.first_iterations)?;
        Ok(mpc)
    }

    /// The plan now being followed.
    pub fn plan(&self) -> &Solution {
        &self.plan
    }

    /// Solve times so far (the first, cold solve included).
    pub fn timing(&self) -> SolveTiming {
        self.timing
    }

    fn replan(&mut self, t: f64, x: State, warm: Warm<'_>, iterations: usize) -> Result<()> {
        let s = &self.settings;
        let problem = Problem::new(
            self.model.clone(),
            s.integrator,
            s.plan_dt,
            s.knots,
            x,
            s.goal,
            s.cost,
        )?;
        let options = Options {
            max_iterations: iterations,
            ..Options::default()
        };
        let started = std::time::Instant::now();
        let plan = match warm {
            Warm::Torques(init) => self.solver.solve(&problem, init, &options)?,
            Warm::Shifted(k) => {
                let old = &self.plan;
                let tracking = Tracking {
                    states: old.states.get(k..).unwrap_or(&[]),
                    torques: old.torques.get(k..).unwrap_or(&[]),
                    gains: old.gains.get(k..).unwrap_or(&[]),
                };
                self.solver.solve_tracking(&problem, &tracking, &options)?
            }
        };
        let took = started.elapsed().as_secs_f64();
        self.timing.solves += 1;
        self.timing.total_s += took;
        self.timing.worst_s = self.timing.worst_s.max(took);
        self.plan = plan;
        self.plan_start = t;
        Ok(())
    }

    /// The knot of the current plan at `t` (the last one past its end).
    #[inline]
    fn knot(&self, t: f64) -> usize {
        let k = ((t - self.plan_start) / self.settings.plan_dt + 1e-6)
            .floor()
            .max(0.0) as usize;
        k.min(self.plan.torques.len().saturating_sub(1))
    }
}

impl Controller for Mpc {
    fn torque(&self, _: &Arm, t: f64, x: &State, _: Vec2) -> Result<Vec2> {
        if self.plan.torques.is_empty() {
            return Ok([0.0; 2]);
        }
        let k = self.knot(t);
        // Between knots the reference state is interpolated linearly (exact at the knots):
        // a controller sampled faster than the plan's spacing must not fight the plan's own
        // motion over the interval.
        let s = ((t - self.plan_start) / self.settings.plan_dt - k as f64).clamp(0.0, 1.0);
        let (a, b) = (
            self.plan.states[k].to_array(),
            self.plan.states[k + 1].to_array(),
        );
        let xr = State::from_array(std::array::from_fn(|i| a[i] + s * (b[i] - a[i])));
        Ok(follow(&xr, self.plan.torques[k], &self.plan.gains[k], x))
    }

    fn update(&mut self, _: &Arm, t: f64, x: &State, _: Vec2, _: f64) -> Result<()> {
        let shift = self.knot(t);
        self.replan(t, *x, Warm::Shifted(shift), self.settings.iterations)
    }

    fn joint_reference(&self, _: &Arm, _: f64) -> Option<Vec2> {
        Some(self.settings.goal.q)
    }

    fn equilibrium(&self) -> Option<Vec2> {
        Some(self.settings.goal.q)
    }
}
