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
//! trajectory = "plan/trajectory.csv" # the plan to follow, made by `elbow plan` (beside the
//!                           #   scenario; its gains columns unused) — or, instead:
//! [controller.plan]         # the plan, solved when the scenario is read
//! duration = 2.0            # horizon (s); dt = the control period unless given
//! state = [0, 0, 0.01, 0.01] # running weights on (q1, q2, q̇1, q̇2) (angle errors wrapped)
//! torque = 1.0              # running torque weight(s)
//! final = [1e4, 1e4, 1e3, 1e3]
//! torque_limit = 6.0        # optional: the plan's own limit (N·m), at most the arm's
//! height_weight = 0.0       # optional: the price per second of the tip below `height`
//! height_shape = "huber"    # optional: "huber" (deficit, m) or "step" (a smoothed indicator)
//! torque_abs = 0.0          # optional: running price of |τ| (smoothed), per N·m·s
//! power_abs = 0.0           # optional: running price of |q̇ τ| (smoothed), per J
//! abs_width = 0.05          # optional: their smoothing width ε (N·m and W)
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
use super::plan_file;
use super::underactuated::numbers;
use crate::error::Result;
use elbow::control::mpc::{Mpc, MpcSettings, SolveTiming};
use elbow::control::tvlqr::{Tvlqr, TvlqrWeights};
use elbow::control::Controller;
use elbow::lqr::{design, Weights, UPRIGHT};
use elbow::plan::{
    solve, AbsCost, CostWeights, HeightCost, HeightShape, Options, Problem, Solution, Stop,
};
use elbow::{Arm, Integrator, State, Vec2};
use std::f64::consts::FRAC_PI_2;

/// The keys `kind = "tvlqr"` takes.
pub const TVLQR_KEYS: &[&str] = &["q", "r", "final", "goal", "plan", "trajectory"];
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
    "height_shape",
    "torque_abs",
    "power_abs",
    "abs_width",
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
    let goal_state = State::new(goal, [0.0; 2]);
    let (problem, plan) = match (p.get("plan"), p.get("trajectory")) {
        (Some(table), None) => {
            let start = p.initial.unwrap_or(State::new(HANGING, [0.0; 2]));
            plan_from_table(p, table.get_ref(), start, goal_state)?
        }
        (None, Some(file)) => plan_from_file(p, file, goal_state)?,
        (Some(_), Some(_)) => {
            return p.loc.at(
                p.span_of("trajectory"),
                "controller: give either trajectory or a [controller.plan] table, not both",
            )
        }
        (None, None) => return p.loc.at(
            p.span.clone(),
            "controller kind = \"tvlqr\" needs the plan to follow: trajectory = \"DIR/trajectory.csv\" (from `elbow plan`) or a [controller.plan] table",
        ),
    };
    // Without an [initial] table the run starts where the plan does.
    let start = p.initial.unwrap_or(plan.states[0]);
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

/// `trajectory = "FILE"`: the plan of an `elbow plan` run (`super::plan_file`), read through
/// the scenario's source (relative to the scenario's folder), checked against the scenario:
/// its knot spacing a whole multiple of the control period, no torque at a joint the arm
/// does not drive nor beyond its limits. The problem around it (for the Riccati recursion)
/// has the scenario's arm and RK4 at the plan's spacing. Its dynamics are not checked
/// against the arm: following a plan made for a slightly different model is the point.
fn plan_from_file(
    p: &Params,
    file: &toml::Spanned<toml::Value>,
    goal: State,
) -> Result<(Problem, Solution)> {
    let span = file.span();
    let Some(name) = file.get_ref().as_str() else {
        return p.loc.at(
            span,
            "controller.trajectory must be a string: the path of a trajectory.csv",
        );
    };
    let path = p.inputs.base.join(name);
    let text = p
        .inputs
        .source
        .read(&path)
        .or_else(|e| p.loc.at(span.clone(), e))?;
    let at = |msg: String| {
        p.loc.at(
            span.clone(),
            format!("controller.trajectory = {name:?}: {msg}"),
        )
    };
    let f = match plan_file::parse(&text) {
        Ok(f) => f,
        Err(e) => return at(e),
    };
    if let Some(period) = p.control_period {
        let ratio = f.dt / period;
        if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 {
            return at(format!(
                "its knots are {} s apart, but the controller runs every {period} s: plan with a dt that is a whole multiple of the control period",
                f.dt
            ));
        }
    }
    if let Some(msg) = torque_mismatch(p.arm, &f.torques) {
        return at(msg);
    }
    let problem = Problem::new(
        p.arm.clone(),
        Integrator::Rk4,
        f.dt,
        f.torques.len(),
        f.states[0],
        goal,
        CostWeights {
            state: [0.0; 4],
            torque: [0.0; 2],
            terminal: [0.0; 4],
        },
    );
    let problem = p.loc.lib(span, problem)?;
    let n = f.torques.len();
    let plan = Solution {
        states: f.states,
        torques: f.torques,
        gains: vec![[[0.0; 4]; 2]; n],
        cost: f64::NAN,
        iterations: 0,
        stop: Stop::Converged,
        final_error: f64::NAN,
    };
    Ok((problem, plan))
}

/// Why a plan's torques cannot be this arm's: a torque at a joint without a motor, or one
/// beyond the limit (a plan made for another arm).
fn torque_mismatch(arm: &Arm, torques: &[Vec2]) -> Option<String> {
    let limit = arm.torque_limit().unwrap_or([f64::INFINITY; 2]);
    let act = arm.actuated();
    for (k, u) in torques.iter().enumerate() {
        for i in 0..2 {
            if !act[i] && u[i] != 0.0 {
                return Some(format!(
                    "row {} gives tau{} = {} but joint {} of this arm has no motor: the plan was made for another arm",
                    k + 1,
                    i + 1,
                    u[i],
                    i + 1
                ));
            }
            if u[i].abs() > limit[i] * (1.0 + 1e-12) {
                return Some(format!(
                    "row {} gives |tau{}| = {} above this arm's limit {} N·m: the plan was made for another arm",
                    k + 1,
                    i + 1,
                    u[i].abs(),
                    limit[i]
                ));
            }
        }
    }
    None
}

/// One stage of `[controller.plan]`: the table's keys with the stage's on top.
struct PlanStage {
    duration: f64,
    dt: f64,
    integrator: Integrator,
    cost: CostWeights,
    torque_limit: Option<f64>,
    height: Option<HeightCost>,
    abs: Option<AbsCost>,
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
    let (shape, abs) = read_shape_and_abs(p, plan, stage)?;
    let height = hw.filter(|w| *w > 0.0).map(|weight| HeightCost {
        weight,
        height: h.unwrap_or(0.9 * p.arm.reach() + 0.01),
        width: width.unwrap_or(0.02),
        shape,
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
        abs,
        max_iterations: iters.map_or(500, |n| n.max(1.0) as usize),
    })
}

/// A stage's `height_shape` (default Huber) and its absolute-value prices `torque_abs`,
/// `power_abs` with their width `abs_width` (none when both prices are 0 or absent).
fn read_shape_and_abs(
    p: &Params,
    plan: &toml::Table,
    stage: Option<&toml::Table>,
) -> Result<(HeightShape, Option<AbsCost>)> {
    let bad = |key: &str, what: &str| {
        p.loc
            .at(p.span_of("plan"), format!("controller.plan.{key}: {what}"))
    };
    let shape = match lookup(stage, plan, "height_shape").map(|v| v.as_str()) {
        None | Some(Some("huber")) => HeightShape::Huber,
        Some(Some("step")) => HeightShape::Step,
        Some(_) => return bad("height_shape", "use \"huber\" or \"step\""),
    };
    let mut v = [0.0, 0.0, 0.05];
    for (slot, key) in v.iter_mut().zip(["torque_abs", "power_abs", "abs_width"]) {
        match lookup(stage, plan, key).map(plan_numbers) {
            None => {}
            Some(Some(x)) if x.len() == 1 => *slot = x[0],
            Some(_) => return bad(key, "must be a number"),
        }
    }
    let [torque, power, width] = v;
    let abs = (torque > 0.0 || power > 0.0).then_some(AbsCost {
        torque,
        power,
        torque_width: width,
        power_width: width,
    });
    Ok((shape, abs))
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
    if let Some(a) = s.abs {
        problem = p.loc.lib(span.clone(), problem.with_abs_cost(a))?;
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
