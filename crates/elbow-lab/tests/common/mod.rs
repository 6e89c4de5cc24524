//! An `elbow lab` server in-process for the tests: `elbow_lab::serve` on a free loopback
//! port, on a runtime of its own (so its load never competes with the test's), stopped on
//! drop; and a WebSocket client speaking the protocol.
#![allow(clippy::unwrap_used, clippy::panic, dead_code)]

use elbow::Arm;
use elbow_lab::{LabOptions, Limits, SimSetup};
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use std::io::{Read, Write};
use std::path::Path;
use std::time::{Duration, Instant};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

/// What `elbow lab` starts with by default: the default arm, no scenario.
pub fn options() -> LabOptions {
    LabOptions {
        arm: Arm::default(),
        scenario: None,
        allow_origins: Vec::new(),
        limits: Limits::default(),
    }
}

/// A scenario's set-up as `elbow simulate` reads it (for comparing a live run with the
/// library's own run).
pub fn setup_of(text: &str) -> SimSetup<'static> {
    elbow_lab::inputs::scenario(text, &Arm::default()).unwrap()
}

/// A server on `127.0.0.1:0`.
pub struct Lab {
    pub port: u16,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    /// When `serve` returned.
    ended: std::sync::mpsc::Receiver<Instant>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Lab {
    pub fn start() -> Lab {
        Lab::with(options())
    }

    pub fn with(options: LabOptions) -> Lab {
        Lab::bound(
            std::net::TcpListener::bind(("127.0.0.1", 0)).unwrap(),
            options,
        )
    }

    /// Serve on an already bound listener.
    pub fn bound(listener: std::net::TcpListener, options: LabOptions) -> Lab {
        listener.set_nonblocking(true).unwrap();
        let port = listener.local_addr().unwrap().port();
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let (etx, erx) = std::sync::mpsc::channel();
        let thread = std::thread::spawn(move || {
            let runtime = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()
                .unwrap();
            runtime.block_on(async move {
                let listener = tokio::net::TcpListener::from_std(listener).unwrap();
                let stop = async move {
                    let _ = rx.await;
                };
                elbow_lab::serve(listener, options, stop).await.unwrap();
            });
            let _ = etx.send(Instant::now());
            runtime.shutdown_timeout(Duration::from_secs(1));
        });
        Lab {
            port,
            stop: Some(tx),
            ended: erx,
            thread: Some(thread),
        }
    }

    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/", self.port)
    }

    pub fn ws_url(&self) -> String {
        format!("ws://127.0.0.1:{}/ws", self.port)
    }

    pub async fn client(&self) -> Client {
        let (ws, _) = tokio_tungstenite::connect_async(self.ws_url())
            .await
            .unwrap();
        Client { ws }
    }

    /// Ask the server to stop; how long `serve` took to return (`None`: not within 10 s).
    pub fn stop(&mut self) -> Option<Duration> {
        let asked = Instant::now();
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        let ended = self.ended.recv_timeout(Duration::from_secs(10)).ok()?;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        Some(ended.saturating_duration_since(asked))
    }
}

impl Drop for Lab {
    fn drop(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
            // A server that does not stop is the test's failure, not a hang of the suite.
            let _ = self.ended.recv_timeout(Duration::from_secs(10));
        }
    }
}

/// A plain HTTP/1.1 GET: (status, headers and body as text); status 0 when the server
/// closed the connection without an answer.
pub fn http_get(port: u16, path: &str, host: Option<&str>) -> (u16, String) {
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let host = host.map_or(format!("127.0.0.1:{port}"), str::to_string);
    let asked = write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    );
    if asked.is_err() {
        return (0, String::new());
    }
    let mut text = String::new();
    let _ = s.read_to_string(&mut text);
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (status, text)
}

/// The JSON body of a GET that must succeed.
pub fn get_json(port: u16, path: &str) -> Value {
    let (code, text) = http_get(port, path, None);
    assert_eq!(code, 200, "{path}: {text}");
    serde_json::from_str(text.split("\r\n\r\n").nth(1).unwrap()).unwrap()
}

pub struct Client {
    pub ws: WebSocketStream<MaybeTlsStream<TcpStream>>,
}

impl Client {
    pub async fn send(&mut self, v: Value) {
        self.ws.send(Message::text(v.to_string())).await.unwrap();
    }

    pub async fn send_text(&mut self, t: &str) {
        self.ws.send(Message::text(t.to_string())).await.unwrap();
    }

    /// The next text message as JSON (panics after 10 s).
    pub async fn recv(&mut self) -> Value {
        loop {
            let m = tokio::time::timeout(Duration::from_secs(10), self.ws.next())
                .await
                .expect("a message within 10 s")
                .expect("the connection is open")
                .expect("a valid frame");
            match m {
                Message::Text(t) => return serde_json::from_str(t.as_str()).unwrap(),
                Message::Close(c) => panic!("closed: {c:?}"),
                _ => {}
            }
        }
    }

    /// The next message with this `id`, skipping stream frames and others.
    pub async fn reply(&mut self, id: i64) -> Value {
        loop {
            let v = self.recv().await;
            if v["id"] == json!(id) {
                return v;
            }
        }
    }

    /// Send `cmd` with `id` and return the first reply with that id.
    pub async fn ask(&mut self, mut cmd: Value, id: i64) -> Value {
        cmd["id"] = json!(id);
        self.send(cmd).await;
        self.reply(id).await
    }

    /// The next stream frame of a live simulation (a `state` with no id).
    pub async fn frame(&mut self) -> Value {
        loop {
            let v = self.recv().await;
            if v["type"] == "state" && v.get("id").is_none() {
                return v;
            }
        }
    }
}

pub fn v2(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

pub fn close(a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
    (a[0] - b[0]).abs() <= tol && (a[1] - b[1]).abs() <= tol
}

/// `tau` of `elbow statics Q1 Q2 --force FX FY [--with-gravity]`: the library call it prints.
pub fn statics_tau(arm: &Arm, q: [f64; 2], f: [f64; 2], with_gravity: bool) -> [f64; 2] {
    elbow::statics::joint_torques(arm, q, f, with_gravity).unwrap()
}

/// A live run with gravity compensation from `q`: the arm stays put until pushed.
pub fn hold_scenario(q: [f64; 2], duration: f64) -> String {
    format!(
        "duration = {duration:?}\ndt = 1e-3\n[initial]\nq = [{:?}, {:?}]\n[controller]\nkind = \"gravity_compensation\"\n",
        q[0], q[1]
    )
}

/// A shipped file's text (`scenarios/REL`).
pub fn shipped(rel: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(rel),
    )
    .unwrap()
}
