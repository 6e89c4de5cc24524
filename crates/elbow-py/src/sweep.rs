//! `elbow.SweepPlan`: the points of an `elbow sweep` spec, to run anywhere (Dask tasks, a
//! process pool) with `elbow.simulate`, and the command's CSV rows from their results.
//!
//! Everything is the command's own code ([`elbow_scenario::sweep`]): the same numbering of the
//! points, the same scenario per point, the same cells, so a table put together from these
//! rows is `elbow sweep SPEC --out FILE.csv`'s, cell for cell (but `run_time_s`, the wall
//! time of each run).

use crate::arm::PyArm;
use crate::{py_error, value_error};
use elbow_scenario::sweep::{Plan, SWEEP_COLUMNS};
use elbow_scenario::FileSystem;
use pyo3::exceptions::{PyIndexError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::path::PathBuf;
use std::sync::Arc;

/// The points of a sweep spec (the `elbow sweep` format: `scenario = "..."`, `mode`,
/// `samples`, `seed`, `duration`, `[[vary]]` tables), numbered as `elbow sweep` numbers them.
///
/// `len(plan)` points; `plan.point(i)` is point `i`'s scenario as self-contained TOML text
/// (for `elbow.simulate`, on any machine); `plan.row(i, result)` is its CSV line as
/// `elbow sweep` writes it; `plan.header` the CSV's first line.
#[pyclass(frozen, module = "elbow", name = "SweepPlan")]
pub struct PySweepPlan {
    plan: Plan,
}

impl PySweepPlan {
    /// `index` (any integer: an `int`, a NumPy integer) as a point number; IndexError past
    /// the last point (however large), TypeError for a non-integer.
    fn index(&self, index: &Bound<'_, PyAny>) -> PyResult<u64> {
        let n = self.plan.total();
        let index = index
            .py()
            .import("operator")?
            .call_method1("index", (index,))?;
        match index.extract::<u64>() {
            Ok(i) if i < n => Ok(i),
            _ if n == 0 => Err(PyIndexError::new_err(format!(
                "point {index}: the sweep has no points"
            ))),
            _ => Err(PyIndexError::new_err(format!(
                "point {index}: the sweep has points 0 to {} ({n} points)",
                n - 1
            ))),
        }
    }
}

/// Whether `cell` is what `elbow sweep` writes in column `column` (of [`SWEEP_COLUMNS`]): a
/// status word, a reason quoted on one line (or nothing), else a number or nothing. No such
/// cell holds a comma or a line break, so the row stays one row of the right width.
fn check_cell(column: &str, cell: &str) -> Result<(), String> {
    let ok = match column {
        "status" => ["completed", "diverged", "controller_failed", "invalid"].contains(&cell),
        "reason" => {
            cell.is_empty()
                || (cell.len() >= 2
                    && cell.starts_with('"')
                    && cell.ends_with('"')
                    && !cell.contains(['\n', '\r'])
                    && !cell[1..cell.len() - 1].replace("\"\"", "").contains('"'))
        }
        _ => cell.is_empty() || cell.parse::<f64>().is_ok(),
    };
    if ok {
        return Ok(());
    }
    let want = match column {
        "status" => "completed, diverged, controller_failed or invalid (an interrupted run has no row: run it again)",
        "reason" => "empty or a quoted one-line text",
        _ => "a number or empty",
    };
    Err(format!(
        "sweep_cells: {column} = {cell:?} is not what a run gives ({want})"
    ))
}

#[pymethods]
impl PySweepPlan {
    /// Read a sweep spec file (TOML); its `scenario = "..."` is relative to the spec's folder.
    /// `arm` replaces the scenario's arm (as `elbow sweep --arm`). Raises ValueError with the
    /// command's message: `PATH:LINE:COL: ...` for a bad spec, `cannot read PATH: ...` for a
    /// file that is missing, unreadable, a folder or larger than 8 MiB (the command's limit).
    #[staticmethod]
    #[pyo3(signature = (path, arm=None))]
    fn from_file(path: PathBuf, arm: Option<PyRef<'_, PyArm>>) -> PyResult<PySweepPlan> {
        let text = crate::simulation::read_text(&path)?;
        let base = path.parent().unwrap_or(std::path::Path::new(""));
        Plan::from_text(
            &path.display().to_string(),
            &text,
            base,
            arm.as_deref().map(|a| &a.inner),
            Arc::new(FileSystem),
        )
        .map(|plan| PySweepPlan { plan })
        .map_err(py_error)
    }

    /// A sweep spec from its TOML text; its `scenario = "..."` is relative to `base_dir`.
    /// `name` prefixes error messages (`NAME:LINE:COL: ...`); `arm` replaces the scenario's
    /// arm. Raises ValueError for a bad spec.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=PathBuf::from("."), arm=None, name="<string>"))]
    fn from_toml(
        text: &str,
        base_dir: PathBuf,
        arm: Option<PyRef<'_, PyArm>>,
        name: &str,
    ) -> PyResult<PySweepPlan> {
        Plan::from_text(
            name,
            text,
            &base_dir,
            arm.as_deref().map(|a| &a.inner),
            Arc::new(FileSystem),
        )
        .map(|plan| PySweepPlan { plan })
        .map_err(py_error)
    }

    /// The number of points (all shards of the sweep).
    fn __len__(&self) -> usize {
        self.plan.total() as usize
    }

    /// The spec's name as given (a path, or `name` of `from_toml`).
    #[getter]
    fn name(&self) -> String {
        self.plan.name.clone()
    }

    /// The varied keys, in the spec's order (e.g. `["controller.stiffness", "initial.q[0]"]`).
    #[getter]
    fn keys(&self) -> Vec<String> {
        self.plan.keys.clone()
    }

    /// The CSV's columns: `index`, the varied keys, then `status`, `reason`, the final state
    /// (`t_final` s, `q1 q2` rad, `qd1 qd2` rad/s, `tip_x tip_y` m), the errors (rad, m), the
    /// energy balance error (J), the contact force (N), ..., `run_time_s` (s).
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.plan.columns()
    }

    /// The CSV's first line (the columns joined by commas, no newline).
    #[getter]
    fn header(&self) -> String {
        self.plan.header()
    }

    /// Point `index`'s scenario as self-contained TOML text (its values set, the arm written
    /// inline, no path in it), for `elbow.simulate`. Raises ValueError with the row's reason
    /// for a point whose scenario does not build, IndexError past the last point.
    fn point(&self, index: &Bound<'_, PyAny>) -> PyResult<String> {
        let i = self.index(index)?;
        self.plan.point_text(i).map_err(py_error)
    }

    /// Point `index`'s values as the CSV writes them, one per key.
    fn value_cells(&self, index: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
        Ok(self.plan.value_cells(self.index(index)?))
    }

    /// Point `index`'s CSV line as `elbow sweep` writes it (no newline).
    ///
    /// `outcome` is what running the point gave: the `SimulationResult` of
    /// `elbow.simulate(plan.point(index))`, its `sweep_cells`, or the exception that
    /// `plan.point(index)` or `elbow.simulate` raised (the row then says `invalid` and why,
    /// in the command's words). An exception for a point that can run raises ValueError, and
    /// so do cells that are not what a run gives (a status, a quoted one-line reason, finite
    /// numbers), e.g. an interrupted run's.
    fn row(&self, index: &Bound<'_, PyAny>, outcome: &Bound<'_, PyAny>) -> PyResult<String> {
        let i = self.index(index)?;
        if outcome.is_instance_of::<pyo3::exceptions::PyBaseException>() {
            return match self.plan.invalid_reason(i) {
                Some(reason) => Ok(self.plan.invalid_row(i, &reason)),
                None => Err(value_error(format!(
                    "point {i} can run, so the error {} is not the point's; give its SimulationResult",
                    outcome.repr()?
                ))),
            };
        }
        let cells = match outcome.getattr("sweep_cells") {
            Ok(c) => c,
            Err(_) => outcome.clone(),
        };
        let cells: Vec<String> = if cells.is_instance_of::<PyString>() {
            Err(PyTypeError::new_err(""))
        } else {
            cells.extract()
        }
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "outcome must be a SimulationResult, its sweep_cells or an exception, got {}",
                outcome
                    .get_type()
                    .name()
                    .map_or("?".into(), |n| n.to_string())
            ))
        })?;
        if cells.len() != SWEEP_COLUMNS.len() {
            return Err(value_error(format!(
                "sweep_cells: {} cells, the row needs {} ({})",
                cells.len(),
                SWEEP_COLUMNS.len(),
                SWEEP_COLUMNS.join(", ")
            )));
        }
        for (column, cell) in SWEEP_COLUMNS.iter().zip(&cells) {
            check_cell(column, cell).map_err(value_error)?;
        }
        Ok(self.plan.row(i, &cells))
    }

    fn __repr__(&self) -> String {
        format!(
            "SweepPlan({:?}, points={}, keys={:?})",
            self.plan.name,
            self.plan.total(),
            self.plan.keys
        )
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySweepPlan>()?;
    Ok(())
}
