//! `elbow._elbow`: the compiled half of the Python package `elbow`.
//!
//! Everything here is a thin layer over the `elbow` library: an [`arm::PyArm`] wrapping
//! [`elbow::Arm`], free functions vectorised over leading array axes ([`vectorized`]), the
//! batched Gymnasium Acrobot dynamics ([`acrobot`]), the batched arm environments
//! ([`armenv`]), scenario runs ([`simulation`]), the sweep planner ([`sweep`]), system identification ([`sysid`]) and the command's output writer ([`output`]). The pure-Python half (`python/elbow`) adds the Gymnasium classes.
//!
//! Rules kept throughout: every error that user input can cause is a Python `ValueError`
//! (or `TypeError` for a wrong type) carrying the library's one-line message; loops over many
//! states run with the GIL released, on several threads above a size threshold.

use elbow_scenario::ErrorKind;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pub mod acrobot;
pub mod arm;
pub mod armenv;
pub mod output;
pub mod parallel;
pub mod render;
pub mod simulation;
pub mod sweep;
pub mod sysid;
pub mod trajopt;
pub mod vectorized;

/// A `ValueError` with the message `e` (the library's `Display`).
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The shared crate's error as Python's, by its kind: bad input a `ValueError`, an I/O
/// failure an `OSError`, a diverged run a `RuntimeError`, an interrupted one a
/// `KeyboardInterrupt`.
pub(crate) fn py_error(e: elbow_scenario::Error) -> PyErr {
    let message = e.to_string();
    match e.kind {
        ErrorKind::Input => PyValueError::new_err(message),
        ErrorKind::Io => PyOSError::new_err(message),
        ErrorKind::Diverged => PyRuntimeError::new_err(message),
        ErrorKind::Interrupted => PyKeyboardInterrupt::new_err(message),
    }
}

/// The extension module.
#[pymodule]
fn _elbow(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<arm::PyArm>()?;
    vectorized::register(m)?;
    acrobot::register(m)?;
    armenv::register(m)?;
    render::register(m)?;
    simulation::register(m)?;
    sweep::register(m)?;
    sysid::register(m)?;
    trajopt::register(m)?;
    output::register(m)?;
    Ok(())
}
