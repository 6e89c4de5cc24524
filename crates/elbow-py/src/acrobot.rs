//! `AcrobotDynamics`: the binding of [`elbow::compat::gymnasium`], Gymnasium's `Acrobot-v1`
//! step (exact, or vectorised with `fast=True`) for one env or a batch.
//!
//! The batch is split into blocks of [`ROWS`] envs stepped in parallel, with the GIL
//! released; each block goes through [`Acrobot::step_rows`].

use crate::value_error;
use crate::vectorized::busy;
use elbow::compat::gymnasium::{self, Acrobot, Arithmetic, Params, Rows};
use elbow::simd::Simd;
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadwriteArray1, PyReadwriteArray2,
};
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyTuple};
use rayon::prelude::*;

/// Rows per parallel task of the batched step.
const ROWS: usize = 512;

/// The message for a bad action, as Gymnasium users know it.
fn bad_action(action: impl std::fmt::Display) -> PyErr {
    value_error(format!("action must be 0, 1 or 2, got {action}"))
}

/// `simd=` of [`AcrobotDynamics`]: `"best"`, `"avx2"`, `"baseline"` (and the name kept).
fn simd_of(name: &str) -> PyResult<(Simd, &'static str)> {
    match name {
        "best" => Ok((Simd::Best, "best")),
        "avx2" => Ok((Simd::Avx2, "avx2")),
        "baseline" => Ok((Simd::Portable, "baseline")),
        other => Err(value_error(format!(
            "simd must be 'best', 'avx2' or 'baseline', got '{other}'"
        ))),
    }
}

/// `elbow._elbow.AcrobotDynamics(m1, m2, l1, lc1, lc2, i1, i2, g, max_vel1, max_vel2, dt,
/// book, torques, fast=False, simd="best")`: the settings of one Gymnasium acrobot (see
/// [`Params`]), fixed when built. `simd` (`"best"`, `"avx2"`, `"baseline"`) caps the
/// instruction set of the fast path; all give the same results to a few ulps (tested).
#[pyclass(frozen, module = "elbow._elbow")]
pub struct AcrobotDynamics {
    acrobot: Acrobot,
    arithmetic: Arithmetic,
    /// The constructor's settings, for pickling (`__reduce__`).
    params: Params,
    simd: &'static str,
}

/// The numpy arrays of `vec_step`, borrowed as slices.
struct Arrays<'py> {
    state: PyReadwriteArray2<'py, f64>,
    actions: PyReadonlyArray1<'py, i64>,
    skip: PyReadonlyArray1<'py, bool>,
    obs: PyReadwriteArray2<'py, f32>,
    reward: PyReadwriteArray1<'py, f64>,
    terminated: PyReadwriteArray1<'py, bool>,
    truncated: PyReadwriteArray1<'py, bool>,
    steps: PyReadwriteArray1<'py, i64>,
}

impl Arrays<'_> {
    /// The arrays as the library's [`Rows`], checked (lengths, actions).
    fn rows(&mut self) -> PyResult<Rows<'_>> {
        let bad = || value_error("vec_step: arrays must be C-contiguous with matching N");
        let rows = Rows {
            state: self.state.as_slice_mut().map_err(|_| bad())?,
            action: self.actions.as_slice().map_err(|_| bad())?,
            skip: self.skip.as_slice().map_err(|_| bad())?,
            obs: self.obs.as_slice_mut().map_err(|_| bad())?,
            reward: self.reward.as_slice_mut().map_err(|_| bad())?,
            terminated: self.terminated.as_slice_mut().map_err(|_| bad())?,
            truncated: self.truncated.as_slice_mut().map_err(|_| bad())?,
            steps: self.steps.as_slice_mut().map_err(|_| bad())?,
        };
        match rows.check() {
            Ok(()) => Ok(rows),
            Err(elbow::Error::InvalidSetting {
                name: "action",
                value,
                ..
            }) => Err(bad_action(value)),
            Err(_) => Err(bad()),
        }
    }
}

/// `rows` in blocks of [`ROWS`] envs, for the thread pool.
fn blocks(r: Rows<'_>) -> impl IndexedParallelIterator<Item = Rows<'_>> {
    (
        r.state.par_chunks_mut(4 * ROWS),
        r.action.par_chunks(ROWS),
        r.skip.par_chunks(ROWS),
        r.obs.par_chunks_mut(6 * ROWS),
        r.reward.par_chunks_mut(ROWS),
        r.terminated.par_chunks_mut(ROWS),
        r.truncated.par_chunks_mut(ROWS),
        r.steps.par_chunks_mut(ROWS),
    )
        .into_par_iter()
        .map(
            |(state, action, skip, obs, reward, terminated, truncated, steps)| Rows {
                state,
                action,
                skip,
                obs,
                reward,
                terminated,
                truncated,
                steps,
            },
        )
}

#[pymethods]
impl AcrobotDynamics {
    #[new]
    #[pyo3(signature = (m1, m2, l1, lc1, lc2, i1, i2, g, max_vel1, max_vel2, dt, book, torques, fast=false, simd="best"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        m1: f64,
        m2: f64,
        l1: f64,
        lc1: f64,
        lc2: f64,
        i1: f64,
        i2: f64,
        g: f64,
        max_vel1: f64,
        max_vel2: f64,
        dt: f64,
        book: bool,
        torques: [f64; 3],
        fast: bool,
        simd: &str,
    ) -> PyResult<AcrobotDynamics> {
        let (simd, simd_name) = simd_of(simd)?;
        let p = Params {
            m1,
            m2,
            l1,
            lc1,
            lc2,
            i1,
            i2,
            g,
            max_vel1,
            max_vel2,
            dt,
            book,
            torques,
        };
        let acrobot = Acrobot::new(p).map_err(value_error)?;
        let arithmetic = if fast {
            Arithmetic::Fast(simd)
        } else {
            Arithmetic::Exact
        };
        Ok(AcrobotDynamics {
            acrobot,
            arithmetic,
            params: p,
            simd: simd_name,
        })
    }

    /// Pickling and `copy.deepcopy`: the class and the constructor's arguments.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.get();
        let p = &me.params;
        let fast = matches!(me.arithmetic, Arithmetic::Fast(_));
        let mut args: Vec<Bound<'py, PyAny>> = [
            p.m1, p.m2, p.l1, p.lc1, p.lc2, p.i1, p.i2, p.g, p.max_vel1, p.max_vel2, p.dt,
        ]
        .iter()
        .map(|x| PyFloat::new(py, *x).into_any())
        .collect();
        args.push(p.book.into_pyobject(py)?.to_owned().into_any());
        args.push(p.torques.into_pyobject(py)?.into_any());
        args.push(fast.into_pyobject(py)?.to_owned().into_any());
        args.push(me.simd.into_pyobject(py)?.into_any());
        Ok((slf.get_type().into_any(), PyTuple::new(py, args)?))
    }

    /// One step of one acrobot from `state` (θ1, θ2, θ̇1, θ̇2) with discrete `action`:
    /// `(observation float32[6], new state, terminated)`.
    fn step<'py>(
        &self,
        py: Python<'py>,
        state: [f64; 4],
        action: i64,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, [f64; 4], bool)> {
        let torque = self
            .acrobot
            .torque(action)
            .ok_or_else(|| bad_action(action))?;
        let ns = self.acrobot.step(state, torque);
        let (ob, term) = gymnasium::observe(ns);
        Ok((PyArray1::from_slice(py, &ob), ns, term))
    }

    /// One step of `N` acrobots in place. Rows with `skip[i]` are left alone (the caller resets
    /// them). Each stepped row: new `state`, `obs`, `reward` (−1, or 0 when terminated),
    /// `terminated`, `steps += 1`, `truncated = steps ≥ max_steps`.
    #[allow(clippy::too_many_arguments)]
    fn vec_step(
        &self,
        py: Python<'_>,
        state: &Bound<'_, PyArray2<f64>>,
        actions: &Bound<'_, PyArray1<i64>>,
        skip: &Bound<'_, PyArray1<bool>>,
        obs: &Bound<'_, PyArray2<f32>>,
        reward: &Bound<'_, PyArray1<f64>>,
        terminated: &Bound<'_, PyArray1<bool>>,
        truncated: &Bound<'_, PyArray1<bool>>,
        steps: &Bound<'_, PyArray1<i64>>,
        max_steps: i64,
    ) -> PyResult<()> {
        // Borrowed without panicking: an env stepped from two threads at once finds its
        // arrays in use by the other step (RuntimeError).
        let mut arrays = Arrays {
            state: state.try_readwrite().map_err(|_| busy("state"))?,
            actions: actions.try_readonly().map_err(|_| busy("actions"))?,
            skip: skip.try_readonly().map_err(|_| busy("skip"))?,
            obs: obs.try_readwrite().map_err(|_| busy("obs"))?,
            reward: reward.try_readwrite().map_err(|_| busy("reward"))?,
            terminated: terminated.try_readwrite().map_err(|_| busy("terminated"))?,
            truncated: truncated.try_readwrite().map_err(|_| busy("truncated"))?,
            steps: steps.try_readwrite().map_err(|_| busy("steps"))?,
        };
        let rows = arrays.rows()?;
        let (acrobot, arithmetic) = (&self.acrobot, self.arithmetic);
        let res = py.detach(|| {
            if rows.len() < 2 * ROWS {
                acrobot.step_rows(rows, max_steps, arithmetic)
            } else {
                crate::parallel::install(|| {
                    blocks(rows)
                        .map(|r| acrobot.step_rows(r, max_steps, arithmetic))
                        .collect()
                })
            }
        });
        res.map_err(value_error)
    }
}

/// `[x**2 for x in xs]` as the library computes Python's `x**2` (for the test that it
/// equals Python's).
#[pyfunction]
fn _python_square(xs: Vec<f64>) -> Vec<f64> {
    xs.into_iter().map(gymnasium::python_square).collect()
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<AcrobotDynamics>()?;
    m.add_function(wrap_pyfunction!(_python_square, m)?)?;
    Ok(())
}
