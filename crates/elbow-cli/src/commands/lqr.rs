//! `elbow lqr [--at upright|Q1,Q2] [--q Q1 Q2 Q3 Q4] [--r R...] [--dt DT]` →
//! `{"equilibrium":[q1,q2],"K":[[...]],"S":[[...]],"closed_loop_eigenvalues":[[re,im],...]}`.
//!
//! The LQR of the arm's linearisation about an equilibrium (library: `elbow::lqr::design`).
//! `K` has one row per actuated joint (4 columns: `q1, q2, q̇1, q̇2`), `S` is 4×4; both are
//! for the relative-angle state in radians whatever `--deg`/`--absolute` say (the
//! equilibrium is printed in the user's units). With `--dt` the design is discrete-time
//! (zero-order hold) and the eigenvalues are those of `Ad − Bd K` (`|z| < 1`).

use crate::context::{finite, sig, Context};
use crate::error::{CliError, CliResult};
use elbow::lqr::{design, Weights, UPRIGHT};
use serde_json::json;

const AFTER_HELP: &str = "Defaults (Drake's acrobot example; they stabilise the presets upright, acrobot \
and pendubot included): --at upright (q = (pi/2, 0)), --q 10 10 1 1, --r 1, continuous time.\n\
K and S are for the state (q1, q2, qd1, qd2) in radians, q2 relative, whatever --deg/--absolute say.";

#[derive(clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// The equilibrium: `upright` or `Q1,Q2` (angles in the user's units and convention).
    #[arg(long, default_value = "upright", allow_hyphen_values = true)]
    pub at: String,
    /// Diagonal state weights for q1, q2, qd1, qd2 (each >= 0).
    #[arg(long, num_args = 4, value_names = ["Q1", "Q2", "Q3", "Q4"], value_parser = finite,
          default_values_t = [10.0, 10.0, 1.0, 1.0])]
    pub q: Vec<f64>,
    /// Torque weights, one per actuated joint (a single value applies to all; each > 0).
    #[arg(long, num_args = 1..=2, value_name = "R", value_parser = finite, default_values_t = [1.0])]
    pub r: Vec<f64>,
    /// Control period (s) for a discrete-time design with a zero-order hold.
    #[arg(long, value_parser = finite)]
    pub dt: Option<f64>,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let arm = &ctx.arm;
    let at = parse_at(ctx, &a.at)?;
    let act = arm.actuated();
    let weights = Weights::for_arm(arm, [a.q[0], a.q[1], a.q[2], a.q[3]], &a.r).map_err(|_| {
        CliError::input(format!(
            "--r takes one weight per actuated joint ({} here) or a single value for all; got {}",
            arm.actuated_count(),
            a.r.len()
        ))
    })?;
    let d = design(arm, at, &weights, a.dt)?;
    let k: Vec<[f64; 4]> = (0..2).filter(|i| act[*i]).map(|i| d.k()[i]).collect();
    let eig = d.closed_loop_eigenvalues;
    if ctx.json {
        ctx.print_json(&json!({
            "equilibrium": ctx.q_out(d.equilibrium),
            "K": k,
            "S": d.s(),
            "closed_loop_eigenvalues": eig,
        }));
        return Ok(());
    }
    let eq = ctx.q_out(d.equilibrium);
    let u = ctx.angle_unit();
    println!(
        "equilibrium q = ({}, {}) {u}, holding torque tau_eq = ({}, {}) N m",
        sig(eq[0]),
        sig(eq[1]),
        sig(d.tau_eq[0]),
        sig(d.tau_eq[1])
    );
    match a.dt {
        None => println!("continuous-time LQR, law tau = tau_eq - K (x - x_eq)"),
        Some(dt) => println!(
            "discrete-time LQR for a {} s zero-order hold, law tau = tau_eq - K (x - x_eq)",
            sig(dt)
        ),
    }
    println!("K (N m per rad, per rad/s; columns q1 q2 qd1 qd2):");
    for (i, row) in (0..2).filter(|i| act[*i]).zip(&k) {
        println!("  tau{} {}", i + 1, row_text(row));
    }
    println!("S:");
    for row in d.s() {
        println!("  {}", row_text(row));
    }
    let which = if a.dt.is_some() {
        "eigenvalues z of Ad - Bd K"
    } else {
        "closed-loop eigenvalues (1/s)"
    };
    let list: Vec<String> = eig
        .iter()
        .map(|l| {
            format!(
                "{} {} {}i",
                sig(l[0]),
                if l[1] < 0.0 { "-" } else { "+" },
                sig(l[1].abs())
            )
        })
        .collect();
    println!("{which}: {}", list.join(", "));
    println!("Riccati relative residual {:e}", d.riccati.residual);
    Ok(())
}

fn row_text(row: &[f64; 4]) -> String {
    row.iter()
        .map(|v| format!("{:>14}", format!("{v:.6e}")))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `upright` or `Q1,Q2` in the user's units → radians, relative convention.
fn parse_at(ctx: &Context, s: &str) -> CliResult<[f64; 2]> {
    if s.trim() == "upright" {
        return Ok(UPRIGHT);
    }
    let bad = || CliError::input(format!("--at {s}: give 'upright' or two angles 'Q1,Q2'"));
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 2 {
        return Err(bad());
    }
    let q1 = finite(parts[0]).map_err(|e| CliError::input(format!("--at: {e}")))?;
    let q2 = finite(parts[1]).map_err(|e| CliError::input(format!("--at: {e}")))?;
    Ok(ctx.q_in([q1, q2]))
}
