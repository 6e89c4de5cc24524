//! `elbow.simulate` and `elbow.Simulation`: scenario files run from Python.
//!
//! A scenario is read exactly as `elbow simulate` reads it (`elbow_scenario::scenario::parse`:
//! same keys, defaults and `NAME:LINE:COL` errors), from a path, TOML text, or a dict (turned
//! into TOML). `simulate` runs it to the end with the GIL released and returns the time series
//! column by column (the CSV's columns, [`elbow::Sample::COLUMNS`]); `Simulation` steps it,
//! optionally under a Python controller `tau = f(t, q, qd)`.

use crate::{py_error, value_error};
use elbow::control::Controller;
use elbow::sim::{Discard, RunOptions, Sample, Simulation};
use elbow::{Arm, Error, State, Vec2};
use elbow_scenario::report::{Facts, RunReport, Units};
use elbow_scenario::scenario::{self, Inputs, Scenario};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use crate::arm::PyArm;

/// A Python dict/list/scalar as a TOML value.
pub(crate) fn to_toml(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_str()?.to_owned()));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            t.insert(k.extract::<String>()?, to_toml(&x)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.extract()?;
        return Ok(toml::Value::Array(
            items.iter().map(to_toml).collect::<PyResult<_>>()?,
        ));
    }
    // NumPy scalars (np.float32, np.int64, np.bool_) and arrays: their Python values.
    if v.hasattr("dtype")? && v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return to_toml(&plain);
        }
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "scenario values must be dicts, lists, strings, numbers or booleans, got {}",
        v.get_type().name()?
    )))
}

/// A whole text file read as the CLI reads its inputs ([`elbow_scenario::source::read_text`]:
/// at most 8 MiB, a directory or an endless device refused), or ValueError with its message.
///
/// A file that is not there raises `elbow.MissingFileError` (both `FileNotFoundError` and,
/// as before, `ValueError`); one that may not be read `PermissionError`.
pub(crate) fn read_text(path: &Path) -> PyResult<String> {
    elbow_scenario::source::read_text(path).map_err(|e| {
        let message = e.to_string();
        match std::fs::File::open(path).map_err(|io| io.kind()) {
            Err(std::io::ErrorKind::NotFound) => Python::attach(|py| missing_file(py, message)),
            Err(std::io::ErrorKind::PermissionDenied) => {
                pyo3::exceptions::PyPermissionError::new_err(message)
            }
            _ => py_error(e),
        }
    })
}

/// `elbow.MissingFileError(FileNotFoundError, ValueError)`: made once, as `io`'s
/// `UnsupportedOperation(OSError, ValueError)` is.
static MISSING_FILE: pyo3::sync::PyOnceLock<Py<pyo3::types::PyType>> =
    pyo3::sync::PyOnceLock::new();

fn missing_file_type(py: Python<'_>) -> PyResult<&Bound<'_, pyo3::types::PyType>> {
    MISSING_FILE
        .get_or_try_init(py, || {
            let builtins = py.import("builtins")?;
            let bases = (
                builtins.getattr("FileNotFoundError")?,
                builtins.getattr("ValueError")?,
            );
            let ns = PyDict::new(py);
            ns.set_item("__module__", "elbow")?;
            ns.set_item(
                "__doc__",
                "A file that is not there: a FileNotFoundError, and a ValueError as elbow's \
                 other input errors.",
            )?;
            builtins
                .getattr("type")?
                .call1(("MissingFileError", bases, ns))?
                .cast_into::<pyo3::types::PyType>()
                .map(Bound::unbind)
                .map_err(PyErr::from)
        })
        .map(|t| t.bind(py))
}

/// `elbow.MissingFileError(message)`.
pub(crate) fn missing_file(py: Python<'_>, message: String) -> PyErr {
    match missing_file_type(py) {
        Ok(t) => PyErr::from_type(t.clone(), message),
        Err(e) => e,
    }
}

/// A scenario from a path, TOML text or a dict, parsed as the CLI parses it.
fn scenario_of(scenario: &Bound<'_, PyAny>, arm: Option<&PyArm>) -> PyResult<Scenario> {
    let (name, text, base) = if let Ok(d) = scenario.cast::<PyDict>() {
        let text = toml::to_string(&to_toml(d.as_any())?).map_err(value_error)?;
        ("<dict>".to_string(), text, PathBuf::from("."))
    } else {
        let s: PathBuf = scenario.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err("scenario must be a path, TOML text or a dict")
        })?;
        let as_text = s.to_string_lossy().into_owned();
        // One line naming something that exists (a file, but also a folder or a device,
        // which the reader refuses with its reason) is a path; else TOML text if it looks
        // like it.
        let is_path = !as_text.contains('\n') && std::fs::metadata(&s).is_ok();
        if is_path {
            let text = read_text(&s)?;
            let base = s.parent().map_or(PathBuf::from("."), Path::to_path_buf);
            (s.display().to_string(), text, base)
        } else if as_text.contains('=') || as_text.contains('[') {
            ("<string>".to_string(), as_text, PathBuf::from("."))
        } else {
            // Not TOML, so a path that is not there: the command's message.
            return Err(read_text(&s)
                .err()
                .unwrap_or_else(|| value_error(format!("cannot read {as_text}: no such file"))));
        }
    };
    let inputs = Inputs::files(&base).with_arm(arm.map(|a| &a.inner));
    scenario::parse(&name, &text, &inputs).map_err(py_error)
}

/// Run `work` on its own thread with the GIL released while this thread looks for Python
/// signals every 20 ms. When a signal handler raises (Ctrl-C: KeyboardInterrupt), `stop` is
/// set, so a run that watches it ends at its next step, and the exception comes back beside
/// the work's result, to be raised once that result is in hand. (Python runs signal handlers
/// only on the main thread: elsewhere nothing is ever caught, and the work just runs.)
fn interruptible<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> (T, Option<PyErr>) {
    py.detach(|| {
        std::thread::scope(|scope| {
            let (done, finished) = mpsc::channel::<()>();
            let worker = scope.spawn(move || {
                let r = work();
                let _ = done.send(());
                r
            });
            let mut raised = None;
            while let Err(mpsc::RecvTimeoutError::Timeout) =
                finished.recv_timeout(Duration::from_millis(20))
            {
                if raised.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        stop.store(true, Ordering::Relaxed);
                        raised = Some(e);
                    }
                }
            }
            match worker.join() {
                Ok(r) => (r, raised),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        })
    })
}

/// The run's samples as a `(14, rows)` array, one contiguous row per CSV column.
fn columns<'py>(py: Python<'py>, samples: &[Sample]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = samples.len();
    let width = Sample::COLUMNS.len();
    let buf = crate::vectorized::try_zeroed::<f64>(width * n, "the time series' columns")?;
    let mut a = Array2::from_shape_vec((width, n), buf).map_err(value_error)?;
    for (j, s) in samples.iter().enumerate() {
        for (i, v) in s.to_row().iter().enumerate() {
            a[[i, j]] = *v;
        }
    }
    Ok(a.into_pyarray(py))
}

fn sample_dict<'py>(py: Python<'py>, s: &Sample) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in Sample::COLUMNS.iter().zip(s.to_row()) {
        d.set_item(k, v)?;
    }
    Ok(d)
}

/// A JSON value as the Python object `json.loads` would give.
pub(crate) fn json_to_py<'py>(
    py: Python<'py>,
    v: &serde_json::Value,
) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i)) => i.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(t) => PyString::new(py, t).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A run's summary: exactly `summary.json`'s keys and values (the one serialisation of
/// [`RunReport`]: SI units, radians, relative `q2`), then the samples and errors this
/// dict has always had (`initial` and `final` as dicts of the CSV's columns,
/// `max_joint_error`, `final_joint_error`, `max_tip_error`, `final_tip_error`,
/// `peak_contact_force`).
fn summary_dict<'py>(
    py: Python<'py>,
    report: &RunReport,
    s: &elbow::RunSummary,
) -> PyResult<Bound<'py, PyDict>> {
    let d = json_to_py(py, &report.to_json())?.cast_into::<PyDict>()?;
    d.set_item("initial", sample_dict(py, &s.initial)?)?;
    d.set_item("final", sample_dict(py, &s.last)?)?;
    d.set_item("max_joint_error", s.max_joint_error)?;
    d.set_item("final_joint_error", s.final_joint_error)?;
    d.set_item("max_tip_error", s.max_tip_error)?;
    d.set_item("final_tip_error", s.final_tip_error)?;
    d.set_item("peak_contact_force", s.peak_contact_force)?;
    Ok(d)
}

/// Run a scenario to its end: `(columns (14, rows) float64, column names, summary dict,
/// status, outcome message, sweep cells, exception)`. `elbow.simulate` wraps this in a
/// `SimulationResult`. The start is checked as `elbow simulate` checks it (torques and
/// energy finite at `t = 0`); the sweep cells are the run's `elbow sweep` row after the index
/// and the values ([`elbow_scenario::sweep::run_cells`]).
///
/// `keep = False` keeps no samples (an empty `(14, 0)` block; the summary and cells are
/// whole): a sweep point's memory then stays flat in its length, as in `elbow sweep`. With
/// `keep`, a run whose time series would be larger than `elbow simulate` writes without
/// `--max-output-gb` is refused before it starts. The exception is the one a signal handler
/// raised during the run (Ctrl-C: KeyboardInterrupt; the run then ended `interrupted`), for
/// the caller to raise with the partial result, or None.
#[pyfunction]
#[pyo3(signature = (scenario, arm=None, keep=true))]
#[allow(clippy::type_complexity)]
fn _simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    arm: Option<PyRef<'py, PyArm>>,
    keep: bool,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Vec<&'static str>,
    Bound<'py, PyDict>,
    &'static str,
    String,
    Vec<String>,
    Option<Py<PyAny>>,
)> {
    let mut sc = scenario_of(scenario, arm.as_deref())?;
    let (rows, gb) = elbow_scenario::output::timeseries_size(&sc.config);
    let limit = elbow_scenario::output::DEFAULT_MAX_OUTPUT_GB;
    if keep && gb > limit {
        return Err(value_error(format!(
            "{}: the time series would hold {rows} rows (up to {gb:.1} GB as CSV, more than {limit} GB); \
             keep fewer rows with a larger record_every ([output] record_every = N), or shorten the duration",
            sc.name
        )));
    }
    // The rows are known (at most): reserved now, with no doubling of a large buffer, and
    // a MemoryError (not an abort) when the memory is refused.
    let mut samples: Vec<Sample> = Vec::new();
    if keep
        && samples
            .try_reserve_exact(usize::try_from(rows).unwrap_or(0))
            .is_err()
    {
        return Err(pyo3::exceptions::PyMemoryError::new_err(format!(
            "{}: unable to allocate the time series' {rows} rows; keep fewer with a larger \
             record_every ([output] record_every = N), or shorten the duration",
            sc.name
        )));
    }
    let stop = AtomicBool::new(false);
    let (res, raised) = interruptible(py, &stop, || {
        // Timed as `elbow sweep` times a point: from building the simulator to the end.
        let t0 = std::time::Instant::now();
        let mut sim = elbow_scenario::sweep::start(&mut sc)?;
        let options = RunOptions {
            progress: None,
            stop: Some(&stop),
        };
        let (samples, run) = if keep {
            let run = sim.run(&mut samples, options);
            (samples, run)
        } else {
            (Vec::new(), sim.run(&mut Discard, options))
        };
        Ok::<_, String>((samples, run, t0.elapsed().as_secs_f64()))
    });
    let (samples, run, secs) = res.map_err(value_error)?;
    let cells = elbow_scenario::sweep::run_cells(&sc, &run, secs);
    let report = RunReport::new(&sc, &run, secs, Units::default());
    Ok((
        columns(py, &samples)?,
        Sample::COLUMNS.to_vec(),
        summary_dict(py, &report, &run.summary)?,
        run.outcome.status(),
        run.outcome.to_string(),
        cells,
        raised.map(|e| e.into_value(py).into_any()),
    ))
}

/// A controller written in Python: `tau = f(t, q, qd)` with `t` (s), `q` (rad) and `qd`
/// (rad/s) as float64 arrays of 2; returns two joint torques (N·m). An exception, or a result
/// that is not two finite numbers, fails the run with [`Error::Controller`].
///
/// A `BaseException` that is not an `Exception` (KeyboardInterrupt from Ctrl-C, SystemExit
/// from a signal handler) is kept in `raised`, for the caller to raise once the step is
/// whole, and the call is made once more with the same arguments: a signal cut it short,
/// and the torque it owed is still needed, so that the step in progress ends as it would
/// have and the run can go on afterwards (as a Python loop goes on after a caught
/// KeyboardInterrupt). A controller that raises again (one that calls `sys.exit()` or raises
/// KeyboardInterrupt itself) fails the run, as above.
struct PyController {
    f: Py<PyAny>,
    raised: Raised,
}

/// The `BaseException` a Python controller raised, shared with its [`PySimulation`].
type Raised = std::sync::Arc<std::sync::Mutex<Option<PyErr>>>;

impl PyController {
    /// `f(t, q, qd)` as two numbers, or the Python error.
    fn call(&self, py: Python<'_>, t: f64, x: &State) -> PyResult<[f64; 2]> {
        let q = PyArray1::from_slice(py, &x.q);
        let qd = PyArray1::from_slice(py, &x.qd);
        self.f
            .call1(py, (t, q, qd))
            .and_then(|r| r.extract::<[f64; 2]>(py))
    }

    /// Keep `e` for the caller to raise (the first one only: the one the user saw first).
    fn keep(&self, e: PyErr) {
        let mut slot = self.raised.lock().unwrap_or_else(|p| p.into_inner());
        slot.get_or_insert(e);
    }
}

impl Controller for PyController {
    fn torque(&self, _arm: &Arm, t: f64, x: &State, _contact: Vec2) -> elbow::Result<Vec2> {
        Python::attach(|py| {
            let r = match self.call(py, t, x) {
                Err(e) if !e.is_instance_of::<pyo3::exceptions::PyException>(py) => {
                    self.keep(e);
                    self.call(py, t, x)
                }
                r => r,
            };
            match r {
                Ok(tau) if tau[0].is_finite() && tau[1].is_finite() => Ok(tau),
                Ok(tau) => Err(Error::Controller {
                    reason: format!("returned non-finite torques [{}, {}]", tau[0], tau[1]),
                }),
                Err(e) => {
                    let reason = e.to_string();
                    if !e.is_instance_of::<pyo3::exceptions::PyException>(py) {
                        self.keep(e);
                    }
                    Err(Error::Controller { reason })
                }
            }
        })
    }
}

/// Raise what a Python controller raised that is not an `Exception`, if it did.
fn reraise(raised: &Raised) -> PyResult<()> {
    match raised.lock().unwrap_or_else(|p| p.into_inner()).take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// A scenario being stepped: `Simulation(scenario, controller=None, arm=None)`.
///
/// `scenario` is a path, TOML text or a dict (the `elbow simulate` format); `controller`, if
/// given, is a Python callable `tau = f(t, q, qd)` (N·m) that replaces the scenario's.
/// `step()` advances one `dt`, `run_until(t)` to time `t` (s); both return None while running
/// and the outcome's status once it has ended (`"completed"`, `"diverged"`,
/// `"controller_failed"`, `"interrupted"`).
///
/// Any thread may use it (one call at a time: a call while another thread's runs raises
/// RuntimeError). A KeyboardInterrupt or SystemExit raised by the Python controller is
/// raised by the call that ran it (`step`, `run_until`, `set_state`, the constructor) once
/// its step is whole; the run goes on afterwards ([`PyController`]).
#[pyclass(module = "elbow", name = "Simulation")]
pub struct PySimulation {
    /// Behind a mutex so that the object may move between Python threads (the simulation is
    /// `Send`; the mutex makes it `Sync`, and is never contended: Python's borrow rules
    /// come first).
    sim: std::sync::Mutex<Simulation<'static>>,
    /// What the summary says about the scenario (the simulation holds the rest).
    labels: Labels,
    /// What the Python controller raised that is not an `Exception`.
    raised: Raised,
}

/// The scenario's name, its controller's label, its wall and force command: what a
/// [`RunReport`] needs besides the simulation.
struct Labels {
    scenario: String,
    /// The controller's kind, or `python` for a Python callable.
    controller: String,
    has_wall: bool,
    force_command: Option<Vec2>,
}

fn status(o: Option<&elbow::sim::Outcome>) -> Option<&'static str> {
    o.map(|o| o.status())
}

impl PySimulation {
    /// The simulation, for a method that changes it (no lock needed: `&mut self`).
    fn sim_mut(&mut self) -> &mut Simulation<'static> {
        self.sim.get_mut().unwrap_or_else(|p| p.into_inner())
    }

    /// The simulation, for a method that reads it.
    fn sim(&self) -> std::sync::MutexGuard<'_, Simulation<'static>> {
        self.sim.lock().unwrap_or_else(|p| p.into_inner())
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (scenario, controller=None, arm=None))]
    fn new(
        scenario: &Bound<'_, PyAny>,
        controller: Option<Py<PyAny>>,
        arm: Option<PyRef<'_, PyArm>>,
    ) -> PyResult<PySimulation> {
        let sc = scenario_of(scenario, arm.as_deref())?;
        let labels = Labels {
            scenario: sc.name.clone(),
            controller: match controller {
                Some(_) => "python".to_string(),
                None => sc.controller_kind.name().to_string(),
            },
            has_wall: sc.wall.is_some(),
            force_command: sc.force_command,
        };
        let raised = Raised::default();
        let mut setup = sc.into_setup();
        if let Some(f) = controller {
            setup.controller = Box::new(PyController {
                f,
                raised: raised.clone(),
            });
        }
        let sim = Simulation::new(setup);
        reraise(&raised)?;
        let sim = std::sync::Mutex::new(sim.map_err(value_error)?);
        Ok(PySimulation {
            sim,
            labels,
            raised,
        })
    }

    /// Advance one step `dt` (the last one shortened to land on the duration).
    fn step(&mut self) -> PyResult<Option<&'static str>> {
        let s = status(self.sim_mut().step());
        reraise(&self.raised)?;
        Ok(s)
    }

    /// Advance to time `t` (s), or until the run ends. A signal handler that raises (Ctrl-C:
    /// KeyboardInterrupt) stops it within a few thousand steps and its exception is raised;
    /// the simulation stays where it got to (`time`), ready to go on. Other Python threads
    /// get the GIL every few thousand steps.
    fn run_until(&mut self, py: Python<'_>, t: f64) -> PyResult<Option<&'static str>> {
        // `Simulation::run_until`, in slices of steps with a look for signals between them.
        let raised = self.raised.clone();
        let sim = self.sim_mut();
        let slack = 1e-6 * sim.config().dt;
        let mut n: u32 = 0;
        while sim.outcome().is_none() && sim.time() < t - slack {
            sim.step();
            reraise(&raised)?;
            n = n.wrapping_add(1);
            if n.is_multiple_of(4096) {
                // Let other Python threads run (a GIL held for a long span would stall
                // them), then run the signal handlers.
                py.detach(|| ());
                py.check_signals()?;
            }
        }
        Ok(status(sim.outcome()))
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.sim().time()
    }

    /// `(q, qd)`: joint angles (rad) and rates (rad/s), float64 arrays of 2.
    #[getter]
    fn state<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let s = self.sim().state();
        (
            PyArray1::from_slice(py, &s.q),
            PyArray1::from_slice(py, &s.qd),
        )
    }

    /// Set the state `(q, qd)` (rad, rad/s). ValueError for non-finite values.
    fn set_state(&mut self, q: [f64; 2], qd: [f64; 2]) -> PyResult<()> {
        let r = self.sim_mut().set_state(State::new(q, qd));
        reraise(&self.raised)?;
        r.map_err(value_error)
    }

    /// Apply an external force (N) on the tip, held until changed; `(0, 0)` releases it.
    fn apply_tip_force(&mut self, force: [f64; 2]) -> PyResult<()> {
        self.sim_mut().apply_tip_force(force).map_err(value_error)
    }

    /// The present instant as a dict of the CSV's columns (t, q1, ..., energy).
    fn sample<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        sample_dict(py, &self.sim().sample())
    }

    /// The run's summary so far: `summary.json`'s keys (with `status` `"running"` until
    /// the run ends, and `run_time_s` 0: the steps are timed by their caller), then
    /// `initial`, `final` and the error maxima (see `elbow.simulate`).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = &self.labels;
        let sim = self.sim();
        let facts = Facts {
            scenario: &l.scenario,
            controller: &l.controller,
            arm: sim.arm(),
            config: sim.config(),
            has_wall: l.has_wall,
            force_command: l.force_command,
            switched_at: sim.controller().switched_at(),
        };
        let s = sim.summary();
        let report = RunReport::of(&facts, &s, sim.outcome(), 0.0, Units::default());
        summary_dict(py, &report, &s)
    }

    /// How the run ended (the status word and the message), or None while it runs.
    #[getter]
    fn outcome(&self) -> Option<(&'static str, String)> {
        self.sim().outcome().map(|o| (o.status(), o.to_string()))
    }

    /// The arm.
    #[getter]
    fn arm(&self) -> PyArm {
        PyArm {
            inner: self.sim().arm().clone(),
        }
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_simulate, m)?)?;
    m.add_class::<PySimulation>()?;
    m.add("MissingFileError", missing_file_type(m.py())?)?;
    Ok(())
}
