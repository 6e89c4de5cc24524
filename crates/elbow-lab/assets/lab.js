// elbow lab: the page. Every number shown comes from the server (the elbow library);
// this file only draws, reads the controls and speaks the protocol (README, "elbow lab").
// The scene is drawn by lab-scene.js, the plots by lab-plots.js.
import { draw, world, forceScale, screen } from "/assets/lab-scene.js";
import { clearHistory, record, drawPlots } from "/assets/lab-plots.js";
import { armToml, readArmFields, fillArmFields, applyArm, onArmInput } from "/assets/lab-arm.js";
export { armToml, readArmFields, fillArmFields, applyArm };

export const $ = (id) => document.getElementById(id);
export const errors = [];
window.addEventListener("error", (e) => errors.push(String(e.message)));
window.addEventListener("unhandledrejection", (e) => errors.push(String(e.reason)));
const origError = console.error.bind(console);
console.error = (...a) => { errors.push(a.map(String).join(" ")); origError(...a); };

export const lab = {
  setup: null,          // /api/setup
  state: null,          // latest state message
  ik: null,             // latest ik message
  statics: null,        // latest statics message
  branch: "up",
  force: [0, 0],        // statics force the tip exerts (N)
  x0: null,             // spring / impedance set point (m)
  wall: { point: [1.2, 0], normal: [-1, 0] },
  scenarioText: null,   // the last scenario sent with run
  history: [],          // live frames of the last 30 s, every one (lab-plots.js)
  whole: [],            // the whole run, thinned (lab-plots.js)
  stride: 1, seen: 0,
  plotBoxes: {},        // where each plot's labels went (for the browser test)
  loaded: null,         // the last scenario the page loaded: {kind, table, angles} of its controller
  derived: {},          // arm fields left to their defaults ("l1-com": true, ...)
  pushing: false,
  pointer: null,        // world coordinates of the pointer while dragging
  frames: 0,
  armToml: null,        // the last arm the server accepted from this page (restored on reconnect)
  closed: null,         // the last close event's {code, reason}
  reconnects: 0,
};
// Close codes the server uses (the crate's README, "Limits and close codes").
const CLOSE_IDLE = 4000;
const PUSH_STIFFNESS = 200; // N/m: the virtual spring between the pointer and the tip
const STATICS_PERIOD_MS = 250; // statics and free-body diagrams of a live run, refreshed
let ws = null;
let nextId = 1;
const waiters = new Map(); // id -> {type, resolve}

export function fmt(v, d = 4) {
  if (v === null || v === undefined || !Number.isFinite(v)) return "–";
  const a = Math.abs(v);
  // Round-off (|v| far below the shown digits) prints as a clean 0, not 3.003e-16.
  if (a < 1e-12) return (0).toFixed(d);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(3);
  return v.toFixed(d);
}
const pair = (p, d) => `(${fmt(p[0], d)}, ${fmt(p[1], d)})`;
export function tomlNum(v) {
  if (!Number.isFinite(v)) throw new Error(`not a finite number: ${v}`);
  const s = String(v);
  return /[.eE]/.test(s) ? s : s + ".0";
}
export const tomlPair = (p) => `[${tomlNum(p[0])}, ${tomlNum(p[1])}]`;

// ---------------------------------------------------------------- protocol
export function send(cmd) {
  if (!ws || ws.readyState !== WebSocket.OPEN) { connectAgain(); return null; }
  const id = nextId++;
  const text = JSON.stringify({ ...cmd, id });
  // The server closes the connection on a message over its limit: say so here instead.
  const max = lab.setup && lab.setup.limits ? lab.setup.limits.max_message_bytes : Infinity;
  const bytes = new TextEncoder().encode(text).length;
  if (bytes > max) {
    $("status").textContent = `not sent: this ${cmd.cmd} is ${(bytes / 1024).toFixed(0)} KiB; the lab takes up to ${(max / 1024).toFixed(0)} KiB per message`;
    return null;
  }
  ws.send(text);
  return id;
}
// Send and wait for the reply of `type` (or an error) with the same id.
export function request(cmd, type) {
  return new Promise((resolve) => {
    const id = send(cmd);
    if (id === null) return resolve(null);
    waiters.set(id, { type, resolve });
  });
}

// One in-flight request per channel; the newest pending one replaces older ones. A reply
// that never comes (the server drops replies a slow page cannot take) frees it after 0.5 s.
function gated() {
  let busy = false, pending = null, timer = null;
  const done = () => {
    clearTimeout(timer);
    busy = false;
    if (pending) { const p = pending; pending = null; go(p); }
  };
  const go = (cmd) => {
    busy = true;
    const id = send(cmd);
    if (id === null) { busy = false; return; }
    waiters.set(id, { type: "*", resolve: done });
    timer = setTimeout(() => { waiters.delete(id); done(); }, 500);
  };
  const f = (cmd) => { if (busy) pending = cmd; else go(cmd); };
  f.cancel = () => { pending = null; };
  return f;
}
const sendTip = gated();
const sendPose = gated();
const sendStatics = gated();
const sendPush = gated();

// The connection: opened at start, and again after any close. An idle close (the server
// frees a session nobody uses) waits for the user's next action; any other close retries
// after a second or two. Reopened, the page restores its arm, speed and pose.
let retry = null;
function connect() {
  clearTimeout(retry); retry = null;
  ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onopen = () => {
    $("conn").textContent = "connected"; $("conn").className = "pill ok";
    if (lab.closed) { lab.reconnects++; $("status").textContent = ""; }
    restore();
  };
  ws.onclose = (e) => {
    lab.closed = { code: e.code, reason: e.reason };
    $("conn").textContent = e.code === CLOSE_IDLE ? "idle: reconnects on your next action" : `closed (${e.code})`;
    $("conn").className = "pill bad";
    $("status").textContent = e.reason ? `connection closed: ${e.reason}` : `connection closed (${e.code}); reconnecting`;
    for (const [id, w] of waiters) { waiters.delete(id); w.resolve(null); }
    if (e.code !== CLOSE_IDLE) retry = setTimeout(connect, 1500);
  };
  ws.onmessage = (ev) => onMessage(JSON.parse(ev.data));
}
// On a user action while closed: open again now.
function connectAgain() {
  if (ws && (ws.readyState === WebSocket.OPEN || ws.readyState === WebSocket.CONNECTING)) return;
  connect();
}
async function restore() {
  if (lab.armToml) await request({ cmd: "arm", toml: lab.armToml }, "arm");
  const speed = parseFloat($("speed").value);
  if (speed !== 1) await request({ cmd: "speed", factor: speed }, "state");
  setPose(lab.state ? lab.state.q : [0.4, 1.2]);
}

function onMessage(m) {
  if (m.type === "state") onState(m);
  else if (m.type === "ik") onIk(m);
  else if (m.type === "statics") onStatics(m);
  else if (m.type === "error") onError(m);
  else if (m.type === "arm") lab.serverArm = m.arm;
  if (m.id !== undefined && waiters.has(m.id)) {
    const w = waiters.get(m.id);
    if (w.type === "*" || w.type === m.type || m.type === "error") {
      waiters.delete(m.id);
      w.resolve(m);
    }
  }
}

function onError(m) {
  $("status").textContent = m.message;
  lab.reachError = m.message.includes("out of reach") || m.message.includes("at the base") || m.message.includes("inner radius");
  if (lab.reachError) $("ikmsg").textContent = m.message;
}

function onState(m) {
  lab.state = m;
  // A pose answered: an out-of-reach message no longer holds.
  if (m.id !== undefined && lab.reachError) { lab.reachError = false; $("status").textContent = ""; }
  lab.frames++;
  const live = m.sim !== "idle";
  if (live && !(lab.runPending && m.id === undefined)) {
    record(m);
    if (lab.pushing && lab.pointer) pushTowards(lab.pointer);
  } else {
    $("ikmsg").textContent = "";
  }
  // Statics follow the pose: each static pose, and the live one a few times a second.
  if (!live && m.id !== undefined) requestStatics();
  else if (live && performance.now() - (lab.staticsAt || 0) > STATICS_PERIOD_MS) requestStatics();
  // Draw at most once per animation frame, however fast frames arrive.
  if (!lab.drawPending) {
    lab.drawPending = true;
    requestAnimationFrame(render);
  }
}
function render() {
  lab.drawPending = false;
  syncSliders();
  showKinematics();
  showSim();
  draw();
}

function onIk(m) {
  lab.ik = m;
  lab.branch = m.chosen;
  $("branch").textContent = m.chosen;
  $("ikmsg").textContent = m.solutions.length === 1 ? "on the workspace boundary: both branches coincide" : "";
}

// ---------------------------------------------------------------- kinematics panel
const toUnit = (r) => ($("units").value === "deg" ? (r * 180) / Math.PI : r);
const fromUnit = (v) => ($("units").value === "deg" ? (v * Math.PI) / 180 : v);
function syncSliders() {
  const q = lab.state.q;
  const rad = $("units").value === "rad";
  for (const [i, k] of [[0, "q1"], [1, "q2"]]) {
    const s = $(k);
    s.min = rad ? -Math.PI : -180; s.max = rad ? Math.PI : 180; s.step = rad ? 0.001 : 0.1;
    if (document.activeElement !== s) s.value = toUnit(wrap(q[i]));
    if (document.activeElement !== $(k + "n")) $(k + "n").value = toUnit(q[i]).toFixed(rad ? 4 : 2);
  }
}
const wrap = (a) => Math.atan2(Math.sin(a), Math.cos(a)); // display only
function readQ(src) {
  const v = (k) => fromUnit(parseFloat($(k + src).value));
  return [v("q1"), v("q2")];
}
function showKinematics() {
  const m = lab.state;
  $("tipxy").textContent = pair(m.tip, 3) + " m";
  $("elbowxy").textContent = pair(m.elbow, 3) + " m";
  const j = m.jacobian;
  $("jac").textContent = `[[${fmt(j[0][0], 3)}, ${fmt(j[0][1], 3)}], [${fmt(j[1][0], 3)}, ${fmt(j[1][1], 3)}]] m/rad`;
  $("det").textContent = fmt(m.det) + " m²";
  $("manip").textContent = fmt(m.manipulability) + " m²";
  $("singular").hidden = !m.singular;
  if (m.sim === "idle" && lab.ik === null) $("branch").textContent = m.q[1] > 0 ? "down" : "up";
}

export function setPose(q) { lab.ik = null; sendPose({ cmd: "pose", q }); }
export function setTip(target, branch) {
  lab.target = target;
  sendTip({ cmd: "tip", target, branch: branch || lab.branch });
}
export function flipBranch() {
  if (!lab.state) return Promise.resolve(null);
  const other = (lab.ik ? lab.ik.chosen : $("branch").textContent) === "up" ? "down" : "up";
  lab.target = lab.state.tip;
  return request({ cmd: "tip", target: lab.state.tip, branch: other }, "state");
}

// ---------------------------------------------------------------- statics panel
function requestStatics() {
  if (!lab.state) return;
  lab.staticsAt = performance.now();
  // The diagrams are laid out for the width they are shown at, so their text is its size.
  const width = Math.round($("fbd").clientWidth || 1100);
  const m = lab.state;
  sendStatics({ cmd: "statics", q: m.q, force: lab.force, width });
  lab.staticsFor = { t: m.t, sim: m.sim, actuated: m.actuated || [true, true] };
}
function readForce() {
  const f = [parseFloat($("fx").value), parseFloat($("fy").value)];
  if (f.every(Number.isFinite)) { lab.force = f; requestStatics(); draw(); }
}
function onStatics(m) {
  lab.statics = m;
  const at = lab.staticsFor || { sim: "idle", actuated: [true, true] };
  for (const k of ["tau", "gravity", "total"])
    for (const i of [0, 1]) $(`t-${k}-${i}`).textContent = fmt(m[k][i], 3);
  // A passive joint has no motor: the total is what one would need, and nothing supplies it.
  for (const i of [0, 1]) {
    const cell = $(`t-total-${i}`);
    cell.classList.toggle("passive", !at.actuated[i]);
    if (!at.actuated[i]) cell.textContent = `no motor (needs ${fmt(m.total[i], 3)})`;
  }
  const live = at.sim !== "idle";
  $("statics-at").textContent = live
    ? `at the live pose, t = ${at.t.toFixed(2)} s (static balance at that pose; the arm is moving)`
    : "at the pose shown (static balance)";
  $("statics-at").dataset.live = live;
  drawBars(m, at.actuated);
  $("fbd").innerHTML = m.fbd_svg;
}
function drawBars(m, actuated = [true, true]) {
  const svg = $("bars");
  const rows = [["Jᵀ F", m.tau, "#d0481f"], ["g(q)", m.gravity, "#6b7380"], ["total", m.total, "#1f5fbf"]];
  const vals = rows.flatMap((r) => r[1].map(Math.abs));
  const max = Math.max(1e-9, ...vals);
  const cx = 200, half = 140;
  let out = `<line x1="${cx}" y1="0" x2="${cx}" y2="130" stroke="#999"/>`;
  rows.forEach(([name, v, color], r) => {
    [0, 1].forEach((i) => {
      const y = 6 + (r * 2 + i) * 20;
      const w = (Math.abs(v[i]) / max) * half;
      const x = v[i] >= 0 ? cx : cx - w;
      out += `<text x="4" y="${y + 12}" font-size="12">${name} τ${i + 1}</text>`;
      const none = name === "total" && !actuated[i];
      out += `<rect class="bar" data-row="${name}" data-joint="${i}" data-value="${v[i]}" x="${x}" y="${y}" width="${w}" height="14" fill="${none ? "none" : color}" stroke="${color}" stroke-dasharray="${none ? "3 2" : "none"}" opacity="${i ? 0.65 : 1}"/>`;
      out += `<text x="${v[i] >= 0 ? cx - 4 : cx + 4}" y="${y + 12}" font-size="11" text-anchor="${v[i] >= 0 ? "end" : "start"}">${none ? "no motor: " : ""}${fmt(v[i], 2)}</text>`;
    });
  });
  svg.innerHTML = out;
}

// ---------------------------------------------------------------- dynamics panel
// The controller menu, built from this list: a kind as a scenario names it, its label, and
// the form's fields [name, default, unit] with how each is written into [controller]
// (`write`). A kind the page has no form for (computed_torque, or one a newer scenario crate
// adds) still runs from a loaded scenario: its table is written back as it was given.
// The library's defaults fill what a form leaves out: LQR Q = diag(10, 10, 1, 1), R = 1
// about upright; the swing-up's gains for the arm's actuation.
const rad = (d) => (d * Math.PI) / 180;
export const CONTROLLERS = [
  { kind: "none", label: "none (free swing)", params: [] },
  { kind: "gravity_compensation", label: "gravity compensation", params: [] },
  { kind: "pd", label: "joint PD", params: [["kp", 50], ["kd", 10], ["target1", 30, "°"], ["target2", 60, "°"], ["gravity_compensation", true]],
    write: (n, b) => [`kp = ${tomlNum(n("kp"))}`, `kd = ${tomlNum(n("kd"))}`, `target = ${tomlPair([rad(n("target1")), rad(n("target2"))])}`, `gravity_compensation = ${b("gravity_compensation")}`] },
  { kind: "stiffness", label: "spring (stiffness K, D, x0)", params: [["stiffness", 200], ["damping", 10], ["gravity_compensation", true]],
    write: (n, b, x0) => [`stiffness = ${tomlNum(n("stiffness"))}`, `damping = ${tomlNum(n("damping"))}`, `x0 = ${tomlPair(x0)}`, `gravity_compensation = ${b("gravity_compensation")}`] },
  { kind: "impedance", label: "impedance", params: [["stiffness", 200], ["damping", 30], ["inertia", 2]],
    write: (n, b, x0) => [`stiffness = ${tomlNum(n("stiffness"))}`, `damping = ${tomlNum(n("damping"))}`, `inertia = ${tomlNum(n("inertia"))}`, `x0 = ${tomlPair(x0)}`] },
  { kind: "force", label: "force control (wall)", params: [["force_x", 20], ["force_y", 0], ["damping", 30], ["integral_gain", 0]],
    write: (n) => [`force = ${tomlPair([n("force_x"), n("force_y")])}`, `damping = ${tomlNum(n("damping"))}`, `integral_gain = ${tomlNum(n("integral_gain"))}`] },
  { kind: "lqr", label: "LQR balance (upright)", params: [] },
  { kind: "swing_up", label: "swing-up + LQR (acrobot, pendubot)", params: [] },
  // Optimal motions (docs/scenarios.md): a plan to upright at rest solved when the run
  // starts, followed with time-varying LQR gains; and receding-horizon iLQR.
  { kind: "tvlqr", label: "plan + TVLQR (to upright)", params: [["plan_duration", 2], ["plan_dt", 0.01]],
    write: (n) => [`plan = { duration = ${tomlNum(n("plan_duration"))}, dt = ${tomlNum(n("plan_dt"))}, state = [1.0, 1.0, 0.1, 0.1], torque = 0.1, final = [1000.0, 1000.0, 100.0, 100.0] }`] },
  { kind: "mpc", label: "MPC (receding-horizon iLQR, upright)", params: [["horizon", 0.5], ["plan_dt", 0.01], ["control_rate", 100]],
    write: (n) => [`horizon = ${tomlNum(n("horizon"))}`, `plan_dt = ${tomlNum(n("plan_dt"))}`, `control_rate = ${tomlNum(n("control_rate"))}`] },
];
const controllerOf = (kind) => CONTROLLERS.find((c) => c.kind === kind);
// The menu: every listed kind, and a loaded scenario's kind the list lacks.
function buildControllerMenu(selected) {
  const sel = $("controller");
  const kinds = CONTROLLERS.map((c) => [c.kind, c.label]);
  if (!controllerOf(selected)) kinds.push([selected, `${selected} (as the loaded scenario sets it)`]);
  sel.innerHTML = "";
  for (const [kind, text] of kinds) {
    const o = document.createElement("option");
    o.value = kind; o.textContent = text;
    sel.appendChild(o);
  }
  sel.value = selected;
}
export function showParams() {
  const kind = $("controller").value;
  const box = $("params");
  box.innerHTML = "";
  const loaded = lab.loaded && lab.loaded.kind === kind ? lab.loaded : null;
  const c = controllerOf(kind);
  if (!c) box.textContent = "set by the loaded scenario (its [controller] table is kept as written)";
  for (const [name, def, unit] of c ? c.params : []) {
    const l = document.createElement("label");
    if (typeof def === "boolean") {
      l.innerHTML = `<input type="checkbox" id="p-${name}" ${def ? "checked" : ""}> ${name.replace(/_/g, " ")}`;
    } else {
      l.innerHTML = `${name.replace(/_/g, " ")} <input id="p-${name}" class="num" type="number" step="any" value="${def}">${unit || ""}`;
    }
    box.appendChild(l);
    const v = loaded ? fromTable(name, loaded) : undefined;
    if (typeof v === "boolean") $("p-" + name).checked = v;
    else if (Number.isFinite(v)) $("p-" + name).value = String(v);
  }
  if (kind === "force") $("wall-on").checked = true;
  if ((kind === "stiffness" || kind === "impedance") && lab.state && !lab.x0) lab.x0 = lab.state.tip.slice();
  draw();
}
// A form field's value in a loaded [controller] table (undefined: the table does not set it).
function fromTable(name, { table, angles }) {
  const pairAt = (key, i) => (Array.isArray(table[key]) ? table[key][i] : undefined);
  if (name === "target1" || name === "target2") {
    const v = pairAt("target", name === "target1" ? 0 : 1);
    return typeof v === "number" && angles !== "deg" ? (v * 180) / Math.PI : v;
  }
  if (name === "force_x" || name === "force_y") return pairAt("force", name === "force_x" ? 0 : 1);
  return table[name];
}
// A JSON value as TOML (numbers, booleans, strings, arrays, inline tables).
function tomlValue(v) {
  if (typeof v === "number") return tomlNum(v);
  if (typeof v === "boolean") return String(v);
  if (typeof v === "string") return JSON.stringify(v);
  if (Array.isArray(v)) return `[${v.map(tomlValue).join(", ")}]`;
  return `{ ${Object.entries(v).map(([k, x]) => `${k} = ${tomlValue(x)}`).join(", ")} }`;
}
const pnum = (n) => { const v = parseFloat($("p-" + n).value); if (!Number.isFinite(v)) throw new Error(`${n} is not a number`); return v; };
const pbool = (n) => $("p-" + n).checked;

// The current set-up as a scenario file `elbow simulate` runs.
// Live runs from the page last 600 s (they go on until stopped); an exported file says 10 s.
export const LIVE_DURATION = 600, EXPORT_DURATION = 10;
export function scenarioToml(from, duration = LIVE_DURATION) {
  const kind = $("controller").value;
  const q = from ? from.q : lab.state.q;
  const qd = from ? from.qd : [0, 0];
  const L = [`# exported by elbow lab`, `name = "lab"`, `duration = ${tomlNum(duration)}`, `dt = 0.001`, `integrator = "rk4"`, ``];
  L.push(armToml(true));
  L.push(`[initial]`, `q = ${tomlPair(q)}`, `qd = ${tomlPair(qd)}`, ``);
  L.push(`[controller]`, `kind = "${kind}"`);
  const x0 = lab.x0 || lab.state.tip;
  const c = controllerOf(kind);
  const written = c && c.write ? c.write(pnum, pbool, x0) : [];
  L.push(...written);
  // What a loaded scenario's table sets beyond the form (an LQR's weights, a kind with no
  // form), as it was written; a table in degrees is only re-read through the form.
  const loaded = lab.loaded && lab.loaded.kind === kind ? lab.loaded : null;
  if (!c && (!loaded || loaded.angles === "deg"))
    throw new Error(`controller "${kind}": run it with "run this scenario" (the page writes its table only from a scenario in radians)`);
  if (loaded && loaded.angles !== "deg") {
    const keys = new Set(written.map((l) => l.split(" = ")[0]));
    for (const [k, v] of Object.entries(loaded.table))
      if (k !== "kind" && !keys.has(k)) L.push(`${k} = ${tomlValue(v)}`);
  }
  if ($("wall-on").checked) {
    L.push(``, `[wall]`, `point = ${tomlPair(lab.wall.point)}`, `normal = ${tomlPair(lab.wall.normal)}`);
    L.push(`stiffness = ${tomlNum(parseFloat($("wall-k").value))}`, `damping = ${tomlNum(lab.wall.damping ?? 200)}`);
    if (lab.wall.friction) L.push(`friction = ${tomlNum(lab.wall.friction)}`);
  }
  return L.join("\n") + "\n";
}

export function run(text) {
  clearHistory();
  lab.scenarioText = text;
  // Frames of the run this one replaces may still be on their way: none is plotted before
  // the new run's first state (the reply, which carries the command's id).
  lab.runPending = true;
  return request({ cmd: "run", scenario: text }, "state").then((m) => { lab.runPending = false; return m; });
}
// A scenario from the editor: the server says what it runs (describe), the page takes it
// on (its arm, controller and wall), then runs it. One that names no arm runs on the
// page's arm: said so.
export async function runText(text) {
  const d = await request({ cmd: "describe", scenario: text }, "scenario");
  if (!d || d.type !== "scenario") return d; // refused here or by the server: the status says why
  if (!(await adoptScenario(d))) return null;
  const r = await run(text);
  if (r && r.type === "state")
    $("status").textContent = d.arm_source === "session"
      ? `this scenario names no arm: it runs on the page's arm (Arm panel: ${armSummary(d.arm)})`
      : "";
  return r;
}
const armSummary = (a) => {
  const [s, e] = a.actuated || [true, true];
  const motors = s && e ? "both joints driven" : s ? "shoulder only, a pendubot" : e ? "elbow only, an acrobot" : "no motors";
  return `links ${a.link1.length} m and ${a.link2.length} m, ${motors}`;
};
// Show what a described scenario runs: its arm (held by the server from now on), its
// controller in the menu with its values, its wall or floor.
export async function adoptScenario(d) {
  if (d.arm_source === "scenario") {
    fillArmFields(d.arm);
    const held = await applyArm();
    if (!held || held.type !== "arm") return false;
  }
  lab.loaded = { kind: d.controller.kind, table: d.controller, angles: d.angles };
  if (Array.isArray(d.controller.x0)) lab.x0 = d.controller.x0.slice();
  buildControllerMenu(d.controller.kind);
  showParams();
  $("wall-on").checked = !!d.wall;
  if (d.wall) {
    lab.wall = { point: d.wall.point.slice(), normal: d.wall.normal.slice(), damping: d.wall.damping, friction: d.wall.friction };
    $("wall-k").value = String(d.wall.stiffness);
    const value = d.wall.normal.join(",");
    const sel = $("wall-normal");
    if (![...sel.options].some((o) => o.value === value)) {
      const o = document.createElement("option");
      o.value = value; o.textContent = `(${d.wall.normal.map((v) => fmt(v, 3)).join(", ")}) from the scenario`;
      sel.appendChild(o);
    }
    sel.value = value;
  }
  draw();
  return true;
}
export function runFromHere() {
  let text;
  try { text = scenarioToml(lab.state && lab.state.sim !== "idle" ? lab.state : null); }
  catch (e) { $("status").textContent = e.message; return Promise.resolve(null); }
  $("scenario").value = text;
  return run(text);
}
function showSim() {
  const m = lab.state;
  const live = m.sim === "running" || m.sim === "paused";
  $("simt").textContent = m.sim === "idle" ? "–" : m.t.toFixed(3);
  $("simstatus").textContent = m.sim;
  $("pause").disabled = !live;
  $("pause").textContent = m.sim === "paused" ? "resume" : "pause";
  $("step").disabled = !live;
  $("reset").disabled = !lab.scenarioText;
  if (m.sim !== "idle") drawPlots();
}

// The scene and the plots: lab-scene.js, lab-plots.js.
export { world, screen };

function pushTowards(p) {
  const tip = lab.state.tip;
  const f = [PUSH_STIFFNESS * (p[0] - tip[0]), PUSH_STIFFNESS * (p[1] - tip[1])];
  sendPush({ cmd: "push", force: f });
}

let drag = null;
function onDown(ev) {
  if (!lab.state) return;
  const id = ev.target.id;
  const live = lab.state.sim === "running" || lab.state.sim === "paused";
  if (id === "ghost" || id === "ghost-elbow") { flipBranch(); return; }
  if (id === "tip" && live) drag = "push";
  else if (id === "tip") drag = "tip";
  else if (id === "force-handle") {
    // The head keeps its offset from the pointer (grabbed beside the tip when F = 0).
    drag = "force";
    const p = world(ev), h = lab.forceHandleAt;
    lab.dragOffset = [p[0] - h[0], p[1] - h[1]];
    lab.forceFrom = lab.forceHead.slice();
  }
  else if (id === "x0" || id === "x0-grip" || id === "x0-stem") {
    // Grabbed by the ring or by its grip: x0 keeps its offset from the pointer.
    drag = "x0";
    const p = world(ev);
    lab.dragOffset = [p[0] - lab.x0[0], p[1] - lab.x0[1]];
  } else if (id === "wall-handle") {
    // The wall moves with the pointer from where it was (its handle may sit beside its point).
    drag = "wall";
    lab.grabAt = world(ev);
    lab.wallFrom = lab.wall.point.slice();
  }
  else return;
  $("scene").setPointerCapture && ev.pointerId !== undefined && safeCapture(ev);
  ev.preventDefault();
  onMove(ev);
}
function safeCapture(ev) { try { $("scene").setPointerCapture(ev.pointerId); } catch (_) { /* synthetic events have no active pointer */ } }
function onMove(ev) {
  if (!drag) return;
  const p = world(ev);
  lab.pointer = p;
  if (drag === "tip") setTip(p);
  else if (drag === "push") { lab.pushing = true; pushTowards(p); draw(); }
  else if (drag === "force") {
    const s = forceScale(), t = lab.state.tip, o = lab.dragOffset, h = lab.forceHandleAt, f = lab.forceFrom;
    // The head moves with the pointer from where it was when grabbed.
    const head = [f[0] + p[0] - o[0] - h[0], f[1] + p[1] - o[1] - h[1]];
    lab.force = [(head[0] - t[0]) / s, (head[1] - t[1]) / s].map((v) => Math.round(v * 10) / 10);
    $("fx").value = lab.force[0]; $("fy").value = lab.force[1];
    requestStatics(); draw();
  } else if (drag === "x0") { const o = lab.dragOffset || [0, 0]; lab.x0 = [p[0] - o[0], p[1] - o[1]]; draw(); }
  else if (drag === "wall") {
    const [g, w] = [lab.grabAt, lab.wallFrom];
    lab.wall.point = [w[0] + p[0] - g[0], w[1] + p[1] - g[1]];
    draw();
  }
}
function onUp() {
  if (drag === "push") { lab.pushing = false; sendPush.cancel(); send({ cmd: "release" }); }
  // A moved set point or wall takes effect at once: re-run from the current state.
  if ((drag === "x0" || drag === "wall") && lab.state && (lab.state.sim === "running" || lab.state.sim === "paused")) runFromHere();
  drag = null;
  draw();
}

// The set-up as a scenario file: mid-run, from the current state (q and q̇).
export function exportText() {
  const live = lab.state && (lab.state.sim === "running" || lab.state.sim === "paused");
  try { return scenarioToml(live ? lab.state : null, EXPORT_DURATION); }
  catch (e) { $("status").textContent = e.message; return null; }
}

// Keyboard shortcuts (not while typing in a field): space run/pause, s step, r reset.
export function onKey(ev) {
  const t = ev.target;
  if (t && (t.tagName === "INPUT" || t.tagName === "TEXTAREA" || t.tagName === "SELECT" || t.isContentEditable)) return;
  if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
  const sim = lab.state ? lab.state.sim : "idle";
  const live = sim === "running" || sim === "paused";
  if (ev.key === " ") {
    ev.preventDefault();
    if (live) send({ cmd: sim === "paused" ? "resume" : "pause" });
    else runFromHere();
  } else if (ev.key === "s" && live) send({ cmd: "step" });
  else if (ev.key === "r" && lab.scenarioText) run(lab.scenarioText);
}

// ---------------------------------------------------------------- wiring
function wire() {
  // Any action of the user reopens a closed connection (an idle close waits for one).
  for (const type of ["pointerdown", "keydown", "input", "change"])
    document.addEventListener(type, connectAgain, true);
  const scene = $("scene");
  scene.addEventListener("pointerdown", onDown);
  window.addEventListener("pointermove", onMove);
  window.addEventListener("pointerup", onUp);
  for (const k of ["q1", "q2"]) {
    $(k).addEventListener("input", () => setPose(readQ("")));
    $(k + "n").addEventListener("change", () => setPose(readQ("n")));
  }
  $("units").addEventListener("change", () => lab.state && syncSliders());
  $("flip").addEventListener("click", flipBranch);
  $("fx").addEventListener("input", readForce);
  $("fy").addEventListener("input", readForce);
  $("show-vel").addEventListener("change", draw);
  $("show-force").addEventListener("change", draw);
  $("controller").addEventListener("change", showParams);
  $("wall-on").addEventListener("change", draw);
  // A new facing mid-run takes effect at once, as a dragged wall does: re-run from here.
  $("wall-normal").addEventListener("change", () => {
    lab.wall.normal = $("wall-normal").value.split(",").map(Number);
    draw();
    if (lab.state && (lab.state.sim === "running" || lab.state.sim === "paused")) runFromHere();
  });
  $("run").addEventListener("click", runFromHere);
  $("plot-window").addEventListener("change", () => lab.state && drawPlots());
  for (const p of ["l1", "l2"]) for (const f of ["mass", "length", "com", "inertia", "about"])
    $(`${p}-${f}`).addEventListener(f === "about" ? "change" : "input", onArmInput);
  document.addEventListener("keydown", onKey);
  $("pause").addEventListener("click", () => send({ cmd: lab.state.sim === "paused" ? "resume" : "pause" }));
  $("step").addEventListener("click", () => send({ cmd: "step" }));
  $("reset").addEventListener("click", () => lab.scenarioText && run(lab.scenarioText));
  $("wall-k").addEventListener("change", () => { if (lab.state && lab.state.sim !== "idle" && lab.state.sim !== "completed") runFromHere(); });
  $("speed").addEventListener("change", () => send({ cmd: "speed", factor: parseFloat($("speed").value) }));
  $("preset").addEventListener("change", () => fillArmFields(lab.setup.presets[$("preset").value]));
  $("arm-apply").addEventListener("click", () => applyArm().then(() => lab.state && setPose(lab.state.q)));
  $("file").addEventListener("change", async () => {
    const f = $("file").files[0];
    if (f) $("scenario").value = await f.text();
  });
  $("run-text").addEventListener("click", () => runText($("scenario").value));
  $("export").addEventListener("click", () => {
    const text = exportText();
    if (text === null) return;
    $("scenario").value = text;
    const a = document.createElement("a");
    a.href = URL.createObjectURL(new Blob([text], { type: "application/toml" }));
    a.download = "lab-scenario.toml";
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  });
}

async function start() {
  wire();
  lab.setup = await (await fetch("/api/setup")).json();
  for (const name of Object.keys(lab.setup.presets)) {
    const o = document.createElement("option");
    o.value = o.textContent = name;
    $("preset").appendChild(o);
  }
  const opt = document.createElement("option");
  opt.value = "current"; opt.textContent = "(started with)";
  $("preset").prepend(opt);
  lab.setup.presets.current = lab.setup.arm;
  $("preset").value = "current";
  fillArmFields(lab.setup.arm);
  lab.serverArm = lab.setup.arm;
  buildControllerMenu("stiffness");
  if (lab.setup.scenario) $("scenario").value = lab.setup.scenario;
  showParams();
  connect();
  // The browser test's self-tests live apart (lab-test.js), loaded only when asked for.
  const test = location.hash.slice(1);
  if (["selftest", "demo", "armtest", "reconnect"].includes(test))
    import("/assets/lab-test.js").then((m) => m[test]());
}


start();
