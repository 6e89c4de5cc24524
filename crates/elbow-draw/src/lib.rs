//! Pictures of the `elbow` arm: plots of a run (PNG and SVG), an animated GIF, a
//! self-contained HTML player, free-body diagrams, pose, workspace and IK figures.
//!
//! Everything returns bytes; writing files is the caller's business. Drawing goes through
//! one narrow seam, [`canvas::Canvas`], with an SVG and a raster backend, so that every figure
//! looks the same in both formats.

pub mod animation;
pub mod arm_view;
pub mod canvas;
pub mod fbd;
pub mod figures;
pub mod labels;
pub mod player;
pub mod plot;
pub mod theme;

use canvas::{Canvas, Raster, Svg};
use elbow::{Arm, Sample, Wall};
use std::fmt;

/// What can go wrong when drawing.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DrawError {
    /// A time series needs at least two samples to plot or animate.
    TooFewSamples {
        /// How many there were.
        got: usize,
    },
    /// A sample holds a NaN or infinite value.
    NonFinite {
        /// Which sample.
        index: usize,
        /// Its time (s).
        t: f64,
    },
    /// Samples must go forward in time.
    TimeNotIncreasing {
        /// The first offending sample.
        index: usize,
    },
    /// An encoder failed.
    Encode(String),
    /// A problem computing what to draw (from the `elbow` library).
    Model(elbow::Error),
}

impl fmt::Display for DrawError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DrawError::TooFewSamples { got } => write!(
                f,
                "a time series needs at least 2 samples to draw, got {got}"
            ),
            DrawError::NonFinite { index, t } => {
                write!(f, "sample {index} (t = {t} s) holds a non-finite value")
            }
            DrawError::TimeNotIncreasing { index } => {
                write!(f, "sample {index} does not come after the one before it")
            }
            DrawError::Encode(e) => write!(f, "image encoding failed: {e}"),
            DrawError::Model(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for DrawError {}

impl From<elbow::Error> for DrawError {
    fn from(e: elbow::Error) -> Self {
        DrawError::Model(e)
    }
}

/// `Result` with [`DrawError`].
pub type Result<T> = std::result::Result<T, DrawError>;

/// An image format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics (text).
    Svg,
    /// Portable network graphics.
    Png,
}

impl Format {
    /// From a file name's extension (`.svg` or `.png`), if it is one of them.
    pub fn from_path(p: &std::path::Path) -> Option<Format> {
        match p.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "svg" => Some(Format::Svg),
            "png" => Some(Format::Png),
            _ => None,
        }
    }
    /// The file extension.
    pub fn ext(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Png => "png",
        }
    }
}

/// Render a `w × h` picture drawn by `draw` in `format`.
pub fn render(format: Format, w: u32, h: u32, draw: &dyn Fn(&mut dyn Canvas)) -> Result<Vec<u8>> {
    match format {
        Format::Svg => {
            let mut c = Svg::new(w as f64, h as f64);
            draw(&mut c);
            Ok(c.finish().into_bytes())
        }
        Format::Png => {
            let mut c = Raster::new(w, h)
                .ok_or_else(|| DrawError::Encode(format!("a {w} x {h} image is too large")))?;
            draw(&mut c);
            c.png().map_err(DrawError::Encode)
        }
    }
}

/// Check a time series before drawing it: at least 2 samples, all finite, time increasing.
pub fn check_samples(samples: &[Sample]) -> Result<()> {
    if samples.len() < 2 {
        return Err(DrawError::TooFewSamples { got: samples.len() });
    }
    for (i, s) in samples.iter().enumerate() {
        let vals = s.to_row();
        if vals.iter().any(|v| !v.is_finite()) {
            return Err(DrawError::NonFinite { index: i, t: s.t });
        }
        if i > 0 && s.t <= samples[i - 1].t {
            return Err(DrawError::TimeNotIncreasing { index: i });
        }
    }
    Ok(())
}

/// One output file of a run, relative to the output folder.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFile {
    /// e.g. `"plots/joint_angles.svg"`, `"animation.gif"`, `"player.html"`.
    pub path: String,
    /// Its contents.
    pub bytes: Vec<u8>,
}

/// Size of the plots (px).
pub const PLOT_SIZE: (u32, u32) = (800, 480);
/// Size of the GIF (px, square).
pub const GIF_SIZE: u16 = 480;

/// Every picture of a run: `plots/*.svg` and `*.png`, `animation.gif`, `player.html`.
/// `command` is a commanded contact force to show beside the measured one.
pub fn render_run(
    arm: &Arm,
    wall: Option<&Wall>,
    samples: &[Sample],
    command: Option<[f64; 2]>,
    title: &str,
) -> Result<Vec<RunFile>> {
    check_samples(samples)?;
    let mut files = Vec::new();
    for (stem, chart) in figures::run_figures(arm, samples, wall, command) {
        for format in [Format::Svg, Format::Png] {
            let bytes = render(format, PLOT_SIZE.0, PLOT_SIZE.1, &|c| {
                plot::draw_chart(c, &chart)
            })?;
            files.push(RunFile {
                path: format!("plots/{stem}.{}", format.ext()),
                bytes,
            });
        }
    }
    files.push(RunFile {
        path: "animation.gif".into(),
        bytes: animation::gif(arm, wall, samples, GIF_SIZE).map_err(DrawError::Encode)?,
    });
    files.push(RunFile {
        path: "player.html".into(),
        bytes: player::html(arm, wall, samples, title).into_bytes(),
    });
    Ok(files)
}
