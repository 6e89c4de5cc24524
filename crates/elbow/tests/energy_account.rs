//! The energy account: `E(t) − E(0) = W_motor + W_external + W_friction`, the work terms
//! integrated with the step's own quadrature, for every integrator and the cases that do work.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::*;
use elbow::kinematics::ik;
use elbow::sim::{simulate, Outcome, RunOptions, Sample, SimConfig, SimSetup};
use elbow::{Arm, ElbowBranch, Environment, Integrator, Mat2, State, Wall};

fn run(
    arm: &Arm,
    config: SimConfig,
    controller: Box<dyn Controller + Send>,
    wall: Option<Wall>,
    x0: State,
) -> Vec<Sample> {
    let mut rec = Vec::new();
    let setup = SimSetup {
        arm: arm.clone(),
        config,
        controller,
        environments: wall
            .map(|w| Box::new(w) as Box<dyn Environment>)
            .into_iter()
            .collect(),
        initial: x0,
    };
    let r = simulate(setup, &mut rec, RunOptions::default()).unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    rec
}

/// Largest `|E − E0 − W|` over the run, relative to the energy scale of the run (the largest
/// of |E0|, the kinetic energy reached and the work terms).
fn balance(rec: &[Sample]) -> (f64, f64) {
    let e0 = rec[0].energy;
    let mut scale = e0.abs();
    let mut worst: f64 = 0.0;
    for s in rec {
        let w = s.work;
        scale = scale
            .max((s.energy - e0).abs())
            .max(w.actuator.abs())
            .max(w.external.abs())
            .max(w.friction.abs());
        worst = worst.max((s.energy - e0 - w.total()).abs());
    }
    (worst, worst / scale)
}

#[test]
fn motors_friction_and_a_pd_balance_the_energy() {
    let arm = Arm::default().with_friction([0.3, 0.2]).unwrap();
    let pd = JointPd::new([80.0, 40.0], [5.0, 2.0], [0.8, -0.6], false).unwrap();
    let x0 = State::new([-1.0, 0.5], [0.5, 0.0]);
    for (integrator, tol) in [
        (Integrator::Rk4, 1e-7),
        (Integrator::dormand_prince(1e-10, 1e-12).unwrap(), 1e-8),
        (Integrator::Euler, 5e-2),
    ] {
        let cfg = SimConfig {
            integrator,
            duration: 3.0,
            ..SimConfig::default()
        };
        let rec = run(&arm, cfg, Box::new(pd), None, x0);
        let (abs, rel) = balance(&rec);
        let last = rec.last().unwrap();
        assert!(last.work.friction < 0.0 && last.work.actuator != 0.0);
        assert!(
            rel < tol,
            "{}: balance error {abs:e} J ({rel:e})",
            integrator.name()
        );
    }
}

#[test]
fn a_wall_push_balances_its_contact_work() {
    let arm = Arm::default();
    let wall = Wall::new([1.2, 0.0], [-1.0, 0.0], 1e5, 200.0, 0.0).unwrap();
    let ctl = ForceControl::new([20.0, 0.0], Mat2::diag(30.0, 30.0), 5.0, true).unwrap();
    let q0 = ik(&arm, [1.0, 0.4], ElbowBranch::Up).unwrap();
    let rec = run(
        &arm,
        SimConfig {
            duration: 3.0,
            ..SimConfig::default()
        },
        Box::new(ctl),
        Some(wall),
        State::new(q0, [0.0, 0.0]),
    );
    let last = rec.last().unwrap();
    assert!(
        last.work.external < 0.0,
        "the wall takes energy: {:?}",
        last.work
    );
    let (abs, rel) = balance(&rec);
    assert!(rel < 1e-6, "balance error {abs:e} J ({rel:e})");
}

#[test]
fn an_undamped_spring_conserves_the_closed_loop_energy() {
    let arm = Arm::default();
    let spring =
        CartesianStiffness::new(Mat2::diag(60.0, 40.0), Mat2::ZERO, [1.2, 0.3], true).unwrap();
    let q0 = ik(&arm, [0.9, 0.8], ElbowBranch::Up).unwrap();
    let rec = run(
        &arm,
        SimConfig {
            duration: 5.0,
            ..SimConfig::default()
        },
        Box::new(spring),
        None,
        State::new(q0, [0.0, 0.0]),
    );
    let closed = |s: &Sample| s.energy + s.controller_energy.unwrap();
    let e0 = closed(&rec[0]);
    let drift = rec
        .iter()
        .map(|s| (closed(s) - e0).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-6 * e0.abs().max(1.0), "{drift:e}");
    // The motors do work on the arm all along; the account balances it.
    assert!(rec.iter().any(|s| s.work.actuator.abs() > 1.0));
    assert!(balance(&rec).1 < 1e-9);
}

/// The same wall without a gap: the simulator cannot locate its events.
#[derive(Debug)]
struct Unlocated(Wall);

impl Environment for Unlocated {
    fn contact_force(&self, tip: [f64; 2], v: [f64; 2]) -> [f64; 2] {
        self.0.contact_force(tip, v)
    }
}

#[test]
fn a_located_touch_down_keeps_rk4_on_the_fine_solution() {
    // The same wall push at 1 ms and at 10 µs. With the touch-down located inside its step,
    // the coarse run touches down in the same step as the fine one, stays nearer to it,
    // and its energy account balances ten times better than when the jump of the damper's
    // force is smeared over the step (what is left is the stiff contact's own truncation).
    let arm = Arm::default();
    let wall = Wall::new([1.2, 0.0], [-1.0, 0.0], 1e5, 200.0, 0.0).unwrap();
    let q0 = ik(&arm, [1.0, 0.4], ElbowBranch::Up).unwrap();
    let at = |dt: f64, env: Box<dyn Environment>| {
        let ctl = ForceControl::new([20.0, 0.0], Mat2::diag(30.0, 30.0), 5.0, true).unwrap();
        let config = SimConfig {
            duration: 0.4,
            dt,
            record_every: (1e-3 / dt).round() as usize,
            ..SimConfig::default()
        };
        let mut rec = Vec::new();
        let setup = SimSetup {
            arm: arm.clone(),
            config,
            controller: Box::new(ctl),
            environments: vec![env],
            initial: State::new(q0, [0.0, 0.0]),
        };
        simulate(setup, &mut rec, RunOptions::default()).unwrap();
        rec
    };
    let fine = at(1e-5, Box::new(wall));
    let located = at(1e-3, Box::new(wall));
    let smeared = at(1e-3, Box::new(Unlocated(wall)));
    let touch = |rec: &[Sample]| rec.iter().position(|s| s.contact_force[0] != 0.0).unwrap();
    assert_eq!(touch(&located), touch(&fine));
    let off = |rec: &[Sample]| {
        let (a, b) = (rec.last().unwrap(), fine.last().unwrap());
        (a.state.q[0] - b.state.q[0]).hypot(a.state.q[1] - b.state.q[1])
    };
    let (l, s) = (off(&located), off(&smeared));
    assert!(l < 1e-5 && l < s, "located {l:e}, smeared {s:e}");
    let (bl, bs) = (balance(&located).1, balance(&smeared).1);
    assert!(
        bl < 1e-6 && 10.0 * bl < bs,
        "balance: located {bl:e}, smeared {bs:e}"
    );
}
