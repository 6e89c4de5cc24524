//! `elbow sysid RUN.csv[.gz]... --arm BASE [--out fitted.toml] [--json] [--convention dfki|elbow]
//! [--model rigid|viscous|coulomb|rotor] [--holdout RUN...]` and `elbow sysid design`.
//!
//! Fits the arm's base parameters to measured runs (library: `elbow::sysid`): reads DFKI's
//! `trajectory.csv` columns (`time, pos_meas1, pos_meas2, vel_meas1, vel_meas2, tau_meas1,
//! tau_meas2`), plain or gzipped; preprocesses them with DFKI's evaluation protocol; fits
//! the richest model the runs identify (or `--model`); chooses a valid arm; writes it as an
//! arm file whose comments give the fit's figures; reports torque RMS errors per run and joint
//! for the training runs and the `--holdout` runs. `--json` prints:
//! `{"model", "convention", "preprocessing": {..., "runs": [{"name", "samples", "median_step",
//! "gaps"}]}, "fit": {"coulomb_speed", "coulomb_speed_candidates", "centred_runs",
//! "equal_runs", "condition_number", "singular_values", "rows"}, "base_parameters": [{"name",
//! "unit", "value", "std_error", "at_bound"}], "parameters": {...}, "choices": [...],
//! "warnings": [...], "rmse": {"training": [{"run", "shoulder", "elbow"}], "holdout": [...]}}`.
//! Nothing is written unless everything succeeded.

use crate::context::{finite, num, sig, Context};
use crate::error::{CliError, CliResult};
use elbow::sysid::arm::BaseArm;
use elbow::sysid::design::{design, DesignLimits, Excitation};
use elbow::sysid::report::base_parameters;
use elbow::sysid::{
    choose_arm, preprocess, rms_error, Convention, Fit, FitOptions, IdentifiedArm, Model,
    Preprocess, Run, Samples, SysidError,
};
use serde_json::{json, Value};
use std::io::Read;
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "Examples:\n  \
elbow sysid runs/*.csv.gz --arm base.toml --out fitted.toml\n  \
elbow sysid a.csv b.csv --holdout c.csv --arm base.toml --json\n  \
elbow sysid design --arm base.toml --out excitation.csv\n\n\
--arm gives what torques cannot tell: lengths, gravity, the masses (kept unless the fit \
contradicts them) and the gear ratios. Preprocessing: zero-phase Butterworth (order 3, cut-off \
0.02 of Nyquist) on rates and torques, accelerations from the angles, 100 samples dropped at \
each end (DFKI's evaluation protocol).";

#[derive(clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// Measured runs (CSV, optionally gzipped), or `design` for an excitation trajectory.
    #[arg(required = true, value_name = "RUN|design")]
    pub runs: Vec<PathBuf>,
    /// Where to write the fitted arm (TOML), or the designed trajectory (CSV).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// How the logs measure q1: `dfki` (from hanging) or `elbow` (from +x).
    #[arg(long, default_value = "dfki", value_parser = ["dfki", "elbow"])]
    pub convention: String,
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

/// The DFKI columns this command reads, in the order of a [`Run`]'s fields.
const COLUMNS: [&str; 7] = [
    "time",
    "pos_meas1",
    "pos_meas2",
    "vel_meas1",
    "vel_meas2",
    "tau_meas1",
    "tau_meas2",
];

/// Most bytes of a (decompressed) run: DFKI's runs are ~2 MB.
const MAX_RUN_BYTES: u64 = 1 << 30;

fn read_run(path: &Path) -> CliResult<Run> {
    let cannot =
        |e: &dyn std::fmt::Display| CliError::input(format!("cannot read {}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| cannot(&e))?;
    let mut text = String::new();
    let gz = path.to_string_lossy().ends_with(".gz");
    let reader: Box<dyn Read> = if gz {
        Box::new(flate2::read::GzDecoder::new(file))
    } else {
        Box::new(file)
    };
    reader
        .take(MAX_RUN_BYTES)
        .read_to_string(&mut text)
        .map_err(|e| cannot(&e))?;
    parse_run(path, &text)
}

fn parse_run(path: &Path, text: &str) -> CliResult<Run> {
    let name = path.display().to_string();
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = lines
        .next()
        .map_or(vec![], |(_, h)| h.split(',').map(str::trim).collect());
    let mut idx = [0usize; 7];
    for (k, col) in COLUMNS.iter().enumerate() {
        idx[k] = header.iter().position(|h| h == col).ok_or_else(|| {
            CliError::input(format!(
                "{name}: no column '{col}' (the header must name {})",
                COLUMNS.join(", ")
            ))
        })?;
    }
    let mut run = Run {
        name: run_name(path),
        ..Run::default()
    };
    for (line_no, line) in lines.filter(|(_, l)| !l.trim().is_empty()) {
        let cells: Vec<&str> = line.split(',').collect();
        let mut v = [0.0; 7];
        for (k, &i) in idx.iter().enumerate() {
            let cell = cells.get(i).map_or("", |c| c.trim());
            v[k] = cell.parse().map_err(|_| {
                CliError::input(format!(
                    "{name}:{}: column '{}' holds '{cell}', not a number",
                    line_no + 1,
                    COLUMNS[k]
                ))
            })?;
        }
        run.time.push(v[0]);
        run.q.push([v[1], v[2]]);
        run.qd.push([v[3], v[4]]);
        run.tau.push([v[5], v[6]]);
    }
    Ok(run)
}

fn run_name(path: &Path) -> String {
    let file = path.file_name().map_or_else(
        || path.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    );
    file.trim_end_matches(".gz")
        .trim_end_matches(".csv")
        .to_string()
}

fn load(paths: &[PathBuf], settings: &Preprocess) -> CliResult<Vec<Samples>> {
    paths
        .iter()
        .map(|p| {
            let run = read_run(p)?;
            preprocess(&run, settings).map_err(|e| CliError::input(format!("{}: {e}", p.display())))
        })
        .collect()
}

fn base_arm(ctx: &Context, a: &Args) -> CliResult<BaseArm> {
    if !ctx.arm_given {
        return Err(CliError::input(
            "elbow sysid needs --arm BASE: the lengths, gravity and masses that torques cannot tell (a preset name or an arm file)",
        ));
    }
    let arm = &ctx.arm;
    Ok(BaseArm {
        length: arm.lengths(),
        gravity: arm.gravity(),
        mass: [arm.link1().mass, arm.link2().mass],
        gear_ratio: a.gear.unwrap_or(arm.gear_ratio()),
    })
}

/// Fit `model`, or the richest model the runs identify.
fn fit_model(train: &[Samples], base: &BaseArm, model: Option<Model>) -> CliResult<Fit> {
    let models = match model {
        Some(m) => vec![m],
        None => vec![Model::Rotor, Model::Coulomb, Model::Viscous, Model::Rigid],
    };
    let mut last = None;
    for m in models {
        match elbow::sysid::fit(train, &FitOptions::new(m, base.known(0.01))) {
            Ok(f) => return Ok(f),
            Err(e @ SysidError::Unidentifiable { .. }) => last = Some(e),
            Err(e) => return Err(err(e)),
        }
    }
    Err(err(last.unwrap_or(SysidError::NoRuns)))
}

pub fn run(ctx: &Context, a: &Args) -> CliResult<()> {
    if a.runs.first().is_some_and(|p| p.as_os_str() == "design") {
        return run_design(ctx, a);
    }
    let base = base_arm(ctx, a)?;
    let convention = if a.convention == "elbow" {
        Convention::Elbow
    } else {
        Convention::Dfki
    };
    let settings = Preprocess {
        convention,
        ..Preprocess::default()
    };
    let model = a.model.as_deref().and_then(Model::parse);
    let train = load(&a.runs, &settings)?;
    let holdout = load(&a.holdout, &settings)?;
    let fit = fit_model(&train, &base, model)?;
    if fit.theta[2] < 0.0 || fit.theta[3] < 0.0 {
        return Err(CliError::input(format!(
            "the fitted gravity load has the wrong sign (m2 lc2 = {}, m1 lc1 + m2 l1 = {} kg m): are the logs in the {} convention? try --convention {}",
            sig(fit.theta[2]), sig(fit.theta[3]), a.convention, if a.convention == "dfki" { "elbow" } else { "dfki" }
        )));
    }
    let (arm, choices) = choose_arm(&fit, &base).map_err(err)?;
    let rmse = |runs: &[Samples]| -> Vec<Value> {
        runs.iter()
            .map(|s| {
                let e = rms_error(s, &fit.known, &fit.theta);
                json!({"run": s.name, "shoulder": e[0], "elbow": e[1]})
            })
            .collect()
    };
    let mut report = report_json(
        &fit,
        &arm,
        &choices,
        &train,
        a,
        rmse(&train),
        rmse(&holdout),
    );
    if a.leave_one_out {
        report["leave_one_run_out"] = leave_one_out(&train, &fit)?;
    }
    if let Some(out) = &a.out {
        elbow_scenario::output::write_file(out, fitted_toml(&arm, &report).as_bytes())?;
    }
    if ctx.json {
        ctx.print_json(&report);
    } else {
        print_text(&report, a.out.as_deref());
    }
    Ok(())
}

/// Per training run: the errors of the same model fitted on all the other runs.
fn leave_one_out(train: &[Samples], fit: &Fit) -> CliResult<Value> {
    if train.len() < 3 {
        return Err(CliError::input("--leave-one-out needs at least three runs"));
    }
    let held = elbow::sysid::leave_one_run_out(train, &FitOptions::new(fit.model, fit.known))
        .map_err(err)?;
    let mut mean = [0.0; 2];
    let rows: Vec<Value> = held
        .iter()
        .zip(train)
        .map(|((e, f), s)| {
            mean = [mean[0] + e[0] / held.len() as f64, mean[1] + e[1] / held.len() as f64];
            json!({"run": s.name, "shoulder": e[0], "elbow": e[1], "coulomb_speed": f.known.coulomb_speed})
        })
        .collect();
    Ok(json!({"runs": rows, "mean": {"shoulder": mean[0], "elbow": mean[1]}}))
}

fn warnings(arm: &IdentifiedArm) -> Vec<String> {
    let mut w = Vec::new();
    for (i, ic) in arm.com_inertia().iter().enumerate() {
        if *ic < 0.0 {
            w.push(format!(
                "link{}: inertia about the centre of mass J - m lc^2 = {} kg m^2 < 0: dynamically valid, not physically consistent",
                i + 1,
                sig(*ic)
            ));
        }
    }
    w
}

fn report_json(
    fit: &Fit,
    arm: &IdentifiedArm,
    choices: &[String],
    train: &[Samples],
    a: &Args,
    training: Vec<Value>,
    holdout: Vec<Value>,
) -> Value {
    let p = Preprocess::default();
    json!({
        "model": fit.model.name(),
        "convention": a.convention,
        "preprocessing": {
            "filter": "butterworth", "order": p.order, "cutoff": p.cutoff, "zero_phase": true,
            "filtered": ["qd", "tau"], "qdd": "F(d/dt F(d/dt q)) on the time stamps", "trim": p.trim,
            "runs": train.iter().map(|s| json!({"name": s.name, "samples": s.len(), "median_step": s.median_step, "gaps": s.gaps})).collect::<Vec<_>>(),
        },
        "fit": {
            "coulomb_speed": fit.known.coulomb_speed,
            "coulomb_speed_candidates": FitOptions::new(fit.model, fit.known).coulomb_speeds,
            "centred_runs": true, "equal_runs": true,
            "condition_number": fit.condition,
            "singular_values": &fit.singular_values[..fit.model.parameters()],
            "rows": fit.rows,
        },
        "base_parameters": base_parameters(fit).iter().map(|b| json!({"name": b.name, "unit": b.unit, "value": b.value, "std_error": b.std_error, "at_bound": b.at_bound})).collect::<Vec<_>>(),
        "parameters": {
            "gravity": arm.gravity,
            "link1": {"mass": arm.mass[0], "length": arm.length[0], "com": arm.com[0], "joint_inertia": arm.joint_inertia[0]},
            "link2": {"mass": arm.mass[1], "length": arm.length[1], "com": arm.com[1], "joint_inertia": arm.joint_inertia[1]},
            "friction": arm.friction, "coulomb": arm.coulomb, "coulomb_speed": arm.coulomb_speed,
            "rotor_inertia": arm.rotor_inertia, "gear_ratio": arm.gear_ratio,
        },
        "choices": choices,
        "warnings": warnings(arm),
        "rmse": {"training": training, "holdout": holdout},
    })
}

fn fitted_toml(arm: &IdentifiedArm, report: &Value) -> String {
    let mut s = String::from("# Fitted by `elbow sysid` (docs/sysid.md).\n");
    let fit = &report["fit"];
    s += &format!(
        "# model {}, Coulomb speed {} rad/s, condition number {}\n",
        report["model"].as_str().unwrap_or(""),
        fit["coulomb_speed"],
        sig(fit["condition_number"].as_f64().unwrap_or(f64::NAN))
    );
    s += "# base parameters (value ± standard error):\n";
    for b in report["base_parameters"].as_array().into_iter().flatten() {
        s += &format!(
            "#   {} = {} ± {} {}\n",
            b["name"].as_str().unwrap_or(""),
            sig(b["value"].as_f64().unwrap_or(f64::NAN)),
            sig(b["std_error"].as_f64().unwrap_or(f64::NAN)),
            b["unit"].as_str().unwrap_or("")
        );
    }
    for kind in ["training", "holdout"] {
        for r in report["rmse"][kind].as_array().into_iter().flatten() {
            s += &format!(
                "# torque RMS error, {kind} run {}: shoulder {} N m, elbow {} N m\n",
                r["run"].as_str().unwrap_or(""),
                sig(r["shoulder"].as_f64().unwrap_or(f64::NAN)),
                sig(r["elbow"].as_f64().unwrap_or(f64::NAN))
            );
        }
    }
    for c in report["choices"].as_array().into_iter().flatten() {
        s += &format!("# chosen, not identified: {}\n", c.as_str().unwrap_or(""));
    }
    let v2 = |v: [f64; 2]| format!("[{}, {}]", num(v[0]), num(v[1]));
    s += &format!("gravity = {}\nfriction = {}\ncoulomb = {}\ncoulomb_speed = {}\nrotor_inertia = {}\ngear_ratio = {}\n", num(arm.gravity), v2(arm.friction), v2(arm.coulomb), num(arm.coulomb_speed), v2(arm.rotor_inertia), v2(arm.gear_ratio));
    for i in 0..2 {
        s += &format!(
            "[link{}]\nmass = {}\nlength = {}\ncom = {}\njoint_inertia = {}\n",
            i + 1,
            num(arm.mass[i]),
            num(arm.length[i]),
            num(arm.com[i]),
            num(arm.joint_inertia[i])
        );
    }
    s
}

fn print_text(report: &Value, out: Option<&Path>) {
    let f = |v: &Value| sig(v.as_f64().unwrap_or(f64::NAN));
    println!(
        "model {} (Coulomb speed {} rad/s), condition number {}",
        report["model"].as_str().unwrap_or(""),
        f(&report["fit"]["coulomb_speed"]),
        f(&report["fit"]["condition_number"])
    );
    println!(
        "{:<24} {:>12} {:>11}  unit",
        "base parameter", "value", "std error"
    );
    for b in report["base_parameters"].as_array().into_iter().flatten() {
        let bound = if b["at_bound"].as_bool() == Some(true) {
            "  (at bound 0)"
        } else {
            ""
        };
        println!(
            "{:<24} {:>12} {:>11}  {}{bound}",
            b["name"].as_str().unwrap_or(""),
            f(&b["value"]),
            f(&b["std_error"]),
            b["unit"].as_str().unwrap_or("")
        );
    }
    println!("torque RMS error (N m)    shoulder  elbow");
    for kind in ["training", "holdout"] {
        for r in report["rmse"][kind].as_array().into_iter().flatten() {
            println!(
                "{kind:<8} {:<16} {:>8}  {:>6}",
                r["run"].as_str().unwrap_or(""),
                f(&r["shoulder"]),
                f(&r["elbow"])
            );
        }
    }
    if let Some(l) = report.get("leave_one_run_out") {
        for r in l["runs"].as_array().into_iter().flatten() {
            println!(
                "left out {:<16} {:>8}  {:>6}",
                r["run"].as_str().unwrap_or(""),
                f(&r["shoulder"]),
                f(&r["elbow"])
            );
        }
        println!(
            "left out (mean)          {:>8}  {:>6}",
            f(&l["mean"]["shoulder"]),
            f(&l["mean"]["elbow"])
        );
    }
    for c in report["choices"].as_array().into_iter().flatten() {
        println!("chosen: {}", c.as_str().unwrap_or(""));
    }
    for w in report["warnings"].as_array().into_iter().flatten() {
        println!("warning: {}", w.as_str().unwrap_or(""));
    }
    if let Some(out) = out {
        println!("wrote {}", out.display());
    }
}

fn run_design(ctx: &Context, a: &Args) -> CliResult<()> {
    if a.runs.len() > 1 {
        return Err(CliError::input(
            "elbow sysid design takes no runs; leave them out",
        ));
    }
    let base = base_arm(ctx, a)?;
    // The base arm is the prior whose torques must stay within the limits.
    let prior = IdentifiedArm {
        gear_ratio: base.gear_ratio,
        ..IdentifiedArm::from_arm(&ctx.arm)
    };
    let model =
        a.model
            .as_deref()
            .and_then(Model::parse)
            .unwrap_or(if base.gear_ratio == [1.0, 1.0] {
                Model::Coulomb
            } else {
                Model::Rotor
            });
    let limits = DesignLimits {
        center: [-std::f64::consts::FRAC_PI_2, 0.0],
        position: a.position,
        rate: a.rate,
        torque: a.torque,
        theta: prior.base_parameters(),
        base_frequency: a.frequency,
        harmonics: a.harmonics,
        samples: 400,
        iterations: a.iterations,
    };
    let x = design(&limits, &prior.known(), model, 1).map_err(err)?;
    if let Some(out) = &a.out {
        let csv = excitation_csv(&x, &prior, &limits, a);
        elbow_scenario::output::write_file(out, csv.as_bytes())?;
    }
    report_design(ctx, a, &x, model);
    Ok(())
}

/// The excitation sampled every 2 ms over one period, with the torques the prior arm needs:
/// `time,pos1,pos2,vel1,vel2,acc1,acc2,tau1,tau2` (q1 from hanging with `--convention dfki`).
fn excitation_csv(
    x: &Excitation,
    prior: &IdentifiedArm,
    limits: &DesignLimits,
    a: &Args,
) -> String {
    let mut csv = String::from("time,pos1,pos2,vel1,vel2,acc1,acc2,tau1,tau2\n");
    let dfki = a.convention == "dfki";
    for i in 0..=((1.0 / (a.frequency * 0.002)).round() as usize) {
        let t = 0.002 * i as f64;
        let (q, qd, qdd) = x.state(t);
        let tau = elbow::sysid::torque(&prior.known(), &limits.theta, q, qd, qdd);
        let q1 = if dfki {
            q[0] + std::f64::consts::FRAC_PI_2
        } else {
            q[0]
        };
        csv += &[t, q1, q[1], qd[0], qd[1], qdd[0], qdd[1], tau[0], tau[1]]
            .map(num)
            .join(",");
        csv.push('\n');
    }
    csv
}

/// `elbow sysid design`'s answer: the JSON of docs/sysid.md, or its text.
fn report_design(ctx: &Context, a: &Args, x: &Excitation, model: Model) {
    let report = json!({
        "model": model.name(), "harmonics": x.harmonics, "base_frequency": x.base_frequency,
        "center": x.center, "a": x.a.map(|r| r[..x.harmonics].to_vec()), "b": x.b.map(|r| r[..x.harmonics].to_vec()),
        "condition_number": x.condition,
        "peaks": {"position": x.peaks[0], "rate": x.peaks[1], "torque": x.peaks[2]},
    });
    if ctx.json {
        ctx.print_json(&report);
        return;
    }
    println!(
        "excitation: {} harmonics at {} Hz, model {}",
        x.harmonics,
        sig(x.base_frequency),
        model.name()
    );
    println!(
        "condition number of the base regressor over one period: {}",
        sig(x.condition)
    );
    println!(
        "peaks |q - centre| {:?} rad, |qd| {:?} rad/s, |tau| {:?} N m",
        x.peaks[0].map(sig),
        x.peaks[1].map(sig),
        x.peaks[2].map(sig)
    );
    if let Some(out) = &a.out {
        println!("wrote {}", out.display());
    }
}
