//! Sweeps as a library: the plan of `elbow sweep SPEC` (its points, numbered as the command
//! numbers them) and its CSV rows, for front ends that run the points themselves, such as
//! the Python package's `elbow.SweepPlan`, whose points run as Dask tasks.
//!
//! The command writes its rows with these same functions, so a row made here is the
//! command's row, cell for cell (only `run_time_s`, the wall time of the run, differs from
//! one run to the next). A point's way through them:
//!
//! 1. [`Plan::read`] or [`Plan::from_text`] reads and checks the spec; [`Plan::total`]
//!    counts its points, [`Plan::header`] is the CSV's first line.
//! 2. [`Plan::point_text`] gives point `i`'s scenario as self-contained TOML (or
//!    [`Plan::build`] the scenario itself); [`start`] makes its simulator, refusing a start
//!    that is not finite as the command does.
//! 3. After the run, [`run_cells`] gives the row's cells after the index and the values, and
//!    [`Plan::row`] the line; an invalid point's line is [`Plan::invalid_row`], with the
//!    reason [`Plan::invalid_reason`] finds. [`Plan::run_row`] does all of it for one point.

mod plan;

pub use crate::report::SWEEP_COLUMNS;
pub use plan::{cell, parse_shard, slurm_shard, Plan, MAX_POINTS};

use crate::report::{csv_text, RunReport};
use crate::scenario::Scenario;
use elbow::sim::{Discard, Outcome, Run, RunOptions, Simulation};
use std::sync::atomic::AtomicBool;

/// The simulator of scenario `sc`, checked as `elbow sweep` checks a point before it runs:
/// the library's checks ([`Simulation::new`]), then a start whose torques and energy are
/// finite ([`crate::scenario::check_start`]). The error is their one-line message.
pub fn start(sc: &mut Scenario) -> Result<Simulation<'_>, String> {
    let sim = Simulation::new(sc.setup()).map_err(|e| e.to_string())?;
    crate::scenario::check_start(&sim)?;
    Ok(sim)
}

/// The cells of a finished run's sweep row after the index and the varied values, in the
/// order of [`SWEEP_COLUMNS`] (`status`, `reason`, the final state in SI units and radians,
/// the errors, ..., `run_time_s`), written as `elbow sweep` writes them. `run_time_s` is the
/// wall time the run took (s).
pub fn run_cells(sc: &Scenario, run: &Run, run_time_s: f64) -> Vec<String> {
    RunReport::new(sc, run, run_time_s, Default::default())
        .row()
        .to_vec()
}

/// The cells of an invalid point's row after the index and the values: `invalid`, the
/// reason (quoted, on one line), and empty cells for the rest of [`SWEEP_COLUMNS`].
pub fn invalid_cells(reason: &str) -> Vec<String> {
    let mut c = vec![String::new(); SWEEP_COLUMNS.len()];
    c[0] = "invalid".into();
    c[1] = csv_text(reason);
    c
}

impl Plan {
    /// The number of points of the whole sweep (all shards), at most [`MAX_POINTS`].
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The CSV's columns: `index`, one per varied key (in the spec's order), then
    /// [`SWEEP_COLUMNS`].
    pub fn columns(&self) -> Vec<String> {
        std::iter::once("index".to_string())
            .chain(self.keys.iter().cloned())
            .chain(SWEEP_COLUMNS.iter().map(|c| c.to_string()))
            .collect()
    }

    /// The CSV's first line, [`Plan::columns`] joined by commas (no newline).
    pub fn header(&self) -> String {
        self.columns().join(",")
    }

    /// Point `index`'s values as CSV cells, one per varied key.
    pub fn value_cells(&self, index: u64) -> Vec<String> {
        self.values(index).iter().map(plan::cell).collect()
    }

    /// Point `index`'s CSV line (no newline): the index, its values, then `cells` (from
    /// [`run_cells`] or [`invalid_cells`]).
    pub fn row(&self, index: u64, cells: &[String]) -> String {
        format!(
            "{index},{},{}",
            self.value_cells(index).join(","),
            cells.join(",")
        )
    }

    /// Why point `index` is invalid, in the words of its `reason` cell (`point I (KEY =
    /// VALUE, ...): ...`): its scenario does not build, or the simulator refuses its start;
    /// `None` for a point that can run. Nothing is simulated.
    pub fn invalid_reason(&self, index: u64) -> Option<String> {
        match self.build(index) {
            Err(e) => Some(e.message),
            Ok(mut sc) => start(&mut sc)
                .err()
                .map(|e| format!("{}: {e}", self.describe(index))),
        }
    }

    /// An invalid point's CSV line (no newline), with `reason` (see
    /// [`Plan::invalid_reason`]).
    pub fn invalid_row(&self, index: u64, reason: &str) -> String {
        self.row(index, &invalid_cells(reason))
    }

    /// Run point `index` and give its CSV line (no newline), as `elbow sweep` does: an
    /// invalid point's line says why. `None` when `stop` was set during the run (the point
    /// is not done).
    pub fn run_row(&self, index: u64, stop: Option<&AtomicBool>) -> Option<String> {
        let cells = match self.build(index) {
            Err(e) => invalid_cells(&e.message),
            Ok(mut sc) => {
                let t0 = std::time::Instant::now();
                let run = start(&mut sc).map(|mut sim| {
                    sim.run(
                        &mut Discard,
                        RunOptions {
                            progress: None,
                            stop,
                        },
                    )
                });
                let secs = t0.elapsed().as_secs_f64();
                match run {
                    Ok(r) if matches!(r.outcome, Outcome::Interrupted { .. }) => return None,
                    Ok(r) => run_cells(&sc, &r, secs),
                    Err(e) => invalid_cells(&format!("{}: {e}", self.describe(index))),
                }
            }
        };
        Some(self.row(index, &cells))
    }
}
