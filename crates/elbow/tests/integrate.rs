//! Integrators: energy conservation of a torque-free, frictionless swing from a large angle.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::dynamics::energy;
use elbow::statespace::State;
use elbow::{Arm, Error, Integrator};

fn swing(
    arm: &Arm,
    integrator: Integrator,
    dt: f64,
    duration: f64,
    mut each: impl FnMut(&State),
) -> State {
    let mut x = State::new([0.0, 1.2], [0.0, 0.0]); // both links high up, released from rest
    let mut hint = dt;
    let steps = (duration / dt).round() as usize;
    for n in 0..steps {
        let t = n as f64 * dt;
        x = integrator
            .advance(arm, |_, _: &State| Ok([0.0, 0.0]), t, &x, dt, &mut hint)
            .unwrap();
        each(&x);
    }
    x
}

fn rel_drift(arm: &Arm, x0: &State, x: &State) -> f64 {
    let e0 = energy(arm, x0.q, x0.qd);
    let e = energy(arm, x.q, x.qd).total;
    // Relative to the energy scale of the motion (the potential swing), not to E itself,
    // which is near zero for this start.
    let scale = e0.potential.abs().max(e0.kinetic.abs()).max(1.0);
    (e - e0.total).abs() / scale
}

#[test]
fn rk4_conserves_energy_to_1e_9_over_10_s() {
    let arm = Arm::default();
    let x0 = State::new([0.0, 1.2], [0.0, 0.0]);
    let x = swing(&arm, Integrator::Rk4, 1e-4, 10.0, |_| {});
    let d = rel_drift(&arm, &x0, &x);
    assert!(d < 1e-9, "RK4 drift {d:e}");
    // The motion is real: the arm has swung through a large range.
    assert!(x.qd[0].abs() + x.qd[1].abs() > 0.1);
}

#[test]
fn dormand_prince_conserves_energy_to_1e_8_at_rtol_1e_10() {
    let arm = Arm::spong_acrobot();
    let x0 = State::new([0.0, 1.2], [0.0, 0.0]);
    let dp = Integrator::dormand_prince(1e-10, 1e-12).unwrap();
    let mut hint = 0.0;
    // One call over the whole 10 s: the integrator picks its own steps.
    let x = dp
        .advance(
            &arm,
            |_, _: &State| Ok([0.0, 0.0]),
            0.0,
            &x0,
            10.0,
            &mut hint,
        )
        .unwrap();
    let d = rel_drift(&arm, &x0, &x);
    assert!(d < 1e-8, "DP45 drift {d:e}");
    // And in short output intervals, as the simulator calls it.
    let x2 = swing(&arm, dp, 1e-2, 10.0, |_| {});
    assert!(rel_drift(&arm, &x0, &x2) < 1e-8);
    // Both ways reach the same state.
    assert!((x2.q[0] - x.q[0]).abs() < 1e-6, "{:?} vs {:?}", x2.q, x.q);
}

#[test]
fn semi_implicit_euler_energy_stays_bounded_over_100_s() {
    let arm = Arm::default();
    let x0 = State::new([0.0, 1.2], [0.0, 0.0]);
    let dt = 1e-3;
    let (mut first, mut last) = (0.0f64, 0.0f64);
    let mut n = 0usize;
    swing(&arm, Integrator::SemiImplicitEuler, dt, 100.0, |x| {
        let d = rel_drift(&arm, &x0, x);
        if n < 10_000 {
            first = first.max(d)
        } else if n >= 90_000 {
            last = last.max(d)
        }
        n += 1;
    });
    // No secular drift: the error band of the last 10 s is no wider than twice the first 10 s,
    // and stays small in absolute terms.
    assert!(last < 2.0 * first + 1e-6, "first {first:e}, last {last:e}");
    // First order: the band is O(dt); about 5% of the swing's energy at dt = 1e-3 with
    // joint rates up to 25 rad/s. (The velocity-form update drifted past 100% here.)
    assert!(last < 0.1, "{last:e}");
}

#[test]
fn explicit_euler_gains_energy_which_is_why_it_is_not_the_default() {
    let arm = Arm::default();
    let x0 = State::new([0.0, 1.2], [0.0, 0.0]);
    let x = swing(&arm, Integrator::Euler, 1e-3, 10.0, |_| {});
    let e0 = energy(&arm, x0.q, x0.qd).total;
    assert!(energy(&arm, x.q, x.qd).total > e0 + 1e-3);
}

#[test]
fn bad_settings_are_typed_errors() {
    for (r, a) in [
        (0.0, 1e-9),
        (-1.0, 1e-9),
        (1e-6, 0.0),
        (f64::NAN, 1e-9),
        (1e-6, f64::INFINITY),
    ] {
        assert!(matches!(
            Integrator::dormand_prince(r, a),
            Err(Error::InvalidSetting { .. })
        ));
    }
    let x = State::default();
    let mut h = 0.0;
    for dt in [0.0, -1e-3, f64::NAN] {
        let r = Integrator::Rk4.advance(
            &Arm::default(),
            |_, _: &State| Ok([0.0, 0.0]),
            0.0,
            &x,
            dt,
            &mut h,
        );
        assert!(matches!(r, Err(Error::InvalidSetting { name: "dt", .. })));
    }
    assert_eq!(Integrator::from_name("rk4"), Some(Integrator::Rk4));
    assert!(Integrator::from_name("rk5").is_none());
}
