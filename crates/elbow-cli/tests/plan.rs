//! `elbow plan`: the files it writes (their columns and keys are contracts), a plan that
//! replays step by step under the library's integrator, warm starts, and bad problems that
//! end with exit 3 and a reason.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use elbow::integrate::Integrator;
use elbow::State;
use std::path::{Path, PathBuf};

const PROBLEM: &str = r#"
arm = "default"
dt = 0.02
duration = 2.0
integrator = "rk4"
[start]
q = [-1.5707963267948966, 0.0]
qd = [0.0, 0.0]
[goal]
q = [1.5707963267948966, 0.0]
qd = [0.0, 0.0]
[cost]
state = [1.0, 1.0, 0.1, 0.1]
torque = [0.01, 0.01]
final = [1000.0, 1000.0, 100.0, 100.0]
"#;

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("elbow-plan-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn writes_a_plan_that_replays() {
    let dir = temp_dir("ok");
    std::fs::write(dir.join("p.toml"), PROBLEM).unwrap();
    let out = common::elbow_in(&dir, &["plan", "p.toml", "--out", "plan", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "cost",
        "iterations",
        "converged",
        "solve_time_s",
        "final_error",
    ] {
        assert!(report.get(key).is_some(), "plan.json lacks {key}: {report}");
    }
    assert_eq!(report["converged"], true);
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan/plan.json")).unwrap())
            .unwrap();
    assert_eq!(file["cost"], report["cost"]);
    let (header, rows) = read_csv(&dir.join("plan/trajectory.csv"));
    assert_eq!(header[..7], ["t", "q1", "q2", "qd1", "qd2", "tau1", "tau2"]);
    assert_eq!(header.len(), 15);
    assert_eq!(rows.len(), 101);
    let arm = elbow::Arm::default();
    for k in 0..100 {
        let (r, next) = (&rows[k], &rows[k + 1]);
        let x = State::new([r[1], r[2]], [r[3], r[4]]);
        let mut hint = 0.02;
        let x1 = Integrator::Rk4
            .advance(&arm, |_, _| Ok([r[5], r[6]]), 0.0, &x, 0.02, &mut hint)
            .unwrap();
        assert_eq!(
            x1.to_array(),
            [next[1], next[2], next[3], next[4]],
            "row {k} does not replay"
        );
    }
    let last = &rows[100];
    // Upright, perhaps after a turn the other way (the goal's angles are wrapped).
    let wrapped = elbow::lqr::wrap(last[1] - std::f64::consts::FRAC_PI_2);
    assert!(wrapped.abs() < 1e-2, "final q1 {}", last[1]);
    // A warm start from the plan itself converges at once.
    let warm = common::elbow_in(
        &dir,
        &[
            "plan",
            "p.toml",
            "--out",
            "plan2",
            "--init",
            "plan/trajectory.csv",
            "--json",
        ],
    );
    assert!(
        warm.status.success(),
        "{}",
        String::from_utf8_lossy(&warm.stderr)
    );
    let w: serde_json::Value = serde_json::from_slice(&warm.stdout).unwrap();
    assert!(
        w["iterations"].as_u64().unwrap() < report["iterations"].as_u64().unwrap(),
        "warm {w} vs cold {report}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn impossible_problems_exit_3_with_a_reason() {
    let dir = temp_dir("bad");
    // Limits far too weak to lift the arm.
    let weak = PROBLEM.replace("arm = \"default\"", "")
        + "[arm]\ntorque_limit = [0.5, 0.5]\n[arm.link1]\nmass = 1.0\nlength = 1.0\n\
           [arm.link2]\nmass = 1.0\nlength = 1.0\n[solver]\nmax_iterations = 50\n";
    std::fs::write(dir.join("weak.toml"), weak).unwrap();
    let out = common::elbow_in(&dir, &["plan", "weak.toml", "--out", "weak", "--json"]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["converged"], false);
    assert!(report["reason"].as_str().unwrap().len() > 10, "{report}");
    assert!(dir.join("weak/trajectory.csv").is_file());
    // Bad input: exit 2, one line.
    std::fs::write(
        dir.join("bad.toml"),
        PROBLEM.replace("dt = 0.02", "dt = -1"),
    )
    .unwrap();
    let out = common::elbow_in(&dir, &["plan", "bad.toml", "--out", "bad"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr)
            .trim_end()
            .lines()
            .count(),
        1
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `[solver] regularisation = "crocoddyl"` is read (a converged plan), and a bad value or a
/// start without that scheme is refused in one line naming the key.
#[test]
fn the_regularisation_key_is_read_and_checked() {
    let dir = temp_dir("reg");
    let croc = PROBLEM.to_string()
        + "[solver]\nregularisation = \"crocoddyl\"\nregularisation_start = 1.0\n";
    std::fs::write(dir.join("croc.toml"), croc).unwrap();
    let out = common::elbow_in(&dir, &["plan", "croc.toml", "--out", "croc", "--json"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["converged"], true);
    for (tail, key) in [
        ("regularisation = \"tikhonov\"\n", "solver.regularisation"),
        (
            "regularisation_start = 1.0\n",
            "solver.regularisation_start",
        ),
        (
            "regularisation = \"crocoddyl\"\nregularisation_start = -1.0\n",
            "solver.regularisation_start",
        ),
    ] {
        std::fs::write(
            dir.join("bad.toml"),
            PROBLEM.to_string() + "[solver]\n" + tail,
        )
        .unwrap();
        let out = common::elbow_in(&dir, &["plan", "bad.toml", "--out", "bad"]);
        assert_eq!(out.status.code(), Some(2), "{tail}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(key), "{tail}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
