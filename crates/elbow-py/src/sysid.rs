//! System identification from Python: `identify` (the pipeline of `elbow sysid`,
//! `elbow_scenario::sysid`) and the regressor `Y(q, q̇, q̈)` vectorised over leading axes.

use crate::arm::PyArm;
use crate::simulation::json_to_py;
use crate::vectorized::{input, In, Out, Prepared};
use crate::{py_error, value_error};
use elbow::sysid::{regressor as regressor_rows, Convention, Known, Model, BASE_NAMES};
use elbow_scenario::log::ColumnMap;
use elbow_scenario::sysid::{identify as identify_runs, Identified, Options};
use elbow_scenario::FileSystem;
use pyo3::prelude::*;
use std::path::PathBuf;

/// The result of `elbow.identify`: the fitted arm, the report and the arm file.
#[pyclass(name = "Identification", module = "elbow", frozen)]
pub struct PyIdentification {
    inner: Identified,
}

#[pymethods]
impl PyIdentification {
    /// The fitted arm (`elbow.Arm`), with the base arm's driven joints and torque limits.
    #[getter]
    fn arm(&self) -> PyResult<PyArm> {
        let inner = self.inner.to_arm().map_err(py_error)?;
        Ok(PyArm { inner })
    }

    /// The report: the dict of `elbow sysid --json` (docs/sysid.md).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.inner.report)
    }

    /// The fitted arm file (TOML) that `elbow sysid --out` writes, the fit's figures in its
    /// comments.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    fn __repr__(&self) -> String {
        let r = &self.inner.report;
        format!(
            "Identification(model={}, runs={}, condition_number={})",
            r["model"],
            self.inner.training.len(),
            r["fit"]["condition_number"]
        )
    }
}

/// One path, or a sequence of them.
fn paths_of(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<PathBuf>> {
    match obj {
        None => Ok(Vec::new()),
        Some(o) => match o.extract::<PathBuf>() {
            Ok(p) => Ok(vec![p]),
            Err(_) => o.extract::<Vec<PathBuf>>(),
        },
    }
}

fn options(
    convention: Option<&str>,
    model: Option<&str>,
    columns: Option<&str>,
    gear: Option<(f64, f64)>,
    leave_one_out: bool,
) -> PyResult<Options> {
    let convention = match convention {
        None => None,
        Some("dfki") => Some(Convention::Dfki),
        Some("elbow") => Some(Convention::Elbow),
        Some(other) => {
            return Err(value_error(format!(
                "convention must be 'dfki' or 'elbow', got '{other}'"
            )))
        }
    };
    let model = model
        .map(|m| {
            Model::parse(m).ok_or_else(|| {
                value_error(format!(
                    "model must be 'rigid', 'viscous', 'coulomb' or 'rotor', got '{m}'"
                ))
            })
        })
        .transpose()?;
    let columns = columns
        .map(ColumnMap::parse)
        .transpose()
        .map_err(|e| value_error(format!("columns: {e}")))?
        .unwrap_or_default();
    Ok(Options {
        convention,
        model,
        columns,
        gear: gear.map(|(a, b)| [a, b]),
        leave_one_out,
    })
}

/// Fit `arm`'s parameters to measured runs, as `elbow sysid` does (docs/sysid.md).
///
/// `paths`: one log or a sequence (CSV, plain or gzipped: DFKI's `trajectory.csv`, elbow's
/// `timeseries.csv`, or any log through `columns="t=...,q1=...,..."`). `arm`: the base arm
/// (lengths, gravity, masses, gear ratios, driven joints). `convention`: `"dfki"` (q1 from
/// hanging) or `"elbow"` (from +x); default each log's own. `model`: `"rigid"`, `"viscous"`,
/// `"coulomb"`, `"rotor"` (default the richest the runs identify). `holdout`: runs evaluated
/// but not fitted. Bad input raises `ValueError` with the CLI's message (a log that is not
/// there `elbow.MissingFileError`, also a `FileNotFoundError`). The GIL is released.
#[pyfunction]
#[pyo3(signature = (paths, *, arm, convention=None, model=None, holdout=None, columns=None, gear=None, leave_one_out=false))]
#[allow(clippy::too_many_arguments)]
fn identify(
    py: Python<'_>,
    paths: &Bound<'_, PyAny>,
    arm: PyRef<'_, PyArm>,
    convention: Option<&str>,
    model: Option<&str>,
    holdout: Option<&Bound<'_, PyAny>>,
    columns: Option<&str>,
    gear: Option<(f64, f64)>,
    leave_one_out: bool,
) -> PyResult<PyIdentification> {
    let runs = paths_of(Some(paths))?;
    let held = paths_of(holdout)?;
    let o = options(convention, model, columns, gear, leave_one_out)?;
    let base = arm.inner.clone();
    let inner = py
        .detach(|| identify_runs(&FileSystem, &runs, &held, &base, &o))
        .map_err(|e| missing_run(py, &runs, &held, e))?;
    Ok(PyIdentification { inner })
}

/// The error of a fit as Python's: `elbow.MissingFileError` (a FileNotFoundError) when it
/// is about a log that is not there, else by its kind ([`py_error`]).
fn missing_run(
    py: Python<'_>,
    runs: &[PathBuf],
    held: &[PathBuf],
    e: elbow_scenario::Error,
) -> PyErr {
    let message = e.to_string();
    let gone = |p: &&PathBuf| {
        message.contains(&p.display().to_string())
            && matches!(std::fs::metadata(p), Err(io) if io.kind() == std::io::ErrorKind::NotFound)
    };
    if runs.iter().chain(held).any(|p| gone(&p)) {
        crate::simulation::missing_file(py, message)
    } else {
        py_error(e)
    }
}

/// The regressor `Y(q, q̇, q̈)` of `τ = Y θ`, shape `(..., 2, 9)`: row `j` gives joint `j`'s
/// torque (N·m) per unit of each base parameter θ (the order of `elbow.REGRESSOR_COLUMNS`:
/// `J1 + m2 l1² + n1² Ir1`, `J2`, `m2 lc2`, `m1 lc1 + m2 l1`, `b1`, `b2`, `c1`, `c2`, `Ir2`),
/// from `q` (rad, elbow's convention), `qd` (rad/s), `qdd` (rad/s²), each `(..., 2)`.
///
/// What the torques cannot tell comes from `arm`: `l1`, `g`, the gear ratios and the
/// Coulomb rate scale `v` (`coulomb_speed` overrides it). With θ of an arm, `Y θ` is
/// `inverse_dynamics` (including friction and rotors).
#[pyfunction]
#[pyo3(signature = (q, qd, qdd, *, arm, coulomb_speed=None))]
fn regressor<'py>(
    py: Python<'py>,
    q: In<'py>,
    qd: In<'py>,
    qdd: In<'py>,
    arm: PyRef<'_, PyArm>,
    coulomb_speed: Option<f64>,
) -> PyResult<Out<'py>> {
    let a = &arm.inner;
    let known = Known {
        l1: a.lengths()[0],
        gravity: a.gravity(),
        gear: a.gear_ratio(),
        coulomb_speed: coulomb_speed.unwrap_or(a.coulomb_speed()),
        coulomb_time: a.coulomb_time(),
    };
    if !(known.coulomb_speed.is_finite() && known.coulomb_speed > 0.0) {
        return Err(value_error(format!(
            "coulomb_speed = {}: must be finite and > 0 (rad/s)",
            known.coulomb_speed
        )));
    }
    let (q, qd, qdd) = (input("q", &q)?, input("qd", &qd)?, input("qdd", &qdd)?);
    let (q, qd, qdd) = (q.as_array(), qd.as_array(), qdd.as_array());
    let p = Prepared::new(&[("q", &q), ("qd", &qd), ("qdd", &qdd)])?;
    p.run::<18, _>(py, &[2, 9], |x| {
        let y = regressor_rows(&known, x[0], x[1], x[2]);
        let mut row = [0.0; 18];
        row[..9].copy_from_slice(&y[0]);
        row[9..].copy_from_slice(&y[1]);
        Ok(row)
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyIdentification>()?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(regressor, m)?)?;
    m.add("REGRESSOR_COLUMNS", BASE_NAMES.to_vec())?;
    Ok(())
}
