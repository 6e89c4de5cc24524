//! System identification: fitting an arm's inertial, friction and rotor parameters to
//! measured runs.
//!
//! ```text
//! τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + b ∘ q̇ + c ∘ (2/π) atan(q̇ / v) = Y(q, q̇, q̈) θ
//! ```
//! (see [`regressor`] for `M`, `g` with joint inertias and geared rotors). From a log to an arm:
//! 1. [`samples::preprocess`]: checks, zero-phase filtering, derivatives on the time stamps;
//! 2. [`fit::fit`]: base parameters θ by bounded least squares, with standard errors, the
//!    regressor's singular values and condition number ([`report`] names them);
//! 3. [`arm::choose_arm`]: a valid arm (masses > 0, frictions ≥ 0, M positive definite) that
//!    reproduces θ, saying which values were fixed by a choice;
//! 4. [`fit::leave_one_run_out`]: the torque errors on runs the fit never saw;
//! 5. [`design`]: an excitation trajectory minimising the regressor's condition number.
//!
//! The oracle is `validation/sysid.py` (NumPy/SciPy); `docs/sysid.md` is the guide.

// Dense small-matrix code reads as its formulas with explicit indices (as in `lqr`), and
// `!(x > 0.0)` is how NaN is refused along with the out-of-range values.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod arm;
pub mod design;

pub mod filter;
pub mod fit;
pub mod lsq;
pub mod regressor;
pub mod report;
pub mod samples;

pub use arm::{choose_arm, IdentifiedArm};
pub use fit::{fit, leave_one_run_out, rms_error, Fit, FitOptions};
pub use regressor::{regressor, torque, Known, Model, BASE_NAMES};
pub use samples::{preprocess, Convention, Preprocess, Run, Samples};

use std::fmt;

/// What can go wrong in identification, with the evidence.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SysidError {
    /// A setting outside its domain.
    Setting {
        /// The setting.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Its rule.
        rule: &'static str,
    },
    /// Too few samples for a step.
    TooShort {
        /// The step, e.g. `"run"`.
        what: &'static str,
        /// Samples given.
        samples: usize,
        /// Samples needed.
        needed: usize,
    },
    /// A NaN or infinite value in a run.
    NonFinite {
        /// The run.
        run: String,
        /// Its row (0-based, data rows).
        row: usize,
    },
    /// Time stamps that do not increase.
    TimeNotIncreasing {
        /// The run.
        run: String,
        /// Row (0-based) whose time is not after the previous one.
        row: usize,
        /// Its time (s).
        time: f64,
        /// The previous row's time (s).
        previous: f64,
    },
    /// Columns of different lengths and the like.
    Shape {
        /// The run.
        run: String,
        /// What is wrong.
        reason: String,
    },
    /// No samples to fit.
    NoRuns,
    /// The data leave these base parameters undetermined.
    Unidentifiable {
        /// Their names (combinations).
        parameters: Vec<&'static str>,
        /// Condition number of the regressor.
        condition: f64,
    },
    /// No valid arm reproduces the fitted base parameters with the given choices.
    InvalidArm {
        /// Which condition fails and by how much.
        reason: String,
    },
}

impl fmt::Display for SysidError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SysidError::Setting { name, value, rule } => write!(f, "{name} = {value}: {rule}"),
            SysidError::TooShort {
                what,
                samples,
                needed,
            } => {
                write!(f, "{what}: {samples} samples, needs at least {needed}")
            }
            SysidError::NonFinite { run, row } => {
                write!(f, "{run}: row {row} holds NaN or infinity")
            }
            SysidError::TimeNotIncreasing {
                run,
                row,
                time,
                previous,
            } => write!(
                f,
                "{run}: time must increase, but row {row} has t = {time} after t = {previous}"
            ),
            SysidError::Shape { run, reason } => write!(f, "{run}: {reason}"),
            SysidError::NoRuns => write!(f, "no samples to fit"),
            SysidError::Unidentifiable {
                parameters,
                condition,
            } => write!(
                f,
                "the runs cannot identify {} (regressor condition number {condition:.3e}); \
                 add runs that move both joints, or fit a smaller --model",
                if parameters.is_empty() {
                    "every parameter".to_string()
                } else {
                    parameters.join(", ")
                }
            ),
            SysidError::InvalidArm { reason } => write!(f, "no valid arm fits: {reason}"),
        }
    }
}

impl std::error::Error for SysidError {}
