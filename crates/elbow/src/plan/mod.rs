//! Trajectory optimisation: a problem ([`Problem`]: arm, knots, start, goal, quadratic cost
//! with wrapped angle errors, torque boxes), a solver ([`solve`]: iLQR / box-DDP on the
//! exact step derivatives) and its result ([`Solution`]: states, torques, feedback gains).
//!
//! ```
//! use elbow::plan::{solve, CostWeights, Options, Problem};
//! use elbow::{integrate::Integrator, Arm, State};
//! // Raise the default arm from hanging to upright in 2 s with 100 knots.
//! let arm = Arm::default().with_torque_limits(Some([40.0, 20.0]))?;
//! let cost = CostWeights { state: [1.0, 1.0, 0.1, 0.1], torque: [0.01, 0.01], terminal: [1e3; 4] };
//! let down = State::new([-std::f64::consts::FRAC_PI_2, 0.0], [0.0, 0.0]);
//! let up = State::new([std::f64::consts::FRAC_PI_2, 0.0], [0.0, 0.0]);
//! let problem = Problem::new(arm, Integrator::Rk4, 0.02, 100, down, up, cost)?;
//! let plan = solve(&problem, None, &Options::default())?;
//! assert!(plan.converged(), "{}", plan.stop.reason());
//! # Ok::<(), elbow::Error>(())
//! ```

mod boxqp;
mod ilqr;
mod problem;

pub use ilqr::{solve, Options, Regularisation, Solution, Solver, Stop, Tracking};
pub use problem::{AbsCost, CostWeights, HeightCost, HeightShape, Problem, MAX_KNOTS};
