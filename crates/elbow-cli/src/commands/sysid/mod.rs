//! `elbow sysid RUN.csv[.gz]... --arm BASE [--out fitted.toml] [--json] [--convention dfki|elbow]
//! [--model rigid|viscous|coulomb|rotor] [--holdout RUN...] [--columns MAP] [--plots DIR]` and
//! `elbow sysid design`.
//!
//! Fits the arm's base parameters to measured runs: the pipeline is `elbow_scenario::sysid`
//! (shared with Python's `elbow.identify`), the mathematics `elbow::sysid`. This file reads
//! the arguments, writes the arm file and the pictures, and prints the report (docs/sysid.md
//! gives its `--json` shape). Nothing is written unless everything succeeded.

mod design;
mod plots;
mod report;

use crate::context::{finite, Context};
use crate::error::{CliError, CliResult};
use elbow::sysid::arm::BaseArm;
use elbow::sysid::{Convention, Model, SysidError};
use elbow_scenario::log::ColumnMap;
use elbow_scenario::sysid::{identify, Options};
use elbow_scenario::FileSystem;
use std::path::PathBuf;

const AFTER_HELP: &str = "Examples:\n  \
elbow sysid runs/*.csv.gz --arm base.toml --out fitted.toml\n  \
elbow sysid a.csv b.csv --holdout c.csv --arm base.toml --json\n  \
elbow sysid log.csv --columns t=stamp,q1=j1,q2=j2,qd1=w1,qd2=w2,tau1=u1,tau2=u2 --arm base.toml\n  \
elbow sysid design --arm base.toml --out excitation.csv\n\n\
--arm gives what torques cannot tell: lengths, gravity, the masses (kept unless the fit \
contradicts them), the gear ratios, which joints are driven and their torque limits. \
Preprocessing: zero-phase Butterworth (order 3, cut-off 0.02 of Nyquist) on rates and \
torques, accelerations from the angles, 100 samples dropped at each end (DFKI's evaluation \
protocol).";

#[derive(clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// Measured runs (CSV, optionally gzipped), or `design` for an excitation trajectory.
    #[arg(required = true, value_name = "RUN|design")]
    pub runs: Vec<PathBuf>,
    /// Where to write the fitted arm (TOML), or the designed trajectory (CSV).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// How the logs measure q1: `dfki` (from hanging) or `elbow` (from +x). Default: each
    /// log's own (DFKI's columns: dfki; elbow's timeseries: elbow).
    #[arg(long, value_parser = ["dfki", "elbow"])]
    pub convention: Option<String>,
    /// The terms to fit (default: the richest the runs identify).
    #[arg(long, value_parser = ["rigid", "viscous", "coulomb", "rotor"])]
    pub model: Option<String>,
    /// Runs to evaluate but not fit.
    #[arg(long, num_args = 1.., value_name = "RUN")]
    pub holdout: Vec<PathBuf>,
    /// Also fit once per run on all the others and report each left-out run's errors
    /// (`"leave_one_run_out"` in the JSON).
    #[arg(long)]
    pub leave_one_out: bool,
    /// Where the quantities are in the logs: `KEY=COLUMN,...` with keys t, q1, q2, qd1, qd2,
    /// tau1, tau2 (unmapped keys keep DFKI's or elbow's names; `tau1=0`: no torque column,
    /// for a passive joint).
    #[arg(long, value_name = "MAP", value_parser = column_map)]
    pub columns: Option<Box<ColumnMap>>,
    /// Draw measured against predicted torque and the residuals per run and joint into DIR.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    /// Gear ratios n1,n2 of the rotors (signed), overriding the base arm's `gear_ratio`.
    #[arg(long, value_name = "N1,N2", allow_hyphen_values = true, value_parser = pair)]
    pub gear: Option<[f64; 2]>,
    /// design: harmonics per joint.
    #[arg(long, default_value_t = 5)]
    pub harmonics: usize,
    /// design: base frequency (Hz).
    #[arg(long, default_value_t = 0.1, value_parser = finite)]
    pub frequency: f64,
    /// design: largest excursion from hanging per joint (rad).
    #[arg(long, default_value = "1.5,1.5", value_parser = pair)]
    pub position: [f64; 2],
    /// design: largest rate per joint (rad/s).
    #[arg(long, default_value = "6,6", value_parser = pair)]
    pub rate: [f64; 2],
    /// design: largest torque per joint (N m), predicted with the base arm.
    #[arg(long, default_value = "3,3", value_parser = pair)]
    pub torque: [f64; 2],
    /// design: optimiser iterations.
    #[arg(long, default_value_t = 3000)]
    pub iterations: usize,
}

/// `--columns`, boxed: a map is seven names, too large to sit in the command enum.
fn column_map(s: &str) -> Result<Box<ColumnMap>, String> {
    ColumnMap::parse(s).map(Box::new)
}

fn pair(s: &str) -> Result<[f64; 2], String> {
    let v: Vec<&str> = s.split(',').collect();
    match v[..] {
        [a, b] => Ok([finite(a)?, finite(b)?]),
        _ => Err(format!("'{s}': give two numbers A,B")),
    }
}

fn err(e: SysidError) -> CliError {
    CliError::input(e.to_string())
}

fn needs_arm(ctx: &Context) -> CliResult<()> {
    if ctx.arm_given {
        Ok(())
    } else {
        Err(CliError::input(
            "elbow sysid needs --arm BASE: the lengths, gravity and masses that torques cannot tell (a preset name or an arm file)",
        ))
    }
}

fn base_arm(ctx: &Context, a: &Args) -> CliResult<BaseArm> {
    needs_arm(ctx)?;
    let arm = &ctx.arm;
    Ok(BaseArm {
        length: arm.lengths(),
        gravity: arm.gravity(),
        mass: [arm.link1().mass, arm.link2().mass],
        gear_ratio: a.gear.unwrap_or(arm.gear_ratio()),
    })
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    if a.runs.first().is_some_and(|p| p.as_os_str() == "design") {
        return design::run_design(ctx, a);
    }
    needs_arm(ctx)?;
    let options = Options {
        convention: a.convention.as_deref().map(|c| {
            if c == "elbow" {
                Convention::Elbow
            } else {
                Convention::Dfki
            }
        }),
        model: a.model.as_deref().and_then(Model::parse),
        columns: a.columns.as_deref().cloned().unwrap_or_default(),
        gear: a.gear,
        leave_one_out: a.leave_one_out,
    };
    let id = identify(&FileSystem, &a.runs, &a.holdout, &ctx.arm, &options)?;
    let pictures = a.plots.as_ref().map(|_| plots::pictures(&id)).transpose()?;
    if let Some(out) = &a.out {
        elbow_scenario::output::write_file(out, id.to_toml().as_bytes())?;
    }
    if let (Some(dir), Some(files)) = (&a.plots, &pictures) {
        plots::write(dir, files)?;
    }
    if ctx.json {
        ctx.print_json(&id.report);
    } else {
        report::print_text(&id.report, a.out.as_deref());
    }
    Ok(())
}
