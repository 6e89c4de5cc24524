//! What a fit can and cannot tell: the base parameters by name, their standard errors, and
//! the parameters a rank-deficient data set leaves undetermined.

use super::fit::Fit;
use super::lsq::P;
use super::regressor::{BASE_NAMES, BASE_UNITS};

/// One identified base parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseParameter {
    /// Its combination, e.g. `"J1 + m2 l1² + n1² Ir1"`.
    pub name: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// Value.
    pub value: f64,
    /// Standard error.
    pub std_error: f64,
    /// Whether the fit holds it at its lower bound 0.
    pub at_bound: bool,
}

/// The fit's base parameters, in the order of [`BASE_NAMES`].
pub fn base_parameters(fit: &Fit) -> Vec<BaseParameter> {
    (0..fit.model.parameters())
        .map(|k| BaseParameter {
            name: BASE_NAMES[k],
            unit: BASE_UNITS[k],
            value: fit.theta[k],
            std_error: fit.std_error[k],
            at_bound: fit.at_bound & (1 << k) != 0,
        })
        .collect()
}

/// Names of the base parameters the data cannot separate: for each singular value below
/// `1e-8 σ_max`, the parameters with a weight above 0.3 in its singular vector (columns
/// scaled by their norm, so units do not decide).
pub fn weak_parameters(sigma: &[f64; P], vectors: &[[f64; P]; P], p: usize) -> Vec<&'static str> {
    let mut out = Vec::new();
    for k in 0..p {
        if sigma[k] > 1e-8 * sigma[0] {
            continue;
        }
        for (j, name) in BASE_NAMES.iter().enumerate().take(p) {
            if vectors[k][j].abs() > 0.3 && !out.contains(name) {
                out.push(*name);
            }
        }
    }
    out
}
