//! Eigenvalues of small real matrices: cyclic Jacobi for a symmetric 4×4 (values and
//! vectors), and for a general `n×n` block (`n ≤ 4`) the roots of its characteristic
//! polynomial. Everything is on the stack.

#![allow(clippy::needless_range_loop)]

use super::complex::{cadd, cdiv, cmul, csub, Complex};
use super::dense::{eye, inverse, mul, Mat4};
use super::qr_eigen::qr_eigenvalues;
use std::f64::consts::PI;

/// The most sweeps any iteration here takes (Jacobi, Aberth–Ehrlich, balancing).
pub(crate) const MAX_SWEEPS: usize = 200;

/// The largest ratio `max|λ| / min|λ|` for which the polynomial's roots are kept (1e6: ten
/// digits of the smallest left).
const POLYNOMIAL_SPAN: f64 = 1e6;

/// The ratio `max|λ| / min|λ|` below which the polynomial's roots are kept unchecked (1e4).
const PRODUCT_CHECK_SPAN: f64 = 1e4;

/// Eigenvalues and eigenvectors (columns) of a symmetric 4×4 matrix, by cyclic Jacobi
/// rotations until the off-diagonal part vanishes (at most [`MAX_SWEEPS`] sweeps).
pub(crate) fn symmetric_eigen(a: &Mat4) -> ([f64; 4], Mat4) {
    let mut m = *a;
    let mut v = eye::<4>();
    for _ in 0..MAX_SWEEPS {
        let off: f64 = (0..4)
            .flat_map(|i| (0..4).filter(move |j| *j != i).map(move |j| (i, j)))
            .map(|(i, j)| m[i][j] * m[i][j])
            .sum();
        let diag: f64 = (0..4).map(|i| m[i][i] * m[i][i]).sum();
        if off <= 1e-32 * diag || off == 0.0 {
            break;
        }
        for p in 0..4 {
            for q in p + 1..4 {
                if m[p][q] == 0.0 {
                    continue;
                }
                let theta = (m[q][q] - m[p][p]) / (2.0 * m[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..4 {
                    let (mkp, mkq) = (m[k][p], m[k][q]);
                    m[k][p] = c * mkp - s * mkq;
                    m[k][q] = s * mkp + c * mkq;
                }
                for k in 0..4 {
                    let (mpk, mqk) = (m[p][k], m[q][k]);
                    m[p][k] = c * mpk - s * mqk;
                    m[q][k] = s * mpk + c * mqk;
                }
                for k in 0..4 {
                    let (vkp, vkq) = (v[k][p], v[k][q]);
                    v[k][p] = c * vkp - s * vkq;
                    v[k][q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ([m[0][0], m[1][1], m[2][2], m[3][3]], v)
}

/// Eigenvalues of a real 4×4 matrix, `[re, im]` each.
pub fn eigenvalues4(a: &[[f64; 4]; 4]) -> [Complex; 4] {
    eigenvalues(a, 4)
}

/// Eigenvalues of the top-left `n×n` block (`n ≤ 4`): balanced, then the characteristic
/// polynomial by the Faddeev–LeVerrier recursion, its roots by the Aberth–Ehrlich iteration (to convergence,
/// at most [`MAX_SWEEPS`] sweeps), each polished by Newton steps. Unused entries are 0.
pub(crate) fn eigenvalues(a: &Mat4, n: usize) -> [Complex; 4] {
    let mut out = [[0.0; 2]; 4];
    if n == 0 {
        return out;
    }
    let Some((m, sigma)) = scaled_balanced(a, n) else {
        return out;
    };
    let c = characteristic_polynomial(&m, n);
    let z = aberth_roots(&c, n);
    for (o, zi) in out.iter_mut().zip(z.iter()).take(n) {
        *o = polish_root(&c, n, *zi, sigma);
    }
    pair_conjugates(&mut out, n);
    if roots_trustworthy(&m, &out, n, sigma) {
        return out;
    }
    match qr_eigenvalues(&m, n) {
        Some(l) => l.map(|v| [v[0] * sigma, v[1] * sigma]),
        None => out,
    }
}

/// Whether the characteristic polynomial's roots `λ` (of `σ M`) can be trusted: all
/// finite, and their magnitudes within [`POLYNOMIAL_SPAN`] of each other, or within
/// [`PRODUCT_CHECK_SPAN`] and with `Π λ/σ = det M` to 1e-6 (`det` by elimination, which keeps
/// a graded matrix's small factors). The coefficients `c_k` are sums of products of
/// eigenvalues, so a root `|λ| ≪ max|λ|` lives in the round-off of the large ones: lost, `k`
/// of them come out as a cluster of size `~ε^(1/k) max|λ|` (so the span alone can look
/// ordinary, 5e5 for a diagonal of 1e13, 1e6, 1, 1e-3) but their product is wrong. Then the
/// QR algorithm ([`qr_eigenvalues`]) is used instead; otherwise the polynomial route is kept,
/// so that the designs computed before keep their bits.
fn roots_trustworthy(m: &Mat4, l: &[Complex; 4], n: usize, sigma: f64) -> bool {
    let mut lo = f64::INFINITY;
    let mut hi = 0.0f64;
    for v in l.iter().take(n) {
        let size = v[0].hypot(v[1]);
        if !size.is_finite() {
            return false;
        }
        lo = lo.min(size);
        hi = hi.max(size);
    }
    if hi <= PRODUCT_CHECK_SPAN * lo {
        return true;
    }
    if hi > POLYNOMIAL_SPAN * lo {
        return false;
    }
    let mut padded = eye::<4>();
    for i in 0..n {
        for j in 0..n {
            padded[i][j] = m[i][j];
        }
    }
    let det = inverse(&padded).map_or(0.0, |(_, d)| d);
    let product = l
        .iter()
        .take(n)
        .fold([1.0, 0.0], |p, v| cmul(p, [v[0] / sigma, v[1] / sigma]));
    det == 0.0 || (product[0] - det).abs() <= 1e-6 * det.abs()
}

/// The top-left `n×n` block over its largest entry `σ`, balanced, and `σ` (the eigenvalues
/// of `A` are `σ` times those of the result); `None` for a zero block.
fn scaled_balanced(a: &Mat4, n: usize) -> Option<(Mat4, f64)> {
    // Balance the scale: eigenvalues of A/σ, times σ.
    let mut sigma = 0.0f64;
    for row in a.iter().take(n) {
        for v in row.iter().take(n) {
            sigma = sigma.max(v.abs());
        }
    }
    if sigma == 0.0 {
        return None;
    }
    let mut m = [[0.0; 4]; 4];
    for i in 0..n {
        for j in 0..n {
            m[i][j] = a[i][j] / sigma;
        }
    }
    balance(&mut m, n);
    Some((m, sigma))
}

/// Faddeev–LeVerrier: the coefficients of `p(λ) = det(λ I − M) = λⁿ + c[n−1] λⁿ⁻¹ + … + c[0]`
/// (`c[n] = 1`).
fn characteristic_polynomial(m: &Mat4, n: usize) -> [f64; 5] {
    let mut c = [0.0; 5];
    c[n] = 1.0;
    let mut mk = [[0.0; 4]; 4];
    for k in 1..=n {
        // M_k = A M_{k−1} + c_{n−k+1} I; c_{n−k} = −tr(A M_k) / k.
        let mut next = mul(m, &mk);
        for (i, row) in next.iter_mut().enumerate().take(n) {
            row[i] += c[n - k + 1];
        }
        mk = next;
        let am = mul(m, &mk);
        let tr: f64 = (0..n).map(|i| am[i][i]).sum();
        c[n - k] = -tr / k as f64;
    }
    c
}

/// `p(z)` and `p'(z)` of the monic polynomial of degree `n` with coefficients `c`, by Horner.
fn horner(c: &[f64; 5], n: usize, z: Complex) -> (Complex, Complex) {
    let mut p = [1.0, 0.0];
    let mut dp = [0.0, 0.0];
    for k in (0..n).rev() {
        dp = cadd(cmul(dp, z), p);
        p = cadd(cmul(p, z), [c[k], 0.0]);
    }
    (p, dp)
}

/// The `n` roots of `p` by the Aberth–Ehrlich iteration, from points on a circle of radius
/// 1.3, until no root moves by more than 1e-15 (at most [`MAX_SWEEPS`] sweeps).
fn aberth_roots(c: &[f64; 5], n: usize) -> [Complex; 4] {
    let mut z = [[0.0; 2]; 4];
    for (k, zk) in z.iter_mut().enumerate().take(n) {
        let angle = 2.0 * PI * k as f64 / n as f64 + 0.4;
        *zk = [1.3 * angle.cos(), 1.3 * angle.sin()];
    }
    for _ in 0..MAX_SWEEPS {
        let mut moved = 0.0f64;
        for i in 0..n {
            let (p, dp) = horner(c, n, z[i]);
            if p == [0.0, 0.0] {
                continue;
            }
            let ratio = cdiv(p, dp);
            let mut sum = [0.0, 0.0];
            for j in 0..n {
                if j != i {
                    sum = cadd(sum, cdiv([1.0, 0.0], csub(z[i], z[j])));
                }
            }
            let denom = csub([1.0, 0.0], cmul(ratio, sum));
            let w = cdiv(ratio, denom);
            if w[0].is_finite() && w[1].is_finite() {
                z[i] = csub(z[i], w);
                moved = moved.max(w[0].hypot(w[1]));
            }
        }
        if moved <= 1e-15 {
            break;
        }
    }
    z
}

/// Three Newton steps on the root `z` of `p`, a round-off imaginary part dropped, scaled back
/// by `σ`.
fn polish_root(c: &[f64; 5], n: usize, z: Complex, sigma: f64) -> Complex {
    let mut zi = z;
    for _ in 0..3 {
        let (p, dp) = horner(c, n, zi);
        let w = cdiv(p, dp);
        if w[0].is_finite() && w[1].is_finite() {
            zi = csub(zi, w);
        }
    }
    // A real eigenvalue of a real matrix: drop the round-off imaginary part.
    if zi[1].abs() <= 1e-10 * zi[0].abs().max(1e-3) {
        zi[1] = 0.0;
    }
    [zi[0] * sigma, zi[1] * sigma]
}

/// A real matrix has conjugate pairs: make each pair exact (the mean of the two found).
fn pair_conjugates(out: &mut [Complex; 4], n: usize) {
    for i in 0..n {
        if out[i][1] <= 0.0 {
            continue;
        }
        let partner = (0..n)
            .filter(|j| *j != i && out[*j][1] < 0.0)
            .min_by(|x, y| {
                let d = |j: usize| (out[j][0] - out[i][0]).hypot(out[j][1] + out[i][1]);
                d(*x).total_cmp(&d(*y))
            });
        if let Some(j) = partner {
            let (re, im) = (0.5 * (out[i][0] + out[j][0]), 0.5 * (out[i][1] - out[j][1]));
            out[i] = [re, im];
            out[j] = [re, -im];
        }
    }
}

/// The diagonal `d` (powers of two) for which `D⁻¹ A D` is [`balance`]d, `D = diag(d)`
/// (`A` is `N×N`):
/// a change of state units that evens out rows and columns (a milligram arm's accelerations
/// are 1e4 times its angles). `A` itself is left as it is.
pub(crate) fn balancing_scales<const N: usize>(a: &[[f64; N]; N]) -> [f64; N] {
    let mut m = *a;
    let mut d = [1.0; N];
    for _ in 0..MAX_SWEEPS {
        let mut changed = false;
        for i in 0..N {
            if let Some(f) = balance_factor(&m, N, i) {
                changed = true;
                d[i] *= f;
                for j in 0..N {
                    m[i][j] /= f;
                    m[j][i] *= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    d
}

/// The power of two by which row `i` is divided and column `i` multiplied to even them out,
/// or `None` when that would not shrink their sum by 5 %.
fn balance_factor<const N: usize>(m: &[[f64; N]; N], n: usize, i: usize) -> Option<f64> {
    let c: f64 = (0..n).filter(|j| *j != i).map(|j| m[j][i].abs()).sum();
    let r: f64 = (0..n).filter(|j| *j != i).map(|j| m[i][j].abs()).sum();
    if c == 0.0 || r == 0.0 {
        return None;
    }
    let mut f = 1.0;
    let (mut cc, mut rr) = (c, r);
    while cc < rr / 2.0 {
        f *= 2.0;
        cc *= 2.0;
        rr /= 2.0;
    }
    while cc > rr * 2.0 {
        f /= 2.0;
        cc /= 2.0;
        rr *= 2.0;
    }
    ((cc + rr) < 0.95 * (c + r)).then_some(f)
}

/// Parlett–Reinsch balancing of the top-left `n×n` block: a diagonal similarity by powers of
/// two (exact, eigenvalues unchanged) that evens out each row's and column's size, so that
/// the characteristic polynomial of a badly scaled matrix keeps its small roots.
fn balance(m: &mut Mat4, n: usize) {
    for _ in 0..MAX_SWEEPS {
        let mut changed = false;
        for i in 0..n {
            if let Some(f) = balance_factor(m, n, i) {
                changed = true;
                for j in 0..n {
                    m[i][j] /= f;
                    m[j][i] *= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
}
