//! `elbow ik X Y [--branch up|down|both] [--near Q1 Q2]` →
//! `{"solutions":[{"branch":"up","q":[q1,q2]}, ...]}`.

use crate::context::{finite, pair, Context};
use crate::error::{CliError, CliResult};
use elbow::angles::wrap_angle;
use elbow::{ik_all, ik_near, ElbowBranch};
use serde_json::json;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Branch {
    Up,
    Down,
    Both,
}

#[derive(clap::Args)]
pub struct Args {
    /// Target x (m).
    #[arg(value_parser = finite, allow_hyphen_values = true)]
    pub x: f64,
    /// Target y (m).
    #[arg(value_parser = finite, allow_hyphen_values = true)]
    pub y: f64,
    /// Which elbow branch: up (elbow counter-clockwise of the base-tip line, q2 < 0),
    /// down (q2 > 0) or both.
    #[arg(long, value_enum, default_value = "both")]
    pub branch: Branch,
    /// Return only the solution nearest this configuration (overrides --branch).
    #[arg(long, num_args = 2, value_names = ["Q1", "Q2"], value_parser = finite)]
    pub near: Option<Vec<f64>>,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let target = [a.x, a.y];
    let sols: Vec<(ElbowBranch, [f64; 2])> = if let Some(near) = &a.near {
        let s = ik_near(&ctx.arm, target, ctx.q_in([near[0], near[1]]))?;
        // The library keeps the solution next to the reference (continuity along a path);
        // the command answers with the angles in (-pi, pi]: the same pose, whatever the
        // reference (a reference of 1e300 rad would otherwise be echoed back, far from any
        // sane angle, and lose the digits that reach the target).
        let q = ik_all(&ctx.arm, target)
            .ok()
            .and_then(|all| {
                all.as_slice()
                    .iter()
                    .find(|c| c.branch == s.branch)
                    .map(|c| c.q)
            })
            .unwrap_or(s.q);
        vec![(s.branch, [wrap_angle(q[0]), wrap_angle(q[1])])]
    } else {
        let all = ik_all(&ctx.arm, target).map_err(|e| match e {
            elbow::Error::TargetAtBase => CliError::input(
                "target is the base and l1 = l2: every q1 with q2 = pi reaches it; add --near Q1 Q2 to pick the one nearest a configuration",
            ),
            e => e.into(),
        })?;
        let list = all.as_slice();
        let keep = |b: ElbowBranch| match a.branch {
            Branch::Both => true,
            Branch::Up => b == ElbowBranch::Up || list.len() == 1,
            Branch::Down => b == ElbowBranch::Down || list.len() == 1,
        };
        list.iter()
            .filter(|s| keep(s.branch))
            .map(|s| (s.branch, s.q))
            .collect()
    };
    if ctx.json {
        let v: Vec<_> = sols
            .iter()
            .map(|(b, q)| json!({"branch": b.name(), "q": ctx.q_out(*q)}))
            .collect();
        ctx.print_json(&json!({ "solutions": v }));
    } else {
        for (b, q) in &sols {
            println!(
                "{:<5} q = {} {}",
                b.name(),
                pair(ctx.q_out(*q)),
                ctx.angle_unit()
            );
        }
    }
    Ok(())
}
