//! SIGINT, SIGTERM and SIGHUP (a closed terminal): the first one asks a run to stop at its
//! next step (it then keeps what it computed, writes its summary with status `interrupted`
//! and exits with 130); a second one ends the process at once, for a run that does not
//! listen. A signal that arrives after the last step, while the pictures are drawn, still
//! makes the run `interrupted` (130), its CSV and summary kept.

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, OnceLock};

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The flag the handlers set (installed on first use).
pub fn stop_flag() -> &'static AtomicBool {
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        for sig in [
            signal_hook::consts::SIGINT,
            signal_hook::consts::SIGTERM,
            signal_hook::consts::SIGHUP,
        ] {
            // Registered first, so it sees the flag as the previous signal left it.
            let _ = signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(&flag));
            let _ = signal_hook::flag::register(sig, Arc::clone(&flag));
        }
        flag
    })
}

/// A test seam: when the environment variable `ELBOW_TEST_SIGNAL_AT` names `point`, send
/// this process a SIGINT there, so a test can put a signal at an exact stage of a run
/// (`pictures`: after the last step, before the pictures are drawn) instead of racing one.
pub fn test_signal_at(point: &str) {
    if std::env::var_os("ELBOW_TEST_SIGNAL_AT").is_some_and(|v| v == point) {
        stop_flag();
        let _ = signal_hook::low_level::raise(signal_hook::consts::SIGINT);
    }
}
