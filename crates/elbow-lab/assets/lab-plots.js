// elbow lab: the live plots. The whole run is kept, thinned: the last RECENT_SECONDS at
// every frame, the run from t = 0 at most MAX_POINTS points (every other point is dropped,
// and the stride doubled, each time it fills). A window control shows the last 10 s, 30 s
// or the whole run. Labels are laid out so none overlaps (their boxes are in lab.plotBoxes
// for the browser test).
import { $, lab, fmt } from "/assets/lab.js";

export const RECENT_SECONDS = 30, MAX_POINTS = 2000;

// A new run: empty history.
export function clearHistory() {
  lab.history = []; lab.whole = []; lab.stride = 1; lab.seen = 0;
}
export function record(m) {
  lab.history.push(m);
  const t0 = m.t - RECENT_SECONDS;
  while (lab.history.length && lab.history[0].t < t0) lab.history.shift();
  if (lab.seen++ % lab.stride === 0) lab.whole.push(m);
  if (lab.whole.length > MAX_POINTS) {
    lab.whole = lab.whole.filter((_, i) => i % 2 === 0);
    lab.stride *= 2;
  }
}
// The frames the window shows: from the recent buffer when it covers it, else thinned.
export function windowed() {
  const w = $("plot-window").value, h = lab.history;
  if (!h.length) return [];
  const t1 = h[h.length - 1].t;
  if (w !== "all" && t1 - parseFloat(w) >= h[0].t - 1e-9) return h.filter((m) => m.t >= t1 - parseFloat(w));
  const from = w === "all" ? -Infinity : t1 - parseFloat(w);
  const old = lab.whole.filter((m) => m.t >= from && m.t < h[0].t);
  return old.concat(h);
}

const overlaps = (a, b) => a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h;
// Place `text` at (x, y) (baseline) or, if it would overlap a placed box, further right.
function place(g, boxes, text, x, y, color) {
  const w = g.measureText(text).width, h = 12;
  let box = { x, y: y - 10, w, h, text };
  while (boxes.some((b) => overlaps(b, box))) box = { ...box, x: box.x + 6 };
  boxes.push(box);
  g.fillStyle = color; g.fillText(text, box.x, y);
}

function plot(id, series, data) {
  const c = $(id), g = c.getContext("2d");
  const W = c.width, H = c.height, boxes = [];
  g.clearRect(0, 0, W, H);
  g.font = "11px sans-serif";
  // The legend on the top row, one after another.
  let x = 46;
  series.forEach((s) => { place(g, boxes, s.label, x, 11, s.color); x = boxes[boxes.length - 1].x + boxes[boxes.length - 1].w + 10; });
  lab.plotBoxes[id] = boxes;
  if (data.length < 2) return;
  const t0 = data[0].t, t1 = data[data.length - 1].t;
  let lo = Infinity, hi = -Infinity;
  for (const m of data) for (const s of series) { const v = s.get(m); if (v < lo) lo = v; if (v > hi) hi = v; }
  if (!(hi > lo)) { hi = lo + 1; lo -= 1; }
  const pad = (hi - lo) * 0.08; lo -= pad; hi += pad;
  const left = 46, top = 16, bottom = H - 16;
  const X = (t) => left + ((t - t0) / Math.max(1e-9, t1 - t0)) * (W - left - 6);
  const Y = (v) => bottom - ((v - lo) / (hi - lo)) * (bottom - top);
  g.strokeStyle = "#999"; g.lineWidth = 1;
  g.beginPath(); g.moveTo(left, top); g.lineTo(left, bottom); g.lineTo(W - 4, bottom); g.stroke();
  if (lo < 0 && hi > 0) { g.strokeStyle = "#ddd"; g.beginPath(); g.moveTo(left, Y(0)); g.lineTo(W, Y(0)); g.stroke(); }
  series.forEach((s) => {
    g.strokeStyle = s.color; g.lineWidth = 1.5; g.beginPath();
    data.forEach((m, i) => { const px = X(m.t), py = Y(s.get(m)); if (i) g.lineTo(px, py); else g.moveTo(px, py); });
    g.stroke();
  });
  // The y range left of the axis, the time span under it.
  g.textAlign = "right";
  for (const [v, y] of [[hi, top + 10], [lo, bottom]]) {
    const t = fmt(v, 2), w = g.measureText(t).width;
    boxes.push({ x: left - 3 - w, y: y - 10, w, h: 12, text: t });
    g.fillStyle = "#666"; g.fillText(t, left - 3, y);
  }
  g.textAlign = "left";
  place(g, boxes, `t ${t0.toFixed(1)} … ${t1.toFixed(1)} s`, W - 120, H - 3, "#666");
}

export function drawPlots() {
  const c = ["#1f5fbf", "#d0481f", "#138a52", "#8a2be2"];
  lab.plotBoxes = {};
  const data = windowed();
  plot("plot-q", [{ get: (m) => m.q[0], color: c[0], label: "q1 rad" }, { get: (m) => m.q[1], color: c[1], label: "q2 rad" }], data);
  plot("plot-tau", [{ get: (m) => m.tau[0], color: c[0], label: "τ1 N·m" }, { get: (m) => m.tau[1], color: c[1], label: "τ2 N·m" }], data);
  plot("plot-energy", [{ get: (m) => m.energy.kinetic, color: c[0], label: "T J" }, { get: (m) => m.energy.potential, color: c[1], label: "V J" }, { get: (m) => m.energy.total, color: c[2], label: "T+V J" }], data);
  plot("plot-contact", [{ get: (m) => m.contact_force[0], color: c[0], label: "Fx N" }, { get: (m) => m.contact_force[1], color: c[1], label: "Fy N" }, { get: (m) => Math.hypot(m.push[0], m.push[1]), color: c[3], label: "|push| N" }], data);
  // The energy account: the change of T + V since t = 0 against the work done on the arm
  // (the server's; they agree up to the integrator's error).
  const e0 = lab.whole.length ? lab.whole[0].energy.total : 0;
  const w = (m) => m.work || { actuator: 0, external: 0, friction: 0 };
  plot("plot-work", [
    { get: (m) => m.energy.total - e0, color: c[2], label: "ΔE J" },
    { get: (m) => w(m).actuator + w(m).external + w(m).friction, color: "#222", label: "W total J" },
    { get: (m) => w(m).actuator, color: c[0], label: "W motors" },
    { get: (m) => w(m).external, color: c[3], label: "W tip" },
    { get: (m) => w(m).friction, color: c[1], label: "W friction" },
  ], data);
}
