//! SIGINT, SIGTERM and SIGHUP (a closed terminal): the first one asks a run to stop at its
//! next step (it then keeps what it computed, writes its summary with status `interrupted`
//! and exits with 130); a second one ends the process with 130, for a run that does not
//! listen, but never in the middle of a commit: an output folder's or file's replacement
//! under way is finished first (it takes the time of a few renames), so the folder holds a
//! whole set. A signal that arrives after the last step, while the pictures are drawn,
//! still makes the run `interrupted` (130), its CSV and summary kept.

use elbow_scenario::output::{exit_when_idle, on_commit_step};
use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
/// The signals the watcher thread has seen.
static SEEN: AtomicUsize = AtomicUsize::new(0);

const SIGNALS: [i32; 3] = [SIGINT, SIGTERM, SIGHUP];

/// The flag the handlers set (installed on first use).
pub fn stop_flag() -> &'static AtomicBool {
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        // The second signal is acted on by a thread, which can wait for a commit to end
        // (a signal handler cannot).
        let watcher = signal_hook::iterator::Signals::new(SIGNALS).ok();
        if watcher.is_none() {
            for sig in SIGNALS {
                // Registered first, so it sees the flag as the previous signal left it.
                let _ =
                    signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(&flag));
            }
        }
        for sig in SIGNALS {
            let _ = signal_hook::flag::register(sig, Arc::clone(&flag));
        }
        if let Some(mut signals) = watcher {
            let seen_by = Arc::clone(&flag);
            let _ = std::thread::Builder::new()
                .name("elbow-signals".into())
                .spawn(move || {
                    for _ in signals.forever() {
                        seen_by.store(true, Ordering::SeqCst);
                        if SEEN.fetch_add(1, Ordering::SeqCst) >= 1 {
                            exit_when_idle(130);
                        }
                    }
                });
        }
        if std::env::var_os("ELBOW_TEST_SIGNAL_AT").is_some_and(|v| v == "commit") {
            on_commit_step(two_signals_at_the_first_rename);
        }
        flag
    })
}

/// A test seam: when the environment variable `ELBOW_TEST_SIGNAL_AT` names `point`, send
/// this process a SIGINT there, so a test can put a signal at an exact stage of a run
/// (`pictures`: after the last step, before the pictures are drawn) instead of racing one.
/// `commit` sends two SIGINTs in the middle of the output folder's commit, after its first
/// rename.
pub fn test_signal_at(point: &str) {
    if std::env::var_os("ELBOW_TEST_SIGNAL_AT").is_some_and(|v| v == point) {
        stop_flag();
        let _ = signal_hook::low_level::raise(SIGINT);
    }
}

/// The `commit` seam: two SIGINTs, each seen by the watcher before the next is sent (two
/// pending signals would arrive as one).
fn two_signals_at_the_first_rename(_step: usize, what: &'static str) {
    static SENT: AtomicBool = AtomicBool::new(false);
    if what != "rename" || SENT.swap(true, Ordering::SeqCst) {
        return;
    }
    for n in 1..=2 {
        let _ = signal_hook::low_level::raise(SIGINT);
        let t0 = Instant::now();
        while SEEN.load(Ordering::SeqCst) < n && t0.elapsed() < Duration::from_secs(2) {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}
