//! How a run ended ([`Outcome`], [`Divergence`]) and what it reports ([`RunSummary`], [`Run`]).

use super::{Balance, ErrorStats, Sample};
use crate::error::Error;
use crate::linalg::Vec2;
use std::fmt;

/// Why a run counts as diverged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Divergence {
    /// The integrator produced a non-finite state; the last finite one is kept.
    NonFinite {
        /// The non-finite angles (rad).
        q: Vec2,
        /// The non-finite rates (rad/s).
        qd: Vec2,
    },
    /// A joint rate exceeded [`SimConfig::max_rate`](super::SimConfig::max_rate).
    RateLimit {
        /// The largest `|q̇_i|` reached (rad/s).
        rate: f64,
        /// The limit (rad/s).
        limit: f64,
    },
    /// The adaptive integrator's step collapsed below what double precision resolves.
    StepSizeCollapse {
        /// The step it needed (s).
        step: f64,
    },
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Divergence::NonFinite { .. } => f.write_str(
                "the state became non-finite (the last finite state is kept); reduce dt or the gains",
            ),
            Divergence::RateLimit { rate, limit } => write!(
                f,
                "a joint rate reached {rate:.3e} rad/s (max_rate {limit:e}); reduce dt or the gains"
            ),
            Divergence::StepSizeCollapse { step } => write!(
                f,
                "the adaptive integrator needed a step of {step:e} s; the motion is exploding or too stiff"
            ),
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// It reached `duration`.
    Completed,
    /// The motion diverged at `time` (s); the state is the last finite one.
    Diverged {
        /// Simulated time of the step that diverged (s).
        time: f64,
        /// What happened.
        cause: Divergence,
    },
    /// The controller returned an error at `time` (s), e.g. a singular Jacobian.
    ControllerFailed {
        /// Simulated time (s).
        time: f64,
        /// The controller's error.
        error: Error,
    },
    /// Stopped from outside ([`RunOptions::stop`](super::RunOptions::stop) or [`Simulation::interrupt`](super::Simulation::interrupt)) at `time` (s).
    Interrupted {
        /// Simulated time reached (s).
        time: f64,
    },
}

impl Outcome {
    /// One word for files and scripts: `completed`, `diverged`, `controller_failed`,
    /// `interrupted`.
    pub fn status(&self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Diverged { .. } => "diverged",
            Outcome::ControllerFailed { .. } => "controller_failed",
            Outcome::Interrupted { .. } => "interrupted",
        }
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Outcome::Completed => f.write_str("completed"),
            Outcome::Diverged { time, cause } => {
                write!(f, "simulation diverged at t = {time} s: {cause}")
            }
            Outcome::ControllerFailed { time, error } => {
                write!(f, "the controller failed at t = {time} s: {error}")
            }
            Outcome::Interrupted { time } => write!(f, "interrupted at t = {time} s"),
        }
    }
}

/// What a run reports, filled for every outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// Steps taken.
    pub steps: u64,
    /// Samples handed to the recorder by [`Simulation::run`](super::Simulation::run).
    pub rows: u64,
    /// The state at `t = 0`.
    pub initial: Sample,
    /// The final sample once the run has ended; while it runs, the present one.
    pub last: Sample,
    /// Largest joint tracking error `max_t ‖q − q_d(t)‖` (rad), if the controller has a reference.
    pub max_joint_error: Option<f64>,
    /// Final joint tracking error (rad).
    pub final_joint_error: Option<f64>,
    /// Largest tip error `max_t ‖p − p_d(t)‖` (m), if the controller has a tip reference.
    pub max_tip_error: Option<f64>,
    /// Final tip error (m).
    pub final_tip_error: Option<f64>,
    /// Largest contact force magnitude `max_t ‖F‖` over the steps (N); 0 without contact.
    pub peak_contact_force: f64,
    /// The joint error's statistics (rad), if the controller has a joint reference.
    pub joint_error: Option<ErrorStats>,
    /// The tip error's statistics (m), if the controller has a tip reference.
    pub tip_error: Option<ErrorStats>,
    /// When the arm reached and held the controller's equilibrium, for regulators that have
    /// one ([`Controller::equilibrium`](crate::Controller::equilibrium): the LQR, the swing-up).
    pub balance: Option<Balance>,
}

/// A finished run: its summary and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Everything computed up to the end.
    pub summary: RunSummary,
    /// How it ended.
    pub outcome: Outcome,
}
