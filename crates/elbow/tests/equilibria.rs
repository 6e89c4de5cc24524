//! The four unforced equilibria of docs/derivation.md §8, one test each: the gravity torque
//! vanishes there, and the number of unstable modes equals the number of negative
//! eigenvalues of the gravity stiffness `∂τ_g/∂q` (M is positive definite, so by Sylvester's
//! law of inertia `K v = μ M v` has as many negative `μ` as `K` has negative eigenvalues;
//! each gives a pair `λ = ±√(−μ)` of `A`, one of them positive). The stiffness is taken by
//! finite differences of `gravity`, independent of `linearize`, and each unstable mode's
//! growth rate is measured by integrating the nonlinear motion from a tiny push.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::dynamics::{gravity, mass_matrix};
use elbow::statespace::{gravity_equilibria, linearize};
use elbow::{Arm, Inertia, Integrator, Link, State, Vec2};

fn arms() -> Vec<(&'static str, Arm)> {
    let lumpy = Arm::new(
        Link {
            mass: 2.3,
            length: 0.9,
            com: 0.21,
            inertia: Inertia::AboutCom(0.031),
        },
        Link {
            mass: 0.7,
            length: 1.4,
            com: 1.05,
            inertia: Inertia::AboutCom(0.46),
        },
        9.81,
    )
    .unwrap();
    vec![
        ("default", Arm::default()),
        ("spong", Arm::spong_acrobot()),
        ("lumpy", lumpy),
    ]
}

/// `∂τ_g/∂q` by central differences of [`gravity`] (columns: ∂/∂q1, ∂/∂q2).
fn stiffness(arm: &Arm, q: Vec2) -> [[f64; 2]; 2] {
    let h = 1e-6;
    let col = |j: usize| {
        let (mut a, mut b) = (q, q);
        a[j] += h;
        b[j] -= h;
        let (ga, gb) = (gravity(arm, a), gravity(arm, b));
        [(ga[0] - gb[0]) / (2.0 * h), (ga[1] - gb[1]) / (2.0 * h)]
    };
    let (c0, c1) = (col(0), col(1));
    [[c0[0], c1[0]], [c0[1], c1[1]]]
}

/// Eigenvalues of a 2×2 matrix with real eigenvalues, ascending.
fn eig2(m: [[f64; 2]; 2]) -> [f64; 2] {
    let tr = m[0][0] + m[1][1];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
    [tr / 2.0 - disc, tr / 2.0 + disc]
}

/// Checks one equilibrium on every arm; `unstable` is the expected number of unstable modes.
fn check(index: usize, expected_q: Vec2, unstable: usize) {
    let q = gravity_equilibria()[index];
    assert!(
        (q[0] - expected_q[0]).abs() < 1e-15 && (q[1] - expected_q[1]).abs() < 1e-15,
        "{q:?}"
    );
    for (name, arm) in arms() {
        let g = gravity(&arm, q);
        assert!(
            g[0].abs() < 1e-12 && g[1].abs() < 1e-12,
            "{name} {q:?}: τ_g = {g:?}"
        );
        let k = stiffness(&arm, q);
        assert!(
            (k[0][1] - k[1][0]).abs() < 1e-6,
            "∂τ_g/∂q is symmetric (a Hessian of V)"
        );
        let negative = eig2(k).iter().filter(|&&l| l < 0.0).count();
        assert_eq!(
            negative,
            unstable,
            "{name} {q:?}: eigenvalues of ∂τ_g/∂q {:?}",
            eig2(k)
        );
        // A's lower-left block is P = −M⁻¹ ∂τ_g/∂q; its positive eigenvalues μ are the
        // squared growth rates σ² of the unstable modes.
        let lin = linearize(&arm, &State::new(q, [0.0, 0.0]), [0.0, 0.0]).unwrap();
        let p = [[lin.a[2][0], lin.a[2][1]], [lin.a[3][0], lin.a[3][1]]];
        let m = mass_matrix(&arm, q);
        let minv_k = m.inverse().unwrap().mul(&elbow::Mat2(k)).0;
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    (p[i][j] + minv_k[i][j]).abs() < 1e-6 * (1.0 + p[i][j].abs()),
                    "{name}: P = −M⁻¹K"
                );
                // No velocity feedback at rest without friction.
                assert!(lin.a[2 + i][2 + j].abs() < 1e-12);
            }
        }
        let mu = eig2(p);
        let growing: Vec<f64> = mu.iter().copied().filter(|&m| m > 0.0).collect();
        assert_eq!(
            growing.len(),
            unstable,
            "{name} {q:?}: eigenvalues of P {mu:?}"
        );
        for s2 in growing {
            let sigma = s2.sqrt();
            // The eigenvector of P for μ = σ², pushed by 1e-7 rad, released from rest.
            let v = if p[0][1].abs() > 1e-9 {
                [p[0][1], s2 - p[0][0]]
            } else {
                [s2 - p[1][1], p[1][0]]
            };
            let n = v[0].hypot(v[1]);
            let d0 = [1e-7 * v[0] / n, 1e-7 * v[1] / n];
            let measured = growth_rate(&arm, q, d0, sigma);
            assert!(
                (measured - sigma).abs() < 0.02 * sigma,
                "{name} {q:?}: growth {measured} vs linear prediction {sigma}"
            );
        }
        if unstable == 0 {
            // Stable: a push stays small (energy bounds it; V has a strict minimum here).
            let x = integrate(
                &arm,
                State::new([q[0] + 1e-3, q[1] - 1e-3], [0.0, 0.0]),
                5.0,
            );
            assert!(
                (x.q[0] - q[0]).abs() < 1e-2 && (x.q[1] - q[1]).abs() < 1e-2,
                "{x:?}"
            );
        }
    }
}

fn integrate(arm: &Arm, mut x: State, duration: f64) -> State {
    let dt = 1e-3;
    let mut hint = dt;
    let steps = (duration / dt).round() as usize;
    for k in 0..steps {
        x = Integrator::Rk4
            .advance(arm, |_, _| Ok([0.0, 0.0]), k as f64 * dt, &x, dt, &mut hint)
            .unwrap();
    }
    x
}

/// The measured exponential growth rate of the deviation from `q` after a push `d0`: from
/// rest, the linear motion is `d0 cosh(σ t)`, so ln|δ| gains σ per second once `σ t ≫ 1`.
fn growth_rate(arm: &Arm, q: Vec2, d0: Vec2, sigma: f64) -> f64 {
    let dev = |x: &State| (x.q[0] - q[0]).hypot(x.q[1] - q[1]);
    let (t1, t2) = (3.0 / sigma, 8.0 / sigma); // δ grows ~e^8/2 ≈ 1.5e3: still linear (1e-4 rad)
    let x1 = integrate(
        arm,
        State::new([q[0] + d0[0], q[1] + d0[1]], [0.0, 0.0]),
        t1,
    );
    let x2 = integrate(arm, x1, t2 - t1);
    (dev(&x2).ln() - dev(&x1).ln()) / (t2 - t1)
}

#[test]
fn both_links_down_is_stable() {
    check(0, [-std::f64::consts::FRAC_PI_2, 0.0], 0);
}

#[test]
fn link1_down_link2_up_is_a_saddle() {
    check(1, [-std::f64::consts::FRAC_PI_2, std::f64::consts::PI], 1);
}

#[test]
fn link1_up_link2_down_is_a_saddle() {
    check(2, [std::f64::consts::FRAC_PI_2, std::f64::consts::PI], 1);
}

#[test]
fn both_links_up_has_two_unstable_modes() {
    check(3, [std::f64::consts::FRAC_PI_2, 0.0], 2);
}

#[test]
fn with_lc2_zero_the_equilibria_are_two_lines() {
    // Link 2's centre of mass on the elbow: τ_g = [G1 cos q1, 0], so q1 = ±π/2 with any q2.
    let arm = Arm::new(
        Link::uniform_rod(1.0, 1.0),
        Link {
            mass: 0.5,
            length: 0.8,
            com: 0.0,
            inertia: Inertia::AboutCom(0.02),
        },
        9.81,
    )
    .unwrap();
    for q1 in [-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2] {
        for q2 in [-3.0, -1.0, 0.0, 0.4, 2.5] {
            let g = gravity(&arm, [q1, q2]);
            assert!(g[0].abs() < 1e-12 && g[1] == 0.0, "[{q1}, {q2}]: {g:?}");
        }
    }
    assert!(gravity(&arm, [0.3, 1.0])[0].abs() > 1.0);
}
