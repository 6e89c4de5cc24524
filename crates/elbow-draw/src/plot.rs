//! Line charts with axes, units, grid and legend.

use crate::canvas::{text_width, Anchor, Canvas, Color, Stroke};
use crate::theme;

/// One curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Data points `[x, y]`, in data units.
    pub points: Vec<[f64; 2]>,
    /// Colour.
    pub color: Color,
    /// Dashed (for commands and references).
    pub dashed: bool,
}

/// Something drawn in data coordinates besides the series.
#[derive(Debug, Clone, PartialEq)]
pub enum Overlay {
    /// An infinite line through `point` with direction `dir`, clipped to the plot, labelled.
    Line {
        /// A point on it.
        point: [f64; 2],
        /// Its direction.
        dir: [f64; 2],
        /// Label near it.
        label: String,
    },
    /// A labelled dot.
    Marker {
        /// Where.
        at: [f64; 2],
        /// Label.
        label: String,
        /// Colour.
        color: Color,
    },
}

/// A chart: title, axis labels with units, series, overlays.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Title.
    pub title: String,
    /// x-axis label with unit, e.g. `"t (s)"`.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Extra marks.
    pub overlays: Vec<Overlay>,
    /// Same scale on both axes (for paths in the plane).
    pub equal_aspect: bool,
}

/// "Nice" tick positions covering `[lo, hi]`: steps of 1, 2 or 5 × 10^k, about `n` of them.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> (Vec<f64>, f64) {
    let span = (hi - lo).abs().max(1e-300);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    let ticks = (start..=end).map(|i| i as f64 * step).collect();
    (ticks, step)
}

/// Tick label with as many decimals as the step needs.
pub fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil() as usize
    };
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_string()
    } else {
        s
    }
}

/// Reduce a long series to at most about `max` points, keeping each bucket's minimum and
/// maximum so that peaks survive.
pub fn decimate(points: &[[f64; 2]], max: usize) -> Vec<[f64; 2]> {
    if points.len() <= max || max < 4 {
        return points.to_vec();
    }
    let buckets = max / 2;
    let per = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(buckets * 2 + 1);
    for chunk in points.chunks(per) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p[1] < chunk[lo][1] {
                lo = i;
            }
            if p[1] > chunk[hi][1] {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    if let (Some(l), Some(o)) = (points.last(), out.last()) {
        if l != o {
            out.push(*l);
        }
    }
    out
}

fn bounds(chart: &Chart) -> ([f64; 2], [f64; 2]) {
    let mut x = [f64::INFINITY, f64::NEG_INFINITY];
    let mut y = [f64::INFINITY, f64::NEG_INFINITY];
    let mut take = |p: &[f64; 2]| {
        x = [x[0].min(p[0]), x[1].max(p[0])];
        y = [y[0].min(p[1]), y[1].max(p[1])];
    };
    for s in &chart.series {
        s.points.iter().for_each(&mut take);
    }
    for o in &chart.overlays {
        if let Overlay::Marker { at, .. } = o {
            take(at);
        }
    }
    let pad = |r: [f64; 2]| {
        if !r[0].is_finite() {
            return [0.0, 1.0];
        }
        let span = r[1] - r[0];
        if span <= 1e-12 * r[0].abs().max(r[1].abs()).max(1e-300) {
            let d = if r[0] == 0.0 { 1.0 } else { 0.1 * r[0].abs() };
            [r[0] - d, r[1] + d]
        } else {
            [r[0] - 0.04 * span, r[1] + 0.04 * span]
        }
    };
    (pad(x), pad(y))
}

/// Clip the segment `a + s (b − a)`, `s ∈ [s0, s1]`, to the box (Liang–Barsky).
fn clip(a: [f64; 2], d: [f64; 2], bx: [f64; 2], by: [f64; 2]) -> Option<([f64; 2], [f64; 2])> {
    let (mut s0, mut s1) = (-1e12f64, 1e12f64);
    for (p, q) in [
        (-d[0], a[0] - bx[0]),
        (d[0], bx[1] - a[0]),
        (-d[1], a[1] - by[0]),
        (d[1], by[1] - a[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                s0 = s0.max(r);
            } else {
                s1 = s1.min(r);
            }
        }
    }
    (s0 <= s1).then(|| {
        (
            [a[0] + s0 * d[0], a[1] + s0 * d[1]],
            [a[0] + s1 * d[0], a[1] + s1 * d[1]],
        )
    })
}

/// Draw `chart` over the whole canvas.
pub fn draw_chart(c: &mut dyn Canvas, chart: &Chart) {
    let (w, h) = c.size();
    let (left, right, top, bottom) = (78.0, 24.0, 58.0, 56.0);
    let (pw, ph) = (w - left - right, h - top - bottom);
    let (mut bx, mut by) = bounds(chart);
    if chart.equal_aspect {
        // Widen one range so that a metre is as long across as up.
        let (sx, sy) = ((bx[1] - bx[0]) / pw, (by[1] - by[0]) / ph);
        if sx > sy {
            let mid = 0.5 * (by[0] + by[1]);
            by = [mid - 0.5 * sx * ph, mid + 0.5 * sx * ph];
        } else {
            let mid = 0.5 * (bx[0] + bx[1]);
            bx = [mid - 0.5 * sy * pw, mid + 0.5 * sy * pw];
        }
    }
    let to_px = |p: [f64; 2]| {
        [
            left + (p[0] - bx[0]) / (bx[1] - bx[0]) * pw,
            top + (by[1] - p[1]) / (by[1] - by[0]) * ph,
        ]
    };
    c.text(
        [left, 30.0],
        &chart.title,
        theme::TITLE,
        theme::INK,
        Anchor::Start,
    );
    c.text(
        [left, top - 10.0],
        &chart.y_label,
        theme::LABEL,
        theme::MUTED,
        Anchor::Start,
    );
    c.text(
        [left + pw, h - 12.0],
        &chart.x_label,
        theme::LABEL,
        theme::MUTED,
        Anchor::End,
    );
    let (xt, xs) = nice_ticks(bx[0], bx[1], 8);
    let (yt, ys) = nice_ticks(by[0], by[1], 6);
    let grid = Stroke::solid(theme::GRID, 1.0);
    for x in &xt {
        let p = to_px([*x, by[0]]);
        c.line([p[0], top], [p[0], top + ph], grid);
        c.text(
            [p[0], top + ph + 18.0],
            &tick_label(*x, xs),
            theme::TICK,
            theme::INK,
            Anchor::Middle,
        );
    }
    for y in &yt {
        let p = to_px([bx[0], *y]);
        c.line([left, p[1]], [left + pw, p[1]], grid);
        c.text(
            [left - 8.0, p[1] + 4.0],
            &tick_label(*y, ys),
            theme::TICK,
            theme::INK,
            Anchor::End,
        );
    }
    c.rect(
        left,
        top,
        pw,
        ph,
        None,
        Some(Stroke::solid(theme::INK, 1.0)),
    );
    for o in &chart.overlays {
        match o {
            Overlay::Line { point, dir, label } => {
                if let Some((a, b)) = clip(*point, *dir, bx, by) {
                    let (pa, pb) = (to_px(a), to_px(b));
                    c.line(pa, pb, Stroke::solid(theme::WALL, 3.0));
                    let top = if pa[1] < pb[1] { pa } else { pb };
                    c.text(
                        [top[0] - 6.0, top[1] + 16.0],
                        label,
                        theme::TICK,
                        theme::WALL,
                        Anchor::End,
                    );
                }
            }
            Overlay::Marker { .. } => {}
        }
    }
    for s in &chart.series {
        let pts: Vec<[f64; 2]> = decimate(&s.points, 2000).into_iter().map(to_px).collect();
        let st = Stroke {
            color: s.color,
            width: theme::LINE,
            dashed: s.dashed,
        };
        c.polyline(&pts, st);
    }
    for o in &chart.overlays {
        if let Overlay::Marker { at, label, color } = o {
            let p = to_px(*at);
            c.circle(
                p,
                5.0,
                Some(*color),
                Some(Stroke::solid(theme::BACKGROUND, 1.5)),
            );
            c.text(
                [p[0] + 8.0, p[1] - 6.0],
                label,
                theme::TICK,
                *color,
                Anchor::Start,
            );
        }
    }
    // Legend: one row in the header, right-aligned, so it never hides data.
    let named: Vec<&Series> = chart.series.iter().filter(|s| !s.name.is_empty()).collect();
    let mut x = left + pw;
    for s in named.iter().rev() {
        let tw = text_width(&s.name, theme::TICK);
        x -= tw;
        c.text([x, 34.0], &s.name, theme::TICK, theme::INK, Anchor::Start);
        let st = Stroke {
            color: s.color,
            width: theme::LINE,
            dashed: s.dashed,
        };
        c.line([x - 26.0, 30.0], [x - 6.0, 30.0], st);
        x -= 40.0;
    }
}
