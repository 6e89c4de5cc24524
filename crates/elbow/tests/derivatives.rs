//! Exact Jacobians of the dynamics and of one integrator step against central differences
//! of the library's own dynamics and integrators, on random arms and states (friction
//! included), and the step's value bit for bit against `Integrator::advance`.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use elbow::derivatives::{dynamics, step};
use elbow::dynamics::forward_dynamics_unchecked;
use elbow::integrate::Integrator;
use elbow::{Arm, State};
use proptest::prelude::*;

fn xdot(arm: &Arm, x: [f64; 4], tau: [f64; 2]) -> [f64; 4] {
    let a = forward_dynamics_unchecked(arm, [x[0], x[1]], [x[2], x[3]], tau);
    [x[2], x[3], a[0], a[1]]
}

fn advance(arm: &Arm, integ: Integrator, x: [f64; 4], tau: [f64; 2], dt: f64) -> [f64; 4] {
    let mut hint = dt;
    integ
        .advance(
            arm,
            |_, _| Ok(tau),
            0.0,
            &State::from_array(x),
            dt,
            &mut hint,
        )
        .unwrap()
        .to_array()
}

/// Central differences of `f` in each of the 6 inputs `(x, τ)`: columns of `[∂f/∂x | ∂f/∂τ]`.
fn central(
    f: impl Fn([f64; 4], [f64; 2]) -> [f64; 4],
    x: [f64; 4],
    tau: [f64; 2],
) -> [[f64; 6]; 4] {
    central_with(f, x, tau, 1e-6)
}

/// [`central`] with the relative step `rel`.
fn central_with(
    f: impl Fn([f64; 4], [f64; 2]) -> [f64; 4],
    x: [f64; 4],
    tau: [f64; 2],
    rel: f64,
) -> [[f64; 6]; 4] {
    let mut out = [[0.0; 6]; 4];
    for j in 0..6 {
        let h = rel * (1.0 + if j < 4 { x[j].abs() } else { tau[j - 4].abs() });
        let (mut xp, mut xm, mut tp, mut tm) = (x, x, tau, tau);
        if j < 4 {
            xp[j] += h;
            xm[j] -= h;
        } else {
            tp[j - 4] += h;
            tm[j - 4] -= h;
        }
        let (p, m) = (f(xp, tp), f(xm, tm));
        for r in 0..4 {
            out[r][j] = (p[r] - m[r]) / (2.0 * h);
        }
    }
    out
}

fn assert_jacobians(
    what: &str,
    a: &[[f64; 4]; 4],
    b: &[[f64; 2]; 4],
    fd: &[[f64; 6]; 4],
    tol: f64,
) {
    let scale = fd.iter().flatten().fold(1.0f64, |m, v| m.max(v.abs()));
    for r in 0..4 {
        for j in 0..6 {
            let exact = if j < 4 { a[r][j] } else { b[r][j - 4] };
            assert!(
                (exact - fd[r][j]).abs() <= tol * scale,
                "{what}: entry ({r}, {j}): exact {exact}, central difference {}",
                fd[r][j]
            );
        }
    }
}

fn state() -> impl Strategy<Value = [f64; 4]> {
    (common::q(), common::rate()).prop_map(|(q, w)| [q[0], q[1], w[0], w[1]])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn dynamics_jacobians_match_central_differences(
        arm in common::arm(), x in state(), tau in (-5.0f64..5.0, -5.0f64..5.0),
        fr in (0.0f64..0.5, 0.0f64..0.5),
    ) {
        let arm = arm.with_friction([fr.0, fr.1]).unwrap();
        let tau = [tau.0, tau.1];
        let (f, j) = dynamics(&arm, &State::from_array(x), tau);
        prop_assert_eq!(f, xdot(&arm, x, tau));
        let fd = central(|x, t| xdot(&arm, x, t), x, tau);
        assert_jacobians("dynamics", &j.a, &j.b, &fd, 1e-6);
    }

    #[test]
    fn step_jacobians_match_central_differences(
        arm in common::arm(), x in state(), tau in (-5.0f64..5.0, -5.0f64..5.0),
        fr in (0.0f64..0.5, 0.0f64..0.5), dt in 1e-3f64..2e-2,
    ) {
        let arm = arm.with_friction([fr.0, fr.1]).unwrap();
        let tau = [tau.0, tau.1];
        for integ in [Integrator::Euler, Integrator::Rk4, Integrator::SemiImplicitEuler] {
            let (next, j) = step(&arm, integ, &State::from_array(x), tau, dt).unwrap();
            // The value is the integrator's own, bit for bit.
            prop_assert_eq!(next.to_array(), advance(&arm, integ, x, tau, dt), "{:?}", integ);
            let fd = central(|x, t| advance(&arm, integ, x, t, dt), x, tau);
            // The semi-implicit step solves an equation quadratic in the rates; at large
            // rates times dt on a nearly singular M it has more than one root, and a nudge
            // of the state can move Newton to another (central differences of -534 against
            // an exact -0.118, 2 runs in 5 failed). The comparison holds where the step is
            // smooth: where differences at a quarter of the step agree with these.
            let fine = central_with(|x, t| advance(&arm, integ, x, t, dt), x, tau, 2.5e-7);
            let scale = fd.iter().flatten().fold(1.0f64, |m, v| m.max(v.abs()));
            let smooth = fd.iter().flatten().zip(fine.iter().flatten())
                .all(|(a, b)| (a - b).abs() <= 1e-5 * scale);
            if integ == Integrator::SemiImplicitEuler && !smooth {
                continue;
            }
            assert_jacobians(integ.name(), &j.a, &j.b, &fd, 1e-6);
        }
    }
}

#[test]
fn adaptive_steps_and_bad_dt_are_refused() {
    let arm = Arm::default();
    let x = State::default();
    let dopri = Integrator::dormand_prince(1e-8, 1e-10).unwrap();
    assert!(step(&arm, dopri, &x, [0.0; 2], 1e-3).is_err());
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert!(step(&arm, Integrator::Rk4, &x, [0.0; 2], dt).is_err());
    }
}
