//! Helpers shared by the tests of the elbow crates; a dev-dependency only, never published.
//!
//! - [`browser`]: find Debian's Chromium, the skip-or-fail rule, a headless command line.
//! - [`devtools`] (feature `devtools`): a browser with a DevTools port and a small client.
//! - [`process`]: child processes (signals, bounded waits, peak memory), folders, a
//!   deterministic generator.
//!
//! Test code: a failed set-up is a panic with a message, which is how a test fails.
#![allow(clippy::unwrap_used, clippy::panic)]

pub mod browser;
#[cfg(feature = "devtools")]
pub mod devtools;
pub mod process;
