//! Pictures of the arm in its plane: a pose, the workspace with a manipulability map, the two
//! inverse-kinematics branches, and the frames of the animation.

use crate::canvas::{Anchor, Canvas, Color, Stroke};
use crate::labels::{Layout, Placed, Rect};
use crate::theme;
use crate::{fixed, AngleStyle};
use elbow::kinematics::{forward_kinematics, manipulability};
use elbow::{Arm, Vec2, Wall};

/// Maps metres to pixels: a square view centred on the base, `reach·margin` to each side.
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// Pixels per metre.
    pub scale: f64,
    /// Pixel position of the base.
    pub origin: [f64; 2],
}

impl View {
    /// Fit a disc of `radius` (m) about the base into a `w × h` canvas, leaving `pad` px.
    pub fn fit(w: f64, h: f64, radius: f64, pad: f64) -> View {
        let scale = ((w.min(h) - 2.0 * pad) / (2.0 * radius)).max(1e-6);
        View {
            scale,
            origin: [w / 2.0, h / 2.0],
        }
    }
    /// Metres → pixels (y flips).
    pub fn px(&self, p: Vec2) -> [f64; 2] {
        [
            self.origin[0] + self.scale * p[0],
            self.origin[1] - self.scale * p[1],
        ]
    }
}

/// The links, joints and tip at `q`; passive joints are drawn as dashed rings with a cross.
pub fn draw_arm(c: &mut dyn Canvas, v: &View, arm: &Arm, q: Vec2, alpha: u8) {
    let pose = forward_kinematics(arm, q);
    let (o, e, t) = (v.px([0.0, 0.0]), v.px(pose.elbow), v.px(pose.tip));
    let width = (v.scale * 0.05).clamp(4.0, 12.0);
    c.line(o, e, Stroke::solid(theme::LINKS[0].alpha(alpha), width));
    c.line(e, t, Stroke::solid(theme::LINKS[1].alpha(alpha), width));
    // A motor is a ring; a passive joint (acrobot, pendubot) a dashed ring with a cross, a pin
    // with nothing driving it.
    for (p, driven) in [o, e].into_iter().zip(arm.actuated()) {
        let r = width * 0.7;
        if driven {
            let ring = Stroke::solid(theme::INK.alpha(alpha), 2.0);
            c.circle(p, r, Some(theme::BACKGROUND), Some(ring));
        } else {
            let ring = Stroke::dashed(theme::INK.alpha(alpha), 1.5);
            c.circle(p, r, Some(theme::BACKGROUND), Some(ring));
            let (d, pin) = (r * 0.55, Stroke::solid(theme::INK.alpha(alpha), 1.5));
            c.line([p[0] - d, p[1] - d], [p[0] + d, p[1] + d], pin);
            c.line([p[0] - d, p[1] + d], [p[0] + d, p[1] - d], pin);
        }
    }
    c.circle(t, width * 0.45, Some(theme::INK.alpha(alpha)), None);
}

/// A hatched base mount under the origin.
pub fn draw_base(c: &mut dyn Canvas, v: &View) {
    let o = v.px([0.0, 0.0]);
    c.polygon(
        &[
            [o[0] - 14.0, o[1] + 22.0],
            [o[0] + 14.0, o[1] + 22.0],
            [o[0], o[1]],
        ],
        Some(Color::rgb(200, 200, 200)),
        Some(Stroke::solid(theme::INK, 1.5)),
    );
    c.line(
        [o[0] - 20.0, o[1] + 22.0],
        [o[0] + 20.0, o[1] + 22.0],
        Stroke::solid(theme::INK, 2.0),
    );
}

/// The wall as a thick line with hatching on its solid side.
pub fn draw_wall(c: &mut dyn Canvas, v: &View, wall: &Wall, half_length: f64) {
    let (p, n) = (wall.point(), wall.normal());
    let t = [-n[1], n[0]];
    let a = [p[0] - half_length * t[0], p[1] - half_length * t[1]];
    let b = [p[0] + half_length * t[0], p[1] + half_length * t[1]];
    let (pa, pb) = (v.px(a), v.px(b));
    c.line(pa, pb, Stroke::solid(theme::WALL, 4.0));
    let k = 14;
    for i in 0..=k {
        let s = i as f64 / k as f64;
        let q = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
        let d = 0.06;
        let r = [q[0] - d * n[0] - d * t[0], q[1] - d * n[1] - d * t[1]];
        c.line(v.px(q), v.px(r), Stroke::solid(theme::WALL, 1.5));
    }
}

/// Viridis-like colour map on `[0, 1]`.
pub fn colormap(x: f64) -> Color {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let i = STOPS.iter().position(|s| s.0 >= x).unwrap_or(4).max(1);
    let (a, b) = (STOPS[i - 1], STOPS[i]);
    let f = (x - a.0) / (b.0 - a.0);
    let m = |k: usize| (a.1[k] + f * (b.1[k] - a.1[k])).round() as u8;
    Color::rgb(m(0), m(1), m(2))
}

/// The reachable annulus coloured by manipulability `w = l1 l2 |sin q2|`, which depends only
/// on the distance from the base, with a colour bar and a scale bar in metres; and the arm at
/// `q` if given.
pub fn draw_workspace(c: &mut dyn Canvas, arm: &Arm, q: Option<Vec2>) {
    workspace_labels(c, arm, q);
}

/// [`draw_workspace`], returning the boxes of every label drawn (for checking the layout).
pub fn workspace_labels(c: &mut dyn Canvas, arm: &Arm, q: Option<Vec2>) -> Vec<Placed> {
    let (w, h) = c.size();
    let mut lay = Layout::new(w, h);
    let reach = arm.reach();
    let v = View::fit(w - 90.0, h - 90.0, reach * 1.05, 10.0);
    let v = View {
        origin: [v.origin[0], v.origin[1] + 50.0],
        ..v
    };
    manipulability_rings(c, &mut lay, arm, &v);
    draw_base(c, &v);
    if let Some(q) = q {
        draw_arm(c, &v, arm, q, 255);
    }
    let [l1, l2] = arm.lengths();
    lay.fixed(
        [12.0, 26.0],
        "Workspace and manipulability w = l1 l2 |sin q2|",
        theme::TITLE,
        theme::INK,
        Anchor::Start,
    );
    lay.fixed(
        [12.0, 46.0],
        &format!(
            "reach {:.3} m outside, {:.3} m inside; w max = {:.3} m² on r = √(l1² + l2²)",
            reach,
            arm.inner_reach(),
            l1 * l2
        ),
        theme::TICK,
        theme::MUTED,
        Anchor::Start,
    );
    manipulability_bar(c, &mut lay, w, h);
    scale_bar(c, &mut lay, &v, [14.0, h - 14.0], reach);
    lay.finish(c)
}

/// The annulus as 120 rings coloured by `w / w_max` at their radius (`w` depends only on
/// the distance from the base), outlined at the inner and outer reach.
fn manipulability_rings(c: &mut dyn Canvas, lay: &mut Layout, arm: &Arm, v: &View) {
    let [l1, l2] = arm.lengths();
    let wmax = l1 * l2;
    let (inner, outer) = (arm.inner_reach(), arm.reach());
    let rings = 120;
    let dr = (outer - inner) / rings as f64;
    for i in 0..rings {
        let r = inner + (i as f64 + 0.5) * dr;
        let c2 = ((r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
        let m = manipulability(arm, [0.0, c2.acos()]) / wmax;
        let ring_px = dr * v.scale + 0.8; // overlap a little: no gaps between rings
        c.circle(
            v.px([0.0, 0.0]),
            r * v.scale,
            None,
            Some(Stroke::solid(colormap(m), ring_px)),
        );
    }
    let o = v.px([0.0, 0.0]);
    let r_px = outer * v.scale;
    lay.avoid_box(Rect::new(
        o[0] - r_px,
        o[1] - r_px,
        o[0] + r_px,
        o[1] + r_px,
    ));
    c.circle(o, r_px, None, Some(Stroke::solid(theme::INK, 1.0)));
    if inner > 0.0 {
        c.circle(
            o,
            inner * v.scale,
            None,
            Some(Stroke::solid(theme::INK, 1.0)),
        );
    }
}

/// The colour bar of `w / w_max` at the right edge, from 0 (bottom) to 1.
fn manipulability_bar(c: &mut dyn Canvas, lay: &mut Layout, w: f64, h: f64) {
    let (bx, by, bh) = (w - 60.0, 90.0, h - 170.0);
    let steps = 50;
    for i in 0..steps {
        let f = i as f64 / steps as f64;
        c.rect(
            bx,
            by + bh * (1.0 - f) - bh / steps as f64,
            18.0,
            bh / steps as f64 + 0.6,
            Some(colormap(f)),
            None,
        );
    }
    c.rect(bx, by, 18.0, bh, None, Some(Stroke::solid(theme::INK, 1.0)));
    lay.avoid_box(Rect::new(bx, by, bx + 18.0, by + bh));
    for (at, text, anchor) in [
        ([bx + 9.0, by - 8.0], "w/w max", Anchor::Middle),
        ([bx + 24.0, by + 10.0], "1", Anchor::Start),
        ([bx + 24.0, by + bh], "0", Anchor::Start),
    ] {
        lay.fixed(at, text, theme::TICK, theme::INK, anchor);
    }
}

/// A "nice" length (1, 2 or 5 × 10^k m) near a third of `reach`.
pub fn scale_bar_length(reach: f64) -> f64 {
    let raw = (reach / 3.0).max(1e-12);
    let mag = 10f64.powf(raw.log10().floor());
    [5.0, 2.0, 1.0]
        .iter()
        .map(|m| m * mag)
        .find(|l| *l <= raw)
        .unwrap_or(mag)
}

/// A scale bar in metres with its left end at `at` (px, on the bar's line), the text above.
pub fn scale_bar(c: &mut dyn Canvas, lay: &mut Layout, v: &View, at: [f64; 2], reach: f64) {
    let len = scale_bar_length(reach);
    let px = len * v.scale;
    let s = Stroke::solid(theme::INK, 2.0);
    let (x0, x1, y) = (at[0], at[0] + px, at[1]);
    c.line([x0, y], [x1, y], s);
    c.line([x0, y - 5.0], [x0, y + 1.0], s);
    c.line([x1, y - 5.0], [x1, y + 1.0], s);
    lay.avoid_box(Rect::new(x0 - 1.0, y - 6.0, x1 + 1.0, y + 2.0));
    let text = if len >= 1.0 {
        format!("{len} m")
    } else {
        format!("{} cm", len * 100.0)
    };
    lay.fixed(
        [0.5 * (x0 + x1), y - 8.0],
        &text,
        theme::TICK,
        theme::INK,
        Anchor::Middle,
    );
}

/// Keep labels off the arm drawn by [`draw_arm`] at `q`.
pub fn avoid_arm(lay: &mut Layout, v: &View, arm: &Arm, q: Vec2) {
    let pose = forward_kinematics(arm, q);
    let (o, e, t) = (v.px([0.0, 0.0]), v.px(pose.elbow), v.px(pose.tip));
    let width = (v.scale * 0.05).clamp(4.0, 12.0);
    lay.avoid_segment(o, e, width);
    lay.avoid_segment(e, t, width);
    for p in [o, e, t] {
        lay.avoid_disc(p, width * 0.7 + 1.0);
    }
}

/// Keep labels off the wall drawn by [`draw_wall`] with the same `half_length` (m).
pub fn avoid_wall(lay: &mut Layout, v: &View, wall: &Wall, half_length: f64) {
    let (p, n) = (wall.point(), wall.normal());
    let t = [-n[1], n[0]];
    let d = 0.06;
    for s in [0.0, -d] {
        let q = [p[0] + s * n[0], p[1] + s * n[1]];
        lay.avoid_segment(
            v.px([q[0] - half_length * t[0], q[1] - half_length * t[1]]),
            v.px([q[0] + half_length * t[0], q[1] + half_length * t[1]]),
            6.0,
        );
    }
}

/// The stage of the arm's moving pictures (animation frames, the strobe figure): the reach
/// as a faint dashed circle, the wall if any (drawn [`draw_wall`] with a half-length of 1.2
/// reach) and the base, each kept clear of labels in `lay`.
pub fn draw_stage(c: &mut dyn Canvas, lay: &mut Layout, v: &View, arm: &Arm, wall: Option<&Wall>) {
    c.circle(
        v.px([0.0, 0.0]),
        arm.reach() * v.scale,
        None,
        Some(Stroke::dashed(theme::GRID, 1.0)),
    );
    if let Some(wl) = wall {
        draw_wall(c, v, wl, arm.reach() * 1.2);
        avoid_wall(lay, v, wl, arm.reach() * 1.2);
    }
    draw_base(c, v);
    avoid_base(lay, v);
}

/// Keep labels off the base drawn by [`draw_base`].
pub fn avoid_base(lay: &mut Layout, v: &View) {
    let o = v.px([0.0, 0.0]);
    lay.avoid_box(Rect::new(o[0] - 20.0, o[1] - 2.0, o[0] + 20.0, o[1] + 24.0));
}

/// A pose with its joint angles marked.
pub fn draw_pose(c: &mut dyn Canvas, arm: &Arm, q: Vec2, title: &str) {
    pose_labels(c, arm, q, title, AngleStyle::default());
}

/// [`draw_pose`] with the angles printed in `style` (in absolute style the `q2` arc is
/// measured from +x), returning the boxes of every label drawn.
pub fn pose_labels(
    c: &mut dyn Canvas,
    arm: &Arm,
    q: Vec2,
    title: &str,
    style: AngleStyle,
) -> Vec<Placed> {
    let (w, h) = c.size();
    let mut lay = Layout::new(w, h);
    let v = View::fit(w, h - 40.0, arm.reach() * 1.15, 20.0);
    let v = View {
        origin: [v.origin[0], v.origin[1] + 40.0],
        ..v
    };
    pose_frame(c, &mut lay, &v, arm);
    pose_angles(c, &mut lay, &v, arm, q, style);
    draw_arm(c, &v, arm, q, 255);
    avoid_arm(&mut lay, &v, arm, q);
    let pose = forward_kinematics(arm, q);
    lay.fixed([12.0, 26.0], title, theme::TITLE, theme::INK, Anchor::Start);
    lay.fixed(
        [12.0, 46.0],
        &format!(
            "{}; tip ({}, {}) m",
            style.format(q, 4),
            fixed(pose.tip[0], 4),
            fixed(pose.tip[1], 4)
        ),
        theme::TICK,
        theme::MUTED,
        Anchor::Start,
    );
    lay.finish(c)
}

/// Behind the arm: the reach circle (dashed), the +x axis and the base.
fn pose_frame(c: &mut dyn Canvas, lay: &mut Layout, v: &View, arm: &Arm) {
    c.circle(
        v.px([0.0, 0.0]),
        arm.reach() * v.scale,
        None,
        Some(Stroke::dashed(theme::GRID, 1.0)),
    );
    let ax = Stroke::solid(theme::MUTED, 1.0);
    let (xa, xb) = (v.px([0.0, 0.0]), v.px([arm.reach() * 0.5, 0.0]));
    c.arrow(xa, xb, ax, 8.0);
    lay.avoid_arrow(xa, xb, 1.0, 8.0);
    lay.label(xb, "x", theme::TICK, theme::MUTED, 3.0);
    draw_base(c, v);
    avoid_base(lay, v);
}

/// The angle arcs: q1 from +x at the base; q2 at the elbow from link 1's direction (dashed
/// on), or in absolute style from +x, wrapped to (−π, π].
fn pose_angles(
    c: &mut dyn Canvas,
    lay: &mut Layout,
    v: &View,
    arm: &Arm,
    q: Vec2,
    style: AngleStyle,
) {
    arc_labelled(
        c,
        lay,
        v,
        [0.0, 0.0],
        0.0,
        q[0],
        0.25 * arm.link1().length,
        "q1",
    );
    let e = forward_kinematics(arm, q).elbow;
    let from = if style.absolute { 0.0 } else { q[0] };
    let ext = [
        e[0] + 0.3 * arm.link2().length * from.cos(),
        e[1] + 0.3 * arm.link2().length * from.sin(),
    ];
    c.line(v.px(e), v.px(ext), Stroke::dashed(theme::MUTED, 1.0));
    lay.avoid_segment(v.px(e), v.px(ext), 1.0);
    let to = if style.absolute {
        // The absolute angle of link 2, wrapped to (−π, π]: the shorter way round from +x.
        let (a, tau) = (q[0] + q[1], 2.0 * std::f64::consts::PI);
        a - tau * (a / tau).round()
    } else {
        q[0] + q[1]
    };
    let name = if style.absolute {
        "q2 (absolute)"
    } else {
        "q2"
    };
    arc_labelled(c, lay, v, e, from, to, 0.22 * arm.link2().length, name);
}

#[allow(clippy::too_many_arguments)]
fn arc_labelled(
    c: &mut dyn Canvas,
    lay: &mut Layout,
    v: &View,
    center: Vec2,
    a0: f64,
    a1: f64,
    r: f64,
    label: &str,
) {
    let pts = arc_points(v, center, a0, a1, r);
    c.polyline(&pts, Stroke::solid(theme::TORQUE, 1.5));
    lay.avoid_polyline(&pts, 1.5);
    let am = 0.5 * (a0 + a1);
    let mid = v.px([center[0] + r * am.cos(), center[1] + r * am.sin()]);
    lay.label(mid, label, theme::LABEL, theme::TORQUE, 3.0);
}

fn arc_points(v: &View, center: Vec2, a0: f64, a1: f64, r: f64) -> Vec<[f64; 2]> {
    let n = 32;
    (0..=n)
        .map(|i| {
            let a = a0 + (a1 - a0) * i as f64 / n as f64;
            v.px([center[0] + r * a.cos(), center[1] + r * a.sin()])
        })
        .collect()
}

/// An arc from angle `a0` to `a1` (rad) about `center` (m), radius `r` (m), labelled.
pub fn arc(c: &mut dyn Canvas, v: &View, center: Vec2, a0: f64, a1: f64, r: f64, label: &str) {
    let pts = arc_points(v, center, a0, a1, r);
    c.polyline(&pts, Stroke::solid(theme::TORQUE, 1.5));
    let am = 0.5 * (a0 + a1);
    c.text(
        v.px([
            center[0] + 1.35 * r * am.cos(),
            center[1] + 1.35 * r * am.sin(),
        ]),
        label,
        theme::LABEL,
        theme::TORQUE,
        Anchor::Middle,
    );
}

/// Both inverse-kinematics branches reaching `target` (their `q` given), labelled.
pub fn draw_ik(c: &mut dyn Canvas, arm: &Arm, target: Vec2, solutions: &[(String, Vec2)]) {
    ik_labels(c, arm, target, solutions, AngleStyle::default());
}

/// [`draw_ik`] with the angles printed in `style`, returning the boxes of every label drawn.
pub fn ik_labels(
    c: &mut dyn Canvas,
    arm: &Arm,
    target: Vec2,
    solutions: &[(String, Vec2)],
    style: AngleStyle,
) -> Vec<Placed> {
    let (w, h) = c.size();
    let mut lay = Layout::new(w, h);
    let v = View::fit(w, h - 30.0, arm.reach() * 1.15, 20.0);
    let v = View {
        origin: [v.origin[0], v.origin[1] + 30.0],
        ..v
    };
    c.circle(
        v.px([0.0, 0.0]),
        arm.reach() * v.scale,
        None,
        Some(Stroke::dashed(theme::GRID, 1.0)),
    );
    if arm.inner_reach() > 0.0 {
        c.circle(
            v.px([0.0, 0.0]),
            arm.inner_reach() * v.scale,
            None,
            Some(Stroke::dashed(theme::GRID, 1.0)),
        );
    }
    draw_base(c, &v);
    avoid_base(&mut lay, &v);
    c.line(
        v.px([0.0, 0.0]),
        v.px(target),
        Stroke::dashed(theme::MUTED, 1.0),
    );
    lay.avoid_segment(v.px([0.0, 0.0]), v.px(target), 1.0);
    let t = v.px(target);
    lay.avoid_disc(t, 7.0);
    for (i, (_, q)) in solutions.iter().enumerate() {
        draw_arm(c, &v, arm, *q, if i == 0 { 255 } else { 150 });
        avoid_arm(&mut lay, &v, arm, *q);
    }
    for (name, q) in solutions {
        let p = v.px(forward_kinematics(arm, *q).elbow);
        lay.label(
            p,
            &format!("elbow {name}: {}", style.format(*q, 3)),
            theme::TICK,
            theme::INK,
            8.0,
        );
    }
    c.circle(t, 6.0, None, Some(Stroke::solid(theme::FORCE, 2.0)));
    lay.fixed(
        [12.0, 26.0],
        &format!(
            "Inverse kinematics to ({}, {}) m",
            fixed(target[0], 3),
            fixed(target[1], 3)
        ),
        theme::TITLE,
        theme::INK,
        Anchor::Start,
    );
    lay.finish(c)
}

/// The inverse-kinematics triangle O–O1–E for the solution `q` reaching `target`: the sides
/// `l1`, `l2`, `r = |E|`, the direction `β = atan2(y, x)` of the tip, the angle
/// `γ = atan2(l2 sin q2, l1 + l2 cos q2)` between link 1 and the line O–E (so `q1 = β − γ`),
/// and the interior angle `π − |q2|` at the elbow, each arc labelled with its value (rad).
pub fn draw_ik_triangle(c: &mut dyn Canvas, arm: &Arm, target: Vec2, q: Vec2) {
    let (w, h) = c.size();
    let pose = forward_kinematics(arm, q);
    let (o, e) = ([0.0, 0.0], pose.elbow);
    let v = triangle_view(w, h, [o, e, target]);
    let r = target[0].hypot(target[1]);
    // The +x reference direction, short of the γ label.
    let ax = Stroke::solid(theme::MUTED, 1.0);
    c.arrow(v.px(o), v.px([0.4 * r, 0.0]), ax, 8.0);
    draw_base(c, &v);
    draw_arm(c, &v, arm, q, 255);
    c.line(v.px(o), v.px(target), Stroke::dashed(theme::INK, 1.5));
    triangle_angles(c, &v, arm, [o, e, target], q);
    triangle_names(c, &v, arm, [o, e, target]);
    c.text(
        [12.0, 26.0],
        &format!(
            "IK triangle to ({:.3}, {:.3}) m: q1 = β − γ = {:.3}, q2 = {:.3}",
            target[0], target[1], q[0], q[1]
        ),
        theme::TITLE,
        theme::INK,
        Anchor::Start,
    );
}

/// A view zoomed on the triangle `corners`: its bounding box, centred, with room for the
/// labels.
fn triangle_view(w: f64, h: f64, corners: [Vec2; 3]) -> View {
    let xs = corners.map(|p| p[0]);
    let ys = corners.map(|p| p[1]);
    let (x0, x1) = (
        xs.iter().copied().fold(f64::MAX, f64::min),
        xs.iter().copied().fold(f64::MIN, f64::max),
    );
    let (y0, y1) = (
        ys.iter().copied().fold(f64::MAX, f64::min),
        ys.iter().copied().fold(f64::MIN, f64::max),
    );
    let extent = (x1 - x0).max(y1 - y0).max(1e-9);
    let scale = (w.min(h) - 200.0).max(10.0) / extent;
    let centre = [0.5 * (x0 + x1), 0.5 * (y0 + y1)];
    View {
        scale,
        origin: [
            w / 2.0 - scale * centre[0],
            h / 2.0 + 20.0 + scale * centre[1],
        ],
    }
}

/// The arcs of `β` and `γ` at the base and of the interior angle `π − |q2|` at the elbow.
fn triangle_angles(c: &mut dyn Canvas, v: &View, arm: &Arm, [o, e, target]: [Vec2; 3], q: Vec2) {
    let [l1, l2] = arm.lengths();
    let r = target[0].hypot(target[1]);
    let beta = target[1].atan2(target[0]);
    let gamma = (l2 * q[1].sin()).atan2(l1 + l2 * q[1].cos());
    arc(c, v, o, 0.0, beta, 0.25 * r, &format!("β = {beta:.3}"));
    arc(
        c,
        v,
        o,
        beta - gamma,
        beta,
        0.45 * r,
        &format!("γ = {gamma:.3}"),
    );
    // Interior angle at the elbow: from the direction elbow → base to elbow → tip.
    let back = (o[1] - e[1]).atan2(o[0] - e[0]);
    let fwd = (target[1] - e[1]).atan2(target[0] - e[0]);
    let mut d = fwd - back;
    while d > std::f64::consts::PI {
        d -= 2.0 * std::f64::consts::PI;
    }
    while d < -std::f64::consts::PI {
        d += 2.0 * std::f64::consts::PI;
    }
    let interior = std::f64::consts::PI - q[1].abs();
    arc(
        c,
        v,
        e,
        back,
        back + d,
        0.18 * l2.min(l1),
        &format!("π − |q2| = {interior:.3}"),
    );
}

/// The sides' lengths just outside the triangle (away from its centroid) and the corners'
/// names O, O1, E.
fn triangle_names(c: &mut dyn Canvas, v: &View, arm: &Arm, [o, e, target]: [Vec2; 3]) {
    let [l1, l2] = arm.lengths();
    let r = target[0].hypot(target[1]);
    let g = [
        (o[0] + e[0] + target[0]) / 3.0,
        (o[1] + e[1] + target[1]) / 3.0,
    ];
    let outside = |a: Vec2, b: Vec2| {
        let m = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        let d = [m[0] - g[0], m[1] - g[1]];
        let n = d[0].hypot(d[1]).max(1e-9);
        let pm = v.px(m);
        [pm[0] + 40.0 * d[0] / n, pm[1] - 40.0 * d[1] / n]
    };
    for (p, s) in [
        (outside(o, e), format!("l1 = {l1:.3}")),
        (outside(e, target), format!("l2 = {l2:.3}")),
        (outside(o, target), format!("r = {r:.3}")),
    ] {
        c.text(p, &s, theme::TICK, theme::INK, Anchor::Middle);
    }
    for (p, s) in [(o, "O"), (e, "O1"), (target, "E")] {
        let pp = v.px(p);
        c.text(
            [pp[0] - 14.0, pp[1] - 10.0],
            s,
            theme::LABEL,
            theme::INK,
            Anchor::Middle,
        );
    }
}
