//! Options every command takes, and the unit and convention conversions they imply.

use crate::error::CliResult;
use crate::files::resolve_arm;
use elbow::angles::{rad_to_deg, to_absolute, to_relative};
use elbow::{Arm, Vec2};
pub use elbow_scenario::text::{no_negative_zero, num, sig};

#[derive(clap::Args)]
pub struct GlobalArgs {
    /// Arm file (TOML) or preset name: default, spong, gymnasium.
    #[arg(long, global = true, value_name = "FILE|PRESET")]
    pub arm: Option<String>,
    /// Read and write angles in degrees (rates in deg/s).
    #[arg(long, global = true)]
    pub deg: bool,
    /// Read and write q2 as link 2's absolute angle from +x (the source notes' convention).
    #[arg(long, global = true)]
    pub absolute: bool,
    /// Print JSON instead of text.
    #[arg(long, global = true)]
    pub json: bool,
}

/// The resolved arm and the user's units.
pub struct Context {
    pub arm: Arm,
    /// Whether `--arm` was given (it then overrides a scenario's own arm).
    pub arm_given: bool,
    pub deg: bool,
    pub absolute: bool,
    pub json: bool,
}

impl Context {
    pub fn new(g: &GlobalArgs) -> CliResult<Context> {
        Ok(Context {
            arm: resolve_arm(g.arm.as_deref())?,
            arm_given: g.arm.is_some(),
            deg: g.deg,
            absolute: g.absolute,
            json: g.json,
        })
    }

    /// Angles as typed → radians, relative convention.
    pub fn q_in(&self, q: Vec2) -> Vec2 {
        let q = if self.deg {
            [q[0].to_radians(), q[1].to_radians()]
        } else {
            q
        };
        if self.absolute {
            to_relative(q)
        } else {
            q
        }
    }

    /// Radians, relative convention → the user's units and convention.
    pub fn q_out(&self, q: Vec2) -> Vec2 {
        let q = if self.absolute { to_absolute(q) } else { q };
        if self.deg {
            [rad_to_deg(q[0]), rad_to_deg(q[1])]
        } else {
            q
        }
    }

    /// Name of the angle unit for text output.
    pub fn angle_unit(&self) -> &'static str {
        if self.deg {
            "deg"
        } else {
            "rad"
        }
    }

    /// Print a JSON value on one line (with any `-0` written as `0`).
    pub fn print_json(&self, v: &serde_json::Value) {
        let mut v = v.clone();
        no_negative_zero(&mut v);
        println!("{v}");
    }
}

/// The two joint angles every pose command starts with.
#[derive(clap::Args)]
pub struct Joints {
    /// Joint 1 angle from +x.
    #[arg(value_parser = angle, allow_hyphen_values = true)]
    pub q1: f64,
    /// Joint 2 angle (relative to link 1; absolute with --absolute).
    #[arg(value_parser = angle, allow_hyphen_values = true)]
    pub q2: f64,
}

impl Joints {
    /// `[q1, q2]` as typed.
    pub fn get(&self) -> Vec2 {
        [self.q1, self.q2]
    }
}

/// A finite `f64` from the command line.
pub fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("'{s}' is not finite; give a finite number"))
    }
}

/// Largest typed angle magnitude accepted (rad, or degrees with `--deg`).
///
/// Why a bound: next to `x` the f64 values are `ulp(x) = 2^(e-52)` apart, so an angle of
/// `1e17` carries no information about its position on the circle (ulp = 16 rad), and
/// `q1 + q2` at `q1 = 1e17` drops `q2 = 3` altogether: `fk 1e17 3` answered as if `q2 = 0`.
/// At `1e6` the spacing is `1.2e-10`, far below anything a pose command prints.
pub const MAX_ANGLE: f64 = 1e6;

/// A finite joint angle that still carries its precision: `|v| <=` [`MAX_ANGLE`].
pub fn angle(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v.abs() > MAX_ANGLE {
        // ulp(v): the gap to the next f64 away from zero.
        let gap = f64::from_bits(v.abs().to_bits() + 1) - v.abs();
        return Err(format!(
            "angle '{s}' carries no precision (floating-point numbers there are {} apart); \
             wrap it into (-pi, pi] (at most {} in magnitude)",
            num(gap),
            num(MAX_ANGLE)
        ));
    }
    Ok(v)
}

pub fn pair(v: Vec2) -> String {
    format!("({}, {})", sig(v[0]), sig(v[1]))
}

/// The rows of a 2×2 matrix for people, columns aligned: `[a  b]` / `[c  d]`.
pub fn matrix_rows(m: [[f64; 2]; 2]) -> [String; 2] {
    let cells = m.map(|r| r.map(sig));
    let w0 = cells[0][0].len().max(cells[1][0].len());
    let w1 = cells[0][1].len().max(cells[1][1].len());
    cells.map(|r| format!("[{:>w0$}  {:>w1$}]", r[0], r[1]))
}

/// Refuse a result that overflowed: finite inputs can give a non-finite result
/// (`fk 1e308 1e308`: `q1 + q2` is infinite). `what` names the command and the inputs as
/// the user gave them, e.g. `fk 1e308 1e308`.
pub fn finite_result(what: &str, values: &[f64]) -> CliResult<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(crate::error::CliError::input(format!(
            "{what}: the result overflows (it is not a finite number); give smaller values"
        )))
    }
}

/// `q1 q2` as typed, for messages.
pub fn typed(values: &[f64]) -> String {
    values.iter().map(|v| num(*v)).collect::<Vec<_>>().join(" ")
}

/// A whole number ≥ 1 from the command line.
pub fn at_least_one(s: &str) -> Result<usize, String> {
    match s.trim().parse::<i128>() {
        Ok(n) if n >= 1 => usize::try_from(n).map_err(|_| format!("{s} is too large")),
        Ok(_) => Err(format!("must be >= 1, got {s}")),
        Err(_) => Err(format!("'{s}' is not a whole number; give one >= 1")),
    }
}

/// A finite number > 0 from the command line.
pub fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be > 0, got {s}"))
    }
}
