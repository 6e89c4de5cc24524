//! `elbow::compat::gymnasium` against its oracles: a trace recorded from Gymnasium 1.4.0
//! itself (bit for bit), the library's own dynamics (the same equations in another order,
//! to 1e-12), and the vectorised fast path against the exact one.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::compat::gymnasium::{
    bound, observe, python_square, wrap, Acrobot, Arithmetic, Params, Rows,
};
use elbow::simd::Simd;
use elbow::{dynamics, Arm};
use std::f64::consts::PI;

/// Made by `validation/gymnasium/acrobot_trace.py` (its docstring gives the format).
const TRACE: &str = include_str!("data/gymnasium_acrobot_trace.txt");

/// One recorded run: its settings, the reset state and per step the action, the state after
/// it, `terminated` and the observation.
struct Run {
    book: bool,
    reset: [f64; 4],
    steps: Vec<(i64, [f64; 4], bool, [f32; 6])>,
}

fn floats<const N: usize, T: std::str::FromStr>(words: &[&str]) -> [T; N]
where
    T::Err: std::fmt::Debug,
{
    assert_eq!(words.len(), N, "{words:?}");
    std::array::from_fn(|i| words[i].parse().unwrap())
}

fn runs() -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    for line in TRACE.lines().filter(|l| !l.starts_with('#')) {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w[0] {
            "run" => runs.push(Run {
                book: w[1] == "book",
                reset: [0.0; 4],
                steps: Vec::new(),
            }),
            "reset" => runs.last_mut().unwrap().reset = floats(&w[1..]),
            "step" => runs.last_mut().unwrap().steps.push((
                w[1].parse().unwrap(),
                floats(&w[2..6]),
                w[6] == "1",
                floats(&w[7..]),
            )),
            other => panic!("unknown record {other}"),
        }
    }
    runs
}

fn bits<const N: usize>(x: [f64; N]) -> [u64; N] {
    x.map(f64::to_bits)
}

#[test]
fn the_trace_covers_both_variants_and_all_actions() {
    let runs = runs();
    assert_eq!(runs.len(), 2);
    assert!(runs[0].book && !runs[1].book);
    assert_eq!(runs[0].steps.len(), 200);
    for a in 0..3 {
        assert!(runs[0].steps.iter().any(|s| s.0 == a));
    }
}

#[test]
fn steps_equal_gymnasium_bit_for_bit() {
    for run in runs() {
        let acrobot = Acrobot::new(Params {
            book: run.book,
            ..Params::default()
        })
        .unwrap();
        let mut s = run.reset;
        for (k, (action, want, term, ob)) in run.steps.iter().enumerate() {
            s = acrobot.step(s, acrobot.torque(*action).unwrap());
            assert_eq!(
                bits(s),
                bits(*want),
                "step {k}: {s:?} vs Gymnasium {want:?}"
            );
            let (o, t) = observe(s);
            assert_eq!(
                o.map(f32::to_bits),
                ob.map(f32::to_bits),
                "observation at step {k}"
            );
            assert_eq!(t, *term, "terminated at step {k}");
        }
    }
}

/// The batched exact path, one env per row, several envs each at a different point of the
/// trace: the same bits as Gymnasium.
#[test]
fn exact_rows_equal_gymnasium_bit_for_bit() {
    let run = &runs()[0];
    let acrobot = Acrobot::new(Params::default()).unwrap();
    // Env j starts at step 10 j of the trace.
    let n = 5;
    let mut state: Vec<f64> = (0..n)
        .flat_map(|j| {
            if j == 0 {
                run.reset
            } else {
                run.steps[10 * j - 1].1
            }
        })
        .collect();
    let (mut obs, mut reward) = (vec![0.0f32; 6 * n], vec![0.0; n]);
    let (mut te, mut tr, mut steps) = (vec![false; n], vec![false; n], vec![0i64; n]);
    for k in 0..100 {
        let action: Vec<i64> = (0..n).map(|j| run.steps[10 * j + k].0).collect();
        let rows = Rows {
            state: &mut state,
            action: &action,
            skip: &[false; 5],
            obs: &mut obs,
            reward: &mut reward,
            terminated: &mut te,
            truncated: &mut tr,
            steps: &mut steps,
        };
        acrobot.step_rows(rows, 60, Arithmetic::Exact).unwrap();
        for j in 0..n {
            let (_, want, term, ob) = run.steps[10 * j + k];
            assert_eq!(
                bits::<4>(state[4 * j..4 * j + 4].try_into().unwrap()),
                bits(want)
            );
            assert_eq!(&obs[6 * j..6 * j + 6], &ob);
            assert_eq!((te[j], reward[j]), (term, if term { 0.0 } else { -1.0 }));
            assert_eq!((steps[j], tr[j]), (k as i64 + 1, k + 1 >= 60));
        }
    }
}

fn lcg(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Gymnasium's `_dsdt` ("book") is the library's forward dynamics of the Gymnasium arm after
/// `q1 = θ1 − π/2` (θ1 from the downward vertical, q1 from +x), with the torque on joint 2.
#[test]
fn derivatives_equal_the_library_dynamics() {
    let acrobot = Acrobot::new(Params::default()).unwrap();
    let arm = Arm::gymnasium_acrobot();
    let mut r = lcg(7);
    for _ in 0..1000 {
        let s = [PI * r(), PI * r(), 4.0 * PI * r(), 9.0 * PI * r()];
        let tau = r();
        let d = acrobot.derivatives(s, tau);
        let qdd =
            dynamics::forward_dynamics(&arm, [s[0] - PI / 2.0, s[1]], [s[2], s[3]], [0.0, tau])
                .unwrap();
        assert_eq!((d[0], d[1]), (s[2], s[3]));
        for (got, want) in [(d[2], qdd[0]), (d[3], qdd[1])] {
            // Rates up to 9π make terms of ~800 that cancel: relative to the largest term.
            let scale = 1.0 + want.abs() + s[2] * s[2] + s[3] * s[3];
            assert!(
                (got - want).abs() <= 1e-12 * scale,
                "{s:?}: {got} vs {want}"
            );
        }
    }
}

/// The fast path at every instruction level against the exact path, one step from states
/// spread over the whole state space (and beyond the fast range, where it must fall back
/// to the exact step), with skipped rows left alone.
#[test]
fn fast_rows_agree_with_exact_steps() {
    for book in [true, false] {
        let acrobot = Acrobot::new(Params {
            book,
            ..Params::default()
        })
        .unwrap();
        for simd in [Simd::Best, Simd::Avx2, Simd::Portable] {
            fast_case(&acrobot, simd);
        }
    }
}

fn fast_case(acrobot: &Acrobot, simd: Simd) {
    let n = 1000;
    let mut r = lcg(11);
    let mut state: Vec<f64> = (0..n)
        .flat_map(|i| {
            let big = if i % 97 == 0 { 1e5 } else { 1.0 };
            [big * PI * r(), PI * r(), 4.0 * PI * r(), 9.0 * PI * r()]
        })
        .collect();
    let start = state.clone();
    let action: Vec<i64> = (0..n as i64).map(|i| i % 3).collect();
    let skip: Vec<bool> = (0..n).map(|i| i % 13 == 5).collect();
    let (mut obs, mut reward) = (vec![0.0f32; 6 * n], vec![0.0; n]);
    let (mut te, mut tr, mut steps) = (vec![false; n], vec![false; n], vec![0i64; n]);
    let rows = Rows {
        state: &mut state,
        action: &action,
        skip: &skip,
        obs: &mut obs,
        reward: &mut reward,
        terminated: &mut te,
        truncated: &mut tr,
        steps: &mut steps,
    };
    acrobot.step_rows(rows, 1, Arithmetic::Fast(simd)).unwrap();
    for i in 0..n {
        let s0: [f64; 4] = start[4 * i..4 * i + 4].try_into().unwrap();
        let got = &state[4 * i..4 * i + 4];
        if skip[i] {
            assert_eq!(got, &s0, "skipped row {i} changed");
            assert_eq!(steps[i], 0);
            continue;
        }
        let want = acrobot.step(s0, acrobot.torque(action[i]).unwrap());
        for k in 0..4 {
            let d = (got[k] - want[k]).abs();
            // A wrapped angle may land on the other end of [−π, π].
            let d = if k < 2 {
                d.min((d - 2.0 * PI).abs())
            } else {
                d
            };
            assert!(
                d <= 1e-12 * (1.0 + want[k].abs()),
                "{simd:?} row {i}: {got:?} vs {want:?}"
            );
        }
        assert!((steps[i], tr[i]) == (1, true));
    }
}

#[test]
fn rows_are_checked_before_any_step() {
    let acrobot = Acrobot::new(Params::default()).unwrap();
    let mut state = vec![0.5; 8];
    let (mut obs, mut reward) = (vec![0.0f32; 12], vec![0.0; 2]);
    let (mut te, mut tr, mut steps) = (vec![false; 2], vec![false; 2], vec![0i64; 2]);
    for (action, skip, name) in [
        (vec![0, 3], vec![false, false], "action"),
        (vec![0, -1], vec![false, false], "action"),
        (vec![0], vec![false], "rows"),
    ] {
        let rows = Rows {
            state: &mut state,
            action: &action,
            skip: &skip,
            obs: &mut obs,
            reward: &mut reward,
            terminated: &mut te,
            truncated: &mut tr,
            steps: &mut steps,
        };
        match acrobot.step_rows(rows, 10, Arithmetic::Exact) {
            Err(elbow::Error::InvalidSetting { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{other:?}"),
        }
        assert_eq!(state, vec![0.5; 8], "nothing stepped");
    }
    // A bad action in a skipped row is ignored.
    let rows = Rows {
        state: &mut state,
        action: &[1, 9],
        skip: &[false, true],
        obs: &mut obs,
        reward: &mut reward,
        terminated: &mut te,
        truncated: &mut tr,
        steps: &mut steps,
    };
    acrobot.step_rows(rows, 10, Arithmetic::Exact).unwrap();
    assert_eq!(steps, vec![1, 0]);
    assert!(Acrobot::new(Params {
        dt: 0.0,
        ..Params::default()
    })
    .is_err());
}

/// Gymnasium's helpers on values whose answers follow from their definitions.
#[test]
fn wrap_bound_and_square_follow_python() {
    assert_eq!(wrap(3.5, -PI, PI), 3.5 - 2.0 * PI);
    assert_eq!(wrap(-7.0, -PI, PI), -7.0 + 2.0 * PI);
    assert_eq!(
        wrap(-7.0 - 4.0 * PI, -PI, PI),
        -7.0 - 4.0 * PI + 2.0 * PI + 2.0 * PI + 2.0 * PI
    );
    assert_eq!(wrap(PI, -PI, PI), PI);
    assert!(wrap(f64::NAN, -PI, PI).is_nan());
    assert_eq!(bound(20.0, -4.0 * PI, 4.0 * PI), 4.0 * PI);
    assert!(bound(f64::NAN, -1.0, 1.0).is_nan());
    let mut r = lcg(3);
    for _ in 0..10_000 {
        let x = 100.0 * r();
        assert_eq!(
            python_square(x).to_bits(),
            x.powf(std::hint::black_box(2.0)).to_bits()
        );
    }
}
