//! How outputs are written, end to end: through symlinks, into FIFOs and devices, never over
//! a directory, on a full disk, to a full or closed standard output, and never by two runs
//! at once into one folder or file.
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::*;
use std::io::Read;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn ok(dir: &Path, args: &[&str]) -> String {
    let out = elbow_in(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Run, expect exit `code` and one line on stderr; return that line.
fn fails(dir: &Path, args: &[&str], code: i32) -> String {
    let out = elbow_in(dir, args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err:?}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn passive(duration: &str) -> String {
    shipped("passive-swing.toml").replace("duration = 10.0", &format!("duration = {duration}"))
}

/// `passive-swing.toml` lasting `duration` and `spec.toml` varying its `initial.q[0]` over
/// `values`, in `dir`.
fn swing_sweep(dir: &Path, duration: &str, values: &[f64]) {
    std::fs::write(dir.join("passive-swing.toml"), passive(duration)).unwrap();
    let values: Vec<String> = values.iter().map(|v| format!("{v}")).collect();
    std::fs::write(
        dir.join("spec.toml"),
        format!(
            "scenario = \"passive-swing.toml\"\n[[vary]]\nkey = \"initial.q[0]\"\nvalues = [{}]\n",
            values.join(", ")
        ),
    )
    .unwrap();
}

#[test]
fn a_symlink_is_written_through() {
    let dir = fresh_dir("symlink");
    std::fs::write(dir.join("target.svg"), "old").unwrap();
    std::os::unix::fs::symlink("target.svg", dir.join("link.svg")).unwrap();
    ok(&dir, &["draw", "pose", "0.3", "0.4", "--out", "link.svg"]);
    assert!(is_symlink(&dir.join("link.svg")));
    let t = std::fs::read_to_string(dir.join("target.svg")).unwrap();
    assert!(t.contains("<svg"), "the target holds the picture: {t:.80}");
    // A dangling link: the file it names is created.
    std::os::unix::fs::symlink("made.urdf", dir.join("dangling.urdf")).unwrap();
    ok(&dir, &["export", "urdf", "--out", "dangling.urdf"]);
    assert!(std::fs::read_to_string(dir.join("made.urdf"))
        .unwrap()
        .contains("<robot"));
    // Inside an output folder: a link to a file elsewhere is written through, and stays.
    std::fs::write(dir.join("s.toml"), passive("0.05")).unwrap();
    std::fs::create_dir_all(dir.join("out")).unwrap();
    std::fs::create_dir_all(dir.join("elsewhere")).unwrap();
    std::os::unix::fs::symlink("../elsewhere/summary.json", dir.join("out/summary.json")).unwrap();
    ok(&dir, &["simulate", "s.toml", "--out", "out", "--no-plots"]);
    assert!(is_symlink(&dir.join("out/summary.json")));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("elsewhere/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["status"], "completed");
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
}

/// Read a FIFO to its end on a thread; `finish` unblocks the reader if no writer came.
struct FifoReader {
    path: PathBuf,
    handle: Option<std::thread::JoinHandle<Vec<u8>>>,
}

impl FifoReader {
    fn new(path: &Path) -> FifoReader {
        let st = Command::new("mkfifo")
            .arg(path)
            .status()
            .expect("mkfifo runs");
        assert!(st.success(), "mkfifo {}", path.display());
        let p = path.to_path_buf();
        let handle = std::thread::spawn(move || {
            let mut b = Vec::new();
            let mut f = std::fs::File::open(&p).unwrap();
            f.read_to_end(&mut b).unwrap();
            b
        });
        FifoReader {
            path: path.to_path_buf(),
            handle: Some(handle),
        }
    }
    fn finish(mut self) -> Vec<u8> {
        let h = self.handle.take().unwrap();
        std::thread::sleep(Duration::from_millis(50));
        if !h.is_finished() {
            // No writer opened it (or it is still open): open and close it once.
            drop(std::fs::OpenOptions::new().write(true).open(&self.path));
        }
        h.join().unwrap()
    }
}

#[test]
fn a_fifo_is_written_in_place() {
    let dir = fresh_dir("fifo");
    let fifo = dir.join("pipe.svg");
    let r = FifoReader::new(&fifo);
    ok(&dir, &["draw", "pose", "0.3", "0.4", "--out", "pipe.svg"]);
    let got = r.finish();
    assert!(String::from_utf8_lossy(&got).contains("<svg"));
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    // Through a symlink to a FIFO, and a sweep's rows into one.
    let r = FifoReader::new(&dir.join("rows"));
    std::os::unix::fs::symlink("rows", dir.join("rows.csv")).unwrap();
    swing_sweep(&dir, "0.02", &[0.1, 0.2, 0.3]);
    ok(
        &dir,
        &["sweep", "spec.toml", "--out", "rows.csv", "--quiet"],
    );
    let got = String::from_utf8(r.finish()).unwrap();
    assert_eq!(got.lines().count(), 4, "{got}");
    assert!(csv_problems(&got).is_empty(), "{:?}", csv_problems(&got));
    assert!(is_symlink(&dir.join("rows.csv")));
    assert!(std::fs::metadata(dir.join("rows"))
        .unwrap()
        .file_type()
        .is_fifo());
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
}

#[test]
fn a_null_device_is_written_in_place_never_replaced() {
    let dir = fresh_dir("devnull");
    // A stand-in for /dev/null in the temp dir (the real one is never touched).
    let made = Command::new("mknod")
        .args([s(&dir.join("null.svg")), "c", "1", "3"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !made {
        eprintln!("skipped: cannot mknod a null device here (not root?)");
        return;
    }
    std::os::unix::fs::symlink("null.svg", dir.join("null")).unwrap();
    ok(&dir, &["draw", "pose", "0.3", "0.4", "--out", "null.svg"]);
    ok(&dir, &["export", "mjcf", "--out", "null"]);
    swing_sweep(&dir, "0.02", &[0.1, 0.2]);
    ok(&dir, &["sweep", "spec.toml", "--out", "null", "--quiet"]);
    // A device is not an output folder.
    let err = fails(
        &dir,
        &[
            "simulate",
            "passive-swing.toml",
            "--out",
            "null",
            "--no-plots",
        ],
        1,
    );
    assert!(err.contains("give a folder"), "{err}");
    let m = std::fs::metadata(dir.join("null.svg")).unwrap();
    assert!(m.file_type().is_char_device(), "still a device");
    assert!(is_symlink(&dir.join("null")));
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
}

#[test]
fn standard_output_by_dash() {
    let dir = fresh_dir("dash");
    let urdf = ok(&dir, &["export", "urdf", "--out", "-"]);
    assert!(urdf.contains("<robot"), "{urdf}");
    assert!(!dir.join("-").exists());
}

#[test]
fn a_directory_where_a_file_is_expected_is_an_error() {
    let dir = fresh_dir("dir-as-file");
    std::fs::create_dir_all(dir.join("d.svg")).unwrap();
    std::fs::create_dir_all(dir.join("d.csv")).unwrap();
    let err = fails(&dir, &["draw", "pose", "0.3", "0.4", "--out", "d.svg"], 1);
    assert!(err.contains("directory"), "{err}");
    let err = fails(&dir, &["export", "urdf", "--out", "d.svg"], 1);
    assert!(err.contains("directory"), "{err}");
    swing_sweep(&dir, "0.02", &[0.1]);
    let err = fails(&dir, &["sweep", "spec.toml", "--out", "d.csv"], 1);
    assert!(err.contains("directory"), "{err}");
    // And a file where a folder is expected.
    std::fs::write(dir.join("f"), "mine").unwrap();
    let err = fails(
        &dir,
        &["simulate", "passive-swing.toml", "--out", "f", "--no-plots"],
        1,
    );
    assert!(err.contains("file") && err.contains("folder"), "{err}");
    assert_eq!(std::fs::read_to_string(dir.join("f")).unwrap(), "mine");
    assert!(dir.join("d.svg").is_dir() && dir.join("d.csv").is_dir());
    // A file in a folder that does not exist: the message names the file and the folder,
    // not the lock file beside it.
    for args in [
        vec!["draw", "pose", "0.3", "0.4", "--out", "missing/p.svg"],
        vec!["sweep", "spec.toml", "--out", "missing/s.csv"],
    ] {
        let err = fails(&dir, &args, 1);
        assert!(
            err.contains("missing/") && err.contains("does not exist") && !err.contains(".lock"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn a_full_standard_output_is_one_line_and_exit_1() {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full");
    let Ok(full) = full else {
        eprintln!("skipped: no /dev/full");
        return;
    };
    let dir = fresh_dir("devfull");
    for args in [
        &["info"][..],
        &["fk", "0.3", "0.4", "--json"],
        &["export", "urdf"],
        // Help and version are output too: into a full disk they fail like any other.
        &["--help"],
        &["--version"],
        &["draw", "fbd", "--help"],
        &["sweep", "--help"],
    ] {
        let out = bin()
            .args(args)
            .current_dir(&dir)
            .stdout(full.try_clone().unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // A device given as --out is written in place, and its error is reported once.
    let err = fails(&dir, &["export", "urdf", "--out", "/dev/full"], 1);
    assert!(err.contains("/dev/full"), "{err}");
}

#[test]
fn a_closed_pipe_ends_quietly() {
    let dir = fresh_dir("closed-pipe");
    let values: Vec<f64> = (0..400).map(|i| i as f64 * 1e-3).collect();
    swing_sweep(&dir, "0.01", &values);
    let cases: [&[&str]; 4] = [
        &["info"],
        &["info", "--json"],
        &["export", "mjcf"],
        &["sweep", "spec.toml", "--out", "-", "--quiet"],
    ];
    for args in cases {
        let mut child = bin()
            .args(args)
            .current_dir(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader closes at once (like `| head -0`).
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            matches!(out.status.code(), Some(0 | 1)),
            "{args:?}: {:?} {err}",
            out.status
        );
        assert!(err.trim_end().lines().count() <= 1, "{err:?}");
    }
    // `elbow info | head -1` through a real shell pipeline.
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("'{}' info | head -1", env!("CARGO_BIN_EXE_elbow")))
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A small tmpfs at `dir`, unmounted when dropped.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, size: &str) -> Option<Tmpfs> {
        std::fs::create_dir_all(dir).unwrap();
        let ok = Command::new("mount")
            .args([
                "-t",
                "tmpfs",
                "-o",
                &format!("size={size}"),
                "tmpfs",
                s(dir),
            ])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Tmpfs(dir.to_path_buf()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_leaves_no_temporaries_and_reports_the_first_error() {
    let dir = fresh_dir("disk-full");
    let Some(fs) = Tmpfs::mount(&dir.join("small"), "256k") else {
        eprintln!("skipped: cannot mount a tmpfs here (not root, or no mount); the disk-full case is not tested");
        return;
    };
    let small = fs.0.clone();
    std::fs::write(dir.join("short.toml"), passive("0.05")).unwrap();
    // 10 s at 1 kHz: about 2.5 MB of CSV, ten times what the file system holds.
    std::fs::write(dir.join("long.toml"), passive("10.0")).unwrap();
    let out = small.join("out");
    ok(
        &dir,
        &["simulate", "short.toml", "--out", s(&out), "--no-plots"],
    );
    let before = snapshot(&out);
    let r = elbow_in(
        &dir,
        &["simulate", "long.toml", "--out", s(&out), "--no-plots"],
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    assert!(
        err.contains("timeseries.csv") && err.to_lowercase().contains("space"),
        "names the file and the cause: {err}"
    );
    assert!(
        !String::from_utf8_lossy(&r.stdout).contains("wrote"),
        "stdout never says wrote for what was not written"
    );
    assert!(temporaries(&small).is_empty(), "{:?}", temporaries(&small));
    // The earlier run's set is still there, whole.
    assert_eq!(snapshot(&out), before);

    // A sweep whose rows do not fit: the earlier file stays, no temporary is left.
    let values: Vec<f64> = (0..3000).map(|i| i as f64 * 1e-4).collect();
    swing_sweep(&dir, "0.001", &values);
    let csv = small.join("rows.csv");
    std::fs::write(&csv, "an earlier file\n").unwrap();
    let r = elbow_in(&dir, &["sweep", "spec.toml", "--out", s(&csv), "--quiet"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    assert!(err.to_lowercase().contains("space"), "{err}");
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "an earlier file\n");
    assert!(temporaries(&small).is_empty(), "{:?}", temporaries(&small));
    drop(fs);
}

/// Start a run that takes a while, and wait until it holds its output (its temporary
/// exists).
fn start_long(dir: &Path, args: &[&str], holds: &Path) -> std::process::Child {
    let child = spawn(dir, args);
    let t0 = Instant::now();
    while temporaries(holds).is_empty() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run never started writing"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    child
}

/// Stop a run with SIGTERM; it must end with 130.
fn stop(child: std::process::Child) -> std::process::Output {
    let out = interrupt(child, "TERM");
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn two_runs_into_one_folder_the_second_is_refused_at_once() {
    let dir = fresh_dir("concurrent");
    std::fs::write(dir.join("long.toml"), passive("10000.0")).unwrap();
    std::fs::write(dir.join("short.toml"), passive("0.05")).unwrap();
    let first = start_long(
        &dir,
        &[
            "simulate",
            "long.toml",
            "--out",
            "out",
            "--no-plots",
            "--record-every",
            "100",
        ],
        &dir.join("out"),
    );
    let mut first = first;
    let err = fails(
        &dir,
        &["simulate", "short.toml", "--out", "out", "--no-plots"],
        1,
    );
    assert!(
        err.contains("in use by another elbow run") && err.contains("choose another output"),
        "says what to change: {err}"
    );
    // The same folder under another name (a symlink) is the same folder.
    std::os::unix::fs::symlink("out", dir.join("alias")).unwrap();
    let err = fails(
        &dir,
        &["simulate", "short.toml", "--out", "alias", "--no-plots"],
        1,
    );
    assert!(err.contains("in use"), "{err}");
    assert!(
        first.try_wait().unwrap().is_none(),
        "the second run failed while the first still ran"
    );
    stop(first);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["status"], "interrupted");
    assert!(folder_problems(&dir.join("out"), &Default::default(), &[]).is_empty());
    // Once the first is done, the folder is free again.
    ok(
        &dir,
        &["simulate", "short.toml", "--out", "out", "--no-plots"],
    );
}

#[test]
fn two_sweeps_or_shards_into_one_file_the_second_is_refused() {
    let dir = fresh_dir("concurrent-sweeps");
    std::fs::write(dir.join("passive-swing.toml"), passive("0.5")).unwrap();
    std::fs::write(
        dir.join("spec.toml"),
        "scenario = \"passive-swing.toml\"\nmode = \"random\"\nsamples = 1000000\n[[vary]]\nkey = \"initial.q[0]\"\nrange = [-3, 3]\n",
    )
    .unwrap();
    let first = start_long(
        &dir,
        &[
            "sweep",
            "spec.toml",
            "--out",
            "rows.csv",
            "--shard",
            "1/2",
            "--threads",
            "1",
            "--quiet",
        ],
        &dir,
    );
    for shard in ["1/2", "2/2"] {
        let err = fails(
            &dir,
            &[
                "sweep",
                "spec.toml",
                "--out",
                "rows.csv",
                "--shard",
                shard,
                "--quiet",
            ],
            1,
        );
        assert!(err.contains("in use by another elbow run"), "{err}");
    }
    // Merging into the file being written is refused too.
    std::fs::write(dir.join("a.csv"), "index,x\n0,1\n").unwrap();
    let err = fails(&dir, &["sweep", "merge", "a.csv", "--out", "rows.csv"], 1);
    assert!(err.contains("in use"), "{err}");
    stop(first);
    let text = std::fs::read_to_string(dir.join("rows.csv")).unwrap();
    assert!(csv_problems(&text).is_empty(), "{:?}", csv_problems(&text));
    assert!(temporaries(&dir).is_empty());
}

/// `draw strobe` holds its output file from before the run: a second one into the same file
/// is refused at once (both used to run, and the last to finish won), and the first, stopped,
/// still writes its figure of what it computed.
#[test]
fn two_strobes_into_one_file_the_second_is_refused() {
    let dir = fresh_dir("concurrent-strobes");
    std::fs::write(dir.join("long.toml"), passive("100000.0")).unwrap();
    let first = spawn(&dir, &["draw", "strobe", "long.toml", "--out", "same.png"]);
    let t0 = Instant::now();
    while !dir.join(".same.png.lock").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the first never took its lock"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let err = fails(
        &dir,
        &["draw", "strobe", "long.toml", "--out", "same.png"],
        1,
    );
    assert!(err.contains("in use by another elbow run"), "{err}");
    let err = fails(
        &dir,
        &["draw", "pose", "0.3", "0.4", "--out", "same.png"],
        1,
    );
    assert!(err.contains("in use by another elbow run"), "{err}");
    stop(first);
    assert!(dir.join("same.png").is_file());
    assert!(temporaries(&dir).is_empty());
}
