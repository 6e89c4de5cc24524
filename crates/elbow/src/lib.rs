#![doc = include_str!("../README.md")]
//!
//! # Conventions
//! SI units throughout; angles in radians. The base is at the origin, x points right, y up,
//! gravity acts along −y, and `q = (0, 0)` lays both links along +x. `q2` is relative to
//! link 1 unless a name says `absolute`. Positive angles and torques are counter-clockwise.
//!
//! # Contents
//! - [`Arm`], [`Link`]: parameters and presets.
//! - [`angles`]: relative ↔ absolute conventions, angle wrapping.
//! - [`kinematics`]: forward, differential and inverse kinematics.
//! - [`statics`]: `τ = Jᵀ F` and back.
//! - [`dynamics`]: `M`, `C`, `g`, forward/inverse dynamics, energy, `Λ`.
//! - [`statespace`]: `ṡ = f(s, τ)`, linearisation, equilibria.
//! - [`lqr`]: continuous and discrete Riccati solvers, LQR design about an equilibrium.
//! - [`underactuated`]: the LQR balance and the energy swing-up controllers (acrobot, pendubot).
//! - [`integrate`]: Euler, semi-implicit Euler, RK4, Dormand–Prince 5(4).
//! - [`control`]: the [`Controller`] trait and the controllers.
//! - [`environment`]: the [`Environment`] trait and a wall with penalty contact.
//! - [`trajectory`]: joint polynomials, Cartesian lines and circles.
//! - [`sim`]: the stepping [`Simulation`], [`simulate`], outcomes, recorders, the energy account.
//! - [`batch`]: forward dynamics and RK4 over many states at once (struct of arrays).
//! - [`compat`]: other libraries' versions to the last bit (Gymnasium's Acrobot-v1).
//! - [`simd`]: the one runtime test of the CPU's vector instructions.
//! - [`trig`]: the branch-free `sin_cos` the hot paths use.

pub mod angles;
mod arm;
pub mod batch;
pub mod compat;
pub mod control;
pub mod derivatives;
pub mod dynamics;
pub mod environment;
mod error;
pub mod integrate;
pub mod kinematics;
pub mod linalg;
pub mod lqr;
pub mod plan;
pub mod realaigym;
pub mod sim;
pub mod simd;
pub mod statespace;
pub mod statics;
pub mod sysid;
pub mod trajectory;
pub mod trig;
pub mod underactuated;

pub use arm::{Arm, DhRow, Inertia, Link};
pub use control::Controller;
pub use environment::{Environment, Wall};
pub use error::{Error, Result};
pub use integrate::{Integrator, Tolerances, Torques, Work};
pub use kinematics::{
    forward_kinematics, ik, ik_all, ik_near, jacobian, ElbowBranch, IkSolution, IkSolutions, Pose,
    Workspace, SINGULARITY_TOLERANCE,
};
pub use linalg::{Mat2, Vec2};
pub use sim::{
    simulate, Balance, Divergence, ErrorStats, Outcome, Recorder, Run, RunOptions, RunSummary,
    Sample, SimConfig, SimSetup, Simulation,
};
pub use statespace::State;
