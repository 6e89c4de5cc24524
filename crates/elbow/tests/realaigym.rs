//! The RealAIGym scorer against the leaderboard's own published scores, and DFKI's arms
//! against the leaderboard's published runs (one RK4 step per row).
#![allow(clippy::unwrap_used, clippy::panic)]

mod dfki;

use elbow::integrate::rk4;
use elbow::realaigym::{score, state_from_elbow, Robot};
use elbow::State;
use std::f64::consts::FRAC_PI_2;

/// Every published `scores.csv` recomputed from its `sim_swingup.csv.gz`, to 1e-9.
#[test]
fn reproduces_every_published_score() {
    for (robot, name, dir) in dfki::published_runs() {
        let rows = dfki::read_run(&dir);
        let s = score(Robot::from_name(robot).unwrap(), &rows.t, &rows.x, &rows.u).unwrap();
        let ours = [
            s.success,
            s.swingup_time,
            s.energy,
            s.max_tau,
            s.integ_tau,
            s.tau_cost,
            s.tau_smoothness,
            s.velocity_cost,
            s.score,
        ];
        let published = dfki::read_scores(&dir);
        assert_eq!(published.len(), 9, "{robot}/{name}: scores.csv columns");
        for ((column, want), got) in published.iter().zip(ours) {
            assert!(
                (got - want).abs() <= 1e-9,
                "{robot}/{name} {column}: published {want}, computed {got}"
            );
        }
    }
}

/// The leaderboard's dynamics: from each row, one RK4 step of dt = 2 ms under the next row's
/// torque lands on the next row (DFKI's angles converted: `q1 = q1_dfki − π/2`). This pins
/// `dfki::dfki_arm` (an equivalent re-parametrisation of the acrobot) to DFKI's model.
#[test]
fn dfki_arms_step_the_published_runs() {
    for (robot, name, dir) in dfki::published_runs() {
        let arm = dfki::dfki_arm(robot);
        let rows = dfki::read_run(&dir);
        let to_elbow = |x: [f64; 4]| State::new([x[0] - FRAC_PI_2, x[1]], [x[2], x[3]]);
        let mut worst = 0.0f64;
        for k in 0..rows.t.len() - 1 {
            let tau = rows.u[k + 1];
            let mut accel = |_: f64, s: &State| {
                elbow::dynamics::forward_dynamics_unchecked(&arm, s.q, s.qd, tau)
            };
            let next = rk4(&mut accel, 0.0, &to_elbow(rows.x[k]), 0.002);
            let got = state_from_elbow(next.to_array());
            for (g, want) in got.iter().zip(rows.x[k + 1]) {
                worst = worst.max((g - want).abs());
            }
        }
        assert!(
            worst < 1e-9,
            "{robot}/{name}: worst one-step mismatch {worst:e}"
        );
    }
}

/// Hand-made runs whose criteria follow from the definitions by arithmetic.
#[test]
fn criteria_of_a_constructed_run() {
    // 10 s at 2 ms: hanging until 1 s, then upright (q1 = π) at rest; u2 = 1 N·m throughout.
    let n = 5000;
    let t: Vec<f64> = (1..=n).map(|k| k as f64 * 0.002).collect();
    let x: Vec<[f64; 4]> = t
        .iter()
        .map(|&t| {
            if t < 1.0 - 1e-9 {
                [0.0; 4]
            } else {
                [std::f64::consts::PI, 0.0, 0.0, 0.0]
            }
        })
        .collect();
    let u = vec![[0.0, 1.0]; n];
    let s = score(Robot::Acrobot, &t, &x, &u).unwrap();
    assert_eq!(s.success, 1.0);
    // The first row of the final run of up rows is t = 1 s.
    assert!((s.swingup_time - 1.0).abs() < 1e-12, "{}", s.swingup_time);
    assert_eq!(s.max_tau, 1.0);
    // One jump of π in q1 with u1 = 0: no work.
    assert_eq!(s.energy, 0.0);
    // ∫|u| over 4999 intervals of 2 ms.
    assert!((s.integ_tau - 4999.0 * 0.002).abs() < 1e-9);
    assert!((s.tau_cost - 4999.0 * 0.002).abs() < 1e-9);
    assert_eq!(s.tau_smoothness, 0.0);
    assert_eq!(s.velocity_cost, 0.0);
    let penalty = 0.2 * 1.0 / 10.0 + 0.1 / 6.0 + 0.1 * 9.998 / 60.0 + 0.1 * 9.998 / 360.0;
    assert!((s.score - (1.0 - penalty)).abs() < 1e-12);
    // Never up: no success, score 0.
    let down = vec![[0.0; 4]; n];
    let s = score(Robot::Acrobot, &t, &down, &u).unwrap();
    assert_eq!((s.success, s.score), (0.0, 0.0));
    assert!(s.swingup_time.is_infinite());
    // Short run: no success even if up.
    let s = score(Robot::Pendubot, &t[..4000], &x[..4000], &u[..4000]).unwrap();
    assert_eq!(s.success, 0.0);
    // Mismatched columns are an error.
    assert!(score(Robot::Acrobot, &t, &x[..10], &u).is_err());
}
