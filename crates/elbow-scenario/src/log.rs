//! Measured (or simulated) runs read from CSV logs: what `elbow sysid`, the scenario
//! controller `kind = "replay"` and Python's `elbow.identify` read.
//!
//! A log is a CSV with a header line. Seven columns are read, named by a [`ColumnMap`]:
//! time `t` (s), angles `q1, q2` (rad), rates `qd1, qd2` (rad/s), torques `tau1, tau2` (N·m).
//! Two layouts are known by their headers:
//! - DFKI's `trajectory.csv` ([`Layout::Dfki`]): `time, pos_meas1, pos_meas2, vel_meas1,
//!   vel_meas2, tau_meas1, tau_meas2`, `q1` from hanging (DFKI's convention);
//! - elbow's `timeseries.csv` ([`Layout::Elbow`]): `t, q1, q2, qd1, qd2, tau1, tau2`, `q1`
//!   from +x.
//!
//! Any other log is read through a map `KEY=COLUMN,...` (the CLI's `--columns`, see
//! [`ColumnMap::parse`]) over the layout its header resembles. A file may be gzipped (told by
//! its first two bytes, not its name).

use crate::error::{Error, Result};
use crate::source::Source;
use elbow::sysid::{Convention, Run};
use std::io::Read;
use std::path::Path;

/// Most bytes of a log, compressed or not (DFKI's runs are about 2 MB).
pub const MAX_LOG_BYTES: u64 = 1 << 30;

/// Which column layout a log's header resembles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// DFKI's `trajectory.csv` (the default when the header is neither).
    Dfki,
    /// elbow's `timeseries.csv`.
    Elbow,
}

impl Layout {
    /// The angle convention of logs of this layout: DFKI's from hanging, elbow's from +x.
    pub fn convention(self) -> Convention {
        match self {
            Layout::Dfki => Convention::Dfki,
            Layout::Elbow => Convention::Elbow,
        }
    }

    /// `"dfki"` or `"elbow"`.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Dfki => "dfki",
            Layout::Elbow => "elbow",
        }
    }

    /// The layout a header resembles: elbow's when it has `t` and `q1` but not DFKI's
    /// `time`, else DFKI's (whose column names a missing-column error then gives).
    fn of_header(header: &[&str]) -> Layout {
        let has = |c: &str| header.contains(&c);
        if has("t") && has("q1") && !has("time") {
            Layout::Elbow
        } else {
            Layout::Dfki
        }
    }

    fn columns(self) -> [&'static str; 7] {
        match self {
            Layout::Dfki => [
                "time",
                "pos_meas1",
                "pos_meas2",
                "vel_meas1",
                "vel_meas2",
                "tau_meas1",
                "tau_meas2",
            ],
            Layout::Elbow => ColumnMap::KEYS,
        }
    }
}

/// Where each quantity is in a log: a column name, or nothing (`tau1=0`: a torque of zero,
/// for a passive joint's missing torque column).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ColumnMap {
    /// Per key of [`ColumnMap::KEYS`]: the column's name, `Some("")` for zero, `None` for
    /// the layout's own column.
    names: [Option<String>; 7],
}

impl ColumnMap {
    /// The quantities, in this order: time (s), angles (rad), rates (rad/s), torques (N·m).
    pub const KEYS: [&'static str; 7] = ["t", "q1", "q2", "qd1", "qd2", "tau1", "tau2"];

    /// Parse `KEY=COLUMN,...`: each KEY one of `t, q1, q2, qd1, qd2, tau1, tau2`, at most
    /// once, COLUMN a header name; `tau1=0` or `tau2=0` reads that torque as zero. Keys not
    /// given keep the column of the layout the header resembles (so `tau1=tau_con1,tau2=
    /// tau_con2` reads DFKI's commanded torques instead of the measured ones).
    pub fn parse(text: &str) -> std::result::Result<ColumnMap, String> {
        let mut map = ColumnMap::default();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let Some((key, column)) = item.split_once('=') else {
                return Err(format!(
                    "'{item}': write KEY=COLUMN (keys {})",
                    ColumnMap::KEYS.join(", ")
                ));
            };
            let (key, column) = (key.trim(), column.trim());
            let Some(k) = ColumnMap::KEYS.iter().position(|&x| x == key) else {
                return Err(format!(
                    "'{key}' is not a quantity: use {}",
                    ColumnMap::KEYS.join(", ")
                ));
            };
            if map.names[k].is_some() {
                return Err(format!("'{key}' is mapped twice"));
            }
            let zero = column == "0";
            if column.is_empty() || (zero && !key.starts_with("tau")) {
                return Err(format!(
                    "'{item}': give a column name (only a torque may be 0)"
                ));
            }
            map.names[k] = Some(if zero { String::new() } else { column.into() });
        }
        Ok(map)
    }
}

/// A log read into a [`Run`], with the layout its header resembles.
#[derive(Debug, Clone)]
pub struct Log {
    /// The run (angles in the log's own convention).
    pub run: Run,
    /// The layout its header resembles (its default convention).
    pub layout: Layout,
    /// Per joint: whether its torque column is mapped to zero (`tau1=0`).
    pub zero_torque: [bool; 2],
}

/// Read the log at `path` through `source` (gzipped or not), its columns by `map`.
pub fn read_log(source: &dyn Source, path: &Path, map: &ColumnMap) -> Result<Log> {
    let cannot =
        |e: &dyn std::fmt::Display| Error::input(format!("cannot read {}: {e}", path.display()));
    let bytes = source.read_bytes(path, MAX_LOG_BYTES)?;
    let text = if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut text = String::new();
        flate2::read::GzDecoder::new(&bytes[..])
            .take(MAX_LOG_BYTES)
            .read_to_string(&mut text)
            .map_err(|e| cannot(&e))?;
        text
    } else {
        String::from_utf8(bytes).map_err(|e| cannot(&format!("it is not UTF-8 text ({e})")))?
    };
    parse_log(&path.display().to_string(), &text, map)
}

/// The columns of the seven quantities in `header`: an index, or `None` for zero.
fn locate(
    name: &str,
    header: &[&str],
    layout: Layout,
    map: &ColumnMap,
) -> Result<[Option<usize>; 7]> {
    let mut idx = [None; 7];
    for (k, own) in layout.columns().into_iter().enumerate() {
        let (col, mapped) = match &map.names[k] {
            Some(c) if c.is_empty() => continue,
            Some(c) => (c.as_str(), true),
            None => (own, false),
        };
        idx[k] = Some(header.iter().position(|h| *h == col).ok_or_else(|| {
            let how = if mapped {
                format!("(mapped to {} by the column map)", ColumnMap::KEYS[k])
            } else {
                format!(
                    "(the header must name {}, or map the columns: --columns {}=NAME,...)",
                    layout.columns().join(", "),
                    ColumnMap::KEYS[k]
                )
            };
            Error::input(format!("{name}: no column '{col}' {how}"))
        })?);
    }
    Ok(idx)
}

/// Parse a log's text (`name` names it in messages and is the run's name's source).
pub fn parse_log(name: &str, text: &str, map: &ColumnMap) -> Result<Log> {
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = lines.next().map_or(vec![], |(_, h)| {
        h.split(',').map(|c| c.trim().trim_matches('"')).collect()
    });
    let layout = Layout::of_header(&header);
    let idx = locate(name, &header, layout, map)?;
    let mut run = Run {
        name: run_name(name),
        ..Run::default()
    };
    for (line_no, line) in lines.filter(|(_, l)| !l.trim().is_empty()) {
        let cells: Vec<&str> = line.split(',').collect();
        let mut v = [0.0; 7];
        for (k, i) in idx.iter().enumerate() {
            let Some(i) = *i else { continue };
            let cell = cells.get(i).map_or("", |c| c.trim());
            v[k] = cell.parse().map_err(|_| {
                Error::input(format!(
                    "{name}:{}: column '{}' holds '{cell}', not a number",
                    line_no + 1,
                    header[i]
                ))
            })?;
        }
        run.time.push(v[0]);
        run.q.push([v[1], v[2]]);
        run.qd.push([v[3], v[4]]);
        run.tau.push([v[5], v[6]]);
    }
    Ok(Log {
        run,
        layout,
        zero_torque: [idx[5].is_none(), idx[6].is_none()],
    })
}

/// A run's name: the file name without `.gz` and `.csv`.
fn run_name(path: &str) -> String {
    let file = Path::new(path)
        .file_name()
        .map_or_else(|| path.to_string(), |f| f.to_string_lossy().into_owned());
    file.trim_end_matches(".gz")
        .trim_end_matches(".csv")
        .to_string()
}
