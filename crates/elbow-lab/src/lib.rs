//! `elbow lab`: an interactive teaching page for the 2R arm, served over HTTP with a
//! WebSocket per page, driven live by the `elbow` library.
//!
//! - [`serve`] runs the server on a bound listener until a stop future resolves; [`run`]
//!   until Ctrl-C or SIGTERM.
//! - [`protocol`]: the JSON messages (the contract; this crate's README).
//! - [`inputs`]: how arm and scenario TOML become library objects: the shared crate's
//!   readers (`elbow_scenario`), so the lab reads exactly what `elbow simulate` reads, but
//!   never a file.
//! - [`Limits`]: every deadline and cap, with the defaults the README documents.
//!
//! Only the embedded assets are served (there is no file system path to traverse); every
//! request's `Host` and every WebSocket's `Origin` must name this server ([`Access`]);
//! request heads have a deadline, idle sessions are closed, messages and their rate are
//! capped; each connection's state streams latest-wins behind a window of unanswered
//! frames, so a slow client costs no memory and never sees old state.

mod access;
pub mod assets;
pub mod describe;
pub mod inputs;
pub mod live;
pub mod protocol;
mod routes;
mod server;
pub mod session;

pub use access::Access;
pub use server::{MAX_CONNECTIONS, SEND_BUFFER_BYTES};

use elbow::Arm;
use serde_json::json;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::watch;

pub use elbow::sim::SimSetup;

/// What the server starts with.
pub struct LabOptions {
    /// The arm every new session starts with.
    pub arm: Arm,
    /// A scenario file's text to offer the page at start (`elbow lab SCENARIO`).
    pub scenario: Option<String>,
    /// Names besides the bound address's that requests may use as `Host` and `Origin`
    /// (`--allow-origin`): `HOST`, `HOST:PORT` or `http://HOST:PORT`.
    pub allow_origins: Vec<String>,
    /// Deadlines and caps.
    pub limits: Limits,
}

/// Deadlines and caps of the server (the defaults are the documented ones).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// A request's head (line and headers) must arrive within this; it also bounds an idle
    /// keep-alive connection and the WebSocket handshake (default 10 s).
    pub header_read: Duration,
    /// A session with no message for this long and no simulation running is closed with
    /// [`session::CLOSE_IDLE`] (default 60 s).
    pub session_idle: Duration,
    /// A send that cannot complete for this long (the client reads nothing) ends the session
    /// (default 10 s).
    pub send_stall: Duration,
    /// Most WebSocket sessions at once; more get 503 (default 128).
    pub max_sessions: usize,
    /// Most HTTP connections at once (sessions apart); more are closed when accepted
    /// (default [`MAX_CONNECTIONS`]).
    pub max_connections: usize,
    /// After the stop signal, how long sessions and connections get to close before they are
    /// dropped (default 0.5 s; `serve` returns within it plus a few milliseconds).
    pub shutdown_grace: Duration,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            header_read: Duration::from_secs(10),
            session_idle: Duration::from_secs(60),
            send_stall: Duration::from_secs(10),
            max_sessions: MAX_SESSIONS,
            max_connections: MAX_CONNECTIONS,
            shutdown_grace: Duration::from_millis(500),
        }
    }
}

/// Most WebSocket connections at once; more are refused with 503.
pub const MAX_SESSIONS: usize = 128;

/// Serve on `listener` until `stop` resolves; then close every WebSocket (code 1001) and
/// return, within [`Limits::shutdown_grace`] whatever the clients do. Fails only when the
/// allowed names are malformed or the bound address cannot be read.
pub async fn serve(
    listener: TcpListener,
    options: LabOptions,
    stop: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let addr = listener.local_addr()?;
    let access = Access::new(addr, &options.allow_origins)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
    let (stopping, stopping_rx) = watch::channel(false);
    let sessions = Arc::new(AtomicUsize::new(0));
    let shared = Arc::new(routes::Shared {
        arm: options.arm,
        scenario: options.scenario,
        access,
        limits: options.limits,
        sessions: sessions.clone(),
        stopping: stopping_rx,
    });
    let app = routes::router(shared);
    server::accept_loop(listener, app, options.limits, sessions, stopping, stop).await;
    Ok(())
}

/// Serve on an already bound (non-blocking) `listener` until Ctrl-C or SIGTERM, on a
/// runtime of its own with two worker threads; returns once every session is closed, or
/// after [`Limits::shutdown_grace`] for those that do not close.
pub fn run(listener: std::net::TcpListener, options: LabOptions) -> std::io::Result<()> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let served = runtime.block_on(async move {
        let listener = TcpListener::from_std(listener)?;
        serve(listener, options, shutdown_signal()).await
    });
    // Simulation threads end when their sessions are gone; do not wait on a stuck one: the
    // whole stop stays under a second.
    runtime.shutdown_timeout(Duration::from_millis(300));
    served
}

/// Resolves once `stopping` is true (or its sender is gone). The `watch` guard is dropped
/// before the future ends, so it is never held across an await.
async fn stopped(stopping: &mut watch::Receiver<bool>) {
    let _ = stopping.wait_for(|s| *s).await;
}

/// Resolves on Ctrl-C (SIGINT) or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
}

/// An arm's parameters, as the arm file names them.
pub fn arm_json(a: &Arm) -> serde_json::Value {
    // The inertia under the key it was given with: "inertia" (about the centre of mass) or
    // "joint_inertia" (about the joint).
    let link = |l: &elbow::Link| {
        let mut v = json!({ "mass": l.mass, "length": l.length, "com": l.com });
        v[l.inertia.key()] = json!(l.inertia.value());
        v
    };
    json!({
        "gravity": a.gravity(),
        "friction": a.friction(),
        "coulomb": a.coulomb(),
        "coulomb_speed": a.coulomb_speed(),
        "coulomb_time": a.coulomb_time(),
        "rotor_inertia": a.rotor_inertia(),
        "gear_ratio": a.gear_ratio(),
        "torque_limit": a.torque_limit(),
        "actuated": a.actuated(),
        "link1": link(a.link1()),
        "link2": link(a.link2()),
    })
}
