//! Hostile and heavy clients: an oversized message, a flood, fifty live runs at once, a
//! slow reader. Loopback only.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{hold_scenario, Client, Lab};
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;
use tokio_tungstenite::tungstenite::Message;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_oversized_message_closes_with_1009_and_others_are_unaffected() {
    let s = Lab::start();
    let mut other = s.client().await;
    other
        .ask(
            json!({"cmd":"run","scenario":hold_scenario([0.2, 0.4], 600.0)}),
            1,
        )
        .await;
    let mut c = s.client().await;
    let big = format!(
        "{{\"cmd\":\"arm\",\"toml\":\"{}\"}}",
        "x".repeat(10 * 1024 * 1024)
    );
    let _ = c.ws.send(Message::text(big)).await;
    let mut code = None;
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        match tokio::time::timeout(Duration::from_secs(5), c.ws.next()).await {
            Ok(Some(Ok(Message::Close(Some(f))))) => {
                code = Some(f.code);
                break;
            }
            Ok(Some(Ok(_))) => continue,
            _ => break,
        }
    }
    assert_eq!(code, Some(CloseCode::Size));
    // The other session still streams.
    let a = other.frame().await;
    let b = other.frame().await;
    assert!(b["t"].as_f64().unwrap() > a["t"].as_f64().unwrap());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flood_of_10000_messages_is_answered_or_rate_limited() {
    let s = Lab::start();
    let c = s.client().await;
    let mut other = s.client().await;
    let (mut tx, mut rx) = c.ws.split();
    const N: i64 = 10_000;
    let sender = tokio::spawn(async move {
        for i in 0..N {
            let m = json!({"cmd":"pose","q":[0.1, 0.2],"id":i}).to_string();
            tx.feed(Message::text(m)).await.unwrap();
        }
        tx.flush().await.unwrap();
        tx
    });
    // Meanwhile another session is served.
    let t = Instant::now();
    let v = other.ask(json!({"cmd":"pose","q":[0.5, 0.5]}), 1).await;
    assert_eq!(v["type"], "state");
    assert!(t.elapsed() < Duration::from_secs(5));
    let (mut states, mut limited) = (0, 0);
    for _ in 0..N {
        let m = tokio::time::timeout(Duration::from_secs(20), rx.next())
            .await
            .unwrap()
            .unwrap()
            .unwrap();
        let v: Value = serde_json::from_str(m.to_text().unwrap()).unwrap();
        match v["type"].as_str() {
            Some("state") => states += 1,
            Some("error") => {
                assert!(v["message"].as_str().unwrap().contains("rate limit"));
                limited += 1
            }
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(states + limited, N);
    assert!(limited > 0, "the rate cap acted");
    assert!(states >= 400, "the burst was served: {states}");
    // After a pause the session answers again.
    let tx = sender.await.unwrap();
    let mut c = Client {
        ws: tx.reunite(rx).unwrap(),
    };
    tokio::time::sleep(Duration::from_millis(500)).await;
    let v = c.ask(json!({"cmd":"pose","q":[0.3, 0.3]}), N + 1).await;
    assert_eq!(v["type"], "state");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_clients_each_get_60_frames_per_second() {
    let s = Lab::start();
    const CLIENTS: usize = 50;
    const WINDOW: Duration = Duration::from_secs(3);
    let mut tasks = Vec::new();
    let url = s.ws_url();
    for k in 0..CLIENTS {
        let url = url.clone();
        tasks.push(tokio::spawn(async move {
            let (ws, _) = tokio_tungstenite::connect_async(url).await.unwrap();
            let mut c = Client { ws };
            let q = [0.01 * k as f64, 1.0];
            c.ask(json!({"cmd":"run","scenario":hold_scenario(q, 600.0)}), 1)
                .await;
            let first = c.frame().await;
            let start = Instant::now();
            let mut n = 0u32;
            let mut last = first.clone();
            while start.elapsed() < WINDOW {
                last = c.frame().await;
                n += 1;
            }
            let wall = start.elapsed().as_secs_f64();
            let sim = last["t"].as_f64().unwrap() - first["t"].as_f64().unwrap();
            (n as f64 / wall, sim / wall)
        }));
    }
    let mut rates = Vec::new();
    for t in tasks {
        rates.push(t.await.unwrap());
    }
    let worst = rates.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
    let slowest = rates.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
    eprintln!("50 clients: worst {worst:.1} frames/s, slowest simulated/wall time {slowest:.2}");
    assert!(worst >= 60.0, "worst client {worst} frames/s");
    assert!(slowest > 0.8, "simulated time kept up: {slowest}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_reader_skips_frames_instead_of_queueing_them() {
    let s = Lab::start();
    // A client with a tiny receive buffer that stops reading for 3 s.
    let sock = tokio::net::TcpSocket::new_v4().unwrap();
    sock.set_recv_buffer_size(4096).unwrap();
    let stream = sock.connect(([127, 0, 0, 1], s.port).into()).await.unwrap();
    let (mut ws, _) = tokio_tungstenite::client_async(s.ws_url(), stream)
        .await
        .unwrap();
    let run = json!({"cmd":"run","scenario":hold_scenario([0.2, 0.4], 600.0),"id":1});
    ws.send(Message::text(run.to_string())).await.unwrap();
    tokio::time::sleep(Duration::from_secs(3)).await;
    // Read what is in flight, then on: with latest-wins the stream jumps over the stall;
    // a queue would replay every frame of it in order.
    let mut times = Vec::new();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(2) && times.len() < 1000 {
        let m = tokio::time::timeout(Duration::from_secs(5), ws.next())
            .await
            .unwrap()
            .unwrap()
            .unwrap();
        if let Message::Text(t) = m {
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            times.push(v["t"].as_f64().unwrap());
        }
    }
    let gap = times.windows(2).map(|w| w[1] - w[0]).fold(0.0f64, f64::max);
    assert!(
        gap > 1.0,
        "no frames skipped: largest gap {gap} s in {} frames",
        times.len()
    );
    assert!(times.windows(2).all(|w| w[1] >= w[0]), "in order");
}
