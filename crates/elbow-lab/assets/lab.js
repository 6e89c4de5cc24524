// elbow lab: the page. Every number shown comes from the server (the elbow library);
// this file only draws, reads the controls and speaks the protocol (README, "elbow lab").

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
  history: [],          // live frames for the plots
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
function tomlNum(v) {
  if (!Number.isFinite(v)) throw new Error(`not a finite number: ${v}`);
  const s = String(v);
  return /[.eE]/.test(s) ? s : s + ".0";
}
const tomlPair = (p) => `[${tomlNum(p[0])}, ${tomlNum(p[1])}]`;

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
  if (live) {
    lab.history.push(m);
    const t0 = m.t - 10;
    while (lab.history.length && lab.history[0].t < t0) lab.history.shift();
    if (lab.pushing && lab.pointer) pushTowards(lab.pointer);
  } else {
    $("ikmsg").textContent = "";
  }
  if (!live && m.id !== undefined) requestStatics();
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
function setTip(target, branch) {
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
  sendStatics({ cmd: "statics", q: lab.state.q, force: lab.force });
}
function readForce() {
  const f = [parseFloat($("fx").value), parseFloat($("fy").value)];
  if (f.every(Number.isFinite)) { lab.force = f; requestStatics(); draw(); }
}
function onStatics(m) {
  lab.statics = m;
  for (const k of ["tau", "gravity", "total"])
    for (const i of [0, 1]) $(`t-${k}-${i}`).textContent = fmt(m[k][i], 3);
  drawBars(m);
  $("fbd").innerHTML = m.fbd_svg;
}
function drawBars(m) {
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
      out += `<text x="4" y="${y + 12}" font-size="11">${name} τ${i + 1}</text>`;
      out += `<rect class="bar" data-row="${name}" data-joint="${i}" data-value="${v[i]}" x="${x}" y="${y}" width="${w}" height="14" fill="${color}" opacity="${i ? 0.65 : 1}"/>`;
      out += `<text x="${v[i] >= 0 ? cx - 4 : cx + 4}" y="${y + 12}" font-size="10" text-anchor="${v[i] >= 0 ? "end" : "start"}">${fmt(v[i], 2)}</text>`;
    });
  });
  svg.innerHTML = out;
}

// ---------------------------------------------------------------- dynamics panel
const PARAMS = {
  none: [],
  gravity_compensation: [],
  pd: [["kp", 50], ["kd", 10], ["target1", 30, "°"], ["target2", 60, "°"], ["gravity_compensation", true]],
  stiffness: [["stiffness", 200], ["damping", 10], ["gravity_compensation", true]],
  impedance: [["stiffness", 200], ["damping", 30], ["inertia", 2]],
  force: [["force_x", 20], ["force_y", 0], ["damping", 30], ["integral_gain", 0]],
  // The library's defaults: LQR Q = diag(10, 10, 1, 1), R = 1 about upright; the swing-up's
  // gains for the arm's actuation (Drake's acrobot gains, or the pendubot's).
  lqr: [],
  swing_up: [],
};
export function showParams() {
  const kind = $("controller").value;
  const box = $("params");
  box.innerHTML = "";
  for (const [name, def, unit] of PARAMS[kind]) {
    const l = document.createElement("label");
    if (typeof def === "boolean") {
      l.innerHTML = `<input type="checkbox" id="p-${name}" ${def ? "checked" : ""}> ${name.replace(/_/g, " ")}`;
    } else {
      l.innerHTML = `${name.replace(/_/g, " ")} <input id="p-${name}" class="num" type="number" step="any" value="${def}">${unit || ""}`;
    }
    box.appendChild(l);
  }
  if (kind === "force") $("wall-on").checked = true;
  if ((kind === "stiffness" || kind === "impedance") && lab.state && !lab.x0) lab.x0 = lab.state.tip.slice();
  draw();
}
const pnum = (n) => { const v = parseFloat($("p-" + n).value); if (!Number.isFinite(v)) throw new Error(`${n} is not a number`); return v; };
const pbool = (n) => $("p-" + n).checked;

export function armToml(prefix) {
  const a = readArmFields();
  const t = [];
  t.push(`${prefix ? "[arm]\n" : ""}gravity = ${tomlNum(a.gravity)}`);
  t.push(`friction = ${tomlPair(a.friction)}`);
  if (a.torque_limit !== null) t.push(`torque_limit = ${tomlPair(a.torque_limit)}`);
  t.push(`actuated = [${a.actuated.join(", ")}]`);
  t.push(`coulomb = ${tomlPair(a.coulomb)}`, `coulomb_speed = ${tomlNum(a.coulomb_speed)}`);
  t.push(`rotor_inertia = ${tomlPair(a.rotor_inertia)}`, `gear_ratio = ${tomlPair(a.gear_ratio)}`);
  for (const k of ["link1", "link2"]) {
    t.push(`[${prefix ? "arm." : ""}${k}]`);
    for (const f of ["mass", "length", "com"]) t.push(`${f} = ${tomlNum(a[k][f])}`);
    const about = "joint_inertia" in a[k] ? "joint_inertia" : "inertia";
    t.push(`${about} = ${tomlNum(a[k][about])}`);
  }
  return t.join("\n") + "\n";
}
export function readArmFields() {
  const v = (id) => {
    const x = parseFloat($(id).value);
    if (!Number.isFinite(x)) throw new Error(`arm: ${id} = "${$(id).value}" is not a number`);
    return x;
  };
  // The inertia goes under the key the link's "about" selector names (`inertia` about the
  // centre of mass, `joint_inertia` about the joint): the server's own shape for an arm.
  const link = (p) => ({ mass: v(p + "-mass"), length: v(p + "-length"), com: v(p + "-com"), [$(p + "-about").value]: v(p + "-inertia") });
  // An empty torque limit is "no limit"; one number limits both joints, two ("50, 2") one
  // each; anything else is named as not a number (the server checks the values).
  const lim = $("torque-limit").value.trim();
  const parts = lim.split(",").map((x) => x.trim());
  const limit = parts.map((x) => Number(x));
  if (lim !== "" && (parts.length > 2 || parts.some((x) => x === "") || !limit.every(Number.isFinite)))
    throw new Error(`arm: torque-limit = "${$("torque-limit").value}" is not a number (or two, for the two joints)`);
  return {
    gravity: v("gravity"), link1: link("l1"), link2: link("l2"),
    friction: [v("b1"), v("b2")],
    coulomb: [v("c1"), v("c2")], coulomb_speed: v("cv"),
    rotor_inertia: [v("ir1"), v("ir2")], gear_ratio: [v("n1"), v("n2")],
    torque_limit: lim === "" ? null : limit.length === 1 ? [limit[0], limit[0]] : limit,
    actuated: $("actuated").value.split(",").map((x) => x === "true"),
  };
}
export function fillArmFields(a) {
  $("gravity").value = a.gravity;
  const fr = a.friction || [0, 0];
  $("b1").value = fr[0]; $("b2").value = fr[1];
  // Every number as the shortest text that reads back to it: the arm the page sends is the
  // arm the server holds, to the last bit (a rounded inertia changed runs by 0.1 rad).
  const lim = a.torque_limit;
  $("torque-limit").value = !lim ? "" : lim[0] === lim[1] ? String(lim[0]) : `${lim[0]}, ${lim[1]}`;
  $("actuated").value = (a.actuated || [true, true]).join(",");
  const pairOf = (x, d) => x || [d, d];
  const [c, ir, n] = [pairOf(a.coulomb, 0), pairOf(a.rotor_inertia, 0), pairOf(a.gear_ratio, 1)];
  $("c1").value = String(c[0]); $("c2").value = String(c[1]); $("cv").value = String(a.coulomb_speed || 0.01);
  $("ir1").value = String(ir[0]); $("ir2").value = String(ir[1]); $("n1").value = String(n[0]); $("n2").value = String(n[1]);
  for (const [p, k] of [["l1", "link1"], ["l2", "link2"]]) {
    for (const f of ["mass", "length", "com"]) $(`${p}-${f}`).value = String(a[k][f]);
    // Shown as given: about the joint for an identified arm, else about the centre of mass.
    const about = "joint_inertia" in a[k] ? "joint_inertia" : "inertia";
    $(`${p}-about`).value = about;
    $(`${p}-inertia`).value = String(a[k][about]);
  }
}
export function applyArm() {
  let toml;
  try { toml = armToml(false); }
  catch (e) { $("status").textContent = e.message; return Promise.resolve(null); }
  // The server answers with `state`, then `arm` (the arm it now holds).
  return request({ cmd: "arm", toml }, "arm").then((m) => {
    if (m && m.type === "arm") lab.armToml = toml;
    return m;
  });
}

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
  if (kind === "pd") {
    L.push(`kp = ${tomlNum(pnum("kp"))}`, `kd = ${tomlNum(pnum("kd"))}`);
    L.push(`target = ${tomlPair([(pnum("target1") * Math.PI) / 180, (pnum("target2") * Math.PI) / 180])}`);
    L.push(`gravity_compensation = ${pbool("gravity_compensation")}`);
  } else if (kind === "stiffness") {
    L.push(`stiffness = ${tomlNum(pnum("stiffness"))}`, `damping = ${tomlNum(pnum("damping"))}`, `x0 = ${tomlPair(x0)}`);
    L.push(`gravity_compensation = ${pbool("gravity_compensation")}`);
  } else if (kind === "impedance") {
    L.push(`stiffness = ${tomlNum(pnum("stiffness"))}`, `damping = ${tomlNum(pnum("damping"))}`, `inertia = ${tomlNum(pnum("inertia"))}`, `x0 = ${tomlPair(x0)}`);
  } else if (kind === "force") {
    L.push(`force = ${tomlPair([pnum("force_x"), pnum("force_y")])}`, `damping = ${tomlNum(pnum("damping"))}`, `integral_gain = ${tomlNum(pnum("integral_gain"))}`);
  }
  if ($("wall-on").checked) {
    L.push(``, `[wall]`, `point = ${tomlPair(lab.wall.point)}`, `normal = ${tomlPair(lab.wall.normal)}`);
    L.push(`stiffness = ${tomlNum(parseFloat($("wall-k").value))}`, `damping = 200.0`);
  }
  return L.join("\n") + "\n";
}

export function run(text) {
  lab.history = [];
  lab.scenarioText = text;
  return request({ cmd: "run", scenario: text }, "state");
}
// A scenario from the editor; one that names no arm runs on the page's arm: say so.
export function runText(text) {
  const namesArm = /^\s*(arm\s*=|\[arm[\].])/m.test(text);
  $("status").textContent = namesArm ? "" : "this scenario names no arm: it runs on the page's arm (Arm panel)";
  return run(text); // (a refusal to send replaces the note)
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

// ---------------------------------------------------------------- plots
function plot(id, series, labels) {
  const c = $(id), g = c.getContext("2d");
  const W = c.width, H = c.height;
  g.clearRect(0, 0, W, H);
  const h = lab.history;
  g.fillStyle = "#333"; g.font = "11px sans-serif";
  if (h.length < 2) { g.fillText(labels.join(", "), 6, 14); return; }
  const t0 = h[0].t, t1 = h[h.length - 1].t;
  let lo = Infinity, hi = -Infinity;
  for (const m of h) for (const s of series) { const v = s.get(m); if (v < lo) lo = v; if (v > hi) hi = v; }
  if (!(hi > lo)) { hi = lo + 1; lo -= 1; }
  const pad = (hi - lo) * 0.08; lo -= pad; hi += pad;
  const X = (t) => 30 + ((t - t0) / Math.max(1e-9, t1 - t0)) * (W - 36);
  const Y = (v) => H - 14 - ((v - lo) / (hi - lo)) * (H - 22);
  g.strokeStyle = "#ddd"; g.beginPath(); g.moveTo(30, Y(0)); g.lineTo(W, Y(0)); g.stroke();
  series.forEach((s, k) => {
    g.strokeStyle = s.color; g.lineWidth = 1.5; g.beginPath();
    h.forEach((m, i) => { const x = X(m.t), y = Y(s.get(m)); if (i) g.lineTo(x, y); else g.moveTo(x, y); });
    g.stroke();
    g.fillStyle = s.color; g.fillText(labels[k], 34 + k * 70, 12);
  });
  g.fillStyle = "#666"; g.fillText(fmt(hi, 2), 2, 12); g.fillText(fmt(lo, 2), 2, H - 16);
  g.fillText(`t ${t0.toFixed(1)}…${t1.toFixed(1)} s`, W - 90, H - 2);
}
function drawPlots() {
  const c = ["#1f5fbf", "#d0481f", "#138a52"];
  plot("plot-q", [{ get: (m) => m.q[0], color: c[0] }, { get: (m) => m.q[1], color: c[1] }], ["q1 rad", "q2 rad"]);
  plot("plot-tau", [{ get: (m) => m.tau[0], color: c[0] }, { get: (m) => m.tau[1], color: c[1] }], ["τ1 N·m", "τ2 N·m"]);
  plot("plot-energy", [{ get: (m) => m.energy.kinetic, color: c[0] }, { get: (m) => m.energy.potential, color: c[1] }, { get: (m) => m.energy.total, color: c[2] }], ["T J", "V J", "T+V J"]);
  plot("plot-contact", [{ get: (m) => m.contact_force[0], color: c[0] }, { get: (m) => m.contact_force[1], color: c[1] }, { get: (m) => Math.hypot(m.push[0], m.push[1]), color: "#8a2be2" }], ["Fx N", "Fy N", "|push| N"]);
}

// ---------------------------------------------------------------- scene
const set = (el, attrs) => { for (const k in attrs) el.setAttribute(k, attrs[k]); };
const pts = (list) => list.map((p) => `${p[0]},${p[1]}`).join(" ");
function ellipse(map, scale) {
  const out = [];
  for (let k = 0; k < 48; k++) {
    const a = (2 * Math.PI * k) / 48, u = [Math.cos(a), Math.sin(a)];
    out.push([lab.state.tip[0] + scale * (map[0][0] * u[0] + map[0][1] * u[1]), lab.state.tip[1] + scale * (map[1][0] * u[0] + map[1][1] * u[1])]);
  }
  return pts(out);
}
function forceScale() { return (0.5 * lab.state.workspace[1]) / 50; } // 50 N draws as half the reach
function draw() {
  const m = lab.state;
  if (!m) return;
  const [rin, rout] = m.workspace;
  const R = rout * 1.15;
  set($("scene"), { viewBox: `${-R} ${-R} ${2 * R} ${2 * R}` });
  const ring = (r) => `M ${r} 0 A ${r} ${r} 0 1 0 ${-r} 0 A ${r} ${r} 0 1 0 ${r} 0 Z`;
  $("annulus").setAttribute("d", ring(rout) + (rin > 0 ? " " + ring(rin) : ""));
  const u = rout / 40; // a size unit for markers
  set($("tip"), { cx: m.tip[0], cy: m.tip[1], r: 1.4 * u });
  set($("elbow"), { cx: m.elbow[0], cy: m.elbow[1], r: u });
  set($("base"), { r: 1.2 * u });
  set($("arm"), { points: pts([[0, 0], m.elbow, m.tip]) });
  // A passive joint (no motor) is a dashed ring with a cross, as in elbow's pictures.
  const act = m.actuated || [true, true];
  [["base", [0, 0], 1.2 * u], ["elbow", m.elbow, u]].forEach(([id, c, r], i) => {
    const passive = !act[i];
    $(id).classList.toggle("passive", passive);
    $(id).dataset.passive = passive;
    const cross = $(id + "-cross");
    cross.classList.toggle("passive", passive);
    const d = 0.7 * r;
    cross.setAttribute("d", `M ${c[0] - d} ${c[1] - d} L ${c[0] + d} ${c[1] + d} M ${c[0] - d} ${c[1] + d} L ${c[0] + d} ${c[1] - d}`);
  });
  $("world").classList.toggle("singular", m.singular);
  // The other IK branch, ghosted (only for a static pose reached by IK).
  const other = m.sim === "idle" && lab.ik ? lab.ik.solutions.find((s) => s.branch !== lab.ik.chosen) : null;
  $("ghost").style.display = other ? "" : "none";
  $("ghost-elbow").style.display = other ? "" : "none";
  if (other) {
    set($("ghost"), { points: pts([[0, 0], other.elbow, lab.ik.target]) });
    set($("ghost-elbow"), { cx: other.elbow[0], cy: other.elbow[1], r: 1.2 * u });
  }
  // Ellipses: images of the unit circle under J (velocity) and J^-T (force), scaled to show.
  const showV = $("show-vel").checked, showF = $("show-force").checked && m.force_map;
  $("vel-ellipse").style.display = showV ? "" : "none";
  $("force-ellipse").style.display = showF ? "" : "none";
  if (showV) set($("vel-ellipse"), { points: ellipse(m.jacobian, 0.25) });
  if (showF) set($("force-ellipse"), { points: ellipse(m.force_map, 0.25 * rout * rout / 4) });
  // Statics force arrow (static poses only).
  const idle = m.sim === "idle";
  const s = forceScale();
  const head = [m.tip[0] + s * lab.force[0], m.tip[1] + s * lab.force[1]];
  for (const id of ["force-arrow", "force-handle"]) $(id).style.display = idle ? "" : "none";
  set($("force-arrow"), { x1: m.tip[0], y1: m.tip[1], x2: head[0], y2: head[1] });
  set($("force-handle"), { cx: head[0], cy: head[1], r: u });
  // Push spring while simulating.
  const p = lab.pushing && lab.pointer;
  $("push-line").style.display = p ? "" : "none";
  if (p) set($("push-line"), { x1: m.tip[0], y1: m.tip[1], x2: lab.pointer[0], y2: lab.pointer[1] });
  // Set point and wall.
  const kind = $("controller").value;
  const hasX0 = kind === "stiffness" || kind === "impedance";
  $("x0-g").style.display = hasX0 ? "" : "none";
  if (hasX0) { if (!lab.x0) lab.x0 = m.tip.slice(); set($("x0"), { cx: lab.x0[0], cy: lab.x0[1], r: 1.3 * u }); }
  const wallOn = $("wall-on").checked;
  $("wall-g").style.display = wallOn ? "" : "none";
  if (wallOn) {
    const [px, py] = lab.wall.point, [nx, ny] = lab.wall.normal, L = 2 * R;
    set($("wall"), { x1: px - ny * L, y1: py + nx * L, x2: px + ny * L, y2: py - nx * L });
    set($("wall-handle"), { cx: px, cy: py, r: 1.2 * u });
  }
  const tg = $("target");
  tg.style.display = lab.target && idle ? "" : "none";
  if (lab.target) set(tg, { cx: lab.target[0], cy: lab.target[1], r: u });
  const live = lab.history.filter((h) => h.sim !== "idle").map((h) => h.tip);
  set($("trail"), { points: pts(live.slice(-300)) });
}

// Pointer in world coordinates (metres).
export function world(ev) {
  const svg = $("scene");
  const pt = svg.createSVGPoint();
  pt.x = ev.clientX; pt.y = ev.clientY;
  const p = pt.matrixTransform($("world").getScreenCTM().inverse());
  return [p.x, p.y];
}
// Screen coordinates of a world point (for the self-test's synthesised events).
export function screen(p) {
  const svg = $("scene");
  const pt = svg.createSVGPoint();
  pt.x = p[0]; pt.y = p[1];
  const s = pt.matrixTransform($("world").getScreenCTM());
  return [s.x, s.y];
}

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
  else if (id === "force-handle") drag = "force";
  else if (id === "x0") drag = "x0";
  else if (id === "wall-handle") drag = "wall";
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
    const s = forceScale(), t = lab.state.tip;
    lab.force = [(p[0] - t[0]) / s, (p[1] - t[1]) / s].map((v) => Math.round(v * 10) / 10);
    $("fx").value = lab.force[0]; $("fy").value = lab.force[1];
    requestStatics(); draw();
  } else if (drag === "x0") { lab.x0 = p; draw(); }
  else if (drag === "wall") { lab.wall.point = p; draw(); }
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
  $("pause").addEventListener("click", () => send({ cmd: lab.state.sim === "paused" ? "resume" : "pause" }));
  $("step").addEventListener("click", () => send({ cmd: "step" }));
  $("reset").addEventListener("click", () => lab.scenarioText && run(lab.scenarioText));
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
  if (lab.setup.scenario) $("scenario").value = lab.setup.scenario;
  showParams();
  connect();
  // The browser test's self-tests live apart (lab-test.js), loaded only when asked for.
  const test = location.hash.slice(1);
  if (["selftest", "demo", "armtest", "reconnect"].includes(test))
    import("/assets/lab-test.js").then((m) => m[test]());
}


start();
