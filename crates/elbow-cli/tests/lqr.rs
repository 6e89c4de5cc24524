//! End to end through the built `elbow` binary: underactuated arm files, `info`, `elbow lqr`.
#![allow(clippy::unwrap_used, clippy::panic, clippy::needless_range_loop)]

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn elbow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn json(args: &[&str]) -> Value {
    let out = elbow(args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn fails(args: &[&str]) -> String {
    let out = elbow(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err:?}");
    err
}

fn temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("elbow-lqr-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const ACROBOT: &str = "actuated = [false, true]
[link1]
mass = 1.0
length = 1.0
com = 0.5
inertia = 0.083
[link2]
mass = 1.0
length = 2.0
com = 1.0
inertia = 0.33
";

#[test]
fn arm_files_take_actuated_and_info_reports_it() {
    let f = temp("acrobot.toml", ACROBOT);
    let v = json(&["info", "--arm", f.to_str().unwrap(), "--json"]);
    assert_eq!(v["actuated"], serde_json::json!([false, true]));
    let d = json(&["info", "--json"]);
    assert_eq!(d["actuated"], serde_json::json!([true, true]));
    let text = elbow(&["info", "--arm", f.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("joints: 1 passive, 2 motor (acrobot)"),
        "{text}"
    );

    let none = temp(
        "none.toml",
        &ACROBOT.replace("[false, true]", "[false, false]"),
    );
    let err = fails(&["info", "--arm", none.to_str().unwrap()]);
    assert!(err.contains(":1:12:") && err.contains("actuated"), "{err}");
    let bad = temp("bad.toml", &ACROBOT.replace("[false, true]", "[0, 1]"));
    let err = fails(&["info", "--arm", bad.to_str().unwrap()]);
    assert!(err.contains(":1:"), "{err}");
}

#[test]
fn mjcf_of_an_acrobot_has_one_motor() {
    let f = temp("acrobot-mjcf.toml", ACROBOT);
    let out = elbow(&["export", "mjcf", "--arm", f.to_str().unwrap()]);
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    assert_eq!(s.matches("<motor").count(), 1, "{s}");
    assert!(s.contains(r#"joint="joint2""#));
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

#[test]
fn lqr_json_has_the_contract_shape_and_stabilises() {
    let f = temp("acrobot-lqr.toml", ACROBOT);
    let arm = f.to_str().unwrap();
    for (args, rows) in [
        (vec!["lqr", "--arm", arm, "--json"], 1),
        (vec!["lqr", "--arm", "spong", "--json"], 2),
        (
            vec![
                "lqr", "--arm", arm, "--json", "--q", "1", "2", "3", "4", "--r", "0.5",
            ],
            1,
        ),
    ] {
        let v = json(&args);
        let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        keys.sort_unstable();
        assert_eq!(keys, ["K", "S", "closed_loop_eigenvalues", "equilibrium"]);
        let eq = matrix(&serde_json::json!([v["equilibrium"]]));
        assert!((eq[0][0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15 && eq[0][1] == 0.0);
        let k = matrix(&v["K"]);
        assert_eq!(k.len(), rows, "{args:?}");
        assert!(k.iter().all(|r| r.len() == 4));
        let s = matrix(&v["S"]);
        assert_eq!(s.len(), 4);
        for i in 0..4 {
            assert!(s[i][i] > 0.0);
            for j in 0..4 {
                assert!((s[i][j] - s[j][i]).abs() <= 1e-9 * s[i][i].abs().max(1.0));
            }
        }
        let eig = matrix(&v["closed_loop_eigenvalues"]);
        assert_eq!(eig.len(), 4);
        assert!(eig.iter().all(|l| l.len() == 2 && l[0] < 0.0), "{eig:?}");
    }
    // Discrete time: |z| < 1; a different weight gives a different gain.
    let v = json(&["lqr", "--arm", arm, "--dt", "0.01", "--json"]);
    let eig = matrix(&v["closed_loop_eigenvalues"]);
    assert!(eig.iter().all(|z| z[0].hypot(z[1]) < 1.0), "{eig:?}");
    let a = json(&["lqr", "--arm", arm, "--json"]);
    let b = json(&["lqr", "--arm", arm, "--r", "5", "--json"]);
    assert_ne!(a["K"], b["K"]);
    // Degrees: the equilibrium is read and printed in degrees; K stays per radian.
    let d = json(&["lqr", "--arm", arm, "--deg", "--at", "90,0", "--json"]);
    assert_eq!(d["equilibrium"], serde_json::json!([90.0, 0.0]));
    assert_eq!(d["K"], a["K"]);
}

#[test]
fn lqr_errors_are_one_line() {
    let f = temp("acrobot-err.toml", ACROBOT);
    let arm = f.to_str().unwrap();
    let e = fails(&["lqr", "--arm", arm, "--r", "1", "2"]);
    assert!(e.contains("--r") && e.contains("1 here"), "{e}");
    let e = fails(&["lqr", "--arm", arm, "--at", "0.3,0"]);
    assert!(e.contains("not an equilibrium"), "{e}");
    let e = fails(&["lqr", "--arm", arm, "--at", "sideways"]);
    assert!(e.contains("upright"), "{e}");
    let e = fails(&["lqr", "--arm", arm, "--q", "1", "-1", "1", "1"]);
    assert!(e.contains("q[1]"), "{e}");
    let e = fails(&["lqr", "--arm", arm, "--dt", "0"]);
    assert!(e.contains("dt"), "{e}");
    let free = temp("free.toml", &format!("gravity = 0.0\n{ACROBOT}"));
    let e = fails(&["lqr", "--arm", free.to_str().unwrap()]);
    assert!(e.contains("cannot be stabilised"), "{e}");
}

#[test]
fn lqr_help_states_the_defaults_and_text_output_reads() {
    let out = elbow(&["lqr", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(
        help.contains("--q 10 10 1 1") && help.contains("--r 1"),
        "{help}"
    );
    let out = elbow(&["lqr", "--arm", "spong"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("tau1") && text.contains("tau2") && text.contains("residual"),
        "{text}"
    );
}

fn scenarios_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

/// The shipped scenarios balance upright; the swing-ups say when they handed over, and the
/// passive joint's recorded torque is exactly zero in every row of the CSV.
#[test]
fn shipped_underactuated_scenarios_balance() {
    for (file, passive, switched) in [
        ("acrobot-swingup.toml", Some(0), true),
        ("pendubot-swingup.toml", Some(1), true),
        ("lqr-balance.toml", None, false),
    ] {
        let out = std::env::temp_dir().join(format!("elbow-lqr-{}-{file}", std::process::id()));
        let sc = scenarios_dir().join(file);
        let v = json(&[
            "simulate",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-plots",
            "--quiet",
            "--json",
        ]);
        assert_eq!(v["status"], "completed", "{file}: {v}");
        let q = &v["final_state"]["q"];
        let (q1, q2) = (q[0].as_f64().unwrap(), q[1].as_f64().unwrap());
        let err = wrap(q1 - std::f64::consts::FRAC_PI_2)
            .abs()
            .max(wrap(q2).abs());
        assert!(err < 1e-3, "{file}: ended {err} rad from upright");
        assert_eq!(
            v["switched_at"].is_f64(),
            switched,
            "{file}: {}",
            v["switched_at"]
        );
        let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        // The time to reach and hold upright, recomputed from the CSV (every step is a row):
        // the first row of the final unbroken run of rows within 0.01 rad and 0.1 rad/s.
        let b = &v["balance"];
        assert_eq!(
            b["target"],
            serde_json::json!([std::f64::consts::FRAC_PI_2, 0.0])
        );
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (c1, c2, c3, c4) = (col("q1"), col("q2"), col("qd1"), col("qd2"));
        let rows: Vec<(f64, bool)> = csv
            .lines()
            .skip(1)
            .map(|l| {
                let x: Vec<f64> = l
                    .split(',')
                    .map(|c| c.parse().unwrap_or(f64::NAN))
                    .collect();
                let ok = wrap(x[c1] - std::f64::consts::FRAC_PI_2)
                    .abs()
                    .max(wrap(x[c2]).abs())
                    < 0.01
                    && x[c3].abs().max(x[c4].abs()) < 0.1;
                (x[0], ok)
            })
            .collect();
        assert_eq!(
            rows.len() as u64,
            v["steps"].as_u64().unwrap() + 1,
            "{file}"
        );
        let last_bad = rows.iter().rposition(|r| !r.1).unwrap();
        let held = b["held_from"].as_f64().unwrap();
        assert_eq!(held, rows[last_bad + 1].0, "{file}: {b}");
        assert_eq!(
            b["reached_at"].as_f64().unwrap(),
            rows.iter().find(|r| r.1).unwrap().0,
            "{file}"
        );
        assert!(
            held < v["final_state"]["t"].as_f64().unwrap() - 1.0,
            "{file}: {b}"
        );
        if let Some(p) = passive {
            let col = header
                .iter()
                .position(|h| *h == ["tau1", "tau2"][p])
                .unwrap();
            let mut n = 0;
            for l in lines {
                let tau: f64 = l.split(',').nth(col).unwrap().parse().unwrap();
                assert_eq!(tau, 0.0, "{file}: {l}");
                n += 1;
            }
            assert!(n > 1000);
        }
    }
}

#[test]
fn lqr_and_swing_up_kinds_check_their_keys() {
    let base = std::fs::read_to_string(scenarios_dir().join("acrobot-swingup.toml")).unwrap();
    let cases = [
        (
            "kind = \"swing_up\"",
            "kind = \"lqr\"\nkp = 3.0",
            "controller.kp does not apply",
        ),
        (
            "kind = \"swing_up\"",
            "kind = \"swing_up\"\nr = [1.0, 2.0]",
            "number of r weights = 2",
        ),
        (
            "kind = \"swing_up\"",
            "kind = \"lqr\"\nat = [0.3, 0.0]",
            "not an equilibrium",
        ),
        (
            "kind = \"swing_up\"",
            "kind = \"swing_up\"\nk_e = -1.0",
            "k_e",
        ),
        (
            "actuated = [false, true]",
            "actuated = [true, true]",
            "one passive joint",
        ),
    ];
    for (from, to, says) in cases {
        let text = base.replace(from, to);
        assert_ne!(text, base);
        let f = temp("bad-scenario.toml", &text);
        let e = fails(&["simulate", f.to_str().unwrap(), "--out", "/nonexistent/x"]);
        assert!(
            e.contains(says) && e.contains("bad-scenario.toml:"),
            "{to}: {e}"
        );
    }
}

/// The pictures of the swing-up and of the LQR balance show what they aim at: the energy plot
/// has the line at the energy at rest upright, `g (m1 lc1 + m2 l1 + m2 lc2)` with the
/// scenario's numbers (worked out here by hand), the phase portrait is wrapped with the
/// equilibrium marked, the strobe figure names the passive joint, and the player knows it.
#[test]
fn swing_up_pictures_show_the_upright_target() {
    // Simulate a shipped scenario with its pictures; the output folder.
    let simulate = |file: &str| {
        let out = std::env::temp_dir().join(format!("elbow-pics-{}-{file}", std::process::id()));
        let sc = scenarios_dir().join(file);
        json(&[
            "simulate",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--json",
        ]);
        out
    };
    for (file, upright_energy, passive) in [
        // Spong links: 9.81 (1 × 0.5 + 1 × 1 + 1 × 1).
        ("acrobot-swingup.toml", "24.525", Some(1)),
        // Uniform 1 m, 1 kg rods: 9.81 (0.5 + 1 + 0.5).
        ("lqr-balance.toml", "19.62", None),
    ] {
        let out = simulate(file);
        let read = |p: &str| std::fs::read_to_string(out.join(p)).unwrap();
        for stem in ["strobe", "phase", "energy"] {
            assert!(
                out.join(format!("plots/{stem}.png")).exists(),
                "{file}: {stem}"
            );
        }
        let energy = read("plots/energy.svg");
        let line = format!("at rest at the equilibrium: E = {upright_energy} J");
        assert!(energy.contains(&line), "{file}: no {line:?}");
        let phase = read("plots/phase.svg");
        assert!(phase.contains("wrapped to (−π, π]") && phase.contains("equilibrium 1"));
        let strobe = read("plots/strobe.svg");
        let player = read("player.html");
        match passive {
            Some(j) => {
                assert!(
                    strobe.contains(&format!("passive joint {j} (no motor)")),
                    "{file}"
                );
                assert!(player.contains("\"actuated\":[false,true]"), "{file}");
            }
            None => {
                assert!(!strobe.contains("passive"), "{file}");
                assert!(player.contains("\"actuated\":[true,true]"), "{file}");
            }
        }
    }
    // A run with no equilibrium has neither the line nor the wrapping.
    let out = simulate("passive-swing.toml");
    let energy = std::fs::read_to_string(out.join("plots/energy.svg")).unwrap();
    assert!(!energy.contains("at rest at the equilibrium"));
    let phase = std::fs::read_to_string(out.join("plots/phase.svg")).unwrap();
    assert!(!phase.contains("wrapped") && phase.contains("start 1"));
}

/// `--at` is read in the user's units and convention (`--deg`, `--absolute`, both), the
/// equilibrium is printed back in them, and `K`, `S` stay those of the relative state in
/// radians.
#[test]
fn lqr_reads_the_equilibrium_in_the_users_units_and_convention() {
    let base = json(&["lqr", "--arm", "spong", "--json"]);
    for (args, eq) in [
        (vec!["--at", "90,0", "--deg"], [90.0, 0.0]),
        (
            vec![
                "--at",
                "1.5707963267948966,1.5707963267948966",
                "--absolute",
            ],
            [std::f64::consts::FRAC_PI_2; 2],
        ),
        (vec!["--at", "90,90", "--deg", "--absolute"], [90.0, 90.0]),
    ] {
        let mut a = vec!["lqr", "--arm", "spong", "--json"];
        a.extend(args.iter().copied());
        let v = json(&a);
        let e: Vec<f64> = v["equilibrium"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!(
            (e[0] - eq[0]).abs() < 1e-9 && (e[1] - eq[1]).abs() < 1e-9,
            "{args:?}: {v}"
        );
        assert_eq!(v["K"], base["K"], "{args:?}");
        assert_eq!(v["S"], base["S"], "{args:?}");
    }
}

/// An arm file with Spong's links (or `lc2` in place of link 2's 1 m), the given joint
/// damping and motors, as `validation/lqr.py` writes them.
fn spong_file(name: &str, friction: [f64; 2], actuated: [bool; 2], lc2: f64) -> PathBuf {
    temp(
        name,
        &format!(
            "gravity = 9.81\nfriction = [{:?}, {:?}]\nactuated = [{}, {}]\n\
             [link1]\nmass = 1.0\nlength = 1.0\ncom = 0.5\ninertia = 0.083\n\
             [link2]\nmass = 1.0\nlength = 2.0\ncom = {lc2:?}\ninertia = 0.33\n",
            friction[0], friction[1], actuated[0], actuated[1]
        ),
    )
}

/// Issue 18, item 9: damped arms, expensive torque and an acrobot with lc2 = 0 are solvable.
/// The oracle is SciPy 1.17.1's `solve_continuous_are` on the linearisation written out by
/// hand (`validation/lqr.py`, which checks the same cases); for r = 1e6 SciPy's own relative
/// residual is 4e-9 (elbow's 6e-15), so the gains agree to 1e-7 there and 1e-9 elsewhere.
#[test]
fn damped_expensive_and_lc2_zero_designs_match_scipy() {
    // (name, extra arguments, SciPy's K, relative tolerance)
    type Case = (&'static str, Vec<&'static str>, Vec<Vec<f64>>, f64);
    let cases: [Case; 5] = [
        (
            "acrobot, friction [0, 5]",
            vec![],
            vec![vec![
                -411.45374203465667,
                -165.4958641568178,
                -178.3393964436022,
                -87.82405956508347,
            ]],
            1e-9,
        ),
        (
            "pendubot, friction [10, 10]",
            vec![],
            vec![vec![
                94.7016855533237,
                95.36625723136186,
                34.817960995529994,
                18.491610125664735,
            ]],
            1e-9,
        ),
        (
            "shipped acrobot swing-up, elbow damping 10",
            vec![],
            vec![vec![
                -658.7829150373594,
                -264.4275333580567,
                -284.80536660597255,
                -141.2814799805568,
            ]],
            1e-9,
        ),
        (
            "default arm, --r 1e6",
            vec!["--r", "1e6"],
            vec![
                vec![
                    39.58970596000065,
                    10.214445971035445,
                    14.544506812666466,
                    4.33882349802221,
                ],
                vec![
                    8.10098078121129,
                    9.369061484222046,
                    3.6199527137937477,
                    2.1082527045128967,
                ],
            ],
            1e-7,
        ),
        (
            "acrobot, lc2 = 0",
            vec![],
            vec![vec![
                -109.16812099565108,
                -3.162277660168106,
                -35.702697613005455,
                -3.7943070930205156,
            ]],
            1e-9,
        ),
    ];
    let files = [
        Some(spong_file(
            "damped-acrobot.toml",
            [0.0, 5.0],
            [false, true],
            1.0,
        )),
        Some(spong_file(
            "damped-pendubot.toml",
            [10.0, 10.0],
            [true, false],
            1.0,
        )),
        Some(spong_file("elbow-10.toml", [0.1, 10.0], [false, true], 1.0)),
        None,
        Some(spong_file("lc2-zero.toml", [0.0, 0.0], [false, true], 0.0)),
    ];
    for ((name, extra, want, tol), file) in cases.into_iter().zip(files) {
        let mut args = vec!["lqr", "--json"];
        let path = file.as_ref().map(|f| f.to_str().unwrap().to_string());
        if let Some(p) = &path {
            args.extend(["--arm", p.as_str()]);
        }
        args.extend(extra);
        let v = json(&args);
        let got: Vec<Vec<f64>> = matrix(&v["K"]);
        let top = want.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        let diff = got
            .iter()
            .flatten()
            .zip(want.iter().flatten())
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert_eq!(got.len(), want.len(), "{name}");
        assert!(
            diff <= tol * top,
            "{name}: K {got:?} against SciPy's {want:?}"
        );
        let eig = matrix(&v["closed_loop_eigenvalues"]);
        assert!(eig.iter().all(|l| l[0] < 0.0), "{name}: {eig:?}");
    }
}

/// Issue 18, item 9: sampled every π/ω, the hanging acrobot's mode of frequency ω maps to the
/// double z = −1, which one motor cannot reach (the ZOH input of both of its directions is
/// parallel). SciPy's `solve_discrete_are` "succeeds" there with a closed loop of |z| = 1;
/// elbow refuses, naming the mode. ω is the larger root of det(G − ω² M) = 0 at q = (−π/2, 0)
/// for Spong's links, from the mass and gravity-stiffness matrices written out here.
#[test]
fn a_mode_sent_to_z_minus_one_is_refused() {
    let (m1, m2, l1, lc1, lc2, i1, i2, g): (f64, f64, f64, f64, f64, f64, f64, f64) =
        (1.0, 1.0, 1.0, 0.5, 1.0, 0.083, 0.33, 9.81);
    let a = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2);
    let b = m2 * l1 * lc2;
    let d = i2 + m2 * lc2 * lc2;
    let (m11, m12, m22) = (a + 2.0 * b, d + b, d);
    let (g1, g2) = (g * (m1 * lc1 + m2 * l1), g * m2 * lc2);
    let (k11, k12, k22) = (g1 + g2, g2, g2);
    // det(K − w M) = 0: (m11 m22 − m12²) w² − (m11 k22 + m22 k11 − 2 m12 k12) w + det K = 0.
    let qa = m11 * m22 - m12 * m12;
    let qb = -(m11 * k22 + m22 * k11 - 2.0 * m12 * k12);
    let qc = k11 * k22 - k12 * k12;
    let w2 = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    let period = format!("{:?}", std::f64::consts::PI / w2.sqrt());
    let hanging = format!("{:?},0", -std::f64::consts::FRAC_PI_2);
    for (name, act) in [("acrobot", [false, true]), ("pendubot", [true, false])] {
        let f = spong_file(&format!("hanging-{name}.toml"), [0.0, 0.0], act, 1.0);
        let args = [
            "lqr",
            "--arm",
            f.to_str().unwrap(),
            "--at",
            hanging.as_str(),
            "--dt",
            period.as_str(),
        ];
        let err = fails(&args);
        assert!(
            err.contains("cannot be stabilised") && err.contains("-1 + 0i"),
            "{name}: {err}"
        );
        // A slightly different period reaches the mode again.
        let near = format!("{:?}", 0.9 * std::f64::consts::PI / w2.sqrt());
        let ok = elbow(&[&args[..5], &["--dt", near.as_str()]].concat());
        assert!(ok.status.success(), "{name}: {ok:?}");
    }
}

/// Issue 18, item 9: `elbow lqr --arm FILE.toml` for a milligram arm (both links 1e-6 kg,
/// 1e-3 m, both motors) exits 0 with a stabilising design; SciPy's `solve_continuous_are`
/// gives `K[0][0] = 3.1622787181416827` (√10 to 1e-6) and closed-loop eigenvalues
/// −1.5e13, −3.4e11, −3.16, −3.16 (see `crates/elbow/tests/lqr_milli.rs`).
#[test]
fn a_milligram_arm_file_gets_its_design() {
    let file = temp(
        "milli.toml",
        "gravity = 9.81\nactuated = [true, true]\n\
         [link1]\nmass = 1e-6\nlength = 1e-3\ncom = 5e-4\ninertia = 8.333333333333333e-14\n\
         [link2]\nmass = 1e-6\nlength = 1e-3\ncom = 5e-4\ninertia = 8.333333333333333e-14\n",
    );
    let v = json(&["lqr", "--arm", file.to_str().unwrap(), "--json"]);
    let k = matrix(&v["K"]);
    assert!(
        (k[0][0] - 3.1622787181416827).abs() <= 1e-5 * 3.17,
        "K = {k:?}"
    );
    let eig = matrix(&v["closed_loop_eigenvalues"]);
    assert_eq!(eig.len(), 4);
    assert!(eig.iter().all(|l| l.len() == 2 && l[0] < -3.0), "{eig:?}");
}
