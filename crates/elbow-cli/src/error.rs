//! The CLI's error is the shared one ([`elbow_scenario::Error`]: a one-line message and an
//! [`ErrorKind`]); this is the one place a kind becomes an exit status.

pub use elbow_scenario::error::{Error as CliError, ErrorKind, Result as CliResult};

/// Exit status for bad input: arguments, files, unreachable targets, singular poses.
pub const EXIT_INPUT: u8 = 2;
/// Exit status for a failure to read or write a file.
pub const EXIT_IO: u8 = 1;
/// Exit status for a simulation that diverged (what was computed up to then is kept).
pub const EXIT_DIVERGED: u8 = 3;
/// Exit status for a run stopped by SIGINT or SIGTERM (what was computed is kept).
pub const EXIT_INTERRUPTED: u8 = 130;

/// The exit status of an error of `kind`.
pub fn exit_code(kind: ErrorKind) -> u8 {
    match kind {
        ErrorKind::Input => EXIT_INPUT,
        ErrorKind::Io => EXIT_IO,
        ErrorKind::Diverged => EXIT_DIVERGED,
        ErrorKind::Interrupted => EXIT_INTERRUPTED,
    }
}
