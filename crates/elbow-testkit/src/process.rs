//! Child processes, folders and a deterministic generator, for end-to-end tests.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Send `SIG<name>` to a child we started (panics if `kill` fails).
pub fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([format!("-{name}"), child.id().to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{name} {}", child.id());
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

/// Start `cmd` with stdin closed and both outputs piped.
pub fn spawn_piped(cmd: &mut Command) -> Child {
    cmd.stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Run `cmd`; past `limit`, send SIGTERM, and past three times `limit`, SIGKILL. Returns
/// the output and whether the limit was hit. Both pipes are read on threads so a chatty
/// child never blocks.
pub fn run_limited(cmd: &mut Command, limit: Duration) -> (Output, bool) {
    let mut child = spawn_piped(cmd);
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

/// A fresh, empty folder `name` for one test, under the system's temporary folder.
pub fn fresh_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("elbow-e2e-{}/{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Whether `path` itself (not what it links to) is a symlink.
pub fn is_symlink(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink())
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

/// A small deterministic generator (xorshift64*).
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits. (Named as the CLI's tests call it; not an `Iterator`, which
    /// would suggest an end.)
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// A number in `0..n` (0 for `n = 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    /// One of `xs` (which must not be empty).
    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
    /// True one time in `one_in`.
    pub fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_csv_keeps_quoted_commas_and_doubled_quotes() {
        assert_eq!(split_csv("a,\"b,c\",d"), ["a", "\"b,c\"", "d"]);
        assert_eq!(split_csv("\"x\"\"y\",z"), ["\"x\"y\"", "z"]);
        assert_eq!(split_csv(""), [""]);
    }

    #[test]
    fn non_finite_words_finds_only_whole_words() {
        assert_eq!(non_finite_words("1.0,NaN,inf x"), ["NaN", "inf"]);
        assert!(non_finite_words("infinite nano info").is_empty());
    }
}
