//! Where input files come from. Nothing in this crate opens a file itself: a scenario's
//! `arm = "FILE"`, a sweep's `scenario = "FILE"` are read through the [`Source`] the caller
//! gives, so a front end decides what may be read (the CLI and Python: the file system, with
//! a size limit; the lab: no file at all; tests: texts in memory).

use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A place input texts are read from.
pub trait Source: Send + Sync {
    /// Whether `path` names a file of this source (else a name such as `arm = "spong"` may
    /// be a preset).
    fn is_file(&self, path: &Path) -> bool;
    /// The whole text of `path`; the error names it and says why it cannot be read.
    fn read(&self, path: &Path) -> Result<String>;
    /// The bytes of `path`, at most `limit` of them (a larger file is an error): for data
    /// files such as a gzipped log. By default the text of [`Source::read`].
    fn read_bytes(&self, path: &Path, limit: u64) -> Result<Vec<u8>> {
        let _ = limit;
        self.read(path).map(String::into_bytes)
    }
}

/// The most bytes an arm, scenario or sweep file may have (8 MiB): such files are a few
/// kB; a larger one, or an endless one (`/dev/zero`), is refused without reading it all.
pub const MAX_INPUT_BYTES: u64 = 8 << 20;

/// The file system, read at most [`MAX_INPUT_BYTES`] a file.
#[derive(Debug, Clone, Copy, Default)]
pub struct FileSystem;

impl Source for FileSystem {
    fn is_file(&self, path: &Path) -> bool {
        path.is_file()
    }
    fn read(&self, path: &Path) -> Result<String> {
        read_text(path)
    }
    fn read_bytes(&self, path: &Path, limit: u64) -> Result<Vec<u8>> {
        read_limited(path, limit)
    }
}

/// The bytes of a file, at most `limit` (a larger one is refused), with a one-line error.
fn read_limited(path: &Path, limit: u64) -> Result<Vec<u8>> {
    read_capped(path, limit, "")
}

/// [`read_limited`], with `why` appended to the message for a file over `limit`.
fn read_capped(path: &Path, limit: u64, why: &str) -> Result<Vec<u8>> {
    use std::io::Read;
    let cannot =
        |e: &dyn std::fmt::Display| Error::input(format!("cannot read {}: {e}", path.display()));
    if path.is_dir() {
        return Err(cannot(&"it is a directory; give a file"));
    }
    let file = std::fs::File::open(path).map_err(|e| cannot(&e))?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| cannot(&e))?;
    if bytes.len() as u64 > limit {
        return Err(cannot(&format!(
            "it is larger than {} MiB{why}",
            limit >> 20
        )));
    }
    Ok(bytes)
}

/// Read a whole text file (at most [`MAX_INPUT_BYTES`]), with a one-line error naming it.
pub fn read_text(path: &Path) -> Result<String> {
    let cannot =
        |e: &dyn std::fmt::Display| Error::input(format!("cannot read {}: {e}", path.display()));
    let bytes = read_capped(
        path,
        MAX_INPUT_BYTES,
        "; an arm or scenario file is a few kB",
    )?;
    let text =
        String::from_utf8(bytes).map_err(|e| cannot(&format!("it is not UTF-8 text ({e})")))?;
    crate::output::note_input(path);
    Ok(text)
}

/// Texts held in memory under their paths (tests, front ends without files).
#[derive(Debug, Clone, Default)]
pub struct InMemory {
    files: BTreeMap<PathBuf, String>,
}

impl InMemory {
    /// No files.
    pub fn new() -> InMemory {
        InMemory::default()
    }
    /// This source with one more file `path` holding `text`.
    pub fn with(mut self, path: impl Into<PathBuf>, text: impl Into<String>) -> InMemory {
        self.files.insert(path.into(), text.into());
        self
    }
}

impl Source for InMemory {
    fn is_file(&self, path: &Path) -> bool {
        self.files.contains_key(path)
    }
    fn read(&self, path: &Path) -> Result<String> {
        self.files
            .get(path)
            .cloned()
            .ok_or_else(|| Error::input(format!("cannot read {}: no such file", path.display())))
    }
}
