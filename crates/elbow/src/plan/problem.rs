//! A trajectory-optimisation problem: the arm, the knots, the start, the goal and the cost.
//!
//! ```text
//! x_{k+1} = Φ(x_k, τ_k)                      one integrator step of dt, τ_k held over it
//! J = Σ_{k<N} dt (e_kᵀ Q e_k + τ_kᵀ R τ_k) + e_Nᵀ Q_f e_N
//! e = (wrap(q1 − q1*), wrap(q2 − q2*), q̇1 − q̇1*, q̇2 − q̇2*)   angle errors in (−π, π]
//! lo_i ≤ τ_k,i ≤ hi_i    [−limit_i, limit_i] at a motor (±∞ without limits), [0, 0] at a passive joint
//! ```
//! `Q = diag(state)`, `R = diag(torque)`, `Q_f = diag(final)`. The running cost is weighted by
//! `dt` so that it approximates `∫ (eᵀ Q e + τᵀ R τ) dt` whatever the knot spacing.

use crate::arm::Arm;
use crate::error::{check_finite, Error, Result};
use crate::integrate::Integrator;
use crate::linalg::Vec2;
use crate::lqr::wrap;
use crate::statespace::State;

/// The most knots a problem may have (a 10 s horizon at 0.1 ms).
pub const MAX_KNOTS: usize = 100_000;

/// The quadratic cost's diagonal weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostWeights {
    /// Running state weights `Q = diag(state)` on `(q1, q2, q̇1, q̇2)` (1/(rad²·s), 1/(rad²/s)), each `≥ 0`.
    pub state: [f64; 4],
    /// Running torque weights `R = diag(torque)` (1/(N²·m²·s)), each `≥ 0`.
    pub torque: Vec2,
    /// Final state weights `Q_f = diag(final)` (1/rad², s²/rad²), each `≥ 0`.
    pub terminal: [f64; 4],
}

/// A validated problem (build it with [`Problem::new`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    arm: Arm,
    integrator: Integrator,
    dt: f64,
    knots: usize,
    start: State,
    goal: State,
    cost: CostWeights,
    lower: Vec2,
    upper: Vec2,
}

fn nonnegative(name: &'static str, v: &[f64]) -> Result<()> {
    for &w in v {
        if !(w.is_finite() && w >= 0.0) {
            return Err(Error::InvalidSetting {
                name,
                value: w,
                rule: "weights must be finite and >= 0",
            });
        }
    }
    Ok(())
}

impl Problem {
    /// A problem of `knots` steps of `dt` (s) from `start` to `goal`; the torque bounds come
    /// from the arm's limits and motors.
    ///
    /// Errors: [`Error::InvalidSetting`] for `dt` not finite and > 0, `knots` not in
    /// `1..=MAX_KNOTS`, a negative or non-finite weight, or the adaptive integrator (its
    /// step has no fixed derivatives); [`Error::NonFinite`] for a non-finite start or goal.
    pub fn new(
        arm: Arm,
        integrator: Integrator,
        dt: f64,
        knots: usize,
        start: State,
        goal: State,
        cost: CostWeights,
    ) -> Result<Problem> {
        let bad = |name, value, rule| Err(Error::InvalidSetting { name, value, rule });
        if !(dt.is_finite() && dt > 0.0) {
            return bad("dt", dt, "knot spacing must be finite and > 0 (s)");
        }
        if knots == 0 || knots > MAX_KNOTS {
            return bad(
                "knots",
                knots as f64,
                "duration / dt must give 1 to 100000 knots",
            );
        }
        if arm.coulomb_time() > 0.0 {
            // The exact step derivatives (crate::derivatives) have the rate-only friction.
            return bad(
                "coulomb_time",
                arm.coulomb_time(),
                "plans need the step's exact derivatives, which do not include coulomb_time: plan on the arm with coulomb_time = 0",
            );
        }
        if let Integrator::DormandPrince45(_) = integrator {
            return bad(
                "integrator",
                f64::NAN,
                "plans use a fixed-step integrator: rk4, euler or semi_implicit_euler",
            );
        }
        for (what, s) in [
            ("start q", start.q),
            ("start qd", start.qd),
            ("goal q", goal.q),
            ("goal qd", goal.qd),
        ] {
            check_finite(what, s)?;
        }
        nonnegative("cost.state", &cost.state)?;
        nonnegative("cost.torque", &cost.torque)?;
        nonnegative("cost.final", &cost.terminal)?;
        let (lower, upper) = bounds(&arm);
        Ok(Problem {
            arm,
            integrator,
            dt,
            knots,
            start,
            goal,
            cost,
            lower,
            upper,
        })
    }

    /// The arm (its limits and motors set the torque bounds).
    pub fn arm(&self) -> &Arm {
        &self.arm
    }
    /// The integrator of the dynamics constraint.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }
    /// Knot spacing `dt` (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The number of steps `N` (there are `N + 1` states).
    pub fn knots(&self) -> usize {
        self.knots
    }
    /// The initial state `x_0`.
    pub fn start(&self) -> State {
        self.start
    }
    /// The goal state `x*`.
    pub fn goal(&self) -> State {
        self.goal
    }
    /// The cost weights.
    pub fn cost(&self) -> &CostWeights {
        &self.cost
    }
    /// Torque bounds `(lo, hi)` (N·m) per joint.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        (self.lower, self.upper)
    }

    /// The wrapped error `e = x − x*` (angles into `[−π, π]`).
    #[inline]
    pub fn error(&self, x: &State) -> [f64; 4] {
        let g = &self.goal;
        [
            wrap(x.q[0] - g.q[0]),
            wrap(x.q[1] - g.q[1]),
            x.qd[0] - g.qd[0],
            x.qd[1] - g.qd[1],
        ]
    }

    /// The running cost of one knot, `dt (eᵀ Q e + τᵀ R τ)`.
    #[inline]
    pub fn running_cost(&self, x: &State, tau: Vec2) -> f64 {
        let e = self.error(x);
        let (q, r) = (&self.cost.state, &self.cost.torque);
        let state: f64 = (0..4).map(|i| q[i] * e[i] * e[i]).sum();
        self.dt * (state + r[0] * tau[0] * tau[0] + r[1] * tau[1] * tau[1])
    }

    /// The final cost `e_Nᵀ Q_f e_N`.
    #[inline]
    pub fn final_cost(&self, x: &State) -> f64 {
        let e = self.error(x);
        (0..4).map(|i| self.cost.terminal[i] * e[i] * e[i]).sum()
    }

    /// `τ` clamped into the bounds (a passive joint's entry becomes exactly 0).
    #[inline]
    pub fn clamp(&self, tau: Vec2) -> Vec2 {
        [
            tau[0].clamp(self.lower[0], self.upper[0]),
            tau[1].clamp(self.lower[1], self.upper[1]),
        ]
    }
}

/// `[lo, hi]` per joint: `[0, 0]` without a motor, `±limit` with one, `±∞` without limits.
fn bounds(arm: &Arm) -> (Vec2, Vec2) {
    let limit = arm.torque_limit().unwrap_or([f64::INFINITY; 2]);
    let act = arm.actuated();
    let hi = [
        if act[0] { limit[0] } else { 0.0 },
        if act[1] { limit[1] } else { 0.0 },
    ];
    ([-hi[0], -hi[1]], hi)
}
