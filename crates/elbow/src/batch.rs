//! Many arms' states at once, as a struct of arrays, in loops the compiler vectorises.
//!
//! The scalar functions evaluate one state in ~20 ns, most of it in `sin`/`cos` and one
//! division. Here the same closed forms run over contiguous arrays with a branch-free
//! `sin_cos` ([`crate::trig`]), so that each instruction handles several states (two with
//! SSE2, four with AVX2 when built with `-C target-cpu=native`). Results equal the scalar
//! functions' to a few ulps (tested).
//!
//! ```
//! use elbow::{batch::{Batch, forward_dynamics}, Arm};
//! let arm = Arm::default();
//! let mut x = Batch::zeros(1000);
//! x.q1.iter_mut().enumerate().for_each(|(i, q)| *q = i as f64 * 1e-3);
//! let (tau1, tau2) = (vec![0.0; 1000], vec![0.0; 1000]);
//! let (mut a1, mut a2) = (vec![0.0; 1000], vec![0.0; 1000]);
//! forward_dynamics(&arm, &x, &tau1, &tau2, &mut a1, &mut a2)?;
//! # Ok::<(), elbow::Error>(())
//! ```

use crate::arm::Arm;
use crate::compat::gymnasium::{bound, observe, Acrobot, Rows};
use crate::error::{Error, Result};
use crate::simd::Level;
pub use crate::simd::Simd;
use crate::trig::{sin_cos_reduced, FAST_RANGE};
use std::f64::consts::PI;

/// States of `n` arms (same parameters), one array per component (rad, rad/s).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Batch {
    /// `q1` of each arm.
    pub q1: Vec<f64>,
    /// `q2` of each arm.
    pub q2: Vec<f64>,
    /// `q̇1` of each arm.
    pub qd1: Vec<f64>,
    /// `q̇2` of each arm.
    pub qd2: Vec<f64>,
}

impl Batch {
    /// `n` arms at rest at `q = 0`.
    pub fn zeros(n: usize) -> Batch {
        Batch {
            q1: vec![0.0; n],
            q2: vec![0.0; n],
            qd1: vec![0.0; n],
            qd2: vec![0.0; n],
        }
    }
    /// Number of arms.
    pub fn len(&self) -> usize {
        self.q1.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.q1.is_empty()
    }
    fn check(&self, others: &[usize]) -> Result<usize> {
        let n = self.q1.len();
        let lens = [self.q2.len(), self.qd1.len(), self.qd2.len()];
        if lens.iter().chain(others).any(|&l| l != n) {
            return Err(Error::InvalidSetting {
                name: "batch length",
                value: n as f64,
                rule: "every array of a batch (states, torques, outputs) must have the same length",
            });
        }
        Ok(n)
    }
}

/// One state's forward dynamics, for the vectorised loops: `sin_cos_reduced` requires
/// `|q| < FAST_RANGE`, which the callers check once per batch.
///
/// This repeats the closed form of [`crate::dynamics::forward_dynamics_unchecked`] on purpose:
/// sharing one body between the two (measured) slowed the scalar RK4 loop from 61 to 81 µs per
/// 1024 states. `batch_forward_dynamics_equals_scalar` keeps the copies equal to 1e-13.
/// Viscous friction only: an arm with Coulomb friction (an `atan` per joint, which does not
/// vectorise) takes the scalar path ([`vector_path`]).
#[inline(always)]
fn fd_one(arm: &Arm, q1: f64, q2: f64, w1: f64, w2: f64, t1: f64, t2: f64) -> (f64, f64) {
    let k = &arm.k;
    let b = arm.friction();
    let (s1, c1) = sin_cos_reduced(q1);
    let (s2, c2) = sin_cos_reduced(q2);
    let c12 = c1 * c2 - s1 * s2;
    let h = k.b * s2;
    let bc = k.b * c2;
    let t2g = k.g2 * c12;
    let r1 = t1 + h * (2.0 * w1 * w2 + w2 * w2) - k.g1 * c1 - t2g - b[0] * w1;
    let r2 = t2 - h * w1 * w1 - t2g - b[1] * w2;
    let m11 = k.a + 2.0 * bc;
    let m12 = k.e + bc;
    let m12_abs = bc + k.r;
    let inv_det = 1.0 / (k.p1 * k.d - m12_abs * m12_abs);
    (
        (k.d * r1 - m12 * r2) * inv_det,
        (m11 * r2 - m12 * r1) * inv_det,
    )
}

/// Whether to run the AVX2 build of a loop: allowed by `simd`, and the CPU has it
/// ([`Level::detect`], the crate's one feature test).
#[cfg(target_arch = "x86_64")]
#[inline]
fn use_avx2(simd: Simd) -> bool {
    Level::detect_up_to_avx2(simd) == Level::Avx2
}

/// Whether the vectorised loops apply: no Coulomb friction, every angle in the fast range.
fn vector_path(arm: &Arm, x: &Batch) -> bool {
    !arm.has_coulomb() && in_fast_range(&x.q1) && in_fast_range(&x.q2)
}

fn in_fast_range(xs: &[f64]) -> bool {
    // A NaN fails the comparison too, and goes to the scalar path.
    xs.iter().fold(true, |ok, x| ok & (x.abs() < FAST_RANGE))
}

/// Forward dynamics for every arm of the batch: `qdd1[i], qdd2[i]` (rad/s²) from state `i`
/// and torques `tau1[i], tau2[i]` (N·m). Same equation as
/// [`crate::dynamics::forward_dynamics_unchecked`].
///
/// Errors: arrays of different lengths. Angles beyond the fast range or non-finite values
/// are handled by the scalar code (non-finite in, non-finite out).
pub fn forward_dynamics(
    arm: &Arm,
    x: &Batch,
    tau1: &[f64],
    tau2: &[f64],
    qdd1: &mut [f64],
    qdd2: &mut [f64],
) -> Result<()> {
    forward_dynamics_with(Simd::Best, arm, x, tau1, tau2, qdd1, qdd2)
}

/// [`forward_dynamics`] with a choice of instruction set.
pub fn forward_dynamics_with(
    simd: Simd,
    arm: &Arm,
    x: &Batch,
    tau1: &[f64],
    tau2: &[f64],
    qdd1: &mut [f64],
    qdd2: &mut [f64],
) -> Result<()> {
    let n = x.check(&[tau1.len(), tau2.len(), qdd1.len(), qdd2.len()])?;
    if !vector_path(arm, x) {
        for i in 0..n {
            let a = crate::dynamics::forward_dynamics_unchecked(
                arm,
                [x.q1[i], x.q2[i]],
                [x.qd1[i], x.qd2[i]],
                [tau1[i], tau2[i]],
            );
            qdd1[i] = a[0];
            qdd2[i] = a[1];
        }
        return Ok(());
    }
    #[cfg(target_arch = "x86_64")]
    if use_avx2(simd) {
        // SAFETY: `fd_loop_avx2` only needs AVX2, which the CPU was just found to have.
        #[allow(
            unsafe_code,
            reason = "calls a #[target_feature] build after detection"
        )]
        unsafe {
            fd_loop_avx2(arm, x, tau1, tau2, qdd1, qdd2)
        };
        return Ok(());
    }
    fd_loop(arm, x, tau1, tau2, qdd1, qdd2);
    Ok(())
}

/// The loop body, inlined into each instruction-set variant below.
#[inline(always)]
fn fd_loop(arm: &Arm, x: &Batch, tau1: &[f64], tau2: &[f64], qdd1: &mut [f64], qdd2: &mut [f64]) {
    let n = x.q1.len();
    let (q1, q2, w1, w2) = (&x.q1[..n], &x.q2[..n], &x.qd1[..n], &x.qd2[..n]);
    let (t1, t2) = (&tau1[..n], &tau2[..n]);
    let (o1, o2) = (&mut qdd1[..n], &mut qdd2[..n]);
    for i in 0..n {
        let (a, b) = fd_one(arm, q1[i], q2[i], w1[i], w2[i], t1[i], t2[i]);
        o1[i] = a;
        o2[i] = b;
    }
}

/// [`fd_loop`] compiled for 4-wide AVX2 vectors (the default target has only SSE2's two).
/// No FMA: the results stay bit-identical to the SSE2 loop's.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn fd_loop_avx2(
    arm: &Arm,
    x: &Batch,
    tau1: &[f64],
    tau2: &[f64],
    qdd1: &mut [f64],
    qdd2: &mut [f64],
) {
    fd_loop(arm, x, tau1, tau2, qdd1, qdd2)
}

const CHUNK: usize = 64;

/// One classic RK4 step of `dt` (s) for every arm, in place, torques held over the step.
/// Equal to [`crate::integrate::rk4`] with [`crate::dynamics::forward_dynamics_unchecked`]
/// per arm. Works in chunks on the stack: allocates nothing.
pub fn step_rk4(arm: &Arm, x: &mut Batch, tau1: &[f64], tau2: &[f64], dt: f64) -> Result<()> {
    step_rk4_with(Simd::Best, arm, x, tau1, tau2, dt)
}

/// [`step_rk4`] with a choice of instruction set.
pub fn step_rk4_with(
    simd: Simd,
    arm: &Arm,
    x: &mut Batch,
    tau1: &[f64],
    tau2: &[f64],
    dt: f64,
) -> Result<()> {
    let n = x.check(&[tau1.len(), tau2.len()])?;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidSetting {
            name: "dt",
            value: dt,
            rule: "time step must be finite and > 0 (s)",
        });
    }
    let fast = vector_path(arm, x);
    let mut start = 0;
    while start < n {
        let m = CHUNK.min(n - start);
        let r = start..start + m;
        let (q1, q2) = (&mut x.q1[r.clone()], &mut x.q2[r.clone()]);
        let (w1, w2) = (&mut x.qd1[r.clone()], &mut x.qd2[r.clone()]);
        let (t1, t2) = (&tau1[r.clone()], &tau2[r]);
        if fast {
            #[cfg(target_arch = "x86_64")]
            if use_avx2(simd) {
                // SAFETY: `rk4_chunk_avx2` only needs AVX2, which the CPU was just found to have.
                #[allow(
                    unsafe_code,
                    reason = "calls a #[target_feature] build after detection"
                )]
                unsafe {
                    rk4_chunk_avx2(arm, q1, q2, w1, w2, t1, t2, dt)
                };
                start += m;
                continue;
            }
            rk4_chunk(arm, q1, q2, w1, w2, t1, t2, dt);
        } else {
            for i in 0..m {
                let s = crate::integrate::rk4(
                    &mut |_, s: &crate::State| {
                        crate::dynamics::forward_dynamics_unchecked(arm, s.q, s.qd, [t1[i], t2[i]])
                    },
                    0.0,
                    &crate::State::new([q1[i], q2[i]], [w1[i], w2[i]]),
                    dt,
                );
                (q1[i], q2[i], w1[i], w2[i]) = (s.q[0], s.q[1], s.qd[0], s.qd[1]);
            }
        }
        start += m;
    }
    Ok(())
}

/// [`rk4_chunk`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn rk4_chunk_avx2(
    arm: &Arm,
    q1: &mut [f64],
    q2: &mut [f64],
    w1: &mut [f64],
    w2: &mut [f64],
    t1: &[f64],
    t2: &[f64],
    dt: f64,
) {
    rk4_chunk(arm, q1, q2, w1, w2, t1, t2, dt)
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn rk4_chunk(
    arm: &Arm,
    q1: &mut [f64],
    q2: &mut [f64],
    w1: &mut [f64],
    w2: &mut [f64],
    t1: &[f64],
    t2: &[f64],
    dt: f64,
) {
    let m = q1.len();
    let (q2, w1, w2, t1, t2) = (&mut q2[..m], &mut w1[..m], &mut w2[..m], &t1[..m], &t2[..m]);
    // Stage derivatives: k = (q̇, q̈) per arm; accumulate the weighted sum as we go.
    let mut acc = [[0.0f64; CHUNK]; 4];
    let mut kq = [[0.0f64; CHUNK]; 2]; // rates of the current stage
    let mut ka = [[0.0f64; CHUNK]; 2]; // accelerations of the current stage
    let h2 = 0.5 * dt;
    for stage in 0..4 {
        let (c, w) = match stage {
            0 => (0.0, 1.0),
            1 => (h2, 2.0),
            2 => (h2, 2.0),
            _ => (dt, 1.0),
        };
        for i in 0..m {
            // Stage state x0 + c·k_prev (k_prev = 0 at stage 0).
            let (p1, p2) = (q1[i] + c * kq[0][i], q2[i] + c * kq[1][i]);
            let (v1, v2) = (w1[i] + c * ka[0][i], w2[i] + c * ka[1][i]);
            let (a1, a2) = fd_one(arm, p1, p2, v1, v2, t1[i], t2[i]);
            kq[0][i] = v1;
            kq[1][i] = v2;
            ka[0][i] = a1;
            ka[1][i] = a2;
            acc[0][i] += w * v1;
            acc[1][i] += w * v2;
            acc[2][i] += w * a1;
            acc[3][i] += w * a2;
        }
    }
    let s = dt / 6.0;
    for i in 0..m {
        q1[i] += s * acc[0][i];
        q2[i] += s * acc[1][i];
        w1[i] += s * acc[2][i];
        w2[i] += s * acc[3][i];
    }
}

// Gymnasium's Acrobot-v1, many envs at once (the fast path of
// `compat::gymnasium::Acrobot::step_rows`).
//
// The same equations as `Acrobot::step` in an order the compiler vectorises, so this is a
// second copy of those equations on purpose: the exact one must keep Python's order of
// operations (libm calls, `pow`, four divisions) and cannot vectorise. The tests
// `fast_rows_agree_with_exact_steps` (crates/elbow/tests/gymnasium.rs) and
// `test_fast_step_agrees_with_exact_over_the_state_space` (elbow-py) pin the copy to it.

/// Envs per vectorised group of the Acrobot fast path: enough independent lanes (4 AVX-512
/// or 8 AVX2 registers per value) that the CPU overlaps the long dependency chain of one
/// RK4 step (measured: 32 lanes ran 24% faster per env step than 8).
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
        (s[i], c[i]) = sin_cos_reduced(x[i]);
    }
    (s, c)
}

/// `AcrobotEnv._dsdt` over a group, in fast arithmetic (see [`acrobot_step_group`]).
#[inline(always)]
fn acrobot_dsdt_v(a: &Acrobot, s: &[V; 4], tau: &V) -> [V; 4] {
    let p = a.params();
    let (m1, m2, l1, lc1, lc2, i1, i2, g) = (p.m1, p.m2, p.l1, p.lc1, p.lc2, p.i1, p.i2, p.g);
    let [lc1_2, l1_2, lc2_2] = a.sq;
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
        let r = tau[i] - extra - phi2;
        let inv = 1.0 / (d1 * m22 - d2 * d2);
        dd2[i] = (d1 * r + d2 * phi1) * inv;
        dd1[i] = -(m22 * phi1 + d2 * r) * inv;
    }
    [*w1, *w2, dd1, dd2]
}

/// New states, observations and terminations of a group.
type GroupStep = ([V; 4], [[f32; LANES]; 6], [bool; LANES]);

/// One step of a group in fast arithmetic: the same equations as `Acrobot::step` and
/// `observe` with the library's branch-free `sin_cos` (fdlibm kernels, within an ulp or two
/// of libm's), `x*x` for `x**2` and the angle sums by the addition theorems, so that the
/// compiler vectorises it. The angle wrap folds once (exact for `|θ| ≤ 3π`;
/// [`acrobot_rows`] finishes larger ones as Gymnasium does).
#[inline(always)]
fn acrobot_step_group(a: &Acrobot, s: &[V; 4], tau: &V) -> GroupStep {
    let p = a.params();
    let dt = p.dt;
    let dt2 = dt / 2.0;
    let add = |y: &[V; 4], h: f64, k: &[V; 4]| -> [V; 4] {
        let mut out = [[0.0; LANES]; 4];
        for (j, o) in out.iter_mut().enumerate() {
            *o = lanes(|i| y[j][i] + h * k[j][i]);
        }
        out
    };
    let k1 = acrobot_dsdt_v(a, s, tau);
    let k2 = acrobot_dsdt_v(a, &add(s, dt2, &k1), tau);
    let k3 = acrobot_dsdt_v(a, &add(s, dt2, &k2), tau);
    let k4 = acrobot_dsdt_v(a, &add(s, dt, &k3), tau);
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
    let (ob, term) = acrobot_observe_group(&ns);
    (ns, ob, term)
}

/// `observe` over a group, with the addition theorem for `cos(θ1 + θ2)`.
#[inline(always)]
fn acrobot_observe_group(ns: &[V; 4]) -> ([[f32; LANES]; 6], [bool; LANES]) {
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
    (ob, term)
}

/// The fast path over whole rows, [`LANES`] envs at a time (see [`acrobot_step_group`]). A
/// group whose state is not finite and small (`|θ|`, `|θ̇| < 1e4`) takes the exact path
/// instead, where the branch-free `sin_cos` would be out of its range.
#[inline(always)]
fn acrobot_rows(a: &Acrobot, mut r: Rows<'_>, max_steps: i64) {
    let n = r.action.len();
    let mut start = 0;
    while start < n {
        let m = LANES.min(n - start);
        let mut s = [[0.0f64; LANES]; 4];
        let mut torque = [0.0f64; LANES];
        let mut ok = true;
        for j in 0..m {
            let i = start + j;
            for (k, sv) in s.iter_mut().enumerate() {
                sv[j] = r.state[4 * i + k];
                ok &= sv[j].abs() < 1e4;
            }
            // Actions were checked to lie in 0..3 (skipped rows may hold anything).
            torque[j] = a.params().torques[r.action[i].clamp(0, 2) as usize];
        }
        let (ns, o, t) = acrobot_step_group(a, &s, &torque);
        for j in 0..m {
            let i = start + j;
            if r.skip[i] {
                continue;
            }
            let mut x = [ns[0][j], ns[1][j], ns[2][j], ns[3][j]];
            let mut obs = ([o[0][j], o[1][j], o[2][j], o[3][j], o[4][j], o[5][j]], t[j]);
            if !(ok && (-PI..=PI).contains(&x[0]) && (-PI..=PI).contains(&x[1])) {
                // Out of the fast path's range: this row exactly as Gymnasium steps it.
                x = a.step([s[0][j], s[1][j], s[2][j], s[3][j]], torque[j]);
                obs = observe(x);
            }
            r.finish(i, x, obs, max_steps);
        }
        start += m;
    }
}

/// [`acrobot_rows`] compiled for AVX2 (4 lanes per instruction).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn acrobot_rows_avx2(a: &Acrobot, rows: Rows<'_>, max_steps: i64) {
    acrobot_rows(a, rows, max_steps)
}

/// [`acrobot_rows`] compiled for AVX-512 (8 lanes per instruction).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
fn acrobot_rows_avx512(a: &Acrobot, rows: Rows<'_>, max_steps: i64) {
    acrobot_rows(a, rows, max_steps)
}

/// Gymnasium's Acrobot-v1 step of every row not skipped, in the vectorised arithmetic of
/// [`crate::compat::gymnasium::Arithmetic::Fast`], with at most the instructions `simd`
/// allows. Rows must be checked ([`Rows::check`]); call it through
/// [`Acrobot::step_rows`], which does.
pub(crate) fn acrobot_v1_rows(a: &Acrobot, rows: Rows<'_>, max_steps: i64, simd: Simd) {
    match Level::detect(simd) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `acrobot_rows_avx512` needs AVX-512 F/DQ/VL, which `Level::detect` found.
        #[allow(
            unsafe_code,
            reason = "calls a #[target_feature] build after detection"
        )]
        Level::Avx512 => unsafe { acrobot_rows_avx512(a, rows, max_steps) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `acrobot_rows_avx2` needs AVX2, which `Level::detect` found.
        #[allow(
            unsafe_code,
            reason = "calls a #[target_feature] build after detection"
        )]
        Level::Avx2 => unsafe { acrobot_rows_avx2(a, rows, max_steps) },
        _ => acrobot_rows(a, rows, max_steps),
    }
}
