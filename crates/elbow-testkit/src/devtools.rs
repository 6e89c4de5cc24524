//! A headless browser with a DevTools port, and a small client for one page (flat mode).

use crate::browser::headless;
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

/// A running headless browser; killed when dropped.
pub struct Browser {
    child: Child,
    /// The browser's DevTools WebSocket address.
    pub devtools: String,
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Start `browser` headless with a fresh profile at `profile`, `extra` flags (window size
/// and the like) and a DevTools port on loopback; waits (at most 30 s) for its address.
pub fn launch(browser: &Path, profile: &Path, extra: &[&str]) -> Browser {
    let mut child = headless(browser, profile)
        .args(extra)
        .args([
            "--remote-debugging-port=0",
            "--remote-debugging-address=127.0.0.1",
        ])
        .arg("about:blank")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let deadline = Instant::now() + Duration::from_secs(30);
    let devtools = loop {
        line.clear();
        if err.read_line(&mut line).unwrap() == 0 || Instant::now() > deadline {
            let _ = child.kill();
            panic!("chromium printed no DevTools address");
        }
        if let Some(i) = line.find("ws://") {
            break line[i..].trim().to_string();
        }
    };
    // Keep draining stderr so the browser never blocks on a full pipe.
    std::thread::spawn(move || {
        let mut sink = String::new();
        while err.read_line(&mut sink).unwrap_or(0) > 0 {
            sink.clear();
        }
    });
    Browser { child, devtools }
}

/// A DevTools session attached to one page (flat mode).
pub struct Cdp {
    ws: WebSocketStream<MaybeTlsStream<TcpStream>>,
    next: u64,
    session: Option<String>,
    /// Console errors and uncaught exceptions reported by the browser.
    pub errors: Vec<String>,
}

impl Cdp {
    /// Call `method` and return its result (panics on an error or after 30 s).
    pub async fn call(&mut self, method: &str, params: Value) -> Value {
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

    /// The value of a JavaScript expression (awaited if it is a promise).
    pub async fn eval(&mut self, expr: &str) -> Value {
        let r = self
            .call(
                "Runtime.evaluate",
                json!({ "expression": expr, "returnByValue": true, "awaitPromise": true }),
            )
            .await;
        r["result"]["value"].clone()
    }

    /// A new page at `url` in the browser at `devtools`, attached, with console and log
    /// reporting on.
    pub async fn open(devtools: &str, url: &str) -> Cdp {
        let (ws, _) = tokio_tungstenite::connect_async(devtools).await.unwrap();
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

    /// Wait until `expr` is truthy (polled every 200 ms), at most `secs` seconds.
    pub async fn until(&mut self, expr: &str, secs: u64) -> Value {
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

    /// A PNG screenshot of the page.
    pub async fn screenshot(&mut self) -> Vec<u8> {
        let png = self
            .call("Page.captureScreenshot", json!({ "format": "png" }))
            .await;
        base64_decode(png["data"].as_str().unwrap())
    }
}

/// Standard base64 (RFC 4648), as DevTools sends images.
pub fn base64_decode(s: &str) -> Vec<u8> {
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

#[cfg(test)]
mod tests {
    use super::base64_decode;

    #[test]
    fn base64_decodes_the_rfc_4648_vectors() {
        // RFC 4648 section 10.
        for (enc, dec) in [
            ("", ""),
            ("Zg==", "f"),
            ("Zm8=", "fo"),
            ("Zm9v", "foo"),
            ("Zm9vYg==", "foob"),
            ("Zm9vYmE=", "fooba"),
            ("Zm9vYmFy", "foobar"),
        ] {
            assert_eq!(base64_decode(enc), dec.as_bytes(), "{enc}");
        }
    }
}
