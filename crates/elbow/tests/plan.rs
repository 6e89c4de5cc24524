//! iLQR / box-DDP plans: they replay exactly under the library's own integrator, respect the
//! torque boxes (a passive joint's torque exactly 0), reach the goal, are local minima of
//! their cost, and bad problems end with a reason instead of hanging.
#![allow(clippy::unwrap_used, clippy::panic)]

mod dfki;

use elbow::integrate::Integrator;
use elbow::plan::{solve, CostWeights, Options, Problem, Regularisation, Stop};
use elbow::{Arm, State};
use std::f64::consts::FRAC_PI_2;

const DOWN: State = State::new([-FRAC_PI_2, 0.0], [0.0, 0.0]);
const UP: State = State::new([FRAC_PI_2, 0.0], [0.0, 0.0]);

fn cost() -> CostWeights {
    CostWeights {
        state: [1.0, 1.0, 0.1, 0.1],
        torque: [0.1, 0.1],
        terminal: [1e3, 1e3, 1e2, 1e2],
    }
}

fn swing_up(robot: &str, dt: f64, knots: usize) -> (Problem, elbow::plan::Solution) {
    let arm = dfki::dfki_arm(robot);
    let problem = Problem::new(arm, Integrator::Rk4, dt, knots, DOWN, UP, cost()).unwrap();
    // The acrobot's swing-up creeps: its cost keeps falling for some 400 iterations.
    let options = Options {
        max_iterations: 2000,
        ..Options::default()
    };
    let plan = solve(&problem, None, &options).unwrap();
    (problem, plan)
}

fn replays_exactly(problem: &Problem, plan: &elbow::plan::Solution) {
    let arm = problem.arm();
    let (lo, hi) = problem.bounds();
    assert_eq!(plan.states.len(), problem.knots() + 1);
    assert_eq!(plan.states[0], problem.start());
    for k in 0..problem.knots() {
        let u = plan.torques[k];
        for i in 0..2 {
            assert!(
                u[i] >= lo[i] && u[i] <= hi[i],
                "knot {k}: torque {u:?} outside [{lo:?}, {hi:?}]"
            );
            if !arm.actuated()[i] {
                assert_eq!(
                    u[i].to_bits(),
                    0.0f64.to_bits(),
                    "passive torque at knot {k}"
                );
                assert_eq!(plan.gains[k][i], [0.0; 4], "passive gain row at knot {k}");
            }
        }
        let mut hint = problem.dt();
        let next = problem
            .integrator()
            .advance(
                arm,
                |_, _| Ok(u),
                0.0,
                &plan.states[k],
                problem.dt(),
                &mut hint,
            )
            .unwrap();
        assert_eq!(next, plan.states[k + 1], "knot {k} does not replay");
    }
}

#[test]
fn dfki_acrobot_and_pendubot_swing_up() {
    for robot in ["acrobot", "pendubot"] {
        let (problem, plan) = swing_up(robot, 0.01, 400);
        assert!(
            plan.converged(),
            "{robot}: {} after {} iterations",
            plan.stop.reason(),
            plan.iterations
        );
        assert!(
            plan.final_error <= 1e-2,
            "{robot}: final error {}",
            plan.final_error
        );
        replays_exactly(&problem, &plan);
        // The reported cost is the plan's cost, recomputed.
        let mut j = problem.final_cost(&plan.states[problem.knots()]);
        for k in 0..problem.knots() {
            j += problem.running_cost(&plan.states[k], plan.torques[k]);
        }
        assert!(
            (j - plan.cost).abs() <= 1e-9 * j,
            "{robot}: cost {} vs recomputed {j}",
            plan.cost
        );
    }
}

/// crocoddyl 3.2.1's box-DDP and box-FDDP, on this very problem from the zero-torque rollout
/// (validation/peers_plan.py, docs/performance.md), end at J = 23.2642. With crocoddyl's
/// regularisation scheme elbow's box-DDP reaches that cost or lower from the same start.
#[test]
fn crocoddyl_regularisation_reaches_crocoddyls_minimum() {
    let dfki = dfki::dfki_arm("acrobot");
    // As its URDF holds it (what crocoddyl ran): link 2's inertia about its COM 1e-12.
    let link2 = elbow::Link {
        inertia: elbow::Inertia::AboutCom(1e-12),
        ..*dfki.link2()
    };
    let arm = Arm::new(*dfki.link1(), link2, dfki.gravity())
        .unwrap()
        .with_actuated([false, true])
        .unwrap()
        .with_torque_limits(Some([6.0, 6.0]))
        .unwrap();
    let problem = Problem::new(arm, Integrator::Rk4, 0.01, 300, DOWN, UP, cost()).unwrap();
    let options = Options {
        max_iterations: 1000,
        regularisation: Regularisation::Crocoddyl { start: 1.0 },
        ..Options::default()
    };
    let plan = solve(&problem, None, &options).unwrap();
    assert!(plan.converged(), "{}", plan.stop.reason());
    replays_exactly(&problem, &plan);
    assert!(
        plan.cost <= 23.2642,
        "cost {} above crocoddyl's 23.2642",
        plan.cost
    );
}

/// A converged plan is a local minimum: feasible perturbations of its torques (rolled out
/// open loop) cost no less, to second order.
#[test]
fn converged_plans_are_local_minima() {
    let (problem, plan) = swing_up("pendubot", 0.02, 150);
    assert!(plan.converged(), "{}", plan.stop.reason());
    let (lo, hi) = problem.bounds();
    let rollout_cost = |u: &[[f64; 2]]| {
        let mut x = problem.start();
        let mut j = 0.0;
        for &uk in u {
            j += problem.running_cost(&x, uk);
            x = elbow::derivatives::step(problem.arm(), problem.integrator(), &x, uk, problem.dt())
                .unwrap()
                .0;
        }
        j + problem.final_cost(&x)
    };
    let base = rollout_cost(&plan.torques);
    let mut seed = 12345u64;
    for trial in 0..20 {
        let mut u = plan.torques.clone();
        for uk in u.iter_mut() {
            for i in 0..2 {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let r = ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
                uk[i] = (uk[i] + 1e-3 * r).clamp(lo[i], hi[i]);
            }
        }
        let j = rollout_cost(&u);
        assert!(
            j >= base - 1e-6 * base,
            "trial {trial}: perturbed cost {j} < plan's {base}"
        );
    }
}

#[test]
fn plans_for_a_fully_actuated_arm_with_and_without_limits() {
    for limit in [None, Some([30.0, 15.0])] {
        let arm = Arm::default()
            .with_torque_limits(limit)
            .unwrap()
            .with_friction([0.05, 0.05])
            .unwrap();
        for integ in [
            Integrator::Rk4,
            Integrator::SemiImplicitEuler,
            Integrator::Euler,
        ] {
            let problem = Problem::new(arm.clone(), integ, 0.01, 200, DOWN, UP, cost()).unwrap();
            let plan = solve(&problem, None, &Options::default()).unwrap();
            assert!(
                plan.converged(),
                "{limit:?} {integ:?}: {}",
                plan.stop.reason()
            );
            replays_exactly(&problem, &plan);
        }
    }
}

/// Limits far too weak to lift the arm in the horizon: a clear stop, bounded work.
#[test]
fn impossible_swing_ups_end_with_a_reason() {
    let arm = dfki::dfki_arm("pendubot")
        .with_torque_limits(Some([0.05, 0.05]))
        .unwrap();
    let problem = Problem::new(arm, Integrator::Rk4, 0.02, 50, DOWN, UP, cost()).unwrap();
    let options = Options {
        max_iterations: 100,
        ..Options::default()
    };
    let plan = solve(&problem, None, &options).unwrap();
    assert!(!plan.converged());
    assert!(plan.iterations <= 100);
    assert!(plan.final_error > 1.0, "{}", plan.final_error);
    assert!(
        matches!(
            plan.stop,
            Stop::GoalMissed { .. } | Stop::MaxIterations | Stop::Stalled
        ),
        "{:?}",
        plan.stop
    );
    assert!(!plan.stop.reason().is_empty());
    replays_exactly(&problem, &plan);
}

#[test]
fn bad_settings_are_refused() {
    let arm = Arm::default();
    let p = |dt: f64, knots: usize, integ: Integrator, c: CostWeights| {
        Problem::new(arm.clone(), integ, dt, knots, DOWN, UP, c)
    };
    assert!(p(0.0, 10, Integrator::Rk4, cost()).is_err());
    assert!(p(f64::NAN, 10, Integrator::Rk4, cost()).is_err());
    assert!(p(0.01, 0, Integrator::Rk4, cost()).is_err());
    assert!(p(
        0.01,
        10,
        Integrator::dormand_prince(1e-6, 1e-8).unwrap(),
        cost()
    )
    .is_err());
    assert!(p(
        0.01,
        10,
        Integrator::Rk4,
        CostWeights {
            torque: [-1.0, 0.0],
            ..cost()
        }
    )
    .is_err());
    let bad_start = Problem::new(
        arm,
        Integrator::Rk4,
        0.01,
        10,
        State::new([f64::NAN, 0.0], [0.0; 2]),
        UP,
        cost(),
    );
    assert!(bad_start.is_err());
}

/// A tracking warm start from a converged plan, at the plan's own start, rolls the plan out
/// again to the bit (each state on its knot, so the feedback term is zero); from a start
/// 2 mrad off (a re-plan's start is that near the old plan), followed with the plan's gains
/// it stays near the plan, where the same torques open-loop drift away over the 1 s horizon
/// of the unstable arm (costs compared on the new problem).
#[test]
fn tracking_warm_starts_follow_the_old_plan() {
    use elbow::plan::{Solver, Tracking};
    let arm = dfki::dfki_arm("acrobot");
    let near = State::new([FRAC_PI_2 - 0.1, 0.1], [0.0, 0.0]);
    let knots = 100;
    let problem =
        Problem::new(arm.clone(), Integrator::Rk4, 0.01, knots, near, UP, cost()).unwrap();
    let plan = solve(&problem, None, &Options::default()).unwrap();
    assert!(plan.final_error < 0.05, "{}", plan.stop.reason());
    let tracking = Tracking {
        states: &plan.states,
        torques: &plan.torques,
        gains: &plan.gains,
    };
    let mut solver = Solver::new(knots);
    let none = Options {
        max_iterations: 0,
        ..Options::default()
    };
    let again = solver.solve_tracking(&problem, &tracking, &none).unwrap();
    assert_eq!(again.torques, plan.torques);
    assert_eq!(again.states, plan.states);
    assert_eq!(again.cost, plan.cost);
    let off = State::new([FRAC_PI_2 - 0.1 + 2e-3, 0.1], [0.0, 0.0]);
    let moved = Problem::new(arm, Integrator::Rk4, 0.01, knots, off, UP, cost()).unwrap();
    let followed = solver.solve_tracking(&moved, &tracking, &none).unwrap();
    let open = solver.solve(&moved, Some(&plan.torques), &none).unwrap();
    replays_exactly(&moved, &followed);
    assert!(
        followed.cost < open.cost,
        "followed {} vs open-loop {}",
        followed.cost,
        open.cost
    );
    assert!(
        followed.cost < 1.5 * plan.cost,
        "{} vs {}",
        followed.cost,
        plan.cost
    );
}
