//! Error messages quote what the user wrote (issue 18, item 14): a matrix as given, not the
//! difference of two of its entries or its determinant alone; tiny and huge numbers in
//! their short form, never as hundreds of digits; and a tiny torque weight is judged as
//! itself, not as the zero its determinant underflows to.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::CartesianStiffness;
use elbow::lqr::{care, Mat4};
use elbow::{Arm, Error, Mat2};

#[test]
fn a_gain_matrix_error_quotes_the_matrix() {
    let asym = Mat2([[100.0, 20.0], [30.0, 50.0]]);
    let e = CartesianStiffness::new(asym, Mat2([[0.0; 2]; 2]), [0.5, 0.5], false).unwrap_err();
    let m = e.to_string();
    assert!(
        matches!(
            e,
            Error::InvalidMatrix {
                name: "stiffness",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        m.contains("stiffness = [[100, 20], [30, 50]]") && m.contains("symmetric"),
        "{m}"
    );
    assert!(!m.contains("-10"), "{m}");
    let indefinite = Mat2([[10.0, 50.0], [50.0, 40.0]]);
    let m = CartesianStiffness::new(indefinite, Mat2([[0.0; 2]; 2]), [0.5, 0.5], false)
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("[[10, 50], [50, 40]]") && m.contains("determinant"),
        "{m}"
    );
}

#[test]
fn tiny_and_huge_numbers_are_short() {
    let e = Arm::default()
        .with_friction([-1e-300, 0.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("-1e-300"), "{e}");
    assert!(e.len() < 120, "{e}");
    let e = Arm::default()
        .with_friction([-1e300, 0.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("-1e300") && e.len() < 120, "{e}");
}

#[test]
fn a_tiny_torque_weight_is_not_called_zero() {
    // A stable, fully actuated double integrator: any R > 0 is a valid weight.
    let mut a: Mat4 = [[0.0; 4]; 4];
    a[0][2] = 1.0;
    a[1][3] = 1.0;
    let mut b = [[0.0; 2]; 4];
    b[2][0] = 1.0;
    b[3][1] = 1.0;
    let mut q: Mat4 = [[0.0; 4]; 4];
    for (i, row) in q.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for r in [1e-200, 1e-100, 1e100] {
        let result = care(&a, &b, &q, &[[r, 0.0], [0.0, r]]);
        if let Err(e) = &result {
            assert!(!matches!(e, Error::InvalidMatrix { .. }), "R = {r}: {e}");
        }
    }
    let e = care(&a, &b, &q, &[[-1e-300, 0.0], [0.0, 1.0]])
        .unwrap_err()
        .to_string();
    assert!(e.contains("R = [[-1e-300, 0], [0, 1]]"), "{e}");
}

/// Issue 18, item 14: `lqr --r 1e-300` on the default arm fails in the sign iteration, and
/// the message says what to change (the weights' relative size), not only that it failed.
#[test]
fn a_riccati_equation_too_ill_conditioned_to_solve_says_to_bring_the_weights_closer() {
    let arm = elbow::Arm::default();
    let up = [std::f64::consts::FRAC_PI_2, 0.0];
    let w = elbow::lqr::Weights::for_arm(&arm, [10.0, 10.0, 1.0, 1.0], &[1e-300]).unwrap();
    let Err(e) = elbow::lqr::design(&arm, up, &w, None) else {
        panic!("R = 1e-300 is past what the sign iteration can solve")
    };
    let e = e.to_string();
    assert!(
        e.contains("sign iteration") && e.contains("closer in size"),
        "{e}"
    );
}
