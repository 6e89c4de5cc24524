//! A sweep's rows belong to one study (issue 18, items 7, 8 and 11): `--resume` refuses to
//! add rows of a changed study to a file, and `sweep merge` refuses shards of another
//! study, a missing or unfinished shard, a cut file, a bad status and non-numbers, and
//! takes shards of any size.
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::*;
use std::path::Path;

fn ok(dir: &Path, args: &[&str]) {
    let out = elbow_in(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn refused(dir: &Path, args: &[&str], says: &str) {
    let out = elbow_in(dir, args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err:?}");
    assert!(err.contains(says), "{args:?}: wanted {says:?} in {err}");
}

fn swing(duration: &str) -> String {
    shipped("passive-swing.toml").replace("duration = 10.0", &format!("duration = {duration}"))
}

fn spec(scenario: &str, duration: &str) -> String {
    format!(
        "scenario = \"{scenario}\"\nmode = \"grid\"\nduration = {duration}\n\
         [[vary]]\nkey = \"initial.q[0]\"\nvalues = [0.1, 0.2, 0.3]\n"
    )
}

#[test]
fn resume_refuses_rows_of_a_changed_study() {
    let dir = fresh_dir("study-resume");
    std::fs::write(dir.join("swing.toml"), swing("1.0")).unwrap();
    std::fs::write(dir.join("spec.toml"), spec("swing.toml", "0.2")).unwrap();
    let run = ["sweep", "spec.toml", "--out", "rows.csv", "--quiet"];
    let resume = [&run[..], &["--resume"]].concat();
    ok(&dir, &run);
    let rows = std::fs::read(dir.join("rows.csv")).unwrap();
    // The same study resumes (nothing left to run).
    ok(&dir, &resume);
    // The spec's duration changed.
    std::fs::write(dir.join("spec.toml"), spec("swing.toml", "0.3")).unwrap();
    refused(&dir, &resume, "another study");
    std::fs::write(dir.join("spec.toml"), spec("swing.toml", "0.2")).unwrap();
    // The scenario file's integrator changed.
    let other = swing("1.0").replace(
        "integrator = \"rk4\"",
        "integrator = \"semi_implicit_euler\"",
    );
    assert_ne!(other, swing("1.0"), "the scenario names its integrator");
    std::fs::write(dir.join("swing.toml"), other).unwrap();
    refused(&dir, &resume, "another study");
    std::fs::write(dir.join("swing.toml"), swing("1.0")).unwrap();
    // Another arm on the command line.
    refused(
        &dir,
        &[&resume[..], &["--arm", "spong"]].concat(),
        "another study",
    );
    assert_eq!(
        std::fs::read(dir.join("rows.csv")).unwrap(),
        rows,
        "nothing was changed"
    );
    ok(&dir, &resume);
}

/// Three shards of `spec.toml` in `dir` (`p1.csv` … `p3.csv`), and `other.toml`, another
/// study with the same header.
fn three_shards(dir: &Path) {
    std::fs::write(dir.join("swing.toml"), swing("1.0")).unwrap();
    std::fs::write(dir.join("spec.toml"), spec("swing.toml", "0.2")).unwrap();
    std::fs::write(dir.join("other.toml"), spec("swing.toml", "0.3")).unwrap();
    for k in 1..=3 {
        let (out, shard) = (format!("p{k}.csv"), format!("{k}/3"));
        ok(
            dir,
            &[
                "sweep",
                "spec.toml",
                "--out",
                &out,
                "--shard",
                &shard,
                "--quiet",
            ],
        );
        let (out, shard) = (format!("o{k}.csv"), format!("{k}/3"));
        ok(
            dir,
            &[
                "sweep",
                "other.toml",
                "--out",
                &out,
                "--shard",
                &shard,
                "--quiet",
            ],
        );
    }
}

/// `p{k}.csv` rewritten by `edit` (with its study record copied) as `name`.
fn edited(dir: &Path, k: u32, name: &str, edit: impl Fn(&str) -> String) {
    let text = std::fs::read_to_string(dir.join(format!("p{k}.csv"))).unwrap();
    std::fs::write(dir.join(name), edit(&text)).unwrap();
    std::fs::copy(
        dir.join(format!("p{k}.csv.study.json")),
        dir.join(format!("{name}.study.json")),
    )
    .unwrap();
}

#[test]
fn merge_refuses_what_the_indices_cannot_show() {
    let dir = fresh_dir("study-merge");
    three_shards(&dir);
    let merge = |files: &[&str]| {
        let mut a = vec!["sweep", "merge"];
        a.extend(files);
        a.extend(["--out", "m.csv"]);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let run = |files: &[&str], says: &str| {
        let args = merge(files);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&dir, &args, says);
        assert!(!dir.join("m.csv").exists());
    };
    // The last shard missing: no gap in the indices shows it.
    run(&["p1.csv", "p2.csv"], "shard 3/3 is missing");
    // A shard of another study with the same header.
    run(&["p1.csv", "o2.csv", "p3.csv"], "different studies");
    // A cut last line.
    edited(&dir, 3, "cut.csv", |t| t[..t.len() - 5].to_string());
    run(&["p1.csv", "p2.csv", "cut.csv"], "cut");
    // A status elbow does not write, a word and a NaN where numbers go.
    edited(&dir, 2, "status.csv", |t| {
        t.replacen(",completed,", ",finished,", 1)
    });
    run(&["p1.csv", "status.csv", "p3.csv"], "status");
    for (name, bad) in [("word.csv", "abc"), ("nan.csv", "NaN")] {
        edited(&dir, 2, name, |t| {
            let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
            let mut cells: Vec<String> = lines[1].split(',').map(str::to_string).collect();
            let n = cells.len();
            cells[n - 3] = bad.into();
            lines[1] = cells.join(",");
            lines.join("\n") + "\n"
        });
        run(&["p1.csv", name, "p3.csv"], "not a finite number");
    }
    // A row dropped: the record says how many the shard wrote.
    edited(&dir, 2, "short.csv", |t| {
        let lines: Vec<&str> = t.lines().collect();
        lines[..lines.len() - 1].join("\n") + "\n"
    });
    // (Even where gaps are accepted.)
    refused(
        &dir,
        &[
            "sweep",
            "merge",
            "p1.csv",
            "short.csv",
            "p3.csv",
            "--out",
            "m.csv",
            "--allow-gaps",
        ],
        "study record says",
    );
    // No record beside a shard.
    std::fs::copy(dir.join("p2.csv"), dir.join("bare.csv")).unwrap();
    run(&["p1.csv", "bare.csv", "p3.csv"], "no study record");
    // An unfinished shard.
    edited(&dir, 2, "open.csv", str::to_string);
    let record = dir.join("open.csv.study.json");
    let text = std::fs::read_to_string(&record).unwrap();
    std::fs::write(
        &record,
        text.replace("\"complete\":true", "\"complete\":false"),
    )
    .unwrap();
    run(&["p1.csv", "open.csv", "p3.csv"], "unfinished");
    // A record whose shard is not one of 1..=N (edited by hand).
    edited(&dir, 2, "zero.csv", str::to_string);
    let record = dir.join("zero.csv.study.json");
    let text = std::fs::read_to_string(&record).unwrap();
    std::fs::write(&record, text.replace("\"shard\":[2,3]", "\"shard\":[0,3]")).unwrap();
    run(&["p1.csv", "zero.csv", "p3.csv"], "not a study record");
    // The whole study merges.
    ok(
        &dir,
        &[
            "sweep", "merge", "p1.csv", "p2.csv", "p3.csv", "--out", "m.csv",
        ],
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("m.csv"))
            .unwrap()
            .lines()
            .count(),
        4
    );
}

#[test]
fn merge_takes_shards_larger_than_an_input_file() {
    let dir = fresh_dir("study-large");
    std::fs::write(dir.join("swing.toml"), swing("1.0")).unwrap();
    std::fs::write(
        dir.join("spec.toml"),
        "scenario = \"swing.toml\"\nmode = \"random\"\nsamples = 40000\nseed = 1\nduration = 0.002\n\
         [[vary]]\nkey = \"initial.q[0]\"\nrange = [-3, 3]\n\
         [[vary]]\nkey = \"initial.q[1]\"\nrange = [-3, 3]\n",
    )
    .unwrap();
    ok(&dir, &["sweep", "spec.toml", "--out", "big.csv", "--quiet"]);
    let size = std::fs::metadata(dir.join("big.csv")).unwrap().len();
    assert!(size > 8 << 20, "the shard is over 8 MiB: {size}");
    ok(&dir, &["sweep", "merge", "big.csv", "--out", "all.csv"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("all.csv"))
            .unwrap()
            .lines()
            .count(),
        40001
    );
}

/// A shard file `name` of `rows` (header first), with its study record: shard `k`/`n` of
/// `points` points.
fn write_shard(dir: &Path, name: &str, header: &str, rows: &[String], [k, n, points]: [u64; 3]) {
    let mut text = String::with_capacity(rows.len() * 256);
    text.push_str(header);
    text.push('\n');
    for r in rows {
        text.push_str(r);
        text.push('\n');
    }
    std::fs::write(dir.join(name), text).unwrap();
    std::fs::write(
        dir.join(format!("{name}.study.json")),
        format!(
            "{{\"study\":\"0123456789abcdef\",\"shard\":[{k},{n}],\"points\":{points},\"rows\":{},\"complete\":true}}\n",
            rows.len()
        ),
    )
    .unwrap();
}

/// `sweep merge` streams (issue 18, item 11): a 64 MiB study merges with a peak memory far
/// below its size, and the output is byte for byte the rows in index order, from one shard
/// or from three.
#[test]
fn merge_streams_shards_of_any_size_in_flat_memory() {
    let dir = fresh_dir("study-stream");
    std::fs::write(dir.join("swing.toml"), swing("1.0")).unwrap();
    std::fs::write(dir.join("spec.toml"), spec("swing.toml", "0.2")).unwrap();
    ok(
        &dir,
        &["sweep", "spec.toml", "--out", "seed.csv", "--quiet"],
    );
    let seed = std::fs::read_to_string(dir.join("seed.csv")).unwrap();
    let mut lines = seed.lines();
    let header = lines.next().unwrap().to_string();
    let template = lines.next().unwrap().split_once(',').unwrap().1.to_string();
    let points = (64u64 << 20) / (template.len() as u64 + 3) + 1;
    let rows: Vec<String> = (0..points).map(|i| format!("{i},{template}")).collect();
    write_shard(&dir, "one.csv", &header, &rows, [1, 1, points]);
    let size = std::fs::metadata(dir.join("one.csv")).unwrap().len();
    assert!(size >= 64 << 20, "{size}");
    for k in 1..=3u64 {
        let part: Vec<String> = rows
            .iter()
            .skip(k as usize - 1)
            .step_by(3)
            .cloned()
            .collect();
        write_shard(
            &dir,
            &format!("part{k}.csv"),
            &header,
            &part,
            [k, 3, points],
        );
    }
    drop(rows);
    let merge_peak = |files: &[&str], out: &str| -> Option<f64> {
        let mut child = bin()
            .current_dir(&dir)
            .args(["sweep", "merge"])
            .args(files)
            .args(["--out", out])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let (status, peak) = wait_with_peak_rss(&mut child);
        assert!(status.success(), "{files:?}: {status:?}");
        peak
    };
    let peak = merge_peak(&["one.csv"], "all.csv");
    assert!(
        std::fs::read(dir.join("all.csv")).unwrap() == std::fs::read(dir.join("one.csv")).unwrap(),
        "one sorted shard merges to itself, byte for byte"
    );
    let peak3 = merge_peak(&["part3.csv", "part1.csv", "part2.csv"], "all3.csv");
    assert!(
        std::fs::read(dir.join("all3.csv")).unwrap() == std::fs::read(dir.join("one.csv")).unwrap(),
        "three shards merge to the rows in index order, byte for byte"
    );
    if let (Some(peak), Some(peak3)) = (peak, peak3) {
        eprintln!("peak RSS merging 64 MiB: {peak:.1} MB (one shard), {peak3:.1} MB (three)");
        assert!(
            peak < 16.0 && peak3 < 16.0,
            "{peak:.1} MB, {peak3:.1} MB for a 64 MiB study"
        );
    }
    // More shards than files a process may open at once.
    let n = 403u64;
    let mut names = Vec::new();
    let mut expected = format!("{header}\n");
    for i in 0..2 * n {
        expected.push_str(&format!("{i},{template}\n"));
    }
    for k in 1..=n {
        let part = [
            format!("{},{template}", k - 1),
            format!("{},{template}", k - 1 + n),
        ];
        let name = format!("many{k}.csv");
        write_shard(&dir, &name, &header, &part, [k, n, 2 * n]);
        names.push(name);
    }
    let mut args = vec!["sweep", "merge"];
    args.extend(names.iter().rev().map(String::as_str));
    args.extend(["--out", "many.csv"]);
    ok(&dir, &args);
    assert!(std::fs::read_to_string(dir.join("many.csv")).unwrap() == expected);
    // Rows out of index order were edited: refused, naming the line.
    let mut swapped: Vec<String> = seed.lines().map(str::to_string).collect();
    swapped.swap(1, 2);
    let rows: Vec<String> = swapped[1..].to_vec();
    write_shard(&dir, "swapped.csv", &header, &rows, [1, 1, 3]);
    refused(
        &dir,
        &["sweep", "merge", "swapped.csv", "--out", "s.csv"],
        "swapped.csv:3:1: point 0 comes after point 1",
    );
    assert!(!dir.join("s.csv").exists());
}
