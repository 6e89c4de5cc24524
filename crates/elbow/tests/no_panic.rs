//! No input makes the library panic: extreme, tiny, huge and non-finite numbers everywhere.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;
use elbow::kinematics::*;
use elbow::statics::*;
use elbow::{dynamics, statespace, Arm, Inertia, Integrator, Link, State};
use proptest::prelude::*;

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-0.0),
        Just(f64::MIN_POSITIVE),
        -1e3f64..1e3,
        Just(1e308),
    ]
}

fn wild2() -> impl Strategy<Value = [f64; 2]> {
    (wild(), wild()).prop_map(|(a, b)| [a, b])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn nothing_panics(p in proptest::collection::vec(wild(), 9), q in wild2(), qd in wild2(), v in wild2()) {
        let link = |o: usize| Link { mass: p[o], length: p[o + 1], com: p[o + 2], inertia: Inertia::AboutCom(p[o + 3]) };
        let arm = Arm::new(link(0), link(4), p[8]).unwrap_or_default();
        let _ = ik_all(&arm, v);
        let _ = ik(&arm, v, ElbowBranch::Down);
        let _ = ik_near(&arm, v, q);
        let _ = velocity_ik(&arm, q, v);
        let _ = velocity_ik_damped(&arm, q, v, p[0], p[1]);
        let _ = condition_number(&arm, q);
        let _ = joint_torques(&arm, q, v, true);
        let _ = tip_force(&arm, q, v, true);
        let _ = dynamics::forward_dynamics(&arm, q, qd, v);
        let _ = dynamics::operational_space_inertia(&arm, q);
        let _ = statespace::linearize(&arm, &State::new(q, qd), v);
        let _ = arm.clone().with_friction(v);
        let _ = arm.clone().with_torque_limits(Some(v));
        let mut h = p[2];
        if let Ok(dp) = Integrator::dormand_prince(p[0].abs(), 1e-9) {
            let _ = dp.advance(&arm, |_, _: &State| Ok(v), 0.0, &State::new(q, qd), 1e-3, &mut h);
        }
        let _ = Integrator::SemiImplicitEuler.advance(&arm, |_, _: &State| Ok(v), 0.0, &State::new(q, qd), p[3], &mut h);
    }
}
