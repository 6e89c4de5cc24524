//! `elbow sysid`'s text answer, from the report (docs/sysid.md's `--json` shape).

use crate::context::sig;
use serde_json::Value;
use std::path::Path;

pub fn print_text(report: &Value, out: Option<&Path>) {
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
