//! Headless Chromium for browser tests.
//!
//! The rule every browser test follows: without Chromium the test prints that it was
//! skipped and passes (so the README's test command works on a machine with only Rust);
//! under CI (`CI` set, where `.ci/run` installs Debian's `chromium`) a missing browser is a
//! failure.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The flags every headless run gets: no sandbox (containers), no GPU, and nothing that
/// reaches the network on its own (QUIC, background fetches, component updates, sync).
pub const HEADLESS_FLAGS: [&str; 8] = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
];

/// Debian's `/usr/bin/chromium`, else the first of `chromium`, `chromium-browser`,
/// `google-chrome` on `PATH`.
pub fn chromium() -> Option<PathBuf> {
    let debian = PathBuf::from("/usr/bin/chromium");
    if debian.is_file() {
        return Some(debian);
    }
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|name| {
            let out = Command::new("which").arg(name).output().ok()?;
            out.status
                .success()
                .then(|| PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()))
        })
}

/// The browser for test `test`, or `None` after printing `SKIPPED test` when there is none
/// outside CI. Under CI a missing browser panics (the test fails).
pub fn browser_for(test: &str) -> Option<PathBuf> {
    let found = chromium();
    if found.is_none() {
        if std::env::var_os("CI").is_none() {
            eprintln!("SKIPPED {test}: no chromium (apt-get install chromium)");
            return None;
        }
        panic!("chromium not found under CI: .ci/run installs Debian's chromium; install it");
    }
    found
}

/// `browser` with [`HEADLESS_FLAGS`] and a fresh, empty profile at `profile` (removed and
/// created again, so no state leaks from an earlier run).
pub fn headless(browser: &Path, profile: &Path) -> Command {
    let _ = std::fs::remove_dir_all(profile);
    std::fs::create_dir_all(profile).unwrap();
    let mut c = Command::new(browser);
    c.args(HEADLESS_FLAGS);
    c.arg(format!("--user-data-dir={}", profile.display()));
    c
}
