//! Identified arms through the binary: arm files with joint inertias, Coulomb friction and
//! rotors; the DFKI presets wherever an arm is; `info`'s warning; what export writes.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{fresh_dir, s};
use serde_json::Value;
use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};
use std::process::Output;

/// DFKI's hardware acrobot (design C.1, model 1.0) as an arm file: `cf atan(100 q̇)` as
/// `coulomb = cf π/2`, rotors `Ir` behind gear ratios `6, −6`.
const HARDWARE: &str = "gravity = 9.81
friction = [0.001, 0.001]
coulomb = [0.25132741228718347, 0.18849555921538758]
coulomb_speed = 0.01
rotor_inertia = [6.287203962819607e-05, 6.287203962819607e-05]
gear_ratio = [6.0, -6.0]
[link1]
mass = 0.5234602302310271
length = 0.2
com = 0.2
joint_inertia = 0.031887199591513114
[link2]
mass = 0.6255677234174437
length = 0.3
com = 0.25569305436052964
joint_inertia = 0.05086984812807257
";

fn run(dir: &Path, args: &[&str]) -> Output {
    common::elbow_in(dir, args)
}

fn json(dir: &Path, args: &[&str]) -> Value {
    let out = run(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn v2(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

#[test]
fn dynamics_of_the_hardware_arm_follow_dfki_equations() {
    let dir = fresh_dir("arm-models-dynamics");
    let arm = write(&dir, "c1.toml", HARDWARE);
    let v = json(
        &dir,
        &[
            "dynamics",
            "0.3",
            "-1.1",
            "0.7",
            "-1.9",
            "--arm",
            s(&arm),
            "--json",
        ],
    );
    // DFKI's form at q_dfki = (0.3 + π/2, −1.1), from the published parameters.
    let (m2, l1, r2, i1, i2, ir, gr) = (
        0.6255677234174437,
        0.2,
        0.25569305436052964,
        0.031887199591513114,
        0.05086984812807257,
        6.287203962819607e-05,
        6.0,
    );
    let c2 = (-1.1f64).cos();
    let m11 = i1 + i2 + m2 * l1 * l1 + 2.0 * m2 * l1 * r2 * c2 + gr * gr * ir + ir;
    let m12 = i2 + m2 * l1 * r2 * c2 - gr * ir;
    let m22 = i2 + gr * gr * ir;
    let m = &v["mass_matrix"];
    for (got, want) in [(v2(&m[0]), [m11, m12]), (v2(&m[1]), [m12, m22])] {
        for i in 0..2 {
            assert!((got[i] - want[i]).abs() < 1e-15, "{got:?} vs {want:?}");
        }
    }
    let f = v2(&v["friction"]);
    let want = [
        0.001 * 0.7 + 0.16 * (70.0f64).atan(),
        0.001 * -1.9 + 0.12 * (-190.0f64).atan(),
    ];
    for i in 0..2 {
        assert!((f[i] - want[i]).abs() < 1e-14, "{f:?} vs {want:?}");
    }
    // q̈ includes the friction: M q̈ + C q̇ + g + F = τ = 0, from the printed numbers alone.
    let (a, c, g) = (v2(&v["qdd"]), v2(&v["coriolis"]), v2(&v["gravity"]));
    for (i, row) in [v2(&m[0]), v2(&m[1])].iter().enumerate() {
        let r = row[0] * a[0] + row[1] * a[1] + c[i] + g[i] + f[i];
        assert!(r.abs() < 1e-12, "{r}");
    }
}

#[test]
fn the_presets_load_wherever_an_arm_does() {
    let dir = fresh_dir("arm-models-presets");
    for (preset, actuated) in [
        ("dfki-acrobot", [false, true]),
        ("dfki-pendubot", [true, false]),
    ] {
        let v = json(
            &dir,
            &[
                "dynamics", "-90", "0", "0", "0", "--deg", "--arm", preset, "--json",
            ],
        );
        // Hanging at rest: no gravity torque, no motion (up to cos(−π/2) ≈ 6e-17 over det M).
        for x in v2(&v["gravity"]) {
            assert!(x.abs() < 1e-15, "{preset}: {v}");
        }
        for x in v2(&v["qdd"]) {
            assert!(x.abs() < 1e-12, "{preset}: {v}");
        }
        let scenario = write(
            &dir,
            &format!("{preset}.toml"),
            &format!(
                "arm = \"{preset}\"\nduration = 0.2\ndt = 0.002\n[initial]\nq = [{}, 0.1]\n",
                -FRAC_PI_2
            ),
        );
        let out = dir.join(format!("{preset}-out"));
        let r = run(
            &dir,
            &["simulate", s(&scenario), "--out", s(&out), "--json"],
        );
        assert!(
            r.status.success(),
            "{preset}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let info = json(&dir, &["info", "--arm", preset, "--json"]);
        assert_eq!(info["actuated"], serde_json::json!(actuated));
        assert_eq!(v2(&info["torque_limit"]), [6.0, 6.0]);
    }
}

#[test]
fn info_warns_about_an_unphysical_link_and_does_not_refuse_it() {
    let dir = fresh_dir("arm-models-info");
    let out = run(&dir, &["info", "--arm", "dfki-acrobot"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("link2") && err.contains("not physically consistent"),
        "{err}"
    );
    assert!(!err.contains("link1"), "{err}");
    let v = json(&dir, &["info", "--arm", "dfki-acrobot", "--json"]);
    let w = v["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    // The implied inertia about the centre of mass: J2 − m2 lc2².
    let implied = 0.053878129629650884 - 0.563935954099688 * 0.3212669909674605f64.powi(2);
    assert!((v["link2"]["inertia"].as_f64().unwrap() - implied).abs() < 1e-15);
    assert_eq!(
        v["link2"]["joint_inertia"].as_f64().unwrap(),
        0.053878129629650884
    );
    let pendubot = json(&dir, &["info", "--arm", "dfki-pendubot", "--json"]);
    assert_eq!(pendubot["warnings"], serde_json::json!([]));
}

#[test]
fn bad_identified_arms_are_refused_at_the_value() {
    let dir = fresh_dir("arm-models-bad");
    let cases = [
        (
            "both.toml",
            "[link1]\nmass = 1.0\nlength = 1.0\ninertia = 0.1\njoint_inertia = 0.3\n[link2]\nmass = 1.0\nlength = 1.0\n",
            "both.toml:5:17:",
            "not both",
        ),
        (
            "speed.toml",
            "coulomb = [0.1, 0.1]\ncoulomb_speed = 0.0\n[link1]\nmass = 1.0\nlength = 1.0\n[link2]\nmass = 1.0\nlength = 1.0\n",
            "speed.toml:2:17:",
            "coulomb_speed",
        ),
        (
            "rotor.toml",
            "rotor_inertia = [1e-4, -1e-4]\n[link1]\nmass = 1.0\nlength = 1.0\n[link2]\nmass = 1.0\nlength = 1.0\n",
            "rotor.toml:1:17:",
            "rotor_inertia[1]",
        ),
        (
            "indefinite.toml",
            "[link1]\nmass = 1.0\nlength = 0.5\ncom = 0.0\njoint_inertia = 0.0\n[link2]\nmass = 0.8\nlength = 0.6\ncom = 0.4\njoint_inertia = 0.1\n",
            "indefinite.toml:",
            "not positive definite",
        ),
    ];
    for (name, text, at, says) in cases {
        let arm = write(&dir, name, text);
        let out = run(&dir, &["info", "--arm", s(&arm)]);
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(at) && err.contains(says), "{name}: {err}");
    }
}

#[test]
fn export_writes_friction_and_rotors_and_says_what_it_cannot() {
    let dir = fresh_dir("arm-models-export");
    let arm = write(&dir, "c1.toml", HARDWARE);
    let urdf = String::from_utf8(run(&dir, &["export", "urdf", "--arm", s(&arm)]).stdout).unwrap();
    assert!(
        urdf.contains(r#"<dynamics damping="0.001" friction="0.25132741228718347"/>"#),
        "{urdf}"
    );
    assert!(
        urdf.contains("not expressible") && urdf.contains("no rotor inertia"),
        "{urdf}"
    );
    let mjcf = String::from_utf8(run(&dir, &["export", "mjcf", "--arm", s(&arm)]).stdout).unwrap();
    let ir = 6.287203962819607e-05f64;
    let a1 = 36.0 * ir + ir;
    let a2 = 36.0 * ir;
    assert!(
        mjcf.contains(&format!(
            r#"frictionloss="0.18849555921538758" armature="{a2}""#
        )),
        "{mjcf}"
    );
    assert!(mjcf.contains(&format!(r#"armature="{a1}""#)), "{mjcf}");
    assert!(mjcf.contains("n2 Ir2"), "{mjcf}");
    // The acrobot preset's negative implied inertia is named; a default arm needs no comment.
    let acro =
        String::from_utf8(run(&dir, &["export", "mjcf", "--arm", "dfki-acrobot"]).stdout).unwrap();
    assert!(
        acro.contains("link2's inertia about its centre of mass is -"),
        "{acro}"
    );
    let plain = String::from_utf8(run(&dir, &["export", "urdf"]).stdout).unwrap();
    assert!(!plain.contains("not expressible"), "{plain}");
}
