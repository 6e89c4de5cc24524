//! Parameter validation: every rule, with the field, the value and the rule in the error.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::{Arm, Error, Inertia, Link};

fn rod() -> Link {
    Link::uniform_rod(1.0, 1.0)
}

fn field_of(e: Error) -> String {
    match e {
        Error::InvalidParameter { field, .. } => field,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn every_rule_names_its_field() {
    let cases: Vec<(Link, Link, f64, &str)> = vec![
        (Link { mass: 0.0, ..rod() }, rod(), 9.81, "link1.mass"),
        (
            rod(),
            Link {
                mass: -2.0,
                ..rod()
            },
            9.81,
            "link2.mass",
        ),
        (
            Link {
                length: 0.0,
                com: 0.0,
                ..rod()
            },
            rod(),
            9.81,
            "link1.length",
        ),
        (rod(), Link { com: -0.1, ..rod() }, 9.81, "link2.com"),
        (
            Link {
                inertia: Inertia::AboutCom(-1e-3),
                ..rod()
            },
            rod(),
            9.81,
            "link1.inertia",
        ),
        (
            rod(),
            Link {
                com: 0.0,
                inertia: Inertia::AboutCom(0.0),
                ..rod()
            },
            9.81,
            "link2.inertia",
        ),
        (
            Link {
                mass: f64::NAN,
                ..rod()
            },
            rod(),
            9.81,
            "link1.mass",
        ),
        (
            rod(),
            Link {
                inertia: Inertia::AboutCom(f64::INFINITY),
                ..rod()
            },
            9.81,
            "link2.inertia",
        ),
        (rod(), rod(), -9.81, "gravity"),
        (rod(), rod(), f64::NAN, "gravity"),
    ];
    for (a, b, g, field) in cases {
        let e = Arm::new(a, b, g).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(field) && msg.contains("must"), "{msg}");
        assert_eq!(field_of(e), field);
    }
}

#[test]
fn friction_and_torque_limits_are_validated() {
    let arm = Arm::default();
    assert_eq!(
        field_of(arm.clone().with_friction([0.1, -0.1]).unwrap_err()),
        "friction[1]"
    );
    assert_eq!(
        field_of(
            arm.clone()
                .with_torque_limits(Some([0.0, 1.0]))
                .unwrap_err()
        ),
        "torque_limit[0]"
    );
    let limited = arm.with_torque_limits(Some([2.0, 1.0])).unwrap();
    assert_eq!(limited.saturate([5.0, -3.0]), [2.0, -1.0]);
}

#[test]
fn defaults_are_uniform_rods() {
    let arm = Arm::default();
    assert_eq!(
        *arm.link1(),
        Link {
            mass: 1.0,
            length: 1.0,
            com: 0.5,
            inertia: Inertia::AboutCom(1.0 / 12.0)
        }
    );
    assert_eq!(arm.gravity(), 9.81);
    let s = Arm::spong_acrobot();
    assert_eq!(
        (s.link2().length, s.link2().com, s.link2().inertia),
        (2.0, 1.0, Inertia::AboutCom(0.33))
    );
    let g = Arm::gymnasium_acrobot();
    assert_eq!(
        (g.link1().inertia, g.gravity()),
        (Inertia::AboutCom(1.0), 9.8)
    );
    for name in Arm::PRESET_NAMES {
        assert!(Arm::preset_named(name).is_some(), "{name}");
    }
    assert!(Arm::preset_named("nope").is_none());
    let dh = arm.dh_table();
    assert_eq!((dh[0].a, dh[1].alpha, dh[1].theta), (1.0, 0.0, "q2"));
}
