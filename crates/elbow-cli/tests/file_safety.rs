//! Nothing lost (issue 18, items 1, 4, 5, 6 and 15): an output never replaces an input or a
//! file elbow did not make, cleaning never follows a symlink, a replaced file keeps its
//! permission bits, and long file names work.
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::*;
use std::collections::BTreeMap;
use std::os::unix::fs::{symlink, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::Output;

fn ok(dir: &Path, args: &[&str]) {
    let out = elbow_in(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Expect exit 2 and one line on standard error; return that line.
fn refused(dir: &Path, args: &[&str]) -> String {
    let out = elbow_in(dir, args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err:?}");
    err
}

fn short_swing() -> String {
    shipped("passive-swing.toml").replace("duration = 10.0", "duration = 0.05")
}

fn sweep_spec(dir: &Path) {
    std::fs::write(dir.join("swing.toml"), short_swing()).unwrap();
    std::fs::write(
        dir.join("spec.toml"),
        "scenario = \"swing.toml\"\nmode = \"grid\"\n[[vary]]\nkey = \"initial.q[0]\"\nvalues = [0.1, 0.2]\n",
    )
    .unwrap();
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = fresh_dir("safety-input");
    sweep_spec(&dir);
    let before = std::fs::read(dir.join("spec.toml")).unwrap();
    let err = refused(&dir, &["sweep", "spec.toml", "--out", "spec.toml"]);
    assert!(err.contains("it is the input"), "{err}");
    // The scenario the spec names is an input too.
    let err = refused(&dir, &["sweep", "spec.toml", "--out", "swing.toml"]);
    assert!(err.contains("it is the input"), "{err}");
    assert_eq!(std::fs::read(dir.join("spec.toml")).unwrap(), before);
    assert_eq!(
        std::fs::read(dir.join("swing.toml")).unwrap(),
        short_swing().as_bytes()
    );
    // An arm file, also through another name for the same file (a hard link).
    std::fs::write(dir.join("a.toml"), shipped("arms/drake-acrobot.toml")).unwrap();
    std::fs::hard_link(dir.join("a.toml"), dir.join("same.toml")).unwrap();
    let arm = std::fs::read(dir.join("a.toml")).unwrap();
    for out in ["a.toml", "same.toml"] {
        let err = refused(&dir, &["export", "urdf", "--arm", "a.toml", "--out", out]);
        assert!(err.contains("it is the input"), "{err}");
    }
    assert_eq!(std::fs::read(dir.join("a.toml")).unwrap(), arm);
    // Another output name is fine.
    ok(
        &dir,
        &["export", "urdf", "--arm", "a.toml", "--out", "a.urdf"],
    );
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
}

#[test]
fn a_sweep_csv_never_becomes_its_own_picture_nor_replaces_a_users_png() {
    let dir = fresh_dir("safety-picture");
    sweep_spec(&dir);
    let err = refused(&dir, &["sweep", "spec.toml", "--out", "res.png", "--quiet"]);
    assert!(err.contains("res.csv"), "{err}");
    assert!(!dir.join("res.png").exists());
    // The user's own r.png stays; the rows are written, and the picture is not drawn.
    std::fs::write(dir.join("r.png"), b"the user's own picture").unwrap();
    ok(&dir, &["sweep", "spec.toml", "--out", "r.csv", "--quiet"]);
    assert_eq!(
        std::fs::read(dir.join("r.png")).unwrap(),
        b"the user's own picture"
    );
    assert!(
        std::fs::read_to_string(dir.join("r.csv"))
            .unwrap()
            .lines()
            .count()
            == 3
    );
    // elbow's own picture is redrawn by the next run.
    std::fs::remove_file(dir.join("r.png")).unwrap();
    ok(&dir, &["sweep", "spec.toml", "--out", "r.csv", "--quiet"]);
    let first = std::fs::metadata(dir.join("r.png")).unwrap().ino();
    ok(&dir, &["sweep", "spec.toml", "--out", "r.csv", "--quiet"]);
    let second = std::fs::metadata(dir.join("r.png")).unwrap().ino();
    assert_ne!(first, second, "the sweep's own picture is replaced");
}

#[test]
fn cleaning_never_follows_a_symlink() {
    let dir = fresh_dir("safety-links");
    std::fs::write(dir.join("swing.toml"), short_swing()).unwrap();
    ok(&dir, &["simulate", "swing.toml", "--out", "out", "--quiet"]);
    assert!(dir.join("out/plots/energy.png").is_file());
    // The user swaps out/plots for a link to a folder of their own, with an energy.png.
    let mine = dir.join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("energy.png"), b"mine").unwrap();
    std::fs::remove_dir_all(dir.join("out/plots")).unwrap();
    symlink(&mine, dir.join("out/plots")).unwrap();
    ok(
        &dir,
        &[
            "simulate",
            "swing.toml",
            "--out",
            "out",
            "--quiet",
            "--no-plots",
        ],
    );
    assert_eq!(std::fs::read(mine.join("energy.png")).unwrap(), b"mine");
    // A manifest that is a link is neither trusted nor written through.
    let target = dir.join("precious.txt");
    std::fs::write(&target, b"keep me").unwrap();
    std::fs::remove_file(dir.join("out/.elbow-manifest")).unwrap();
    symlink(&target, dir.join("out/.elbow-manifest")).unwrap();
    ok(
        &dir,
        &[
            "simulate",
            "swing.toml",
            "--out",
            "out",
            "--quiet",
            "--no-plots",
        ],
    );
    assert_eq!(std::fs::read(&target).unwrap(), b"keep me");
    let m = std::fs::symlink_metadata(dir.join("out/.elbow-manifest")).unwrap();
    assert!(m.is_file(), "the manifest is a regular file again");
}

#[test]
fn a_replaced_file_keeps_its_permission_bits_and_hard_links_keep_the_old_text() {
    let dir = fresh_dir("safety-modes");
    for (name, mode) in [("private.urdf", 0o600), ("frozen.urdf", 0o444)] {
        std::fs::write(dir.join(name), b"old").unwrap();
        std::fs::set_permissions(dir.join(name), PermissionsExt::from_mode(mode)).unwrap();
        ok(&dir, &["export", "urdf", "--out", name]);
        let m = std::fs::metadata(dir.join(name)).unwrap();
        assert_eq!(m.mode() & 0o7777, mode, "{name}");
        assert!(std::fs::read_to_string(dir.join(name))
            .unwrap()
            .contains("<robot"));
    }
    // Replacing is a rename: the other name of a hard-linked file keeps the old contents.
    std::fs::write(dir.join("a.urdf"), b"old").unwrap();
    std::fs::hard_link(dir.join("a.urdf"), dir.join("b.urdf")).unwrap();
    ok(&dir, &["export", "urdf", "--out", "a.urdf"]);
    assert_eq!(std::fs::read(dir.join("b.urdf")).unwrap(), b"old");
    assert!(std::fs::read_to_string(dir.join("a.urdf"))
        .unwrap()
        .contains("<robot"));
}

#[test]
fn file_names_up_to_the_limit_are_written() {
    let dir = fresh_dir("safety-names");
    for len in [241, 250, 255] {
        let name = format!("{}.urdf", "n".repeat(len - 5));
        assert_eq!(name.len(), len);
        ok(&dir, &["export", "urdf", "--out", &name]);
        assert!(dir.join(&name).is_file(), "{len}");
    }
    // A sweep takes a lock beside its CSV: a long CSV name works too.
    sweep_spec(&dir);
    let csv = format!("{}.csv", "s".repeat(246));
    ok(&dir, &["sweep", "spec.toml", "--out", &csv, "--quiet"]);
    assert!(dir.join(&csv).is_file());
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
}

/// An output folder's files with their bytes, its lock aside, and `summary.json` without
/// what changes from run to run (the wall time, the memory).
fn folder_set(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut set = snapshot(dir);
    set.remove(Path::new(".elbow.lock"));
    if let Some(bytes) = set.get_mut(Path::new("summary.json")) {
        let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("run_time_s");
        o.remove("peak_memory_mb");
        *bytes = serde_json::to_vec(&v).unwrap();
    }
    set
}

/// Put the folder back as `set` had it.
fn restore(dir: &Path, set: &BTreeMap<PathBuf, Vec<u8>>) {
    std::fs::remove_dir_all(dir).unwrap();
    for (rel, bytes) in set {
        let p = dir.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
}

/// Which set the folder holds: `Some(false)` the old, `Some(true)` the new, `None` a mix.
fn which_set(
    dir: &Path,
    old: &BTreeMap<PathBuf, Vec<u8>>,
    new: &BTreeMap<PathBuf, Vec<u8>>,
) -> Option<bool> {
    let now = folder_set(dir);
    (now == *old || now == *new).then_some(now == *new)
}

/// A run into `dir/out` whose commit the fault injector stops (`fault`), from the folder as
/// `old` had it.
fn faulted_run(dir: &Path, old: &BTreeMap<PathBuf, Vec<u8>>, run: &[&str], fault: &str) -> Output {
    restore(&dir.join("out"), old);
    bin()
        .current_dir(dir)
        .env("ELBOW_TEST_COMMIT_FAULT", fault)
        .args(run)
        .output()
        .unwrap()
}

/// The next run's recovery alone (it stops right after its claim of the folder); then the
/// folder must hold one whole set, no temporary and no journal. Returns whether it is the
/// new one.
fn recovered_set(
    dir: &Path,
    sets: [&BTreeMap<PathBuf, Vec<u8>>; 2],
    run: &[&str],
    what: &str,
) -> bool {
    let out = dir.join("out");
    let r = bin()
        .current_dir(dir)
        .env("ELBOW_TEST_COMMIT_FAULT", "claim")
        .args(run)
        .output()
        .unwrap();
    assert_eq!(
        r.status.code(),
        Some(99),
        "{what}: the recovery stops after its claim"
    );
    assert!(
        temporaries(&out).is_empty(),
        "{what}: {:?}",
        temporaries(&out)
    );
    assert!(
        !out.join(".elbow-commit").exists(),
        "{what}: the journal is gone"
    );
    which_set(&out, sets[0], sets[1])
        .unwrap_or_else(|| panic!("{what}: a mix after recovery: {:?}", snapshot(&out).keys()))
}

/// From the folder as `old` had it, the run `run` (which makes `new`) killed after each
/// step of its commit, until the commit has no such step: after recovery the old set until
/// the commit point, the new one from there on. Returns the number of steps and the
/// commit point.
fn killed_at_every_step(
    dir: &Path,
    old: &BTreeMap<PathBuf, Vec<u8>>,
    new: &BTreeMap<PathBuf, Vec<u8>>,
    run: &[&str],
) -> (usize, usize) {
    let mut first_new = None;
    for k in 1.. {
        let r = faulted_run(dir, old, run, &k.to_string());
        if r.status.code() != Some(99) {
            assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
            assert_eq!(which_set(&dir.join("out"), old, new), Some(true));
            let commit_point = first_new.expect("a commit killed late completes");
            eprintln!("{} steps, the commit point at step {commit_point}", k - 1);
            return (k - 1, commit_point);
        }
        let is_new = recovered_set(dir, [old, new], run, &format!("killed after step {k}"));
        match first_new {
            None if is_new => first_new = Some(k),
            Some(_) => assert!(is_new, "killed after step {k}: back to the old set"),
            None => {}
        }
    }
    unreachable!()
}

/// The out folder is replaced as a set (issue 18, item 2): the fault injector stops the
/// commit after each of its steps, as a kill would (nothing cleaned up) and as a full disk
/// would (the step fails). After the next run's recovery the folder holds exactly the old
/// set or exactly the new one (after a full disk at once), the old set until the commit
/// point and the new one from there on; never a mix, never a temporary, the user's own file
/// kept. Both ways: a set with pictures replaced by one without, and back.
#[test]
fn the_out_folder_is_replaced_as_a_set_whatever_step_the_commit_stops_at() {
    let dir = fresh_dir("safety-commit");
    let out = dir.join("out");
    std::fs::write(dir.join("old.toml"), short_swing()).unwrap();
    let longer = short_swing().replace("duration = 0.05", "duration = 0.07");
    std::fs::write(dir.join("new.toml"), longer).unwrap();
    let with_pictures = ["simulate", "old.toml", "--out", "out", "--quiet"];
    ok(&dir, &with_pictures);
    std::fs::write(out.join("notes.txt"), b"the user's own").unwrap();
    let old = folder_set(&out);
    let new_run = [
        "simulate",
        "new.toml",
        "--out",
        "out",
        "--quiet",
        "--no-plots",
    ];
    ok(&dir, &new_run);
    let new = folder_set(&out);
    assert!(old.keys().any(|p| p.starts_with("plots")));
    assert!(!new.keys().any(|p| p.starts_with("plots")));
    assert!(new.contains_key(Path::new("notes.txt")));
    assert_ne!(
        old.get(Path::new("summary.json")),
        new.get(Path::new("summary.json"))
    );
    let (steps, commit_point) = killed_at_every_step(&dir, &old, &new, &new_run);
    assert!(steps >= 10, "the commit has its steps: {steps}");
    // A full disk at step k: the run itself leaves one whole set.
    for k in 1..=steps {
        let r = faulted_run(&dir, &old, &new_run, &format!("{k}:enospc"));
        let err = String::from_utf8_lossy(&r.stderr);
        let now = which_set(&out, &old, &new);
        assert!(now.is_some(), "no space at step {k}: a mix: {err}");
        assert!(
            temporaries(&out).is_empty(),
            "no space at step {k}: {:?}",
            temporaries(&out)
        );
        if now == Some(false) {
            assert!(k < commit_point, "step {k}: {err}");
            assert!(err.contains("No space left"), "step {k}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
        } else {
            assert!(k >= commit_point && r.status.success(), "step {k}: {err}");
        }
        let what = format!("no space at step {k}");
        assert_eq!(
            recovered_set(&dir, [&old, &new], &new_run, &what),
            now == Some(true)
        );
    }
    // And back: the set without pictures replaced by one with them (renames into plots/).
    killed_at_every_step(&dir, &new, &old, &with_pictures);
}

/// A `.elbow-commit` that elbow did not write (not such a record, a record that renames
/// anything but elbow's temporaries, a symlink) is neither acted on nor removed: the run
/// stops with one line saying to move it away, and changes nothing.
#[test]
fn a_commit_journal_elbow_did_not_write_is_left_alone() {
    let dir = fresh_dir("safety-journal");
    std::fs::write(dir.join("swing.toml"), short_swing()).unwrap();
    let run = [
        "simulate",
        "swing.toml",
        "--out",
        "out",
        "--quiet",
        "--no-plots",
    ];
    ok(&dir, &run);
    let out = dir.join("out");
    std::fs::write(dir.join("precious.txt"), b"keep me").unwrap();
    let journal = out.join(".elbow-commit");
    let foreign = r#"{"format":"elbow-commit 1","renames":[["../precious.txt","timeseries.csv"]],"remove":[]}"#;
    for text in ["my notes", foreign, ""] {
        if text.is_empty() {
            std::fs::remove_file(&journal).unwrap();
            symlink(dir.join("precious.txt"), &journal).unwrap();
        } else {
            std::fs::write(&journal, text).unwrap();
        }
        let before = snapshot(&dir);
        let r = elbow_in(&dir, &run);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{text:?}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
        assert!(
            err.contains(".elbow-commit") && err.contains("move it away"),
            "{err}"
        );
        let mut after = snapshot(&dir);
        after.remove(Path::new("out/.elbow.lock"));
        let mut before = before;
        before.remove(Path::new("out/.elbow.lock"));
        assert!(after == before, "{text:?}: the folder changed");
    }
}
