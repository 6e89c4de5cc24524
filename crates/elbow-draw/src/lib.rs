#![doc = include_str!("../README.md")]

pub mod animation;
pub mod arm_view;
pub mod canvas;
pub mod fbd;
pub mod figures;
pub mod labels;
pub mod player;
pub mod plot;
pub mod strobe;
pub mod sweep;
pub mod theme;

use canvas::{Canvas, Raster, Svg};
use elbow::{Arm, Sample, Vec2, Wall};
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
    /// A value of a reference series or of the set point (see [`RunExtras`]) is NaN or
    /// infinite.
    NonFiniteExtra {
        /// Which one, e.g. `"reference_tip"`.
        name: &'static str,
        /// The offending sample (0 for the set point).
        index: usize,
    },
    /// A reference series (see [`RunExtras`]) does not have one value per sample.
    ReferenceLength {
        /// Which one, e.g. `"reference_q"`.
        name: &'static str,
        /// The number of samples.
        expected: usize,
        /// Its length.
        got: usize,
    },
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
            DrawError::NonFiniteExtra { name, index } => {
                write!(f, "{name} holds a non-finite value at sample {index}")
            }
            DrawError::ReferenceLength {
                name,
                expected,
                got,
            } => write!(
                f,
                "{name} has {got} values but the run has {expected} samples; it needs one per sample"
            ),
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

/// How figures print joint angles, which they always take in radians with `q2` relative to
/// link 1: in radians or degrees, and `q2` relative or absolute (`q1 + q2`, from +x).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AngleStyle {
    /// Degrees instead of radians.
    pub degrees: bool,
    /// `q2` as the absolute angle of link 2 from +x, `q1 + q2`.
    pub absolute: bool,
}

impl AngleStyle {
    /// The angles as printed: `q2` made absolute if asked, converted to degrees if asked.
    pub fn values(&self, q: Vec2) -> Vec2 {
        let q = if self.absolute {
            [q[0], q[0] + q[1]]
        } else {
            q
        };
        if self.degrees {
            [q[0].to_degrees(), q[1].to_degrees()]
        } else {
            q
        }
    }
    /// The unit's name: `"rad"` or `"deg"`.
    pub fn unit(&self) -> &'static str {
        if self.degrees {
            "deg"
        } else {
            "rad"
        }
    }
    /// `"q = (a, b) rad"`, with `decimals` digits in radians (two fewer in degrees, at
    /// least one), `" (q2 absolute)"` added when it is; never `-0`.
    pub fn format(&self, q: Vec2, decimals: usize) -> String {
        let v = self.values(q);
        let d = if self.degrees {
            decimals.saturating_sub(2).max(1)
        } else {
            decimals
        };
        format!(
            "q = ({}, {}) {}{}",
            fixed(v[0], d),
            fixed(v[1], d),
            self.unit(),
            if self.absolute { " (q2 absolute)" } else { "" }
        )
    }
}

/// `v` with `decimals` digits after the point, `-0.000` printed as `0.000`.
pub fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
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

/// What a run may draw besides its samples. Each series has one value per sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunExtras<'a> {
    /// The desired joint angles (rad, relative `q2`) when the run tracks a reference: adds
    /// the `tracking_error` plot (`q_d − q`) and the player's tracking-error plot.
    pub reference_q: Option<&'a [Vec2]>,
    /// The desired tip position (m): drawn dashed on the tip path, in the GIF and the player,
    /// and adds the `tip_error` plot (`|x_d − x|`).
    pub reference_tip: Option<&'a [Vec2]>,
    /// The set point `x0` (m) of a spring or impedance controller, marked on the tip path, in
    /// the GIF and in the player.
    pub x0: Option<Vec2>,
    /// The work done on the arm up to each sample (J): `[motors, contact, friction]`, as the
    /// simulator integrates it with its own quadrature. Without it the energy plot sums the
    /// samples (see [`figures::EnergyAccount`]), which cannot resolve a contact force
    /// switching on between two samples.
    pub work: Option<&'a [[f64; 3]]>,
    /// The equilibrium an `lqr` or `swing_up` controller balances about (rad, relative `q2`):
    /// the phase portrait wraps the angles into `(−π, π]` and marks it, and the energy plot
    /// draws the energy at rest there, `V(q_eq)` (the upright energy a swing-up pumps
    /// towards; see [`figures::energy_chart_towards`]).
    pub equilibrium: Option<Vec2>,
}

impl RunExtras<'_> {
    /// Every series has one finite value per sample of a run of `n` samples, and `x0` and
    /// `equilibrium` are finite.
    pub fn check(&self, n: usize) -> Result<()> {
        for (name, r) in [
            ("reference_q", self.reference_q),
            ("reference_tip", self.reference_tip),
        ] {
            if let Some(r) = r {
                if r.len() != n {
                    return Err(DrawError::ReferenceLength {
                        name,
                        expected: n,
                        got: r.len(),
                    });
                }
                if let Some(index) = r
                    .iter()
                    .position(|v| !v[0].is_finite() || !v[1].is_finite())
                {
                    return Err(DrawError::NonFiniteExtra { name, index });
                }
            }
        }
        if let Some(w) = self.work {
            if w.len() != n {
                return Err(DrawError::ReferenceLength {
                    name: "work",
                    expected: n,
                    got: w.len(),
                });
            }
            if let Some(index) = w.iter().position(|v| v.iter().any(|x| !x.is_finite())) {
                return Err(DrawError::NonFiniteExtra {
                    name: "work",
                    index,
                });
            }
        }
        for (name, v) in [("x0", self.x0), ("equilibrium", self.equilibrium)] {
            if let Some(x) = v {
                if !x[0].is_finite() || !x[1].is_finite() {
                    return Err(DrawError::NonFiniteExtra { name, index: 0 });
                }
            }
        }
        Ok(())
    }
}

/// Every picture of a run: `plots/*.svg` and `*.png` (the charts of
/// [`figures::run_figures_with`] and the [`strobe`] figure), `animation.gif`, `player.html`.
/// `command` is a commanded contact force to show beside the measured one.
pub fn render_run(
    arm: &Arm,
    wall: Option<&Wall>,
    samples: &[Sample],
    command: Option<[f64; 2]>,
    title: &str,
) -> Result<Vec<RunFile>> {
    render_run_with(arm, wall, samples, command, title, &RunExtras::default())
}

/// [`render_run`] with references and a set point drawn (see [`RunExtras`]).
pub fn render_run_with(
    arm: &Arm,
    wall: Option<&Wall>,
    samples: &[Sample],
    command: Option<[f64; 2]>,
    title: &str,
    extras: &RunExtras,
) -> Result<Vec<RunFile>> {
    check_samples(samples)?;
    extras.check(samples.len())?;
    let mut files = Vec::new();
    for (stem, chart) in figures::run_figures_with(arm, samples, wall, command, extras) {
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
    for format in [Format::Svg, Format::Png] {
        let bytes = render(format, strobe::SIZE.0, strobe::SIZE.1, &|c| {
            strobe::draw_strobe(c, arm, wall, samples);
        })?;
        files.push(RunFile {
            path: format!("plots/strobe.{}", format.ext()),
            bytes,
        });
    }
    files.push(RunFile {
        path: "animation.gif".into(),
        bytes: animation::gif_with(arm, wall, samples, GIF_SIZE, extras)
            .map_err(DrawError::Encode)?,
    });
    files.push(RunFile {
        path: "player.html".into(),
        bytes: player::html_with(arm, wall, samples, title, extras).into_bytes(),
    });
    Ok(files)
}
