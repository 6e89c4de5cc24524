//! Helpers shared by the end-to-end test files (hostile input, files, signals, sweeps): the
//! binary and what its output must look like. The generic helpers (processes, folders, a
//! generator) are `elbow-testkit`'s, re-exported here.
#![allow(dead_code, clippy::unwrap_used, clippy::panic, clippy::expect_used)]

pub use elbow_testkit::process::*;

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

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
    run_limited(bin().args(args).current_dir(dir), limit)
}

/// Start in `dir` with both outputs piped.
pub fn spawn(dir: &Path, args: &[&str]) -> Child {
    spawn_piped(bin().args(args).current_dir(dir))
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
