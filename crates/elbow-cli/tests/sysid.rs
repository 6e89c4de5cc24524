//! `elbow sysid` end to end: a synthetic log of a known arm is fitted back through the whole
//! pipeline (CSV, gzip, filtering, fit, arm file); bad input exits 2 and writes nothing.
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::{elbow_in, fresh_dir};
use elbow::sysid::{torque, IdentifiedArm};
use std::io::Write;
use std::path::Path;

fn truth() -> IdentifiedArm {
    IdentifiedArm {
        length: [0.2, 0.3],
        gravity: 9.81,
        mass: [0.52, 0.63],
        com: [0.15, 0.25],
        joint_inertia: [0.03, 0.05],
        friction: [0.004, 0.003],
        coulomb: [0.2, 0.15],
        coulomb_speed: 0.2,
        coulomb_time: 0.0,
        rotor_inertia: [6e-5, 6e-5],
        gear_ratio: [6.0, -6.0],
    }
}

/// A DFKI-convention log of the true arm on a sum of sines (500 Hz, 12 s), run `k`.
fn log_text(k: usize) -> String {
    let a = truth();
    let mut out =
        String::from("time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_meas1,tau_meas2\n");
    let w = [0.31 + 0.05 * k as f64, 0.53, 0.87 - 0.04 * k as f64];
    for i in 0..6000 {
        let t = 0.002 * i as f64;
        let (mut q, mut qd, mut qdd) = ([-std::f64::consts::FRAC_PI_2, 0.0], [0.0; 2], [0.0; 2]);
        for (j, amp) in [[0.8, 0.3, 0.2], [0.6, 0.5, 0.3]].iter().enumerate() {
            for (m, &wm) in w.iter().enumerate() {
                let (sn, cs) = (
                    (wm * (j + 1) as f64 * t + m as f64).sin(),
                    (wm * (j + 1) as f64 * t + m as f64).cos(),
                );
                let f = wm * (j + 1) as f64 * std::f64::consts::TAU / std::f64::consts::TAU;
                q[j] += amp[m] * sn;
                qd[j] += amp[m] * f * cs;
                qdd[j] -= amp[m] * f * f * sn;
            }
        }
        let tau = torque(&a.known(), &a.base_parameters(), q, qd, qdd);
        out += &format!(
            "{t},{},{},{},{},{},{}\n",
            q[0] + std::f64::consts::FRAC_PI_2,
            q[1],
            qd[0],
            qd[1],
            tau[0],
            tau[1]
        );
    }
    out
}

fn write_logs(dir: &Path) -> Vec<String> {
    std::fs::write(
        dir.join("base.toml"),
        "gravity = 9.81\ngear_ratio = [6, -6]\n[link1]\nmass = 0.52\nlength = 0.2\n[link2]\nmass = 0.63\nlength = 0.3\n",
    )
    .unwrap();
    (0..3)
        .map(|k| {
            let name = format!("run{k}.csv.gz");
            let mut gz = flate2::write::GzEncoder::new(
                std::fs::File::create(dir.join(&name)).unwrap(),
                flate2::Compression::fast(),
            );
            gz.write_all(log_text(k).as_bytes()).unwrap();
            gz.finish().unwrap();
            name
        })
        .collect()
}

#[test]
fn a_synthetic_log_is_fitted_back_to_its_arm() {
    let dir = fresh_dir("sysid-synthetic");
    let runs = write_logs(&dir);
    let mut args: Vec<&str> = vec!["sysid"];
    args.extend(runs.iter().map(String::as_str));
    args.extend(["--arm", "base.toml", "--out", "fitted.toml", "--json"]);
    let out = elbow_in(&dir, &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["model"], "rotor");
    assert_eq!(report["fit"]["coulomb_speed"], 0.2);
    let want = truth().base_parameters();
    for (k, b) in report["base_parameters"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        let got = b["value"].as_f64().unwrap();
        // The low-pass acts on τ once and on q̈ twice: a slight mismatch, under 2 %; the
        // small viscous terms share it with the soft Coulomb term (within 1e-3 N m s, i.e.
        // 2e-3 N m at 2 rad/s).
        let tol = if b["name"].as_str().unwrap().starts_with('b') {
            1e-3
        } else {
            0.02 * want[k].abs()
        };
        assert!(
            (got - want[k]).abs() <= tol,
            "{}: {got} vs {}",
            b["name"],
            want[k]
        );
    }
    let toml = std::fs::read_to_string(dir.join("fitted.toml")).unwrap();
    assert!(
        toml.contains("# chosen, not identified: rotor_inertia[0] = rotor_inertia[1]"),
        "{toml}"
    );
    assert!(toml.contains("gear_ratio = [6, -6]"), "{toml}");
    // The fitted arm loads wherever an arm does.
    let info = elbow_in(&dir, &["info", "--arm", "fitted.toml", "--json"]);
    assert!(
        info.status.success(),
        "{}",
        String::from_utf8_lossy(&info.stderr)
    );
}

fn refused(dir: &Path, args: &[&str], says: &str) {
    let out = elbow_in(dir, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(says), "{args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        !dir.join("fitted.toml").exists(),
        "{args:?} wrote its output"
    );
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = fresh_dir("sysid-bad");
    let runs = write_logs(&dir);
    let good = log_text(0);
    let edit =
        |name: &str, f: &dyn Fn(&str) -> String| std::fs::write(dir.join(name), f(&good)).unwrap();
    edit("nocol.csv", &|t| t.replacen("tau_meas2", "torque2", 1));
    edit("time.csv", &|t| {
        let mut lines: Vec<String> = t.lines().map(String::from).collect();
        lines.swap(40, 41);
        lines.join("\n")
    });
    edit("short.csv", &|t| {
        t.lines().take(150).collect::<Vec<_>>().join("\n")
    });
    let r0 = runs[0].as_str();
    let base = ["--arm", "base.toml", "--out", "fitted.toml"];
    let with =
        |first: &'static str| -> Vec<&str> { [vec!["sysid", first], base.to_vec()].concat() };
    refused(&dir, &with("nocol.csv"), "no column 'tau_meas2'");
    refused(&dir, &with("time.csv"), "time must increase");
    refused(&dir, &with("short.csv"), "samples, needs at least");
    refused(
        &dir,
        &["sysid", r0, "--out", "fitted.toml"],
        "needs --arm BASE",
    );
    refused(
        &dir,
        &[
            vec!["sysid", r0, runs[1].as_str(), "--convention", "elbow"],
            base.to_vec(),
        ]
        .concat(),
        "--convention dfki",
    );
    // A NaN in a data row names the row (data row 500 is line 502 of the file).
    edit("nan.csv", &|t| {
        let mut lines: Vec<String> = t.lines().map(String::from).collect();
        let cells: Vec<&str> = lines[501].split(',').collect();
        lines[501] = [&cells[..2], &["NaN"], &cells[3..]].concat().join(",");
        lines.join("\n")
    });
    refused(&dir, &with("nan.csv"), "row 500 holds NaN");
}

/// The base parameters `elbow sysid --json` reports for `args` (run in `dir`).
fn fitted_theta(dir: &Path, args: &[&str]) -> Vec<f64> {
    let out = elbow_in(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    report["base_parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["value"].as_f64().unwrap())
        .collect()
}

/// `log_text(k)` with its header replaced and, for elbow's layout, q1 measured from +x.
fn relabelled(k: usize, header: &str, elbow_convention: bool) -> String {
    let text = log_text(k);
    let mut out = String::from(header);
    out.push('\n');
    for line in text.lines().skip(1) {
        let mut cells: Vec<String> = line.split(',').map(String::from).collect();
        if elbow_convention {
            let q1: f64 = cells[1].parse().unwrap();
            cells[1] = (q1 - std::f64::consts::FRAC_PI_2).to_string();
        }
        out += &cells.join(",");
        out.push('\n');
    }
    out
}

#[test]
fn other_logs_are_read_through_a_column_map_or_as_elbows_timeseries() {
    let dir = fresh_dir("sysid-columns");
    let runs = write_logs(&dir);
    let fit = |files: &[&str], extra: &[&str]| {
        let mut args = vec!["sysid"];
        args.extend(files);
        args.extend(["--arm", "base.toml", "--json"]);
        args.extend(extra);
        fitted_theta(&dir, &args)
    };
    let dfki = fit(&runs.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
    // The same samples under other names, in the column order of a different logger.
    for k in 0..3 {
        std::fs::write(
            dir.join(format!("other{k}.csv")),
            relabelled(k, "stamp,a1,a2,w1,w2,u1,u2", false),
        )
        .unwrap();
        std::fs::write(
            dir.join(format!("ts{k}.csv")),
            relabelled(k, "t,q1,q2,qd1,qd2,tau1,tau2", true),
        )
        .unwrap();
    }
    let map = "t=stamp,q1=a1,q2=a2,qd1=w1,qd2=w2,tau1=u1,tau2=u2";
    let mapped = fit(
        &["other0.csv", "other1.csv", "other2.csv"],
        &["--columns", map],
    );
    assert_eq!(
        mapped, dfki,
        "the same numbers read through a map fit alike"
    );
    // elbow's timeseries is recognised by its header and read in elbow's convention: q1 is
    // shifted by π/2 in the file, so the fit agrees to rounding.
    let elbow = fit(&["ts0.csv", "ts1.csv", "ts2.csv"], &[]);
    for (a, b) in elbow.iter().zip(&dfki) {
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1e-3), "{a} vs {b}");
    }
    // A mapped column the header does not have is named, with where it came from.
    refused(
        &dir,
        &[
            "sysid",
            "other0.csv",
            "--arm",
            "base.toml",
            "--out",
            "fitted.toml",
            "--columns",
            "t=stamp,q1=angle1",
        ],
        "no column 'angle1' (mapped to q1",
    );
    refused(
        &dir,
        &[
            "sysid",
            "other0.csv",
            "--arm",
            "base.toml",
            "--out",
            "fitted.toml",
            "--columns",
            "q9=a1",
        ],
        "'q9' is not a quantity",
    );
}

#[test]
fn a_base_arm_that_contradicts_the_data_s_joints_is_refused() {
    let dir = fresh_dir("sysid-joints");
    let runs = write_logs(&dir);
    let base = std::fs::read_to_string(dir.join("base.toml")).unwrap();
    let with = |name: &str, line: &str| {
        std::fs::write(dir.join(name), line.to_string() + "\n" + &base).unwrap();
    };
    with("acrobot.toml", "actuated = [false, true]");
    with("limited.toml", "torque_limit = [0.5, 0.5]");
    with("limit10.toml", "torque_limit = [10, 10]");
    let r0 = runs[0].as_str();
    let args = |arm: &'static str| vec!["sysid", r0, "--arm", arm, "--out", "fitted.toml"];
    refused(
        &dir,
        &args("acrobot.toml"),
        "the base arm's shoulder (joint 1) is passive, but the run measures torque on it",
    );
    refused(
        &dir,
        &args("limited.toml"),
        "beyond the base arm's torque_limit 0.5 N m",
    );
    refused(
        &dir,
        &[args("base.toml"), vec!["--columns", "tau2=0"]].concat(),
        "gives the elbow (joint 2) no torque (tau2=0), but the base arm drives it",
    );
    // A consistent base arm's driven joints and limits are carried into the fitted arm.
    let mut all = vec!["sysid"];
    all.extend(runs.iter().map(String::as_str));
    all.extend(["--arm", "limit10.toml", "--out", "fitted.toml"]);
    let ok = elbow_in(&dir, &all);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let toml = std::fs::read_to_string(dir.join("fitted.toml")).unwrap();
    assert!(toml.contains("torque_limit = [10, 10]"), "{toml}");
}

#[test]
fn plots_show_measured_against_predicted_torque_and_the_residual_per_run_and_joint() {
    let dir = fresh_dir("sysid-plots");
    let runs = write_logs(&dir);
    let out = elbow_in(
        &dir,
        &[
            "sysid",
            &runs[0],
            &runs[1],
            "--holdout",
            &runs[2],
            "--arm",
            "base.toml",
            "--plots",
            "plots",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for run in ["run0", "run1", "run2"] {
        for joint in ["shoulder", "elbow"] {
            let svg =
                std::fs::read_to_string(dir.join(format!("plots/{run}-{joint}.svg"))).unwrap();
            let kind = if run == "run2" {
                "held-out"
            } else {
                "training"
            };
            for text in [
                format!("{run} ({kind} run): {joint} torque"),
                "measured (filtered)".into(),
                "predicted Y θ".into(),
                "residual".into(),
            ] {
                assert!(svg.contains(&text), "{run}-{joint}: no '{text}'");
            }
            let png = std::fs::read(dir.join(format!("plots/{run}-{joint}.png"))).unwrap();
            assert_eq!(&png[..4], b"\x89PNG");
        }
    }
    // Bad input draws nothing.
    let bad = elbow_in(
        &dir,
        &[
            "sysid",
            &runs[0],
            "--arm",
            "base.toml",
            "--columns",
            "q1=x",
            "--plots",
            "none",
        ],
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(!dir.join("none").exists());
}
