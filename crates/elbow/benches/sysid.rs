//! System identification on DFKI's seven measured runs (~34 000 samples): preprocessing,
//! the fit with v chosen by cross-validation (the CLI's default), and the whole
//! leave-one-run-out table. The budget for the fit is 1 s.
//!
//! `cargo bench -p elbow --bench sysid` (needs ../shared/data beside the repository).

#[path = "../tests/sysid_common/mod.rs"]
mod sysid_common;

use elbow::sysid::{
    fit, leave_one_run_out, preprocess, FitOptions, Known, Model, Preprocess, Run, Samples,
};
use std::sync::OnceLock;

fn runs() -> &'static [Run] {
    static RUNS: OnceLock<Vec<Run>> = OnceLock::new();
    RUNS.get_or_init(|| sysid_common::dfki_runs().unwrap_or_default())
}

fn samples() -> Vec<Samples> {
    runs()
        .iter()
        .map(|r| preprocess(r, &Preprocess::default()).expect("preprocess"))
        .collect()
}

const KNOWN: Known = Known {
    l1: 0.2,
    gravity: 9.81,
    gear: [6.0, -6.0],
    coulomb_speed: 0.01,
    coulomb_time: 0.0,
};

fn main() {
    if runs().is_empty() {
        eprintln!("no ../shared/data/dfki-acrobot-c1 beside the repository: nothing to measure");
        return;
    }
    divan::main();
}

#[divan::bench(sample_count = 10)]
fn preprocess_runs() -> Vec<Samples> {
    samples()
}

#[divan::bench(sample_count = 10)]
fn fit_rotor_model_with_cv(bencher: divan::Bencher) {
    let s = samples();
    bencher
        .bench(|| fit(divan::black_box(&s), &FitOptions::new(Model::Rotor, KNOWN)).expect("fit"));
}

#[divan::bench(sample_count = 10)]
fn preprocess_and_fit(bencher: divan::Bencher) {
    bencher.bench(|| fit(&samples(), &FitOptions::new(Model::Rotor, KNOWN)).expect("fit"));
}

#[divan::bench(sample_count = 5)]
fn leave_one_run_out_table(bencher: divan::Bencher) {
    let s = samples();
    bencher.bench(|| {
        leave_one_run_out(divan::black_box(&s), &FitOptions::new(Model::Rotor, KNOWN))
            .expect("loro")
    });
}
