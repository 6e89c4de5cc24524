//! Open-loop replay of a log's torques, and how far the simulated arm strays from the log.
//!
//! ```text
//! log (t_k, q_k, q̇_k, τ_k), k = 0 … N−1, times shifted so that t_0 = 0
//! law:        τ(t) = τ_k                for t_k ≤ t < t_{k+1}   (zero-order hold; τ_{N−1} after)
//! reference:  q_r(t) = q_k + (t − t_k)/(t_{k+1} − t_k) (q_{k+1} − q_k)   (and q̇_r alike)
//! error:      e_q = q − q_r(t), e_q̇ = q̇ − q̇_r(t), per joint, at every control instant
//!             rms = √(Σ e² h / Σ h) over the control periods h, max = max |e|
//! ```
//! With a `control_rate` equal to the log's (even) sample rate the simulator holds each `τ_k`
//! over exactly its interval, so a log that elbow simulated with a sampled controller is
//! replayed to rounding; with continuous control an integrator stage at `t_{k+1}` already
//! sees `τ_{k+1}` (choose `dt` well below the log's step).
//!
//! The simulated arm starts from the log's first state ([`Replay::start`]), so the errors
//! measure how well the arm's model reproduces the motion the logged torques caused: a
//! fitted model judged by simulation rather than by torque. Nothing feeds back: a small
//! model error grows with time (the acrobot is chaotic), so compare models over the same span.

use crate::arm::Arm;
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::linalg::Vec2;
use crate::statespace::State;

/// The state errors of a replay so far, per joint (rad, rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReplayError {
    /// Samples in the log.
    pub log_samples: usize,
    /// The log's span (s).
    pub log_duration: f64,
    /// Time covered (s): the sum of the control periods.
    pub time: f64,
    /// `Σ e_q² h` per joint (rad²·s).
    sum_q: Vec2,
    /// `Σ e_q̇² h` per joint (rad²/s).
    sum_qd: Vec2,
    /// Largest `|e_q|` per joint (rad).
    pub max_q: Vec2,
    /// Largest `|e_q̇|` per joint (rad/s).
    pub max_qd: Vec2,
    /// `e_q` at the last control instant (rad).
    pub final_q: Vec2,
    /// `e_q̇` at the last control instant (rad/s).
    pub final_qd: Vec2,
}

impl ReplayError {
    /// Root mean square of `e_q` per joint over the time covered (rad).
    pub fn rms_q(&self) -> Vec2 {
        self.rms(self.sum_q)
    }
    /// Root mean square of `e_q̇` per joint (rad/s).
    pub fn rms_qd(&self) -> Vec2 {
        self.rms(self.sum_qd)
    }
    fn rms(&self, sum: Vec2) -> Vec2 {
        if self.time > 0.0 {
            sum.map(|s| (s / self.time).sqrt())
        } else {
            [0.0; 2]
        }
    }
    fn take(&mut self, eq: Vec2, eqd: Vec2, h: f64) {
        self.time += h;
        for j in 0..2 {
            self.sum_q[j] += eq[j] * eq[j] * h;
            self.sum_qd[j] += eqd[j] * eqd[j] * h;
            self.max_q[j] = self.max_q[j].max(eq[j].abs());
            self.max_qd[j] = self.max_qd[j].max(eqd[j].abs());
        }
        self.final_q = eq;
        self.final_qd = eqd;
    }
}

/// A log's torques applied open loop (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    /// Times from the first sample (s), strictly increasing, `time[0] = 0`.
    time: Vec<f64>,
    /// Angles in elbow's convention (rad).
    q: Vec<Vec2>,
    /// Rates (rad/s).
    qd: Vec<Vec2>,
    /// Torques (N·m).
    tau: Vec<Vec2>,
    /// 1e-9 of the shortest log step (s): see [`Replay::index`].
    slack: f64,
    error: ReplayError,
}

impl Replay {
    /// A replay of the samples `(time, q, q̇, τ)` (s, rad in elbow's convention, rad/s, N·m).
    ///
    /// Errors: [`Error::Trajectory`] for fewer than two samples, columns of different
    /// lengths, a non-finite value or a time that does not increase (naming the row).
    pub fn new(time: &[f64], q: Vec<Vec2>, qd: Vec<Vec2>, tau: Vec<Vec2>) -> Result<Replay> {
        let bad = |reason: String| Err(Error::Trajectory { reason });
        let n = time.len();
        if n < 2 || q.len() != n || qd.len() != n || tau.len() != n {
            return bad(format!(
                "a replay needs at least two samples with every column as long as the time's ({n} times, {} q, {} qd, {} tau)",
                q.len(), qd.len(), tau.len()
            ));
        }
        for k in 0..n {
            let finite = time[k].is_finite()
                && q[k]
                    .iter()
                    .chain(&qd[k])
                    .chain(&tau[k])
                    .all(|v| v.is_finite());
            if !finite {
                return bad(format!("log row {k} holds NaN or infinity"));
            }
            if k > 0 && time[k] <= time[k - 1] {
                return bad(format!(
                    "log time must increase, but row {k} has t = {} after t = {}",
                    time[k],
                    time[k - 1]
                ));
            }
        }
        let shortest = time
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        Ok(Replay {
            slack: 1e-9 * shortest,
            time: time.iter().map(|t| t - time[0]).collect(),
            q,
            qd,
            tau,
            error: ReplayError {
                log_samples: n,
                log_duration: time[n - 1] - time[0],
                ..ReplayError::default()
            },
        })
    }

    /// The log's first state: where a replay starts.
    pub fn start(&self) -> State {
        State::new(self.q[0], self.qd[0])
    }

    /// The log's span `t_{N−1} − t_0` (s).
    pub fn duration(&self) -> f64 {
        self.time[self.time.len() - 1]
    }

    /// Samples in the log.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Never: a replay has at least two samples.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The errors against the log so far.
    pub fn error(&self) -> ReplayError {
        self.error
    }

    /// The sample index `k` with `t_k ≤ t < t_{k+1}` (0 before the log, the last after it).
    /// A time within `slack` below `t_k` counts as `t_k`: a simulator's `k·dt` and the
    /// log's printed time of the same instant may differ in their last bits.
    fn index(&self, t: f64) -> usize {
        let t = t + self.slack;
        self.time.partition_point(|&tk| tk <= t).saturating_sub(1)
    }

    /// The log's state at `t`, linearly interpolated (held at the ends).
    pub fn logged_state(&self, t: f64) -> State {
        let k = self.index(t);
        if k + 1 >= self.time.len() || t <= 0.0 {
            return State::new(self.q[k], self.qd[k]);
        }
        let s = (t - self.time[k]) / (self.time[k + 1] - self.time[k]);
        let lerp = |a: Vec2, b: Vec2| [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
        State::new(
            lerp(self.q[k], self.q[k + 1]),
            lerp(self.qd[k], self.qd[k + 1]),
        )
    }
}

impl Controller for Replay {
    /// `τ_k` for `t_k ≤ t < t_{k+1}` (the log's torque held), whatever the state.
    fn torque(&self, _arm: &Arm, t: f64, _x: &State, _contact: Vec2) -> Result<Vec2> {
        Ok(self.tau[self.index(t)])
    }

    /// Takes the state error against the log at the end of the control period.
    fn update(&mut self, _arm: &Arm, t: f64, x: &State, _contact: Vec2, dt: f64) -> Result<()> {
        let r = self.logged_state(t);
        let e = |a: Vec2, b: Vec2| [a[0] - b[0], a[1] - b[1]];
        self.error.take(e(x.q, r.q), e(x.qd, r.qd), dt);
        Ok(())
    }

    /// The logged angles, so the run's tracking error is the error against the log.
    fn joint_reference(&self, _arm: &Arm, t: f64) -> Option<Vec2> {
        Some(self.logged_state(t).q)
    }

    fn replay_error(&self) -> Option<ReplayError> {
        Some(self.error)
    }
}
