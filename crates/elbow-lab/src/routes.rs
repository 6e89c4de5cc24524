//! The router and its handlers: the page, its assets, health, set-up, the WebSocket.
//! Every handler checks the request's `Host` first (access.rs).

use crate::access::Access;
use crate::{arm_json, assets, live, protocol, session, Limits};
use axum::extract::ws::WebSocketUpgrade;
use axum::extract::State as AxState;
use axum::http::{HeaderMap, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use elbow::Arm;
use serde_json::json;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use tokio::sync::watch;

/// What every handler reads.
pub(crate) struct Shared {
    pub arm: Arm,
    pub scenario: Option<String>,
    pub access: Access,
    pub limits: Limits,
    /// Live WebSocket sessions.
    pub sessions: Arc<AtomicUsize>,
    /// Turns true when the server stops.
    pub stopping: watch::Receiver<bool>,
}

pub(crate) fn router(shared: Arc<Shared>) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/assets/{name}", get(asset))
        .route("/api/health", get(health))
        .route("/api/setup", get(setup))
        .route("/ws", get(ws))
        .fallback(not_found)
        .with_state(shared)
}

fn forbidden(why: &'static str) -> Response {
    (StatusCode::FORBIDDEN, why).into_response()
}

fn unknown_host() -> Response {
    forbidden("unknown Host: this server answers to its own address (elbow lab --allow-origin adds a name)")
}

async fn index(AxState(shared): AxState<Arc<Shared>>, headers: HeaderMap) -> Response {
    if !shared.access.request_allowed(&headers) {
        return unknown_host();
    }
    assets::response("index.html")
}

async fn asset(
    AxState(shared): AxState<Arc<Shared>>,
    headers: HeaderMap,
    axum::extract::Path(name): axum::extract::Path<String>,
) -> Response {
    if !shared.access.request_allowed(&headers) {
        return unknown_host();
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
    if !shared.access.request_allowed(&headers) {
        return unknown_host();
    }
    Json(json!({ "ok": true, "version": env!("CARGO_PKG_VERSION") })).into_response()
}

/// The arm new sessions start with, the presets, the scenario given on the command line,
/// and the limits a page must keep to.
async fn setup(AxState(shared): AxState<Arc<Shared>>, headers: HeaderMap) -> Response {
    if !shared.access.request_allowed(&headers) {
        return unknown_host();
    }
    let presets: serde_json::Map<String, serde_json::Value> = Arm::PRESET_NAMES
        .iter()
        .filter_map(|n| Arm::preset_named(n).map(|a| (n.to_string(), arm_json(&a))))
        .collect();
    Json(json!({
        "arm": arm_json(&shared.arm),
        "presets": presets,
        "scenario": shared.scenario,
        "limits": {
            "max_message_bytes": session::MAX_MESSAGE_BYTES,
            "rate_per_second": session::RATE_PER_SECOND,
            "speed": protocol::SPEED_RANGE,
            "frame_rate": live::FRAME_RATE,
            "idle_seconds": shared.limits.session_idle.as_secs_f64(),
        },
    }))
    .into_response()
}

async fn ws(
    AxState(shared): AxState<Arc<Shared>>,
    headers: HeaderMap,
    upgrade: WebSocketUpgrade,
) -> Response {
    if !shared.access.request_allowed(&headers) {
        return unknown_host();
    }
    if !shared.access.origin_allowed(&headers) {
        return forbidden("WebSocket from a foreign Origin refused");
    }
    if shared.sessions.fetch_add(1, Ordering::SeqCst) >= shared.limits.max_sessions {
        shared.sessions.fetch_sub(1, Ordering::SeqCst);
        return (
            StatusCode::SERVICE_UNAVAILABLE,
            "too many sessions; idle ones close after a minute, try again then",
        )
            .into_response();
    }
    let guard = SessionGuard(shared.clone());
    upgrade
        .max_message_size(session::MAX_MESSAGE_BYTES)
        .max_frame_size(session::MAX_MESSAGE_BYTES)
        .on_upgrade(move |socket| async move {
            let s = &guard.0;
            let context = session::Context {
                arm: s.arm.clone(),
                stopping: s.stopping.clone(),
                limits: s.limits,
            };
            session::serve(socket, context).await;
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
