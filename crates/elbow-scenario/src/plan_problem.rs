//! The trajectory-optimisation problem file (`elbow plan PROBLEM.toml`, Python's
//! `elbow.plan`) and the files a plan is written as: one reading for every front end.
//!
//! The problem file (keys and defaults; docs/cli.md has the full description):
//! ```toml
//! arm = "dfki-acrobot"          # preset, file (beside the problem), or an inline [arm] table
//! dt = 0.01                     # knot spacing, s
//! duration = 4.0                # horizon, s (knots = duration / dt)
//! integrator = "rk4"            # rk4 | euler | semi_implicit_euler
//! [start]
//! q = [-1.5707963267948966, 0.0]
//! qd = [0.0, 0.0]
//! [goal]
//! q = [1.5707963267948966, 0.0]
//! qd = [0.0, 0.0]
//! [cost]                        # J = Σ dt (eᵀ diag(state) e + τᵀ diag(torque) τ) + e_Nᵀ diag(final) e_N
//! state = [1.0, 1.0, 0.1, 0.1]  # angle errors wrapped to (-π, π]
//! torque = [0.1, 0.1]
//! final = [1000.0, 1000.0, 100.0, 100.0]
//! [solver]                      # optional
//! max_iterations = 300
//! tolerance = 1e-7              # relative cost decrease that counts as converged
//! goal_tolerance = 0.01         # ‖e_N‖ within which the goal counts as reached
//! regularisation = "control"    # control | crocoddyl (μ also on V_xx, lowered after full steps)
//! regularisation_start = 1.0    # crocoddyl only: the first iteration's μ
//! ```
//!
//! A plan is written as `trajectory.csv` ([`trajectory_csv`]: `t,q1,q2,qd1,qd2,tau1,tau2`,
//! then the gains `k1_q1..k1_qd2,k2_q1..k2_qd2` of `τ = τ_k − K_k (x − x_k)`; row k's torque
//! is held over `[t_k, t_{k+1}]`; the last row is the final state, with zero torque and
//! gains) and `plan.json` ([`report`]: `{"cost","iterations","converged","solve_time_s",
//! "final_error","reason","knots"}`).

use crate::error::{Error as CliError, Result as CliResult};
use crate::parse_arm;
use crate::source::read_text;
use elbow::integrate::Integrator;
use elbow::plan::{CostWeights, Options, Problem, Regularisation, Solution};
use elbow::{Arm, State, Vec2};
use serde::Deserialize;
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProblemSpec {
    arm: Option<toml::Value>,
    dt: f64,
    duration: f64,
    integrator: Option<String>,
    start: StateSpec,
    goal: StateSpec,
    cost: CostSpec,
    solver: Option<SolverSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateSpec {
    q: [f64; 2],
    qd: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CostSpec {
    state: [f64; 4],
    torque: [f64; 2],
    #[serde(rename = "final")]
    terminal: [f64; 4],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SolverSpec {
    max_iterations: Option<usize>,
    tolerance: Option<f64>,
    goal_tolerance: Option<f64>,
    regularisation: Option<String>,
    regularisation_start: Option<f64>,
}

/// The problem file's text `text` (named `name` in messages; an `arm = "FILE"` is read
/// from `base`), built into a validated problem and the solver's options. `arm`, when
/// given, replaces the file's arm (the CLI's `--arm`).
///
/// Errors: [`crate::ErrorKind::Input`], one line naming the key to change (`NAME:LINE:COL`
/// for TOML syntax and unknown keys).
pub fn parse(
    name: &str,
    text: &str,
    base: &Path,
    arm: Option<&Arm>,
) -> CliResult<(Problem, Options)> {
    let spec: ProblemSpec =
        toml::from_str(text).map_err(|e| crate::text::toml_error(name, text, &e))?;
    let arm = match arm {
        Some(a) => a.clone(),
        None => problem_arm(name, spec.arm.as_ref(), base)?,
    };
    build(name, &spec, arm)
}

/// `plan.json`: `{"cost","iterations","converged","solve_time_s","final_error","reason",
/// "knots"}` (cost dimensionless, `solve_time_s` s, `final_error` the norm of the final
/// wrapped error `‖e_N‖₂`).
pub fn report(problem: &Problem, plan: &Solution, solve_time_s: f64) -> serde_json::Value {
    json!({
        "cost": plan.cost,
        "iterations": plan.iterations,
        "converged": plan.converged(),
        "solve_time_s": solve_time_s,
        "final_error": plan.final_error,
        "reason": plan.stop.reason(),
        "knots": problem.knots(),
    })
}

/// `arm = "..."` (a file beside the problem, else a preset) or an inline `[arm]` table.
fn problem_arm(name: &str, arm: Option<&toml::Value>, base: &Path) -> CliResult<Arm> {
    match arm {
        None => Ok(Arm::default()),
        Some(toml::Value::String(s)) => {
            let path = base.join(s);
            if path.is_file() {
                let t = read_text(&path)?;
                return parse_arm(&path.display().to_string(), &t);
            }
            Arm::preset_named(s).ok_or_else(|| {
                CliError::input(format!(
                    "{name}: arm = \"{s}\": no such file beside the problem, and not a preset ({})",
                    Arm::PRESET_NAMES.join(", ")
                ))
            })
        }
        Some(toml::Value::Table(t)) => {
            let text =
                toml::to_string(t).map_err(|e| CliError::input(format!("{name}: [arm]: {e}")))?;
            parse_arm(&format!("{name} [arm]"), &text)
        }
        Some(_) => Err(CliError::input(format!(
            "{name}: arm must be a preset name, a file name or an [arm] table"
        ))),
    }
}

fn build(name: &str, s: &ProblemSpec, arm: Arm) -> CliResult<(Problem, Options)> {
    let bad = |m: String| CliError::input(format!("{name}: {m}"));
    let integ_name = s.integrator.as_deref().unwrap_or("rk4");
    let integrator = match Integrator::from_name(integ_name) {
        Some(i @ (Integrator::Rk4 | Integrator::Euler | Integrator::SemiImplicitEuler)) => i,
        _ => {
            return Err(bad(format!(
                "integrator = \"{integ_name}\": use rk4, euler or semi_implicit_euler"
            )))
        }
    };
    if !(s.dt.is_finite() && s.dt > 0.0) {
        return Err(bad(format!("dt = {}: must be finite and > 0 (s)", s.dt)));
    }
    if !(s.duration.is_finite() && s.duration > 0.0) {
        return Err(bad(format!(
            "duration = {}: must be finite and > 0 (s)",
            s.duration
        )));
    }
    let ratio = s.duration / s.dt;
    let knots = if (ratio - ratio.round()).abs() <= 1e-9 * ratio.max(1.0) {
        ratio.round()
    } else {
        ratio.ceil()
    };
    if knots > elbow::plan::MAX_KNOTS as f64 {
        return Err(bad(format!(
            "duration / dt = {knots} knots: at most {}; use a larger dt",
            elbow::plan::MAX_KNOTS
        )));
    }
    let state = |st: &StateSpec| State::new(st.q, st.qd.unwrap_or([0.0; 2]));
    let cost = CostWeights {
        state: s.cost.state,
        torque: s.cost.torque,
        terminal: s.cost.terminal,
    };
    let problem = Problem::new(
        arm,
        integrator,
        s.dt,
        knots as usize,
        state(&s.start),
        state(&s.goal),
        cost,
    )
    .map_err(|e| bad(e.to_string()))?;
    let mut options = Options::default();
    if let Some(sv) = &s.solver {
        options.max_iterations = sv
            .max_iterations
            .unwrap_or(options.max_iterations)
            .min(100_000);
        for (v, slot, key) in [
            (sv.tolerance, &mut options.tolerance, "solver.tolerance"),
            (
                sv.goal_tolerance,
                &mut options.goal_tolerance,
                "solver.goal_tolerance",
            ),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(format!("{key} = {v}: must be finite and > 0")));
                }
                *slot = v;
            }
        }
        options.regularisation = regularisation(sv).map_err(bad)?;
    }
    Ok((problem, options))
}

/// `[solver] regularisation` and `regularisation_start` as the solver's scheme.
fn regularisation(sv: &SolverSpec) -> std::result::Result<Regularisation, String> {
    let start = sv.regularisation_start.unwrap_or(1.0);
    if !(start.is_finite() && start >= 0.0) {
        return Err(format!(
            "solver.regularisation_start = {start}: must be finite and >= 0"
        ));
    }
    match (sv.regularisation.as_deref(), sv.regularisation_start) {
        (None | Some("control"), None) => Ok(Regularisation::Control),
        (Some("crocoddyl"), _) => Ok(Regularisation::Crocoddyl { start }),
        (None | Some("control"), Some(_)) => {
            Err("solver.regularisation_start needs solver.regularisation = \"crocoddyl\"".into())
        }
        (Some(other), _) => Err(format!(
            "solver.regularisation = \"{other}\": use \"control\" or \"crocoddyl\""
        )),
    }
}

/// The CSV of a plan (module docs for the columns).
pub fn trajectory_csv(problem: &Problem, plan: &Solution) -> String {
    let mut s = String::from("t,q1,q2,qd1,qd2,tau1,tau2");
    for j in 1..=2 {
        for c in ["q1", "q2", "qd1", "qd2"] {
            let _ = write!(s, ",k{j}_{c}");
        }
    }
    s.push('\n');
    for (k, x) in plan.states.iter().enumerate() {
        let (u, g) = match (plan.torques.get(k), plan.gains.get(k)) {
            (Some(u), Some(g)) => (*u, *g),
            _ => ([0.0; 2], [[0.0; 4]; 2]),
        };
        let t = k as f64 * problem.dt();
        let _ = write!(
            s,
            "{t:?},{:?},{:?},{:?},{:?},{:?},{:?}",
            x.q[0], x.q[1], x.qd[0], x.qd[1], u[0], u[1]
        );
        for v in g.iter().flatten() {
            let _ = write!(s, ",{v:?}");
        }
        s.push('\n');
    }
    s
}

/// The `tau1,tau2` columns of a trajectory CSV (found by the header's names).
pub fn read_init(path: &Path) -> CliResult<Vec<Vec2>> {
    let text = read_text(path)?;
    let name = path.display();
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    let col = |c: &str| header.iter().position(|h| *h == c);
    let (Some(i1), Some(i2)) = (col("tau1"), col("tau2")) else {
        return Err(CliError::input(format!(
            "--init {name}: the header needs tau1 and tau2 columns"
        )));
    };
    let mut out = Vec::new();
    for (n, line) in lines.enumerate() {
        let v: Vec<&str> = line.split(',').collect();
        let get = |i: usize| {
            v.get(i)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|x| x.is_finite())
        };
        match (get(i1), get(i2)) {
            (Some(a), Some(b)) => out.push([a, b]),
            _ => {
                return Err(CliError::input(format!(
                    "--init {name} line {}: tau1, tau2 must be finite numbers",
                    n + 2
                )))
            }
        }
    }
    Ok(out)
}
