//! The batch (struct-of-arrays) code gives the scalar code's answers.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::batch::{self, Batch, Simd};
use elbow::dynamics::forward_dynamics_unchecked;
use elbow::integrate::rk4;
use elbow::{Arm, Error, State};

fn sample(n: usize) -> (Batch, Vec<f64>, Vec<f64>) {
    let mut s = 12345u64;
    let mut r = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut b = Batch::zeros(n);
    let (mut t1, mut t2) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        (b.q1[i], b.q2[i], b.qd1[i], b.qd2[i]) = (40.0 * r(), 40.0 * r(), 6.0 * r(), 6.0 * r());
        (t1[i], t2[i]) = (20.0 * r(), 20.0 * r());
    }
    (b, t1, t2)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-13 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn batch_forward_dynamics_equals_scalar() {
    let arm = Arm::spong_acrobot().with_friction([0.1, 0.2]).unwrap();
    for (n, simd) in [0, 1, 3, 64, 65, 1000]
        .into_iter()
        .flat_map(|n| [(n, Simd::Best), (n, Simd::Portable)])
    {
        let (x, t1, t2) = sample(n);
        let (mut a1, mut a2) = (vec![0.0; n], vec![0.0; n]);
        batch::forward_dynamics_with(simd, &arm, &x, &t1, &t2, &mut a1, &mut a2).unwrap();
        for i in 0..n {
            let s = forward_dynamics_unchecked(
                &arm,
                [x.q1[i], x.q2[i]],
                [x.qd1[i], x.qd2[i]],
                [t1[i], t2[i]],
            );
            assert!(
                close(a1[i], s[0]) && close(a2[i], s[1]),
                "{i}: {:?} vs {s:?}",
                (a1[i], a2[i])
            );
        }
    }
}

#[test]
fn batch_rk4_equals_scalar_rk4() {
    for simd in [Simd::Best, Simd::Portable] {
        rk4_case(simd);
    }
}

fn rk4_case(simd: Simd) {
    let arm = Arm::default();
    let (mut x, t1, t2) = sample(200);
    let x0 = x.clone();
    for _ in 0..10 {
        batch::step_rk4_with(simd, &arm, &mut x, &t1, &t2, 1e-3).unwrap();
    }
    for i in 0..200 {
        let mut s = State::new([x0.q1[i], x0.q2[i]], [x0.qd1[i], x0.qd2[i]]);
        for _ in 0..10 {
            s = rk4(
                &mut |_, s: &State| forward_dynamics_unchecked(&arm, s.q, s.qd, [t1[i], t2[i]]),
                0.0,
                &s,
                1e-3,
            );
        }
        assert!(close(x.q1[i], s.q[0]) && close(x.q2[i], s.q[1]), "{i}");
        assert!(close(x.qd1[i], s.qd[0]) && close(x.qd2[i], s.qd[1]), "{i}");
    }
}

#[test]
fn far_angles_and_non_finite_values_take_the_scalar_path() {
    let arm = Arm::default();
    let (mut x, t1, t2) = sample(10);
    x.q1[3] = 1e9;
    x.q2[7] = f64::NAN;
    let (mut a1, mut a2) = (vec![0.0; 10], vec![0.0; 10]);
    batch::forward_dynamics(&arm, &x, &t1, &t2, &mut a1, &mut a2).unwrap();
    let s = forward_dynamics_unchecked(
        &arm,
        [x.q1[3], x.q2[3]],
        [x.qd1[3], x.qd2[3]],
        [t1[3], t2[3]],
    );
    assert!(close(a1[3], s[0]));
    assert!(a1[7].is_nan());
}

#[test]
fn mismatched_lengths_are_errors() {
    let arm = Arm::default();
    let (mut x, t1, t2) = sample(10);
    let (mut a1, mut a2) = (vec![0.0; 9], vec![0.0; 10]);
    assert!(matches!(
        batch::forward_dynamics(&arm, &x, &t1, &t2, &mut a1, &mut a2),
        Err(Error::InvalidSetting { .. })
    ));
    assert!(batch::step_rk4(&arm, &mut x, &t1[..5], &t2, 1e-3).is_err());
    assert!(batch::step_rk4(&arm, &mut x, &t1, &t2, 0.0).is_err());
}
