//! Free-body diagrams balance; run pictures come out complete; bad series are refused.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::CartesianStiffness;
use elbow::statics::joint_torques;
use elbow::{simulate, Arm, Link, Mat2, Sample, SimConfig, State, Wall};
use elbow_draw::fbd::free_bodies;
use elbow_draw::*;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn every_free_body_diagram_balances() {
    let mut seed = 42;
    for _ in 0..500 {
        let mut r = |lo: f64, hi: f64| lo + (hi - lo) * lcg(&mut seed);
        let l = |r: &mut dyn FnMut(f64, f64) -> f64| {
            let len = r(0.2, 2.0);
            Link {
                mass: r(0.1, 5.0),
                length: len,
                com: r(0.0, 1.0) * len,
                inertia: elbow::Inertia::AboutCom(r(0.01, 1.0)),
            }
        };
        let arm = Arm::new(l(&mut r), l(&mut r), r(0.0, 12.0)).unwrap();
        let q = [r(-3.1, 3.1), r(-3.1, 3.1)];
        let f = [r(-50.0, 50.0), r(-50.0, 50.0)];
        let bodies = free_bodies(&arm, q, f).unwrap();
        let scale = 1.0
            + f[0].abs()
            + f[1].abs()
            + 10.0 * (arm.link1().mass + arm.link2().mass) * arm.gravity();
        for b in &bodies {
            let nf = b.net_force();
            assert!(
                nf[0].abs() < 1e-12 * scale && nf[1].abs() < 1e-12 * scale,
                "{}: ΣF = {nf:?}",
                b.name
            );
            for p in [
                [0.0, 0.0],
                b.ends[0],
                b.ends[1],
                [r(-3.0, 3.0), r(-3.0, 3.0)],
            ] {
                let m = b.net_moment(p);
                assert!(
                    m.abs() < 1e-11 * scale * 4.0,
                    "{}: ΣM about {p:?} = {m}",
                    b.name
                );
            }
        }
        // The motor torques drawn are the statics code's.
        let tau = joint_torques(&arm, q, f, true).unwrap();
        assert_eq!(bodies[0].torques[0].torque, tau[0]);
        assert_eq!(bodies[1].torques[0].torque, tau[1]);
    }
}

fn short_run(with_wall: bool) -> (Arm, Option<Wall>, Vec<Sample>) {
    let arm = Arm::default();
    let wall = with_wall.then(|| Wall::new([1.3, 0.0], [-1.0, 0.0], 1e5, 200.0, 0.0).unwrap());
    let rec = spring_run(&arm, wall.as_ref());
    (arm, wall, rec)
}

/// 2 s of a Cartesian spring pulling the tip from (0.9, 0.8) towards (1.5, 0.3) m.
fn spring_run(arm: &Arm, wall: Option<&Wall>) -> Vec<Sample> {
    let ctl = CartesianStiffness::new(
        Mat2::diag(80.0, 80.0),
        Mat2::diag(5.0, 5.0),
        [1.5, 0.3],
        true,
    )
    .unwrap();
    let q0 = elbow::ik(arm, [0.9, 0.8], elbow::ElbowBranch::Up).unwrap();
    let mut rec = Vec::new();
    let cfg = SimConfig {
        duration: 2.0,
        ..SimConfig::default()
    };
    let setup = elbow::SimSetup {
        arm: arm.clone(),
        config: cfg,
        controller: Box::new(ctl),
        environments: wall
            .iter()
            .map(|w| Box::new(**w) as Box<dyn elbow::Environment>)
            .collect(),
        initial: State::new(q0, [0.0, 0.0]),
    };
    let run = simulate(setup, &mut rec, elbow::RunOptions::default()).unwrap();
    assert_eq!(run.outcome, elbow::Outcome::Completed);
    rec
}

#[test]
fn a_run_renders_to_every_output() {
    for with_wall in [false, true] {
        let (arm, wall, rec) = short_run(with_wall);
        if with_wall {
            assert!(
                rec.iter().any(|s| s.contact_force[0] > 0.0),
                "the tip reaches the wall"
            );
        }
        let files = render_run(&arm, wall.as_ref(), &rec, None, "test").unwrap();
        let names: Vec<&str> = files.iter().map(|f| f.path.as_str()).collect();
        let mut want = vec![
            "joint_angles",
            "joint_velocities",
            "joint_torques",
            "tip_path",
            "energy",
            "phase",
            "joint_power",
            "strobe",
        ];
        if with_wall {
            want.push("contact_force");
        }
        for stem in &want {
            for ext in ["svg", "png"] {
                assert!(
                    names.contains(&format!("plots/{stem}.{ext}").as_str()),
                    "{stem}.{ext} in {names:?}"
                );
            }
        }
        // The charts and the strobe figure (each as SVG and PNG), the GIF and the player.
        assert_eq!(files.len(), want.len() * 2 + 2);
        for f in &files {
            match f.path.rsplit('.').next().unwrap() {
                "png" => assert_eq!(&f.bytes[..8], b"\x89PNG\r\n\x1a\n"),
                "svg" => {
                    let s = std::str::from_utf8(&f.bytes).unwrap();
                    assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
                    assert!(!s.contains("NaN") && !s.contains("inf"));
                }
                "gif" => {
                    assert_eq!(&f.bytes[..6], b"GIF89a");
                    // 2 s at 25 fps: 51 frames, each starting with an image descriptor.
                    let frames = f.bytes.windows(2).filter(|w| w == b"\x00\x2c").count();
                    assert!((45..=60).contains(&frames), "{frames} frames");
                }
                "html" => {
                    let s = std::str::from_utf8(&f.bytes).unwrap();
                    assert!(s.contains("<canvas") && s.contains("const D = {"));
                    // Self-contained: no external scripts, styles or fetches.
                    for bad in ["src=", "href=", "http://", "https://", "fetch("] {
                        assert!(!s.contains(bad), "player.html contains {bad}");
                    }
                }
                other => panic!("unexpected file type {other}"),
            }
        }
    }
}

#[test]
fn the_energy_account_of_the_samples_balances() {
    // Motors (a Cartesian spring), friction and a wall all do work; the trapezoidal sums over
    // 1 kHz samples must account for the change in energy. A sign error in any term would
    // leave twice that term unexplained.
    let arm = Arm::default().with_friction([0.4, 0.2]).unwrap();
    // A soft, undamped wall: its force switches on continuously (with a kink between two
    // samples, which the sums over samples resolve only to second order).
    let wall = Wall::new([1.3, 0.0], [-1.0, 0.0], 2e3, 0.0, 0.0).unwrap();
    let rec = spring_run(&arm, Some(&wall));
    let acc = figures::energy_account(&arm, &rec);
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let contact = rec
        .iter()
        .position(|s| s.contact_force != [0.0, 0.0])
        .unwrap();
    let scale = peak(&acc.motors[..contact]).max(peak(&acc.change[..contact]));
    let before = peak(&acc.balance[..contact - 1]);
    assert!(
        before < 1e-6 * scale,
        "balance {before} J of {scale} J before contact"
    );
    let scale = peak(&acc.motors).max(peak(&acc.change));
    for (name, v) in [
        ("motors", &acc.motors),
        ("wall", &acc.wall),
        ("friction", &acc.friction),
    ] {
        assert!(
            peak(v) > 1e-3 * scale,
            "{name} does work in this run: {}",
            peak(v)
        );
    }
    assert!(
        acc.friction.iter().all(|w| *w <= 0.0),
        "friction only takes energy"
    );
    // Across the kink, second order: 7e-5 of the scale here.
    let bal = peak(&acc.balance);
    assert!(bal < 3e-4 * scale, "balance {bal} J of {scale} J");
}

#[test]
fn references_add_their_plots_and_must_match_the_samples() {
    let (arm, wall, rec) = short_run(true);
    let q: Vec<[f64; 2]> = rec.iter().map(|s| s.state.q).collect();
    let tip: Vec<[f64; 2]> = rec.iter().map(|s| [s.tip[0] + 0.1, s.tip[1]]).collect();
    let extras = RunExtras {
        reference_q: Some(&q),
        reference_tip: Some(&tip),
        x0: Some([1.5, 0.3]),
        work: None,
        equilibrium: None,
    };
    let files = render_run_with(&arm, wall.as_ref(), &rec, None, "refs", &extras).unwrap();
    let names: Vec<&str> = files.iter().map(|f| f.path.as_str()).collect();
    for want in ["plots/tracking_error.png", "plots/tip_error.svg"] {
        assert!(names.contains(&want), "{want} in {names:?}");
    }
    // The tracking error of the run against itself is zero, the tip's 0.1 m: the charts'
    // series say so.
    let charts = figures::run_figures_with(&arm, &rec, wall.as_ref(), None, &extras);
    let get = |stem: &str| &charts.iter().find(|(s, _)| *s == stem).unwrap().1;
    assert!(get("tracking_error").series[0]
        .points
        .iter()
        .all(|p| p[1] == 0.0));
    assert!(get("tip_error").series[0]
        .points
        .iter()
        .all(|p| (p[1] - 0.1).abs() < 1e-12));
    let html = String::from_utf8(files.last().unwrap().bytes.clone()).unwrap();
    assert!(html.contains("\"e1\":[") && html.contains("\"rx\":[") && html.contains("\"x0\":["));
    // The simulator's own work terms, when given, are the ones drawn: with all the change in
    // energy put down to the motors the balance is exactly zero.
    let work: Vec<[f64; 3]> = rec
        .iter()
        .map(|s| [s.energy - rec[0].energy, 0.0, 0.0])
        .collect();
    let with_work = RunExtras {
        work: Some(&work),
        ..RunExtras::default()
    };
    let charts = figures::run_figures_with(&arm, &rec, wall.as_ref(), None, &with_work);
    let energy = &charts.iter().find(|(s, _)| *s == "energy").unwrap().1;
    let balance = energy
        .series
        .iter()
        .find(|s| s.name == "balance error")
        .unwrap();
    assert!(balance.points.iter().all(|p| p[1] == 0.0));
    // Without them, the trapezoid over the samples, named so.
    let charts = figures::run_figures(&arm, &rec, wall.as_ref(), None);
    let energy = &charts.iter().find(|(s, _)| *s == "energy").unwrap().1;
    assert!(energy
        .series
        .iter()
        .any(|s| s.name == "balance (sums over samples)"));
    let short = &tip[..10];
    let err = render_run_with(
        &arm,
        None,
        &rec,
        None,
        "x",
        &RunExtras {
            reference_tip: Some(short),
            ..RunExtras::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        err,
        DrawError::ReferenceLength {
            name: "reference_tip",
            expected: rec.len(),
            got: 10
        }
    );
    assert!(err.to_string().contains("one per sample"), "{err}");
    let mut bad = tip.clone();
    bad[5][1] = f64::NAN;
    let err = render_run_with(
        &arm,
        None,
        &rec,
        None,
        "x",
        &RunExtras {
            reference_tip: Some(&bad),
            ..RunExtras::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        err,
        DrawError::NonFiniteExtra {
            name: "reference_tip",
            index: 5
        }
    );
    let short_work = vec![[0.0; 3]; 3];
    let err = RunExtras {
        work: Some(&short_work),
        ..RunExtras::default()
    }
    .check(rec.len())
    .unwrap_err();
    assert!(matches!(
        err,
        DrawError::ReferenceLength {
            name: "work",
            got: 3,
            ..
        }
    ));
}

#[test]
fn bad_series_are_refused_with_a_reason() {
    let (arm, _, rec) = short_run(false);
    assert_eq!(
        render_run(&arm, None, &[], None, "x").unwrap_err(),
        DrawError::TooFewSamples { got: 0 }
    );
    assert_eq!(
        render_run(&arm, None, &rec[..1], None, "x").unwrap_err(),
        DrawError::TooFewSamples { got: 1 }
    );
    let mut nan = rec.clone();
    nan[7].tau[1] = f64::NAN;
    assert!(matches!(
        render_run(&arm, None, &nan, None, "x"),
        Err(DrawError::NonFinite { index: 7, .. })
    ));
    let mut back = rec.clone();
    back[5].t = back[3].t;
    assert!(matches!(
        check_samples(&back),
        Err(DrawError::TimeNotIncreasing { index: 5 })
    ));
    assert!(DrawError::TooFewSamples { got: 1 }
        .to_string()
        .contains("at least 2"));
}

#[test]
fn ticks_are_nice_and_decimation_keeps_peaks() {
    let (t, step) = plot::nice_ticks(0.0, 9.7, 8);
    assert_eq!(step, 2.0);
    assert_eq!(t, vec![0.0, 2.0, 4.0, 6.0, 8.0]);
    let (t, step) = plot::nice_ticks(-0.013, 0.021, 6);
    assert!((step - 0.01).abs() < 1e-15 && t.len() == 4, "{t:?} {step}");
    assert_eq!(plot::tick_label(t[3], step), "0.02");
    assert_eq!(plot::tick_label(-0.0, 0.5), "0.0");
    // Any range, however narrow or far from zero: short, distinct tick labels once the power
    // of ten is factored out.
    let mut seed = 5;
    for _ in 0..2000 {
        let centre = (lcg(&mut seed) - 0.5) * 10f64.powf(lcg(&mut seed) * 14.0 - 6.0);
        let span = 10f64.powf(lcg(&mut seed) * 18.0 - 10.0);
        let (lo, hi) = (centre - 0.3 * span, centre + 0.7 * span);
        let (t, step) = plot::nice_ticks(lo, hi, 6);
        if step < 1e-9 * centre.abs() {
            continue; // beyond what f64 ticks can tell apart
        }
        let k = plot::axis_exponent(&t, step);
        let u = 10f64.powi(k);
        let labels: Vec<String> = t
            .iter()
            .map(|v| plot::tick_label(v / u, step / u))
            .collect();
        for (i, l) in labels.iter().enumerate() {
            assert!(
                l.len() <= 12,
                "{l:?} for [{lo}, {hi}] (step {step}, ×10^{k})"
            );
            assert!(
                !labels[..i].contains(l),
                "{l:?} twice for [{lo}, {hi}] (step {step}, ×10^{k})"
            );
        }
    }
    assert_eq!(plot::axis_exponent(&[0.0, 5e-8, 1e-7], 5e-8), -9);
    assert_eq!(plot::axis_exponent(&[0.0, 0.5, 1.0], 0.5), 0);
    assert_eq!(plot::superscript(-9), "⁻⁹");
    let pts: Vec<[f64; 2]> = (0..100_000)
        .map(|i| {
            [
                i as f64,
                if i == 54_321 {
                    7.0
                } else {
                    (i as f64 * 0.01).sin()
                },
            ]
        })
        .collect();
    let d = plot::decimate(&pts, 2000);
    assert!(d.len() <= 2002);
    assert!(d.iter().any(|p| p[1] == 7.0), "the spike survives");
    assert_eq!(d.first(), pts.first());
    assert_eq!(d.last(), pts.last());
}

#[test]
fn long_runs_are_time_lapsed_to_a_bounded_number_of_frames() {
    let s = |t: f64| Sample {
        t,
        ..Sample::default()
    };
    let samples: Vec<Sample> = (0..100_001).map(|i| s(i as f64 * 1e-3)).collect();
    let (frames, delay) = animation::frame_plan(&samples);
    assert!(frames.len() <= animation::MAX_FRAMES);
    assert!(frames.windows(2).all(|w| w[0] < w[1]));
    // 100 s: ×8 would need 314 frames, ×16 fits in ⌈156.25⌉ + 1 = 158, each shown for
    // 4/100 s (25 fps).
    assert_eq!(animation::time_lapse(100.0), 16.0);
    assert_eq!(frames.len(), 158);
    assert_eq!(delay, 4);
    let t = animation::frame_times(&samples);
    for w in t.windows(2).take(t.len() - 2) {
        assert!((w[1] - w[0] - 16.0 / 25.0).abs() < 1e-9, "{w:?}");
    }
    assert_eq!(*t.last().unwrap(), 100.0);
    assert_eq!(animation::time_lapse(2.0), 1.0);
    assert_eq!(animation::time_lapse(9.9), 1.0);
    assert_eq!(animation::time_lapse(10.0), 2.0);
}

/// Frame delays and count of a GIF, read back with the `gif` decoder.
fn gif_frames(bytes: &[u8]) -> Vec<(u16, Vec<u8>)> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut d = opts.read_info(bytes).unwrap();
    let mut out = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        out.push((f.delay, f.buffer.to_vec()));
    }
    out
}

#[test]
fn the_gif_plays_at_a_steady_25_fps_even_from_sparse_samples() {
    let arm = Arm::default();
    // A swing recorded only every 0.1 s for 30 s: ×4, frames interpolated between samples.
    let samples: Vec<Sample> = (0..=300)
        .map(|i| {
            let t = i as f64 * 0.1;
            let q = [(0.5 * t).sin(), 0.8 * (0.3 * t).cos()];
            Sample {
                t,
                state: State::new(q, [0.0, 0.0]),
                tip: elbow::forward_kinematics(&arm, q).tip,
                ..Sample::default()
            }
        })
        .collect();
    let bytes = animation::gif(&arm, None, &samples, 160).unwrap();
    let frames = gif_frames(&bytes);
    assert_eq!(animation::time_lapse(30.0), 4.0);
    assert_eq!(frames.len(), (30.0f64 * 25.0 / 4.0).ceil() as usize + 1);
    assert!(frames.iter().all(|f| f.0 == 4), "every delay is 4/100 s");
    // Interpolated: no two neighbouring frames are the same picture.
    for (k, w) in frames.windows(2).enumerate() {
        assert_ne!(w[0].1, w[1].1, "frames {k} and {} are identical", k + 1);
    }
}

#[test]
fn angles_print_in_the_style_asked() {
    let q = [30f64.to_radians(), 30f64.to_radians()]; // q2 relative
    let style = |degrees, absolute| AngleStyle { degrees, absolute };
    assert_eq!(style(false, false).format(q, 4), "q = (0.5236, 0.5236) rad");
    assert_eq!(
        style(true, true).format(q, 4),
        "q = (30.00, 60.00) deg (q2 absolute)"
    );
    assert_eq!(style(true, false).format(q, 3), "q = (30.0, 30.0) deg");
    assert_eq!(fixed(-1e-9, 3), "0.000");
    assert_eq!(fixed(-0.0015, 2), "0.00");
    assert_eq!(fixed(-0.015, 2), "-0.01");
    // The figures print it.
    let arm = Arm::default();
    let mut c = canvas::Svg::new(640.0, 640.0);
    let labels = arm_view::pose_labels(&mut c, &arm, q, "Pose", style(true, true));
    assert!(
        labels.iter().any(|l| l
            .text
            .starts_with("q = (30.00, 60.00) deg (q2 absolute); tip (")),
        "{labels:?}"
    );
    assert!(labels.iter().any(|l| l.text == "q2 (absolute)"));
}

#[test]
fn an_impossible_image_size_is_an_error_not_a_panic() {
    let r = render(Format::Png, u32::MAX, u32::MAX, &|_| {});
    assert!(matches!(r, Err(DrawError::Encode(_))), "{r:?}");
    assert!(
        render(Format::Png, 0, 0, &|_| {}).is_ok(),
        "zero is clamped to one pixel"
    );
}
