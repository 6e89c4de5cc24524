//! Timings of the LQR design (a Riccati solve) and of one call of the balance and swing-up
//! controllers, on pre-drawn random states (inputs vary, results are consumed). The
//! controllers' budget is 50 ns per call.
#![allow(missing_docs, clippy::unwrap_used)]

use divan::black_box;
use elbow::lqr::{design, Weights, UPRIGHT};
use elbow::underactuated::{Lqr, SwingUp, SwingUpGains};
use elbow::{Arm, Controller, State};

fn main() {
    divan::main();
}

const N: usize = 1024;

fn states() -> Vec<State> {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut r = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..N)
        .map(|_| State::new([3.0 * r(), 3.0 * r()], [4.0 * r(), 4.0 * r()]))
        .collect()
}

fn acrobot() -> Arm {
    Arm::spong_acrobot()
        .with_actuated([false, true])
        .unwrap()
        .with_friction([0.1, 0.1])
        .unwrap()
}

#[divan::bench]
fn lqr_solve_continuous(b: divan::Bencher) {
    let arm = acrobot();
    b.bench_local(|| design(&arm, black_box(UPRIGHT), &Weights::default(), None).unwrap());
}

#[divan::bench]
fn lqr_solve_discrete(b: divan::Bencher) {
    let arm = acrobot();
    b.bench_local(|| design(&arm, black_box(UPRIGHT), &Weights::default(), Some(0.01)).unwrap());
}

#[divan::bench]
fn controller_lqr(b: divan::Bencher) {
    let (arm, xs) = (acrobot(), states());
    let c = Lqr::new(design(&arm, UPRIGHT, &Weights::default(), None).unwrap());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        c.torque(&arm, 0.0, black_box(&xs[i]), [0.0, 0.0]).unwrap()
    });
}

#[divan::bench]
fn controller_swing_up(b: divan::Bencher) {
    let (arm, xs) = (acrobot(), states());
    let d = design(&arm, UPRIGHT, &Weights::default(), None).unwrap();
    let c = SwingUp::new(&arm, d, SwingUpGains::default()).unwrap();
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        c.torque(&arm, 0.0, black_box(&xs[i]), [0.0, 0.0]).unwrap()
    });
}
