//! The lab's commands over a real WebSocket: pose, tip (IK), statics, arm, every error
//! path. Numbers are checked against the library and identities, never against values
//! typed here.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{close, statics_tau, v2, Lab};
use elbow::kinematics::forward_kinematics;
use elbow::{ik_all, jacobian, Arm};
use futures_util::SinkExt;
use serde_json::{json, Value};
use tokio_tungstenite::tungstenite::Message;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pose_state_carries_the_library_values() {
    let s = Lab::start();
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
    let g = statics_tau(&arm, q, [0.0, 0.0], true);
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
    let s = Lab::start();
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
async fn statics_is_the_library_statics_and_sends_the_fbd() {
    let s = Lab::start();
    let mut c = s.client().await;
    let (q, f) = ([0.4, 1.3], [12.5, -7.0]);
    let v = c.ask(json!({"cmd":"statics","q":q,"force":f}), 1).await;
    assert_eq!(v["type"], "statics");
    assert_eq!(v2(&v["tau"]), statics_tau(&Arm::default(), q, f, false));
    assert_eq!(v2(&v["total"]), statics_tau(&Arm::default(), q, f, true));
    let g = v2(&v["gravity"]);
    let (t, tot) = (v2(&v["tau"]), v2(&v["total"]));
    assert!(close([t[0] + g[0], t[1] + g[1]], tot, 1e-12));
    let svg = v["fbd_svg"].as_str().unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("</svg>"));
    // (That it is the picture `elbow draw fbd` writes, and these the numbers `elbow statics`
    // prints, is the CLI's test: crates/elbow-cli/tests/lab_command.rs.)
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
    let s = Lab::start();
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
async fn every_error_path_answers_and_the_connection_stays_open() {
    let s = Lab::start();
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
    let s = Lab::start();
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

/// Issue 20, item 6: after the `state`, an `arm` reply holds the arm the server now runs,
/// every number exact (per-joint torque limits, the inertia to the last bit).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn arm_replies_with_the_arm_it_holds_exactly() {
    let s = Lab::start();
    let mut c = s.client().await;
    let toml = "torque_limit = [50.0, 2.0]\nfriction = [0.1, 0.0625]\n[link1]\nmass = 1.0\nlength = 1.0\ninertia = 0.08333333333333333\n[link2]\nmass = 1.2345678901234567\nlength = 0.7\n";
    let st = c.ask(json!({"cmd":"arm","toml":toml}), 1).await;
    assert_eq!(st["type"], "state");
    let held = c.recv().await;
    assert_eq!(held["type"], "arm", "{held}");
    assert_eq!(held["id"], json!(1));
    let want = elbow_scenario::parse_arm("arm", toml).unwrap();
    assert_eq!(held["arm"], elbow_lab::arm_json(&want));
    assert_eq!(held["arm"]["torque_limit"], json!([50.0, 2.0]));
    assert_eq!(held["arm"]["link1"]["inertia"], json!(1.0 / 12.0));
    // Without a limit: null.
    c.ask(json!({"cmd":"arm","toml":"[link1]\nmass = 1.0\nlength = 1.0\n[link2]\nmass = 1.0\nlength = 1.0\n"}), 2)
        .await;
    let held = c.recv().await;
    assert_eq!(held["arm"]["torque_limit"], serde_json::Value::Null);
}

/// Issue 20, item 7: `describe` says what a scenario runs, so the page can draw it: the
/// wall as the simulation holds it, the controller table as written, and the arm, the
/// scenario's own (exact) or, for a file that names none, the session's, said as such.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn describe_says_which_arm_controller_and_wall_a_scenario_runs() {
    let s = Lab::start();
    let mut c = s.client().await;
    let text = common::shipped("wall-push.toml");
    let d = c.ask(json!({"cmd":"describe","scenario":text}), 1).await;
    assert_eq!(d["type"], "scenario", "{d}");
    assert_eq!(d["arm_source"], "session", "{d}");
    assert_eq!(d["arm"], elbow_lab::arm_json(&Arm::default()), "{d}");
    assert_eq!(d["controller"]["kind"], "force", "{d}");
    assert_eq!(d["controller"]["force"], json!([20.0, 0.0]), "{d}");
    assert_eq!(d["controller"]["integral_gain"], json!(5.0), "{d}");
    let want = common::setup_of(&text);
    assert_eq!(v2(&d["initial"]["q"]), want.initial.q, "{d}");
    assert_eq!(d["wall"]["point"], json!([1.2, 0.0]), "{d}");
    assert_eq!(d["wall"]["normal"], json!([-1.0, 0.0]), "{d}");
    assert_eq!(d["wall"]["stiffness"], json!(1e5), "{d}");
    assert_eq!(d["wall"]["damping"], json!(200.0), "{d}");
    assert_eq!(d["duration"], json!(3.0));
    // The acrobot names its arm: that one, exactly, with its passive shoulder.
    let text = common::shipped("acrobot-swingup.toml");
    let d = c.ask(json!({"cmd":"describe","scenario":text}), 2).await;
    assert_eq!(d["arm_source"], "scenario", "{d}");
    let arm = common::setup_of(&text).arm;
    assert_eq!(d["arm"], elbow_lab::arm_json(&arm), "{d}");
    assert_eq!(d["arm"]["actuated"], json!([false, true]));
    assert_eq!(d["controller"]["kind"], "swing_up", "{d}");
    assert_eq!(d["wall"], Value::Null, "{d}");
    // Describing changes nothing: the session's arm is still the default.
    let st = c.ask(json!({"cmd":"pose","q":[0.0, 0.0]}), 3).await;
    assert_eq!(st["actuated"], json!([true, true]), "{st}");
    // A bad scenario: the error `run` would give.
    let e = c
        .ask(
            json!({"cmd":"describe","scenario":"duration = -1.0\ndt = 0.001\n"}),
            4,
        )
        .await;
    assert_eq!(e["type"], "error", "{e}");
}

/// A fitted arm's `coulomb_time` (κ, `elbow sysid`) travels with the arm: the page's form
/// writes it back, so the arm it sends is the arm the server holds (issue 20, item 6, for
/// the key the sysid work added).
#[test]
fn an_arm_with_coulomb_time_carries_it() {
    let arm = Arm::default()
        .with_coulomb([0.1, 0.05], 0.2)
        .unwrap()
        .with_coulomb_time(0.02)
        .unwrap();
    let j = elbow_lab::arm_json(&arm);
    assert_eq!(j["coulomb_time"], json!(0.02), "{j}");
    assert_eq!(
        elbow_lab::arm_json(&Arm::default())["coulomb_time"],
        json!(0.0)
    );
    let page = include_str!("../assets/lab-arm.js");
    assert!(
        page.contains("coulomb_time = ${tomlNum(a.coulomb_time)}")
            && page.contains("coulomb_time: v(\"ct\")"),
        "the form reads and writes coulomb_time"
    );
}

/// A `describe` that plans (a `tvlqr` scenario plans as it is read: about a second for the
/// RealAIGym acrobot) runs off the runtime's worker threads. With two such describes in
/// flight, as many as the test server has workers, a third session's `pose` is answered
/// first; answered on the workers, it would wait for both plans.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_planning_describe_does_not_stall_other_sessions() {
    let s = Lab::start();
    let (mut a, mut b, mut c) = (s.client().await, s.client().await, s.client().await);
    let text = common::shipped("realaigym/acrobot.toml");
    let describe = json!({"cmd":"describe","scenario":text,"id":1});
    a.send(describe.clone()).await;
    b.send(describe).await;
    let order = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let (oa, ob, oc) = (order.clone(), order.clone(), order.clone());
    let planned = |mut client: common::Client,
                   order: std::sync::Arc<std::sync::Mutex<Vec<_>>>,
                   who| async move {
        let d = client.reply(1).await;
        assert_eq!(d["type"], "scenario", "{d}");
        assert_eq!(d["controller"]["kind"], "tvlqr", "{d}");
        order.lock().unwrap().push(who);
    };
    let (ta, tb) = (
        tokio::spawn(planned(a, oa, "a")),
        tokio::spawn(planned(b, ob, "b")),
    );
    // Let both describes reach the server and start planning.
    tokio::time::sleep(std::time::Duration::from_millis(300)).await;
    let st = c.ask(json!({"cmd":"pose","q":[0.1, 0.2]}), 2).await;
    assert_eq!(st["type"], "state", "{st}");
    oc.lock().unwrap().push("c");
    ta.await.unwrap();
    tb.await.unwrap();
    let order = order.lock().unwrap().clone();
    assert_eq!(order[0], "c", "{order:?}");
}
