//! Stage 3 of a sweep: merging shard files.
//!
//! Streamed, so memory stays flat whatever the shards' size: each shard is read twice, line
//! by line, first to check every row, then to merge the shards in index order into the
//! output (a sweep writes a shard's rows in index order; a shard whose rows are not in
//! order was edited, and is refused). The output appears only when every check passed.

use super::study::Study;
use crate::error::{CliError, CliResult};
use elbow_scenario::output::OutFile;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fs::File;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// The statuses a sweep writes.
const STATUSES: [&str; 4] = ["completed", "diverged", "controller_failed", "invalid"];

/// A sweep row is a few hundred bytes; a longer line is not one (and is not held).
const MAX_LINE: u64 = 1 << 20;

/// Combine shard outputs: same header, rows sorted by index, no duplicates.
pub fn merge(files: &[PathBuf], out: &Path, allow_gaps: bool, json: bool) -> CliResult<()> {
    if files.is_empty() {
        return Err(CliError::input(
            "elbow sweep merge needs the shard files: elbow sweep merge a.csv b.csv --out all.csv",
        ));
    }
    // Held from the start: a merge into a file being written is refused before any work.
    let _lock = elbow_scenario::output::Lock::for_file(out)?;
    // The records as far as they can be read; check_merge below says what is wrong with
    // the others, after the checks of the rows themselves.
    let records: Vec<Option<Study>> = files
        .iter()
        .map(|f| super::study::read(f).ok().flatten())
        .collect();
    let mut header: Option<String> = None;
    let mut shards = Vec::with_capacity(files.len());
    for file_no in 0..files.len() {
        shards.push(check_shard(files, file_no, &mut header, &records)?);
    }
    let header = header.unwrap_or_default();
    let mut merged = OutFile::create(out)?;
    // Standard output or a device shows what is written at once: there the rows are
    // checked in a pass of their own first.
    let direct = !merged.is_atomic();
    merged.write(header.as_bytes());
    merged.write(b"\n");
    let tally = merge_all(files, (!direct).then_some(&mut merged))?;
    let gaps = check_rows(&tally, allow_gaps)?;
    // Then what the indices cannot show: other studies, a missing last shard, a cut one.
    let studies = super::study::check_merge(files, allow_gaps)?;
    check_shard_rows(files, &studies, &records, &shards)?;
    if direct {
        merge_all(files, Some(&mut merged))?;
    }
    merged.commit()?;
    print_merged(files, out, tally.rows as usize, gaps, json);
    Ok(())
}

/// A shard file read line by line, each line at most [`MAX_LINE`] bytes.
struct Lines {
    path: PathBuf,
    reader: BufReader<File>,
    /// The last line read, without its line end.
    line: String,
    /// Its number (1-based).
    number: usize,
}

impl Lines {
    fn open(path: &Path) -> CliResult<Lines> {
        let file = File::open(path).map_err(|e| cannot_read(path, &e))?;
        Ok(Lines {
            path: path.to_path_buf(),
            reader: BufReader::with_capacity(1 << 16, file),
            line: String::new(),
            number: 0,
        })
    }

    /// The next line (as `str::lines` gives it: without `\n` or `\r\n`), `None` at the end.
    fn next_line(&mut self) -> CliResult<Option<&str>> {
        self.line.clear();
        let n = (&mut self.reader)
            .take(MAX_LINE + 1)
            .read_line(&mut self.line)
            .map_err(|e| cannot_read(&self.path, &e))?;
        if n == 0 {
            return Ok(None);
        }
        self.number += 1;
        if !self.line.ends_with('\n') && n as u64 > MAX_LINE {
            return Err(CliError::input(format!(
                "{}:{}:1: a line longer than {} bytes: not a sweep CSV",
                self.path.display(),
                self.number,
                MAX_LINE
            )));
        }
        let end = self.line.trim_end_matches('\n').len();
        let end = self.line[..end].strip_suffix('\r').map_or(end, str::len);
        self.line.truncate(end);
        Ok(Some(&self.line))
    }
}

fn cannot_read(f: &Path, e: &std::io::Error) -> CliError {
    CliError::input(format!("cannot read {}: {e}", f.display()))
}

/// Refuse a file whose last line has no line end (a cut write), naming that line.
fn check_not_cut(f: &Path) -> CliResult<()> {
    let mut file = File::open(f).map_err(|e| cannot_read(f, &e))?;
    let len = file.metadata().map_err(|e| cannot_read(f, &e))?.len();
    if len == 0 {
        return Ok(());
    }
    let mut last = [0u8];
    file.seek(SeekFrom::Start(len - 1))
        .and_then(|_| file.read_exact(&mut last))
        .map_err(|e| cannot_read(f, &e))?;
    if last[0] == b'\n' {
        return Ok(());
    }
    let mut lines = Lines::open(f)?;
    while lines.next_line()?.is_some() {}
    Err(CliError::input(format!(
        "{}:{}:1: the last line is cut (no newline at its end): run its shard again with --resume",
        f.display(),
        lines.number
    )))
}

/// The first pass over shard `file_no`: not cut, the common header, every row as wide as
/// the header, starting with its index (in increasing order), with a status a sweep writes
/// and numbers where numbers go.
fn check_shard(
    files: &[PathBuf],
    file_no: usize,
    header: &mut Option<String>,
    records: &[Option<Study>],
) -> CliResult<ShardRows> {
    let f = &files[file_no];
    let mut shard = ShardRows::default();
    // Any size: a shard of a real study is easily more than an input file's 8 MiB.
    elbow_scenario::output::note_input(f);
    check_not_cut(f)?;
    let mut lines = Lines::open(f)?;
    let Some(h) = lines.next_line()?.filter(|h| h.starts_with("index,")) else {
        return Err(CliError::input(format!(
            "{}: not a sweep CSV (its first line must be the header index,...)",
            f.display()
        )));
    };
    match header {
        None => *header = Some(h.to_string()),
        Some(first) if first != h => {
            return Err(CliError::input(format!(
                "{}: its header differs from {}'s; these shards are from different sweeps",
                f.display(),
                files[0].display()
            )))
        }
        _ => {}
    }
    let header = header.as_deref().unwrap_or_default();
    let width = super::run::split_cells(header).len();
    let mut previous: Option<u64> = None;
    while lines.next_line()?.is_some() {
        let (line, at) = (lines.line.as_str(), lines.number);
        if line.is_empty() {
            continue;
        }
        let idx = row_index(f, at, width, line)?;
        check_cells(f, at, header, line)?;
        // An index twice is found by the merge (it names the point).
        if let Some(p) = previous.filter(|p| idx < *p) {
            return Err(CliError::input(format!(
                "{}:{at}:1: point {idx} comes after point {p}; a sweep writes its rows in index order, so the file was edited or mixed: run its shard again",
                f.display()
            )));
        }
        previous = Some(idx);
        shard.count += 1;
        if let Some(r) = &records[file_no] {
            let [k, n] = r.shard;
            if idx % n != k - 1 || idx >= r.points {
                shard.stray.get_or_insert(idx);
            }
        }
    }
    Ok(shard)
}

/// A shard's rows as its record sees them: how many, and the first point that is not one
/// of its shard's.
#[derive(Default)]
struct ShardRows {
    count: u64,
    stray: Option<u64>,
}

/// A row's index, once the row has as many cells as the header.
fn row_index(f: &Path, at: usize, width: usize, line: &str) -> CliResult<u64> {
    let cells = super::run::split_cells(line).len();
    if cells != width {
        return Err(CliError::input(format!(
            "{}:{at}:1: a row of {cells} cells under a header of {width}: the file is cut or damaged; run its shard again with --resume",
            f.display(),
        )));
    }
    leading_index(line).ok_or_else(|| {
        CliError::input(format!(
            "{}:{at}:1: a row must start with its index",
            f.display(),
        ))
    })
}

fn leading_index(line: &str) -> Option<u64> {
    line.split(',').next().and_then(|s| s.parse::<u64>().ok())
}

/// What the merge saw, in index order.
#[derive(Default)]
struct Tally {
    rows: u64,
    /// The first point found twice.
    twice: Option<u64>,
    gaps: usize,
    /// The point after the first gap between two rows (0 if none).
    first_missing: u64,
}

/// At most this many files are read at once (a process may open about a thousand); more
/// shards are merged in groups into temporary files first.
const MAX_OPEN: usize = 200;

/// The second pass: every file's rows, merged in index order, into `out` (if any).
fn merge_all(files: &[PathBuf], out: Option<&mut OutFile>) -> CliResult<Tally> {
    if files.len() <= MAX_OPEN {
        return merge_rows(files, out);
    }
    let mut parts = Parts(Vec::new());
    for group in files.chunks(MAX_OPEN) {
        static PARTS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = PARTS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!("elbow-merge-{}-{n}.csv", std::process::id()));
        let mut part = OutFile::create(&path)?;
        parts.0.push(path);
        part.write(b"index\n");
        merge_rows(group, Some(&mut part))?;
        part.commit()?;
    }
    merge_all(&parts.0, out)
}

/// Temporary files of a merge in groups, removed when done.
struct Parts(Vec<PathBuf>);

impl Drop for Parts {
    fn drop(&mut self) {
        for p in &self.0 {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// The files' rows (at most [`MAX_OPEN`] files), merged in index order into `out`.
fn merge_rows(files: &[PathBuf], mut out: Option<&mut OutFile>) -> CliResult<Tally> {
    let mut readers = Vec::with_capacity(files.len());
    let mut next = BinaryHeap::new();
    for (file_no, f) in files.iter().enumerate() {
        let mut lines = Lines::open(f)?;
        lines.next_line()?;
        if let Some(idx) = next_row(&mut lines)? {
            next.push(Reverse((idx, file_no)));
        }
        readers.push(lines);
    }
    let mut t = Tally::default();
    let mut last: Option<u64> = None;
    while let Some(Reverse((idx, file_no))) = next.pop() {
        match last {
            Some(l) if l == idx => {
                t.twice.get_or_insert(idx);
            }
            Some(l) if idx != l + 1 => {
                if t.gaps == 0 {
                    t.first_missing = l + 1;
                }
                t.gaps += 1;
            }
            None if idx != 0 => t.gaps += 1,
            _ => {}
        }
        last = Some(idx);
        t.rows += 1;
        let lines = &mut readers[file_no];
        if let Some(out) = out.as_deref_mut() {
            out.write(lines.line.as_bytes());
            out.write(b"\n");
        }
        if let Some(idx) = next_row(lines)? {
            next.push(Reverse((idx, file_no)));
        }
    }
    Ok(t)
}

/// The next row's index (its line stays in `lines.line`), skipping empty lines.
fn next_row(lines: &mut Lines) -> CliResult<Option<u64>> {
    while lines.next_line()?.is_some() {
        if lines.line.is_empty() {
            continue;
        }
        return match leading_index(&lines.line) {
            Some(idx) => Ok(Some(idx)),
            None => Err(CliError::input(format!(
                "{}:{}:1: the file changed while it was merged; merge again",
                lines.path.display(),
                lines.number
            ))),
        };
    }
    Ok(None)
}

/// Refuse a point given twice, no rows at all, and (unless allowed) gaps. Returns the
/// number of gaps.
fn check_rows(t: &Tally, allow_gaps: bool) -> CliResult<usize> {
    if let Some(idx) = t.twice {
        return Err(CliError::input(format!(
            "point {idx} appears twice; was a shard given twice?"
        )));
    }
    if t.rows == 0 {
        return Err(CliError::input(
            "the shard files hold no rows; run the sweep first",
        ));
    }
    if t.gaps > 0 && !allow_gaps {
        return Err(CliError::input(format!(
            "{} gaps in the indices (the first missing point is {}): a shard is missing or unfinished; add it, finish it with --resume, or accept gaps with --allow-gaps",
            t.gaps, t.first_missing
        )));
    }
    Ok(t.gaps)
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

/// Each file's rows are its shard's (`index = K − 1 + N·j`) and as many as its record says.
fn check_shard_rows(
    files: &[PathBuf],
    studies: &[Study],
    records: &[Option<Study>],
    shards: &[ShardRows],
) -> CliResult<()> {
    for (file_no, f) in files.iter().enumerate() {
        let [k, n] = studies[file_no].shard;
        // The rows were checked against the record read then, which check_merge read the
        // same.
        if records[file_no].as_ref() != Some(&studies[file_no]) {
            return Err(CliError::input(format!(
                "{}: its study record changed while it was merged; merge again",
                f.display()
            )));
        }
        if let Some(idx) = shards[file_no].stray {
            return Err(CliError::input(format!(
                "{}: point {idx} is not one of shard {k}/{n}'s; the file was edited or mixed",
                f.display()
            )));
        }
    }
    for ((f, s), shard) in files.iter().zip(studies).zip(shards) {
        if shard.count != s.rows {
            return Err(CliError::input(format!(
                "{}: {} rows, but its study record says {}; the file was cut or edited: run its shard again with --resume",
                f.display(),
                shard.count,
                s.rows
            )));
        }
    }
    Ok(())
}
