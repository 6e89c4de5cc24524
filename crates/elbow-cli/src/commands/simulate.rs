//! `elbow simulate [SCENARIO] [--out DIR]`: run a scenario, write `DIR/timeseries.csv` and
//! `DIR/summary.json`, print a short summary.
//!
//! Without SCENARIO it runs the built-in default (embedded, so it works from any folder).
//! Files are written whole or not at all: the CSV streams into `timeseries.csv.partial` and
//! is renamed when the run ends; `summary.json` is written last. A run that diverges keeps
//! its CSV up to the last finite state, says `"status": "diverged"` in the summary, and
//! exits with status 3.

use crate::context::Context;
use crate::error::{CliError, CliResult, EXIT_DIVERGED};
use crate::files::{read_text, write_atomically};
use crate::scenario::{self, Scenario};
use elbow::kinematics::jacobian;
use elbow::sim::{Recorder, Sample};
use elbow::{dynamics, simulate};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The built-in default scenario: the source notes' free-body case, pushing on a wall.
pub const DEFAULT_SCENARIO: &str = include_str!("../../../../scenarios/wall-push.toml");

/// The CSV header: a file-format contract.
pub const CSV_HEADER: &str = "t,q1,q2,qd1,qd2,tau1,tau2,x,y,xd,yd,fx,fy,energy";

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
    #[arg(long, value_name = "N")]
    pub record_every: Option<usize>,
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
struct Thinned {
    kept: Vec<Sample>,
    stride: u64,
    seen: u64,
    latest: Option<Sample>,
}

impl Thinned {
    fn new() -> Thinned {
        Thinned {
            kept: Vec::new(),
            stride: 1,
            seen: 0,
            latest: None,
        }
    }
    fn record(&mut self, s: &Sample) {
        if self.seen % self.stride == 0 {
            if self.kept.len() == KEEP_FOR_PICTURES {
                let mut i = 0;
                self.kept.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.stride *= 2;
            }
            if self.seen % self.stride == 0 {
                self.kept.push(*s);
            }
        }
        self.seen += 1;
        self.latest = Some(*s);
    }
    fn into_samples(mut self) -> Vec<Sample> {
        if let Some(l) = self.latest {
            if self.kept.last().map(|k| k.t) != Some(l.t) {
                self.kept.push(l);
            }
        }
        self.kept
    }
}

/// Streams samples as CSV rows; keeps the first I/O error to report after the run.
struct CsvRecorder {
    w: BufWriter<File>,
    error: Option<std::io::Error>,
    rows: u64,
    /// Reused for every row.
    line: String,
}

impl Recorder for CsvRecorder {
    fn record(&mut self, s: &Sample) {
        if self.error.is_some() {
            return;
        }
        let line = &mut self.line;
        line.clear();
        for (i, v) in s.to_row().iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            let _ = write!(line, "{v}");
        }
        let r = writeln!(self.w, "{line}");
        match r {
            Ok(()) => self.rows += 1,
            Err(e) => self.error = Some(e),
        }
    }
}

/// The CSV stream plus a thinned copy for the pictures (and the last sample, for the
/// summary of a run that stopped early).
struct Tee<'a> {
    csv: &'a mut CsvRecorder,
    thinned: Thinned,
}

impl Recorder for Tee<'_> {
    fn record(&mut self, s: &Sample) {
        self.csv.record(s);
        self.thinned.record(s);
    }
}

fn io_err(path: &Path, e: std::io::Error) -> CliError {
    CliError::io(format!(
        "cannot write {}: {e}; choose another --out folder",
        path.display()
    ))
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let (label, text, base) = match &a.scenario {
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
    let mut sc = scenario::parse(&label, &text, &base, ctx.arm_given.then_some(&ctx.arm))?;
    if let Some(n) = a.record_every {
        if n == 0 {
            return Err(CliError::input("--record-every must be >= 1"));
        }
        sc.config.record_every = n;
    }
    // Only now, with everything valid, touch the file system.
    std::fs::create_dir_all(&a.out).map_err(|e| io_err(&a.out, e))?;
    let csv_path = a.out.join("timeseries.csv");
    let partial = a.out.join("timeseries.csv.partial");
    let file = File::create(&partial).map_err(|e| io_err(&partial, e))?;
    let mut csv = CsvRecorder {
        w: BufWriter::new(file),
        error: None,
        rows: 0,
        line: String::with_capacity(256),
    };
    writeln!(csv.w, "{CSV_HEADER}").map_err(|e| io_err(&partial, e))?;

    let show_progress = !a.quiet && std::io::stderr().is_terminal();
    let mut progress = |f: f64| {
        if show_progress {
            let n = (f * 40.0) as usize;
            eprint!(
                "\r[{}{}] {:3.0}%",
                "#".repeat(n),
                " ".repeat(40 - n),
                f * 100.0
            );
        }
    };
    let started = Instant::now();
    let mut tee = Tee {
        csv: &mut csv,
        thinned: Thinned::new(),
    };
    let result = simulate(
        &sc.arm,
        &sc.config,
        sc.controller.as_mut(),
        sc.wall.as_ref(),
        sc.initial,
        &mut tee,
        &mut progress,
    );
    let last = tee.thinned.latest;
    let kept = tee.thinned.into_samples();
    let run_time = started.elapsed().as_secs_f64();
    if show_progress {
        eprintln!();
    }
    csv.w.flush().map_err(|e| io_err(&partial, e))?;
    if let Some(e) = csv.error.take() {
        let _ = std::fs::remove_file(&partial);
        return Err(io_err(&partial, e));
    }
    std::fs::rename(&partial, &csv_path).map_err(|e| io_err(&csv_path, e))?;

    let (status, message, summary) = match &result {
        Ok(s) => ("completed", None, Some(*s)),
        Err(e) => ("diverged", Some(e.to_string()), None),
    };
    let Some(last) = summary.map(|s| s.last).or(last) else {
        return Err(result
            .err()
            .map_or_else(|| CliError::input("nothing was simulated"), CliError::from));
    };
    let report = summary_json(
        ctx,
        &sc,
        status,
        message.as_deref(),
        summary.as_ref(),
        &last,
        run_time,
        csv.rows,
    );
    let pictures = if a.no_plots {
        None
    } else {
        Some(write_pictures(&sc, &kept, &a.out))
    };
    let summary_path = a.out.join("summary.json");
    let pretty = serde_json::to_string_pretty(&report).unwrap_or_default() + "\n";
    write_atomically(&summary_path, pretty.as_bytes()).map_err(|e| io_err(&summary_path, e))?;

    if ctx.json {
        ctx.print_json(&report);
    } else {
        print_human(&sc, &report, &a.out);
        if let Some(Ok(n)) = &pictures {
            println!(
                "  pictures: {n} files in {}/plots, animation.gif, player.html",
                a.out.display()
            );
        }
    }
    if let Some(Err(e)) = pictures {
        if result.is_ok() {
            return Err(e);
        }
    }
    match result {
        Ok(_) => Ok(()),
        Err(e) => {
            let mut err = CliError::from(e);
            err.message = format!(
                "{}; kept {} rows in {} up to that point",
                err.message,
                csv.rows,
                csv_path.display()
            );
            err.code = EXIT_DIVERGED;
            Err(err)
        }
    }
}

/// Render and write the pictures, each file whole or not at all. Returns how many.
fn write_pictures(sc: &Scenario, samples: &[Sample], out: &Path) -> CliResult<usize> {
    let files = elbow_draw::render_run(
        &sc.arm,
        sc.wall.as_ref(),
        samples,
        sc.force_command,
        &sc.name,
    )
    .map_err(|e| CliError::input(format!("cannot draw the run: {e}")))?;
    std::fs::create_dir_all(out.join("plots")).map_err(|e| io_err(&out.join("plots"), e))?;
    for f in &files {
        let p = out.join(&f.path);
        write_atomically(&p, &f.bytes).map_err(|e| io_err(&p, e))?;
    }
    Ok(files.len())
}

#[allow(clippy::too_many_arguments)]
fn summary_json(
    _ctx: &Context,
    sc: &Scenario,
    status: &str,
    message: Option<&str>,
    s: Option<&elbow::RunSummary>,
    last: &Sample,
    run_time: f64,
    rows: u64,
) -> Value {
    let arm = &sc.arm;
    let start = dynamics::energy(arm, sc.initial.q, sc.initial.qd);
    let e0 = start.total;
    let drift = last.energy - e0;
    let scale = e0.abs().max(start.kinetic.abs()).max(1e-300);
    let contact = sc.wall.as_ref().map(|_| {
        let q = last.state.q;
        let f = last.contact_force;
        let jt = jacobian(arm, q).tr_mul_vec(f);
        let g = dynamics::gravity(arm, q);
        let statics = [jt[0] + g[0], jt[1] + g[1]];
        let err = ((last.tau[0] - statics[0]).hypot(last.tau[1] - statics[1]))
            / statics[0].hypot(statics[1]).max(1e-300);
        let mut c = json!({
            "force": f,
            "command": sc.force_command,
            "tau": last.tau,
            "statics_tau": statics,
            "statics_relative_error": err,
        });
        if let Some(fd) = sc.force_command {
            c["force_relative_error"] =
                json!((f[0] - fd[0]).hypot(f[1] - fd[1]) / fd[0].hypot(fd[1]).max(1e-300));
        }
        c
    });
    json!({
        "scenario": sc.name,
        "status": status,
        "message": message,
        "controller": sc.controller_kind,
        "integrator": sc.config.integrator.name(),
        "dt": sc.config.dt,
        "steps": s.map_or((last.t / sc.config.dt).round() as u64, |s| s.steps),
        "rows": rows,
        "final_state": {"t": last.t, "q": last.state.q, "qd": last.state.qd, "tip": last.tip},
        "tracking_error": {
            "joint_max": s.and_then(|s| s.max_joint_error),
            "joint_final": s.and_then(|s| s.final_joint_error),
            "tip_max": s.and_then(|s| s.max_tip_error),
            "tip_final": s.and_then(|s| s.final_tip_error),
        },
        "energy": {"initial": e0, "final": last.energy, "drift": drift, "relative_drift": drift / scale},
        "contact": contact,
        "switched_at": sc.controller.switched_at(),
        "run_time_s": run_time,
        "peak_memory_mb": peak_memory_mb(),
    })
}

fn print_human(sc: &Scenario, r: &Value, out: &Path) {
    let f = |v: &Value| v.as_f64().map_or("-".to_string(), |x| format!("{x:.6}"));
    let fs = &r["final_state"];
    println!(
        "{} ({}, {}): {}",
        sc.name,
        sc.controller_kind,
        sc.config.integrator.name(),
        r["status"].as_str().unwrap_or("")
    );
    if let Some(d) = &sc.description {
        println!("  {d}");
    }
    println!(
        "  t = {} s, q = [{}, {}] rad, tip = ({}, {}) m",
        f(&fs["t"]),
        f(&fs["q"][0]),
        f(&fs["q"][1]),
        f(&fs["tip"][0]),
        f(&fs["tip"][1])
    );
    let te = &r["tracking_error"];
    if !te["joint_max"].is_null() {
        println!(
            "  joint tracking error: max {} rad, final {} rad",
            f(&te["joint_max"]),
            f(&te["joint_final"])
        );
    }
    if !te["tip_max"].is_null() {
        println!(
            "  tip error: max {} m, final {} m",
            f(&te["tip_max"]),
            f(&te["tip_final"])
        );
    }
    let e = &r["energy"];
    println!(
        "  energy: {} J -> {} J (drift {} J)",
        f(&e["initial"]),
        f(&e["final"]),
        f(&e["drift"])
    );
    let c = &r["contact"];
    if !c.is_null() {
        println!(
            "  contact force ({}, {}) N; tau = ({}, {}) N m vs statics J^T F + g = ({}, {}) N m",
            f(&c["force"][0]),
            f(&c["force"][1]),
            f(&c["tau"][0]),
            f(&c["tau"][1]),
            f(&c["statics_tau"][0]),
            f(&c["statics_tau"][1])
        );
    }
    println!(
        "  {} steps in {:.3} s; wrote {}/timeseries.csv and summary.json",
        r["steps"],
        r["run_time_s"].as_f64().unwrap_or(0.0),
        out.display()
    );
}
