//! `elbow lab` as a command: the built binary's first line, its flags (`--host`, `--arm`,
//! `SCENARIO`), SIGTERM, and agreement with the other subcommands (`elbow statics`,
//! `elbow draw fbd`, `elbow simulate`). The protocol itself is elbow-lab's own tests'
//! (crates/elbow-lab/tests/), which run the server in-process.
#![cfg(feature = "lab")]
#![allow(clippy::unwrap_used, clippy::panic, dead_code)]

use elbow::kinematics::forward_kinematics;
use elbow::Arm;
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, Command, Stdio};
use std::time::Duration;
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

/// A running `elbow lab`: started on a free loopback port, stopped on drop.
struct Server {
    child: Child,
    port: u16,
    first_line: String,
}

impl Server {
    fn start(extra: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_elbow"))
            .args(["lab", "--port", "0", "--no-open"])
            .args(extra)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut out = BufReader::new(child.stdout.take().unwrap());
        let mut first_line = String::new();
        out.read_line(&mut first_line).unwrap();
        let first_line = first_line.trim_end_matches('\n').to_string();
        let port = first_line
            .strip_prefix("elbow lab: http://127.0.0.1:")
            .and_then(|r| r.strip_suffix('/'))
            .unwrap_or_else(|| panic!("first line: {first_line:?}"))
            .parse()
            .unwrap();
        // Keep draining stdout so the server never blocks on a full pipe.
        std::thread::spawn(move || {
            let mut sink = Vec::new();
            let _ = out.read_to_end(&mut sink);
        });
        Server {
            child,
            port,
            first_line,
        }
    }

    fn url(&self) -> String {
        format!("http://127.0.0.1:{}/", self.port)
    }

    fn ws_url(&self) -> String {
        format!("ws://127.0.0.1:{}/ws", self.port)
    }

    async fn client(&self) -> Client {
        let (ws, _) = tokio_tungstenite::connect_async(self.ws_url())
            .await
            .unwrap();
        Client { ws }
    }

    /// Send SIGTERM and wait (bounded) for the exit status.
    fn terminate(&mut self) -> std::process::ExitStatus {
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        for _ in 0..100 {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("the server did not stop within 5 s of SIGTERM");
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A plain HTTP/1.1 GET: (status, headers and body as text).
fn http_get(port: u16, path: &str, host: Option<&str>) -> (u16, String) {
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let host = host.map_or(format!("127.0.0.1:{port}"), str::to_string);
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut text = String::new();
    let _ = s.read_to_string(&mut text);
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (status, text)
}

struct Client {
    ws: WebSocketStream<MaybeTlsStream<TcpStream>>,
}

impl Client {
    async fn send(&mut self, v: Value) {
        self.ws.send(Message::text(v.to_string())).await.unwrap();
    }

    async fn send_text(&mut self, t: &str) {
        self.ws.send(Message::text(t.to_string())).await.unwrap();
    }

    /// The next text message as JSON (panics after 10 s).
    async fn recv(&mut self) -> Value {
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
    async fn reply(&mut self, id: i64) -> Value {
        loop {
            let v = self.recv().await;
            if v["id"] == json!(id) {
                return v;
            }
        }
    }

    /// Send `cmd` with `id` and return the first reply with that id.
    async fn ask(&mut self, mut cmd: Value, id: i64) -> Value {
        cmd["id"] = json!(id);
        self.send(cmd).await;
        self.reply(id).await
    }

    /// The next stream frame of a live simulation (a `state` with no id).
    async fn frame(&mut self) -> Value {
        loop {
            let v = self.recv().await;
            if v["type"] == "state" && v.get("id").is_none() {
                return v;
            }
        }
    }
}

fn v2(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

fn close(a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
    (a[0] - b[0]).abs() <= tol && (a[1] - b[1]).abs() <= tol
}

/// `elbow ARGS --json`, which must succeed, as JSON.
fn elbow_json(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// `tau` of `elbow statics Q1 Q2 --force FX FY [--with-gravity]`.
fn elbow_statics(q: [f64; 2], f: [f64; 2], with_gravity: bool) -> [f64; 2] {
    let (q1, q2, fx, fy) = (
        q[0].to_string(),
        q[1].to_string(),
        f[0].to_string(),
        f[1].to_string(),
    );
    let mut args = vec!["statics", &q1, &q2, "--force", &fx, &fy];
    if with_gravity {
        args.push("--with-gravity");
    }
    v2(&elbow_json(&args)["tau"])
}

/// A live run with gravity compensation from `q`: the arm stays put until pushed.
fn hold_scenario(q: [f64; 2], duration: f64) -> String {
    format!(
        "duration = {duration:?}\ndt = 1e-3\n[initial]\nq = [{:?}, {:?}]\n[controller]\nkind = \"gravity_compensation\"\n",
        q[0], q[1]
    )
}

#[test]
fn the_first_line_is_the_address() {
    let s = Server::start(&[]);
    assert_eq!(s.first_line, format!("elbow lab: {}", s.url()));
    let (code, _) = http_get(s.port, "/api/health", None);
    assert_eq!(code, 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lab_statics_are_elbow_statics_and_its_fbd_is_elbow_draw_fbd() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let (q, f) = ([0.4, 1.3], [12.5, -7.0]);
    let v = c.ask(json!({"cmd":"statics","q":q,"force":f}), 1).await;
    assert_eq!(v["type"], "statics");
    assert_eq!(v2(&v["tau"]), elbow_statics(q, f, false));
    assert_eq!(v2(&v["total"]), elbow_statics(q, f, true));
    let svg = v["fbd_svg"].as_str().unwrap();
    // The same picture `elbow draw fbd` writes.
    let dir = std::env::temp_dir().join(format!("elbow-lab-fbd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("fbd.svg");
    let status = Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args([
            "draw",
            "fbd",
            &q[0].to_string(),
            &q[1].to_string(),
            "--force",
        ])
        .args([f[0].to_string(), f[1].to_string()])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(status.status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), svg);
    let _ = std::fs::remove_dir_all(&dir);
    // At rest the torque shown holds the pose: g(q), as `elbow statics 0 force` with gravity.
    let q = [0.3, -1.1];
    let v = c.ask(json!({"cmd":"pose","q":q}), 2).await;
    let g = elbow_statics(q, [0.0, 0.0], true);
    assert!(close(v2(&v["tau"]), g, 1e-12));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_ends_where_elbow_simulate_ends() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/spring-damped.toml"),
    )
    .unwrap()
    .replace("duration = 10.0", "duration = 1.5");
    let dir = std::env::temp_dir().join(format!("elbow-lab-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("s.toml");
    std::fs::write(&file, &text).unwrap();
    let sim = elbow_json(&[
        "simulate",
        file.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
        "--no-plots",
        "--quiet",
    ]);
    c.ask(json!({"cmd":"speed","factor":50.0}), 1).await;
    c.ask(json!({"cmd":"run","scenario":text}), 2).await;
    let last = loop {
        let f = c.frame().await;
        if f["sim"] != "running" {
            break f;
        }
    };
    assert_eq!(last["sim"], "completed");
    assert!((last["t"].as_f64().unwrap() - 1.5).abs() < 1e-9);
    let want = v2(&sim["final_state"]["q"]);
    assert!(
        close(v2(&last["q"]), want, 1e-9),
        "{} vs {want:?}",
        last["q"]
    );
    let _ = std::fs::remove_dir_all(&dir);
    // After the end, sim commands explain themselves.
    let e = c.ask(json!({"cmd":"resume"}), 3).await;
    assert_eq!(e["type"], "error");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_closes_sessions_and_exits_cleanly() {
    let mut s = Server::start(&[]);
    let mut c = s.client().await;
    c.ask(
        json!({"cmd":"run","scenario":hold_scenario([0.2, 0.4], 600.0)}),
        1,
    )
    .await;
    let status = s.terminate();
    assert!(status.success(), "{status:?}");
    let mut code = None;
    while let Ok(Some(m)) = tokio::time::timeout(Duration::from_secs(5), c.ws.next()).await {
        if let Ok(Message::Close(Some(f))) = m {
            code = Some(f.code);
            break;
        }
    }
    assert_eq!(code, Some(CloseCode::Away));
}

#[test]
fn a_bad_scenario_fails_before_listening_and_host_is_honoured() {
    let dir = std::env::temp_dir().join(format!("elbow-lab-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "duration = 1.0\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args(["lab", "--no-open", "--port", "0"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    assert!(String::from_utf8_lossy(&out.stderr).contains("dt"));
    // --host: another loopback address (a non-loopback one is not tried: tests stay local).
    let mut child = Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args(["lab", "--no-open", "--port", "0", "--host", "127.0.0.2"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(child.stdout.take().unwrap()),
        &mut line,
    )
    .unwrap();
    assert!(line.starts_with("elbow lab: http://127.0.0.2:"), "{line}");
    let _ = child.kill();
    let _ = child.wait();
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_arm_and_scenario_of_the_command_line_reach_the_page() {
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/spring-damped.toml");
    let s = Server::start(&["--arm", "spong", file.to_str().unwrap()]);
    let setup = http_get(s.port, "/api/setup", None).1;
    let setup: Value = serde_json::from_str(setup.split("\r\n\r\n").nth(1).unwrap()).unwrap();
    assert_eq!(
        setup["scenario"].as_str().unwrap(),
        std::fs::read_to_string(&file).unwrap()
    );
    let spong = Arm::spong_acrobot();
    assert_eq!(setup["arm"]["link2"]["length"], json!(spong.link2().length));
    // Every session starts on that arm.
    let mut c = s.client().await;
    let v = c.ask(json!({"cmd":"pose","q":[0.2, 0.7]}), 1).await;
    assert_eq!(v2(&v["workspace"]), [spong.inner_reach(), spong.reach()]);
    assert_eq!(v2(&v["tip"]), forward_kinematics(&spong, [0.2, 0.7]).tip);
}

/// Issue 20, item 1: SIGTERM ends the lab within a second although a client holds a
/// half-sent request (it used to run on for 71 s, deaf to a second signal).
#[test]
fn sigterm_stops_the_lab_within_a_second_while_a_request_is_half_sent() {
    let mut s = Server::start(&[]);
    let mut held = std::net::TcpStream::connect(("127.0.0.1", s.port)).unwrap();
    write!(
        held,
        "GET / HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nX-Slow: ",
        s.port
    )
    .unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let start = std::time::Instant::now();
    let status = s.terminate();
    let took = start.elapsed();
    assert!(status.success(), "{status:?}");
    assert!(took < Duration::from_secs(1), "SIGTERM took {took:?}");
}

/// Issue 20, item 3: `--host localhost` is 127.0.0.1; a malformed `--allow-origin` fails
/// before anything listens.
#[test]
fn host_localhost_is_accepted_and_a_malformed_allow_origin_refused() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args(["lab", "--no-open", "--port", "0", "--host", "localhost"])
        .args(["--allow-origin", "lab.example:8000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let _ = child.kill();
    let _ = child.wait();
    assert!(line.starts_with("elbow lab: http://127.0.0.1:"), "{line}");
    for bad in ["https://lab.example", "lab.example/x", "lab.example:99999"] {
        let out = Command::new(env!("CARGO_BIN_EXE_elbow"))
            .args(["lab", "--no-open", "--port", "0", "--allow-origin", bad])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad}");
        assert!(out.stdout.is_empty(), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--allow-origin") && err.lines().count() == 1,
            "{err}"
        );
    }
    let out = Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args(["lab", "--no-open", "--host", "lab.example"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("localhost"));
}

/// Issue 20, item 15: `elbow lab --help` does not offer `--deg`, which the lab refuses.
#[test]
fn lab_help_leaves_out_deg_which_is_refused() {
    let help = Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args(["lab", "--help"])
        .output()
        .unwrap();
    assert!(help.status.success());
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(text.contains("--allow-origin"), "{text}");
    assert!(!text.contains("--deg"), "{text}");
    let out = Command::new(env!("CARGO_BIN_EXE_elbow"))
        .args(["lab", "--no-open", "--port", "0", "--deg"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--deg has no meaning"));
}
