//! Time-varying LQR along a plan, handing over to an LQR when the plan ends.
//!
//! ```text
//! along the plan (x_k, τ_k), k = 0 … N−1, knots dt apart, A_k = ∂Φ/∂x, B_k = ∂Φ/∂τ (exact):
//!   S_N = Q_f
//!   K_k = (R + B_kᵀ S_{k+1} B_k)⁻¹ B_kᵀ S_{k+1} A_k
//!   S_k = Q + A_kᵀ S_{k+1} (A_k − B_k K_k)
//! law:  τ = τ_k − K_k (x − x_r(t))   for t in [t_k, t_{k+1})   (angle errors wrapped)
//!       x_r(t) = x_k + (t − t_k)/dt (x_{k+1} − x_k)
//!       τ = the hand-over LQR's law after t_N
//! ```
//! A passive joint's column of `B_k` is zeroed, so its row of `K_k` is exactly zero (the
//! simulator gives it no torque anyway). Without `Q_f` the hand-over LQR's cost-to-go `S` is
//! the final weight, so that the finite-horizon gains join the LQR's smoothly.

// Index loops mirror the matrix formulas they compute.
#![allow(clippy::needless_range_loop)]

use crate::arm::Arm;
use crate::control::Controller;
use crate::derivatives::step;
use crate::error::{Error, Result};
use crate::linalg::{Mat2, Vec2};
use crate::lqr::{wrap, LqrDesign, Mat2x4, Mat4};
use crate::plan::{Problem, Solution};
use crate::statespace::State;

/// The finite-horizon weights: `Q = diag(q)`, `R = diag(r)` (a passive joint's `r` unused),
/// `Q_f = diag(final)` or, when `None`, the hand-over LQR's `S`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TvlqrWeights {
    /// State weights on `(q1, q2, q̇1, q̇2)`, each `≥ 0`.
    pub q: [f64; 4],
    /// Torque weights, each `> 0` at a motor.
    pub r: Vec2,
    /// Final weights, each `≥ 0`.
    pub terminal: Option<[f64; 4]>,
}

/// A plan followed with time-varying LQR gains (module docs).
#[derive(Debug, Clone)]
pub struct Tvlqr {
    dt: f64,
    states: Vec<State>,
    torques: Vec<Vec2>,
    gains: Vec<Mat2x4>,
    handover: Option<LqrDesign>,
}

impl Tvlqr {
    /// Gains by the finite-horizon Riccati recursion along `plan` (the solution of
    /// `problem`), then `handover` after the plan.
    ///
    /// Errors: [`Error::InvalidSetting`] for bad weights, a plan that does not fit the
    /// problem, or neither a final weight nor a hand-over LQR; [`Error::Singular`] when
    /// `R + Bᵀ S B` cannot be inverted.
    pub fn along(
        problem: &Problem,
        plan: &Solution,
        weights: &TvlqrWeights,
        handover: Option<LqrDesign>,
    ) -> Result<Tvlqr> {
        let arm = problem.arm();
        check_weights(arm, weights)?;
        let n = problem.knots();
        if plan.states.len() != n + 1 || plan.torques.len() != n {
            return Err(Error::InvalidSetting {
                name: "plan",
                value: plan.states.len() as f64,
                rule: "must have knots + 1 states and knots torques",
            });
        }
        let mut s: Mat4 =
            match (weights.terminal, &handover) {
                (Some(f), _) => diag4(f),
                (None, Some(h)) => *h.s(),
                (None, None) => return Err(Error::InvalidSetting {
                    name: "final",
                    value: f64::NAN,
                    rule:
                        "give final weights or a hand-over LQR (whose S is then the final weight)",
                }),
            };
        let q = diag4(weights.q);
        let mut gains = vec![[[0.0; 4]; 2]; n];
        for k in (0..n).rev() {
            let (_, j) = step(
                arm,
                problem.integrator(),
                &plan.states[k],
                plan.torques[k],
                problem.dt(),
            )?;
            let mut b = j.b;
            for (i, act) in arm.actuated().iter().enumerate() {
                if !act {
                    b.iter_mut().for_each(|row| row[i] = 0.0);
                }
            }
            let (kk, s_next) = riccati_step(&j.a, &b, &q, weights.r, &s, plan.states[k].q)?;
            gains[k] = kk;
            s = s_next;
        }
        Ok(Tvlqr {
            dt: problem.dt(),
            states: plan.states.clone(),
            torques: plan.torques.clone(),
            gains,
            handover,
        })
    }

    /// A plan with gains already computed (a `trajectory.csv`, or iLQR's own gains):
    /// `states` has one more entry than `torques` and `gains`.
    ///
    /// Errors: [`Error::InvalidSetting`] when the lengths disagree, `dt` is not > 0, or a
    /// value is not finite.
    pub fn from_parts(
        dt: f64,
        states: Vec<State>,
        torques: Vec<Vec2>,
        gains: Vec<Mat2x4>,
        handover: Option<LqrDesign>,
    ) -> Result<Tvlqr> {
        let bad = |value, rule| {
            Err(Error::InvalidSetting {
                name: "trajectory",
                value,
                rule,
            })
        };
        if !(dt.is_finite() && dt > 0.0) {
            return bad(dt, "knot spacing must be finite and > 0 (s)");
        }
        if states.is_empty() || torques.len() + 1 != states.len() || gains.len() != torques.len() {
            return bad(
                states.len() as f64,
                "needs N + 1 states and N torques and gains",
            );
        }
        let finite = states.iter().all(State::is_finite)
            && torques.iter().flatten().all(|v| v.is_finite())
            && gains.iter().flatten().flatten().all(|v| v.is_finite());
        if !finite {
            return bad(f64::NAN, "every state, torque and gain must be finite");
        }
        Ok(Tvlqr {
            dt,
            states,
            torques,
            gains,
            handover,
        })
    }

    /// The gains `K_k` (2×4 each; N·m per rad, per rad/s).
    pub fn gains(&self) -> &[Mat2x4] {
        &self.gains
    }

    /// The plan's duration `N dt` (s): the hand-over time.
    pub fn duration(&self) -> f64 {
        self.torques.len() as f64 * self.dt
    }

    /// The knot whose interval holds `t`, or `None` past the plan.
    #[inline]
    fn knot(&self, t: f64) -> Option<usize> {
        // A small margin: control instants land on knots up to rounding of t.
        let k = (t / self.dt + 1e-6).floor();
        (k >= 0.0 && (k as usize) < self.torques.len()).then_some(k as usize)
    }
}

/// `τ_k − K_k (x − x_k)`, angle errors wrapped.
#[inline]
pub(crate) fn follow(xk: &State, uk: Vec2, kk: &Mat2x4, x: &State) -> Vec2 {
    let dx = [
        wrap(x.q[0] - xk.q[0]),
        wrap(x.q[1] - xk.q[1]),
        x.qd[0] - xk.qd[0],
        x.qd[1] - xk.qd[1],
    ];
    [0, 1].map(|i| uk[i] - (0..4).map(|j| kk[i][j] * dx[j]).sum::<f64>())
}

impl Controller for Tvlqr {
    fn torque(&self, _: &Arm, t: f64, x: &State, _: Vec2) -> Result<Vec2> {
        match (self.knot(t), &self.handover) {
            (Some(k), _) => {
                // Between knots the reference state is interpolated linearly (exact at the
                // knots, where a controller running at the plan's own rate samples it).
                let s = (t / self.dt - k as f64).clamp(0.0, 1.0);
                let (a, b) = (self.states[k].to_array(), self.states[k + 1].to_array());
                let xr = State::from_array(std::array::from_fn(|i| a[i] + s * (b[i] - a[i])));
                Ok(follow(&xr, self.torques[k], &self.gains[k], x))
            }
            (None, Some(lqr)) => Ok(lqr.torque(x)),
            (None, None) => {
                let n = self.torques.len();
                Ok(follow(
                    &self.states[n],
                    self.torques[n - 1],
                    &self.gains[n - 1],
                    x,
                ))
            }
        }
    }
    fn joint_reference(&self, _: &Arm, t: f64) -> Option<Vec2> {
        match self.knot(t) {
            Some(k) => Some(self.states[k].q),
            None => self
                .handover
                .map(|h| h.equilibrium)
                .or(self.states.last().map(|s| s.q)),
        }
    }
    fn switched_at(&self) -> Option<f64> {
        self.handover.map(|_| self.duration())
    }
    fn equilibrium(&self) -> Option<Vec2> {
        self.handover.map(|h| h.equilibrium)
    }
}

fn check_weights(arm: &Arm, w: &TvlqrWeights) -> Result<()> {
    let bad = |name, value, rule| Err(Error::InvalidSetting { name, value, rule });
    for &v in w.q.iter().chain(w.terminal.iter().flatten()) {
        if !(v.is_finite() && v >= 0.0) {
            return bad("q", v, "state weights must be finite and >= 0");
        }
    }
    for (i, act) in arm.actuated().iter().enumerate() {
        if *act && !(w.r[i].is_finite() && w.r[i] > 0.0) {
            return bad(
                "r",
                w.r[i],
                "torque weights must be finite and > 0 at a motor",
            );
        }
    }
    Ok(())
}

/// One step of the discrete Riccati recursion: `K`, and `S_k = Q + Aᵀ S (A − B K)`
/// (symmetrised). A passive joint (zero column of `B`) gets weight 1 and a zero gain row.
pub(crate) fn riccati_step(
    a: &Mat4,
    b: &[[f64; 2]; 4],
    q: &Mat4,
    r: Vec2,
    s: &Mat4,
    at: Vec2,
) -> Result<(Mat2x4, Mat4)> {
    let sb: [[f64; 2]; 4] =
        std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|m| s[i][m] * b[m][j]).sum()));
    let sa: Mat4 =
        std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|m| s[i][m] * a[m][j]).sum()));
    let rr = [0, 1].map(|i| {
        if b.iter().all(|row| row[i] == 0.0) {
            1.0
        } else {
            r[i]
        }
    });
    let h = Mat2(std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            (0..4).map(|m| b[m][i] * sb[m][j]).sum::<f64>() + if i == j { rr[i] } else { 0.0 }
        })
    }));
    let inv = h.inverse().ok_or(Error::Singular {
        what: "R + B' S B of the time-varying LQR",
        q: at,
        det: h.det(),
    })?;
    let bsa: Mat2x4 =
        std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|m| b[m][i] * sa[m][j]).sum()));
    let k: Mat2x4 = std::array::from_fn(|i| {
        std::array::from_fn(|j| inv.0[i][0] * bsa[0][j] + inv.0[i][1] * bsa[1][j])
    });
    let acl: Mat4 = std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][j] - b[i][0] * k[0][j] - b[i][1] * k[1][j])
    });
    let mut out: Mat4 = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            q[i][j]
                + (0..4)
                    .map(|m| a[m][i] * (0..4).map(|l| s[m][l] * acl[l][j]).sum::<f64>())
                    .sum::<f64>()
        })
    });
    for i in 0..4 {
        for j in i + 1..4 {
            let v = 0.5 * (out[i][j] + out[j][i]);
            out[i][j] = v;
            out[j][i] = v;
        }
    }
    Ok((k, out))
}

fn diag4(d: [f64; 4]) -> Mat4 {
    std::array::from_fn(|i| std::array::from_fn(|j| if i == j { d[i] } else { 0.0 }))
}
