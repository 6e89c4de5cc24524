//! From logs to a fitted arm, as every front end runs it (the CLI's `elbow sysid`, Python's
//! `elbow.identify`): read the logs ([`crate::log`]), check them against the base arm,
//! preprocess, fit the richest model the runs identify, choose a valid arm, and the report
//! (the `--json` shape of docs/sysid.md) and arm file that say how well it fits.
//!
//! The base arm gives what torques cannot tell (lengths, gravity, masses, gear ratios) and
//! which joints are driven; the data must not contradict it: a passive joint (`actuated`)
//! carries no measured torque, a driven one has a torque column, and no measured torque
//! exceeds the arm's `torque_limit`.

use crate::error::{Error, Result};
use crate::log::{read_log, ColumnMap, Log};
use crate::source::Source;
use crate::text::{num, sig};
use elbow::sysid::arm::BaseArm;
use elbow::sysid::report::base_parameters;
use elbow::sysid::{
    choose_arm, preprocess, rms_error, Convention, Fit, FitOptions, IdentifiedArm, Model,
    Preprocess, Samples, SysidError,
};
use elbow::Arm;
use serde_json::{json, Value};
use std::path::PathBuf;

/// How to identify.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// The logs' angle convention; `None`: each log's own (DFKI's for DFKI's columns,
    /// elbow's for elbow's timeseries).
    pub convention: Option<Convention>,
    /// The terms to fit; `None`: the richest the runs identify.
    pub model: Option<Model>,
    /// Where the quantities are in the logs.
    pub columns: ColumnMap,
    /// Gear ratios overriding the base arm's.
    pub gear: Option<[f64; 2]>,
    /// Also fit once per training run on all the others (`"leave_one_run_out"`).
    pub leave_one_out: bool,
}

/// A fitted arm with its report.
#[derive(Debug, Clone)]
pub struct Identified {
    /// The fitted arm in the identification's terms.
    pub arm: IdentifiedArm,
    /// The fit (θ, its figures).
    pub fit: Fit,
    /// The report: docs/sysid.md's `--json` shape.
    pub report: Value,
    /// The preprocessed training runs.
    pub training: Vec<Samples>,
    /// The preprocessed held-out runs.
    pub holdout: Vec<Samples>,
    /// The base arm's driven joints and torque limits, carried into the fitted arm.
    actuated: [bool; 2],
    torque_limit: Option<[f64; 2]>,
}

fn err(e: SysidError) -> Error {
    Error::input(e.to_string())
}

fn convention_name(c: Convention) -> &'static str {
    match c {
        Convention::Dfki => "dfki",
        Convention::Elbow => "elbow",
    }
}

/// Fit the base arm's parameters to the `runs` (logs read through `source`), evaluating the
/// `holdout` runs too. Errors (bad input, one line each): a log that cannot be read or lacks
/// a column, NaN rows, non-increasing time, a run too short, logs in the other convention
/// (the fitted gravity load has the wrong sign), a base arm the data contradict, runs that
/// identify nothing.
pub fn identify(
    source: &dyn Source,
    runs: &[PathBuf],
    holdout: &[PathBuf],
    base_arm: &Arm,
    o: &Options,
) -> Result<Identified> {
    let base = BaseArm {
        length: base_arm.lengths(),
        gravity: base_arm.gravity(),
        mass: [base_arm.link1().mass, base_arm.link2().mass],
        gear_ratio: o.gear.unwrap_or(base_arm.gear_ratio()),
    };
    let (train, conventions) = load(source, runs, base_arm, o)?;
    let (held, _) = load(source, holdout, base_arm, o)?;
    let fit = fit_model(&train, &base, o.model)?;
    let convention = match o.convention {
        Some(c) => convention_name(c),
        None if conventions.iter().all(|&c| c == conventions[0]) => convention_name(conventions[0]),
        None => "mixed",
    };
    if fit.theta[2] < 0.0 || fit.theta[3] < 0.0 {
        let other = if convention == "dfki" {
            "elbow"
        } else {
            "dfki"
        };
        return Err(Error::input(format!(
            "the fitted gravity load has the wrong sign (m2 lc2 = {}, m1 lc1 + m2 l1 = {} kg m): are the logs in the {convention} convention? try --convention {other}",
            sig(fit.theta[2]), sig(fit.theta[3])
        )));
    }
    let (arm, choices) = choose_arm(&fit, &base).map_err(err)?;
    let mut report = report_json(&fit, &arm, &choices, &train, &conventions, convention);
    report["rmse"] = json!({"training": rmse(&train, &fit), "holdout": rmse(&held, &fit)});
    if o.leave_one_out {
        report["leave_one_run_out"] = leave_one_out(&train, &fit)?;
    }
    Ok(Identified {
        arm,
        fit,
        report,
        training: train,
        holdout: held,
        actuated: base_arm.actuated(),
        torque_limit: base_arm.torque_limit(),
    })
}

/// Read, check and preprocess logs; each one's convention.
fn load(
    source: &dyn Source,
    paths: &[PathBuf],
    arm: &Arm,
    o: &Options,
) -> Result<(Vec<Samples>, Vec<Convention>)> {
    let mut out = (Vec::new(), Vec::new());
    for p in paths {
        let log = read_log(source, p, &o.columns)?;
        check_joints(&log, arm)?;
        let convention = o.convention.unwrap_or(log.layout.convention());
        let settings = Preprocess {
            convention,
            ..Preprocess::default()
        };
        let s = preprocess(&log.run, &settings)
            .map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
        out.0.push(s);
        out.1.push(convention);
    }
    Ok(out)
}

/// The largest measured torque on a passive joint that still counts as none: the current
/// sensor's noise (DFKI's quantum is 0.003 N m) and a little crosstalk.
const PASSIVE_RMS: f64 = 0.02;

/// The measured torques must not contradict the base arm's joints.
fn check_joints(log: &Log, arm: &Arm) -> Result<()> {
    let run = &log.run;
    let joint = ["shoulder (joint 1)", "elbow (joint 2)"];
    let rms = |j: usize| {
        (run.tau.iter().map(|t| t[j] * t[j]).sum::<f64>() / run.tau.len().max(1) as f64).sqrt()
    };
    let driven = arm.actuated();
    for j in 0..2 {
        if driven[j] && log.zero_torque[j] {
            return Err(Error::input(format!(
                "{}: the column map gives the {} no torque (tau{}=0), but the base arm drives it: map its torque column, or make it passive in the base arm (actuated = [{}, {}])",
                run.name, joint[j], j + 1, j != 0, j != 1
            )));
        }
        let (own, other) = (rms(j), rms(1 - j));
        if !driven[j] && own > PASSIVE_RMS.max(0.05 * other) {
            return Err(Error::input(format!(
                "{}: the base arm's {} is passive, but the run measures torque on it (RMS {} N m, the other joint {} N m): drive it in the base arm (actuated = [true, true]) or give the arm these runs were measured on",
                run.name, joint[j], sig(own), sig(other)
            )));
        }
        if let Some(limit) = arm.torque_limit() {
            let peak = run.tau.iter().map(|t| t[j].abs()).fold(0.0, f64::max);
            // 10 %: a measured current overshoots a saturated command a little.
            if peak > 1.1 * limit[j] {
                return Err(Error::input(format!(
                    "{}: the {} measures |tau| = {} N m, beyond the base arm's torque_limit {} N m: raise torque_limit in the base arm",
                    run.name, joint[j], sig(peak), sig(limit[j])
                )));
            }
        }
    }
    Ok(())
}

/// Fit `model`, or the richest model the runs identify.
fn fit_model(train: &[Samples], base: &BaseArm, model: Option<Model>) -> Result<Fit> {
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

fn rmse(runs: &[Samples], fit: &Fit) -> Vec<Value> {
    runs.iter()
        .map(|s| {
            let e = rms_error(s, &fit.known, &fit.theta);
            json!({"run": s.name, "shoulder": e[0], "elbow": e[1]})
        })
        .collect()
}

/// Per training run: the errors of the same model fitted on all the other runs.
fn leave_one_out(train: &[Samples], fit: &Fit) -> Result<Value> {
    if train.len() < 3 {
        return Err(Error::input("--leave-one-out needs at least three runs"));
    }
    let held = elbow::sysid::leave_one_run_out(train, &FitOptions::new(fit.model, fit.known))
        .map_err(err)?;
    let mut mean = [0.0; 2];
    let rows: Vec<Value> = held
        .iter()
        .zip(train)
        .map(|((e, f), s)| {
            mean = [mean[0] + e[0] / held.len() as f64, mean[1] + e[1] / held.len() as f64];
            json!({"run": s.name, "shoulder": e[0], "elbow": e[1], "coulomb_speed": f.known.coulomb_speed, "coulomb_time": f.known.coulomb_time})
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
    conventions: &[Convention],
    convention: &str,
) -> Value {
    let p = Preprocess::default();
    let runs: Vec<Value> = train.iter().zip(conventions).map(|(s, c)| json!({"name": s.name, "samples": s.len(), "median_step": s.median_step, "gaps": s.gaps, "convention": convention_name(*c)})).collect();
    json!({
        "model": fit.model.name(),
        "convention": convention,
        "preprocessing": {
            "filter": "butterworth", "order": p.order, "cutoff": p.cutoff, "zero_phase": true,
            "filtered": ["qd", "tau"], "qdd": "F(d/dt F(d/dt q)) on the time stamps", "trim": p.trim,
            "runs": runs,
        },
        "fit": {
            "coulomb_speed": fit.known.coulomb_speed,
            "coulomb_speed_candidates": FitOptions::new(fit.model, fit.known).coulomb_speeds,
            "coulomb_time": fit.known.coulomb_time,
            "coulomb_time_candidates": FitOptions::new(fit.model, fit.known).coulomb_times,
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
            "friction": arm.friction, "coulomb": arm.coulomb, "coulomb_speed": arm.coulomb_speed, "coulomb_time": arm.coulomb_time,
            "rotor_inertia": arm.rotor_inertia, "gear_ratio": arm.gear_ratio,
        },
        "choices": choices,
        "warnings": warnings(arm),
    })
}

impl Identified {
    /// The fitted arm as an [`Arm`], with the base arm's driven joints and torque limits.
    pub fn to_arm(&self) -> Result<Arm> {
        Ok(self
            .arm
            .to_arm()?
            .with_torque_limits(self.torque_limit)?
            .with_actuated(self.actuated)?)
    }

    /// The arm file (TOML, loadable wherever an arm is), its comments giving the fit's
    /// figures.
    pub fn to_toml(&self) -> String {
        let (arm, report) = (&self.arm, &self.report);
        let mut s = String::from("# Fitted by `elbow sysid` (docs/sysid.md).\n");
        let fit = &report["fit"];
        let f = |v: &Value| sig(v.as_f64().unwrap_or(f64::NAN));
        let text = |v: &Value| v.as_str().unwrap_or("").to_string();
        s += &format!(
            "# model {}, Coulomb speed {} rad/s, Coulomb time {} s, condition number {}\n",
            text(&report["model"]),
            fit["coulomb_speed"],
            fit["coulomb_time"],
            f(&fit["condition_number"])
        );
        s += "# base parameters (value ± standard error):\n";
        for b in report["base_parameters"].as_array().into_iter().flatten() {
            s += &format!(
                "#   {} = {} ± {} {}\n",
                text(&b["name"]),
                f(&b["value"]),
                f(&b["std_error"]),
                text(&b["unit"])
            );
        }
        for kind in ["training", "holdout"] {
            for r in report["rmse"][kind].as_array().into_iter().flatten() {
                s += &format!(
                    "# torque RMS error, {kind} run {}: shoulder {} N m, elbow {} N m\n",
                    text(&r["run"]),
                    f(&r["shoulder"]),
                    f(&r["elbow"])
                );
            }
        }
        for c in report["choices"].as_array().into_iter().flatten() {
            s += &format!("# chosen, not identified: {}\n", text(c));
        }
        let v2 = |v: [f64; 2]| format!("[{}, {}]", num(v[0]), num(v[1]));
        s += &format!("gravity = {}\nfriction = {}\ncoulomb = {}\ncoulomb_speed = {}\nrotor_inertia = {}\ngear_ratio = {}\n", num(arm.gravity), v2(arm.friction), v2(arm.coulomb), num(arm.coulomb_speed), v2(arm.rotor_inertia), v2(arm.gear_ratio));
        if arm.coulomb_time != 0.0 {
            s += &format!("coulomb_time = {}\n", num(arm.coulomb_time));
        }
        if let Some(limit) = self.torque_limit {
            s += &format!("torque_limit = {}\n", v2(limit));
        }
        if self.actuated != [true, true] {
            s += &format!("actuated = [{}, {}]\n", self.actuated[0], self.actuated[1]);
        }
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
}
