//! `elbow lab`: an interactive teaching page for the 2R arm, served over HTTP with a
//! WebSocket per page, driven live by the `elbow` library.
//!
//! - [`serve`] runs the server on a bound listener until a shutdown signal.
//! - [`protocol`]: the JSON messages (the contract; README, "elbow lab").
//! - [`inputs`]: how arm and scenario TOML become library objects: the shared crate's
//!   readers (`elbow_scenario`), so the lab reads exactly what `elbow simulate` reads, but
//!   never a file.
//!
//! Only the embedded assets are served (there is no file system path to traverse); a
//! WebSocket upgrade from a foreign `Origin` is refused when bound to loopback; messages and
//! their rate are capped; each connection's state streams latest-wins, so a slow client
//! costs no memory.

pub mod assets;
pub mod inputs;
pub mod live;
pub mod protocol;
pub mod session;

use axum::extract::ws::WebSocketUpgrade;
use axum::extract::State as AxState;
use axum::http::{header, HeaderMap, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::serve::ListenerExt;
use axum::{Json, Router};
use elbow::Arm;
use serde_json::json;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use tokio::net::TcpListener;
use tokio::sync::watch;

pub use elbow::sim::SimSetup;

/// What the server starts with.
pub struct LabOptions {
    /// The arm every new session starts with.
    pub arm: Arm,
    /// A scenario file's text to offer the page at start (`elbow lab SCENARIO`).
    pub scenario: Option<String>,
}

/// Most WebSocket connections at once; more are refused with 503.
pub const MAX_SESSIONS: usize = 128;

/// Kernel send buffer per connection (bytes; Linux doubles it). Small on purpose: a reader
/// that falls behind blocks the session's writer after a few dozen frames, and the newest
/// state is sent when it catches up, so what it sees is never more than ~0.5 s old.
pub const SEND_BUFFER_BYTES: usize = 32 * 1024;

struct Shared {
    options: LabOptions,
    /// The address bound: its port forms the allowed origins.
    addr: SocketAddr,
    sessions: AtomicUsize,
    shutdown: watch::Receiver<bool>,
}

/// Serve on `listener` until `stop` resolves; then close every WebSocket (code 1001) and
/// return.
pub async fn serve(
    listener: TcpListener,
    options: LabOptions,
    stop: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let addr = listener.local_addr()?;
    let (tx, rx) = watch::channel(false);
    let shared = Arc::new(Shared {
        options,
        addr,
        sessions: AtomicUsize::new(0),
        shutdown: rx,
    });
    let app = Router::new()
        .route("/", get(index))
        .route("/assets/{name}", get(asset))
        .route("/api/health", get(health))
        .route("/api/setup", get(setup))
        .route("/ws", get(ws))
        .fallback(not_found)
        .with_state(shared.clone());
    let signal = async move {
        stop.await;
        let _ = tx.send(true);
        // Sessions close their sockets; give them a moment.
        for _ in 0..50 {
            if shared.sessions.load(Ordering::SeqCst) == 0 {
                break;
            }
            tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        }
    };
    let listener = listener.tap_io(|tcp| {
        let _ = tcp.set_nodelay(true);
        let _ = socket2::SockRef::from(&*tcp).set_send_buffer_size(SEND_BUFFER_BYTES);
    });
    axum::serve(listener, app)
        .with_graceful_shutdown(signal)
        .await
}

/// Serve on an already bound (non-blocking) `listener` until Ctrl-C or SIGTERM, on a
/// runtime of its own with two worker threads; returns once every session is closed (or
/// after a second for a session that does not close).
pub fn run(listener: std::net::TcpListener, options: LabOptions) -> std::io::Result<()> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let served = runtime.block_on(async move {
        let listener = TcpListener::from_std(listener)?;
        serve(listener, options, shutdown_signal()).await
    });
    // Simulation threads end when their sessions are gone; do not wait on a stuck one.
    runtime.shutdown_timeout(std::time::Duration::from_secs(1));
    served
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

/// Whether a request's `Host` names this server: checked when bound to loopback, against
/// DNS rebinding (a foreign name resolving to 127.0.0.1).
fn host_allowed(shared: &Shared, headers: &HeaderMap) -> bool {
    host_ok(shared.addr, headers)
}

fn host_ok(addr: SocketAddr, headers: &HeaderMap) -> bool {
    if !addr.ip().is_loopback() {
        return true;
    }
    let Some(host) = headers.get(header::HOST).and_then(|h| h.to_str().ok()) else {
        return true; // HTTP/1.0 clients; a browser always sends Host
    };
    loopback_names(addr.port())
        .iter()
        .any(|n| host.eq_ignore_ascii_case(n))
}

fn loopback_names(port: u16) -> [String; 3] {
    [
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        format!("[::1]:{port}"),
    ]
}

/// Whether a WebSocket upgrade's `Origin` may connect. Bound to loopback: only this
/// server's own loopback origins (or none, from a non-browser client). Elsewhere: an origin
/// whose host is the request's `Host`.
fn origin_allowed(addr: SocketAddr, headers: &HeaderMap) -> bool {
    let Some(origin) = headers.get(header::ORIGIN) else {
        return true;
    };
    let Ok(origin) = origin.to_str() else {
        return false;
    };
    let Some(rest) = origin.strip_prefix("http://") else {
        return false;
    };
    if addr.ip().is_loopback() {
        loopback_names(addr.port())
            .iter()
            .any(|n| rest.eq_ignore_ascii_case(n))
    } else {
        headers
            .get(header::HOST)
            .and_then(|h| h.to_str().ok())
            .is_some_and(|h| rest.eq_ignore_ascii_case(h))
    }
}

fn forbidden(why: &'static str) -> Response {
    (StatusCode::FORBIDDEN, why).into_response()
}

async fn index(AxState(shared): AxState<Arc<Shared>>, headers: HeaderMap) -> Response {
    if !host_allowed(&shared, &headers) {
        return forbidden("unknown Host");
    }
    assets::response("index.html")
}

async fn asset(
    AxState(shared): AxState<Arc<Shared>>,
    headers: HeaderMap,
    axum::extract::Path(name): axum::extract::Path<String>,
) -> Response {
    if !host_allowed(&shared, &headers) {
        return forbidden("unknown Host");
    }
    assets::response(&name)
}

async fn not_found(uri: Uri) -> Response {
    (
        StatusCode::NOT_FOUND,
        format!("no such page: {}", uri.path()),
    )
        .into_response()
}

async fn health(AxState(shared): AxState<Arc<Shared>>, headers: HeaderMap) -> Response {
    if !host_allowed(&shared, &headers) {
        return forbidden("unknown Host");
    }
    Json(json!({ "ok": true, "version": env!("CARGO_PKG_VERSION") })).into_response()
}

/// The arm new sessions start with, the presets, and the scenario given on the command line.
async fn setup(AxState(shared): AxState<Arc<Shared>>, headers: HeaderMap) -> Response {
    if !host_allowed(&shared, &headers) {
        return forbidden("unknown Host");
    }
    let presets: serde_json::Map<String, serde_json::Value> = Arm::PRESET_NAMES
        .iter()
        .filter_map(|n| Arm::preset_named(n).map(|a| (n.to_string(), arm_json(&a))))
        .collect();
    Json(json!({
        "arm": arm_json(&shared.options.arm),
        "presets": presets,
        "scenario": shared.options.scenario,
        "limits": {
            "max_message_bytes": session::MAX_MESSAGE_BYTES,
            "rate_per_second": session::RATE_PER_SECOND,
            "speed": protocol::SPEED_RANGE,
            "frame_rate": live::FRAME_RATE,
        },
    }))
    .into_response()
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
        "rotor_inertia": a.rotor_inertia(),
        "gear_ratio": a.gear_ratio(),
        "torque_limit": a.torque_limit(),
        "actuated": a.actuated(),
        "link1": link(a.link1()),
        "link2": link(a.link2()),
    })
}

async fn ws(
    AxState(shared): AxState<Arc<Shared>>,
    headers: HeaderMap,
    upgrade: WebSocketUpgrade,
) -> Response {
    if !host_allowed(&shared, &headers) {
        return forbidden("unknown Host");
    }
    if !origin_allowed(shared.addr, &headers) {
        return forbidden("WebSocket from a foreign Origin refused");
    }
    if shared.sessions.fetch_add(1, Ordering::SeqCst) >= MAX_SESSIONS {
        shared.sessions.fetch_sub(1, Ordering::SeqCst);
        return (StatusCode::SERVICE_UNAVAILABLE, "too many sessions").into_response();
    }
    let guard = SessionGuard(shared.clone());
    upgrade
        .max_message_size(session::MAX_MESSAGE_BYTES)
        .max_frame_size(session::MAX_MESSAGE_BYTES)
        .on_upgrade(move |socket| async move {
            let s = &guard.0;
            session::serve(socket, s.options.arm.clone(), s.shutdown.clone()).await;
            drop(guard);
        })
}

/// Counts a session while it lives (also when an upgrade fails and the closure is dropped).
struct SessionGuard(Arc<Shared>);

impl Drop for SessionGuard {
    fn drop(&mut self) {
        self.0.sessions.fetch_sub(1, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(header::HeaderName, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(k.clone(), v.parse().expect("a header value"));
        }
        h
    }

    #[test]
    fn loopback_accepts_only_its_own_origins_and_hosts() {
        let addr: SocketAddr = ([127, 0, 0, 1], 4000).into();
        for o in [
            "http://127.0.0.1:4000",
            "http://localhost:4000",
            "http://[::1]:4000",
        ] {
            assert!(
                origin_allowed(addr, &headers(&[(header::ORIGIN, o)])),
                "{o}"
            );
        }
        for o in [
            "http://127.0.0.1:4001",
            "http://evil.example",
            "https://127.0.0.1:4000",
            "http://127.0.0.1:4000.evil.example",
            "null",
        ] {
            assert!(
                !origin_allowed(addr, &headers(&[(header::ORIGIN, o)])),
                "{o}"
            );
        }
        assert!(
            origin_allowed(addr, &HeaderMap::new()),
            "no Origin: not a browser"
        );
        assert!(host_ok(addr, &headers(&[(header::HOST, "localhost:4000")])));
        assert!(!host_ok(
            addr,
            &headers(&[(header::HOST, "evil.example:4000")])
        ));
    }

    #[test]
    fn another_host_accepts_the_origin_of_its_host_header() {
        let addr: SocketAddr = ([192, 0, 2, 7], 4000).into();
        let same = headers(&[
            (header::HOST, "192.0.2.7:4000"),
            (header::ORIGIN, "http://192.0.2.7:4000"),
        ]);
        assert!(origin_allowed(addr, &same));
        let other = headers(&[
            (header::HOST, "192.0.2.7:4000"),
            (header::ORIGIN, "http://evil.example"),
        ]);
        assert!(!origin_allowed(addr, &other));
        assert!(host_ok(
            addr,
            &headers(&[(header::HOST, "lab.example:4000")])
        ));
    }
}
