//! How the page's TOML becomes library objects: the shared crate's own readers
//! (`elbow_scenario`), so the lab accepts what `elbow simulate` accepts, with no file
//! system behind them: a scenario's `arm` is a preset or an inline table, never a file.

use elbow::sim::SimSetup;
use elbow::Arm;
use elbow_scenario::scenario::{self, Inputs};
use elbow_scenario::{Error, Source};
use std::path::Path;

/// An arm file's text → a validated arm; the error is one line (with line and column).
pub fn arm(toml: &str) -> Result<Arm, String> {
    elbow_scenario::parse_arm("arm", toml).map_err(|e| e.to_string())
}

/// A scenario's text → everything a simulation needs. `session_arm` is the arm the page
/// has set, for a scenario that names none.
pub fn scenario(text: &str, session_arm: &Arm) -> Result<SimSetup<'static>, String> {
    parsed_scenario(text, session_arm).map(scenario::Scenario::into_setup)
}

/// A scenario's text → the parsed scenario (arm, controller, wall, start), as
/// [`scenario`] runs it.
pub fn parsed_scenario(text: &str, session_arm: &Arm) -> Result<scenario::Scenario, String> {
    let inputs = Inputs {
        source: &NoFiles,
        base: Path::new(""),
        arm_override: None,
        default_arm: Some(session_arm),
    };
    scenario::parse("scenario", text, &inputs).map_err(|e| e.to_string())
}

/// The lab reads no file on a page's behalf: a name that is not a preset is taken for a
/// file (as the command line would) and refused.
struct NoFiles;

impl Source for NoFiles {
    fn is_file(&self, path: &Path) -> bool {
        Arm::preset_named(&path.to_string_lossy()).is_none()
    }
    fn read(&self, path: &Path) -> elbow_scenario::Result<String> {
        Err(Error::input(format!(
            "scenario: arm = \"{}\": the lab takes a preset ({}) or an inline [arm] table, not a file",
            path.display(),
            Arm::PRESET_NAMES.join(", ")
        )))
    }
}
