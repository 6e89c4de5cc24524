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

/// The heat map's layout: the distinct varied values, the metric's range and the plot area.
struct HeatGrid {
    /// Distinct first and second varied values, ascending.
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// The metric's smallest value and its span (1 when all are equal).
    lo: f64,
    span: f64,
    /// Plot area (px), with room for the axis labels and the colour bar.
    left: f64,
    top: f64,
    right: f64,
    bottom: f64,
    /// One cell's width and height (px).
    cw: f64,
    ch: f64,
}

impl HeatGrid {
    fn new(points: &[SweepPoint], w: f64, h: f64) -> HeatGrid {
        let xs = distinct(points.iter().map(|p| p.x).collect());
        let ys = distinct(points.iter().filter_map(|p| p.y).collect());
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.value), b.max(p.value))
            });
        let span = if hi > lo { hi - lo } else { 1.0 };
        let (left, top, right, bottom) = (90.0, 50.0, w - 130.0, h - 70.0);
        let (nx, ny) = (xs.len().max(1) as f64, ys.len().max(1) as f64);
        let (cw, ch) = ((right - left) / nx, (bottom - top) / ny);
        HeatGrid {
            xs,
            ys,
            lo,
            span,
            left,
            top,
            right,
            bottom,
            cw,
            ch,
        }
    }
}

fn heat_map(c: &mut dyn Canvas, keys: &[String], metric: &str, points: &[SweepPoint]) {
    let (w, h) = c.size();
    c.rect(0.0, 0.0, w, h, Some(theme::BACKGROUND), None);
    let g = HeatGrid::new(points, w, h);
    // Random points do not make a grid: then coloured dots at their values.
    if g.xs.len() * g.ys.len() > 2 * points.len() {
        heat_dots(c, &g, points);
    } else {
        heat_cells(c, &g, points);
    }
    c.rect(
        g.left,
        g.top,
        g.right - g.left,
        g.bottom - g.top,
        None,
        Some(Stroke::solid(theme::INK, 1.0)),
    );
    heat_axes(c, &g, keys);
    c.text(
        [w / 2.0, 24.0],
        &format!("{metric} across the sweep"),
        16.0,
        theme::INK,
        Anchor::Middle,
    );
    colour_bar(c, &g);
}

/// Random points: a dot in the metric's colour at each point's values.
fn heat_dots(c: &mut dyn Canvas, g: &HeatGrid, points: &[SweepPoint]) {
    let (x0, x1) = (g.xs[0], g.xs[g.xs.len() - 1]);
    let (y0, y1) = (g.ys[0], g.ys[g.ys.len() - 1]);
    let sx = |x: f64| g.left + 10.0 + (x - x0) / (x1 - x0).max(1e-300) * (g.right - g.left - 20.0);
    let sy =
        |y: f64| g.bottom - 10.0 - (y - y0) / (y1 - y0).max(1e-300) * (g.bottom - g.top - 20.0);
    for p in points {
        let color = colormap((p.value - g.lo) / g.span);
        let y = p.y.unwrap_or(y0);
        c.circle([sx(p.x), sy(y)], 5.0, Some(color), None);
    }
}

/// A grid: one cell per point in the metric's colour, row 0 at the bottom.
fn heat_cells(c: &mut dyn Canvas, g: &HeatGrid, points: &[SweepPoint]) {
    for p in points {
        let (Some(i), Some(j)) = (
            g.xs.iter().position(|x| *x == p.x),
            p.y.and_then(|y| g.ys.iter().position(|v| *v == y)),
        ) else {
            continue;
        };
        let color = colormap((p.value - g.lo) / g.span);
        let y0 = g.bottom - (j as f64 + 1.0) * g.ch;
        c.rect(g.left + i as f64 * g.cw, y0, g.cw, g.ch, Some(color), None);
    }
}

/// Tick labels (at most about 8 per axis) and the two keys' names.
fn heat_axes(c: &mut dyn Canvas, g: &HeatGrid, keys: &[String]) {
    let size = 13.0;
    let every = |n: usize| n.div_ceil(8).max(1);
    for (i, x) in g.xs.iter().enumerate().step_by(every(g.xs.len())) {
        let px = g.left + (i as f64 + 0.5) * g.cw;
        c.text(
            [px, g.bottom + 18.0],
            &short(*x),
            size,
            theme::INK,
            Anchor::Middle,
        );
    }
    for (j, y) in g.ys.iter().enumerate().step_by(every(g.ys.len())) {
        let py = g.bottom - (j as f64 + 0.5) * g.ch + 4.0;
        c.text(
            [g.left - 8.0, py],
            &short(*y),
            size,
            theme::INK,
            Anchor::End,
        );
    }
    c.text(
        [(g.left + g.right) / 2.0, g.bottom + 44.0],
        &keys[0],
        14.0,
        theme::INK,
        Anchor::Middle,
    );
    c.text(
        [g.left, g.top - 10.0],
        &keys[1],
        14.0,
        theme::INK,
        Anchor::Start,
    );
}

/// The colour bar right of the plot, with the metric's scale.
fn colour_bar(c: &mut dyn Canvas, g: &HeatGrid) {
    let (lo, span, top, bottom) = (g.lo, g.span, g.top, g.bottom);
    let (bx, bw) = (g.right + 30.0, 18.0);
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
