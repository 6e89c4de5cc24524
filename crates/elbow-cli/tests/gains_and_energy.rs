//! Issue 18: the `pd` controller takes the gain matrices docs/scenarios.md allows (item 14),
//! and a run whose energy account misses 1e-6 of its energy scale says that its step is too
//! coarse, with a step that meets it (item 27: a stiffness controller on a stiff wall).
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::*;
use serde_json::Value;
use std::path::Path;

fn pd_scenario(kp: &str, kd: &str) -> String {
    format!(
        "name = \"pd\"\nduration = 2.0\ndt = 1e-3\nintegrator = \"rk4\"\n[initial]\nq = [0.0, 0.0]\n\
         [controller]\nkind = \"pd\"\nkp = {kp}\nkd = {kd}\ntarget = [0.5, 0.3]\ngravity_compensation = true\n"
    )
}

/// Runs `text` as a scenario in `dir`; the output and the summary (if it ran).
fn simulate(dir: &Path, name: &str, text: &str) -> (std::process::Output, Option<Value>) {
    std::fs::write(dir.join(name), text).unwrap();
    let out_dir = format!("out-{name}");
    let out = elbow_in(dir, &["simulate", name, "--no-plots", "--out", &out_dir]);
    let summary = std::fs::read(dir.join(&out_dir).join("summary.json"))
        .ok()
        .map(|b| serde_json::from_slice(&b).unwrap());
    (out, summary)
}

fn one_line_error(out: &std::process::Output) -> String {
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

#[test]
fn pd_takes_full_gain_matrices_and_a_diagonal_keeps_its_bits() {
    let dir = fresh_dir("pd-gains");
    let (a, _) = simulate(&dir, "vec.toml", &pd_scenario("[100, 50]", "[10, 5]"));
    let (b, _) = simulate(
        &dir,
        "diag.toml",
        &pd_scenario("[[100, 0], [0, 50]]", "[[10, 0], [0, 5]]"),
    );
    assert!(a.status.success() && b.status.success(), "{a:?} {b:?}");
    let csv = |n: &str| std::fs::read(dir.join(n).join("timeseries.csv")).unwrap();
    assert_eq!(csv("out-vec.toml"), csv("out-diag.toml"));

    // A coupled gain reaches the target too (gravity compensated, so the spring's rest).
    let (c, summary) = simulate(
        &dir,
        "full.toml",
        &pd_scenario("[[100, 20], [20, 50]]", "[[10, 2], [2, 5]]"),
    );
    assert!(c.status.success(), "{c:?}");
    let q = &summary.unwrap()["final_state"]["q"];
    let q = [q[0].as_f64().unwrap(), q[1].as_f64().unwrap()];
    assert!(
        (q[0] - 0.5).abs() < 1e-2 && (q[1] - 0.3).abs() < 1e-2,
        "{q:?}"
    );
    assert_ne!(csv("out-full.toml"), csv("out-vec.toml"));

    // Not a gain: the message quotes the matrix as written and the key's place.
    for (kp, rule) in [
        ("[[100, 20], [30, 50]]", "symmetric"),
        ("[[10, 40], [40, 10]]", "positive semi-definite"),
        ("[[1, 2], [3]]", "[[a, b], [c, d]]"),
    ] {
        let (out, _) = simulate(&dir, "bad.toml", &pd_scenario(kp, "1.0"));
        let err = one_line_error(&out);
        assert!(
            err.contains("bad.toml:9:") && err.contains("kp") && err.contains(rule),
            "{kp}: {err}"
        );
        if rule != "[[a, b], [c, d]]" {
            assert!(err.contains(kp), "{kp}: {err}");
        }
    }
    // The per-joint forms keep their own checks and messages.
    let (out, _) = simulate(&dir, "neg.toml", &pd_scenario("[-1, 2]", "1.0"));
    let err = one_line_error(&out);
    assert!(err.contains("kp") && err.contains("-1"), "{err}");
}

/// A stiffness controller pulling the tip 0.2 m into a 1e5 N/m wall (damping 150 N s/m),
/// from 0.2 m away.
fn stiff_wall(dt: &str) -> String {
    format!(
        "name = \"stiff-wall\"\nduration = 3.0\ndt = {dt}\nintegrator = \"rk4\"\n\
         [initial]\ntip = [1.0, 0.4]\nbranch = \"up\"\n\
         [controller]\nkind = \"stiffness\"\nstiffness = 300.0\nx0 = [1.4, 0.4]\ndamping = 20.0\n\
         [wall]\npoint = [1.2, 0.0]\nnormal = [-1.0, 0.0]\nstiffness = 1e5\ndamping = 150.0\n"
    )
}

/// `(balance_error, 1e-6 of the energy scale)` of a summary, recomputed from its terms.
fn balance(summary: &Value) -> (f64, f64) {
    let e = &summary["energy"];
    let g = |k: &str| e[k].as_f64().unwrap();
    let scale = ["actuator_work", "contact_work", "friction_work"]
        .iter()
        .fold(
            g("initial").abs().max((g("final") - g("initial")).abs()),
            |m, k| m.max(g(k).abs()),
        );
    (g("balance_error"), 1e-6 * scale)
}

#[test]
fn a_step_too_coarse_for_a_stiff_wall_is_said_with_one_that_meets_it() {
    let dir = fresh_dir("stiff-wall");
    let (out, summary) = simulate(&dir, "coarse.toml", &stiff_wall("1e-3"));
    assert!(out.status.success(), "{out:?}");
    let summary = summary.unwrap();
    let (err, tol) = balance(&summary);
    assert!(err.abs() > tol, "the case no longer misses: {err} vs {tol}");
    let advice = &summary["energy"]["step_too_coarse"];
    assert!((advice["tolerance"].as_f64().unwrap() - tol).abs() <= 1e-12 * tol);
    let h = advice["suggested_dt"].as_f64().unwrap();
    assert!(h > 0.0 && h < 1e-3, "{advice}");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("too coarse") && text.contains(&format!("dt = {h} s would meet it")),
        "{text}"
    );

    // The suggested step meets it, and then nothing is said.
    let (out, summary) = simulate(&dir, "fine.toml", &stiff_wall(&format!("{h:?}")));
    assert!(out.status.success(), "{out:?}");
    let summary = summary.unwrap();
    let (err, tol) = balance(&summary);
    assert!(err.abs() <= tol, "dt = {h}: {err} vs {tol}");
    assert!(summary["energy"].get("step_too_coarse").is_none());
    assert!(!String::from_utf8_lossy(&out.stdout).contains("too coarse"));

    // The shipped wall scenario meets it at its own step.
    let (out, summary) = simulate(&dir, "wall-push.toml", &shipped("wall-push.toml"));
    assert!(out.status.success(), "{out:?}");
    assert!(summary.unwrap()["energy"].get("step_too_coarse").is_none());
}
