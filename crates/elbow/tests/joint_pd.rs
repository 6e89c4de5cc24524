//! The joint PD with full gain matrices (issue 18, item 14): a diagonal matrix is the per-joint
//! law bit for bit, a full one is `τ = −Kp e − Kd q̇` written out here, its stored energy is the
//! potential of its spring torque (a central difference), and a matrix that is not symmetric
//! positive semi-definite is refused quoting the matrix as given.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::{Controller, JointPd};
use elbow::{Arm, Error, Mat2, State};

fn states() -> Vec<State> {
    // A deterministic spread of states, large and small.
    let mut out = Vec::new();
    let mut x: u64 = 0x2545_F491_4F6C_DD1D;
    for _ in 0..200 {
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 8.0 - 4.0
        };
        out.push(State::new([next(), next()], [next() * 3.0, next() * 3.0]));
    }
    out
}

#[test]
fn diagonal_matrices_give_the_per_joint_law_bit_for_bit() {
    let arm = Arm::default();
    for gc in [false, true] {
        let per_joint = JointPd::new([80.0, 40.0], [5.0, 2.5], [0.8, -0.6], gc).unwrap();
        let matrices = JointPd::with_matrices(
            Mat2::diag(80.0, 40.0),
            Mat2::diag(5.0, 2.5),
            [0.8, -0.6],
            gc,
        )
        .unwrap();
        for x in states() {
            let a = per_joint.torque(&arm, 0.0, &x, [0.0; 2]).unwrap();
            let b = matrices.torque(&arm, 0.0, &x, [0.0; 2]).unwrap();
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{x:?}");
            let (ea, eb) = (
                per_joint.stored_energy(&arm, 0.0, &x).unwrap(),
                matrices.stored_energy(&arm, 0.0, &x).unwrap(),
            );
            assert_eq!(ea.to_bits(), eb.to_bits());
        }
    }
}

#[test]
fn full_matrices_couple_the_joints() {
    let arm = Arm::default();
    let (kp, kd, target) = (
        [[100.0, 20.0], [20.0, 50.0]],
        [[6.0, -1.5], [-1.5, 3.0]],
        [0.4, 0.2],
    );
    let pd = JointPd::with_matrices(Mat2(kp), Mat2(kd), target, false).unwrap();
    for x in states() {
        let e = [x.q[0] - target[0], x.q[1] - target[1]];
        let tau = pd.torque(&arm, 0.0, &x, [0.0; 2]).unwrap();
        for i in 0..2 {
            let want =
                -(kp[i][0] * e[0] + kp[i][1] * e[1]) - (kd[i][0] * x.qd[0] + kd[i][1] * x.qd[1]);
            assert!(
                (tau[i] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                "{tau:?} {want}"
            );
        }
        // Spring torque = −∂(stored energy)/∂q, by central differences (the damping part
        // vanishes at q̇ = 0).
        let still = State::new(x.q, [0.0; 2]);
        let spring = pd.torque(&arm, 0.0, &still, [0.0; 2]).unwrap();
        let h = 1e-6;
        for i in 0..2 {
            let (mut up, mut down) = (still, still);
            up.q[i] += h;
            down.q[i] -= h;
            let de = (pd.stored_energy(&arm, 0.0, &up).unwrap()
                - pd.stored_energy(&arm, 0.0, &down).unwrap())
                / (2.0 * h);
            assert!(
                (spring[i] + de).abs() <= 1e-6 * (1.0 + de.abs()),
                "{spring:?} {de}"
            );
        }
    }
}

#[test]
fn a_matrix_that_is_not_a_gain_is_refused_as_given() {
    let ok = Mat2::diag(1.0, 1.0);
    for (m, rule) in [
        ([[100.0, 20.0], [30.0, 50.0]], "symmetric"),
        ([[10.0, 40.0], [40.0, 10.0]], "positive semi-definite"),
        ([[-1.0, 0.5], [0.5, 2.0]], "positive semi-definite"),
    ] {
        let err = JointPd::with_matrices(Mat2(m), ok, [0.0; 2], false).unwrap_err();
        assert!(
            matches!(err, Error::InvalidMatrix { matrix, .. } if matrix == m),
            "{err:?}"
        );
        let text = err.to_string();
        assert!(text.contains(rule) && text.contains("kp"), "{text}");
        let err = JointPd::with_matrices(ok, Mat2(m), [0.0; 2], false).unwrap_err();
        assert!(err.to_string().contains("kd"), "{err}");
    }
    // A negative diagonal gain, written as a diagonal, reads as the per-joint check does.
    let diag = JointPd::with_matrices(Mat2::diag(-1.0, 2.0), ok, [0.0; 2], false).unwrap_err();
    let joint = JointPd::new([-1.0, 2.0], [1.0, 1.0], [0.0; 2], false).unwrap_err();
    assert_eq!(diag.to_string(), joint.to_string());
}
