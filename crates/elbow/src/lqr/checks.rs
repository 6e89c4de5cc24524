//! The checks made before a Riccati solve: finite, well-formed weights, and a stabilisable
//! pair `(A, B)` (a Kalman decomposition).

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use super::{Mat4, Mat4x2};
use crate::error::{Error, Result};
use crate::linalg::dense::{mul, transpose};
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
