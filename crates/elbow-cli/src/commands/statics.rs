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
    #[arg(long, num_args = 2, value_names = ["FX", "FY"], value_parser = finite, allow_hyphen_values = true, required = true)]
    pub force: Vec<f64>,
    /// Also hold the links up against gravity: add g(q).
    #[arg(long)]
    pub with_gravity: bool,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let q = ctx.q_in(a.q.get());
    let f = [a.force[0], a.force[1]];
    let tau = if ctx.absolute {
        joint_torques_absolute(&ctx.arm, elbow::angles::to_absolute(q), f, a.with_gravity)?
    } else {
        joint_torques(&ctx.arm, q, f, a.with_gravity)?
    };
    finite_result(
        &format!("statics {} --force {}", typed(&a.q.get()), typed(&a.force)),
        &tau,
    )?;
    if ctx.json {
        ctx.print_json(&json!({ "tau": tau }));
    } else if ctx.absolute {
        println!(
            "tau_abs = {} N m  (generalised forces of the absolute angles: [tau1 - tau2, tau2])",
            pair(tau)
        );
    } else {
        println!("tau = {} N m", pair(tau));
    }
    Ok(())
}
