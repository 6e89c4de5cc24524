//! elbow::sysid against independent oracles: the regressor against elbow's inverse dynamics
//! and against finite differences of the Lagrangian with rotor energies; the filter and the
//! protocol against SciPy (validation/sysid.py's reference file); exact recovery of known
//! parameters from synthetic data; the held-out numbers on DFKI's measured runs.

#![allow(clippy::unwrap_used, clippy::panic, clippy::needless_range_loop)]

mod sysid_common;

use elbow::sysid::arm::BaseArm;
use elbow::sysid::filter::{gradient, Butterworth};
use elbow::sysid::lsq::P;
use elbow::sysid::{
    choose_arm, fit, leave_one_run_out, preprocess, regressor, rms_error, torque, FitOptions,
    IdentifiedArm, Known, Model, Preprocess, Run, Samples, SysidError,
};

fn reference() -> serde_json::Value {
    let text = include_str!("../../../validation/sysid_reference.json");
    serde_json::from_str(text).expect("validation/sysid_reference.json")
}

/// A deterministic pseudo-random stream in [-1, 1) (no dependency).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn lumpy_arm() -> IdentifiedArm {
    IdentifiedArm {
        length: [0.2, 0.3],
        gravity: 9.81,
        mass: [0.52, 0.63],
        com: [0.2, 0.256],
        joint_inertia: [0.0319, 0.0509],
        friction: [0.004, 0.002],
        coulomb: [0.25, 0.19],
        coulomb_speed: 0.05,
        coulomb_time: 0.0,
        rotor_inertia: [6.3e-5, 6.3e-5],
        gear_ratio: [6.0, -6.0],
    }
}

#[test]
fn regressor_equals_inverse_dynamics_of_elbow_arms() {
    // elbow's own dynamics (the Arm with joint inertias, Coulomb friction and geared rotors)
    // is the oracle; centres of mass may lie past the tip.
    // Joint inertias around m lc² (some implied COM inertias negative, some arms invalid):
    // sysid's validity check and the Arm's must agree on every one.
    let mut rng = Lcg(7);
    let mut valid = 0;
    for _ in 0..400 {
        let (m, lc2) = (
            [1.0 + rng.next().abs(), 0.5 + rng.next().abs()],
            0.2 + 0.8 * rng.next().abs(),
        );
        let ident = IdentifiedArm {
            length: [0.5 + rng.next().abs(), 0.7],
            gravity: 9.81,
            mass: m,
            com: [0.3, lc2],
            joint_inertia: [
                (0.3 + 0.2 * rng.next()) * (1.0 + m[1]),
                m[1] * lc2 * lc2 * (1.0 + 0.3 * rng.next()),
            ],
            friction: [0.1 * rng.next().abs(), 0.2 * rng.next().abs()],
            coulomb: [0.3 * rng.next().abs(), 0.2 * rng.next().abs()],
            coulomb_speed: 0.01 + 0.1 * rng.next().abs(),
            coulomb_time: 0.0,
            rotor_inertia: [1e-4 * rng.next().abs(), 1e-4 * rng.next().abs()],
            gear_ratio: [6.0 * rng.next(), -6.0 * rng.next()],
        };
        let built = ident.to_arm();
        assert_eq!(
            ident.validate().is_ok(),
            built.is_ok(),
            "{ident:?}: {built:?}"
        );
        let Ok(arm) = built else { continue };
        valid += 1;
        assert_eq!(IdentifiedArm::from_arm(&arm), ident);
        let q = [3.0 * rng.next(), 3.0 * rng.next()];
        let qd = [4.0 * rng.next(), 4.0 * rng.next()];
        let qdd = [9.0 * rng.next(), 9.0 * rng.next()];
        let want = elbow::dynamics::inverse_dynamics(&arm, q, qd, qdd).unwrap();
        let got = torque(&ident.known(), &ident.base_parameters(), q, qd, qdd);
        for j in 0..2 {
            assert!(
                (got[j] - want[j]).abs() < 1e-12 * (1.0 + want[j].abs()),
                "{got:?} vs {want:?}"
            );
        }
    }
    assert!(
        valid > 100 && valid < 400,
        "{valid} valid arms of 400: both kinds must occur"
    );
}

/// Kinetic energy with the rotors: ½ q̇ᵀ M_links q̇ + ½ Ir1 (n1 q̇1)² + ½ Ir2 (q̇1 + n2 q̇2)²,
/// written from the links' velocities, not from the regressor's M.
fn kinetic(a: &IdentifiedArm, q: [f64; 2], qd: [f64; 2]) -> f64 {
    let (l1, [m1, m2], [lc1, lc2], [j1, j2]) = (a.length[0], a.mass, a.com, a.joint_inertia);
    let w1 = qd[0];
    let w2 = qd[0] + qd[1];
    // Link 1 rotates about the base: ½ J1 w1². Link 2: COM velocity from the elbow's motion.
    let (s1, c1) = q[0].sin_cos();
    let (s12, c12) = (q[0] + q[1]).sin_cos();
    let vx = -l1 * s1 * w1 - lc2 * s12 * w2;
    let vy = l1 * c1 * w1 + lc2 * c12 * w2;
    let i2c = j2 - m2 * lc2 * lc2;
    let _ = (m1, lc1);
    0.5 * j1 * w1 * w1
        + 0.5 * m2 * (vx * vx + vy * vy)
        + 0.5 * i2c * w2 * w2
        + 0.5 * a.rotor_inertia[0] * (a.gear_ratio[0] * qd[0]).powi(2)
        + 0.5 * a.rotor_inertia[1] * (qd[0] + a.gear_ratio[1] * qd[1]).powi(2)
}

fn potential(a: &IdentifiedArm, q: [f64; 2]) -> f64 {
    let y1 = a.com[0] * q[0].sin();
    let y2 = a.length[0] * q[0].sin() + a.com[1] * (q[0] + q[1]).sin();
    a.gravity * (a.mass[0] * y1 + a.mass[1] * y2)
}

#[test]
fn regressor_equals_lagrangian_with_rotors_and_coulomb() {
    // τ = d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q + friction, every derivative by central differences.
    let a = lumpy_arm();
    let mut rng = Lcg(11);
    let h = 1e-5;
    for _ in 0..100 {
        let q = [3.0 * rng.next(), 3.0 * rng.next()];
        let qd = [4.0 * rng.next(), 4.0 * rng.next()];
        let qdd = [9.0 * rng.next(), 9.0 * rng.next()];
        let dtdqd = |q: [f64; 2], qd: [f64; 2], i: usize| {
            let (mut p, mut m) = (qd, qd);
            p[i] += h;
            m[i] -= h;
            (kinetic(&a, q, p) - kinetic(&a, q, m)) / (2.0 * h)
        };
        let mut tau = [0.0; 2];
        for (i, t) in tau.iter_mut().enumerate() {
            // d/dt ∂T/∂q̇_i along (q + q̇ s, q̇ + q̈ s).
            let adv = |s: f64| {
                dtdqd(
                    [q[0] + qd[0] * s, q[1] + qd[1] * s],
                    [qd[0] + qdd[0] * s, qd[1] + qdd[1] * s],
                    i,
                )
            };
            let ddt = (adv(h) - adv(-h)) / (2.0 * h);
            let (mut p, mut m) = (q, q);
            p[i] += h;
            m[i] -= h;
            let dl = (kinetic(&a, p, qd) - potential(&a, p) - kinetic(&a, m, qd)
                + potential(&a, m))
                / (2.0 * h);
            let v = a.coulomb_speed;
            *t = ddt - dl
                + a.friction[i] * qd[i]
                + a.coulomb[i] * std::f64::consts::FRAC_2_PI * (qd[i] / v).atan();
        }
        let got = torque(&a.known(), &a.base_parameters(), q, qd, qdd);
        for j in 0..2 {
            assert!(
                (got[j] - tau[j]).abs() < 1e-5,
                "joint {j}: {} vs {}",
                got[j],
                tau[j]
            );
        }
    }
}

#[test]
fn butterworth_matches_scipy_butter() {
    let r = reference();
    let f = Butterworth::new(3, 0.02).unwrap();
    for (name, ours) in [("b", f.numerator()), ("a", f.denominator())] {
        let theirs: Vec<f64> = r["butter"][name]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        for (x, y) in ours.iter().zip(&theirs) {
            assert!(
                (x - y).abs() <= 1e-13 * y.abs().max(1e-3),
                "{name}: {ours:?} vs {theirs:?}"
            );
        }
    }
}

#[test]
fn filtfilt_keeps_constants_and_lines_and_has_no_phase_lag() {
    let f = Butterworth::new(3, 0.05).unwrap();
    let n = 2000;
    let line: Vec<f64> = (0..n).map(|i| 0.3 + 0.01 * i as f64).collect();
    // The odd extension continues a line, so once the start-up transient has decayed
    // (SciPy: 2.7e-8 at sample 150, 2.4e-12 beyond 300) the line passes unchanged.
    let y = f.filtfilt(&line).unwrap();
    for i in 300..n - 300 {
        assert!(
            (line[i] - y[i]).abs() < 1e-9,
            "line at {i}: {} vs {}",
            line[i],
            y[i]
        );
    }
    let flat = vec![0.7; 300];
    assert!(f
        .filtfilt(&flat)
        .unwrap()
        .iter()
        .all(|y| (y - 0.7).abs() < 1e-12));
    // A slow sine passes with gain |H|² and no shift: its peak stays put.
    let w = 2.0 * std::f64::consts::PI * 0.002; // 0.004 of Nyquist, far below 0.05
    let s: Vec<f64> = (0..n).map(|i| (w * i as f64).sin()).collect();
    let y = f.filtfilt(&s).unwrap();
    for i in 200..n - 200 {
        assert!((y[i] - s[i]).abs() < 1e-3, "sample {i}");
    }
}

#[test]
fn gradient_is_exact_for_quadratics_on_jittered_time() {
    let mut rng = Lcg(3);
    let mut t = vec![0.0];
    for _ in 0..500 {
        let last = *t.last().unwrap();
        t.push(last + 0.002 * (1.0 + 0.8 * rng.next().abs()));
    }
    let f: Vec<f64> = t.iter().map(|t| 1.0 - 2.0 * t + 3.0 * t * t).collect();
    let d = gradient(&f, &t).unwrap();
    for i in 1..t.len() - 1 {
        assert!((d[i] - (-2.0 + 6.0 * t[i])).abs() < 1e-9, "{i}");
    }
}

fn synthetic_runs(arm: &IdentifiedArm, offsets: [[f64; 2]; 3]) -> Vec<Samples> {
    let theta = arm.base_parameters();
    let mut rng = Lcg(5);
    offsets
        .iter()
        .enumerate()
        .map(|(r, off)| {
            let mut s = Samples {
                name: format!("synthetic {r}"),
                time: vec![],
                q: vec![],
                qd: vec![],
                qdd: vec![],
                tau: vec![],
                median_step: 0.002,
                gaps: 0,
            };
            for _ in 0..400 {
                let q = [3.0 * rng.next(), 3.0 * rng.next()];
                let qd = [4.0 * rng.next(), 4.0 * rng.next()];
                let qdd = [9.0 * rng.next(), 9.0 * rng.next()];
                let t = torque(&arm.known(), &theta, q, qd, qdd);
                s.q.push(q);
                s.qd.push(qd);
                s.qdd.push(qdd);
                s.tau.push([t[0] + off[0], t[1] + off[1]]);
            }
            s
        })
        .collect()
}

#[test]
fn fit_recovers_known_parameters_exactly() {
    let arm = lumpy_arm();
    let want = arm.base_parameters();
    // Plain least squares on exact torques; then the centred fit with per-run offsets added.
    for (opts, offsets) in [
        (FitOptions::plain(Model::Rotor, arm.known()), [[0.0; 2]; 3]),
        (
            FitOptions {
                coulomb_speeds: vec![arm.coulomb_speed],
                ..FitOptions::new(Model::Rotor, arm.known())
            },
            [[0.1, -0.05], [-0.02, 0.07], [0.0, 0.03]],
        ),
    ] {
        let runs = synthetic_runs(&arm, offsets);
        let f = fit(&runs, &opts).unwrap();
        for k in 0..P {
            assert!(
                (f.theta[k] - want[k]).abs() < 1e-9 * (1.0 + want[k].abs()),
                "θ{k}: {} vs {}",
                f.theta[k],
                want[k]
            );
        }
        assert!(f.condition.is_finite() && f.condition > 1.0);
    }
}

#[test]
fn cross_validation_finds_the_true_coulomb_speed() {
    let arm = lumpy_arm(); // v = 0.05
    let runs = synthetic_runs(&arm, [[0.0; 2]; 3]);
    let f = fit(&runs, &FitOptions::new(Model::Rotor, arm.known())).unwrap();
    assert_eq!(f.known.coulomb_speed, 0.05);
}

#[test]
fn chosen_arm_reproduces_theta_and_is_valid() {
    let arm = lumpy_arm();
    let runs = synthetic_runs(&arm, [[0.0; 2]; 3]);
    let f = fit(&runs, &FitOptions::plain(Model::Rotor, arm.known())).unwrap();
    let base = BaseArm {
        length: arm.length,
        gravity: 9.81,
        mass: [0.4, 0.6],
        gear_ratio: arm.gear_ratio,
    };
    let (chosen, choices) = choose_arm(&f, &base).unwrap();
    let back = chosen.base_parameters();
    for k in 0..P {
        assert!((back[k] - f.theta[k]).abs() < 1e-12, "θ{k}");
    }
    assert!(choices
        .iter()
        .any(|c| c.contains("rotor_inertia[0] = rotor_inertia[1]")));
    assert_eq!(chosen.mass, [0.4, 0.6]);
    // A base mass m2 too heavy for θ₃ = m1 lc1 + m2 l1 is lowered, and said so.
    let heavy = BaseArm {
        mass: [0.4, 5.0],
        ..base
    };
    let (chosen, choices) = choose_arm(&f, &heavy).unwrap();
    assert!(chosen.com[0].abs() < 1e-12 && choices.iter().any(|c| c.contains("behind its joint")));
}

#[test]
fn invalid_arms_are_refused_with_the_failing_condition() {
    let mut a = lumpy_arm();
    a.joint_inertia[1] = -1e-2; // below −n2² Ir2
    let e = a.validate().unwrap_err().to_string();
    assert!(e.contains("M22"), "{e}");
    let mut a = lumpy_arm();
    a.joint_inertia[0] = -0.05; // det M < 0 at cos q2 = 1 first
    let e = a.validate().unwrap_err().to_string();
    assert!(e.contains("det M"), "{e}");
}

fn small_run() -> Run {
    let mut run = Run {
        name: "bad".into(),
        ..Run::default()
    };
    for i in 0..400 {
        let t = 0.002 * i as f64;
        run.time.push(t);
        run.q.push([t.sin(), t.cos()]);
        run.qd.push([t.cos(), -t.sin()]);
        run.tau.push([0.1, 0.2]);
    }
    run
}

#[test]
fn bad_runs_are_refused_with_the_row() {
    let mut r = small_run();
    r.tau[123][1] = f64::NAN;
    assert_eq!(
        preprocess(&r, &Preprocess::default()),
        Err(SysidError::NonFinite {
            run: "bad".into(),
            row: 123
        })
    );
    let mut r = small_run();
    r.time[50] = r.time[49];
    assert!(matches!(
        preprocess(&r, &Preprocess::default()),
        Err(SysidError::TimeNotIncreasing { row: 50, .. })
    ));
    let mut r = small_run();
    r.time.truncate(200);
    assert!(matches!(
        preprocess(&r, &Preprocess::default()),
        Err(SysidError::Shape { .. })
    ));
    r.q.truncate(200);
    r.qd.truncate(200);
    r.tau.truncate(200);
    assert!(matches!(
        preprocess(&r, &Preprocess::default()),
        Err(SysidError::TooShort { needed: 250, .. })
    ));
}

#[test]
fn a_run_without_motion_cannot_identify_the_inertias() {
    let arm = lumpy_arm();
    let mut runs = synthetic_runs(&arm, [[0.0; 2]; 3]);
    for s in &mut runs {
        for i in 0..s.len() {
            s.q[i] = [0.3, 0.2];
            s.qd[i] = [0.0, 0.0];
            s.qdd[i] = [0.0, 0.0];
        }
    }
    match fit(&runs, &FitOptions::plain(Model::Rotor, arm.known())) {
        Err(SysidError::Unidentifiable { parameters, .. }) => {
            assert!(parameters.contains(&"J2"), "{parameters:?}")
        }
        other => panic!("expected Unidentifiable, got {other:?}"),
    }
}

fn lab_arm() -> IdentifiedArm {
    let dir = sysid_common::dfki_dir().expect("data");
    let text = std::fs::read_to_string(dir.join("model_parameters.yml")).unwrap();
    let p = |k: &str| -> f64 {
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("{k}:")))
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    let half_pi = std::f64::consts::FRAC_PI_2;
    IdentifiedArm {
        length: [p("l1"), p("l2")],
        gravity: p("g"),
        mass: [p("m1"), p("m2")],
        com: [p("r1"), p("r2")],
        joint_inertia: [p("I1"), p("I2")],
        friction: [p("b1"), p("b2")],
        coulomb: [p("cf1") * half_pi, p("cf2") * half_pi],
        coulomb_speed: 0.01,
        coulomb_time: 0.0,
        rotor_inertia: [p("Ir"), p("Ir")],
        gear_ratio: [p("gr"), -p("gr")],
    }
}

#[test]
fn dfki_runs_lab_model_and_held_out_fit_match_the_numpy_pipeline() {
    let Some(runs) = sysid_common::dfki_runs() else {
        eprintln!("skipped: no ../shared/data/dfki-acrobot-c1 beside the repository");
        return;
    };
    let r = reference();
    let samples: Vec<Samples> = runs
        .iter()
        .map(|run| preprocess(run, &Preprocess::default()).unwrap())
        .collect();
    let lab = lab_arm();
    let close = |a: f64, b: &serde_json::Value| (a - b.as_f64().unwrap()).abs() < 1e-9;
    for (k, s) in samples.iter().enumerate() {
        let e = rms_error(s, &lab.known(), &lab.base_parameters());
        assert!(
            close(e[0], &r["lab_rms"][k][0]) && close(e[1], &r["lab_rms"][k][1]),
            "run {k}: {e:?} vs {}",
            r["lab_rms"][k]
        );
    }
    let known = Known {
        coulomb_speed: 0.01,
        coulomb_time: 0.0,
        ..lab.known()
    };
    let held = leave_one_run_out(&samples, &FitOptions::new(Model::Rotor, known)).unwrap();
    let (mut ours, mut labm) = ([0.0; 2], [0.0; 2]);
    for (k, (e, f)) in held.iter().enumerate() {
        let want = &r["fit_holdout"][k];
        assert_eq!(
            f.known.coulomb_speed,
            want[2].as_f64().unwrap(),
            "run {k}: chosen v"
        );
        assert_eq!(
            f.known.coulomb_time,
            want[3].as_f64().unwrap(),
            "run {k}: chosen κ"
        );
        assert!(
            (e[0] - want[0].as_f64().unwrap()).abs() < 1e-7
                && (e[1] - want[1].as_f64().unwrap()).abs() < 1e-7,
            "run {k}: {e:?} vs {want}"
        );
        let l = rms_error(&samples[k], &lab.known(), &lab.base_parameters());
        for j in 0..2 {
            ours[j] += e[j] / held.len() as f64;
            labm[j] += l[j] / held.len() as f64;
        }
    }
    // The shipped fit beats the lab's own model on runs it never saw by the 15 % at
    // both joints (docs/sysid.md's table).
    assert!(
        ours[0] < 0.85 * labm[0] && ours[1] < 0.85 * labm[1],
        "held-out {ours:?} vs lab {labm:?}"
    );
    // The regressor is heap-free per sample; one call per sample for the record.
    let _ = regressor(&known, samples[0].q[0], samples[0].qd[0], samples[0].qdd[0]);
}

mod excitation {
    use super::*;
    use elbow::sysid::design::{design, DesignLimits};

    fn limits(iterations: usize) -> DesignLimits {
        let lab = lumpy_arm();
        DesignLimits {
            center: [-std::f64::consts::FRAC_PI_2, 0.0],
            position: [1.5, 1.5],
            rate: [6.0, 6.0],
            torque: [3.0, 3.0],
            theta: lab.base_parameters(),
            base_frequency: 0.1,
            harmonics: 5,
            samples: 400,
            iterations,
        }
    }

    #[test]
    fn fourier_state_is_consistent_with_its_derivatives() {
        let x = design(&limits(0), &lumpy_arm().known(), Model::Rotor, 1).unwrap();
        let h = 1e-5;
        for t in [0.0, 1.3, 7.7] {
            let (q, qd, qdd) = x.state(t);
            let (qp, qdp, _) = x.state(t + h);
            let (qm, qdm, _) = x.state(t - h);
            for j in 0..2 {
                assert!(((qp[j] - qm[j]) / (2.0 * h) - qd[j]).abs() < 1e-6);
                assert!(((qdp[j] - qdm[j]) / (2.0 * h) - qdd[j]).abs() < 1e-5);
            }
            // Periodic with the base period.
            let (q10, _, _) = x.state(t + 10.0);
            assert!((q10[0] - q[0]).abs() < 1e-9 && (q10[1] - q[1]).abs() < 1e-9);
        }
    }

    #[test]
    fn design_lowers_the_condition_number_within_the_limits_and_identifies_theta() {
        let arm = lumpy_arm();
        let start = design(&limits(0), &arm.known(), Model::Rotor, 1).unwrap();
        let x = design(&limits(1500), &arm.known(), Model::Rotor, 1).unwrap();
        assert!(
            x.condition < 0.5 * start.condition,
            "{} vs {}",
            x.condition,
            start.condition
        );
        let l = limits(0);
        for j in 0..2 {
            assert!(
                x.peaks[0][j] <= l.position[j] * 1.02,
                "position {:?}",
                x.peaks
            );
            assert!(x.peaks[1][j] <= l.rate[j] * 1.02, "rate {:?}", x.peaks);
            assert!(x.peaks[2][j] <= l.torque[j] * 1.02, "torque {:?}", x.peaks);
        }
        // Torques along the designed trajectory determine θ exactly.
        let theta = arm.base_parameters();
        let mut s = Samples {
            name: "designed".into(),
            time: vec![],
            q: vec![],
            qd: vec![],
            qdd: vec![],
            tau: vec![],
            median_step: 0.01,
            gaps: 0,
        };
        for i in 0..1000 {
            let (q, qd, qdd) = x.state(0.01 * i as f64);
            s.q.push(q);
            s.qd.push(qd);
            s.qdd.push(qdd);
            s.tau.push(torque(&arm.known(), &theta, q, qd, qdd));
        }
        let f = fit(&[s], &FitOptions::plain(Model::Rotor, arm.known())).unwrap();
        for k in 0..P {
            assert!(
                (f.theta[k] - theta[k]).abs() < 1e-8 * (1.0 + theta[k].abs()),
                "θ{k}"
            );
        }
    }
}
