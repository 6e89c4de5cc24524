//! End to end through the built `elbow` binary: JSON shapes, units, conventions, exit codes.
#![allow(clippy::unwrap_used, clippy::panic)]

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn elbow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Run, expect success, parse stdout as JSON.
fn json(args: &[&str]) -> Value {
    let out = elbow(args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{args:?}: not JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// Run, expect failure with `code`, return the one-line stderr.
fn fails(args: &[&str], code: i32) -> String {
    let out = elbow(args);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {:?}", out);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err:?}");
    assert!(out.stdout.is_empty(), "nothing on stdout: {:?}", out.stdout);
    err
}

fn v2(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

fn keys(v: &Value) -> Vec<&str> {
    v.as_object().unwrap().keys().map(String::as_str).collect()
}

fn temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("elbow-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn close(a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
    (a[0] - b[0]).abs() <= tol && (a[1] - b[1]).abs() <= tol
}

#[test]
fn fk_shape_and_negative_numbers() {
    let v = json(&["fk", "-0.5", "1.2", "--json"]);
    assert_eq!(keys(&v), ["elbow", "tip"]);
    let arm = elbow::Arm::default();
    let p = elbow::forward_kinematics(&arm, [-0.5, 1.2]);
    assert!(close(v2(&v["elbow"]), p.elbow, 1e-15));
    assert!(close(v2(&v["tip"]), p.tip, 1e-15));
}

#[test]
fn degrees_and_absolute_angles() {
    let rad = json(&["fk", "0.5", "0.7", "--json"]);
    let deg = json(&[
        "fk",
        &0.5f64.to_degrees().to_string(),
        &0.7f64.to_degrees().to_string(),
        "--deg",
        "--json",
    ]);
    assert!(close(v2(&rad["tip"]), v2(&deg["tip"]), 1e-14));
    // Absolute θ2 = q1 + q2 names the same pose.
    let abs = json(&["fk", "0.5", "1.2", "--absolute", "--json"]);
    assert!(close(v2(&rad["tip"]), v2(&abs["tip"]), 1e-15));
    // IK answers in the same convention it reads.
    let s = json(&[
        "ik",
        "1.2",
        "0.4",
        "--absolute",
        "--deg",
        "--branch",
        "down",
        "--json",
    ]);
    let q = v2(&s["solutions"][0]["q"]);
    let back = json(&[
        "fk",
        &q[0].to_string(),
        &q[1].to_string(),
        "--absolute",
        "--deg",
        "--json",
    ]);
    assert!(close(v2(&back["tip"]), [1.2, 0.4], 1e-12));
}

#[test]
fn jacobian_shape() {
    let v = json(&["jacobian", "0.3", "-0.5", "--json"]);
    assert_eq!(
        keys(&v),
        [
            "jacobian",
            "det",
            "manipulability",
            "condition_number",
            "singular"
        ]
    );
    let k = elbow::kinematics::condition_number(&elbow::Arm::default(), [0.3, -0.5]);
    assert!((v["condition_number"].as_f64().unwrap() - k).abs() < 1e-12 * k);
    assert_eq!(v["singular"], false);
    // Stretched out: singular, the condition number unbounded (null), as the text says.
    let s = json(&["jacobian", "0.3", "0", "--json"]);
    assert_eq!(
        (s["singular"].clone(), s["condition_number"].clone()),
        (Value::Bool(true), Value::Null)
    );
    let text = String::from_utf8(elbow(&["jacobian", "0.3", "0"]).stdout).unwrap();
    assert!(
        text.contains("unbounded") && text.contains("singular"),
        "{text}"
    );
    let j = elbow::jacobian(&elbow::Arm::default(), [0.3, -0.5]);
    // Equal to the last bits or so: the binary and this test may be built at different
    // optimisation levels, and sin/cos may round differently.
    assert!(close(v2(&v["jacobian"][0]), j.0[0], 1e-15));
    assert!(close(v2(&v["jacobian"][1]), j.0[1], 1e-15));
    assert!((v["det"].as_f64().unwrap() - j.det()).abs() < 1e-15);
    assert!((v["manipulability"].as_f64().unwrap() - j.det().abs()).abs() < 1e-15);
}

#[test]
fn ik_solutions_reach_the_target() {
    let v = json(&["ik", "1.2", "-0.5", "--json"]);
    assert_eq!(keys(&v), ["solutions"]);
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 2);
    assert_eq!(keys(&sols[0]), ["branch", "q"]);
    assert_eq!(
        (sols[0]["branch"].as_str(), sols[1]["branch"].as_str()),
        (Some("up"), Some("down"))
    );
    for s in sols {
        let q = v2(&s["q"]);
        let tip = json(&["fk", &q[0].to_string(), &q[1].to_string(), "--json"]);
        assert!(close(v2(&tip["tip"]), [1.2, -0.5], 1e-12));
    }
    let up = json(&["ik", "1.2", "-0.5", "--branch", "up", "--json"]);
    assert_eq!(up["solutions"].as_array().unwrap().len(), 1);
    assert!(v2(&up["solutions"][0]["q"])[1] < 0.0);
    // --near picks the closer branch.
    let near = json(&["ik", "1.2", "-0.5", "--near", "-1", "1", "--json"]);
    assert_eq!(near["solutions"][0]["branch"], "down");
}

#[test]
fn unreachable_target_exits_2_with_one_line() {
    let err = fails(&["ik", "3", "0"], 2);
    assert!(
        err.contains("out of reach") && err.contains("1 m beyond"),
        "{err}"
    );
    let err = fails(&["ik", "0", "0"], 2);
    assert!(err.contains("--near"), "{err}");
    // At the base with --near, a documented choice.
    let v = json(&["ik", "0", "0", "--near", "0.3", "0", "--json"]);
    assert_eq!(v2(&v["solutions"][0]["q"])[0], 0.3);
}

#[test]
fn statics_shape_and_values() {
    let v = json(&["statics", "0.3", "0.6", "--force", "10", "-5", "--json"]);
    assert_eq!(keys(&v), ["tau", "jt_f", "gravity", "total"]);
    let arm = elbow::Arm::default();
    let want = elbow::statics::joint_torques(&arm, [0.3, 0.6], [10.0, -5.0], false).unwrap();
    assert!(close(v2(&v["tau"]), want, 1e-13));
    // tau is Jᵀ F here; beside it the gravity load g(q) and the sum.
    assert_eq!(v["tau"], v["jt_f"]);
    let g = elbow::dynamics::gravity(&arm, [0.3, 0.6]);
    assert!(close(v2(&v["gravity"]), g, 1e-13));
    let (jt, tot) = (v2(&v["jt_f"]), v2(&v["total"]));
    assert!(close(tot, [jt[0] + g[0], jt[1] + g[1]], 1e-13));
    let g = json(&[
        "statics",
        "0.3",
        "0.6",
        "--force",
        "10",
        "-5",
        "--with-gravity",
        "--json",
    ]);
    let want = elbow::statics::joint_torques(&arm, [0.3, 0.6], [10.0, -5.0], true).unwrap();
    assert!(close(v2(&g["tau"]), want, 1e-13));
    assert_eq!(g["tau"], g["total"]);
    // Absolute convention: [τ1 − τ2, τ2].
    let rel = v2(&v["tau"]);
    let a = json(&[
        "statics",
        "0.3",
        "0.9",
        "--force",
        "10",
        "-5",
        "--absolute",
        "--json",
    ]);
    assert!(close(v2(&a["tau"]), [rel[0] - rel[1], rel[1]], 1e-12));
}

#[test]
fn arm_files_and_presets() {
    let f = temp("arm.toml", "gravity = 9.81\n[link1]\nmass = 1.0\nlength = 1.0\ncom = 0.5\ninertia = 0.0833\n[link2]\nmass = 0.8\nlength = 0.7\n");
    let v = json(&["info", "--arm", f.to_str().unwrap(), "--json"]);
    assert_eq!(v["link2"]["length"], 0.7);
    assert!((v["link2"]["inertia"].as_f64().unwrap() - 0.8 * 0.49 / 12.0).abs() < 1e-15);
    assert!((v["reach"]["outer"].as_f64().unwrap() - 1.7).abs() < 1e-15);
    let tip = json(&["fk", "0", "0", "--arm", f.to_str().unwrap(), "--json"]);
    assert!(close(v2(&tip["tip"]), [1.7, 0.0], 1e-15));
    let s = json(&["info", "--arm", "spong", "--json"]);
    assert_eq!(s["link2"]["length"], 2.0);
    let g = json(&["info", "--arm", "gymnasium", "--json"]);
    assert_eq!(g["gravity"], 9.8);
}

#[test]
fn bad_arm_files_name_line_and_column() {
    let typo = temp(
        "typo.toml",
        "[link1]\nmass = 1\nlenght = 1\n[link2]\nmass = 1\nlength = 1\n",
    );
    let err = fails(&["fk", "0", "0", "--arm", typo.to_str().unwrap()], 2);
    assert!(
        err.contains("typo.toml:3:1") && err.contains("lenght"),
        "{err}"
    );
    let bad = temp(
        "neg.toml",
        "[link1]\nmass = 1\nlength = 1\n[link2]\nmass = -1\nlength = 1\n",
    );
    let err = fails(&["fk", "0", "0", "--arm", bad.to_str().unwrap()], 2);
    assert!(
        err.contains("neg.toml:5:8") && err.contains("link2.mass") && err.contains("> 0"),
        "{err}"
    );
    let com = temp(
        "com.toml",
        "[link1]\nmass = 1\nlength = 1\ncom = -0.5\n[link2]\nmass = 1\nlength = 1\n",
    );
    let err = fails(&["fk", "0", "0", "--arm", com.to_str().unwrap()], 2);
    assert!(
        err.contains("com.toml:4:7") && err.contains("link1.com"),
        "{err}"
    );
    let broken = temp("broken.toml", "[link1]\nmass = 1\nlength = \n");
    let err = fails(&["fk", "0", "0", "--arm", broken.to_str().unwrap()], 2);
    assert!(err.contains("broken.toml:3:"), "{err}");
    let missing = temp("missing.toml", "[link1]\nmass = 1\nlength = 1\n");
    let err = fails(&["fk", "0", "0", "--arm", missing.to_str().unwrap()], 2);
    assert!(err.contains("link2"), "{err}");
    let err = fails(&["fk", "0", "0", "--arm", "no-such-arm"], 2);
    assert!(err.contains("preset"), "{err}");
}

#[test]
fn non_finite_and_malformed_arguments() {
    for args in [
        &["fk", "nan", "0"][..],
        &["fk", "0", "inf"],
        &["ik", "1", "-inf"],
        &["statics", "0", "1", "--force", "NaN", "1"],
        &["fk", "abc", "0"],
        &["fk", "0"],
        &["ik", "1", "0", "--branch", "sideways"],
    ] {
        let err = fails(args, 2);
        assert!(err.starts_with("elbow: "), "{err}");
    }
}

#[test]
fn dynamics_shape_and_values() {
    let v = json(&[
        "dynamics", "0.3", "-0.4", "1", "-2", "--tau", "1", "2", "--json",
    ]);
    assert_eq!(
        keys(&v),
        [
            "mass_matrix",
            "coriolis",
            "gravity",
            "friction",
            "qdd",
            "energy"
        ]
    );
    assert_eq!(keys(&v["energy"]), ["kinetic", "potential", "total"]);
    let arm = elbow::Arm::default();
    let (q, qd) = ([0.3, -0.4], [1.0, -2.0]);
    let m = elbow::dynamics::mass_matrix(&arm, q);
    assert!(close(v2(&v["mass_matrix"][0]), m.0[0], 1e-14));
    assert!(close(v2(&v["mass_matrix"][1]), m.0[1], 1e-14));
    let c = elbow::dynamics::coriolis(&arm, q, qd);
    assert!(close(v2(&v["coriolis"]), c, 1e-13));
    let qdd = elbow::dynamics::forward_dynamics(&arm, q, qd, [1.0, 2.0]).unwrap();
    assert!(close(v2(&v["qdd"]), qdd, 1e-12));
    // M q̈ + C q̇ + g + F = τ, from the printed numbers alone.
    let (mm, g, a) = (v["mass_matrix"].clone(), v2(&v["gravity"]), v2(&v["qdd"]));
    let f = v2(&v["friction"]);
    for i in 0..2 {
        let row = v2(&mm[i]);
        let tau = row[0] * a[0] + row[1] * a[1] + v2(&v["coriolis"])[i] + g[i] + f[i];
        assert!((tau - [1.0, 2.0][i]).abs() < 1e-11, "{tau}");
    }
    let e = &v["energy"];
    let sum = e["kinetic"].as_f64().unwrap() + e["potential"].as_f64().unwrap();
    assert!((sum - e["total"].as_f64().unwrap()).abs() < 1e-14);
    // Without --tau, τ = 0; the absolute form gives the same motion.
    let free = json(&["dynamics", "0.3", "-0.4", "1", "-2", "--json"]);
    let abs = json(&["dynamics", "0.3", "-0.1", "1", "-1", "--absolute", "--json"]);
    let (rel, ab) = (v2(&free["qdd"]), v2(&abs["qdd"]));
    assert!(
        close([ab[0], ab[1] - ab[0]], rel, 1e-12),
        "{ab:?} vs {rel:?}"
    );
    fails(&["dynamics", "0", "0", "nan", "0"], 2);
    fails(&["dynamics", "0", "0", "0"], 2);
}

#[test]
fn export_writes_the_arm_parameters() {
    let f = temp("lumpy.toml", "friction = [0.3, 0.1]\n[link1]\nmass = 2.3\nlength = 0.9\ncom = 0.21\ninertia = 0.031\n[link2]\nmass = 0.7\nlength = 1.4\ncom = 1.05\ninertia = 0.46\n");
    let urdf = elbow(&["export", "urdf", "--arm", f.to_str().unwrap()]);
    assert!(urdf.status.success());
    let u = String::from_utf8(urdf.stdout).unwrap();
    for needle in [
        r#"<mass value="2.3"/>"#,
        r#"<origin xyz="1.05 0 0""#,
        r#"iyy="0.46""#,
        r#"<origin xyz="0.9 0 0""#,
        r#"damping="0.3""#,
        r#"<axis xyz="0 -1 0"/>"#,
    ] {
        assert!(u.contains(needle), "URDF lacks {needle}:\n{u}");
    }
    let out = std::env::temp_dir().join(format!("elbow-cli-test-{}/arm.xml", std::process::id()));
    let r = elbow(&[
        "export",
        "mjcf",
        "--arm",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success() && String::from_utf8_lossy(&r.stdout).starts_with("wrote "));
    let m = std::fs::read_to_string(&out).unwrap();
    for needle in [
        r#"gravity="0 0 -9.81""#,
        r#"<inertial pos="0.21 0 0" mass="2.3""#,
        r#"<body name="link2" pos="0.9 0 0">"#,
        r#"damping="0.1""#,
    ] {
        assert!(m.contains(needle), "MJCF lacks {needle}:\n{m}");
    }
    let err = fails(&["export", "mjcf", "--out", "/nonexistent-dir/x.xml"], 1);
    assert!(err.contains("cannot write"), "{err}");
}

#[test]
fn mangled_arm_files_never_panic() {
    // Deterministic mutations of a valid file: deletions, swaps and junk bytes.
    let base = "gravity = 9.81\nfriction = [0.1, 0.2]\n[link1]\nmass = 1.0\nlength = 1.0\ncom = 0.5\n[link2]\nmass = 0.8\nlength = 0.7\ninertia = 0.03\n";
    let junk = [
        '=', '[', ']', '"', '-', '.', 'e', '\n', '#', '0', 'x', ',', ' ',
    ];
    let mut seed: u64 = 0x2545_F491_4F6C_DD1D;
    let mut next = |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % n as u64) as usize
    };
    for i in 0..150 {
        let mut chars: Vec<char> = base.chars().collect();
        for _ in 0..1 + next(3) {
            let at = next(chars.len());
            match next(3) {
                0 => {
                    chars.remove(at);
                }
                1 => chars[at] = junk[next(junk.len())],
                _ => chars.insert(at, junk[next(junk.len())]),
            }
        }
        let text: String = chars.into_iter().collect();
        let f = temp(&format!("mangled-{i}.toml"), &text);
        let out = elbow(&["info", "--arm", f.to_str().unwrap(), "--json"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "panic on:\n{text}\n{err}");
        match out.status.code() {
            Some(0) => assert!(err.is_empty()),
            Some(2) => assert_eq!(err.trim_end().lines().count(), 1, "{err}"),
            other => panic!("exit {other:?} on:\n{text}\n{err}"),
        }
    }
}

fn scenarios_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn fresh_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("elbow-cli-test-{}/{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn elbow_in(dir: &PathBuf, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn read_summary(dir: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The CSV's rows: the fixed columns (a contract), then the reference columns of a run that
/// tracks one (`q1_ref,q2_ref` for a joint reference, `x_ref,y_ref` for a tip path).
fn csv_rows(dir: &std::path::Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let extra = header
        .strip_prefix("t,q1,q2,qd1,qd2,tau1,tau2,x,y,xd,yd,fx,fy,energy")
        .unwrap_or_else(|| panic!("header {header}"));
    assert!(
        [
            "",
            ",q1_ref,q2_ref",
            ",x_ref,y_ref",
            ",q1_ref,q2_ref,x_ref,y_ref"
        ]
        .contains(&extra),
        "{header}"
    );
    let width = header.split(',').count();
    lines
        .map(|l| {
            let row: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            assert_eq!(row.len(), width, "{l}");
            row
        })
        .collect()
}

#[test]
fn default_simulation_runs_from_any_folder_and_matches_statics() {
    let dir = fresh_dir("default");
    let out = elbow_in(&dir, &["simulate"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("wall-push") && text.contains("statics"),
        "{text}"
    );
    let o = dir.join("out");
    let s = read_summary(&o);
    assert_eq!(
        keys(&s),
        [
            "scenario",
            "status",
            "message",
            "controller",
            "integrator",
            "dt",
            "steps",
            "rows",
            "angle_unit",
            "q2",
            "initial_state",
            "final_state",
            "tracking_error",
            "energy",
            "contact",
            "switched_at",
            "balance",
            "run_time_s",
            "peak_memory_mb"
        ]
    );
    assert_eq!(s["status"], "completed");
    let c = &s["contact"];
    let f = v2(&c["force"]);
    assert!((f[0] - 20.0).abs() < 0.2 && f[1].abs() < 0.2, "{f:?}");
    assert!(c["statics_relative_error"].as_f64().unwrap() < 0.01);
    assert!(c["force_relative_error"].as_f64().unwrap() < 0.01);
    let rows = csv_rows(&o);
    assert_eq!(rows.len(), 3001);
    assert!(rows.iter().all(|r| r.len() == 14));
    assert_eq!(rows.len() as u64, s["rows"].as_u64().unwrap());
    // The CSV's last row is the summary's final state.
    let last = rows.last().unwrap();
    assert_eq!(last[1], s["final_state"]["q"][0].as_f64().unwrap());
    assert!(!o.join("timeseries.csv.partial").exists());
}

#[test]
fn shipped_scenarios_do_what_their_comments_say() {
    let dir = scenarios_dir();
    let run = |name: &str| {
        let out_dir = fresh_dir(name);
        let r = elbow(&[
            "simulate",
            dir.join(format!("{name}.toml")).to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--json",
            "--no-plots",
        ]);
        assert!(
            r.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let printed: Value = serde_json::from_slice(&r.stdout).unwrap();
        let s = read_summary(&out_dir);
        assert_eq!(printed, s);
        (s, csv_rows(&out_dir))
    };
    let (s, _) = run("passive-swing");
    // No work is done on a passive, frictionless swing: the balance error is the drift.
    let e = &s["energy"];
    assert_eq!(e["actuator_work"], 0.0);
    let drift = e["final"].as_f64().unwrap() - e["initial"].as_f64().unwrap();
    assert_eq!(drift, e["balance_error"].as_f64().unwrap());
    assert!(
        drift.abs() < 1e-6 * e["initial"].as_f64().unwrap().abs(),
        "{e}"
    );
    let (s, _) = run("spring-damped");
    assert!(s["tracking_error"]["tip_final"].as_f64().unwrap() < 1e-4);
    let (s, rows) = run("spring-undamped");
    // Closed-loop energy T + ½ eᵀ K e from the CSV alone: V = E − T is gravity's share.
    let arm = elbow::Arm::default();
    let e = |r: &Vec<f64>| {
        let t = elbow::dynamics::kinetic_energy(&arm, [r[1], r[2]], [r[3], r[4]]);
        let (ex, ey) = (r[7] - 1.2, r[8] - 0.3);
        t + 0.5 * (60.0 * ex * ex + 40.0 * ey * ey)
    };
    let e0 = e(&rows[0]);
    assert!(rows.iter().all(|r| (e(r) - e0).abs() < 1e-6 * e0));
    assert!(
        s["tracking_error"]["tip_max"].as_f64().unwrap() > 0.1,
        "it oscillates"
    );
    let (s, _) = run("circle-tracking");
    assert!(
        s["tracking_error"]["tip_max"].as_f64().unwrap() < 1e-6,
        "{}",
        s["tracking_error"]
    );
    let (s, _) = run("wall-push");
    assert!(s["contact"]["force_relative_error"].as_f64().unwrap() < 0.01);
}

#[test]
fn a_diverging_scenario_stops_names_the_time_and_keeps_its_csv() {
    let sc = temp("diverge.toml", "name = \"boom\"\nduration = 5.0\ndt = 0.02\n[initial]\nq = [0.0, 0.0]\n[controller]\nkind = \"pd\"\nkp = 1e7\nkd = 0.0\ntarget = [1.0, 0.0]\n");
    let out_dir = fresh_dir("diverge");
    let out = elbow(&[
        "simulate",
        sc.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("diverged at t = ") && err.contains("timeseries.csv"),
        "{err}"
    );
    // The human summary still says what happened.
    assert!(String::from_utf8_lossy(&out.stdout).contains("diverged"));
    let s = read_summary(&out_dir);
    assert_eq!(s["status"], "diverged");
    assert!(s["message"].as_str().unwrap().contains("t = "));
    let rows = csv_rows(&out_dir);
    assert!(rows.len() >= 2 && rows.iter().all(|r| r.iter().all(|v| v.is_finite())));
    assert_eq!(rows.len() as u64, s["rows"].as_u64().unwrap());
}

#[test]
fn malformed_scenarios_say_where_and_write_nothing() {
    let cases: &[(&str, &str, &str)] = &[
        ("unknown key", "duration = 1.0\ndt = 1e-3\ndurration = 2.0\n[initial]\nq = [0, 0]\n", ":3:1:"),
        ("kind key", "duration = 1.0\ndt = 1e-3\n[initial]\nq = [0, 0]\n[controller]\nkind = \"stiffness\"\nx0 = [1, 0]\nstiffness = 10.0\nkp = 3.0\n", ":9:1: controller.kp does not apply"),
        ("bad kind", "duration = 1.0\ndt = 1e-3\n[initial]\nq = [0, 0]\n[controller]\nkind = \"magic\"\n", ":6:8:"),
        ("missing gains", "duration = 1.0\ndt = 1e-3\n[initial]\nq = [0, 0]\n[controller]\nkind = \"pd\"\nkp = 1.0\n", "needs kp, kd and target"),
        ("integrator", "duration = 1.0\ndt = 1e-3\nintegrator = \"rk5\"\n[initial]\nq = [0, 0]\n", ":3:14:"),
        ("dt", "duration = 1.0\ndt = -1e-3\n[initial]\nq = [0, 0]\n", ":2:6: dt = -0.001"),
        ("no initial", "duration = 1.0\ndt = 1e-3\n", "add an [initial] table"),
        ("unreachable tip", "duration = 1.0\ndt = 1e-3\n[initial]\ntip = [3.0, 0.0]\n", ":4:7: target (3, 0) is out of reach"),
        ("wall", "duration = 1.0\ndt = 1e-3\n[initial]\nq = [0, 0]\n[wall]\npoint = [1, 0]\nnormal = [0, 0]\nstiffness = 1e5\n", "wall.normal"),
        ("arm inline", "duration = 1.0\ndt = 1e-3\n[initial]\nq = [0, 0]\n[arm]\n[arm.link1]\nmass = -1.0\nlength = 1.0\n[arm.link2]\nmass = 1.0\nlength = 1.0\n", ":7:8: invalid parameter link1.mass"),
        ("arm name", "duration = 1.0\ndt = 1e-3\narm = \"nope\"\n[initial]\nq = [0, 0]\n", ":3:7:"),
        ("path out", "duration = 1.0\ndt = 1e-3\n[controller]\nkind = \"computed_torque\"\nkp = 1.0\nkd = 1.0\n[controller.trajectory]\nkind = \"circle\"\ncenter = [1.8, 0.0]\nradius = 0.5\nperiod = 1.0\n", "outside the workspace"),
        ("syntax", "duration = 1.0\ndt = \n", ":2:"),
    ];
    for (what, text, want) in cases {
        let sc = temp(&format!("bad-{}.toml", what.replace(' ', "-")), text);
        let out_dir = std::env::temp_dir().join(format!(
            "elbow-cli-test-{}/never-{}",
            std::process::id(),
            what.replace(' ', "-")
        ));
        let err = fails(
            &[
                "simulate",
                sc.to_str().unwrap(),
                "--out",
                out_dir.to_str().unwrap(),
            ],
            2,
        );
        assert!(err.contains(want), "{what}: {err}");
        assert!(!out_dir.exists(), "{what}: wrote {out_dir:?}");
    }
}

#[test]
fn scenario_arms_by_path_preset_or_inline_table() {
    let dir = fresh_dir("arms");
    std::fs::write(
        dir.join("long.toml"),
        "[link1]\nmass = 1.0\nlength = 1.5\n[link2]\nmass = 1.0\nlength = 1.0\n",
    )
    .unwrap();
    let body = "duration = 0.01\ndt = 1e-3\n[initial]\nq = [0.0, 0.0]\n";
    for (arm, reach) in [("arm = \"long.toml\"\n", 2.5), ("arm = \"spong\"\n", 3.0), ("[arm]\ngravity = 0.0\n[arm.link1]\nmass = 1.0\nlength = 0.5\n[arm.link2]\nmass = 1.0\nlength = 0.25\n", 0.75)] {
        // An inline [arm] table has to come after the top-level keys.
        let text = if arm.starts_with('[') { format!("{body}{arm}") } else { format!("{arm}{body}") };
        std::fs::write(dir.join("sc.toml"), text).unwrap();
        let out = elbow_in(&dir, &["simulate", "sc.toml", "--out", "o", "--json"]);
        assert!(out.status.success(), "{arm}: {}", String::from_utf8_lossy(&out.stderr));
        let s = read_summary(&dir.join("o"));
        let tip = v2(&s["final_state"]["tip"]);
        // Released level from rest for 10 ms: the tip is still almost at full reach.
        assert!((tip[0] - reach).abs() < 1e-2, "{arm}: {tip:?}");
    }
}

#[test]
fn unwritable_output_folder_is_an_error() {
    let err = fails(&["simulate", "--out", "/proc/elbow-cannot-write-here"], 1);
    assert!(err.contains("cannot write"), "{err}");
}

#[test]
fn simulate_writes_pictures_unless_told_not_to() {
    let dir = fresh_dir("pictures");
    let sc = scenarios_dir().join("wall-push.toml");
    let r = elbow(&[
        "simulate",
        sc.to_str().unwrap(),
        "--out",
        dir.join("with").to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let with = dir.join("with");
    for stem in [
        "joint_angles",
        "joint_velocities",
        "joint_torques",
        "tip_path",
        "energy",
        "contact_force",
        "phase",
        "strobe",
    ] {
        for ext in ["png", "svg"] {
            let p = with.join(format!("plots/{stem}.{ext}"));
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{p:?}"
            );
        }
    }
    assert!(with.join("animation.gif").exists() && with.join("player.html").exists());
    let leftovers: Vec<_> = walk(&with)
        .into_iter()
        .filter(|p| p.to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let r = elbow(&[
        "simulate",
        sc.to_str().unwrap(),
        "--out",
        dir.join("without").to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(r.status.success());
    assert!(!dir.join("without/plots").exists() && !dir.join("without/animation.gif").exists());
    assert!(dir.join("without/summary.json").exists());
}

fn walk(d: &std::path::Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(d).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn draw_commands_write_svg_or_png() {
    let dir = fresh_dir("draw");
    for (args, file) in [
        (
            vec!["draw", "fbd", "0.5", "1.0", "--force", "10", "-5"],
            "fbd.svg",
        ),
        (
            vec!["draw", "fbd", "30", "60", "--deg", "--force", "0", "-20"],
            "fbd.png",
        ),
        (vec!["draw", "pose", "0.6", "-1.1"], "pose.svg"),
        (vec!["draw", "workspace", "--arm", "spong"], "ws.png"),
        (vec!["draw", "ik", "1.2", "0.5"], "ik.svg"),
    ] {
        let mut a: Vec<&str> = args.clone();
        a.extend(["--out", file]);
        let r = elbow_in(&dir, &a);
        assert!(
            r.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let bytes = std::fs::read(dir.join(file)).unwrap();
        if file.ends_with(".png") {
            assert_eq!(&bytes[..4], b"\x89PNG");
        } else {
            assert!(bytes.starts_with(b"<svg"));
        }
    }
    // The diagram's labels carry the statics values.
    let svg = std::fs::read_to_string(dir.join("fbd.svg")).unwrap();
    let tau = elbow::statics::joint_torques(&elbow::Arm::default(), [0.5, 1.0], [10.0, -5.0], true)
        .unwrap();
    assert!(svg.contains(&format!("τ1 = {:.3} N·m", tau[0])), "{svg}");
    assert!(svg.contains(&format!("τ2 = {:.3} N·m", tau[1])));
    let err = fails(&["draw", "pose", "0", "0", "--out", "pose.jpg"], 2);
    assert!(err.contains(".svg or .png"), "{err}");
    fails(
        &[
            "draw",
            "ik",
            "5",
            "0",
            "--out",
            dir.join("x.svg").to_str().unwrap(),
        ],
        2,
    );
    assert!(!dir.join("x.svg").exists());
    fails(&["draw", "workspace", "--out", "/proc/nope/ws.svg"], 1);
}

#[test]
fn an_hour_at_1khz_streams_with_flat_memory() {
    let dir = fresh_dir("hour");
    let sc = temp("hour.toml", "name = \"hour\"\nduration = 3600.0\ndt = 1e-3\n[initial]\nq = [0.0, 1.2]\n[controller]\nkind = \"none\"\n");
    let r = elbow(&[
        "simulate",
        sc.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--record-every",
        "1000",
        "--json",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let s = read_summary(&dir);
    assert_eq!(s["steps"], 3_600_000);
    assert_eq!(s["rows"], 3601);
    let peak = s["peak_memory_mb"]
        .as_f64()
        .expect("Linux reports peak memory");
    assert!(peak < 50.0, "peak memory {peak} MB");
    // The pictures were drawn from the thinned copy.
    assert!(dir.join("plots/energy.png").exists());
    fails(
        &[
            "simulate",
            sc.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--record-every",
            "0",
        ],
        2,
    );
}

#[test]
fn sweeps_run_shard_and_merge() {
    let dir = fresh_dir("sweep");
    let spec = scenarios_dir().join("sweeps/spring-gains.toml");
    let all = dir.join("all.csv");
    let r = elbow(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        all.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = std::fs::read_to_string(&all).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "index,controller.stiffness,controller.damping,status,reason,t_final,q1,q2,qd1,qd2,tip_x,tip_y,joint_error_max,tip_error_max,tip_error_final,energy_balance_error,fx,fy,settling_time,overshoot,error_rms,contact_force_peak,balanced_from,run_time_s");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 12);
    assert!(rows
        .iter()
        .all(|r| r.len() == 24 && r[3] == "completed" && r[4].is_empty()));
    // The sweep studies settling, and says it: every spring settles (2 % band) within the
    // run, none overshoots by more than its whole initial error, and the RMS error is there.
    for r in &rows {
        let (settle, overshoot, rms): (f64, f64, f64) = (
            r[18].parse().unwrap(),
            r[19].parse().unwrap(),
            r[20].parse().unwrap(),
        );
        assert!(
            settle > 0.0 && settle < 5.0 && (0.0..1.0).contains(&overshoot) && rms > 0.0,
            "{r:?}"
        );
    }
    // Grid order: the last key varies fastest.
    assert_eq!(
        (rows[0][1], rows[0][2], rows[1][2], rows[3][1]),
        ("25", "5", "15", "50")
    );
    // Each run is the scenario with those values: stiffer springs settle closer to x0.
    let err = |r: &Vec<&str>| r[14].parse::<f64>().unwrap();
    assert!(err(&rows[11]) < err(&rows[0]));
    // Shards, merged, give the same rows (but the run times).
    let mut parts = Vec::new();
    for k in 1..=3 {
        let p = dir.join(format!("part{k}.csv"));
        let r = elbow(&[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            p.to_str().unwrap(),
            "--shard",
            &format!("{k}/3"),
        ]);
        assert!(r.status.success());
        parts.push(p);
    }
    let merged = dir.join("merged.csv");
    let mut args = vec!["sweep", "merge"];
    args.extend(parts.iter().map(|p| p.to_str().unwrap()));
    args.extend(["--out", merged.to_str().unwrap()]);
    assert!(elbow(&args).status.success());
    let strip = |t: &str| {
        t.lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        strip(&std::fs::read_to_string(&merged).unwrap()),
        strip(&text)
    );
    // A shard given twice is refused; so is a foreign file.
    let err = fails(
        &[
            "sweep",
            "merge",
            parts[0].to_str().unwrap(),
            parts[0].to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
        2,
    );
    assert!(err.contains("twice"), "{err}");
    let other = temp("other.csv", "index,x\n0,1\n");
    let err = fails(
        &[
            "sweep",
            "merge",
            parts[0].to_str().unwrap(),
            other.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
        2,
    );
    assert!(err.contains("header"), "{err}");
    fails(&["sweep", spec.to_str().unwrap(), "--shard", "4/3"], 2);
}

#[test]
fn random_sweeps_do_not_depend_on_sharding_and_bad_specs_say_where() {
    let dir = fresh_dir("sweep-random");
    let spec = scenarios_dir().join("sweeps/swing-starts.toml");
    let one = dir.join("one.csv");
    assert!(elbow(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        one.to_str().unwrap(),
        "--threads",
        "2"
    ])
    .status
    .success());
    let part = dir.join("part.csv");
    assert!(elbow(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        part.to_str().unwrap(),
        "--shard",
        "2/5"
    ])
    .status
    .success());
    let whole = std::fs::read_to_string(&one).unwrap();
    let whole: Vec<&str> = whole.lines().collect();
    let part = std::fs::read_to_string(&part).unwrap();
    for line in part.lines().skip(1) {
        let idx: usize = line.split(',').next().unwrap().parse().unwrap();
        assert_eq!(idx % 5, 1);
        // Same inputs and results; only the run time differs.
        assert_eq!(
            line.rsplit_once(',').unwrap().0,
            whole[idx + 1].rsplit_once(',').unwrap().0
        );
    }
    assert_eq!(whole.len(), 1001);
    let base = scenarios_dir().join("passive-swing.toml");
    let base = base.to_str().unwrap();
    for (text, want) in [
        (format!("scenario = \"{base}\"\n[[vary]]\nkey = \"initial.q[0]\"\nvalues = [0.1]\nbogus = 1\n"), ":5:1:"),
        (format!("scenario = \"{base}\"\nmode = \"spiral\"\n[[vary]]\nkey = \"dt\"\nvalues = [1e-3]\n"), ":2:8:"),
        (format!("scenario = \"{base}\"\n[[vary]]\nkey = \"initial.q[5]\"\nvalues = [0.1]\n"), "past the end"),
        (format!("scenario = \"{base}\"\n[[vary]]\nkey = \"controller.kp\"\nvalues = [0.1]\n"), "controller.kp does not apply"),
        (format!("scenario = \"{base}\"\n[[vary]]\nkey = \"dt\"\nrange = [1e-3, 2e-3]\n"), "steps"),
        ("scenario = \"nope.toml\"\n[[vary]]\nkey = \"dt\"\nvalues = [1e-3]\n".to_string(), ":1:12: scenario = \"nope.toml\": cannot read"),
    ] {
        let f = temp("badsweep.toml", &text);
        let err = fails(&["sweep", f.to_str().unwrap(), "--out", dir.join("never.csv").to_str().unwrap()], 2);
        assert!(err.contains(want), "{text}: {err}");
        assert!(!dir.join("never.csv").exists());
    }
}

#[test]
fn bench_reports_every_operation() {
    let v = json(&["bench", "--json", "--rounds", "1"]);
    assert_eq!(keys(&v), ["results"]);
    let ops: Vec<&str> = v["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["op"].as_str().unwrap())
        .collect();
    assert_eq!(
        ops,
        [
            "fk",
            "jacobian",
            "ik",
            "mass_matrix",
            "inverse_dynamics",
            "forward_dynamics",
            "step_rk4",
            "step_semi_implicit_euler",
            "dynamics_derivatives",
            "step_derivatives_rk4",
            "lqr_solve",
            "controller_swing_up"
        ]
    );
    for r in v["results"].as_array().unwrap() {
        assert_eq!(keys(r), ["op", "ns_per_call"]);
        let ns = r["ns_per_call"].as_f64().unwrap();
        assert!(ns > 0.0 && ns < 1e6, "{r}");
    }
    fails(&["bench", "--rounds", "0"], 2);
}

#[test]
fn sweeps_over_arm_parameters_materialise_the_arm() {
    let dir = fresh_dir("sweep-arm");
    let spec = scenarios_dir().join("sweeps/arm-masses.toml");
    let out = dir.join("arm.csv");
    let r = elbow(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c[3], "completed", "{l}");
            vec![
                c[1].parse().unwrap(),
                c[2].parse().unwrap(),
                c[6].parse().unwrap(),
                c[10].parse().unwrap(),
                c[16].parse().unwrap(),
            ]
        })
        .collect();
    assert_eq!(rows.len(), 6);
    for r in &rows {
        // Every arm ends pressed on the wall at x = 1.2 with the commanded 20 N.
        assert!(
            (r[3] - 1.2).abs() < 1e-3 && (r[4] - 20.0).abs() < 0.2,
            "{r:?}"
        );
    }
    // A shorter link 2 needs another pose: the parameters really changed.
    assert!((rows[0][2] - rows[1][2]).abs() > 1e-3);
}

#[test]
fn arm_flag_overrides_the_scenarios_arm() {
    let dir = fresh_dir("arm-override");
    let sc = scenarios_dir().join("passive-swing.toml");
    let r = elbow(&[
        "simulate",
        sc.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--no-plots",
        "--arm",
        "spong",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let s = read_summary(&dir);
    let spong = elbow::Arm::spong_acrobot();
    let e0 = elbow::dynamics::energy(&spong, [0.0, 1.2], [0.0, 0.0]).total;
    assert!(
        (s["energy"]["initial"].as_f64().unwrap() - e0).abs() < 1e-12,
        "{}",
        s["energy"]
    );
}

#[test]
fn scenarios_may_be_written_in_degrees() {
    let dir = fresh_dir("degrees");
    let q2 = 1.2f64.to_degrees();
    let text = format!("angles = \"deg\"\nduration = 0.5\ndt = 1e-3\n[initial]\nq = [0.0, {q2}]\nqd = [0.0, 0.0]\n[controller]\nkind = \"pd\"\nkp = 50.0\nkd = 5.0\ntarget = [30.0, 20.0]\ngravity_compensation = true\n");
    let sc = temp("deg.toml", &text);
    let r = elbow(&[
        "simulate",
        sc.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let s = read_summary(&dir);
    let e0 = elbow::dynamics::energy(&elbow::Arm::default(), [0.0, 1.2], [0.0, 0.0]).total;
    assert!((s["energy"]["initial"].as_f64().unwrap() - e0).abs() < 1e-12);
    // The CSV stays in radians; the PD target was read in degrees.
    let rows = csv_rows(&dir);
    assert!((rows[0][2] - 1.2).abs() < 1e-12);
    let bad = temp(
        "deg-bad.toml",
        "angles = \"grad\"\nduration = 1.0\ndt = 1e-3\n[initial]\nq = [0, 0]\n",
    );
    let err = fails(
        &[
            "simulate",
            bad.to_str().unwrap(),
            "--out",
            dir.join("x").to_str().unwrap(),
        ],
        2,
    );
    assert!(err.contains(":1:10:") && err.contains("\"deg\""), "{err}");
}

#[test]
fn tracking_runs_write_their_reference_columns() {
    let dir = fresh_dir("reference-columns");
    let sc = scenarios_dir().join("circle-tracking.toml");
    let r = elbow(&[
        "simulate",
        sc.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    assert!(text
        .lines()
        .next()
        .unwrap()
        .ends_with(",energy,q1_ref,q2_ref,x_ref,y_ref"));
    let rows = csv_rows(&dir);
    let s = read_summary(&dir);
    // The tip error from the columns is the summary's (which the simulator tracks every step).
    let err = |r: &Vec<f64>| (r[7] - r[16]).hypot(r[8] - r[17]);
    let last = rows.last().unwrap();
    let tip_final = s["tracking_error"]["tip_final"].as_f64().unwrap();
    assert!(
        (err(last) - tip_final).abs() < 1e-12,
        "{} {tip_final}",
        err(last)
    );
    let worst = rows.iter().map(err).fold(0.0, f64::max);
    assert!(worst <= s["tracking_error"]["tip_max"].as_f64().unwrap() + 1e-12);
    // The reference path is the scenario's circle: centre (1.0, 0.3) m, radius 0.4 m.
    for r in &rows {
        let radius = (r[16] - 1.0).hypot(r[17] - 0.3);
        assert!((radius - 0.4).abs() < 1e-9, "{radius}");
    }
}

#[test]
fn simulate_reports_states_in_the_units_asked_for() {
    let dir = fresh_dir("sim-units");
    let sc = scenarios_dir().join("passive-swing.toml");
    let run = |extra: &[&str]| {
        let out = dir.join(extra.join("_"));
        let mut args = vec![
            "simulate",
            sc.to_str().unwrap(),
            "--no-plots",
            "--json",
            "--out",
        ];
        args.push(out.to_str().unwrap());
        args.extend(extra);
        let v = json(&args);
        (v, csv_rows(&out))
    };
    let (rad, rows) = run(&[]);
    assert_eq!(
        (rad["angle_unit"].as_str(), rad["q2"].as_str()),
        (Some("rad"), Some("relative"))
    );
    let (deg, deg_rows) = run(&["--deg", "--absolute"]);
    assert_eq!(
        (deg["angle_unit"].as_str(), deg["q2"].as_str()),
        (Some("deg"), Some("absolute"))
    );
    let q = v2(&rad["final_state"]["q"]);
    let want = [q[0].to_degrees(), (q[0] + q[1]).to_degrees()];
    assert!(close(v2(&deg["final_state"]["q"]), want, 1e-9));
    // The CSV is a data contract: SI, radians, relative q2 whatever the flags.
    assert_eq!(rows, deg_rows);
}

#[test]
fn flags_without_meaning_are_errors_and_errors_point_to_the_subcommand() {
    let err = fails(&["export", "urdf", "--deg"], 2);
    assert!(
        err.contains("--deg has no meaning for 'elbow export'"),
        "{err}"
    );
    let err = fails(&["sweep", "merge", "a.csv", "--arm", "spong"], 2);
    assert!(err.contains("--arm has no meaning"), "{err}");
    let err = fails(&["statics", "1", "2", "--force", "20"], 2);
    assert!(
        err.contains("--force takes FX FY") && err.contains("elbow statics --help"),
        "{err}"
    );
    let err = fails(
        &["draw", "fbd", "1", "2", "--force", "20", "--out", "q.png"],
        2,
    );
    assert!(
        err.contains("--force takes FX FY") && err.contains("elbow draw fbd --help"),
        "{err}"
    );
    // Every subcommand's help ends with examples.
    for sub in [
        "fk", "jacobian", "ik", "statics", "dynamics", "export", "info", "bench", "sweep",
        "simulate", "lqr", "lab", "plan", "score",
    ] {
        let help = String::from_utf8(elbow(&[sub, "--help"]).stdout).unwrap();
        let tail = help.rsplit("Examples:").next().unwrap();
        assert!(
            help.contains("Examples:") && tail.matches("elbow ").count() >= 2,
            "{sub}: {help}"
        );
    }
}

#[test]
fn a_sweep_draws_its_answer_next_to_its_csv() {
    let dir = fresh_dir("sweep-picture");
    // Two keys: a heat map of the settling time; one key: a line chart.
    for (spec, keys) in [
        ("sweeps/spring-gains.toml", 2),
        ("sweeps/swing-starts.toml", 1),
    ] {
        let spec = scenarios_dir().join(spec);
        let out = dir.join(format!("k{keys}.csv"));
        let v = json(&[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]);
        let png = dir.join(format!("k{keys}.png"));
        assert_eq!(v["picture"].as_str(), Some(png.to_str().unwrap()), "{v}");
        let bytes = std::fs::read(&png).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG") && bytes.len() > 2000,
            "{keys} keys"
        );
    }
    // Written to standard output, the CSV has no file to sit next to: no picture.
    let spec = scenarios_dir().join("sweeps/spring-gains.toml");
    let r = elbow(&["sweep", spec.to_str().unwrap(), "--out", "-", "--quiet"]);
    assert!(r.status.success());
}
