//! Small dense linear algebra on stack arrays `[[f64; C]; R]` (row-major), sized at compile
//! time: products, sums, Gauss–Jordan solves and inverses, norms, the matrix exponential.
//! Nothing allocates. Index loops mirror the formulas they compute; the negated comparison
//! in `eliminate` is deliberate, so that a NaN pivot counts as a failure.

#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![allow(clippy::needless_range_loop)]

/// A 4×4 matrix, row-major (the size of the arm's state).
pub(crate) type Mat4 = [[f64; 4]; 4];

/// Matrix product `A B`.
pub(crate) fn mul<const R: usize, const K: usize, const C: usize>(
    a: &[[f64; K]; R],
    b: &[[f64; C]; K],
) -> [[f64; C]; R] {
    let mut out = [[0.0; C]; R];
    for i in 0..R {
        for k in 0..K {
            let aik = a[i][k];
            for j in 0..C {
                out[i][j] += aik * b[k][j];
            }
        }
    }
    out
}

/// Transpose `Aᵀ`.
pub(crate) fn transpose<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> [[f64; R]; C] {
    let mut out = [[0.0; R]; C];
    for i in 0..R {
        for j in 0..C {
            out[j][i] = a[i][j];
        }
    }
    out
}

/// Sum `A + B`.
pub(crate) fn add<const R: usize, const C: usize>(
    a: &[[f64; C]; R],
    b: &[[f64; C]; R],
) -> [[f64; C]; R] {
    let mut out = *a;
    for i in 0..R {
        for j in 0..C {
            out[i][j] += b[i][j];
        }
    }
    out
}

/// Difference `A − B`.
pub(crate) fn sub<const R: usize, const C: usize>(
    a: &[[f64; C]; R],
    b: &[[f64; C]; R],
) -> [[f64; C]; R] {
    let mut out = *a;
    for i in 0..R {
        for j in 0..C {
            out[i][j] -= b[i][j];
        }
    }
    out
}

/// Scaled matrix `s A`.
pub(crate) fn scale<const R: usize, const C: usize>(a: &[[f64; C]; R], s: f64) -> [[f64; C]; R] {
    let mut out = *a;
    for v in out.iter_mut().flatten() {
        *v *= s;
    }
    out
}

/// The identity `I` (N×N).
pub(crate) fn eye<const N: usize>() -> [[f64; N]; N] {
    let mut out = [[0.0; N]; N];
    for (i, row) in out.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    out
}

/// The symmetric part `(A + Aᵀ) / 2`.
pub(crate) fn symmetrize(a: &Mat4) -> Mat4 {
    let mut out = *a;
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] = 0.5 * (a[i][j] + a[j][i]);
        }
    }
    out
}

/// The Frobenius norm `‖A‖_F = √(Σ a_ij²)`.
pub(crate) fn frobenius<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> f64 {
    a.iter().flatten().map(|v| v * v).sum::<f64>().sqrt()
}

/// The 1-norm (largest column sum).
pub(crate) fn norm1<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> f64 {
    (0..C)
        .map(|j| (0..R).map(|i| a[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Gauss–Jordan elimination with partial pivoting: `X` with `A X = B`, or `None` when a pivot
/// vanishes.
pub(crate) fn solve<const N: usize, const C: usize>(
    a: &[[f64; N]; N],
    b: &[[f64; C]; N],
) -> Option<[[f64; C]; N]> {
    let (x, _) = eliminate(a, b)?;
    Some(x)
}

/// `A⁻¹` and `det A`.
pub(crate) fn inverse<const N: usize>(a: &[[f64; N]; N]) -> Option<([[f64; N]; N], f64)> {
    eliminate(a, &eye::<N>())
}

/// Gauss–Jordan elimination with partial pivoting: `X` with `A X = B` and `det A`, or
/// `None` when a pivot vanishes.
pub(crate) fn eliminate<const N: usize, const C: usize>(
    a: &[[f64; N]; N],
    b: &[[f64; C]; N],
) -> Option<([[f64; C]; N], f64)> {
    let mut m = *a;
    let mut x = *b;
    let mut det = 1.0;
    let size = norm1(a);
    for col in 0..N {
        let mut p = col;
        for r in col + 1..N {
            if m[r][col].abs() > m[p][col].abs() {
                p = r;
            }
        }
        let pivot = m[p][col];
        // Only an exact zero (or a non-finite value) stops it: badly scaled weights make small
        // pivots legitimately, and every answer is judged by its residual afterwards.
        if !(pivot.abs() > f64::MIN_POSITIVE * size) || !pivot.is_finite() {
            return None;
        }
        if p != col {
            m.swap(p, col);
            x.swap(p, col);
            det = -det;
        }
        det *= pivot;
        let inv = 1.0 / pivot;
        for r in 0..N {
            if r == col {
                continue;
            }
            let f = m[r][col] * inv;
            if f == 0.0 {
                continue;
            }
            for k in col..N {
                m[r][k] -= f * m[col][k];
            }
            for k in 0..C {
                x[r][k] -= f * x[col][k];
            }
        }
    }
    for r in 0..N {
        let inv = 1.0 / m[r][r];
        for k in 0..C {
            x[r][k] *= inv;
        }
    }
    Some((x, det))
}

/// Least squares by Householder QR: `X` minimising `‖A X − B‖_F` for a tall `A` (`R ≥ N`
/// rows), or `None` when a column of `A` is (numerically exactly) dependent on the others.
///
/// `A = Q R` with `Q` orthogonal (a product of reflections `I − 2 v vᵀ / vᵀv`) and `R` upper
/// triangular; then `R X = (Qᵀ B)[..N]` by back substitution. Unlike the normal equations
/// `AᵀA X = Aᵀ B`, this does not square `A`'s condition number.
pub(crate) fn least_squares<const R: usize, const N: usize, const C: usize>(
    a: &[[f64; N]; R],
    b: &[[f64; C]; R],
) -> Option<[[f64; C]; N]> {
    let mut m = *a;
    let mut y = *b;
    let size = frobenius(a);
    for col in 0..N {
        let norm = (col..R).map(|i| m[i][col] * m[i][col]).sum::<f64>().sqrt();
        if !(norm > f64::MIN_POSITIVE * size) || !norm.is_finite() {
            return None;
        }
        // v = x + sign(x₀) ‖x‖ e₀ (no cancellation); the reflection maps x to −sign(x₀) ‖x‖ e₀.
        let alpha = if m[col][col] < 0.0 { norm } else { -norm };
        let mut v = [0.0; R];
        for i in col..R {
            v[i] = m[i][col];
        }
        v[col] -= alpha;
        let vv: f64 = (col..R).map(|i| v[i] * v[i]).sum();
        for j in col..N {
            let f = 2.0 * (col..R).map(|i| v[i] * m[i][j]).sum::<f64>() / vv;
            for i in col..R {
                m[i][j] -= f * v[i];
            }
        }
        for j in 0..C {
            let f = 2.0 * (col..R).map(|i| v[i] * y[i][j]).sum::<f64>() / vv;
            for i in col..R {
                y[i][j] -= f * v[i];
            }
        }
    }
    let mut x = [[0.0; C]; N];
    for i in (0..N).rev() {
        for j in 0..C {
            let mut t = y[i][j];
            for k in i + 1..N {
                t -= m[i][k] * x[k][j];
            }
            x[i][j] = t / m[i][i];
        }
    }
    Some(x)
}

/// The 4×4 matrix of a row-major 16-vector.
pub(crate) fn unvec(x: &[[f64; 1]; 16]) -> Option<Mat4> {
    Some(std::array::from_fn(|i| {
        std::array::from_fn(|j| x[4 * i + j][0])
    }))
}

/// The matrix exponential `e^M` by scaling and squaring, its Taylor series summed to
/// convergence; `None` for a non-finite input or result.
pub(crate) fn expm<const N: usize>(m: &[[f64; N]; N]) -> Option<[[f64; N]; N]> {
    let norm = norm1(m);
    if !norm.is_finite() {
        return None;
    }
    // Scale by 2^-s so that ‖M‖₁ ≤ 1/2; the Taylor series then converges fast.
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    if s > 1000 {
        return None;
    }
    let ms = scale(m, 0.5f64.powi(s));
    let mut sum = eye::<N>();
    let mut term = eye::<N>();
    for k in 1..=60 {
        term = scale(&mul(&term, &ms), 1.0 / k as f64);
        sum = add(&sum, &term);
        if norm1(&term) <= f64::EPSILON * 1e-2 * norm1(&sum) {
            break;
        }
    }
    for _ in 0..s {
        sum = mul(&sum, &sum);
    }
    sum.iter().flatten().all(|v| v.is_finite()).then_some(sum)
}
