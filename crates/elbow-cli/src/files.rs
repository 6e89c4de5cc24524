//! How a `--arm` argument is resolved. The arm file format itself is the shared crate's
//! (`elbow_scenario::arm`); [`parse_arm`] is re-exported for the tests that read arm files
//! in-process.

use crate::error::{CliError, CliResult};
use elbow::Arm;
pub use elbow_scenario::parse_arm;
use elbow_scenario::source::{FileSystem, Source};
use std::path::Path;

/// Resolve `--arm`: a preset name (when no such file exists) or a file path; absent: the default.
pub fn resolve_arm(arg: Option<&str>) -> CliResult<Arm> {
    let Some(arg) = arg else {
        return Ok(Arm::default());
    };
    let path = Path::new(arg);
    if !path.exists() {
        if let Some(arm) = Arm::preset_named(arg) {
            return Ok(arm);
        }
        return Err(CliError::input(format!(
            "--arm {arg}: no such file, and not a preset (presets: {})",
            Arm::PRESET_NAMES.join(", ")
        )));
    }
    let text = FileSystem.read(path)?;
    parse_arm(arg, &text)
}
