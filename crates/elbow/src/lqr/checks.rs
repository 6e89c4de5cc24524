//! The checks made before a Riccati solve: finite, well-formed weights, and a stabilisable
//! pair `(A, B)` (a Kalman decomposition).

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use super::{Mat4, Mat4x2};
use crate::error::{Error, Result};
use crate::linalg::dense::{add, frobenius, mul, scale, transpose};
use crate::linalg::eigen::{eigenvalues, symmetric_eigen};

pub(super) fn check_inputs(
    a: &Mat4,
    b: &Mat4x2,
    q: &Mat4,
    r: &[[f64; 2]; 2],
) -> Result<[[f64; 2]; 2]> {
    let finite = a.iter().flatten().all(|v| v.is_finite())
        && b.iter().flatten().all(|v| v.is_finite())
        && q.iter().flatten().all(|v| v.is_finite())
        && r.iter().flatten().all(|v| v.is_finite());
    if !finite {
        return Err(Error::InvalidSetting {
            name: "riccati",
            value: f64::NAN,
            rule: "A, B, Q and R must be finite",
        });
    }
    for i in 0..4 {
        for j in 0..i {
            if (q[i][j] - q[j][i]).abs() > 1e-12 * (q[i][j].abs() + q[j][i].abs()) {
                return Err(Error::InvalidSetting {
                    name: "Q",
                    value: q[i][j] - q[j][i],
                    rule: "must be symmetric",
                });
            }
        }
    }
    // Scaled by the power of 2 nearest its largest entry, so that a tiny or huge R
    // (`--r 1e-300`) is judged and inverted without its determinant under- or overflowing;
    // a power of 2 scales exactly, so an ordinary R's inverse keeps its bits.
    let largest = r.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let scale = if largest > 0.0 {
        2f64.powi(largest.log2().round() as i32)
    } else {
        1.0
    };
    let u = r.map(|row| row.map(|v| v / scale));
    let det = u[0][0] * u[1][1] - u[0][1] * u[1][0];
    if !(u[0][0] > 0.0 && det > 0.0) || (r[0][1] - r[1][0]).abs() > 1e-12 * r[0][1].abs() {
        return Err(Error::InvalidMatrix {
            name: "R",
            matrix: *r,
            rule: "must be symmetric positive definite".into(),
        });
    }
    let d = det * scale;
    Ok([[u[1][1] / d, -u[0][1] / d], [-u[1][0] / d, u[0][0] / d]])
}

/// Kalman decomposition: the controllable subspace is the range of `C = [B, AB, A²B, A³B]`
/// (with `A − I` for a discrete system; columns normalised; rank by the eigenvalues of `C Cᵀ` above 1e-12 of the largest, i.e.
/// singular values above 1e-6 of the largest). On its orthogonal complement `U`, `Uᵀ A U`
/// holds the modes no input reaches; any with `Re λ ≥ 0` (`|z| ≥ 1` for a discrete system)
/// is an error naming it.
pub(super) fn check_stabilizable(a: &Mat4, b: &Mat4x2, discrete: bool) -> Result<()> {
    // A discrete system sampled fast has Ad ≈ I, which makes [Bd, Ad Bd, …] nearly
    // collinear; Ad − I spans the same Krylov subspaces and keeps them apart.
    let mut f = *a;
    if discrete {
        for (i, row) in f.iter_mut().enumerate() {
            row[i] -= 1.0;
        }
    }
    let mut c = [[0.0; 8]; 4];
    let mut blk = *b;
    for k in 0..4 {
        for j in 0..2 {
            let norm = (0..4).map(|i| blk[i][j] * blk[i][j]).sum::<f64>().sqrt();
            for i in 0..4 {
                c[i][2 * k + j] = if norm > 0.0 { blk[i][j] / norm } else { 0.0 };
            }
        }
        blk = mul(&f, &blk);
    }
    let w = mul(&c, &transpose(&c));
    let (vals, vecs) = symmetric_eigen(&w);
    let top = vals.iter().cloned().fold(0.0, f64::max);
    let mut basis = [[0.0; 4]; 4]; // columns: the uncontrollable directions
    let mut d = 0;
    for (i, v) in vals.iter().enumerate() {
        if *v <= 1e-12 * top {
            for row in 0..4 {
                basis[row][d] = vecs[row][i];
            }
            d += 1;
        }
    }
    if d == 0 {
        return Ok(());
    }
    // Uᵀ A U, in the top-left d×d block.
    let au = mul(&transpose(&basis), &mul(a, &basis));
    let mut block = [[0.0; 4]; 4];
    for i in 0..d {
        block[i][..d].copy_from_slice(&au[i][..d]);
    }
    let modes = eigenvalues(&block, d);
    for l in modes.iter().take(d) {
        let bad = if discrete {
            l[0].hypot(l[1]) >= 1.0 - 1e-9
        } else {
            l[0] >= -1e-9
        };
        if bad {
            // A mode at the origin comes out of the eigen-solver as ±1e-15: report it as 0
            // (it is within the tolerance that made it count), not as a "negative" mode.
            let snap = |x: f64| if x.abs() < 1e-9 { 0.0 } else { x };
            return Err(Error::Unstabilizable {
                mode: [snap(l[0]), snap(l[1])],
                controllable_rank: 4 - d,
                discrete,
            });
        }
    }
    Ok(())
}

/// The Lyapunov certificate that the closed loop `Ac` is stable, for when its eigenvalues
/// span so many decades (a milligram arm: 3 to 1.5e13) that the smallest one's sign cannot
/// be read to the margin the eigenvalue test asks. With the Riccati solution `S`:
/// continuous, `Acᵀ S + S Ac = −W`; discrete, `Acᵀ S Ac − S = −W`. If `S ≻ 0` and `W ≻ 0`
/// then `V(x) = xᵀ S x` decreases along every trajectory, so `Ac` is Hurwitz (Schur).
///
/// `W` is formed from `S` and `Ac` (not taken from `Q + …`), and each definiteness is judged
/// after the congruence `D M D`, `D = diag(1/√M_ii)` (which keeps the sign of every
/// eigenvalue and evens out the units): `λ_min(D S D) > 0` and `λ_min(D W D)` above the
/// Frobenius norm of `D F D`, `F = 8 ε (|Acᵀ| |S| + |S| |Ac|)` (or `8 ε |Acᵀ| |S| |Ac|`) the
/// bound on the round-off in forming `W`.
pub(super) fn lyapunov_certificate(ac: &Mat4, s: &Mat4, discrete: bool) -> bool {
    let act = transpose(ac);
    let abs = |m: &Mat4| m.map(|row| row.map(f64::abs));
    let (w, f): (Mat4, Mat4) = if discrete {
        let sa = mul(&mul(&act, s), ac);
        let f = mul(&mul(&abs(&act), &abs(s)), &abs(ac));
        (
            std::array::from_fn(|i| std::array::from_fn(|j| s[i][j] - sa[i][j])),
            f,
        )
    } else {
        let (l, r) = (mul(&act, s), mul(s, ac));
        let f = add(&mul(&abs(&act), &abs(s)), &mul(&abs(s), &abs(ac)));
        (
            std::array::from_fn(|i| std::array::from_fn(|j| -(l[i][j] + r[i][j]))),
            f,
        )
    };
    let w: Mat4 = std::array::from_fn(|i| std::array::from_fn(|j| 0.5 * (w[i][j] + w[j][i])));
    let bound = scale(&f, 8.0 * f64::EPSILON);
    positive_definite(s, &[[0.0; 4]; 4]) && positive_definite(&w, &bound)
}

/// `λ_min(D M D) > ‖D F D‖_F` with `D = diag(1/√M_ii)`; false when a diagonal entry of `M`
/// is not positive.
fn positive_definite(m: &Mat4, f: &Mat4) -> bool {
    if !(0..4).all(|i| m[i][i] > 0.0 && m[i][i].is_finite()) {
        return false;
    }
    let d: [f64; 4] = std::array::from_fn(|i| 1.0 / m[i][i].sqrt());
    let dm: Mat4 = std::array::from_fn(|i| std::array::from_fn(|j| d[i] * m[i][j] * d[j]));
    let df: Mat4 = std::array::from_fn(|i| std::array::from_fn(|j| d[i] * f[i][j] * d[j]));
    let (vals, _) = symmetric_eigen(&dm);
    let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
    lo > frobenius(&df)
}
