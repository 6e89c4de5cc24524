//! A single self-contained HTML file that plays a run: no network, no external scripts.
//!
//! Play/pause, speeds from 0.1× to 64×, frame stepping, a time scrubber and the keyboard
//! (space plays or pauses, ←/→ step one frame, shift+←/→ ten, ↑/↓ change the speed,
//! Home/End jump to the ends); the tip's trail, the wall, the wall's push on the tip as a
//! labelled arrow, the desired tip path when the run tracks one, the set point `x0`; live readouts of q, q̇, τ
//! and (only while in contact) the contact force; a plot of a chosen quantity (q, q̇, τ, the
//! energy account, the contact force, the tracking error) with time ticks and a cursor. The
//! canvases are drawn at the screen's pixel density (HiDPI). A passive joint (acrobot,
//! pendubot) is drawn as in the still pictures, a dashed ring with a cross, its torque reads
//! "(passive)", and `<div id="joints" data-actuated="passive motor">` says which joint is
//! which, with a legend when one is passive.
//!
//! Opening it with `#selftest` makes the page exercise those controls and write the result
//! into `<pre id="selftest">`, which the tests read through headless Chromium.

use crate::figures::energy_account_with;
use crate::RunExtras;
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
    html_with(arm, wall, samples, title, &RunExtras::default())
}

/// [`html`] with references and a set point (see [`RunExtras`]); a reference whose length
/// is not the number of samples is left out.
pub fn html_with(
    arm: &Arm,
    wall: Option<&Wall>,
    samples: &[Sample],
    title: &str,
    options: &RunExtras,
) -> String {
    let idx = frame_indices(samples.len());
    let mut data = String::from("{");
    push_setup(&mut data, arm, wall);
    push_samples(&mut data, samples, &idx);
    push_energy(&mut data, arm, samples, &idx, options);
    push_references(&mut data, samples, &idx, options);
    data.pop();
    data.push('}');
    TEMPLATE
        .replace(
            "__TITLE__",
            &title.replace('&', "&amp;").replace('<', "&lt;"),
        )
        .replace("__DATA__", &data)
}

/// The samples shown: evenly spaced, at most about [`MAX_FRAMES`], always the last.
fn frame_indices(n: usize) -> Vec<usize> {
    let step = n.div_ceil(MAX_FRAMES).max(1);
    let mut idx: Vec<usize> = (0..n).step_by(step).collect();
    if idx.last() != Some(&(n - 1)) {
        idx.push(n - 1);
    }
    idx
}

/// The arm's lengths (m), which joints are driven, and the wall (or `null`).
fn push_setup(data: &mut String, arm: &Arm, wall: Option<&Wall>) {
    let [l1, l2] = arm.lengths();
    let _ = write!(data, "\"l1\":{l1},\"l2\":{l2},");
    let [a1, a2] = arm.actuated();
    let _ = write!(data, "\"actuated\":[{a1},{a2}],");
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
}

/// Time (s), joint angles (rad), rates (rad/s), torques (N·m) and contact force (N) at the
/// shown samples.
fn push_samples(data: &mut String, samples: &[Sample], idx: &[usize]) {
    let pick =
        |f: &dyn Fn(&Sample) -> f64| idx.iter().map(|&i| f(&samples[i])).collect::<Vec<f64>>();
    for (name, f) in [
        ("t", &(|s: &Sample| s.t) as &dyn Fn(&Sample) -> f64),
        ("q1", &|s: &Sample| s.state.q[0]),
        ("q2", &|s: &Sample| s.state.q[1]),
        ("qd1", &|s: &Sample| s.state.qd[0]),
        ("qd2", &|s: &Sample| s.state.qd[1]),
        ("tau1", &|s: &Sample| s.tau[0]),
        ("tau2", &|s: &Sample| s.tau[1]),
        ("fx", &|s: &Sample| s.contact_force[0]),
        ("fy", &|s: &Sample| s.contact_force[1]),
    ] {
        push(data, name, pick(f).into_iter());
    }
}

/// The energy account (J), with each work term only when it is not zero.
fn push_energy(
    data: &mut String,
    arm: &Arm,
    samples: &[Sample],
    idx: &[usize],
    options: &RunExtras,
) {
    let acc = energy_account_with(arm, samples, options.work);
    let _ = write!(
        data,
        "\"E0\":{},",
        samples.first().map_or(0.0, |s| s.energy)
    );
    for (name, v) in [
        ("dE", &acc.change),
        ("Wm", &acc.motors),
        ("Wc", &acc.wall),
        ("Wf", &acc.friction),
        ("bal", &acc.balance),
    ] {
        if name == "dE" || v.iter().any(|x| *x != 0.0) {
            push(data, name, idx.iter().map(|&i| v[i]));
        }
    }
}

/// From `options`: the joint tracking error `q_d − q` (rad), the desired tip path (m) and
/// the set point `x0` (m).
fn push_references(data: &mut String, samples: &[Sample], idx: &[usize], options: &RunExtras) {
    if let Some(r) = options.reference_q.filter(|r| r.len() == samples.len()) {
        push(
            data,
            "e1",
            idx.iter().map(|&i| r[i][0] - samples[i].state.q[0]),
        );
        push(
            data,
            "e2",
            idx.iter().map(|&i| r[i][1] - samples[i].state.q[1]),
        );
    }
    if let Some(r) = options.reference_tip.filter(|r| r.len() == samples.len()) {
        push(data, "rx", idx.iter().map(|&i| r[i][0]));
        push(data, "ry", idx.iter().map(|&i| r[i][1]));
    }
    if let Some(x) = options.x0 {
        let _ = write!(data, "\"x0\":[{},{}],", x[0], x[1]);
    }
}

const TEMPLATE: &str = r##"<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>__TITLE__ · elbow player</title>
<style>
  body { font: 14px "DejaVu Sans", Verdana, sans-serif; color: #282828; margin: 16px; background: #fff; }
  #wrap { display: flex; gap: 18px; align-items: flex-start; }
  canvas { border: 1px solid #ddd; display: block; }
  #view { width: 600px; height: 600px; }
  #plot { width: 420px; height: 240px; }
  #controls { margin: 10px 0; display: flex; gap: 8px; align-items: center; flex-wrap: nowrap; }
  #scrub { width: 220px; }
  #time { white-space: nowrap; display: inline-block; min-width: 11em; font-variant-numeric: tabular-nums; }
  #readout { font: 13px "DejaVu Sans Mono", monospace; background: #f6f6f6; padding: 10px; margin: 0; white-space: pre; }
  #force { font: 13px "DejaVu Sans Mono", monospace; color: #c81e1e; background: #f6f6f6; padding: 0 10px 10px; margin: 0 0 10px; white-space: pre; }
  #keys, #joints { color: #6e6e6e; font-size: 12px; margin-top: 4px; }
  button { font: inherit; padding: 3px 10px; }
</style>
</head>
<body>
<h2>__TITLE__</h2>
<div id="wrap">
  <div>
    <canvas id="view" width="600" height="600"></canvas>
    <div id="controls">
      <button id="back" title="one frame back (←)">◀</button>
      <button id="play" title="play / pause (space)">Pause</button>
      <button id="next" title="one frame on (→)">▶</button>
      <label>speed <select id="speed" title="↑ / ↓">
        <option value="0.1">0.1×</option><option value="0.25">0.25×</option><option value="0.5">0.5×</option>
        <option value="1" selected>1×</option><option value="2">2×</option><option value="4">4×</option>
        <option value="8">8×</option><option value="16">16×</option><option value="32">32×</option>
        <option value="64">64×</option>
      </select></label>
      <input type="range" id="scrub" min="0" value="0" step="1" title="Home / End">
      <span id="time"></span>
    </div>
    <div id="keys">keys: space play/pause · ←/→ one frame (shift: ten) · ↑/↓ speed · Home/End start/end</div>
    <div id="joints"></div>
  </div>
  <div>
    <pre id="readout"></pre>
    <pre id="force"></pre>
    <label>plot <select id="quantity"></select></label>
    <canvas id="plot" width="420" height="240"></canvas>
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

const $ = id => document.getElementById(id);
const cv = $("view"), pl = $("plot");
const scrub = $("scrub"), playBtn = $("play"), speedSel = $("speed"), timeEl = $("time");
const readout = $("readout"), forceEl = $("force"), qSel = $("quantity");
const N = D.t.length, reach = D.l1 + D.l2;
// Which joints have a motor; a passive one is drawn as a dashed ring with a cross.
const ACT = D.actuated, jointsEl = $("joints");
jointsEl.dataset.actuated = ACT.map(a => a ? "motor" : "passive").join(" ");
if (!ACT.every(a => a)) jointsEl.textContent = "joints: " + ACT.map((a, j) =>
  `${j + 1} ${a ? "motor (ring)" : "passive, no motor (dashed ring with a cross)"}`).join(" · ");
const tauName = j => ACT[j] ? `τ${j + 1}` : `τ${j + 1} (passive)`;
scrub.max = N - 1;
// HiDPI: the backing store has devicePixelRatio pixels per CSS pixel; drawing is in CSS px.
const dpr = Math.max(1, window.devicePixelRatio || 1);
function hidpi(c) {
  const w = c.width, h = c.height;
  c.style.width = w + "px"; c.style.height = h + "px";
  c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
  const g = c.getContext("2d"); g.setTransform(dpr, 0, 0, dpr, 0, 0);
  return { g, w, h };
}
const V = hidpi(cv), P = hidpi(pl), ctx = V.g, pctx = P.g;
const scale = (V.w / 2 - 20) / (reach * 1.1);
const px = p => [V.w / 2 + scale * p[0], V.h / 2 - scale * p[1]];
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
let index = 0, playing = true, simTime = D.t[0], last = null, framesDrawn = 0, plotTicks = 0;

// The plotted quantities: only those this run has.
const C = ["#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00"];
const Q = [
  { key: "q", label: "joint angles", unit: "rad", series: [["q1", "q1"], ["q2", "q2 (relative)"]] },
  { key: "qd", label: "joint rates", unit: "rad/s", series: [["qd1", "q̇1"], ["qd2", "q̇2"]] },
  { key: "tau", label: "joint torques", unit: "N m", series: [["tau1", tauName(0)], ["tau2", tauName(1)]] },
  { key: "energy", label: "energy account", unit: "J",
    series: [["dE", "E − E0"], ["Wm", "motors"], ["Wc", "wall"], ["Wf", "friction"], ["bal", "balance"]] },
  { key: "force", label: "contact force (tip on wall)", unit: "N", series: [["fx", "fx"], ["fy", "fy"]], when: () => D.wall !== null },
  { key: "error", label: "tracking error q_d − q", unit: "rad", series: [["e1", "e1"], ["e2", "e2"]] },
].map(q => ({ ...q, series: q.series.filter(s => Array.isArray(D[s[0]])) }))
 .filter(q => q.series.length > 0 && (!q.when || q.when()));
for (const q of Q) { const o = document.createElement("option"); o.value = q.key; o.textContent = q.label; qSel.appendChild(o); }
let quantity = Q[0], qlo = 0, qhi = 1;
function chooseQuantity(key) {
  quantity = Q.find(q => q.key === key) || Q[0];
  qSel.value = quantity.key;
  qlo = Infinity; qhi = -Infinity;
  for (const [k] of quantity.series) for (let i = 0; i < N; i++) { qlo = Math.min(qlo, D[k][i]); qhi = Math.max(qhi, D[k][i]); }
  if (!(qhi > qlo)) { const d = Math.abs(qlo) > 0 ? 0.1 * Math.abs(qlo) : 1; qlo -= d; qhi += d; }
  const pad = 0.05 * (qhi - qlo); qlo -= pad; qhi += pad;
}
chooseQuantity("q");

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
  return [x1, y1, ang];
}
// "Nice" ticks: steps of 1, 2 or 5 × 10^k, about n of them.
function ticks(lo, hi, n) {
  const raw = Math.max(hi - lo, 1e-300) / n, mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map(m => m * mag).find(s => s >= raw);
  const out = [];
  for (let k = Math.ceil(lo / step); k * step <= hi + 1e-12 * step; k++) out.push(k * step);
  const dec = step >= 1 ? 0 : Math.ceil(-Math.log10(step) - 1e-9);
  return { vals: out, fmt: v => { const s = v.toFixed(dec); return /^-0\.?0*$/.test(s) ? s.slice(1) : s; } };
}
function fmtNum(v, d) { const s = v.toFixed(d); return /^-0\.?0*$/.test(s) ? s.slice(1) : s; }

// Does the segment a b, thickened by r, touch the box [x0, y0, x1, y1]? (Liang–Barsky.)
function hits(b, a, c, r) {
  const x0 = b[0] - r, y0 = b[1] - r, x1 = b[2] + r, y1 = b[3] + r, d = [c[0] - a[0], c[1] - a[1]];
  let s0 = 0, s1 = 1;
  for (const [p, q] of [[-d[0], a[0] - x0], [d[0], x1 - a[0]], [-d[1], a[1] - y0], [d[1], y1 - a[1]]]) {
    if (p === 0) { if (q <= 0) return false; } else { const t = q / p; if (p < 0) s0 = Math.max(s0, t); else s1 = Math.min(s1, t); }
  }
  return s0 < s1;
}
// A label near (x, y), the end of an arrow pointing at `ang`: the first of a few spots
// around it that keeps off the given segments and inside the canvas.
function placeLabel(text, x, y, ang, segs) {
  const w = ctx.measureText(text).width, h = 12, u = [Math.cos(ang), Math.sin(ang)];
  const spots = [];
  for (const r of [8, 20, 36]) for (let k = 0; k < 8; k++) {
    const a = ang + k * Math.PI / 4, v = [Math.cos(a), Math.sin(a)], m = Math.max(Math.abs(v[0]), Math.abs(v[1]));
    spots.push([x + v[0] / m * (r + w / 2) - w / 2, y + v[1] / m * (r + h / 2) - h / 2]);
  }
  const fits = ([bx, by]) => bx >= 2 && by >= 2 && bx + w <= V.w - 2 && by + h <= V.h - 2 &&
    segs.every(([a, c]) => !hits([bx, by, bx + w, by + h], a, c, 6));
  const [bx, by] = spots.find(fits) || [x + 8 * u[0], y + 8 * u[1]];
  ctx.textBaseline = "top"; ctx.fillText(text, bx, by); ctx.textBaseline = "alphabetic";
}
function draw(i) {
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, V.w, V.h);
  ctx.setLineDash([4, 4]); ctx.strokeStyle = "#e1e1e1"; ctx.lineWidth = 1;
  ctx.beginPath(); ctx.arc(V.w / 2, V.h / 2, reach * scale, 0, 2 * Math.PI); ctx.stroke();
  ctx.setLineDash([]);
  if (D.wall) {
    const p = D.wall.point, n = D.wall.normal, t = [-n[1], n[0]], L = reach * 1.2;
    line([p[0] - L * t[0], p[1] - L * t[1]], [p[0] + L * t[0], p[1] + L * t[1]], "#787878", 4);
  }
  if (D.rx) {
    // The desired tip path, dashed.
    ctx.setLineDash([6, 4]); ctx.strokeStyle = "#6e6e6e"; ctx.lineWidth = 1.5; ctx.beginPath();
    for (let k = 0; k < N; k += Math.max(1, Math.floor(N / 800))) { const p = px([D.rx[k], D.ry[k]]); if (k === 0) ctx.moveTo(...p); else ctx.lineTo(...p); }
    ctx.stroke(); ctx.setLineDash([]);
  }
  if (D.x0) {
    // The set point x0: a cross, labelled.
    const [x, y] = px(D.x0);
    ctx.strokeStyle = "#6e6e6e"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(x - 7, y - 7); ctx.lineTo(x + 7, y + 7); ctx.moveTo(x - 7, y + 7); ctx.lineTo(x + 7, y - 7); ctx.stroke();
    ctx.font = "12px sans-serif"; ctx.fillStyle = "#6e6e6e"; ctx.fillText("x0", x + 9, y - 9);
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
  [[0, 0], f.elbow].forEach((p, j) => {
    const [x, y] = px(p);
    ctx.fillStyle = "#fff"; ctx.strokeStyle = "#282828"; ctx.lineWidth = ACT[j] ? 2 : 1.5;
    ctx.setLineDash(ACT[j] ? [] : [4.5, 3]);
    ctx.beginPath(); ctx.arc(x, y, 6, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    ctx.setLineDash([]);
    if (!ACT[j]) {
      // A pin with nothing driving it: a cross inside the ring.
      const d = 3.3;
      ctx.beginPath(); ctx.moveTo(x - d, y - d); ctx.lineTo(x + d, y + d);
      ctx.moveTo(x - d, y + d); ctx.lineTo(x + d, y - d); ctx.stroke();
    }
  });
  const F = Math.hypot(D.fx[i], D.fy[i]);
  if (F > 1e-9 && fmax > 0) {
    // The wall's push on the tip, −F, labelled so beyond the arrowhead.
    const l = 0.35 * reach * Math.min(F / fmax, 1.5);
    const [x1, y1, ang] = arrow(f.tip, [f.tip[0] - l * D.fx[i] / F, f.tip[1] - l * D.fy[i] / F], "#c81e1e");
    ctx.font = "12px sans-serif"; ctx.fillStyle = "#c81e1e";
    placeLabel("wall on tip", x1, y1, ang, [[px([0, 0]), px(f.elbow)], [px(f.elbow), px(f.tip)]]);
  }
  ctx.font = "13px sans-serif"; ctx.fillStyle = "#282828";
  const speed = Number(speedSel.value);
  if (speed !== 1) ctx.fillText(`×${speed}`, 10, 20);
  drawPlot(i);
  timeEl.textContent = `t = ${D.t[i].toFixed(3)} / ${D.t[N - 1].toFixed(3)} s`;
  readout.textContent =
    `t      ${D.t[i].toFixed(4)} s   frame ${i + 1} of ${N}\n` +
    `q1     ${fmtNum(D.q1[i], 4)} rad\nq2     ${fmtNum(D.q2[i], 4)} rad (relative)\n` +
    `qd1    ${fmtNum(D.qd1[i], 4)} rad/s\nqd2    ${fmtNum(D.qd2[i], 4)} rad/s\n` +
    `tau1   ${fmtNum(D.tau1[i], 3)} N m${ACT[0] ? "" : " (passive)"}\n` +
    `tau2   ${fmtNum(D.tau2[i], 3)} N m${ACT[1] ? "" : " (passive)"}\n` +
    `tip    (${fmtNum(f.tip[0], 4)}, ${fmtNum(f.tip[1], 4)}) m`;
  // The force line only while in contact; its place is kept so that nothing jumps.
  const contact = F > 1e-9;
  forceEl.style.visibility = contact ? "visible" : "hidden";
  forceEl.hidden = D.wall === null;
  forceEl.textContent = contact
    ? `wall on tip  (${fmtNum(-D.fx[i], 3)}, ${fmtNum(-D.fy[i], 3)}) N, |F| = ${F.toFixed(3)} N`
    : "no contact";
  framesDrawn++;
}
// The chosen quantity against time, with time ticks and a cursor at the current frame.
function drawPlot(i) {
  const W = P.w, H = P.h, L = 54, R = 10, T = 34, B = 30;
  const t0 = D.t[0], t1 = D.t[N - 1];
  const X = t => L + (t - t0) / Math.max(t1 - t0, 1e-12) * (W - L - R);
  const Y = q => T + (qhi - q) / (qhi - qlo) * (H - T - B);
  pctx.fillStyle = "#fff"; pctx.fillRect(0, 0, W, H);
  pctx.font = "11px sans-serif"; pctx.lineWidth = 1;
  const xt = ticks(t0, t1, 6), yt = ticks(qlo, qhi, 5);
  pctx.strokeStyle = "#e1e1e1"; pctx.fillStyle = "#282828";
  pctx.textAlign = "center";
  for (const v of xt.vals) { const x = X(v); pctx.beginPath(); pctx.moveTo(x, T); pctx.lineTo(x, H - B); pctx.stroke(); pctx.fillText(xt.fmt(v), x, H - B + 14); }
  pctx.textAlign = "right";
  for (const v of yt.vals) { const y = Y(v); pctx.beginPath(); pctx.moveTo(L, y); pctx.lineTo(W - R, y); pctx.stroke(); pctx.fillText(yt.fmt(v), L - 5, y + 4); }
  plotTicks = xt.vals.length;
  pctx.textAlign = "left";
  pctx.strokeStyle = "#282828"; pctx.strokeRect(L, T, W - L - R, H - T - B);
  pctx.fillText(`${quantity.label} (${quantity.unit})`, 4, 12);
  pctx.textAlign = "right"; pctx.fillText("t (s)", W - R, H - 4); pctx.textAlign = "left";
  let lx = 4;
  quantity.series.forEach(([key, name], k) => {
    const color = C[k % C.length];
    pctx.strokeStyle = color; pctx.lineWidth = 1.5; pctx.beginPath();
    const step = Math.max(1, Math.floor(N / 800));
    for (let j = 0; j < N; j += step) { const x = X(D.t[j]), y = Y(D[key][j]); if (j === 0) pctx.moveTo(x, y); else pctx.lineTo(x, y); }
    pctx.stroke();
    pctx.fillStyle = color; pctx.fillText(name, lx, 27); lx += pctx.measureText(name).width + 12;
  });
  pctx.strokeStyle = "#888"; pctx.lineWidth = 1;
  pctx.beginPath(); pctx.moveTo(X(D.t[i]), T); pctx.lineTo(X(D.t[i]), H - B); pctx.stroke();
}
function setPlaying(p) { playing = p; playBtn.textContent = playing ? "Pause" : "Play"; last = null; }
function seek(i) { index = Math.max(0, Math.min(N - 1, i)); simTime = D.t[index]; scrub.value = index; draw(index); }
function step(n) { setPlaying(false); seek(index + n); }
function changeSpeed(d) {
  const k = Math.max(0, Math.min(speedSel.options.length - 1, speedSel.selectedIndex + d));
  speedSel.selectedIndex = k; draw(index);
}
function tick(now) {
  if (playing && last !== null) {
    simTime += (now - last) / 1000 * Number(speedSel.value);
    if (simTime > D.t[N - 1]) simTime = D.t[0];
    let lo = 0, hi = N - 1;
    while (lo < hi) { const m = (lo + hi + 1) >> 1; if (D.t[m] <= simTime) lo = m; else hi = m - 1; }
    index = lo; scrub.value = index; draw(index);
  }
  last = playing ? now : null;
  requestAnimationFrame(tick);
}
playBtn.addEventListener("click", () => setPlaying(!playing));
$("back").addEventListener("click", () => step(-1));
$("next").addEventListener("click", () => step(1));
speedSel.addEventListener("change", () => draw(index));
qSel.addEventListener("change", () => { chooseQuantity(qSel.value); draw(index); });
scrub.addEventListener("input", () => { setPlaying(false); seek(Number(scrub.value)); });
document.addEventListener("keydown", e => {
  if (e.target === qSel || e.target === speedSel) return; // their own arrow keys
  const big = e.shiftKey ? 10 : 1;
  switch (e.key) {
    case " ": setPlaying(!playing); break;
    case "ArrowRight": step(big); break;
    case "ArrowLeft": step(-big); break;
    case "ArrowUp": changeSpeed(1); break;
    case "ArrowDown": changeSpeed(-1); break;
    case "Home": setPlaying(false); seek(0); break;
    case "End": setPlaying(false); seek(N - 1); break;
    default: return;
  }
  e.preventDefault();
});
seek(0);
requestAnimationFrame(tick);

if (location.hash === "#selftest") {
  const out = $("selftest");
  const key = (k, shift) => document.dispatchEvent(new KeyboardEvent("keydown", { key: k, shiftKey: !!shift, bubbles: true }));
  const lines = el => { const r = el.getBoundingClientRect(), lh = parseFloat(getComputedStyle(el).lineHeight) || 18; return Math.round(r.height / lh); };
  setTimeout(() => {
    const drawnWhilePlaying = framesDrawn;
    const before = fk(index).tip;
    // Scrub to whichever end of the run has the tip farthest from where it is now.
    const dist = j => { const p = fk(j).tip; return Math.hypot(p[0] - before[0], p[1] - before[1]); };
    const target = dist(0) > dist(N - 1) ? 0 : N - 1;
    scrub.value = target;
    scrub.dispatchEvent(new Event("input"));
    const after = fk(index).tip;
    const moved = Math.hypot(after[0] - before[0], after[1] - before[1]);
    const scrubbed = index;
    // Keyboard and frame stepping.
    const k = {};
    key(" "); k.spacePlays = playing; key(" "); k.spacePauses = !playing;
    key("Home"); k.home = index;
    key("ArrowRight"); k.right = index;
    key("ArrowRight", true); k.shiftRight = index;
    key("ArrowLeft"); k.left = index;
    $("next").click(); k.next = index;
    $("back").click(); k.back = index;
    key("End"); k.end = index;
    const s0 = Number(speedSel.value); key("ArrowUp"); k.speedUp = Number(speedSel.value) / s0; key("ArrowDown");
    // The time label on one line at the longest time.
    const timeLines = lines(timeEl);
    // Force readout: hidden without contact, shown in contact.
    let noContact = -1, inContact = -1;
    for (let i = 0; i < N; i++) { const F = Math.hypot(D.fx[i], D.fy[i]); if (F === 0 && noContact < 0) noContact = i; if (F > 1e-9 && inContact < 0) inContact = i; }
    const shown = i => { if (i < 0) return null; seek(i); return getComputedStyle(forceEl).visibility === "visible" && !forceEl.hidden; };
    const forceNoContact = shown(noContact), forceContact = shown(inContact);
    // Every plotted quantity draws, with time ticks.
    const quantities = {};
    for (const o of qSel.options) { qSel.value = o.value; qSel.dispatchEvent(new Event("change")); quantities[o.value] = { series: quantity.series.length, ticks: plotTicks }; }
    // Each joint's centre pixel: dark where a cross is drawn (passive), white in a motor's ring.
    seek(0);
    const f0 = fk(0), centre = [[0, 0], f0.elbow].map(p => {
      const [x, y] = px(p), d = ctx.getImageData(Math.round(x * dpr), Math.round(y * dpr), 1, 1).data;
      return d[0] + d[1] + d[2] < 3 * 128;
    });
    const joints = { actuated: jointsEl.dataset.actuated, legend: jointsEl.textContent, centreDark: centre,
      tauLines: readout.textContent.split("\n").filter(l => l.startsWith("tau")) };
    const result = {
      frames: N, drawn: framesDrawn, drawnWhilePlaying, index: scrubbed, target,
      moved, readout: readout.textContent.split("\n")[0], errors,
      dpr, viewPixels: cv.width, viewCss: V.w, plotPixels: pl.width,
      maxSpeed: Math.max(...[...speedSel.options].map(o => Number(o.value))),
      keys: k, timeLines, forceNoContact, forceContact, quantities, joints,
      ok: errors.length === 0 && framesDrawn > 1 && scrubbed === target && readout.textContent.includes("q1"),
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
