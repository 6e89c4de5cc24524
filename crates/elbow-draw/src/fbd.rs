//! Free-body diagrams of each link in a static pose with a tip force.
//!
//! All forces act **on** the link drawn. With `F` the force the tip exerts on the wall and
//! `τ = Jᵀ F + τ_g(q)` the joint torques (both from `elbow::statics`, never typed by hand):
//!
//! ```text
//! link 2: N = −F at the tip, W2 = m2 (0, −g) at its COM, R2 = −(N + W2) at the elbow (from
//!         link 1), motor torque +τ2 about the elbow
//! link 1: −R2 at the elbow (from link 2), reaction torque −τ2 there, W1 at its COM,
//!         R1 = R2 − W1 at the base, motor torque +τ1 about the base
//! ```
//! Each diagram balances: `ΣF = 0` and `ΣM = 0` (checked by the tests).

use crate::canvas::{Anchor, Canvas, Stroke};
use crate::labels::{Layout, Placed, Rect};
use crate::theme;
use crate::{fixed, AngleStyle};
use elbow::kinematics::forward_kinematics;
use elbow::statics::joint_torques;
use elbow::{Arm, Result, Vec2};

/// A force on a link: where, what, and its name.
#[derive(Debug, Clone, PartialEq)]
pub struct AppliedForce {
    /// Label, e.g. `"R2 (from link 1)"`.
    pub name: String,
    /// Point of application (m, base frame).
    pub at: Vec2,
    /// The force (N).
    pub force: Vec2,
    /// Kind, for colour: weight, reaction or contact.
    pub kind: ForceKind,
}

/// What a force is, for drawing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForceKind {
    /// Gravity.
    Weight,
    /// A joint reaction.
    Reaction,
    /// The wall's push on the tip.
    Contact,
}

/// A pure moment on a link (N·m, counter-clockwise positive).
#[derive(Debug, Clone, PartialEq)]
pub struct AppliedTorque {
    /// Label.
    pub name: String,
    /// The joint it acts at (m).
    pub at: Vec2,
    /// Value (N·m), CCW positive.
    pub torque: f64,
}

/// One link cut free.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkBody {
    /// `"link 1"` or `"link 2"`.
    pub name: String,
    /// Its two ends (m): joint and far end.
    pub ends: [Vec2; 2],
    /// Forces on it.
    pub forces: Vec<AppliedForce>,
    /// Torques on it.
    pub torques: Vec<AppliedTorque>,
}

impl LinkBody {
    /// `ΣF` (N).
    pub fn net_force(&self) -> Vec2 {
        self.forces
            .iter()
            .fold([0.0, 0.0], |a, f| [a[0] + f.force[0], a[1] + f.force[1]])
    }
    /// `ΣM` about `p` (N·m): pure torques plus `(r − p) × F`.
    pub fn net_moment(&self, p: Vec2) -> f64 {
        let m: f64 = self
            .forces
            .iter()
            .map(|f| (f.at[0] - p[0]) * f.force[1] - (f.at[1] - p[1]) * f.force[0])
            .sum();
        m + self.torques.iter().map(|t| t.torque).sum::<f64>()
    }
}

/// Both links' free bodies for pose `q` (rad) and tip force `force` (N, tip on wall).
pub fn free_bodies(arm: &Arm, q: Vec2, force: Vec2) -> Result<[LinkBody; 2]> {
    let tau = joint_torques(arm, q, force, true)?;
    let pose = forward_kinematics(arm, q);
    let (e, t) = (pose.elbow, pose.tip);
    let g = arm.gravity();
    let (c1, c2) = (
        [arm.link1().com * q[0].cos(), arm.link1().com * q[0].sin()],
        [
            e[0] + arm.link2().com * (q[0] + q[1]).cos(),
            e[1] + arm.link2().com * (q[0] + q[1]).sin(),
        ],
    );
    let w1 = [0.0, -arm.link1().mass * g];
    let w2 = [0.0, -arm.link2().mass * g];
    let n = [-force[0], -force[1]];
    let r2 = [-(n[0] + w2[0]), -(n[1] + w2[1])];
    let r1 = [r2[0] - w1[0], r2[1] - w1[1]];
    let f = |name: &str, at, force, kind| AppliedForce {
        name: name.into(),
        at,
        force,
        kind,
    };
    let link2 = LinkBody {
        name: "link 2".into(),
        ends: [e, t],
        forces: vec![
            f("R2 (link 1 on link 2)", e, r2, ForceKind::Reaction),
            f("m2 g", c2, w2, ForceKind::Weight),
            f("N = -F (wall on tip)", t, n, ForceKind::Contact),
        ],
        torques: vec![AppliedTorque {
            name: "τ2".into(),
            at: e,
            torque: tau[1],
        }],
    };
    let link1 = LinkBody {
        name: "link 1".into(),
        ends: [[0.0, 0.0], e],
        forces: vec![
            f("R1 (base on link 1)", [0.0, 0.0], r1, ForceKind::Reaction),
            f("m1 g", c1, w1, ForceKind::Weight),
            f(
                "-R2 (link 2 on link 1)",
                e,
                [-r2[0], -r2[1]],
                ForceKind::Reaction,
            ),
        ],
        torques: vec![
            AppliedTorque {
                name: "τ1".into(),
                at: [0.0, 0.0],
                torque: tau[0],
            },
            AppliedTorque {
                name: "-τ2".into(),
                at: e,
                torque: -tau[1],
            },
        ],
    };
    Ok([link1, link2])
}

/// Line spacing of the value list (px): the tick font's box is 1.22 of its size.
const LIST_LINE: f64 = 15.0;
/// Longest force arrow (px); the shortest is [`ARROW_MIN`].
const ARROW_MAX: f64 = 120.0;
/// Shortest force arrow (px), for a force near zero.
const ARROW_MIN: f64 = 24.0;

/// One free-body panel's geometry: where the link is drawn (its scale and centre) and where
/// labels may go.
struct Panel {
    /// Left edge (px) and width (px) of the panel.
    x0: f64,
    w: f64,
    /// Pixels per metre, the link's midpoint (m) and its height on the canvas (px).
    scale: f64,
    mid: Vec2,
    cy: f64,
    /// Top of the value list (px).
    list_top: f64,
    /// Labels stay in this box, between the header and the value list.
    region: Rect,
    /// The largest force on either link (N): it gets the longest arrow.
    fmax: f64,
}

impl Panel {
    /// The panel at `x0` of width `w` and height `h` for `body`: the value list sits at the
    /// bottom; the link and its arrows fill the rest, with room for the longest arrow on
    /// every side.
    fn new(body: &LinkBody, x0: f64, w: f64, h: f64, fmax: f64) -> Panel {
        let lines = (body.forces.len() + body.torques.len()) as f64;
        let list_top = h - 10.0 - LIST_LINE * lines;
        let (top, bottom) = (76.0, list_top - 8.0);
        let room = ARROW_MAX + 10.0;
        let (a, b) = (body.ends[0], body.ends[1]);
        let (dx, dy) = ((b[0] - a[0]).abs().max(1e-9), (b[1] - a[1]).abs().max(1e-9));
        let half_w = (0.5 * w - 10.0 - room).max(20.0);
        let half_h = (0.5 * (bottom - top) - room).max(20.0);
        Panel {
            x0,
            w,
            scale: (half_w / (0.5 * dx)).min(half_h / (0.5 * dy)),
            mid: [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])],
            cy: 0.5 * (top + bottom),
            list_top,
            region: Rect::new(x0 + 4.0, 70.0, x0 + w - 4.0, list_top - 2.0),
            fmax,
        }
    }

    /// A point of the link (m) on the canvas (px).
    fn px(&self, p: Vec2) -> [f64; 2] {
        [
            self.x0 + self.w / 2.0 + self.scale * (p[0] - self.mid[0]),
            self.cy - self.scale * (p[1] - self.mid[1]),
        ]
    }

    /// An arrow's length (px) for force `f`: from [`ARROW_MIN`] at zero to [`ARROW_MAX`] at
    /// `fmax`.
    fn arrow_len(&self, f: Vec2) -> f64 {
        ARROW_MIN + (ARROW_MAX - ARROW_MIN) * (f[0].hypot(f[1]) / self.fmax.max(1e-300)).min(1.0)
    }
}

#[allow(clippy::too_many_arguments)]
fn draw_body(
    c: &mut dyn Canvas,
    lay: &mut Layout,
    body: &LinkBody,
    x0: f64,
    w: f64,
    h: f64,
    fmax: f64,
    color: crate::canvas::Color,
) {
    let panel = Panel::new(body, x0, w, h, fmax);
    draw_link(c, lay, body, &panel, color);
    let mut label_y = panel.list_top + 12.0;
    for f in &body.forces {
        draw_force(c, lay, f, &panel, label_y);
        label_y += LIST_LINE;
    }
    for t in &body.torques {
        draw_torque(c, lay, t, &panel, label_y);
        label_y += LIST_LINE;
    }
}

/// The panel's header, the link as a thick bar and its two joints.
fn draw_link(
    c: &mut dyn Canvas,
    lay: &mut Layout,
    body: &LinkBody,
    panel: &Panel,
    color: crate::canvas::Color,
) {
    let (a, b) = (body.ends[0], body.ends[1]);
    lay.fixed(
        [panel.x0 + 16.0, 64.0],
        &format!("Free body: {}", body.name),
        theme::LABEL,
        theme::INK,
        Anchor::Start,
    );
    c.line(panel.px(a), panel.px(b), Stroke::solid(color, 10.0));
    lay.avoid_segment(panel.px(a), panel.px(b), 10.0);
    for p in [a, b] {
        c.circle(
            panel.px(p),
            6.0,
            Some(theme::BACKGROUND),
            Some(Stroke::solid(theme::INK, 2.0)),
        );
        lay.avoid_disc(panel.px(p), 7.0);
    }
}

/// One force: its arrow (none for a force near zero) with name and magnitude beyond the
/// head, and its line `NAME = (fx, fy) N` in the value list at `label_y`.
fn draw_force(c: &mut dyn Canvas, lay: &mut Layout, f: &AppliedForce, panel: &Panel, label_y: f64) {
    let mag = f.force[0].hypot(f.force[1]);
    let col = match f.kind {
        ForceKind::Weight => theme::WEIGHT,
        ForceKind::Reaction => theme::INK,
        ForceKind::Contact => theme::FORCE,
    };
    let p = panel.px(f.at);
    if mag > 1e-12 {
        let l = panel.arrow_len(f.force);
        let d = [f.force[0] / mag, -f.force[1] / mag];
        let tip = [p[0] + l * d[0], p[1] + l * d[1]];
        c.arrow(p, tip, Stroke::solid(col, 2.5), 12.0);
        lay.avoid_arrow(p, tip, 2.5, 12.0);
        // Name and magnitude beyond the arrowhead, wherever there is room.
        let short = format!("{} {:.1} N", f.name.split(' ').next().unwrap_or(""), mag);
        lay.label_in(tip, &short, theme::TICK, col, 4.0, panel.region);
    }
    lay.fixed(
        [panel.x0 + 16.0, label_y],
        &format!(
            "{} = ({}, {}) N",
            f.name,
            fixed(f.force[0], 3),
            fixed(f.force[1], 3)
        ),
        theme::TICK,
        col,
        Anchor::Start,
    );
}

/// One torque: a 270° arc with an arrowhead (counter-clockwise on paper for a positive,
/// CCW, torque), labelled, and its line in the value list at `label_y`.
fn draw_torque(
    c: &mut dyn Canvas,
    lay: &mut Layout,
    t: &AppliedTorque,
    panel: &Panel,
    label_y: f64,
) {
    let p = panel.px(t.at);
    let r = 24.0;
    let n = 28;
    let sgn = if t.torque >= 0.0 { 1.0 } else { -1.0 };
    let pts: Vec<[f64; 2]> = (0..=n)
        .map(|i| {
            let a = -0.75 * std::f64::consts::PI
                + sgn * 1.5 * std::f64::consts::PI * i as f64 / n as f64;
            [p[0] + r * a.cos(), p[1] - r * a.sin()]
        })
        .collect();
    c.polyline(&pts, Stroke::solid(theme::TORQUE, 2.5));
    lay.avoid_polyline(&pts, 2.5);
    if let [.., before, last] = pts.as_slice() {
        let ext = [
            last[0] + 3.0 * (last[0] - before[0]),
            last[1] + 3.0 * (last[1] - before[1]),
        ];
        c.arrow(*before, ext, Stroke::solid(theme::TORQUE, 2.5), 10.0);
        lay.avoid_arrow(*before, ext, 2.5, 10.0);
    }
    lay.label_in(
        [p[0] - 0.7 * r, p[1] - 0.7 * r],
        &format!("{} {:.2} N·m", t.name, t.torque.abs()),
        theme::TICK,
        theme::TORQUE,
        6.0,
        panel.region,
    );
    let dir = if t.torque >= 0.0 { "CCW" } else { "CW" };
    lay.fixed(
        [panel.x0 + 16.0, label_y],
        &format!("{} = {} N·m ({dir})", t.name, fixed(t.torque, 3)),
        theme::TICK,
        theme::TORQUE,
        Anchor::Start,
    );
}

/// Both free-body diagrams side by side, with the values in the labels.
pub fn draw_fbd(c: &mut dyn Canvas, arm: &Arm, q: Vec2, force: Vec2, bodies: &[LinkBody; 2]) {
    fbd_labels(c, arm, q, force, bodies, AngleStyle::default());
}

/// [`draw_fbd`] with the pose printed in `style`, returning the boxes of every label drawn.
pub fn fbd_labels(
    c: &mut dyn Canvas,
    arm: &Arm,
    q: Vec2,
    force: Vec2,
    bodies: &[LinkBody; 2],
    style: AngleStyle,
) -> Vec<Placed> {
    let (w, h) = c.size();
    let mut lay = Layout::new(w, h);
    let fmax = bodies
        .iter()
        .flat_map(|b| b.forces.iter())
        .map(|f| f.force[0].hypot(f.force[1]))
        .fold(0.0, f64::max);
    let title = format!(
        "Free-body diagrams: {}, tip pushes F = ({}, {}) N",
        style.format(q, 3),
        fixed(force[0], 2),
        fixed(force[1], 2)
    );
    lay.fixed(
        [16.0, 28.0],
        &title,
        theme::TITLE,
        theme::INK,
        Anchor::Start,
    );
    let note = format!(
        "g = {} m/s² along -y; forces act on the link drawn; ΣF = 0 and ΣM = 0 on each",
        arm.gravity()
    );
    lay.fixed(
        [16.0, 46.0],
        &note,
        theme::TICK,
        theme::MUTED,
        Anchor::Start,
    );
    let pw = w / 2.0;
    for (i, b) in bodies.iter().enumerate() {
        draw_body(c, &mut lay, b, i as f64 * pw, pw, h, fmax, theme::LINKS[i]);
    }
    c.line([pw, 60.0], [pw, h - 10.0], Stroke::dashed(theme::GRID, 1.0));
    lay.avoid_segment([pw, 60.0], [pw, h - 10.0], 1.0);
    lay.finish(c)
}
