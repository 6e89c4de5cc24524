//! `elbow plan PROBLEM.toml --out DIR [--json] [--init trajectory.csv]`: trajectory
//! optimisation by iLQR / box-DDP (library: `elbow::plan`).
//!
//! The problem file (read by `elbow_scenario::plan_problem`, shared with Python's `elbow.plan`):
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
//! regularisation = "control"    # control | crocoddyl (crocoddyl's μ scheme; below)
//! regularisation_start = 1.0    # crocoddyl only: the first iteration's μ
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
use elbow::plan::Solver;
use elbow_scenario::output::OutputDir;
use elbow_scenario::plan_problem;
use elbow_scenario::source::read_text;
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

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let name = a.problem.display().to_string();
    let text = read_text(&a.problem)?;
    let base = a.problem.parent().unwrap_or(Path::new("."));
    let arm = ctx.arm_given.then_some(&ctx.arm);
    let (problem, options) = plan_problem::parse(&name, &text, base, arm)?;
    let init = a.init.as_deref().map(read_init).transpose()?;
    let started = std::time::Instant::now();
    let plan = Solver::new(problem.knots())
        .solve(&problem, init.as_deref(), &options)
        .map_err(|e| CliError::input(format!("{name}: {e}")))?;
    let solve_time = started.elapsed().as_secs_f64();
    let report = plan_problem::report(&problem, &plan, solve_time);
    let mut out = OutputDir::claim(&a.out)?;
    out.put(
        "trajectory.csv",
        plan_problem::trajectory_csv(&problem, &plan).as_bytes(),
    )?;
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

/// The `tau1,tau2` columns of a trajectory CSV (found by the header's names).
pub fn read_init(path: &Path) -> CliResult<Vec<[f64; 2]>> {
    plan_problem::read_init(path)
}
