//! What a run is asked to do: the settings ([`SimConfig`]) and their checks, the parts of a
//! simulation ([`SimSetup`]) and the optional hooks of a run ([`RunOptions`]).

use crate::arm::Arm;
use crate::control::Controller;
use crate::environment::Environment;
use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::statespace::State;
use std::sync::atomic::AtomicBool;

/// How to run a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// The time stepper.
    pub integrator: Integrator,
    /// Step (s), > 0; also the recording interval before decimation.
    pub dt: f64,
    /// Simulated time (s), > 0; `f64::INFINITY` for an open-ended (interactive) run.
    pub duration: f64,
    /// Controller period `T_c` (s) with a zero-order hold, or `None` for continuous control.
    pub control_period: Option<f64>,
    /// A joint rate (rad/s) above which the state counts as exploding.
    pub max_rate: f64,
    /// Record every N-th step (≥ 1); the first and the last state are always recorded.
    pub record_every: usize,
}

impl SimConfig {
    /// The default joint-rate limit (rad/s): far above any physical motion of an arm, low
    /// enough to stop an exploding integration long before it overflows.
    pub const DEFAULT_MAX_RATE: f64 = 1e4;
    /// The most steps one run may take, `1e11` (days of work at 60 ns a step).
    pub const MAX_STEPS: f64 = 1e11;
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            integrator: Integrator::Rk4,
            dt: 1e-3,
            duration: 5.0,
            control_period: None,
            max_rate: SimConfig::DEFAULT_MAX_RATE,
            record_every: 1,
        }
    }
}

impl SimConfig {
    /// Check every setting; the error names the setting and its rule.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value, rule| Err(Error::InvalidSetting { name, value, rule });
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt", self.dt, "must be finite and > 0 (s)");
        }
        if self.duration.is_nan() || self.duration <= 0.0 {
            return bad("duration", self.duration, "must be > 0 (s)");
        }
        if self.duration.is_finite() && self.duration / self.dt > SimConfig::MAX_STEPS {
            return bad("dt", self.dt, "gives more than 1e11 steps; use a larger dt");
        }
        if let Some(tc) = self.control_period {
            if !(tc.is_finite() && tc > 0.0) {
                return bad("control_period", tc, "must be finite and > 0 (s)");
            }
        }
        if self.max_rate.is_nan() || self.max_rate <= 0.0 {
            return bad("max_rate", self.max_rate, "must be > 0 (rad/s)");
        }
        if self.record_every == 0 {
            return bad("record_every", 0.0, "must be >= 1");
        }
        Ok(())
    }

    /// The number of steps to `duration`: `⌈duration / dt⌉`, where a ratio within 1e-9 of
    /// a whole number counts as that number (so `1.0 / 1e-3` is 1000 steps, not 1001);
    /// `u64::MAX` for an open-ended run.
    pub fn steps(&self) -> u64 {
        if !self.duration.is_finite() {
            return u64::MAX;
        }
        let r = self.duration / self.dt;
        let whole = r.round();
        let n = if (r - whole).abs() <= 1e-9 * whole.max(1.0) {
            whole
        } else {
            r.ceil()
        };
        n.max(1.0) as u64
    }
}

/// Everything a simulation needs.
pub struct SimSetup<'a> {
    /// The arm (its torque limits saturate the controller).
    pub arm: Arm,
    /// Integrator, step, duration, control period, limits.
    pub config: SimConfig,
    /// The feedback law; `Box::new(&mut ctl)` lends one and keeps it readable afterwards.
    pub controller: Box<dyn Controller + Send + 'a>,
    /// Obstacles the tip can touch (none, a wall, a wall and a floor, ...).
    pub environments: Vec<Box<dyn Environment + 'a>>,
    /// The state at `t = 0`.
    pub initial: State,
}

/// Optional parts of a [`Simulation::run`](super::Simulation::run).
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Called with the fraction done (0 to 1) about a hundred times (finite runs only).
    pub progress: Option<&'a mut dyn FnMut(f64)>,
    /// When set (by a signal handler, another thread), the run stops before its next step
    /// with [`Outcome::Interrupted`](super::Outcome::Interrupted).
    pub stop: Option<&'a AtomicBool>,
}
