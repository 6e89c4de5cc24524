//! Outputs stay byte-identical: every shipped scenario (`scenarios/*.toml`, through `elbow
//! simulate`) and every shipped sweep (`scenarios/sweeps/*.toml`, through `elbow sweep`) must
//! write exactly the files, with exactly the bytes, that the binary from before a change wrote.
//!
//! The oracle is `tests/fixtures/shipped-outputs.sha256`, made by
//! `tests/fixtures/make-shipped-outputs.sh` with that earlier binary and coreutils' `sha256sum`
//! (the full outputs are tens of megabytes; their digests are a few kilobytes). What varies
//! between runs is left out on both sides: summary.json's `run_time_s` and `peak_memory_mb`
//! lines, and a sweep CSV's last column, `run_time_s`.
//!
//! Regenerate the fixture only for an intended change of output, and say so in the commit.
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::*;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const FIXTURE: &str = include_str!("fixtures/shipped-outputs.sha256");

/// The fixture's entries under `prefix/` (a scenario's name, or `sweeps`): relative path ->
/// hex digest.
fn expected(prefix: &str) -> BTreeMap<String, String> {
    FIXTURE
        .lines()
        .filter_map(|line| {
            let (digest, path) = line.split_once("  ").expect("`DIGEST  PATH` lines");
            let rel = path.strip_prefix(prefix)?.strip_prefix('/')?;
            Some((rel.to_string(), digest.to_string()))
        })
        .collect()
}

/// Lines of summary.json without the two that measure the run rather than the arm.
fn without_timings(summary: &[u8]) -> Vec<u8> {
    let text = std::str::from_utf8(summary).expect("summary.json is UTF-8");
    text.split_inclusive('\n')
        .filter(|line| {
            let key = line.trim_start();
            !(key.starts_with("\"run_time_s\":") || key.starts_with("\"peak_memory_mb\":"))
        })
        .collect::<String>()
        .into_bytes()
}

/// A sweep CSV without its last column, `run_time_s` (the script's `sed 's/,[^,]*$//'`).
fn without_run_time_column(csv: &[u8], name: &str) -> Vec<u8> {
    let text = std::str::from_utf8(csv).expect("the sweep CSV is UTF-8");
    let header = text.lines().next().unwrap_or_default();
    assert!(
        header.ends_with(",run_time_s"),
        "{name}: the last column is not run_time_s: {header}"
    );
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let (body, newline) = match line.strip_suffix('\n') {
            Some(body) => (body, "\n"),
            None => (line, ""),
        };
        out.push_str(body.rfind(',').map_or(body, |cut| &body[..cut]));
        out.push_str(newline);
    }
    out.into_bytes()
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Files the fixture lists but the run did not write, files it wrote that the fixture does
/// not list, and files whose bytes differ: one line each, prefixed by `what`.
fn differences(
    what: &str,
    written: &BTreeMap<String, String>,
    want: &BTreeMap<String, String>,
) -> Vec<String> {
    let mut out = Vec::new();
    for (path, digest) in want {
        match written.get(path) {
            None => out.push(format!("{what}/{path}: not written")),
            Some(got) if got != digest => out.push(format!(
                "{what}/{path}: differs (sha256 {got}, want {digest})"
            )),
            Some(_) => {}
        }
    }
    for path in written.keys().filter(|p| !want.contains_key(*p)) {
        out.push(format!("{what}/{path}: written but not in the fixture"));
    }
    out
}

/// The shipped TOML files directly in `dir`, by name without `.toml`.
fn shipped_tomls(dir: &Path) -> Vec<(String, PathBuf)> {
    let mut found: Vec<(String, PathBuf)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "toml"))
        .map(|p| (p.file_stem().unwrap().to_string_lossy().into_owned(), p))
        .collect();
    found.sort();
    found
}

/// Runs `elbow simulate` on one shipped scenario into a fresh folder; its differences from
/// the fixture.
fn simulate_differences(name: &str, scenario: &Path) -> Vec<String> {
    let dir = fresh_dir(&format!("shipped-{name}"));
    let run = elbow_in(&dir, &["simulate", s(scenario), "--out", "out", "--quiet"]);
    assert!(
        run.status.success(),
        "elbow simulate {}: {:?}\n{}",
        scenario.display(),
        run.status,
        String::from_utf8_lossy(&run.stderr)
    );
    let written = snapshot(&dir.join("out"))
        .into_iter()
        .map(|(path, bytes)| {
            let path = path.to_string_lossy().into_owned();
            let bytes = if path == "summary.json" {
                without_timings(&bytes)
            } else {
                bytes
            };
            (path, sha256_hex(&bytes))
        })
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    differences(name, &written, &expected(name))
}

#[test]
fn every_shipped_scenario_writes_the_bytes_it_wrote_before() {
    let scenarios = shipped_tomls(&scenarios_dir());
    assert!(!scenarios.is_empty(), "no scenarios/*.toml found");
    // Two at a time: the machine is shared, and one run keeps one core busy.
    let mut problems = Vec::new();
    for pair in scenarios.chunks(2) {
        std::thread::scope(|scope| {
            let runs: Vec<_> = pair
                .iter()
                .map(|(name, path)| scope.spawn(move || simulate_differences(name, path)))
                .collect();
            for run in runs {
                problems.extend(run.join().expect("a scenario's check panicked"));
            }
        });
    }
    // A fixture entry for a scenario that is no longer shipped is stale.
    for line in FIXTURE.lines() {
        let path = line.split_once("  ").map_or(line, |(_, p)| p);
        let top = path.split('/').next().unwrap_or_default();
        if top != "sweeps" && !scenarios.iter().any(|(name, _)| name == top) {
            problems.push(format!(
                "{path}: in the fixture, but scenarios/{top}.toml is not shipped"
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "outputs differ from tests/fixtures/shipped-outputs.sha256 (made by \
         make-shipped-outputs.sh with the binary from before the change):\n{}",
        problems.join("\n")
    );
}

#[test]
fn every_shipped_sweep_writes_the_bytes_it_wrote_before() {
    let sweeps = shipped_tomls(&scenarios_dir().join("sweeps"));
    assert!(!sweeps.is_empty(), "no scenarios/sweeps/*.toml found");
    let dir = fresh_dir("shipped-sweeps");
    for (name, spec) in &sweeps {
        let out = format!("{name}.csv");
        let run = elbow_in(&dir, &["sweep", s(spec), "--out", &out, "--quiet"]);
        assert!(
            run.status.success(),
            "elbow sweep {}: {:?}\n{}",
            spec.display(),
            run.status,
            String::from_utf8_lossy(&run.stderr)
        );
    }
    let written = snapshot(&dir)
        .into_iter()
        .map(|(path, bytes)| {
            let path = path.to_string_lossy().into_owned();
            let bytes = if path.ends_with(".csv") {
                without_run_time_column(&bytes, &path)
            } else {
                bytes
            };
            (path, sha256_hex(&bytes))
        })
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    let problems = differences("sweeps", &written, &expected("sweeps"));
    assert!(
        problems.is_empty(),
        "sweep outputs differ from tests/fixtures/shipped-outputs.sha256:\n{}",
        problems.join("\n")
    );
}

/// The digest itself, against FIPS 180-2's example "abc", so a mismatch above is the
/// outputs' and not the hashing's.
#[test]
fn sha256_matches_the_standard_example() {
    assert_eq!(
        sha256_hex(b"abc"),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
}
