//! `elbow sysid design`: an excitation trajectory minimising the base regressor's condition
//! number (library: `elbow::sysid::design`), written as CSV, reported as docs/sysid.md says.

use super::{base_arm, err, Args};
use crate::context::{num, sig, Context};
use crate::error::{CliError, CliResult};
use elbow::sysid::design::{design, DesignLimits, Excitation};
use elbow::sysid::{IdentifiedArm, Model};
use serde_json::json;

pub fn run_design(ctx: &Context, a: &Args) -> CliResult<()> {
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
    let dfki = a.convention.as_deref() != Some("elbow");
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
