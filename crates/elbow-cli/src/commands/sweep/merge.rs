//! Stage 3 of a sweep: merging shard files.

use crate::error::{CliError, CliResult};
use elbow_scenario::source::read_text;
use std::path::{Path, PathBuf};

/// One row of a shard file: its index and its line.
type Row = (u64, String);

/// Combine shard outputs: same header, rows sorted by index, no duplicates.
pub fn merge(files: &[PathBuf], out: &Path, allow_gaps: bool, json: bool) -> CliResult<()> {
    if files.is_empty() {
        return Err(CliError::input(
            "elbow sweep merge needs the shard files: elbow sweep merge a.csv b.csv --out all.csv",
        ));
    }
    let (header, mut rows) = read_shards(files)?;
    let gaps = check_rows(&mut rows, allow_gaps)?;
    let mut text = header.unwrap_or_default();
    text.push('\n');
    for (_, r) in &rows {
        text.push_str(r);
        text.push('\n');
    }
    let _lock = elbow_scenario::output::Lock::for_file(out)?;
    elbow_scenario::output::write_file(out, text.as_bytes())?;
    print_merged(files, out, rows.len(), gaps, json);
    Ok(())
}

/// The shard files' common header and all their rows, `(index, line)`, each row checked
/// for its width and its index.
fn read_shards(files: &[PathBuf]) -> CliResult<(Option<String>, Vec<Row>)> {
    let mut header: Option<String> = None;
    let mut rows: Vec<(u64, String)> = Vec::new();
    for f in files {
        let text = read_text(f)?;
        let mut lines = text.lines();
        let Some(h) = lines
            .next()
            .filter(|h| h.starts_with("index,"))
            .map(str::to_string)
        else {
            return Err(CliError::input(format!(
                "{}: not a sweep CSV (its first line must be the header index,...)",
                f.display()
            )));
        };
        match &header {
            None => header = Some(h),
            Some(first) if *first != h => {
                return Err(CliError::input(format!(
                    "{}: its header differs from {}'s; these shards are from different sweeps",
                    f.display(),
                    files[0].display()
                )))
            }
            _ => {}
        }
        let width = super::run::split_cells(header.as_deref().unwrap_or_default()).len();
        for (n, line) in lines.enumerate().filter(|(_, l)| !l.is_empty()) {
            let cells = super::run::split_cells(line).len();
            if cells != width {
                return Err(CliError::input(format!(
                    "{}:{}:1: a row of {cells} cells under a header of {width}: the file is cut or damaged; run its shard again with --resume",
                    f.display(),
                    n + 2
                )));
            }
            let idx = line
                .split(',')
                .next()
                .and_then(|s| s.parse::<u64>().ok())
                .ok_or_else(|| {
                    CliError::input(format!(
                        "{}:{}:1: a row must start with its index",
                        f.display(),
                        n + 2
                    ))
                })?;
            rows.push((idx, line.to_string()));
        }
    }
    Ok((header, rows))
}

/// Sort the rows by index; refuse a point given twice, no rows at all, and (unless
/// allowed) gaps. Returns the number of gaps.
fn check_rows(rows: &mut [Row], allow_gaps: bool) -> CliResult<usize> {
    rows.sort_by_key(|r| r.0);
    if let Some(w) = rows.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(CliError::input(format!(
            "point {} appears twice; was a shard given twice?",
            w[0].0
        )));
    }
    let gaps = rows.windows(2).filter(|w| w[1].0 != w[0].0 + 1).count()
        + rows.first().map_or(0, |r| usize::from(r.0 != 0));
    if rows.is_empty() {
        return Err(CliError::input(
            "the shard files hold no rows; run the sweep first",
        ));
    }
    if gaps > 0 && !allow_gaps {
        let first = rows
            .windows(2)
            .find(|w| w[1].0 != w[0].0 + 1)
            .map_or(0, |w| w[0].0 + 1);
        return Err(CliError::input(format!(
            "{gaps} gaps in the indices (the first missing point is {first}): a shard is missing or unfinished; add it, finish it with --resume, or accept gaps with --allow-gaps"
        )));
    }
    Ok(gaps)
}

/// The command's summary line (or JSON object).
fn print_merged(files: &[PathBuf], out: &Path, rows: usize, gaps: usize, json: bool) {
    if json {
        println!(
            "{}",
            serde_json::json!({
                "rows": rows,
                "files": files.len(),
                "gaps": gaps,
                "out": out.display().to_string(),
            })
        );
    } else if gaps > 0 {
        println!(
            "merged {} rows into {} ({gaps} gaps in the indices: some shards are missing)",
            rows,
            out.display()
        );
    } else {
        println!("merged {} rows into {}", rows, out.display());
    }
}
