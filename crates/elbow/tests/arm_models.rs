//! Identified arms: joint inertias, a centre of mass past the tip, Coulomb friction and rotors,
//! against oracles that do not use the closed-form coefficients: the Lagrangian written from
//! the links' and rotors' velocities and differentiated numerically, DFKI's published form of
//! the mass matrix and gravity, and the energy account of a simulated swing.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{assert_close2, close};
use elbow::dynamics::{energy, forward_dynamics, friction, gravity, inverse_dynamics, mass_matrix};
use elbow::statespace::linearize;
use elbow::{
    simulate, Arm, Error, Inertia, Integrator, Link, Outcome, RunOptions, Sample, SimConfig,
    SimSetup, State, Vec2,
};
use std::f64::consts::{FRAC_PI_2, PI};

/// DFKI's hardware acrobot (design C.1, model 1.0, `dfki-acrobot-c1/model_parameters.yml`),
/// with everything the model has: joint inertias, viscous and Coulomb friction, rotors.
struct Dfki {
    m: Vec2,
    l: Vec2,
    r: Vec2,
    i: Vec2,
    b: Vec2,
    cf: Vec2,
    ir: f64,
    gr: f64,
    g: f64,
}

const C1: Dfki = Dfki {
    m: [0.5234602302310271, 0.6255677234174437],
    l: [0.2, 0.3],
    r: [0.2, 0.25569305436052964],
    i: [0.031887199591513114, 0.05086984812807257],
    b: [0.001, 0.001],
    cf: [0.16, 0.12],
    ir: 6.287203962819607e-05,
    gr: 6.0,
    g: 9.81,
};

impl Dfki {
    fn arm(&self) -> Arm {
        let link = |k: usize| Link::about_joint(self.m[k], self.l[k], self.r[k], self.i[k]);
        Arm::new(link(0), link(1), self.g)
            .unwrap()
            .with_friction(self.b)
            .unwrap()
            // DFKI's cf atan(100 q̇) is c (2/π) atan(q̇ / v) with c = cf π/2, v = 0.01.
            .with_coulomb(self.cf.map(|c| c * FRAC_PI_2), 0.01)
            .unwrap()
            .with_rotors([self.ir, self.ir], [self.gr, -self.gr])
            .unwrap()
    }

    /// Their mass matrix at their angles (`double_pendulum/model/plant.py`, as in the
    /// data's README), rotor terms included.
    fn mass_matrix(&self, q: Vec2) -> [[f64; 2]; 2] {
        let (m2, l1, r2) = (self.m[1], self.l[0], self.r[1]);
        let (i1, i2, ir, gr) = (self.i[0], self.i[1], self.ir, self.gr);
        let c2 = q[1].cos();
        let m11 = i1 + i2 + m2 * l1 * l1 + 2.0 * m2 * l1 * r2 * c2 + gr * gr * ir + ir;
        let m12 = i2 + m2 * l1 * r2 * c2 - gr * ir;
        let m22 = i2 + gr * gr * ir;
        [[m11, m12], [m12, m22]]
    }

    /// Their gravity vector `G` (it enters as `M q̈ + C q̇ − G = τ`).
    fn gravity(&self, q: Vec2) -> Vec2 {
        let (m1, m2, l1, r1, r2, g) = (
            self.m[0], self.m[1], self.l[0], self.r[0], self.r[1], self.g,
        );
        [
            -m1 * g * r1 * q[0].sin() - m2 * g * (l1 * q[0].sin() + r2 * (q[0] + q[1]).sin()),
            -m2 * g * r2 * (q[0] + q[1]).sin(),
        ]
    }

    /// Their friction `b q̇ + cf atan(100 q̇)`.
    fn friction(&self, qd: Vec2) -> Vec2 {
        [0, 1].map(|i| self.b[i] * qd[i] + self.cf[i] * (100.0 * qd[i]).atan())
    }
}

/// Elbow's angles to DFKI's: `q1_dfki = q1 + π/2`.
fn to_dfki(q: Vec2) -> Vec2 {
    [q[0] + FRAC_PI_2, q[1]]
}

/// The Lagrangian `L = T − V` from the bodies' velocities, not from `M`: each link's centre
/// of mass moves with the Jacobian of its position, spins at its absolute rate with its
/// inertia about the centre of mass `J − m lc²` (negative for an identified link: the algebra
/// does not mind), and the rotors spin at `n1 q̇1` (on the base) and `q̇1 + n2 q̇2` (on link 1).
fn lagrangian(arm: &Arm, q: Vec2, qd: Vec2) -> f64 {
    let (l1, l2) = (arm.link1(), arm.link2());
    let (ir, n) = (arm.rotor_inertia(), arm.gear_ratio());
    let (a1, a12) = (q[0], q[0] + q[1]);
    let (w1, w12) = (qd[0], qd[0] + qd[1]);
    let vc1 = [-l1.com * a1.sin() * w1, l1.com * a1.cos() * w1];
    let vc2 = [
        -l1.length * a1.sin() * w1 - l2.com * a12.sin() * w12,
        l1.length * a1.cos() * w1 + l2.com * a12.cos() * w12,
    ];
    let sq = |v: [f64; 2]| v[0] * v[0] + v[1] * v[1];
    let t_links = 0.5 * l1.mass * sq(vc1)
        + 0.5 * l1.inertia_about_com() * w1 * w1
        + 0.5 * l2.mass * sq(vc2)
        + 0.5 * l2.inertia_about_com() * w12 * w12;
    let t_rotors =
        0.5 * ir[0] * (n[0] * qd[0]).powi(2) + 0.5 * ir[1] * (qd[0] + n[1] * qd[1]).powi(2);
    let y1 = l1.com * a1.sin();
    let y2 = l1.length * a1.sin() + l2.com * a12.sin();
    let v = arm.gravity() * (l1.mass * y1 + l2.mass * y2);
    t_links + t_rotors - v
}

/// `∂L/∂q̇` by central differences: exact up to rounding for any step, `L` being quadratic
/// in `q̇`, so a long step keeps the rounding small for the second difference below.
fn momentum(arm: &Arm, q: Vec2, qd: Vec2) -> Vec2 {
    let h = 1e-2;
    [0, 1].map(|i| {
        let (mut p, mut m) = (qd, qd);
        p[i] += h;
        m[i] -= h;
        (lagrangian(arm, q, p) - lagrangian(arm, q, m)) / (2.0 * h)
    })
}

/// `τ = d/dt ∂L/∂q̇ − ∂L/∂q + F(q̇)` along the motion `(q̇, q̈)`, all by central differences.
fn euler_lagrange(arm: &Arm, q: Vec2, qd: Vec2, qdd: Vec2) -> Vec2 {
    let h = 1e-5;
    let at = |s: f64| {
        momentum(
            arm,
            [q[0] + s * qd[0], q[1] + s * qd[1]],
            [qd[0] + s * qdd[0], qd[1] + s * qdd[1]],
        )
    };
    let (pp, pm) = (at(h), at(-h));
    let dldq = [0, 1].map(|i| {
        let (mut a, mut b) = (q, q);
        a[i] += h;
        b[i] -= h;
        (lagrangian(arm, a, qd) - lagrangian(arm, b, qd)) / (2.0 * h)
    });
    let f = friction(arm, qd);
    [0, 1].map(|i| (pp[i] - pm[i]) / (2.0 * h) - dldq[i] + f[i])
}

/// An arm with everything at once, further from DFKI's: a negative implied inertia about the
/// centre of mass on both links, link 2's centre of mass past its tip, unequal rotors.
fn everything() -> Arm {
    Arm::new(
        Link::about_joint(1.3, 0.4, 0.25, 0.07),
        Link::about_joint(0.9, 0.5, 0.62, 0.3),
        9.81,
    )
    .unwrap()
    .with_friction([0.02, 0.01])
    .unwrap()
    .with_coulomb([0.2, 0.1], 0.05)
    .unwrap()
    .with_rotors([2e-4, 5e-4], [-9.0, 4.0])
    .unwrap()
}

#[test]
fn inverse_dynamics_is_the_euler_lagrange_equation_of_the_bodies() {
    let states = [
        ([0.3, -1.1], [0.7, -1.9], [2.0, -3.0]),
        ([-2.5, 2.9], [-0.004, 0.02], [-1.0, 0.5]),
        ([1.2, 0.0], [3.0, 1.0], [0.0, 0.0]),
        ([-FRAC_PI_2, PI], [0.0, 0.0], [4.0, -7.0]),
    ];
    for arm in [
        everything(),
        C1.arm(),
        Arm::dfki_acrobot(),
        Arm::dfki_pendubot(),
    ] {
        for (q, qd, qdd) in states {
            let tau = inverse_dynamics(&arm, q, qd, qdd).unwrap();
            assert_close2(tau, euler_lagrange(&arm, q, qd, qdd), 1e-8, "tau");
            // Forward dynamics inverts it.
            assert_close2(
                forward_dynamics(&arm, q, qd, tau).unwrap(),
                qdd,
                1e-10,
                "qdd",
            );
        }
    }
}

#[test]
fn kinetic_energy_holds_the_rotors() {
    let arm = everything();
    let (q, qd) = ([0.4, -0.8], [1.5, -2.5]);
    let e = energy(&arm, q, qd);
    let potential = -lagrangian(&arm, q, [0.0, 0.0]);
    assert!(
        close(e.potential, potential, 1e-13),
        "{} vs {potential}",
        e.potential
    );
    let kinetic = lagrangian(&arm, q, qd) + potential;
    assert!(
        close(e.kinetic, kinetic, 1e-13),
        "{} vs {kinetic}",
        e.kinetic
    );
}

#[test]
fn dfki_form_of_mass_matrix_gravity_and_friction() {
    let dfki_arm = C1.arm();
    for q in [[-FRAC_PI_2, 0.0], [0.3, -1.1], [2.0, 2.5], [-3.0, PI]] {
        let m = mass_matrix(&dfki_arm, q).0;
        let theirs = C1.mass_matrix(to_dfki(q));
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            assert!(
                close(m[i][j], theirs[i][j], 1e-14),
                "M{i}{j}: {} vs {}",
                m[i][j],
                theirs[i][j]
            );
        }
        let g = gravity(&dfki_arm, q);
        let theirs = C1.gravity(to_dfki(q));
        assert_close2(g, [-theirs[0], -theirs[1]], 1e-14, "gravity");
    }
    for qd in [[0.0, 0.0], [1e-3, -2e-3], [0.5, -3.0], [-20.0, 7.0]] {
        assert_close2(friction(&dfki_arm, qd), C1.friction(qd), 1e-14, "friction");
    }
}

#[test]
fn presets_reproduce_the_leaderboard_arms() {
    // The leaderboard's acrobot and pendubot: DFKI's mass matrix and gravity without rotors.
    let arms = [
        (
            Arm::dfki_acrobot(),
            Dfki {
                m: [0.6416937799349799, 0.563935954099688],
                l: [0.2, 0.3],
                r: [0.2, 0.3212669909674605],
                i: [0.02671076499939512, 0.053878129629650884],
                ir: 0.0,
                ..C1
            },
            [false, true],
        ),
        (
            Arm::dfki_pendubot(),
            Dfki {
                m: [0.5593806151425046, 0.6043459469186889],
                l: [0.3, 0.2],
                r: [0.3, 0.18377686083653508],
                i: [0.053470810264216295, 0.02392374528789766],
                ir: 0.0,
                ..C1
            },
            [true, false],
        ),
    ];
    for (arm, theirs, actuated) in arms {
        for q in [
            [-FRAC_PI_2, 0.0],
            [FRAC_PI_2, 0.0],
            [0.7, -2.2],
            [-2.9, 1.3],
        ] {
            let m = mass_matrix(&arm, q).0;
            let tm = theirs.mass_matrix(to_dfki(q));
            for (i, j) in [(0, 0), (0, 1), (1, 1)] {
                assert!(close(m[i][j], tm[i][j], 1e-15), "M{i}{j}");
            }
            let tg = theirs.gravity(to_dfki(q));
            assert_close2(gravity(&arm, q), [-tg[0], -tg[1]], 1e-15, "gravity");
        }
        // Hanging (DFKI's 0) and upright (DFKI's π) are equilibria.
        for q in [[-FRAC_PI_2, 0.0], [FRAC_PI_2, 0.0]] {
            let g = gravity(&arm, q);
            assert!(g[0].abs() < 1e-15 && g[1].abs() < 1e-15, "{g:?}");
        }
        assert_eq!(arm.actuated(), actuated);
        assert_eq!(arm.saturate([9.0, -9.0]), arm.without_passive([6.0, -6.0]));
        assert_eq!((arm.friction(), arm.coulomb()), ([0.0; 2], [0.0; 2]));
        assert_eq!(arm.rotor_inertia(), [0.0; 2]);
    }
    assert!(Arm::dfki_acrobot().link2().com > Arm::dfki_acrobot().link2().length);
    assert!(!Arm::dfki_acrobot().link2().is_physically_consistent());
    for name in ["dfki-acrobot", "dfki-pendubot"] {
        assert!(Arm::PRESET_NAMES.contains(&name));
        assert!(Arm::preset_named(name).is_some(), "{name}");
    }
}

#[test]
fn a_mass_matrix_that_is_not_positive_definite_is_refused_with_its_shortfall() {
    // J1 = 0 (all of link 1's mass at the shoulder) makes det M(q2 = 0) = m2 l1² (J2 − m2 lc2²):
    // an implied negative inertia about link 2's centre of mass is then fatal.
    let (m2, l1, lc2, j2) = (0.8, 0.5, 0.4, 0.1);
    let e = Arm::new(
        Link::about_joint(1.0, l1, 0.0, 0.0),
        Link::about_joint(m2, 0.6, lc2, j2),
        9.81,
    )
    .unwrap_err();
    let expected = m2 * l1 * l1 * (j2 - m2 * lc2 * lc2);
    match &e {
        Error::NotPositiveDefinite { q2, det, .. } => {
            assert_eq!(*q2, 0.0);
            assert!(close(*det, expected, 1e-14), "{det} vs {expected}");
        }
        other => panic!("expected NotPositiveDefinite, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("not positive definite") && msg.contains("short by"),
        "{msg}"
    );
    // The same link 2 on a link 1 with some inertia of its own is dynamically valid.
    let arm = Arm::new(
        Link::about_joint(1.0, l1, 0.0, 0.1),
        Link::about_joint(m2, 0.6, lc2, j2),
        9.81,
    )
    .unwrap();
    assert!(!arm.link2().is_physically_consistent());
    for q2 in [0.0, 1.0, PI] {
        assert!(mass_matrix(&arm, [0.0, q2]).det() > 0.0);
    }
    // M22 = 0: the field is named.
    let e = Arm::new(
        Link::about_joint(1.0, 1.0, 0.5, 0.3),
        Link::about_joint(1.0, 1.0, 0.0, 0.0),
        9.81,
    )
    .unwrap_err();
    assert!(
        matches!(&e, Error::InvalidParameter { field, .. } if field == "link2.joint_inertia"),
        "{e:?}"
    );
}

#[test]
fn new_parameters_are_validated() {
    let field = |e: Error| match e {
        Error::InvalidParameter { field, .. } => field,
        other => panic!("{other:?}"),
    };
    let arm = Arm::default();
    assert_eq!(
        field(arm.clone().with_coulomb([-0.1, 0.0], 0.01).unwrap_err()),
        "coulomb[0]"
    );
    assert_eq!(
        field(arm.clone().with_coulomb([0.1, f64::NAN], 0.01).unwrap_err()),
        "coulomb[1]"
    );
    for v in [0.0, -1.0, f64::INFINITY] {
        assert_eq!(
            field(arm.clone().with_coulomb([0.1, 0.1], v).unwrap_err()),
            "coulomb_speed"
        );
    }
    assert_eq!(
        field(
            arm.clone()
                .with_rotors([1e-4, -1e-4], [1.0, 1.0])
                .unwrap_err()
        ),
        "rotor_inertia[1]"
    );
    assert_eq!(
        field(
            arm.clone()
                .with_rotors([1e-4, 1e-4], [f64::NAN, 1.0])
                .unwrap_err()
        ),
        "gear_ratio[0]"
    );
    let bad_joint = Link::about_joint(1.0, 1.0, 0.5, -0.1);
    assert_eq!(
        field(Arm::new(bad_joint, Link::uniform_rod(1.0, 1.0), 9.81).unwrap_err()),
        "link1.joint_inertia"
    );
    // A centre of mass past the tip, and one at the joint, are fine.
    let past = Link {
        com: 1.4,
        ..Link::uniform_rod(1.0, 1.0)
    };
    let at_joint = Link {
        com: 0.0,
        ..Link::uniform_rod(1.0, 1.0)
    };
    assert!(Arm::new(at_joint, past, 9.81).is_ok());
    // The two ways of giving an inertia describe the same arm.
    let com = Link::about_com(0.7, 0.9, 0.3, 0.02);
    let joint = Link::about_joint(0.7, 0.9, 0.3, 0.02 + 0.7 * 0.3 * 0.3);
    assert!(close(
        com.inertia_about_joint(),
        joint.inertia_about_joint(),
        1e-15
    ));
    assert!(close(joint.inertia_about_com(), 0.02, 1e-14));
    assert_eq!(joint.inertia, Inertia::AboutJoint(0.02 + 0.7 * 0.3 * 0.3));
    let (a, b) = (
        Arm::new(com, com, 9.81).unwrap(),
        Arm::new(joint, joint, 9.81).unwrap(),
    );
    let (ma, mb) = (mass_matrix(&a, [0.2, 0.9]).0, mass_matrix(&b, [0.2, 0.9]).0);
    for i in 0..2 {
        assert_close2(ma[i], mb[i], 1e-15, "M");
    }
}

#[test]
fn linearisation_sees_the_coulomb_slope() {
    let arm = everything();
    let h = 1e-7;
    for x in [
        State::new([-FRAC_PI_2, 0.0], [0.0, 0.0]),
        State::new([0.3, 0.8], [0.01, -0.03]),
        State::new([1.0, -2.0], [2.0, 1.0]),
    ] {
        let tau = [0.3, -0.2];
        let lin = linearize(&arm, &x, tau).unwrap();
        for j in 0..4 {
            let at = |s: f64| {
                let mut y = x.to_array();
                y[j] += s;
                let y = State::from_array(y);
                forward_dynamics(&arm, y.q, y.qd, tau).unwrap()
            };
            let col = common::fd(at, h);
            for (i, fd) in col.iter().enumerate() {
                let a = lin.a[2 + i][j];
                assert!(close(a, *fd, 1e-5), "A[{}][{j}] = {a} vs {fd}", 2 + i,);
            }
        }
    }
}

#[test]
fn coulomb_arms_take_the_scalar_path_of_the_batch() {
    use elbow::batch::{forward_dynamics as batch_fd, step_rk4, Batch};
    let arm = everything();
    let n = 37;
    let mut x = Batch::zeros(n);
    for i in 0..n {
        let s = i as f64 / n as f64;
        (x.q1[i], x.q2[i], x.qd1[i], x.qd2[i]) = (3.0 * s - 1.5, 1.0 - 2.0 * s, 0.1 * s - 0.05, s);
    }
    let (t1, t2) = (vec![0.2; n], vec![-0.1; n]);
    let (mut a1, mut a2) = (vec![0.0; n], vec![0.0; n]);
    batch_fd(&arm, &x, &t1, &t2, &mut a1, &mut a2).unwrap();
    for i in 0..n {
        let a =
            forward_dynamics(&arm, [x.q1[i], x.q2[i]], [x.qd1[i], x.qd2[i]], [0.2, -0.1]).unwrap();
        assert_eq!([a1[i], a2[i]], a);
    }
    let before = x.clone();
    step_rk4(&arm, &mut x, &t1, &t2, 1e-3).unwrap();
    for i in 0..n {
        let s = elbow::integrate::rk4(
            &mut |_, s: &State| forward_dynamics(&arm, s.q, s.qd, [0.2, -0.1]).unwrap(),
            0.0,
            &State::new([before.q1[i], before.q2[i]], [before.qd1[i], before.qd2[i]]),
            1e-3,
        );
        assert_eq!([x.q1[i], x.q2[i], x.qd1[i], x.qd2[i]], s.to_array());
    }
}

fn swing(arm: &Arm, integrator: Integrator, dt: f64, duration: f64, x0: State) -> Vec<Sample> {
    let mut rec = Vec::new();
    let setup = SimSetup {
        arm: arm.clone(),
        config: SimConfig {
            integrator,
            dt,
            duration,
            ..SimConfig::default()
        },
        controller: Box::new(elbow::control::Passive),
        environments: Vec::new(),
        initial: x0,
    };
    let r = simulate(setup, &mut rec, RunOptions::default()).unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    rec
}

#[test]
fn coulomb_work_and_rotor_energy_balance_the_account() {
    let arm = C1.arm();
    let x0 = State::new([0.2, -0.5], [0.0, 0.0]);
    for (integrator, dt, tol) in [
        (Integrator::Rk4, 5e-4, 1e-7),
        (
            Integrator::dormand_prince(1e-10, 1e-12).unwrap(),
            2e-3,
            1e-7,
        ),
    ] {
        let rec = swing(&arm, integrator, dt, 3.0, x0);
        let e0 = rec[0].energy;
        let last = rec.last().unwrap();
        // Released from rest under gravity: friction takes energy out, nothing puts it in.
        assert!(last.work.friction < -0.1, "{:?}", last.work);
        let worst = rec
            .iter()
            .map(|s| (s.energy - e0 - s.work.total()).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < tol * last.work.friction.abs(),
            "{}: {worst:e} J",
            integrator.name()
        );
    }
}

#[test]
fn step_derivatives_see_coulomb_friction_and_rotors() {
    // The exact Jacobian of one step against central differences of the step itself, for
    // each integrator, near rest (where the Coulomb slope is steep) and in motion.
    use elbow::derivatives::step;
    let arm = everything();
    let (tau, dt, h) = ([0.3, -0.2], 1e-3, 1e-7);
    for integrator in [
        Integrator::Rk4,
        Integrator::Euler,
        Integrator::SemiImplicitEuler,
    ] {
        for x in [
            State::new([0.3, 0.8], [0.01, -0.03]),
            State::new([1.0, -2.0], [2.0, 1.0]),
        ] {
            let (_, jac) = step(&arm, integrator, &x, tau, dt).unwrap();
            for j in 0..4 {
                let at = |s: f64| {
                    let mut y = x.to_array();
                    y[j] += s;
                    step(&arm, integrator, &State::from_array(y), tau, dt)
                        .unwrap()
                        .0
                        .to_array()
                };
                let (p, m) = (at(h), at(-h));
                for i in 0..4 {
                    let fd = (p[i] - m[i]) / (2.0 * h);
                    let a = jac.a[i][j];
                    assert!(
                        close(a, fd, 1e-6),
                        "{}: A[{i}][{j}] = {a} vs {fd}",
                        integrator.name()
                    );
                }
            }
        }
    }
}
