//! The plan-following controllers: TVLQR swings DFKI's pendubot up and balances it although
//! the simulated arm is 5 % heavier than the plan's model; MPC balances the acrobot from a
//! push; both leave a passive joint alone.
#![allow(clippy::unwrap_used, clippy::panic)]

mod dfki;

use elbow::control::mpc::{Mpc, MpcSettings};
use elbow::control::tvlqr::{Tvlqr, TvlqrWeights};
use elbow::integrate::Integrator;
use elbow::lqr::{design, wrap, Weights};
use elbow::plan::{solve, CostWeights, Options, Problem};
use elbow::{Arm, Controller, Link, State};
use std::f64::consts::FRAC_PI_2;

const UP: State = State::new([FRAC_PI_2, 0.0], [0.0, 0.0]);
const DOWN: State = State::new([-FRAC_PI_2, 0.0], [0.0, 0.0]);

/// RK4 at `dt` for `duration`, the controller updated every `every` steps (zero-order hold);
/// the final state and the largest torque asked of a passive joint.
fn simulate(
    arm: &Arm,
    ctl: &mut dyn Controller,
    x0: State,
    dt: f64,
    duration: f64,
    every: usize,
) -> (State, f64) {
    let mut x = x0;
    let mut tau = [0.0; 2];
    let mut passive_torque = 0.0f64;
    for k in 0..(duration / dt).round() as usize {
        let t = k as f64 * dt;
        if k % every == 0 {
            if k > 0 {
                ctl.update(arm, t, &x, [0.0; 2], dt * every as f64).unwrap();
            }
            let asked = ctl.torque(arm, t, &x, [0.0; 2]).unwrap();
            for (a, act) in asked.iter().zip(arm.actuated()) {
                if !act {
                    passive_torque = passive_torque.max(a.abs());
                }
            }
            tau = arm.saturate(asked);
        }
        let mut hint = dt;
        x = Integrator::Rk4
            .advance(arm, |_, _| Ok(tau), t, &x, dt, &mut hint)
            .unwrap();
        assert!(x.is_finite(), "diverged at t = {t}");
    }
    (x, passive_torque)
}

fn near_upright(x: &State, tol: f64) -> bool {
    wrap(x.q[0] - FRAC_PI_2).abs() < tol
        && wrap(x.q[1]).abs() < tol
        && x.qd[0].abs() < 10.0 * tol
        && x.qd[1].abs() < 10.0 * tol
}

fn heavier(arm: &Arm, factor: f64) -> Arm {
    let scale = |l: &Link| Link {
        mass: l.mass * factor,
        inertia: elbow::Inertia::AboutCom(l.inertia_about_com() * factor),
        ..*l
    };
    Arm::new(scale(arm.link1()), scale(arm.link2()), arm.gravity())
        .unwrap()
        .with_actuated(arm.actuated())
        .unwrap()
        .with_torque_limits(arm.torque_limit())
        .unwrap()
}

#[test]
fn tvlqr_swings_up_a_heavier_pendubot_and_hands_over_to_lqr() {
    let model = dfki::dfki_arm("pendubot");
    let cost = CostWeights {
        state: [0.0, 0.0, 0.01, 0.01],
        torque: [0.1, 0.1],
        terminal: [1e4, 1e4, 1e3, 1e3],
    };
    let problem = Problem::new(model.clone(), Integrator::Rk4, 0.01, 200, DOWN, UP, cost).unwrap();
    let plan = solve(&problem, None, &Options::default()).unwrap();
    assert!(plan.converged(), "{}", plan.stop.reason());
    let w = Weights::for_arm(&model, [10.0, 10.0, 1.0, 1.0], &[1.0]).unwrap();
    let lqr = design(&model, UP.q, &w, None).unwrap();
    let tw = TvlqrWeights {
        q: [10.0, 10.0, 1.0, 1.0],
        r: [1.0, 1.0],
        terminal: None,
    };
    let mut ctl = Tvlqr::along(&problem, &plan, &tw, Some(lqr)).unwrap();
    assert_eq!(ctl.duration(), 2.0);
    assert!(
        ctl.gains().iter().all(|k| k[1] == [0.0; 4]),
        "passive elbow has gains"
    );
    for factor in [1.0, 1.05, 0.95] {
        let arm = heavier(&model, factor);
        let (x, passive) = simulate(&arm, &mut ctl, DOWN, 0.002, 5.0, 1);
        assert!(near_upright(&x, 1e-3), "mass x{factor}: ends at {x:?}");
        assert_eq!(passive, 0.0);
    }
}

#[test]
fn mpc_balances_the_acrobot_after_a_push() {
    let model = dfki::dfki_arm("acrobot");
    let settings = MpcSettings {
        plan_dt: 0.01,
        knots: 80,
        integrator: Integrator::Rk4,
        goal: UP,
        cost: CostWeights {
            state: [10.0, 10.0, 1.0, 1.0],
            torque: [1.0, 1.0],
            terminal: [1e3, 1e3, 1e2, 1e2],
        },
        iterations: 3,
        first_iterations: 50,
    };
    let x0 = State::new([FRAC_PI_2 + 0.05, -0.1], [0.2, 0.0]);
    let mut mpc = Mpc::new(model.clone(), settings, x0, None).unwrap();
    let (x, passive) = simulate(&model, &mut mpc, x0, 0.002, 3.0, 5);
    assert!(near_upright(&x, 1e-3), "ends at {x:?}");
    assert_eq!(passive, 0.0);
    let timing = mpc.timing();
    assert_eq!(
        timing.solves, 300,
        "one solve per 10 ms update plus the first"
    );
    assert!(timing.worst_s >= timing.mean_s());
}
