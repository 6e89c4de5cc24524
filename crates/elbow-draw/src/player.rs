//! A single self-contained HTML file that plays a run: no network, no external scripts.
//!
//! Play/pause, speed, a time scrubber, the tip's trail, the wall, the contact-force arrow and
//! live readouts of q, τ and the contact force. Opening it with `#selftest` makes the page
//! check itself (frames drawn, the scrubber moves the arm, no errors) and write the result
//! into `<pre id="selftest">`, which the tests read through headless Chromium.

use elbow::{Arm, Sample, Wall};
use std::fmt::Write;

/// At most this many frames are embedded (the run is thinned evenly).
pub const MAX_FRAMES: usize = 3000;

fn push(out: &mut String, name: &str, vals: impl Iterator<Item = f64>) {
    let _ = write!(out, "\"{name}\":[");
    for (i, v) in vals.enumerate() {
        if i > 0 {
            out.push(',');
        }
        // 6 significant digits are plenty on screen and keep the file small.
        let _ = write!(out, "{}", format!("{v:.6e}").parse::<f64>().unwrap_or(0.0));
    }
    out.push_str("],");
}

/// The player page for `samples` (non-empty, finite; checked by the caller).
pub fn html(arm: &Arm, wall: Option<&Wall>, samples: &[Sample], title: &str) -> String {
    let step = samples.len().div_ceil(MAX_FRAMES).max(1);
    let mut idx: Vec<usize> = (0..samples.len()).step_by(step).collect();
    if idx.last() != Some(&(samples.len() - 1)) {
        idx.push(samples.len() - 1);
    }
    let pick =
        |f: &dyn Fn(&Sample) -> f64| idx.iter().map(|&i| f(&samples[i])).collect::<Vec<f64>>();
    let mut data = String::from("{");
    let [l1, l2] = arm.lengths();
    let _ = write!(data, "\"l1\":{l1},\"l2\":{l2},");
    match wall {
        Some(w) => {
            let (p, n) = (w.point(), w.normal());
            let _ = write!(
                data,
                "\"wall\":{{\"point\":[{},{}],\"normal\":[{},{}]}},",
                p[0], p[1], n[0], n[1]
            );
        }
        None => data.push_str("\"wall\":null,"),
    }
    for (name, f) in [
        ("t", &(|s: &Sample| s.t) as &dyn Fn(&Sample) -> f64),
        ("q1", &|s: &Sample| s.state.q[0]),
        ("q2", &|s: &Sample| s.state.q[1]),
        ("tau1", &|s: &Sample| s.tau[0]),
        ("tau2", &|s: &Sample| s.tau[1]),
        ("fx", &|s: &Sample| s.contact_force[0]),
        ("fy", &|s: &Sample| s.contact_force[1]),
    ] {
        push(&mut data, name, pick(f).into_iter());
    }
    data.pop();
    data.push('}');
    TEMPLATE
        .replace("__TITLE__", &title.replace('<', "&lt;"))
        .replace("__DATA__", &data)
}

const TEMPLATE: &str = r##"<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>__TITLE__ · elbow player</title>
<style>
  body { font: 14px "DejaVu Sans", Verdana, sans-serif; color: #282828; margin: 16px; background: #fff; }
  #wrap { display: flex; gap: 18px; align-items: flex-start; }
  canvas { border: 1px solid #ddd; }
  #controls { margin: 10px 0; display: flex; gap: 10px; align-items: center; }
  #scrub { width: 420px; }
  #readout { font: 13px "DejaVu Sans Mono", monospace; background: #f6f6f6; padding: 10px; margin-top: 0; }
  button { font: inherit; padding: 3px 12px; }
</style>
</head>
<body>
<h2>__TITLE__</h2>
<div id="wrap">
  <div>
    <canvas id="view" width="600" height="600"></canvas>
    <div id="controls">
      <button id="play">Pause</button>
      <label>speed <select id="speed">
        <option value="0.1">0.1×</option><option value="0.25">0.25×</option><option value="0.5">0.5×</option>
        <option value="1" selected>1×</option><option value="2">2×</option><option value="4">4×</option>
      </select></label>
      <input type="range" id="scrub" min="0" value="0" step="1">
      <span id="time"></span>
    </div>
  </div>
  <div>
    <pre id="readout"></pre>
    <canvas id="plot" width="360" height="180"></canvas>
  </div>
</div>
<pre id="selftest" hidden></pre>
<script>
"use strict";
const D = __DATA__;
const errors = [];
window.addEventListener("error", e => errors.push(String(e.message)));
const origError = console.error;
console.error = (...a) => { errors.push(a.join(" ")); origError.apply(console, a); };

const cv = document.getElementById("view"), ctx = cv.getContext("2d");
const scrub = document.getElementById("scrub"), playBtn = document.getElementById("play");
const speedSel = document.getElementById("speed"), timeEl = document.getElementById("time");
const readout = document.getElementById("readout");
const pl = document.getElementById("plot"), pctx = pl.getContext("2d");
const N = D.t.length, reach = D.l1 + D.l2;
scrub.max = N - 1;
const scale = (cv.width / 2 - 20) / (reach * 1.1);
const px = p => [cv.width / 2 + scale * p[0], cv.height / 2 - scale * p[1]];
// Full arrow length at the 95th percentile of the non-zero forces (impact spikes are capped).
const mags = [];
for (let i = 0; i < N; i++) { const m = Math.hypot(D.fx[i], D.fy[i]); if (m > 1e-9) mags.push(m); }
mags.sort((a, b) => a - b);
const fmax = mags.length ? mags[Math.floor((mags.length - 1) * 0.95)] : 0;
const fk = i => {
  const a = D.q1[i], b = D.q1[i] + D.q2[i];
  const e = [D.l1 * Math.cos(a), D.l1 * Math.sin(a)];
  return { elbow: e, tip: [e[0] + D.l2 * Math.cos(b), e[1] + D.l2 * Math.sin(b)] };
};
let index = 0, playing = true, simTime = D.t[0], last = null, framesDrawn = 0;

function line(a, b, color, width) {
  ctx.strokeStyle = color; ctx.lineWidth = width; ctx.lineCap = "round";
  ctx.beginPath(); ctx.moveTo(...px(a)); ctx.lineTo(...px(b)); ctx.stroke();
}
function arrow(a, b, color) {
  const [x0, y0] = px(a), [x1, y1] = px(b), ang = Math.atan2(y1 - y0, x1 - x0);
  ctx.strokeStyle = color; ctx.fillStyle = color; ctx.lineWidth = 3;
  ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); ctx.stroke();
  ctx.beginPath(); ctx.moveTo(x1, y1);
  ctx.lineTo(x1 - 12 * Math.cos(ang - 0.4), y1 - 12 * Math.sin(ang - 0.4));
  ctx.lineTo(x1 - 12 * Math.cos(ang + 0.4), y1 - 12 * Math.sin(ang + 0.4));
  ctx.closePath(); ctx.fill();
}
function draw(i) {
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, cv.width, cv.height);
  ctx.setLineDash([4, 4]); ctx.strokeStyle = "#e1e1e1"; ctx.lineWidth = 1;
  ctx.beginPath(); ctx.arc(cv.width / 2, cv.height / 2, reach * scale, 0, 2 * Math.PI); ctx.stroke();
  ctx.setLineDash([]);
  if (D.wall) {
    const p = D.wall.point, n = D.wall.normal, t = [-n[1], n[0]], L = reach * 1.2;
    line([p[0] - L * t[0], p[1] - L * t[1]], [p[0] + L * t[0], p[1] + L * t[1]], "#787878", 4);
  }
  // Trail: the last second of tip positions.
  ctx.strokeStyle = "#e69f00"; ctx.lineWidth = 2; ctx.beginPath();
  for (let k = i; k >= 0 && D.t[i] - D.t[k] <= 1.0; k--) {
    const p = px(fk(k).tip);
    if (k === i) ctx.moveTo(...p); else ctx.lineTo(...p);
  }
  ctx.stroke();
  // The base mount.
  const [bx, by] = px([0, 0]);
  ctx.fillStyle = "#c8c8c8"; ctx.strokeStyle = "#282828"; ctx.lineWidth = 1.5;
  ctx.beginPath(); ctx.moveTo(bx, by); ctx.lineTo(bx - 14, by + 22); ctx.lineTo(bx + 14, by + 22); ctx.closePath(); ctx.fill(); ctx.stroke();
  const f = fk(i);
  line([0, 0], f.elbow, "#0072b2", 9);
  line(f.elbow, f.tip, "#d55e00", 9);
  for (const p of [[0, 0], f.elbow]) {
    ctx.fillStyle = "#fff"; ctx.strokeStyle = "#282828"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(...px(p), 6, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
  }
  const F = Math.hypot(D.fx[i], D.fy[i]);
  if (F > 1e-9 && fmax > 0) {
    const l = 0.35 * reach * Math.min(F / fmax, 1.5);
    arrow(f.tip, [f.tip[0] - l * D.fx[i] / F, f.tip[1] - l * D.fy[i] / F], "#c81e1e");
  }
  drawPlot(i);
  timeEl.textContent = `t = ${D.t[i].toFixed(3)} s`;
  readout.textContent =
    `t      ${D.t[i].toFixed(4)} s\n` +
    `q1     ${D.q1[i].toFixed(4)} rad\nq2     ${D.q2[i].toFixed(4)} rad\n` +
    `tau1   ${D.tau1[i].toFixed(3)} N m\ntau2   ${D.tau2[i].toFixed(3)} N m\n` +
    `F      (${D.fx[i].toFixed(3)}, ${D.fy[i].toFixed(3)}) N  (tip on wall)\n` +
    `tip    (${f.tip[0].toFixed(4)}, ${f.tip[1].toFixed(4)}) m`;
  framesDrawn++;
}
// Joint angles against time, with a cursor at the current frame.
let qlo = Infinity, qhi = -Infinity;
for (let k = 0; k < N; k++) { qlo = Math.min(qlo, D.q1[k], D.q2[k]); qhi = Math.max(qhi, D.q1[k], D.q2[k]); }
if (!(qhi > qlo)) { qlo -= 1; qhi += 1; }
function drawPlot(i) {
  const W = pl.width, H = pl.height, L = 44, R = 8, T = 18, B = 24;
  const X = t => L + (t - D.t[0]) / Math.max(D.t[N - 1] - D.t[0], 1e-12) * (W - L - R);
  const Y = q => T + (qhi - q) / (qhi - qlo) * (H - T - B);
  pctx.fillStyle = "#fff"; pctx.fillRect(0, 0, W, H);
  pctx.strokeStyle = "#282828"; pctx.lineWidth = 1; pctx.strokeRect(L, T, W - L - R, H - T - B);
  pctx.fillStyle = "#282828"; pctx.font = "11px sans-serif";
  pctx.fillText("angle (rad)", 4, 12); pctx.fillText("t (s)", W - 34, H - 6);
  pctx.fillText(qhi.toFixed(2), 4, T + 8); pctx.fillText(qlo.toFixed(2), 4, H - B);
  for (const [key, color] of [["q1", "#0072b2"], ["q2", "#d55e00"]]) {
    pctx.strokeStyle = color; pctx.lineWidth = 1.5; pctx.beginPath();
    const step = Math.max(1, Math.floor(N / 600));
    for (let k = 0; k < N; k += step) { const x = X(D.t[k]), y = Y(D[key][k]); if (k === 0) pctx.moveTo(x, y); else pctx.lineTo(x, y); }
    pctx.stroke();
  }
  pctx.fillStyle = "#0072b2"; pctx.fillText("q1", W - 60, 12); pctx.fillStyle = "#d55e00"; pctx.fillText("q2", W - 36, 12);
  pctx.strokeStyle = "#888"; pctx.beginPath(); pctx.moveTo(X(D.t[i]), T); pctx.lineTo(X(D.t[i]), H - B); pctx.stroke();
}
function seek(i) { index = Math.max(0, Math.min(N - 1, i)); simTime = D.t[index]; scrub.value = index; draw(index); }
function tick(now) {
  if (playing && last !== null) {
    simTime += (now - last) / 1000 * Number(speedSel.value);
    if (simTime > D.t[N - 1]) simTime = D.t[0];
    let lo = 0, hi = N - 1;
    while (lo < hi) { const m = (lo + hi + 1) >> 1; if (D.t[m] <= simTime) lo = m; else hi = m - 1; }
    index = lo; scrub.value = index; draw(index);
  }
  last = now;
  requestAnimationFrame(tick);
}
playBtn.addEventListener("click", () => { playing = !playing; playBtn.textContent = playing ? "Pause" : "Play"; });
scrub.addEventListener("input", () => { playing = false; playBtn.textContent = "Play"; seek(Number(scrub.value)); });
seek(0);
requestAnimationFrame(tick);

if (location.hash === "#selftest") {
  const out = document.getElementById("selftest");
  setTimeout(() => {
    const drawnWhilePlaying = framesDrawn;
    const before = fk(index).tip;
    const target = Math.floor(N / 2) === index ? N - 1 : Math.floor(N / 2);
    scrub.value = target;
    scrub.dispatchEvent(new Event("input"));
    const after = fk(index).tip;
    const moved = Math.hypot(after[0] - before[0], after[1] - before[1]);
    const result = {
      frames: N, drawn: framesDrawn, drawnWhilePlaying, index, target,
      moved, readout: readout.textContent.split("\n")[0], errors,
      ok: errors.length === 0 && framesDrawn > 1 && index === target && readout.textContent.includes("q1"),
    };
    out.textContent = JSON.stringify(result);
    out.hidden = false;
    document.title = result.ok ? "selftest:ok" : "selftest:fail";
  }, 500);
}
</script>
</body>
</html>
"##;
