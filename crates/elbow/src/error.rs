//! The library's one error type. Each variant carries the evidence a caller needs to fix the input.

use crate::linalg::Vec2;
use std::fmt;

/// `Result` with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in `elbow`, each variant with the values that caused it.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A parameter broke its rule, e.g. `link1.mass = -1` (rule: `> 0`).
    InvalidParameter {
        /// Dotted name of the field, e.g. `"link2.com"`.
        field: String,
        /// The rejected value.
        value: f64,
        /// The rule it broke, e.g. `"must be > 0"`.
        rule: &'static str,
    },
    /// The links' parameters, each valid alone, give a mass matrix `M(q)` that is not
    /// positive definite at some `q2`: `det M = p1 M22 − M12_abs² ≤ 0` there, with
    /// `p1 = J1 + m2 l1² (+ rotors)` and `M12_abs = m2 l1 lc2 cos q2 + n2 (1 − n2) Ir2`.
    NotPositiveDefinite {
        /// Where `det M` is smallest (rad): 0 or π.
        q2: f64,
        /// `det M` there (kg²·m⁴), `≤ 0`.
        det: f64,
        /// `max M12_abs² = (m2 l1 lc2 + |n2 (1 − n2) Ir2|)²` (kg²·m⁴), which `p1 M22` must exceed.
        needed: f64,
        /// `p1 M22` (kg²·m⁴).
        have: f64,
    },
    /// An input was NaN or infinite.
    NonFinite {
        /// What the input was, e.g. `"q"`, `"tau"`, `"target"`.
        what: &'static str,
        /// The offending values.
        value: Vec2,
    },
    /// An inverse-kinematics target outside the reachable annulus `inner ≤ r ≤ outer`.
    Unreachable {
        /// The target point (m).
        target: Vec2,
        /// Its distance from the base (m).
        distance: f64,
        /// Inner radius of the workspace `|l1 − l2|` (m).
        inner: f64,
        /// Outer radius of the workspace `l1 + l2` (m).
        outer: f64,
    },
    /// The target is the base itself with `l1 = l2`: every `q1` with `q2 = π` reaches it.
    TargetAtBase,
    /// A matrix that must be inverted is singular at this configuration.
    Singular {
        /// Which quantity needed the inverse, e.g. `"jacobian"`, `"operational-space inertia"`.
        what: &'static str,
        /// Joint configuration (rad, relative convention).
        q: Vec2,
        /// The determinant found (units of the matrix squared).
        det: f64,
    },
    /// A numerical setting (tolerance, step, gain) outside its domain.
    InvalidSetting {
        /// Name of the setting, e.g. `"rtol"`.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The rule it broke.
        rule: &'static str,
    },
    /// A gain matrix (stiffness, damping, inertia) that is not symmetric or not
    /// positive (semi-)definite; the message quotes the matrix as given.
    InvalidMatrix {
        /// Name of the setting, e.g. `"stiffness"`.
        name: &'static str,
        /// The rejected matrix, row by row.
        matrix: [[f64; 2]; 2],
        /// The rule it broke, with the quantity that shows it (e.g. its determinant).
        rule: String,
    },
    /// The adaptive integrator could not meet its tolerance with a step above the floor.
    StepSizeUnderflow {
        /// Time reached (s).
        time: f64,
        /// The step it needed (s).
        step: f64,
    },
    /// A controller could not produce a torque for a reason of its own (for example a
    /// user-written controller that raised). Library controllers report [`Error::Singular`]
    /// and the like instead.
    Controller {
        /// What the controller said.
        reason: String,
    },
    /// A path or trajectory request that cannot be honoured, e.g. a point out of reach.
    Trajectory {
        /// What is wrong, with the offending time or point.
        reason: String,
    },
    /// A linearisation no feedback can stabilise: a mode with `Re λ ≥ 0` (`|z| ≥ 1` in
    /// discrete time) that lies outside the controllable subspace (e.g. a passive joint and no
    /// gravity).
    Unstabilizable {
        /// The unreachable mode `[re, im]` (1/s, or the discrete `z`).
        mode: [f64; 2],
        /// Dimension of the controllable subspace (rank of `[B, AB, A²B, A³B]`), out of 4.
        controllable_rank: usize,
        /// Whether the system is the discrete-time one.
        discrete: bool,
    },
    /// Coulomb friction that widens with the acceleration (`coulomb_time` κ > 0) so strongly
    /// that `M(q) q̈ + f(q̇, q̈)` may have several `q̈`: `M(q) − diag(d)` must be positive
    /// definite, `d_i = c_i κ / (π v)` (kg·m²).
    IllPosedFriction {
        /// Where it fails: `cos q2 = ±1`.
        cos_q2: f64,
        /// The condition that fails.
        condition: &'static str,
        /// Its left-hand side there (kg·m² or kg²·m⁴).
        value: f64,
        /// The bounds `d` of `|∂f_i/∂q̈_i|` (kg·m²).
        slopes: Vec2,
    },
    /// A Riccati solver did not converge, or its answer failed the residual or stability check.
    Riccati {
        /// `"continuous"` or `"discrete"`.
        equation: &'static str,
        /// What failed.
        reason: String,
        /// Iterations taken.
        iterations: usize,
        /// The relative residual reached (NaN if none was computed).
        residual: f64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { field, value, rule } => {
                write!(f, "invalid parameter {field} = {}: {rule}", num(*value))
            }
            Error::NotPositiveDefinite {
                q2,
                det,
                needed,
                have,
            } => write!(
                f,
                "the arm's mass matrix M(q) is not positive definite: det M = {} kg^2 m^4 at q2 = {}; \
                 it needs (J1 + m2 l1^2 + n1^2 Ir1 + (1 - n2)^2 Ir2)(J2 + n2^2 Ir2) = {} above (m2 l1 lc2 + |n2 (1 - n2) Ir2|)^2 = {}, short by {} kg^2 m^4; \
                 raise the inertias about the joints or lower m2 l1 lc2",
                num(*det),
                num(*q2),
                num(*have),
                num(*needed),
                num(needed - have)
            ),
            Error::NonFinite { what, value } => {
                write!(
                    f,
                    "{what} must be finite, got [{}, {}]",
                    num(value[0]),
                    num(value[1])
                )
            }
            Error::Unreachable {
                target,
                distance,
                inner,
                outer,
            } => write_unreachable(f, *target, *distance, *inner, *outer),
            Error::TargetAtBase => write!(
                f,
                "target is at the base and l1 = l2: every q1 with q2 = pi reaches it; give a configuration to stay near"
            ),
            Error::Singular { what, q, det } => write!(
                f,
                "{what} is singular at q = [{}, {}] (det = {det:e}); move away from q2 = 0 or pi",
                num(q[0]),
                num(q[1])
            ),
            Error::InvalidSetting { name, value, rule } => {
                write!(f, "invalid setting {name} = {}: {rule}", num(*value))
            }
            Error::InvalidMatrix { name, matrix, rule } => {
                let [[a, b], [c, d]] = matrix.map(|r| r.map(num));
                write!(f, "invalid setting {name} = [[{a}, {b}], [{c}, {d}]]: {rule}")
            }
            Error::StepSizeUnderflow { time, step } => write!(
                f,
                "adaptive integrator needed a step of {step:e} s at t = {} s to meet its tolerance; loosen rtol/atol",
                num(*time)
            ),
            Error::Controller { reason } => write!(f, "controller failed: {reason}"),
            Error::Trajectory { reason } => write!(f, "trajectory: {reason}"),
            Error::Unstabilizable {
                mode,
                controllable_rank,
                discrete,
            } => write_unstabilizable(f, *mode, *controllable_rank, *discrete),
            Error::Riccati {
                equation,
                reason,
                iterations,
                residual,
            } => write_riccati(f, equation, reason, *iterations, *residual),
            Error::IllPosedFriction {
                cos_q2,
                condition,
                value,
                slopes,
            } => write!(
                f,
                "coulomb_time: {condition} fails at cos q2 = {cos_q2} ({value:.6e}) with d = [{:.6e}, {:.6e}] kg m^2 \
                 (d_i = coulomb_i coulomb_time / (pi coulomb_speed)): forward dynamics would not have one qdd; \
                 lower coulomb_time or raise coulomb_speed",
                slopes[0], slopes[1]
            ),
        }
    }
}

/// [`Error::Unreachable`]'s message: how far beyond the reach, or inside the inner radius.
fn write_unreachable(
    f: &mut fmt::Formatter<'_>,
    target: Vec2,
    distance: f64,
    inner: f64,
    outer: f64,
) -> fmt::Result {
    let (x, y, r) = (num(target[0]), num(target[1]), num(distance));
    if distance > outer {
        let (by, reach) = (num(distance - outer), num(outer));
        write!(f, "target ({x}, {y}) is out of reach: {r} m from the base, {by} m beyond the reach {reach} m")
    } else {
        let (by, inner) = (num(inner - distance), num(inner));
        write!(f, "target ({x}, {y}) is out of reach: {r} m from the base, {by} m inside the inner radius {inner} m")
    }
}

/// [`Error::Unstabilizable`]'s message: the mode, the rank, and what to change.
fn write_unstabilizable(
    f: &mut fmt::Formatter<'_>,
    mode: [f64; 2],
    controllable_rank: usize,
    discrete: bool,
) -> fmt::Result {
    let (re, im) = (num(mode[0]), num(mode[1]));
    let rule = if discrete { "|z| >= 1" } else { "Re >= 0" };
    // Sampling can hide a mode the continuous system reaches (a period that is a
    // multiple of its oscillation, or so short that the ZOH input map rounds away).
    let advice = if discrete {
        "at this control period: try another period, or the continuous design (no dt); \
         if that fails too, actuate another joint or add gravity"
    } else {
        "actuate another joint or add gravity"
    };
    write!(
        f,
        "the linearisation cannot be stabilised: the mode {re} + {im}i ({rule}) is not reachable by the motors \
         (controllable subspace of dimension {controllable_rank} of 4) {advice}"
    )
}

/// [`Error::Riccati`]'s message, with advice on the control period for the discrete equation.
fn write_riccati(
    f: &mut fmt::Formatter<'_>,
    equation: &str,
    reason: &str,
    iterations: usize,
    residual: f64,
) -> fmt::Result {
    write!(
        f,
        "{equation}-time Riccati equation: {reason} (after {iterations} iterations, relative residual {residual:e})"
    )?;
    if equation == "discrete" {
        // Very short periods make A_d ≈ I and the discrete equation ill-conditioned;
        // very long ones lose the motion between samples.
        write!(
            f,
            "; try a control period between about 1 ms and a tenth of the arm's swing, or the continuous design (no dt)"
        )?;
    }
    Ok(())
}

impl std::error::Error for Error {}

/// A number for a message: at most 9 significant decimals, no trailing zeros.
pub(crate) fn num(v: f64) -> String {
    if !v.is_finite() || v == 0.0 || (v.abs() >= 1e-4 && v.abs() < 1e9) {
        let s = format!("{v:.9}");
        if s.contains('.') {
            return s.trim_end_matches('0').trim_end_matches('.').to_string();
        }
        return s;
    }
    format!("{v:e}")
}

/// `Ok(v)` when both components of `v` are finite, else [`Error::NonFinite`].
#[inline]
pub(crate) fn check_finite(what: &'static str, v: Vec2) -> Result<Vec2> {
    if v[0].is_finite() && v[1].is_finite() {
        Ok(v)
    } else {
        Err(Error::NonFinite { what, value: v })
    }
}
