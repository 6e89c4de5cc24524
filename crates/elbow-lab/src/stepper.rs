//! A stepping simulation with the shape of the planned `elbow::sim::Simulation` (issue 9),
//! kept here only until that type lands in the library; then this file goes and the lab
//! uses the library's.
//!
//! The dynamics are the library's (`Integrator::advance`, the controllers, the wall); what
//! is here is the loop around them, as in `elbow::simulate`, plus a held external tip force:
//!
//! ```text
//! M q̈ + C q̇ + g + B q̇ = sat(τ_controller) − Jᵀ F_contact + Jᵀ F_push
//! ```
//! `F_contact` is the force the tip exerts on the wall, `F_push` the force applied ON the tip.

use elbow::control::Controller;
use elbow::dynamics::energy;
use elbow::kinematics::{jacobian, tip_position};
use elbow::{Arm, Error, Result, Sample, SimConfig, State, Vec2, Wall};
use std::cell::Cell;

/// Everything a simulation owns: the arm, its settings, the controller, the wall, the start.
pub struct SimSetup {
    /// The arm.
    pub arm: Arm,
    /// Integrator, step, duration (may be `f64::INFINITY`), control period, divergence limit.
    pub config: SimConfig,
    /// The feedback law.
    pub controller: Box<dyn Controller>,
    /// An optional wall the tip can touch.
    pub wall: Option<Wall>,
    /// The state at `t = 0`.
    pub initial: State,
}

/// How a simulation ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// It reached its duration.
    Completed,
    /// The state became non-finite or too fast.
    Diverged {
        /// Simulated time (s).
        time: f64,
        /// Why, in words.
        reason: String,
    },
    /// The controller returned an error.
    ControllerFailed {
        /// Simulated time (s).
        time: f64,
        /// The controller's error.
        error: Error,
    },
}

impl Outcome {
    /// One line for a person.
    pub fn message(&self) -> String {
        match self {
            Outcome::Completed => "simulation completed".into(),
            Outcome::Diverged { time, reason } => Error::Diverged {
                time: *time,
                reason: reason.clone(),
            }
            .to_string(),
            Outcome::ControllerFailed { time, error } => {
                format!("the controller failed at t = {time} s: {error}")
            }
        }
    }
}

/// A simulation advanced one step at a time.
pub struct Simulation {
    arm: Arm,
    config: SimConfig,
    controller: Box<dyn Controller>,
    wall: Option<Wall>,
    x: State,
    t: f64,
    hint: f64,
    held: Vec2,
    next_control: Option<f64>,
    push: Vec2,
    outcome: Option<Outcome>,
}

/// Tip position and velocity, contact force (tip on wall), Jacobian.
fn measure(arm: &Arm, wall: Option<&Wall>, x: &State) -> (Vec2, Vec2, Vec2, elbow::Mat2) {
    let j = jacobian(arm, x.q);
    let p = tip_position(arm, x.q);
    let v = j.mul_vec(x.qd);
    let f = wall.map_or([0.0, 0.0], |w| w.contact_force(p, v));
    (p, v, f, j)
}

impl Simulation {
    /// Validate the settings and the start, and evaluate the controller once at `t = 0`.
    pub fn new(setup: SimSetup) -> Result<Simulation> {
        let c = &setup.config;
        let bad = |name, value, rule| Err(Error::InvalidSetting { name, value, rule });
        if !(c.dt.is_finite() && c.dt > 0.0) {
            return bad("dt", c.dt, "must be finite and > 0 (s)");
        }
        if c.duration.is_nan() || c.duration <= 0.0 {
            return bad("duration", c.duration, "must be > 0 (s)");
        }
        if !setup.initial.is_finite() {
            return Err(Error::NonFinite {
                what: "initial q",
                value: setup.initial.q,
            });
        }
        let mut sim = Simulation {
            x: setup.initial,
            next_control: c.control_period,
            config: setup.config,
            arm: setup.arm,
            controller: setup.controller,
            wall: setup.wall,
            t: 0.0,
            hint: setup.config.dt,
            held: [0.0, 0.0],
            push: [0.0, 0.0],
            outcome: None,
        };
        let (_, _, f, _) = measure(&sim.arm, sim.wall.as_ref(), &sim.x);
        sim.held = sim
            .arm
            .saturate(sim.controller.torque(&sim.arm, 0.0, &sim.x, f)?);
        Ok(sim)
    }

    /// Advance one `dt` (the last step shortened to land on the duration). `Some` once the
    /// run has ended, and from then on.
    pub fn step(&mut self) -> Option<&Outcome> {
        if self.outcome.is_some() {
            return self.outcome.as_ref();
        }
        let dt = self.config.dt.min(self.config.duration - self.t);
        if dt <= 0.0 {
            self.outcome = Some(Outcome::Completed);
            return self.outcome.as_ref();
        }
        let (arm, wall, push) = (&self.arm, self.wall.as_ref(), self.push);
        let stage_error: Cell<Option<Error>> = Cell::new(None);
        let continuous = self.config.control_period.is_none();
        let held = self.held;
        let ctl: &dyn Controller = self.controller.as_ref();
        let torque = |ts: f64, s: &State| {
            let (_, _, f, j) = measure(arm, wall, s);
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
            // The wall pushes on the tip with −F, the user with F_push: Jᵀ(F_push − F).
            let ext = j.tr_mul_vec([push[0] - f[0], push[1] - f[1]]);
            [tau[0] + ext[0], tau[1] + ext[1]]
        };
        let advanced =
            self.config
                .integrator
                .advance(arm, torque, self.t, &self.x, dt, &mut self.hint);
        let t_next = self.t + dt;
        if let Some(error) = stage_error.take() {
            return self.fail(Outcome::ControllerFailed {
                time: self.t,
                error,
            });
        }
        let x_new = match advanced {
            Ok(x) => x,
            Err(Error::StepSizeUnderflow { time, step }) => {
                return self.fail(Outcome::Diverged {
                    time,
                    reason: format!("the adaptive integrator needed a step of {step:e} s; the motion is exploding or too stiff"),
                })
            }
            Err(error) => return self.fail(Outcome::ControllerFailed { time: self.t, error }),
        };
        if !x_new.is_finite() {
            return self.fail(Outcome::Diverged {
                time: t_next,
                reason: "the state became non-finite; reduce dt or the gains".into(),
            });
        }
        let rate = x_new.qd[0].abs().max(x_new.qd[1].abs());
        self.x = x_new;
        self.t = t_next;
        if rate > self.config.max_rate {
            return self.fail(Outcome::Diverged {
                time: t_next,
                reason: format!(
                    "a joint rate reached {rate:.3e} rad/s (limit {:.0e}); reduce dt or the gains",
                    self.config.max_rate
                ),
            });
        }
        let (_, _, f, _) = measure(&self.arm, self.wall.as_ref(), &self.x);
        let due = match (self.config.control_period, self.next_control) {
            (None, _) => Some(dt),
            (Some(tc), Some(next)) if self.t >= next - 1e-9 * self.config.dt => {
                self.next_control = Some(next + tc);
                Some(tc)
            }
            _ => None,
        };
        if let Some(period) = due {
            let updated = self
                .controller
                .update(&self.arm, self.t, &self.x, f, period)
                .and_then(|()| self.controller.torque(&self.arm, self.t, &self.x, f));
            match updated {
                Ok(tau) => self.held = self.arm.saturate(tau),
                Err(error) => {
                    return self.fail(Outcome::ControllerFailed {
                        time: self.t,
                        error,
                    })
                }
            }
        }
        if self.t >= self.config.duration {
            self.outcome = Some(Outcome::Completed);
        }
        self.outcome.as_ref()
    }

    fn fail(&mut self, o: Outcome) -> Option<&Outcome> {
        self.outcome = Some(o);
        self.outcome.as_ref()
    }

    /// Step until the time reaches `t` (s) or the run ends.
    pub fn run_until(&mut self, t: f64) -> Option<&Outcome> {
        while self.outcome.is_none() && self.t < t - 1e-12 {
            self.step();
        }
        self.outcome.as_ref()
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.x
    }

    /// The current simulated time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The step `dt` (s).
    pub fn dt(&self) -> f64 {
        self.config.dt
    }

    /// Hold an external force ON the tip (N) until changed; `[0, 0]` releases.
    pub fn apply_tip_force(&mut self, force: Vec2) {
        self.push = force;
    }

    /// The held external tip force (N).
    pub fn tip_force(&self) -> Vec2 {
        self.push
    }

    /// The instant "now": time, state, motor torques, tip, contact force, energy.
    pub fn sample(&self) -> Sample {
        let (p, v, f, _) = measure(&self.arm, self.wall.as_ref(), &self.x);
        Sample {
            t: self.t,
            state: self.x,
            tau: self.held,
            tip: p,
            tip_velocity: v,
            contact_force: f,
            energy: energy(&self.arm, self.x.q, self.x.qd).total,
        }
    }

    /// How the run ended, if it has.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// The arm.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The wall, if any.
    pub fn wall(&self) -> Option<&Wall> {
        self.wall.as_ref()
    }
}
