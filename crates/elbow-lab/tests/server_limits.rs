//! Issue 20, items 1–5: a server that cannot be held down. Half-sent requests meet a
//! deadline, a stop ends within a second whatever the clients do, idle sessions make room,
//! the Host and Origin checks hold, a slow reader sees the latest state, an oversized
//! message (also a fragmented one) closes with 1009. Loopback only.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{hold_scenario, http_get, options, Client, Lab};
use elbow_lab::{session, LabOptions, Limits};
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use std::io::{Read, Write};
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::protocol::frame::coding::{CloseCode, Data, OpCode};
use tokio_tungstenite::tungstenite::protocol::frame::Frame;
use tokio_tungstenite::tungstenite::Message;

fn with_limits(limits: Limits) -> LabOptions {
    LabOptions {
        limits,
        ..options()
    }
}

/// A TCP connection that sent half a request head and nothing more. Past the server's
/// connection limit the server may reset it before the write: that connection then holds
/// nothing, which is what the limit is for, so the write's error is not the test's.
fn half_sent(port: u16) -> std::net::TcpStream {
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    let _ = write!(
        s,
        "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nX-Slow: "
    );
    s
}

/// Whether the server closed `s` (end of stream, or a reset) within `within`.
fn closed_within(s: &mut std::net::TcpStream, within: Duration) -> bool {
    s.set_read_timeout(Some(within)).unwrap();
    let mut buf = [0u8; 4096];
    loop {
        match s.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => continue, // a 408 before the close
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return false,
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => return false,
            Err(_) => return true,
        }
    }
}

/// The close frame a client gets next (skipping other messages), within 10 s.
async fn close_frame(c: &mut Client) -> Option<(CloseCode, String)> {
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        match tokio::time::timeout(Duration::from_secs(10), c.ws.next()).await {
            Ok(Some(Ok(Message::Close(Some(f))))) => return Some((f.code, f.reason.to_string())),
            Ok(Some(Ok(_))) => continue,
            other => {
                eprintln!("no close frame: {other:?}");
                return None;
            }
        }
    }
    None
}

/// Item 1: a request head must arrive within the deadline; so must the next one on a
/// keep-alive connection.
#[test]
fn a_half_sent_request_and_an_idle_keep_alive_meet_the_head_deadline() {
    let lab = Lab::with(with_limits(Limits {
        header_read: Duration::from_millis(300),
        ..Limits::default()
    }));
    let mut s = half_sent(lab.port);
    assert!(
        closed_within(&mut s, Duration::from_secs(3)),
        "a half-sent head holds its connection"
    );
    // One whole request, then silence: closed too.
    let mut k = std::net::TcpStream::connect(("127.0.0.1", lab.port)).unwrap();
    write!(
        k,
        "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n",
        lab.port
    )
    .unwrap();
    assert!(
        closed_within(&mut k, Duration::from_secs(3)),
        "an idle keep-alive holds its connection"
    );
}

/// Item 1: more half-sent connections than the server takes, and `/api/health` is served
/// again once their deadline passes.
#[test]
fn connections_come_back_once_half_sent_ones_expire() {
    let lab = Lab::with(with_limits(Limits {
        header_read: Duration::from_millis(500),
        max_connections: 20,
        ..Limits::default()
    }));
    let held: Vec<_> = (0..40).map(|_| half_sent(lab.port)).collect();
    std::thread::sleep(Duration::from_millis(100));
    let start = Instant::now();
    let served = loop {
        let (code, _) = http_get(lab.port, "/api/health", None);
        if code == 200 || start.elapsed() > Duration::from_secs(5) {
            break code == 200;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(
        served,
        "health not served within 5 s of 40 half-sent connections"
    );
    drop(held);
}

/// Item 1: the stop ends within a second with half-sent requests, a WebSocket client that
/// reads nothing while its run streams, an idle one and a running one; both of these are
/// told 1001.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stop_ends_within_a_second_whatever_clients_do() {
    let mut lab = Lab::start();
    let held: Vec<_> = (0..20).map(|_| half_sent(lab.port)).collect();
    let sock = tokio::net::TcpSocket::new_v4().unwrap();
    sock.set_recv_buffer_size(4096).unwrap();
    let stream = sock
        .connect(([127, 0, 0, 1], lab.port).into())
        .await
        .unwrap();
    let (mut deaf, _) = tokio_tungstenite::client_async(lab.ws_url(), stream)
        .await
        .unwrap();
    let run = json!({"cmd":"run","scenario":hold_scenario([0.2, 0.4], 600.0),"id":1});
    deaf.send(Message::text(run.to_string())).await.unwrap();
    // A flood of statics replies (each with an SVG) fills its buffers.
    for i in 0..300 {
        let m = json!({"cmd":"statics","q":[0.1, 0.2],"force":[1.0, 2.0],"id":i + 2});
        deaf.send(Message::text(m.to_string())).await.unwrap();
    }
    let mut idle = lab.client().await;
    let mut running = lab.client().await;
    running
        .ask(
            json!({"cmd":"run","scenario":hold_scenario([0.2, 0.4], 600.0)}),
            1,
        )
        .await;
    // Both read on, as a page does (and so answer the frame window's Pings at once: a
    // Pong left unsent meets a closed socket).
    let idle = tokio::spawn(async move { close_frame(&mut idle).await });
    let running = tokio::spawn(async move { close_frame(&mut running).await });
    tokio::time::sleep(Duration::from_millis(500)).await;
    let took = tokio::task::spawn_blocking(move || lab.stop())
        .await
        .unwrap();
    let took = took.expect("the server stopped");
    assert!(took < Duration::from_secs(1), "the stop took {took:?}");
    for (name, c) in [("idle", idle), ("running", running)] {
        let got = c.await.unwrap();
        let (code, _) = got.unwrap_or_else(|| panic!("{name}: no close frame"));
        assert_eq!(code, CloseCode::Away, "{name}");
    }
    drop(held);
}

/// Item 2: sessions with no message and nothing running close after the idle limit with a
/// reason; one whose simulation runs stays; a new client is served once idle ones are gone.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_sessions_close_with_a_reason_and_make_room() {
    let lab = Lab::with(with_limits(Limits {
        session_idle: Duration::from_millis(600),
        max_sessions: 3,
        ..Limits::default()
    }));
    let mut busy = lab.client().await;
    busy.ask(
        json!({"cmd":"run","scenario":hold_scenario([0.2, 0.4], 600.0)}),
        1,
    )
    .await;
    let mut a = lab.client().await;
    let mut b = lab.client().await;
    let full = tokio_tungstenite::connect_async(lab.ws_url())
        .await
        .unwrap_err();
    assert!(full.to_string().contains("503"), "{full}");
    // A message keeps a session open a while longer.
    tokio::time::sleep(Duration::from_millis(300)).await;
    b.ask(json!({"cmd":"pose","q":[0.1, 0.2]}), 1).await;
    let (code, reason) = close_frame(&mut a).await.expect("the idle session closes");
    assert_eq!(code, CloseCode::from(session::CLOSE_IDLE));
    assert!(
        reason.contains("idle") && reason.contains("0.6 s"),
        "{reason}"
    );
    // b has not been idle long enough yet: it answers.
    b.ask(json!({"cmd":"pose","q":[0.1, 0.3]}), 2).await;
    // The room is there: a new client is served.
    let start = Instant::now();
    let mut fresh = loop {
        match tokio_tungstenite::connect_async(lab.ws_url()).await {
            Ok((ws, _)) => break Client { ws },
            Err(e) if start.elapsed() < Duration::from_secs(3) => {
                let _ = e;
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
            Err(e) => panic!("no room within 3 s: {e}"),
        }
    };
    fresh.ask(json!({"cmd":"pose","q":[0.1, 0.2]}), 1).await;
    // The running session outlived the idle limit and still streams (past the frames the
    // window held while it was not read).
    let f = loop {
        let f = busy.frame().await;
        if f["t"].as_f64().unwrap() > 0.6 {
            break f;
        }
    };
    assert_eq!(f["sim"], "running");
}

/// Item 3: names the user allows are served as Host and Origin; others are refused.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_allowed_name_is_served_and_a_foreign_one_refused() {
    let lab = Lab::with(LabOptions {
        allow_origins: vec!["lab.example".into()],
        ..options()
    });
    let port = lab.port;
    let (code, _) = http_get(port, "/api/health", Some(&format!("lab.example:{port}")));
    assert_eq!(code, 200);
    let (code, _) = http_get(port, "/", Some(&format!("evil.example:{port}")));
    assert_eq!(code, 403);
    for (origin, ok) in [
        (format!("http://lab.example:{port}"), true),
        (format!("http://evil.example:{port}"), false),
    ] {
        let mut req = lab.ws_url().into_client_request().unwrap();
        req.headers_mut().insert("Origin", origin.parse().unwrap());
        let got = tokio_tungstenite::connect_async(req).await;
        assert_eq!(got.is_ok(), ok, "{origin}");
    }
    // Host = Origin = a foreign name (DNS rebinding) on the WebSocket: refused.
    let mut req = lab.ws_url().into_client_request().unwrap();
    let evil = format!("evil.example:{port}");
    req.headers_mut().insert("Host", evil.parse().unwrap());
    req.headers_mut()
        .insert("Origin", format!("http://{evil}").parse().unwrap());
    let err = tokio_tungstenite::connect_async(req).await.unwrap_err();
    assert!(err.to_string().contains("403"), "{err}");
}

/// Item 4: a client reading 5 messages per second sees states at most a second old, not
/// a backlog that grows (it reached 28.6 s after 30 s when frames queued in the kernel).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_reader_gets_the_latest_state_not_a_backlog() {
    let lab = Lab::start();
    let mut c = lab.client().await;
    c.ask(
        json!({"cmd":"run","scenario":hold_scenario([0.2, 0.4], 600.0)}),
        1,
    )
    .await;
    let started = Instant::now();
    let mut worst: f64 = 0.0;
    let mut last = 0.0;
    while started.elapsed() < Duration::from_secs(6) {
        let f = c.frame().await;
        let age = started.elapsed().as_secs_f64() - f["t"].as_f64().unwrap();
        last = age;
        if started.elapsed() > Duration::from_secs(2) {
            worst = worst.max(age);
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    eprintln!("slow reader: worst age {worst:.2} s, last {last:.2} s");
    assert!(worst < 1.0, "states up to {worst} s old");
}

/// Item 5: a message over the limit sent as fragments gets 1009 too, with a reason.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fragmented_message_over_the_limit_closes_with_1009() {
    let lab = Lab::start();
    let mut c = lab.client().await;
    let half = session::MAX_MESSAGE_BYTES / 2 + 1024;
    let first = Frame::message(vec![b' '; half], OpCode::Data(Data::Text), false);
    let rest = Frame::message(vec![b' '; half], OpCode::Data(Data::Continue), true);
    let _ = c.ws.send(Message::Frame(first)).await;
    let _ = c.ws.send(Message::Frame(rest)).await;
    let (code, reason) = close_frame(&mut c).await.expect("a close frame");
    assert_eq!(code, CloseCode::Size);
    assert!(reason.contains("262144"), "{reason}");
}

/// Item 15: a run's end is one last `state` (`failed`), then the `error` with the run's id,
/// then nothing; a completed run ends with one `completed` state.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_ends_with_one_last_state_then_its_error_with_the_run_id() {
    let lab = Lab::start();
    let mut c = lab.client().await;
    let diverging = "duration = 10.0\ndt = 0.05\nintegrator = \"euler\"\n[initial]\nq = [0.3, 0.5]\n[controller]\nkind = \"pd\"\nkp = 1e7\nkd = 0.0\ntarget = [0.0, 0.0]\n";
    let completing = hold_scenario([0.2, 0.4], 0.3);
    for (id, text, last) in [
        (41, diverging, "failed"),
        (42, completing.as_str(), "completed"),
    ] {
        c.send(json!({"cmd":"run","scenario":text,"id":id})).await;
        let mut seen: Vec<Value> = Vec::new();
        // Until 0.5 s of quiet: the run is over.
        while let Ok(v) = tokio::time::timeout(Duration::from_millis(500), c.recv()).await {
            seen.push(v);
        }
        let ends: Vec<usize> = (0..seen.len())
            .filter(|&i| seen[i]["type"] == "state" && seen[i]["sim"] == last)
            .collect();
        assert_eq!(ends.len(), 1, "one last state: {seen:?}");
        let end = ends[0];
        assert!(seen[end].get("id").is_none(), "{}", seen[end]);
        let after: Vec<&Value> = seen[end + 1..].iter().collect();
        if last == "failed" {
            assert_eq!(
                after.len(),
                1,
                "only the error after the last state: {after:?}"
            );
            assert_eq!(after[0]["type"], "error");
            assert_eq!(after[0]["id"], json!(id));
            assert!(after[0]["message"].as_str().unwrap().contains("diverged"));
        } else {
            assert!(after.is_empty(), "nothing after the last state: {after:?}");
        }
        assert!(seen[..end]
            .iter()
            .all(|v| v["type"] == "state" && v["sim"] == "running"));
    }
}

/// Item 15: numbers in error messages are short (1e300 used to print as 301 digits).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn numbers_in_errors_are_short() {
    let lab = Lab::start();
    let mut c = lab.client().await;
    for (cmd, shows) in [
        (json!({"cmd":"pose","q":[1e300, 0.5]}), "1e300"),
        (json!({"cmd":"push","force":[0.0, -2.5e15]}), "-2.5e15"),
        (json!({"cmd":"speed","factor":1e9}), "1e9"),
    ] {
        let e = c.ask(cmd, 1).await;
        let m = e["message"].as_str().unwrap();
        assert!(m.len() < 160 && m.contains(shows), "{m}");
    }
}
