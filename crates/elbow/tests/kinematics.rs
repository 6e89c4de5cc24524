//! Kinematics cross-checks: IK against FK, Jacobians against finite differences,
#![allow(clippy::unwrap_used, clippy::panic)]
//! convention round trips, bad inputs.

mod common;
use common::*;
use elbow::angles::{to_absolute, to_relative, torque_to_absolute, torque_to_relative, wrap_angle};
use elbow::kinematics::*;
use elbow::{Arm, ElbowBranch, Error, IkSolutions, Link};
use proptest::prelude::*;
use std::f64::consts::PI;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn fk_of_ik_is_identity_on_both_branches(arm in arm(), u in 0.0f64..1.0, phi in angle()) {
        let (inner, outer) = (arm.inner_reach(), arm.reach());
        let r = inner + u * (outer - inner);
        let target = [r * phi.cos(), r * phi.sin()];
        prop_assume!(r > 1e-9);
        let sols = ik_all(&arm, target).unwrap();
        for s in sols.as_slice() {
            let tip = tip_position(&arm, s.q);
            let tol = 1e-12 * outer.max(1.0);
            prop_assert!((tip[0] - target[0]).abs() <= tol && (tip[1] - target[1]).abs() <= tol,
                "branch {:?}: tip {:?} target {:?}", s.branch, tip, target);
            // Results normalised to (−π, π] and on the branch they claim.
            for a in s.q { prop_assert!(a > -PI && a <= PI); }
            if let IkSolutions::Two(_) = sols {
                prop_assert_eq!(ElbowBranch::of(s.q), s.branch);
            }
        }
    }

    #[test]
    fn ik_recovers_the_configuration_that_made_the_target(arm in arm(), q in q()) {
        prop_assume!(q[1].sin().abs() > 1e-6);
        let tip = tip_position(&arm, q);
        let s = ik(&arm, tip, ElbowBranch::of(q)).unwrap();
        prop_assert!((wrap_angle(s[0] - q[0])).abs() < 1e-8, "{:?} vs {:?}", s, q);
        prop_assert!((wrap_angle(s[1] - q[1])).abs() < 1e-8, "{:?} vs {:?}", s, q);
        // Nearest to a slightly perturbed configuration: the same one (branches far apart here).
        prop_assume!(q[1].sin().abs() > 0.05);
        let near = ik_near(&arm, tip, [q[0] + 1e-3, q[1] - 1e-3]).unwrap();
        prop_assert!((near.q[0] - q[0]).abs() < 1e-8 && (near.q[1] - q[1]).abs() < 1e-8);
    }

    #[test]
    fn jacobian_matches_finite_differences(arm in arm(), q in q(), qd in rate()) {
        let j = jacobian(&arm, q);
        let h = 1e-6;
        let col = fd(|e| tip_position(&arm, [q[0] + e * qd[0], q[1] + e * qd[1]]), h);
        assert_close2(j.mul_vec(qd), col, 1e-7, "J qd");
        // J̇ q̇ against the derivative of J along the motion.
        let jd = jacobian_dot(&arm, q, qd);
        for k in 0..2 {
            let unit = if k == 0 { [1.0, 0.0] } else { [0.0, 1.0] };
            let d = fd(|e| jacobian(&arm, [q[0] + e * qd[0], q[1] + e * qd[1]]).mul_vec(unit), h);
            assert_close2(jd.mul_vec(unit), d, 1e-7, "Jdot column");
        }
        // Tip acceleration = d/dt (J q̇) along a motion with constant q̈.
        let qdd = [0.3 * qd[1], -0.7 * qd[0]];
        let acc = tip_acceleration(&arm, q, qd, qdd);
        let v = |e: f64| {
            let qe = [q[0] + e * qd[0] + 0.5 * e * e * qdd[0], q[1] + e * qd[1] + 0.5 * e * e * qdd[1]];
            tip_velocity(&arm, qe, [qd[0] + e * qdd[0], qd[1] + e * qdd[1]])
        };
        assert_close2(acc, fd(v, h), 1e-6, "tip acceleration");
        prop_assert!((j.det() - arm.link1().length * arm.link2().length * q[1].sin()).abs() < 1e-12 * (1.0 + j.det().abs()));
        prop_assert!((manipulability(&arm, q) - j.det().abs()).abs() < 1e-12 * (1.0 + j.det().abs()));
    }

    #[test]
    fn absolute_convention_round_trips_and_agrees(arm in arm(), q in q(), qd in rate(), tau in rate()) {
        let th = to_absolute(q);
        let back = to_relative(th);
        prop_assert!((back[0] - q[0]).abs() < 1e-15 && (back[1] - q[1]).abs() < 1e-14);
        let t2 = torque_to_relative(torque_to_absolute(tau));
        prop_assert!((t2[0] - tau[0]).abs() < 1e-14 && (t2[1] - tau[1]).abs() < 1e-14);
        // Same tip velocity from either Jacobian.
        let v_rel = jacobian(&arm, q).mul_vec(qd);
        let v_abs = jacobian_absolute(&arm, th).mul_vec(to_absolute(qd));
        assert_close2(v_rel, v_abs, 1e-13, "tip velocity");
        let a_rel = jacobian_dot(&arm, q, qd).mul_vec(qd);
        let a_abs = jacobian_dot_absolute(&arm, th, to_absolute(qd)).mul_vec(to_absolute(qd));
        assert_close2(a_rel, a_abs, 1e-12, "Jdot qd");
        // Power is the same in both conventions: τ·q̇ = τ_abs·θ̇.
        let ta = torque_to_absolute(tau);
        let thd = to_absolute(qd);
        prop_assert!(close(tau[0] * qd[0] + tau[1] * qd[1], ta[0] * thd[0] + ta[1] * thd[1], 1e-13));
    }

    #[test]
    fn velocity_ik_inverts_the_jacobian_and_dls_agrees_away_from_singularities(arm in arm(), q in q(), xd in rate()) {
        prop_assume!(q[1].sin().abs() > 0.05);
        let qd = velocity_ik(&arm, q, xd).unwrap();
        assert_close2(jacobian(&arm, q).mul_vec(qd), xd, 1e-10, "J qd");
        let w = manipulability(&arm, q);
        let qd2 = velocity_ik_damped(&arm, q, xd, 0.1, 0.5 * w).unwrap();
        assert_close2(qd2, qd, 1e-10, "DLS away from singularity");
    }

    #[test]
    fn frames_place_the_links(arm in arm(), q in q()) {
        let [f1, f2, f3] = link_frames(&arm, q);
        let p = forward_kinematics(&arm, q);
        assert_close2(f1.to_base([arm.link1().length, 0.0]), p.elbow, 1e-14, "elbow");
        assert_close2(f2.to_base([arm.link2().length, 0.0]), p.tip, 1e-14, "tip");
        assert_close2(f3.origin, p.tip, 1e-15, "tip frame");
    }
}

#[test]
fn elbow_up_puts_the_elbow_above_a_target_to_the_right() {
    let arm = Arm::default();
    let up = ik(&arm, [1.5, 0.0], ElbowBranch::Up).unwrap();
    let down = ik(&arm, [1.5, 0.0], ElbowBranch::Down).unwrap();
    assert!(elbow_position(&arm, up)[1] > 0.0 && up[1] < 0.0);
    assert!(elbow_position(&arm, down)[1] < 0.0 && down[1] > 0.0);
}

#[test]
fn ik_quadrants_are_correct_behind_the_base() {
    // atan(y/x) (the notes) would put this target in front of the base.
    let arm = Arm::default();
    for target in [[-1.2, 0.3], [-1.2, -0.3], [0.2, -1.5], [-0.01, 1.9]] {
        for b in [ElbowBranch::Up, ElbowBranch::Down] {
            let q = ik(&arm, target, b).unwrap();
            assert_close2(tip_position(&arm, q), target, 1e-13, "tip");
        }
    }
}

#[test]
fn boundary_gives_one_solution() {
    let arm = Arm::new(
        Link::uniform_rod(1.0, 1.0),
        Link::uniform_rod(1.0, 0.6),
        9.81,
    )
    .unwrap();
    match ik_all(&arm, [0.0, 1.6]).unwrap() {
        IkSolutions::One(s) => assert_close2(s.q, [PI / 2.0, 0.0], 1e-15, "stretched"),
        other => panic!("expected one solution, got {other:?}"),
    }
    match ik_all(&arm, [0.4, 0.0]).unwrap() {
        IkSolutions::One(s) => {
            assert!((s.q[1].abs() - PI).abs() < 1e-12);
            assert_close2(tip_position(&arm, s.q), [0.4, 0.0], 1e-13, "folded");
        }
        other => panic!("expected one solution, got {other:?}"),
    }
    // A target a rounding error outside the reach is still on the boundary.
    let tip = tip_position(&arm, [0.7, 0.0]);
    let s = [tip[0] * (1.0 + 1e-15), tip[1] * (1.0 + 1e-15)];
    assert!(ik_all(&arm, s).is_ok());
}

#[test]
fn unreachable_targets_say_how_far_out() {
    let arm = Arm::new(
        Link::uniform_rod(1.0, 1.0),
        Link::uniform_rod(1.0, 0.6),
        9.81,
    )
    .unwrap();
    match ik(&arm, [2.0, 0.0], ElbowBranch::Up) {
        Err(Error::Unreachable {
            distance, outer, ..
        }) => {
            assert_eq!(distance, 2.0);
            assert!((outer - 1.6).abs() < 1e-15);
            let msg = ik(&arm, [2.0, 0.0], ElbowBranch::Up)
                .unwrap_err()
                .to_string();
            assert!(msg.contains("0.4") && msg.contains("beyond"), "{msg}");
        }
        other => panic!("{other:?}"),
    }
    let e = ik(&arm, [0.1, 0.1], ElbowBranch::Up).unwrap_err();
    assert!(matches!(e, Error::Unreachable { .. }));
    assert!(e.to_string().contains("inside the inner radius"), "{e}");
}

#[test]
fn base_target_with_equal_links_is_an_explicit_error_or_nearest_choice() {
    let arm = Arm::default();
    assert_eq!(ik_all(&arm, [0.0, 0.0]), Err(Error::TargetAtBase));
    let s = ik_near(&arm, [0.0, 0.0], [0.4, 2.0]).unwrap();
    assert_eq!(s.q[0], 0.4);
    assert!((s.q[1] - PI).abs() < 1e-15);
    assert_close2(tip_position(&arm, s.q), [0.0, 0.0], 1e-15, "base");
}

#[test]
fn non_finite_inputs_are_typed_errors() {
    let arm = Arm::default();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            ik(&arm, [bad, 0.0], ElbowBranch::Up),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            velocity_ik(&arm, [0.1, bad], [0.0, 0.0]),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            velocity_ik(&arm, [0.1, 0.5], [bad, 0.0]),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            ik_near(&arm, [1.0, 0.0], [bad, 0.0]),
            Err(Error::NonFinite { .. })
        ));
    }
}

#[test]
fn singular_configurations_are_typed_errors_and_dls_stays_bounded() {
    let arm = Arm::default();
    for q in [[0.3, 0.0], [0.3, PI], [1.0, 1e-12]] {
        assert!(matches!(
            velocity_ik(&arm, q, [0.1, 0.0]),
            Err(Error::Singular { .. })
        ));
        assert!(condition_number(&arm, q) > 1e9);
        let qd = velocity_ik_damped(&arm, q, [1.0, 1.0], 0.1, 0.05).unwrap();
        assert!(
            qd.iter().all(|v| v.is_finite() && v.abs() < 100.0),
            "{qd:?}"
        );
    }
    assert!(velocity_ik_damped(&arm, [0.0, 0.5], [1.0, 0.0], -1.0, 0.1).is_err());
    assert!(velocity_ik_damped(&arm, [0.0, 0.5], [1.0, 0.0], 0.1, 0.0).is_err());
    assert!((condition_number(&arm, [0.0, PI / 2.0]) - 2.618033988749895).abs() < 1e-12);
}

#[test]
fn workspace_is_the_annulus() {
    let arm = Arm::new(
        Link::uniform_rod(1.0, 1.0),
        Link::uniform_rod(1.0, 0.6),
        9.81,
    )
    .unwrap();
    let w = Workspace::of(&arm);
    assert!(w.contains([1.0, 0.0]) && !w.contains([0.3, 0.0]) && !w.contains([1.7, 0.0]));
    assert!((w.area() - 4.0 * PI * 0.6).abs() < 1e-12);
}
