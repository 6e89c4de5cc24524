//! The HTML player in headless Chromium: it loads with no console errors, draws frames, the
//! scrubber moves the arm, the keyboard and the step buttons move by frames, the canvases are
//! HiDPI, every plotted quantity draws with time ticks, the time label stays on one line and
//! the force readout shows only in contact. A screenshot is written to `target/test-artifacts/`.
//!
//! Needs Debian's `chromium`; `.ci/run` installs it. Under CI (`CI` set) a missing browser
//! fails the test; elsewhere the test says it was skipped and passes, so that the README's
//! test command works on a fresh machine with only Rust.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::ForceControl;
use elbow::{simulate, Arm, Mat2, SimConfig, State, Wall};
use elbow_testkit::browser::browser_for;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Headless Chromium (the testkit's flags and a fresh profile) sized for the player.
fn headless(browser: &Path, profile: &Path) -> Command {
    let mut c = elbow_testkit::browser::headless(browser, profile);
    c.args([
        "--hide-scrollbars",
        "--window-size=1200,820",
        "--virtual-time-budget=4000",
    ]);
    c
}

/// Write `html` into a fresh folder `name`, open it with `#selftest` in headless Chromium
/// (device pixel ratio 2) and return the folder, the page, the self-test's JSON and the DOM.
fn selftest(browser: &Path, name: &str, html: &str) -> (PathBuf, PathBuf, String, String) {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let page = dir.join("player.html");
    std::fs::write(&page, html).unwrap();
    let url = format!("file://{}#selftest", page.display());

    let out = headless(browser, &dir.join("profile"))
        .arg("--force-device-scale-factor=2")
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&out.stdout);
    let start = dom.find("<pre id=\"selftest\">").unwrap_or_else(|| {
        panic!(
            "no self-test output; chromium said: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    let rest = &dom[start + "<pre id=\"selftest\">".len()..];
    let json = &rest[..rest.find("</pre>").unwrap()];
    let json = json
        .replace("&quot;", "\"")
        .replace("&amp;", "&")
        .replace("&lt;", "<")
        .replace("&gt;", ">");
    (dir, page, json, dom.into_owned())
}

#[test]
fn player_runs_in_headless_chromium() {
    let Some(browser) = browser_for("player_runs_in_headless_chromium") else {
        return;
    };
    let arm = Arm::default();
    let wall = Wall::new([1.2, 0.0], [-1.0, 0.0], 1e5, 200.0, 0.0).unwrap();
    let ctl = ForceControl::new([20.0, 0.0], Mat2::diag(30.0, 30.0), 0.0, true).unwrap();
    let q0 = elbow::ik(&arm, [1.1, 0.4], elbow::ElbowBranch::Up).unwrap();
    let mut rec = Vec::new();
    let cfg = SimConfig {
        duration: 2.0,
        ..SimConfig::default()
    };
    let setup = elbow::SimSetup {
        arm: arm.clone(),
        config: cfg,
        controller: Box::new(ctl),
        environments: vec![Box::new(wall)],
        initial: State::new(q0, [0.0, 0.0]),
    };
    let run = simulate(setup, &mut rec, elbow::RunOptions::default()).unwrap();
    assert_eq!(run.outcome, elbow::Outcome::Completed);
    // A made-up reference (the run shifted by 0.01 rad), so that the tracking-error plot and
    // the desired path appear.
    let reference_q: Vec<[f64; 2]> = rec
        .iter()
        .map(|s| [s.state.q[0] + 0.01, s.state.q[1] - 0.01])
        .collect();
    let reference_tip: Vec<[f64; 2]> = reference_q
        .iter()
        .map(|q| elbow::forward_kinematics(&arm, *q).tip)
        .collect();
    let html = elbow_draw::player::html_with(
        &arm,
        Some(&wall),
        &rec,
        "browser test",
        &elbow_draw::RunExtras {
            reference_q: Some(&reference_q),
            reference_tip: Some(&reference_tip),
            x0: Some([1.25, 0.4]),
            work: None,
            equilibrium: None,
        },
    );
    assert!(
        rec[0].contact_force == [0.0, 0.0] && rec.iter().any(|s| s.contact_force[0] > 0.0),
        "the run starts free and reaches the wall"
    );

    let (dir, page, json, dom) = selftest(&browser, "player-test", &html);
    let v: serde_json_lite::Value = serde_json_lite::parse(&json);
    assert_eq!(v.get("errors"), "[]", "console errors: {json}");
    assert_eq!(v.get("ok"), "true", "{json}");
    assert!(v.get("drawn").parse::<u32>().unwrap() > 1, "{json}");
    assert!(
        v.get("moved").parse::<f64>().unwrap() > 1e-3,
        "the scrubber moved the arm: {json}"
    );

    let frames: usize = v.get("frames").parse().unwrap();

    // HiDPI: at a device pixel ratio of 2 the canvases have twice the pixels of their CSS size.
    assert_eq!(v.get("dpr"), "2", "{json}");
    assert_eq!(v.get("viewCss"), "600", "{json}");
    assert_eq!(v.get("viewPixels"), "1200", "{json}");
    assert_eq!(v.get("plotPixels"), "840", "{json}");
    assert!(v.get("maxSpeed").parse::<f64>().unwrap() >= 64.0, "{json}");

    // Keyboard and frame stepping, in the order the page pressed them.
    let keys = serde_json_lite::parse(&v.get("keys"));
    assert_eq!(keys.get("spacePlays"), "true", "{json}");
    assert_eq!(keys.get("spacePauses"), "true", "{json}");
    for (name, want) in [
        ("home", 0),
        ("right", 1),
        ("shiftRight", 11),
        ("left", 10),
        ("next", 11),
        ("back", 10),
        ("end", frames - 1),
    ] {
        assert_eq!(keys.get(name), want.to_string(), "{name}: {json}");
    }
    assert_eq!(keys.get("speedUp"), "2", "↑ doubles 1× to 2×: {json}");

    assert_eq!(
        v.get("timeLines"),
        "1",
        "the time label does not wrap: {json}"
    );
    assert_eq!(
        v.get("forceNoContact"),
        "false",
        "no force readout off the wall: {json}"
    );
    assert_eq!(
        v.get("forceContact"),
        "true",
        "force readout in contact: {json}"
    );

    // Every quantity the run has can be plotted, each with its curves and time ticks.
    let q = serde_json_lite::parse(&v.get("quantities"));
    for (name, min_series) in [
        ("q", 2),
        ("qd", 2),
        ("tau", 2),
        ("energy", 3), // E − E0, the motors' and the wall's work, the balance
        ("force", 2),
        ("error", 2),
    ] {
        let one = serde_json_lite::parse(&q.get(name));
        assert!(
            one.get("series").parse::<usize>().unwrap_or(0) >= min_series,
            "{name}: {json}"
        );
        assert!(
            one.get("ticks").parse::<usize>().unwrap_or(0) >= 3,
            "{name} has time ticks: {json}"
        );
    }

    // Both joints have motors: plain rings (a white centre), no "passive" anywhere.
    let joints = serde_json_lite::parse(&v.get("joints"));
    assert_eq!(joints.get("actuated"), "\"motor motor\"", "{json}");
    assert_eq!(joints.get("centreDark"), "[false,false]", "{json}");
    assert_eq!(joints.get("legend"), "\"\"", "{json}");
    assert!(!joints.get("tauLines").contains("passive"), "{json}");
    assert!(dom.contains("data-actuated=\"motor motor\""), "{dom}");

    // A screenshot as a test artefact, for a person to look at.
    let shots = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/test-artifacts");
    std::fs::create_dir_all(&shots).unwrap();
    let shot = shots.join("player.png");
    let _ = std::fs::remove_file(&shot);
    let out = headless(&browser, &dir.join("profile2"))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    assert!(
        shot.exists(),
        "no screenshot: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::metadata(&shot).unwrap().len() > 10_000);
}

/// An acrobot (passive shoulder) swinging freely: the player draws the shoulder as a dashed
/// ring with a cross (its centre pixel dark, the elbow motor's white), says so in a legend
/// and a data attribute, and reads its torque as passive.
#[test]
fn player_marks_passive_joints() {
    let Some(browser) = browser_for("player_marks_passive_joints") else {
        return;
    };
    for (actuated, want) in [
        ([false, true], ["passive motor", "[true,false]"]),
        ([true, false], ["motor passive", "[false,true]"]),
    ] {
        let arm = Arm::spong_acrobot().with_actuated(actuated).unwrap();
        let mut rec = Vec::new();
        let setup = elbow::SimSetup {
            arm: arm.clone(),
            config: SimConfig {
                duration: 1.0,
                ..SimConfig::default()
            },
            controller: Box::new(elbow::control::Passive),
            environments: vec![],
            initial: State::new([-1.2, 0.8], [0.0, 0.0]),
        };
        let run = simulate(setup, &mut rec, elbow::RunOptions::default()).unwrap();
        assert_eq!(run.outcome, elbow::Outcome::Completed);
        let html = elbow_draw::player::html(&arm, None, &rec, "acrobot");
        let name = format!("player-passive-{}", want[0].replace(' ', "-"));
        let (_, _, json, dom) = selftest(&browser, &name, &html);
        let v = serde_json_lite::parse(&json);
        assert_eq!(v.get("errors"), "[]", "console errors: {json}");
        assert_eq!(v.get("ok"), "true", "{json}");
        let joints = serde_json_lite::parse(&v.get("joints"));
        assert_eq!(joints.get("actuated"), format!("\"{}\"", want[0]), "{json}");
        assert_eq!(joints.get("centreDark"), want[1], "{json}");
        let passive = actuated.iter().position(|a| !a).unwrap() + 1;
        assert!(
            joints
                .get("legend")
                .contains(&format!("{passive} passive, no motor")),
            "{json}"
        );
        // The passive joint's torque reads 0 and "(passive)", the motor's does not.
        let tau = joints.get("tauLines");
        let lines: Vec<&str> = tau.trim_matches(['[', ']']).split("\",\"").collect();
        assert_eq!(lines.len(), 2, "{tau}");
        for (j, line) in lines.iter().enumerate() {
            assert_eq!(line.contains("(passive)"), !actuated[j], "{tau}");
        }
        assert!(lines[passive - 1].contains(" 0.000 N m (passive)"), "{tau}");
        // The DOM itself says which joint is passive.
        assert!(
            dom.contains(&format!("data-actuated=\"{}\"", want[0])),
            "{dom}"
        );
    }
}

/// Just enough JSON reading for one flat object of numbers, booleans and strings.
mod serde_json_lite {
    pub struct Value(String);
    pub fn parse(s: &str) -> Value {
        Value(s.to_string())
    }
    impl Value {
        /// The raw text of a top-level field's value.
        pub fn get(&self, key: &str) -> String {
            let pat = format!("\"{key}\":");
            let Some(i) = self.0.find(&pat) else {
                return String::new();
            };
            let rest = &self.0[i + pat.len()..];
            let mut depth = 0i32;
            let mut in_str = false;
            for (j, ch) in rest.char_indices() {
                match ch {
                    '"' => in_str = !in_str,
                    '[' | '{' if !in_str => depth += 1,
                    ']' | '}' if !in_str => {
                        if depth == 0 {
                            return rest[..j].to_string();
                        }
                        depth -= 1;
                    }
                    ',' if !in_str && depth == 0 => return rest[..j].to_string(),
                    _ => {}
                }
            }
            rest.to_string()
        }
    }
}
