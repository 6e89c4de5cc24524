//! The simulator: a stepping [`Simulation`] that owns arm, controller, obstacles, integrator
//! and state, and [`simulate`], a loop over it that records samples.
//!
//! ```text
//! τ_applied = sat(τ_controller) + Jᵀ (F_push − Σ F_contact)
//! M q̈ + C q̇ + g + B q̇ = τ_applied
//! ```
//! `F_contact` is the force the tip exerts on each obstacle ([`Environment`](crate::Environment)), `F_push` an
//! external force on the tip ([`Simulation::apply_tip_force`]).
//!
//! With no control period the controller is part of the ODE: it is evaluated at every
//! integrator stage, so a smooth control law keeps the integrator's order (needed to conserve
//! a spring's energy to 1e-6). With a control period `T_c` the torque is computed every `T_c`
//! seconds and held in between, as a digital controller would.
//!
//! **Energy account.** Every step also integrates the work of the motors, of the external
//! forces on the tip and of friction, with the step's own quadrature
//! ([`Integrator::advance_accounted`](crate::Integrator::advance_accounted)); each [`Sample`] carries the sums so far, so
//! `E(t) − E(0) − W(t)` measures the integrator's error alone, whatever the controller does.
//!
//! **Contact events.** An obstacle with a [`Environment::gap`](crate::Environment::gap) switches its force on and off
//! at located instants: a step in which the tip crosses the surface is split where it does,
//! and the force law changes mode there, so the jump of a damped contact is not smeared over
//! a step (which costs RK4 at 1 ms about 4e-5 of the energy in the wall-push scenario).
//!
//! A run ends in exactly one [`Outcome`]: it completed at `duration` (the last step is
//! shortened to land on it), it diverged (a typed [`Divergence`]), the controller failed, or
//! it was interrupted. Only settings that are invalid before the first step are an `Err`;
//! every run that starts returns a [`Run`] whose [`RunSummary`] is filled, whatever the
//! outcome, with everything computed up to the end.
//!
//! # Layout, by stage
//! - `config`: what a run is asked to do ([`SimConfig`], [`SimSetup`],
//!   [`RunOptions`]) and the checks made before the first step.
//! - `simulation`: the stepping [`Simulation`] and [`simulate`].
//! - `events`: the contact forces on the tip and the location of contact events within a step.
//! - `metrics`: the task metrics taken at every step ([`ErrorStats`], [`Balance`]).
//! - `record`: what a run hands out ([`Sample`]) and where it goes ([`Recorder`], [`Discard`]).
//! - `outcome`: how a run ended ([`Outcome`], [`Divergence`]) and what it reports ([`Run`],
//!   [`RunSummary`]).

mod config;
mod events;
mod metrics;
mod outcome;
mod record;
mod simulation;

pub use config::{RunOptions, SimConfig, SimSetup};
pub use metrics::{Balance, ErrorStats};
pub use outcome::{Divergence, Outcome, Run, RunSummary};
pub use record::{Discard, Recorder, Sample};
pub use simulation::{simulate, Simulation};
