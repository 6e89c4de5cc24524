//! The Coulomb switch that widens with the acceleration (`coulomb_time` κ):
//! `f_i = b_i q̇_i + c_i (2/π) atan(q̇_i / (v + κ |q̈_i|))`.
//!
//! Oracles: the equation written out here term by term (mass matrix and bias from the
//! closed forms, friction by hand); the forward dynamics inverted by the inverse dynamics (its
//! Newton solve must land on `τ`); the sysid regressor times the arm's base parameters; the
//! well-posedness bound checked against a direct search for two accelerations with the same
//! torque.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::dynamics::{
    bias, forward_dynamics, friction, friction_at, inverse_dynamics, mass_matrix,
};
use elbow::sysid::{regressor, IdentifiedArm};
use elbow::{Arm, Error, Link};
use std::f64::consts::PI;

/// The arm elbow fits to DFKI's seven runs (v = 0.2 rad/s, κ = 0.02 s).
fn fitted(kappa: f64) -> Arm {
    Arm::new(
        Link::about_joint(0.5234602302310271, 0.2, 0.2, 0.0282),
        Link::about_joint(0.6255677234174437, 0.3, 0.2477, 0.0481413),
        9.81,
    )
    .unwrap()
    .with_friction([0.0, 0.00143718])
    .unwrap()
    .with_coulomb([0.315502, 0.195605], 0.2)
    .unwrap()
    .with_rotors([5.07215e-05, 5.07215e-05], [6.0, -6.0])
    .unwrap()
    .with_coulomb_time(kappa)
    .unwrap()
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

#[test]
fn inverse_dynamics_is_the_equation_and_forward_dynamics_inverts_it() {
    let arm = fitted(0.02);
    let (b, c, v) = ([0.0, 0.00143718], [0.315502, 0.195605], 0.2);
    let mut rng = Lcg(3);
    for _ in 0..2000 {
        let q = [3.0 * rng.next(), 3.0 * rng.next()];
        let qd = [2.0 * rng.next(), 2.0 * rng.next()];
        let qdd = [40.0 * rng.next(), 40.0 * rng.next()];
        // τ = M q̈ + (C q̇ + g) + b q̇ + c (2/π) atan(q̇ / (v + κ|q̈|)), the bias taken without
        // friction from the same arm with no friction at all.
        let plain = Arm::new(*arm.link1(), *arm.link2(), 9.81)
            .unwrap()
            .with_rotors(arm.rotor_inertia(), arm.gear_ratio())
            .unwrap();
        let m = mass_matrix(&plain, q).mul_vec(qdd);
        let n = bias(&plain, q, qd);
        let want: Vec<f64> = (0..2)
            .map(|i| {
                m[i] + n[i]
                    + b[i] * qd[i]
                    + c[i] * 2.0 / PI * (qd[i] / (v + 0.02 * qdd[i].abs())).atan()
            })
            .collect();
        let tau = inverse_dynamics(&arm, q, qd, qdd).unwrap();
        for i in 0..2 {
            assert!(
                (tau[i] - want[i]).abs() < 1e-12 * (1.0 + want[i].abs()),
                "{tau:?} vs {want:?}"
            );
        }
        let f = friction_at(&arm, qd, qdd);
        assert!((f[0] - (want[0] - m[0] - n[0])).abs() < 1e-12);
        // The forward dynamics finds the q̈ that produced τ.
        let back = forward_dynamics(&arm, q, qd, tau).unwrap();
        for i in 0..2 {
            assert!(
                (back[i] - qdd[i]).abs() < 1e-9 * (1.0 + qdd[i].abs()),
                "{back:?} vs {qdd:?}"
            );
        }
    }
    // At q̈ = 0 the law is the rate-only one.
    assert_eq!(
        friction_at(&arm, [0.3, -0.2], [0.0; 2]),
        friction(&arm, [0.3, -0.2])
    );
}

#[test]
fn without_a_coulomb_time_nothing_changes() {
    let (a0, ak) = (fitted(0.0), fitted(0.02));
    let (q, qd, tau) = ([0.4, -1.1], [0.0, 0.0], [0.3, -0.1]);
    // At rest the widened law has no slope in q̈, so both arms accelerate alike...
    let (x0, xk) = (
        forward_dynamics(&a0, q, qd, tau).unwrap(),
        forward_dynamics(&ak, q, qd, tau).unwrap(),
    );
    assert!((x0[0] - xk[0]).abs() < 1e-12 && (x0[1] - xk[1]).abs() < 1e-12);
    // ...and κ = 0 is exactly the rate-only law.
    assert_eq!(
        inverse_dynamics(&a0, q, [0.5, 0.2], [3.0, -4.0]).unwrap(),
        {
            let m = mass_matrix(&a0, q).mul_vec([3.0, -4.0]);
            let n = bias(&a0, q, [0.5, 0.2]);
            [m[0] + n[0], m[1] + n[1]]
        }
    );
}

#[test]
fn the_regressor_with_a_coulomb_time_is_the_arm_s_inverse_dynamics() {
    let arm = fitted(0.02);
    let id = IdentifiedArm::from_arm(&arm);
    assert_eq!(id.coulomb_time, 0.02);
    let (known, theta) = (id.known(), id.base_parameters());
    let mut rng = Lcg(9);
    for _ in 0..500 {
        let q = [3.0 * rng.next(), 3.0 * rng.next()];
        let qd = [2.0 * rng.next(), 2.0 * rng.next()];
        let qdd = [30.0 * rng.next(), 30.0 * rng.next()];
        let y = regressor(&known, q, qd, qdd);
        let tau = inverse_dynamics(&arm, q, qd, qdd).unwrap();
        for j in 0..2 {
            let yt: f64 = y[j].iter().zip(&theta).map(|(a, b)| a * b).sum();
            assert!(
                (yt - tau[j]).abs() < 1e-12 * (1.0 + tau[j].abs()),
                "{yt} vs {}",
                tau[j]
            );
        }
    }
    assert_eq!(id.to_arm().unwrap(), arm);
}

#[test]
fn an_ill_posed_coulomb_time_is_refused_and_the_bound_is_needed() {
    // d2 = c2 κ / (π v) must stay below M22 = J2 + n2² Ir2 ≈ 0.0500 kg m² (and the
    // determinant condition): with v = 0.01 and κ = 0.05, d2 = 0.311 is far beyond it.
    let base = Arm::new(
        Link::about_joint(0.5234602302310271, 0.2, 0.2, 0.0282),
        Link::about_joint(0.6255677234174437, 0.3, 0.2477, 0.0481413),
        9.81,
    )
    .unwrap()
    .with_coulomb([0.315502, 0.195605], 0.01)
    .unwrap();
    let e = base.clone().with_coulomb_time(0.05).unwrap_err();
    assert!(matches!(e, Error::IllPosedFriction { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("lower coulomb_time or raise coulomb_speed"),
        "{e}"
    );
    // The bound is not vacuous there: two accelerations give the same elbow torque at the
    // same state (M22 q̈2 + f2 is not monotone in q̈2 near rest with the shoulder held).
    let f2 = |a: f64| {
        let w = 0.01 + 0.05 * a.abs();
        0.0481413 * a + 0.195605 * 2.0 / PI * (0.02 / w).atan()
    };
    let (lo, hi) = (f2(0.001), f2(0.5));
    assert!(hi < lo, "{lo} {hi}: monotone after all");
    // A later with_coulomb that breaks the bound is refused too; κ < 0 is a parameter error.
    let ok = base
        .clone()
        .with_coulomb([0.01, 0.01], 0.2)
        .unwrap()
        .with_coulomb_time(0.05)
        .unwrap();
    assert!(matches!(
        ok.with_coulomb([0.315502, 0.195605], 0.01),
        Err(Error::IllPosedFriction { .. })
    ));
    assert!(matches!(
        base.with_coulomb_time(-1.0),
        Err(Error::InvalidParameter { .. })
    ));
}

#[test]
fn what_cannot_honour_a_coulomb_time_refuses_it() {
    use elbow::plan::{CostWeights, Problem};
    use elbow::{Integrator, SimConfig, SimSetup, Simulation, State};
    let arm = fitted(0.02);
    let start = State::new([-1.5, 0.0], [0.0, 0.0]);
    // Semi-implicit Euler's implicit friction is the rate-only law.
    let setup = |integrator| SimSetup {
        arm: arm.clone(),
        config: SimConfig {
            integrator,
            dt: 1e-3,
            duration: 0.01,
            ..SimConfig::default()
        },
        controller: Box::new(elbow::control::Passive),
        environments: vec![],
        initial: start,
    };
    let e = Simulation::new(setup(Integrator::SemiImplicitEuler))
        .err()
        .unwrap();
    assert!(e.to_string().contains("semi_implicit_euler"), "{e}");
    assert!(Simulation::new(setup(Integrator::Rk4)).is_ok());
    // Plans need the step's exact derivatives, which have the rate-only law.
    let cost = CostWeights {
        state: [1.0; 4],
        torque: [1.0; 2],
        terminal: [1.0; 4],
    };
    let e = Problem::new(arm, Integrator::Rk4, 0.01, 10, start, start, cost).unwrap_err();
    assert!(e.to_string().contains("coulomb_time"), "{e}");
}
