//! The lab's HTTP side: health, the embedded page, no path traversal, the Host and Origin
//! checks. The server runs in-process (`elbow_lab::serve` on a free loopback port).
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{http_get, Lab};
use serde_json::{json, Value};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

#[test]
fn health_assets_and_no_traversal() {
    let s = Lab::start();
    let (code, text) = http_get(s.port, "/api/health", None);
    assert_eq!(code, 200);
    let body: Value = serde_json::from_str(text.split("\r\n\r\n").nth(1).unwrap()).unwrap();
    assert_eq!(body["ok"], json!(true));
    assert_eq!(body["version"], json!(env!("CARGO_PKG_VERSION")));
    for page in [
        "/",
        "/assets/lab.js",
        "/assets/lab.css",
        "/assets/index.html",
    ] {
        let (code, text) = http_get(s.port, page, None);
        assert_eq!(code, 200, "{page}");
        assert!(text.len() > 500, "{page} has content");
    }
    let (_, html) = http_get(s.port, "/", None);
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "no CDN"
    );
    for bad in [
        "/assets/../Cargo.toml",
        "/assets/..%2f..%2fCargo.toml",
        "/../../etc/passwd",
        "/assets/%2e%2e/%2e%2e/etc/passwd",
        "/assets//etc/passwd",
        "/Cargo.toml",
        "/assets/lab.rs",
        "/src/lib.rs",
    ] {
        let (code, text) = http_get(s.port, bad, None);
        assert_eq!(code, 404, "{bad}: {text}");
        assert!(!text.contains("[package]") && !text.contains("root:"));
    }
    // A foreign Host (DNS rebinding) is refused.
    let (code, _) = http_get(s.port, "/", Some("evil.example:80"));
    assert_eq!(code, 403);
    let setup = http_get(s.port, "/api/setup", None).1;
    let setup: Value = serde_json::from_str(setup.split("\r\n\r\n").nth(1).unwrap()).unwrap();
    assert_eq!(setup["arm"]["link1"]["length"], json!(1.0));
    assert!(setup["presets"]["spong"].is_object());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn websocket_from_a_foreign_origin_is_refused() {
    let s = Lab::start();
    let mut req = s.ws_url().into_client_request().unwrap();
    req.headers_mut()
        .insert("Origin", "http://evil.example".parse().unwrap());
    let err = tokio_tungstenite::connect_async(req).await.unwrap_err();
    assert!(err.to_string().contains("403"), "{err}");
    for ok in [
        format!("http://127.0.0.1:{}", s.port),
        format!("http://localhost:{}", s.port),
    ] {
        let mut req = s.ws_url().into_client_request().unwrap();
        req.headers_mut().insert("Origin", ok.parse().unwrap());
        assert!(tokio_tungstenite::connect_async(req).await.is_ok(), "{ok}");
    }
    // Same host, other port: another origin.
    let mut req = s.ws_url().into_client_request().unwrap();
    req.headers_mut()
        .insert("Origin", "http://127.0.0.1:1".parse().unwrap());
    assert!(tokio_tungstenite::connect_async(req).await.is_err());
}
