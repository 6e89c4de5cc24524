//! How long drawing a run takes: a 10 s run recorded at 1 kHz (10 001 samples) rendered to
//! every output `elbow simulate` writes, and each kind alone (a chart, the strobe figure, the
//! GIF, the player).
#![allow(missing_docs, clippy::unwrap_used)]

use elbow::control::CartesianStiffness;
use elbow::{simulate, Arm, Mat2, SimConfig, State};

fn main() {
    divan::main();
}

fn run_10s_1khz() -> (Arm, Vec<elbow::Sample>) {
    let arm = Arm::default();
    let ctl = CartesianStiffness::new(
        Mat2::diag(60.0, 40.0),
        Mat2::diag(2.0, 2.0),
        [1.2, 0.3],
        true,
    )
    .unwrap();
    let q0 = elbow::ik(&arm, [0.9, 0.8], elbow::ElbowBranch::Up).unwrap();
    let mut rec = Vec::new();
    let cfg = SimConfig {
        duration: 10.0,
        dt: 1e-3,
        ..SimConfig::default()
    };
    let setup = elbow::SimSetup {
        arm: arm.clone(),
        config: cfg,
        controller: Box::new(ctl),
        environments: vec![],
        initial: State::new(q0, [0.0, 0.0]),
    };
    let run = simulate(setup, &mut rec, elbow::RunOptions::default()).unwrap();
    assert_eq!(run.outcome, elbow::Outcome::Completed);
    (arm, rec)
}

#[divan::bench(sample_count = 5)]
fn all_outputs(b: divan::Bencher) {
    let (arm, rec) = run_10s_1khz();
    b.bench(|| elbow_draw::render_run(&arm, None, &rec, None, "bench").unwrap());
}

#[divan::bench(sample_count = 5)]
fn gif_only(b: divan::Bencher) {
    let (arm, rec) = run_10s_1khz();
    b.bench(|| elbow_draw::animation::gif(&arm, None, &rec, elbow_draw::GIF_SIZE).unwrap());
}

#[divan::bench(sample_count = 10)]
fn one_png_plot(b: divan::Bencher) {
    let (arm, rec) = run_10s_1khz();
    let charts = elbow_draw::figures::run_figures(&arm, &rec, None, None);
    b.bench(|| {
        elbow_draw::render(elbow_draw::Format::Png, 800, 480, &|c| {
            elbow_draw::plot::draw_chart(c, &charts[0].1)
        })
        .unwrap()
    });
}

#[divan::bench(sample_count = 10)]
fn player_html(b: divan::Bencher) {
    let (arm, rec) = run_10s_1khz();
    b.bench(|| elbow_draw::player::html(&arm, None, &rec, "bench"));
}

#[divan::bench(sample_count = 10)]
fn strobe_png(b: divan::Bencher) {
    let (arm, rec) = run_10s_1khz();
    let (w, h) = elbow_draw::strobe::SIZE;
    b.bench(|| {
        elbow_draw::render(elbow_draw::Format::Png, w, h, &|c| {
            elbow_draw::strobe::draw_strobe(c, &arm, None, &rec);
        })
        .unwrap()
    });
}
