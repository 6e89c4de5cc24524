//! The Coulomb switch that widens with the acceleration, and the condition that keeps the
//! forward dynamics unique.
//!
//! ```text
//! f_i(q̇_i, q̈_i) = b_i q̇_i + c_i (2/π) atan(q̇_i / (v + κ |q̈_i|))      κ ≥ 0 (s)
//! |∂f_i/∂q̈_i| ≤ d_i = c_i κ / (π v)       (x/(1 + x²) ≤ ½ times 2 c κ / (π w), w ≥ v)
//! unique q̈ of M(q) q̈ + f(q̇, q̈) = τ − C q̇ − g  ⇐  M(q) − diag(d) positive definite ∀ q
//! ```
//! `M11 − d1` is linear and `det (M − diag d)` concave in `cos q2`, so `cos q2 = ±1` decide.
//! κ = 0 is the rate-only law (`d = 0`: always well posed). Why the term exists (how a
//! zero-phase low-pass sees a sharp Coulomb switch) is in docs/sysid.md.

use super::Arm;
use crate::error::{Error, Result};
use crate::linalg::Vec2;

/// The bounds `d_i = c_i κ / (π v)` (kg·m²) of `|∂f_i/∂q̈_i|` for Coulomb levels `c` (N·m),
/// rate scale `v` (rad/s) and time `κ` (s).
pub fn coulomb_time_slopes(c: Vec2, v: f64, kappa: f64) -> Vec2 {
    let k = kappa / (std::f64::consts::PI * v);
    [c[0] * k, c[1] * k]
}

/// Check that `M(q) − diag(d)` is positive definite for every `q`, with `mass_matrix(c)` the
/// mass matrix at `cos q2 = c` (kg·m²).
///
/// Errors: [`Error::IllPosedFriction`] naming the first failing condition and its value.
pub fn check_well_posed(mass_matrix: &dyn Fn(f64) -> [[f64; 2]; 2], d: Vec2) -> Result<()> {
    if d == [0.0, 0.0] {
        return Ok(());
    }
    for c in [-1.0, 1.0] {
        let m = mass_matrix(c);
        let (a, b, e) = (m[0][0] - d[0], m[0][1], m[1][1] - d[1]);
        let fail = |condition: &'static str, value: f64| {
            Err(Error::IllPosedFriction {
                cos_q2: c,
                condition,
                value,
                slopes: d,
            })
        };
        if a.is_nan() || a <= 0.0 {
            return fail("M11 - d1 > 0", a);
        }
        if e.is_nan() || e <= 0.0 {
            return fail("M22 - d2 > 0", e);
        }
        let det = a * e - b * b;
        if det.is_nan() || det <= 0.0 {
            return fail("(M11 - d1)(M22 - d2) - M12^2 > 0", det);
        }
    }
    Ok(())
}

impl Arm {
    /// The Coulomb time `κ` (s, `≥ 0`, default 0): joint `i`'s Coulomb torque becomes
    /// `c_i (2/π) atan(q̇_i / (v + κ |q̈_i|))`, a switch that widens with the acceleration
    /// (module docs). Call it after [`Arm::with_coulomb`] and [`Arm::with_rotors`] (they
    /// re-check the condition below when κ > 0).
    ///
    /// Errors: [`Error::InvalidParameter`] for a negative or non-finite κ;
    /// [`Error::IllPosedFriction`] when `M(q) − diag(c_i κ/(π v))` is not positive definite
    /// for every `q` (the forward dynamics would not have one `q̈`).
    pub fn with_coulomb_time(mut self, kappa: f64) -> Result<Arm> {
        if !kappa.is_finite() || kappa < 0.0 {
            return Err(Error::InvalidParameter {
                field: "coulomb_time".into(),
                value: kappa,
                rule: "must be a finite number >= 0 (s; the Coulomb switch widens by coulomb_time |qdd|)",
            });
        }
        self.coulomb_time = kappa;
        // The coefficients hold the friction law's flag: made again, in their one place.
        self.k = super::Coefficients::new(&self);
        self.check_coulomb_time()?;
        Ok(self)
    }

    /// The Coulomb time `κ` (s) of [`Arm::with_coulomb_time`].
    #[inline]
    pub fn coulomb_time(&self) -> f64 {
        self.coulomb_time
    }

    /// [`check_well_posed`] for this arm.
    pub(crate) fn check_coulomb_time(&self) -> Result<()> {
        if self.coulomb_time == 0.0 {
            return Ok(());
        }
        let k = &self.k;
        let d = coulomb_time_slopes(self.coulomb, self.coulomb_speed, self.coulomb_time);
        check_well_posed(
            &|c| [[k.a + 2.0 * k.b * c, k.e + k.b * c], [k.e + k.b * c, k.d]],
            d,
        )
    }
}
