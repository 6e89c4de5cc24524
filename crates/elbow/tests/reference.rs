//! The closed-form dynamics against the sympy derivation's vectors (validation/derive.py),
#![allow(clippy::unwrap_used, clippy::panic)]
//! to 1e-12 relative, on parameter sets that include one far from uniform rods.

use elbow::dynamics::*;
use elbow::kinematics::{jacobian, tip_position};
use elbow::{Arm, Inertia, Link};
use serde_json::Value;

fn reference() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../validation/reference.json"
    );
    let text = std::fs::read_to_string(path).expect("validation/reference.json is committed");
    serde_json::from_str(&text).expect("reference.json parses")
}

fn v2(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

fn m2(v: &Value) -> [[f64; 2]; 2] {
    [v2(&v[0]), v2(&v[1])]
}

/// Relative error scaled by the magnitude of the whole quantity (a vector's components can
/// cancel to near zero, where a per-component relative error means nothing).
fn check(what: &str, set: &str, got: &[f64], want: &[f64]) {
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    for (g, w) in got.iter().zip(want) {
        let rel = (g - w).abs() / scale;
        assert!(
            rel <= 1e-12,
            "{set}: {what}: got {got:?}, sympy {want:?} (rel {rel:e})"
        );
    }
}

#[test]
fn closed_form_dynamics_match_sympy() {
    let r = reference();
    let sets = r["sets"].as_array().unwrap();
    assert!(sets.len() >= 2);
    let mut cases = 0;
    for set in sets {
        let name = set["name"].as_str().unwrap();
        let p = &set["params"];
        let f = |k: &str| p[k].as_f64().unwrap();
        let arm = Arm::new(
            Link {
                mass: f("m1"),
                length: f("l1"),
                com: f("lc1"),
                inertia: Inertia::AboutCom(f("I1")),
            },
            Link {
                mass: f("m2"),
                length: f("l2"),
                com: f("lc2"),
                inertia: Inertia::AboutCom(f("I2")),
            },
            f("g"),
        )
        .unwrap();
        for c in set["cases"].as_array().unwrap() {
            let (q, qd, tau) = (v2(&c["q"]), v2(&c["qd"]), v2(&c["tau"]));
            let m = mass_matrix(&arm, q).0;
            let mr = m2(&c["mass_matrix"]);
            check(
                "M",
                name,
                &[m[0][0], m[0][1], m[1][0], m[1][1]],
                &[mr[0][0], mr[0][1], mr[1][0], mr[1][1]],
            );
            let cm = coriolis_matrix(&arm, q, qd).0;
            let cr = m2(&c["coriolis_matrix"]);
            check(
                "C",
                name,
                &[cm[0][0], cm[0][1], cm[1][0], cm[1][1]],
                &[cr[0][0], cr[0][1], cr[1][0], cr[1][1]],
            );
            check("C qd", name, &coriolis(&arm, q, qd), &v2(&c["coriolis"]));
            check("g", name, &gravity(&arm, q), &v2(&c["gravity"]));
            check(
                "qdd",
                name,
                &forward_dynamics(&arm, q, qd, tau).unwrap(),
                &v2(&c["qdd"]),
            );
            let tau_back = inverse_dynamics(&arm, q, qd, v2(&c["qdd"])).unwrap();
            check("tau", name, &tau_back, &tau);
            let e = energy(&arm, q, qd);
            check("T", name, &[e.kinetic], &[c["kinetic"].as_f64().unwrap()]);
            check(
                "V",
                name,
                &[e.potential],
                &[c["potential"].as_f64().unwrap()],
            );
            check("tip", name, &tip_position(&arm, q), &v2(&c["tip"]));
            let j = jacobian(&arm, q).0;
            let jr = m2(&c["jacobian"]);
            check(
                "J",
                name,
                &[j[0][0], j[0][1], j[1][0], j[1][1]],
                &[jr[0][0], jr[0][1], jr[1][0], jr[1][1]],
            );
            cases += 1;
        }
    }
    assert!(cases >= 50);
}
