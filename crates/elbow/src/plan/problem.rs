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
//!
//! An optional height term ([`HeightCost`], [`Problem::with_height_cost`]) adds to the running
//! cost `dt · w · ψ(h* − y(q))`, `y = l1 sin q1 + l2 sin(q1 + q2)` the tip's height (m) and
//! `ψ` the Huber function of the deficit below `h*` (zero above it): a price per second on the
//! tip being below `h*`, as a "time to swing up" criterion charges it.
//!
//! An optional absolute-value term ([`AbsCost`], [`Problem::with_abs_cost`]) adds
//! `dt · Σ_i (a · σ_ε(τ_i) + p · σ_η(q̇_i τ_i))`, `σ_ε(s) = √(s² + ε²) − ε` a smoothed `|s|`:
//! prices on `∫ |τ| dt` (N·m·s) and on the mechanical work `∫ |q̇ τ| dt` (J), as the
//! RealAIGym score's `integ_tau` and `energy` charge them.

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

/// How the height term prices a deficit `d = h* − y` (m).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeightShape {
    /// `ψ(d) = 0` for `d ≤ 0`, `d²/(2δ)` for `0 < d < δ`, `d − δ/2` beyond (m).
    #[default]
    Huber,
    /// A smoothed indicator: `ψ(d) = 0` for `d ≤ 0`, `3s² − 2s³` with `s = d/δ` for
    /// `0 < d < δ`, 1 beyond (dimensionless): a price per second of not being up.
    Step,
}

/// A running price on the tip's height deficit below a threshold: `w · ψ(h* − y)`, `ψ` of
/// [`HeightShape`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightCost {
    /// The weight `w` (1/(m·s)), `≥ 0`.
    pub weight: f64,
    /// The threshold `h*` (m) above which the term is zero.
    pub height: f64,
    /// The width `δ` (m), `> 0`: the deficit over which `ψ` turns from quadratic to linear
    /// (Huber) or rises from 0 to 1 (step).
    pub width: f64,
    /// The shape of `ψ`.
    pub shape: HeightShape,
}

impl HeightCost {
    /// `(ψ(d), ψ'(d), ψ''(d))` of the deficit `d = h* − y` (m).
    #[inline]
    fn huber(&self, deficit: f64) -> (f64, f64, f64) {
        let d = self.width;
        match self.shape {
            _ if deficit <= 0.0 => (0.0, 0.0, 0.0),
            HeightShape::Huber if deficit < d => {
                (0.5 * deficit * deficit / d, deficit / d, 1.0 / d)
            }
            HeightShape::Huber => (deficit - 0.5 * d, 1.0, 0.0),
            HeightShape::Step if deficit < d => {
                let s = deficit / d;
                // ψ'' can be negative: the Gauss–Newton Hessian keeps only its positive part.
                let curvature = (6.0 - 12.0 * s) / (d * d);
                (
                    s * s * (3.0 - 2.0 * s),
                    6.0 * s * (1.0 - s) / d,
                    curvature.max(0.0),
                )
            }
            HeightShape::Step => (1.0, 0.0, 0.0),
        }
    }
}

/// Running prices on the torques' and the joint powers' absolute values, smoothed:
/// `a · Σ_i σ_ε(τ_i) + p · Σ_i σ_η(q̇_i τ_i)` per second, `σ_ε(s) = √(s² + ε²) − ε`
/// (`σ_ε(s) → |s|` as `ε → 0`; zero at `s = 0`; convex).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AbsCost {
    /// `a`, the price of `|τ|` (1/(N·m·s)), `≥ 0`.
    pub torque: f64,
    /// `p`, the price of the power `|q̇ τ|` (1/J), `≥ 0`.
    pub power: f64,
    /// `ε` (N·m), `> 0`: below it `σ_ε` is quadratic.
    pub torque_width: f64,
    /// `η` (W), `> 0`: below it `σ_η` is quadratic.
    pub power_width: f64,
}

/// `(σ_ε(s), σ_ε'(s), σ_ε''(s))` with `σ_ε(s) = √(s² + ε²) − ε`.
#[inline]
fn smooth_abs(s: f64, eps: f64) -> (f64, f64, f64) {
    let r = (s * s + eps * eps).sqrt();
    (r - eps, s / r, eps * eps / (r * r * r))
}

/// The derivatives of one knot's running cost: `ℓ_x`, `ℓ_xx` (Gauss–Newton for the height
/// term: its `∇²y` part, which can be indefinite, is left out), `ℓ_u` and the diagonal `ℓ_uu`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RunningDerivatives {
    pub lx: [f64; 4],
    pub lxx: [[f64; 4]; 4],
    pub lu: Vec2,
    pub luu: Vec2,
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
    height: Option<HeightCost>,
    abs: Option<AbsCost>,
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
            height: None,
            abs: None,
        })
    }

    /// The problem with the height term `height` added to its running cost (module docs).
    ///
    /// Errors: [`Error::InvalidSetting`] for a negative or non-finite weight or threshold, or
    /// a width not finite and > 0.
    pub fn with_height_cost(mut self, height: HeightCost) -> Result<Problem> {
        nonnegative("height.weight", &[height.weight])?;
        check_finite("height.height", [height.height, 0.0])?;
        if !(height.width.is_finite() && height.width > 0.0) {
            return Err(Error::InvalidSetting {
                name: "height.width",
                value: height.width,
                rule: "the Huber width must be finite and > 0 (m)",
            });
        }
        self.height = Some(height);
        Ok(self)
    }

    /// The problem with the absolute-value term `abs` added to its running cost (module docs).
    ///
    /// Errors: [`Error::InvalidSetting`] for a negative or non-finite price, or a width not
    /// finite and > 0.
    pub fn with_abs_cost(mut self, abs: AbsCost) -> Result<Problem> {
        nonnegative("abs.torque", &[abs.torque])?;
        nonnegative("abs.power", &[abs.power])?;
        for (name, w) in [
            ("abs.torque_width", abs.torque_width),
            ("abs.power_width", abs.power_width),
        ] {
            if !(w.is_finite() && w > 0.0) {
                return Err(Error::InvalidSetting {
                    name,
                    value: w,
                    rule: "the smoothing width must be finite and > 0",
                });
            }
        }
        self.abs = Some(abs);
        Ok(self)
    }

    /// The absolute-value term, if any.
    pub fn abs_cost(&self) -> Option<&AbsCost> {
        self.abs.as_ref()
    }

    /// The height term, if any.
    pub fn height_cost(&self) -> Option<&HeightCost> {
        self.height.as_ref()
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
        let height = self.height.map_or(0.0, |h| {
            h.weight * h.huber(h.height - self.tip_height(x).0).0
        });
        let abs = self.abs.map_or(0.0, |a| {
            (0..2)
                .map(|i| {
                    a.torque * smooth_abs(tau[i], a.torque_width).0
                        + a.power * smooth_abs(x.qd[i] * tau[i], a.power_width).0
                })
                .sum()
        });
        self.dt * (state + r[0] * tau[0] * tau[0] + r[1] * tau[1] * tau[1] + height + abs)
    }

    /// The tip's height `y = l1 sin q1 + l2 sin(q1 + q2)` (m) and its gradient `∂y/∂q`.
    #[inline]
    fn tip_height(&self, x: &State) -> (f64, Vec2) {
        let [l1, l2] = self.arm.lengths();
        let (s1, c1) = x.q[0].sin_cos();
        let (s12, c12) = (x.q[0] + x.q[1]).sin_cos();
        (l1 * s1 + l2 * s12, [l1 * c1 + l2 * c12, l2 * c12])
    }

    /// `ℓ_x, ℓ_xx, ℓ_u, ℓ_uu` of [`Problem::running_cost`] at `(x, τ)`.
    #[inline]
    pub(crate) fn running_derivatives(&self, x: &State, tau: Vec2) -> RunningDerivatives {
        let e = self.error(x);
        let (q, r, dt) = (&self.cost.state, &self.cost.torque, self.dt);
        let mut lx: [f64; 4] = std::array::from_fn(|i| 2.0 * dt * q[i] * e[i]);
        let mut lxx = [[0.0; 4]; 4];
        for i in 0..4 {
            lxx[i][i] = 2.0 * dt * q[i];
        }
        if let Some(h) = self.height {
            let (y, dy) = self.tip_height(x);
            let (_, d1, d2) = h.huber(h.height - y);
            for i in 0..2 {
                lx[i] -= dt * h.weight * d1 * dy[i];
                for j in 0..2 {
                    lxx[i][j] += dt * h.weight * d2 * dy[i] * dy[j];
                }
            }
        }
        let mut lu = [2.0 * dt * r[0] * tau[0], 2.0 * dt * r[1] * tau[1]];
        let mut luu = [2.0 * dt * r[0], 2.0 * dt * r[1]];
        if let Some(a) = self.abs {
            // The power term's mixed ∂²/∂q̇∂τ is left out (ℓ_ux is not modelled): the
            // gradients stay exact, the quadratic model Gauss–Newton-like.
            for i in 0..2 {
                let (_, t1, t2) = smooth_abs(tau[i], a.torque_width);
                let (qd, u) = (x.qd[i], tau[i]);
                let (_, p1, p2) = smooth_abs(qd * u, a.power_width);
                lu[i] += dt * (a.torque * t1 + a.power * p1 * qd);
                luu[i] += dt * (a.torque * t2 + a.power * p2 * qd * qd);
                lx[2 + i] += dt * a.power * p1 * u;
                lxx[2 + i][2 + i] += dt * a.power * p2 * u * u;
            }
        }
        RunningDerivatives { lx, lxx, lu, luu }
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// `ℓ_x` and `ℓ_u` against central differences of the running cost, with the height
    /// term in each of its three pieces (above the threshold, quadratic, linear).
    #[test]
    fn running_gradient_matches_central_differences() {
        for shape in [HeightShape::Huber, HeightShape::Step] {
            gradient_matches(shape);
        }
    }

    /// The absolute-value term's `ℓ_u`, `ℓ_uu`, `ℓ_x` and `ℓ_xx` diagonal (rates) against
    /// central first and second differences of the running cost, on both sides of zero
    /// torque and power; and its value against `|s|` far outside the smoothing widths.
    #[test]
    fn abs_term_matches_central_differences() {
        let up = State::new([std::f64::consts::FRAC_PI_2, 0.0], [0.0; 2]);
        let cost = CostWeights {
            state: [0.0, 0.0, 0.01, 0.02],
            torque: [0.3, 0.2],
            terminal: [1e3; 4],
        };
        let abs = AbsCost {
            torque: 0.7,
            power: 0.4,
            torque_width: 0.05,
            power_width: 0.1,
        };
        let problem = Problem::new(Arm::default(), Integrator::Rk4, 0.01, 10, up, up, cost)
            .unwrap()
            .with_abs_cost(abs)
            .unwrap();
        // h1 for first differences, h for second ones (their rounding is ~ ulp/h²).
        let (h1, h, dt) = (1e-6, 1e-4, 0.01);
        for (qd, tau) in [([1.3, -0.8], [0.7, -0.02]), ([-0.03, 2.0], [-1.5, 0.04])] {
            let x = State::new([0.4, -0.2], qd);
            let d = problem.running_derivatives(&x, tau);
            let c = |x: &State, u: Vec2| problem.running_cost(x, u);
            for i in 0..2 {
                let (mut up_u, mut dn_u) = (tau, tau);
                up_u[i] += h;
                dn_u[i] -= h;
                let (cu, cd, c0) = (c(&x, up_u), c(&x, dn_u), c(&x, tau));
                let (mut up1, mut dn1) = (tau, tau);
                up1[i] += h1;
                dn1[i] -= h1;
                let fd1 = (c(&x, up1) - c(&x, dn1)) / (2.0 * h1);
                assert!(
                    (d.lu[i] - fd1).abs() < 1e-9,
                    "l_u[{i}] {} vs {fd1}",
                    d.lu[i]
                );
                let fd2 = (cu - 2.0 * c0 + cd) / (h * h);
                assert!(
                    (d.luu[i] - fd2).abs() < 1e-5 * d.luu[i].abs().max(dt),
                    "l_uu[{i}]"
                );
                let (mut xu, mut xd) = (x.to_array(), x.to_array());
                xu[2 + i] += h;
                xd[2 + i] -= h;
                let (su, sd) = (State::from_array(xu), State::from_array(xd));
                let (cu, cd) = (c(&su, tau), c(&sd, tau));
                let (mut xu1, mut xd1) = (x.to_array(), x.to_array());
                xu1[2 + i] += h1;
                xd1[2 + i] -= h1;
                let fd1 = (c(&State::from_array(xu1), tau) - c(&State::from_array(xd1), tau))
                    / (2.0 * h1);
                assert!(
                    (d.lx[2 + i] - fd1).abs() < 1e-9,
                    "l_x[{i}] {} vs {fd1}",
                    d.lx[2 + i]
                );
                let fd2 = (cu - 2.0 * c0 + cd) / (h * h);
                let lxx = d.lxx[2 + i][2 + i];
                assert!((lxx - fd2).abs() < 1e-5 * lxx.abs().max(dt), "l_xx[{i}]");
            }
        }
        // Far outside the widths σ(s) = |s| − ε to O(ε²/|s|): the term prices |τ| and |q̇ τ|.
        let x = State::new([0.4, -0.2], [3.0, -2.0]);
        let tau = [40.0, -30.0];
        let quadratic = cost.state[2] * 9.0 + cost.state[3] * 4.0 + 0.3 * 1600.0 + 0.2 * 900.0;
        let exact_abs = 0.7 * (40.0 - 0.05 + 30.0 - 0.05) + 0.4 * (120.0 - 0.1 + 60.0 - 0.1);
        let got = problem.running_cost(&x, tau) / dt - quadratic;
        // The terms ε²/(2|s|) add up to 1.0e-4 here.
        assert!((got - exact_abs).abs() < 2e-4, "{got} vs {exact_abs}");
    }

    fn gradient_matches(shape: HeightShape) {
        let arm = Arm::dfki_pendubot();
        let cost = CostWeights {
            state: [0.5, 0.7, 0.01, 0.02],
            torque: [0.3, 0.3],
            terminal: [1e3; 4],
        };
        let up = State::new([std::f64::consts::FRAC_PI_2, 0.0], [0.0; 2]);
        let problem = Problem::new(arm, Integrator::Rk4, 0.002, 10, up, up, cost)
            .unwrap()
            .with_height_cost(HeightCost {
                weight: 3.0,
                height: 0.46,
                width: 0.02,
                shape,
            })
            .unwrap();
        // Tip heights about 0.50 (above), 0.445 (within the width) and -0.17 (beyond).
        for q in [[1.5, 0.1], [1.0, 0.3], [-1.0, 0.4]] {
            let x = State::new(q, [1.3, -0.8]);
            let tau = [0.7, 0.0];
            let d = problem.running_derivatives(&x, tau);
            let h = 1e-6;
            let mut xa = x.to_array();
            for i in 0..4 {
                let v = xa[i];
                xa[i] = v + h;
                let up = problem.running_cost(&State::from_array(xa), tau);
                xa[i] = v - h;
                let down = problem.running_cost(&State::from_array(xa), tau);
                xa[i] = v;
                let fd = (up - down) / (2.0 * h);
                assert!(
                    (d.lx[i] - fd).abs() < 1e-8,
                    "l_x[{i}] {} vs {fd} at {q:?}",
                    d.lx[i]
                );
            }
            let fd_u = (problem.running_cost(&x, [tau[0] + h, 0.0])
                - problem.running_cost(&x, [tau[0] - h, 0.0]))
                / (2.0 * h);
            assert!((d.lu[0] - fd_u).abs() < 1e-8);
        }
    }
}
