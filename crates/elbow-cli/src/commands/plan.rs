//! `elbow plan PROBLEM.toml --out DIR [--json] [--init trajectory.csv]`: trajectory
//! optimisation by iLQR / box-DDP (library: `elbow::plan`).
//!
//! The problem file:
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
//! ```
//!
//! Writes `DIR/trajectory.csv` (`t,q1,q2,qd1,qd2,tau1,tau2`, then the gains
//! `k1_q1..k1_qd2,k2_q1..k2_qd2` of `τ = τ_k − K_k (x − x_k)`; row k's torque is held over
//! `[t_k, t_{k+1}]`; the last row is the final state, with zero torque and gains) and
//! `DIR/plan.json` (`{"cost","iterations","converged","solve_time_s","final_error","reason",
//! "knots"}`, also on stdout with `--json`). A plan that does not converge is still written;
//! the exit status is then 3.

use crate::context::Context;
use crate::error::{CliError, CliResult, ErrorKind};
use elbow::integrate::Integrator;
use elbow::plan::{CostWeights, Options, Problem, Solution, Solver};
use elbow::{Arm, State};
use elbow_scenario::output::OutputDir;
use elbow_scenario::parse_arm;
use elbow_scenario::source::read_text;
use serde::Deserialize;
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
#[command(after_help = "Examples:\n  elbow plan swingup.toml --out plan\n  \
    elbow plan swingup.toml --out plan2 --init plan/trajectory.csv --json")]
pub struct Args {
    /// The problem (TOML; see `elbow plan --help` for its keys).
    pub problem: PathBuf,
    /// Output folder for trajectory.csv and plan.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Warm start: a trajectory.csv whose tau1,tau2 columns are the initial torques.
    #[arg(long, value_name = "trajectory.csv")]
    pub init: Option<PathBuf>,
}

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
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let name = a.problem.display().to_string();
    let text = read_text(&a.problem)?;
    let spec: ProblemSpec =
        toml::from_str(&text).map_err(|e| elbow_scenario::text::toml_error(&name, &text, &e))?;
    let base = a.problem.parent().unwrap_or(Path::new("."));
    let arm = if ctx.arm_given {
        ctx.arm.clone()
    } else {
        problem_arm(&name, spec.arm.as_ref(), base)?
    };
    let (problem, options) = build(&name, &spec, arm)?;
    let init = a.init.as_deref().map(read_init).transpose()?;
    let started = std::time::Instant::now();
    let plan = Solver::new(problem.knots())
        .solve(&problem, init.as_deref(), &options)
        .map_err(|e| CliError::input(format!("{name}: {e}")))?;
    let solve_time = started.elapsed().as_secs_f64();
    let report = json!({
        "cost": plan.cost,
        "iterations": plan.iterations,
        "converged": plan.converged(),
        "solve_time_s": solve_time,
        "final_error": plan.final_error,
        "reason": plan.stop.reason(),
        "knots": problem.knots(),
    });
    let mut out = OutputDir::claim(&a.out)?;
    out.put("trajectory.csv", trajectory_csv(&problem, &plan).as_bytes())?;
    out.put("plan.json", format!("{report:#}\n").as_bytes())?;
    out.commit()?;
    if ctx.json {
        ctx.print_json(&report);
    } else {
        println!(
            "{}: {} knots, cost {:.6e}, {} iterations in {:.1} ms, final error {:.3e}",
            if plan.converged() {
                "converged"
            } else {
                "not converged"
            },
            problem.knots(),
            plan.cost,
            plan.iterations,
            solve_time * 1e3,
            plan.final_error
        );
        println!("{}", plan.stop.reason());
        println!("wrote {}/trajectory.csv, plan.json", a.out.display());
    }
    if plan.converged() {
        Ok(())
    } else {
        Err(CliError::new(ErrorKind::Diverged, ""))
    }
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
    }
    Ok((problem, options))
}

/// The CSV of a plan (module docs for the columns).
fn trajectory_csv(problem: &Problem, plan: &Solution) -> String {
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
pub fn read_init(path: &Path) -> CliResult<Vec<[f64; 2]>> {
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
