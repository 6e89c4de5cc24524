//! Pictures without collisions: many random arms, poses, forces and runs are drawn, and the
//! label boxes each figure reports are checked: no two intersect, every one lies inside the
//! image, and no placed label sits on a link, an arrow, a curve or a marker.
//!
//! `ELBOW_PREVIEW_DIR=dir` also writes the first few figures there as PNG, for a person.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::{Arm, Link, Sample, State, Wall};
use elbow_draw::canvas::{Canvas, Raster, Svg};
use elbow_draw::labels::Placed;
use elbow_draw::{arm_view, fbd, figures, plot};

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

fn random_arm(r: &mut dyn FnMut(f64, f64) -> f64) -> Arm {
    let mut l = || {
        let len = r(0.2, 2.0);
        Link {
            mass: r(0.1, 5.0),
            length: len,
            com: r(0.1, 0.9) * len,
            inertia: elbow::Inertia::AboutCom(r(0.01, 1.0)),
        }
    };
    let (a, b) = (l(), l());
    Arm::new(a, b, 9.81).unwrap()
}

/// Checks the layout; returns how many placed labels had to sit on something drawn.
fn check(what: &str, labels: &[Placed], w: f64, h: f64) -> usize {
    assert!(!labels.is_empty(), "{what}: no labels reported");
    for l in labels {
        let r = l.rect;
        assert!(
            r.x0 >= 0.0 && r.y0 >= 0.0 && r.x1 <= w && r.y1 <= h,
            "{what}: {:?} at {r:?} leaves the {w} x {h} image",
            l.text
        );
    }
    for (i, a) in labels.iter().enumerate() {
        for b in &labels[i + 1..] {
            assert!(
                !a.rect.intersects(&b.rect),
                "{what}: {:?} at {:?} overlaps {:?} at {:?}",
                a.text,
                a.rect,
                b.text,
                b.rect
            );
        }
    }
    labels.iter().filter(|l| !l.fixed && l.hits > 0).count()
}

fn preview(name: &str, w: u32, h: u32, draw: &dyn Fn(&mut dyn Canvas)) {
    if let Some(dir) = std::env::var_os("ELBOW_PREVIEW_DIR") {
        let dir = std::path::PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut r = Raster::new(w, h).unwrap();
        draw(&mut r);
        std::fs::write(dir.join(format!("{name}.png")), r.png().unwrap()).unwrap();
    }
}

#[test]
fn arm_figures_place_labels_without_collisions() {
    let mut seed = 2024;
    let mut placed_on_something = 0;
    let mut total = 0;
    for n in 0..300 {
        let mut r = |lo: f64, hi: f64| lo + (hi - lo) * lcg(&mut seed);
        let arm = random_arm(&mut r);
        let pi = std::f64::consts::PI;
        let q = [r(-pi, pi), r(-pi, pi)];
        let f = if n % 5 == 0 {
            [0.0, 0.0]
        } else {
            [r(-80.0, 80.0), r(-80.0, 80.0)]
        };
        let bodies = fbd::free_bodies(&arm, q, f).unwrap();
        let style = elbow_draw::AngleStyle {
            degrees: n % 3 == 1,
            absolute: n % 4 == 2,
        };
        let mut c = Svg::new(1100.0, 640.0);
        let labels = fbd::fbd_labels(&mut c, &arm, q, f, &bodies, style);
        placed_on_something += check(&format!("fbd {n}"), &labels, 1100.0, 640.0);
        total += labels.iter().filter(|l| !l.fixed).count();

        let mut c = Svg::new(640.0, 640.0);
        let labels = arm_view::pose_labels(&mut c, &arm, q, "Pose", style);
        placed_on_something += check(&format!("pose {n}"), &labels, 640.0, 640.0);
        total += labels.iter().filter(|l| !l.fixed).count();

        let target = {
            let p = elbow::forward_kinematics(&arm, q).tip;
            [p[0], p[1]]
        };
        let named: Vec<(String, [f64; 2])> = elbow::ik_all(&arm, target)
            .unwrap()
            .as_slice()
            .iter()
            .map(|s| (s.branch.name().to_string(), s.q))
            .collect();
        let mut c = Svg::new(640.0, 640.0);
        let labels = arm_view::ik_labels(&mut c, &arm, target, &named, style);
        placed_on_something += check(&format!("ik {n}"), &labels, 640.0, 640.0);
        total += labels.iter().filter(|l| !l.fixed).count();

        let mut c = Svg::new(720.0, 660.0);
        let labels = arm_view::workspace_labels(&mut c, &arm, Some(q));
        check(&format!("workspace {n}"), &labels, 720.0, 660.0);

        if n < 4 {
            preview(&format!("fbd{n}"), 1100, 640, &|c| {
                fbd::draw_fbd(c, &arm, q, f, &bodies)
            });
            preview(&format!("pose{n}"), 640, 640, &|c| {
                arm_view::pose_labels(c, &arm, q, "Pose", style);
            });
            preview(&format!("ik{n}"), 640, 640, &|c| {
                arm_view::draw_ik(c, &arm, target, &named)
            });
            preview(&format!("workspace{n}"), 720, 660, &|c| {
                arm_view::draw_workspace(c, &arm, Some(q))
            });
        }
    }
    // Placed labels sit on a drawn thing only when their whole region is full.
    assert_eq!(
        placed_on_something, 0,
        "{placed_on_something} of {total} placed labels touch a link, arrow or marker"
    );
}

/// A synthetic run: the tip wanders (random walk of the joints), or stays put, so that the
/// start and end markers coincide.
fn random_run(seed: &mut u64, still: bool) -> Vec<Sample> {
    let arm = Arm::default();
    let mut q = [lcg(seed) * 6.0 - 3.0, lcg(seed) * 6.0 - 3.0];
    let mut qd = [0.0, 0.0];
    let n = 200 + (lcg(seed) * 800.0) as usize;
    (0..n)
        .map(|i| {
            if !still {
                qd[0] += (lcg(seed) - 0.5) * 0.4;
                qd[1] += (lcg(seed) - 0.5) * 0.4;
                q[0] += 0.01 * qd[0];
                q[1] += 0.01 * qd[1];
            }
            let p = elbow::forward_kinematics(&arm, q);
            Sample {
                t: i as f64 * 0.01,
                state: State::new(q, qd),
                tau: [lcg(seed) - 0.5, lcg(seed) - 0.5],
                tip: p.tip,
                tip_velocity: [0.0, 0.0],
                contact_force: [0.0, 0.0],
                energy: -12.0 + 1e-7 * i as f64,
                ..Sample::default()
            }
        })
        .collect()
}

#[test]
fn run_charts_place_labels_without_collisions() {
    let mut seed = 99;
    let arm = Arm::default();
    let mut placed_on_something = 0;
    for n in 0..60 {
        let samples = random_run(&mut seed, n % 4 == 0);
        let wall =
            (n % 3 == 0).then(|| Wall::new([1.2, 0.0], [-1.0, 0.0], 1e5, 100.0, 0.0).unwrap());
        let reference_q: Vec<[f64; 2]> = samples
            .iter()
            .map(|s| [s.state.q[0] + 0.01, s.state.q[1]])
            .collect();
        let reference_tip: Vec<[f64; 2]> = samples
            .iter()
            .map(|s| [s.tip[0], s.tip[1] + 0.02])
            .collect();
        let extras = elbow_draw::RunExtras {
            reference_q: (n % 2 == 1).then_some(&reference_q[..]),
            reference_tip: (n % 2 == 1).then_some(&reference_tip[..]),
            x0: (n % 2 == 1).then_some([1.0, 0.5]),
            work: None,
            // An equilibrium adds the energy plot's line and the phase portrait's markers.
            equilibrium: (n % 2 == 1).then_some([std::f64::consts::FRAC_PI_2, 0.0]),
        };
        for (stem, chart) in
            figures::run_figures_with(&arm, &samples, wall.as_ref(), Some([5.0, 0.0]), &extras)
        {
            let mut c = Svg::new(800.0, 480.0);
            let labels = plot::chart_labels(&mut c, &chart);
            placed_on_something += check(&format!("{stem} {n}"), &labels, 800.0, 480.0);
            if n < 4 {
                preview(&format!("{stem}{n}"), 800, 480, &|c| {
                    plot::draw_chart(c, &chart)
                });
            }
        }
    }
    assert_eq!(placed_on_something, 0);
}

#[test]
fn strobe_figures_place_labels_without_collisions() {
    let mut seed = 57;
    let mut placed_on_something = 0;
    for n in 0..30 {
        let mut r = |a: f64, b: f64| a + (b - a) * lcg(&mut seed);
        let arm = random_arm(&mut r)
            .with_actuated([[false, true], [true, false], [true, true]][n % 3])
            .unwrap();
        let samples = random_run(&mut seed, n % 5 == 0);
        let wall = (n % 4 == 0).then(|| Wall::new([1.2, 0.0], [-1.0, 0.0], 1e5, 0.0, 0.0).unwrap());
        let (w, h) = (640.0, 640.0);
        let draw =
            |c: &mut dyn Canvas| elbow_draw::strobe::draw_strobe(c, &arm, wall.as_ref(), &samples);
        let labels = draw(&mut Svg::new(w, h));
        placed_on_something += check(&format!("strobe {n}"), &labels, w, h);
        let passive = arm.actuated() != [true, true];
        assert_eq!(
            labels.iter().any(|l| l.text.contains("passive joint")),
            passive,
            "{labels:?}"
        );
        if n < 3 {
            preview(&format!("strobe{n}"), 640, 640, &|c| {
                draw(c);
            });
        }
    }
    assert_eq!(placed_on_something, 0);
}

#[test]
fn animation_frames_place_labels_without_collisions() {
    let mut seed = 31;
    let arm = Arm::default();
    let wall = Wall::new([1.2, 0.0], [-1.0, 0.0], 1e5, 100.0, 0.0).unwrap();
    let mut placed_on_something = 0;
    for n in 0..40 {
        let mut samples = random_run(&mut seed, false);
        for s in samples.iter_mut() {
            s.contact_force = [lcg(&mut seed) * 40.0, (lcg(&mut seed) - 0.5) * 10.0];
        }
        let fmax = elbow_draw::animation::force_scale(&samples);
        let reference: Vec<[f64; 2]> = samples
            .iter()
            .map(|s| [s.tip[0] + 0.05, s.tip[1] - 0.05])
            .collect();
        let extras = if n % 2 == 1 {
            elbow_draw::RunExtras {
                reference_tip: Some(&reference),
                x0: Some([lcg(&mut seed) * 2.0 - 1.0, lcg(&mut seed) * 2.0 - 1.0]),
                ..Default::default()
            }
        } else {
            elbow_draw::RunExtras::default()
        };
        let t = samples.last().unwrap().t * lcg(&mut seed);
        let speed = [1.0, 8.0][n % 2];
        let frame = |c: &mut dyn Canvas| {
            elbow_draw::animation::frame_labels(
                c,
                &arm,
                Some(&wall),
                &samples,
                t,
                fmax,
                speed,
                &extras,
            )
        };
        let labels = frame(&mut Svg::new(480.0, 480.0));
        placed_on_something += check(&format!("frame {n}"), &labels, 480.0, 480.0);
        // The speed when time-lapsed, the scale bar and the force's name are on the frame.
        let has = |t: &str| labels.iter().any(|l| l.text == t);
        assert_eq!(has("×8"), speed == 8.0, "{labels:?}");
        assert!(has("50 cm"), "{labels:?}");
        let contact = elbow_draw::animation::sample_at(&samples, t).contact_force;
        assert_eq!(has("wall on tip"), contact != [0.0, 0.0], "{labels:?}");
        if n < 2 {
            preview(&format!("frame{n}"), 480, 480, &|c| {
                frame(c);
            });
        }
    }
    assert_eq!(placed_on_something, 0);
}
