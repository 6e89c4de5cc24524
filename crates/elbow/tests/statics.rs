//! Statics against virtual work, and its inverse.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;
use common::*;
use elbow::angles::{to_absolute, torque_to_absolute};
use elbow::kinematics::tip_position;
use elbow::statics::*;
use elbow::{Arm, Error};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn torques_do_the_same_virtual_work_as_the_tip_force(arm in arm(), q in q(), f in rate(), dq in rate()) {
        // τ·δq = F·δp for a small displacement δq (δp from the forward kinematics alone).
        let tau = joint_torques(&arm, q, f, false).unwrap();
        let h = 1e-6;
        let dp = fd(|e| tip_position(&arm, [q[0] + e * dq[0], q[1] + e * dq[1]]), h);
        let lhs = tau[0] * dq[0] + tau[1] * dq[1];
        let rhs = f[0] * dp[0] + f[1] * dp[1];
        prop_assert!(close(lhs, rhs, 1e-7), "{} vs {}", lhs, rhs);
    }

    #[test]
    fn gravity_load_is_the_gradient_of_potential_energy(arm in arm(), q in q(), dq in rate()) {
        let g0 = joint_torques(&arm, q, [0.0, 0.0], true).unwrap();
        let h = 1e-6;
        let dv = fd(|e| {
            let v = elbow::dynamics::potential_energy(&arm, [q[0] + e * dq[0], q[1] + e * dq[1]]);
            [v, 0.0]
        }, h)[0];
        prop_assert!(close(g0[0] * dq[0] + g0[1] * dq[1], dv, 1e-7));
    }

    #[test]
    fn tip_force_inverts_joint_torques(arm in arm(), q in q(), f in rate(), grav in any::<bool>()) {
        prop_assume!(q[1].sin().abs() > 1e-3);
        let tau = joint_torques(&arm, q, f, grav).unwrap();
        let back = tip_force(&arm, q, tau, grav).unwrap();
        let scale = 1.0 / q[1].sin().abs();
        assert_close2(back, f, 1e-10 * scale, "force");
    }

    #[test]
    fn absolute_generalised_forces_are_tau1_minus_tau2_and_tau2(arm in arm(), q in q(), f in rate(), grav in any::<bool>()) {
        let tau = joint_torques(&arm, q, f, grav).unwrap();
        let abs = joint_torques_absolute(&arm, to_absolute(q), f, grav).unwrap();
        assert_close2(abs, torque_to_absolute(tau), 1e-12, "tau_abs");
    }
}

#[test]
fn pushing_right_with_the_arm_straight_up_needs_the_full_lever() {
    // q = (π/2, 0): the tip is 2 m above the base; a horizontal push F = (10, 0) N needs
    // τ1 = −(l1 + l2)·10 (clockwise) and τ2 = −l2·10 N·m.
    let arm = Arm::default();
    let tau = joint_torques(&arm, [std::f64::consts::FRAC_PI_2, 0.0], [10.0, 0.0], false).unwrap();
    assert_close2(tau, [-20.0, -10.0], 1e-14, "tau");
}

#[test]
fn singular_and_non_finite_inputs_are_errors() {
    let arm = Arm::default();
    assert!(matches!(
        tip_force(&arm, [0.2, 0.0], [1.0, 1.0], false),
        Err(Error::Singular { .. })
    ));
    assert!(matches!(
        joint_torques(&arm, [f64::NAN, 0.0], [1.0, 1.0], false),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        joint_torques(&arm, [0.0, 0.0], [1.0, f64::INFINITY], true),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        tip_force(&arm, [0.2, 1.0], [f64::NAN, 1.0], false),
        Err(Error::NonFinite { .. })
    ));
}
