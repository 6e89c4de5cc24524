//! Stage 2 of a sweep: run this shard's points on worker threads, streaming their rows to
//! the output in index order.
//!
//! Workers take points in order; a finished row waits in a reorder buffer until the rows
//! before it are written, and no worker runs more than [`WINDOW`] points ahead of the
//! output, so memory stays flat in the number of points. SIGINT/SIGTERM stop the workers;
//! every finished row is kept (written, then the file committed), and the command exits
//! with 130; `--resume` then runs only the missing points.

use crate::error::{CliError, CliResult, ErrorKind};
use elbow_scenario::output::{Lock, OutFile};
use elbow_scenario::report::SWEEP_COLUMNS;
use elbow_scenario::sweep::{cell, Plan};
use std::collections::BTreeMap;
use std::io::{BufRead, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

/// Points a worker may run ahead of the output, per thread.
pub const WINDOW: u64 = 64;

/// How to run.
pub struct Settings {
    pub out: PathBuf,
    /// `(K − 1, N)`.
    pub shard: (u64, u64),
    pub threads: usize,
    pub resume: bool,
    pub max_output_gb: f64,
    pub quiet: bool,
    pub json: bool,
}

/// The reorder buffer and the file, behind one lock.
struct Writer {
    out: OutFile,
    /// When the rows were last pushed to the file: at most [`FLUSH_EVERY`] of them are
    /// lost to a `kill -9` (`--resume` reads the rest from the temporary).
    flushed: std::time::Instant,
    pending: BTreeMap<u64, String>,
    /// Position (in this shard's list of points) of the next row to write.
    next: u64,
    written: u64,
    failed: u64,
}

impl Writer {
    fn drain(&mut self) {
        while let Some(row) = self.pending.remove(&self.next) {
            self.out.write(row.as_bytes());
            self.next += 1;
            self.written += 1;
        }
        if self.flushed.elapsed() >= FLUSH_EVERY {
            self.out.flush();
            self.flushed = std::time::Instant::now();
        }
    }
}

/// How often finished rows are pushed to the file.
const FLUSH_EVERY: std::time::Duration = std::time::Duration::from_secs(1);

/// The rows already in an earlier output with the same header (for `--resume`), by index.
/// The rows an earlier output holds (for `--resume`): where each is in that file, sorted
/// by index, so that memory holds 20 bytes per row, not the row. The file stays open (an
/// atomic write replaces it only at the end), and a row is read back when its turn comes.
#[derive(Default)]
struct Earlier {
    file: Option<std::fs::File>,
    /// `(index, byte offset, length)`.
    rows: Vec<(u64, u64, u32)>,
}

impl Earlier {
    /// Row `index` as it was written, without its newline.
    fn get(&self, index: u64) -> Option<String> {
        use std::os::unix::fs::FileExt;
        let i = self.rows.binary_search_by_key(&index, |r| r.0).ok()?;
        let (_, offset, len) = self.rows[i];
        let mut buf = vec![0; len as usize];
        self.file.as_ref()?.read_exact_at(&mut buf, offset).ok()?;
        String::from_utf8(buf).ok()
    }
}

/// The rows `--resume` keeps: from the output, or from a temporary a killed run (`kill -9`)
/// left beside it when that holds more. Every such temporary is removed (the lock is held,
/// so no live run owns one; the chosen one stays readable through its open handle).
fn carried_rows(plan: &Plan, s: &Settings, header: &str) -> CliResult<Earlier> {
    let stale = elbow_scenario::output::stale_temporaries(&s.out);
    let mut best = Earlier::default();
    if s.resume {
        best = earlier_rows(&s.out, header, plan)?;
        for t in &stale {
            // A temporary of another study or a cut header is no candidate.
            if let Ok(e) = earlier_rows(t, header, plan) {
                if e.rows.len() > best.rows.len() {
                    best = e;
                }
            }
        }
    }
    for t in &stale {
        let _ = std::fs::remove_file(t);
    }
    Ok(best)
}

/// Rows that are not whole (a cut line, a cell too many or too few, a status or number
/// that elbow does not write), that belong to no point of this sweep, or whose values are
/// not that point's, are left out: their points run again.
fn earlier_rows(path: &Path, header: &str, plan: &Plan) -> CliResult<Earlier> {
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Earlier::default()),
        Err(e) => {
            return Err(CliError::io(format!(
                "--resume: cannot read {}: {e}",
                path.display()
            )))
        }
    };
    let bad = |what: String| CliError::input(format!("--resume: {}: {what}", path.display()));
    let mut reader = std::io::BufReader::new(file.try_clone().map_err(|e| bad(e.to_string()))?);
    let mut line = String::new();
    let mut offset: u64 = 0;
    let mut next = |line: &mut String, offset: &mut u64| -> CliResult<Option<u64>> {
        line.clear();
        let start = *offset;
        let n = reader.read_line(line).map_err(|e| bad(format!("{e}")))?;
        *offset += n as u64;
        Ok((n > 0).then_some(start))
    };
    match next(&mut line, &mut offset)? {
        None => return Ok(Earlier::default()),
        Some(_) if line.trim_end_matches(['\n', '\r']) == header => {}
        Some(_) => {
            return Err(bad(
                "its header is not this sweep's; resume into the file the same spec wrote".into(),
            ))
        }
    }
    let width = split_cells(header).len();
    let mut rows = Vec::new();
    let mut n = 1;
    while let Some(start) = next(&mut line, &mut offset)? {
        n += 1;
        // A line without its newline was cut: its point runs again.
        let Some(text) = line.strip_suffix('\n') else {
            continue;
        };
        if text.is_empty() {
            continue;
        }
        let idx = text
            .split(',')
            .next()
            .and_then(|s| s.parse::<u64>().ok())
            .ok_or_else(|| bad(format!("line {n}: a row must start with its index")))?;
        let cells = split_cells(text);
        let values: Vec<String> = if idx < plan.total {
            plan.values(idx).iter().map(cell).collect()
        } else {
            Vec::new()
        };
        let k = plan.keys.len();
        // index, values, status, reason, then numbers (or empty cells).
        let whole = idx < plan.total
            && cells.len() == width
            && cells[1..=k] == values[..]
            && ["completed", "diverged", "controller_failed", "invalid"].contains(&cells[k + 1])
            && cells[k + 3..]
                .iter()
                .all(|c| c.is_empty() || c.parse::<f64>().is_ok_and(f64::is_finite));
        if whole {
            let len =
                u32::try_from(text.len()).map_err(|_| bad(format!("line {n} is too long")))?;
            rows.push((idx, start, len));
        }
    }
    // The first row of an index wins (a stable sort keeps the file's order).
    rows.sort_by_key(|r| r.0);
    rows.dedup_by_key(|r| r.0);
    Ok(Earlier {
        file: Some(file),
        rows,
    })
}

/// The cells of a CSV line; a quoted cell (with `""` for a quote) may hold commas.
pub(super) fn split_cells(line: &str) -> Vec<&str> {
    let mut cells = Vec::new();
    let (mut start, mut quoted) = (0, false);
    for (i, c) in line.char_indices() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => {
                cells.push(&line[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    cells.push(&line[start..]);
    cells
}

pub fn run(plan: &Plan, s: &Settings) -> CliResult<()> {
    let (k, n) = s.shard;
    // This shard's points: index = k + n·position.
    let count = plan.total.saturating_sub(k).div_ceil(n);
    check_size(plan, s, count)?;
    check_picture_path(&s.out)?;
    // One writer per output file.
    let _lock = Lock::for_file(&s.out)?;
    let fingerprint = plan.fingerprint();
    if s.resume {
        super::study::check_resume(&s.out, &fingerprint)?;
    }
    let header = plan.header();
    let carried = carried_rows(plan, s, &header)?;
    let (out, outside) = open_output(s, &header, &carried, count)?;
    let work = Work {
        plan,
        carried: &carried,
        shard: s.shard,
        count,
        window: WINDOW * s.threads as u64,
        show: !s.quiet && std::io::stderr().is_terminal(),
        stop: crate::signals::stop_flag(),
        writer: Mutex::new(Writer {
            out,
            flushed: std::time::Instant::now(),
            pending: BTreeMap::new(),
            next: 0,
            written: 0,
            failed: 0,
        }),
        room: Condvar::new(),
        next_position: AtomicU64::new(0),
        finished: AtomicU64::new(0),
        reused: AtomicU64::new(0),
    };
    let started = std::time::Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..s.threads {
            scope.spawn(|| work.worker());
        }
    });
    if work.show {
        let _ = writeln!(std::io::stderr());
    }
    // The CSV and its study record are one: a second signal waits for both.
    let busy = elbow_scenario::output::Busy::enter();
    let tally = work.finish()?;
    let seconds = started.elapsed().as_secs_f64();
    let record = super::study::Study {
        study: fingerprint,
        shard: [k + 1, n],
        points: plan.total,
        rows: tally.written + outside,
        complete: !tally.interrupted,
    };
    super::study::write(&s.out, &record)?;
    drop(busy);
    let picture = if tally.interrupted {
        None
    } else {
        crate::signals::test_signal_at("pictures");
        picture(plan, &s.out)?
    };
    print_tally(plan, s, &tally, outside, seconds, picture.as_deref());
    // A signal while the picture was drawn still ends the run 130, as one a row earlier
    // would (every row is kept; the picture is whole or absent).
    let stopped = crate::signals::stop_flag().load(Ordering::Relaxed);
    if !tally.interrupted && stopped {
        return Err(CliError::new(
            ErrorKind::Interrupted,
            format!(
                "interrupted while drawing the picture; every row is in {}",
                s.out.display()
            ),
        ));
    }
    if tally.interrupted {
        return Err(CliError::new(
            ErrorKind::Interrupted,
            format!(
                "interrupted; kept the finished rows in {}: run again with --resume to finish",
                s.out.display()
            ),
        ));
    }
    Ok(())
}

/// Refuse a shard whose CSV would be larger than `--max-output-gb`, before anything runs.
fn check_size(plan: &Plan, s: &Settings, count: u64) -> CliResult<()> {
    let row_bytes = 24.0 * (1 + plan.keys.len() + SWEEP_COLUMNS.len()) as f64 + 200.0;
    let gb = count as f64 * row_bytes / 1e9;
    if gb > s.max_output_gb {
        return Err(CliError::input(format!(
            "{}: {count} rows would make a CSV of up to {gb:.1} GB (more than {} GB); split it with --shard or allow it with --max-output-gb",
            plan.name, s.max_output_gb
        )));
    }
    Ok(())
}

/// Whether point `idx` is this shard's (`k + n·position`, `position < count`).
fn in_shard((k, n): (u64, u64), count: u64, idx: u64) -> bool {
    idx >= k && (idx - k).is_multiple_of(n) && (idx - k) / n < count
}

/// Start the output: the header, then the earlier rows of points outside this shard, which
/// stay, first (this shard's rows are written in their place in the index order, as the
/// workers reach them). Returns the file and how many rows it carried over.
fn open_output(
    s: &Settings,
    header: &str,
    carried: &Earlier,
    count: u64,
) -> CliResult<(OutFile, u64)> {
    let mut out = OutFile::create(&s.out)?;
    out.write(header.as_bytes());
    out.write(b"\n");
    let mut outside = 0u64;
    for &(idx, _, _) in &carried.rows {
        if !in_shard(s.shard, count, idx) {
            if let Some(r) = carried.get(idx) {
                out.write(r.as_bytes());
                out.write(b"\n");
                outside += 1;
            }
        }
    }
    Ok((out, outside))
}

/// What the workers share: the plan, the rows carried over, the output behind its lock,
/// and the counters.
struct Work<'a> {
    plan: &'a Plan,
    carried: &'a Earlier,
    shard: (u64, u64),
    count: u64,
    /// Points a worker may run ahead of the output, all threads together.
    window: u64,
    show: bool,
    stop: &'static std::sync::atomic::AtomicBool,
    writer: Mutex<Writer>,
    room: Condvar,
    next_position: AtomicU64,
    finished: AtomicU64,
    reused: AtomicU64,
}

/// How the shard went.
struct Tally {
    written: u64,
    ran: u64,
    failed: u64,
    interrupted: bool,
}

impl Work<'_> {
    /// One worker: take the next point, wait until it is within the window of the output,
    /// run it (or reuse its earlier row), hand its row to the writer; until the points run
    /// out, the output fails or a signal stops the sweep.
    fn worker(&self) {
        let (k, n) = self.shard;
        while !self.stop.load(Ordering::Relaxed) {
            let pos = self.next_position.fetch_add(1, Ordering::Relaxed);
            if pos >= self.count {
                break;
            }
            if !self.wait_for_room(pos) {
                return;
            }
            let index = k + n * pos;
            let row = match self.carried.get(index) {
                Some(r) => {
                    self.reused.fetch_add(1, Ordering::Relaxed);
                    Some(format!("{r}\n"))
                }
                // One point's row: `index, values..., status, reason, metrics...`; the
                // same number of cells whatever happened (`None`: interrupted).
                None => self.plan.run_row(index, Some(self.stop)).map(|r| r + "\n"),
            };
            let Some(row) = row else { break };
            if !self.hand_over(pos, row) {
                break;
            }
        }
    }

    /// Wait until position `pos` is within the window of the output (`false`: the lock is
    /// poisoned).
    fn wait_for_room(&self, pos: u64) -> bool {
        let Ok(mut w) = self.writer.lock() else {
            return false;
        };
        while pos >= w.next + self.window && !self.stop.load(Ordering::Relaxed) {
            w = match self.room.wait_timeout(w, Duration::from_millis(50)) {
                Ok((w, _)) => w,
                Err(_) => return false,
            };
        }
        true
    }

    /// Give the writer the row of position `pos`, and show the progress (`false`: the lock
    /// is poisoned).
    fn hand_over(&self, pos: u64, row: String) -> bool {
        let Ok(mut w) = self.writer.lock() else {
            return false;
        };
        if row.split(',').nth(1 + self.plan.keys.len()) == Some("invalid") {
            w.failed += 1;
        }
        w.pending.insert(pos, row);
        w.drain();
        if w.out.failed() {
            self.stop.store(true, Ordering::Relaxed);
        }
        drop(w);
        self.room.notify_all();
        let f = self.finished.fetch_add(1, Ordering::Relaxed) + 1;
        if self.show && (f.is_multiple_of(64) || f == self.count) {
            let mut e = std::io::stderr().lock();
            let _ = write!(e, "\r{f}/{} runs", self.count);
        }
        true
    }

    /// Write what is left and commit the file. Interrupted: keep every finished row, also
    /// those after a point still running.
    fn finish(self) -> CliResult<Tally> {
        let mut w = self
            .writer
            .into_inner()
            .map_err(|_| CliError::io("a sweep worker failed; nothing was written"))?;
        let rest = std::mem::take(&mut w.pending);
        for row in rest.into_values() {
            w.out.write(row.as_bytes());
            w.written += 1;
        }
        let interrupted =
            w.next < self.count && self.stop.load(Ordering::Relaxed) && !w.out.failed();
        let (written, failed) = (w.written, w.failed);
        w.out.commit()?;
        Ok(Tally {
            written,
            ran: written.saturating_sub(self.reused.into_inner()),
            failed,
            interrupted,
        })
    }
}

/// The command's summary line (or JSON object).
fn print_tally(
    plan: &Plan,
    s: &Settings,
    t: &Tally,
    outside: u64,
    seconds: f64,
    picture: Option<&Path>,
) {
    let (k, n) = s.shard;
    let count = plan.total.saturating_sub(k).div_ceil(n);
    if s.json {
        let mut v = serde_json::json!({
            "rows": t.written + outside,
            "ran": t.ran,
            "failed": t.failed,
            "points": plan.total,
            "shard": [k + 1, n],
            "out": s.out.display().to_string(),
            "interrupted": t.interrupted,
            "run_time_s": seconds,
        });
        if let (Some(p), Some(o)) = (picture, v.as_object_mut()) {
            o.insert("picture".into(), serde_json::json!(p.display().to_string()));
        }
        println!("{v}");
    } else {
        println!(
            "{} runs ({} invalid) of {count} in shard {}/{n} of {} points in {seconds:.2} s -> {}",
            t.ran,
            t.failed,
            k + 1,
            plan.total,
            s.out.display()
        );
        if let Some(p) = picture {
            println!("  picture: {}", p.display());
        }
    }
}

/// The most rows drawn; a larger sweep gets no picture (its CSV is the result, and a
/// picture of more cells than pixels says nothing more). Checked while streaming the file,
/// so a large sweep costs no memory here.
const MAX_PICTURE_ROWS: usize = 20_000;

/// Draw the sweep's CSV next to it (`study.csv` → `study.png`): the first metric every
/// completed row has, of settling time, final tip error, largest joint error and energy
/// balance error, against the first one or two varied keys. None for an output that is not a
/// regular file, non-numeric values, or more than [`MAX_PICTURE_ROWS`] rows.
fn picture(plan: &Plan, out: &Path) -> CliResult<Option<PathBuf>> {
    use elbow_draw::sweep::{draw_sweep, SweepPoint};
    use std::io::BufRead;
    const METRICS: [(&str, &str); 4] = [
        ("settling_time", "settling time (s)"),
        ("tip_error_final", "final tip error (m)"),
        ("joint_error_max", "largest joint error (rad)"),
        ("energy_balance_error", "energy balance error (J)"),
    ];
    if plan.keys.is_empty() || !std::fs::metadata(out).is_ok_and(|m| m.is_file()) {
        return Ok(None);
    }
    let Ok(file) = std::fs::File::open(out) else {
        return Ok(None);
    };
    let mut lines = std::io::BufReader::new(file).lines();
    let Some(Ok(header)) = lines.next() else {
        return Ok(None);
    };
    let cols: Vec<&str> = header.split(',').collect();
    let at = |name: &str| cols.iter().position(|c| *c == name);
    let (Some(status), metric_cols) = (at("status"), METRICS.map(|(m, _)| at(m))) else {
        return Ok(None);
    };
    let two = plan.keys.len() >= 2;
    // Per completed row: the first two varied values and every candidate metric (NaN where
    // a row has none).
    let mut rows: Vec<(f64, Option<f64>, [f64; 4])> = Vec::new();
    for line in lines {
        let Ok(line) = line else { return Ok(None) };
        let r: Vec<&str> = line.split(',').collect();
        if r.len() != cols.len() || r[status] != "completed" {
            continue;
        }
        if rows.len() == MAX_PICTURE_ROWS {
            return Ok(None);
        }
        let num = |i: usize| r[i].parse::<f64>().ok();
        let (Some(x), y) = (num(1), if two { num(2) } else { None }) else {
            return Ok(None);
        };
        if two && y.is_none() {
            return Ok(None);
        }
        let m = metric_cols.map(|c| c.and_then(num).unwrap_or(f64::NAN));
        rows.push((x, y, m));
    }
    let Some(k) =
        (0..METRICS.len()).find(|&k| !rows.is_empty() && rows.iter().all(|r| r.2[k].is_finite()))
    else {
        return Ok(None);
    };
    let points: Vec<SweepPoint> = rows
        .iter()
        .map(|&(x, y, m)| SweepPoint { x, y, value: m[k] })
        .collect();
    let bytes = elbow_draw::render(elbow_draw::Format::Png, 900, 600, &|c| {
        draw_sweep(c, &plan.keys, METRICS[k].1, &points);
    })
    .map_err(|e| CliError::io(format!("cannot draw the sweep: {e}")))?;
    let path = out.with_extension("png");
    if std::fs::symlink_metadata(&path).is_ok() && !is_sweep_picture(&path) {
        // Never replace a file elbow did not make: the rows are the result, the picture
        // can wait for a name that is free.
        eprintln!(
            "elbow: the sweep's picture is not drawn: {} exists and is not an elbow sweep picture; remove it or choose another --out",
            path.display()
        );
        return Ok(None);
    }
    elbow_scenario::output::write_file(&path, &with_signature(&bytes))?;
    Ok(Some(path))
}

/// `--out` names the CSV, and the picture goes beside it as `NAME.png`: a CSV named
/// `*.png` would be replaced by its own picture.
fn check_picture_path(out: &Path) -> CliResult<()> {
    let picture = out.with_extension("png");
    if picture == out {
        return Err(CliError::input(format!(
            "--out {}: that is where the sweep's picture goes (beside the CSV, as NAME.png); give the CSV another name, such as {}",
            out.display(),
            out.with_extension("csv").display()
        )));
    }
    Ok(())
}

/// The PNG text chunk that marks a sweep picture as elbow's (`Software`, PNG §11.3.4.2).
const SIGNATURE: &[u8] = b"Software\0elbow sweep";

/// `png` with a `tEXt` chunk [`SIGNATURE`] after its header chunk (the first 33 bytes: the
/// 8-byte signature and the 25-byte `IHDR`).
fn with_signature(png: &[u8]) -> Vec<u8> {
    const AFTER_IHDR: usize = 33;
    if png.len() < AFTER_IHDR {
        return png.to_vec();
    }
    let mut chunk = Vec::with_capacity(12 + SIGNATURE.len());
    chunk.extend_from_slice(&(SIGNATURE.len() as u32).to_be_bytes());
    chunk.extend_from_slice(b"tEXt");
    chunk.extend_from_slice(SIGNATURE);
    let mut crc = flate2::Crc::new();
    crc.update(&chunk[4..]);
    chunk.extend_from_slice(&crc.sum().to_be_bytes());
    [&png[..AFTER_IHDR], &chunk[..], &png[AFTER_IHDR..]].concat()
}

/// Whether `path` is a picture an elbow sweep drew (it carries [`SIGNATURE`] where
/// [`with_signature`] puts it).
fn is_sweep_picture(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 33 + 8 + SIGNATURE.len()];
    let Ok(mut f) = std::fs::File::open(path) else {
        return false;
    };
    f.read_exact(&mut head).is_ok() && &head[33 + 8..] == SIGNATURE
}
