//! `elbow score` on every published RealAIGym run: its JSON matches the run's `scores.csv`
//! to 1e-9; bad input is one line and exit 2.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use std::path::PathBuf;

fn data_dir() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .map(|d| d.join("shared/data/realaigym-sim-v1"))
        .find(|d| d.is_dir())
        .unwrap_or_else(|| panic!("the RealAIGym data ../shared/data is missing (above {here:?})"))
}

#[test]
fn scores_every_published_run() {
    let mut checked = 0;
    for robot in ["acrobot", "pendubot"] {
        for entry in std::fs::read_dir(data_dir().join(robot)).unwrap() {
            let dir = entry.unwrap().path();
            let run = dir.join("sim_swingup.csv.gz");
            let out = common::elbow_in(
                &dir,
                &["score", run.to_str().unwrap(), "--robot", robot, "--json"],
            );
            assert!(
                out.status.success(),
                "{run:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            let text = std::fs::read_to_string(dir.join("scores.csv")).unwrap();
            let values: Vec<f64> = text
                .lines()
                .nth(1)
                .unwrap()
                .split(',')
                .map(|v| v.parse().unwrap())
                .collect();
            let keys = [
                "success",
                "swingup_time",
                "energy",
                "max_tau",
                "integ_tau",
                "tau_cost",
                "tau_smoothness",
                "velocity_cost",
                "score",
            ];
            for (key, want) in keys.iter().zip(values) {
                let v = got[key].as_f64().unwrap();
                assert!(
                    (v - want).abs() <= 1e-9,
                    "{run:?} {key}: {v} vs published {want}"
                );
            }
            assert_eq!(got["rows"], 5000);
            checked += 1;
        }
    }
    assert!(checked >= 10, "checked {checked} runs");
}

#[test]
fn bad_runs_are_one_line_errors() {
    let dir = std::env::temp_dir().join(format!("elbow-score-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "time,q1\n0.1,0.2\n").unwrap();
    for args in [
        vec!["score", "bad.csv", "--robot", "acrobot"],
        vec!["score", "missing.csv", "--robot", "acrobot"],
        vec!["score", "bad.csv", "--robot", "cartpole"],
    ] {
        let out = common::elbow_in(&dir, &args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
