//! Shared by tests/sysid*.rs and benches/sysid.rs: reading DFKI's measured runs from the
//! shared data beside the repository (`../shared/data`, or `../../shared/data` for a
//! worktree; `ELBOW_SHARED_DATA` overrides).
#![allow(dead_code, clippy::unwrap_used, clippy::panic, clippy::expect_used)]

use elbow::sysid::Run;
use std::io::Read;
use std::path::PathBuf;

/// The folder of DFKI's measured runs, if present.
pub fn dfki_dir() -> Option<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut candidates: Vec<PathBuf> = std::env::var_os("ELBOW_SHARED_DATA")
        .map(PathBuf::from)
        .into_iter()
        .collect();
    candidates.push(root.join("../shared/data"));
    candidates.push(root.join("../../shared/data"));
    candidates
        .into_iter()
        .map(|c| c.join("dfki-acrobot-c1"))
        .find(|c| c.is_dir())
}

/// Parse a DFKI `trajectory.csv` (plain text) into a run.
pub fn parse_dfki(name: &str, text: &str) -> Run {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |n: &str| header.iter().position(|h| h.trim() == n).expect(n);
    let idx = [
        col("time"),
        col("pos_meas1"),
        col("pos_meas2"),
        col("vel_meas1"),
        col("vel_meas2"),
        col("tau_meas1"),
        col("tau_meas2"),
    ];
    let mut run = Run {
        name: name.to_string(),
        ..Run::default()
    };
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.trim().parse().expect("number"))
            .collect();
        let g = |k: usize| v[idx[k]];
        run.time.push(g(0));
        run.q.push([g(1), g(2)]);
        run.qd.push([g(3), g(4)]);
        run.tau.push([g(5), g(6)]);
    }
    run
}

/// All runs of the folder, sorted by name.
pub fn dfki_runs() -> Option<Vec<Run>> {
    let dir = dfki_dir()?;
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with(".csv.gz"))
        .collect();
    paths.sort();
    Some(
        paths
            .iter()
            .map(|p| {
                let mut text = String::new();
                flate2::read::GzDecoder::new(std::fs::File::open(p).expect("open"))
                    .read_to_string(&mut text)
                    .expect("gunzip");
                parse_dfki(&p.file_name().expect("name").to_string_lossy(), &text)
            })
            .collect(),
    )
}
