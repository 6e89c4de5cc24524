//! Underactuated arms: a passive joint gets no torque, whatever the controller asks.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::JointPd;
use elbow::sim::Sample;
use elbow::{simulate, Arm, Controller, Error, Outcome, RunOptions, SimConfig, SimSetup, State};

/// Run to the end (it must complete) and return the recorded samples.
fn run(arm: &Arm, config: SimConfig, c: &mut (dyn Controller + Send), x0: State) -> Vec<Sample> {
    let mut rec: Vec<Sample> = Vec::new();
    let setup = SimSetup {
        arm: arm.clone(),
        config,
        controller: Box::new(c),
        environments: Vec::new(),
        initial: x0,
    };
    let r = simulate(setup, &mut rec, RunOptions::default()).unwrap();
    assert!(matches!(r.outcome, Outcome::Completed), "{:?}", r.outcome);
    rec
}

#[test]
fn both_passive_is_rejected_and_zero_limit_still_is() {
    let e = Arm::default().with_actuated([false, false]).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { ref field, .. } if field == "actuated"));
    let e = Arm::default()
        .with_torque_limits(Some([0.0, 1.0]))
        .unwrap_err();
    assert!(e.to_string().contains("actuated"), "{e}");
    assert_eq!(Arm::default().actuated(), [true, true]);
}

#[test]
fn saturate_zeroes_the_passive_joint_before_the_limits() {
    let acrobot = Arm::spong_acrobot()
        .with_actuated([false, true])
        .unwrap()
        .with_torque_limits(Some([5.0, 5.0]))
        .unwrap();
    assert_eq!(acrobot.saturate([3.0, -9.0]), [0.0, -5.0]);
    let pendubot = Arm::spong_acrobot().with_actuated([true, false]).unwrap();
    assert_eq!(pendubot.saturate([3.0, -9.0]), [3.0, 0.0]);
    assert_eq!(pendubot.actuated_count(), 1);
}

/// A PD controller asks for torque at both joints; the recorded torque at the passive joint
/// is exactly zero, and the motion differs from the fully actuated arm's.
#[test]
fn passive_joint_torque_is_exactly_zero_in_a_simulation() {
    for (act, passive) in [([false, true], 0), ([true, false], 1)] {
        let arm = Arm::spong_acrobot().with_actuated(act).unwrap();
        let mut pd = JointPd::new([20.0, 20.0], [2.0, 2.0], [0.5, 0.5], true).unwrap();
        let config = SimConfig {
            duration: 1.0,
            ..SimConfig::default()
        };
        let x0 = State::new([-1.0, 0.3], [0.0, 0.0]);
        let rec = run(&arm, config, &mut pd, x0);
        assert!(rec.len() > 100);
        assert!(rec.iter().all(|s| s.tau[passive] == 0.0));
        assert!(rec.iter().any(|s| s.tau[1 - passive].abs() > 1.0));
    }
}

use elbow::lqr::{design, wrap, Weights, UPRIGHT};
use elbow::underactuated::{Lqr, SwingUp, SwingUpGains};

fn acrobot() -> Arm {
    Arm::spong_acrobot()
        .with_actuated([false, true])
        .unwrap()
        .with_torque_limits(Some([20.0, 20.0]))
        .unwrap()
}

/// Drake's acrobot: [`acrobot`] with its 0.1 N·m·s/rad joint damping.
fn drake_acrobot() -> Arm {
    acrobot().with_friction([0.1, 0.1]).unwrap()
}

/// The controller has no hidden copy of the state: `torque` is the LQR's inside the basin and
/// the swing-up law outside it.
#[test]
fn swing_up_picks_its_law_by_the_cost_to_go() {
    let arm = acrobot();
    let d = design(&arm, UPRIGHT, &Weights::default(), None).unwrap();
    let c = SwingUp::new(&arm, d, SwingUpGains::default()).unwrap();
    let near = State::new([UPRIGHT[0] + 0.01, -0.01], [0.0, 0.0]);
    assert!(c.balancing(&near) && c.in_basin(&near));
    assert_eq!(
        c.torque(&arm, 0.0, &near, [0.0; 2]).unwrap(),
        d.torque(&near)
    );
    let down = State::new([-UPRIGHT[0], 0.2], [0.1, 0.3]);
    assert!(!c.balancing(&down));
    assert_eq!(
        c.torque(&arm, 0.0, &down, [0.0; 2]).unwrap(),
        c.pump(&arm, &down)
    );
    // After an update the law is the one chosen there, until the next update.
    let mut latched = c;
    latched.update(&arm, 0.5, &near, [0.0; 2], 1e-3).unwrap();
    assert_eq!(latched.switched_at(), Some(0.5));
    assert_eq!(
        latched.torque(&arm, 0.5, &down, [0.0; 2]).unwrap(),
        d.torque(&down)
    );
    latched.update(&arm, 0.6, &down, [0.0; 2], 1e-3).unwrap();
    assert_eq!(
        latched.torque(&arm, 0.6, &near, [0.0; 2]).unwrap(),
        c.pump(&arm, &near)
    );
    assert_eq!(latched.switched_at(), Some(0.5));
    // Collocated PFL: with the pumping gain off, the elbow's acceleration is exactly y.
    let pfl = SwingUp::new(
        &arm,
        d,
        SwingUpGains {
            k_e: 0.0,
            ..Default::default()
        },
    )
    .unwrap();
    let tau = pfl.pump(&arm, &down);
    let qdd = elbow::dynamics::forward_dynamics(&arm, down.q, down.qd, tau).unwrap();
    let y = -50.0 * down.q[1] - 5.0 * down.qd[1];
    assert!((qdd[1] - y).abs() < 1e-12 * y.abs(), "{qdd:?} vs {y}");
    assert_eq!(tau[0], 0.0);
    // The pumping term is −k_e (E − E_top) q̇2, E from the library's energy.
    let e = elbow::dynamics::energy(&arm, down.q, down.qd).total - c.target_energy();
    let with = c.pump(&arm, &down)[1] - pfl.pump(&arm, &down)[1];
    assert!(
        (with - -5.0 * e * down.qd[1]).abs() < 1e-12 * with.abs(),
        "{with}"
    );
    // The pendubot's PFL acts on the shoulder.
    let pendubot = Arm::spong_acrobot().with_actuated([true, false]).unwrap();
    let dp = design(&pendubot, UPRIGHT, &Weights::default(), None).unwrap();
    let pp = SwingUp::new(
        &pendubot,
        dp,
        SwingUpGains {
            k_e: 0.0,
            ..SwingUpGains::pendubot()
        },
    )
    .unwrap();
    let tau = pp.pump(&pendubot, &down);
    let qdd = elbow::dynamics::forward_dynamics(&pendubot, down.q, down.qd, tau).unwrap();
    let y = -20.0 * (down.q[0] - UPRIGHT[0]) - 5.0 * down.qd[0];
    assert!(
        (qdd[0] - y).abs() < 1e-12 * y.abs() && tau[1] == 0.0,
        "{qdd:?} vs {y}"
    );
    // A fully actuated arm has no swing-up.
    assert!(SwingUp::new(
        &Arm::spong_acrobot(),
        design(&Arm::spong_acrobot(), UPRIGHT, &Weights::default(), None).unwrap(),
        SwingUpGains::default()
    )
    .is_err());
}

fn upright_error(s: &Sample) -> f64 {
    let e1 = wrap(s.state.q[0] - UPRIGHT[0]).abs();
    let e2 = wrap(s.state.q[1]).abs();
    e1.max(e2)
}

/// A balanced acrobot, pushed (a joint-rate kick of 0.1 mrad/s: the acrobot's non-minimum-phase recovery swings about 4 times further), stays within 1e-3 rad of
/// upright for 20 s under the LQR, and returns to it; the shoulder gets no torque.
#[test]
fn lqr_balances_a_pushed_acrobot_for_20_s() {
    let arm = acrobot();
    let d = design(&arm, UPRIGHT, &Weights::default(), None).unwrap();
    let mut lqr = Lqr::new(d);
    let config = SimConfig {
        duration: 20.0,
        record_every: 10,
        ..SimConfig::default()
    };
    let x0 = State::new(UPRIGHT, [1e-4, -1e-4]);
    let rec = run(&arm, config, &mut lqr, x0);
    let worst = rec.iter().map(upright_error).fold(0.0, f64::max);
    assert!(worst < 1e-3, "left upright by {worst} rad");
    // The push moved it measurably, and it came back.
    assert!(worst > 1e-5, "{worst}");
    let last = rec.last().unwrap();
    assert!(upright_error(last) < 1e-8 && last.t == 20.0, "{last:?}");
    assert!(rec.iter().all(|s| s.tau[0] == 0.0));
}

/// Sampled at its own period, the discrete-time LQR balances the fully actuated arm after a
/// bigger push.
#[test]
fn discrete_lqr_balances_at_its_control_period() {
    let arm = Arm::spong_acrobot();
    let dt = 0.01;
    let d = design(&arm, UPRIGHT, &Weights::default(), Some(dt)).unwrap();
    let mut lqr = Lqr::new(d);
    let config = SimConfig {
        duration: 10.0,
        control_period: Some(dt),
        ..SimConfig::default()
    };
    let x0 = State::new([UPRIGHT[0] + 0.1, -0.1], [0.3, 0.0]);
    let rec = run(&arm, config, &mut lqr, x0);
    let last = rec.last().unwrap();
    assert!(upright_error(last) < 1e-6, "{last:?}");
}

/// Spong's swing-up, from a grid of slightly perturbed hanging states, on Drake's acrobot
/// (the Spong links with its 0.1 N·m·s/rad joint damping and a 20 N·m limit) and on the
/// pendubot: each run hands over to the LQR, reaches upright and stays within 1e-3 rad for
/// the last 5 s of 60; the passive joint's torque is exactly zero throughout and the driven
/// one's within its limit. The motion is chaotic before the hand-over, so the time it takes
/// varies from start to start (from about 1 s to tens of seconds).
#[test]
fn swing_up_reaches_and_holds_upright_from_a_grid() {
    for (act, passive) in [([false, true], 0), ([true, false], 1)] {
        let arm = Arm::spong_acrobot()
            .with_actuated(act)
            .unwrap()
            .with_torque_limits(Some([20.0, 20.0]))
            .unwrap()
            .with_friction([0.1, 0.1])
            .unwrap();
        let d = design(&arm, UPRIGHT, &Weights::default(), None).unwrap();
        let config = SimConfig {
            duration: 60.0,
            record_every: 10,
            ..SimConfig::default()
        };
        for d1 in [-0.2, -0.05, 0.1] {
            for (d2, w2) in [(-0.1, 0.02), (0.0, -0.05), (0.1, 0.02)] {
                let mut c = SwingUp::new(&arm, d, SwingUpGains::for_arm(&arm)).unwrap();
                let x0 = State::new([-UPRIGHT[0] + d1, d2], [0.0, w2]);
                let rec = run(&arm, config, &mut c, x0);
                let t_switch = c
                    .switched_at()
                    .unwrap_or_else(|| panic!("{act:?} {d1} {d2}: never switched"));
                let worst = rec
                    .iter()
                    .filter(|s| s.t >= 55.0)
                    .map(upright_error)
                    .fold(0.0, f64::max);
                assert!(
                    worst < 1e-3 && t_switch < 55.0,
                    "{act:?} {d1} {d2}: switched at {t_switch}, tail error {worst}"
                );
                assert!(rec
                    .iter()
                    .all(|s| s.tau[passive] == 0.0 && s.tau[1 - passive].abs() <= 20.0));
                // The energy was pumped up to the upright value.
                let e_end = rec.last().unwrap().energy;
                assert!((e_end - c.target_energy()).abs() < 1e-3, "{e_end}");
            }
        }
    }
}

/// The summary's balance times, recomputed from every step's recorded state: `reached_at`
/// is the first balanced sample, `held_from` the first of the final unbroken run of balanced
/// samples; a swing-up and an LQR that succeed both hold, an LQR started too far away with
/// too little torque falls and holds nothing, and a controller without an equilibrium
/// reports no balance at all.
#[test]
fn balance_times_match_the_recorded_states() {
    use elbow::sim::Balance;
    let acro = drake_acrobot();
    let full = Arm::spong_acrobot()
        .with_torque_limits(Some([2.0, 2.0]))
        .unwrap();
    let config = SimConfig {
        duration: 15.0,
        ..SimConfig::default()
    };
    let d_acro = design(&acro, UPRIGHT, &Weights::default(), None).unwrap();
    let d_full = design(&full, UPRIGHT, &Weights::default(), None).unwrap();
    // (name, arm, controller, start, whether it ends balanced)
    type Case = (&'static str, Arm, Box<dyn Controller + Send>, State, bool);
    let cases: Vec<Case> = vec![
        (
            "swing-up",
            acro.clone(),
            Box::new(SwingUp::new(&acro, d_acro, SwingUpGains::for_arm(&acro)).unwrap()),
            State::new([-UPRIGHT[0] + 0.1, -0.1], [0.0, 0.02]),
            true,
        ),
        (
            "lqr, near",
            full.clone(),
            Box::new(Lqr::new(d_full)),
            State::new([UPRIGHT[0] + 0.05, -0.05], [0.0, 0.0]),
            true,
        ),
        (
            "lqr, too far for 2 N m",
            full.clone(),
            Box::new(Lqr::new(d_full)),
            State::new([UPRIGHT[0] + 1.0, -0.5], [0.0, 0.0]),
            false,
        ),
    ];
    for (name, arm, controller, x0, holds) in cases {
        let mut rec: Vec<Sample> = Vec::new();
        let setup = SimSetup {
            arm,
            config,
            controller,
            environments: Vec::new(),
            initial: x0,
        };
        let r = simulate(setup, &mut rec, RunOptions::default()).unwrap();
        assert_eq!(
            rec.len() as u64,
            r.summary.steps + 1,
            "{name}: every step recorded"
        );
        let b = r
            .summary
            .balance
            .unwrap_or_else(|| panic!("{name}: no balance"));
        assert_eq!(b.target, UPRIGHT);
        let ok = |s: &Sample| {
            upright_error(s) < Balance::ANGLE_TOLERANCE
                && s.state.qd[0].abs().max(s.state.qd[1].abs()) < Balance::RATE_TOLERANCE
        };
        let reached = rec.iter().find(|s| ok(s)).map(|s| s.t);
        let held = match rec.iter().rposition(|s| !ok(s)) {
            None => Some(rec[0].t),
            Some(i) if i + 1 < rec.len() => Some(rec[i + 1].t),
            Some(_) => None,
        };
        assert_eq!(b.reached_at, reached, "{name}");
        assert_eq!(b.held_from, held, "{name}");
        assert_eq!(b.held_from.is_some(), holds, "{name}: {b:?}");
        if holds {
            assert!(
                b.held_from.unwrap() > 0.0 && b.held_from.unwrap() < 15.0,
                "{name}: {b:?}"
            );
        }
    }
    // No equilibrium, no balance block.
    let mut pd = JointPd::new([10.0, 10.0], [1.0, 1.0], [0.0, 0.0], true).unwrap();
    let setup = SimSetup {
        arm: full,
        config,
        controller: Box::new(&mut pd),
        environments: Vec::new(),
        initial: State::new(UPRIGHT, [0.0, 0.0]),
    };
    let r = simulate(setup, &mut elbow::sim::Discard, RunOptions::default()).unwrap();
    assert_eq!(r.summary.balance, None);
}

/// A swing-up whose LQR is the discrete-time design of its control period hands over where
/// the continuous one does: the discrete cost-to-go is scaled by the period (`h S_d ≈ S`), so
/// one threshold means one basin. At 1 kHz the hand-over is within a few periods of the
/// continuous design's, and both balance. (Unscaled, the discrete `S_d ≈ S / h` made the basin
/// a thousand times smaller and the arm never balanced.)
#[test]
fn a_sampled_swing_up_hands_over_where_the_continuous_one_does() {
    let arm = drake_acrobot();
    let x0 = State::new([-UPRIGHT[0] + 0.1, -0.1], [0.0, 0.02]);
    let mut results = Vec::new();
    for h in [None, Some(1e-3), Some(5e-3)] {
        let d = design(&arm, UPRIGHT, &Weights::default(), h).unwrap();
        let mut c = SwingUp::new(&arm, d, SwingUpGains::for_arm(&arm)).unwrap();
        let config = SimConfig {
            duration: 15.0,
            control_period: h,
            ..SimConfig::default()
        };
        let setup = SimSetup {
            arm: arm.clone(),
            config,
            controller: Box::new(&mut c),
            environments: Vec::new(),
            initial: x0,
        };
        let r = simulate(setup, &mut elbow::sim::Discard, RunOptions::default()).unwrap();
        let held = r.summary.balance.unwrap().held_from;
        results.push((h, c.switched_at(), held));
        assert!(
            held.is_some(),
            "{h:?}: never balanced ({:?})",
            c.switched_at()
        );
    }
    let t_cont = results[0].1.unwrap();
    let t_1khz = results[1].1.unwrap();
    assert!((t_1khz - t_cont).abs() < 0.05, "{results:?}");
}

/// The LQR's tracking error is measured with wrapped angles, as the law and the balance
/// times are: an arm balanced a turn away from its equilibrium has zero error, not 2π.
#[test]
fn an_lqr_a_turn_away_has_no_tracking_error() {
    let arm = Arm::spong_acrobot();
    let d = design(&arm, UPRIGHT, &Weights::default(), None).unwrap();
    let tau = std::f64::consts::TAU;
    for turns in [0.0, 1.0, -2.0] {
        let setup = SimSetup {
            arm: arm.clone(),
            config: SimConfig {
                duration: 1.0,
                ..SimConfig::default()
            },
            controller: Box::new(Lqr::new(d)),
            environments: Vec::new(),
            initial: State::new([UPRIGHT[0] + turns * tau, -turns * tau], [0.0, 0.0]),
        };
        let r = simulate(setup, &mut elbow::sim::Discard, RunOptions::default()).unwrap();
        let e = r.summary.max_joint_error.unwrap();
        assert!(e < 1e-9, "{turns} turns: max joint error {e}");
        assert_eq!(r.summary.balance.unwrap().held_from, Some(0.0));
    }
}
