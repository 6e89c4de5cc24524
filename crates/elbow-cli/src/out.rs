//! Standard output that never panics: a closed pipe (`elbow info | head -1`) ends the
//! program quietly, as ripgrep does; a full device (`> /dev/full`) is reported once, as an
//! I/O error, when the command ends.
//!
//! `println!` and `print!` are redefined crate-wide (in `lib.rs`) to write through here.

use std::io::{self, Write};
use std::sync::Mutex;

static FIRST_ERROR: Mutex<Option<io::ErrorKind>> = Mutex::new(None);

/// Write formatted text to standard output; after the first failure, write nothing more.
pub fn write(args: std::fmt::Arguments<'_>) {
    let Ok(mut first) = FIRST_ERROR.lock() else {
        return;
    };
    if first.is_some() {
        return;
    }
    let mut o = io::stdout().lock();
    if let Err(e) = o.write_fmt(args).and_then(|()| o.flush()) {
        *first = Some(e.kind());
    }
}

/// What went wrong writing standard output, if anything: `Some(true)` for a closed pipe
/// (end quietly), `Some(false)` for any other error.
pub fn failure() -> Option<(bool, io::ErrorKind)> {
    let first = FIRST_ERROR.lock().ok()?;
    first.map(|k| (k == io::ErrorKind::BrokenPipe, k))
}
