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
                inertia: r(0.01, 1.0),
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
    let ctl = CartesianStiffness::new(
        Mat2::diag(80.0, 80.0),
        Mat2::diag(5.0, 5.0),
        [1.5, 0.3],
        true,
    )
    .unwrap();
    let q0 = elbow::ik(&arm, [0.9, 0.8], elbow::ElbowBranch::Up).unwrap();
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
            .map(|w| Box::new(*w) as Box<dyn elbow::Environment>)
            .collect(),
        initial: State::new(q0, [0.0, 0.0]),
    };
    let run = simulate(setup, &mut rec, elbow::RunOptions::default()).unwrap();
    assert_eq!(run.outcome, elbow::Outcome::Completed);
    (arm, wall, rec)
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
    // 100 s in 250 frames: 0.4 s of simulated time per frame, shown for 4/100 s.
    assert_eq!(delay, 40);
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
