//! Issue 18, item 9: the LQR of a milligram arm (both links `m = 1e-6 kg`, `l = 1e-3 m`,
//! uniform rods), whose closed-loop eigenvalues span −1.5e13 to −3.16. The oracle is SciPy
//! 1.17.1: `solve_continuous_are` on the linearisation written out by hand
//! (`validation/lqr.py`, `linearisation`), and `numpy.linalg.eigvals` (LAPACK `dgeev`) of its
//! closed loop.
#![allow(clippy::unwrap_used, clippy::panic, clippy::needless_range_loop)]

use elbow::lqr::{design, Weights, UPRIGHT};
use elbow::{Arm, Error, Link};

type M4 = [[f64; 4]; 4];

fn milli(actuated: [bool; 2]) -> Arm {
    let rod = || Link::uniform_rod(1e-6, 1e-3);
    Arm::new(rod(), rod(), 9.81)
        .unwrap()
        .with_actuated(actuated)
        .unwrap()
}

fn mm(a: &M4, b: &M4) -> M4 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|k| a[i][k] * b[k][j]).sum()))
}

fn fro(a: &M4) -> f64 {
    a.iter().flatten().map(|v| v * v).sum::<f64>().sqrt()
}

/// `‖Aᵀ S + S A − S G S + Q‖_F` over the sum of the terms' norms, `G = B R⁻¹ Bᵀ`, `R = I`.
fn care_residual(a: &M4, b: &[[f64; 2]; 4], s: &M4, q: [f64; 4]) -> f64 {
    let at: M4 = std::array::from_fn(|i| std::array::from_fn(|j| a[j][i]));
    let g: M4 =
        std::array::from_fn(|i| std::array::from_fn(|j| b[i][0] * b[j][0] + b[i][1] * b[j][1]));
    let (ats, sa, sgs) = (mm(&at, s), mm(s, a), mm(&mm(s, &g), s));
    let qm: M4 = std::array::from_fn(|i| std::array::from_fn(|j| if i == j { q[i] } else { 0.0 }));
    let res: M4 = std::array::from_fn(|i| {
        std::array::from_fn(|j| ats[i][j] + sa[i][j] - sgs[i][j] + qm[i][j])
    });
    fro(&res) / (fro(&ats) + fro(&sa) + fro(&sgs) + fro(&qm))
}

/// Both motors: SciPy's design stabilises (closed loop −1.5e13, −3.4e11, −3.16, −3.16) and
/// elbow's agrees with it. SciPy's own relative residual is 4.5e-7 (elbow's ~7e-15), so the
/// gains agree to ~1e-6 of the largest entry. Before the QR eigenvalues the polynomial's roots
/// lost the two small eigenvalues (−3 ± 2.9e5i, or +1.7e5) and the design was refused.
#[test]
fn milligram_arm_with_both_motors_matches_scipy() {
    let w = Weights::default();
    let d = design(&milli([true, true]), UPRIGHT, &w, None).unwrap_or_else(|e| panic!("{e}"));
    let scipy_k: [[f64; 4]; 2] = [
        [
            3.1622787181416827,
            3.174838243094218e-07,
            1.000000000008355,
            2.8565407499094523e-12,
        ],
        [
            -3.6472922916876276e-06,
            3.16227727806336,
            2.866951133232926e-12,
            1.000000000000361,
        ],
    ];
    let k = &d.riccati.k;
    let big = scipy_k.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..2 {
        for j in 0..4 {
            assert!(
                (k[i][j] - scipy_k[i][j]).abs() <= 1e-5 * big,
                "K[{i}][{j}] = {} against SciPy's {}",
                k[i][j],
                scipy_k[i][j]
            );
        }
    }
    let res = care_residual(&d.a, &d.b, &d.riccati.s, w.q);
    assert!(res <= 1e-12, "relative residual {res:e}");
    let scipy_eig: [f64; 4] = [
        -15087707371739.26,
        -340864056820.6046,
        -3.162277921354606,
        -3.1622731948394165,
    ];
    for l in &d.closed_loop_eigenvalues {
        let nearest = scipy_eig
            .iter()
            .map(|e| (l[0] - e).hypot(l[1]) / e.abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= 1e-5,
            "eigenvalue {l:?}: relative {nearest:e} from SciPy's"
        );
    }
}

/// One motor: SciPy's answers do not solve the CARE (relative residual 1.0) and do not
/// stabilise (closed-loop eigenvalues +6.1e3 for the acrobot, +229 for the pendubot). elbow
/// answers with a typed error, and any design it did return would have to be verified.
#[test]
fn milligram_acrobot_and_pendubot_are_verified_or_refused() {
    let w = Weights::default();
    for (name, act) in [("acrobot", [false, true]), ("pendubot", [true, false])] {
        match design(&milli(act), UPRIGHT, &w, None) {
            Ok(d) => {
                let r = [
                    if act[0] { 1.0 } else { 0.0 },
                    if act[1] { 1.0 } else { 0.0 },
                ];
                let b: [[f64; 2]; 4] =
                    std::array::from_fn(|i| [d.b[i][0] * r[0], d.b[i][1] * r[1]]);
                let res = care_residual(&d.a, &b, &d.riccati.s, w.q);
                assert!(res <= 1e-8, "{name}: relative residual {res:e}");
                assert!(
                    d.closed_loop_eigenvalues.iter().all(|l| l[0] < 0.0),
                    "{name}: {:?}",
                    d.closed_loop_eigenvalues
                );
            }
            Err(Error::Riccati { .. }) => {}
            Err(e) => panic!("{name}: unexpected error {e}"),
        }
    }
}
