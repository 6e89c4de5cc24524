//! SIGINT and SIGTERM, end to end: a run stops at its next step, keeps its rows (whole
//! lines), writes `summary.json` with status `interrupted`, leaves no temporaries and exits
//! with 130; a sweep keeps its finished rows and `--resume` completes it to the rows of an
//! uninterrupted run.
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::*;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Child;
use std::time::{Duration, Instant};

fn passive(duration: &str) -> String {
    shipped("passive-swing.toml").replace("duration = 10.0", &format!("duration = {duration}"))
}

/// Wait until a run has a temporary in `dir` (it is writing), then a little more.
fn wait_writing(child: &mut Child, dir: &Path, more: Duration) {
    let t0 = Instant::now();
    while temporaries(dir).is_empty() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was interrupted; make it longer"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "never started writing"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(more);
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before it was interrupted; make it longer"
    );
}

fn interrupted_run_keeps_its_rows(sig: &str) {
    let dir = fresh_dir(&format!("signal-run-{sig}"));
    // About 1e7 steps: minutes in a debug build, so the signal lands mid-run.
    std::fs::write(dir.join("long.toml"), passive("10000.0")).unwrap();
    let mut child = spawn(
        &dir,
        &[
            "simulate",
            "long.toml",
            "--out",
            "out",
            "--no-plots",
            "--record-every",
            "7",
        ],
    );
    wait_writing(&mut child, &dir.join("out"), Duration::from_millis(700));
    let out = interrupt(child, sig);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "SIG{sig}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    assert!(err.contains("interrupted"), "{err}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("interrupted"),
        "the human text says so: {stdout}"
    );
    let o = dir.join("out");
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted", "{summary}");
    assert!(
        json_problems(&summary).is_empty(),
        "{:?}",
        json_problems(&summary)
    );
    let csv = std::fs::read_to_string(o.join("timeseries.csv")).unwrap();
    assert!(csv_problems(&csv).is_empty(), "{:?}", csv_problems(&csv));
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 2, "some rows were computed before the signal");
    assert_eq!(rows.len() as u64, summary["rows"].as_u64().unwrap());
    // Every 7th step, and the last row is where the run stopped.
    let t_end = summary["final_state"]["t"].as_f64().unwrap();
    assert!((rows.last().unwrap()[0] - t_end).abs() < 1e-9, "{t_end}");
    assert!(t_end > 0.0 && t_end < 10000.0);
    assert!(folder_problems(&o, &BTreeMap::new(), &[]).is_empty());
}

#[test]
fn sigint_mid_run() {
    interrupted_run_keeps_its_rows("INT");
}

#[test]
fn sigterm_mid_run() {
    interrupted_run_keeps_its_rows("TERM");
}

/// A closed terminal (SIGHUP) stops a run as SIGTERM does (issue 18, item 3).
#[test]
fn sighup_mid_run() {
    interrupted_run_keeps_its_rows("HUP");
}

/// A signal while the pictures are drawn (after the last step) ends the run `interrupted`
/// with 130, its CSV and summary kept (issue 18, item 12): the seam puts the SIGINT exactly
/// there instead of racing for it.
#[test]
fn a_signal_while_drawing_ends_the_run_interrupted() {
    let dir = fresh_dir("signal-drawing");
    std::fs::write(dir.join("short.toml"), passive("0.5")).unwrap();
    let out = bin()
        .current_dir(&dir)
        .env("ELBOW_TEST_SIGNAL_AT", "pictures")
        .args(["simulate", "short.toml", "--out", "out", "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    let o = dir.join("out");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted", "{summary}");
    let csv = std::fs::read_to_string(o.join("timeseries.csv")).unwrap();
    assert_eq!(
        csv.lines().count() as u64 - 1,
        summary["rows"].as_u64().unwrap()
    );
    assert!((summary["final_state"]["t"].as_f64().unwrap() - 0.5).abs() < 1e-9);
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
}

/// Rows by index, without the run time (the last column).
fn rows_by_index(text: &str) -> BTreeMap<u64, String> {
    let mut m = BTreeMap::new();
    for l in text.lines().skip(1) {
        let idx: u64 = l.split(',').next().unwrap().parse().unwrap();
        let row = l.rsplit_once(',').unwrap().0.to_string();
        assert!(m.insert(idx, row).is_none(), "index {idx} twice");
    }
    m
}

fn interrupted_sweep_resumes(sig: &str) {
    let dir = fresh_dir(&format!("signal-sweep-{sig}"));
    std::fs::write(dir.join("passive-swing.toml"), passive("1.0")).unwrap();
    std::fs::write(
        dir.join("spec.toml"),
        "scenario = \"passive-swing.toml\"\nmode = \"random\"\nsamples = 6000\nseed = 3\n\
         [[vary]]\nkey = \"initial.q[0]\"\nrange = [-3, 3]\n\
         [[vary]]\nkey = \"initial.q[1]\"\nrange = [-3, 3]\n",
    )
    .unwrap();
    let args = [
        "sweep",
        "spec.toml",
        "--out",
        "rows.csv",
        "--threads",
        "2",
        "--quiet",
    ];
    let mut child = spawn(&dir, &args);
    wait_writing(&mut child, &dir, Duration::from_millis(300));
    let out = interrupt(child, sig);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "SIG{sig}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    assert!(err.contains("--resume"), "says how to go on: {err}");
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    let partial = std::fs::read_to_string(dir.join("rows.csv")).unwrap();
    assert!(
        csv_problems(&partial).is_empty(),
        "{:?}",
        csv_problems(&partial)
    );
    let kept = rows_by_index(&partial);
    assert!(!kept.is_empty(), "the finished rows are kept");
    assert!(kept.len() < 6000, "interrupted before the end");

    let r = elbow_in(&dir, &[&args[..], &["--resume", "--json"]].concat());
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let report: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(
        report["ran"].as_u64(),
        Some(6000 - kept.len() as u64),
        "only the missing points run: {report}"
    );
    let resumed = std::fs::read_to_string(dir.join("rows.csv")).unwrap();
    assert!(
        csv_problems(&resumed).is_empty(),
        "{:?}",
        csv_problems(&resumed)
    );
    let resumed_rows = rows_by_index(&resumed);
    // The rows kept are kept as they were.
    for (i, r) in &kept {
        assert_eq!(resumed_rows.get(i), Some(r), "row {i} changed on resume");
    }
    // And the whole equals an uninterrupted run.
    let r = elbow_in(
        &dir,
        &["sweep", "spec.toml", "--out", "whole.csv", "--quiet"],
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let whole = rows_by_index(&std::fs::read_to_string(dir.join("whole.csv")).unwrap());
    assert_eq!(whole.len(), 6000);
    assert!(
        resumed_rows == whole,
        "resumed rows differ from an uninterrupted run"
    );
    // In index order, as a sweep writes them.
    let order: Vec<u64> = resumed
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(
        order.windows(2).all(|w| w[0] < w[1]),
        "a resumed sweep's rows are in index order"
    );
}

#[test]
fn sigint_mid_sweep_then_resume() {
    interrupted_sweep_resumes("INT");
}

#[test]
fn sigterm_mid_sweep_then_resume() {
    interrupted_sweep_resumes("TERM");
}

/// After `kill -9` (nothing runs then), `--resume` reads the rows the killed sweep had
/// pushed to its temporary (at most about a second's are lost), and the temporary is
/// removed; a simulate folder's leftover temporaries likewise go with the next run
/// (issue 18, item 3).
#[test]
fn after_kill_9_resume_finds_the_rows_and_temporaries_are_cleaned() {
    let dir = fresh_dir("signal-kill9");
    std::fs::write(dir.join("passive-swing.toml"), passive("1.0")).unwrap();
    std::fs::write(
        dir.join("spec.toml"),
        "scenario = \"passive-swing.toml\"\nmode = \"random\"\nsamples = 6000\nseed = 3\n\
         [[vary]]\nkey = \"initial.q[0]\"\nrange = [-3, 3]\n",
    )
    .unwrap();
    let args = ["sweep", "spec.toml", "--out", "rows.csv", "--quiet"];
    let mut child = spawn(&dir, &args);
    // Wait until a flush has put rows into the temporary, then a little more.
    let t0 = std::time::Instant::now();
    loop {
        let size: u64 = temporaries(&dir)
            .iter()
            .filter_map(|p| std::fs::metadata(dir.join(p)).ok())
            .map(|m| m.len())
            .sum();
        if size > 2000 {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended too soon"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no rows were flushed"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    signal(&child, "KILL");
    let _ = child.wait();
    assert!(
        !temporaries(&dir).is_empty(),
        "kill -9 leaves the temporary"
    );
    let r = elbow_in(&dir, &[&args[..], &["--resume", "--json"]].concat());
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let report: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let ran = report["ran"].as_u64().unwrap();
    assert!(ran < 6000, "rows of the killed run are reused: {report}");
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    let whole = rows_by_index(&std::fs::read_to_string(dir.join("rows.csv")).unwrap());
    assert_eq!(whole.len(), 6000);

    // simulate: a killed run's temporaries in the folder go with the next run.
    std::fs::write(dir.join("long.toml"), passive("10000.0")).unwrap();
    let mut child = spawn(
        &dir,
        &["simulate", "long.toml", "--out", "out", "--no-plots"],
    );
    wait_writing(&mut child, &dir.join("out"), Duration::from_millis(300));
    signal(&child, "KILL");
    let _ = child.wait();
    assert!(!temporaries(&dir.join("out")).is_empty());
    let short = elbow_in(
        &dir,
        &[
            "simulate",
            "passive-swing.toml",
            "--out",
            "out",
            "--no-plots",
            "--quiet",
        ],
    );
    assert!(short.status.success());
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
}

/// The sweep's picture is drawn after its last row: a signal then still ends it 130, with
/// every row kept (issue 18, item 12, for sweeps).
#[test]
fn a_signal_while_a_sweep_draws_ends_it_interrupted() {
    let dir = fresh_dir("signal-sweep-drawing");
    std::fs::write(dir.join("passive-swing.toml"), passive("0.2")).unwrap();
    std::fs::write(
        dir.join("spec.toml"),
        "scenario = \"passive-swing.toml\"\nmode = \"grid\"\n\
         [[vary]]\nkey = \"initial.q[0]\"\nvalues = [0.1, 0.2, 0.3]\n",
    )
    .unwrap();
    let out = bin()
        .current_dir(&dir)
        .env("ELBOW_TEST_SIGNAL_AT", "pictures")
        .args(["sweep", "spec.toml", "--out", "rows.csv", "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    let rows = std::fs::read_to_string(dir.join("rows.csv")).unwrap();
    assert_eq!(rows.lines().count(), 4, "every row kept");
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
}

/// The files of the folder `o` are one whole run's: the run of `duration` seconds, with no
/// pictures, no temporaries and no commit journal left.
fn whole_run_without_pictures(o: &Path, duration: f64) -> serde_json::Value {
    assert!(
        folder_problems(o, &BTreeMap::new(), &[]).is_empty(),
        "{:?}",
        folder_problems(o, &BTreeMap::new(), &[])
    );
    assert!(!o.join(".elbow-commit").exists(), "the commit finished");
    assert!(
        !o.join("plots").join("energy.png").exists(),
        "the old run's pictures are gone"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("summary.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(o.join("timeseries.csv")).unwrap();
    assert!(csv_problems(&csv).is_empty(), "{:?}", csv_problems(&csv));
    assert_eq!(
        csv.lines().count() as u64 - 1,
        summary["rows"].as_u64().unwrap()
    );
    let last: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let t_end = summary["final_state"]["t"].as_f64().unwrap();
    assert!(
        (last - t_end).abs() < 1e-9,
        "the CSV and the summary are one run's"
    );
    assert!(t_end <= duration + 1e-9, "{t_end}");
    summary
}

/// A second signal in the middle of the folder's commit finishes the commit, then ends
/// the run with 130 (issue 18, item 3): the seam sends two SIGINTs right after the
/// commit's first rename, when the folder would otherwise be left half replaced. An
/// interrupted run keeps its summary and its rows through a second signal too.
#[test]
fn a_second_signal_finishes_the_commit() {
    let dir = fresh_dir("signal-commit");
    std::fs::write(dir.join("old.toml"), passive("0.1")).unwrap();
    std::fs::write(dir.join("new.toml"), passive("0.3")).unwrap();
    let o = dir.join("out");
    let old = ["simulate", "old.toml", "--out", "out", "--quiet"];
    let out = elbow_in(&dir, &old);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(o.join("plots").join("energy.png").exists());
    let out = bin()
        .current_dir(&dir)
        .env("ELBOW_TEST_SIGNAL_AT", "commit")
        .args([
            "simulate",
            "new.toml",
            "--out",
            "out",
            "--quiet",
            "--no-plots",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    let summary = whole_run_without_pictures(&o, 0.3);
    assert!(
        (summary["final_state"]["t"].as_f64().unwrap() - 0.3).abs() < 1e-9,
        "the new run's"
    );

    // A run stopped by a first signal, then two more at its commit.
    let out = elbow_in(&dir, &old);
    assert!(out.status.success());
    std::fs::write(dir.join("long.toml"), passive("10000.0")).unwrap();
    let mut child = spawn_piped(
        bin()
            .current_dir(&dir)
            .env("ELBOW_TEST_SIGNAL_AT", "commit")
            .args(["simulate", "long.toml", "--out", "out"]),
    );
    wait_writing(&mut child, &o, Duration::from_millis(500));
    let out = interrupt(child, "INT");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    let summary = whole_run_without_pictures(&o, 10000.0);
    assert_eq!(summary["status"], "interrupted", "{summary}");
    assert!(summary["rows"].as_u64().unwrap() > 2, "the rows are kept");

    // Ctrl-C twice, by hand: the second lands while the stopped run writes its files (or
    // after it ended); either way the rows and the summary are kept whole.
    let out = elbow_in(&dir, &old);
    assert!(out.status.success());
    let mut child = spawn(&dir, &["simulate", "long.toml", "--out", "out"]);
    wait_writing(&mut child, &o, Duration::from_millis(500));
    signal(&child, "INT");
    std::thread::sleep(Duration::from_millis(20));
    // The run may have ended already: then there is nothing to signal.
    let _ = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let out = interrupt_wait(child);
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = whole_run_without_pictures(&o, 10000.0);
    assert_eq!(summary["status"], "interrupted", "{summary}");
}

/// Wait (at most a minute) for a child already signalled.
fn interrupt_wait(mut child: Child) -> std::process::Output {
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run did not stop"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.wait_with_output().unwrap()
}
