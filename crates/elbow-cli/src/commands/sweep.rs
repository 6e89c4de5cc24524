//! `elbow sweep SPEC [--out FILE] [--shard K/N] [--threads N]` and
//! `elbow sweep merge FILES... --out FILE`: many runs of one scenario with some of its values
//! varied, in parallel, one summary row per run.
//!
//! A sweep point is the base scenario's TOML with the varied keys replaced, parsed and
//! validated like any scenario. Points are numbered; `--shard K/N` runs the points with
//! `index % N == K − 1`, so N machines (array jobs, GNU parallel, Ray) can share a sweep and
//! `merge` puts the rows back in order, refusing duplicates, gaps and mismatched headers.

use crate::context::Context;
use crate::error::{CliError, CliResult};
use crate::files::{line_col, read_text, toml_error, write_atomically};
use crate::scenario;
use elbow::sim::{Recorder, Sample};
use rayon::prelude::*;
use serde::Deserialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use toml::Spanned;

#[derive(clap::Args)]
pub struct Args {
    /// Sweep specification (TOML), or `merge` followed by shard files.
    pub spec: PathBuf,
    /// Shard files to merge (with `merge`).
    pub files: Vec<PathBuf>,
    /// Output CSV.
    #[arg(long, default_value = "sweep.csv")]
    pub out: PathBuf,
    /// Run only shard K of N (1-based), e.g. `--shard 2/8`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print no progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Vary {
    key: Spanned<String>,
    values: Option<Vec<toml::Value>>,
    range: Option<Spanned<[f64; 2]>>,
    steps: Option<Spanned<usize>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepSpec {
    scenario: Spanned<String>,
    mode: Option<Spanned<String>>,
    samples: Option<Spanned<usize>>,
    seed: Option<u64>,
    duration: Option<Spanned<f64>>,
    vary: Vec<Spanned<Vary>>,
}

/// Fixed CSV columns after `index` and the varied keys.
const COLUMNS: &str = "status,t_final,q1,q2,qd1,qd2,tip_x,tip_y,joint_error_max,tip_error_max,tip_error_final,energy_drift,fx,fy,run_time_s";

/// Where a key points: table keys, then an optional array index, e.g. `initial.tip[0]`.
fn set(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let (path, index) = match key.split_once('[') {
        Some((p, rest)) => {
            let i: usize = rest
                .trim_end_matches(']')
                .parse()
                .map_err(|_| format!("bad index in key {key}"))?;
            (p, Some(i))
        }
        None => (key, None),
    };
    let parts: Vec<&str> = path.split('.').collect();
    let mut t = table;
    for p in &parts[..parts.len() - 1] {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("{key}: {p} is not a table in the scenario"))?;
    }
    let last = parts[parts.len() - 1];
    match index {
        None => {
            t.insert(last.to_string(), value);
        }
        Some(i) => {
            let arr = t
                .get_mut(last)
                .and_then(|v| v.as_array_mut())
                .ok_or_else(|| format!("{key}: the scenario has no array {path} to index"))?;
            let slot = arr
                .get_mut(i)
                .ok_or_else(|| format!("{key}: index {i} is past the end of {path}"))?;
            *slot = value;
        }
    }
    Ok(())
}

struct Point {
    index: usize,
    values: Vec<toml::Value>,
}

/// Keeps only what the summary row needs: the last sample.
struct LastOnly(Option<Sample>);

impl Recorder for LastOnly {
    fn record(&mut self, s: &Sample) {
        self.0 = Some(*s);
    }
}

fn cell(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => format!("{i}"),
        other => format!("\"{}\"", other.to_string().replace('"', "'")),
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    if a.spec.as_os_str() == "merge" {
        return merge(&a.files, &a.out);
    }
    if !a.files.is_empty() {
        return Err(CliError::input("extra arguments after the sweep spec; did you mean 'elbow sweep merge FILES... --out FILE'?"));
    }
    let name = a.spec.display().to_string();
    let text = read_text(&a.spec)?;
    let spec: SweepSpec = toml::from_str(&text).map_err(|e| toml_error(&name, &text, &e))?;
    let at = |span: std::ops::Range<usize>, msg: String| {
        let (l, c) = line_col(&text, span.start);
        CliError::input(format!("{name}:{l}:{c}: {msg}"))
    };
    let base_dir = a.spec.parent().map(Path::to_path_buf).unwrap_or_default();
    let scenario_path = base_dir.join(spec.scenario.get_ref());
    let scenario_text = std::fs::read_to_string(&scenario_path).map_err(|e| {
        at(
            spec.scenario.span(),
            format!("cannot read scenario {}: {e}", scenario_path.display()),
        )
    })?;
    let scenario_name = scenario_path.display().to_string();
    let mut base: toml::Table = toml::from_str(&scenario_text)
        .map_err(|e| toml_error(&scenario_name, &scenario_text, &e))?;
    if let Some(d) = &spec.duration {
        base.insert("duration".into(), toml::Value::Float(*d.get_ref()));
    }
    let scenario_dir = scenario_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    // Varying arm parameters needs the arm as an inline table: materialise a file, preset or
    // default arm from the values it resolves to.
    let arm_override = ctx.arm_given.then_some(&ctx.arm);
    let varies_arm = spec
        .vary
        .iter()
        .any(|v| v.get_ref().key.get_ref().starts_with("arm."));
    if varies_arm
        && (arm_override.is_some() || !matches!(base.get("arm"), Some(toml::Value::Table(_))))
    {
        let scenario =
            scenario::parse(&scenario_name, &scenario_text, &scenario_dir, arm_override)?;
        base.insert("arm".into(), toml::Value::Table(arm_table(&scenario.arm)));
    }
    if spec.vary.is_empty() {
        return Err(CliError::input(format!(
            "{name}: add at least one [[vary]] table with key and values or range"
        )));
    }

    // The values each key takes.
    let random = match &spec.mode {
        None => false,
        Some(m) if m.get_ref() == "grid" => false,
        Some(m) if m.get_ref() == "random" => true,
        Some(m) => {
            return Err(at(
                m.span(),
                format!("mode = \"{}\": use \"grid\" or \"random\"", m.get_ref()),
            ))
        }
    };
    let mut axes: Vec<Vec<toml::Value>> = Vec::new();
    let mut ranges: Vec<[f64; 2]> = Vec::new();
    for v in &spec.vary {
        let vr = v.get_ref();
        let (lo_hi, steps) = (
            vr.range.as_ref().map(|r| *r.get_ref()),
            vr.steps.as_ref().map(|s| *s.get_ref()),
        );
        if let Some([lo, hi]) = lo_hi {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(at(
                    v.span(),
                    format!("range = [{lo}, {hi}] must be finite with lo <= hi"),
                ));
            }
        }
        if random {
            let Some(r) = lo_hi else {
                return Err(at(
                    v.span(),
                    "mode = \"random\" needs range = [lo, hi] for every key".into(),
                ));
            };
            ranges.push(r);
            continue;
        }
        let vals = match (&vr.values, lo_hi, steps) {
            (Some(vals), None, None) if !vals.is_empty() => vals.clone(),
            (None, Some([lo, hi]), Some(n)) if n >= 1 => (0..n)
                .map(|i| {
                    toml::Value::Float(if n == 1 {
                        lo
                    } else {
                        lo + (hi - lo) * i as f64 / (n - 1) as f64
                    })
                })
                .collect(),
            _ => {
                return Err(at(
                    v.span(),
                    "give either values = [...] or range = [lo, hi] with steps = N".into(),
                ))
            }
        };
        axes.push(vals);
    }
    let total = if random {
        spec.samples.as_ref().map_or(
            Err(at(0..0, "mode = \"random\" needs samples = N".into())),
            |s| Ok(*s.get_ref()),
        )?
    } else {
        axes.iter()
            .try_fold(1usize, |acc, a| acc.checked_mul(a.len()))
            .ok_or_else(|| CliError::input("the grid has too many points"))?
    };
    if total > 100_000_000 {
        return Err(CliError::input(format!(
            "{total} points is more than 1e8; shrink the sweep or split it"
        )));
    }
    let (shard_k, shard_n) = match &a.shard {
        None => (0, 1),
        Some(s) => {
            let parsed = s
                .split_once('/')
                .and_then(|(k, n)| Some((k.parse::<usize>().ok()?, n.parse::<usize>().ok()?)));
            match parsed {
                Some((k, n)) if n >= 1 && (1..=n).contains(&k) => (k - 1, n),
                _ => {
                    return Err(CliError::input(format!(
                        "--shard {s}: write K/N with 1 <= K <= N, e.g. 2/8"
                    )))
                }
            }
        }
    };
    let keys: Vec<String> = spec
        .vary
        .iter()
        .map(|v| v.get_ref().key.get_ref().clone())
        .collect();
    let seed = spec.seed.unwrap_or(1);
    let point = |index: usize| -> Point {
        if random {
            // A counter-based generator: point i's values do not depend on the shard layout.
            let values = ranges
                .iter()
                .enumerate()
                .map(|(j, [lo, hi])| {
                    let mut z =
                        seed ^ ((index as u64) << 8 ^ j as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
                    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                    z ^= z >> 31;
                    toml::Value::Float(lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64))
                })
                .collect();
            Point { index, values }
        } else {
            let mut rem = index;
            let mut values = vec![toml::Value::Float(0.0); axes.len()];
            for (j, ax) in axes.iter().enumerate().rev() {
                values[j] = ax[rem % ax.len()].clone();
                rem /= ax.len();
            }
            Point { index, values }
        }
    };
    // Check every key applies before running anything: build point 0's scenario.
    let build = |p: &Point| -> CliResult<scenario::Scenario> {
        let mut t = base.clone();
        for (k, v) in keys.iter().zip(&p.values) {
            set(&mut t, k, v.clone()).map_err(CliError::input)?;
        }
        let text = toml::to_string(&t)
            .map_err(|e| CliError::input(format!("sweep point {}: {e}", p.index)))?;
        // Once materialised, the (varied) inline arm is the one to use.
        let o = if varies_arm { None } else { arm_override };
        scenario::parse(&format!("sweep point {}", p.index), &text, &scenario_dir, o)
    };
    if total > 0 {
        build(&point(0))?;
    }
    let mine: Vec<usize> = (0..total).filter(|i| i % shard_n == shard_k).collect();

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::input(format!("cannot start worker threads: {e}")))?;
    let done = AtomicUsize::new(0);
    let show = !a.quiet && std::io::stderr().is_terminal();
    let rows: Vec<String> = pool.install(|| {
        mine.par_iter()
            .map(|&i| {
                let p = point(i);
                let vals: Vec<String> = p.values.iter().map(cell).collect();
                let row = match build(&p) {
                    Err(e) => format!(
                        "{i},{},invalid: {},{}",
                        vals.join(","),
                        e.message.replace(',', ";"),
                        ",".repeat(14)
                    ),
                    Ok(mut sc) => {
                        let mut last = LastOnly(None);
                        let t0 = std::time::Instant::now();
                        let r = elbow::simulate(
                            &sc.arm,
                            &sc.config,
                            sc.controller.as_mut(),
                            sc.wall.as_ref(),
                            sc.initial,
                            &mut last,
                            &mut |_| {},
                        );
                        let secs = t0.elapsed().as_secs_f64();
                        let (status, s) = match &r {
                            Ok(_) => ("completed".to_string(), r.as_ref().ok()),
                            Err(e) => (
                                format!("diverged: {}", e.to_string().replace(',', ";")),
                                None,
                            ),
                        };
                        let l = last.0.unwrap_or_default();
                        format!(
                            "{i},{},{status},{},{},{},{},{},{},{},{},{},{},{},{},{},{secs}",
                            vals.join(","),
                            l.t,
                            l.state.q[0],
                            l.state.q[1],
                            l.state.qd[0],
                            l.state.qd[1],
                            l.tip[0],
                            l.tip[1],
                            opt(s.and_then(|s| s.max_joint_error)),
                            opt(s.and_then(|s| s.max_tip_error)),
                            opt(s.and_then(|s| s.final_tip_error)),
                            s.map_or(String::new(), |s| format!(
                                "{}",
                                l.energy - s.initial_energy
                            )),
                            l.contact_force[0],
                            l.contact_force[1],
                        )
                    }
                };
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                if show && (n % 64 == 0 || n == mine.len()) {
                    eprint!("\r{n}/{} runs", mine.len());
                }
                row
            })
            .collect()
    });
    if show {
        eprintln!();
    }
    let mut out = format!("index,{},{COLUMNS}\n", keys.join(","));
    for r in rows {
        out.push_str(&r);
        out.push('\n');
    }
    write_atomically(&a.out, out.as_bytes())
        .map_err(|e| CliError::io(format!("cannot write {}: {e}", a.out.display())))?;
    println!(
        "{} of {total} runs (shard {}/{shard_n}) -> {}",
        mine.len(),
        shard_k + 1,
        a.out.display()
    );
    Ok(())
}

/// An arm in the arm-file format, as a TOML table.
fn arm_table(arm: &elbow::Arm) -> toml::Table {
    let link = |l: &elbow::Link| {
        let mut t = toml::Table::new();
        for (k, v) in [
            ("mass", l.mass),
            ("length", l.length),
            ("com", l.com),
            ("inertia", l.inertia),
        ] {
            t.insert(k.into(), toml::Value::Float(v));
        }
        toml::Value::Table(t)
    };
    let pair =
        |v: [f64; 2]| toml::Value::Array(vec![toml::Value::Float(v[0]), toml::Value::Float(v[1])]);
    let mut t = toml::Table::new();
    t.insert("gravity".into(), toml::Value::Float(arm.gravity()));
    t.insert("friction".into(), pair(arm.friction()));
    if let Some(l) = arm.torque_limit() {
        t.insert("torque_limit".into(), pair(l));
    }
    let act = arm.actuated();
    t.insert(
        "actuated".into(),
        toml::Value::Array(act.map(toml::Value::Boolean).to_vec()),
    );
    t.insert("link1".into(), link(arm.link1()));
    t.insert("link2".into(), link(arm.link2()));
    t
}

/// Combine shard outputs: same header, rows sorted by index, no duplicates.
fn merge(files: &[PathBuf], out: &Path) -> CliResult<()> {
    if files.is_empty() {
        return Err(CliError::input(
            "elbow sweep merge needs the shard files: elbow sweep merge a.csv b.csv --out all.csv",
        ));
    }
    let mut header: Option<String> = None;
    let mut rows: Vec<(usize, String)> = Vec::new();
    for f in files {
        let text = read_text(f)?;
        let mut lines = text.lines();
        let h = lines.next().unwrap_or_default().to_string();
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
        for (n, line) in lines.enumerate().filter(|(_, l)| !l.is_empty()) {
            let idx = line
                .split(',')
                .next()
                .and_then(|s| s.parse::<usize>().ok())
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
    rows.sort_by_key(|r| r.0);
    if let Some(w) = rows.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(CliError::input(format!(
            "point {} appears twice; was a shard given twice?",
            w[0].0
        )));
    }
    let gaps = rows.windows(2).filter(|w| w[1].0 != w[0].0 + 1).count()
        + rows.first().map_or(0, |r| usize::from(r.0 != 0));
    let mut text = header.unwrap_or_default();
    text.push('\n');
    for (_, r) in &rows {
        text.push_str(r);
        text.push('\n');
    }
    write_atomically(out, text.as_bytes())
        .map_err(|e| CliError::io(format!("cannot write {}: {e}", out.display())))?;
    if gaps > 0 {
        println!(
            "merged {} rows into {} ({gaps} gaps in the indices: some shards are missing)",
            rows.len(),
            out.display()
        );
    } else {
        println!("merged {} rows into {}", rows.len(), out.display());
    }
    Ok(())
}
