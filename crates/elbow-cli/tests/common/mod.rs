//! Helpers shared by the end-to-end test files (hostile input, files, signals, sweeps).
#![allow(dead_code, clippy::unwrap_used, clippy::panic, clippy::expect_used)]

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_elbow"))
}

/// Run in `dir` and wait.
pub fn elbow_in(dir: &Path, args: &[&str]) -> Output {
    bin()
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

/// Run in `dir`; past `limit`, send SIGTERM (the run must then stop with 130). Returns the
/// output and whether the limit was hit.
pub fn elbow_limited(dir: &Path, args: &[&str], limit: Duration) -> (Output, bool) {
    let mut child = spawn(dir, args);
    // Read both pipes on threads so a chatty child never blocks.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let ro = std::thread::spawn(move || {
        let mut b = Vec::new();
        let _ = std::io::Read::read_to_end(&mut so, &mut b);
        b
    });
    let re = std::thread::spawn(move || {
        let mut b = Vec::new();
        let _ = std::io::Read::read_to_end(&mut se, &mut b);
        b
    });
    let start = Instant::now();
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if !timed_out && start.elapsed() > limit {
            timed_out = true;
            signal(&child, "TERM");
        }
        if timed_out && start.elapsed() > limit * 3 {
            let _ = child.kill();
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let stdout = ro.join().unwrap();
    let stderr = re.join().unwrap();
    (
        Output {
            status,
            stdout,
            stderr,
        },
        timed_out,
    )
}

/// Start in `dir` with both outputs piped.
pub fn spawn(dir: &Path, args: &[&str]) -> Child {
    bin()
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Send `SIG<name>` to a child we started and wait for its end (at most a minute).
pub fn interrupt(mut child: Child, name: &str) -> Output {
    signal(&child, name);
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("SIG{name} did not stop the run within a minute");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.wait_with_output().unwrap()
}

/// Whether `path` itself (not what it links to) is a symlink.
pub fn is_symlink(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink())
}

/// Send `SIG<name>` to a child we started.
pub fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([format!("-{name}"), child.id().to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{name} {}", child.id());
}

/// A fresh, empty folder for one test.
pub fn fresh_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("elbow-e2e-{}/{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The shipped scenarios.
pub fn scenarios_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

/// A shipped file's text.
pub fn shipped(rel: &str) -> String {
    std::fs::read_to_string(scenarios_dir().join(rel)).unwrap()
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every regular file (and symlink, FIFO, device) under `dir` with its bytes (empty for
/// non-regular ones), by path relative to `dir`.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut m = BTreeMap::new();
    fn walk(root: &Path, d: &Path, m: &mut BTreeMap<PathBuf, Vec<u8>>) {
        let Ok(rd) = std::fs::read_dir(d) else { return };
        for e in rd.flatten() {
            let p = e.path();
            let ft = e.file_type().unwrap();
            let rel = p.strip_prefix(root).unwrap().to_path_buf();
            if ft.is_dir() {
                walk(root, &p, m);
            } else if ft.is_file() {
                m.insert(rel, std::fs::read(&p).unwrap_or_default());
            } else {
                m.insert(rel, Vec::new());
            }
        }
    }
    walk(dir, dir, &mut m);
    m
}

/// Temporaries an atomic write leaves behind if it fails to clean up (`.NAME.tmp-PID-N`).
pub fn temporaries(dir: &Path) -> Vec<PathBuf> {
    snapshot(dir)
        .into_keys()
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with('.') && n.contains(".tmp-"))
        })
        .collect()
}

/// Words in `text` that spell a non-finite number.
pub fn non_finite_words(text: &str) -> Vec<String> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .filter(|w| {
            matches!(
                w.to_ascii_lowercase().as_str(),
                "nan" | "inf" | "infinity" | "-inf"
            )
        })
        .map(str::to_string)
        .collect()
}

/// Keys whose value may be `null` in JSON output: the ones that are absent by nature.
pub const NULL_OK: [&str; 10] = [
    "message",
    "path",
    "condition_number",
    "switched_at",
    "balance",
    "tracking_error",
    "contact",
    "command",
    "peak_memory_mb",
    "torque_limit",
];

/// Rust type names a message must not show.
pub const INTERNAL_NAMES: [&str; 14] = [
    "f64",
    "f32",
    "i64",
    "i128",
    "u64",
    "u32",
    "usize",
    "Gain2",
    "Spanned",
    "Vec",
    "Option",
    "String",
    "Pair",
    "toml::Value",
];

/// Problems in a JSON value: `null` where a number is computed, `-0`.
pub fn json_problems(v: &Value) -> Vec<String> {
    fn walk(v: &Value, path: &mut Vec<String>, out: &mut Vec<String>) {
        match v {
            Value::Null if !path.iter().any(|p| NULL_OK.contains(&p.as_str())) => {
                out.push(format!("null at {}", path.join(".")));
            }
            Value::Number(n) if n.as_f64().is_some_and(|x| x == 0.0 && x.is_sign_negative()) => {
                out.push(format!("-0 at {}", path.join(".")));
            }
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    path.push(format!("{i}"));
                    walk(x, path, out);
                    path.pop();
                }
            }
            Value::Object(o) => {
                for (k, x) in o {
                    path.push(k.clone());
                    walk(x, path, out);
                    path.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, &mut Vec::new(), &mut out);
    out
}

/// Problems in a CSV text: non-finite numbers, `-0` cells, rows not as wide as the header,
/// a last line without its newline.
pub fn csv_problems(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    if !text.is_empty() && !text.ends_with('\n') {
        out.push("the last row is not a whole line".into());
    }
    let mut lines = text.lines();
    let Some(header) = lines.next() else {
        return out;
    };
    let width = split_csv(header).len();
    for (n, l) in lines.enumerate() {
        let cells = split_csv(l);
        if cells.len() != width {
            out.push(format!(
                "row {}: {} cells, header {width}: {l}",
                n + 2,
                cells.len()
            ));
        }
        for c in &cells {
            if c.starts_with('"') {
                continue;
            }
            if c == "-0" || c == "-0.0" {
                out.push(format!("row {}: -0", n + 2));
            }
            if !non_finite_words(c).is_empty() {
                out.push(format!("row {}: non-finite {c}", n + 2));
            }
        }
    }
    out
}

/// Cells of one CSV line (quoted cells with doubled quotes kept whole).
pub fn split_csv(line: &str) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => {
                quoted = !quoted;
                cur.push('"');
            }
            ',' if !quoted => cells.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    cells.push(cur);
    cells
}

/// Problems in a file elbow wrote, by its kind.
pub fn file_problems(name: &Path, bytes: &[u8]) -> Vec<String> {
    let ext = name.extension().and_then(|e| e.to_str()).unwrap_or("");
    let Ok(text) = std::str::from_utf8(bytes) else {
        return Vec::new();
    };
    let mut out: Vec<String> = match ext {
        "csv" => csv_problems(text),
        "json" => match serde_json::from_str::<Value>(text) {
            Ok(v) => json_problems(&v),
            Err(e) => vec![format!("not JSON: {e}")],
        },
        _ => Vec::new(),
    };
    if matches!(ext, "json" | "csv" | "urdf" | "xml" | "svg") {
        let bad = non_finite_words(text);
        if !bad.is_empty() {
            out.push(format!("non-finite words {bad:?}"));
        }
    }
    out.into_iter()
        .map(|p| format!("{}: {p}", name.display()))
        .collect()
}

/// Problems in what a run printed and how it ended: a panic, an exit status outside
/// {0, 1, 2, 3} (130 when `interrupted`), non-finite numbers or `null`/`-0` in JSON on
/// stdout, more than one line on stderr (exactly one on failure).
pub fn output_problems(out: &Output, interrupted: bool) -> Vec<String> {
    let mut p = Vec::new();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        p.push(format!("panic: {stderr}"));
    }
    let code = out.status.code();
    let allowed = if interrupted {
        matches!(code, Some(0..=3 | 130))
    } else {
        matches!(code, Some(0..=3))
    };
    if !allowed {
        p.push(format!("exit status {:?}", out.status));
    }
    // Messages are in the user's words: no Rust type names.
    for internal in INTERNAL_NAMES {
        let hit = stderr
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '<' || c == ':'))
            .any(|w| w == internal || w.starts_with(&format!("{internal}<")));
        if hit {
            p.push(format!(
                "stderr names the internal type {internal}: {stderr}"
            ));
        }
    }
    let lines = stderr.trim_end().lines().count();
    if code == Some(0) {
        if lines > 1 {
            p.push(format!("stderr of a success has {lines} lines: {stderr}"));
        }
    } else if lines != 1 {
        p.push(format!("stderr of a failure has {lines} lines: {stderr:?}"));
    }
    let bad = non_finite_words(&stdout);
    if !bad.is_empty() {
        p.push(format!("non-finite words {bad:?} on stdout: {stdout}"));
    }
    for line in stdout.lines() {
        let t = line.trim_start();
        if t.starts_with('{') {
            match serde_json::from_str::<Value>(line) {
                Ok(v) => p.extend(json_problems(&v).into_iter().map(|e| format!("stdout {e}"))),
                Err(e) => p.push(format!("stdout line is not JSON ({e}): {line}")),
            }
        }
    }
    p
}

/// The files of an output folder's run set: what `.elbow-manifest` lists.
pub fn manifest(dir: &Path) -> Option<Vec<PathBuf>> {
    let text = std::fs::read_to_string(dir.join(".elbow-manifest")).ok()?;
    Some(
        text.lines()
            .filter(|l| !l.is_empty())
            .map(PathBuf::from)
            .collect(),
    )
}

/// Problems in an output folder after a run: it must be as `before` (the lock file aside)
/// or hold exactly one run's files (those its manifest lists, plus `keep`: files the user
/// put there, unchanged), no temporaries, and no file with a non-finite number.
pub fn folder_problems(
    dir: &Path,
    before: &BTreeMap<PathBuf, Vec<u8>>,
    keep: &[&str],
) -> Vec<String> {
    let mut p = Vec::new();
    let strip = |m: &BTreeMap<PathBuf, Vec<u8>>| {
        let mut m = m.clone();
        m.remove(Path::new(".elbow.lock"));
        m
    };
    let after = snapshot(dir);
    for t in temporaries(dir) {
        p.push(format!("temporary left: {}", t.display()));
    }
    for k in keep {
        if after.get(Path::new(k)) != before.get(Path::new(k)) {
            p.push(format!("the user's file {k} changed or vanished"));
        }
    }
    if strip(&after) == strip(before) {
        return p;
    }
    let Some(list) = manifest(dir) else {
        p.push("the folder changed but holds no .elbow-manifest".into());
        return p;
    };
    let mut expected: Vec<PathBuf> = list.clone();
    expected.extend(keep.iter().map(PathBuf::from));
    expected.push(".elbow-manifest".into());
    expected.push(".elbow.lock".into());
    expected.sort();
    expected.dedup();
    let present: Vec<PathBuf> = after.keys().cloned().collect();
    if present != expected {
        p.push(format!(
            "the folder holds {present:?}, one run's set is {expected:?}"
        ));
    }
    if !list.iter().any(|f| f == Path::new("summary.json")) {
        p.push("a run's set without summary.json".into());
    }
    for f in &list {
        if let Some(b) = after.get(f) {
            p.extend(file_problems(f, b));
        }
    }
    p
}

/// Peak resident memory (MB) of a child, sampled from `/proc/PID/status` (`VmHWM`) until it
/// exits; `None` where /proc does not tell.
pub fn wait_with_peak_rss(child: &mut Child) -> (std::process::ExitStatus, Option<f64>) {
    let mut peak: Option<f64> = None;
    let path = format!("/proc/{}/status", child.id());
    loop {
        if let Ok(st) = std::fs::read_to_string(&path) {
            if let Some(kb) = st
                .lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<f64>().ok())
            {
                peak = Some(peak.map_or(kb / 1024.0, |p: f64| p.max(kb / 1024.0)));
            }
        }
        if let Some(status) = child.try_wait().unwrap() {
            return (status, peak);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// A small deterministic generator (xorshift64*).
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
    pub fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }
}
