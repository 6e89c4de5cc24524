// elbow lab: the self-tests the browser test runs (crates/elbow-lab/tests/browser.rs),
// loaded by lab.js only for `#selftest`, `#demo`, `#armtest` and `#reconnect`. Each writes
// its findings as JSON into <pre id="selftest"> and sets the title.
import {
  $, lab, errors, send, request, showParams, fillArmFields, readArmFields, applyArm,
  runFromHere, runText, world, screen, exportText, setTip, CONTROLLERS, setPose,
} from "/assets/lab.js";
import { windowed, MAX_POINTS } from "/assets/lab-plots.js";

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function until(cond, ms = 5000) {
  const t0 = performance.now();
  while (!cond()) { if (performance.now() - t0 > ms) return false; await sleep(20); }
  return true;
}
function pointer(type, p, target) {
  const [x, y] = screen(p);
  const el = target || document.elementFromPoint(x, y) || $("scene");
  el.dispatchEvent(new PointerEvent(type, { clientX: x, clientY: y, bubbles: true, pointerId: 1, pointerType: "mouse", isPrimary: true }));
}
export async function selftest() {
  const out = { errors, ok: false };
  try {
    await until(() => lab.state && lab.state.sim === "idle" && lab.statics);
    // 1. Drag the tip from where it is to a target: the arm follows through IK.
    const from = lab.state.tip.slice();
    const target = [0.9, 0.8];
    pointer("pointerdown", from, $("tip"));
    for (let k = 1; k <= 10; k++) {
      const p = [from[0] + ((target[0] - from[0]) * k) / 10, from[1] + ((target[1] - from[1]) * k) / 10];
      pointer("pointermove", p);
      await sleep(30);
    }
    pointer("pointerup", target);
    const dragTarget = world({ clientX: screen(target)[0], clientY: screen(target)[1] });
    await until(() => lab.ik && Math.hypot(lab.state.tip[0] - dragTarget[0], lab.state.tip[1] - dragTarget[1]) < 1e-9);
    out.drag = { from, target: dragTarget, q: lab.state.q, tip: lab.state.tip, branch: lab.ik.chosen };
    // 2. Click the ghost: the other branch.
    const ghost = $("ghost-elbow");
    const before = lab.ik.chosen, q2 = lab.state.q[1];
    ghost.dispatchEvent(new PointerEvent("pointerdown", { bubbles: true, pointerId: 1 }));
    await until(() => lab.ik && lab.ik.chosen !== before && Math.sign(lab.state.q[1]) !== Math.sign(q2));
    out.flip = { before, after: lab.ik.chosen, q: lab.state.q, tip: lab.state.tip };
    // 3. Statics: with no force its handle sits beside the tip, grabbed where the browser
    // hit-tests it; dragged 0.2 m to the right it sets Fx; then a force typed in.
    await sleep(100);
    const fh = lab.forceHandleAt.slice();
    const fhHit = (() => { const [x, y] = screen(fh); const e = document.elementFromPoint(x, y); return e && e.id; })();
    pointer("pointerdown", fh);
    pointer("pointermove", [fh[0] + 0.2, fh[1]]);
    pointer("pointerup", [fh[0] + 0.2, fh[1]]);
    out.forceDrag = { hit: fhHit, force: lab.force.slice(), scale: (0.5 * lab.state.workspace[1]) / 50, fx: $("fx").value };
    // Then typed in; read the bars back.
    $("fx").value = "12.5"; $("fy").value = "-7";
    $("fx").dispatchEvent(new Event("input"));
    // (J^T F is not zero for this force at this pose: wait for the reply to the new force.)
    await until(() => lab.statics && lab.force[0] === 12.5 && lab.force[1] === -7 && document.querySelectorAll("#bars .bar").length === 6 && lab.statics.tau[0] !== 0);
    await sleep(200);
    const bars = {};
    document.querySelectorAll("#bars .bar").forEach((b) => {
      const k = b.dataset.row === "Jᵀ F" ? "tau" : b.dataset.row === "g(q)" ? "gravity" : "total";
      (bars[k] = bars[k] || [0, 0])[+b.dataset.joint] = parseFloat(b.dataset.value);
    });
    out.statics = { q: lab.state.q, force: lab.force, bars, fbd: $("fbd").innerHTML.startsWith("<svg") };
    out.legible = legibility();
    // 4. A live simulation advances.
    $("controller").value = "stiffness"; showParams();
    lab.x0 = [lab.state.tip[0] - 0.2, lab.state.tip[1]];
    await runFromHere();
    const f0 = lab.frames;
    await until(() => lab.state.t > 0.5, 8000);
    out.exported = lab.scenarioText;
    out.live = { t: lab.state.t, frames: lab.frames - f0, sim: lab.state.sim, moved: Math.hypot(lab.state.tip[0] - out.flip.tip[0], lab.state.tip[1] - out.flip.tip[1]) };
    // 5. Push the tip while it runs.
    pointer("pointerdown", lab.state.tip, $("tip"));
    pointer("pointermove", [lab.state.tip[0], lab.state.tip[1] + 0.3]);
    await until(() => lab.state.push[1] > 10, 3000);
    out.push = lab.state.push;
    pointer("pointerup", [0, 0]);
    await until(() => lab.state.push[1] === 0, 3000);
    out.released = lab.state.push;
    out.liveStatics = await liveStatics();
    out.x0 = await grabX0();
    out.plots = await plotsAndKeys();
    out.controllers = await everyController();
    send({ cmd: "pause" });
    // 6. An acrobot through the arm editor: Spong's links, elbow motor only, Drake's
    // friction and limit; hanging, a little off; the swing-up pumps energy in.
    fillArmFields(lab.setup.presets.spong);
    $("torque-limit").value = "lots";
    await applyArm();
    const badField = $("status").textContent;
    $("actuated").value = "false,true";
    $("b1").value = "0.1"; $("b2").value = "0.1"; $("torque-limit").value = "20";
    await applyArm();
    await request({ cmd: "pose", q: [-Math.PI / 2 + 0.1, -0.1] }, "state");
    await until(() => $("base").dataset.passive === "true", 3000); // drawn on the next frame
    await until(() => $("t-total-0").textContent.includes("no motor"), 3000);
    const still = { actuated: lab.state.actuated, tau: lab.state.tau,
      statics: $("t-total-0").textContent, fbdPassive: $("fbd").innerHTML.includes("τ1 (passive)"),
      drawn: [$("base").dataset.passive, $("elbow").dataset.passive],
      cross: [$("base-cross").classList.contains("passive"), $("elbow-cross").classList.contains("passive")] };
    $("controller").value = "swing_up"; showParams();
    await request({ cmd: "speed", factor: 2 }, "state");
    lab.history = [];
    await runFromHere();
    const e0 = lab.state.energy.total;
    await until(() => lab.state.t > 2.5 || lab.state.sim === "failed", 15000);
    const live = lab.history.filter((h) => h.sim === "running");
    out.acrobot = { still, e0, e: lab.state.energy.total, t: lab.state.t, sim: lab.state.sim,
      frames: live.length, shoulder_tau: live.map((h) => h.tau[0]),
      elbow_tau_max: Math.max(...live.map((h) => Math.abs(h.tau[1]))),
      scenario: lab.scenarioText, status: $("status").textContent, badField };
    send({ cmd: "pause" });
    out.ok = true;
  } catch (e) {
    out.exception = String(e && e.stack || e);
  }
  report(out);
}
// Issue 20, item 11: what a student reads on the scene and in the statics panel.
function legibility() {
  const svg = $("fbd").querySelector("svg");
  const vb = svg.viewBox.baseVal, scale = svg.getBoundingClientRect().width / (vb && vb.width ? vb.width : svg.width.baseVal.value);
  const sizes = [...svg.querySelectorAll("text")].map((t) => scale * parseFloat(t.getAttribute("font-size") || getComputedStyle(t).fontSize));
  const shown = (id) => { const r = $(id).getBoundingClientRect(); return $(id).style.display !== "none" && r.width + r.height > 0; };
  return {
    fbdFontPx: Math.min(...sizes), fbdTexts: sizes.length,
    jac: $("jac").textContent, det: $("det").textContent,
    forceHead: shown("force-head") && $("force-head").getAttribute("points").split(" ").length === 3,
    forceLabel: $("force-label").textContent,
    axes: shown("axis-x") && shown("axis-y"), scale: $("scale-label").textContent, scaleBar: $("scale-bar").getAttribute("d"),
    q1Label: $("q1-label").textContent, q2Label: $("q2-label").textContent, q: lab.state.q,
    arcs: shown("arc-q1") && shown("arc-q2"),
    ellipseScale: $("ellipse-scale").textContent,
  };
}
// Item 10: during a run the statics panel follows the live pose and says so.
async function liveStatics() {
  const t0 = lab.state.t;
  await until(() => lab.staticsFor && lab.staticsFor.sim === "running" && lab.staticsFor.t > t0, 3000);
  await sleep(100);
  return { label: $("statics-at").textContent, live: $("statics-at").dataset.live, at: lab.staticsFor.t, t0 };
}
// Item 9: a spring run settled on x0 (x0 = the tip, at rest): the tip covers the set point,
// and x0 is still grabbed by its grip (hit-tested as the browser does), the tip by its middle.
async function grabX0() {
  $("controller").value = "stiffness"; showParams();
  lab.x0 = lab.state.tip.slice();
  await runFromHere();
  await until(() => lab.state.t > 0.3, 5000);
  await sleep(50);
  const hit = (p) => { const [x, y] = screen(p); const e = document.elementFromPoint(x, y); return e && e.id; };
  const before = lab.x0.slice(), grip = lab.x0Grip.slice();
  const tipHit = hit(lab.state.tip), gripHit = hit(grip);
  const to = [grip[0] + 0.15, grip[1]];
  pointer("pointerdown", grip);
  pointer("pointermove", to);
  pointer("pointerup", to);
  await until(() => lab.scenarioText.includes(`x0 = [${lab.x0[0]}`) && lab.state.sim === "running", 3000);
  return { tipHit, gripHit, before, after: lab.x0, push: lab.state.push, pushing: lab.pushing, scenario: lab.scenarioText };
}
// Item 12: a long run keeps its start (thinned); the window shows the last 10 s or all;
// the energy account balances; space, s and r drive the run.
async function plotsAndKeys() {
  await request({ cmd: "speed", factor: 20 }, "state");
  $("controller").value = "stiffness"; showParams();
  lab.x0 = [lab.state.tip[0] - 0.3, lab.state.tip[1] + 0.2];
  await runFromHere();
  await until(() => lab.state.t > 35, 8000);
  $("plot-window").value = "all";
  const all = windowed();
  $("plot-window").value = "10";
  const last10 = windowed();
  $("plot-window").value = "all";
  await sleep(50);
  const first = lab.whole[0], last = lab.state;
  const out = { allFrom: all[0].t, allTo: all[all.length - 1].t, tenFrom: last10[0].t, tenTo: last10[last10.length - 1].t,
    whole: lab.whole.length, max: MAX_POINTS, e0: first.energy.total, e: last.energy.total, work0: first.work, work: last.work, boxes: lab.plotBoxes,
    widths: Object.fromEntries([...document.querySelectorAll(".plots canvas")].map((c) => [c.id, c.width])) };
  const key = (k) => document.body.dispatchEvent(new KeyboardEvent("keydown", { key: k, bubbles: true }));
  key(" ");
  await until(() => lab.state.sim === "paused", 3000);
  out.paused = lab.state.sim;
  const tp = lab.state.t;
  key("s");
  await until(() => lab.state.t > tp, 3000);
  out.stepped = { from: tp, to: lab.state.t, sim: lab.state.sim };
  key("r");
  await until(() => lab.state.sim === "running" && lab.state.t < 5, 3000);
  out.reset = { t: lab.state.t, sim: lab.state.sim };
  await request({ cmd: "speed", factor: 1 }, "state");
  return out;
}
// Each controller of the menu runs from the page (LQR and the swing-up from near upright;
// a swing-up on a fully actuated arm is refused with a reason).
async function everyController() {
  const runs = [];
  for (const c of CONTROLLERS) {
    await request({ cmd: "pause" }, "state");
    const q = c.kind === "lqr" || c.kind === "swing_up" ? [Math.PI / 2 + 0.05, -0.05] : [0.3, 0.9];
    await request({ cmd: "pose", q }, "state");
    $("controller").value = c.kind; showParams();
    if (c.kind === "stiffness" || c.kind === "impedance") lab.x0 = [lab.state.tip[0] - 0.1, lab.state.tip[1]];
    $("status").textContent = "";
    const r = await runFromHere();
    await until(() => lab.state.t > 0.2 || lab.state.sim === "failed" || $("status").textContent !== "", 4000);
    runs.push({ kind: c.kind, t: lab.state.t, sim: lab.state.sim, reply: r && r.type, status: $("status").textContent });
  }
  $("wall-on").checked = false;
  return runs;
}
function report(out) {
  const pre = $("selftest");
  pre.textContent = JSON.stringify(out);
  pre.hidden = false;
  document.title = "selftest done";
}

// A page worth a screenshot: a force with its torques and free-body diagrams, then the
// spring controller pulling the tip towards x0 for a moment, paused with its plots.
export async function demo() {
  await until(() => lab.state && lab.statics);
  lab.force = [15, -10]; $("fx").value = 15; $("fy").value = -10;
  await request({ cmd: "tip", target: [1.1, 0.9], branch: "down" }, "state");
  await request({ cmd: "statics", q: lab.state.q, force: lab.force }, "statics");
  $("controller").value = "stiffness"; showParams();
  lab.x0 = [1.35, 0.2];
  // A wall on the right, to show its handle.
  $("wall-on").checked = true;
  lab.wall = { point: [1.75, -0.6], normal: [-1, 0] };
  await runFromHere();
  await until(() => lab.state.t > 1.6, 8000);
  await request({ cmd: "pause" }, "state");
  await sleep(300);
  // Where the handles and labels are on the screen (CSS px), for the test's pixel probes.
  const centre = (id) => { const r = $(id).getBoundingClientRect(); return [r.left + r.width / 2, r.top + r.height / 2]; };
  const box = (id) => { const r = $(id).getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; };
  window.probes = { dpr: window.devicePixelRatio, tip: centre("tip"), x0Grip: centre("x0-grip"), wallHandle: centre("wall-handle"),
    labels: { q1: box("q1-label"), q2: box("q2-label"), scale: box("scale-label"), x0: box("x0-label") },
    texts: { q1: $("q1-label").textContent, scale: $("scale-label").textContent, x0: $("x0-label").textContent } };
  document.title = "demo ready";
}

// Issue 20, items 6 and 8: the arm travels losslessly both ways (the server started on an arm
// with per-joint torque limits and full-precision inertia), after every edit; export mid-run
// writes the current q and q̇ and a 10 s duration.
export async function armtest() {
  const out = { errors, ok: false, steps: [] };
  try {
    await until(() => lab.state && lab.statics);
    out.steps.push({ what: "load", page: readArmFields(), server: lab.setup.arm });
    const edits = [
      () => {},
      () => { $("l2-mass").value = "1.2345678901234567"; },
      () => { $("l1-inertia").value = String(1 / 3); $("torque-limit").value = "7.5, 0.125"; },
      () => { $("torque-limit").value = ""; $("b2").value = "0.0625"; },
    ];
    for (const [k, edit] of edits.entries()) {
      edit();
      lab.serverArm = null;
      const m = await applyArm();
      out.steps.push({ what: `edit ${k}`, page: readArmFields(), server: m && m.arm });
    }
    // Export mid-run: the current state, a sensible duration.
    $("controller").value = "stiffness"; showParams();
    lab.x0 = [lab.state.tip[0] - 0.3, lab.state.tip[1]];
    await runFromHere();
    await until(() => lab.state.t > 0.3 && Math.abs(lab.state.qd[0]) + Math.abs(lab.state.qd[1]) > 1e-3, 8000);
    await request({ cmd: "pause" }, "state");
    out.exported = { text: exportText(), q: lab.state.q, qd: lab.state.qd };
    // Item 7: a new facing mid-run reaches the simulation (the run restarts with it).
    $("wall-on").checked = true;
    await runFromHere();
    $("wall-normal").value = "0,1";
    $("wall-normal").dispatchEvent(new Event("change"));
    await until(() => lab.scenarioText.includes("normal = [0.0, 1.0]") && lab.state.sim === "running", 5000);
    out.facing = { scenario: lab.scenarioText, sim: lab.state.sim };
    await request({ cmd: "pause" }, "state");
    // Item 7: a scenario without an arm runs on the page's arm, and the page says so.
    await runText("duration = 1.0\ndt = 0.001\n[initial]\nq = [0.2, 0.4]\n[controller]\nkind = \"gravity_compensation\"\n");
    out.noArm = $("status").textContent;
    // Item 14: the out-of-reach message goes once the target is back in reach.
    await request({ cmd: "tip", target: [5, 0] }, "state");
    const during = $("status").textContent;
    await request({ cmd: "tip", target: [1, 0.5] }, "state");
    out.reach = { during, after: $("status").textContent };
    out.marker = await targetMarker();
    out.editor = await armEditor();
    out.loaded = await loadScenarios();
    out.ok = true;
  } catch (e) {
    out.exception = String(e && e.stack || e);
  }
  report(out);
}

// Item 14: a target off the scene is drawn inside it, at its edge, with its position.
async function targetMarker() {
  setTip([5, 0.5]);
  await until(() => $("status").textContent.includes("out of reach"), 3000);
  await sleep(100);
  const m = $("target").getBoundingClientRect(), sc = $("scene").getBoundingClientRect();
  return { shown: $("target").style.display !== "none" && m.width > 0,
    inside: m.left >= sc.left && m.right <= sc.right && m.top >= sc.top && m.bottom <= sc.bottom,
    label: $("target-label").textContent, status: $("status").textContent };
}
// Item 13: a new length recomputes the com and inertia left to their defaults; a rejected
// value is named next to its field and the field goes back to the arm the server holds.
async function armEditor() {
  const typed = (id, v) => { $(id).value = v; $(id).dispatchEvent(new Event("input", { bubbles: true })); };
  // The default arm: uniform rods, whose com and inertia are the defaults.
  fillArmFields(lab.setup.presets.default);
  await applyArm();
  typed("l2-length", "0.4");
  const auto = [$("l2-com").value, $("l2-inertia").value, $("l2-com").placeholder];
  const m = await applyArm();
  const rod = { reply: m && m.type, server: lab.serverArm.link2, page: readArmFields().link2, auto };
  // Typed by the user: kept when the length changes.
  typed("l1-com", "0.3");
  typed("l1-length", "0.8");
  await applyArm();
  const kept = { server: lab.serverArm.link1, page: readArmFields().link1 };
  const held = lab.serverArm.link1.mass;
  typed("l1-mass", "-2");
  const bad = await applyArm();
  const err = $("arm-error");
  const rejected = { reply: bad && bad.type, message: err.textContent, hidden: err.hidden,
    nextTo: err.previousElementSibling && err.previousElementSibling.id, value: $("l1-mass").value,
    invalid: $("l1-mass").getAttribute("aria-invalid"), held, server: lab.serverArm.link1.mass };
  typed("l1-mass", "1");
  await applyArm();
  return { rod, kept, rejected, cleared: err.hidden };
}
// Item 7: a loaded scenario's arm, controller and wall are the page's: the acrobot's arm
// (its own, from the editor's text) with its controller; then wall-push, which names no
// arm, runs on it and says so, its wall drawn where the simulation has it.
async function loadScenarios() {
  await request({ cmd: "pause" }, "state");
  const text = lab.setup.scenario; // the server started with the acrobot swing-up
  await runText(text);
  await until(() => lab.state.sim === "running" && lab.state.t > 0.1, 5000);
  const acrobot = { controller: $("controller").value, actuated: $("actuated").value, page: readArmFields(),
    server: lab.serverArm, status: $("status").textContent, wallOn: $("wall-on").checked };
  const wallPush = "name = \"wall-push\"\nduration = 3.0\ndt = 1e-3\n[initial]\ntip = [1.1, 0.4]\nbranch = \"up\"\n" +
    "[controller]\nkind = \"force\"\nforce = [20.0, 0.0]\ndamping = 30.0\nintegral_gain = 5.0\ngravity_compensation = true\n" +
    "[wall]\npoint = [1.2, 0.0]\nnormal = [-1.0, 0.0]\nstiffness = 1e5\ndamping = 200.0\n";
  // A fully driven arm first (the acrobot would fall): the default arm.
  fillArmFields(lab.setup.presets.default || lab.setup.arm);
  await applyArm();
  await runText(wallPush);
  await until(() => lab.state.sim === "running" && Math.hypot(...lab.state.contact_force) > 5, 5000);
  await sleep(100);
  const w = $("wall"), a = $("contact-arrow");
  const wall = { on: $("wall-on").checked, shown: $("wall-g").style.display !== "none", point: lab.wall.point, normal: lab.wall.normal,
    line: ["x1", "y1", "x2", "y2"].map((k) => parseFloat(w.getAttribute(k))), k: $("wall-k").value,
    controller: $("controller").value, force: [$("p-force_x").value, $("p-force_y").value], integral: $("p-integral_gain").value,
    status: $("status").textContent, contact: lab.state.contact_force, tip: lab.state.tip,
    arrow: ["x1", "y1", "x2", "y2"].map((k) => parseFloat(a.getAttribute(k))), arrowShown: a.style.display !== "none",
    contactLabel: $("contact-label").textContent };
  // Item 9: the wall's handle at the pressed tip is drawn along the wall, grabbed there and
  // dragged 0.1 m to the left: the run goes on against the moved wall.
  lab.wall.point = lab.state.tip.slice();
  await sleep(100);
  const wh = lab.wallHandleAt.slice(), before = lab.wall.point.slice();
  const whHit = (() => { const [x, y] = screen(wh); const e = document.elementFromPoint(x, y); return e && e.id; })();
  pointer("pointerdown", wh);
  pointer("pointermove", [wh[0] - 0.1, wh[1]]);
  pointer("pointerup", [wh[0] - 0.1, wh[1]]);
  await until(() => lab.scenarioText.includes(`point = [${lab.wall.point[0]}`) && lab.state.sim === "running", 3000);
  wall.handle = { hit: whHit, at: wh, tip: lab.state.tip, before, after: lab.wall.point.slice(), scenario: lab.scenarioText };
  // Run from here on the loaded set-up: the page writes the table the form lacks (gravity
  // compensation) and the wall's damping as loaded.
  await runFromHere();
  wall.rerun = lab.scenarioText;
  await request({ cmd: "pause" }, "state");
  return { acrobot, wall };
}

// Issue 20, items 2 and 5: an oversized scenario is refused on the page (the socket stays
// open); an idle close shows its reason; the next action reconnects and restores the arm.
export async function reconnect() {
  const out = { errors, ok: false };
  try {
    await until(() => lab.state && lab.statics);
    $("scenario").value = "# " + "x".repeat(lab.setup.limits.max_message_bytes) + "\nduration = 1.0\n";
    $("run-text").click();
    await sleep(300);
    out.big = { status: $("status").textContent, open: lab.closed === null };
    $("l2-mass").value = "1.75";
    await applyArm();
    out.before = lab.serverArm;
    await until(() => lab.closed !== null, 10000);
    await sleep(100);
    out.closed = { code: lab.closed.code, reason: lab.closed.reason, conn: $("conn").textContent, status: $("status").textContent };
    // The user acts: the page reconnects and restores the arm it had.
    lab.serverArm = null;
    $("q1n").dispatchEvent(new Event("change", { bubbles: true }));
    await until(() => lab.reconnects === 1 && lab.serverArm, 5000);
    out.after = { arm: lab.serverArm, page: readArmFields(), conn: $("conn").textContent };
    out.ok = true;
  } catch (e) {
    out.exception = String(e && e.stack || e);
  }
  report(out);
}
