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
//! Needs Debian's `chromium` (elbow-testkit's rule, the same as the player's test): under
//! CI (`CI` set) a missing browser fails the test; elsewhere the test says it was skipped
//! and passes. The server runs in-process.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{close, setup_of, statics_tau, v2, Lab};
use elbow::{ik, Arm, ElbowBranch};
use elbow_testkit::browser::browser_for;
use elbow_testkit::devtools::{launch, Cdp};
use serde_json::{json, Value};
use std::path::PathBuf;

/// One browser at a time: three Chromiums at once on a small machine starve the pages'
/// timers (the statics gate frees itself after 0.5 s) and make the tests slow and flaky.
static ONE_BROWSER: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

fn branch(name: &Value) -> ElbowBranch {
    match name.as_str() {
        Some("up") => ElbowBranch::Up,
        Some("down") => ElbowBranch::Down,
        other => panic!("branch {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lab_page_in_headless_chromium() {
    let Some(browser) = browser_for("lab_page_in_headless_chromium") else {
        return;
    };
    let _one = ONE_BROWSER.lock().await;
    let server = Lab::start();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lab-browser-test");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let chrome = launch(
        &browser,
        &dir.join("profile"),
        &["--hide-scrollbars", "--window-size=1400,1450"],
    );
    let devtools = chrome.devtools.clone();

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
    // Item 9: the force handle, beside the tip while F = 0, is reachable, and a drag of
    // 0.2 m sets F = 0.2 m / (the drawing's m per N).
    let fd = &r["forceDrag"];
    assert_eq!(fd["hit"], json!("force-handle"), "{fd}");
    let fx = 0.2 / fd["scale"].as_f64().unwrap();
    assert!(close(v2(&fd["force"]), [fx, 0.0], 0.2), "{fd}");
    assert_eq!(fd["fx"], json!(fd["force"][0].to_string()), "{fd}");
    // The statics bars are `elbow statics`.
    let (sq, sf) = (v2(&r["statics"]["q"]), v2(&r["statics"]["force"]));
    assert_eq!(sf, [12.5, -7.0]);
    let bars = &r["statics"]["bars"];
    assert!(
        close(v2(&bars["tau"]), statics_tau(&arm, sq, sf, false), 1e-12),
        "{r}"
    );
    assert!(
        close(v2(&bars["total"]), statics_tau(&arm, sq, sf, true), 1e-12),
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
    legible(&r["legible"]);
    student_path(&r);

    // The acrobot: the page drew the shoulder as passive, the server holds it with no
    // torque, and the live swing-up never drove it while it pumped energy in within the
    // elbow's 20 N·m.
    let a = &r["acrobot"];
    assert_eq!(a["still"]["actuated"], json!([false, true]), "{a}");
    assert_eq!(a["still"]["tau"][0].as_f64(), Some(0.0), "{a}");
    assert_eq!(a["still"]["drawn"], json!(["true", "false"]), "{a}");
    assert_eq!(a["still"]["cross"], json!([true, false]), "{a}");
    // Item 10: no holding torque at the passive shoulder, in the table or the diagrams.
    assert!(
        a["still"]["statics"]
            .as_str()
            .unwrap()
            .starts_with("no motor"),
        "{a}"
    );
    assert_eq!(a["still"]["fbdPassive"], json!(true), "{a}");
    assert_eq!(a["sim"], json!("running"), "{a}");
    // A field that is not a number is named on the page, not thrown away silently.
    assert!(
        a["badField"]
            .as_str()
            .unwrap()
            .contains("torque-limit = \"lots\""),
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
    let mut setup = setup_of(&exported.replace("duration = 600.0", "duration = 0.2"));
    setup.config.duration = 0.2;
    let mut samples = Vec::new();
    let run = elbow::simulate(setup, &mut samples, elbow::RunOptions::default());
    assert!(run.is_ok(), "{run:?}");

    // A screenshot of a posed page.
    let mut shot = Cdp::open(&devtools, &format!("{}#demo", server.url())).await;
    shot.until("document.title === 'demo ready'", 30).await;
    let bytes = shot.screenshot().await;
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
    probe_handles_and_labels(&pix, &shot.eval("window.probes").await);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let artifacts = root.join("target/test-artifacts");
    std::fs::create_dir_all(&artifacts).unwrap();
    std::fs::write(artifacts.join("lab.png"), &bytes).unwrap();
    let doc = root.join("docs/figures/lab.png");
    if !doc.exists() || std::env::var_os("ELBOW_UPDATE_FIGURES").is_some() {
        std::fs::write(&doc, &bytes).unwrap();
    }
    drop(chrome);
}

/// Issue 20, item 11: the statics pose's scene and panel are legible (asserted on the DOM
/// state the page drew).
fn legible(l: &Value) {
    // The free-body diagrams' text is shown at 10 px or more (it was 6 px).
    assert!(l["fbdFontPx"].as_f64().unwrap() >= 10.0, "{l}");
    assert!(l["fbdTexts"].as_u64().unwrap() > 5, "{l}");
    // No round-off printed as 3.003e-16.
    for k in ["jac", "det"] {
        assert!(!l[k].as_str().unwrap().contains("e-1"), "{l}");
    }
    assert_eq!(
        l["forceHead"],
        json!(true),
        "the force arrow has a head: {l}"
    );
    assert_eq!(l["forceLabel"], json!("F (12.5, -7.0) N"), "{l}");
    assert_eq!(l["axes"], json!(true), "{l}");
    assert!(l["scale"].as_str().unwrap().ends_with(" m"), "{l}");
    assert!(!l["scaleBar"].as_str().unwrap().is_empty(), "{l}");
    assert_eq!(l["arcs"], json!(true), "{l}");
    let q = v2(&l["q"]);
    let deg = |r: f64| format!("{:.1}°", r.to_degrees());
    assert_eq!(l["q1Label"], json!(format!("q1 {}", deg(q[0]))), "{l}");
    assert_eq!(l["q2Label"], json!(format!("q2 {}", deg(q[1]))), "{l}");
    assert!(
        l["ellipseScale"].as_str().unwrap().contains("|u| = 1"),
        "{l}"
    );
}

/// Issue 20, items 9, 10 and 12 on the student's path: x0 grabbed on a settled run, the
/// statics following the live pose, the whole run plotted with an energy account, the
/// keyboard, and every controller of the menu run.
fn student_path(r: &Value) {
    // Item 10: the statics follow the run and say so.
    let s = &r["liveStatics"];
    assert_eq!(s["live"], json!("true"), "{s}");
    assert!(s["label"].as_str().unwrap().contains("live pose"), "{s}");
    assert!(s["at"].as_f64() > s["t0"].as_f64(), "{s}");
    // Item 9: the tip covers x0, and both are reachable: x0 by its grip, the tip by its
    // middle; dragging the grip moved x0 by the drag and pushed nothing.
    let x = &r["x0"];
    assert_eq!(x["gripHit"], json!("x0-grip"), "{x}");
    assert_eq!(x["tipHit"], json!("tip"), "{x}");
    let (b, a) = (v2(&x["before"]), v2(&x["after"]));
    assert!(close([a[0] - b[0], a[1] - b[1]], [0.15, 0.0], 0.01), "{x}");
    assert_eq!(v2(&x["push"]), [0.0, 0.0], "{x}");
    assert_eq!(x["pushing"], json!(false), "{x}");
    let sc = x["scenario"].as_str().unwrap();
    assert!(sc.contains(&format!("x0 = [{:?}, ", a[0])), "{sc}");
    // Item 12: the whole run is kept (thinned), the window control shows the last 10 s.
    let p = &r["plots"];
    let num = |k: &str| p[k].as_f64().unwrap();
    assert!(num("allFrom") < 0.1 && num("allTo") > 35.0, "{p}");
    // (frames are 0.2 s of simulated time apart at speed 20)
    let span = num("tenTo") - num("tenFrom");
    assert!(span <= 10.0 && span > 9.0, "{p}");
    assert!(p["whole"].as_u64() <= p["max"].as_u64(), "{p}");
    // The energy account: ΔE equals the work done on the arm (the spring's motors did work).
    let w = |v: &Value| ["actuator", "external", "friction"].map(|k| v[k].as_f64().unwrap());
    let (w0, w1) = (w(&p["work0"]), w(&p["work"]));
    let work: f64 = (0..3).map(|i| w1[i] - w0[i]).sum();
    assert!(work.abs() > 0.1, "{p}");
    let gap = num("e") - num("e0") - work;
    eprintln!("energy account: dE - W = {gap:e} J (W = {work} J)");
    assert!(
        gap.abs() < 1e-6 * (1.0 + work.abs()),
        "dE - W = {gap:e}: {p}"
    );
    // No two labels of a plot overlap, and each is inside its canvas.
    for (id, boxes) in p["boxes"].as_object().unwrap() {
        let b: Vec<[f64; 4]> = boxes
            .as_array()
            .unwrap()
            .iter()
            .map(|b| ["x", "y", "w", "h"].map(|k| b[k].as_f64().unwrap()))
            .collect();
        let width = p["widths"][id].as_f64().unwrap();
        for (i, u) in b.iter().enumerate() {
            assert!(u[0] >= 0.0 && u[0] + u[2] <= width, "{id}: {u:?} outside");
            for v in &b[i + 1..] {
                let apart = u[0] + u[2] <= v[0]
                    || v[0] + v[2] <= u[0]
                    || u[1] + u[3] <= v[1]
                    || v[1] + v[3] <= u[1];
                assert!(apart, "{id}: labels overlap: {u:?} {v:?}");
            }
        }
    }
    // Space paused, s stepped while paused, r restarted the run.
    assert_eq!(p["paused"], json!("paused"), "{p}");
    assert!(
        p["stepped"]["to"].as_f64() > p["stepped"]["from"].as_f64(),
        "{p}"
    );
    assert_eq!(p["stepped"]["sim"], json!("paused"), "{p}");
    assert_eq!(p["reset"]["sim"], json!("running"), "{p}");
    assert!(p["reset"]["t"].as_f64().unwrap() < 5.0, "{p}");
    // Every controller of the menu ran 0.2 s from the page; the swing-up on a fully driven
    // arm is refused, saying why.
    let runs = r["controllers"].as_array().unwrap();
    assert!(runs.len() >= 8, "{runs:?}");
    for run in runs {
        if run["kind"] == "swing_up" {
            assert_eq!(run["reply"], json!("error"), "{run}");
            assert!(
                run["status"].as_str().unwrap().contains("passive joint"),
                "{run}"
            );
        } else {
            assert_eq!(run["reply"], json!("state"), "{run}");
            assert!(run["t"].as_f64().unwrap() > 0.2, "{run}");
            assert_eq!(run["sim"], json!("running"), "{run}");
        }
    }
}

/// The screenshot at the handles and labels the page says it drew (issue 20's "Done when"):
/// the tip is the arm's blue, x0's grip green, the wall handle grey; each label's box holds
/// dark text pixels.
fn probe_handles_and_labels(pix: &tiny_skia::Pixmap, probes: &Value) {
    let dpr = probes["dpr"].as_f64().unwrap_or(1.0);
    let at = |p: &Value| {
        let (x, y) = (p[0].as_f64().unwrap() * dpr, p[1].as_f64().unwrap() * dpr);
        let c = pix.pixel(x.round() as u32, y.round() as u32).unwrap();
        [c.red(), c.green(), c.blue()]
    };
    let near = |c: [u8; 3], want: [u8; 3]| c.iter().zip(want).all(|(a, b)| a.abs_diff(b) <= 40);
    let tip = at(&probes["tip"]);
    assert!(near(tip, [0x1f, 0x5f, 0xbf]), "tip is {tip:?}: {probes}");
    let grip = at(&probes["x0Grip"]);
    assert!(
        near(grip, [0x13, 0x8a, 0x52]),
        "x0 grip is {grip:?}: {probes}"
    );
    let wall = at(&probes["wallHandle"]);
    assert!(
        near(wall, [0x55, 0x55, 0x55]),
        "wall handle is {wall:?}: {probes}"
    );
    for (name, b) in probes["labels"].as_object().unwrap() {
        let b: Vec<f64> = b
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() * dpr)
            .collect();
        assert!(b[2] > 8.0 && b[3] > 8.0, "label {name} is drawn: {probes}");
        let mut darkest = 255u8;
        for y in b[1] as u32..(b[1] + b[3]) as u32 {
            for x in b[0] as u32..(b[0] + b[2]) as u32 {
                if let Some(c) = pix.pixel(x, y) {
                    darkest = darkest.min(c.red().max(c.green()).max(c.blue()));
                }
            }
        }
        assert!(darkest < 160, "label {name} has no text pixels: {probes}");
    }
    assert_eq!(probes["texts"]["x0"], json!("x0"), "{probes}");
    assert!(probes["texts"]["scale"].as_str().unwrap().ends_with(" m"));
}

/// JSON values equal with numbers compared as f64 (JavaScript writes 50 where Rust writes
/// 50.0), keys in any order.
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

/// Open `hash` on a fresh browser against `lab`, wait for its self-test (at most 60 s) and
/// return its findings; browser and page errors fail the test.
async fn self_test(browser: &std::path::Path, lab: &Lab, name: &str, hash: &str) -> Value {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let chrome = launch(
        browser,
        &dir.join("profile"),
        &["--hide-scrollbars", "--window-size=1400,1450"],
    );
    let mut page = Cdp::open(&chrome.devtools, &format!("{}#{hash}", lab.url())).await;
    let text = page
        .until("document.getElementById('selftest').textContent", 60)
        .await;
    let r: Value = serde_json::from_str(text.as_str().unwrap()).unwrap();
    eprintln!("{hash}: {r}");
    assert!(page.errors.is_empty(), "browser errors: {:?}", page.errors);
    assert_eq!(r["errors"], json!([]), "page errors: {r}");
    assert_eq!(r["ok"], json!(true), "{r}");
    r
}

/// Issue 20, items 6 and 8: the page's arm is the server's after every edit, to the last
/// bit (per-joint torque limits, inertia 1/12), and an export mid-run holds the current q,
/// q̇ and a 10 s duration.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lab_arm_travels_losslessly_and_export_mid_run_keeps_the_state() {
    let Some(browser) =
        browser_for("lab_arm_travels_losslessly_and_export_mid_run_keeps_the_state")
    else {
        return;
    };
    let _one = ONE_BROWSER.lock().await;
    let arm = Arm::default()
        .with_torque_limits(Some([50.0, 2.0]))
        .unwrap();
    // The scenario the server offers is the acrobot swing-up (its own arm), for item 7.
    let acrobot = common::shipped("acrobot-swingup.toml");
    let lab = Lab::with(elbow_lab::LabOptions {
        arm: arm.clone(),
        scenario: Some(acrobot.clone()),
        ..common::options()
    });
    let r = self_test(&browser, &lab, "lab-armtest", "armtest").await;
    let steps = r["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 5, "{r}");
    assert!(same(&steps[0]["server"], &elbow_lab::arm_json(&arm)), "{r}");
    for s in steps {
        assert!(
            same(&s["page"], &s["server"]),
            "{}: page and server differ",
            s["what"]
        );
    }
    let server = |k: usize| &steps[k]["server"];
    assert!(same(&server(1)["torque_limit"], &json!([50.0, 2.0])));
    assert!(same(&server(1)["link1"]["inertia"], &json!(1.0 / 12.0)));
    assert!(same(
        &server(2)["link2"]["mass"],
        &json!(1.2345678901234567)
    ));
    assert!(same(&server(3)["link1"]["inertia"], &json!(1.0 / 3.0)));
    assert!(same(&server(3)["torque_limit"], &json!([7.5, 0.125])));
    assert_eq!(server(4)["torque_limit"], Value::Null);
    assert!(same(&server(4)["friction"], &json!([0.0, 0.0625])));
    // The export mid-run: what `elbow simulate` reads is the state the page showed.
    let e = &r["exported"];
    let setup = setup_of(e["text"].as_str().unwrap());
    assert_eq!(setup.initial.q, v2(&e["q"]), "{e}");
    assert_eq!(setup.initial.qd, v2(&e["qd"]), "{e}");
    assert!(setup.initial.qd.iter().any(|v| v.abs() > 1e-3), "{e}");
    assert_eq!(setup.config.duration, 10.0);
    // Item 7: the facing changed mid-run is the wall the new run simulates.
    let sc = r["facing"]["scenario"].as_str().unwrap();
    assert!(
        sc.contains("[wall]") && sc.contains("normal = [0.0, 1.0]"),
        "{sc}"
    );
    assert_eq!(r["facing"]["sim"], json!("running"));
    assert!(r["noArm"].as_str().unwrap().contains("names no arm"), "{r}");
    // Item 14: the out-of-reach message is gone once the target is reachable again.
    assert!(
        r["reach"]["during"]
            .as_str()
            .unwrap()
            .contains("out of reach"),
        "{r}"
    );
    assert_eq!(r["reach"]["after"], json!(""), "{r}");
    // Item 14: the marker of a target off the scene is inside the scene, with its position.
    let m = &r["marker"];
    assert_eq!(m["shown"], json!(true), "{m}");
    assert_eq!(m["inside"], json!(true), "the marker is not clipped: {m}");
    assert!(
        m["label"].as_str().unwrap().contains("(5.00, 0.50) m"),
        "{m}"
    );
    arm_editor(&r["editor"]);
    loaded_scenarios(&r["loaded"], &common::setup_of(&acrobot).arm);
}

/// Item 13: a new length gives the uniform rod's com and inertia where they were the
/// defaults (the library's `Link::uniform_rod`), keeps a typed com, and a rejected value is
/// named next to its field, which goes back to the held value.
fn arm_editor(e: &Value) {
    let rod = &e["rod"];
    assert_eq!(rod["reply"], json!("arm"), "{e}");
    // Emptied, to be filled in by the server, as soon as the length changed.
    assert_eq!(rod["auto"], json!(["", "", "auto"]), "{e}");
    let mass = rod["server"]["mass"].as_f64().unwrap();
    let want = elbow::Link::uniform_rod(mass, 0.4);
    assert!(same(&rod["server"]["com"], &json!(want.com)), "{e}");
    assert!(
        same(&rod["server"]["inertia"], &json!(want.inertia.value())),
        "{e}"
    );
    assert!(same(&rod["page"], &rod["server"]), "{e}");
    let kept = &e["kept"];
    assert!(same(&kept["server"]["com"], &json!(0.3)), "{e}");
    assert!(same(&kept["server"]["length"], &json!(0.8)), "{e}");
    assert!(same(&kept["page"], &kept["server"]), "{e}");
    let bad = &e["rejected"];
    assert_eq!(bad["reply"], json!("error"), "{e}");
    assert_eq!(bad["hidden"], json!(false), "{e}");
    assert_eq!(
        bad["nextTo"],
        json!("l1-mass"),
        "shown next to the field: {e}"
    );
    assert_eq!(bad["invalid"], json!("true"), "{e}");
    let msg = bad["message"].as_str().unwrap();
    assert!(msg.contains("mass") && !msg.starts_with("arm:"), "{msg}");
    assert!(same(&bad["value"], &json!(bad["held"].to_string())), "{e}");
    assert!(same(&bad["server"], &bad["held"]), "{e}");
    assert_eq!(e["cleared"], json!(true), "{e}");
}

/// Item 7: the acrobot's own arm and controller became the page's; wall-push (no arm) ran
/// on the page's arm and said so, with its wall drawn where the simulation has it, its
/// controller's values in the form and a contact arrow along the contact force.
fn loaded_scenarios(l: &Value, acrobot: &Arm) {
    let a = &l["acrobot"];
    assert_eq!(a["controller"], json!("swing_up"), "{a}");
    assert_eq!(a["actuated"], json!("false,true"), "{a}");
    assert!(same(&a["server"], &elbow_lab::arm_json(acrobot)), "{a}");
    assert!(same(&a["page"], &a["server"]), "{a}");
    assert_eq!(a["status"], json!(""), "{a}");
    assert_eq!(a["wallOn"], json!(false), "{a}");
    let w = &l["wall"];
    assert_eq!(w["on"], json!(true), "{w}");
    assert_eq!(w["shown"], json!(true), "{w}");
    assert_eq!(v2(&w["point"]), [1.2, 0.0], "{w}");
    assert_eq!(v2(&w["normal"]), [-1.0, 0.0], "{w}");
    let line = w["line"].as_array().unwrap();
    assert_eq!(
        line[0].as_f64(),
        Some(1.2),
        "a vertical wall at x = 1.2: {w}"
    );
    assert_eq!(line[2].as_f64(), Some(1.2), "{w}");
    assert!(same(&w["k"], &json!("100000")), "{w}");
    assert_eq!(w["controller"], json!("force"), "{w}");
    assert_eq!(w["force"], json!(["20", "0"]), "{w}");
    assert_eq!(w["integral"], json!("5"), "{w}");
    let status = w["status"].as_str().unwrap();
    assert!(status.contains("names no arm"), "{status}");
    // The contact arrow starts at the tip and points along the contact force.
    let (arrow, f, tip) = (
        w["arrow"].as_array().unwrap(),
        v2(&w["contact"]),
        v2(&w["tip"]),
    );
    let x: Vec<f64> = arrow.iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(w["arrowShown"], json!(true), "{w}");
    assert!(close([x[0], x[1]], tip, 1e-3), "{w}");
    let (dx, dy) = (x[2] - x[0], x[3] - x[1]);
    let cross = dx * f[1] - dy * f[0];
    assert!(
        dx * f[0] + dy * f[1] > 0.0 && cross.abs() < 1e-6 * f[0].hypot(f[1]),
        "{w}"
    );
    assert!(
        w["contactLabel"].as_str().unwrap().starts_with("contact "),
        "{w}"
    );
    // Item 9: the wall handle under the tip was drawn along the wall and grabbed there.
    let h = &w["handle"];
    assert_eq!(h["hit"], json!("wall-handle"), "{h}");
    let (b, a) = (v2(&h["before"]), v2(&h["after"]));
    assert!(close([a[0] - b[0], a[1] - b[1]], [-0.1, 0.0], 0.01), "{h}");
    assert!(
        h["scenario"]
            .as_str()
            .unwrap()
            .contains(&format!("point = [{:?}, ", a[0])),
        "{h}"
    );
    let rerun = w["rerun"].as_str().unwrap();
    assert!(
        rerun.contains("gravity_compensation = true")
            && rerun.contains("integral_gain = 5.0")
            && rerun.contains("damping = 200.0"),
        "{rerun}"
    );
}

/// Issue 20, items 2 and 5: a scenario over the message limit is refused on the page and
/// the connection stays; an idle close shows its reason; the next action reconnects and
/// the server holds the page's arm again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lab_page_refuses_oversize_and_reconnects_after_an_idle_close() {
    let Some(browser) = browser_for("lab_page_refuses_oversize_and_reconnects_after_an_idle_close")
    else {
        return;
    };
    let _one = ONE_BROWSER.lock().await;
    let lab = Lab::with(elbow_lab::LabOptions {
        limits: elbow_lab::Limits {
            session_idle: std::time::Duration::from_millis(1500),
            ..elbow_lab::Limits::default()
        },
        ..common::options()
    });
    let r = self_test(&browser, &lab, "lab-reconnect", "reconnect").await;
    let big = &r["big"];
    assert_eq!(big["open"], json!(true), "{r}");
    let said = big["status"].as_str().unwrap();
    assert!(
        said.contains("not sent") && said.contains("256 KiB"),
        "{said}"
    );
    let closed = &r["closed"];
    assert_eq!(closed["code"], json!(elbow_lab::session::CLOSE_IDLE), "{r}");
    assert!(closed["reason"].as_str().unwrap().contains("idle"), "{r}");
    assert!(
        closed["status"].as_str().unwrap().contains("idle"),
        "the page shows why: {r}"
    );
    assert_eq!(r["before"]["link2"]["mass"], json!(1.75), "{r}");
    assert!(
        same(&r["after"]["arm"], &r["before"]),
        "the arm is restored: {r}"
    );
    assert!(same(&r["after"]["arm"], &r["after"]["page"]), "{r}");
    assert_eq!(r["after"]["conn"], json!("connected"), "{r}");
}
