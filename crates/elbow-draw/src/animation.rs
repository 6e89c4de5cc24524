//! Animated GIF of a run: the arm, its trail, the wall and the contact force.

use crate::arm_view::{draw_arm, draw_base, draw_wall, View};
use crate::canvas::{Anchor, Canvas, Raster, Stroke};
use crate::theme;
use elbow::{Arm, Sample, Wall};

/// Frames per second of the GIF (before any time-lapse).
pub const FPS: f64 = 25.0;
/// At most this many frames: longer runs play faster than real time.
pub const MAX_FRAMES: usize = 250;

/// Indices of the samples shown as frames: one per `1/FPS` s of simulated time, thinned to
/// at most [`MAX_FRAMES`]; and the playback delay per frame in 1/100 s.
pub fn frame_plan(samples: &[Sample]) -> (Vec<usize>, u16) {
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return (vec![], 4);
    };
    let duration = (last.t - first.t).max(0.0);
    let wanted = ((duration * FPS).ceil() as usize + 1).clamp(2, MAX_FRAMES);
    let mut idx = Vec::with_capacity(wanted);
    let mut k = 0;
    for f in 0..wanted {
        let t = first.t + duration * f as f64 / (wanted - 1) as f64;
        while k + 1 < samples.len() && samples[k + 1].t <= t {
            k += 1;
        }
        idx.push(k);
    }
    idx.dedup();
    let real_delay = if idx.len() > 1 {
        100.0 * duration / (idx.len() - 1) as f64
    } else {
        4.0
    };
    (idx, real_delay.round().clamp(2.0, 100.0) as u16)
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
    let (w, h) = c.size();
    let v = View::fit(w, h, arm.reach() * 1.1, 12.0);
    c.circle(
        v.px([0.0, 0.0]),
        arm.reach() * v.scale,
        None,
        Some(Stroke::dashed(theme::GRID, 1.0)),
    );
    if let Some(wl) = wall {
        draw_wall(c, &v, wl, arm.reach() * 1.2);
    }
    draw_base(c, &v);
    let s = &samples[i];
    let start = samples[..=i].partition_point(|x| x.t < s.t - 1.0);
    let trail: Vec<[f64; 2]> = samples[start..=i]
        .iter()
        .step_by(((i - start) / 200).max(1))
        .map(|x| v.px(x.tip))
        .collect();
    c.polyline(&trail, Stroke::solid(theme::PALETTE[4], 2.0));
    draw_arm(c, &v, arm, s.state.q, 255);
    let f = s.contact_force;
    let mag = f[0].hypot(f[1]);
    if mag > 1e-9 && fmax > 0.0 {
        // The wall's push on the tip, −F, drawn from the tip.
        let l = 0.35 * arm.reach() * (mag / fmax).min(1.5);
        let p = s.tip;
        c.arrow(
            v.px(p),
            v.px([p[0] - l * f[0] / mag, p[1] - l * f[1] / mag]),
            Stroke::solid(theme::FORCE, 3.0),
            12.0,
        );
    }
    c.text(
        [10.0, 22.0],
        &format!("t = {:.2} s", s.t),
        theme::LABEL,
        theme::INK,
        Anchor::Start,
    );
    if mag > 1e-9 {
        c.text(
            [w - 10.0, 22.0],
            &format!("|F| = {:.2} N", mag),
            theme::LABEL,
            theme::FORCE,
            Anchor::End,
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
    let (frames, delay) = frame_plan(samples);
    let fmax = force_scale(samples);
    let mut out = Vec::new();
    {
        let mut enc =
            gif::Encoder::new(&mut out, size, size, &palette()).map_err(|e| e.to_string())?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        let mut indices = vec![0u8; size as usize * size as usize];
        for &i in &frames {
            let mut r = Raster::new(size as u32, size as u32).ok_or("GIF frame too large")?;
            draw_frame(&mut r, arm, wall, samples, i, fmax);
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
