//! One control step of many arms at once, for the `Reach` and `WallPush` environments.
//!
//! Each env `i` holds a state `(q1, q2, q̇1, q̇2)` (rad, rad/s) and gets joint torques `τ_i`
//! (N·m, clamped to the arm's limits) held over the step. Without a wall the step is the
//! library's [`elbow::Integrator::advance`]. With a wall it is one step of the library's
//! [`Simulation`] with that wall as its [`elbow::Environment`]: the same penalty contact
//! and the same located touch-down and lift-off events as `elbow simulate`, so a WallPush
//! trajectory is the command's (tested in `tests/test_envs.py`). The loop runs with the GIL
//! released, in parallel for large batches.

use crate::arm::PyArm;
use crate::value_error;
use crate::vectorized::busy;
use elbow::kinematics::tip_position;
use elbow::sim::{Divergence, Outcome};
use elbow::{Arm, Controller, Integrator, SimConfig, SimSetup, Simulation, State, Vec2, Wall};
use numpy::{PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use rayon::prelude::*;

/// Rows per parallel task.
const ROWS: usize = 256;

/// A wall as Python passes it: `(point, normal, stiffness, damping, friction)`.
type PyWall = ([f64; 2], [f64; 2], f64, f64, f64);

/// Build a wall, with the library's checks (ValueError for a bad one).
fn wall_of(w: PyWall) -> PyResult<Wall> {
    Wall::new(w.0, w.1, w.2, w.3, w.4).map_err(value_error)
}

/// Check an integrator name: `"euler"`, `"semi_implicit_euler"`, `"rk4"`, `"dopri45"`.
fn integrator_of(name: &str) -> PyResult<Integrator> {
    Integrator::from_name(name).ok_or_else(|| {
        value_error(format!(
            "unknown integrator '{name}' (euler, semi_implicit_euler, rk4, dopri45)"
        ))
    })
}

/// The env's action as a controller: joint torques (N·m) held over the step (the
/// simulator saturates them to the arm's limits).
struct Held(Vec2);

impl Controller for Held {
    fn torque(&self, _: &Arm, _: f64, _: &State, _: Vec2) -> elbow::Result<Vec2> {
        Ok(self.0)
    }
}

/// One env's step under torque `tau` (N·m): the new state, the tip position (m) and the
/// force the tip exerts on the wall (N) there.
type Stepped = elbow::Result<(State, Vec2, Vec2)>;

/// One step without obstacles: [`Integrator::advance`] under the saturated torques.
fn free_step(arm: &Arm, integ: Integrator, dt: f64, x: State, tau: Vec2) -> Stepped {
    let motor = arm.saturate(tau);
    let mut hint = dt;
    let nx = integ.advance(arm, |_, _| Ok(motor), 0.0, &x, dt, &mut hint)?;
    Ok((nx, tip_position(arm, nx.q), [0.0, 0.0]))
}

/// One step against `wall`: a [`Simulation`] of one step of `dt` from `x`, as `elbow
/// simulate` takes each of its steps (the contact mode follows from the gap at `x`, as it
/// does at the end of every step of a run). A state that is not finite (a diverged env about
/// to be reset) passes through; one that becomes so is returned as it came out.
fn wall_step(arm: &Arm, config: SimConfig, wall: Wall, x: State, tau: Vec2) -> Stepped {
    if !x.is_finite() {
        return Ok((x, tip_position(arm, x.q), [f64::NAN; 2]));
    }
    let mut sim = Simulation::new(SimSetup {
        arm: arm.clone(),
        config,
        controller: Box::new(Held(tau)),
        environments: vec![Box::new(wall)],
        initial: x,
    })?;
    match sim.step() {
        Some(Outcome::Diverged {
            time,
            cause: Divergence::StepSizeCollapse { step },
        }) => Err(elbow::Error::StepSizeUnderflow {
            time: *time,
            step: *step,
        }),
        Some(Outcome::Diverged {
            cause: Divergence::NonFinite { q, qd },
            ..
        }) => {
            let nx = State::new(*q, *qd);
            Ok((nx, tip_position(arm, nx.q), [f64::NAN; 2]))
        }
        Some(Outcome::ControllerFailed { error, .. }) => Err(error.clone()),
        _ => {
            let s = sim.sample();
            Ok((s.state, s.tip, s.contact_force))
        }
    }
}

/// Advance every env's `state` (N×4) by `dt` (s) under torques `tau` (N×2, N·m), in place;
/// write the tip position (m) and the force the tip exerts on the wall (N, zero without a
/// wall) at the new state into `tip` and `force` (N×2 each). Returns the rows whose step
/// failed (the library refused it: a state that is not finite, a collapsing step size):
/// each keeps its state, with the tip there and zero force; one env's failure never stops
/// the others. Raises ValueError for a bad setting or a non-finite torque, RuntimeError
/// when another thread is using the arrays (an env stepped from two threads at once).
#[pyfunction]
#[pyo3(signature = (arm, integrator, dt, state, tau, tip, force, wall=None))]
#[allow(clippy::too_many_arguments)]
fn arm_env_step(
    py: Python<'_>,
    arm: PyRef<'_, PyArm>,
    integrator: &str,
    dt: f64,
    state: &Bound<'_, PyArray2<f64>>,
    tau: &Bound<'_, PyArray2<f64>>,
    tip: &Bound<'_, PyArray2<f64>>,
    force: &Bound<'_, PyArray2<f64>>,
    wall: Option<PyWall>,
) -> PyResult<Vec<usize>> {
    let mut state = state.try_readwrite().map_err(|_| busy("state"))?;
    let tau = tau.try_readonly().map_err(|_| busy("tau"))?;
    let mut tip = tip.try_readwrite().map_err(|_| busy("tip"))?;
    let mut force = force.try_readwrite().map_err(|_| busy("force"))?;
    let arm = arm.inner.clone();
    let integ = integrator_of(integrator)?;
    let wall = wall.map(wall_of).transpose()?;
    let config = SimConfig {
        integrator: integ,
        dt,
        duration: dt,
        control_period: None,
        // Only a state that stops being finite ends an env's episode.
        max_rate: f64::INFINITY,
        record_every: 1,
    };
    config.validate().map_err(value_error)?;
    let bad = || value_error("arm_env_step: arrays must be C-contiguous, N×4 and N×2");
    let st = state.as_slice_mut().map_err(|_| bad())?;
    let n = st.len() / 4;
    let ta = tau.as_slice().map_err(|_| bad())?;
    let tp = tip.as_slice_mut().map_err(|_| bad())?;
    let fo = force.as_slice_mut().map_err(|_| bad())?;
    if st.len() != 4 * n || ta.len() != 2 * n || tp.len() != 2 * n || fo.len() != 2 * n {
        return Err(bad());
    }
    if let Some(c) = ta
        .chunks_exact(2)
        .find(|c| !(c[0].is_finite() && c[1].is_finite()))
    {
        return Err(value_error(elbow::Error::NonFinite {
            what: "tau",
            value: [c[0], c[1]],
        }));
    }
    let one = |x: State, t: Vec2| match wall {
        None => free_step(&arm, integ, dt, x, t),
        Some(w) => wall_step(&arm, config, w, x, t),
    };
    // Rows `first..` of one block; the indices of the rows that failed.
    let rows = |first: usize, st: &mut [f64], ta: &[f64], tp: &mut [f64], fo: &mut [f64]| {
        let mut failed = Vec::new();
        for i in 0..ta.len() / 2 {
            let x = State::new([st[4 * i], st[4 * i + 1]], [st[4 * i + 2], st[4 * i + 3]]);
            let (nx, p, f) = match one(x, [ta[2 * i], ta[2 * i + 1]]) {
                Ok(r) => r,
                Err(_) => {
                    failed.push(first + i);
                    (x, tip_position(&arm, x.q), [0.0, 0.0])
                }
            };
            st[4 * i..4 * i + 4].copy_from_slice(&nx.to_array());
            tp[2 * i..2 * i + 2].copy_from_slice(&p);
            fo[2 * i..2 * i + 2].copy_from_slice(&f);
        }
        failed
    };
    Ok(py.detach(|| {
        if n < 2 * ROWS {
            rows(0, st, ta, tp, fo)
        } else {
            crate::parallel::install(|| {
                (
                    st.par_chunks_mut(4 * ROWS),
                    ta.par_chunks(2 * ROWS),
                    tp.par_chunks_mut(2 * ROWS),
                    fo.par_chunks_mut(2 * ROWS),
                )
                    .into_par_iter()
                    .enumerate()
                    .flat_map_iter(|(k, (st, ta, tp, fo))| rows(k * ROWS, st, ta, tp, fo))
                    .collect()
            })
        }
    }))
}

/// Check a wall's settings now (ValueError with the library's message) rather than at the
/// first step.
#[pyfunction]
fn check_wall(wall: PyWall) -> PyResult<()> {
    wall_of(wall).map(|_| ())
}

/// Check an integrator's name (ValueError if unknown).
#[pyfunction]
fn check_integrator(name: &str) -> PyResult<()> {
    integrator_of(name).map(|_| ())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(arm_env_step, m)?)?;
    m.add_function(wrap_pyfunction!(check_wall, m)?)?;
    m.add_function(wrap_pyfunction!(check_integrator, m)?)?;
    Ok(())
}
