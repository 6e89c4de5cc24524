//! A shard's study record, `FILE.study.json` beside the CSV `FILE`: which study the rows
//! belong to (the plan's fingerprint), which shard `K/N` of how many points, how many rows
//! the file holds, and whether the shard finished. `--resume` refuses to add rows of
//! another study to a file, and `sweep merge` refuses shards of different studies, a shard
//! given twice, a missing shard and an unfinished one (the last two unless `--allow-gaps`).
//!
//! ```json
//! {"study": "9f2c4e1b7a3d5c60", "shard": [1, 3], "points": 9, "rows": 3, "complete": true}
//! ```

use crate::error::{CliError, CliResult};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The record of one shard file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// The plan's fingerprint ([`elbow_scenario::sweep::Plan::fingerprint`]).
    pub study: String,
    /// `[K, N]`: shard K of N (1-based).
    pub shard: [u64; 2],
    /// All points of all shards.
    pub points: u64,
    /// The rows the CSV holds.
    pub rows: u64,
    /// Whether every point of the shard has its row (false after an interruption).
    pub complete: bool,
}

/// Where the record of the CSV `csv` goes: `csv` + `.study.json` (a name past 255 bytes
/// is shortened: a prefix, `~` and a hash).
pub fn path_for(csv: &Path) -> PathBuf {
    elbow_scenario::output::sibling(csv, ".study.json")
}

/// Write the record beside `csv` (atomically; not for standard output or a device).
pub fn write(csv: &Path, study: &Study) -> CliResult<()> {
    if !std::fs::metadata(csv).is_ok_and(|m| m.is_file()) {
        return Ok(());
    }
    let mut text = serde_json::to_string(study)
        .map_err(|e| CliError::io(format!("cannot write the study record: {e}")))?;
    text.push('\n');
    elbow_scenario::output::write_file(&path_for(csv), text.as_bytes())?;
    Ok(())
}

/// The record beside `csv`: `Ok(None)` when there is none, an error when it is unreadable.
pub fn read(csv: &Path) -> CliResult<Option<Study>> {
    let path = path_for(csv);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(CliError::input(format!(
                "cannot read {}: {e}",
                path.display()
            )))
        }
    };
    let bad = |why: String| {
        CliError::input(format!(
            "{}: not a study record ({why}); it is written by elbow sweep beside its CSV",
            path.display()
        ))
    };
    let s: Study = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let [k, n] = s.shard;
    if !(1..=n).contains(&k) {
        return Err(bad(format!("shard {k}/{n} is not one of 1/{n} to {n}/{n}")));
    }
    Ok(Some(s))
}

/// For `--resume`: refuse an output whose record names another study.
pub fn check_resume(csv: &Path, fingerprint: &str) -> CliResult<()> {
    match read(csv)? {
        Some(s) if s.study != fingerprint => Err(CliError::input(format!(
            "--resume: {} holds rows of another study (its spec, scenario, arm file or --arm changed since, per {}); write to another --out, or run without --resume to start it over",
            csv.display(),
            path_for(csv).display()
        ))),
        _ => Ok(()),
    }
}

/// For `sweep merge`: every file's record, and their agreement: one study, one `N`, each
/// `K` once; unless `allow_gaps`, every `K` of `1..=N` present and every shard complete.
/// Returns the records in the files' order.
pub fn check_merge(files: &[PathBuf], allow_gaps: bool) -> CliResult<Vec<Study>> {
    let mut studies = Vec::with_capacity(files.len());
    for f in files {
        let s = read(f)?.ok_or_else(|| {
            CliError::input(format!(
                "{}: no study record beside it ({}): elbow sweep writes one with each shard; copy it along with the CSV",
                f.display(),
                path_for(f).display()
            ))
        })?;
        if let Some((g, first)) = files.iter().zip(&studies).next() {
            let first: &Study = first;
            if s.study != first.study || s.shard[1] != first.shard[1] || s.points != first.points {
                return Err(CliError::input(format!(
                    "{} is shard {}/{} of study {}, {} is shard {}/{} of study {}: these shards are from different studies",
                    f.display(), s.shard[0], s.shard[1], s.study,
                    g.display(), first.shard[0], first.shard[1], first.study
                )));
            }
        }
        if let Some(i) = studies.iter().position(|o: &Study| o.shard == s.shard) {
            return Err(CliError::input(format!(
                "{} and {} are both shard {}/{}; was a shard given twice?",
                files[i].display(),
                f.display(),
                s.shard[0],
                s.shard[1]
            )));
        }
        studies.push(s);
    }
    if !allow_gaps {
        check_complete(files, &studies)?;
    }
    Ok(studies)
}

/// Every shard `1..=N` present and finished.
fn check_complete(files: &[PathBuf], studies: &[Study]) -> CliResult<()> {
    if let Some((f, s)) = files.iter().zip(studies).find(|(_, s)| !s.complete) {
        return Err(CliError::input(format!(
            "{} (shard {}/{}) is unfinished: finish it with elbow sweep --resume, or accept gaps with --allow-gaps",
            f.display(),
            s.shard[0],
            s.shard[1]
        )));
    }
    let n = studies.first().map_or(0, |s| s.shard[1]);
    if let Some(k) = (1..=n).find(|k| !studies.iter().any(|s| s.shard[0] == *k)) {
        return Err(CliError::input(format!(
            "shard {k}/{n} is missing: add its file, or accept gaps with --allow-gaps"
        )));
    }
    Ok(())
}
