//! `elbow simulate [SCENARIO] [--out DIR]`: run a scenario, write `DIR/timeseries.csv` and
//! `DIR/summary.json`, print a short summary.
//!
//! Without SCENARIO it runs the built-in default (embedded, so it works from any folder).
//! The output folder is claimed for the run (a lock) and its files appear together at the
//! end, replacing the previous run's set (see `output`). Every run that starts writes its
//! summary: a run that diverges exits with 3, one whose controller fails with 2, one stopped
//! by SIGINT/SIGTERM with 130, each keeping the rows computed up to then.

use crate::context::Context;
use crate::error::{CliError, CliResult};
use elbow::sim::{Outcome, Recorder, RunOptions, Sample, Simulation};
use elbow_scenario::output::{OutFile, OutputDir};
use elbow_scenario::realaigym::Rows;
use elbow_scenario::report::RunReport;
use elbow_scenario::scenario::{self, Inputs, Scenario};
use elbow_scenario::source::read_text;
use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The built-in default scenario: the source notes' free-body case, pushing on a wall.
pub const DEFAULT_SCENARIO: &str = include_str!("../../../../scenarios/wall-push.toml");

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML); absent: the built-in wall-push scenario.
    pub scenario: Option<PathBuf>,
    /// Output folder (created if missing).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Print no progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Skip the pictures (plots, animation.gif, player.html).
    #[arg(long)]
    pub no_plots: bool,
    /// Write every N-th step to the CSV (overrides the scenario's `[output] record_every`).
    #[arg(long, value_name = "N", value_parser = crate::context::at_least_one, allow_hyphen_values = true)]
    pub record_every: Option<usize>,
    /// Allow a CSV larger than 4 GB (its size is estimated before the run).
    #[arg(long, value_name = "GB", value_parser = crate::context::positive, allow_hyphen_values = true)]
    pub max_output_gb: Option<f64>,
}

/// Peak resident memory of this process (MB), where the system tells it (Linux).
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// At most this many samples are kept in memory for the pictures, however long the run.
const KEEP_FOR_PICTURES: usize = 20_000;

/// Keeps an evenly thinned copy of the run: every sample until the buffer is full, then every
/// 2nd, 4th, ... (halving what it holds each time), plus always the latest sample.
pub(crate) struct Thinned {
    kept: Vec<Sample>,
    stride: u64,
    seen: u64,
    latest: Option<Sample>,
}

impl Thinned {
    pub(crate) fn new() -> Thinned {
        Thinned {
            kept: Vec::new(),
            stride: 1,
            seen: 0,
            latest: None,
        }
    }
    fn record(&mut self, s: &Sample) {
        if self.seen.is_multiple_of(self.stride) {
            if self.kept.len() == KEEP_FOR_PICTURES {
                let mut i = 0;
                self.kept.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.stride *= 2;
            }
            if self.seen.is_multiple_of(self.stride) {
                self.kept.push(*s);
            }
        }
        self.seen += 1;
        self.latest = Some(*s);
    }
    pub(crate) fn into_samples(mut self) -> Vec<Sample> {
        if let Some(l) = self.latest {
            if self.kept.last().map(|k| k.t) != Some(l.t) {
                self.kept.push(l);
            }
        }
        self.kept
    }
}

impl Recorder for Thinned {
    fn record(&mut self, s: &Sample) {
        Thinned::record(self, s);
    }
}

/// Which reference columns the CSV has.
#[derive(Clone, Copy)]
struct References {
    q: bool,
    tip: bool,
}

/// Streams samples as CSV rows into the output file (which keeps the first I/O error).
struct CsvRecorder<'a> {
    out: &'a mut OutFile,
    /// Reused for every row.
    line: String,
    refs: References,
}

impl Recorder for CsvRecorder<'_> {
    fn record(&mut self, s: &Sample) {
        if self.out.failed() {
            return;
        }
        let line = &mut self.line;
        line.clear();
        for (i, v) in s.to_row().iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            // + 0.0 turns −0 into 0: no "-0" in the file.
            let _ = write!(line, "{}", v + 0.0);
        }
        // A reference that has no value at some instant leaves its cells empty.
        let mut extra = |v: Option<elbow::Vec2>| match v {
            Some(v) => {
                let _ = write!(line, ",{},{}", v[0] + 0.0, v[1] + 0.0);
            }
            None => line.push_str(",,"),
        };
        if self.refs.q {
            extra(s.reference_q);
        }
        if self.refs.tip {
            extra(s.reference_tip);
        }
        line.push('\n');
        self.out.write(line.as_bytes());
    }
}

/// The CSV stream plus a thinned copy for the pictures.
struct Tee<'a> {
    csv: CsvRecorder<'a>,
    thinned: Thinned,
    /// Every step in the RealAIGym leaderboard's convention, for `[output] realaigym`.
    leaderboard: Option<Rows>,
}

impl Recorder for Tee<'_> {
    fn record(&mut self, s: &Sample) {
        self.csv.record(s);
        self.thinned.record(s);
        if let Some(rows) = self.leaderboard.as_mut() {
            rows.record(s);
        }
    }
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let (label, mut sc) = load(ctx, a.scenario.as_deref())?;
    limit_rows(&label, &mut sc, a)?;
    let spring = sc.controller_kind.is_spring();
    let leaderboard = sc.realaigym.is_some();
    let stop = crate::signals::stop_flag();
    let mut sim = start(&label, &mut sc)?;
    // Only now, with everything valid, touch the file system.
    let mut out = OutputDir::claim(&a.out)?;
    let recorded = record(&mut sim, &mut out, spring, leaderboard, !a.quiet, stop)?;
    drop(sim);
    let mut recorded = recorded;
    let (report, pictures) = write_outputs(ctx, a, &sc, &mut recorded, out, stop)?;
    print_report(ctx, a, &sc, &report, pictures);
    outcome_result(&label, a, &recorded.run)?;
    // A signal during the commit: the run had finished and its files are whole, but it was
    // asked to stop, so it ends as a stopped one does.
    if stop.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(CliError::new(
            crate::error::ErrorKind::Interrupted,
            format!(
                "interrupted while writing {}; the run had finished, and its files are whole",
                a.out.display()
            ),
        ));
    }
    Ok(())
}

/// The scenario file `path` (absent: the built-in default) as read and built, with the
/// command line's `--arm`, and its label for messages.
pub(crate) fn load(ctx: &Context, path: Option<&Path>) -> CliResult<(String, Scenario)> {
    let (label, text, base) = match path {
        None => (
            "built-in wall-push scenario".to_string(),
            DEFAULT_SCENARIO.to_string(),
            PathBuf::from("."),
        ),
        Some(p) => (
            p.display().to_string(),
            read_text(p)?,
            p.parent().map(Path::to_path_buf).unwrap_or_default(),
        ),
    };
    let inputs = Inputs::files(&base).with_arm(ctx.arm_given.then_some(&ctx.arm));
    let sc = scenario::parse(&label, &text, &inputs)?;
    Ok((label, sc))
}

/// `--record-every`, and the CSV's size: refused beyond `--max-output-gb` (default 4 GB).
fn limit_rows(label: &str, sc: &mut Scenario, a: &Args) -> CliResult<()> {
    if let Some(n) = a.record_every {
        sc.config.record_every = n;
    }
    let (rows, gb) = elbow_scenario::output::timeseries_size(&sc.config);
    let limit = a
        .max_output_gb
        .unwrap_or(elbow_scenario::output::DEFAULT_MAX_OUTPUT_GB);
    if gb > limit {
        return Err(CliError::input(format!(
            "{label}: the CSV would hold {rows} rows (up to {gb:.1} GB, more than {limit} GB); \
             write fewer rows with --record-every N, or allow it with --max-output-gb"
        )));
    }
    Ok(())
}

/// The simulator of `sc`. Settings the simulator rejects before the first step (a
/// controller singular at t = 0, an initial rate above max_rate) and a start that is not
/// finite are bad input, and nothing is written.
pub(crate) fn start<'s>(label: &str, sc: &'s mut Scenario) -> CliResult<Simulation<'s>> {
    let sim = Simulation::new(sc.setup()).map_err(|e| CliError::input(format!("{label}: {e}")))?;
    scenario::check_start(&sim).map_err(|e| CliError::input(format!("{label}: {e}")))?;
    Ok(sim)
}

/// A finished (or stopped) run: its outcome and summary, the samples kept for the
/// pictures, the wall time it took (s).
struct Recorded {
    run: elbow::sim::Run,
    /// `timeseries.csv` in the output folder.
    csv_index: usize,
    kept: Vec<Sample>,
    run_time: f64,
    leaderboard: Option<Rows>,
}

/// Run the simulation, streaming `timeseries.csv` into `out` (with a progress bar on a
/// terminal) and keeping a thinned copy for the pictures.
fn record(
    sim: &mut Simulation<'_>,
    out: &mut OutputDir,
    spring: bool,
    leaderboard: bool,
    progress_bar: bool,
    stop: &'static std::sync::atomic::AtomicBool,
) -> CliResult<Recorded> {
    let csv_index = out.create("timeseries.csv")?;
    let show_progress = progress_bar && std::io::stderr().is_terminal();
    let mut progress = |f: f64| {
        if show_progress {
            let n = (f * 40.0) as usize;
            let mut e = std::io::stderr().lock();
            let _ = write!(
                e,
                "\r[{}{}] {:3.0}%",
                "#".repeat(n),
                " ".repeat(40 - n),
                f * 100.0
            );
        }
    };
    let started = Instant::now();
    // Desired positions, when the controller tracks a reference, as extra columns after the
    // fixed ones (a spring's x0 is a set point, not a path: it goes in the summary).
    let first = sim.sample();
    let refs = References {
        q: first.reference_q.is_some(),
        tip: first.reference_tip.is_some() && !spring,
    };
    let csv = out.file(csv_index);
    write_header(csv, refs);
    let mut tee = Tee {
        csv: CsvRecorder {
            out: csv,
            line: String::with_capacity(256),
            refs,
        },
        thinned: Thinned::new(),
        leaderboard: leaderboard.then(Rows::default),
    };
    let run = sim.run(
        &mut tee,
        RunOptions {
            progress: Some(&mut progress),
            stop: Some(stop),
        },
    );
    let kept = tee.thinned.into_samples();
    let leaderboard = tee.leaderboard.take();
    let run_time = started.elapsed().as_secs_f64();
    if show_progress {
        let _ = writeln!(std::io::stderr());
    }
    let csv = out.file(csv_index);
    csv.flush();
    Ok(Recorded {
        run,
        csv_index,
        kept,
        run_time,
        leaderboard,
    })
}

/// The CSV's first line: the fixed columns, then the reference columns it has.
fn write_header(csv: &mut OutFile, refs: References) {
    csv.write(Sample::COLUMNS.join(",").as_bytes());
    if refs.q {
        csv.write(b",q1_ref,q2_ref");
    }
    if refs.tip {
        csv.write(b",x_ref,y_ref");
    }
    csv.write(b"\n");
}

/// The pictures and `summary.json`, then the folder's commit (every file appears at once).
/// Returns the report and how many pictures were written.
fn write_outputs(
    ctx: &Context,
    a: &Args,
    sc: &Scenario,
    r: &mut Recorded,
    mut out: OutputDir,
    stop: &'static std::sync::atomic::AtomicBool,
) -> CliResult<(RunReport, usize)> {
    if out.file(r.csv_index).failed() {
        // Commit reports the first write error (and removes every temporary).
        out.commit()?;
        return Err(CliError::io("cannot write timeseries.csv"));
    }
    // A stopped run's wrap-up is short (no pictures): a second signal waits for all of it.
    let _stopped = stop
        .load(std::sync::atomic::Ordering::Relaxed)
        .then(elbow_scenario::output::Busy::enter);
    let mut pictures = 0;
    if !a.no_plots {
        crate::signals::test_signal_at("pictures");
        // A stopped run writes its rows and summary at once: drawing would keep a user who
        // wants out waiting, and a second signal would find it drawing.
        if !stop.load(std::sync::atomic::Ordering::Relaxed) {
            pictures = put_pictures(sc, &r.kept, &mut out)?;
        }
    }
    // From here to the commit's end a second signal waits (a few writes and renames).
    let _busy = elbow_scenario::output::Busy::enter();
    // A signal after the last step (while drawing) still stops the run: it ends
    // `interrupted` with 130, as one a step earlier would, its rows and summary kept.
    if stop.load(std::sync::atomic::Ordering::Relaxed) && r.run.outcome == Outcome::Completed {
        r.run.outcome = Outcome::Interrupted {
            time: r.run.summary.last.t,
        };
    }
    let units = elbow_scenario::report::Units {
        deg: ctx.deg,
        absolute: ctx.absolute,
    };
    let mut report = RunReport::new(sc, &r.run, r.run_time, units);
    report.peak_memory_mb = peak_memory_mb();
    if let (Some(rows), Some(robot)) = (&r.leaderboard, sc.realaigym) {
        out.put("sim_swingup.csv", rows.csv().as_bytes())?;
        report.realaigym = rows.score(robot);
    }
    out.put("summary.json", report.summary_json().as_bytes())?;
    out.commit()?;
    Ok((report, pictures))
}

/// The summary on standard output: the report as JSON (`--json`), or for people.
fn print_report(ctx: &Context, a: &Args, sc: &Scenario, report: &RunReport, pictures: usize) {
    if ctx.json {
        ctx.print_json(&report.to_json());
        return;
    }
    println!("{}", report.human(sc.description.as_deref()));
    println!(
        "  wrote {}/timeseries.csv and summary.json",
        a.out.display()
    );
    if pictures > 0 {
        println!(
            "  pictures: {pictures} files in {}/plots, animation.gif, player.html",
            a.out.display()
        );
    }
}

/// A run that did not complete is an error (its kind gives the exit status); the rows
/// computed up to then are kept.
fn outcome_result(label: &str, a: &Args, run: &elbow::sim::Run) -> CliResult<()> {
    let Some(kind) = elbow_scenario::report::outcome_kind(&run.outcome) else {
        return Ok(());
    };
    let kept_rows = format!(
        "kept {} rows in {} up to that point",
        run.summary.rows,
        a.out.join("timeseries.csv").display()
    );
    let text = elbow_scenario::report::outcome_text(&run.outcome);
    let message = match &run.outcome {
        Outcome::ControllerFailed { .. } => format!("{label}: {text}; {kept_rows}"),
        _ => format!("{text}; {kept_rows}"),
    };
    Err(CliError::new(kind, message))
}

/// Render the pictures into the output folder (visible at its commit). Returns how many.
fn put_pictures(sc: &Scenario, samples: &[Sample], out: &mut OutputDir) -> CliResult<usize> {
    // The reference, the set point and the work terms, from the samples themselves.
    let spring = sc.controller_kind.is_spring();
    let series = |f: &dyn Fn(&Sample) -> Option<elbow::Vec2>| -> Option<Vec<elbow::Vec2>> {
        samples.iter().map(f).collect()
    };
    let reference_q = series(&|s| s.reference_q);
    let reference_tip = if spring {
        None
    } else {
        series(&|s| s.reference_tip)
    };
    let work: Vec<[f64; 3]> = samples
        .iter()
        .map(|s| [s.work.actuator, s.work.external, s.work.friction])
        .collect();
    let extras = elbow_draw::RunExtras {
        reference_q: reference_q.as_deref(),
        reference_tip: reference_tip.as_deref(),
        x0: if spring {
            samples.first().and_then(|s| s.reference_tip)
        } else {
            None
        },
        work: Some(&work),
        equilibrium: sc.equilibrium,
    };
    let files = elbow_draw::render_run_with(
        &sc.arm,
        sc.wall.as_ref(),
        samples,
        sc.force_command,
        &sc.name,
        &extras,
    )
    .map_err(|e| CliError::input(format!("cannot draw the run: {e}")))?;
    for f in &files {
        out.put(&f.path, &f.bytes)?;
    }
    Ok(files.len())
}
