//! Eigenvalues of a small real matrix (`n ≤ 4`) by the QR algorithm: Householder reduction
//! to upper Hessenberg form, then Francis double-shift QR steps with deflation (EISPACK
//! `hqr`, as in Numerical Recipes §11.6). Everything is on the stack.
//!
//! The roots of the characteristic polynomial lose the small eigenvalues of a matrix whose
//! spectrum spans many decades (`|λ|` from 3 to 1.5e13 for a milligram arm's closed loop:
//! the coefficients carry them only as round-off of the large ones). QR works on the matrix
//! itself, by orthogonal similarities, and keeps them.

#![allow(clippy::needless_range_loop)]

use super::complex::Complex;
use super::dense::Mat4;

/// The most QR iterations spent on any one eigenvalue (EISPACK's 30), exceptional shifts at
/// the 10th and 20th.
const MAX_QR_ITERATIONS: usize = 30;

/// The top-left `n×n` block of `a` (`n ≤ 4`) in upper Hessenberg form `H = Pᵀ A P` (zero
/// below the first subdiagonal), `P` a product of Householder reflections
/// `I − 2 v vᵀ / (vᵀ v)`, so `H` has the eigenvalues of `A`.
pub(crate) fn hessenberg(a: &Mat4, n: usize) -> Mat4 {
    let mut h = *a;
    for k in 0..n.saturating_sub(2) {
        let norm = (k + 1..n).map(|i| h[i][k] * h[i][k]).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        // v = x + sign(x₀) ‖x‖ e₀ (no cancellation); H ← (I − 2vvᵀ/vᵀv) H (I − 2vvᵀ/vᵀv).
        let alpha = if h[k + 1][k] < 0.0 { norm } else { -norm };
        let mut v = [0.0; 4];
        for i in k + 1..n {
            v[i] = h[i][k];
        }
        v[k + 1] -= alpha;
        let vv: f64 = (k + 1..n).map(|i| v[i] * v[i]).sum();
        for j in 0..n {
            let f = 2.0 * (k + 1..n).map(|i| v[i] * h[i][j]).sum::<f64>() / vv;
            for i in k + 1..n {
                h[i][j] -= f * v[i];
            }
        }
        for i in 0..n {
            let f = 2.0 * (k + 1..n).map(|j| h[i][j] * v[j]).sum::<f64>() / vv;
            for j in k + 1..n {
                h[i][j] -= f * v[j];
            }
        }
        h[k + 1][k] = alpha;
        for i in k + 2..n {
            h[i][k] = 0.0;
        }
    }
    h
}

/// Eigenvalues (`[re, im]`, conjugate pairs exact and adjacent, positive imaginary part
/// first) of the top-left `n×n` block of `a` (`n ≤ 4`), by [`hessenberg`] and then
/// Francis double-shift QR (EISPACK `hqr`): each step applies, implicitly, the shifts `μ`,
/// `μ̄` of the trailing 2×2 block, `(H − μI)(H − μ̄I) = QR`, `H ← QᵀHQ`, and a subdiagonal
/// entry with `|h_{l,l−1}| + (|h_{l−1,l−1}| + |h_{ll}|) = |h_{l−1,l−1}| + |h_{ll}|` in floating
/// point is set to zero (deflation), splitting off 1×1 and 2×2 blocks whose eigenvalues are
/// read off. `None` when an eigenvalue takes more than 30 iterations (unused entries 0).
pub(crate) fn qr_eigenvalues(a: &Mat4, n: usize) -> Option<[Complex; 4]> {
    let h4 = hessenberg(a, n.min(4));
    // Work 1-based as EISPACK does (row and column 0 unused), which keeps its index
    // arithmetic exactly as published.
    let mut h = [[0.0f64; 5]; 5];
    for i in 0..n.min(4) {
        for j in 0..n.min(4) {
            h[i + 1][j + 1] = h4[i][j];
        }
    }
    let mut wr = [0.0; 5];
    let mut wi = [0.0; 5];
    hqr(&mut h, n.min(4), &mut wr, &mut wi)?;
    let mut out = [[0.0; 2]; 4];
    for i in 0..n.min(4) {
        out[i] = [wr[i + 1], wi[i + 1]];
    }
    Some(out)
}

/// The sum of `|h_ij|` over the Hessenberg part (`j ≥ i − 1`), 1-based: the scale for a zero
/// diagonal pair in the deflation test.
fn hessenberg_norm(h: &[[f64; 5]; 5], n: usize) -> f64 {
    let mut norm = 0.0;
    for i in 1..=n {
        for j in (i - 1).max(1)..=n {
            norm += h[i][j].abs();
        }
    }
    norm
}

/// The smallest `l ≤ nn` such that `h_{l,l−1}` is negligible (then set to 0), or 1.
fn deflation_point(h: &mut [[f64; 5]; 5], nn: usize, norm: f64) -> usize {
    let mut l = nn;
    while l >= 2 {
        let mut s = h[l - 1][l - 1].abs() + h[l][l].abs();
        if s == 0.0 {
            s = norm;
        }
        if h[l][l - 1].abs() + s == s {
            h[l][l - 1] = 0.0;
            break;
        }
        l -= 1;
    }
    l
}

/// EISPACK `hqr` on the 1-based upper Hessenberg `h` of order `n`: eigenvalues into
/// `wr + i wi` (1-based). `None` after [`MAX_QR_ITERATIONS`] on one eigenvalue.
fn hqr(h: &mut [[f64; 5]; 5], n: usize, wr: &mut [f64; 5], wi: &mut [f64; 5]) -> Option<()> {
    let norm = hessenberg_norm(h, n);
    let mut nn = n;
    // The sum of the exceptional shifts taken out of the diagonal.
    let mut t = 0.0;
    while nn >= 1 {
        let mut its = 0;
        loop {
            let l = deflation_point(h, nn, norm);
            let x = h[nn][nn];
            if l == nn {
                // A 1×1 block.
                wr[nn] = x + t;
                wi[nn] = 0.0;
                nn -= 1;
                break;
            }
            let y = h[nn - 1][nn - 1];
            let w = h[nn][nn - 1] * h[nn - 1][nn];
            if l == nn - 1 {
                two_by_two(x, y, w, t, nn, wr, wi);
                nn -= 2;
                break;
            }
            if its == MAX_QR_ITERATIONS {
                return None;
            }
            let (mut x, mut y, mut w) = (x, y, w);
            if its == 10 || its == 20 {
                // Exceptional shift: break a cycle.
                t += x;
                for i in 1..=nn {
                    h[i][i] -= x;
                }
                let s = h[nn][nn - 1].abs() + h[nn - 1][nn - 2].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            francis_step(h, l, nn, x, y, w);
        }
    }
    Some(())
}

/// The eigenvalues of the trailing 2×2 block `[[y, ·], [·, x]]` with `w` the product of its
/// off-diagonal entries, shifted back by `t`, into positions `nn − 1`, `nn`: real
/// `x + p ± √(p² + w)` (`p = (y − x)/2`, the larger by `x + z`, `z = p + sign(p)√q`, the other
/// by `x − w/z`, no cancellation) or the pair `x + p ± i √(−q)`.
fn two_by_two(x: f64, y: f64, w: f64, t: f64, nn: usize, wr: &mut [f64; 5], wi: &mut [f64; 5]) {
    let p = 0.5 * (y - x);
    let q = p * p + w;
    let z = q.abs().sqrt();
    let x = x + t;
    if q >= 0.0 {
        let z = p + if p >= 0.0 { z } else { -z };
        wr[nn - 1] = x + z;
        wr[nn] = if z != 0.0 { x - w / z } else { x + z };
        wi[nn - 1] = 0.0;
        wi[nn] = 0.0;
    } else {
        wr[nn - 1] = x + p;
        wr[nn] = x + p;
        wi[nn - 1] = z;
        wi[nn] = -z;
    }
}

/// One Francis double-shift QR step on rows/columns `l..=nn` of the 1-based Hessenberg `h`,
/// with the shifts' sum `x + y` and product `xy − w`: find the first row `m` from which two
/// consecutive small subdiagonal entries let the step start, then chase the bulge down by
/// 3×3 Householder reflections.
fn francis_step(h: &mut [[f64; 5]; 5], l: usize, nn: usize, x: f64, y: f64, w: f64) {
    let (mut p, mut q, mut r);
    let mut m = nn - 2;
    loop {
        let z = h[m][m];
        let rr = x - z;
        let ss = y - z;
        p = (rr * ss - w) / h[m + 1][m] + h[m][m + 1];
        q = h[m + 1][m + 1] - z - rr - ss;
        r = h[m + 2][m + 1];
        let s = p.abs() + q.abs() + r.abs();
        p /= s;
        q /= s;
        r /= s;
        if m == l {
            break;
        }
        let u = h[m][m - 1].abs() * (q.abs() + r.abs());
        let v = p.abs() * (h[m - 1][m - 1].abs() + z.abs() + h[m + 1][m + 1].abs());
        if u + v == v {
            break;
        }
        m -= 1;
    }
    for i in m + 2..=nn {
        h[i][i - 2] = 0.0;
        if i != m + 2 {
            h[i][i - 3] = 0.0;
        }
    }
    for k in m..nn {
        let mut scale = 1.0;
        if k != m {
            p = h[k][k - 1];
            q = h[k + 1][k - 1];
            r = if k != nn - 1 { h[k + 2][k - 1] } else { 0.0 };
            scale = p.abs() + q.abs() + r.abs();
            if scale != 0.0 {
                p /= scale;
                q /= scale;
                r /= scale;
            }
        }
        let norm = (p * p + q * q + r * r).sqrt();
        let s = if p >= 0.0 { norm } else { -norm };
        if s == 0.0 {
            continue;
        }
        if k == m {
            if l != m {
                h[k][k - 1] = -h[k][k - 1];
            }
        } else {
            h[k][k - 1] = -s * scale;
        }
        reflect(h, k, l, nn, [p + s, q, r], s);
    }
}

/// Apply the reflection of [`francis_step`] at row `k` (`pqr = [p + s, q, r]`, `s` signed
/// norm) from the left to rows `k..k+2` and from the right to columns `k..k+2`.
fn reflect(h: &mut [[f64; 5]; 5], k: usize, l: usize, nn: usize, pqr: [f64; 3], s: f64) {
    let [p, q, r] = pqr;
    let (x, y, z) = (p / s, q / s, r / s);
    let (q, r) = (q / p, r / p);
    for j in k..=nn {
        let mut pp = h[k][j] + q * h[k + 1][j];
        if k != nn - 1 {
            pp += r * h[k + 2][j];
            h[k + 2][j] -= pp * z;
        }
        h[k + 1][j] -= pp * y;
        h[k][j] -= pp * x;
    }
    let mmin = nn.min(k + 3);
    for i in l..=mmin {
        let mut pp = x * h[i][k] + y * h[i][k + 1];
        if k != nn - 1 {
            pp += z * h[i][k + 2];
            h[i][k + 2] -= pp * r;
        }
        h[i][k + 1] -= pp * q;
        h[i][k] -= pp;
    }
}

#[cfg(test)]
#[allow(clippy::panic)]
mod tests {
    use super::super::eigen::eigenvalues4;
    use super::*;

    /// The companion matrix of the monic polynomial with the given roots (real, or a pair
    /// `a ± bi` as the quadratic `λ² − 2aλ + a² + b²`), coefficients by expanding the product.
    fn companion(factors: &[&[f64]]) -> Mat4 {
        let mut c = vec![1.0];
        for f in factors {
            // f = [1, f1] or [1, f1, f2]: multiply c by λ² + f1 λ + f2 (or λ + f1).
            let mut next = vec![0.0; c.len() + f.len() - 1];
            for (i, ci) in c.iter().enumerate() {
                for (j, fj) in f.iter().enumerate() {
                    next[i + j] += ci * fj;
                }
            }
            c = next;
        }
        // c = [1, c3, c2, c1, c0] (descending): first row −c, ones below the diagonal.
        let mut m = [[0.0; 4]; 4];
        for j in 0..4 {
            m[0][j] = -c[j + 1];
        }
        for i in 1..4 {
            m[i][i - 1] = 1.0;
        }
        m
    }

    /// Every expected eigenvalue is matched by a found one within `tol` of its own size.
    fn assert_spectrum(found: &[Complex; 4], expected: &[Complex; 4], tol: f64, what: &str) {
        for e in expected {
            let best = found
                .iter()
                .map(|f| (f[0] - e[0]).hypot(f[1] - e[1]))
                .fold(f64::INFINITY, f64::min);
            let size = e[0].hypot(e[1]);
            assert!(
                best <= tol * size,
                "{what}: {e:?} missed by {best:e} (relative {:e}); found {found:?}",
                best / size
            );
        }
    }

    fn spectra() -> Vec<(&'static str, Mat4, [Complex; 4])> {
        let d: [f64; 4] = [1e13, 1e6, 1.0, 1e-3];
        let mut diag = [[0.0; 4]; 4];
        for i in 0..4 {
            diag[i][i] = -d[i];
        }
        // Upper triangular with a graded diagonal: eigenvalues exactly the diagonal.
        let mut tri = diag;
        for i in 0..4 {
            for j in i + 1..4 {
                tri[i][j] = (d[i] * d[j]).sqrt();
            }
        }
        vec![
            ("graded diagonal", diag, d.map(|v| [-v, 0.0])),
            ("graded triangular", tri, d.map(|v| [-v, 0.0])),
            (
                "companion, real roots 1e-3..1e13",
                companion(&[&[1.0, 1e13], &[1.0, 1e6], &[1.0, 1.0], &[1.0, 1e-3]]),
                d.map(|v| [-v, 0.0]),
            ),
            (
                "companion, a pair -1 ± 2i and 1e6, 1e13",
                companion(&[&[1.0, 1e13], &[1.0, 1e6], &[1.0, 2.0, 5.0]]),
                [[-1e13, 0.0], [-1e6, 0.0], [-1.0, 2.0], [-1.0, -2.0]],
            ),
            (
                "companion, a small pair 1e-3 (-1 ± i) and 1e13 (-1 ± i)",
                companion(&[&[1.0, 2e13, 2e26], &[1.0, 2e-3, 2e-6]]),
                [[-1e13, 1e13], [-1e13, -1e13], [-1e-3, 1e-3], [-1e-3, -1e-3]],
            ),
        ]
    }

    /// QR alone is backward stable in norm: on the unbalanced companion matrices (first row
    /// 1e19) it keeps only the large eigenvalues, so those go through the balancing of the
    /// public route below.
    #[test]
    fn qr_finds_spectra_spanning_sixteen_decades() {
        for (what, m, expected) in spectra()
            .into_iter()
            .filter(|c| !c.0.starts_with("companion"))
        {
            let found = qr_eigenvalues(&m, 4).unwrap_or_else(|| panic!("{what}: no convergence"));
            assert_spectrum(&found, &expected, 1e-9, what);
        }
    }

    /// The public route (polynomial roots, QR past a span of 1e6): before the QR fallback the
    /// graded spectra lost their small eigenvalues.
    #[test]
    fn eigenvalues_keep_the_small_ones_of_a_graded_spectrum() {
        for (what, m, expected) in spectra() {
            assert_spectrum(&eigenvalues4(&m), &expected, 1e-9, what);
        }
    }

    /// An ordinary matrix (the Spong acrobot's closed loop size): QR and the roots agree.
    #[test]
    fn qr_matches_the_polynomial_on_a_well_scaled_matrix() {
        let m = [
            [0.5, -1.0, 2.0, 0.25],
            [3.0, -2.0, 0.5, 1.0],
            [-1.0, 0.75, -3.0, 2.0],
            [0.0, 1.5, -0.5, -1.0],
        ];
        let found = qr_eigenvalues(&m, 4).unwrap_or_else(|| panic!("no convergence"));
        assert_spectrum(&found, &eigenvalues4(&m), 1e-12, "well scaled");
        // Smaller blocks, too.
        let found = qr_eigenvalues(&m, 3).unwrap_or_else(|| panic!("no convergence"));
        let mut m3 = [[0.0; 4]; 4];
        for i in 0..3 {
            for j in 0..3 {
                m3[i][j] = m[i][j];
            }
        }
        let mut poly = super::super::eigen::eigenvalues(&m3, 3);
        poly[3] = [0.0, 0.0];
        assert_spectrum(&found, &poly, 1e-12, "3x3 block");
    }
}
