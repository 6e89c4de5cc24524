//! The accept loop: each connection served by hyper with a deadline for its request head
//! (which also bounds an idle keep-alive connection), and a shutdown that ends within
//! [`Limits::shutdown_grace`](crate::Limits) whatever the clients do.
//!
//! `axum::serve` has neither: a client that sends half a request holds it, and its graceful
//! shutdown waits for every connection to finish (issue 20, item 1).

use crate::Limits;
use axum::Router;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;
use tokio::task::JoinSet;
use tokio::time::Instant;

/// Most HTTP connections at once by default (WebSocket sessions are counted apart); more are
/// closed as soon as they are accepted. Every one of them is freed by its head deadline.
pub const MAX_CONNECTIONS: usize = 512;

/// Kernel send buffer per connection (bytes; Linux doubles it). Small on purpose: with the
/// frame window (session.rs) little is ever in flight, and a reply burst to a client that
/// does not read blocks its session, not the machine.
pub const SEND_BUFFER_BYTES: usize = 32 * 1024;

/// Accept until `stop` resolves; then tell every session to close (`stopping`), wait at most
/// `limits.shutdown_grace` for connections and sessions to end, drop what is left, return.
pub(crate) async fn accept_loop(
    listener: TcpListener,
    app: Router,
    limits: Limits,
    sessions: Arc<AtomicUsize>,
    stopping: watch::Sender<bool>,
    stop: impl std::future::Future<Output = ()>,
) {
    let mut conns = JoinSet::new();
    tokio::pin!(stop);
    loop {
        tokio::select! {
            _ = &mut stop => break,
            accepted = listener.accept() => match accepted {
                Ok((tcp, _)) if conns.len() < limits.max_connections => {
                    tune(&tcp);
                    conns.spawn(connection(tcp, app.clone(), limits.header_read, stopping.subscribe()));
                }
                Ok(_) => {} // dropped: closed at once
                // Out of descriptors (EMFILE) and the like: the head deadlines free some soon;
                // do not spin meanwhile.
                Err(_) => tokio::time::sleep(Duration::from_millis(50)).await,
            },
            Some(_) = conns.join_next(), if !conns.is_empty() => {}
        }
    }
    drop(listener);
    let _ = stopping.send(true);
    let deadline = Instant::now() + limits.shutdown_grace;
    let _ = tokio::time::timeout_at(deadline, async {
        while conns.join_next().await.is_some() {}
    })
    .await;
    conns.abort_all();
    while sessions.load(Ordering::SeqCst) > 0 && Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

fn tune(tcp: &TcpStream) {
    let _ = tcp.set_nodelay(true);
    let _ = socket2::SockRef::from(tcp).set_send_buffer_size(SEND_BUFFER_BYTES);
}

/// One HTTP/1.1 connection, upgraded to a WebSocket when asked (the session then runs in a
/// task of its own and this one ends).
async fn connection(
    tcp: TcpStream,
    app: Router,
    header_read: Duration,
    mut stopping: watch::Receiver<bool>,
) {
    let conn = http1::Builder::new()
        .timer(TokioTimer::new())
        .header_read_timeout(header_read)
        .serve_connection(TokioIo::new(tcp), TowerToHyperService::new(app))
        .with_upgrades();
    tokio::pin!(conn);
    tokio::select! {
        _ = conn.as_mut() => {}
        _ = crate::stopped(&mut stopping) => {
            // Finish a response in flight; the accept loop drops what does not end in time.
            conn.as_mut().graceful_shutdown();
            let _ = conn.await;
        }
    }
}
