//! Gymnasium's `Acrobot-v1` dynamics, operation for operation, for one env or a batch.
//!
//! `gymnasium/envs/classic_control/acrobot.py` integrates Sutton and Barto's acrobot with one
//! classic RK4 step of `dt` (0.2 s) per action on the augmented state `(θ1, θ2, θ̇1, θ̇2, τ)`,
//! then wraps the angles to `[−π, π]` and clips the rates to `±4π`, `±9π` rad/s. `θ1` is
//! measured from the downward vertical, `θ2` relative to link 1; only joint 2 is actuated.
//!
//! To give the same floating-point results as that Python code, every expression below keeps
//! its operation order, `x**2` is libm's `pow(x, 2.0)` (what NumPy's float64 scalar power
//! calls; it differs from `x*x` in the last bit for about one argument in a thousand; see
//! [`sq`] for how it is reproduced cheaply), and
//! `sin`/`cos` are libm's (which NumPy's float64 loops match on this platform; tested).

use crate::value_error;
use numpy::{PyArray1, PyReadonlyArray1, PyReadwriteArray1, PyReadwriteArray2};
use pyo3::prelude::*;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Rows per parallel task of the batched step.
const ROWS: usize = 512;

/// The acrobot's parameters and settings, as the class attributes of Gymnasium's `AcrobotEnv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// `LINK_MASS_1`, `LINK_MASS_2` (kg).
    pub m1: f64,
    /// Mass of link 2 (kg).
    pub m2: f64,
    /// `LINK_LENGTH_1` (m).
    pub l1: f64,
    /// `LINK_COM_POS_1` (m from joint 1).
    pub lc1: f64,
    /// `LINK_COM_POS_2` (m from joint 2).
    pub lc2: f64,
    /// `LINK_MOI` of link 1 (kg·m²).
    pub i1: f64,
    /// `LINK_MOI` of link 2 (kg·m²).
    pub i2: f64,
    /// Gravity (m/s²); Gymnasium hard-codes 9.8.
    pub g: f64,
    /// `MAX_VEL_1` (rad/s).
    pub max_vel1: f64,
    /// `MAX_VEL_2` (rad/s).
    pub max_vel2: f64,
    /// Time step of one action (s).
    pub dt: f64,
    /// `book_or_nips == "book"`: the book's equations (default) rather than the NIPS paper's.
    pub book: bool,
    /// `AVAIL_TORQUE`: the torque (N·m) of each discrete action.
    pub torques: [f64; 3],
    /// `lc1**2, l1**2, lc2**2` as Python computes them (libm `pow`); set by [`Params::new`].
    sq: [f64; 3],
}

impl Params {
    /// Fill in the derived constants.
    fn new(mut p: Params) -> Params {
        p.sq = [pow2_libm(p.lc1), pow2_libm(p.l1), pow2_libm(p.lc2)];
        p
    }
}

impl Default for Params {
    fn default() -> Self {
        Params::new(Params {
            m1: 1.0,
            m2: 1.0,
            l1: 1.0,
            lc1: 0.5,
            lc2: 0.5,
            i1: 1.0,
            i2: 1.0,
            g: 9.8,
            max_vel1: 4.0 * PI,
            max_vel2: 9.0 * PI,
            dt: 0.2,
            book: true,
            torques: [-1.0, 0.0, 1.0],
            sq: [0.0; 3],
        })
    }
}

/// libm's `pow(x, 2.0)`, what Python's `x**2` calls. The exponent goes through `black_box`
/// so that the compiler does not turn the call into `x * x`.
#[inline(never)]
fn pow2_libm(x: f64) -> f64 {
    x.powf(std::hint::black_box(2.0))
}

/// Python's `x**2` (= libm's `pow(x, 2.0)`), bit for bit, mostly without calling `pow`.
///
/// glibc's `pow` is accurate to 0.52 ulp, so it returns the correctly rounded `hi = x·x`
/// unless the exact square lies within 0.02 ulp of a rounding midpoint. The exact rounding
/// error `lo = x² − hi` (Dekker's product, no FMA needed) tells how far it lies: with
/// `|lo| < 0.45 ulp(hi)` the answer is `hi`; otherwise (about one call in ten), near powers of
/// two, and for tiny or huge `x`, `pow` itself is called.
#[inline(always)]
fn sq(x: f64) -> f64 {
    let hi = x * x;
    let bits = hi.to_bits();
    let a = x.abs();
    if (1e-140..1e140).contains(&a) && bits & 0x000f_ffff_ffff_ffff != 0 {
        const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
        let c = SPLIT * x;
        let xh = c - (c - x);
        let xl = x - xh;
        let lo = ((xh * xh - hi) + 2.0 * xh * xl) + xl * xl;
        // ulp(hi) = 2^(e − 52), from hi's exponent bits.
        let ulp = f64::from_bits(bits & 0x7ff0_0000_0000_0000) * f64::EPSILON;
        if lo.abs() < 0.45 * ulp {
            return hi;
        }
    }
    pow2_libm(x)
}

/// `AcrobotEnv._dsdt`: `(θ̇1, θ̇2, θ̈1, θ̈2)` of the augmented state `(s, a)`.
#[inline(always)]
fn dsdt(p: &Params, s: [f64; 4], a: f64) -> [f64; 4] {
    let (m1, m2, l1, lc1, lc2, i1, i2, g) = (p.m1, p.m2, p.l1, p.lc1, p.lc2, p.i1, p.i2, p.g);
    // lc1**2, l1**2, lc2**2 of constants: the same `pow` values, computed once per Params.
    let (lc1_2, l1_2, lc2_2) = (p.sq[0], p.sq[1], p.sq[2]);
    let [theta1, theta2, dtheta1, dtheta2] = s;
    let d1 = m1 * lc1_2 + m2 * (l1_2 + lc2_2 + 2.0 * l1 * lc2 * theta2.cos()) + i1 + i2;
    let d2 = m2 * (lc2_2 + l1 * lc2 * theta2.cos()) + i2;
    let phi2 = m2 * lc2 * g * (theta1 + theta2 - PI / 2.0).cos();
    let phi1 = -m2 * l1 * lc2 * sq(dtheta2) * theta2.sin()
        - 2.0 * m2 * l1 * lc2 * dtheta2 * dtheta1 * theta2.sin()
        + (m1 * lc1 + m2 * l1) * g * (theta1 - PI / 2.0).cos()
        + phi2;
    let ddtheta2 = if p.book {
        (a + d2 / d1 * phi1 - m2 * l1 * lc2 * sq(dtheta1) * theta2.sin() - phi2)
            / (m2 * lc2_2 + i2 - sq(d2) / d1)
    } else {
        (a + d2 / d1 * phi1 - phi2) / (m2 * lc2_2 + i2 - sq(d2) / d1)
    };
    let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
    [dtheta1, dtheta2, ddtheta1, ddtheta2]
}

/// Gymnasium's `wrap(x, m, M)`: add or subtract `M − m` until `m ≤ x ≤ M`.
///
/// Where Gymnasium's loop would never end (`x` infinite) or take more than ~10⁴ rounds
/// (`|x| > 10⁴ (M − m)`, only after a diverged state), the answer is `x` itself, or the
/// remainder computed in one step.
#[inline(always)]
fn wrap(mut x: f64, m: f64, big_m: f64) -> f64 {
    let diff = big_m - m;
    if !x.is_finite() {
        return x;
    }
    if x.abs() > 1e4 * diff {
        x = m + (x - m).rem_euclid(diff);
    }
    while x > big_m {
        x -= diff;
    }
    while x < m {
        x += diff;
    }
    x
}

/// Gymnasium's `bound(x, m, M)`: Python's `min(max(x, m), M)` (NaN passes through).
#[inline(always)]
fn bound(x: f64, m: f64, big_m: f64) -> f64 {
    let v = if m > x { m } else { x };
    if big_m < v {
        big_m
    } else {
        v
    }
}

/// One `AcrobotEnv.step` of the state with torque `a` (N·m): RK4 over `dt`, wrap, bound.
#[inline(always)]
pub fn step(p: &Params, s: [f64; 4], a: f64) -> [f64; 4] {
    // rk4(derivs, y0, [0, dt]): dt = t[1] - t[0], dt2 = dt / 2.0.
    let dt = p.dt - 0.0;
    let dt2 = dt / 2.0;
    let add = |y: [f64; 4], h: f64, k: [f64; 4]| {
        [
            y[0] + h * k[0],
            y[1] + h * k[1],
            y[2] + h * k[2],
            y[3] + h * k[3],
        ]
    };
    let k1 = dsdt(p, s, a);
    let k2 = dsdt(p, add(s, dt2, k1), a);
    let k3 = dsdt(p, add(s, dt2, k2), a);
    let k4 = dsdt(p, add(s, dt, k3), a);
    let h = dt / 6.0;
    let mut ns = [0.0; 4];
    for j in 0..4 {
        ns[j] = s[j] + h * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
    ns[0] = wrap(ns[0], -PI, PI);
    ns[1] = wrap(ns[1], -PI, PI);
    ns[2] = bound(ns[2], -p.max_vel1, p.max_vel1);
    ns[3] = bound(ns[3], -p.max_vel2, p.max_vel2);
    ns
}

/// `AcrobotEnv._get_ob` (float64 state): `(cos θ1, sin θ1, cos θ2, sin θ2, θ̇1, θ̇2)` as float32,
/// and `_terminal`: `−cos θ1 − cos(θ2 + θ1) > 1` (the tip above the target height).
#[inline(always)]
pub fn observe(s: [f64; 4]) -> ([f32; 6], bool) {
    let c1 = s[0].cos();
    let ob = [
        c1 as f32,
        s[0].sin() as f32,
        s[1].cos() as f32,
        s[1].sin() as f32,
        s[2] as f32,
        s[3] as f32,
    ];
    (ob, -c1 - (s[1] + s[0]).cos() > 1.0)
}

/// Envs per vectorised group of the fast path: enough independent lanes (4 AVX-512 or 8 AVX2
/// registers per value) that the CPU overlaps the long dependency chain of one RK4 step
/// (measured: 32 lanes ran 24% faster per env step than 8).
const LANES: usize = 32;

/// One value per env of a [`LANES`]-wide group (struct of arrays, for the vectoriser).
type V = [f64; LANES];

/// `f(i)` for each lane.
#[inline(always)]
fn lanes(f: impl Fn(usize) -> f64) -> V {
    // A plain loop, not `std::array::from_fn`: at 32 lanes that one was not inlined into
    // the AVX-512 and AVX2 builds and ran as baseline code (seen in a profile; 1.5% faster).
    let mut v = [0.0; LANES];
    for (i, x) in v.iter_mut().enumerate() {
        *x = f(i);
    }
    v
}

/// `(sin, cos)` of each lane with the library's branch-free kernel.
#[inline(always)]
fn sin_cos_v(x: &V) -> (V, V) {
    let (mut s, mut c) = ([0.0; LANES], [0.0; LANES]);
    for i in 0..LANES {
        (s[i], c[i]) = elbow::trig::sin_cos_reduced(x[i]);
    }
    (s, c)
}

/// `AcrobotEnv._dsdt` over a group, in fast arithmetic (see [`step_fast`]).
#[inline(always)]
fn dsdt_v(p: &Params, s: &[V; 4], a: &V) -> [V; 4] {
    let (m1, m2, l1, lc1, lc2, i1, i2, g) = (p.m1, p.m2, p.l1, p.lc1, p.lc2, p.i1, p.i2, p.g);
    let (lc1_2, l1_2, lc2_2) = (p.sq[0], p.sq[1], p.sq[2]);
    let book = if p.book { 1.0 } else { 0.0 };
    let [t1, t2, w1, w2] = s;
    let (s1, c1) = sin_cos_v(t1);
    let (s2, c2) = sin_cos_v(t2);
    let mut dd1 = [0.0; LANES];
    let mut dd2 = [0.0; LANES];
    for i in 0..LANES {
        // cos(θ1 + θ2 − π/2) = sin(θ1 + θ2); cos(θ1 − π/2) = sin θ1.
        let s12 = s1[i] * c2[i] + c1[i] * s2[i];
        let d1 = m1 * lc1_2 + m2 * (l1_2 + lc2_2 + 2.0 * l1 * lc2 * c2[i]) + i1 + i2;
        let d2 = m2 * (lc2_2 + l1 * lc2 * c2[i]) + i2;
        let phi2 = m2 * lc2 * g * s12;
        let phi1 = -m2 * l1 * lc2 * (w2[i] * w2[i]) * s2[i]
            - 2.0 * m2 * l1 * lc2 * w2[i] * w1[i] * s2[i]
            + (m1 * lc1 + m2 * l1) * g * s1[i]
            + phi2;
        let extra = book * m2 * l1 * lc2 * (w1[i] * w1[i]) * s2[i];
        // Gymnasium's ddθ2 = (a + d2/d1 φ1 − extra − φ2) / (m22 − d2²/d1) and
        // ddθ1 = −(d2 ddθ2 + φ1) / d1 with m22 = m2 lc2² + I2, multiplied through by d1: the
        // solution of the 2×2 system with its determinant det = d1 m22 − d2² (≥ 2.56 for
        // Gymnasium's links), one division instead of four (each costs as much as ~10 FMAs).
        let m22 = m2 * lc2_2 + i2;
        let r = a[i] - extra - phi2;
        let inv = 1.0 / (d1 * m22 - d2 * d2);
        dd2[i] = (d1 * r + d2 * phi1) * inv;
        dd1[i] = -(m22 * phi1 + d2 * r) * inv;
    }
    [*w1, *w2, dd1, dd2]
}

/// One step of a group in fast arithmetic: the same equations as [`step`] and [`observe`]
/// with the library's branch-free `sin_cos` (fdlibm kernels, within an ulp or two of libm's),
/// `x*x` for `x**2` and the angle sums by the addition theorems, so that the compiler
/// vectorises it. The angle wrap folds once (exact for `|θ| ≤ 3π`; [`fast_rows`] finishes
/// larger ones as Gymnasium does). Returns the new states, observations and terminations.
#[inline(always)]
fn step_fast(p: &Params, s: &[V; 4], a: &V) -> ([V; 4], [[f32; LANES]; 6], [bool; LANES]) {
    let dt = p.dt;
    let dt2 = dt / 2.0;
    let add = |y: &[V; 4], h: f64, k: &[V; 4]| -> [V; 4] {
        let mut out = [[0.0; LANES]; 4];
        for (j, o) in out.iter_mut().enumerate() {
            *o = lanes(|i| y[j][i] + h * k[j][i]);
        }
        out
    };
    let k1 = dsdt_v(p, s, a);
    let k2 = dsdt_v(p, &add(s, dt2, &k1), a);
    let k3 = dsdt_v(p, &add(s, dt2, &k2), a);
    let k4 = dsdt_v(p, &add(s, dt, &k3), a);
    let h = dt / 6.0;
    let mut ns = [[0.0; LANES]; 4];
    for (j, n) in ns.iter_mut().enumerate() {
        *n = lanes(|i| s[j][i] + h * (k1[j][i] + 2.0 * k2[j][i] + 2.0 * k3[j][i] + k4[j][i]));
    }
    for x in ns[..2].iter_mut().flatten() {
        *x = if *x > PI { *x - 2.0 * PI } else { *x };
        *x = if *x < -PI { *x + 2.0 * PI } else { *x };
    }
    ns[2] = lanes(|i| bound(ns[2][i], -p.max_vel1, p.max_vel1));
    ns[3] = lanes(|i| bound(ns[3][i], -p.max_vel2, p.max_vel2));
    let (s0, c0) = sin_cos_v(&ns[0]);
    let (s1, c1) = sin_cos_v(&ns[1]);
    let mut ob = [[0.0f32; LANES]; 6];
    let mut term = [false; LANES];
    for i in 0..LANES {
        ob[0][i] = c0[i] as f32;
        ob[1][i] = s0[i] as f32;
        ob[2][i] = c1[i] as f32;
        ob[3][i] = s1[i] as f32;
        ob[4][i] = ns[2][i] as f32;
        ob[5][i] = ns[3][i] as f32;
        term[i] = -c0[i] - (c0[i] * c1[i] - s0[i] * s1[i]) > 1.0;
    }
    (ns, ob, term)
}

/// Rows of the batch: each env's state (`st`, N×4, updated), action (`act`) and skip flag
/// (`sk`), and its outputs: observation (`ob`, N×6), reward (`rw`), terminated (`te`),
/// truncated (`tr`) and step count (`sp`, incremented).
struct Rows<'a> {
    st: &'a mut [f64],
    act: &'a [i64],
    sk: &'a [bool],
    ob: &'a mut [f32],
    rw: &'a mut [f64],
    te: &'a mut [bool],
    tr: &'a mut [bool],
    sp: &'a mut [i64],
}

/// The fast path over whole rows, [`LANES`] envs at a time (see [`step_fast`]). A group whose
/// state is not finite and small (`|θ|`, `|θ̇| < 1e4`) takes the exact path instead, where the
/// branch-free `sin_cos` would be out of its range.
#[inline(always)]
fn fast_rows(p: &Params, r: Rows<'_>, max_steps: i64) {
    let n = r.act.len();
    let mut start = 0;
    while start < n {
        let m = LANES.min(n - start);
        let mut s = [[0.0f64; LANES]; 4];
        let mut torque = [0.0f64; LANES];
        let mut ok = true;
        for j in 0..m {
            let i = start + j;
            for (k, sv) in s.iter_mut().enumerate() {
                sv[j] = r.st[4 * i + k];
                ok &= sv[j].abs() < 1e4;
            }
            // `act` was checked to lie in 0..3 (skipped rows may hold anything).
            torque[j] = p.torques[r.act[i].clamp(0, 2) as usize];
        }
        let (ns, o, t) = step_fast(p, &s, &torque);
        for j in 0..m {
            let i = start + j;
            if r.sk[i] {
                continue;
            }
            let mut x = [ns[0][j], ns[1][j], ns[2][j], ns[3][j]];
            let mut oj = [o[0][j], o[1][j], o[2][j], o[3][j], o[4][j], o[5][j]];
            let mut tj = t[j];
            if !(ok && (-PI..=PI).contains(&x[0]) && (-PI..=PI).contains(&x[1])) {
                // Out of the fast path's range: this row exactly as Gymnasium steps it.
                x = step(p, [s[0][j], s[1][j], s[2][j], s[3][j]], torque[j]);
                (oj, tj) = observe(x);
            }
            r.st[4 * i..4 * i + 4].copy_from_slice(&x);
            r.ob[6 * i..6 * i + 6].copy_from_slice(&oj);
            r.rw[i] = if tj { 0.0 } else { -1.0 };
            r.te[i] = tj;
            r.sp[i] += 1;
            r.tr[i] = r.sp[i] >= max_steps;
        }
        start += m;
    }
}

/// [`fast_rows`]'s signature, as a function pointer to one of its builds.
type FastRows = unsafe fn(&Params, Rows<'_>, i64);

/// A build of [`fast_rows`] with the target features `$feat` (a function with target features
/// is `unsafe` to call through [`FastRows`]: the CPU must have them).
macro_rules! fast_rows_build {
    ($(#[$doc:meta])* $name:ident, $($feat:literal)?) => {
        $(#[$doc])*
        $(#[cfg(target_arch = "x86_64")] #[target_feature(enable = $feat)])?
        fn $name(p: &Params, rows: Rows<'_>, max_steps: i64) {
            fast_rows(p, rows, max_steps)
        }
    };
}

fast_rows_build!(
    /// [`fast_rows`] for the target's baseline (SSE2 on x86-64: 2 lanes per instruction).
    fast_rows_baseline,
);
fast_rows_build!(
    /// [`fast_rows`] compiled for AVX2 (4 lanes per instruction).
    fast_rows_avx2, "avx2"
);
fast_rows_build!(
    /// [`fast_rows`] compiled for AVX-512 (8 lanes per instruction).
    fast_rows_avx512, "avx512f,avx512dq,avx512vl"
);

/// The widest instruction set the fast path may use (`simd=` of [`AcrobotDynamics`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Simd {
    /// AVX-512 or AVX2 when the CPU has them (the default).
    Best,
    /// AVX2 at most (to test that build on an AVX-512 machine).
    Avx2,
    /// The target's baseline (SSE2 on x86-64).
    Baseline,
}

/// `elbow._elbow.AcrobotDynamics(m1, m2, l1, lc1, lc2, i1, i2, g, max_vel1, max_vel2, dt,
/// book, torques, fast=False, simd="best")`: the settings of one Gymnasium acrobot (see
/// [`Params`]), fixed when built. `simd` (`"best"`, `"avx2"`, `"baseline"`) caps the
/// instruction set of the fast path; all give the same results to a few ulps (tested).
#[pyclass(frozen, module = "elbow._elbow")]
pub struct AcrobotDynamics {
    p: Params,
    fast: bool,
    simd: Simd,
}

#[pymethods]
impl AcrobotDynamics {
    #[new]
    #[pyo3(signature = (m1, m2, l1, lc1, lc2, i1, i2, g, max_vel1, max_vel2, dt, book, torques, fast=false, simd="best"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        m1: f64,
        m2: f64,
        l1: f64,
        lc1: f64,
        lc2: f64,
        i1: f64,
        i2: f64,
        g: f64,
        max_vel1: f64,
        max_vel2: f64,
        dt: f64,
        book: bool,
        torques: [f64; 3],
        fast: bool,
        simd: &str,
    ) -> PyResult<AcrobotDynamics> {
        let simd = match simd {
            "best" => Simd::Best,
            "avx2" => Simd::Avx2,
            "baseline" => Simd::Baseline,
            other => {
                return Err(value_error(format!(
                    "simd must be 'best', 'avx2' or 'baseline', got '{other}'"
                )))
            }
        };
        let p = Params::new(Params {
            m1,
            m2,
            l1,
            lc1,
            lc2,
            i1,
            i2,
            g,
            max_vel1,
            max_vel2,
            dt,
            book,
            torques,
            sq: [0.0; 3],
        });
        if !(p.dt.is_finite() && p.dt > 0.0) {
            return Err(value_error(format!(
                "invalid setting dt = {}: time step must be finite and > 0 (s)",
                p.dt
            )));
        }
        Ok(AcrobotDynamics { p, fast, simd })
    }

    /// One step of one acrobot from `state` (θ1, θ2, θ̇1, θ̇2) with discrete `action`:
    /// `(observation float32[6], new state, terminated)`.
    fn step<'py>(
        &self,
        py: Python<'py>,
        state: [f64; 4],
        action: i64,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, [f64; 4], bool)> {
        let p = &self.p;
        let torque = usize::try_from(action)
            .ok()
            .and_then(|a| p.torques.get(a).copied())
            .ok_or_else(|| value_error(format!("action must be 0, 1 or 2, got {action}")))?;
        let ns = step(p, state, torque);
        let (ob, term) = observe(ns);
        Ok((PyArray1::from_slice(py, &ob), ns, term))
    }

    /// One step of `N` acrobots in place. Rows with `skip[i]` are left alone (the caller resets
    /// them). Each stepped row: new `state`, `obs`, `reward` (−1, or 0 when terminated),
    /// `terminated`, `steps += 1`, `truncated = steps ≥ max_steps`.
    #[allow(clippy::too_many_arguments)]
    fn vec_step(
        &self,
        py: Python<'_>,
        mut state: PyReadwriteArray2<'_, f64>,
        actions: PyReadonlyArray1<'_, i64>,
        skip: PyReadonlyArray1<'_, bool>,
        mut obs: PyReadwriteArray2<'_, f32>,
        mut reward: PyReadwriteArray1<'_, f64>,
        mut terminated: PyReadwriteArray1<'_, bool>,
        mut truncated: PyReadwriteArray1<'_, bool>,
        mut steps: PyReadwriteArray1<'_, i64>,
        max_steps: i64,
    ) -> PyResult<()> {
        let p = self.p;
        let bad = || value_error("vec_step: arrays must be C-contiguous with matching N");
        let st = state.as_slice_mut().map_err(|_| bad())?;
        let n = st.len() / 4;
        let act = actions.as_slice().map_err(|_| bad())?;
        let sk = skip.as_slice().map_err(|_| bad())?;
        let ob = obs.as_slice_mut().map_err(|_| bad())?;
        let rw = reward.as_slice_mut().map_err(|_| bad())?;
        let te = terminated.as_slice_mut().map_err(|_| bad())?;
        let tr = truncated.as_slice_mut().map_err(|_| bad())?;
        let sp = steps.as_slice_mut().map_err(|_| bad())?;
        if [
            act.len(),
            sk.len(),
            ob.len() / 6,
            rw.len(),
            te.len(),
            tr.len(),
            sp.len(),
        ]
        .iter()
        .any(|&l| l != n)
            || ob.len() != 6 * n
            || st.len() != 4 * n
        {
            return Err(bad());
        }
        if let Some(a) = act
            .iter()
            .zip(sk)
            .find(|(a, s)| !**s && !(0..3).contains(*a))
        {
            return Err(value_error(format!(
                "action must be 0, 1 or 2, got {}",
                a.0
            )));
        }
        py.detach(|| {
            let exact = |r: Rows<'_>| {
                for i in 0..r.act.len() {
                    if r.sk[i] {
                        continue;
                    }
                    let s = [
                        r.st[4 * i],
                        r.st[4 * i + 1],
                        r.st[4 * i + 2],
                        r.st[4 * i + 3],
                    ];
                    // `act` was checked to lie in 0..3 above.
                    let ns = step(&p, s, p.torques[r.act[i] as usize]);
                    r.st[4 * i..4 * i + 4].copy_from_slice(&ns);
                    let (o, t) = observe(ns);
                    r.ob[6 * i..6 * i + 6].copy_from_slice(&o);
                    r.rw[i] = if t { 0.0 } else { -1.0 };
                    r.te[i] = t;
                    r.sp[i] += 1;
                    r.tr[i] = r.sp[i] >= max_steps;
                }
            };
            let fast = self.fast;
            let mut build: FastRows = fast_rows_baseline;
            #[cfg(target_arch = "x86_64")]
            if self.simd != Simd::Baseline && std::is_x86_feature_detected!("avx2") {
                build = fast_rows_avx2;
            }
            #[cfg(target_arch = "x86_64")]
            if self.simd == Simd::Best
                && std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512dq")
                && std::is_x86_feature_detected!("avx512vl")
            {
                build = fast_rows_avx512;
            }
            let run = |rows: Rows<'_>| {
                if !fast {
                    return exact(rows);
                }
                // SAFETY: `build` is the baseline build, or one whose target features the CPU
                // was just found to have.
                #[allow(unsafe_code)]
                unsafe {
                    build(&p, rows, max_steps)
                };
            };
            let rows = |(st, act, sk, ob, rw, te, tr, sp)| Rows {
                st,
                act,
                sk,
                ob,
                rw,
                te,
                tr,
                sp,
            };
            if n < 2 * ROWS {
                run(rows((st, act, sk, ob, rw, te, tr, sp)));
            } else {
                (
                    st.par_chunks_mut(4 * ROWS),
                    act.par_chunks(ROWS),
                    sk.par_chunks(ROWS),
                    ob.par_chunks_mut(6 * ROWS),
                    rw.par_chunks_mut(ROWS),
                    te.par_chunks_mut(ROWS),
                    tr.par_chunks_mut(ROWS),
                    sp.par_chunks_mut(ROWS),
                )
                    .into_par_iter()
                    .for_each(|c| run(rows(c)));
            }
        });
        Ok(())
    }
}

/// `[x**2 for x in xs]` as [`sq`] computes it (for the test that it equals Python's).
#[pyfunction]
fn _python_square(xs: Vec<f64>) -> Vec<f64> {
    xs.into_iter().map(sq).collect()
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<AcrobotDynamics>()?;
    m.add_function(wrap_pyfunction!(_python_square, m)?)?;
    Ok(())
}
