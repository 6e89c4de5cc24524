//! `elbow dynamics Q1 Q2 QD1 QD2 [--tau T1 T2]` →
//! `{"mass_matrix":[[m11,m12],[m21,m22]],"coriolis":[c1,c2],"gravity":[g1,g2],
//!   "friction":[f1,f2],"qdd":[a1,a2],"energy":{"kinetic":k,"potential":v,"total":e}}`.
//!
//! `coriolis` is the vector `C(q, q̇) q̇`; `friction` the joint friction torques
//! `F_i = b_i q̇_i + c_i (2/π) atan(q̇_i / v)` (viscous and Coulomb, N·m); `qdd` uses `τ` (zero
//! without `--tau`) and includes the friction. `mass_matrix` and the kinetic energy include the
//! rotors. With `--absolute` every quantity is the absolute-angle form
//! (`M_abs`, `c_abs`, `g_abs`, `θ̈`) and `--tau` gives the generalised forces `[τ1 − τ2, τ2]`.

use crate::context::{finite, finite_result, matrix_rows, pair, sig, typed, Context, Joints};
use crate::error::CliResult;
use elbow::angles::{to_absolute, to_relative};
use elbow::dynamics::{self, absolute};
use serde_json::json;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub q: Joints,
    /// Joint 1 rate (rad/s, or deg/s with --deg).
    #[arg(value_parser = finite, allow_hyphen_values = true)]
    pub qd1: f64,
    /// Joint 2 rate.
    #[arg(value_parser = finite, allow_hyphen_values = true)]
    pub qd2: f64,
    /// Applied joint torques (N m).
    #[arg(long, num_args = 2, value_names = ["T1", "T2"], value_parser = finite)]
    pub tau: Option<Vec<f64>>,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let arm = &ctx.arm;
    let q = ctx.q_in(a.q.get());
    // Rates convert like angles: the map between conventions is linear.
    let qd = ctx.q_in([a.qd1, a.qd2]);
    let tau = a.tau.as_ref().map_or([0.0, 0.0], |t| [t[0], t[1]]);
    let (m, c, g, f, qdd) = if ctx.absolute {
        let (th, thd) = (to_absolute(q), to_absolute(qd));
        let qdd_abs = absolute::forward_dynamics(arm, th, thd, tau)?;
        (
            absolute::mass_matrix(arm, th),
            absolute::coriolis(arm, th, thd),
            absolute::gravity(arm, th),
            absolute::friction(arm, thd),
            to_relative(qdd_abs),
        )
    } else {
        (
            dynamics::mass_matrix(arm, q),
            dynamics::coriolis(arm, q, qd),
            dynamics::gravity(arm, q),
            dynamics::friction(arm, qd),
            dynamics::forward_dynamics(arm, q, qd, tau)?,
        )
    };
    let qdd = ctx.q_out(qdd);
    let e = dynamics::energy(arm, q, qd);
    let mut what = format!("dynamics {} {}", typed(&a.q.get()), typed(&[a.qd1, a.qd2]));
    if let Some(t) = &a.tau {
        what += &format!(" --tau {}", typed(t));
    }
    let m2 = m.0;
    finite_result(
        &what,
        &[
            m2[0][0],
            m2[0][1],
            m2[1][0],
            m2[1][1],
            c[0],
            c[1],
            g[0],
            g[1],
            f[0],
            f[1],
            qdd[0],
            qdd[1],
            e.kinetic,
            e.potential,
            e.total,
        ],
    )?;
    if ctx.json {
        ctx.print_json(&json!({
            "mass_matrix": m.0,
            "coriolis": c,
            "gravity": g,
            "friction": f,
            "qdd": qdd,
            "energy": {"kinetic": e.kinetic, "potential": e.potential, "total": e.total},
        }));
    } else {
        let u = ctx.angle_unit();
        let [r0, r1] = matrix_rows(m.0);
        println!("M    = {r0}  kg m^2");
        println!("       {r1}");
        println!("C qd = {} N m", pair(c));
        println!("g    = {} N m", pair(g));
        println!("F    = {} N m (friction)", pair(f));
        println!("qdd  = {} {u}/s^2", pair(qdd));
        println!(
            "energy: kinetic {} J, potential {} J, total {} J",
            sig(e.kinetic),
            sig(e.potential),
            sig(e.total)
        );
    }
    Ok(())
}
