//! Line charts with axes, units, grid and legend.

use crate::canvas::{text_width, Anchor, Canvas, Color, Stroke};
use crate::labels::{text_box, Layout, Placed, Rect};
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
    /// A circle of `radius` about `center` (data units), dashed, labelled (e.g. the
    /// reachable annulus of the tip). Its whole extent is kept in view.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius.
        radius: f64,
        /// Label near its top.
        label: String,
    },
    /// The arm's base mount at `at`: a small hatched triangle, labelled "base".
    Base {
        /// Where (data units).
        at: [f64; 2],
    },
    /// A horizontal dashed line at `y` (data units) across the plot, labelled near its right
    /// end (e.g. a target value); kept in view.
    HLine {
        /// Its height (data units).
        y: f64,
        /// Label.
        label: String,
        /// Colour.
        color: Color,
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

/// The power of ten `k` to factor out of an axis's tick labels (shown as `× 10ᵏ` beside the
/// axis name), so that no label needs more than about 5 digits: 0 for ordinary ranges; for
/// steps below 10⁻³ or values of 10⁵ and more, a multiple of 3 (engineering notation).
pub fn axis_exponent(ticks: &[f64], step: f64) -> i32 {
    let big = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if step.is_nan() || step <= 0.0 || !step.is_finite() || (step >= 1e-3 && big < 1e5) {
        return 0;
    }
    let k = step.log10().floor() as i32;
    // Engineering exponents: small steps show as 0.2, 5, 50, ... of the unit; large values
    // by their leading digits.
    let e = if big >= 1e5 {
        big.log10().floor() as i32
    } else {
        k + 1
    };
    e.div_euclid(3) * 3
}

/// `k` in Unicode superscript digits, e.g. `-7` → `⁻⁷`.
pub fn superscript(k: i32) -> String {
    k.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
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
        match o {
            Overlay::Marker { at, .. } | Overlay::Base { at } => take(at),
            Overlay::Circle { center, radius, .. } => {
                take(&[center[0] - radius, center[1] - radius]);
                take(&[center[0] + radius, center[1] + radius]);
            }
            Overlay::HLine { .. } | Overlay::Line { .. } => {}
        }
    }
    for o in &chart.overlays {
        if let Overlay::HLine { y: v, .. } = o {
            y = [y[0].min(*v), y[1].max(*v)];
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

/// Where a chart's data land on a `w × h` canvas, exactly as [`chart_labels`] lays it out:
/// the plot area (px, y down) and the data ranges it spans, so that a test (or an overlay)
/// can find the pixel of a data point with [`PlotScale::px`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotScale {
    /// Left edge of the plot area (px).
    pub left: f64,
    /// Top edge of the plot area (px).
    pub top: f64,
    /// Width of the plot area (px).
    pub width: f64,
    /// Height of the plot area (px).
    pub height: f64,
    /// The x range shown, `[min, max]` (data units).
    pub x: [f64; 2],
    /// The y range shown, `[min, max]` (data units).
    pub y: [f64; 2],
    /// The power of ten factored out of the y tick labels.
    y_exp: i32,
    /// The legend's own row under the title (px), when it does not fit beside the title.
    legend_row: Option<f64>,
}

impl PlotScale {
    /// Data `[x, y]` → pixel `[px, py]`: `px = left + (x − x0)/(x1 − x0)·width`,
    /// `py = top + (y1 − y)/(y1 − y0)·height`.
    pub fn px(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.left + (p[0] - self.x[0]) / (self.x[1] - self.x[0]) * self.width,
            self.top + (self.y[1] - p[1]) / (self.y[1] - self.y[0]) * self.height,
        ]
    }
}

/// The [`PlotScale`] of `chart` drawn on a `w × h` canvas. The left margin grows with the
/// widest y tick label; the legend goes beside the title when there is room and on its own
/// row under it otherwise (the plot then starts lower); with `equal_aspect` one range is
/// widened so that a unit is as long across as up.
pub fn chart_scale(chart: &Chart, w: f64, h: f64) -> PlotScale {
    let (right, bottom) = (24.0, 56.0);
    let legend_w: f64 = chart
        .series
        .iter()
        .filter(|s| !s.name.is_empty())
        .map(|s| text_width(&s.name, theme::TICK) + 40.0)
        .sum();
    let (mut bx, mut by) = bounds(chart);
    // The y ticks depend only on the y range (before any equal-aspect widening, which is
    // applied below and may add ticks of the same step); their width sets the left margin.
    let probe = nice_ticks(by[0], by[1], 6);
    let y_exp = axis_exponent(&probe.0, probe.1);
    let y_unit = 10f64.powi(y_exp);
    let scaled: Vec<f64> = probe.0.iter().map(|v| v / y_unit).collect();
    let left = (tick_texts(&scaled, probe.1 / y_unit).0 + 18.0).max(58.0);
    let title_w = text_width(&chart.title, theme::TITLE);
    let legend_row = if left + title_w + 24.0 + legend_w <= w - right {
        None
    } else {
        Some(52.0)
    };
    let top = if legend_row.is_some() { 78.0 } else { 58.0 };
    let (pw, ph) = (w - left - right, h - top - bottom);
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
    PlotScale {
        left,
        top,
        width: pw,
        height: ph,
        x: bx,
        y: by,
        y_exp,
        legend_row,
    }
}

/// Draw `chart` over the whole canvas.
pub fn draw_chart(c: &mut dyn Canvas, chart: &Chart) {
    chart_labels(c, chart);
}

/// The longest tick label's width (px) and the labels, for ticks `ts` of step `step`.
fn tick_texts(ts: &[f64], step: f64) -> (f64, Vec<String>) {
    let labels: Vec<String> = ts.iter().map(|v| tick_label(*v, step)).collect();
    let w = labels
        .iter()
        .map(|l| text_width(l, theme::TICK))
        .fold(0.0, f64::max);
    (w, labels)
}

/// [`draw_chart`], returning the boxes of every label drawn (for checking the layout).
///
/// The left margin grows with the widest y tick label, so that no label is cut off; the
/// legend sits beside the title when there is room and on its own row under it otherwise.
/// Drawn back to front: titles, grid and ticks, frame, overlays, series, markers, legend.
pub fn chart_labels(c: &mut dyn Canvas, chart: &Chart) -> Vec<Placed> {
    let (w, h) = c.size();
    let mut lay = Layout::new(w, h);
    let sc = chart_scale(chart, w, h);
    chart_titles(&mut lay, chart, &sc, h);
    x_ticks(c, &mut lay, chart, &sc, w, h);
    y_ticks(c, &mut lay, &sc);
    c.rect(
        sc.left,
        sc.top,
        sc.width,
        sc.height,
        None,
        Some(Stroke::solid(theme::INK, 1.0)),
    );
    let label_region =
        Rect::new(sc.left, sc.top, sc.left + sc.width, sc.top + sc.height).inflate(-2.0);
    for o in &chart.overlays {
        overlay(c, &mut lay, o, &sc, label_region);
    }
    for s in &chart.series {
        series(c, &mut lay, s, &sc);
    }
    markers(c, &mut lay, chart, &sc, label_region);
    legend(c, &mut lay, chart, &sc);
    lay.finish(c)
}

/// The title, the y axis's label (with the power of ten factored out of its ticks) and the
/// x axis's label.
fn chart_titles(lay: &mut Layout, chart: &Chart, sc: &PlotScale, h: f64) {
    let y_label = if sc.y_exp == 0 {
        chart.y_label.clone()
    } else {
        format!(
            "{}, tick values × 10{}",
            chart.y_label,
            superscript(sc.y_exp)
        )
    };
    lay.fixed(
        [sc.left, 30.0],
        &chart.title,
        theme::TITLE,
        theme::INK,
        Anchor::Start,
    );
    lay.fixed(
        [sc.left, sc.top - 7.0],
        &y_label,
        theme::LABEL,
        theme::MUTED,
        Anchor::Start,
    );
    lay.fixed(
        [sc.left + sc.width, h - 12.0],
        &chart.x_label,
        theme::LABEL,
        theme::MUTED,
        Anchor::End,
    );
}

/// Vertical grid lines and the x tick labels: every one if they fit side by side, else
/// every second (third, ...), none over the x axis's label or off the canvas.
fn x_ticks(c: &mut dyn Canvas, lay: &mut Layout, chart: &Chart, sc: &PlotScale, w: f64, h: f64) {
    let (left, top, pw, ph) = (sc.left, sc.top, sc.width, sc.height);
    let (xt, xs) = nice_ticks(sc.x[0], sc.x[1], 8);
    let grid = Stroke::solid(theme::GRID, 1.0);
    let (xw, xl) = tick_texts(&xt, xs);
    let gap_px = if xt.len() > 1 {
        (sc.px([xt[1], 0.0])[0] - sc.px([xt[0], 0.0])[0]).abs()
    } else {
        f64::INFINITY
    };
    let every = ((xw + 10.0) / gap_px).ceil().max(1.0) as usize;
    let x_label_box = text_box(
        [left + pw, h - 12.0],
        &chart.x_label,
        theme::LABEL,
        Anchor::End,
    );
    for (k, x) in xt.iter().enumerate() {
        let p = sc.px([*x, sc.y[0]]);
        c.line([p[0], top], [p[0], top + ph], grid);
        let at = [p[0], top + ph + 18.0];
        let b = text_box(at, &xl[k], theme::TICK, Anchor::Middle);
        if k % every == 0 && b.x0 >= 0.0 && b.x1 <= w && !b.inflate(2.0).intersects(&x_label_box) {
            lay.fixed(at, &xl[k], theme::TICK, theme::INK, Anchor::Middle);
        }
    }
}

/// Horizontal grid lines and the y tick labels (in units of `10^y_exp`), those that fit
/// beside the plot area.
fn y_ticks(c: &mut dyn Canvas, lay: &mut Layout, sc: &PlotScale) {
    let (left, top, pw, ph) = (sc.left, sc.top, sc.width, sc.height);
    let (yt, ys) = nice_ticks(sc.y[0], sc.y[1], 6);
    let grid = Stroke::solid(theme::GRID, 1.0);
    let y_unit = 10f64.powi(sc.y_exp);
    let scaled: Vec<f64> = yt.iter().map(|v| v / y_unit).collect();
    let (_, yl) = tick_texts(&scaled, ys / y_unit);
    for (k, y) in yt.iter().enumerate() {
        let p = sc.px([sc.x[0], *y]);
        c.line([left, p[1]], [left + pw, p[1]], grid);
        let at = [left - 8.0, p[1] + 4.0];
        let b = text_box(at, &yl[k], theme::TICK, Anchor::End);
        if b.x0 >= 0.0 && b.y0 >= top - 4.0 && b.y1 <= top + ph + 6.0 {
            lay.fixed(at, &yl[k], theme::TICK, theme::INK, Anchor::End);
        }
    }
}

/// One overlay behind the series (markers are drawn after them, by [`markers`]).
fn overlay(c: &mut dyn Canvas, lay: &mut Layout, o: &Overlay, sc: &PlotScale, label_region: Rect) {
    let (bx, by) = (sc.x, sc.y);
    match o {
        Overlay::Line { point, dir, label } => {
            if let Some((a, b)) = clip(*point, *dir, bx, by) {
                let (pa, pb) = (sc.px(a), sc.px(b));
                c.line(pa, pb, Stroke::solid(theme::WALL, 3.0));
                lay.avoid_segment(pa, pb, 3.0);
                let upper = if pa[1] < pb[1] { pa } else { pb };
                lay.label_in(upper, label, theme::TICK, theme::WALL, 6.0, label_region);
            }
        }
        Overlay::Circle {
            center,
            radius,
            label,
        } => {
            let cpx = sc.px(*center);
            let r = radius / (bx[1] - bx[0]) * sc.width;
            if r > 0.5 {
                circle_overlay(c, lay, cpx, r, label, label_region);
            }
        }
        Overlay::Base { at } => base_overlay(c, lay, sc.px(*at), label_region),
        Overlay::HLine { y, label, color } => {
            let (a, b) = (sc.px([bx[0], *y]), sc.px([bx[1], *y]));
            c.line(a, b, Stroke::dashed(*color, 1.5));
            lay.avoid_segment(a, b, 1.5);
            let at = [sc.left + 0.8 * sc.width, a[1]];
            lay.label_in(at, label, theme::TICK, *color, 4.0, label_region);
        }
        Overlay::Marker { .. } => {}
    }
}

/// A dashed circle of radius `r` (px) about `cpx`, labelled at 54° on its rim.
fn circle_overlay(
    c: &mut dyn Canvas,
    lay: &mut Layout,
    cpx: [f64; 2],
    r: f64,
    label: &str,
    label_region: Rect,
) {
    c.circle(cpx, r, None, Some(Stroke::dashed(theme::MUTED, 1.0)));
    let n = 96;
    let pts: Vec<[f64; 2]> = (0..=n)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            [cpx[0] + r * a.cos(), cpx[1] - r * a.sin()]
        })
        .collect();
    lay.avoid_polyline(&pts, 1.0);
    let a = 0.3 * std::f64::consts::PI;
    let at = [cpx[0] + r * a.cos(), cpx[1] - r * a.sin()];
    lay.label_in(at, label, theme::TICK, theme::MUTED, 4.0, label_region);
}

/// The arm's base at `p` (px): a grounded triangle, labelled "base".
fn base_overlay(c: &mut dyn Canvas, lay: &mut Layout, p: [f64; 2], label_region: Rect) {
    c.polygon(
        &[[p[0] - 9.0, p[1] + 14.0], [p[0] + 9.0, p[1] + 14.0], p],
        Some(Color::rgb(200, 200, 200)),
        Some(Stroke::solid(theme::INK, 1.2)),
    );
    c.line(
        [p[0] - 13.0, p[1] + 14.0],
        [p[0] + 13.0, p[1] + 14.0],
        Stroke::solid(theme::INK, 1.5),
    );
    c.circle(p, 3.0, Some(theme::INK), None);
    lay.avoid_box(Rect::new(p[0] - 13.0, p[1] - 3.0, p[0] + 13.0, p[1] + 15.0));
    lay.label_in(p, "base", theme::TICK, theme::INK, 6.0, label_region);
}

/// One series as a polyline (at most 2000 points); labels keep off it (a coarser copy is
/// plenty for that).
fn series(c: &mut dyn Canvas, lay: &mut Layout, s: &Series, sc: &PlotScale) {
    let pts: Vec<[f64; 2]> = decimate(&s.points, 2000)
        .into_iter()
        .map(|p| sc.px(p))
        .collect();
    c.polyline(&pts, series_stroke(s));
    let coarse: Vec<[f64; 2]> = decimate(&s.points, 400)
        .into_iter()
        .map(|p| sc.px(p))
        .collect();
    lay.avoid_polyline(&coarse, theme::LINE);
}

fn series_stroke(s: &Series) -> Stroke {
    Stroke {
        color: s.color,
        width: theme::LINE,
        dashed: s.dashed,
    }
}

/// The markers over the series: every disc first, then their labels (so no label is
/// placed before all the discs it must avoid are known).
fn markers(
    c: &mut dyn Canvas,
    lay: &mut Layout,
    chart: &Chart,
    sc: &PlotScale,
    label_region: Rect,
) {
    for o in &chart.overlays {
        if let Overlay::Marker { at, color, .. } = o {
            let p = sc.px(*at);
            c.circle(
                p,
                5.0,
                Some(*color),
                Some(Stroke::solid(theme::BACKGROUND, 1.5)),
            );
            lay.avoid_disc(p, 6.0);
        }
    }
    for o in &chart.overlays {
        if let Overlay::Marker { at, label, color } = o {
            lay.label_in(sc.px(*at), label, theme::TICK, *color, 5.0, label_region);
        }
    }
}

/// Legend: one row, right-aligned, beside the title or under it, so it never hides data.
fn legend(c: &mut dyn Canvas, lay: &mut Layout, chart: &Chart, sc: &PlotScale) {
    let row = sc.legend_row.unwrap_or(34.0);
    let mut x = sc.left + sc.width;
    for s in chart.series.iter().rev().filter(|s| !s.name.is_empty()) {
        let tw = text_width(&s.name, theme::TICK);
        x -= tw;
        lay.fixed([x, row], &s.name, theme::TICK, theme::INK, Anchor::Start);
        c.line(
            [x - 26.0, row - 4.0],
            [x - 6.0, row - 4.0],
            series_stroke(s),
        );
        x -= 40.0;
    }
}
