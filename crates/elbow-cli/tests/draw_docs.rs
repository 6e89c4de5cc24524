//! The drawing options that docs/derivation.md's figures are made with: `draw ik-triangle`,
//! `draw pose --title`, `draw workspace --pose`, end to end through the built binary.
#![allow(clippy::unwrap_used, clippy::panic)]

use std::path::PathBuf;
use std::process::{Command, Output};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("elbow-draw-docs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn elbow(dir: &PathBuf, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_elbow"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn ik_triangle_labels_beta_gamma_and_the_interior_angle_of_the_chosen_branch() {
    let d = dir("tri");
    for (branch, sign) in [("down", 1.0), ("up", -1.0)] {
        let out = format!("{branch}.svg");
        let v = json(&elbow(
            &d,
            &[
                "draw",
                "ik-triangle",
                "1.2",
                "0.5",
                "--branch",
                branch,
                "--out",
                &out,
                "--json",
            ],
        ));
        let q: Vec<f64> = serde_json::from_value(v["q"].clone()).unwrap();
        let want = elbow::ik(
            &elbow::Arm::default(),
            [1.2, 0.5],
            if sign > 0.0 {
                elbow::ElbowBranch::Down
            } else {
                elbow::ElbowBranch::Up
            },
        )
        .unwrap();
        assert_eq!(q, want.to_vec());
        assert!(q[1] * sign > 0.0, "{branch}: {q:?}");
        let svg = std::fs::read_to_string(d.join(&out)).unwrap();
        let beta = 0.5f64.atan2(1.2);
        let gamma = q[1].sin().atan2(1.0 + q[1].cos());
        assert!((beta - gamma - q[0]).abs() < 1e-12, "q1 = β − γ");
        assert!(svg.contains(&format!("β = {beta:.3}")), "{svg}");
        assert!(svg.contains(&format!("γ = {gamma:.3}")));
        let interior = std::f64::consts::PI - q[1].abs();
        assert!(svg.contains(&format!("π − |q2| = {interior:.3}")));
    }
    // An unreachable target is an input error and writes nothing.
    let o = elbow(&d, &["draw", "ik-triangle", "3", "0", "--out", "x.svg"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!d.join("x.svg").exists());
}

#[test]
fn pose_title_and_workspace_pose_change_the_figure() {
    let d = dir("opts");
    json(&elbow(
        &d,
        &[
            "draw",
            "pose",
            "0.6",
            "1.2",
            "--title",
            "Hello arm",
            "--out",
            "a.svg",
            "--json",
        ],
    ));
    let a = std::fs::read_to_string(d.join("a.svg")).unwrap();
    assert!(a.contains("Hello arm"));
    json(&elbow(
        &d,
        &["draw", "workspace", "--out", "w0.svg", "--json"],
    ));
    json(&elbow(
        &d,
        &[
            "draw",
            "workspace",
            "--pose",
            "0.6",
            "1.2",
            "--out",
            "w1.svg",
            "--json",
        ],
    ));
    let (w0, w1) = (
        std::fs::read(d.join("w0.svg")).unwrap(),
        std::fs::read(d.join("w1.svg")).unwrap(),
    );
    assert!(w1.len() > w0.len(), "the arm is drawn on the map");
}

/// The README's acrobot figures are `elbow simulate scenarios/acrobot-swingup.toml`'s own
/// `plots/strobe.png` and `plots/phase.png`, byte for byte: a change to the pictures or to the
/// run shows here. `ELBOW_UPDATE_FIGURES=1` rewrites them. `elbow draw strobe` draws the very
/// same strobe figure.
#[test]
fn readme_acrobot_figures_are_the_shipped_scenarios() {
    let d = dir("acrobot");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let sc = root.join("scenarios/acrobot-swingup.toml");
    let o = elbow(
        &d,
        &["simulate", sc.to_str().unwrap(), "--out", "run", "--quiet"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // `draw strobe` draws the same figure from the same run, and says when its poses are.
    let v = json(&elbow(
        &d,
        &[
            "draw",
            "strobe",
            sc.to_str().unwrap(),
            "--out",
            "strobe.png",
            "--json",
        ],
    ));
    assert_eq!(
        std::fs::read(d.join("strobe.png")).unwrap(),
        std::fs::read(d.join("run/plots/strobe.png")).unwrap()
    );
    let times: Vec<f64> = serde_json::from_value(v["times"].clone()).unwrap();
    assert_eq!(v["poses"], times.len());
    assert_eq!(times.len(), elbow_draw::strobe::POSES);
    assert_eq!((times[0], times[times.len() - 1]), (0.0, 10.0));
    let o = elbow(
        &d,
        &[
            "draw",
            "strobe",
            sc.to_str().unwrap(),
            "--deg",
            "--out",
            "x.svg",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(!d.join("x.svg").exists());
    let update = std::env::var("ELBOW_UPDATE_FIGURES").as_deref() == Ok("1");
    for (made, committed) in [
        ("run/plots/strobe.png", "docs/figures/acrobot-strobe.png"),
        ("run/plots/phase.png", "docs/figures/acrobot-phase.png"),
    ] {
        let bytes = std::fs::read(d.join(made)).unwrap();
        let path = root.join(committed);
        if update {
            std::fs::write(&path, &bytes).unwrap();
            continue;
        }
        assert!(
            std::fs::read(&path).unwrap_or_default() == bytes,
            "{committed} is stale: run ELBOW_UPDATE_FIGURES=1 cargo test -p elbow-cli --test draw_docs"
        );
    }
}
