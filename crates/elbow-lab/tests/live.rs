//! Live simulations: the stream, pause, step, push, speed, replies once, an acrobot.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{close, hold_scenario, v2, Client, Lab};
use futures_util::StreamExt;
use serde_json::{json, Value};
use std::time::{Duration, Instant};

/// Read stream frames for `span`: (frames per wall second, simulated per wall second, last).
async fn stream(c: &mut Client, span: Duration) -> (f64, f64, Value) {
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

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn live_replies_come_once() {
    let s = Lab::start();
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
    let s = Lab::start();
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
    let arm = elbow_scenario::parse_arm("arm", &arm).unwrap();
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
    let s = Lab::start();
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

/// Issue 20, items 10 and 12 over the protocol: each frame carries the work done on the arm
/// since t = 0, and `energy.total − E(0)` equals it (the library's energy account, here on a
/// damped spring that does work); the free-body diagrams of an acrobot carry no torque at
/// its passive shoulder, and are laid out for the width asked for.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn frames_carry_the_work_done_and_a_passive_joint_holds_nothing() {
    let s = Lab::start();
    let mut c = s.client().await;
    let sc = "duration = 600.0\ndt = 1e-3\n[initial]\nq = [0.3, 1.0]\n[controller]\nkind = \"stiffness\"\nstiffness = 200.0\ndamping = 10.0\nx0 = [1.2, 0.9]\n";
    let first = c.ask(json!({"cmd":"run","scenario":sc}), 1).await;
    assert_eq!(first["t"].as_f64(), Some(0.0), "{first}");
    assert_eq!(first["work"]["actuator"].as_f64(), Some(0.0), "{first}");
    let e0 = first["energy"]["total"].as_f64().unwrap();
    let mut last = first.clone();
    while last["t"].as_f64().unwrap() < 0.5 {
        last = c.frame().await;
    }
    let w = &last["work"];
    let work: f64 = ["actuator", "external", "friction"]
        .iter()
        .map(|k| w[k].as_f64().unwrap())
        .sum();
    let de = last["energy"]["total"].as_f64().unwrap() - e0;
    assert!(work.abs() > 0.01, "{last}");
    assert!(
        (de - work).abs() < 1e-6 * (1.0 + work.abs()),
        "{de} vs {work}"
    );
    // At rest: no work.
    let rest = c.ask(json!({"cmd":"pose","q":[0.3, 0.4]}), 2).await;
    assert_eq!(
        rest["work"],
        json!({"actuator":0.0,"external":0.0,"friction":0.0})
    );

    let arm = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/arms/drake-acrobot.toml"),
    )
    .unwrap();
    c.ask(json!({"cmd":"arm","toml":arm}), 3).await;
    let st = c
        .ask(
            json!({"cmd":"statics","q":[0.3, 0.4],"force":[5.0, 0.0],"width":600}),
            4,
        )
        .await;
    let svg = st["fbd_svg"].as_str().unwrap();
    assert!(
        svg.contains("τ1 (passive)") && svg.contains("0.00 N·m"),
        "{svg}"
    );
    assert!(!svg.contains("τ2 (passive)"), "the elbow has a motor");
    assert!(svg.contains("width=\"600\""), "laid out for 600 px");
    // `total` stays what `elbow statics --with-gravity` prints (what a motor would need).
    let arm = elbow_scenario::parse_arm("arm", &arm).unwrap();
    let want = elbow::statics::joint_torques(&arm, [0.3, 0.4], [5.0, 0.0], true).unwrap();
    assert_eq!(v2(&st["total"]), want);
}
