//! Task metrics, updated at every step: the tracking errors' statistics ([`ErrorStats`])
//! and whether a regulator reached and held its equilibrium ([`Balance`]).

use super::Simulation;
use crate::angles::wrap;
use crate::kinematics::tip_position;
use crate::linalg::{norm, sub, Vec2};
use crate::statespace::State;

/// When a regulated arm came to rest at its equilibrium `q_eq` and whether it stayed.
///
/// The arm is *balanced* at an instant when both joint angles are within
/// [`Balance::ANGLE_TOLERANCE`] of `q_eq` (errors wrapped into `[−π, π]`, so a swing-up that
/// arrives a turn away counts) and both rates are below [`Balance::RATE_TOLERANCE`]:
/// `max_i |wrap(q_i − q_eq,i)| < 0.01 rad` and `max_i |q̇_i| < 0.1 rad/s`, checked at every
/// step (and at `t = 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Balance {
    /// The equilibrium `q_eq` (rad), at rest.
    pub target: Vec2,
    /// The first instant (s) the arm was balanced, if ever.
    pub reached_at: Option<f64>,
    /// The instant (s) from which the arm stayed balanced up to the present (the end of the
    /// run): the time to reach *and hold* the equilibrium; `None` when it is not balanced
    /// now.
    pub held_from: Option<f64>,
}

impl Balance {
    /// Largest wrapped joint-angle error (rad) that counts as balanced.
    pub const ANGLE_TOLERANCE: f64 = 1e-2;
    /// Largest joint rate (rad/s) that counts as at rest.
    pub const RATE_TOLERANCE: f64 = 0.1;

    pub(super) fn start(target: Vec2) -> Balance {
        Balance {
            target,
            reached_at: None,
            held_from: None,
        }
    }

    /// Whether state `x` is balanced at `target`.
    #[inline]
    pub fn holds(target: Vec2, x: &State) -> bool {
        let e = wrap(x.q[0] - target[0])
            .abs()
            .max(wrap(x.q[1] - target[1]).abs());
        let r = x.qd[0].abs().max(x.qd[1].abs());
        e < Balance::ANGLE_TOLERANCE && r < Balance::RATE_TOLERANCE
    }

    #[inline]
    pub(super) fn update(&mut self, x: &State, t: f64) {
        if Balance::holds(self.target, x) {
            self.reached_at.get_or_insert(t);
            self.held_from.get_or_insert(t);
        } else {
            self.held_from = None;
        }
    }
}

/// How a tracking error `e(t)` evolved: what a step response is judged by.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    /// Root mean square over the run, `√(∫ ‖e‖² dt / t)` (0 at `t = 0`).
    pub rms: f64,
    /// The last time `‖e‖` was outside the band `SETTLING_BAND · ‖e(0)‖` (s): the 2 %
    /// settling time; 0 when it never left the band.
    pub settling_time: f64,
    /// The largest excursion past the reference along the initial error,
    /// `max_t max(0, −e(t)·e(0)) / ‖e(0)‖²` (a fraction; 0 for a start on the reference).
    pub overshoot: f64,
    /// `e(0)` and `∫ ‖e‖² dt`, to update the others.
    initial: Vec2,
    integral: f64,
}

impl ErrorStats {
    /// The settling band as a fraction of the initial error (the customary 2 %).
    pub const SETTLING_BAND: f64 = 0.02;

    pub(super) fn start(e: Vec2) -> ErrorStats {
        ErrorStats {
            initial: e,
            ..ErrorStats::default()
        }
    }

    /// Take the error `e` at time `t`, `h` after the previous one (no square root here: it
    /// runs every step; [`ErrorStats::rms`] is filled when a summary is taken).
    #[inline]
    pub(super) fn update(&mut self, e: Vec2, t: f64, h: f64) {
        let e0 = self.initial;
        let n0 = e0[0] * e0[0] + e0[1] * e0[1];
        let n = e[0] * e[0] + e[1] * e[1];
        self.integral += n * h;
        const BAND2: f64 = ErrorStats::SETTLING_BAND * ErrorStats::SETTLING_BAND;
        if n > BAND2 * n0 {
            self.settling_time = t;
        }
        let along = e[0] * e0[0] + e[1] * e0[1];
        if along < 0.0 {
            self.overshoot = self.overshoot.max(-along / n0);
        }
    }

    /// The RMS at time `t`.
    pub(super) fn finish(&mut self, t: f64) {
        if t > 0.0 {
            self.rms = (self.integral / t).sqrt();
        }
    }
}

impl Simulation<'_> {
    /// Tracking errors at the present state (every step; the tip only for controllers
    /// with a tip reference).
    pub(super) fn track(&mut self, h: f64) {
        let (arm, ctl, x, t, s) = (
            &self.arm,
            &self.controller,
            &self.x,
            self.t,
            &mut self.summary,
        );
        if let Some(qr) = ctl.joint_reference(arm, t) {
            let mut ev = sub(x.q, qr);
            // A regulator about an equilibrium (the LQR) wraps its angle errors: a turn away
            // is on target, so its tracking error is measured the same way.
            if s.balance.is_some() {
                ev = [wrap(ev[0]), wrap(ev[1])];
            }
            let e = norm(ev);
            s.max_joint_error = Some(s.max_joint_error.map_or(e, |m| m.max(e)));
            s.final_joint_error = Some(e);
            s.joint_error
                .get_or_insert_with(|| ErrorStats::start(ev))
                .update(ev, t, h);
        }
        if let Some(pr) = ctl.tip_reference(t) {
            let ev = sub(tip_position(arm, x.q), pr);
            let e = norm(ev);
            s.max_tip_error = Some(s.max_tip_error.map_or(e, |m| m.max(e)));
            s.final_tip_error = Some(e);
            s.tip_error
                .get_or_insert_with(|| ErrorStats::start(ev))
                .update(ev, t, h);
        }
        if let Some(b) = &mut s.balance {
            b.update(x, t);
        }
    }
}
