//! Timings of every hot operation on pre-drawn random states (inputs vary, results are
//! consumed), for comparison with the peer engines (see docs/performance.md).
#![allow(missing_docs, clippy::unwrap_used)]

use divan::black_box;
use elbow::control::CartesianStiffness;
use elbow::integrate::{rk4, semi_implicit_euler};
use elbow::{dynamics, kinematics, simulate, Arm, ElbowBranch, Integrator, Mat2, SimConfig, State};

fn main() {
    divan::main();
}

const N: usize = 1024;

/// Deterministic pseudo-random states, the same every run.
fn states() -> Vec<([f64; 2], [f64; 2], [f64; 2])> {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut r = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..N)
        .map(|_| {
            (
                [3.0 * r(), 3.0 * r()],
                [4.0 * r(), 4.0 * r()],
                [10.0 * r(), 10.0 * r()],
            )
        })
        .collect()
}

fn arm() -> Arm {
    Arm::spong_acrobot()
}

#[divan::bench]
fn fk(b: divan::Bencher) {
    let (arm, xs) = (arm(), states());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        kinematics::tip_position(&arm, black_box(xs[i].0))
    });
}

#[divan::bench]
fn jacobian(b: divan::Bencher) {
    let (arm, xs) = (arm(), states());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        kinematics::jacobian(&arm, black_box(xs[i].0))
    });
}

#[divan::bench]
fn ik(b: divan::Bencher) {
    let arm = arm();
    let targets: Vec<[f64; 2]> = states()
        .iter()
        .map(|x| kinematics::tip_position(&arm, x.0))
        .collect();
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        elbow::ik(&arm, black_box(targets[i]), ElbowBranch::Up)
    });
}

#[divan::bench]
fn mass_matrix(b: divan::Bencher) {
    let (arm, xs) = (arm(), states());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        dynamics::mass_matrix(&arm, black_box(xs[i].0))
    });
}

#[divan::bench]
fn inverse_dynamics(b: divan::Bencher) {
    let (arm, xs) = (arm(), states());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        let x = black_box(xs[i]);
        dynamics::inverse_dynamics_unchecked(&arm, x.0, x.1, x.2)
    });
}

#[divan::bench]
fn forward_dynamics(b: divan::Bencher) {
    let (arm, xs) = (arm(), states());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        let x = black_box(xs[i]);
        dynamics::forward_dynamics_unchecked(&arm, x.0, x.1, x.2)
    });
}

#[divan::bench]
fn forward_dynamics_checked(b: divan::Bencher) {
    let (arm, xs) = (arm(), states());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        let x = black_box(xs[i]);
        dynamics::forward_dynamics(&arm, x.0, x.1, x.2)
    });
}

#[divan::bench]
fn step_rk4(b: divan::Bencher) {
    let (arm, xs) = (arm(), states());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        let x = black_box(xs[i]);
        let tau = x.2;
        rk4(
            &mut |_, s: &State| dynamics::forward_dynamics_unchecked(&arm, s.q, s.qd, tau),
            0.0,
            &State::new(x.0, x.1),
            1e-3,
        )
    });
}

#[divan::bench]
fn step_semi_implicit_euler(b: divan::Bencher) {
    let (arm, xs) = (arm(), states());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        let x = black_box(xs[i]);
        semi_implicit_euler(&arm, x.2, &State::new(x.0, x.1), 1e-3)
    });
}

#[divan::bench]
fn step_euler(b: divan::Bencher) {
    let (arm, xs) = (arm(), states());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        let x = black_box(xs[i]);
        let tau = x.2;
        elbow::integrate::euler(
            &mut |_, s: &State| dynamics::forward_dynamics_unchecked(&arm, s.q, s.qd, tau),
            0.0,
            &State::new(x.0, x.1),
            1e-3,
        )
    });
}

#[divan::bench]
fn step_dopri45(b: divan::Bencher) {
    let (arm, xs) = (arm(), states());
    let dp = Integrator::dormand_prince(1e-8, 1e-10).unwrap();
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) % N;
        let x = black_box(xs[i]);
        let mut h = 1e-3;
        dp.advance(
            &arm,
            |_, _: &State| Ok(x.2),
            0.0,
            &State::new(x.0, x.1),
            1e-3,
            &mut h,
        )
    });
}

/// 10 s at 1 kHz under a Cartesian spring, recording nothing: the loop's own cost.
#[divan::bench(sample_count = 20)]
fn simulate_10s(b: divan::Bencher) {
    let arm = Arm::default();
    let q0 = elbow::ik(&arm, [0.9, 0.8], ElbowBranch::Up).unwrap();
    let cfg = SimConfig {
        duration: 10.0,
        ..SimConfig::default()
    };
    b.bench_local(|| {
        let ctl =
            CartesianStiffness::new(Mat2::diag(60.0, 40.0), Mat2::ZERO, [1.2, 0.3], true).unwrap();
        let setup = elbow::SimSetup {
            arm: arm.clone(),
            config: cfg,
            controller: Box::new(ctl),
            environments: vec![],
            initial: State::new(q0, [0.0, 0.0]),
        };
        simulate(
            setup,
            &mut elbow::sim::Discard,
            elbow::RunOptions::default(),
        )
        .unwrap()
    });
}

/// The same with a wall in contact, stepped by hand through `Simulation::step`.
#[divan::bench(sample_count = 20)]
fn simulation_step_wall_10s(b: divan::Bencher) {
    let arm = Arm::default();
    let q0 = elbow::ik(&arm, [1.15, 0.4], ElbowBranch::Up).unwrap();
    let wall = elbow::Wall::new([1.2, 0.0], [-1.0, 0.0], 1e5, 200.0, 0.3).unwrap();
    b.bench_local(|| {
        let ctl = CartesianStiffness::new(
            Mat2::diag(200.0, 200.0),
            Mat2::diag(20.0, 20.0),
            [1.4, 0.4],
            true,
        )
        .unwrap();
        let mut sim = elbow::Simulation::new(elbow::SimSetup {
            arm: arm.clone(),
            config: SimConfig {
                duration: 10.0,
                ..SimConfig::default()
            },
            controller: Box::new(ctl),
            environments: vec![Box::new(wall)],
            initial: State::new(q0, [0.0, 0.0]),
        })
        .unwrap();
        while sim.step().is_none() {}
        black_box(sim.state())
    });
}

fn batch_of(n: usize) -> (elbow::batch::Batch, Vec<f64>, Vec<f64>) {
    let xs = states();
    let mut b = elbow::batch::Batch::zeros(n);
    let (mut t1, mut t2) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let x = xs[i % N];
        (b.q1[i], b.q2[i], b.qd1[i], b.qd2[i], t1[i], t2[i]) =
            (x.0[0], x.0[1], x.1[0], x.1[1], x.2[0], x.2[1]);
    }
    (b, t1, t2)
}

/// The same 1024 states through the scalar function in a loop: the baseline for the batch.
#[divan::bench(counters = [divan::counter::ItemsCount::new(N)])]
fn forward_dynamics_scalar_x1024(b: divan::Bencher) {
    let arm = arm();
    let (x, t1, t2) = batch_of(N);
    let (mut o1, mut o2) = (vec![0.0; N], vec![0.0; N]);
    b.bench_local(|| {
        for i in 0..N {
            let a = dynamics::forward_dynamics_unchecked(
                &arm,
                [x.q1[i], x.q2[i]],
                [x.qd1[i], x.qd2[i]],
                [t1[i], t2[i]],
            );
            o1[i] = a[0];
            o2[i] = a[1];
        }
        black_box((&o1, &o2));
    });
}

#[divan::bench(counters = [divan::counter::ItemsCount::new(N)])]
fn forward_dynamics_batch_x1024(b: divan::Bencher) {
    let arm = arm();
    let (x, t1, t2) = batch_of(N);
    let (mut o1, mut o2) = (vec![0.0; N], vec![0.0; N]);
    b.bench_local(|| {
        elbow::batch::forward_dynamics(&arm, black_box(&x), &t1, &t2, &mut o1, &mut o2).unwrap();
        black_box((&o1, &o2));
    });
}

#[divan::bench(counters = [divan::counter::ItemsCount::new(N)])]
fn step_rk4_scalar_x1024(b: divan::Bencher) {
    let arm = arm();
    let (x0, t1, t2) = batch_of(N);
    b.bench_local(|| {
        let mut out = 0.0;
        for i in 0..N {
            let s = rk4(
                &mut |_, s: &State| {
                    dynamics::forward_dynamics_unchecked(&arm, s.q, s.qd, [t1[i], t2[i]])
                },
                0.0,
                &State::new([x0.q1[i], x0.q2[i]], [x0.qd1[i], x0.qd2[i]]),
                1e-3,
            );
            out += s.q[0];
        }
        black_box(out)
    });
}

#[divan::bench(counters = [divan::counter::ItemsCount::new(N)])]
fn step_rk4_batch_x1024(b: divan::Bencher) {
    let arm = arm();
    let (x0, t1, t2) = batch_of(N);
    let mut x = x0.clone();
    b.bench_local(|| {
        x.clone_from(&x0);
        elbow::batch::step_rk4(&arm, &mut x, &t1, &t2, 1e-3).unwrap();
        black_box(&x);
    });
}
