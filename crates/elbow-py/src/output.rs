//! `elbow._elbow.OutputFile`: an output file written as the `elbow` command writes its own
//! (`elbow_scenario::output`), for Python front ends such as `examples/dask_sweep.py`.
//!
//! A regular file (or a new path) is written to a temporary beside it and renamed over it
//! when complete (mode 0666 less the umask, as the command's); a symlink is written through
//! to its target; a device, a FIFO or `-` (standard output) is written in place, never
//! replaced; a folder is refused. While claimed, the file is locked (`.NAME.lock` beside it,
//! the lock `elbow sweep --out` takes), so a second writer is refused at once.

use crate::py_error;
use elbow_scenario::output::{write_file, Lock};
use pyo3::prelude::*;
use std::path::PathBuf;

/// An output file claimed for writing: `OutputFile(path)` checks that `path` can be written
/// (its folder exists, it is not a folder) and takes its lock, before any work is done;
/// `write(text)` writes the whole file (see the module documentation); `close()` (or the end
/// of a `with` block) releases the lock. OSError with the command's one-line message.
#[pyclass(module = "elbow._elbow", name = "OutputFile")]
pub struct PyOutputFile {
    path: PathBuf,
    lock: Option<Lock>,
}

#[pymethods]
impl PyOutputFile {
    #[new]
    fn new(path: PathBuf) -> PyResult<PyOutputFile> {
        // The command's check and lock: a folder is refused, a new file needs its folder.
        let lock = Lock::for_file(&path).map_err(py_error)?;
        Ok(PyOutputFile { path, lock })
    }

    /// Write the whole file `text` (UTF-8), with the GIL released (a FIFO waits for its
    /// reader). The earlier content is replaced only once the new one is complete.
    fn write(&self, py: Python<'_>, text: &str) -> PyResult<()> {
        let path = &self.path;
        py.detach(|| write_file(path, text.as_bytes()))
            .map_err(py_error)
    }

    /// Release the lock (writing after it is still possible, but unguarded).
    fn close(&mut self) {
        self.lock = None;
    }

    /// The path as given.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    fn __enter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __exit__(
        &mut self,
        _ty: Option<&Bound<'_, PyAny>>,
        _value: Option<&Bound<'_, PyAny>>,
        _tb: Option<&Bound<'_, PyAny>>,
    ) {
        self.close();
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyOutputFile>()?;
    Ok(())
}
