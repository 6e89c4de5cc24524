//! Trajectories: derivatives against finite differences, via points hit, workspace checks.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::kinematics::tip_position;
use elbow::trajectory::*;
use elbow::{Arm, ElbowBranch, Error};

fn fd(f: impl Fn(f64) -> [f64; 2], t: f64, h: f64) -> [f64; 2] {
    let (a, b) = (f(t + h), f(t - h));
    [(a[0] - b[0]) / (2.0 * h), (a[1] - b[1]) / (2.0 * h)]
}

#[test]
fn joint_polynomials_pass_the_vias_with_consistent_derivatives() {
    let times = vec![0.0, 1.0, 2.5, 3.0];
    let pts = vec![[0.0, 0.0], [1.0, -0.5], [0.2, 0.7], [0.3, 0.9]];
    for kind in [Interpolation::Cubic, Interpolation::Quintic] {
        let tr = JointTrajectory::new(times.clone(), pts.clone(), kind).unwrap();
        for (t, p) in times.iter().zip(&pts) {
            assert_eq!(tr.sample(*t).q, *p);
        }
        assert_eq!(tr.sample(0.0).qd, [0.0, 0.0]);
        assert_eq!(tr.sample(3.0).qd, [0.0, 0.0]);
        for t in [0.3, 0.99, 1.7, 2.9] {
            let s = tr.sample(t);
            let dq = fd(|t| tr.sample(t).q, t, 1e-6);
            let ddq = fd(|t| tr.sample(t).qd, t, 1e-6);
            for i in 0..2 {
                assert!((s.qd[i] - dq[i]).abs() < 1e-6, "{kind:?} qd at {t}");
                assert!((s.qdd[i] - ddq[i]).abs() < 1e-5, "{kind:?} qdd at {t}");
            }
        }
        // Velocity is continuous through the vias.
        let (a, b) = (tr.sample(1.0 - 1e-9).qd, tr.sample(1.0 + 1e-9).qd);
        assert!((a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6);
    }
    // Quintic: acceleration zero at the ends and the vias.
    let tr = JointTrajectory::new(times, pts, Interpolation::Quintic).unwrap();
    assert!(tr.sample(1.0 + 1e-12).qdd[0].abs() < 1e-6);
}

#[test]
fn bad_joint_trajectories_are_errors() {
    let q = Interpolation::Cubic;
    assert!(JointTrajectory::new(vec![0.0], vec![[0.0, 0.0]], q).is_err());
    assert!(JointTrajectory::new(vec![0.0, 1.0], vec![[0.0, 0.0]], q).is_err());
    assert!(JointTrajectory::new(vec![0.0, 0.0], vec![[0.0, 0.0], [1.0, 1.0]], q).is_err());
    assert!(JointTrajectory::new(vec![0.0, 1.0], vec![[0.0, f64::NAN], [1.0, 1.0]], q).is_err());
}

#[test]
fn cartesian_paths_follow_the_tip_with_consistent_joint_derivatives() {
    let arm = Arm::default();
    for path in [
        CartesianPath::Line {
            from: [1.5, -0.5],
            to: [0.5, 1.2],
            duration: 2.0,
        },
        CartesianPath::Circle {
            center: [0.8, 0.4],
            radius: 0.5,
            period: 1.5,
            phase: 0.3,
        },
    ] {
        let tr = CartesianTrajectory::new(&arm, path, ElbowBranch::Down).unwrap();
        let mut q = tr.start();
        let at = |t: f64, q: [f64; 2]| tr.sample_near(&arm, t, q).unwrap();
        for k in 1..200 {
            let t = k as f64 * 0.01;
            let s = at(t, q);
            let p = tip_position(&arm, s.q);
            let want = path.sample(t).0;
            assert!((p[0] - want[0]).abs() < 1e-12 && (p[1] - want[1]).abs() < 1e-12);
            // Branch continuity: no jumps between samples.
            assert!(
                (s.q[0] - q[0]).abs() < 0.2 && (s.q[1] - q[1]).abs() < 0.2,
                "jump at {t}"
            );
            let dq = fd(|t| at(t, s.q).q, t, 1e-6);
            let ddq = fd(|t| at(t, s.q).qd, t, 1e-6);
            for i in 0..2 {
                assert!(
                    (s.qd[i] - dq[i]).abs() < 1e-5 * (1.0 + dq[i].abs()),
                    "qd at {t}"
                );
                assert!(
                    (s.qdd[i] - ddq[i]).abs() < 1e-4 * (1.0 + ddq[i].abs()),
                    "qdd at {t}"
                );
            }
            q = s.q;
        }
    }
}

#[test]
fn paths_leaving_the_workspace_say_where() {
    let arm = Arm::default();
    let e = CartesianTrajectory::new(
        &arm,
        CartesianPath::Circle {
            center: [1.5, 0.0],
            radius: 0.8,
            period: 1.0,
            phase: 0.0,
        },
        ElbowBranch::Up,
    )
    .unwrap_err();
    match e {
        Error::Trajectory { reason } => assert!(
            reason.contains("farthest") && reason.contains("2.3"),
            "{reason}"
        ),
        other => panic!("{other:?}"),
    }
    let arm2 = Arm::new(
        elbow::Link::uniform_rod(1.0, 1.0),
        elbow::Link::uniform_rod(1.0, 0.5),
        9.81,
    )
    .unwrap();
    let e = CartesianTrajectory::new(
        &arm2,
        CartesianPath::Line {
            from: [1.0, -1.0],
            to: [-1.0, 1.0],
            duration: 1.0,
        },
        ElbowBranch::Up,
    )
    .unwrap_err();
    assert!(e.to_string().contains("nearest the base"), "{e}");
    let e = CartesianTrajectory::new(
        &arm,
        CartesianPath::Line {
            from: [1.0, 0.0],
            to: [3.0, 0.0],
            duration: 1.0,
        },
        ElbowBranch::Up,
    )
    .unwrap_err();
    assert!(e.to_string().contains("line end"), "{e}");
}
