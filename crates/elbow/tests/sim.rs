//! The simulator with controllers and the wall: conservation, settling, statics, tracking,
//! divergence.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::*;
use elbow::dynamics::{gravity, kinetic_energy};
use elbow::kinematics::{ik, jacobian, tip_position};
use elbow::sim::{simulate, Sample, SimConfig};
use elbow::trajectory::{Interpolation, JointTrajectory};
use elbow::{Arm, ElbowBranch, Error, Integrator, Mat2, State, Wall};

fn run(
    arm: &Arm,
    cfg: &SimConfig,
    ctl: &mut dyn Controller,
    wall: Option<&Wall>,
    x0: State,
) -> (Vec<Sample>, elbow::Result<elbow::RunSummary>) {
    let mut rec = Vec::new();
    let r = simulate(arm, cfg, ctl, wall, x0, &mut rec, &mut |_| {});
    (rec, r)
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
    r.unwrap();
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
    let s = r.unwrap();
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
        r.unwrap();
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
    let s = r.unwrap();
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
    let s = r.unwrap();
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
    let s = r.unwrap();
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
        Err(Error::Diverged { time, reason }) => {
            assert!(time > 0.0 && time < 1.0, "{time}");
            assert!(
                reason.contains("rad/s") || reason.contains("non-finite"),
                "{reason}"
            );
            let last = rec.last().unwrap();
            assert!((last.t - time).abs() < 1e-12 || last.t < time);
            assert!(rec.iter().all(|s| s.state.is_finite()));
            assert!(rec.len() >= 2);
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
    r.unwrap();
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
