//! The lab page in headless Chromium, driven over the DevTools protocol against a real
//! `elbow lab`: it loads with no console errors; a synthesised pointer drag of the tip moves
//! the arm and the q it reports is the IK solution; clicking the ghost flips the branch; a
//! live simulation advances; the statics bars show what `elbow statics` prints; a screenshot
//! is non-blank.
//!
//! The screenshot goes to `target/test-artifacts/lab.png`, and to `docs/figures/lab.png` when
//! that is missing or `ELBOW_UPDATE_FIGURES=1` (a screenshot is not byte-reproducible, so the
//! committed one is not compared).
//!
//! Needs Debian's `chromium` (the same rule as the player's test): under CI (`CI` set) a
//! missing browser fails the test; elsewhere the test says it was skipped and passes.
#![allow(clippy::unwrap_used, clippy::panic)]

mod lab_common;

use elbow::{ik, Arm, ElbowBranch};
use futures_util::{SinkExt, StreamExt};
use lab_common::{close, elbow_statics, v2, Server};
use serde_json::{json, Value};
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|name| {
            let out = Command::new("which").arg(name).output().ok()?;
            out.status
                .success()
                .then(|| PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()))
        })
}

/// Headless Chromium with the player test's flags and a DevTools port; returns the browser
/// and its DevTools WebSocket address.
fn launch(browser: &PathBuf, profile: &std::path::Path) -> (Child, String) {
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--window-size=1400,1450",
            "--remote-debugging-port=0",
            "--remote-debugging-address=127.0.0.1",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("about:blank")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let deadline = Instant::now() + Duration::from_secs(30);
    let url = loop {
        line.clear();
        if err.read_line(&mut line).unwrap() == 0 || Instant::now() > deadline {
            panic!("chromium printed no DevTools address");
        }
        if let Some(i) = line.find("ws://") {
            break line[i..].trim().to_string();
        }
    };
    std::thread::spawn(move || {
        let mut sink = String::new();
        while err.read_line(&mut sink).unwrap_or(0) > 0 {
            sink.clear();
        }
    });
    (child, url)
}

/// A DevTools session attached to one page (flat mode).
struct Cdp {
    ws: WebSocketStream<MaybeTlsStream<TcpStream>>,
    next: u64,
    session: Option<String>,
    /// Console errors and uncaught exceptions reported by the browser.
    errors: Vec<String>,
}

impl Cdp {
    async fn call(&mut self, method: &str, params: Value) -> Value {
        self.next += 1;
        let id = self.next;
        let mut m = json!({ "id": id, "method": method, "params": params });
        if let Some(s) = &self.session {
            m["sessionId"] = json!(s);
        }
        self.ws.send(Message::text(m.to_string())).await.unwrap();
        loop {
            let msg = tokio::time::timeout(Duration::from_secs(30), self.ws.next())
                .await
                .unwrap_or_else(|_| panic!("no answer to {method}"))
                .unwrap()
                .unwrap();
            let Message::Text(t) = msg else { continue };
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            self.note(&v);
            if v["id"] == json!(id) {
                if let Some(e) = v.get("error") {
                    panic!("{method}: {e}");
                }
                return v["result"].clone();
            }
        }
    }

    fn note(&mut self, v: &Value) {
        match v["method"].as_str() {
            Some("Runtime.exceptionThrown") => {
                self.errors
                    .push(v["params"]["exceptionDetails"].to_string());
            }
            Some("Runtime.consoleAPICalled") if v["params"]["type"] == "error" => {
                self.errors.push(v["params"]["args"].to_string());
            }
            Some("Log.entryAdded") if v["params"]["entry"]["level"] == "error" => {
                self.errors.push(v["params"]["entry"]["text"].to_string());
            }
            _ => {}
        }
    }

    async fn eval(&mut self, expr: &str) -> Value {
        let r = self
            .call(
                "Runtime.evaluate",
                json!({ "expression": expr, "returnByValue": true }),
            )
            .await;
        r["result"]["value"].clone()
    }

    /// A new page at `url`, attached, with console and log reporting on.
    async fn open(browser_ws: &str, url: &str) -> Cdp {
        let (ws, _) = tokio_tungstenite::connect_async(browser_ws).await.unwrap();
        let mut c = Cdp {
            ws,
            next: 0,
            session: None,
            errors: Vec::new(),
        };
        let t = c
            .call("Target.createTarget", json!({ "url": "about:blank" }))
            .await;
        let s = c
            .call(
                "Target.attachToTarget",
                json!({ "targetId": t["targetId"], "flatten": true }),
            )
            .await;
        c.session = Some(s["sessionId"].as_str().unwrap().to_string());
        c.call("Runtime.enable", json!({})).await;
        c.call("Log.enable", json!({})).await;
        c.call("Page.enable", json!({})).await;
        c.call("Page.navigate", json!({ "url": url })).await;
        c
    }

    /// Wait until `expr` is truthy (polled), at most `secs` seconds.
    async fn until(&mut self, expr: &str, secs: u64) -> Value {
        let deadline = Instant::now() + Duration::from_secs(secs);
        loop {
            let v = self.eval(expr).await;
            if !(v.is_null() || v == json!(false) || v == json!("")) {
                return v;
            }
            if Instant::now() > deadline {
                panic!(
                    "timed out waiting for {expr}; browser errors: {:?}",
                    self.errors
                );
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    }
}

fn branch(name: &Value) -> ElbowBranch {
    match name.as_str() {
        Some("up") => ElbowBranch::Up,
        Some("down") => ElbowBranch::Down,
        other => panic!("branch {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lab_page_in_headless_chromium() {
    let Some(browser) = chromium() else {
        if std::env::var_os("CI").is_none() {
            eprintln!(
                "SKIPPED lab_page_in_headless_chromium: no chromium (apt-get install chromium)"
            );
            return;
        }
        panic!("chromium not found under CI: .ci/run installs Debian's chromium; install it");
    };
    let server = Server::start(&[]);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lab-browser-test");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (mut chrome, devtools) = launch(&browser, &dir.join("profile"));

    // The self-test: drag, flip, statics, a live run, a push (lab.js, `selftest`).
    let mut page = Cdp::open(&devtools, &format!("{}#selftest", server.url())).await;
    let text = page
        .until("document.getElementById('selftest').textContent", 60)
        .await;
    let r: Value = serde_json::from_str(text.as_str().unwrap()).unwrap();
    eprintln!("self-test: {r}");
    assert!(page.errors.is_empty(), "browser errors: {:?}", page.errors);
    assert_eq!(r["errors"], json!([]), "page errors: {r}");
    assert_eq!(r["ok"], json!(true), "{r}");
    let arm = Arm::default();
    // Dragging the tip: the arm reaches the pointer, on the IK solution of its branch.
    let target = v2(&r["drag"]["target"]);
    let q = v2(&r["drag"]["q"]);
    assert!(close(v2(&r["drag"]["tip"]), target, 1e-9), "{r}");
    assert!(
        !close(v2(&r["drag"]["from"]), target, 0.1),
        "the arm moved: {r}"
    );
    let want = ik(&arm, target, branch(&r["drag"]["branch"])).unwrap();
    assert!(close(q, want, 1e-9), "q {q:?} vs IK {want:?}");
    // The flip: the other branch at the same tip.
    assert_ne!(r["flip"]["before"], r["flip"]["after"]);
    let want = ik(&arm, target, branch(&r["flip"]["after"])).unwrap();
    assert!(close(v2(&r["flip"]["q"]), want, 1e-9), "{r}");
    // The statics bars are `elbow statics`.
    let (sq, sf) = (v2(&r["statics"]["q"]), v2(&r["statics"]["force"]));
    assert_eq!(sf, [12.5, -7.0]);
    let bars = &r["statics"]["bars"];
    assert!(
        close(v2(&bars["tau"]), elbow_statics(sq, sf, false), 1e-12),
        "{r}"
    );
    assert!(
        close(v2(&bars["total"]), elbow_statics(sq, sf, true), 1e-12),
        "{r}"
    );
    assert_eq!(r["statics"]["fbd"], json!(true));
    // The live run advanced and the push reached the server and was released.
    assert!(r["live"]["t"].as_f64().unwrap() > 0.5, "{r}");
    // (The frame rate itself is the protocol test's; here: frames keep arriving.)
    assert!(r["live"]["frames"].as_u64().unwrap() >= 10, "{r}");
    assert!(r["live"]["moved"].as_f64().unwrap() > 1e-3, "{r}");
    // The virtual spring: 200 N/m times the 0.3 m the pointer was dragged above the tip.
    assert!(r["push"][1].as_f64().unwrap() > 10.0, "{r}");
    assert_eq!(v2(&r["released"]), [0.0, 0.0]);

    // The acrobot: the page drew the shoulder as passive, the server holds it with no
    // torque, and the live swing-up never drove it while it pumped energy in within the
    // elbow's 20 N·m.
    let a = &r["acrobot"];
    assert_eq!(a["still"]["actuated"], json!([false, true]), "{a}");
    assert_eq!(a["still"]["tau"][0].as_f64(), Some(0.0), "{a}");
    assert_eq!(a["still"]["drawn"], json!(["true", "false"]), "{a}");
    assert_eq!(a["still"]["cross"], json!([true, false]), "{a}");
    assert_eq!(a["sim"], json!("running"), "{a}");
    // A field that is not a number is named on the page, not thrown away silently.
    assert!(
        a["badField"].as_str().unwrap().contains("torque-limit = \"lots\""),
        "{a}"
    );
    assert!(a["t"].as_f64().unwrap() > 2.5, "{a}");
    let taus = a["shoulder_tau"].as_array().unwrap();
    assert!(
        taus.len() >= 10 && taus.iter().all(|t| t.as_f64() == Some(0.0)),
        "{a}"
    );
    let elbow_max = a["elbow_tau_max"].as_f64().unwrap();
    assert!(elbow_max > 0.1 && elbow_max <= 20.0, "{a}");
    assert!(
        a["e"].as_f64().unwrap() > a["e0"].as_f64().unwrap() + 1.0,
        "{a}"
    );
    let sc = a["scenario"].as_str().unwrap();
    assert!(
        sc.contains("kind = \"swing_up\"")
            && sc.contains("actuated = [false, true]")
            && sc.contains("friction = [0.1, 0.1]")
            && sc.contains("torque_limit = [20.0, 20.0]"),
        "{sc}"
    );

    // The set-up the page ran, exported, is a scenario `elbow simulate` runs.
    let exported = r["exported"].as_str().unwrap();
    assert!(exported.contains("kind = \"stiffness\"") && exported.contains("[arm.link1]"));
    let file = dir.join("exported.toml");
    std::fs::write(
        &file,
        exported.replace("duration = 600.0", "duration = 0.2"),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_elbow"))
        .arg("simulate")
        .arg(&file)
        .args(["--no-plots", "--quiet", "--json", "--out"])
        .arg(dir.join("sim"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // A screenshot of a posed page.
    let mut shot = Cdp::open(&devtools, &format!("{}#demo", server.url())).await;
    shot.until("document.title === 'demo ready'", 30).await;
    let png = shot
        .call("Page.captureScreenshot", json!({ "format": "png" }))
        .await;
    let bytes = base64_decode(png["data"].as_str().unwrap());
    assert!(shot.errors.is_empty(), "browser errors: {:?}", shot.errors);
    let pix = tiny_skia::Pixmap::decode_png(&bytes).unwrap();
    let data = pix.data();
    let n = data.len() / 4;
    let first = &data[0..4];
    let differ = data.chunks(4).filter(|p| *p != first).count();
    assert!(differ * 10 > n, "the screenshot is mostly blank");
    // The arm's blue is on it.
    let blue = data
        .chunks(4)
        .filter(|p| p[2] > 150 && p[0] < 80 && p[1] < 130)
        .count();
    assert!(blue > 500, "no arm in the screenshot ({blue} blue pixels)");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let artifacts = root.join("target/test-artifacts");
    std::fs::create_dir_all(&artifacts).unwrap();
    std::fs::write(artifacts.join("lab.png"), &bytes).unwrap();
    let doc = root.join("docs/figures/lab.png");
    if !doc.exists() || std::env::var_os("ELBOW_UPDATE_FIGURES").is_some() {
        std::fs::write(&doc, &bytes).unwrap();
    }
    let _ = chrome.kill();
    let _ = chrome.wait();
}

/// Standard base64 (RFC 4648), as DevTools sends images.
fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let bytes: Vec<u8> = s.bytes().filter(|c| *c != b'=').collect();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for chunk in bytes.chunks(4) {
        let v: Vec<u32> = chunk.iter().map(|c| val(*c) as u32).collect();
        let n = v
            .iter()
            .enumerate()
            .fold(0u32, |acc, (i, x)| acc | (x << (18 - 6 * i)));
        out.push((n >> 16) as u8);
        if v.len() > 2 {
            out.push((n >> 8) as u8);
        }
        if v.len() > 3 {
            out.push(n as u8);
        }
    }
    out
}
