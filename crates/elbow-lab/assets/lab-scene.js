// elbow lab: the scene (the arm to scale, its handles, wall, arrows, arcs, axes). Drawing
// only: every number comes from the server's state; this file places what it is given.
import { $, lab, fmt } from "/assets/lab.js";

const set = (el, attrs) => { for (const k in attrs) el.setAttribute(k, attrs[k]); };
const pts = (list) => list.map((p) => `${p[0]},${p[1]}`).join(" ");
const show = (id, on) => { $(id).style.display = on ? "" : "none"; };
// The ellipses are the images of the unit circle |u| = 1 under J and J⁻ᵀ, drawn this much
// smaller so they fit the scene: velocity ellipse in m per (rad/s) × VEL_SCALE, force
// ellipse in N per (N·m) × forceEllipseScale().
export const VEL_SCALE = 0.25;
export const forceEllipseScale = (rout) => (0.25 * rout * rout) / 4;
// 50 N draws as half the reach.
export function forceScale() { return (0.5 * lab.state.workspace[1]) / 50; }

function ellipse(map, scale) {
  const out = [];
  for (let k = 0; k < 48; k++) {
    const a = (2 * Math.PI * k) / 48, u = [Math.cos(a), Math.sin(a)];
    out.push([lab.state.tip[0] + scale * (map[0][0] * u[0] + map[0][1] * u[1]), lab.state.tip[1] + scale * (map[1][0] * u[0] + map[1][1] * u[1])]);
  }
  return pts(out);
}
// A line with a filled head at `to` (a triangle `size` long), hidden when `on` is false.
function arrow(line, head, from, to, size, on = true) {
  show(line, on); show(head, on);
  if (!on) return;
  set($(line), { x1: from[0], y1: from[1], x2: to[0], y2: to[1] });
  const d = [to[0] - from[0], to[1] - from[1]], n = Math.hypot(d[0], d[1]) || 1;
  const e = [d[0] / n, d[1] / n], s = Math.min(size, 0.6 * n), w = 0.45 * s;
  const b = [to[0] - e[0] * s, to[1] - e[1] * s];
  set($(head), { points: pts([to, [b[0] - e[1] * w, b[1] + e[0] * w], [b[0] + e[1] * w, b[1] - e[0] * w]]) });
}
// A label in the unflipped overlay: world point p, offset in px, font size in px.
function label(id, p, text, px, dx = 0, dy = 0, anchor = "start") {
  const el = $(id);
  el.style.display = text ? "" : "none";
  if (!text) return;
  set(el, { x: p[0] + dx * px, y: -p[1] + dy * px, "font-size": 12.5 * px, "text-anchor": anchor });
  el.textContent = text;
}
const arcPath = (c, r, a0, a1) => {
  const p0 = [c[0] + r * Math.cos(a0), c[1] + r * Math.sin(a0)], p1 = [c[0] + r * Math.cos(a1), c[1] + r * Math.sin(a1)];
  const large = Math.abs(a1 - a0) > Math.PI ? 1 : 0, sweep = a1 > a0 ? 1 : 0;
  return `M ${p0[0]} ${p0[1]} A ${r} ${r} 0 ${large} ${sweep} ${p1[0]} ${p1[1]}`;
};
const deg = (r) => `${((r * 180) / Math.PI).toFixed(1)}°`;

export function draw() {
  const m = lab.state;
  if (!m) return;
  const [rin, rout] = m.workspace;
  const R = rout * 1.15;
  set($("scene"), { viewBox: `${-R} ${-R} ${2 * R} ${2 * R}` });
  const px = (2 * R) / ($("scene").clientWidth || 600); // metres per screen pixel
  lab.view = { R, px };
  const ring = (r) => `M ${r} 0 A ${r} ${r} 0 1 0 ${-r} 0 A ${r} ${r} 0 1 0 ${r} 0 Z`;
  $("annulus").setAttribute("d", ring(rout) + (rin > 0 ? " " + ring(rin) : ""));
  const u = rout / 40; // a size unit for markers
  drawAxes(R, px);
  set($("tip"), { cx: m.tip[0], cy: m.tip[1], r: 1.4 * u });
  set($("elbow"), { cx: m.elbow[0], cy: m.elbow[1], r: u });
  set($("base"), { r: 1.2 * u });
  set($("arm"), { points: pts([[0, 0], m.elbow, m.tip]) });
  drawJoints(m, u);
  drawArcs(m, px);
  $("world").classList.toggle("singular", m.singular);
  drawGhost(m, u);
  drawEllipses(m, rout);
  drawForces(m, u, px, R);
  drawSetPoint(m, u, px);
  drawWall(R, u);
  drawTarget(m, u, px, R);
  const live = lab.history.filter((h) => h.sim !== "idle").map((h) => h.tip);
  set($("trail"), { points: pts(live.slice(-300)) });
}

function drawAxes(R, px) {
  set($("axis-x"), { x1: -R, y1: 0, x2: R, y2: 0 });
  set($("axis-y"), { x1: 0, y1: -R, x2: 0, y2: R });
  // A scale bar of a round length, bottom left.
  const len = [0.1, 0.2, 0.25, 0.5, 1, 2, 5, 10].find((l) => l >= R / 5) || R / 5;
  const y = -R + 24 * px, x = -R + 14 * px;
  set($("scale-bar"), { d: `M ${x} ${y + 4 * px} L ${x} ${y} L ${x + len} ${y} L ${x + len} ${y + 4 * px}` });
  label("scale-label", [x + len / 2, y], `${len} m`, px, 0, -6, "middle");
  label("axis-x-label", [R, 0], "x", px, -12, 14);
  label("axis-y-label", [0, R], "y", px, 6, 14);
}

function drawJoints(m, u) {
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
}

// q1 from the x axis to link 1 at the base; q2 from link 1's extension to link 2.
function drawArcs(m, px) {
  const [q1, q2] = m.q;
  const l1 = Math.hypot(m.elbow[0], m.elbow[1]);
  const l2 = Math.hypot(m.tip[0] - m.elbow[0], m.tip[1] - m.elbow[1]);
  const a1 = Math.atan2(m.elbow[1], m.elbow[0]);
  const w1 = Math.atan2(Math.sin(q1), Math.cos(q1)), w2 = Math.atan2(Math.sin(q2), Math.cos(q2));
  const r1 = 0.28 * l1, r2 = 0.22 * l2;
  $("arc-q1").setAttribute("d", arcPath([0, 0], r1, 0, w1));
  $("arc-q2").setAttribute("d", arcPath(m.elbow, r2, a1, a1 + w2));
  const ext = [m.elbow[0] + 0.35 * l2 * Math.cos(a1), m.elbow[1] + 0.35 * l2 * Math.sin(a1)];
  set($("link1-ext"), { x1: m.elbow[0], y1: m.elbow[1], x2: ext[0], y2: ext[1] });
  const mid1 = w1 / 2, mid2 = a1 + w2 / 2;
  label("q1-label", [1.25 * r1 * Math.cos(mid1), 1.25 * r1 * Math.sin(mid1)], `q1 ${deg(q1)}`, px, 4, 4);
  label("q2-label", [m.elbow[0] + 1.3 * r2 * Math.cos(mid2), m.elbow[1] + 1.3 * r2 * Math.sin(mid2)], `q2 ${deg(q2)}`, px, 4, 4);
}

function drawGhost(m, u) {
  // The other IK branch, ghosted (only for a static pose reached by IK).
  const other = m.sim === "idle" && lab.ik ? lab.ik.solutions.find((s) => s.branch !== lab.ik.chosen) : null;
  show("ghost", other); show("ghost-elbow", other);
  if (other) {
    set($("ghost"), { points: pts([[0, 0], other.elbow, lab.ik.target]) });
    set($("ghost-elbow"), { cx: other.elbow[0], cy: other.elbow[1], r: 1.2 * u });
  }
}

function drawEllipses(m, rout) {
  const showV = $("show-vel").checked, showF = $("show-force").checked && m.force_map;
  show("vel-ellipse", showV); show("force-ellipse", showF);
  if (showV) set($("vel-ellipse"), { points: ellipse(m.jacobian, VEL_SCALE) });
  if (showF) set($("force-ellipse"), { points: ellipse(m.force_map, forceEllipseScale(rout)) });
  const parts = [];
  if (showV) parts.push(`velocity J·u: 1 m/s per rad/s drawn as ${VEL_SCALE} m`);
  if (showF) parts.push(`force J⁻ᵀ·u: 1 N per N·m drawn as ${fmt(forceEllipseScale(rout), 3)} m`);
  $("ellipse-scale").textContent = parts.length ? `ellipses, |u| = 1: ${parts.join("; ")}` : "";
}

function drawForces(m, u, px, R) {
  const idle = m.sim === "idle", s = forceScale(), t = m.tip;
  // The statics force arrow (static poses), its head draggable.
  const head = [t[0] + s * lab.force[0], t[1] + s * lab.force[1]];
  const hasForce = Math.hypot(lab.force[0], lab.force[1]) > 0;
  arrow("force-arrow", "force-head", t, head, 2 * u, idle && hasForce);
  // The head is the handle; a head under the tip (a small or zero force) is grabbed by a
  // handle beside the tip instead, so the tip does not cover it.
  const covered = Math.hypot(head[0] - t[0], head[1] - t[1]) < 2.6 * u;
  const grip = covered ? [t[0] + 2.6 * u, t[1] - 2.6 * u] : head;
  lab.forceHead = head; lab.forceHandleAt = grip;
  show("force-handle", idle);
  set($("force-handle"), { cx: grip[0], cy: grip[1], r: u });
  $("force-handle").classList.toggle("beside", covered);
  label("force-label", head, idle && hasForce ? `F (${fmt(lab.force[0], 1)}, ${fmt(lab.force[1], 1)}) N` : "", px, 8, -8);
  // The push spring while simulating, towards the pointer.
  const p = lab.pushing && lab.pointer;
  arrow("push-line", "push-head", t, p || t, 1.6 * u, !!p);
  // The force the tip exerts on the wall, drawn from the tip (capped at the scene's size).
  const c = m.contact_force || [0, 0], cn = Math.hypot(c[0], c[1]);
  const len = Math.min(s * cn, 0.6 * R) / (cn || 1);
  arrow("contact-arrow", "contact-head", t, [t[0] + len * c[0], t[1] + len * c[1]], 2 * u, cn > 1e-9);
  label("contact-label", [t[0] + len * c[0], t[1] + len * c[1]], cn > 1e-9 ? `contact ${fmt(cn, 1)} N` : "", px, 6, 16);
}

// The set point x0 of the spring and impedance: a ring, and a grip offset from it so it can
// be grabbed when the tip sits on it (a settled run).
export const X0_GRIP = [2.6, 2.6]; // in size units u, from x0
function drawSetPoint(m, u, px) {
  const kind = $("controller").value;
  const hasX0 = kind === "stiffness" || kind === "impedance";
  show("x0-g", hasX0);
  if (!hasX0) return;
  if (!lab.x0) lab.x0 = m.tip.slice();
  const x = lab.x0, g = [x[0] + X0_GRIP[0] * u, x[1] + X0_GRIP[1] * u];
  lab.x0Grip = g; lab.x0GripOffset = [X0_GRIP[0] * u, X0_GRIP[1] * u];
  set($("x0"), { cx: x[0], cy: x[1], r: 1.3 * u });
  // The stem starts at the ring, so the tip's middle (under x0 when settled) stays free.
  const k = 1.3 / Math.hypot(X0_GRIP[0], X0_GRIP[1]);
  set($("x0-stem"), { x1: x[0] + k * X0_GRIP[0] * u, y1: x[1] + k * X0_GRIP[1] * u, x2: g[0], y2: g[1] });
  const h = 0.9 * u;
  set($("x0-grip"), { x: g[0] - h, y: g[1] - h, width: 2 * h, height: 2 * h });
  label("x0-label", g, "x0", px, 8, -4);
}

function drawWall(R, u) { // (px, py here: the wall's point, in metres)
  const wallOn = $("wall-on").checked;
  show("wall-g", wallOn);
  if (!wallOn) return;
  const [px, py] = lab.wall.point, [nx, ny] = lab.wall.normal, L = 2 * R;
  set($("wall"), { x1: px - ny * L, y1: py + nx * L, x2: px + ny * L, y2: py - nx * L });
  // The handle is a point of the wall; when the tip covers it (a tip pressed on the wall
  // there), it is drawn further along the wall, the same wall, where it can be grabbed.
  const t = lab.state.tip, along = [-ny, nx];
  const covered = Math.hypot(t[0] - px, t[1] - py) < 3 * u;
  const side = (t[0] - px) * along[0] + (t[1] - py) * along[1] > 0 ? -1 : 1;
  const h = covered ? [px + side * 4 * u * along[0], py + side * 4 * u * along[1]] : [px, py];
  lab.wallHandleAt = h;
  set($("wall-handle"), { cx: h[0], cy: h[1], r: 1.2 * u });
}

// The IK target; one outside the scene is drawn at its edge, towards it, with its position.
function drawTarget(m, u, px, R) {
  const tg = $("target"), on = !!(lab.target && m.sim === "idle");
  show("target", on);
  if (!on) { label("target-label", [0, 0], ""); return; }
  const t = lab.target, edge = R - 3 * u, big = Math.max(Math.abs(t[0]), Math.abs(t[1]));
  const out = big > edge;
  const p = out ? [(t[0] * edge) / big, (t[1] * edge) / big] : t;
  tg.classList.toggle("out", out);
  set(tg, { cx: p[0], cy: p[1], r: u });
  const right = p[0] > 0;
  label("target-label", p, out ? `target (${fmt(t[0], 2)}, ${fmt(t[1], 2)}) m, off the scene` : "", px, right ? -10 : 10, p[1] > 0 ? 18 : -10, right ? "end" : "start");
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
