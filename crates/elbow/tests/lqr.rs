//! Riccati solvers and LQR design, checked by identities the solvers do not use: the
//! equation rebuilt from the answer, `K = R⁻¹ Bᵀ S`, the trace and determinant of the closed
//! loop against its eigenvalues, and the cost of the closed-loop motion integrated
//! numerically against `x0ᵀ S x0`.
#![allow(clippy::unwrap_used, clippy::panic, clippy::needless_range_loop)]

use elbow::lqr::{care, dare, design, discretize_zoh, Mat4, Weights, UPRIGHT};
use elbow::{Arm, Error, Link};

type M4 = [[f64; 4]; 4];

fn mm(a: &M4, b: &M4) -> M4 {
    let mut o = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..4 {
                o[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    o
}

fn tr(a: &M4) -> M4 {
    let mut o = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            o[i][j] = a[j][i];
        }
    }
    o
}

/// `B R⁻¹ Bᵀ` for a diagonal R.
fn gmat(b: &[[f64; 2]; 4], r: [f64; 2]) -> M4 {
    let mut o = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            o[i][j] = b[i][0] * b[j][0] / r[0] + b[i][1] * b[j][1] / r[1];
        }
    }
    o
}

fn fro(a: &M4) -> f64 {
    a.iter().flatten().map(|v| v * v).sum::<f64>().sqrt()
}

fn arms() -> Vec<(&'static str, Arm)> {
    let spong = Arm::spong_acrobot();
    vec![
        ("full", spong.clone()),
        (
            "acrobot",
            spong.clone().with_actuated([false, true]).unwrap(),
        ),
        (
            "pendubot",
            spong.clone().with_actuated([true, false]).unwrap(),
        ),
        (
            "default-friction",
            Arm::default().with_friction([0.1, 0.05]).unwrap(),
        ),
    ]
}

fn diag(q: [f64; 4]) -> M4 {
    let mut o = [[0.0; 4]; 4];
    for i in 0..4 {
        o[i][i] = q[i];
    }
    o
}

#[test]
fn care_solution_satisfies_the_equation_and_stabilises() {
    let w = Weights::default();
    for (name, arm) in arms() {
        let d = design(&arm, UPRIGHT, &w, None).unwrap();
        let (a, b, s, k) = (d.a, d.b, *d.s(), *d.k());
        let r = [1.0, 1.0];
        let g = gmat(&b, r);
        let q = diag(w.q);
        // Aᵀ S + S A − S G S + Q, rebuilt here.
        let ats = mm(&tr(&a), &s);
        let sa = mm(&s, &a);
        let sgs = mm(&mm(&s, &g), &s);
        let mut res = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                res[i][j] = ats[i][j] + sa[i][j] - sgs[i][j] + q[i][j];
            }
        }
        let rel = fro(&res) / (fro(&ats) + fro(&sa) + fro(&sgs) + fro(&q));
        assert!(rel < 1e-11, "{name}: residual {rel:e}");
        assert!(d.riccati.residual < 1e-11, "{name}");
        // S symmetric; K = R⁻¹ Bᵀ S; a passive joint's row is zero.
        for i in 0..4 {
            for j in 0..4 {
                assert!((s[i][j] - s[j][i]).abs() <= 1e-12 * fro(&s), "{name}");
            }
        }
        for u in 0..2 {
            for j in 0..4 {
                let want: f64 = (0..4).map(|i| b[i][u] * s[i][j]).sum::<f64>() / r[u];
                assert!(
                    (k[u][j] - want).abs() <= 1e-12 * fro(&s),
                    "{name}: K[{u}][{j}]"
                );
            }
            if !arm.actuated()[u] {
                assert_eq!(k[u], [0.0; 4], "{name}");
            }
        }
        // Closed loop: every eigenvalue in the left half-plane, and the eigenvalues are those
        // of A − B K (their sum is the trace, their product the determinant).
        let mut acl = a;
        for i in 0..4 {
            for j in 0..4 {
                acl[i][j] -= b[i][0] * k[0][j] + b[i][1] * k[1][j];
            }
        }
        let eig = d.closed_loop_eigenvalues;
        assert!(eig.iter().all(|l| l[0] < 0.0), "{name}: {eig:?}");
        let trace: f64 = (0..4).map(|i| acl[i][i]).sum();
        let sum: f64 = eig.iter().map(|l| l[0]).sum();
        assert!(
            (trace - sum).abs() < 1e-9 * trace.abs(),
            "{name}: {trace} vs {sum}"
        );
        let mut prod = [1.0, 0.0];
        for l in eig {
            prod = [
                prod[0] * l[0] - prod[1] * l[1],
                prod[0] * l[1] + prod[1] * l[0],
            ];
        }
        let det = det4(&acl);
        assert!(
            (prod[0] - det).abs() < 1e-8 * det.abs(),
            "{name}: {prod:?} vs {det}"
        );
        assert!(prod[1].abs() < 1e-8 * det.abs());
        // The cost of the closed-loop motion from x0 is x0ᵀ S x0 (RK4 on the linear system).
        let x0 = [0.02, -0.03, 0.01, 0.05];
        let mut x = x0;
        let mut cost = 0.0;
        let h = 1e-3;
        let running = |x: &[f64; 4]| {
            let u = [
                -(0..4).map(|j| k[0][j] * x[j]).sum::<f64>(),
                -(0..4).map(|j| k[1][j] * x[j]).sum::<f64>(),
            ];
            (0..4).map(|i| w.q[i] * x[i] * x[i]).sum::<f64>() + u[0] * u[0] + u[1] * u[1]
        };
        let f = |x: &[f64; 4]| -> [f64; 4] {
            let mut o = [0.0; 4];
            for i in 0..4 {
                o[i] = (0..4).map(|j| acl[i][j] * x[j]).sum();
            }
            o
        };
        for _ in 0..200_000 {
            // Augment the state with the running cost: one RK4 step of (x, c).
            let k1 = f(&x);
            let x2: [f64; 4] = std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]);
            let k2 = f(&x2);
            let x3: [f64; 4] = std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]);
            let k3 = f(&x3);
            let x4: [f64; 4] = std::array::from_fn(|i| x[i] + h * k3[i]);
            let k4 = f(&x4);
            cost +=
                h / 6.0 * (running(&x) + 2.0 * running(&x2) + 2.0 * running(&x3) + running(&x4));
            x = std::array::from_fn(|i| {
                x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        let predicted: f64 = (0..4)
            .map(|i| (0..4).map(|j| x0[i] * s[i][j] * x0[j]).sum::<f64>())
            .sum();
        assert!(
            (cost - predicted).abs() < 1e-8 * predicted,
            "{name}: cost {cost} vs x0' S x0 {predicted}"
        );
    }
}

fn det4(a: &M4) -> f64 {
    // Laplace expansion along the first row.
    let minor = |c: usize| -> f64 {
        let m: Vec<Vec<f64>> = (1..4)
            .map(|i| (0..4).filter(|j| *j != c).map(|j| a[i][j]).collect())
            .collect();
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    (0..4)
        .map(|c| if c % 2 == 0 { 1.0 } else { -1.0 } * a[0][c] * minor(c))
        .sum()
}

#[test]
fn dare_solution_satisfies_the_equation_and_its_cost() {
    let w = Weights {
        q: [10.0, 10.0, 1.0, 1.0],
        r: [0.5, 2.0],
    };
    for (name, arm) in arms() {
        for dt in [1e-3, 1e-2, 0.05] {
            let d = design(&arm, UPRIGHT, &w, Some(dt)).unwrap();
            let (ad, bd) = discretize_zoh(&d.a, &d.b, dt).unwrap();
            let (s, k) = (*d.s(), *d.k());
            assert!(
                d.riccati.residual < 1e-11,
                "{name} {dt}: {:e}",
                d.riccati.residual
            );
            assert!(
                d.closed_loop_eigenvalues
                    .iter()
                    .all(|z| z[0].hypot(z[1]) < 1.0),
                "{name} {dt}"
            );
            // Sum of the stage costs of the sampled closed loop = x0ᵀ S x0.
            let x0 = [0.02, -0.03, 0.01, 0.05];
            let mut x = x0;
            let mut cost = 0.0;
            for _ in 0..(200.0 / dt) as usize {
                let u = [
                    -(0..4).map(|j| k[0][j] * x[j]).sum::<f64>(),
                    -(0..4).map(|j| k[1][j] * x[j]).sum::<f64>(),
                ];
                cost += (0..4).map(|i| w.q[i] * x[i] * x[i]).sum::<f64>()
                    + if arm.actuated()[0] {
                        w.r[0] * u[0] * u[0]
                    } else {
                        0.0
                    }
                    + if arm.actuated()[1] {
                        w.r[1] * u[1] * u[1]
                    } else {
                        0.0
                    };
                x = std::array::from_fn(|i| {
                    (0..4).map(|j| ad[i][j] * x[j]).sum::<f64>() + bd[i][0] * u[0] + bd[i][1] * u[1]
                });
            }
            let predicted: f64 = (0..4)
                .map(|i| (0..4).map(|j| x0[i] * s[i][j] * x0[j]).sum::<f64>())
                .sum();
            assert!(
                (cost - predicted).abs() < 1e-9 * predicted,
                "{name} dt {dt}: {cost} vs {predicted}"
            );
        }
    }
}

/// The zero-order hold matches integrating `ẋ = A x + B u` with `u` held (RK4, fine steps).
#[test]
fn zero_order_hold_matches_integration() {
    let d = design(&Arm::spong_acrobot(), UPRIGHT, &Weights::default(), None).unwrap();
    let dt = 0.02;
    let (ad, bd) = discretize_zoh(&d.a, &d.b, dt).unwrap();
    let (x0, u) = ([0.1, -0.2, 0.3, 0.4], [1.5, -0.7]);
    let f = |x: &[f64; 4]| -> [f64; 4] {
        std::array::from_fn(|i| {
            (0..4).map(|j| d.a[i][j] * x[j]).sum::<f64>() + d.b[i][0] * u[0] + d.b[i][1] * u[1]
        })
    };
    let n = 2000;
    let h = dt / n as f64;
    let mut x = x0;
    for _ in 0..n {
        let k1 = f(&x);
        let k2 = f(&std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]));
        let k3 = f(&std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]));
        let k4 = f(&std::array::from_fn(|i| x[i] + h * k3[i]));
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    for i in 0..4 {
        let zoh = (0..4).map(|j| ad[i][j] * x0[j]).sum::<f64>() + bd[i][0] * u[0] + bd[i][1] * u[1];
        assert!(
            (zoh - x[i]).abs() < 1e-12 * (1.0 + x[i].abs()),
            "{i}: {zoh} vs {}",
            x[i]
        );
    }
}

#[test]
fn a_passive_joint_without_gravity_is_unstabilizable_with_evidence() {
    let arm = Arm::new(
        *Arm::spong_acrobot().link1(),
        *Arm::spong_acrobot().link2(),
        0.0,
    )
    .unwrap()
    .with_actuated([false, true])
    .unwrap();
    for dt in [None, Some(0.01)] {
        let e = design(&arm, UPRIGHT, &Weights::default(), dt).unwrap_err();
        match e {
            Error::Unstabilizable {
                mode,
                controllable_rank,
                discrete,
            } => {
                assert_eq!(controllable_rank, 2);
                assert_eq!(discrete, dt.is_some());
                let expect = if discrete { [1.0, 0.0] } else { [0.0, 0.0] };
                assert!(
                    (mode[0] - expect[0]).abs() < 1e-6 && mode[1].abs() < 1e-6,
                    "{mode:?}"
                );
            }
            other => panic!("{other:?}"),
        }
        let msg = design(&arm, UPRIGHT, &Weights::default(), dt)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("cannot be stabilised") && msg.contains("dimension 2"),
            "{msg}"
        );
    }
    // Fully actuated, the same arm is fine without gravity.
    let full = Arm::new(*arm.link1(), *arm.link2(), 0.0).unwrap();
    assert!(design(&full, [0.3, 0.4], &Weights::default(), None).is_ok());
}

#[test]
fn bad_settings_are_errors() {
    let acrobot = Arm::spong_acrobot().with_actuated([false, true]).unwrap();
    let w = Weights::default();
    // Not an equilibrium for the passive shoulder.
    let e = design(&acrobot, [0.3, 0.0], &w, None).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidSetting {
                name: "passive shoulder's gravity torque at the requested pose (N m)",
                ..
            }
        ),
        "{e:?}"
    );
    // The other three gravity equilibria are fine for it (any pose for a full arm).
    for at in [[-UPRIGHT[0], 0.0], [UPRIGHT[0], std::f64::consts::PI]] {
        assert!(design(&acrobot, at, &w, None).is_ok(), "{at:?}");
    }
    assert!(design(&Arm::spong_acrobot(), [0.3, 0.2], &w, None).is_ok());
    for bad in [
        Weights {
            q: [-1.0, 1.0, 1.0, 1.0],
            ..w
        },
        Weights {
            q: [f64::NAN, 1.0, 1.0, 1.0],
            ..w
        },
        Weights { r: [1.0, 0.0], ..w },
    ] {
        assert!(matches!(
            design(&acrobot, UPRIGHT, &bad, None),
            Err(Error::InvalidSetting { .. })
        ));
    }
    // The passive joint's r is not used.
    assert!(design(&acrobot, UPRIGHT, &Weights { r: [0.0, 1.0], ..w }, None).is_ok());
    for dt in [0.0, -1.0, f64::INFINITY] {
        assert!(design(&acrobot, UPRIGHT, &w, Some(dt)).is_err());
    }
    // Zero state weights on a marginally stable mode: no stabilising solution exists with a
    // finite residual check failure or the closed loop check, never a garbage gain.
    let free = Arm::new(*acrobot.link1(), *acrobot.link2(), 0.0).unwrap();
    let zero = Weights { q: [0.0; 4], ..w };
    assert!(design(&free, UPRIGHT, &zero, None).is_err());
}

/// The raw solvers on a textbook case with a closed form: the double integrator
/// `A = [[0, 1], [0, 0]]`, `B = [0, 1]ᵀ`, `Q = I`, `R = 1` has
/// `S = [[√3, 1], [1, √3]]` (embedded twice, block-diagonally, in the 4×4 problem).
#[test]
fn double_integrator_has_its_closed_form() {
    let mut a: Mat4 = [[0.0; 4]; 4];
    a[0][1] = 1.0;
    a[2][3] = 1.0;
    let b = [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]];
    let q = diag([1.0; 4]);
    let r = [[1.0, 0.0], [0.0, 1.0]];
    let ric = care(&a, &b, &q, &r).unwrap();
    let r3 = 3f64.sqrt();
    let want = [
        [r3, 1.0, 0.0, 0.0],
        [1.0, r3, 0.0, 0.0],
        [0.0, 0.0, r3, 1.0],
        [0.0, 0.0, 1.0, r3],
    ];
    for i in 0..4 {
        for j in 0..4 {
            assert!((ric.s[i][j] - want[i][j]).abs() < 1e-13, "{:?}", ric.s);
        }
    }
    // Discrete double integrator with step h: a scalar check of the DARE through its residual
    // rebuilt here.
    let h = 0.1;
    let mut ad = diag([1.0; 4]);
    ad[0][1] = h;
    ad[2][3] = h;
    let bd = [[h * h / 2.0, 0.0], [h, 0.0], [0.0, h * h / 2.0], [0.0, h]];
    let d = dare(&ad, &bd, &q, &r).unwrap();
    let s = d.s;
    let bts: [[f64; 4]; 2] =
        std::array::from_fn(|u| std::array::from_fn(|j| (0..4).map(|i| bd[i][u] * s[i][j]).sum()));
    let m = [
        [
            1.0 + (0..4).map(|i| bts[0][i] * bd[i][0]).sum::<f64>(),
            (0..4).map(|i| bts[0][i] * bd[i][1]).sum::<f64>(),
        ],
        [
            (0..4).map(|i| bts[1][i] * bd[i][0]).sum::<f64>(),
            1.0 + (0..4).map(|i| bts[1][i] * bd[i][1]).sum::<f64>(),
        ],
    ];
    let btsa: [[f64; 4]; 2] = std::array::from_fn(|u| {
        std::array::from_fn(|j| (0..4).map(|i| bts[u][i] * ad[i][j]).sum())
    });
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let minv = [
        [m[1][1] / det, -m[0][1] / det],
        [-m[1][0] / det, m[0][0] / det],
    ];
    let atsa = mm(&mm(&tr(&ad), &s), &ad);
    for i in 0..4 {
        for j in 0..4 {
            let corr: f64 = (0..2)
                .map(|u| {
                    (0..2)
                        .map(|v| btsa[u][i] * minv[u][v] * btsa[v][j])
                        .sum::<f64>()
                })
                .sum();
            let res = atsa[i][j] - s[i][j] - corr + q[i][j];
            assert!(res.abs() < 1e-11 * fro(&s), "{i}{j}: {res:e}");
        }
    }
}

#[test]
fn wrap_brings_angles_into_minus_pi_to_pi() {
    use elbow::lqr::wrap;
    use std::f64::consts::PI;
    for (a, want) in [
        (1.5 * PI, -0.5 * PI),
        (-7.0, -7.0 + 2.0 * PI),
        (0.3, 0.3),
        (20.0 * PI + 0.1, 0.1),
    ] {
        assert!((wrap(a) - want).abs() < 1e-12, "{a}: {}", wrap(a));
    }
    for k in -50..50 {
        let a = k as f64 * 0.37;
        let w = wrap(a);
        assert!((-PI..=PI).contains(&w) && ((a - w) / (2.0 * PI)).fract().abs() < 1e-9);
    }
}

/// Odd but finite settings never panic: every design either succeeds with a stable closed
/// loop and a small residual, or is an error.
#[test]
fn odd_settings_are_answers_or_errors_never_panics() {
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut r = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let scales = [0.0, 1e-12, 1e-3, 1.0, 1e3, 1e9];
    for (name, arm) in arms() {
        for _ in 0..150 {
            let pick = |x: f64| scales[(x * scales.len() as f64) as usize % scales.len()];
            let w = Weights {
                q: [pick(r()), pick(r()), pick(r()), pick(r())],
                r: [pick(r()).max(1e-9), pick(r()).max(1e-9)],
            };
            let at = if arm.actuated() == [true, true] {
                [6.0 * r() - 3.0, 6.0 * r() - 3.0]
            } else {
                UPRIGHT
            };
            let dt = if r() < 0.5 {
                None
            } else {
                Some(pick(r()).max(1e-6))
            };
            if let Ok(d) = design(&arm, at, &w, dt) {
                assert!(
                    d.riccati.residual <= elbow::lqr::RESIDUAL_TOLERANCE,
                    "{name} {w:?} {at:?} {dt:?}"
                );
                // Discrete: inside the unit circle up to the rounding of z = 1 + w (the
                // design tests 2 Re w + |w|² < 0 on the shifted eigenvalues w, which keep the
                // distance to 1 that |z| itself rounds away at short periods).
                let stable = d.closed_loop_eigenvalues.iter().all(|l| match dt {
                    None => l[0] < 0.0,
                    Some(_) => l[0].hypot(l[1]) < 1.0 + 4.0 * f64::EPSILON,
                });
                assert!(
                    stable,
                    "{name} {w:?} {at:?} {dt:?}: {:?}",
                    d.closed_loop_eigenvalues
                );
                assert!(d.s().iter().flatten().all(|v| v.is_finite()));
            }
        }
    }
}

/// An underactuated arm rests wherever its passive joint needs no gravity torque, not only at
/// the four poses of a fully actuated arm without torque: the acrobot wherever the whole arm's
/// centre of mass is straight above the shoulder (`G1 cos q1 + G2 cos(q1 + q2) = 0`), the
/// pendubot wherever link 2 is vertical (`cos(q1 + q2) = 0`). Off that curve the design is
/// refused with a message naming the right condition. On it, the LQR stabilises and a
/// simulation from a nearby state comes back (with the motor holding the pose).
#[test]
fn underactuated_equilibria_are_curves_and_the_lqr_balances_on_them() {
    use elbow::underactuated::Lqr;
    use elbow::{simulate, RunOptions, SimConfig, SimSetup, State};
    let spong = Arm::spong_acrobot();
    let (l1, l2, g) = (spong.link1(), spong.link2(), spong.gravity());
    let (g1, g2) = (
        g * (l1.mass * l1.com + l2.mass * l1.length),
        g * l2.mass * l2.com,
    );
    let acrobot = spong.clone().with_actuated([false, true]).unwrap();
    let pendubot = spong.with_actuated([true, false]).unwrap();
    // Acrobot: q1 = 1.2, cos(q1 + q2) = −G1 cos q1 / G2 with q1 + q2 in (0, π).
    let q1: f64 = 1.2;
    let at_a = [q1, (-g1 * q1.cos() / g2).acos() - q1];
    // Pendubot: q1 = 0.8, q1 + q2 = π/2.
    let at_p = [0.8, std::f64::consts::FRAC_PI_2 - 0.8];
    for (name, arm, at, passive) in [
        ("acrobot", &acrobot, at_a, 0),
        ("pendubot", &pendubot, at_p, 1),
    ] {
        let d =
            design(arm, at, &Weights::default(), None).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            d.closed_loop_eigenvalues.iter().all(|l| l[0] < 0.0),
            "{name}: {d:?}"
        );
        let mut lqr = Lqr::new(d);
        let setup = SimSetup {
            arm: arm.clone(),
            config: SimConfig {
                duration: 10.0,
                ..SimConfig::default()
            },
            controller: Box::new(&mut lqr),
            environments: Vec::new(),
            initial: State::new([at[0] + 0.01, at[1] - 0.01], [0.0, 0.0]),
        };
        let r = simulate(setup, &mut elbow::sim::Discard, RunOptions::default()).unwrap();
        let last = r.summary.last;
        let err = (last.state.q[0] - at[0])
            .abs()
            .max((last.state.q[1] - at[1]).abs());
        assert!(err < 1e-6, "{name}: ended {err} rad away");
        assert_eq!(last.tau[passive], 0.0);
        assert!(r.summary.balance.unwrap().held_from.is_some(), "{name}");
        // Off the curve: refused, and the message names the condition for this arm.
        let off = [at[0] + 0.1, at[1]];
        let e = design(arm, off, &Weights::default(), None)
            .unwrap_err()
            .to_string();
        let want = ["G1 cos q1 + G2 cos(q1 + q2) = 0", "cos(q1 + q2) = 0"][passive];
        assert!(
            e.contains("not an equilibrium") && e.contains(want),
            "{name}: {e}"
        );
    }
}

/// Short control periods: the discrete design exists and tends to the continuous one
/// (`K_d → K` as `h → 0`). Its closed-loop eigenvalues crowd at `z ≈ 1 + h λ`; the stability
/// test works on `z − 1`, where testing `|z| < 1` had rounded the margin away and refused
/// periods like 4e-5 s and 1e-5 s at random.
#[test]
fn short_periods_give_the_continuous_gain_in_the_limit() {
    let arm = Arm::spong_acrobot()
        .with_actuated([false, true])
        .unwrap()
        .with_friction([0.1, 0.1])
        .unwrap();
    let w = Weights::default();
    let kc = *design(&arm, UPRIGHT, &w, None).unwrap().k();
    let norm = |k: &[[f64; 4]; 2]| k.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
    for h in [4e-5, 3e-5, 1.5e-5, 1e-5, 7e-6, 3e-6, 1e-6] {
        let d = design(&arm, UPRIGHT, &w, Some(h)).unwrap_or_else(|e| panic!("{h}: {e}"));
        let kd = d.k();
        let diff: [[f64; 4]; 2] =
            std::array::from_fn(|i| std::array::from_fn(|j| kd[i][j] - kc[i][j]));
        let rel = norm(&diff) / norm(&kc);
        assert!(rel < 1e-3, "{h}: |K_d − K| / |K| = {rel}");
        assert!(d.closed_loop_eigenvalues.iter().all(|z| z[0] < 1.0), "{h}");
    }
}

/// Issue 18, item 9: a rank test on `[B, AB, A²B, A³B]` with a fixed threshold called damped
/// and badly scaled arms "cannot be stabilised" although SciPy stabilises each. The solver
/// decides now; each design here must satisfy its own Riccati equation (recomputed in this
/// test) and give a stable closed loop (eigenvalues from the characteristic polynomial's
/// Routh–Hurwitz test, independent of the library's eigen-solver).
#[test]
fn damped_and_badly_scaled_arms_are_stabilised() {
    let uniform = Link::uniform_rod;
    let acrobot = |friction: [f64; 2], lc2: Option<f64>| {
        let mut l2 = uniform(1.0, 1.0);
        if let Some(c) = lc2 {
            l2.com = c;
            l2.inertia = elbow::Inertia::AboutCom(0.1);
        }
        Arm::new(uniform(1.0, 1.0), l2, 9.81)
            .unwrap()
            .with_friction(friction)
            .unwrap()
            .with_actuated([false, true])
            .unwrap()
    };
    let pendubot = Arm::new(uniform(1.0, 1.0), uniform(1.0, 1.0), 9.81)
        .unwrap()
        .with_friction([10.0, 10.0])
        .unwrap()
        .with_actuated([true, false])
        .unwrap();
    let swing_up = Arm::spong_acrobot()
        .with_friction([0.0, 10.0])
        .unwrap()
        .with_actuated([false, true])
        .unwrap();
    let expensive = Weights {
        q: [10.0, 10.0, 1.0, 1.0],
        r: [1e6, 1e6],
    };
    let cases: Vec<(&str, Arm, Weights)> = vec![
        (
            "acrobot friction [0, 5]",
            acrobot([0.0, 5.0], None),
            Weights::default(),
        ),
        ("pendubot friction [10, 10]", pendubot, Weights::default()),
        (
            "Spong acrobot, elbow damping 10",
            swing_up,
            Weights::default(),
        ),
        (
            "acrobot lc2 = 0",
            acrobot([0.0, 0.0], Some(0.0)),
            Weights::default(),
        ),
        ("Spong, r = 1e6", Arm::spong_acrobot(), expensive),
        // `elbow lqr --r 1e6` (the default arm): the normal equations of the stable subspace
        // squared a condition number of 1e9 and gave a non-stabilising S.
        ("default arm, r = 1e6", Arm::default(), expensive),
    ];
    for (name, arm, w) in cases {
        let d = design(&arm, UPRIGHT, &w, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        let act = arm.actuated();
        let r = [
            if act[0] { w.r[0] } else { 1.0 },
            if act[1] { w.r[1] } else { 1.0 },
        ];
        let g = gmat(&d.b, r);
        let s = &d.riccati.s;
        let q = diag(w.q);
        let (ats, sa, sgs) = (mm(&tr(&d.a), s), mm(s, &d.a), mm(&mm(s, &g), s));
        let mut res = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                res[i][j] = ats[i][j] + sa[i][j] - sgs[i][j] + q[i][j];
            }
        }
        let scale = fro(&ats) + fro(&sa) + fro(&sgs) + fro(&q);
        assert!(
            fro(&res) <= 1e-8 * scale,
            "{name}: residual {}",
            fro(&res) / scale
        );
        // Closed loop A − B K: stable iff every Hurwitz determinant of its characteristic
        // polynomial is positive.
        let k = &d.riccati.k;
        let mut ac = d.a;
        for i in 0..4 {
            for j in 0..4 {
                ac[i][j] -= d.b[i][0] * k[0][j] + d.b[i][1] * k[1][j];
            }
        }
        assert!(hurwitz_stable(&ac), "{name}: closed loop not stable");
    }
}

/// Routh–Hurwitz for a 4×4 matrix: `λ⁴ + c1 λ³ + c2 λ² + c3 λ + c4` from the traces of its
/// powers (Newton's identities), stable iff `c1, c3, c4 > 0`, `c1 c2 − c3 > 0` and
/// `c3 (c1 c2 − c3) − c1² c4 > 0`.
fn hurwitz_stable(a: &M4) -> bool {
    let a2 = mm(a, a);
    let a3 = mm(&a2, a);
    let a4 = mm(&a3, a);
    let t = |m: &M4| (0..4).map(|i| m[i][i]).sum::<f64>();
    let (p1, p2, p3, p4) = (t(a), t(&a2), t(&a3), t(&a4));
    let c1 = -p1;
    let c2 = -(c1 * p1 + p2) / 2.0;
    let c3 = -(c2 * p1 + c1 * p2 + p3) / 3.0;
    let c4 = -(c3 * p1 + c2 * p2 + c1 * p3 + p4) / 4.0;
    c1 > 0.0
        && c3 > 0.0
        && c4 > 0.0
        && c1 * c2 - c3 > 0.0
        && c3 * (c1 * c2 - c3) - c1 * c1 * c4 > 0.0
}
