//! The controller kinds `tvlqr` and `mpc` (two entries of [`super::controller::KINDS`]):
//! optimal motions planned by iLQR / box-DDP (`elbow::plan`), followed with time-varying LQR
//! gains, or re-planned on a receding horizon.
//!
//! ```toml
//! [controller]
//! kind = "tvlqr"            # τ = τ_k − K_k (x − x_k) along the plan, then an LQR at the goal
//! q = [10, 10, 1, 1]        # optional: state weights of the Riccati gains and of the LQR
//! r = 1.0                   # optional: torque weight(s), one for all or one per actuated joint
//! final = [100, 100, 10, 10] # optional: the Riccati recursion's final weight (default: the LQR's S)
//! goal = [90, 0]            # optional: the goal q in the file's angle unit (default upright)
//! [controller.plan]         # the plan, solved when the scenario is read
//! duration = 2.0            # horizon (s); dt = the control period unless given
//! state = [0, 0, 0.01, 0.01] # running weights on (q1, q2, q̇1, q̇2) (angle errors wrapped)
//! torque = 1.0              # running torque weight(s)
//! final = [1e4, 1e4, 1e3, 1e3]
//! torque_limit = 6.0        # optional: the plan's own limit (N·m), at most the arm's
//! height_weight = 0.0       # optional: the price per second of the tip below `height`
//! [[controller.plan.stage]] # optional: solved in turn, each warm-started from the last,
//! torque_limit = 3.5        #   each overriding the keys above
//!
//! kind = "mpc"              # receding-horizon iLQR, warm-started from the last solution
//! horizon = 1.0             # s
//! plan_dt = 0.01            # s
//! control_rate = 100        # re-plans per second (default: the scenario's control rate)
//! goal = [90, 0]            # optional (default upright)
//! q = [1, 1, 0.1, 0.1]      # running state weights
//! r = 0.1                   # running torque weight(s)
//! final = [1000, 1000, 100, 100] # optional (default 100 q)
//! iterations = 3            # optional: iterations per re-plan
//! ```
//! The plan starts where the scenario does (`[initial]`, default hanging at rest).

use super::controller::{Built, Params};
use super::underactuated::numbers;
use crate::error::Result;
use elbow::control::mpc::{Mpc, MpcSettings, SolveTiming};
use elbow::control::tvlqr::{Tvlqr, TvlqrWeights};
use elbow::control::Controller;
use elbow::lqr::{design, Weights, UPRIGHT};
use elbow::plan::{solve, CostWeights, HeightCost, HeightShape, Options, Problem, Solution};
use elbow::{Arm, Integrator, State, Vec2};
use std::f64::consts::FRAC_PI_2;

/// The keys `kind = "tvlqr"` takes.
pub const TVLQR_KEYS: &[&str] = &["q", "r", "final", "goal", "plan"];
/// The keys `kind = "mpc"` takes.
pub const MPC_KEYS: &[&str] = &[
    "horizon",
    "plan_dt",
    "control_rate",
    "goal",
    "q",
    "r",
    "final",
    "iterations",
];
/// The keys of `[controller.plan]` and of each `[[controller.plan.stage]]`.
const PLAN_KEYS: &[&str] = &[
    "duration",
    "dt",
    "integrator",
    "state",
    "torque",
    "final",
    "torque_limit",
    "height_weight",
    "height",
    "height_width",
    "max_iterations",
    "stage",
];

/// Hanging at rest: where a plan starts without an `[initial]` table.
const HANGING: Vec2 = [-FRAC_PI_2, 0.0];

fn weights4(p: &Params, key: &str, default: [f64; 4]) -> Result<[f64; 4]> {
    match numbers(p, key)?.as_deref() {
        None => Ok(default),
        Some(&[a, b, c, d]) => Ok([a, b, c, d]),
        Some(_) => p.loc.at(
            p.span_of(key),
            format!("controller.{key}: give the 4 state weights [q1, q2, qd1, qd2]"),
        ),
    }
}

fn goal(p: &Params) -> Result<Vec2> {
    match p.get("goal") {
        Some(_) => p.angles("goal"),
        None => Ok(UPRIGHT),
    }
}

/// The LQR weights `q`, `r` as given (defaults `diag(10, 10, 1, 1)`, 1), checked for the arm.
fn lqr_weights(p: &Params, default_q: [f64; 4]) -> Result<Weights> {
    let q = weights4(p, "q", default_q)?;
    let r = numbers(p, "r")?.unwrap_or_else(|| vec![1.0]);
    let w = Weights::for_arm(p.arm, q, &r);
    w.or_else(|e| p.loc.at(p.span_of("r"), e))
}

/// `kind = "tvlqr"`.
pub fn tvlqr(p: &Params) -> Result<Built> {
    let w = lqr_weights(p, Weights::default().q)?;
    let goal = goal(p)?;
    let terminal = match p.get("final") {
        None => None,
        Some(_) => Some(weights4(p, "final", [0.0; 4])?),
    };
    let lqr = design(p.arm, goal, &w, p.control_period);
    let lqr = lqr.or_else(|e| p.loc.at(p.span_of("q"), e))?;
    let start = p.initial.unwrap_or(State::new(HANGING, [0.0; 2]));
    let Some(table) = p.get("plan") else {
        return p.loc.at(
            p.span.clone(),
            "controller kind = \"tvlqr\" needs a [controller.plan] table (the plan to follow)",
        );
    };
    let (problem, plan) = plan_from_table(p, table.get_ref(), start, State::new(goal, [0.0; 2]))?;
    let weights = TvlqrWeights {
        q: w.q,
        r: w.r,
        terminal,
    };
    let c = Tvlqr::along(&problem, &plan, &weights, Some(lqr));
    let c = c.or_else(|e| p.loc.at(p.span_of("plan"), e))?;
    Ok(Built {
        start: Some(start),
        equilibrium: Some(goal),
        ..Built::of(c)?
    })
}

/// One stage of `[controller.plan]`: the table's keys with the stage's on top.
struct PlanStage {
    duration: f64,
    dt: f64,
    integrator: Integrator,
    cost: CostWeights,
    torque_limit: Option<f64>,
    height: Option<HeightCost>,
    max_iterations: usize,
}

/// Look `key` up in the stage, then in the plan table.
fn lookup<'v>(
    stage: Option<&'v toml::Table>,
    plan: &'v toml::Table,
    key: &str,
) -> Option<&'v toml::Value> {
    stage.and_then(|s| s.get(key)).or_else(|| plan.get(key))
}

fn plan_numbers(v: &toml::Value) -> Option<Vec<f64>> {
    let one = |x: &toml::Value| match x {
        toml::Value::Float(f) if f.is_finite() => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match v {
        toml::Value::Array(a) => a.iter().map(one).collect(),
        x => one(x).map(|x| vec![x]),
    }
}

fn read_stage(p: &Params, plan: &toml::Table, stage: Option<&toml::Table>) -> Result<PlanStage> {
    let bad = |key: &str, what: &str| {
        p.loc
            .at::<PlanStage>(p.span_of("plan"), format!("controller.plan.{key}: {what}"))
    };
    for (k, _) in plan.iter().chain(stage.into_iter().flatten()) {
        if !PLAN_KEYS.contains(&k.as_str()) {
            return bad(k, &format!("not a plan key (use {})", PLAN_KEYS.join(", ")));
        }
    }
    let get = |key: &str| lookup(stage, plan, key).map(plan_numbers);
    let one = |key: &str| match get(key) {
        None => Ok(None),
        Some(Some(v)) if v.len() == 1 => Ok(Some(v[0])),
        Some(_) => Err(()),
    };
    let four = |key: &str| match get(key) {
        Some(Some(v)) if v.len() == 4 => Ok([v[0], v[1], v[2], v[3]]),
        _ => Err(()),
    };
    let Ok(Some(duration)) = one("duration") else {
        return bad("duration", "give the horizon (s), a number");
    };
    let Ok(dt) = one("dt") else {
        return bad("dt", "must be a number (s)");
    };
    let Some(dt) = dt.or(p.control_period) else {
        return bad(
            "dt",
            "give the knot spacing (s), or a control_rate for the scenario",
        );
    };
    let integrator = match lookup(stage, plan, "integrator") {
        None => Integrator::Rk4,
        Some(v) => match v.as_str().and_then(Integrator::from_name) {
            Some(i) => i,
            None => {
                return bad(
                    "integrator",
                    "use \"rk4\", \"euler\" or \"semi_implicit_euler\"",
                )
            }
        },
    };
    let Ok(state) = four("state") else {
        return bad(
            "state",
            "give the 4 running state weights [q1, q2, qd1, qd2]",
        );
    };
    let Ok(terminal) = four("final") else {
        return bad("final", "give the 4 final state weights [q1, q2, qd1, qd2]");
    };
    let torque = match get("torque") {
        Some(Some(v)) if v.len() == 1 => [v[0], v[0]],
        Some(Some(v)) if v.len() == 2 => [v[0], v[1]],
        _ => {
            return bad(
                "torque",
                "give the running torque weight, a number or [a, b]",
            )
        }
    };
    let (Ok(limit), Ok(hw), Ok(h), Ok(width), Ok(iters)) = (
        one("torque_limit"),
        one("height_weight"),
        one("height"),
        one("height_width"),
        one("max_iterations"),
    ) else {
        return bad(
            "torque_limit",
            "torque_limit, height_weight, height, height_width and max_iterations are numbers",
        );
    };
    let height = hw.filter(|w| *w > 0.0).map(|weight| HeightCost {
        weight,
        height: h.unwrap_or(0.9 * p.arm.reach() + 0.01),
        width: width.unwrap_or(0.02),
        shape: HeightShape::Huber,
    });
    Ok(PlanStage {
        duration,
        dt,
        integrator,
        cost: CostWeights {
            state,
            torque,
            terminal,
        },
        torque_limit: limit,
        height,
        max_iterations: iters.map_or(500, |n| n.max(1.0) as usize),
    })
}

/// Solve `[controller.plan]` (its stages in turn, each warm-started from the last) from
/// `start` to `goal`; the last stage's problem and plan.
fn plan_from_table(
    p: &Params,
    table: &toml::Value,
    start: State,
    goal: State,
) -> Result<(Problem, Solution)> {
    let Some(plan) = table.as_table() else {
        return p
            .loc
            .at(p.span_of("plan"), "controller.plan must be a table");
    };
    let stages: Vec<Option<&toml::Table>> = match plan.get("stage") {
        None => vec![None],
        Some(toml::Value::Array(a)) if !a.is_empty() => {
            let tables: Option<Vec<&toml::Table>> = a.iter().map(toml::Value::as_table).collect();
            let Some(tables) = tables else {
                return p
                    .loc
                    .at(p.span_of("plan"), "controller.plan.stage: a list of tables");
            };
            tables.into_iter().map(Some).collect()
        }
        Some(_) => {
            return p
                .loc
                .at(p.span_of("plan"), "controller.plan.stage: a list of tables")
        }
    };
    let mut last: Option<(Problem, Solution)> = None;
    for stage in stages {
        let s = read_stage(p, plan, stage)?;
        let warm = last.as_ref().map(|(_, plan)| plan.torques.as_slice());
        last = Some(solve_stage(p, &s, start, goal, warm)?);
    }
    last.map_or_else(
        || p.loc.at(p.span_of("plan"), "controller.plan has no stage"),
        Ok,
    )
}

fn solve_stage(
    p: &Params,
    s: &PlanStage,
    start: State,
    goal: State,
    warm: Option<&[Vec2]>,
) -> Result<(Problem, Solution)> {
    let span = p.span_of("plan");
    let arm = match s.torque_limit {
        None => p.arm.clone(),
        Some(l) => {
            let own = p.arm.torque_limit().unwrap_or([f64::INFINITY; 2]);
            let limit = [l.min(own[0]), l.min(own[1])];
            p.loc
                .lib(span.clone(), p.arm.clone().with_torque_limits(Some(limit)))?
        }
    };
    let knots = (s.duration / s.dt).round();
    let knots = if knots.is_finite() && knots >= 1.0 {
        knots as usize
    } else {
        0
    };
    let problem = Problem::new(arm, s.integrator, s.dt, knots, start, goal, s.cost);
    let mut problem = p.loc.lib(span.clone(), problem)?;
    if let Some(h) = s.height {
        problem = p.loc.lib(span.clone(), problem.with_height_cost(h))?;
    }
    // A longer stage holds the previous plan's last torque (the solver pads it).
    let warm = warm.map(|u| &u[..u.len().min(knots)]);
    let options = Options {
        max_iterations: s.max_iterations,
        ..Options::default()
    };
    let plan = p.loc.lib(span, solve(&problem, warm, &options))?;
    Ok((problem, plan))
}

/// `kind = "mpc"`.
pub fn mpc(p: &Params) -> Result<Built> {
    let need = |key: &str| match p.get(key) {
        Some(v) => p.loc.scalar(&format!("controller.{key}"), v),
        None => p.loc.at(
            p.span.clone(),
            format!("controller kind = \"mpc\" needs {key}"),
        ),
    };
    let (horizon, plan_dt) = (need("horizon")?, need("plan_dt")?);
    let rate = match p.get("control_rate") {
        Some(v) => Some(p.loc.scalar("controller.control_rate", v)?),
        None => p.control_period.map(|t| 1.0 / t),
    };
    let Some(rate) = rate.filter(|r| r.is_finite() && *r > 0.0) else {
        return p.loc.at(
            p.span_of("control_rate"),
            "controller.control_rate: give the re-plans per second (Hz, > 0)",
        );
    };
    let w = lqr_weights(p, [1.0, 1.0, 0.1, 0.1])?;
    let terminal = weights4(p, "final", w.q.map(|v| 100.0 * v))?;
    let iterations = match p.get("iterations") {
        Some(v) => p.loc.scalar("controller.iterations", v)?.max(1.0) as usize,
        None => 3,
    };
    let goal = State::new(goal(p)?, [0.0; 2]);
    let knots = (horizon / plan_dt).round();
    let settings = MpcSettings {
        plan_dt,
        knots: if knots.is_finite() && knots >= 1.0 {
            knots as usize
        } else {
            0
        },
        integrator: Integrator::Rk4,
        goal,
        cost: CostWeights {
            state: w.q,
            torque: w.r,
            terminal,
        },
        iterations,
        first_iterations: 300,
    };
    let start = p.initial.unwrap_or(State::new(HANGING, [0.0; 2]));
    // The first, cold solve starts from the LQR's rollout: from zero torques a long horizon
    // lets the arm fall first, and iLQR then settles on swinging it round.
    let warm = lqr_rollout(p.arm, &w, &settings, start);
    let mpc = Mpc::new(p.arm.clone(), settings, start, warm.as_deref());
    let mpc = mpc.or_else(|e| p.loc.at(p.span_of("horizon"), e))?;
    Ok(Built {
        start: Some(start),
        equilibrium: Some(goal.q),
        ..Built::of(Replanned::new(mpc, 1.0 / rate))?
    })
}

/// The torques of the goal's discrete LQR (period `plan_dt`) rolled out on the model from
/// `start` over the horizon; `None` when the LQR cannot be designed there (then the first
/// solve starts from zero torques).
fn lqr_rollout(arm: &Arm, w: &Weights, s: &MpcSettings, start: State) -> Option<Vec<Vec2>> {
    let lqr = design(arm, s.goal.q, w, Some(s.plan_dt)).ok()?;
    let mut x = start;
    let mut torques = Vec::with_capacity(s.knots);
    for _ in 0..s.knots {
        let tau = arm.saturate(lqr.torque(&x));
        let mut hint = s.plan_dt;
        x = s
            .integrator
            .advance(arm, |_, _| Ok(tau), 0.0, &x, s.plan_dt, &mut hint)
            .ok()?;
        torques.push(tau);
    }
    Some(torques)
}

/// An [`Mpc`] re-planned at its own rate: the simulator's updates between re-plans only
/// follow the current plan with its gains.
struct Replanned {
    mpc: Mpc,
    period: f64,
    next: f64,
    /// The on-line re-plans' times (the cold solve at the start is not one of them).
    timing: SolveTiming,
}

impl Replanned {
    fn new(mpc: Mpc, period: f64) -> Replanned {
        Replanned {
            mpc,
            period,
            next: period,
            timing: SolveTiming::default(),
        }
    }
}

impl Controller for Replanned {
    fn torque(&self, arm: &Arm, t: f64, x: &State, f: Vec2) -> elbow::Result<Vec2> {
        self.mpc.torque(arm, t, x, f)
    }
    fn update(&mut self, arm: &Arm, t: f64, x: &State, f: Vec2, dt: f64) -> elbow::Result<()> {
        // Re-plan when due (within a millionth of a period of rounding in t).
        if t >= self.next - 1e-6 * self.period {
            self.next += self.period;
            let started = std::time::Instant::now();
            self.mpc.update(arm, t, x, f, dt)?;
            let took = started.elapsed().as_secs_f64();
            self.timing.solves += 1;
            self.timing.total_s += took;
            self.timing.worst_s = self.timing.worst_s.max(took);
        }
        Ok(())
    }
    fn joint_reference(&self, arm: &Arm, t: f64) -> Option<Vec2> {
        self.mpc.joint_reference(arm, t)
    }
    fn equilibrium(&self) -> Option<Vec2> {
        self.mpc.equilibrium()
    }
    fn solve_timing(&self) -> Option<(SolveTiming, f64)> {
        Some((self.timing, self.period))
    }
}
