//! The narrow seam between figures and pixels: a [`Canvas`] takes lines, shapes and text in
//! pixel coordinates (x right, y down); [`Svg`] writes them as SVG text, [`Raster`] paints
//! them anti-aliased into an RGBA image (tiny-skia) with text from an embedded font.

use std::fmt::Write;
use std::sync::OnceLock;

/// An sRGB colour with alpha.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Color(pub u8, pub u8, pub u8, pub u8);

impl Color {
    /// Opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Color {
        Color(r, g, b, 255)
    }
    /// The same colour with alpha `a`.
    pub const fn alpha(self, a: u8) -> Color {
        Color(self.0, self.1, self.2, a)
    }
    fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
    fn opacity(self) -> f64 {
        self.3 as f64 / 255.0
    }
}

/// How a line is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// Colour.
    pub color: Color,
    /// Width (px).
    pub width: f64,
    /// Dashed.
    pub dashed: bool,
}

impl Stroke {
    /// A solid line.
    pub const fn solid(color: Color, width: f64) -> Stroke {
        Stroke {
            color,
            width,
            dashed: false,
        }
    }
    /// A dashed line.
    pub const fn dashed(color: Color, width: f64) -> Stroke {
        Stroke {
            color,
            width,
            dashed: true,
        }
    }
}

/// Horizontal text alignment at the given point (the baseline is at the point's y).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// The text starts at x.
    Start,
    /// Centred on x.
    Middle,
    /// The text ends at x.
    End,
}

/// A drawing surface in pixels.
pub trait Canvas {
    /// Width and height (px).
    fn size(&self) -> (f64, f64);
    /// An open polyline.
    fn polyline(&mut self, pts: &[[f64; 2]], stroke: Stroke);
    /// A closed polygon, filled and/or outlined.
    fn polygon(&mut self, pts: &[[f64; 2]], fill: Option<Color>, stroke: Option<Stroke>);
    /// A circle.
    fn circle(&mut self, c: [f64; 2], r: f64, fill: Option<Color>, stroke: Option<Stroke>);
    /// Text of height `size` (px) with its baseline at `p.y`.
    fn text(&mut self, p: [f64; 2], s: &str, size: f64, color: Color, anchor: Anchor);

    /// A straight segment.
    fn line(&mut self, a: [f64; 2], b: [f64; 2], stroke: Stroke) {
        self.polyline(&[a, b], stroke);
    }
    /// An axis-aligned rectangle.
    fn rect(
        &mut self,
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: Option<Color>,
        stroke: Option<Stroke>,
    ) {
        self.polygon(
            &[[x, y], [x + w, y], [x + w, y + h], [x, y + h]],
            fill,
            stroke,
        );
    }
    /// An arrow from `a` to `b` with a filled head of length `head` (px).
    fn arrow(&mut self, a: [f64; 2], b: [f64; 2], stroke: Stroke, head: f64) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        if len < 1e-9 {
            return;
        }
        let (ux, uy) = (dx / len, dy / len);
        let h = head.min(len * 0.6);
        let base = [b[0] - ux * h, b[1] - uy * h];
        self.line(a, base, stroke);
        let w = h * 0.45;
        self.polygon(
            &[
                b,
                [base[0] - uy * w, base[1] + ux * w],
                [base[0] + uy * w, base[1] - ux * w],
            ],
            Some(stroke.color),
            None,
        );
    }
}

fn fmt(v: f64) -> String {
    let r = (v * 100.0).round() / 100.0;
    let s = format!("{r}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// SVG output: deterministic text, coordinates rounded to 0.01 px.
pub struct Svg {
    w: f64,
    h: f64,
    body: String,
}

impl Svg {
    /// A blank white canvas.
    pub fn new(w: f64, h: f64) -> Svg {
        let mut s = Svg {
            w,
            h,
            body: String::new(),
        };
        s.rect(0.0, 0.0, w, h, Some(Color::rgb(255, 255, 255)), None);
        s
    }

    /// The finished document.
    pub fn finish(self) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
             font-family=\"DejaVu Sans, Verdana, sans-serif\">\n{}</svg>\n",
            self.body,
            w = fmt(self.w),
            h = fmt(self.h)
        )
    }

    fn stroke_attr(s: Option<Stroke>) -> String {
        match s {
            None => " stroke=\"none\"".into(),
            Some(s) => {
                let mut a = format!(" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"", s.color.hex(), fmt(s.width));
                if s.color.3 != 255 {
                    let _ = write!(a, " stroke-opacity=\"{:.3}\"", s.color.opacity());
                }
                if s.dashed {
                    let _ = write!(
                        a,
                        " stroke-dasharray=\"{} {}\"",
                        fmt(4.0 * s.width),
                        fmt(3.0 * s.width)
                    );
                }
                a
            }
        }
    }

    fn fill_attr(c: Option<Color>) -> String {
        match c {
            None => " fill=\"none\"".into(),
            Some(c) if c.3 == 255 => format!(" fill=\"{}\"", c.hex()),
            Some(c) => format!(" fill=\"{}\" fill-opacity=\"{:.3}\"", c.hex(), c.opacity()),
        }
    }

    fn points(pts: &[[f64; 2]]) -> String {
        let v: Vec<String> = pts
            .iter()
            .map(|p| format!("{},{}", fmt(p[0]), fmt(p[1])))
            .collect();
        v.join(" ")
    }
}

impl Canvas for Svg {
    fn size(&self) -> (f64, f64) {
        (self.w, self.h)
    }
    fn polyline(&mut self, pts: &[[f64; 2]], stroke: Stroke) {
        if pts.len() < 2 {
            return;
        }
        let _ = writeln!(
            self.body,
            "<polyline points=\"{}\" fill=\"none\"{}/>",
            Self::points(pts),
            Self::stroke_attr(Some(stroke))
        );
    }
    fn polygon(&mut self, pts: &[[f64; 2]], fill: Option<Color>, stroke: Option<Stroke>) {
        if pts.len() < 3 {
            return;
        }
        let _ = writeln!(
            self.body,
            "<polygon points=\"{}\"{}{}/>",
            Self::points(pts),
            Self::fill_attr(fill),
            Self::stroke_attr(stroke)
        );
    }
    fn circle(&mut self, c: [f64; 2], r: f64, fill: Option<Color>, stroke: Option<Stroke>) {
        let _ = writeln!(
            self.body,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\"{}{}/>",
            fmt(c[0]),
            fmt(c[1]),
            fmt(r),
            Self::fill_attr(fill),
            Self::stroke_attr(stroke)
        );
    }
    fn text(&mut self, p: [f64; 2], s: &str, size: f64, color: Color, anchor: Anchor) {
        let a = match anchor {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        };
        let _ = writeln!(
            self.body,
            "<text x=\"{}\" y=\"{}\" font-size=\"{}\" fill=\"{}\" text-anchor=\"{a}\">{}</text>",
            fmt(p[0]),
            fmt(p[1]),
            fmt(size),
            color.hex(),
            escape(s)
        );
    }
}

fn font() -> &'static fontdue::Font {
    static FONT: OnceLock<fontdue::Font> = OnceLock::new();
    FONT.get_or_init(|| {
        // The font is a constant shipped with the dejavu crate: failing to parse it is a bug.
        match fontdue::Font::from_bytes(dejavu::sans::regular(), fontdue::FontSettings::default()) {
            Ok(f) => f,
            Err(e) => unreachable!("embedded DejaVu Sans does not parse: {e}"),
        }
    })
}

/// Width (px) of `s` at height `size`, as the raster backend lays it out.
pub fn text_width(s: &str, size: f64) -> f64 {
    let f = font();
    s.chars()
        .map(|c| f.metrics(c, size as f32).advance_width as f64)
        .sum()
}

/// An anti-aliased RGBA raster.
pub struct Raster {
    pub(crate) pixmap: tiny_skia::Pixmap,
}

impl Raster {
    /// A blank white image of `w × h` pixels (each at least 1), or `None` when the image would
    /// be too large to address.
    pub fn new(w: u32, h: u32) -> Option<Raster> {
        let pixmap = tiny_skia::Pixmap::new(w.max(1), h.max(1))?;
        let mut r = Raster { pixmap };
        r.pixmap.fill(tiny_skia::Color::WHITE);
        Some(r)
    }

    /// Encode as PNG.
    pub fn png(&self) -> Result<Vec<u8>, String> {
        self.pixmap.encode_png().map_err(|e| e.to_string())
    }

    /// Premultiplied RGBA bytes (opaque images here, so equal to straight RGBA).
    pub fn rgba(&self) -> &[u8] {
        self.pixmap.data()
    }

    /// Width and height (px).
    pub fn dims(&self) -> (u32, u32) {
        (self.pixmap.width(), self.pixmap.height())
    }

    fn paint(c: Color) -> tiny_skia::Paint<'static> {
        let mut p = tiny_skia::Paint::default();
        p.set_color_rgba8(c.0, c.1, c.2, c.3);
        p.anti_alias = true;
        p
    }

    fn path(pts: &[[f64; 2]], close: bool) -> Option<tiny_skia::Path> {
        let mut pb = tiny_skia::PathBuilder::new();
        let first = pts.first()?;
        pb.move_to(first[0] as f32, first[1] as f32);
        for p in &pts[1..] {
            pb.line_to(p[0] as f32, p[1] as f32);
        }
        if close {
            pb.close();
        }
        pb.finish()
    }

    fn stroke_path(&mut self, path: &tiny_skia::Path, s: Stroke) {
        let mut st = tiny_skia::Stroke {
            width: s.width as f32,
            ..Default::default()
        };
        st.line_join = tiny_skia::LineJoin::Round;
        st.line_cap = tiny_skia::LineCap::Round;
        if s.dashed {
            st.dash =
                tiny_skia::StrokeDash::new(vec![4.0 * s.width as f32, 3.0 * s.width as f32], 0.0);
            st.line_cap = tiny_skia::LineCap::Butt;
        }
        self.pixmap.stroke_path(
            path,
            &Self::paint(s.color),
            &st,
            tiny_skia::Transform::identity(),
            None,
        );
    }
}

impl Canvas for Raster {
    fn size(&self) -> (f64, f64) {
        (self.pixmap.width() as f64, self.pixmap.height() as f64)
    }
    fn polyline(&mut self, pts: &[[f64; 2]], stroke: Stroke) {
        if pts.len() < 2 {
            return;
        }
        if let Some(p) = Self::path(pts, false) {
            self.stroke_path(&p, stroke);
        }
    }
    fn polygon(&mut self, pts: &[[f64; 2]], fill: Option<Color>, stroke: Option<Stroke>) {
        let Some(p) = Self::path(pts, true) else {
            return;
        };
        if let Some(c) = fill {
            self.pixmap.fill_path(
                &p,
                &Self::paint(c),
                tiny_skia::FillRule::Winding,
                tiny_skia::Transform::identity(),
                None,
            );
        }
        if let Some(s) = stroke {
            self.stroke_path(&p, s);
        }
    }
    fn circle(&mut self, c: [f64; 2], r: f64, fill: Option<Color>, stroke: Option<Stroke>) {
        let Some(p) =
            tiny_skia::PathBuilder::from_circle(c[0] as f32, c[1] as f32, r.max(0.1) as f32)
        else {
            return;
        };
        if let Some(col) = fill {
            self.pixmap.fill_path(
                &p,
                &Self::paint(col),
                tiny_skia::FillRule::Winding,
                tiny_skia::Transform::identity(),
                None,
            );
        }
        if let Some(s) = stroke {
            self.stroke_path(&p, s);
        }
    }
    fn text(&mut self, p: [f64; 2], s: &str, size: f64, color: Color, anchor: Anchor) {
        let f = font();
        let width = text_width(s, size);
        let mut x = match anchor {
            Anchor::Start => p[0],
            Anchor::Middle => p[0] - width / 2.0,
            Anchor::End => p[0] - width,
        };
        let (w, h) = (self.pixmap.width() as i64, self.pixmap.height() as i64);
        for ch in s.chars() {
            let (m, bitmap) = f.rasterize(ch, size as f32);
            let gx = (x + m.xmin as f64).round() as i64;
            let gy = (p[1] - m.height as f64 - m.ymin as f64).round() as i64;
            let data = self.pixmap.data_mut();
            for row in 0..m.height as i64 {
                for col in 0..m.width as i64 {
                    let a =
                        bitmap[(row * m.width as i64 + col) as usize] as u32 * color.3 as u32 / 255;
                    let (px, py) = (gx + col, gy + row);
                    if a == 0 || px < 0 || py < 0 || px >= w || py >= h {
                        continue;
                    }
                    let i = ((py * w + px) * 4) as usize;
                    // Source-over blend onto an opaque background.
                    for (k, c) in [color.0, color.1, color.2].iter().enumerate() {
                        let d = data[i + k] as u32;
                        data[i + k] = ((*c as u32 * a + d * (255 - a)) / 255) as u8;
                    }
                    data[i + 3] = 255;
                }
            }
            x += m.advance_width as f64;
        }
    }
}
