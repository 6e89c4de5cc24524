//! `elbow sysid --plots DIR`: per run and joint, the measured torque against the fitted
//! model's prediction `Y θ`, and the residual `τ_measured − Y θ` (the error the report's RMS
//! summarises; not centred), as `DIR/RUN-shoulder.{svg,png}` and `DIR/RUN-elbow.{svg,png}`.

use crate::error::{CliError, CliResult};
use elbow::sysid::{torque, Fit, Samples};
use elbow_draw::plot::{decimate, draw_chart, Chart, Series};
use elbow_draw::theme::PALETTE;
use elbow_draw::{render, Format, PLOT_SIZE};
use elbow_scenario::output::OutputDir;
use elbow_scenario::sysid::Identified;
use std::path::Path;

/// Points per curve: enough for a 800-pixel-wide picture, peaks kept.
const MAX_POINTS: usize = 2000;

/// The charts of one run: `(file stem, chart)` per joint.
fn run_charts(s: &Samples, fit: &Fit, kind: &str) -> Vec<(String, Chart)> {
    let predicted: Vec<[f64; 2]> = (0..s.len())
        .map(|i| torque(&fit.known, &fit.theta, s.q[i], s.qd[i], s.qdd[i]))
        .collect();
    let t0 = s.time.first().copied().unwrap_or(0.0);
    ["shoulder", "elbow"]
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let curve = |name: &str, color: usize, dashed: bool, y: &dyn Fn(usize) -> f64| {
                let points: Vec<[f64; 2]> = (0..s.len()).map(|i| [s.time[i] - t0, y(i)]).collect();
                Series {
                    name: name.into(),
                    points: decimate(&points, MAX_POINTS),
                    color: PALETTE[color],
                    dashed,
                }
            };
            let chart = Chart {
                title: format!(
                    "{} ({kind} run): {joint} torque, measured and fitted",
                    s.name
                ),
                x_label: "t (s)".into(),
                y_label: "torque (N m)".into(),
                series: vec![
                    curve("measured (filtered)", 0, false, &|i| s.tau[i][j]),
                    curve("predicted Y θ", 1, true, &|i| predicted[i][j]),
                    curve("residual", 2, false, &|i| s.tau[i][j] - predicted[i][j]),
                ],
                overlays: vec![],
                equal_aspect: false,
            };
            (format!("{}-{joint}", s.name), chart)
        })
        .collect()
}

/// The pictures' files, rendered before anything is written.
pub fn pictures(id: &Identified) -> CliResult<Vec<(String, Vec<u8>)>> {
    let runs = id
        .training
        .iter()
        .map(|s| (s, "training"))
        .chain(id.holdout.iter().map(|s| (s, "held-out")));
    let mut files = Vec::new();
    for (s, kind) in runs {
        for (stem, chart) in run_charts(s, &id.fit, kind) {
            for format in [Format::Svg, Format::Png] {
                let bytes = render(format, PLOT_SIZE.0, PLOT_SIZE.1, &|c| draw_chart(c, &chart))
                    .map_err(|e| CliError::input(format!("--plots: {e}")))?;
                files.push((format!("{stem}.{}", format.ext()), bytes));
            }
        }
    }
    Ok(files)
}

/// Write the pictures into `dir` (whole or not at all; the folder's manifest as for
/// `simulate --out`).
pub fn write(dir: &Path, files: &[(String, Vec<u8>)]) -> CliResult<()> {
    let mut out = OutputDir::claim(dir)?;
    for (rel, bytes) in files {
        out.put(rel, bytes)?;
    }
    out.commit()?;
    Ok(())
}
