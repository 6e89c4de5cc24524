//! The simulator with controllers and the wall: conservation, settling, statics, tracking,
//! divergence.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::*;
use elbow::dynamics::{gravity, kinetic_energy};
use elbow::kinematics::{ik, jacobian, tip_position};
use elbow::sim::{
    simulate, Divergence, Outcome, Run, RunOptions, RunSummary, Sample, SimConfig, SimSetup,
    Simulation,
};
use elbow::trajectory::{Interpolation, JointTrajectory};
use elbow::{Arm, ElbowBranch, Environment, Error, Integrator, Mat2, State, Wall};

fn run(
    arm: &Arm,
    cfg: &SimConfig,
    ctl: &mut (dyn Controller + Send),
    wall: Option<&Wall>,
    x0: State,
) -> (Vec<Sample>, elbow::Result<Run>) {
    let mut rec = Vec::new();
    let setup = SimSetup {
        arm: arm.clone(),
        config: *cfg,
        controller: Box::new(ctl),
        environments: wall
            .map(|w| Box::new(*w) as Box<dyn Environment>)
            .into_iter()
            .collect(),
        initial: x0,
    };
    let r = simulate(setup, &mut rec, RunOptions::default());
    (rec, r)
}

/// The summary of a run that must have completed.
fn done(r: elbow::Result<Run>) -> RunSummary {
    match r {
        Ok(Run {
            summary,
            outcome: Outcome::Completed,
        }) => summary,
        other => panic!("expected a completed run, got {other:?}"),
    }
}

fn cfg(duration: f64) -> SimConfig {
    SimConfig {
        duration,
        ..SimConfig::default()
    }
}

#[test]
fn undamped_spring_conserves_closed_loop_energy() {
    let arm = Arm::default();
    let spring =
        CartesianStiffness::new(Mat2::diag(60.0, 40.0), Mat2::ZERO, [1.2, 0.3], true).unwrap();
    let q0 = ik(&arm, [0.9, 0.8], ElbowBranch::Up).unwrap();
    let mut ctl = spring;
    let (rec, r) = run(&arm, &cfg(10.0), &mut ctl, None, State::new(q0, [0.0, 0.0]));
    done(r);
    let e = |s: &Sample| kinetic_energy(&arm, s.state.q, s.state.qd) + spring.spring_energy(s.tip);
    let e0 = e(&rec[0]);
    let worst = rec.iter().map(|s| (e(s) - e0).abs()).fold(0.0, f64::max);
    assert!(worst / e0 < 1e-6, "relative drift {:e}", worst / e0);
    // It really oscillates: the tip passes near x0 and comes back out.
    let min_err = rec
        .iter()
        .map(|s| spring.spring_energy(s.tip))
        .fold(f64::INFINITY, f64::min);
    assert!(min_err < 0.5 * spring.spring_energy(rec[0].tip));
    assert_eq!(rec.len(), 10_001);
}

#[test]
fn damped_spring_settles_at_x0() {
    let arm = Arm::spong_acrobot();
    let x0 = [1.5, 1.2];
    let mut ctl =
        CartesianStiffness::new(Mat2::diag(200.0, 200.0), Mat2::diag(40.0, 40.0), x0, true)
            .unwrap();
    let q0 = ik(&arm, [2.0, 0.5], ElbowBranch::Down).unwrap();
    let (rec, r) = run(&arm, &cfg(10.0), &mut ctl, None, State::new(q0, [0.0, 0.0]));
    let s = done(r);
    let last = rec.last().unwrap();
    let err = (last.tip[0] - x0[0]).hypot(last.tip[1] - x0[1]);
    assert!(err < 1e-4, "tip {:?} is {err:e} m from x0", last.tip);
    assert!(s.final_tip_error.unwrap() < 1e-4);
}

#[test]
fn pushing_on_a_wall_holds_the_commanded_force_and_matches_statics() {
    let arm = Arm::default();
    let wall = Wall::new([1.2, 0.0], [-1.0, 0.0], 1e5, 200.0, 0.0).unwrap();
    let fd = [20.0, 0.0];
    for ki in [0.0, 5.0] {
        let mut ctl = ForceControl::new(fd, Mat2::diag(30.0, 30.0), ki, true).unwrap();
        let q0 = ik(&arm, [1.1, 0.4], ElbowBranch::Up).unwrap();
        let (rec, r) = run(
            &arm,
            &cfg(4.0),
            &mut ctl,
            Some(&wall),
            State::new(q0, [0.0, 0.0]),
        );
        done(r);
        let last = rec.last().unwrap();
        let f = last.contact_force;
        assert!(
            (f[0] - fd[0]).abs() < 0.01 * fd[0] && f[1].abs() < 0.01 * fd[0],
            "ki {ki}: contact {f:?}"
        );
        // Statics: the motors hold τ = Jᵀ F + g(q) with F the measured contact force.
        let q = last.state.q;
        let pred = jacobian(&arm, q).tr_mul_vec(f);
        let g = gravity(&arm, q);
        let pred = [pred[0] + g[0], pred[1] + g[1]];
        let scale = pred[0].abs().max(pred[1].abs());
        for i in 0..2 {
            assert!(
                (last.tau[i] - pred[i]).abs() < 0.01 * scale,
                "tau {:?} vs statics {pred:?}",
                last.tau
            );
        }
        assert!(
            (tip_position(&arm, q)[0] - 1.2).abs() < 1e-3,
            "the tip is at the wall"
        );
    }
}

#[test]
fn computed_torque_tracks_a_quintic_to_1e_6_rad() {
    let arm = Arm::spong_acrobot().with_friction([0.1, 0.05]).unwrap();
    let traj = JointTrajectory::new(
        vec![0.0, 1.5, 3.0],
        vec![[0.2, 0.5], [1.0, -0.4], [-0.3, 1.1]],
        Interpolation::Quintic,
    )
    .unwrap();
    let q0 = traj.sample(0.0).q;
    let mut ctl =
        ComputedTorque::new([100.0, 100.0], [20.0, 20.0], Reference::Joint(traj)).unwrap();
    let (_, r) = run(&arm, &cfg(4.0), &mut ctl, None, State::new(q0, [0.0, 0.0]));
    let s = done(r);
    assert!(
        s.max_joint_error.unwrap() < 1e-6,
        "{:e}",
        s.max_joint_error.unwrap()
    );
}

#[test]
fn computed_torque_tracks_a_circle_and_recovers_from_an_offset() {
    use elbow::trajectory::{CartesianPath, CartesianTrajectory};
    let arm = Arm::default();
    let path = CartesianPath::Circle {
        center: [1.0, 0.3],
        radius: 0.4,
        period: 2.0,
        phase: 0.0,
    };
    let traj = CartesianTrajectory::new(&arm, path, ElbowBranch::Up).unwrap();
    let q0 = traj.start();
    let mut ctl =
        ComputedTorque::new([400.0, 400.0], [40.0, 40.0], Reference::Cartesian(traj)).unwrap();
    let (_, r) = run(
        &arm,
        &cfg(4.0),
        &mut ctl,
        None,
        State::new([q0[0] + 0.05, q0[1]], [0.0, 0.0]),
    );
    let s = done(r);
    assert!(
        s.final_tip_error.unwrap() < 1e-6,
        "{:e}",
        s.final_tip_error.unwrap()
    );
    assert!(s.max_tip_error.unwrap() > 0.01, "started off the path");
}

#[test]
fn impedance_gives_the_commanded_tip_dynamics() {
    // An identity at any state: p̈ = Λd⁻¹ (N − K e − D ṗ) with N = −F.
    let arm = Arm::spong_acrobot();
    let (k, d, lam) = (
        Mat2::diag(300.0, 100.0),
        Mat2::diag(20.0, 10.0),
        Mat2([[2.0, 0.3], [0.3, 1.0]]),
    );
    let x0 = [1.4, 0.9];
    let ctl = CartesianImpedance::new(k, d, lam, x0).unwrap();
    for (q, qd, f) in [
        ([0.3, 1.2], [0.5, -1.0], [0.0, 0.0]),
        ([1.0, -0.8], [-0.2, 2.0], [3.0, -1.0]),
    ] {
        let x = State::new(q, qd);
        let tau = ctl.torque(&arm, 0.0, &x, f).unwrap();
        let j = jacobian(&arm, q);
        let applied = {
            let jf = j.tr_mul_vec(f);
            [tau[0] - jf[0], tau[1] - jf[1]]
        };
        let qdd = elbow::dynamics::forward_dynamics(&arm, q, qd, applied).unwrap();
        let acc = elbow::kinematics::tip_acceleration(&arm, q, qd, qdd);
        let p = tip_position(&arm, q);
        let v = j.mul_vec(qd);
        let (ke, dv) = (k.mul_vec([p[0] - x0[0], p[1] - x0[1]]), d.mul_vec(v));
        let want = lam
            .inverse()
            .unwrap()
            .mul_vec([-f[0] - ke[0] - dv[0], -f[1] - ke[1] - dv[1]]);
        for i in 0..2 {
            assert!(
                (acc[i] - want[i]).abs() < 1e-9 * (1.0 + want[i].abs()),
                "{acc:?} vs {want:?}"
            );
        }
    }
    assert!(matches!(
        ctl.torque(&arm, 0.0, &State::new([0.3, 0.0], [0.0, 0.0]), [0.0, 0.0]),
        Err(Error::Singular { .. })
    ));
    assert!(CartesianImpedance::new(k, d, Mat2::ZERO, x0).is_err());
}

#[test]
fn sampled_pd_with_zero_order_hold_and_torque_limits() {
    let arm = Arm::default()
        .with_torque_limits(Some([25.0, 8.0]))
        .unwrap();
    let mut ctl = JointPd::new([200.0, 100.0], [30.0, 15.0], [0.5, 0.5], true).unwrap();
    let cfg = SimConfig {
        control_period: Some(0.01),
        duration: 6.0,
        ..SimConfig::default()
    };
    let (rec, r) = run(
        &arm,
        &cfg,
        &mut ctl,
        None,
        State::new([-1.0, 0.0], [0.0, 0.0]),
    );
    let s = done(r);
    assert!(rec
        .iter()
        .all(|s| s.tau[0].abs() <= 25.0 && s.tau[1].abs() <= 8.0));
    assert!(
        rec.iter().any(|s| s.tau[0].abs() == 25.0),
        "the limit was reached"
    );
    // Held for 10 steps at a time.
    assert_eq!(rec[1].tau, rec[9].tau);
    assert!(
        s.final_joint_error.unwrap() < 1e-3,
        "{:e}",
        s.final_joint_error.unwrap()
    );
}

#[test]
fn divergence_stops_names_the_time_and_keeps_the_record() {
    let arm = Arm::default();
    let mut ctl = JointPd::new([1e7, 1e7], [0.0, 0.0], [1.0, 0.0], false).unwrap();
    let cfg = SimConfig {
        dt: 1e-2,
        duration: 10.0,
        ..SimConfig::default()
    };
    let (rec, r) = run(
        &arm,
        &cfg,
        &mut ctl,
        None,
        State::new([0.0, 0.0], [0.0, 0.0]),
    );
    match r {
        Ok(Run {
            outcome: Outcome::Diverged { time, cause },
            summary,
        }) => {
            assert!(time > 0.0 && time < 1.0, "{time}");
            assert!(
                matches!(
                    cause,
                    Divergence::RateLimit { .. } | Divergence::NonFinite { .. }
                ),
                "{cause:?}"
            );
            let last = rec.last().unwrap();
            assert!((last.t - time).abs() < 1e-12 || last.t < time);
            assert!(rec.iter().all(|s| s.state.is_finite()));
            assert!(rec.len() >= 2);
            // The summary describes the same last state the record ends with.
            assert_eq!(summary.last, *last);
            assert_eq!(summary.rows, rec.len() as u64);
        }
        other => panic!("expected divergence, got {other:?}"),
    }
    // The system itself is a stiff but undamped oscillator (ω ≈ 5500 rad/s): RK4 at 10 ms
    // blows up, while the adaptive integrator resolves it over a short run and stays bounded.
    let cfg = SimConfig {
        integrator: Integrator::dormand_prince(1e-6, 1e-9).unwrap(),
        duration: 0.2,
        ..cfg
    };
    let (rec, r) = run(
        &arm,
        &cfg,
        &mut ctl,
        None,
        State::new([0.0, 0.0], [0.0, 0.0]),
    );
    done(r);
    let peak = rec.iter().map(|s| s.state.q[0].abs()).fold(0.0, f64::max);
    // Undamped about the target q1 = 1: it swings between 0 and about 2, never beyond.
    assert!(peak > 1.5 && peak < 2.2, "{peak}");
}

#[test]
fn bad_settings_and_states_are_rejected_before_running() {
    let arm = Arm::default();
    let mut ctl = Passive;
    for cfg in [
        SimConfig {
            dt: 0.0,
            ..SimConfig::default()
        },
        SimConfig {
            duration: -1.0,
            ..SimConfig::default()
        },
        SimConfig {
            control_period: Some(0.0),
            ..SimConfig::default()
        },
        SimConfig {
            record_every: 0,
            ..SimConfig::default()
        },
    ] {
        let (rec, r) = run(&arm, &cfg, &mut ctl, None, State::default());
        assert!(matches!(r, Err(Error::InvalidSetting { .. })), "{r:?}");
        assert!(rec.is_empty());
    }
    let (rec, r) = run(
        &arm,
        &SimConfig::default(),
        &mut ctl,
        None,
        State::new([f64::NAN, 0.0], [0.0, 0.0]),
    );
    assert!(matches!(r, Err(Error::NonFinite { .. })) && rec.is_empty());
    assert!(Wall::new([1.0, 0.0], [0.0, 0.0], 1e5, 1.0, 0.0).is_err());
    assert!(Wall::new([1.0, 0.0], [1.0, 0.0], -1.0, 1.0, 0.0).is_err());
    assert!(JointPd::new([-1.0, 0.0], [0.0, 0.0], [0.0, 0.0], false).is_err());
    assert!(CartesianStiffness::new(
        Mat2([[1.0, 2.0], [0.0, 1.0]]),
        Mat2::ZERO,
        [0.0, 0.0],
        false
    )
    .is_err());
}

#[test]
fn wall_contact_never_pulls_and_friction_opposes_sliding() {
    let wall = Wall::new([1.0, 0.0], [-2.0, 0.0], 1e4, 100.0, 0.5).unwrap();
    assert_eq!(wall.contact_force([0.9, 0.0], [5.0, 0.0]), [0.0, 0.0]);
    // 1 mm in, moving out fast: damping would pull, but contact cannot.
    assert_eq!(wall.contact_force([1.001, 0.0], [-1.0, 0.0]), [0.0, 0.0]);
    let f = wall.contact_force([1.001, 0.0], [0.0, 1.0]);
    assert!((f[0] - 10.0).abs() < 1e-9, "{f:?}");
    // Sliding up (+y): the wall's friction on the tip points down, so the tip drags the wall up.
    assert!(f[1] > 0.0 && (f[1] - 5.0).abs() < 1e-6, "{f:?}");
}

#[test]
fn the_last_step_lands_exactly_on_the_duration() {
    let arm = Arm::default();
    for (duration, dt, steps) in [
        (1.0, 0.4, 3),
        (1.0, 1e-3, 1000),
        (0.3, 0.1, 3),
        (0.05, 0.4, 1),
    ] {
        let cfg = SimConfig {
            duration,
            dt,
            ..SimConfig::default()
        };
        let (rec, r) = run(
            &arm,
            &cfg,
            &mut Passive,
            None,
            State::new([0.3, 0.2], [0.0, 0.0]),
        );
        let s = done(r);
        assert_eq!(s.steps, steps, "duration {duration}, dt {dt}");
        assert_eq!(rec.last().unwrap().t, duration);
        assert_eq!(s.last.t, duration);
        // Steps keep their size until the last one.
        if steps > 1 {
            assert!((rec[1].t - dt).abs() < 1e-15);
        }
    }
}

#[test]
fn stepping_by_hand_equals_the_run_loop() {
    let arm = Arm::default();
    let spring = CartesianStiffness::new(
        Mat2::diag(60.0, 40.0),
        Mat2::diag(2.0, 2.0),
        [1.2, 0.3],
        true,
    )
    .unwrap();
    let wall = Wall::new([1.25, 0.0], [-1.0, 0.0], 1e5, 200.0, 0.2).unwrap();
    let q0 = ik(&arm, [0.9, 0.8], ElbowBranch::Up).unwrap();
    let setup = || SimSetup {
        arm: arm.clone(),
        config: cfg(1.0),
        controller: Box::new(spring),
        environments: vec![Box::new(wall)],
        initial: State::new(q0, [0.0, 0.0]),
    };
    let mut rec = Vec::new();
    let whole = simulate(setup(), &mut rec, RunOptions::default()).unwrap();
    let mut sim = Simulation::new(setup()).unwrap();
    let mut by_hand = vec![sim.sample()];
    while sim.step().is_none() {
        by_hand.push(sim.sample());
    }
    by_hand.push(sim.sample());
    assert_eq!(sim.outcome(), Some(&Outcome::Completed));
    assert_eq!(rec, by_hand);
    // The same summary, but for the rows: stepping by hand hands nothing to a recorder.
    assert_eq!(
        RunSummary {
            rows: 0,
            ..whole.summary
        },
        sim.summary()
    );
    // run_until stops at the first step end at or past the time asked for, then resumes.
    let mut sim = Simulation::new(setup()).unwrap();
    assert!(sim.run_until(0.25).is_none());
    assert_eq!(sim.steps(), 250);
    assert!(sim.run_until(0.25).is_none());
    assert_eq!(sim.steps(), 250);
    assert_eq!(sim.run_until(5.0), Some(&Outcome::Completed));
    assert_eq!(sim.state(), rec.last().unwrap().state);
    // Once ended, stepping does nothing.
    assert_eq!(sim.step(), Some(&Outcome::Completed));
    assert_eq!(sim.steps(), 1000);
}

#[test]
fn a_tip_push_moves_the_arm_as_the_equivalent_joint_torque_does() {
    // A constant push F on the tip of an arm held still by nothing but the push: the motion
    // is the one a controller applying τ = Jᵀ(q) F produces.
    struct PushAsTorque([f64; 2]);
    impl Controller for PushAsTorque {
        fn torque(&self, arm: &Arm, _: f64, x: &State, _: [f64; 2]) -> elbow::Result<[f64; 2]> {
            Ok(jacobian(arm, x.q).tr_mul_vec(self.0))
        }
    }
    let arm = Arm::default();
    let push = [3.0, -2.0];
    let x0 = State::new([0.4, 0.9], [0.1, -0.2]);
    let setup = |c: Box<dyn Controller + Send>| SimSetup {
        arm: arm.clone(),
        config: cfg(0.5),
        controller: c,
        environments: vec![],
        initial: x0,
    };
    let mut pushed = Simulation::new(setup(Box::new(Passive))).unwrap();
    pushed.apply_tip_force(push).unwrap();
    assert_eq!(pushed.run_until(0.5), Some(&Outcome::Completed));
    let mut driven = Simulation::new(setup(Box::new(PushAsTorque(push)))).unwrap();
    driven.run_until(0.5);
    let (a, b) = (pushed.state(), driven.state());
    for i in 0..2 {
        assert!((a.q[i] - b.q[i]).abs() < 1e-12 && (a.qd[i] - b.qd[i]).abs() < 1e-12);
    }
    // Without the push the arm falls differently; releasing restores the passive motion.
    let mut free = Simulation::new(setup(Box::new(Passive))).unwrap();
    free.apply_tip_force(push).unwrap();
    free.apply_tip_force([0.0, 0.0]).unwrap();
    free.run_until(0.5);
    assert!((free.state().q[0] - a.q[0]).abs() > 1e-3);
    assert!(pushed.apply_tip_force([f64::NAN, 0.0]).is_err());
    assert_eq!(pushed.tip_force(), push);
}

#[test]
fn a_controller_failing_mid_run_ends_the_run_with_what_was_computed() {
    // A user-written controller that gives up after 0.5 s (as a Python callback that raised).
    struct GivesUp;
    impl Controller for GivesUp {
        fn torque(&self, _: &Arm, t: f64, _: &State, _: [f64; 2]) -> elbow::Result<[f64; 2]> {
            if t > 0.5 {
                Err(Error::Controller {
                    reason: "no torque after 0.5 s".into(),
                })
            } else {
                Ok([0.1, 0.0])
            }
        }
    }
    let arm = Arm::default();
    // Continuous: it fails inside the integrator stages of the step that starts at 0.5 s;
    // sampled at 10 Hz: at the 0.6 s sample.
    for (period, time) in [(None, 0.5), (Some(0.1), 0.6)] {
        let c = SimConfig {
            control_period: period,
            ..cfg(5.0)
        };
        let (rec, r) = run(
            &arm,
            &c,
            &mut GivesUp,
            None,
            State::new([0.3, 0.2], [0.0, 0.0]),
        );
        let r = r.unwrap();
        match &r.outcome {
            Outcome::ControllerFailed { time: t, error } => {
                assert!((t - time).abs() < 1e-12, "{t}");
                assert!(matches!(error, Error::Controller { .. }), "{error:?}");
            }
            other => panic!("expected a controller failure, got {other:?}"),
        }
        assert_eq!(r.summary.last, *rec.last().unwrap());
        assert!((r.summary.last.t - time).abs() < 1e-12);
        assert_eq!(r.summary.rows, rec.len() as u64);
        assert_eq!(rec.len() as u64, r.summary.steps + 1);
    }
}

#[test]
fn setup_errors_come_before_the_first_step() {
    let arm = Arm::default();
    // Singular at t = 0.
    let imp = CartesianImpedance::new(
        Mat2::diag(1.0, 1.0),
        Mat2::ZERO,
        Mat2::diag(1.0, 1.0),
        [1.0, 0.0],
    )
    .unwrap();
    let (rec, r) = run(
        &arm,
        &cfg(1.0),
        &mut { imp },
        None,
        State::new([0.2, 0.0], [0.0, 0.0]),
    );
    assert!(matches!(r, Err(Error::Singular { .. })), "{r:?}");
    assert!(rec.is_empty());
    // An initial rate above max_rate.
    let c = SimConfig {
        max_rate: 10.0,
        ..cfg(1.0)
    };
    let (rec, r) = run(
        &arm,
        &c,
        &mut Passive,
        None,
        State::new([0.0, 0.0], [0.0, 11.0]),
    );
    assert!(
        matches!(
            r,
            Err(Error::InvalidSetting {
                name: "initial qd",
                ..
            })
        ),
        "{r:?}"
    );
    assert!(rec.is_empty());
    // A start whose torque overflows.
    let mut huge = JointPd::new([1e308, 1e308], [0.0, 0.0], [3.0, -3.0], false).unwrap();
    let (rec, r) = run(
        &arm,
        &cfg(1.0),
        &mut huge,
        None,
        State::new([-3.0, 3.0], [0.0, 0.0]),
    );
    assert!(
        matches!(
            r,
            Err(Error::NonFinite {
                what: "initial torque",
                ..
            })
        ),
        "{r:?}"
    );
    assert!(rec.is_empty());
    // Tolerances that double precision cannot meet.
    assert!(Integrator::dormand_prince(1e-16, 1e-12).is_err());
    assert!(Integrator::dormand_prince(1e-13, 1e-300).is_ok());
}

#[test]
fn an_interrupt_stops_before_the_next_step_and_keeps_the_record() {
    use std::sync::atomic::{AtomicBool, Ordering};
    let arm = Arm::default();
    let stop = AtomicBool::new(false);
    let mut rec = Vec::new();
    let mut calls = 0;
    let mut progress = |f: f64| {
        calls += 1;
        if f >= 0.3 {
            stop.store(true, Ordering::Relaxed);
        }
    };
    let setup = SimSetup {
        arm: arm.clone(),
        config: cfg(10.0),
        controller: Box::new(Passive),
        environments: vec![],
        initial: State::new([0.0, 1.2], [0.0, 0.0]),
    };
    let r = simulate(
        setup,
        &mut rec,
        RunOptions {
            progress: Some(&mut progress),
            stop: Some(&stop),
        },
    )
    .unwrap();
    match r.outcome {
        Outcome::Interrupted { time } => assert!((time - 3.0).abs() < 1e-9, "{time}"),
        other => panic!("{other:?}"),
    }
    assert!(calls >= 30);
    assert_eq!(r.summary.steps, 3000);
    assert_eq!(rec.len(), 3001);
    assert_eq!(r.summary.last, *rec.last().unwrap());
}

#[test]
fn an_open_ended_run_steps_forever_and_a_second_wall_needs_no_new_loop() {
    // A floor and a wall at once: the tip, pushed down and right by a spring, rests on both.
    let arm = Arm::default();
    let wall = Wall::new([1.2, 0.0], [-1.0, 0.0], 1e5, 300.0, 0.0).unwrap();
    let floor = Wall::new([0.0, -0.5], [0.0, 1.0], 1e5, 300.0, 0.0).unwrap();
    let spring = CartesianStiffness::new(
        Mat2::diag(100.0, 100.0),
        Mat2::diag(20.0, 20.0),
        [1.4, -0.7],
        true,
    )
    .unwrap();
    let q0 = ik(&arm, [1.0, -0.2], ElbowBranch::Up).unwrap();
    let mut sim = Simulation::new(SimSetup {
        arm: arm.clone(),
        config: SimConfig {
            duration: f64::INFINITY,
            ..SimConfig::default()
        },
        controller: Box::new(spring),
        environments: vec![Box::new(wall), Box::new(floor)],
        initial: State::new(q0, [0.0, 0.0]),
    })
    .unwrap();
    assert!(sim.run_until(6.0).is_none());
    let s = sim.sample();
    // At rest in the corner: each surface pushes back with what the spring presses into it.
    assert!(
        (s.contact_force[0] - 0.2 * 100.0).abs() < 0.05,
        "{:?}",
        s.contact_force
    );
    assert!(
        (s.contact_force[1] + 0.2 * 100.0).abs() < 0.05,
        "{:?}",
        s.contact_force
    );
    assert!(sim.summary().peak_contact_force >= s.contact_force[0].hypot(s.contact_force[1]));
}

#[test]
fn error_statistics_agree_with_the_recorded_response() {
    // An underdamped joint PD step: the settling time, overshoot and RMS error that the
    // simulator keeps step by step, recomputed here from the recorded samples.
    let arm = Arm::default();
    let target = [0.6, -0.4];
    let mut ctl = JointPd::new([60.0, 30.0], [6.0, 3.0], target, true).unwrap();
    let (rec, r) = run(
        &arm,
        &cfg(6.0),
        &mut ctl,
        None,
        State::new([0.0, 0.0], [0.0, 0.0]),
    );
    let s = done(r);
    let stats = s.joint_error.unwrap();
    assert!(s.tip_error.is_none());
    let err = |x: &Sample| [x.state.q[0] - target[0], x.state.q[1] - target[1]];
    let e0 = err(&rec[0]);
    let n0 = e0[0].hypot(e0[1]);
    let settle = rec
        .iter()
        .filter(|x| {
            let e = err(x);
            e[0].hypot(e[1]) > 0.02 * n0
        })
        .map(|x| x.t)
        .fold(0.0, f64::max);
    let overshoot = rec
        .iter()
        .map(|x| {
            let e = err(x);
            -(e[0] * e0[0] + e[1] * e0[1]) / (n0 * n0)
        })
        .fold(0.0, f64::max);
    let mean_sq: f64 = rec
        .windows(2)
        .map(|w| {
            let e = err(&w[1]);
            (e[0] * e[0] + e[1] * e[1]) * (w[1].t - w[0].t)
        })
        .sum::<f64>()
        / 6.0;
    assert!(
        (stats.settling_time - settle).abs() < 1e-12,
        "{} vs {settle}",
        stats.settling_time
    );
    assert!((stats.overshoot - overshoot).abs() < 1e-12);
    assert!((stats.rms - mean_sq.sqrt()).abs() < 1e-12);
    // Underdamped: it does overshoot, and settles well before the end.
    assert!(
        stats.overshoot > 0.05 && stats.settling_time > 0.5 && stats.settling_time < 5.0,
        "{stats:?}"
    );
}
