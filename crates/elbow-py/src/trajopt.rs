//! One integrator step and its exact Jacobians, vectorised over leading axes
//! (`elbow.step`, `elbow.step_derivatives`), and trajectory optimisation (`elbow.plan`).
//!
//! The state is `x = (q1, q2, q̇1, q̇2)` (rad, rad/s) of shape `(..., 4)` and the torque
//! `u = (τ1, τ2)` (N·m, held over the step) of shape `(..., 2)`; the leading shapes broadcast
//! as in NumPy, any layout or strides. As for the other vectorised functions
//! ([`crate::vectorized`]): the loop runs with the GIL released, on threads from
//! [`crate::vectorized::PARALLEL_MIN`] states, and the first bad row in C order raises
//! `ValueError` with the library's message and ` (at index (i, j))`.
//!
//! `elbow.plan` reads a problem exactly as `elbow plan` does
//! ([`elbow_scenario::plan_problem::parse`]: same keys, defaults and messages) from a path,
//! TOML text or a dict, and solves it with the GIL released.

use crate::arm::PyArm;
use crate::simulation::{json_to_py, read_text, to_toml};
use crate::vectorized::{
    checked_size, input, row_error, shape_str, try_zeroed, In, CHUNK, PARALLEL_MIN,
};
use crate::{py_error, value_error};
use elbow::integrate::Integrator;
use elbow::plan::Solver;
use elbow::{Error, State, Vec2};
use elbow_scenario::plan_problem;
use numpy::ndarray::{Array1, Array2, Array3, ArrayD, ArrayViewD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rayon::prelude::*;
use std::borrow::Cow;
use std::path::{Path, PathBuf};

type Out<'py> = Bound<'py, PyArrayDyn<f64>>;

/// The NumPy broadcast of two leading shapes (aligned on the right), if they broadcast.
fn broadcast(a: &[usize], b: &[usize]) -> Option<Vec<usize>> {
    let k = a.len().max(b.len());
    let at = |s: &[usize], i: usize| (i + s.len()).checked_sub(k).map_or(1, |j| s[j]);
    (0..k)
        .map(|i| match (at(a, i), at(b, i)) {
            (x, y) if x == y || y == 1 => Some(x),
            (1, y) => Some(y),
            _ => None,
        })
        .collect()
}

/// `x` (`(..., 4)`) and `u` (`(..., 2)`) brought to one leading shape, each contiguous.
struct Rows<'a> {
    lead: Vec<usize>,
    n: usize,
    x: Cow<'a, [f64]>,
    u: Cow<'a, [f64]>,
}

/// `v` broadcast to `lead + [width]`, as contiguous values.
fn flat<'a>(v: &'a ArrayViewD<'a, f64>, lead: &[usize], width: usize) -> PyResult<Cow<'a, [f64]>> {
    let mut full = lead.to_vec();
    full.push(width);
    let b = v
        .broadcast(IxDyn(&full))
        .ok_or_else(|| value_error("shapes do not broadcast"))?;
    Ok(match b.to_slice() {
        Some(s) => Cow::Borrowed(s),
        None => {
            // A broadcast copy can be far larger than its input: allocated fallibly.
            let mut owned = try_zeroed::<f64>(b.len(), "a broadcast copy of the input")?;
            for (o, v) in owned.iter_mut().zip(b.iter()) {
                *o = *v;
            }
            Cow::Owned(owned)
        }
    })
}

impl<'a> Rows<'a> {
    fn new(x: &'a ArrayViewD<'a, f64>, u: &'a ArrayViewD<'a, f64>) -> PyResult<Rows<'a>> {
        for (name, v, w) in [("x", x, 4), ("u", u, 2)] {
            if v.shape().last() != Some(&w) {
                return Err(value_error(format!(
                    "{name} must have shape (..., {w}), got {}",
                    shape_str(v.shape())
                )));
            }
        }
        let (xs, us) = (x.shape(), u.shape());
        let lead = broadcast(&xs[..xs.len() - 1], &us[..us.len() - 1]).ok_or_else(|| {
            value_error(format!(
                "shapes do not broadcast: x {}, u {}",
                shape_str(xs),
                shape_str(us)
            ))
        })?;
        // Sized before anything is copied (a broadcasting slip is a ValueError, not an abort).
        let n = checked_size(&lead)?;
        Ok(Rows {
            x: flat(x, &lead, 4)?,
            u: flat(u, &lead, 2)?,
            lead,
            n,
        })
    }

    /// Row `i` as a state and a torque, checked finite ([`Error::NonFinite`] otherwise).
    fn row(&self, i: usize) -> Result<(State, Vec2), Error> {
        let x = &self.x[4 * i..4 * i + 4];
        let u = [self.u[2 * i], self.u[2 * i + 1]];
        for (what, value) in [
            ("x (q1, q2)", [x[0], x[1]]),
            ("x (qd1, qd2)", [x[2], x[3]]),
            ("u", u),
        ] {
            if !(value[0].is_finite() && value[1].is_finite()) {
                return Err(Error::NonFinite { what, value });
            }
        }
        Ok((State::new([x[0], x[1]], [x[2], x[3]]), u))
    }

    /// `f(x, u)` for every row into an `n × W` buffer, GIL released, threads above the
    /// threshold; the first failing row's error otherwise.
    fn run<const W: usize, F>(&self, py: Python<'_>, f: F) -> PyResult<Vec<f64>>
    where
        F: Fn(&State, Vec2) -> Result<[f64; W], Error> + Sync,
    {
        let n = self.n;
        let chunk = |start: usize, buf: &mut [f64]| -> Option<(usize, Error)> {
            for (j, o) in buf.chunks_exact_mut(W).enumerate() {
                match self.row(start + j).and_then(|(x, u)| f(&x, u)) {
                    Ok(v) => o.copy_from_slice(&v),
                    Err(e) => return Some((start + j, e)),
                }
            }
            None
        };
        // Sized and allocated before the work, so a huge batch is a MemoryError, not an abort.
        let count = n
            .checked_mul(W)
            .ok_or_else(|| value_error(format!("{n} states are too many")))?;
        let mut out = crate::vectorized::try_zeroed::<f64>(count, "the output")?;
        let res = py.detach(|| {
            let err = if n < PARALLEL_MIN {
                chunk(0, &mut out)
            } else {
                // Through the package's pool, which a forked child rebuilds (parallel.rs).
                crate::parallel::install(|| {
                    out.par_chunks_mut(CHUNK * W)
                        .enumerate()
                        .filter_map(|(c, buf)| chunk(c * CHUNK, buf))
                        .min_by_key(|(i, _)| *i)
                })
            };
            err.map_or(Ok(()), Err)
        });
        res.map(|()| out)
            .map_err(|(i, e)| row_error(&self.lead, i, &e))
    }

    /// Values `buf` (row-major) as an array of shape `lead + dims`.
    fn array<'py>(&self, py: Python<'py>, buf: Vec<f64>, dims: &[usize]) -> PyResult<Out<'py>> {
        let mut shape = self.lead.clone();
        shape.extend_from_slice(dims);
        let a = ArrayD::from_shape_vec(IxDyn(&shape), buf).map_err(value_error)?;
        Ok(a.into_pyarray(py))
    }
}

fn integrator_named(name: &str) -> PyResult<Integrator> {
    Integrator::from_name(name).ok_or_else(|| {
        value_error(format!(
            "integrator must be 'rk4', 'euler', 'semi_implicit_euler' or 'dopri45', got '{name}'"
        ))
    })
}

/// One step `x⁺ = Φ(x, u)` of `integrator` over `dt` (s) with the torque `u` (N·m) held
/// over the step: shape `(..., 4)`, `x⁺ = (q1, q2, q̇1, q̇2)` (rad, rad/s).
///
/// `integrator`: `"rk4"` (default), `"euler"`, `"semi_implicit_euler"` or `"dopri45"`
/// (adaptive, rtol 1e-8, atol 1e-10). Torque limits are not applied (clamp first if wanted).
/// Bit for bit the step `elbow simulate` and `elbow plan` take.
#[pyfunction]
#[pyo3(signature = (arm, x, u, dt, integrator="rk4"))]
fn step<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    x: In<'py>,
    u: In<'py>,
    dt: f64,
    integrator: &str,
) -> PyResult<Out<'py>> {
    let integ = integrator_named(integrator)?;
    let (x, u) = (input("x", &x)?, input("u", &u)?);
    let (arm, x, u) = (&arm.inner, x.as_array(), u.as_array());
    let rows = Rows::new(&x, &u)?;
    let buf = rows.run::<4, _>(py, |s, tau| {
        let mut hint = dt;
        let next = integ.advance(arm, |_, _| Ok(tau), 0.0, s, dt, &mut hint)?;
        Ok(next.to_array())
    })?;
    rows.array(py, buf, &[4])
}

/// The exact Jacobians of one step, `(A, B)`: `A = ∂x⁺/∂x` of shape `(..., 4, 4)`
/// (dimensionless and s, 1/s blocks) and `B = ∂x⁺/∂u` of shape `(..., 4, 2)` (rad/(N·m) and
/// rad/(N·m·s)), by the chain rule through the integrator's stages (docs/derivation.md).
///
/// `integrator`: `"rk4"` (default), `"euler"` or `"semi_implicit_euler"` (an adaptive step
/// has no fixed stages: `"dopri45"` raises ValueError).
#[pyfunction]
#[pyo3(signature = (arm, x, u, dt, integrator="rk4"))]
fn step_derivatives<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    x: In<'py>,
    u: In<'py>,
    dt: f64,
    integrator: &str,
) -> PyResult<(Out<'py>, Out<'py>)> {
    let integ = integrator_named(integrator)?;
    let (x, u) = (input("x", &x)?, input("u", &u)?);
    let (arm, x, u) = (&arm.inner, x.as_array(), u.as_array());
    let rows = Rows::new(&x, &u)?;
    let buf = rows.run::<24, _>(py, |s, tau| {
        let (_, j) = elbow::derivatives::step(arm, integ, s, tau, dt)?;
        let mut o = [0.0; 24];
        for r in 0..4 {
            o[4 * r..4 * r + 4].copy_from_slice(&j.a[r]);
            o[16 + 2 * r..18 + 2 * r].copy_from_slice(&j.b[r]);
        }
        Ok(o)
    })?;
    let (mut a, mut b) = (
        Vec::with_capacity(16 * rows.n),
        Vec::with_capacity(8 * rows.n),
    );
    for row in buf.chunks_exact(24) {
        a.extend_from_slice(&row[..16]);
        b.extend_from_slice(&row[16..]);
    }
    Ok((rows.array(py, a, &[4, 4])?, rows.array(py, b, &[4, 2])?))
}

/// A problem given as a dict, TOML text or a path: `(name, text, base folder)`.
fn problem_text(problem: &Bound<'_, PyAny>) -> PyResult<(String, String, PathBuf)> {
    if let Ok(d) = problem.cast::<PyDict>() {
        let text = toml::to_string(&to_toml(d.as_any())?).map_err(value_error)?;
        return Ok(("<dict>".into(), text, PathBuf::from(".")));
    }
    let p: PathBuf = problem.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err("problem must be a path, TOML text or a dict")
    })?;
    let s = p.to_string_lossy().into_owned();
    if s.contains('\n') || (!p.exists() && (s.contains('=') || s.contains('['))) {
        return Ok(("<string>".into(), s, PathBuf::from(".")));
    }
    let text = read_text(&p)?;
    let base = p.parent().map_or(PathBuf::from("."), Path::to_path_buf);
    Ok((p.display().to_string(), text, base))
}

/// The warm start: an array-like of shape `(M, 2)` of finite torques (N·m).
fn init_torques(init: Option<In<'_>>) -> PyResult<Option<Vec<Vec2>>> {
    let Some(init) = init else { return Ok(None) };
    let init = input("init", &init)?;
    let a = init.as_array();
    if a.ndim() != 2 || a.shape()[1] != 2 {
        return Err(value_error(format!(
            "init must have shape (M, 2), got {}",
            shape_str(a.shape())
        )));
    }
    let rows: Vec<Vec2> = a.rows().into_iter().map(|r| [r[0], r[1]]).collect();
    if let Some(k) = rows
        .iter()
        .position(|r| !(r[0].is_finite() && r[1].is_finite()))
    {
        return Err(value_error(format!("init row {k}: torques must be finite")));
    }
    Ok(Some(rows))
}

/// Solve a trajectory-optimisation problem as `elbow plan` does (iLQR / box-DDP), returning
/// `(t, x, u, gains, report)`: `t` (N+1,) s, `x` (N+1, 4) states, `u` (N, 2) torques (N·m,
/// row k held over `[t_k, t_{k+1}]`), `gains` (N, 2, 4) the `K_k` of `τ = τ_k − K_k (x − x_k)`
/// and `report` plan.json's dict. `init`: warm-start torques `(M, 2)`; `arm` replaces the
/// problem's arm. A plan that does not converge is still returned (`report["converged"]`).
#[pyfunction]
#[pyo3(signature = (problem, init=None, arm=None))]
fn _plan<'py>(
    py: Python<'py>,
    problem: &Bound<'py, PyAny>,
    init: Option<In<'py>>,
    arm: Option<PyRef<'_, PyArm>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let (name, text, base) = problem_text(problem)?;
    let (problem, options) =
        plan_problem::parse(&name, &text, &base, arm.as_ref().map(|a| &a.inner))
            .map_err(py_error)?;
    let init = init_torques(init)?;
    let (plan, seconds) = py.detach(|| {
        let started = std::time::Instant::now();
        let plan = Solver::new(problem.knots()).solve(&problem, init.as_deref(), &options);
        (plan, started.elapsed().as_secs_f64())
    });
    let plan = plan.map_err(|e| value_error(format!("{name}: {e}")))?;
    let n = problem.knots();
    let t = Array1::from_iter((0..=n).map(|k| k as f64 * problem.dt()));
    let x = Array2::from_shape_fn((n + 1, 4), |(k, i)| plan.states[k].to_array()[i]);
    let u = Array2::from_shape_fn((n, 2), |(k, i)| plan.torques[k][i]);
    let gains = Array3::from_shape_fn((n, 2, 4), |(k, r, c)| plan.gains[k][r][c]);
    let report = json_to_py(py, &plan_problem::report(&problem, &plan, seconds))?;
    PyTuple::new(
        py,
        [
            t.into_pyarray(py).into_any(),
            x.into_pyarray(py).into_any(),
            u.into_pyarray(py).into_any(),
            gains.into_pyarray(py).into_any(),
            report,
        ],
    )
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(step, m)?)?;
    m.add_function(wrap_pyfunction!(step_derivatives, m)?)?;
    m.add_function(wrap_pyfunction!(_plan, m)?)?;
    Ok(())
}
