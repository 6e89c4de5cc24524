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
//! HSHAPE=step pendubot 0.1 (the seven above) 1.7:3.5:0.2:0:0.2778:20:1000 \
//!     1.7:3.5:0.145:0.0003:1.07:25.5:768 1.8:3.5:0.145:0.0003:1.07:25.5:768 \
//!     1.9:3.5:0.145:0.0003:1.07:25.5:768 1.95:3.5:0.145:0.0003:1.07:25.5:768  # 0.8995
//! ```
//! A stage's optional 6th and 7th values: `H` the height price's weight (`HSHAPE=step` for
//! the smoothed indicator, `HWIDTH` its width) and `A` the scale of the score's own `|τ|` and
//! `|q̇ τ|` prices (`A · 0.1/60`, `A · 0.1/100`; `TWIDTH`, `PWIDTH` their smoothing widths).
//! `DUMP=FILE` writes each run's rows; `TRIALS=N` sets the search's candidates.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::tvlqr::{Tvlqr, TvlqrWeights};
use elbow::integrate::Integrator;
use elbow::lqr::{design, Weights};
use elbow::plan::{
    solve, AbsCost, CostWeights, HeightCost, HeightShape, Options, Problem, Solution,
};
use elbow::realaigym::{score, state_from_elbow, Robot, Scores};
use elbow::{Arm, Controller, State};
use std::f64::consts::FRAC_PI_2;

const DT: f64 = 0.002;
const STEPS: usize = 5000;
/// The height term's threshold above the score's "up" height `0.9 (l1 + l2)` (m), and its
/// Huber width (m).
const HEIGHT_MARGIN: f64 = 0.01;
const HEIGHT_WIDTH: f64 = 0.02;

/// DFKI's identified arm (the `dfki-*` presets: the protocol's motors, limit 6 N·m, no
/// friction or rotors).
fn dfki_arm(robot: &str) -> Arm {
    if robot == "acrobot" {
        Arm::dfki_acrobot()
    } else {
        Arm::dfki_pendubot()
    }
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
/// Also returns the run's torques: a warm start that, replayed open-loop from the start,
/// retraces the closed-loop run (plan, TVLQR, then the LQR holding the top).
fn evaluate(robot: &str, arm: &Arm, problem: &Problem, plan: &Solution) -> (Scores, Vec<[f64; 2]>) {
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
    if let Ok(path) = std::env::var("DUMP") {
        // The run in the leaderboard's format (DUMP=FILE), for looking at.
        let rows: String = (0..t.len())
            .map(|k| {
                let (x, u) = (x[k], u[k]);
                format!(
                    "{},{},{},{},{},{},{}\n",
                    t[k], x[0], x[1], x[2], x[3], u[0], u[1]
                )
            })
            .collect();
        std::fs::write(path, rows).unwrap();
    }
    let s = score(Robot::from_name(robot).unwrap(), &t, &x, &u).unwrap();
    (s, u)
}

/// The next stage's warm start: the closed-loop run's torques with `WARM=run`, else the
/// plan's own (padded by the solver with its last torque).
fn warm_start<'a>(plan: &'a Solution, run: &'a [[f64; 2]]) -> &'a [[f64; 2]] {
    if std::env::var("WARM").is_ok_and(|w| w == "run") {
        run
    } else {
        &plan.torques
    }
}

/// One stage's plan: its problem and its solution (warm-started from `init`).
fn plan_stage(arm: &Arm, stage: [f64; 7], init: Option<&[[f64; 2]]>) -> (Problem, Solution) {
    let [horizon, tau_max, v, w, r, h, a] = stage;
    let up = State::new([FRAC_PI_2, 0.0], [0.0, 0.0]);
    let start = State::new([-FRAC_PI_2, 0.0], [0.0, 0.0]);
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
    let mut problem = Problem::new(plan_arm, Integrator::Rk4, DT, knots, start, up, cost).unwrap();
    if h > 0.0 {
        let height = HeightCost {
            weight: h,
            height: 0.9 * arm.reach() + HEIGHT_MARGIN,
            width: std::env::var("HWIDTH").map_or(HEIGHT_WIDTH, |w| w.parse().unwrap()),
            shape: if std::env::var("HSHAPE").is_ok_and(|s| s == "step") {
                HeightShape::Step
            } else {
                HeightShape::Huber
            },
        };
        problem = problem.with_height_cost(height).unwrap();
    }
    if a > 0.0 {
        // The score's own prices: integ_tau 0.1/60 per N·m·s, energy 0.1/100 per J.
        let width = |key: &str| std::env::var(key).map_or(0.05, |w| w.parse().unwrap());
        let abs = AbsCost {
            torque: a * 0.1 / 60.0,
            power: a * 0.1 / 100.0,
            torque_width: width("TWIDTH"),
            power_width: width("PWIDTH"),
        };
        problem = problem.with_abs_cost(abs).unwrap();
    }
    // A longer horizon holds the previous plan's last torque (the solver pads it).
    let stretched = init.map(|u| u[..u.len().min(knots)].to_vec());
    let options = Options {
        max_iterations: 500,
        ..Options::default()
    };
    let plan = solve(&problem, stretched.as_deref(), &options).unwrap();
    (problem, plan)
}

fn print_scores(s: &Scores) {
    println!(
        "  score {:.4}  success {} swingup {:.3} max_tau {:.3} energy {:.3} integ {:.3} tau_cost {:.3} smooth {:.4} vel {:.2}",
        s.score, s.success, s.swingup_time, s.max_tau, s.energy, s.integ_tau, s.tau_cost, s.tau_smoothness, s.velocity_cost
    );
}

/// A random local search over the last stage's `T:TAU_MAX:V:W:R:H`, each candidate planned
/// warm-started from the best plan so far and scored by the protocol's run; prints each
/// improvement.
fn search(
    robot: &str,
    arm: &Arm,
    mut best: [f64; 7],
    (mut plan, mut run): (Solution, Vec<[f64; 2]>),
    mut score: f64,
) {
    let mut seed: u64 = std::env::var("SEED").map_or(0x9E37_79B9_7F4A_7C15, |s| s.parse().unwrap());
    let mut normal = move || {
        // Sum of 4 uniforms (xorshift64*), centred and scaled to unit variance.
        let mut sum = 0.0;
        for _ in 0..4 {
            seed ^= seed >> 12;
            seed ^= seed << 25;
            seed ^= seed >> 27;
            sum += (seed.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        }
        (sum - 2.0) * 3f64.sqrt()
    };
    let trials = std::env::var("TRIALS").map_or(SEARCH_TRIALS, |n| n.parse().unwrap());
    for _ in 0..trials {
        let mut c = best;
        let i = ((normal().abs() * 1e6) as usize) % 7;
        match i {
            0 => c[0] = (c[0] + 0.05 * normal()).max(0.5),
            1 => c[1] = (c[1] + 0.03 * normal()).clamp(0.5, 6.0),
            _ => {
                c[i] = if c[i] > 0.0 {
                    c[i] * (0.3 * normal()).exp()
                } else {
                    0.01
                }
            }
        }
        let (problem, candidate) = plan_stage(arm, c, Some(warm_start(&plan, &run)));
        let (s, u) = evaluate(robot, arm, &problem, &candidate);
        if s.score > score {
            score = s.score;
            best = c;
            plan = candidate;
            run = u;
            println!("{}", c.map(|v| format!("{v:.4}")).join(":"));
            print_scores(&s);
        }
    }
}

/// A solved stage: its `T:TAU_MAX:V:W:R:H`, its plan with the closed-loop run's torques, and
/// the run's score.
type Stage = ([f64; 7], (Solution, Vec<[f64; 2]>), f64);

/// Candidates tried by `search`.
const SEARCH_TRIALS: usize = 1000;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let searching = args.first().is_some_and(|a| a == "search");
    if searching {
        args.remove(0);
    }
    let robot = args.first().map(String::as_str).unwrap_or("acrobot");
    let r: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(0.1);
    // Stages `T:TAU_MAX:V[:W[:R[:H]]]` (W the running angle weight, default 0; R overrides
    // the torque weight; H the height term's weight, default 0), each solve warm-started
    // from the last (its torques cut, or padded with the last one, to the new horizon):
    // continuation in the horizon, the plan's limit and the weights.
    let stages: Vec<[f64; 7]> = args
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
                v.get(5).copied().unwrap_or(0.0),
                v.get(6).copied().unwrap_or(0.0),
            ]
        })
        .collect();
    let arm = dfki_arm(robot);
    let mut last: Option<Stage> = None;
    // INIT="A,T1": the first stage starts from −A N·m for T1 s, then +A (a back-swing).
    let back_swing: Option<Vec<[f64; 2]>> = std::env::var("INIT").ok().map(|v| {
        let p: Vec<f64> = v.split(',').map(|x| x.parse().unwrap()).collect();
        let k1 = (p[1] / DT).round() as usize;
        let act = usize::from(robot == "acrobot");
        (0..5000)
            .map(|k| {
                let mut u = [0.0; 2];
                u[act] = if k < k1 { -p[0] } else { p[0] };
                u
            })
            .collect()
    });
    for stage in stages {
        let t0 = std::time::Instant::now();
        let init = last
            .as_ref()
            .map(|(_, (p, u), _)| warm_start(p, u))
            .or(back_swing.as_deref());
        let (problem, plan) = plan_stage(&arm, stage, init);
        let solve_s = t0.elapsed().as_secs_f64();
        let (s, u) = evaluate(robot, &arm, &problem, &plan);
        let [horizon, tau_max, v, w, r, h, a] = stage;
        println!(
            "{robot} r={r} T={horizon} tau_max={tau_max} v={v} w={w} h={h} a={a}: plan {} ({} it, {:.2} s, cost {:.4}, err {:.2e})",
            if plan.converged() { "converged" } else { "NOT converged" },
            plan.iterations, solve_s, plan.cost, plan.final_error
        );
        print_scores(&s);
        last = Some((stage, (plan, u), s.score));
    }
    if let (true, Some((stage, plan, score))) = (searching, last) {
        search(robot, &arm, stage, plan, score);
    }
}
