//! What every front end of `elbow` shares (the CLI, the Python package, the lab): the file
//! formats read from text, the sweep plan, the run report and the way outputs are written.
//!
//! - [`arm`]: the arm file format (`parse_arm`, `arm_table`).
//! - [`scenario`]: scenario files, built into everything a simulation needs
//!   ([`scenario::parse`] with [`scenario::Inputs`]).
//! - [`sweep`]: the sweep spec, its numbered points ([`sweep::Plan`]) and its CSV rows.
//! - [`report`]: one [`RunReport`] with one serde shape: `summary.json`, the CLI's `--json`
//!   and human summary, Python's `summary`, a sweep row.
//! - [`plan_problem`]: the trajectory-optimisation problem file and the files of a plan.
//! - [`output`]: files written whole or not at all (temporary + rename), locks, the output
//!   folder's manifest.
//! - [`realaigym`]: a run in the RealAIGym leaderboard's format and its score.
//! - [`source`]: where input files come from ([`Source`]: the file system with its size
//!   limit, or texts in memory); nothing here reads a file behind the caller's back.
//! - [`log`]: measured or simulated runs read from CSV logs (DFKI's, elbow's, or through a
//!   column map), plain or gzipped.
//! - [`sysid`]: from logs to a fitted arm, its report and arm file (`elbow sysid`,
//!   `elbow.identify`).
//! - [`error`]: one [`Error`] with an [`ErrorKind`]; front ends map kinds to exit codes or
//!   exception classes.
//! - [`text`]: shared pieces of the formats (`[a, b]` pairs, `NAME:LINE:COL`, numbers).

pub mod arm;
pub mod error;
pub mod log;
pub mod output;
pub mod plan_problem;
pub mod realaigym;
pub mod report;
pub mod scenario;
pub mod source;
pub mod sweep;
pub mod sysid;
pub mod text;

pub use arm::parse_arm;
pub use error::{Error, ErrorKind, Result};
pub use report::RunReport;
pub use scenario::{Inputs, Scenario};
pub use source::{FileSystem, InMemory, Source};
