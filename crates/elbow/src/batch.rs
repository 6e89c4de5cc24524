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
use crate::error::{Error, Result};
use crate::trig::{sin_cos_reduced, FAST_RANGE};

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

/// Whether to run the AVX2 build of a loop: asked for, and the CPU has it.
#[cfg(target_arch = "x86_64")]
#[inline]
fn use_avx2(simd: Simd) -> bool {
    simd == Simd::Best && std::is_x86_feature_detected!("avx2")
}

/// Whether the vectorised loops apply: no Coulomb friction, every angle in the fast range.
fn vector_path(arm: &Arm, x: &Batch) -> bool {
    !arm.has_coulomb() && in_fast_range(&x.q1) && in_fast_range(&x.q2)
}

fn in_fast_range(xs: &[f64]) -> bool {
    // A NaN fails the comparison too, and goes to the scalar path.
    xs.iter().fold(true, |ok, x| ok & (x.abs() < FAST_RANGE))
}

/// Which vector instructions the batch loops may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simd {
    /// The widest the CPU has, found at run time (AVX2 on most x86-64 today).
    Best,
    /// Only what the build target guarantees (SSE2 on x86-64): the baseline, and what the
    /// tests compare the dispatched code with.
    Portable,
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
        #[allow(unsafe_code)]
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
                #[allow(unsafe_code)]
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
