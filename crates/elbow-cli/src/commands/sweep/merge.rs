//! Stage 3 of a sweep: merging shard files.

use crate::error::{CliError, CliResult};
use std::path::{Path, PathBuf};

/// One row of a shard file: its index and its line.
type Row = (u64, String);

/// A row as read: which file (its position in the list), its index and its line.
type ShardRow = (usize, u64, String);

/// The statuses a sweep writes.
const STATUSES: [&str; 4] = ["completed", "diverged", "controller_failed", "invalid"];

/// Combine shard outputs: same header, rows sorted by index, no duplicates.
pub fn merge(files: &[PathBuf], out: &Path, allow_gaps: bool, json: bool) -> CliResult<()> {
    if files.is_empty() {
        return Err(CliError::input(
            "elbow sweep merge needs the shard files: elbow sweep merge a.csv b.csv --out all.csv",
        ));
    }
    // Held from the start: a merge into a file being written is refused before any work.
    let _lock = elbow_scenario::output::Lock::for_file(out)?;
    let (header, shard_rows) = read_shards(files)?;
    let mut rows: Vec<Row> = shard_rows.iter().map(|(_, i, l)| (*i, l.clone())).collect();
    let gaps = check_rows(&mut rows, allow_gaps)?;
    // Then what the indices cannot show: other studies, a missing last shard, a cut one.
    let studies = super::study::check_merge(files, allow_gaps)?;
    check_shard_rows(files, &studies, &shard_rows)?;
    drop(shard_rows);
    let mut text = header.unwrap_or_default();
    text.push('\n');
    for (_, r) in &rows {
        text.push_str(r);
        text.push('\n');
    }
    elbow_scenario::output::write_file(out, text.as_bytes())?;
    print_merged(files, out, rows.len(), gaps, json);
    Ok(())
}

/// The shard files' common header and all their rows, `(index, line)`, each row checked
/// for its width and its index.
fn read_shards(files: &[PathBuf]) -> CliResult<(Option<String>, Vec<ShardRow>)> {
    let mut header: Option<String> = None;
    let mut rows: Vec<ShardRow> = Vec::new();
    for (file_no, f) in files.iter().enumerate() {
        // Any size: a shard of a real study is easily more than an input file's 8 MiB.
        elbow_scenario::output::note_input(f);
        let text = std::fs::read_to_string(f)
            .map_err(|e| CliError::input(format!("cannot read {}: {e}", f.display())))?;
        if !text.is_empty() && !text.ends_with('\n') {
            return Err(CliError::input(format!(
                "{}:{}:1: the last line is cut (no newline at its end): run its shard again with --resume",
                f.display(),
                text.lines().count()
            )));
        }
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
            check_cells(f, n + 2, header.as_deref().unwrap_or_default(), line)?;
            rows.push((file_no, idx, line.to_string()));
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

/// A row's status is one a sweep writes, and its numbers are finite (or empty).
fn check_cells(f: &Path, line_no: usize, header: &str, line: &str) -> CliResult<()> {
    let names = super::run::split_cells(header);
    let cells = super::run::split_cells(line);
    let bad = |what: String| {
        CliError::input(format!(
            "{}:{line_no}:1: {what}: the file is damaged or not elbow's; run its shard again",
            f.display()
        ))
    };
    let Some(status) = names.iter().position(|c| *c == "status") else {
        return Err(bad("the header has no status column".into()));
    };
    if !STATUSES.contains(&cells[status]) {
        return Err(bad(format!(
            "status {:?} is none of {STATUSES:?}",
            cells[status]
        )));
    }
    // After status and reason, every cell is a number or empty.
    for (name, cell) in names.iter().zip(&cells).skip(status + 2) {
        if !cell.is_empty() && !cell.parse::<f64>().is_ok_and(f64::is_finite) {
            return Err(bad(format!("{name} = {cell:?} is not a finite number")));
        }
    }
    Ok(())
}

/// Each file's rows are its shard's (`index = K − 1 + N·j`) and as many as its record says
/// (one pass over the rows, whatever the number of shards).
fn check_shard_rows(
    files: &[PathBuf],
    studies: &[super::study::Study],
    rows: &[ShardRow],
) -> CliResult<()> {
    let mut counts = vec![0u64; files.len()];
    for &(file_no, idx, _) in rows {
        let [k, n] = studies[file_no].shard;
        if idx % n != k - 1 || idx >= studies[file_no].points {
            return Err(CliError::input(format!(
                "{}: point {idx} is not one of shard {k}/{n}'s; the file was edited or mixed",
                files[file_no].display()
            )));
        }
        counts[file_no] += 1;
    }
    for ((f, s), count) in files.iter().zip(studies).zip(counts) {
        if count != s.rows {
            return Err(CliError::input(format!(
                "{}: {count} rows, but its study record says {}; the file was cut or edited: run its shard again with --resume",
                f.display(),
                s.rows
            )));
        }
    }
    Ok(())
}
