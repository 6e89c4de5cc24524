//! Step derivatives and trajectory optimisation:
//! `cargo bench -p elbow --bench optim`.
#![allow(clippy::unwrap_used, clippy::panic)]

#[path = "../tests/dfki/mod.rs"]
mod dfki;

use divan::black_box;
use elbow::derivatives::{dynamics, step};
use elbow::integrate::Integrator;
use elbow::plan::{solve, CostWeights, Options, Problem};
use elbow::State;
use std::f64::consts::FRAC_PI_2;

fn main() {
    divan::main();
}

fn state() -> State {
    State::new([0.3, -0.7], [1.2, -0.4])
}

#[divan::bench]
fn dynamics_jacobians(b: divan::Bencher) {
    let arm = elbow::Arm::spong_acrobot();
    b.bench(|| dynamics(black_box(&arm), black_box(&state()), black_box([0.5, -0.3])));
}

#[divan::bench(args = ["euler", "semi_implicit_euler", "rk4"])]
fn step_jacobians(b: divan::Bencher, integrator: &str) {
    let arm = elbow::Arm::spong_acrobot();
    let integ = Integrator::from_name(integrator).unwrap();
    b.bench(|| {
        step(
            black_box(&arm),
            integ,
            black_box(&state()),
            black_box([0.5, -0.3]),
            0.01,
        )
    });
}

/// The 300-knot swing-up problem of the benches below.
fn swing_up_problem(robot: &str) -> Problem {
    let arm = dfki::dfki_arm(robot);
    let cost = CostWeights {
        state: [1.0, 1.0, 0.1, 0.1],
        torque: [0.1, 0.1],
        terminal: [1e3, 1e3, 1e2, 1e2],
    };
    let down = State::new([-FRAC_PI_2, 0.0], [0.0; 2]);
    let up = State::new([FRAC_PI_2, 0.0], [0.0; 2]);
    Problem::new(arm, Integrator::Rk4, 0.01, 300, down, up, cost).unwrap()
}

/// A 300-knot swing-up from hanging to upright (dt = 0.01 s, 3 s; RK4; the torque limit
/// 6 N·m of the leaderboard on the one motor) of DFKI's arms, solved from zero torques.
#[divan::bench(args = ["acrobot", "pendubot"], sample_count = 5, sample_size = 1)]
fn swing_up_300_knots(b: divan::Bencher, robot: &str) {
    let problem = swing_up_problem(robot);
    let plan = solve(&problem, None, &Options::default()).unwrap();
    assert!(plan.converged(), "{robot}: {}", plan.stop.reason());
    b.bench(|| solve(black_box(&problem), None, &Options::default()).unwrap());
}

/// The same swing-ups with [`Options::extend_steps`] (full steps that beat the model's
/// prediction extended to α = 2, 4, 8, 16).
#[divan::bench(args = ["acrobot", "pendubot"], sample_count = 5, sample_size = 1)]
fn swing_up_300_knots_extended_steps(b: divan::Bencher, robot: &str) {
    let problem = swing_up_problem(robot);
    let options = Options {
        extend_steps: true,
        ..Options::default()
    };
    let plan = solve(&problem, None, &options).unwrap();
    assert!(plan.converged(), "{robot}: {}", plan.stop.reason());
    b.bench(|| solve(black_box(&problem), None, &options).unwrap());
}
