//! `elbow lab` end to end: the built binary on a free loopback port, driven through a real
//! WebSocket client. Every command, every error path, hostile frames, a flood, a load test
//! of 50 live simulations, and a clean stop. Numbers are checked against the library (and
//! `elbow statics` / `elbow simulate`), never against values typed here.
#![allow(clippy::unwrap_used, clippy::panic)]

mod lab_common;

use elbow::kinematics::forward_kinematics;
use elbow::{ik_all, jacobian, Arm};
use futures_util::{SinkExt, StreamExt};
use lab_common::{close, elbow_json, elbow_statics, http_get, v2, Server};
use serde_json::{json, Value};
use std::process::Command;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;
use tokio_tungstenite::tungstenite::Message;

/// A live run with gravity compensation from `q`: the arm stays put until pushed.
fn hold_scenario(q: [f64; 2], duration: f64) -> String {
    format!(
        "duration = {duration:?}\ndt = 1e-3\n[initial]\nq = [{:?}, {:?}]\n[controller]\nkind = \"gravity_compensation\"\n",
        q[0], q[1]
    )
}

/// Read stream frames for `span`: (frames per wall second, simulated per wall second, last).
async fn stream(c: &mut lab_common::Client, span: Duration) -> (f64, f64, Value) {
    let first = c.frame().await;
    let start = Instant::now();
    let (mut n, mut last) = (0, first.clone());
    while start.elapsed() < span {
        last = c.frame().await;
        n += 1;
    }
    let wall = start.elapsed().as_secs_f64();
    let sim = last["t"].as_f64().unwrap() - first["t"].as_f64().unwrap();
    (n as f64 / wall, sim / wall, last)
}

#[test]
fn first_line_health_assets_and_no_traversal() {
    let s = Server::start(&[]);
    assert_eq!(s.first_line, format!("elbow lab: {}", s.url()));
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
    let s = Server::start(&[]);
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

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pose_state_carries_the_library_values() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let arm = Arm::default();
    let q = [0.3, -1.1];
    let v = c.ask(json!({"cmd":"pose","q":q}), 7).await;
    assert_eq!(v["type"], "state");
    assert_eq!(v["id"], json!(7));
    assert_eq!(v2(&v["q"]), q);
    assert_eq!(v2(&v["qd"]), [0.0, 0.0]);
    let pose = forward_kinematics(&arm, q);
    assert!(close(v2(&v["tip"]), pose.tip, 1e-15));
    assert!(close(v2(&v["elbow"]), pose.elbow, 1e-15));
    // Identities the frame must satisfy: tip = elbow + l2 (cos(q1+q2), sin(q1+q2)).
    let a = q[0] + q[1];
    let e = v2(&v["elbow"]);
    assert!(close(
        v2(&v["tip"]),
        [e[0] + a.cos(), e[1] + a.sin()],
        1e-12
    ));
    let j = jacobian(&arm, q);
    assert_eq!(v["jacobian"], json!(j.0));
    // det J = l1 l2 sin q2 and manipulability = |det J|.
    assert!((v["det"].as_f64().unwrap() - q[1].sin()).abs() < 1e-12);
    assert!((v["manipulability"].as_f64().unwrap() - q[1].sin().abs()).abs() < 1e-12);
    assert_eq!(v["singular"], json!(false));
    // force_map = J^-T: J^T (J^-T) = I.
    let fm: [[f64; 2]; 2] = serde_json::from_value(v["force_map"].clone()).unwrap();
    for (c, unit) in [[1.0, 0.0], [0.0, 1.0]].into_iter().enumerate() {
        let column = [fm[0][c], fm[1][c]];
        assert!(close(j.transpose().mul_vec(column), unit, 1e-12));
    }
    // At rest the torque shown holds the pose: g(q), as `elbow statics 0 force` with gravity.
    let g = elbow_statics(q, [0.0, 0.0], true);
    assert!(close(v2(&v["tau"]), g, 1e-12));
    assert!(v["energy"]["kinetic"].as_f64().unwrap() == 0.0);
    assert_eq!(
        v["energy"]["potential"],
        json!(elbow::dynamics::potential_energy(&arm, q))
    );
    assert_eq!(v2(&v["workspace"]), [0.0, 2.0]);
    assert_eq!(v["sim"], "idle");
    // A singular pose is flagged and has no force map.
    let v = c.ask(json!({"cmd":"pose","q":[0.2, 0.0]}), 8).await;
    assert_eq!(v["singular"], json!(true));
    assert!(v["force_map"].is_null());
    // Without an id there is no id in the reply.
    c.send(json!({"cmd":"pose","q":[0.1, 0.2]})).await;
    let v = c.recv().await;
    assert!(v.get("id").is_none());
    // String ids are echoed as given.
    let mut cmd = json!({"cmd":"pose","q":[0.1, 0.2]});
    cmd["id"] = json!("abc");
    c.send(cmd).await;
    assert_eq!(c.recv().await["id"], json!("abc"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tip_solves_ik_on_every_branch_and_explains_unreachable() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let arm = Arm::default();
    let target = [0.9, 0.7];
    let sols = ik_all(&arm, target).unwrap();
    for (id, branch) in [(1, "up"), (2, "down")] {
        c.send(json!({"cmd":"tip","target":target,"branch":branch,"id":id}))
            .await;
        let ik = c.recv().await;
        assert_eq!(ik["type"], "ik");
        assert_eq!(ik["id"], json!(id));
        assert_eq!(ik["chosen"], branch);
        let listed = ik["solutions"].as_array().unwrap();
        assert_eq!(listed.len(), 2);
        for (got, want) in listed.iter().zip(sols.as_slice()) {
            assert_eq!(got["branch"], want.branch.name());
            assert_eq!(v2(&got["q"]), want.q);
            assert_eq!(
                v2(&got["elbow"]),
                elbow::kinematics::elbow_position(&arm, want.q)
            );
        }
        let st = c.recv().await;
        assert_eq!(st["type"], "state");
        assert_eq!(st["id"], json!(id));
        let q = v2(&st["q"]);
        let want = sols
            .as_slice()
            .iter()
            .find(|s| s.branch.name() == branch)
            .unwrap();
        assert_eq!(q, want.q);
        assert!(close(v2(&st["tip"]), target, 1e-12), "the tip reached it");
    }
    // "near" (and the default) stays on the branch of the current pose (down, now).
    let ik = c
        .ask(json!({"cmd":"tip","target":[1.0, 0.5],"branch":"near"}), 3)
        .await;
    assert_eq!(ik["chosen"], "down");
    let ik = c.ask(json!({"cmd":"tip","target":[1.0, 0.45]}), 4).await;
    assert_eq!(ik["chosen"], "down");
    // On the boundary: one solution.
    let ik = c.ask(json!({"cmd":"tip","target":[2.0, 0.0]}), 5).await;
    assert_eq!(ik["solutions"].as_array().unwrap().len(), 1);
    // Unreachable: an error saying why, pose unchanged, the connection stays open.
    let before = c.ask(json!({"cmd":"pose","q":[0.1, 0.9]}), 6).await;
    let e = c.ask(json!({"cmd":"tip","target":[3.0, 0.0]}), 9).await;
    assert_eq!(e["type"], "error");
    let msg = e["message"].as_str().unwrap();
    assert!(
        msg.contains("out of reach") && msg.contains("beyond the reach 2"),
        "{msg}"
    );
    let after = c.ask(json!({"cmd":"pose","q":v2(&before["q"])}), 10).await;
    assert_eq!(after["q"], before["q"]);
    // Inside the inner radius of an arm with unequal links.
    c.ask(
        json!({"cmd":"arm","toml":"[link1]\nmass = 1.0\nlength = 1.0\n[link2]\nmass = 1.0\nlength = 0.5\n"}),
        11,
    )
    .await;
    let e = c.ask(json!({"cmd":"tip","target":[0.1, 0.1]}), 12).await;
    assert!(e["message"]
        .as_str()
        .unwrap()
        .contains("inside the inner radius"));
    let e = c
        .ask(
            json!({"cmd":"tip","target":[0.5, 0.5],"branch":"sideways"}),
            13,
        )
        .await;
    assert_eq!(e["type"], "error");
    assert!(e["message"].as_str().unwrap().contains("sideways"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn statics_matches_elbow_statics_and_sends_the_fbd() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let (q, f) = ([0.4, 1.3], [12.5, -7.0]);
    let v = c.ask(json!({"cmd":"statics","q":q,"force":f}), 1).await;
    assert_eq!(v["type"], "statics");
    assert_eq!(v2(&v["tau"]), elbow_statics(q, f, false));
    assert_eq!(v2(&v["total"]), elbow_statics(q, f, true));
    let g = v2(&v["gravity"]);
    let (t, tot) = (v2(&v["tau"]), v2(&v["total"]));
    assert!(close([t[0] + g[0], t[1] + g[1]], tot, 1e-12));
    let svg = v["fbd_svg"].as_str().unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("</svg>"));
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
    // Statics does not change the pose.
    let st = c.ask(json!({"cmd":"pose","q":[0.0, 1.0]}), 2).await;
    let v = c
        .ask(json!({"cmd":"statics","q":[1.0, 1.0],"force":[0,0]}), 3)
        .await;
    assert_eq!(v["type"], "statics");
    c.send(json!({"cmd":"speed","factor":1.0,"id":4})).await;
    assert_eq!(c.reply(4).await["q"], st["q"]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn arm_sets_the_arm_and_reports_bad_files_with_place() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let toml =
        "gravity = 9.81\n[link1]\nmass = 2.0\nlength = 1.5\n[link2]\nmass = 1.0\nlength = 0.5\n";
    let v = c.ask(json!({"cmd":"arm","toml":toml}), 1).await;
    assert_eq!(v["type"], "state");
    assert_eq!(v2(&v["workspace"]), [1.0, 2.0]);
    let arm = Arm::new(
        elbow::Link::uniform_rod(2.0, 1.5),
        elbow::Link::uniform_rod(1.0, 0.5),
        9.81,
    )
    .unwrap();
    let q = v2(&v["q"]);
    assert_eq!(v2(&v["tip"]), forward_kinematics(&arm, q).tip);
    let e = c
        .ask(
            json!({"cmd":"arm","toml":"[link1]\nmass = -1.0\nlength = 1.0\n[link2]\nmass = 1.0\nlength = 1.0\n"}),
            2,
        )
        .await;
    assert_eq!(e["type"], "error");
    let m = e["message"].as_str().unwrap();
    assert!(m.contains("arm:2:") && m.contains("mass"), "{m}");
    let e = c.ask(json!({"cmd":"arm","toml":"[link1\n"}), 3).await;
    assert!(e["message"].as_str().unwrap().starts_with("arm:1:"));
    let e = c
        .ask(json!({"cmd":"arm","toml":"colour = 1\n[link1]\nmass = 1.0\nlength = 1.0\n[link2]\nmass = 1.0\nlength = 1.0\n"}), 4)
        .await;
    assert!(e["message"].as_str().unwrap().contains("colour"));
    // The arm it had is kept after an error.
    let v = c.ask(json!({"cmd":"pose","q":[0.0, 0.5]}), 5).await;
    assert_eq!(v2(&v["workspace"]), [1.0, 2.0]);
}

/// During a live run every command with an id is answered exactly once; stream frames carry
/// no id (they used to repeat each reply with its id).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn live_replies_come_once() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let v = c
        .ask(
            json!({"cmd":"run","scenario":hold_scenario([0.3, 1.0], 600.0)}),
            1,
        )
        .await;
    assert_eq!(v["sim"], "running");
    for (id, cmd) in [
        (2, json!({"cmd":"pause"})),
        (3, json!({"cmd":"step"})),
        (4, json!({"cmd":"resume"})),
        (5, json!({"cmd":"push","force":[1.0, 0.0]})),
        (6, json!({"cmd":"speed","factor":2.0})),
        (7, json!({"cmd":"release"})),
    ] {
        let mut cmd = cmd;
        cmd["id"] = json!(id);
        c.send(cmd).await;
        // Read for 0.3 s: the id shows up once.
        let mut seen = 0;
        let start = Instant::now();
        while let Some(left) = Duration::from_millis(300).checked_sub(start.elapsed()) {
            // (Paused, nothing streams: stop waiting at the deadline.)
            let Ok(m) = tokio::time::timeout(left, c.recv()).await else {
                break;
            };
            if m["id"] == json!(id) {
                seen += 1;
            } else {
                assert!(
                    m.get("id").is_none() || m["id"].as_i64().unwrap() < id,
                    "{m}"
                );
            }
        }
        assert_eq!(seen, 1, "reply {id} seen {seen} times");
    }
}

/// An acrobot: `state` says which joints have a motor, a static pose reports no torque at
/// the passive shoulder, and a live swing-up (from the shipped scenario, its arm inline)
/// never drives the shoulder.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_acrobot_has_a_passive_shoulder_at_rest_and_running() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let arm = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/arms/drake-acrobot.toml"),
    )
    .unwrap();
    let v = c.ask(json!({"cmd":"arm","toml":arm}), 1).await;
    assert_eq!(v["actuated"], json!([false, true]), "{v}");
    let v = c.ask(json!({"cmd":"pose","q":[0.3, 0.4]}), 2).await;
    assert_eq!(v["tau"][0].as_f64(), Some(0.0), "{v}");
    let arm = elbow_cli::files::parse_arm("arm", &arm).unwrap();
    assert_eq!(
        v["tau"][1].as_f64(),
        Some(elbow::dynamics::gravity(&arm, [0.3, 0.4])[1])
    );
    let sc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/acrobot-swingup.toml"),
    )
    .unwrap();
    let v = c.ask(json!({"cmd":"run","scenario":sc}), 3).await;
    assert_eq!(v["sim"], "running", "{v}");
    c.send(json!({"cmd":"speed","factor":5.0,"id":4})).await;
    let mut n = 0;
    let mut elbow_max: f64 = 0.0;
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(1) {
        let f = c.frame().await;
        if f["type"] != "state" {
            continue;
        }
        assert_eq!(f["actuated"], json!([false, true]));
        assert_eq!(f["tau"][0].as_f64(), Some(0.0), "{f}");
        elbow_max = elbow_max.max(f["tau"][1].as_f64().unwrap().abs());
        n += 1;
    }
    assert!(
        n >= 30 && elbow_max > 1.0 && elbow_max <= 20.0,
        "{n} frames, {elbow_max}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn live_run_streams_pauses_steps_pushes_and_changes_speed() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let q0 = [0.3, 1.0];
    let v = c
        .ask(json!({"cmd":"run","scenario":hold_scenario(q0, 600.0)}), 1)
        .await;
    assert_eq!(v["type"], "state");
    assert_eq!(v["sim"], "running");
    assert_eq!(v["t"], json!(0.0));
    assert_eq!(v2(&v["q"]), q0);
    // Stream: >= 60 frames per wall second, simulated time at real time.
    let (rate, ratio, last) = stream(&mut c, Duration::from_secs(2)).await;
    assert!(rate >= 60.0, "{rate} frames/s");
    assert!((ratio - 1.0).abs() < 0.25, "simulated/wall time {ratio}");
    // Gravity compensation holds the pose.
    assert!(close(v2(&last["q"]), q0, 1e-6));
    // Speed 0.25: slow motion.
    let v = c.ask(json!({"cmd":"speed","factor":0.25}), 2).await;
    assert_eq!(v["speed"], json!(0.25));
    let (rate, ratio, _) = stream(&mut c, Duration::from_secs(1)).await;
    assert!(rate >= 60.0, "{rate} frames/s");
    assert!((ratio - 0.25).abs() < 0.08, "slow motion ratio {ratio}");
    // Pause: time stands still; step: one frame's worth, max(speed/60 s, dt).
    let p = c.ask(json!({"cmd":"pause"}), 3).await;
    assert_eq!(p["sim"], "paused");
    tokio::time::sleep(Duration::from_millis(200)).await;
    let p2 = c.ask(json!({"cmd":"step"}), 4).await;
    assert_eq!(p2["sim"], "paused");
    let stepped = p2["t"].as_f64().unwrap() - p["t"].as_f64().unwrap();
    assert!(
        (stepped - 0.25 / 60.0).abs() <= 1e-3 + 1e-9,
        "step {stepped}"
    );
    let p3 = c.ask(json!({"cmd":"step"}), 5).await;
    assert!(p3["t"].as_f64().unwrap() > p2["t"].as_f64().unwrap());
    // Push upwards while paused, then resume at real time: the tip rises.
    c.ask(json!({"cmd":"speed","factor":1.0}), 6).await;
    let pushed = c.ask(json!({"cmd":"push","force":[0.0, 30.0]}), 7).await;
    assert_eq!(v2(&pushed["push"]), [0.0, 30.0]);
    let y0 = pushed["tip"][1].as_f64().unwrap();
    let r = c.ask(json!({"cmd":"resume"}), 8).await;
    assert_eq!(r["sim"], "running");
    // (Frames are read continuously: those in flight are older than the newest.)
    let (_, _, f) = stream(&mut c, Duration::from_millis(300)).await;
    assert!(f["tip"][1].as_f64().unwrap() > y0 + 0.01, "pushed up: {f}");
    assert!(f["qd"][0].as_f64().unwrap().abs() + f["qd"][1].as_f64().unwrap().abs() > 0.0);
    let rel = c.ask(json!({"cmd":"release"}), 9).await;
    assert_eq!(v2(&rel["push"]), [0.0, 0.0]);
    // A pose stops the run: no more stream frames.
    let v = c.ask(json!({"cmd":"pose","q":[0.0, 1.0]}), 10).await;
    assert_eq!(v["sim"], "idle");
    let e = c.ask(json!({"cmd":"pause"}), 11).await;
    assert_eq!(e["type"], "error");
    let quiet = tokio::time::timeout(Duration::from_millis(300), c.ws.next()).await;
    assert!(quiet.is_err(), "no frame after the run stopped: {quiet:?}");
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
async fn every_error_path_answers_and_the_connection_stays_open() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let cases: Vec<(String, &str)> = vec![
        ("not json".into(), "not a JSON message"),
        ("[1,2,3]".into(), "JSON object"),
        ("{\"q\":[1,2]}".into(), "missing \"cmd\""),
        ("{\"cmd\":\"fly\"}".into(), "unknown variant"),
        ("{\"cmd\":\"pose\"}".into(), "missing field `q`"),
        ("{\"cmd\":\"pose\",\"q\":[1]}".into(), "bad command"),
        ("{\"cmd\":\"pose\",\"q\":[1,2],\"extra\":1}".into(), "unknown field"),
        ("{\"cmd\":\"pose\",\"q\":[NaN,0]}".into(), "not a JSON message"),
        ("{\"cmd\":\"pose\",\"q\":[1e400,0]}".into(), "not a JSON message"),
        ("{\"cmd\":\"pose\",\"q\":[1e300,0]}".into(), "must be finite with |q|"),
        ("{\"cmd\":\"tip\",\"target\":[1e300,0]}".into(), "target must be finite"),
        ("{\"cmd\":\"statics\",\"q\":[0,1],\"force\":[1e300,0]}".into(), "force must be finite"),
        ("{\"cmd\":\"push\",\"force\":[1e300,0]}".into(), "force must be finite"),
        ("{\"cmd\":\"speed\",\"factor\":0}".into(), "speed factor"),
        ("{\"cmd\":\"speed\",\"factor\":1e9}".into(), "speed factor"),
        ("{\"cmd\":\"pose\",\"q\":\"up\"}".into(), "bad command"),
        ("{\"cmd\":\"pose\",\"q\":[1,2],\"id\":{\"x\":1}}".into(), "\"id\""),
        (format!("{}1{}", "[".repeat(10_000), "]".repeat(10_000)), "not a JSON message"),
        (
            format!("{{\"cmd\":\"pose\",\"q\":[0,0],\"x\":{}1{}}}", "{\"a\":".repeat(5000), "}".repeat(5000)),
            "not a JSON message",
        ),
        ("{\"cmd\":\"pause\"}".into(), "no simulation is running"),
        ("{\"cmd\":\"resume\"}".into(), "no simulation is running"),
        ("{\"cmd\":\"step\"}".into(), "no simulation is running"),
        ("{\"cmd\":\"push\",\"force\":[1,0]}".into(), "no simulation is running"),
        ("{\"cmd\":\"release\"}".into(), "no simulation is running"),
        ("{\"cmd\":\"arm\",\"toml\":\"\"}".into(), "arm"),
        ("{\"cmd\":\"run\",\"scenario\":\"dt = 1\"}".into(), "duration"),
        ("{\"cmd\":\"run\",\"scenario\":\"duration = 1.0\\ndt = -1.0\"}".into(), "dt"),
        ("{\"cmd\":\"run\",\"scenario\":\"duration = 1.0\\ndt = 1e-3\\narm = \\\"/etc/passwd\\\"\"}".into(), "not a file"),
        ("{\"cmd\":\"run\",\"scenario\":\"duration = 1.0\\ndt = 1e-3\\n[controller]\\nkind = \\\"warp\\\"\"}".into(), "warp"),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        c.send_text(text).await;
        let v = c.recv().await;
        assert_eq!(v["type"], "error", "{text:.80}: {v}");
        let m = v["message"].as_str().unwrap();
        assert!(m.contains(want), "case {i} {text:.80}: {m}");
        assert!(!m.contains('\n'), "one line: {m}");
    }
    // The id is echoed on errors when it could be read.
    let e = c.ask(json!({"cmd":"fly"}), 99).await;
    assert_eq!(e["type"], "error");
    // Binary frames: an error, not a close.
    c.ws.send(Message::binary(vec![0u8, 1, 2])).await.unwrap();
    let v = c.recv().await;
    assert!(v["message"].as_str().unwrap().contains("binary"));
    // Still answering.
    let v = c.ask(json!({"cmd":"pose","q":[0.1, 0.2]}), 100).await;
    assert_eq!(v["type"], "state");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_diverging_scenario_is_an_error_and_the_session_goes_on() {
    let s = Server::start(&[]);
    let mut c = s.client().await;
    let text = "duration = 10.0\ndt = 0.05\nintegrator = \"euler\"\n[initial]\nq = [0.3, 0.5]\n[controller]\nkind = \"pd\"\nkp = 1e7\nkd = 0.0\ntarget = [0.0, 0.0]\n";
    let v = c.ask(json!({"cmd":"run","scenario":text}), 1).await;
    assert_eq!(v["type"], "state");
    let err = loop {
        let v = c.recv().await;
        if v["type"] == "error" {
            break v;
        }
        assert_eq!(v["type"], "state");
    };
    let m = err["message"].as_str().unwrap();
    assert!(m.contains("diverged"), "{m}");
    let v = c.ask(json!({"cmd":"pose","q":[0.1, 0.2]}), 2).await;
    assert_eq!(v["type"], "state");
    assert_eq!(v["sim"], "idle");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_oversized_message_closes_with_1009_and_others_are_unaffected() {
    let s = Server::start(&[]);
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
    let s = Server::start(&[]);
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
    let mut c = lab_common::Client {
        ws: tx.reunite(rx).unwrap(),
    };
    tokio::time::sleep(Duration::from_millis(500)).await;
    let v = c.ask(json!({"cmd":"pose","q":[0.3, 0.3]}), N + 1).await;
    assert_eq!(v["type"], "state");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_clients_each_get_60_frames_per_second() {
    let s = Server::start(&[]);
    const CLIENTS: usize = 50;
    const WINDOW: Duration = Duration::from_secs(3);
    let mut tasks = Vec::new();
    let url = s.ws_url();
    for k in 0..CLIENTS {
        let url = url.clone();
        tasks.push(tokio::spawn(async move {
            let (ws, _) = tokio_tungstenite::connect_async(url).await.unwrap();
            let mut c = lab_common::Client { ws };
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
async fn a_slow_reader_skips_frames_instead_of_queueing_them() {
    let s = Server::start(&[]);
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
