//! Swing-ups for the RealAIGym leaderboard (v1 protocol: DFKI arms, RK4, dt = 2 ms, 10 s
//! from hanging at rest, torque limit 6 N·m, passive joint exactly 0), scored with the
//! leaderboard's own score: a plan (iLQR at the simulation's own step) followed by TVLQR,
//! then an LQR at the top.
//!
//! ```text
//! cargo run --release -p elbow --example realaigym -- acrobot  R T:TAU_MAX:V[:W[:R]]...
//! cargo run --release -p elbow --example realaigym -- pendubot R T:TAU_MAX:V[:W[:R]]...
//! ```
//! `R` the running torque weight; each stage `T:TAU_MAX:V[:W[:R]]` a plan's horizon (s),
//! its own torque limit (N·m, ≤ 6), running rate weight, running angle weight (default 0)
//! and optionally its own torque weight, solved warm-started from the previous stage's
//! torques (cut, or padded with the last one, to the new horizon). Prints the score and
//! criteria of each. The best found so far:
//!
//! ```text
//! acrobot 1 2:6:0.01                                        # 0.8961
//! pendubot 0.1 1.6:6:0.01:1 1.6:4:0.01:1 1.6:3.7:0.01:1 1.6:3.6:0.01:1 \
//!     1.6:3.5:0.01:1 1.6:3.5:0.01:0.5:0.3 1.7:3.5:0.01:0.5:0.3  # 0.8989
//! ```
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::tvlqr::{Tvlqr, TvlqrWeights};
use elbow::integrate::Integrator;
use elbow::lqr::{design, Weights};
use elbow::plan::{solve, CostWeights, Options, Problem, Solution};
use elbow::realaigym::{score, state_from_elbow, Robot, Scores};
use elbow::{Arm, Controller, Link, State};
use std::f64::consts::FRAC_PI_2;

const DT: f64 = 0.002;
const STEPS: usize = 5000;

/// DFKI's identified arm in elbow's convention, with the protocol's settings. Until the
/// `dfki-*` presets land, the equivalent consistent re-parametrisation of
/// `crates/elbow/tests/dfki/mod.rs` (same equations of motion).
fn dfki_arm(robot: &str) -> Arm {
    let name = format!("dfki-{robot}");
    if let Some(arm) = Arm::preset_named(&name) {
        let act = if robot == "acrobot" {
            [false, true]
        } else {
            [true, false]
        };
        return arm
            .with_actuated(act)
            .unwrap()
            .with_torque_limits(Some([6.0, 6.0]))
            .unwrap();
    }
    // (m, l, r, I_joint) from {robot}_model_parameters.yml.
    let (p1, p2) = match robot {
        "acrobot" => (
            (0.6416937799349799, 0.2, 0.2, 0.02671076499939512),
            (
                0.563935954099688,
                0.3,
                0.3212669909674605,
                0.053878129629650884,
            ),
        ),
        _ => (
            (0.5593806151425046, 0.3, 0.3, 0.053470810264216295),
            (
                0.6043459469186889,
                0.2,
                0.18377686083653508,
                0.02392374528789766,
            ),
        ),
    };
    let (m1, l1, r1, j1): (f64, f64, f64, f64) = p1;
    let (m2, l2, r2, j2): (f64, f64, f64, f64) = p2;
    let mr2 = m2 * r2;
    let m2n = m2.max(1.05 * mr2 * mr2 / j2).max(1.05 * mr2 / l2);
    let dm = m2n - m2;
    let r2n = mr2 / m2n;
    let r1n = (m1 * r1 - dm * l1) / m1;
    let j1n = j1 - dm * l1 * l1;
    let link1 = Link {
        mass: m1,
        length: l1,
        com: r1n,
        inertia: elbow::Inertia::AboutCom(j1n - m1 * r1n * r1n),
    };
    let link2 = Link {
        mass: m2n,
        length: l2,
        com: r2n,
        inertia: elbow::Inertia::AboutCom(j2 - m2n * r2n * r2n),
    };
    let act = if robot == "acrobot" {
        [false, true]
    } else {
        [true, false]
    };
    Arm::new(link1, link2, 9.81)
        .unwrap()
        .with_actuated(act)
        .unwrap()
        .with_torque_limits(Some([6.0, 6.0]))
        .unwrap()
}

/// The protocol's run: rows `(t_{k+1}, x_{k+1}, τ_k)` in DFKI's convention.
fn run(arm: &Arm, ctl: &mut dyn Controller) -> (Vec<f64>, Vec<[f64; 4]>, Vec<[f64; 2]>) {
    let mut x = State::new([-FRAC_PI_2, 0.0], [0.0, 0.0]);
    let (mut t, mut xs, mut us) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..STEPS {
        let tk = k as f64 * DT;
        if k > 0 {
            ctl.update(arm, tk, &x, [0.0; 2], DT).unwrap();
        }
        let tau = arm.saturate(ctl.torque(arm, tk, &x, [0.0; 2]).unwrap());
        let mut hint = DT;
        x = Integrator::Rk4
            .advance(arm, |_, _| Ok(tau), tk, &x, DT, &mut hint)
            .unwrap();
        t.push((k + 1) as f64 * DT);
        xs.push(state_from_elbow(x.to_array()));
        us.push(tau);
    }
    (t, xs, us)
}

/// Plan, follow it with TVLQR and an LQR at the top, run the protocol, score it.
fn evaluate(robot: &str, arm: &Arm, problem: &Problem, plan: &Solution) -> Scores {
    let up = State::new([FRAC_PI_2, 0.0], [0.0, 0.0]);
    let lqr_w = Weights::for_arm(arm, [10.0, 10.0, 1.0, 1.0], &[1.0]).unwrap();
    let lqr = design(arm, up.q, &lqr_w, Some(DT)).unwrap();
    let w = TvlqrWeights {
        q: [10.0, 10.0, 1.0, 1.0],
        r: [1.0, 1.0],
        terminal: None,
    };
    let mut ctl = Tvlqr::along(problem, plan, &w, Some(lqr)).unwrap();
    let (t, x, u) = run(arm, &mut ctl);
    score(Robot::from_name(robot).unwrap(), &t, &x, &u).unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let robot = args.first().map(String::as_str).unwrap_or("acrobot");
    let r: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(0.1);
    // Stages `T:TAU_MAX:V[:W[:R]]` (W the running angle weight, default 0; R overrides the
    // torque weight), each solve warm-started from the last (its torques cut, or
    // padded with the last one, to the new horizon): continuation in the horizon, the plan's limit and the rate weight.
    let stages: Vec<[f64; 5]> = args
        .get(2..)
        .unwrap_or(&[])
        .iter()
        .map(|s| {
            let v: Vec<f64> = s.split(':').map(|x| x.parse().unwrap()).collect();
            [
                v[0],
                v[1],
                v[2],
                v.get(3).copied().unwrap_or(0.0),
                v.get(4).copied().unwrap_or(r),
            ]
        })
        .collect();
    let arm = dfki_arm(robot);
    let up = State::new([FRAC_PI_2, 0.0], [0.0, 0.0]);
    let start = State::new([-FRAC_PI_2, 0.0], [0.0, 0.0]);
    let mut init: Option<Vec<[f64; 2]>> = None;
    for [horizon, tau_max, v, w, r] in stages {
        let cost = CostWeights {
            state: [w, w, v, v],
            torque: [r, r],
            terminal: [1e4, 1e4, 1e3, 1e3],
        };
        let knots = (horizon / DT).round() as usize;
        let plan_arm = arm
            .clone()
            .with_torque_limits(Some([tau_max, tau_max]))
            .unwrap();
        let problem = Problem::new(plan_arm, Integrator::Rk4, DT, knots, start, up, cost).unwrap();
        // A longer horizon holds the previous plan's last torque (the solver pads it).
        let stretched = init.as_ref().map(|u| u[..u.len().min(knots)].to_vec());
        let t0 = std::time::Instant::now();
        let options = Options {
            max_iterations: 500,
            ..Options::default()
        };
        let plan = solve(&problem, stretched.as_deref(), &options).unwrap();
        let solve_s = t0.elapsed().as_secs_f64();
        let s = evaluate(robot, &arm, &problem, &plan);
        println!(
            "{robot} r={r} T={horizon} tau_max={tau_max} v={v} w={w}: plan {} ({} it, {:.2} s, cost {:.4}, err {:.2e})",
            if plan.converged() { "converged" } else { "NOT converged" },
            plan.iterations, solve_s, plan.cost, plan.final_error
        );
        println!(
            "  score {:.4}  success {} swingup {:.3} max_tau {:.3} energy {:.3} integ {:.3} tau_cost {:.3} smooth {:.4} vel {:.2}",
            s.score, s.success, s.swingup_time, s.max_tau, s.energy, s.integ_tau, s.tau_cost, s.tau_smoothness, s.velocity_cost
        );
        init = Some(plan.torques);
    }
}
