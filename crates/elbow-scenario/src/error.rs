//! The one error of this crate: a one-line message that says what to change, and its
//! [`ErrorKind`]. Front ends map the kind to their own terms (the CLI to an exit status,
//! Python to an exception class); nothing here knows about either.

use std::fmt;

/// What kind of failure an [`Error`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Bad input: arguments, file contents, a file that cannot be read, an unreachable
    /// target, a singular pose, a controller that fails on the given values.
    Input,
    /// A file could not be written (or another output failure).
    Io,
    /// A simulation diverged (what was computed up to then is kept).
    Diverged,
    /// A run stopped by a signal (SIGINT, SIGTERM; what was computed is kept).
    Interrupted,
}

/// What went wrong, in one line that says what to change.
#[derive(Debug, Clone)]
pub struct Error {
    /// The kind of failure.
    pub kind: ErrorKind,
    /// The line to show (empty: show nothing).
    pub message: String,
}

impl Error {
    /// An error of `kind` with `message`.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Error {
        Error {
            kind,
            message: message.into(),
        }
    }
    /// A bad-input error ([`ErrorKind::Input`]).
    pub fn input(message: impl Into<String>) -> Error {
        Error::new(ErrorKind::Input, message)
    }
    /// A file could not be written ([`ErrorKind::Io`]).
    pub fn io(message: impl Into<String>) -> Error {
        Error::new(ErrorKind::Io, message)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Keep it to one line whatever the source said.
        let one_line: String = self
            .message
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join("; ");
        f.write_str(&one_line)
    }
}

impl std::error::Error for Error {}

impl From<elbow::Error> for Error {
    fn from(e: elbow::Error) -> Self {
        Error::input(e.to_string())
    }
}

/// `Result` with this crate's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
