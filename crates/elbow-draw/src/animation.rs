//! Animated GIF of a run: the arm, its trail, the wall and the contact force, at a steady
//! 25 frames per second; long runs play faster than real time, by a power of two shown on
//! the frame ("×8").

use crate::arm_view::{avoid_arm, draw_arm, draw_stage, scale_bar, View};
use crate::canvas::{Anchor, Canvas, Raster, Stroke};
use crate::labels::{Layout, Placed, Rect};
use crate::theme;
use crate::RunExtras;
use elbow::{Arm, Sample, Wall};

/// Frames per second of the GIF, always: each frame shows for `100 / FPS` = 4 hundredths
/// of a second (GIF delays count hundredths).
pub const FPS: f64 = 25.0;
/// At most this many frames: longer runs are compressed in time (see [`time_lapse`]).
pub const MAX_FRAMES: usize = 250;

/// How much faster than real time a run of `duration` s plays: the smallest power of two
/// (1, 2, 4, 8, ...) that fits it into [`MAX_FRAMES`] frames at [`FPS`]. The frame says
/// "×8" when it is not 1.
pub fn time_lapse(duration: f64) -> f64 {
    let mut speed = 1.0f64;
    if !duration.is_finite() {
        return speed;
    }
    while (duration / speed * FPS).ceil() + 1.0 > MAX_FRAMES as f64 && speed < 1e12 {
        speed *= 2.0;
    }
    speed
}

/// The simulated time of every frame: from the first sample, `speed / FPS` s apart, the last
/// frame on the last sample.
pub fn frame_times(samples: &[Sample]) -> Vec<f64> {
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return vec![];
    };
    let duration = (last.t - first.t).max(0.0);
    let dt = time_lapse(duration) / FPS;
    let n = (duration / dt - 1e-9).ceil().max(0.0) as usize;
    let mut t: Vec<f64> = (0..n).map(|f| first.t + f as f64 * dt).collect();
    t.push(last.t);
    t
}

/// Indices of the samples at or just before each frame's time (see [`frame_times`]), and
/// the delay per frame in 1/100 s (always `100 / FPS`). Frames between two samples are
/// drawn interpolated, so a sample may be listed more than once.
pub fn frame_plan(samples: &[Sample]) -> (Vec<usize>, u16) {
    let idx = frame_times(samples)
        .iter()
        .map(|t| samples.partition_point(|s| s.t <= *t).saturating_sub(1))
        .collect();
    (idx, (100.0 / FPS).round() as u16)
}

/// The run at time `t` (s): linear interpolation between the samples around it (clamped to
/// the run), so that frames come at a steady rate whatever the recording interval.
pub fn sample_at(samples: &[Sample], t: f64) -> Sample {
    let k = samples.partition_point(|s| s.t <= t);
    if k == 0 {
        return samples.first().cloned().unwrap_or_default();
    }
    if k >= samples.len() {
        return samples.last().cloned().unwrap_or_default();
    }
    let (a, b) = (&samples[k - 1], &samples[k]);
    let f = ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
    let mix = |x: f64, y: f64| x + f * (y - x);
    let mix2 = |x: [f64; 2], y: [f64; 2]| [mix(x[0], y[0]), mix(x[1], y[1])];
    Sample {
        t,
        state: elbow::State::new(mix2(a.state.q, b.state.q), mix2(a.state.qd, b.state.qd)),
        tau: mix2(a.tau, b.tau),
        tip: mix2(a.tip, b.tip),
        tip_velocity: mix2(a.tip_velocity, b.tip_velocity),
        contact_force: mix2(a.contact_force, b.contact_force),
        energy: mix(a.energy, b.energy),
        work: elbow::Work {
            actuator: mix(a.work.actuator, b.work.actuator),
            external: mix(a.work.external, b.work.external),
            friction: mix(a.work.friction, b.work.friction),
        },
        controller_energy: a
            .controller_energy
            .zip(b.controller_energy)
            .map(|(x, y)| mix(x, y)),
        reference_q: a.reference_q.zip(b.reference_q).map(|(x, y)| mix2(x, y)),
        reference_tip: a
            .reference_tip
            .zip(b.reference_tip)
            .map(|(x, y)| mix2(x, y)),
    }
}

/// Draw one frame: sample `i`, with the tip's trail over the last second.
pub fn draw_frame(
    c: &mut dyn Canvas,
    arm: &Arm,
    wall: Option<&Wall>,
    samples: &[Sample],
    i: usize,
    fmax: f64,
) {
    let t = samples.get(i).map_or(0.0, |s| s.t);
    frame_labels(c, arm, wall, samples, t, fmax, 1.0, &RunExtras::default());
}

/// Draw the frame at time `t` (s, interpolated between samples) of a run played `speed`
/// times faster than real time, and return the boxes of its labels. The frame shows the arm,
/// the tip's trail over the last second, the wall, the wall's push on the tip (`−F`, as an
/// arrow labelled so), the time, the speed when it is not 1 and a scale bar in metres; and
/// from `extras` the desired tip path (dashed) and the set point `x0`.
#[allow(clippy::too_many_arguments)]
pub fn frame_labels(
    c: &mut dyn Canvas,
    arm: &Arm,
    wall: Option<&Wall>,
    samples: &[Sample],
    t: f64,
    fmax: f64,
    speed: f64,
    extras: &RunExtras,
) -> Vec<Placed> {
    let (w, h) = c.size();
    let mut lay = Layout::new(w, h);
    let v = View::fit(w, h, arm.reach() * 1.1, 12.0);
    draw_stage(c, &mut lay, &v, arm, wall);
    draw_references(c, &mut lay, &v, samples, extras);
    let s = sample_at(samples, t);
    draw_trail(c, &v, samples, t, &s);
    draw_arm(c, &v, arm, s.state.q, 255);
    avoid_arm(&mut lay, &v, arm, s.state.q);
    let f = s.contact_force;
    let mag = f[0].hypot(f[1]);
    if mag > 1e-9 && fmax > 0.0 {
        draw_wall_push(c, &mut lay, &v, arm, &s, mag / fmax);
    }
    frame_readouts(&mut lay, s.t, speed, mag, w, h);
    scale_bar(c, &mut lay, &v, [12.0, h - 10.0], arm.reach());
    lay.finish(c)
}

/// From `extras`: the desired tip path (dashed, at most about 600 points) and the set point
/// `x0` (a cross).
fn draw_references(
    c: &mut dyn Canvas,
    lay: &mut Layout,
    v: &View,
    samples: &[Sample],
    extras: &RunExtras,
) {
    if let Some(r) = extras.reference_tip.filter(|r| r.len() == samples.len()) {
        let step = (r.len() / 600).max(1);
        let pts: Vec<[f64; 2]> = r.iter().step_by(step).map(|p| v.px(*p)).collect();
        c.polyline(&pts, Stroke::dashed(theme::MUTED, 1.5));
    }
    if let Some(x0) = extras.x0 {
        let p = v.px(x0);
        let st = Stroke::solid(theme::MUTED, 2.0);
        c.line([p[0] - 6.0, p[1] - 6.0], [p[0] + 6.0, p[1] + 6.0], st);
        c.line([p[0] - 6.0, p[1] + 6.0], [p[0] + 6.0, p[1] - 6.0], st);
        lay.avoid_disc(p, 7.0);
        lay.label(p, "x0", theme::TICK, theme::MUTED, 4.0);
    }
}

/// The tip's trail over the second before `t` (at most about 200 recorded points), ending
/// at the interpolated sample `s`.
fn draw_trail(c: &mut dyn Canvas, v: &View, samples: &[Sample], t: f64, s: &Sample) {
    let end = samples.partition_point(|x| x.t <= t);
    let start = samples[..end].partition_point(|x| x.t < t - 1.0);
    let mut trail: Vec<[f64; 2]> = samples[start..end]
        .iter()
        .step_by(((end - start) / 200).max(1))
        .map(|x| v.px(x.tip))
        .collect();
    trail.push(v.px(s.tip));
    c.polyline(&trail, Stroke::solid(theme::PALETTE[4], 2.0));
}

/// The wall's push on the tip, `−F`, drawn from the tip; `relative` is `|F| / fmax` (the
/// arrow stops growing at 1.5).
fn draw_wall_push(
    c: &mut dyn Canvas,
    lay: &mut Layout,
    v: &View,
    arm: &Arm,
    s: &Sample,
    relative: f64,
) {
    let f = s.contact_force;
    let mag = f[0].hypot(f[1]);
    let l = 0.35 * arm.reach() * relative.min(1.5);
    let p = s.tip;
    let (a, b) = (
        v.px(p),
        v.px([p[0] - l * f[0] / mag, p[1] - l * f[1] / mag]),
    );
    c.arrow(a, b, Stroke::solid(theme::FORCE, 3.0), 12.0);
    lay.avoid_arrow(a, b, 3.0, 12.0);
    lay.label(b, "wall on tip", theme::TICK, theme::FORCE, 4.0);
}

/// The time, the speed when it is not 1, and in contact the force's magnitude `mag` (N).
fn frame_readouts(lay: &mut Layout, t: f64, speed: f64, mag: f64, w: f64, h: f64) {
    lay.fixed(
        [10.0, 22.0],
        &format!("t = {:.2} s", t),
        theme::LABEL,
        theme::INK,
        Anchor::Start,
    );
    if speed != 1.0 {
        lay.fixed(
            [10.0, 42.0],
            &format!("×{speed}"),
            theme::LABEL,
            theme::MUTED,
            Anchor::Start,
        );
    }
    if mag > 1e-9 {
        // The readout goes top right, or wherever along the top the wall leaves room.
        lay.text_in(
            [w - 10.0, 4.0],
            &format!("wall on tip |F| = {:.2} N", mag),
            theme::LABEL,
            theme::FORCE,
            Rect::new(4.0, 4.0, w - 4.0, 0.25 * h),
        );
    }
}

/// The force drawn at full arrow length: the 95th percentile of the non-zero contact forces,
/// so that one impact spike does not shrink every other arrow to nothing.
pub fn force_scale(samples: &[Sample]) -> f64 {
    let mut m: Vec<f64> = samples
        .iter()
        .map(|s| s.contact_force[0].hypot(s.contact_force[1]))
        .filter(|f| *f > 1e-9)
        .collect();
    if m.is_empty() {
        return 0.0;
    }
    m.sort_by(f64::total_cmp);
    m[(m.len() - 1) * 95 / 100]
}

/// A fixed 256-colour palette: the 6×6×6 colour cube and 40 greys.
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(768);
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.extend_from_slice(&[r * 51, g * 51, b * 51]);
            }
        }
    }
    for i in 0..40u32 {
        let v = (i * 255 / 39) as u8;
        p.extend_from_slice(&[v, v, v]);
    }
    p
}

fn index_of(r: u8, g: u8, b: u8) -> u8 {
    let (mx, mn) = (r.max(g).max(b), r.min(g).min(b));
    if mx - mn < 12 {
        // Near-grey: the finer grey ramp keeps anti-aliased edges smooth.
        let v = (r as u32 + g as u32 + b as u32) / 3;
        return 216 + ((v * 39 + 127) / 255) as u8;
    }
    let q = |c: u8| ((c as u32 + 25) / 51) as u8;
    q(r) * 36 + q(g) * 6 + q(b)
}

/// Encode the run as an animated GIF of `size × size` pixels.
pub fn gif(
    arm: &Arm,
    wall: Option<&Wall>,
    samples: &[Sample],
    size: u16,
) -> Result<Vec<u8>, String> {
    gif_with(arm, wall, samples, size, &RunExtras::default())
}

/// [`gif`] with the desired tip path and the set point drawn (see [`RunExtras`]).
pub fn gif_with(
    arm: &Arm,
    wall: Option<&Wall>,
    samples: &[Sample],
    size: u16,
    extras: &RunExtras,
) -> Result<Vec<u8>, String> {
    let times = frame_times(samples);
    let delay = (100.0 / FPS).round() as u16;
    let speed = match (samples.first(), samples.last()) {
        (Some(a), Some(b)) => time_lapse(b.t - a.t),
        _ => 1.0,
    };
    let fmax = force_scale(samples);
    let mut out = Vec::new();
    {
        let mut enc =
            gif::Encoder::new(&mut out, size, size, &palette()).map_err(|e| e.to_string())?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        let mut indices = vec![0u8; size as usize * size as usize];
        for &t in &times {
            let mut r = Raster::new(size as u32, size as u32).ok_or("GIF frame too large")?;
            frame_labels(&mut r, arm, wall, samples, t, fmax, speed, extras);
            for (k, px) in r.rgba().chunks_exact(4).enumerate() {
                indices[k] = index_of(px[0], px[1], px[2]);
            }
            let mut frame = gif::Frame::from_indexed_pixels(size, size, indices.clone(), None);
            frame.delay = delay;
            enc.write_frame(&frame).map_err(|e| e.to_string())?;
        }
    }
    Ok(out)
}
