//! Sweeps past one machine, end to end: memory flat in the number of points, Slurm array
//! defaults, merges that refuse gaps, and bounds checked before anything runs.
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::*;
use std::path::Path;
use std::process::Stdio;

/// A one-step scenario, so that the sweep's own cost (planning, rows, output) dominates.
const TINY: &str =
    "duration = 0.01\ndt = 0.01\n[initial]\nq = [0.0, 1.2]\n[controller]\nkind = \"none\"\n";

fn grid_spec(dir: &Path, name: &str, points: u64) {
    std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
    std::fs::write(
        dir.join(name),
        format!(
            "scenario = \"tiny.toml\"\n[[vary]]\nkey = \"initial.q[0]\"\nrange = [-1, 1]\nsteps = {points}\n"
        ),
    )
    .unwrap();
}

/// Peak RSS (MB) of `elbow sweep SPEC --out OUT EXTRA...`, and its output's row count.
fn sweep_peak(dir: &Path, spec: &str, out: &str, extra: &[&str]) -> (f64, usize) {
    let mut child = bin()
        .args(["sweep", spec, "--out", out, "--quiet", "--threads", "2"])
        .args(extra)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (status, peak) = wait_with_peak_rss(&mut child);
    assert!(status.success(), "{spec}: {status:?}");
    let rows = std::fs::read_to_string(dir.join(out))
        .unwrap()
        .lines()
        .count()
        - 1;
    (peak.expect("Linux reports VmHWM in /proc"), rows)
}

#[test]
fn sweep_memory_is_flat_in_the_number_of_points() {
    if !Path::new("/proc/self/status").exists() {
        eprintln!("skipped: no /proc to read peak memory from");
        return;
    }
    let dir = fresh_dir("sweep-memory");
    grid_spec(&dir, "small.toml", 1_000);
    grid_spec(&dir, "large.toml", 100_000);
    let (small, n_small) = sweep_peak(&dir, "small.toml", "small.csv", &[]);
    let (large, n_large) = sweep_peak(&dir, "large.toml", "large.csv", &[]);
    // Resuming a finished 1e5-row file keeps where its rows are, not the rows.
    let (resumed, n_resumed) = sweep_peak(&dir, "large.toml", "large.csv", &["--resume"]);
    assert_eq!(n_resumed, 100_000);
    assert!(
        resumed < 1.5 * small + 8.0,
        "--resume holds the earlier rows: {resumed:.1} MB for 1e5 rows"
    );
    assert_eq!((n_small, n_large), (1_000, 100_000));
    eprintln!(
        "peak RSS: {small:.1} MB for 1e3 points, {large:.1} MB for 1e5, {resumed:.1} MB resuming 1e5"
    );
    assert!(large < 100.0, "1e5 points took {large:.1} MB");
    // 100 times the points, well under twice the memory (a row kept per point would be
    // ~20 MB more here).
    assert!(
        large < 1.5 * small + 4.0,
        "memory grows with the points: {small:.1} MB for 1e3, {large:.1} MB for 1e5"
    );
}

#[test]
fn slurm_array_variables_pick_the_shard() {
    let dir = fresh_dir("sweep-slurm");
    grid_spec(&dir, "spec.toml", 10);
    let run = |vars: &[(&str, &str)], out: &str| {
        let mut c = bin();
        c.args(["sweep", "spec.toml", "--out", out, "--quiet"])
            .current_dir(&dir);
        for k in [
            "SLURM_ARRAY_TASK_ID",
            "SLURM_ARRAY_TASK_MIN",
            "SLURM_ARRAY_TASK_MAX",
            "SLURM_ARRAY_TASK_COUNT",
            "SLURM_ARRAY_TASK_STEP",
        ] {
            c.env_remove(k);
        }
        c.envs(vars.iter().copied());
        c.output().unwrap()
    };
    let indices = |out: &str| -> Vec<u64> {
        std::fs::read_to_string(dir.join(out))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect()
    };
    // Tasks 1..=3 of an array (MIN/MAX), task 2 is shard 2/3: indices 1, 4, 7.
    let r = run(
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ],
        "a.csv",
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(indices("a.csv"), [1, 4, 7]);
    // COUNT with ids from 0.
    let r = run(
        &[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ],
        "b.csv",
    );
    assert!(r.status.success());
    assert_eq!(indices("b.csv"), [0, 4, 8]);
    // A task outside the array, or junk, is an error naming the variable.
    let r = run(
        &[
            ("SLURM_ARRAY_TASK_ID", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ],
        "c.csv",
    );
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("SLURM_ARRAY_TASK_ID"));
    let r = run(&[("SLURM_ARRAY_TASK_ID", "-1")], "c.csv");
    assert_eq!(r.status.code(), Some(2));
    assert!(!dir.join("c.csv").exists());
    // `--array=1-7:2`: tasks 1, 3, 5, 7 (Slurm sets MIN=1, MAX=7, STEP=2, COUNT=4) are the
    // shards 1/4 ..= 4/4, and together they run every point exactly once. With or without
    // COUNT (older Slurm sets only MIN/MAX/STEP).
    for with_count in [true, false] {
        let mut all = Vec::new();
        for id in ["1", "3", "5", "7"] {
            let out = format!("step-{id}-{with_count}.csv");
            let mut vars = vec![
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "7"),
                ("SLURM_ARRAY_TASK_STEP", "2"),
            ];
            if with_count {
                vars.push(("SLURM_ARRAY_TASK_COUNT", "4"));
            }
            let r = run(&vars, &out);
            assert!(
                r.status.success(),
                "task {id}: {}",
                String::from_utf8_lossy(&r.stderr)
            );
            all.extend(indices(&out));
        }
        all.sort_unstable();
        assert_eq!(
            all,
            (0..10).collect::<Vec<u64>>(),
            "count given: {with_count}"
        );
    }
    assert_eq!(indices("step-3-true.csv"), [1, 5, 9], "task 3 is shard 2/4");
    // An id off the step, and a zero step, are refused.
    for (id, step) in [("4", "2"), ("1", "0")] {
        let r = run(
            &[
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "7"),
                ("SLURM_ARRAY_TASK_STEP", step),
            ],
            "d.csv",
        );
        assert_eq!(r.status.code(), Some(2), "id {id} step {step}");
        assert!(String::from_utf8_lossy(&r.stderr).contains("SLURM_ARRAY_TASK_"));
        assert!(!dir.join("d.csv").exists());
    }
}

#[test]
fn merge_refuses_gaps_unless_allowed() {
    let dir = fresh_dir("sweep-gaps");
    grid_spec(&dir, "spec.toml", 9);
    for k in 1..=3 {
        let r = elbow_in(
            &dir,
            &[
                "sweep",
                "spec.toml",
                "--out",
                &format!("p{k}.csv"),
                "--shard",
                &format!("{k}/3"),
                "--quiet",
            ],
        );
        assert!(r.status.success());
    }
    let r = elbow_in(
        &dir,
        &["sweep", "merge", "p1.csv", "p3.csv", "--out", "m.csv"],
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--allow-gaps") && err.contains("missing point is 1"),
        "{err}"
    );
    assert!(!dir.join("m.csv").exists());
    let r = elbow_in(
        &dir,
        &[
            "sweep",
            "merge",
            "p1.csv",
            "p3.csv",
            "--out",
            "m.csv",
            "--allow-gaps",
        ],
    );
    assert!(r.status.success());
    assert_eq!(
        std::fs::read_to_string(dir.join("m.csv"))
            .unwrap()
            .lines()
            .count(),
        7
    );
    // A cut shard (its last row half written) is refused, naming the line.
    let p2 = std::fs::read_to_string(dir.join("p2.csv")).unwrap();
    let cut = &p2[..p2.trim_end().len() - 30];
    std::fs::write(dir.join("cut.csv"), cut).unwrap();
    let r = elbow_in(
        &dir,
        &[
            "sweep", "merge", "p1.csv", "cut.csv", "p3.csv", "--out", "m2.csv",
        ],
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cut.csv:4:1") && err.contains("--resume"),
        "{err}"
    );
    assert!(!dir.join("m2.csv").exists());
    // An empty input is an error.
    std::fs::write(dir.join("empty.csv"), "").unwrap();
    let r = elbow_in(&dir, &["sweep", "merge", "empty.csv", "--out", "e.csv"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(!dir.join("e.csv").exists());
}

#[test]
fn sweep_bounds_are_checked_before_anything_runs() {
    let dir = fresh_dir("sweep-bounds");
    grid_spec(&dir, "spec.toml", 4);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let too_many = (4 * cores + 1).to_string();
    for (args, needle) in [
        (vec!["--threads", "-1"], "must be >= 1"),
        (vec!["--threads", "0"], "must be >= 1"),
        (vec!["--threads", too_many.as_str()], "at most 4 x"),
        (vec!["--shard", "0/3"], "K/N"),
        (vec!["--max-output-gb", "-1"], "must be > 0"),
    ] {
        let mut a = vec!["sweep", "spec.toml", "--out", "o.csv"];
        a.extend(args.iter().copied());
        let r = elbow_in(&dir, &a);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.contains(needle), "{a:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1);
    }
    // A grid past the point limit, and a CSV past the size limit, without running.
    std::fs::write(
        dir.join("huge.toml"),
        "scenario = \"tiny.toml\"\n[[vary]]\nkey = \"initial.q[0]\"\nrange = [-1, 1]\nsteps = 4294967296\n",
    )
    .unwrap();
    let r = elbow_in(&dir, &["sweep", "huge.toml", "--out", "o.csv"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("steps = 4294967296"));
    grid_spec(&dir, "big.toml", 1_000_000);
    let r = elbow_in(
        &dir,
        &[
            "sweep",
            "big.toml",
            "--out",
            "o.csv",
            "--max-output-gb",
            "0.01",
        ],
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("--max-output-gb"), "{err}");
    assert!(!dir.join("o.csv").exists());
    // The same key twice.
    std::fs::write(
        dir.join("twice.toml"),
        "scenario = \"tiny.toml\"\n[[vary]]\nkey = \"initial.q[0]\"\nvalues = [1]\n[[vary]]\nkey = \"initial.q[0]\"\nvalues = [2]\n",
    )
    .unwrap();
    let r = elbow_in(&dir, &["sweep", "twice.toml", "--out", "o.csv"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr)
        .contains("twice.toml:6:7: key = \"initial.q[0]\" is varied twice"));
}

#[test]
fn resume_runs_again_the_rows_that_are_not_whole() {
    let dir = fresh_dir("sweep-resume-cut");
    grid_spec(&dir, "spec.toml", 10);
    let run = |extra: &[&str]| {
        let mut a = vec!["sweep", "spec.toml", "--out", "r.csv", "--quiet", "--json"];
        a.extend(extra);
        let r = elbow_in(&dir, &a);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        serde_json::from_slice::<serde_json::Value>(&r.stdout).unwrap()
    };
    let strip = |t: &str| -> Vec<String> {
        t.lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect()
    };
    run(&[]);
    let whole = std::fs::read_to_string(dir.join("r.csv")).unwrap();
    let lines: Vec<&str> = whole.lines().collect();
    // The last row cut in half (a job killed mid-write), and row 3 with a value that is
    // not point 3's.
    let mut damaged: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    let last = damaged.len() - 1;
    let half = damaged[last].len() / 2;
    damaged[last].truncate(half);
    let cells: Vec<&str> = lines[4].split(',').collect();
    damaged[4] = format!("{},42,{}", cells[0], cells[2..].join(","));
    std::fs::write(dir.join("r.csv"), damaged.join("\n")).unwrap();
    let report = run(&["--resume"]);
    assert_eq!(report["ran"], 2, "{report}");
    let resumed = std::fs::read_to_string(dir.join("r.csv")).unwrap();
    assert!(
        csv_problems(&resumed).is_empty(),
        "{:?}",
        csv_problems(&resumed)
    );
    assert_eq!(strip(&resumed), strip(&whole));
}

/// A point whose values are invalid gets an `invalid` row whichever point it is, the first
/// included (a random sweep must not fail or run depending on where its seed puts point 0);
/// a key that applies to no point (misspelt) still refuses the whole spec before it runs.
#[test]
fn an_invalid_first_point_is_a_row_and_a_wrong_key_refuses_the_spec() {
    let dir = fresh_dir("sweep-invalid-first");
    std::fs::write(
        dir.join("spring.toml"),
        "duration = 0.01\ndt = 0.01\n[initial]\nq = [0.3, 1.2]\n[controller]\nkind = \"stiffness\"\nstiffness = 100.0\ndamping = 5.0\nx0 = [1.0, 1.0]\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("spec.toml"),
        "scenario = \"spring.toml\"\n[[vary]]\nkey = \"controller.stiffness\"\nvalues = [-5.0, 50.0, -1.0, 80.0]\n",
    )
    .unwrap();
    let r = elbow_in(&dir, &["sweep", "spec.toml", "--out", "o.csv", "--quiet"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv = std::fs::read_to_string(dir.join("o.csv")).unwrap();
    let status: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap())
        .collect();
    assert_eq!(
        status,
        ["invalid", "completed", "invalid", "completed"],
        "{csv}"
    );
    std::fs::write(
        dir.join("typo.toml"),
        "scenario = \"spring.toml\"\n[[vary]]\nkey = \"controller.stifness\"\nvalues = [50.0, 80.0]\n",
    )
    .unwrap();
    let r = elbow_in(&dir, &["sweep", "typo.toml", "--out", "t.csv", "--quiet"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("stifness"), "{err}");
    assert!(!dir.join("t.csv").exists());
}
