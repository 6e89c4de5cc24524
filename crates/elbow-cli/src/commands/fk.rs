//! `elbow fk Q1 Q2` → `{"elbow":[x,y],"tip":[x,y]}`.

use crate::context::{finite_result, pair, typed, Context, Joints};
use crate::error::CliResult;
use serde_json::json;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub q: Joints,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let q = ctx.q_in(a.q.get());
    let p = elbow::forward_kinematics(&ctx.arm, q);
    finite_result(
        &format!("fk {}", typed(&a.q.get())),
        &[p.elbow[0], p.elbow[1], p.tip[0], p.tip[1]],
    )?;
    if ctx.json {
        ctx.print_json(&json!({"elbow": p.elbow, "tip": p.tip}));
    } else {
        println!("elbow {} m", pair(p.elbow));
        println!("tip   {} m", pair(p.tip));
    }
    Ok(())
}
