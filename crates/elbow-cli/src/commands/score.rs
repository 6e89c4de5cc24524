//! `elbow score RUN.csv[.gz] --robot acrobot|pendubot [--json]` →
//! `{"robot","rows","success","swingup_time","max_tau","energy","integ_tau","tau_cost",
//! "tau_smoothness","velocity_cost","score"}` (`swingup_time` is `null` when the arm never
//! stayed up).
//!
//! The RealAIGym leaderboard v1 score of a run in the leaderboard's format (library:
//! `elbow::realaigym::score`, where each criterion is defined): a CSV with the header
//! `time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2` in DFKI's convention
//! (hanging = 0), one row per step. A gzip file (by its magic bytes, whatever its name) is
//! decompressed first.

use crate::context::Context;
use crate::error::{CliError, CliResult};
use elbow::realaigym::{score, Robot, Scores, CRITERIA};
use serde_json::json;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The leaderboard's column names, in order.
const HEADER: [&str; 7] = [
    "time",
    "pos_meas1",
    "pos_meas2",
    "vel_meas1",
    "vel_meas2",
    "tau_con1",
    "tau_con2",
];

/// The largest run file read, after decompression (256 MiB: a 10 s run at 2 ms is ~1 MB).
const MAX_RUN_BYTES: u64 = 256 << 20;

#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  elbow score sim_swingup.csv --robot acrobot\n  \
    elbow score run/sim_swingup.csv.gz --robot pendubot --json"
)]
pub struct Args {
    /// The run: a CSV (or gzipped CSV) in the leaderboard's format.
    pub run: PathBuf,
    /// Which leaderboard: `acrobot` or `pendubot` (sets the link lengths of the "up" test).
    #[arg(long)]
    pub robot: String,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    let robot = Robot::from_name(&a.robot)
        .ok_or_else(|| CliError::input(format!("--robot {}: give acrobot or pendubot", a.robot)))?;
    let text = read_run(&a.run)?;
    let (t, x, u) = parse_rows(&a.run, &text)?;
    let s = score(robot, &t, &x, &u)
        .map_err(|e| CliError::input(format!("{}: {e}", a.run.display())))?;
    if ctx.json {
        ctx.print_json(&scores_json(&a.robot, t.len(), &s));
        return Ok(());
    }
    println!(
        "{} ({} rows, {}): RealAI score {:.6}",
        a.run.display(),
        t.len(),
        a.robot,
        s.score
    );
    println!("  success        {}", s.success);
    let units = ["s", "N m", "J", "N m s", "N^2 m^2 s", "N m", "rad^2/s"];
    for ((c, v), unit) in CRITERIA.iter().zip(s.criteria()).zip(units) {
        println!(
            "  {:<14} {:>14.6} {:<9}  (weight {} / {})",
            c.name, v, unit, c.weight, c.normalisation
        );
    }
    Ok(())
}

/// The JSON shape of a score (also the `realaigym` block of a run's summary).
pub fn scores_json(robot: &str, rows: usize, s: &Scores) -> serde_json::Value {
    let finite = |v: f64| if v.is_finite() { json!(v) } else { json!(null) };
    json!({
        "robot": robot,
        "rows": rows,
        "success": s.success,
        "swingup_time": finite(s.swingup_time),
        "max_tau": s.max_tau,
        "energy": s.energy,
        "integ_tau": s.integ_tau,
        "tau_cost": s.tau_cost,
        "tau_smoothness": s.tau_smoothness,
        "velocity_cost": s.velocity_cost,
        "score": s.score,
    })
}

/// The file's text, gunzipped when it starts with gzip's magic bytes `1f 8b`.
fn read_run(path: &Path) -> CliResult<String> {
    let cannot =
        |e: &dyn std::fmt::Display| CliError::input(format!("cannot read {}: {e}", path.display()));
    if path.is_dir() {
        return Err(cannot(&"it is a directory; give the run's CSV file"));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(|e| cannot(&e))?
        .take(MAX_RUN_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| cannot(&e))?;
    if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut text = Vec::new();
        flate2::read::MultiGzDecoder::new(&bytes[..])
            .take(MAX_RUN_BYTES + 1)
            .read_to_end(&mut text)
            .map_err(|e| cannot(&format!("it is not valid gzip ({e})")))?;
        bytes = text;
    }
    if bytes.len() as u64 > MAX_RUN_BYTES {
        return Err(cannot(
            &"it is larger than 256 MiB; a 10 s run is about 1 MB",
        ));
    }
    String::from_utf8(bytes).map_err(|e| cannot(&format!("it is not UTF-8 text ({e})")))
}

type Rows = (Vec<f64>, Vec<[f64; 4]>, Vec<[f64; 2]>);

/// The header, then seven numbers per row; errors name the line.
fn parse_rows(path: &Path, text: &str) -> CliResult<Rows> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let header: Vec<&str> = match lines.next() {
        Some((_, h)) => h.split(',').map(str::trim).collect(),
        None => {
            return Err(CliError::input(format!(
                "{}: the file is empty",
                path.display()
            )))
        }
    };
    if header != HEADER {
        return Err(CliError::input(format!(
            "{}: line 1 must be the leaderboard's header {}",
            path.display(),
            HEADER.join(",")
        )));
    }
    let (mut t, mut x, mut u) = (Vec::new(), Vec::new(), Vec::new());
    for (i, line) in lines {
        let bad =
            |what: &str| CliError::input(format!("{} line {}: {what}", path.display(), i + 1));
        let v: Vec<f64> = line
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad("expected seven numbers"))?;
        let [ti, q1, q2, w1, w2, u1, u2] = v[..] else {
            return Err(bad(&format!("expected 7 columns, found {}", v.len())));
        };
        t.push(ti);
        x.push([q1, q2, w1, w2]);
        u.push([u1, u2]);
    }
    Ok((t, x, u))
}
