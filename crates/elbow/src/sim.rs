//! The simulation loop: integrator, controller (continuous or sampled with a zero-order
//! hold), torque limits, the wall, divergence detection, and a recorder.
//!
//! ```text
//! τ_applied = sat(τ_controller) − Jᵀ F_contact         F_contact: tip on wall
//! M q̈ + C q̇ + g + B q̇ = τ_applied
//! ```
//!
//! With no control period the controller is part of the ODE: it is evaluated at every
//! integrator stage, so a smooth control law keeps the integrator's order (needed to conserve
//! a spring's energy to 1e-6). With a control period `T_c` the torque is computed every `T_c`
//! seconds and held in between, as a digital controller would.

use crate::arm::Arm;
use crate::control::Controller;
use crate::dynamics::energy;
use crate::environment::Wall;
use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::kinematics::{jacobian, tip_position};
use crate::linalg::{norm, sub, Mat2, Vec2};
use crate::statespace::State;
use std::cell::Cell;

/// How to run a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// The time stepper.
    pub integrator: Integrator,
    /// Step (s), > 0; also the recording interval before decimation.
    pub dt: f64,
    /// Simulated time (s), > 0.
    pub duration: f64,
    /// Controller period `T_c` (s) with a zero-order hold, or `None` for continuous control.
    pub control_period: Option<f64>,
    /// A joint rate (rad/s) above which the state counts as exploding.
    pub max_rate: f64,
    /// Record every N-th step (≥ 1); the first and the last state are always recorded.
    pub record_every: usize,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            integrator: Integrator::Rk4,
            dt: 1e-3,
            duration: 5.0,
            control_period: None,
            max_rate: 1e4,
            record_every: 1,
        }
    }
}

impl SimConfig {
    fn validate(&self) -> Result<()> {
        let bad = |name, value, rule| Err(Error::InvalidSetting { name, value, rule });
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt", self.dt, "must be finite and > 0 (s)");
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad("duration", self.duration, "must be finite and > 0 (s)");
        }
        if self.duration / self.dt > 1e11 {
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
    /// Force the tip exerts on the wall (N); zero without contact.
    pub contact_force: Vec2,
    /// Mechanical energy `T + V` of the arm (J).
    pub energy: f64,
}

impl Sample {
    /// The sample as one flat row, in the order of `elbow simulate`'s CSV columns:
    /// `t, q1, q2, qd1, qd2, tau1, tau2, x, y, xd, yd, fx, fy, energy`.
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
}

impl Recorder for Vec<Sample> {
    fn record(&mut self, sample: &Sample) {
        self.push(*sample);
    }
}

/// What a finished run reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// Steps taken.
    pub steps: u64,
    /// The last recorded sample: the final state when the run completes.
    pub last: Sample,
    /// Energy `T + V` at the start (J).
    pub initial_energy: f64,
    /// Largest joint tracking error `max_t ‖q − q_d(t)‖` (rad), if the controller has a reference.
    pub max_joint_error: Option<f64>,
    /// Final joint tracking error (rad).
    pub final_joint_error: Option<f64>,
    /// Largest tip error `max_t ‖p − p_d(t)‖` (m), if the controller has a tip reference.
    pub max_tip_error: Option<f64>,
    /// Final tip error (m).
    pub final_tip_error: Option<f64>,
}

/// Tip position and velocity, contact force (tip on wall) and the Jacobian they came from.
fn measure(arm: &Arm, wall: Option<&Wall>, x: &State) -> (Vec2, Vec2, Vec2, Mat2) {
    let j = jacobian(arm, x.q);
    let p = tip_position(arm, x.q);
    let v = j.mul_vec(x.qd);
    let f = wall.map_or([0.0, 0.0], |w| w.contact_force(p, v));
    (p, v, f, j)
}

/// The contact force (tip on wall) and the joint torques it causes, `−Jᵀ F`; zero without a
/// wall, at no cost.
#[inline]
fn contact(arm: &Arm, wall: Option<&Wall>, x: &State) -> (Vec2, Vec2) {
    if wall.is_none() {
        return ([0.0, 0.0], [0.0, 0.0]);
    }
    let (_, _, f, j) = measure(arm, wall, x);
    let jf = j.tr_mul_vec(f);
    (f, [-jf[0], -jf[1]])
}

/// Run from `x0` for `config.duration`, sending samples to `recorder` and the fraction done
/// (0 to 1) to `progress` about a hundred times.
///
/// Errors: invalid settings (before anything runs); [`Error::NonFinite`] for `x0`;
/// [`Error::Diverged`] naming the time, when the state becomes non-finite or a joint rate
/// exceeds `max_rate` (everything up to the last finite state has been recorded); a
/// controller's error, likewise after recording what came before.
pub fn simulate(
    arm: &Arm,
    config: &SimConfig,
    controller: &mut dyn Controller,
    wall: Option<&Wall>,
    x0: State,
    recorder: &mut dyn Recorder,
    progress: &mut dyn FnMut(f64),
) -> Result<RunSummary> {
    config.validate()?;
    crate::error::check_finite("initial q", x0.q)?;
    crate::error::check_finite("initial qd", x0.qd)?;
    let steps = (config.duration / config.dt).round().max(1.0) as u64;
    let dt = config.dt;
    let mut x = x0;
    let mut t = 0.0;
    let mut hint = dt;
    let initial_energy = energy(arm, x.q, x.qd).total;

    let mut summary = RunSummary {
        steps: 0,
        last: Sample::default(),
        initial_energy,
        max_joint_error: None,
        final_joint_error: None,
        max_tip_error: None,
        final_tip_error: None,
    };
    // Tracking errors, every step; the tip is computed only for controllers with a tip
    // reference.
    let track = |s: &mut RunSummary, ctl: &dyn Controller, t: f64, x: &State| {
        if let Some(qr) = ctl.joint_reference(arm, t) {
            let e = norm(sub(x.q, qr));
            s.max_joint_error = Some(s.max_joint_error.map_or(e, |m| m.max(e)));
            s.final_joint_error = Some(e);
        }
        if let Some(pr) = ctl.tip_reference(t) {
            let e = norm(sub(tip_position(arm, x.q), pr));
            s.max_tip_error = Some(s.max_tip_error.map_or(e, |m| m.max(e)));
            s.final_tip_error = Some(e);
        }
    };

    // The torque the motors apply at the start of the current step (and held, with a ZOH).
    let (f0, _) = contact(arm, wall, &x);
    let mut held = arm.saturate(controller.torque(arm, t, &x, f0)?);
    let mut next_control = config.control_period;
    let report_every = (steps / 100).max(1);

    let sample_at = |t: f64, x: &State, tau: Vec2| {
        let (p, v, f, _) = measure(arm, wall, x);
        Sample {
            t,
            state: *x,
            tau,
            tip: p,
            tip_velocity: v,
            contact_force: f,
            energy: energy(arm, x.q, x.qd).total,
        }
    };
    let first = sample_at(t, &x, held);
    recorder.record(&first);
    track(&mut summary, controller, t, &x);
    summary.last = first;

    for n in 1..=steps {
        let t_next = n as f64 * dt;
        let stage_error: Cell<Option<Error>> = Cell::new(None);
        let x_new = {
            let ctl: &dyn Controller = controller;
            let continuous = config.control_period.is_none();
            let torque = |ts: f64, s: &State| {
                let (f, tau_contact) = contact(arm, wall, s);
                let tau = if continuous {
                    match ctl.torque(arm, ts, s, f) {
                        Ok(tau) => arm.saturate(tau),
                        Err(e) => {
                            stage_error.set(Some(e));
                            [0.0, 0.0]
                        }
                    }
                } else {
                    held
                };
                // The wall pushes on the tip with −F: Jᵀ(−F).
                [tau[0] + tau_contact[0], tau[1] + tau_contact[1]]
            };
            config.integrator.advance(arm, torque, t, &x, dt, &mut hint)
        };
        if let Some(e) = stage_error.take() {
            return Err(e);
        }
        let x_new = match x_new {
            Ok(s) => s,
            Err(Error::StepSizeUnderflow { time, step }) => {
                return Err(Error::Diverged {
                    time,
                    reason: format!("the adaptive integrator needed a step of {step:e} s; the motion is exploding or too stiff"),
                })
            }
            Err(e) => return Err(e),
        };
        if !x_new.is_finite() {
            return Err(Error::Diverged {
                time: t_next,
                reason: format!(
                    "the state became non-finite (q = [{}, {}], qd = [{}, {}]); reduce dt or the gains",
                    x_new.q[0], x_new.q[1], x_new.qd[0], x_new.qd[1]
                ),
            });
        }
        let rate = x_new.qd[0].abs().max(x_new.qd[1].abs());
        let exploding = rate > config.max_rate;
        x = x_new;
        t = t_next;
        let (f, _) = contact(arm, wall, &x);
        // Controller bookkeeping and, with a zero-order hold, a new torque when due.
        match (config.control_period, next_control) {
            (None, _) => {
                controller.update(arm, t, &x, f, dt)?;
                held = arm.saturate(controller.torque(arm, t, &x, f)?);
            }
            (Some(tc), Some(due)) if t >= due - 1e-9 * dt => {
                controller.update(arm, t, &x, f, tc)?;
                held = arm.saturate(controller.torque(arm, t, &x, f)?);
                next_control = Some(due + tc);
            }
            _ => {}
        }
        summary.steps = n;
        track(&mut summary, controller, t, &x);
        // A full sample (kinematics, contact, energy) only when it is recorded.
        if n % config.record_every as u64 == 0 || n == steps || exploding {
            let s = sample_at(t, &x, held);
            summary.last = s;
            recorder.record(&s);
        }
        if exploding {
            return Err(Error::Diverged {
                time: t,
                reason: format!(
                    "a joint rate reached {rate:.3e} rad/s (limit {:.0e}); reduce dt or the gains",
                    config.max_rate
                ),
            });
        }
        if n % report_every == 0 {
            progress(n as f64 / steps as f64);
        }
    }
    Ok(summary)
}
