//! `elbow bench [--json] [--rounds N]`: in-process timings on this machine, in ns per call.
//!
//! Each operation runs over 4096 pre-drawn random states (so inputs vary and branch
//! predictors cannot learn one answer), every result is folded into a sink the optimiser
//! cannot remove, and the median over rounds of about 20 ms each is reported. JSON:
//! `{"results":[{"op":"forward_dynamics","ns_per_call":18.7}, ...]}`. The ops `lqr_solve` and
//! `controller_swing_up` use Drake's acrobot whatever `--arm` says. `dynamics_derivatives` is
//! `ẋ` with `∂ẋ/∂x`, `∂ẋ/∂τ`; `step_derivatives_rk4` one RK4 step (1 ms) with its Jacobians.

use crate::context::Context;
use crate::error::{CliError, CliResult};
use elbow::integrate::{rk4, semi_implicit_euler, Integrator};
use elbow::{derivatives, dynamics, kinematics, Controller, ElbowBranch, State};
use serde_json::json;
use std::hint::black_box;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Rounds per operation (the median is reported).
    #[arg(long, default_value_t = 7)]
    pub rounds: u32,
}

const N: usize = 4096;

struct Input {
    q: [f64; 2],
    qd: [f64; 2],
    tau: [f64; 2],
    tip: [f64; 2],
}

fn inputs(arm: &elbow::Arm) -> Vec<Input> {
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut r = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..N)
        .map(|_| {
            let q = [3.0 * r(), 3.0 * r()];
            Input {
                q,
                qd: [4.0 * r(), 4.0 * r()],
                tau: [10.0 * r(), 10.0 * r()],
                tip: kinematics::tip_position(arm, q),
            }
        })
        .collect()
}

/// `q1 + q2 + q̇1 + q̇2`: a step's whole result, for the timed closures to return. Returning
/// `q1` alone let the compiler drop the last RK4 stage's dynamics (nothing reads its `q̈`
/// when only `q` is kept), so the step was timed without a quarter of its work, and more or
/// less of it depending on whether the dynamics could be proven free of side effects.
fn whole_state(s: &State) -> f64 {
    s.q[0] + s.q[1] + s.qd[0] + s.qd[1]
}

/// Median ns per call of `f` over the inputs.
fn time<F: Fn(&Input) -> f64>(rounds: u32, xs: &[Input], f: F) -> f64 {
    let pass = || {
        let mut sink = 0.0;
        for x in xs {
            sink += f(black_box(x));
        }
        black_box(sink);
    };
    // Calibrate: passes per round so that a round lasts about 20 ms.
    let t0 = Instant::now();
    pass();
    let one = t0.elapsed().as_secs_f64().max(1e-9);
    let passes = ((0.02 / one).ceil() as u32).clamp(1, 10_000);
    let mut per_call: Vec<f64> = (0..rounds.max(1))
        .map(|_| {
            let t = Instant::now();
            for _ in 0..passes {
                pass();
            }
            t.elapsed().as_secs_f64() * 1e9 / (passes as f64 * xs.len() as f64)
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    per_call[per_call.len() / 2]
}

/// `lqr_solve`: a continuous-time LQR design for Drake's acrobot (linearisation, stabilisability
/// check, Riccati solve, eigenvalues); `controller_swing_up`: one call of its swing-up law
/// (the LQR inside the basin). Whatever `--arm` says: the swing-up needs a passive joint.
fn lqr_ops(r: u32, xs: &[Input]) -> Vec<(&'static str, f64)> {
    use elbow::lqr::{design, Weights, UPRIGHT};
    use elbow::underactuated::{SwingUp, SwingUpGains};
    let Ok(arm) = elbow::Arm::spong_acrobot()
        .with_actuated([false, true])
        .and_then(|a| a.with_friction([0.1, 0.1]))
    else {
        return Vec::new();
    };
    let w = Weights::default();
    let Ok(d) = design(&arm, UPRIGHT, &w, None) else {
        return Vec::new();
    };
    let Ok(swing) = SwingUp::new(&arm, d, SwingUpGains::default()) else {
        return Vec::new();
    };
    vec![
        (
            "lqr_solve",
            time(r, &xs[..16], |_| {
                design(&arm, black_box(UPRIGHT), &w, None).map_or(0.0, |d| d.k()[1][0])
            }),
        ),
        (
            "controller_swing_up",
            time(r, xs, |x| {
                swing
                    .torque(&arm, 0.0, &State::new(x.q, x.qd), [0.0, 0.0])
                    .map_or(0.0, |t| t[1])
            }),
        ),
    ]
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    if a.rounds == 0 || a.rounds > 1000 {
        return Err(CliError::input("--rounds must be between 1 and 1000"));
    }
    let arm = &ctx.arm;
    let xs = inputs(arm);
    let dt = 1e-3;
    // Each closure is its own type, so `time` is compiled (and inlined) once per operation.
    let r = a.rounds;
    let results: Vec<(&str, f64)> = vec![
        (
            "fk",
            time(r, &xs, |x| kinematics::tip_position(arm, x.q)[0]),
        ),
        (
            "jacobian",
            time(r, &xs, |x| kinematics::jacobian(arm, x.q).0[0][1]),
        ),
        (
            "ik",
            time(r, &xs, |x| {
                elbow::ik(arm, x.tip, ElbowBranch::Up).map_or(0.0, |q| q[0])
            }),
        ),
        (
            "mass_matrix",
            time(r, &xs, |x| dynamics::mass_matrix(arm, x.q).0[0][1]),
        ),
        (
            "inverse_dynamics",
            time(r, &xs, |x| {
                dynamics::inverse_dynamics_unchecked(arm, x.q, x.qd, x.tau)[0]
            }),
        ),
        (
            "forward_dynamics",
            time(r, &xs, |x| {
                dynamics::forward_dynamics_unchecked(arm, x.q, x.qd, x.tau)[0]
            }),
        ),
        (
            "step_rk4",
            time(r, &xs, |x| {
                let tau = x.tau;
                let next = rk4(
                    &mut |_, s: &State| dynamics::forward_dynamics_unchecked(arm, s.q, s.qd, tau),
                    0.0,
                    &State::new(x.q, x.qd),
                    dt,
                );
                whole_state(&next)
            }),
        ),
        (
            "step_semi_implicit_euler",
            time(r, &xs, |x| {
                whole_state(&semi_implicit_euler(arm, x.tau, &State::new(x.q, x.qd), dt))
            }),
        ),
        (
            "dynamics_derivatives",
            time(r, &xs, |x| {
                let (_, j) = derivatives::dynamics(arm, &State::new(x.q, x.qd), x.tau);
                j.a[2][0] + j.a[3][3] + j.b[2][1]
            }),
        ),
        (
            "step_derivatives_rk4",
            time(r, &xs, |x| {
                derivatives::step(arm, Integrator::Rk4, &State::new(x.q, x.qd), x.tau, dt)
                    .map_or(0.0, |(_, j)| j.a[2][0] + j.b[3][1])
            }),
        ),
    ];
    let mut results = results;
    results.extend(lqr_ops(r, &xs));
    if ctx.json {
        let v: Vec<_> = results
            .iter()
            .map(|(op, ns)| json!({"op": op, "ns_per_call": (ns * 10.0).round() / 10.0}))
            .collect();
        ctx.print_json(&json!({ "results": v }));
    } else {
        println!("{:<26} {:>10}", "operation", "ns/call");
        for (op, ns) in &results {
            println!("{op:<26} {ns:>10.1}");
        }
        println!(
            "median of {} rounds over {N} random states; build with --release for real numbers",
            a.rounds
        );
    }
    Ok(())
}
