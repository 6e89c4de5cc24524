//! The CLI's error: a one-line message and the exit status it maps to.

use std::fmt;

/// Exit status for bad input: arguments, files, unreachable targets, singular poses.
pub const EXIT_INPUT: u8 = 2;
/// Exit status for a failure to read or write a file.
pub const EXIT_IO: u8 = 1;
/// Exit status for a simulation that diverged (what was computed up to then is kept).
pub const EXIT_DIVERGED: u8 = 3;
/// Exit status for a run stopped by SIGINT or SIGTERM (what was computed is kept).
pub const EXIT_INTERRUPTED: u8 = 130;

/// What went wrong, in one line that says what to change, and the exit status.
#[derive(Debug)]
pub struct CliError {
    /// The line to print (empty: print nothing).
    pub message: String,
    /// The exit status.
    pub code: u8,
}

impl CliError {
    /// A bad-input error (exit 2).
    pub fn input(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: EXIT_INPUT,
        }
    }
    /// A file could not be read or written (exit 1).
    pub fn io(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: EXIT_IO,
        }
    }
}

impl fmt::Display for CliError {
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

impl From<elbow::Error> for CliError {
    fn from(e: elbow::Error) -> Self {
        CliError {
            message: e.to_string(),
            code: EXIT_INPUT,
        }
    }
}

/// `Result` with the CLI's error.
pub type CliResult<T> = Result<T, CliError>;
