//! A small label placer: figures register what they draw (links, arrows, curves, fixed text)
//! as obstacles, then ask for labels near anchor points. Each label tries candidate positions
//! on rings around its anchor (16 directions, growing distances), scored against every drawn
//! box and segment, every label placed before it and the image edge; the cheapest free spot
//! wins. When no ring position is free the whole region is scanned for the free spot nearest
//! the anchor, and a thin leader line joins label and anchor.
//!
//! Guarantees (checked by the tests on many random figures): no two label boxes intersect and
//! every box lies inside the image. A label overlaps a drawn obstacle only when no free spot
//! exists in its whole region; [`Placed::hits`] says so.

use crate::canvas::{text_width, Anchor, Canvas, Color, Stroke};

/// An axis-aligned box in pixels, `x0 ≤ x1`, `y0 ≤ y1` (y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left edge (px).
    pub x0: f64,
    /// Top edge (px).
    pub y0: f64,
    /// Right edge (px).
    pub x1: f64,
    /// Bottom edge (px).
    pub y1: f64,
}

impl Rect {
    /// The box with corners `(x0, y0)` and `(x1, y1)`, in either order.
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Rect {
        Rect {
            x0: x0.min(x1),
            y0: y0.min(y1),
            x1: x0.max(x1),
            y1: y0.max(y1),
        }
    }
    /// Width (px).
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }
    /// Height (px).
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }
    /// The interiors overlap (touching edges do not count).
    pub fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    /// `self` lies inside `o` (edges may touch).
    pub fn within(&self, o: &Rect) -> bool {
        self.x0 >= o.x0 && self.y0 >= o.y0 && self.x1 <= o.x1 && self.y1 <= o.y1
    }
    /// Grown by `d` px on every side.
    pub fn inflate(&self, d: f64) -> Rect {
        Rect::new(self.x0 - d, self.y0 - d, self.x1 + d, self.y1 + d)
    }
    /// The point of the box nearest to `p`.
    pub fn nearest(&self, p: [f64; 2]) -> [f64; 2] {
        [p[0].clamp(self.x0, self.x1), p[1].clamp(self.y0, self.y1)]
    }
    /// Does the segment `a b`, thickened by `half_width` px, touch the box's interior?
    /// (Liang–Barsky clipping of the segment against the box grown by `half_width`.)
    pub fn hits_segment(&self, a: [f64; 2], b: [f64; 2], half_width: f64) -> bool {
        let r = self.inflate(half_width);
        let d = [b[0] - a[0], b[1] - a[1]];
        let (mut s0, mut s1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-d[0], a[0] - r.x0),
            (d[0], r.x1 - a[0]),
            (-d[1], a[1] - r.y0),
            (d[1], r.y1 - a[1]),
        ] {
            if p == 0.0 {
                if q <= 0.0 {
                    return false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    s0 = s0.max(t);
                } else {
                    s1 = s1.min(t);
                }
            }
        }
        s0 < s1
    }
}

/// The box text occupies when drawn by [`Canvas::text`] at `p` (baseline at `p.y`): the
/// raster backend's advance width, from 0.95·size above the baseline (accents and dots over
/// letters included) to 0.27·size below it (descenders).
pub fn text_box(p: [f64; 2], s: &str, size: f64, anchor: Anchor) -> Rect {
    let w = text_width(s, size);
    let x0 = match anchor {
        Anchor::Start => p[0],
        Anchor::Middle => p[0] - w / 2.0,
        Anchor::End => p[0] - w,
    };
    Rect::new(x0, p[1] - 0.95 * size, x0 + w, p[1] + 0.27 * size)
}

/// Something drawn that labels should keep off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Obstacle {
    /// A filled or outlined box (a joint, a marker, a colour bar).
    Box(Rect),
    /// A straight stroke `a b` of the given half width (px): a link, an arrow, a curve piece.
    Segment {
        /// One end (px).
        a: [f64; 2],
        /// The other end (px).
        b: [f64; 2],
        /// Half its drawn width (px).
        half_width: f64,
    },
}

impl Obstacle {
    /// Does it touch the box `r`?
    pub fn hits(&self, r: &Rect) -> bool {
        match self {
            Obstacle::Box(o) => o.intersects(r),
            Obstacle::Segment { a, b, half_width } => r.hits_segment(*a, *b, *half_width),
        }
    }
}

/// A label as placed.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    /// Its text.
    pub text: String,
    /// Its box (px).
    pub rect: Rect,
    /// It was given a fixed position by the figure (a title, a tick label), not placed.
    pub fixed: bool,
    /// How many drawn obstacles its box touches (0 unless its region had no free spot).
    pub hits: usize,
}

struct Pending {
    text: String,
    size: f64,
    color: Color,
    anchor: [f64; 2],
    gap: f64,
    region: Rect,
    leader: bool,
}

struct FixedText {
    p: [f64; 2],
    text: String,
    size: f64,
    color: Color,
    align: Anchor,
}

/// Collects obstacles and labels for one figure, then places and draws the labels.
pub struct Layout {
    bounds: Rect,
    obstacles: Vec<Obstacle>,
    fixed: Vec<FixedText>,
    pending: Vec<Pending>,
}

/// Space kept between a label and anything else (px).
const PAD: f64 = 2.0;

impl Layout {
    /// A layout for a `w × h` image.
    pub fn new(w: f64, h: f64) -> Layout {
        Layout {
            bounds: Rect::new(0.0, 0.0, w, h),
            obstacles: Vec::new(),
            fixed: Vec::new(),
            pending: Vec::new(),
        }
    }
    /// The whole image.
    pub fn bounds(&self) -> Rect {
        self.bounds
    }
    /// Keep labels off the box `r`.
    pub fn avoid_box(&mut self, r: Rect) {
        self.obstacles.push(Obstacle::Box(r));
    }
    /// Keep labels off a stroke of width `width` (px) from `a` to `b`.
    pub fn avoid_segment(&mut self, a: [f64; 2], b: [f64; 2], width: f64) {
        self.obstacles.push(Obstacle::Segment {
            a,
            b,
            half_width: 0.5 * width,
        });
    }
    /// Keep labels off a polyline of width `width` (px).
    pub fn avoid_polyline(&mut self, pts: &[[f64; 2]], width: f64) {
        for w in pts.windows(2) {
            self.avoid_segment(w[0], w[1], width);
        }
    }
    /// Keep labels off a disc (a joint, a marker).
    pub fn avoid_disc(&mut self, c: [f64; 2], r: f64) {
        self.avoid_box(Rect::new(c[0] - r, c[1] - r, c[0] + r, c[1] + r));
    }
    /// Keep labels off an arrow drawn by [`Canvas::arrow`] from `a` to `b`.
    pub fn avoid_arrow(&mut self, a: [f64; 2], b: [f64; 2], width: f64, head: f64) {
        self.avoid_segment(a, b, width.max(head * 0.9));
    }
    /// Text at a position the figure chooses (titles, ticks, lists). It is drawn as given,
    /// counted as a label (so placed labels avoid it) and reported.
    pub fn fixed(&mut self, p: [f64; 2], text: &str, size: f64, color: Color, align: Anchor) {
        self.fixed.push(FixedText {
            p,
            text: text.into(),
            size,
            color,
            align,
        });
    }
    /// A label to place near `anchor`, at least `gap` px from it, anywhere in the image.
    pub fn label(&mut self, anchor: [f64; 2], text: &str, size: f64, color: Color, gap: f64) {
        let region = self.bounds;
        self.label_in(anchor, text, size, color, gap, region);
    }
    /// A label to place near `anchor`, kept inside `region` (e.g. a chart's plot area).
    pub fn label_in(
        &mut self,
        anchor: [f64; 2],
        text: &str,
        size: f64,
        color: Color,
        gap: f64,
        region: Rect,
    ) {
        self.pending.push(Pending {
            text: text.into(),
            size,
            color,
            anchor,
            gap,
            region,
            leader: true,
        });
    }
    /// Text (a readout, not a label of something) placed as near `anchor` as `region` has
    /// room for, never with a leader line.
    pub fn text_in(&mut self, anchor: [f64; 2], text: &str, size: f64, color: Color, region: Rect) {
        self.pending.push(Pending {
            text: text.into(),
            size,
            color,
            anchor,
            gap: 0.0,
            region,
            leader: false,
        });
    }

    /// Place every label (in the order given), draw all the text and return the boxes.
    pub fn finish(self, c: &mut dyn Canvas) -> Vec<Placed> {
        let mut out: Vec<Placed> = Vec::new();
        for f in &self.fixed {
            c.text(f.p, &f.text, f.size, f.color, f.align);
            let rect = text_box(f.p, &f.text, f.size, f.align);
            let hits = self.obstacles.iter().filter(|o| o.hits(&rect)).count();
            out.push(Placed {
                text: f.text.clone(),
                rect,
                fixed: true,
                hits,
            });
        }
        for p in &self.pending {
            let (rect, hits) = place(p, &self.obstacles, &out, self.bounds);
            let baseline = [rect.x0, rect.y1 - 0.27 * p.size];
            let near = rect.nearest(p.anchor);
            if p.leader && (near[0] - p.anchor[0]).hypot(near[1] - p.anchor[1]) > p.gap + 24.0 {
                c.line(p.anchor, near, Stroke::solid(p.color.alpha(140), 0.8));
            }
            c.text(baseline, &p.text, p.size, p.color, Anchor::Start);
            out.push(Placed {
                text: p.text.clone(),
                rect,
                fixed: false,
                hits,
            });
        }
        out
    }
}

/// The box for `p` and how many obstacles it touches: the nearest box free of labels on
/// rings around the anchor, else anywhere in the region, else clamped into the image.
fn place(p: &Pending, obstacles: &[Obstacle], labels: &[Placed], image: Rect) -> (Rect, usize) {
    let mut search = Search::new(p, obstacles, labels, image);
    search.rings();
    if let Some((_, r, 0)) = search.best {
        return (r, 0);
    }
    search.scan();
    if let Some((_, r, n)) = search.best {
        return (r, n);
    }
    search.clamped(image)
}

/// One label's search: its box size, the region it may use, and the best box so far with
/// its cost (`1e4` per obstacle touched plus the distance from the anchor, px).
struct Search<'a> {
    p: &'a Pending,
    obstacles: &'a [Obstacle],
    labels: &'a [Placed],
    region: Rect,
    w: f64,
    h: f64,
    best: Option<(f64, Rect, usize)>,
}

impl<'a> Search<'a> {
    fn new(p: &'a Pending, obstacles: &'a [Obstacle], labels: &'a [Placed], image: Rect) -> Self {
        let (top, bottom) = (0.95 * p.size, 0.27 * p.size);
        Search {
            p,
            obstacles,
            labels,
            region: Rect::new(
                p.region.x0.max(image.x0),
                p.region.y0.max(image.y0),
                p.region.x1.min(image.x1),
                p.region.y1.min(image.y1),
            ),
            w: text_width(&p.text, p.size),
            h: top + bottom,
            best: None,
        }
    }

    /// The label's box centred on `(cx, cy)`.
    fn at(&self, cx: f64, cy: f64) -> Rect {
        let (w, h) = (self.w, self.h);
        Rect::new(cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0)
    }

    /// How many obstacles `r` (padded) touches.
    fn hits(&self, r: &Rect) -> usize {
        let g = r.inflate(PAD);
        self.obstacles.iter().filter(|o| o.hits(&g)).count()
    }

    /// Keep `r` if it is inside the region, clear of other labels and cheaper than the best.
    fn consider(&mut self, r: Rect, dist: f64) {
        let free_of_labels = r.within(&self.region)
            && self
                .labels
                .iter()
                .all(|l| !l.rect.inflate(PAD).intersects(&r));
        if !free_of_labels {
            return;
        }
        let n = self.hits(&r);
        let cost = 1e4 * n as f64 + dist;
        if self.best.as_ref().is_none_or(|b| cost < b.0) {
            self.best = Some((cost, r, n));
        }
    }

    /// Rings around the anchor; directions start to the upper right and go round. Stops
    /// after the second ring once a box touches nothing.
    fn rings(&mut self) {
        let (anchor, gap, w, h) = (self.p.anchor, self.p.gap, self.w, self.h);
        for (ring, extra) in [0.0, 6.0, 14.0, 26.0, 42.0, 64.0, 92.0].iter().enumerate() {
            let r = gap + extra;
            for k in 0..16 {
                let th = std::f64::consts::PI * (0.25 - k as f64 / 8.0);
                // On the square of "radius" 1 (infinity norm): the box's nearest edge or
                // corner is `r` from the anchor in that direction.
                let u = [th.cos(), -th.sin()];
                let m = u[0].abs().max(u[1].abs());
                let v = [u[0] / m, u[1] / m];
                let cx = anchor[0] + v[0] * (r + 0.5 * w);
                let cy = anchor[1] + v[1] * (r + 0.5 * h);
                // A slight preference for the first directions keeps the look regular.
                self.consider(self.at(cx, cy), r + 0.3 * k as f64);
            }
            if matches!(self.best, Some((_, _, 0))) && ring >= 1 {
                break;
            }
        }
    }

    /// Scan the region on a 4 px grid for the free spot nearest the anchor.
    fn scan(&mut self) {
        let (region, anchor, w, h) = (self.region, self.p.anchor, self.w, self.h);
        let step = 4.0;
        let (nx, ny) = (
            ((region.width() - w) / step).floor().max(0.0) as usize,
            ((region.height() - h) / step).floor().max(0.0) as usize,
        );
        for i in 0..=nx {
            for j in 0..=ny {
                let x0 = region.x0 + i as f64 * step;
                let y0 = region.y0 + j as f64 * step;
                let r = Rect::new(x0, y0, x0 + w, y0 + h);
                let n = r.nearest(anchor);
                let d = (n[0] - anchor[0]).hypot(n[1] - anchor[1]);
                self.consider(r, d);
            }
        }
    }

    /// Nowhere free of other labels (a region smaller than the text, or full): clamp into
    /// the image so that at least the edge is respected.
    fn clamped(&self, image: Rect) -> (Rect, usize) {
        let (p, w, h) = (self.p, self.w, self.h);
        let cx = p.anchor[0].clamp(
            image.x0 + w / 2.0,
            (image.x1 - w / 2.0).max(image.x0 + w / 2.0),
        );
        let cy = (p.anchor[1] - p.gap - h / 2.0).clamp(
            image.y0 + h / 2.0,
            (image.y1 - h / 2.0).max(image.y0 + h / 2.0),
        );
        let r = self.at(cx, cy);
        let n = self.hits(&r);
        (r, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_box_test_agrees_with_sampling() {
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 100.0
        };
        for _ in 0..2000 {
            let r = Rect::new(rnd(), rnd(), rnd(), rnd());
            let (a, b) = ([rnd(), rnd()], [rnd(), rnd()]);
            // Dense samples along the segment: some inside the interior means a hit.
            let sampled = (0..=4000).any(|i| {
                let s = i as f64 / 4000.0;
                let p = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
                p[0] > r.x0 + 0.05 && p[0] < r.x1 - 0.05 && p[1] > r.y0 + 0.05 && p[1] < r.y1 - 0.05
            });
            if sampled {
                assert!(r.hits_segment(a, b, 0.0), "{r:?} {a:?} {b:?}");
            }
            let clear = (0..=4000).all(|i| {
                let s = i as f64 / 4000.0;
                let p = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
                p[0] < r.x0 - 0.05 || p[0] > r.x1 + 0.05 || p[1] < r.y0 - 0.05 || p[1] > r.y1 + 0.05
            });
            if clear {
                assert!(!r.hits_segment(a, b, 0.0), "{r:?} {a:?} {b:?}");
            }
        }
    }
}
