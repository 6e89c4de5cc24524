//! `elbow sweep SPEC [--out FILE] [--shard K/N] [--threads N] [--resume]` and
//! `elbow sweep merge FILES... --out FILE [--allow-gaps]`: many runs of one scenario with some
//! of its values varied, in parallel, one summary row per run.
//!
//! The stages: the plan (`elbow_scenario::sweep::Plan`) reads the spec and numbers the points (nothing runs, nothing is
//! allocated per point, before the point count and the CSV size are checked); [`run`] runs
//! this shard's points on worker threads and streams their rows, in index order, through a
//! bounded reorder buffer; [`merge`] puts shard files back together.
//!
//! Points are numbered; shard K of N runs the points with `index % N == K − 1`, so N
//! machines (Slurm array jobs, GNU parallel, Dask) share a sweep. Under a Slurm job array
//! the shard defaults to the array task (`SLURM_ARRAY_TASK_ID`, `_MIN`, `_COUNT`/`_MAX`).

mod merge;
mod run;
mod study;

use crate::context::{at_least_one, positive, Context};
use crate::error::{CliError, CliResult};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Sweep specification (TOML), or `merge` followed by shard files.
    pub spec: PathBuf,
    /// Shard files to merge (with `merge`).
    pub files: Vec<PathBuf>,
    /// Output CSV.
    #[arg(long, default_value = "sweep.csv")]
    pub out: PathBuf,
    /// Run only shard K of N (1-based), e.g. `--shard 2/8` (default: the Slurm array task,
    /// when SLURM_ARRAY_TASK_ID is set; else all points).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Worker threads, 1 to 4 × the cores (default: one per core).
    #[arg(long, value_parser = at_least_one, allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Keep the rows already in --out and run only the missing points (a preempted job
    /// continues where it stopped).
    #[arg(long)]
    pub resume: bool,
    /// With `merge`: accept missing indices (missing shards) instead of refusing them.
    #[arg(long)]
    pub allow_gaps: bool,
    /// Allow a CSV larger than 4 GB (its size is estimated before anything runs).
    #[arg(long, value_name = "GB", value_parser = positive, allow_hyphen_values = true)]
    pub max_output_gb: Option<f64>,
    /// Print no progress.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    if a.spec.as_os_str() == "merge" {
        return merge::merge(&a.files, &a.out, a.allow_gaps, ctx.json);
    }
    if !a.files.is_empty() {
        return Err(CliError::input("extra arguments after the sweep spec; did you mean 'elbow sweep merge FILES... --out FILE'?"));
    }
    if a.allow_gaps {
        return Err(CliError::input(
            "--allow-gaps goes with 'elbow sweep merge'",
        ));
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = a.threads.unwrap_or(cores);
    if threads > 4 * cores {
        return Err(CliError::input(format!(
            "--threads {threads}: must be at most 4 x the {cores} cores ({})",
            4 * cores
        )));
    }
    let shard = match &a.shard {
        Some(s) => elbow_scenario::sweep::parse_shard(s)?,
        None => elbow_scenario::sweep::slurm_shard()?.unwrap_or((0, 1)),
    };
    let plan = elbow_scenario::sweep::Plan::read(&a.spec, ctx.arm_given.then_some(&ctx.arm))?;
    run::run(
        &plan,
        &run::Settings {
            out: a.out.clone(),
            shard,
            threads,
            resume: a.resume,
            max_output_gb: a.max_output_gb.unwrap_or(4.0),
            quiet: a.quiet,
            json: ctx.json,
        },
    )
}
