//! The stepping [`Simulation`]: it owns arm, controller, obstacles, integrator and state, and
//! advances them one step at a time; [`simulate`] runs one to the end.

use super::events::{external, measure};
use super::{
    Balance, Divergence, Outcome, Recorder, Run, RunOptions, RunSummary, Sample, SimConfig,
    SimSetup,
};
use crate::arm::Arm;
use crate::control::Controller;
use crate::dynamics::energy;
use crate::environment::Environment;
use crate::error::{check_finite, Error, Result};
use crate::integrate::{Torques, Work};
use crate::kinematics::tip_position;
use crate::linalg::{norm, Vec2};
use crate::statespace::State;
use std::sync::atomic::Ordering;

/// A simulation in progress: constants (arm, settings, obstacles), the controller, and the
/// state, advanced one step at a time.
///
/// `step` and `run_until` allocate nothing; `run` adds a recorder and options.
pub struct Simulation<'a> {
    pub(super) arm: Arm,
    pub(super) config: SimConfig,
    pub(super) controller: Box<dyn Controller + Send + 'a>,
    pub(super) environments: Vec<Box<dyn Environment + 'a>>,
    /// Each obstacle's contact mode (touch-downs and lift-offs are located events).
    pub(super) engaged: Vec<Option<bool>>,
    // The state and its clock.
    pub(super) x: State,
    pub(super) t: f64,
    pub(super) steps: u64,
    pub(super) total_steps: u64,
    /// The adaptive integrator's step size, carried between steps.
    pub(super) hint: f64,
    /// The motor torque (saturated) at the present state; with a zero-order hold, the one
    /// held until `next_control`.
    pub(super) tau: Vec2,
    pub(super) next_control: Option<f64>,
    /// External force on the tip (N).
    pub(super) push: Vec2,
    /// Work done on the arm so far.
    pub(super) work: Work,
    pub(super) summary: RunSummary,
    /// The step of the last sample given to a recorder.
    pub(super) recorded_step: Option<u64>,
    pub(super) outcome: Option<Outcome>,
}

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
        if arm.coulomb_time() > 0.0
            && matches!(config.integrator, crate::Integrator::SemiImplicitEuler)
        {
            // Its implicit friction is the rate-only law F(q̇_new): it would drop κ silently.
            return Err(Error::InvalidSetting {
                name: "integrator",
                value: arm.coulomb_time(),
                rule: "semi_implicit_euler takes the friction without its qdd-dependence: with coulomb_time > 0 use rk4, euler or dormand_prince",
            });
        }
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

    pub(super) fn end(&mut self, outcome: Outcome) {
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
    pub(super) fn trial(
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

    fn advance(&mut self) {
        let k = self.steps + 1;
        let t_next = self.time_of(k);
        let h = t_next - self.t;
        let (x_new, work) = match self.integrate_step(t_next) {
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
        if let Err(error) = self.control_when_due(f, h) {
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

    /// Integrate from the present state to `t_next`: one trial step without obstacles, else
    /// split at the located contact events.
    fn integrate_step(&mut self, t_next: f64) -> Result<(State, Work)> {
        let h = t_next - self.t;
        if self.environments.is_empty() {
            let mut hint = self.hint;
            let r = self.trial(self.t, &self.x, h, &[], &mut hint);
            self.hint = hint;
            r
        } else {
            self.integrate_to(t_next)
        }
    }

    /// Controller bookkeeping after a step of length `h` with contact force `f`: every step
    /// for continuous control; with a zero-order hold, a new torque when one is due.
    fn control_when_due(&mut self, f: Vec2, h: f64) -> Result<()> {
        match (self.config.control_period, self.next_control) {
            (None, _) => self.control(f, h),
            (Some(tc), Some(due)) if self.t >= due - 1e-9 * self.config.dt => {
                self.next_control = Some(due + tc);
                self.control(f, tc)
            }
            _ => Ok(()),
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
