//! Excitation design: a periodic joint trajectory whose regressor is well conditioned, so a
//! fit on its torques determines every base parameter.
//!
//! Each joint follows a finite Fourier series of base frequency `ω = 2π f` and `K` harmonics
//! (Swevers et al. 1997), which is periodic, smooth and band-limited:
//! ```text
//! q_j(t)  = c_j + Σ_k ( a_jk / (k ω) sin(k ω t) − b_jk / (k ω) cos(k ω t) )
//! q̇_j(t)  = Σ_k ( a_jk cos(k ω t) + b_jk sin(k ω t) )
//! q̈_j(t)  = Σ_k k ω ( −a_jk sin(k ω t) + b_jk cos(k ω t) )
//! ```
//! The coefficients minimise `log cond Y` over one period (`Y` the stacked base regressor of
//! the chosen model at `samples` points) plus a quadratic penalty on any excess over the
//! position, rate and torque limits (torques by the regressor and a base θ), by a seeded
//! (1+1) evolution strategy with the 1/5 success rule: deterministic, derivative-free, and
//! short, since the problem has only `4K` unknowns.

use super::lsq::{Triangle, P};
use super::regressor::{regressor, Known, Model};
use super::SysidError;

/// Most harmonics per joint.
pub const MAX_HARMONICS: usize = 8;

/// What the excitation must respect and how it is parameterised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignLimits {
    /// Centre angles `c` (rad, elbow's convention).
    pub center: [f64; 2],
    /// Largest excursion `|q_j − c_j|` (rad).
    pub position: [f64; 2],
    /// Largest rate `|q̇_j|` (rad/s).
    pub rate: [f64; 2],
    /// Largest torque `|τ_j|` (N·m) predicted with `theta`.
    pub torque: [f64; 2],
    /// Base parameters used to predict the torques (a prior model of the arm).
    pub theta: [f64; P],
    /// Base frequency `f` (Hz); the period is `1/f`.
    pub base_frequency: f64,
    /// Harmonics `K` (1 ..= [`MAX_HARMONICS`]).
    pub harmonics: usize,
    /// Points per period at which the condition number and limits are evaluated.
    pub samples: usize,
    /// Evolution-strategy iterations.
    pub iterations: usize,
}

/// A designed excitation trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excitation {
    /// Centre angles (rad).
    pub center: [f64; 2],
    /// Base frequency (Hz).
    pub base_frequency: f64,
    /// Harmonics per joint.
    pub harmonics: usize,
    /// Cosine-rate coefficients `a_jk` (rad/s).
    pub a: [[f64; MAX_HARMONICS]; 2],
    /// Sine-rate coefficients `b_jk` (rad/s).
    pub b: [[f64; MAX_HARMONICS]; 2],
    /// Condition number of the base regressor over one period.
    pub condition: f64,
    /// Peak `|q − c|`, `|q̇|`, `|τ|` per joint over the period.
    pub peaks: [[f64; 2]; 3],
}

impl Excitation {
    /// `(q, q̇, q̈)` at time `t` (s).
    pub fn state(&self, t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let w = 2.0 * std::f64::consts::PI * self.base_frequency;
        let (mut q, mut qd, mut qdd) = (self.center, [0.0; 2], [0.0; 2]);
        for j in 0..2 {
            for k in 0..self.harmonics {
                let kw = (k + 1) as f64 * w;
                let (s, c) = (kw * t).sin_cos();
                let (a, b) = (self.a[j][k], self.b[j][k]);
                q[j] += (a * s - b * c) / kw;
                qd[j] += a * c + b * s;
                qdd[j] += kw * (-a * s + b * c);
            }
        }
        (q, qd, qdd)
    }
}

/// Condition number and peaks of a candidate; the penalised cost.
fn evaluate(
    x: &Excitation,
    limits: &DesignLimits,
    known: &Known,
    model: Model,
) -> (f64, [[f64; 2]; 3], f64) {
    let p = model.parameters();
    let mut tri = Triangle::new(p);
    let mut peaks = [[0.0f64; 2]; 3];
    let period = 1.0 / limits.base_frequency;
    for i in 0..limits.samples {
        let t = period * i as f64 / limits.samples as f64;
        let (q, qd, qdd) = x.state(t);
        let y = regressor(known, q, qd, qdd);
        for j in 0..2 {
            let tau: f64 = (0..p).map(|k| y[j][k] * limits.theta[k]).sum();
            peaks[0][j] = peaks[0][j].max((q[j] - limits.center[j]).abs());
            peaks[1][j] = peaks[1][j].max(qd[j].abs());
            peaks[2][j] = peaks[2][j].max(tau.abs());
            tri.add_row(&y[j], 0.0);
        }
    }
    let (sigma, _) = tri.svd();
    let condition = if sigma[p - 1] > 0.0 {
        sigma[0] / sigma[p - 1]
    } else {
        f64::INFINITY
    };
    let bounds = [limits.position, limits.rate, limits.torque];
    let excess: f64 = (0..3)
        .flat_map(|m| (0..2).map(move |j| (m, j)))
        .map(|(m, j)| (peaks[m][j] / bounds[m][j] - 1.0).max(0.0).powi(2))
        .sum();
    let cost = if condition.is_finite() {
        condition.ln()
    } else {
        1e6
    } + 1e3 * excess;
    (condition, peaks, cost)
}

fn check(limits: &DesignLimits) -> Result<(), SysidError> {
    let bad = |name, value, rule| Err(SysidError::Setting { name, value, rule });
    if !(1..=MAX_HARMONICS).contains(&limits.harmonics) {
        return bad("harmonics", limits.harmonics as f64, "must be 1 ..= 8");
    }
    if !(limits.base_frequency > 0.0 && limits.base_frequency.is_finite()) {
        return bad("base_frequency", limits.base_frequency, "must be > 0 (Hz)");
    }
    if limits.samples < 4 * limits.harmonics + 8 {
        return bad(
            "samples",
            limits.samples as f64,
            "must be >= 4 harmonics + 8",
        );
    }
    for v in limits
        .position
        .iter()
        .chain(&limits.rate)
        .chain(&limits.torque)
    {
        if !(*v > 0.0) {
            return bad("limit", *v, "position, rate and torque limits must be > 0");
        }
    }
    Ok(())
}

/// Design an excitation for `model` (see the module doc). Deterministic for a given `seed`.
///
/// Errors: [`SysidError::Setting`] for bad limits or sizes.
pub fn design(
    limits: &DesignLimits,
    known: &Known,
    model: Model,
    seed: u64,
) -> Result<Excitation, SysidError> {
    check(limits)?;
    let mut rng = seed ^ 0x9E37_79B9_7F4A_7C15;
    let mut normal = move || {
        // Sum of four uniforms: cheap, smooth enough for a mutation.
        (0..4)
            .map(|_| {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .sum::<f64>()
            * 1.7
    };
    let k = limits.harmonics;
    let mut x = Excitation {
        center: limits.center,
        base_frequency: limits.base_frequency,
        harmonics: k,
        a: [[0.0; MAX_HARMONICS]; 2],
        b: [[0.0; MAX_HARMONICS]; 2],
        condition: f64::INFINITY,
        peaks: [[0.0; 2]; 3],
    };
    let scale = [
        0.3 * limits.rate[0] / k as f64,
        0.3 * limits.rate[1] / k as f64,
    ];
    for j in 0..2 {
        for h in 0..k {
            x.a[j][h] = scale[j] * normal();
            x.b[j][h] = scale[j] * normal();
        }
    }
    let (mut cond, mut peaks, mut cost) = evaluate(&x, limits, known, model);
    let mut step = 0.3;
    for _ in 0..limits.iterations {
        let mut y = x;
        for j in 0..2 {
            for h in 0..k {
                y.a[j][h] += step * scale[j] * normal();
                y.b[j][h] += step * scale[j] * normal();
            }
        }
        let (c, pk, cst) = evaluate(&y, limits, known, model);
        if cst < cost {
            (x, cond, peaks, cost) = (y, c, pk, cst);
            step *= 1.5;
        } else {
            step *= 0.9;
        }
        step = step.clamp(1e-4, 2.0);
    }
    x.condition = cond;
    x.peaks = peaks;
    Ok(x)
}
