//! Nothing lost (issue 18, items 1, 4, 5, 6 and 15): an output never replaces an input or a
//! file elbow did not make, cleaning never follows a symlink, a replaced file keeps its
//! permission bits, and long file names work.
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::*;
use std::os::unix::fs::{symlink, MetadataExt, PermissionsExt};
use std::path::Path;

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
