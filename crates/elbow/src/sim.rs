//! The simulator: a stepping [`Simulation`] that owns arm, controller, obstacles, integrator
//! and state, and [`simulate`], a loop over it that records samples.
//!
//! ```text
//! τ_applied = sat(τ_controller) + Jᵀ (F_push − Σ F_contact)
//! M q̈ + C q̇ + g + B q̇ = τ_applied
//! ```
//! `F_contact` is the force the tip exerts on each obstacle ([`Environment`]), `F_push` an
//! external force on the tip ([`Simulation::apply_tip_force`]).
//!
//! With no control period the controller is part of the ODE: it is evaluated at every
//! integrator stage, so a smooth control law keeps the integrator's order (needed to conserve
//! a spring's energy to 1e-6). With a control period `T_c` the torque is computed every `T_c`
//! seconds and held in between, as a digital controller would.
//!
//! **Energy account.** Every step also integrates the work of the motors, of the external
//! forces on the tip and of friction, with the step's own quadrature
//! ([`Integrator::advance_accounted`]); each [`Sample`] carries the sums so far, so
//! `E(t) − E(0) − W(t)` measures the integrator's error alone, whatever the controller does.
//!
//! **Contact events.** An obstacle with a [`Environment::gap`] switches its force on and off
//! at located instants: a step in which the tip crosses the surface is split where it does,
//! and the force law changes mode there, so the jump of a damped contact is not smeared over
//! a step (which costs RK4 at 1 ms about 4e-5 of the energy in the wall-push scenario).
//!
//! A run ends in exactly one [`Outcome`]: it completed at `duration` (the last step is
//! shortened to land on it), it diverged (a typed [`Divergence`]), the controller failed, or
//! it was interrupted. Only settings that are invalid before the first step are an `Err`;
//! every run that starts returns a [`Run`] whose [`RunSummary`] is filled, whatever the
//! outcome, with everything computed up to the end.

use crate::arm::Arm;
use crate::control::Controller;
use crate::dynamics::energy;
use crate::environment::Environment;
use crate::error::{check_finite, Error, Result};
use crate::integrate::{Integrator, Torques, Work};
use crate::kinematics::{jacobian, tip_position};
use crate::linalg::{norm, sub, Mat2, Vec2};
use crate::statespace::State;
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};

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

/// One recorded instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Joint angles (rad) and rates (rad/s).
    pub state: State,
    /// Joint torques applied by the motors after saturation (N·m).
    pub tau: Vec2,
    /// Tip position (m).
    pub tip: Vec2,
    /// Tip velocity (m/s).
    pub tip_velocity: Vec2,
    /// Force the tip exerts on the obstacles (N), summed; zero without contact.
    pub contact_force: Vec2,
    /// Mechanical energy `T + V` of the arm (J).
    pub energy: f64,
    /// Work done on the arm since `t = 0` (J), by the motors, external forces on the tip
    /// and friction, integrated with the step's own quadrature: `energy − energy(0)` equals
    /// its total up to the integrator's error.
    pub work: Work,
    /// Energy stored in the controller (J), e.g. the virtual spring `½ eᵀ K e` of a
    /// Cartesian stiffness controller; `None` for controllers that store none.
    pub controller_energy: Option<f64>,
    /// The joint configuration the controller is steering to (rad), if it has one.
    pub reference_q: Option<Vec2>,
    /// The tip position it is steering to (m), if it has one.
    pub reference_tip: Option<Vec2>,
}

impl Sample {
    /// The names of [`Sample::to_row`]'s values, in order: the header of `elbow simulate`'s
    /// CSV (a file-format contract: SI units, radians, relative `q2`).
    pub const COLUMNS: [&'static str; 14] = [
        "t", "q1", "q2", "qd1", "qd2", "tau1", "tau2", "x", "y", "xd", "yd", "fx", "fy", "energy",
    ];

    /// The sample as one flat row, in the order of [`Sample::COLUMNS`].
    pub fn to_row(&self) -> [f64; 14] {
        let (q, qd) = (self.state.q, self.state.qd);
        [
            self.t,
            q[0],
            q[1],
            qd[0],
            qd[1],
            self.tau[0],
            self.tau[1],
            self.tip[0],
            self.tip[1],
            self.tip_velocity[0],
            self.tip_velocity[1],
            self.contact_force[0],
            self.contact_force[1],
            self.energy,
        ]
    }
}

/// Where samples go: a `Vec`, a CSV stream, a decimating summary, ...
pub trait Recorder {
    /// Take one sample.
    fn record(&mut self, sample: &Sample);

    /// Whether this recorder looks at the samples at all (a [`Discard`] does not, and then
    /// the simulator does not build them).
    fn wants_samples(&self) -> bool {
        true
    }
}

impl Recorder for Vec<Sample> {
    fn record(&mut self, sample: &Sample) {
        self.push(*sample);
    }
}

/// A recorder that keeps nothing (when only the [`RunSummary`] is wanted).
#[derive(Debug, Clone, Copy, Default)]
pub struct Discard;

impl Recorder for Discard {
    fn record(&mut self, _: &Sample) {}
    fn wants_samples(&self) -> bool {
        false
    }
}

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
    /// A joint rate exceeded [`SimConfig::max_rate`].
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
    /// Stopped from outside ([`RunOptions::stop`] or [`Simulation::interrupt`]) at `time` (s).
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
    /// Samples handed to the recorder by [`Simulation::run`].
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
    /// one ([`Controller::equilibrium`]: the LQR, the swing-up).
    pub balance: Option<Balance>,
}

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

    fn start(target: Vec2) -> Balance {
        Balance {
            target,
            reached_at: None,
            held_from: None,
        }
    }

    /// Whether state `x` is balanced at `target`.
    #[inline]
    pub fn holds(target: Vec2, x: &State) -> bool {
        let e = crate::lqr::wrap(x.q[0] - target[0])
            .abs()
            .max(crate::lqr::wrap(x.q[1] - target[1]).abs());
        let r = x.qd[0].abs().max(x.qd[1].abs());
        e < Balance::ANGLE_TOLERANCE && r < Balance::RATE_TOLERANCE
    }

    #[inline]
    fn update(&mut self, x: &State, t: f64) {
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

    fn start(e: Vec2) -> ErrorStats {
        ErrorStats {
            initial: e,
            ..ErrorStats::default()
        }
    }

    /// Take the error `e` at time `t`, `h` after the previous one (no square root here: it
    /// runs every step; [`ErrorStats::rms`] is filled when a summary is taken).
    #[inline]
    fn update(&mut self, e: Vec2, t: f64, h: f64) {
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
    fn finish(&mut self, t: f64) {
        if t > 0.0 {
            self.rms = (self.integral / t).sqrt();
        }
    }
}

/// A finished run: its summary and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Everything computed up to the end.
    pub summary: RunSummary,
    /// How it ended.
    pub outcome: Outcome,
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

/// Optional parts of a [`Simulation::run`].
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Called with the fraction done (0 to 1) about a hundred times (finite runs only).
    pub progress: Option<&'a mut dyn FnMut(f64)>,
    /// When set (by a signal handler, another thread), the run stops before its next step
    /// with [`Outcome::Interrupted`].
    pub stop: Option<&'a AtomicBool>,
}

/// A simulation in progress: constants (arm, settings, obstacles), the controller, and the
/// state, advanced one step at a time.
///
/// `step` and `run_until` allocate nothing; `run` adds a recorder and options.
pub struct Simulation<'a> {
    arm: Arm,
    config: SimConfig,
    controller: Box<dyn Controller + Send + 'a>,
    environments: Vec<Box<dyn Environment + 'a>>,
    /// Each obstacle's contact mode (touch-downs and lift-offs are located events).
    engaged: Vec<Option<bool>>,
    // The state and its clock.
    x: State,
    t: f64,
    steps: u64,
    total_steps: u64,
    /// The adaptive integrator's step size, carried between steps.
    hint: f64,
    /// The motor torque (saturated) at the present state; with a zero-order hold, the one
    /// held until `next_control`.
    tau: Vec2,
    next_control: Option<f64>,
    /// External force on the tip (N).
    push: Vec2,
    /// Work done on the arm so far.
    work: Work,
    summary: RunSummary,
    /// The step of the last sample given to a recorder.
    recorded_step: Option<u64>,
    outcome: Option<Outcome>,
}

/// Tip position and velocity, total contact force (tip on obstacles) and the Jacobian they
/// came from. `modes[i]`: obstacle `i`'s contact mode: `Some(true)` touching and
/// `Some(false)` apart, switched only at located events (see [`Environment::gap`]); `None`
/// for an obstacle without a gap, whose force follows the geometry alone.
#[inline]
fn measure(
    arm: &Arm,
    envs: &[Box<dyn Environment + '_>],
    modes: &[Option<bool>],
    x: &State,
) -> (Vec2, Vec2, Vec2, Mat2) {
    let j = jacobian(arm, x.q);
    let p = tip_position(arm, x.q);
    let v = j.mul_vec(x.qd);
    let mut f = [0.0, 0.0];
    for (e, mode) in envs.iter().zip(modes) {
        let fe = match mode {
            Some(true) => e.engaged_force(p, v),
            Some(false) => continue,
            None => e.contact_force(p, v),
        };
        f = [f[0] + fe[0], f[1] + fe[1]];
    }
    (p, v, f, j)
}

/// The contact force (tip on obstacles) and the joint torques of the external forces,
/// `Jᵀ (F_push − F)`; zero without obstacles or a push, at no cost.
#[inline]
fn external(
    arm: &Arm,
    envs: &[Box<dyn Environment + '_>],
    engaged: &[Option<bool>],
    push: Vec2,
    x: &State,
) -> (Vec2, Vec2) {
    if envs.is_empty() && push == [0.0, 0.0] {
        return ([0.0, 0.0], [0.0, 0.0]);
    }
    let (_, _, f, j) = measure(arm, envs, engaged, x);
    (f, j.tr_mul_vec([push[0] - f[0], push[1] - f[1]]))
}

/// Obstacle `i`'s mode changes over a step ending at `x`: not in contact and now touching,
/// or in contact and now apart.
#[inline]
fn switches(env: &dyn Environment, mode: Option<bool>, tip: Vec2) -> bool {
    match (mode, env.gap(tip)) {
        (Some(true), Some(g)) => g > 0.0,
        (Some(false), Some(g)) => g <= 0.0,
        _ => false,
    }
}

/// The most contact events located within one step; past it the rest of the step is taken
/// whole (a chattering contact).
const MAX_EVENTS_PER_STEP: usize = 8;

impl<'a> Simulation<'a> {
    /// Check the set-up and compute the controller's torque at `t = 0`.
    ///
    /// Errors (nothing has run): invalid settings; [`Error::NonFinite`] for the initial
    /// state; [`Error::InvalidSetting`] for an initial rate above `max_rate`; the
    /// controller's own error at `t = 0` (e.g. [`Error::Singular`]).
    pub fn new(setup: SimSetup<'a>) -> Result<Simulation<'a>> {
        let SimSetup {
            arm,
            config,
            controller,
            environments,
            initial,
        } = setup;
        config.validate()?;
        check_finite("initial q", initial.q)?;
        check_finite("initial qd", initial.qd)?;
        let rate = initial.qd[0].abs().max(initial.qd[1].abs());
        if rate > config.max_rate {
            return Err(Error::InvalidSetting {
                name: "initial qd",
                value: rate,
                rule: "is above max_rate (rad/s): lower the initial rates or raise max_rate",
            });
        }
        let tip0 = tip_position(&arm, initial.q);
        let engaged: Vec<Option<bool>> = environments
            .iter()
            .map(|e| e.gap(tip0).map(|g| g <= 0.0))
            .collect();
        let (f0, _) = external(&arm, &environments, &engaged, [0.0, 0.0], &initial);
        let tau = arm.saturate(controller.torque(&arm, 0.0, &initial, f0)?);
        // A start whose torque overflows (huge gains far from the set point) cannot run.
        check_finite("initial torque", tau)?;
        let balance = controller.equilibrium().map(Balance::start);
        let mut sim = Simulation {
            hint: config.dt,
            next_control: config.control_period,
            total_steps: config.steps(),
            arm,
            config,
            controller,
            environments,
            engaged,
            x: initial,
            t: 0.0,
            steps: 0,
            tau,
            push: [0.0, 0.0],
            work: Work::default(),
            summary: RunSummary {
                steps: 0,
                rows: 0,
                initial: Sample::default(),
                last: Sample::default(),
                max_joint_error: None,
                final_joint_error: None,
                max_tip_error: None,
                final_tip_error: None,
                peak_contact_force: 0.0,
                joint_error: None,
                tip_error: None,
                balance,
            },
            recorded_step: None,
            outcome: None,
        };
        let s = sim.sample();
        sim.summary.initial = s;
        sim.summary.last = s;
        sim.summary.peak_contact_force = norm(f0);
        sim.track(0.0);
        Ok(sim)
    }

    /// The arm.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }
    /// The settings.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }
    /// The controller.
    pub fn controller(&self) -> &(dyn Controller + Send + 'a) {
        self.controller.as_ref()
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.t
    }
    /// The present state.
    pub fn state(&self) -> State {
        self.x
    }
    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// How the run ended, or `None` while it goes on.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }
    /// The external force on the tip (N) set by [`Simulation::apply_tip_force`].
    pub fn tip_force(&self) -> Vec2 {
        self.push
    }

    /// The summary so far; `last` is the present sample while the run goes on.
    pub fn summary(&self) -> RunSummary {
        let mut s = self.summary;
        s.steps = self.steps;
        for e in [&mut s.joint_error, &mut s.tip_error].into_iter().flatten() {
            e.finish(self.t);
        }
        if self.outcome.is_none() {
            s.last = self.sample();
        }
        s
    }

    /// The present instant: time, state, motor torque, tip, contact force, energy.
    pub fn sample(&self) -> Sample {
        let x = &self.x;
        let (p, v, f, _) = measure(&self.arm, &self.environments, &self.engaged, x);
        let ctl = &self.controller;
        Sample {
            t: self.t,
            state: *x,
            tau: self.tau,
            tip: p,
            tip_velocity: v,
            contact_force: f,
            energy: energy(&self.arm, x.q, x.qd).total,
            work: self.work,
            controller_energy: ctl.stored_energy(&self.arm, self.t, x),
            reference_q: ctl.joint_reference(&self.arm, self.t),
            reference_tip: ctl.tip_reference(self.t),
        }
    }

    /// Replace the state (the clock keeps running); the controller's torque is computed
    /// afresh for it.
    ///
    /// Errors: [`Error::NonFinite`]; the controller's error at the new state (the old state
    /// is then kept).
    pub fn set_state(&mut self, x: State) -> Result<()> {
        check_finite("q", x.q)?;
        check_finite("qd", x.qd)?;
        let (f, _) = external(&self.arm, &self.environments, &self.engaged, self.push, &x);
        self.tau = self
            .arm
            .saturate(self.controller.torque(&self.arm, self.t, &x, f)?);
        self.x = x;
        Ok(())
    }

    /// Push on the tip with `force` (N, the force on the tip from outside, e.g. a hand) for
    /// the following steps, until changed; `[0, 0]` releases it. The joints feel `Jᵀ F`.
    ///
    /// Errors: [`Error::NonFinite`].
    pub fn apply_tip_force(&mut self, force: Vec2) -> Result<()> {
        self.push = check_finite("tip force", force)?;
        Ok(())
    }

    /// End the run now with [`Outcome::Interrupted`] (no effect once it has ended).
    pub fn interrupt(&mut self) {
        if self.outcome.is_none() {
            self.end(Outcome::Interrupted { time: self.t });
        }
    }

    fn end(&mut self, outcome: Outcome) {
        let t = self.t;
        for e in [&mut self.summary.joint_error, &mut self.summary.tip_error]
            .into_iter()
            .flatten()
        {
            e.finish(t);
        }
        self.summary.last = self.sample();
        self.summary.steps = self.steps;
        self.outcome = Some(outcome);
    }

    /// Tracking errors at the present state (every step; the tip only for controllers
    /// with a tip reference).
    fn track(&mut self, h: f64) {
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
                ev = [crate::lqr::wrap(ev[0]), crate::lqr::wrap(ev[1])];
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

    /// Time at the end of step `k`: `k dt`, and exactly `duration` for the last step.
    #[inline]
    fn time_of(&self, k: u64) -> f64 {
        if k == self.total_steps {
            self.config.duration
        } else {
            k as f64 * self.config.dt
        }
    }

    /// Take one step (the last one shortened to land on `duration`). Returns the outcome
    /// once the run has ended (and then takes no more steps), `None` while it goes on.
    pub fn step(&mut self) -> Option<&Outcome> {
        if self.outcome.is_none() {
            self.advance();
        }
        self.outcome.as_ref()
    }

    /// Step until the clock reaches `t` (s) (within a millionth of a step) or the run ends.
    /// Steps keep their size: the clock stops at the first step end at or past `t`.
    pub fn run_until(&mut self, t: f64) -> Option<&Outcome> {
        let slack = 1e-6 * self.config.dt;
        while self.outcome.is_none() && self.t < t - slack {
            self.advance();
        }
        self.outcome.as_ref()
    }

    /// One integrator step of length `h` from `(t, x)` with the obstacles in the modes
    /// `engaged`, and the work done over it.
    fn trial(
        &self,
        t: f64,
        x: &State,
        h: f64,
        engaged: &[Option<bool>],
        hint: &mut f64,
    ) -> Result<(State, Work)> {
        let continuous = self.config.control_period.is_none();
        let (arm, ctl, envs, push, held) = (
            &self.arm,
            &self.controller,
            &self.environments[..],
            self.push,
            self.tau,
        );
        let torques = |ts: f64, s: &State| -> Result<Torques> {
            let (f, external) = external(arm, envs, engaged, push, s);
            let motor = if continuous {
                arm.saturate(ctl.torque(arm, ts, s, f)?)
            } else {
                held
            };
            Ok(Torques { motor, external })
        };
        self.config
            .integrator
            .advance_accounted(arm, torques, t, x, h, hint)
    }

    /// Step from `t` to `t_next`, split at every located contact event (touch-down or
    /// lift-off of an obstacle with a [`Environment::gap`]): the step of length `h*` that
    /// ends on the surface is found by the Illinois variant of regula falsi on the gap.
    fn integrate_to(&mut self, t_next: f64) -> Result<(State, Work)> {
        let (mut t, mut x) = (self.t, self.x);
        let mut work = Work::default();
        let mut engaged = std::mem::take(&mut self.engaged);
        let mut events = 0;
        let result = loop {
            let h = t_next - t;
            let mut hint = self.hint;
            let (x1, w1) = match self.trial(t, &x, h, &engaged, &mut hint) {
                Ok(r) => r,
                Err(e) => break Err(e),
            };
            let tip1 = tip_position(&self.arm, x1.q);
            let switching = |i: usize| switches(self.environments[i].as_ref(), engaged[i], tip1);
            let event = (0..self.environments.len()).find(|&i| switching(i));
            let Some(_) = event.filter(|_| events < MAX_EVENTS_PER_STEP) else {
                self.hint = hint;
                work += w1;
                break Ok((x1, work));
            };
            // The earliest event among the obstacles that switch.
            let mut first: Option<(f64, usize)> = None;
            for i in (0..self.environments.len()).filter(|&i| switching(i)) {
                match self.locate(t, &x, h, &engaged, i) {
                    Ok(hs) => {
                        if first.is_none_or(|(best, _)| hs < best) {
                            first = Some((hs, i));
                        }
                    }
                    Err(e) => {
                        self.engaged = engaged;
                        return Err(e);
                    }
                }
            }
            let Some((hs, i)) = first else {
                self.hint = hint;
                work += w1;
                break Ok((x1, work));
            };
            if hs > 0.0 {
                let mut hint = self.hint;
                match self.trial(t, &x, hs, &engaged, &mut hint) {
                    Ok((xs, ws)) => {
                        x = xs;
                        work += ws;
                        t += hs;
                    }
                    Err(e) => break Err(e),
                }
            }
            engaged[i] = engaged[i].map(|on| !on);
            events += 1;
            if t_next - t <= 1e-12 * self.config.dt {
                break Ok((x, work));
            }
        };
        self.engaged = engaged;
        result
    }

    /// The step length in `[0, h]` at which obstacle `i`'s gap crosses zero, from `(t, x)`.
    fn locate(&self, t: f64, x: &State, h: f64, engaged: &[Option<bool>], i: usize) -> Result<f64> {
        let env = self.environments[i].as_ref();
        let gap_after = |hs: f64| -> Result<f64> {
            if hs <= 0.0 {
                return Ok(env.gap(tip_position(&self.arm, x.q)).unwrap_or(0.0));
            }
            let mut hint = self.hint;
            let (xs, _) = self.trial(t, x, hs, engaged, &mut hint)?;
            Ok(env.gap(tip_position(&self.arm, xs.q)).unwrap_or(0.0))
        };
        let (mut a, mut b) = (0.0, h);
        let (mut ga, mut gb) = (gap_after(a)?, gap_after(b)?);
        if (ga > 0.0) == (gb > 0.0) {
            // Already across at the start (rounding at an earlier event): switch now.
            return Ok(0.0);
        }
        let mut side = 0;
        for _ in 0..60 {
            if (b - a) <= 1e-10 * h || ga.abs().min(gb.abs()) < 1e-13 {
                break;
            }
            let c = (a * gb - b * ga) / (gb - ga);
            let c = if c.is_finite() && c > a && c < b {
                c
            } else {
                0.5 * (a + b)
            };
            let gc = gap_after(c)?;
            if (gc > 0.0) == (ga > 0.0) {
                (a, ga) = (c, gc);
                if side == -1 {
                    gb *= 0.5;
                }
                side = -1;
            } else {
                (b, gb) = (c, gc);
                if side == 1 {
                    ga *= 0.5;
                }
                side = 1;
            }
        }
        // End on the far side of the surface: the new mode starts where the law switched.
        Ok(b)
    }

    fn advance(&mut self) {
        let k = self.steps + 1;
        let t_next = self.time_of(k);
        let h = t_next - self.t;
        let result = if self.environments.is_empty() {
            let mut hint = self.hint;
            let r = self.trial(self.t, &self.x, h, &[], &mut hint);
            self.hint = hint;
            r
        } else {
            self.integrate_to(t_next)
        };
        let (x_new, work) = match result {
            Ok(r) => r,
            Err(Error::StepSizeUnderflow { time, step }) => {
                return self.end(Outcome::Diverged {
                    time,
                    cause: Divergence::StepSizeCollapse { step },
                })
            }
            Err(error) => {
                return self.end(Outcome::ControllerFailed {
                    time: self.t,
                    error,
                })
            }
        };
        if !x_new.is_finite() {
            return self.end(Outcome::Diverged {
                time: t_next,
                cause: Divergence::NonFinite {
                    q: x_new.q,
                    qd: x_new.qd,
                },
            });
        }
        let rate = x_new.qd[0].abs().max(x_new.qd[1].abs());
        self.x = x_new;
        self.work += work;
        self.t = t_next;
        self.steps = k;
        let (f, _) = external(
            &self.arm,
            &self.environments,
            &self.engaged,
            self.push,
            &self.x,
        );
        self.summary.peak_contact_force = self.summary.peak_contact_force.max(norm(f));
        // Controller bookkeeping and, with a zero-order hold, a new torque when due.
        let updated = match (self.config.control_period, self.next_control) {
            (None, _) => self.control(f, h),
            (Some(tc), Some(due)) if self.t >= due - 1e-9 * self.config.dt => {
                self.next_control = Some(due + tc);
                self.control(f, tc)
            }
            _ => Ok(()),
        };
        if let Err(error) = updated {
            return self.end(Outcome::ControllerFailed {
                time: self.t,
                error,
            });
        }
        self.track(h);
        if rate > self.config.max_rate {
            self.end(Outcome::Diverged {
                time: self.t,
                cause: Divergence::RateLimit {
                    rate,
                    limit: self.config.max_rate,
                },
            });
        } else if k == self.total_steps {
            self.end(Outcome::Completed);
        }
    }

    /// The controller's update over `period` and its new (saturated) torque.
    fn control(&mut self, contact: Vec2, period: f64) -> Result<()> {
        let (arm, t, x) = (&self.arm, self.t, &self.x);
        self.controller.update(arm, t, x, contact, period)?;
        self.tau = arm.saturate(self.controller.torque(arm, t, x, contact)?);
        Ok(())
    }

    fn record(&mut self, recorder: &mut dyn Recorder) {
        if self.recorded_step == Some(self.steps) {
            return;
        }
        if !recorder.wants_samples() {
            self.recorded_step = Some(self.steps);
            self.summary.rows += 1;
            return;
        }
        let s = if self.outcome.is_some() {
            self.summary.last
        } else {
            self.sample()
        };
        recorder.record(&s);
        self.recorded_step = Some(self.steps);
        self.summary.rows += 1;
    }

    /// Run to the end, sending the first sample, every `record_every`-th one and the last
    /// to `recorder`. Returns the summary and the outcome (also when the run had already
    /// ended).
    pub fn run(&mut self, recorder: &mut dyn Recorder, options: RunOptions<'_>) -> Run {
        let RunOptions { mut progress, stop } = options;
        let every = self.config.record_every as u64;
        let report_every = (self.total_steps / 100).max(1);
        let finite = self.config.duration.is_finite();
        if self.outcome.is_none() {
            self.record(recorder);
        }
        while self.outcome.is_none() {
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                self.interrupt();
                break;
            }
            self.advance();
            if self.outcome.is_some() || self.steps.is_multiple_of(every) {
                self.record(recorder);
            }
            if finite && self.steps.is_multiple_of(report_every) {
                if let Some(p) = progress.as_mut() {
                    p(self.steps as f64 / self.total_steps as f64);
                }
            }
        }
        if self.recorded_step != Some(self.steps) {
            self.record(recorder);
        }
        Run {
            summary: self.summary(),
            outcome: self.outcome.clone().unwrap_or(Outcome::Completed),
        }
    }
}

/// Build a [`Simulation`] and run it to the end: the common case in one call.
///
/// Errors: only invalid settings, found before the first step (see [`Simulation::new`]).
/// A run that starts always returns its [`Run`], whatever the outcome.
pub fn simulate(
    setup: SimSetup<'_>,
    recorder: &mut dyn Recorder,
    options: RunOptions<'_>,
) -> Result<Run> {
    Ok(Simulation::new(setup)?.run(recorder, options))
}
