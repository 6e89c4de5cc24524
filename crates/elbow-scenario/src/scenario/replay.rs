//! The controller `kind = "replay"`: a log's torques applied open loop from the log's first
//! state (`elbow::control::replay::Replay`), so a model can be judged by simulation against
//! what the real arm did.
//!
//! ```toml
//! [controller]
//! kind = "replay"
//! file = "run.csv.gz"     # relative to the scenario file; DFKI's columns or elbow's timeseries
//! columns = "t=stamp,..." # optional: the column map of `elbow sysid --columns`
//! convention = "dfki"     # optional: how the log measures q1 (default: the log's own)
//! ```
//! The log is in SI units whatever the scenario's `angles`; a DFKI log's `q1` (from hanging)
//! becomes elbow's `q1 − π/2`.

use super::controller::{Built, Params};
use crate::error::Result;
use crate::log::{read_log, ColumnMap, Layout};
use elbow::control::replay::Replay;
use std::f64::consts::FRAC_PI_2;

/// The keys `kind = "replay"` takes.
pub const KEYS: &[&str] = &["file", "columns", "convention"];

/// The string value of `key`, if given.
fn text<'p>(p: &'p Params, key: &str) -> Result<Option<(&'p str, std::ops::Range<usize>)>> {
    let Some(v) = p.get(key) else {
        return Ok(None);
    };
    match v.get_ref().as_str() {
        Some(s) => Ok(Some((s, v.span()))),
        None => p
            .loc
            .at(v.span(), format!("controller.{key} must be a string")),
    }
}

/// Build the replay of `file`.
pub fn build(p: &Params) -> Result<Built> {
    let Some((file, file_span)) = text(p, "file")? else {
        return p
            .loc
            .at(p.span.clone(), "controller kind = \"replay\" needs file");
    };
    let columns = match text(p, "columns")? {
        None => ColumnMap::default(),
        Some((map, span)) => {
            ColumnMap::parse(map).or_else(|e| p.loc.at(span, format!("controller.columns: {e}")))?
        }
    };
    let layout = match text(p, "convention")? {
        None => None,
        Some(("dfki", _)) => Some(Layout::Dfki),
        Some(("elbow", _)) => Some(Layout::Elbow),
        Some((other, span)) => {
            return p.loc.at(
                span,
                format!("controller.convention = \"{other}\": use \"dfki\" or \"elbow\""),
            )
        }
    };
    let path = p.inputs.base.join(file);
    let log =
        read_log(p.inputs.source, &path, &columns).or_else(|e| p.loc.at(file_span.clone(), e))?;
    let offset = match layout.unwrap_or(log.layout) {
        Layout::Dfki => -FRAC_PI_2,
        Layout::Elbow => 0.0,
    };
    let run = log.run;
    let q = run.q.iter().map(|q| [q[0] + offset, q[1]]).collect();
    let replay = p
        .loc
        .lib(file_span, Replay::new(&run.time, q, run.qd, run.tau))?;
    Ok(Built {
        start: Some(replay.start()),
        max_duration: Some(replay.duration()),
        ..Built::of(replay)?
    })
}
