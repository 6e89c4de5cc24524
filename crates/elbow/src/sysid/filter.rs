//! Preprocessing of measured signals: a zero-phase Butterworth low-pass and numerical
//! differentiation on the samples' own time stamps.
//!
//! Both reproduce SciPy/NumPy to rounding (`validation/sysid.py` is the oracle):
//! [`Butterworth::new`] is `scipy.signal.butter(order, cutoff)`, [`Butterworth::filtfilt`] is
//! `scipy.signal.filtfilt(b, a, x)` (odd extension of `3 max(len a, len b)` samples at each end,
//! initial conditions from `lfilter_zi`), and [`gradient`] is `numpy.gradient(f, t)`
//! (second-order central differences on uneven spacing, first-order at the ends), so jitter
//! in the time stamps is honoured rather than assumed away.

use super::SysidError;

/// Highest filter order accepted (the coefficient arrays live on the stack).
pub const MAX_ORDER: usize = 8;

/// A digital Butterworth low-pass `H(z) = B(z) / A(z)` designed by the bilinear transform with
/// pre-warping: analogue poles `p_k = −ω exp(iπ(2k − N + 1)/(2N))`, `ω = 4 tan(π W / 2)`,
/// mapped by `z = (4 + p)/(4 − p)`; `N` zeros at `z = −1`; unit gain at DC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth {
    order: usize,
    /// Numerator coefficients `b_0 … b_N`.
    b: [f64; MAX_ORDER + 1],
    /// Denominator coefficients `a_0 = 1, a_1 … a_N`.
    a: [f64; MAX_ORDER + 1],
}

#[derive(Clone, Copy)]
struct Complex(f64, f64);

impl Complex {
    fn mul(self, o: Complex) -> Complex {
        Complex(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: Complex) -> Complex {
        let d = o.0 * o.0 + o.1 * o.1;
        Complex(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
}

impl Butterworth {
    /// Order `order` (1 ..= [`MAX_ORDER`]) and cut-off `cutoff` as a fraction of the Nyquist
    /// rate (0 < W < 1), as SciPy's `butter(order, cutoff)`.
    pub fn new(order: usize, cutoff: f64) -> Result<Butterworth, SysidError> {
        if !(1..=MAX_ORDER).contains(&order) {
            return Err(SysidError::Setting {
                name: "filter order",
                value: order as f64,
                rule: "must be 1 ..= 8",
            });
        }
        if !(cutoff > 0.0 && cutoff < 1.0) {
            return Err(SysidError::Setting {
                name: "filter cut-off",
                value: cutoff,
                rule: "must lie in (0, 1) (a fraction of the Nyquist rate)",
            });
        }
        let warped = 4.0 * (std::f64::consts::PI * cutoff / 2.0).tan();
        // Denominator: prod (z − p_z); gain: warped^N / Re prod (4 − p).
        let mut poly = [Complex(0.0, 0.0); MAX_ORDER + 1];
        poly[0] = Complex(1.0, 0.0);
        let mut den = Complex(1.0, 0.0);
        for k in 0..order {
            let angle =
                std::f64::consts::PI * (2.0 * k as f64 - order as f64 + 1.0) / (2.0 * order as f64);
            let p = Complex(-warped * angle.cos(), -warped * angle.sin());
            let four_minus = Complex(4.0 - p.0, -p.1);
            den = den.mul(four_minus);
            let pz = Complex(4.0 + p.0, p.1).div(four_minus);
            for i in (1..=k + 1).rev() {
                let t = poly[i - 1].mul(pz);
                poly[i] = Complex(poly[i].0 - t.0, poly[i].1 - t.1);
            }
        }
        let gain = warped.powi(order as i32) / den.0;
        let mut b = [0.0; MAX_ORDER + 1];
        let mut a = [0.0; MAX_ORDER + 1];
        // Numerator: gain (z + 1)^N, binomial coefficients.
        let mut binom = 1.0;
        for i in 0..=order {
            b[i] = gain * binom;
            binom = binom * (order - i) as f64 / (i + 1) as f64;
            a[i] = poly[i].0;
        }
        Ok(Butterworth { order, b, a })
    }

    /// Numerator coefficients `b_0 … b_N`.
    pub fn numerator(&self) -> &[f64] {
        &self.b[..=self.order]
    }

    /// Denominator coefficients `1, a_1 … a_N`.
    pub fn denominator(&self) -> &[f64] {
        &self.a[..=self.order]
    }

    /// Samples of odd extension at each end, `3 (N + 1)` (SciPy's default `padlen`).
    pub fn pad_length(&self) -> usize {
        3 * (self.order + 1)
    }

    /// Steady-state initial conditions for a unit step (SciPy's `lfilter_zi`): the solution
    /// of `(I − Aᵀ) z = b[1..] − a[1..] b_0` with `A` the companion matrix of `a`.
    fn initial_state(&self) -> [f64; MAX_ORDER] {
        let n = self.order;
        // (I − Aᵀ): row i has 1 + a_{i+1} in column 0 (for i = 0) ... built densely.
        let mut m = [[0.0; MAX_ORDER]; MAX_ORDER];
        let mut rhs = [0.0; MAX_ORDER];
        for i in 0..n {
            m[i][i] += 1.0;
            m[i][0] += self.a[i + 1];
            if i + 1 < n {
                m[i][i + 1] -= 1.0;
            }
            rhs[i] = self.b[i + 1] - self.a[i + 1] * self.b[0];
        }
        super::lsq::solve_dense(&mut m, &mut rhs, n);
        rhs
    }

    /// Direct form II transposed, in place, from state `zi · x0`.
    fn run(&self, x: &mut [f64], zi: &[f64; MAX_ORDER], scale: f64) {
        let n = self.order;
        let mut z = [0.0; MAX_ORDER + 1];
        for i in 0..n {
            z[i] = zi[i] * scale;
        }
        for v in x.iter_mut() {
            let input = *v;
            let y = self.b[0] * input + z[0];
            for i in 0..n {
                z[i] = self.b[i + 1] * input - self.a[i + 1] * y + z[i + 1];
            }
            *v = y;
        }
    }

    /// Zero-phase filtering `y = reverse(H(reverse(H(x_ext))))` with odd extension, as SciPy's
    /// `filtfilt(b, a, x)`: magnitude `|H|²`, no phase shift. Needs more than
    /// [`Self::pad_length`] samples.
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>, SysidError> {
        let pad = self.pad_length();
        if x.len() <= pad {
            return Err(SysidError::TooShort {
                what: "zero-phase filter",
                samples: x.len(),
                needed: pad + 1,
            });
        }
        let n = x.len();
        let mut ext = Vec::with_capacity(n + 2 * pad);
        ext.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
        let zi = self.initial_state();
        let first = ext[0];
        self.run(&mut ext, &zi, first);
        ext.reverse();
        let first = ext[0];
        self.run(&mut ext, &zi, first);
        ext.reverse();
        Ok(ext[pad..pad + n].to_vec())
    }
}

/// Derivative `df/dt` on uneven time stamps (NumPy's `gradient(f, t)`): inside,
/// `(h₋² f₊ + (h₊² − h₋²) f₀ − h₊² f₋) / (h₋ h₊ (h₋ + h₊))` with `h₋ = t_i − t_{i−1}`,
/// `h₊ = t_{i+1} − t_i` (exact for quadratics); one-sided differences at the ends.
/// Needs two or more samples and strictly increasing `t`.
pub fn gradient(f: &[f64], t: &[f64]) -> Result<Vec<f64>, SysidError> {
    let n = f.len();
    if n < 2 || t.len() != n {
        return Err(SysidError::TooShort {
            what: "numerical derivative",
            samples: n.min(t.len()),
            needed: 2,
        });
    }
    let mut out = vec![0.0; n];
    out[0] = (f[1] - f[0]) / (t[1] - t[0]);
    out[n - 1] = (f[n - 1] - f[n - 2]) / (t[n - 1] - t[n - 2]);
    for i in 1..n - 1 {
        let (hs, hd) = (t[i] - t[i - 1], t[i + 1] - t[i]);
        out[i] = (hs * hs * f[i + 1] + (hd * hd - hs * hs) * f[i] - hd * hd * f[i - 1])
            / (hs * hd * (hd + hs));
    }
    Ok(out)
}
