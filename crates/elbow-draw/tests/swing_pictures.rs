//! The pictures of an underactuated run, checked on their pixels: the strobe figure draws
//! one pose per instant of `strobe::pose_times`, fading older ones, with passive joints
//! marked; the phase portrait's markers sit where the plot's own scale puts the start and the
//! equilibrium; the energy plot's target line lies on the row of the upright energy.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::lqr::{design, Weights, UPRIGHT};
use elbow::underactuated::{SwingUp, SwingUpGains};
use elbow::{simulate, Arm, Outcome, RunOptions, Sample, SimConfig, SimSetup, State};
use elbow_draw::canvas::{Raster, Svg};
use elbow_draw::plot::{self, Overlay};
use elbow_draw::theme::{LINKS, PALETTE};
use elbow_draw::{figures, strobe};
use std::f64::consts::{FRAC_PI_2, PI};

/// Drake's acrobot (passive shoulder) swung up from 0.1 rad off hanging, as
/// `scenarios/acrobot-swingup.toml`, every 10th millisecond recorded.
fn acrobot_swing_up() -> (Arm, Vec<Sample>) {
    let arm = Arm::spong_acrobot()
        .with_actuated([false, true])
        .unwrap()
        .with_friction([0.1, 0.1])
        .unwrap()
        .with_torque_limits(Some([20.0, 20.0]))
        .unwrap();
    let w = Weights::for_arm(&arm, [10.0, 10.0, 1.0, 1.0], &[1.0]).unwrap();
    let lqr = design(&arm, UPRIGHT, &w, None).unwrap();
    let mut ctl = SwingUp::new(&arm, lqr, SwingUpGains::for_arm(&arm)).unwrap();
    let mut rec: Vec<Sample> = Vec::new();
    let setup = SimSetup {
        arm: arm.clone(),
        config: SimConfig {
            duration: 10.0,
            record_every: 10,
            ..SimConfig::default()
        },
        controller: Box::new(&mut ctl),
        environments: Vec::new(),
        initial: State::new([-FRAC_PI_2 + 0.1, -0.1], [0.0, 0.02]),
    };
    let r = simulate(setup, &mut rec, RunOptions::default()).unwrap();
    assert!(matches!(r.outcome, Outcome::Completed), "{:?}", r.outcome);
    let last = rec.last().unwrap().state;
    // Balanced upright, one turn on: q1 = π/2 + 2π (so only wrapped angles close the orbit).
    assert!(
        (last.q[0] - FRAC_PI_2 - 2.0 * PI).abs() < 1e-2 && last.q[1].abs() < 1e-2,
        "the run ends balanced upright: {last:?}"
    );
    (arm, rec)
}

/// RGB of the pixel nearest `p`.
fn pixel(r: &Raster, p: [f64; 2]) -> [u8; 3] {
    let (w, _) = r.dims();
    let (x, y) = (p[0].round() as usize, p[1].round() as usize);
    let i = (y * w as usize + x) * 4;
    let d = r.rgba();
    [d[i], d[i + 1], d[i + 2]]
}

fn near(a: [u8; 3], b: [u8; 3], tol: i32) -> bool {
    (0..3).all(|k| (a[k] as i32 - b[k] as i32).abs() <= tol)
}

/// A run turning link 1 steadily through 5.8 rad with link 2 straight: the 30 poses fall 0.2
/// rad apart, so each pose's link 1 crosses the circle of radius l1/2 on its own.
fn steady_turn(arm: &Arm) -> Vec<Sample> {
    (0..=1000)
        .map(|i| {
            let t = i as f64 * 0.01;
            let q = [0.58 * t, 0.0];
            Sample {
                t,
                state: State::new(q, [0.58, 0.0]),
                tip: elbow::forward_kinematics(arm, q).tip,
                ..Sample::default()
            }
        })
        .collect()
}

#[test]
fn the_strobe_draws_one_fading_pose_per_instant() {
    let arm = Arm::default();
    let samples = steady_turn(&arm);
    let times = strobe::pose_times(&samples);
    assert_eq!(times.len(), strobe::POSES);
    assert!((20..=40).contains(&strobe::POSES));
    assert_eq!(times[0], 0.0);
    assert_eq!(*times.last().unwrap(), 10.0);
    let (w, h) = strobe::SIZE;
    let mut r = Raster::new(w, h).unwrap();
    strobe::draw_strobe(&mut r, &arm, None, &samples);
    let v = strobe::view(&arm, w as f64, h as f64);
    // Walk the circle of radius l1/2 and count the runs of non-white pixels: one per pose.
    let n = 7200;
    let inked: Vec<bool> = (0..n)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / n as f64;
            pixel(&r, v.px([0.5 * a.cos(), 0.5 * a.sin()])) != [255, 255, 255]
        })
        .collect();
    let runs = (0..n)
        .filter(|&k| inked[k] && !inked[(k + n - 1) % n])
        .count();
    assert_eq!(runs, strobe::POSES, "poses crossing r = l1/2");
    // Each pose is link 1's blue at its own alpha over white: the oldest faintest.
    for (i, t) in times.iter().enumerate() {
        let q1 = 0.58 * t;
        let c = pixel(&r, v.px([0.5 * q1.cos(), 0.5 * q1.sin()]));
        let a = strobe::pose_alpha(i, times.len()) as f64 / 255.0;
        let want = [0, 1, 2].map(|k| {
            let l = [LINKS[0].0, LINKS[0].1, LINKS[0].2][k] as f64;
            (a * l + (1.0 - a) * 255.0).round() as u8
        });
        assert!(
            near(c, want, 4),
            "pose {i} at t = {t}: {c:?}, want {want:?}"
        );
    }
    assert_eq!(strobe::pose_alpha(0, 30), strobe::OLDEST_ALPHA);
    assert_eq!(strobe::pose_alpha(29, 30), 255);
    // A run shorter than POSES samples shows each sample once.
    assert_eq!(strobe::pose_times(&samples[..7]).len(), 7);
}

#[test]
fn the_strobe_of_an_acrobot_marks_the_passive_shoulder_in_every_pose() {
    let (acrobot, samples) = acrobot_swing_up();
    let hex =
        |c: elbow_draw::canvas::Color| format!("stroke=\"#{:02x}{:02x}{:02x}\"", c.0, c.1, c.2);
    for (arm, passive) in [
        (acrobot.clone(), strobe::POSES),
        (acrobot.clone().with_actuated([true, true]).unwrap(), 0),
    ] {
        let mut c = Svg::new(640.0, 640.0);
        let labels = strobe::draw_strobe(&mut c, &arm, None, &samples);
        let svg = c.finish();
        // Link 1 of every pose, one line each.
        let lines = |c| {
            svg.lines()
                .filter(|l| l.starts_with("<polyline") && l.contains(&hex(c)))
                .count()
        };
        assert_eq!(lines(LINKS[0]), strobe::POSES);
        // A passive joint is a dashed ink ring (the reach circle is dashed too, but grey).
        let rings = svg
            .lines()
            .filter(|l| l.starts_with("<circle") && l.contains("stroke-dasharray"))
            .filter(|l| l.contains(&hex(elbow_draw::theme::INK)))
            .count();
        assert_eq!(
            rings,
            passive,
            "dashed rings with the arm {:?}",
            arm.actuated()
        );
        let noted = labels.iter().any(|l| l.text.contains("passive joint 1"));
        assert_eq!(noted, passive > 0);
        // Older poses fainter: the opacities of link 1's lines rise to opaque.
        let alphas: Vec<f64> = svg
            .lines()
            .filter(|l| l.starts_with("<polyline") && l.contains(&hex(LINKS[0])))
            .map(|l| {
                l.split("stroke-opacity=\"")
                    .nth(1)
                    .map_or(1.0, |s| s[..s.find('"').unwrap()].parse().unwrap())
            })
            .collect();
        assert!(alphas.windows(2).all(|w| w[0] <= w[1]), "{alphas:?}");
        assert!(
            alphas[0] < 0.25 && alphas[alphas.len() - 1] == 1.0,
            "{alphas:?}"
        );
    }
    // The strobe is one of the run's pictures.
    let files = elbow_draw::render_run(&acrobot, None, &samples, None, "acrobot").unwrap();
    for want in ["plots/strobe.png", "plots/strobe.svg"] {
        assert!(files.iter().any(|f| f.path == want), "{want}");
    }
}

#[test]
fn the_phase_portrait_marks_start_and_equilibrium_where_the_scale_puts_them() {
    let (_, samples) = acrobot_swing_up();
    let chart = figures::phase_chart_about(&samples, Some(UPRIGHT));
    // Every angle drawn is wrapped into (−π, π], and no piece of a curve jumps across.
    for s in &chart.series {
        assert!(s.points.iter().all(|p| p[0] > -PI && p[0] <= PI));
        assert!(s.points.windows(2).all(|w| (w[1][0] - w[0][0]).abs() < PI));
    }
    // One legend entry per joint however many pieces.
    let named: Vec<&str> = chart
        .series
        .iter()
        .map(|s| s.name.as_str())
        .filter(|n| !n.is_empty())
        .collect();
    assert_eq!(named, ["joint 1", "joint 2"]);
    let (w, h) = (800u32, 480u32);
    let scale = plot::chart_scale(&chart, w as f64, h as f64);
    let mut r = Raster::new(w, h).unwrap();
    plot::draw_chart(&mut r, &chart);
    let x0 = samples[0].state;
    let rgb = |c: elbow_draw::canvas::Color| [c.0, c.1, c.2];
    for j in 0..2 {
        let start = scale.px([elbow::angles::wrap_angle(x0.q[j]), x0.qd[j]]);
        assert!(near(pixel(&r, start), rgb(PALETTE[j]), 8), "start {j}");
        let eq = scale.px([UPRIGHT[j], 0.0]);
        assert!(near(pixel(&r, eq), rgb(PALETTE[j]), 8), "equilibrium {j}");
        // The balanced end of the orbit is on the equilibrium.
        let end = chart
            .series
            .iter()
            .rfind(|s| s.color == PALETTE[j])
            .and_then(|s| s.points.last())
            .unwrap();
        assert!(
            (end[0] - UPRIGHT[j]).abs() < 1e-2 && end[1].abs() < 1e-2,
            "{end:?}"
        );
    }
    // A marker drawn anywhere else would fail: a pixel 20 px off the start is not the marker.
    let off = scale.px([elbow::angles::wrap_angle(x0.q[0]), x0.qd[0]]);
    assert!(!near(
        pixel(&r, [off[0] + 20.0, off[1] - 20.0]),
        rgb(PALETTE[0]),
        8
    ));
}

#[test]
fn the_energy_plot_draws_the_upright_energy_on_its_own_scale() {
    let (arm, samples) = acrobot_swing_up();
    let w = Weights::for_arm(&arm, [10.0, 10.0, 1.0, 1.0], &[1.0]).unwrap();
    let target = SwingUp::new(
        &arm,
        design(&arm, UPRIGHT, &w, None).unwrap(),
        SwingUpGains::for_arm(&arm),
    )
    .unwrap()
    .target_energy();
    assert_eq!(figures::equilibrium_energy(&arm, UPRIGHT), target);
    let work: Vec<[f64; 3]> = samples
        .iter()
        .map(|s| [s.work.actuator, s.work.external, s.work.friction])
        .collect();
    let chart = figures::energy_chart_towards(&arm, &samples, Some(&work), Some(UPRIGHT));
    let e0 = samples[0].energy;
    let y = chart
        .overlays
        .iter()
        .find_map(|o| match o {
            Overlay::HLine { y, .. } => Some(*y),
            _ => None,
        })
        .unwrap();
    assert_eq!(y, target - e0);
    // The same zero: the arm balanced at rest upright has the line's energy.
    let change = &chart.series[0].points;
    let end = change.last().unwrap()[1];
    assert!(
        (end - y).abs() < 1e-3 * y.abs(),
        "E − E0 at the end {end} J, line {y} J"
    );
    // On the picture: drawn with and without the line, the two differ only on the line's row
    // (from the plot's own scale) and in its label, and along much of the row.
    let (wd, ht) = (800u32, 480u32);
    let scale = plot::chart_scale(&chart, wd as f64, ht as f64);
    let mut with = Raster::new(wd, ht).unwrap();
    let labels = plot::chart_labels(&mut with, &chart);
    let label = format!("at rest at the equilibrium: E = {target:.3} J");
    let boxed = labels
        .iter()
        .find(|l| l.text == label)
        .unwrap()
        .rect
        .inflate(2.0);
    let mut bare_chart = chart.clone();
    bare_chart
        .overlays
        .retain(|o| !matches!(o, Overlay::HLine { .. }));
    assert_eq!(plot::chart_scale(&bare_chart, wd as f64, ht as f64), scale);
    let mut bare = Raster::new(wd, ht).unwrap();
    plot::draw_chart(&mut bare, &bare_chart);
    let row = scale.px([0.0, y])[1];
    let mut columns = std::collections::BTreeSet::new();
    for py in 0..ht {
        for px in 0..wd {
            let p = [px as f64, py as f64];
            if pixel(&with, p) == pixel(&bare, p) {
                continue;
            }
            if (p[1] - row).abs() <= 2.0 {
                columns.insert(px);
            } else {
                assert!(
                    p[0] >= boxed.x0 && p[0] <= boxed.x1 && p[1] >= boxed.y0 && p[1] <= boxed.y1,
                    "a pixel at {p:?} changed, off the line's row {row} and its label"
                );
            }
        }
    }
    // Dashed, and partly under the energy curve once it has reached the line.
    let share = columns.len() as f64 / scale.width;
    assert!(share > 0.15, "the line shows along {share} of the row");
    // Without an equilibrium there is no line.
    let plain = figures::energy_chart_with(&arm, &samples, Some(&work));
    assert!(!plain
        .overlays
        .iter()
        .any(|o| matches!(o, Overlay::HLine { .. })));
}

#[test]
fn a_non_finite_equilibrium_is_refused() {
    let (arm, samples) = acrobot_swing_up();
    let bad = elbow_draw::RunExtras {
        equilibrium: Some([f64::NAN, 0.0]),
        ..Default::default()
    };
    let e = elbow_draw::render_run_with(&arm, None, &samples, None, "x", &bad).unwrap_err();
    assert!(e.to_string().contains("equilibrium"), "{e}");
}
