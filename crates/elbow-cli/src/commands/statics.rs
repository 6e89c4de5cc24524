//! `elbow statics Q1 Q2 --force FX FY [--with-gravity]` → `{"tau":[t1,t2]}`.
//!
//! `F` is the force the tip exerts on its surroundings (N); `τ = Jᵀ F (+ g(q))`. With
//! `--absolute`, the output is the pair of generalised forces of the absolute angles,
//! `[τ1 − τ2, τ2]`.

use crate::context::{finite, finite_result, pair, typed, Context, Joints};
use crate::error::CliResult;
use elbow::statics::{joint_torques, joint_torques_absolute};
use serde_json::json;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub q: Joints,
    /// Force the tip exerts on its surroundings (N).
    #[arg(long, num_args = 2, value_names = ["FX", "FY"], value_parser = finite, required = true)]
    pub force: Vec<f64>,
    /// Make `tau` include the gravity load g(q) (the text and JSON show both parts and the
    /// sum either way).
    #[arg(long)]
    pub with_gravity: bool,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let q = ctx.q_in(a.q.get());
    let f = [a.force[0], a.force[1]];
    // Jᵀ F, the gravity load g(q) and their sum, in the convention asked for.
    let (jt_f, total) = if ctx.absolute {
        let theta = elbow::angles::to_absolute(q);
        (
            joint_torques_absolute(&ctx.arm, theta, f, false)?,
            joint_torques_absolute(&ctx.arm, theta, f, true)?,
        )
    } else {
        (
            joint_torques(&ctx.arm, q, f, false)?,
            joint_torques(&ctx.arm, q, f, true)?,
        )
    };
    let gravity = [total[0] - jt_f[0], total[1] - jt_f[1]];
    let tau = if a.with_gravity { total } else { jt_f };
    finite_result(
        &format!("statics {} --force {}", typed(&a.q.get()), typed(&a.force)),
        &[jt_f[0], jt_f[1], total[0], total[1]],
    )?;
    if ctx.json {
        ctx.print_json(&json!({ "tau": tau, "jt_f": jt_f, "gravity": gravity, "total": total }));
        return Ok(());
    }
    let name = if ctx.absolute {
        "tau_abs (generalised forces of the absolute angles: [tau1 - tau2, tau2])"
    } else {
        "tau"
    };
    let what = if a.with_gravity {
        "J^T F + g(q)"
    } else {
        "J^T F"
    };
    println!("{name} = {} N m  ({what})", pair(tau));
    println!(
        "  J^T F         = {} N m  (the tip's force alone)",
        pair(jt_f)
    );
    println!(
        "  gravity g(q)  = {} N m  (holding the links up)",
        pair(gravity)
    );
    println!(
        "  sum           = {} N m  (what the motors hold in this pose)",
        pair(total)
    );
    Ok(())
}
