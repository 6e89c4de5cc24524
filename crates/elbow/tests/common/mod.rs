//! Shared test helpers: random arms and states, finite differences.
#![allow(clippy::unwrap_used, clippy::panic)]
#![allow(dead_code)]

use elbow::{Arm, Inertia, Link};
use proptest::prelude::*;

/// Random valid arms, well away from uniform rods as often as near them.
pub fn arm() -> impl Strategy<Value = Arm> {
    (
        (0.1f64..10.0, 0.1f64..3.0, 0.05f64..1.0, 0.0f64..0.4),
        (0.1f64..10.0, 0.1f64..3.0, 0.05f64..1.0, 0.0f64..0.4),
        0.0f64..20.0,
    )
        .prop_map(|(a, b, g)| {
            let link = |(m, l, c, i): (f64, f64, f64, f64)| Link {
                mass: m,
                length: l,
                com: c * l,
                inertia: Inertia::AboutCom(i * m * l * l),
            };
            Arm::new(link(a), link(b), g).expect("strategy builds valid arms")
        })
}

pub fn angle() -> impl Strategy<Value = f64> {
    -std::f64::consts::PI..std::f64::consts::PI
}

pub fn q() -> impl Strategy<Value = [f64; 2]> {
    (angle(), angle()).prop_map(|(a, b)| [a, b])
}

pub fn rate() -> impl Strategy<Value = [f64; 2]> {
    (-5.0f64..5.0, -5.0f64..5.0).prop_map(|(a, b)| [a, b])
}

/// Central difference of a vector function along direction `dir`, step `h`.
pub fn fd<F: Fn(f64) -> [f64; 2]>(f: F, h: f64) -> [f64; 2] {
    let p = f(h);
    let m = f(-h);
    [(p[0] - m[0]) / (2.0 * h), (p[1] - m[1]) / (2.0 * h)]
}

pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

pub fn assert_close2(a: [f64; 2], b: [f64; 2], tol: f64, what: &str) {
    for i in 0..2 {
        assert!(
            close(a[i], b[i], tol),
            "{what}[{i}]: {} vs {} (tol {tol})",
            a[i],
            b[i]
        );
    }
}
