//! The picture of a sweep: one metric against the varied values, a line chart for one varied
//! key and a heat map for two (the first two, when more are varied; coloured dots when the
//! points are random rather than a grid).

use crate::arm_view::colormap;
use crate::canvas::{Anchor, Canvas, Stroke};
use crate::plot::{draw_chart, nice_ticks, Chart, Series};
use crate::theme;

/// One finished point: its varied values (the first one or two are drawn) and the metric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// The first varied value.
    pub x: f64,
    /// The second varied value (for two or more keys).
    pub y: Option<f64>,
    /// The metric's value.
    pub value: f64,
}

/// Draw the sweep: `keys` are the varied keys' names, `metric` the quantity with its unit.
/// Points with a non-finite value are left out (blank cells in a heat map).
pub fn draw_sweep(c: &mut dyn Canvas, keys: &[String], metric: &str, points: &[SweepPoint]) {
    let finite: Vec<SweepPoint> = points
        .iter()
        .copied()
        .filter(|p| p.x.is_finite() && p.value.is_finite() && p.y.is_none_or(f64::is_finite))
        .collect();
    let two = keys.len() >= 2 && finite.iter().all(|p| p.y.is_some());
    if !two {
        let mut pts: Vec<[f64; 2]> = finite.iter().map(|p| [p.x, p.value]).collect();
        pts.sort_by(|a, b| a[0].total_cmp(&b[0]));
        let chart = Chart {
            title: format!("{metric} across the sweep"),
            x_label: keys.first().cloned().unwrap_or_default(),
            y_label: metric.to_string(),
            series: vec![Series {
                name: metric.to_string(),
                points: pts,
                color: theme::PALETTE[0],
                dashed: false,
            }],
            overlays: vec![],
            equal_aspect: false,
        };
        draw_chart(c, &chart);
        return;
    }
    heat_map(c, keys, metric, &finite);
}

fn distinct(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

fn heat_map(c: &mut dyn Canvas, keys: &[String], metric: &str, points: &[SweepPoint]) {
    let (w, h) = c.size();
    c.rect(0.0, 0.0, w, h, Some(theme::BACKGROUND), None);
    let xs = distinct(points.iter().map(|p| p.x).collect());
    let ys = distinct(points.iter().filter_map(|p| p.y).collect());
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.value), b.max(p.value))
        });
    let span = if hi > lo { hi - lo } else { 1.0 };
    // Plot area, with room for the axis labels and the colour bar.
    let (left, top, right, bottom) = (90.0, 50.0, w - 130.0, h - 70.0);
    let (nx, ny) = (xs.len().max(1) as f64, ys.len().max(1) as f64);
    let (cw, ch) = ((right - left) / nx, (bottom - top) / ny);
    // Random points do not make a grid: then coloured dots at their values.
    let scatter = xs.len() * ys.len() > 2 * points.len();
    let (x0, x1) = (xs[0], xs[xs.len() - 1]);
    let (y0, y1) = (ys[0], ys[ys.len() - 1]);
    let sx = |x: f64| left + 10.0 + (x - x0) / (x1 - x0).max(1e-300) * (right - left - 20.0);
    let sy = |y: f64| bottom - 10.0 - (y - y0) / (y1 - y0).max(1e-300) * (bottom - top - 20.0);
    for p in points.iter().filter(|_| scatter) {
        let color = colormap((p.value - lo) / span);
        let y = p.y.unwrap_or(y0);
        c.circle([sx(p.x), sy(y)], 5.0, Some(color), None);
    }
    for p in points.iter().filter(|_| !scatter) {
        let (Some(i), Some(j)) = (
            xs.iter().position(|x| *x == p.x),
            p.y.and_then(|y| ys.iter().position(|v| *v == y)),
        ) else {
            continue;
        };
        let color = colormap((p.value - lo) / span);
        // Row 0 at the bottom.
        let y0 = bottom - (j as f64 + 1.0) * ch;
        c.rect(left + i as f64 * cw, y0, cw, ch, Some(color), None);
    }
    c.rect(
        left,
        top,
        right - left,
        bottom - top,
        None,
        Some(Stroke::solid(theme::INK, 1.0)),
    );
    let size = 13.0;
    let label = short;
    // Tick labels: at most about 8 per axis.
    let every = |n: usize| n.div_ceil(8).max(1);
    for (i, x) in xs.iter().enumerate().step_by(every(xs.len())) {
        let px = left + (i as f64 + 0.5) * cw;
        c.text(
            [px, bottom + 18.0],
            &label(*x),
            size,
            theme::INK,
            Anchor::Middle,
        );
    }
    for (j, y) in ys.iter().enumerate().step_by(every(ys.len())) {
        let py = bottom - (j as f64 + 0.5) * ch + 4.0;
        c.text([left - 8.0, py], &label(*y), size, theme::INK, Anchor::End);
    }
    c.text(
        [(left + right) / 2.0, bottom + 44.0],
        &keys[0],
        14.0,
        theme::INK,
        Anchor::Middle,
    );
    c.text(
        [left, top - 10.0],
        &keys[1],
        14.0,
        theme::INK,
        Anchor::Start,
    );
    c.text(
        [w / 2.0, 24.0],
        &format!("{metric} across the sweep"),
        16.0,
        theme::INK,
        Anchor::Middle,
    );
    // The colour bar with its scale.
    let (bx, bw) = (right + 30.0, 18.0);
    let steps = 64;
    let bh = (bottom - top) / steps as f64;
    for k in 0..steps {
        let f = (k as f64 + 0.5) / steps as f64;
        c.rect(
            bx,
            bottom - (k as f64 + 1.0) * bh,
            bw,
            bh + 0.5,
            Some(colormap(f)),
            None,
        );
    }
    let (ticks, step) = nice_ticks(lo, lo + span, 5);
    for t in ticks.iter().filter(|t| **t >= lo && **t <= lo + span) {
        let py = bottom - (t - lo) / span * (bottom - top);
        c.text(
            [bx + bw + 6.0, py + 4.0],
            &crate::plot::tick_label(*t, step),
            12.0,
            theme::INK,
            Anchor::Start,
        );
    }
}

/// A value for an axis label: at most 4 significant digits, an exponent for very large or
/// small magnitudes.
fn short(v: f64) -> String {
    let a = v.abs();
    let s = if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    };
    match s.split_once('e') {
        Some((m, e)) if m.contains('.') => {
            format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
        }
        Some(_) => s,
        None if s.contains('.') => s.trim_end_matches('0').trim_end_matches('.').to_string(),
        None => s,
    }
}
