//! The CLI's error: a one-line message and the exit status it maps to.

use std::fmt;

/// Exit status for bad input: arguments, files, unreachable targets, singular poses.
pub const EXIT_INPUT: u8 = 2;
/// Exit status for a failure to read or write a file.
pub const EXIT_IO: u8 = 1;
/// Exit status for a simulation that diverged (what was computed up to then is kept).
pub const EXIT_DIVERGED: u8 = 3;

/// What went wrong, in one line that says what to change, and the exit status.
#[derive(Debug)]
pub struct CliError {
    pub message: String,
    pub code: u8,
}

impl CliError {
    pub fn input(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: EXIT_INPUT,
        }
    }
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
        let code = match e {
            elbow::Error::Diverged { .. } => EXIT_DIVERGED,
            _ => EXIT_INPUT,
        };
        CliError {
            message: e.to_string(),
            code,
        }
    }
}

pub type CliResult<T> = Result<T, CliError>;
