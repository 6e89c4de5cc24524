//! The smoothed Coulomb friction is stiff near rest: which integrators and steps stay stable
//! (the bound stated in `elbow::integrate`'s module documentation), checked on DFKI's hardware
//! acrobot on both sides of the bound.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::dynamics::mass_matrix;
use elbow::{
    simulate, Arm, Integrator, Link, Outcome, RunOptions, Sample, SimConfig, SimSetup, State,
};
use std::f64::consts::{FRAC_PI_2, PI};

/// DFKI's hardware acrobot (design C.1, model 1.0): `cf atan(100 q̇)` is `c = cf π/2`,
/// `v = 0.01`; rotors `Ir` behind gear ratios `6, −6`.
fn hardware() -> Arm {
    let ir = 6.287203962819607e-05;
    Arm::new(
        Link::about_joint(0.5234602302310271, 0.2, 0.2, 0.031887199591513114),
        Link::about_joint(
            0.6255677234174437,
            0.3,
            0.25569305436052964,
            0.05086984812807257,
        ),
        9.81,
    )
    .unwrap()
    .with_friction([0.001, 0.001])
    .unwrap()
    .with_coulomb([0.16 * PI / 2.0, 0.12 * PI / 2.0], 0.01)
    .unwrap()
    .with_rotors([ir, ir], [6.0, -6.0])
    .unwrap()
}

/// The fastest decay rate of the rates near rest (1/s): the largest eigenvalue of
/// `M(q)⁻¹ K` with `K = diag(b + (2/π) c / v)`, the friction's slope at `q̇ = 0`.
fn friction_rate(arm: &Arm, q: [f64; 2]) -> f64 {
    let (b, c, v) = (arm.friction(), arm.coulomb(), arm.coulomb_speed());
    let k = [0, 1].map(|i| b[i] + 2.0 * c[i] / (PI * v));
    let m = mass_matrix(arm, q).0;
    let det = m[0][0] * m[1][1] - m[0][1] * m[0][1];
    // M⁻¹ K = [[m22 k1, −m12 k2], [−m12 k1, m11 k2]] / det.
    let tr = (m[1][1] * k[0] + m[0][0] * k[1]) / det;
    let dt = k[0] * k[1] / det;
    tr / 2.0 + (tr * tr / 4.0 - dt).sqrt()
}

fn run(integrator: Integrator, dt: f64) -> Vec<Sample> {
    let mut rec = Vec::new();
    let setup = SimSetup {
        arm: hardware(),
        config: SimConfig {
            integrator,
            dt,
            duration: 2.0,
            ..SimConfig::default()
        },
        controller: Box::new(elbow::control::Passive),
        environments: Vec::new(),
        initial: State::new([-FRAC_PI_2 + 0.002, -0.003], [0.001, 0.0]),
    };
    let r = simulate(setup, &mut rec, RunOptions::default()).unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    rec
}

/// Over the last second: the largest step-to-step change of a rate (rad/s), and how far the
/// energy rose above its lowest value so far (J). A stable step changes the rates smoothly and
/// never gains energy (only friction acts); a chattering one flips the rates by about `v`
/// every step and feeds energy in.
fn chatter(rec: &[Sample]) -> (f64, f64) {
    let tail = &rec[rec.len() / 2..];
    let jump = tail
        .windows(2)
        .map(|w| {
            (0..2)
                .map(|i| (w[1].state.qd[i] - w[0].state.qd[i]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let (mut low, mut rise) = (f64::INFINITY, 0.0f64);
    for s in rec {
        low = low.min(s.energy);
        rise = rise.max(s.energy - low);
    }
    (jump, rise)
}

#[test]
fn explicit_steps_are_stable_inside_the_bound_and_chatter_outside() {
    let lambda = friction_rate(&hardware(), [-FRAC_PI_2, 0.0]);
    // The number the integrator documentation quotes.
    assert!((1100.0..1160.0).contains(&lambda), "{lambda}");
    // The stability bounds on the negative real axis: |1 + z| ≤ 1 for Euler (z ≥ −2), and
    // |1 + z + z²/2 + z³/6 + z⁴/24| ≤ 1 for RK4 (z ≥ −2.785).
    for (integrator, bound) in [(Integrator::Rk4, 2.785), (Integrator::Euler, 2.0)] {
        for factor in [0.5, 0.9] {
            let (jump, rise) = chatter(&run(integrator, factor * bound / lambda));
            let name = integrator.name();
            assert!(
                jump < 1e-6 && rise < 1e-12,
                "{name} at {factor} x the bound: {jump:e} rad/s, {rise:e} J"
            );
        }
        for factor in [1.2, 2.0] {
            let (jump, rise) = chatter(&run(integrator, factor * bound / lambda));
            let name = integrator.name();
            assert!(
                jump > 1e-3 && rise > 0.0,
                "{name} at {factor} x the bound: {jump:e} rad/s, {rise:e} J"
            );
        }
    }
    // The leaderboard's step: RK4 is inside the bound for this arm, explicit Euler is not.
    assert!(0.002 * lambda < 2.785 && 0.002 * lambda > 2.0);
}

#[test]
fn the_semi_implicit_step_and_the_adaptive_one_stay_stable_at_long_steps() {
    let lambda = friction_rate(&hardware(), [-FRAC_PI_2, 0.0]);
    for (integrator, dt) in [
        (Integrator::SemiImplicitEuler, 0.002),
        (Integrator::SemiImplicitEuler, 0.02),
        (Integrator::dormand_prince(1e-8, 1e-10).unwrap(), 0.01),
    ] {
        assert!(dt * lambda > 2.0);
        let (jump, rise) = chatter(&run(integrator, dt));
        let name = integrator.name();
        assert!(
            jump < 1e-5 && rise < 1e-12,
            "{name} at dt = {dt}: {jump:e} rad/s, {rise:e} J"
        );
    }
}
