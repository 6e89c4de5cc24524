//! Structural properties of the dynamics, the absolute-angle form, linearisation and Λ.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;
use common::*;
use elbow::angles::{to_absolute, to_relative, torque_to_absolute};
use elbow::dynamics::*;
use elbow::integrate::rk4;
use elbow::kinematics::jacobian;
use elbow::statespace::*;
use elbow::{Arm, Error, Mat2};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn mass_matrix_is_symmetric_positive_definite(arm in arm(), q in q()) {
        let m = mass_matrix(&arm, q).0;
        prop_assert_eq!(m[0][1], m[1][0]);
        prop_assert!(m[0][0] > 0.0 && m[1][1] > 0.0);
        prop_assert!(m[0][0] * m[1][1] - m[0][1] * m[1][0] > 0.0);
    }

    #[test]
    fn mdot_minus_2c_is_skew_and_mdot_matches_finite_differences(arm in arm(), q in q(), qd in rate()) {
        let md = mass_matrix_dot(&arm, q, qd);
        let c = coriolis_matrix(&arm, q, qd);
        let n = md.add(&c.scale(-2.0)).0;
        let tol = 1e-12 * (1.0 + md.0[0][0].abs());
        prop_assert!(n[0][0].abs() <= tol && n[1][1].abs() <= tol);
        prop_assert!((n[0][1] + n[1][0]).abs() <= tol);
        let h = 1e-6;
        for col in 0..2 {
            let e = if col == 0 { [1.0, 0.0] } else { [0.0, 1.0] };
            let d = fd(|s| mass_matrix(&arm, [q[0] + s * qd[0], q[1] + s * qd[1]]).mul_vec(e), h);
            assert_close2(md.mul_vec(e), d, 1e-7, "Mdot");
        }
        // C q̇ is the matrix times q̇.
        assert_close2(c.mul_vec(qd), coriolis(&arm, q, qd), 1e-13, "C qd");
    }

    #[test]
    fn forward_and_inverse_dynamics_are_inverses(arm in arm(), q in q(), qd in rate(), tau in rate()) {
        let arm = arm.with_friction([0.3, 0.1]).unwrap();
        let qdd = forward_dynamics(&arm, q, qd, tau).unwrap();
        let back = inverse_dynamics(&arm, q, qd, qdd).unwrap();
        assert_close2(back, tau, 1e-9, "tau");
    }

    #[test]
    fn power_balance_energy_rate_equals_tau_dot_qd_minus_friction(arm in arm(), q in q(), qd in rate(), tau in rate()) {
        // Independent of C's form: d(T + V)/dt = q̇ᵀ(τ − B q̇) along the true motion.
        let arm = arm.with_friction([0.2, 0.4]).unwrap();
        let qdd = forward_dynamics(&arm, q, qd, tau).unwrap();
        let e = |s: f64| {
            let qs = [q[0] + s * qd[0] + 0.5 * s * s * qdd[0], q[1] + s * qd[1] + 0.5 * s * s * qdd[1]];
            let qds = [qd[0] + s * qdd[0], qd[1] + s * qdd[1]];
            [energy(&arm, qs, qds).total, 0.0]
        };
        // Richardson-extrapolated central difference (error O(h⁴)), with the step scaled to
        // the motion so that light arms with huge accelerations are resolved too.
        let speed = 1.0 + qd[0].abs() + qd[1].abs() + (qdd[0].abs() + qdd[1].abs()).sqrt();
        let h = 1e-3 / speed;
        let de = (4.0 * fd(e, h / 2.0)[0] - fd(e, h)[0]) / 3.0;
        let fr = friction(&arm, qd);
        let p = qd[0] * (tau[0] - fr[0]) + qd[1] * (tau[1] - fr[1]);
        prop_assert!(close(de, p, 1e-6), "{} vs {}", de, p);
    }

    #[test]
    fn absolute_form_is_the_same_dynamics(arm in arm(), q in q(), qd in rate(), tau in rate()) {
        let arm = arm.with_friction([0.3, 0.2]).unwrap();
        let th = to_absolute(q);
        let thd = to_absolute(qd);
        let thdd = absolute::forward_dynamics(&arm, th, thd, torque_to_absolute(tau)).unwrap();
        let qdd = forward_dynamics(&arm, q, qd, tau).unwrap();
        assert_close2(to_relative(thdd), qdd, 1e-9, "qdd");
        // M_abs = Sᵀ M S.
        let s = Mat2([[1.0, 0.0], [-1.0, 1.0]]);
        let mabs = s.transpose().mul(&mass_matrix(&arm, q)).mul(&s).0;
        let got = absolute::mass_matrix(&arm, th).0;
        for i in 0..2 { for j in 0..2 { prop_assert!(close(got[i][j], mabs[i][j], 1e-12)); } }
    }

    #[test]
    fn linearisation_matches_finite_differences(arm in arm(), q in q(), qd in rate(), tau in rate()) {
        let arm = arm.with_friction([0.3, 0.2]).unwrap();
        let x = State::new(q, qd);
        let lin = linearize(&arm, &x, tau).unwrap();
        let f = |x: [f64; 4], t: [f64; 2]| state_derivative(&arm, &State::from_array(x), t).unwrap();
        let h = 1e-6;
        for j in 0..4 {
            let mut xp = x.to_array(); xp[j] += h;
            let mut xm = x.to_array(); xm[j] -= h;
            let (fp, fm) = (f(xp, tau), f(xm, tau));
            for i in 0..4 {
                let d = (fp[i] - fm[i]) / (2.0 * h);
                prop_assert!((lin.a[i][j] - d).abs() <= 1e-5 * (1.0 + d.abs()), "A[{}][{}] {} vs {}", i, j, lin.a[i][j], d);
            }
        }
        for j in 0..2 {
            let mut tp = tau; tp[j] += h;
            let mut tm = tau; tm[j] -= h;
            let (fp, fm) = (f(x.to_array(), tp), f(x.to_array(), tm));
            for i in 0..4 {
                let d = (fp[i] - fm[i]) / (2.0 * h);
                prop_assert!((lin.b[i][j] - d).abs() <= 1e-5 * (1.0 + d.abs()));
            }
        }
    }

    #[test]
    fn operational_space_inertia_maps_tip_force_to_tip_acceleration(arm in arm(), q in q(), f in rate()) {
        // At rest without gravity, τ = Jᵀ F gives p̈ = J q̈ = Λ⁻¹ F.
        prop_assume!(q[1].sin().abs() > 1e-2);
        let lam = operational_space_inertia(&arm, q).unwrap();
        let zero_g = Arm::new(*arm.link1(), *arm.link2(), 0.0).unwrap();
        let j = jacobian(&arm, q);
        let qdd = forward_dynamics(&zero_g, q, [0.0, 0.0], j.tr_mul_vec(f)).unwrap();
        let acc = j.mul_vec(qdd);
        let pred = lam.inverse().unwrap().mul_vec(f);
        assert_close2(acc, pred, 1e-8 / q[1].sin().abs(), "tip acceleration");
    }
}

#[test]
fn potential_energy_at_poses_you_can_reason_about() {
    let arm = Arm::default();
    // Both links level: every centre of mass at the base's height.
    assert_eq!(potential_energy(&arm, [0.0, 0.0]), 0.0);
    // Straight up: centres at 0.5 m and 1.5 m, V = 9.81 (0.5 + 1.5) J.
    assert!((potential_energy(&arm, [std::f64::consts::FRAC_PI_2, 0.0]) - 19.62).abs() < 1e-12);
    // Hanging down: the mirror image.
    assert!((potential_energy(&arm, [-std::f64::consts::FRAC_PI_2, 0.0]) + 19.62).abs() < 1e-12);
}

#[test]
fn equilibria_have_zero_gravity_torque_and_the_hanging_one_is_stable() {
    let arm = Arm::spong_acrobot();
    for q in gravity_equilibria() {
        let g = gravity(&arm, q);
        assert!(g[0].abs() < 1e-12 && g[1].abs() < 1e-12, "{q:?}: {g:?}");
    }
    // Hanging: A's lower-left block is −M⁻¹ ∂g/∂q, negative definite ⇒ pure oscillation.
    let lin = linearize(
        &arm,
        &State::new(gravity_equilibria()[0], [0.0, 0.0]),
        [0.0, 0.0],
    )
    .unwrap();
    let k = Mat2([[lin.a[2][0], lin.a[2][1]], [lin.a[3][0], lin.a[3][1]]]);
    assert!(k.det() > 0.0 && k.0[0][0] + k.0[1][1] < 0.0);
    // Upright: −∂g/∂q is positive definite there, so both eigenvalues of the block are
    // positive: two unstable modes.
    let lin = linearize(
        &arm,
        &State::new(gravity_equilibria()[3], [0.0, 0.0]),
        [0.0, 0.0],
    )
    .unwrap();
    let k = Mat2([[lin.a[2][0], lin.a[2][1]], [lin.a[3][0], lin.a[3][1]]]);
    assert!(k.det() > 0.0 && k.0[0][0] + k.0[1][1] > 0.0);
    // Link 1 down, link 2 up: mixed signs, a saddle.
    let lin = linearize(
        &arm,
        &State::new(gravity_equilibria()[1], [0.0, 0.0]),
        [0.0, 0.0],
    )
    .unwrap();
    let k = Mat2([[lin.a[2][0], lin.a[2][1]], [lin.a[3][0], lin.a[3][1]]]);
    assert!(k.det() < 0.0);
}

#[test]
fn absolute_and_relative_forms_produce_the_same_motion() {
    let arm = Arm::spong_acrobot().with_friction([0.05, 0.02]).unwrap();
    let tau = |t: f64| [0.5 * t.sin(), -0.3 * (2.0 * t).cos()];
    let mut x = State::new([0.4, -1.1], [0.3, 0.0]);
    let mut xa = State::new(to_absolute(x.q), to_absolute(x.qd));
    let dt = 1e-3;
    for n in 0..5000 {
        let t = n as f64 * dt;
        x = rk4(
            &mut |t, s: &State| forward_dynamics(&arm, s.q, s.qd, tau(t)).unwrap(),
            t,
            &x,
            dt,
        );
        xa = rk4(
            &mut |t, s: &State| {
                absolute::forward_dynamics(&arm, s.q, s.qd, torque_to_absolute(tau(t))).unwrap()
            },
            t,
            &xa,
            dt,
        );
    }
    assert_close2(to_relative(xa.q), x.q, 1e-10, "q after 5 s");
    assert_close2(to_relative(xa.qd), x.qd, 1e-9, "qd after 5 s");
}

#[test]
fn bad_inputs_are_typed_errors() {
    let arm = Arm::default();
    let nan = f64::NAN;
    assert!(matches!(
        forward_dynamics(&arm, [nan, 0.0], [0.0, 0.0], [0.0, 0.0]),
        Err(Error::NonFinite { what: "q", .. })
    ));
    assert!(matches!(
        forward_dynamics(&arm, [0.0, 0.0], [0.0, f64::INFINITY], [0.0, 0.0]),
        Err(Error::NonFinite { what: "qd", .. })
    ));
    assert!(matches!(
        forward_dynamics(&arm, [0.0, 0.0], [0.0, 0.0], [nan, 0.0]),
        Err(Error::NonFinite { what: "tau", .. })
    ));
    assert!(matches!(
        inverse_dynamics(&arm, [0.0, 0.0], [0.0, 0.0], [nan, 0.0]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        operational_space_inertia(&arm, [0.3, 0.0]),
        Err(Error::Singular { .. })
    ));
    assert!(matches!(
        operational_space_inertia(&arm, [0.3, std::f64::consts::PI]),
        Err(Error::Singular { .. })
    ));
    assert!(matches!(
        linearize(&arm, &State::new([nan, 0.0], [0.0, 0.0]), [0.0, 0.0]),
        Err(Error::NonFinite { .. })
    ));
}
