//! `elbow jacobian Q1 Q2` → `{"jacobian":[[j11,j12],[j21,j22]],"det":d,"manipulability":w}`.
//!
//! With `--absolute` the Jacobian is `∂p/∂θ` of the absolute angles; its determinant equals
//! the relative one. With `--deg` the entries stay in m/rad.

use crate::context::{finite_result, matrix_rows, sig, typed, Context, Joints};
use crate::error::CliResult;
use elbow::kinematics::{condition_number, jacobian, jacobian_absolute, manipulability};
use serde_json::json;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub q: Joints,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let q = ctx.q_in(a.q.get());
    let j = if ctx.absolute {
        jacobian_absolute(&ctx.arm, elbow::angles::to_absolute(q))
    } else {
        jacobian(&ctx.arm, q)
    };
    let w = manipulability(&ctx.arm, q);
    let m = j.0;
    finite_result(
        &format!("jacobian {}", typed(&a.q.get())),
        &[m[0][0], m[0][1], m[1][0], m[1][1], j.det(), w],
    )?;
    let k = condition_number(&ctx.arm, q);
    let singular = elbow::kinematics::is_singular(q);
    if ctx.json {
        ctx.print_json(&json!({
            "jacobian": j.0,
            "det": j.det(),
            "manipulability": w,
            // Unbounded at a singular pose: null there.
            "condition_number": k.is_finite().then_some(k),
            "singular": singular,
        }));
    } else {
        let [r0, r1] = matrix_rows(m);
        println!("J = {r0}  m/rad");
        println!("    {r1}");
        println!("det J = {} m^2", sig(j.det()));
        println!("manipulability = {} m^2", sig(w));
        if k.is_finite() {
            println!("condition number = {}", sig(k));
        } else {
            println!("condition number: unbounded (the Jacobian is singular)");
        }
        if singular {
            println!("singular: the arm is fully stretched or folded (sin q2 = 0)");
        }
    }
    Ok(())
}
