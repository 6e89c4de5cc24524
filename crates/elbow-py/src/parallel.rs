//! The thread pool of the package's parallel loops, safe across `fork()`.
//!
//! Rayon's global pool is made once per process; after `os.fork()` (multiprocessing's
//! default start method on Linux) the child inherits the pool's bookkeeping but none of its
//! threads, so the first parallel loop in the child would wait for ever. Every parallel loop
//! here runs through [`install`] instead, on a pool owned by the process that made it: a
//! process whose id differs from the pool's maker builds its own (the inherited pool, whose
//! threads do not exist here, is leaked, never joined).

use std::sync::{Arc, Mutex};

/// The pool and the id of the process whose threads it holds.
static POOL: Mutex<Option<(u32, Arc<rayon::ThreadPool>)>> = Mutex::new(None);

/// This process's pool, built on first use (and again in a forked child); None if the
/// threads cannot be started (the caller then runs serially).
fn pool() -> Option<Arc<rayon::ThreadPool>> {
    let pid = std::process::id();
    let mut slot = POOL.lock().unwrap_or_else(|e| e.into_inner());
    match slot.as_ref() {
        Some((owner, p)) if *owner == pid => return Some(Arc::clone(p)),
        Some(_) => {
            // Inherited through fork: its threads are not in this process.
            if let Some((_, stale)) = slot.take() {
                std::mem::forget(stale);
            }
        }
        None => {}
    }
    let p = Arc::new(rayon::ThreadPoolBuilder::new().build().ok()?);
    *slot = Some((pid, Arc::clone(&p)));
    Some(p)
}

/// Run `work` (which may use rayon's parallel iterators) on this process's pool; on the
/// calling thread if no pool can be made (rayon then runs the loop on its global pool).
pub(crate) fn install<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    match pool() {
        Some(p) => p.install(work),
        None => work(),
    }
}
