//! The strobe figure of a run: the arm drawn at evenly spaced instants over one picture, older
//! poses fainter, on top of the tip's whole path; passive joints drawn as in every picture of
//! the arm ([`draw_arm`]: a dashed ring with a cross). One look shows how a swing-up pumps
//! its way round and where it settles.

use crate::animation::sample_at;
use crate::arm_view::{avoid_arm, draw_arm, draw_stage, scale_bar, View};
use crate::canvas::{Anchor, Canvas, Stroke};
use crate::labels::{Layout, Placed};
use crate::theme;
use elbow::kinematics::forward_kinematics;
use elbow::{Arm, Sample, Wall};

/// Size of the strobe figure (px).
pub const SIZE: (u32, u32) = (640, 640);

/// How many poses the figure shows (fewer only when the run has fewer samples).
///
/// The poses are evenly spaced in time, the first at the run's start and the last at its
/// end: every `(t_end − t0) / (POSES − 1)` s, which is every `k = (F − 1) / (POSES − 1)` of
/// the animation's `F` frames. 30 sits in the middle of the 20–40 that stay readable: for the
/// 10 s acrobot swing-up it is one pose every 0.34 s, about an eighth of the hanging arm's
/// swing period (2.7 s, both links as one rigid pendulum), so consecutive poses neither pile
/// into one smear nor leave the swing's shape out.
pub const POSES: usize = 30;

/// Alpha of the oldest pose (the newest is opaque, the ones between evenly in between).
pub const OLDEST_ALPHA: u8 = 50;

/// The times (s) of the poses drawn: [`POSES`] instants evenly spaced from the first sample to
/// the last (drawn interpolated between samples, as the animation's frames are), or each
/// sample's own time when the run has fewer samples than that.
pub fn pose_times(samples: &[Sample]) -> Vec<f64> {
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return vec![];
    };
    if samples.len() <= POSES {
        return samples.iter().map(|s| s.t).collect();
    }
    let span = last.t - first.t;
    (0..POSES)
        .map(|i| {
            if i + 1 == POSES {
                last.t
            } else {
                first.t + span * i as f64 / (POSES - 1) as f64
            }
        })
        .collect()
}

/// Alpha of pose `i` of `n` (0 the oldest): from [`OLDEST_ALPHA`] up to 255 for the newest,
/// linearly.
pub fn pose_alpha(i: usize, n: usize) -> u8 {
    if n <= 1 {
        return 255;
    }
    let f = i.min(n - 1) as f64 / (n - 1) as f64;
    (OLDEST_ALPHA as f64 + f * (255.0 - OLDEST_ALPHA as f64)).round() as u8
}

/// Where the arm's plane lands on a `w × h` strobe figure: the reach (and a tenth more)
/// about the base, under the two lines of title.
pub fn view(arm: &Arm, w: f64, h: f64) -> View {
    let top = 56.0;
    let v = View::fit(w, h - top, arm.reach() * 1.1, 12.0);
    View {
        origin: [v.origin[0], v.origin[1] + top],
        ..v
    }
}

/// Draw the strobe figure of `samples` (at least one; see [`crate::check_samples`]) and
/// return the boxes of its labels: the reach circle, the wall if any, the base, the tip's path
/// over the whole run, the arm at each of [`pose_times`] with alpha [`pose_alpha`] (oldest
/// first, so newer poses lie on top), the first and last pose's times at their tips, a note on
/// passive joints when the arm has one, and a scale bar.
pub fn draw_strobe(
    c: &mut dyn Canvas,
    arm: &Arm,
    wall: Option<&Wall>,
    samples: &[Sample],
) -> Vec<Placed> {
    let (w, h) = c.size();
    let mut lay = Layout::new(w, h);
    let times = pose_times(samples);
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return lay.finish(c);
    };
    let v = view(arm, w, h);
    draw_stage(c, &mut lay, &v, arm, wall);
    // The tip's path, thinned to a few thousand points (enough at this size).
    let step = (samples.len() / 3000).max(1);
    let mut path: Vec<[f64; 2]> = samples.iter().step_by(step).map(|s| v.px(s.tip)).collect();
    path.push(v.px(last.tip));
    c.polyline(&path, Stroke::solid(theme::PALETTE[4], 1.5));
    let coarse: Vec<[f64; 2]> = path
        .iter()
        .step_by((path.len() / 300).max(1))
        .copied()
        .collect();
    lay.avoid_polyline(&coarse, 1.5);
    let n = times.len();
    let mut tips = Vec::with_capacity(n);
    for (i, &t) in times.iter().enumerate() {
        let s = sample_at(samples, t);
        draw_arm(c, &v, arm, s.state.q, pose_alpha(i, n));
        avoid_arm(&mut lay, &v, arm, s.state.q);
        tips.push(forward_kinematics(arm, s.state.q).tip);
    }
    // The first and the last pose's times at their tips.
    if let (Some(a), Some(b)) = (tips.first(), tips.last()) {
        for (tip, t, color) in [(a, first.t, theme::MUTED), (b, last.t, theme::INK)] {
            let text = format!("t = {} s", crate::fixed(t, 2));
            lay.label(v.px(*tip), &text, theme::TICK, color, 6.0);
        }
    }
    let every = if n > 1 {
        (last.t - first.t) / (n - 1) as f64
    } else {
        0.0
    };
    lay.fixed(
        [12.0, 24.0],
        &format!(
            "Strobe: the arm every {} s ({n} poses), older poses fainter",
            crate::fixed(every, 3)
        ),
        theme::TITLE,
        theme::INK,
        Anchor::Start,
    );
    let act = arm.actuated();
    let passive: Vec<String> = (0..2)
        .filter(|j| !act[*j])
        .map(|j| format!("joint {}", j + 1))
        .collect();
    let mut note = "tip path in orange".to_string();
    if !passive.is_empty() {
        note.push_str(&format!(
            "; dashed ring with a cross: passive {} (no motor)",
            passive.join(", ")
        ));
    }
    lay.fixed(
        [12.0, 44.0],
        &note,
        theme::TICK,
        theme::MUTED,
        Anchor::Start,
    );
    scale_bar(c, &mut lay, &v, [12.0, h - 10.0], arm.reach());
    lay.finish(c)
}
