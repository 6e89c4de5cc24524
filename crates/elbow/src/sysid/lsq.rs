//! Small dense least squares for the fit: rows are folded one at a time into an upper
//! triangular system by Givens rotations (no normal equations, so the conditioning is that of
//! the regressor, not its square), runs combine by folding their triangles, and the bounded
//! problem is solved exactly on the small triangle.
//!
//! Sizes: at most [`P`] unknowns; everything lives on the stack.

/// Largest number of unknowns (the base parameters of the richest model).
pub const P: usize = 9;

/// The reduced least-squares problem `min |A θ − y|²` of every row folded so far, held as
/// `R θ ≈ z` with `R` upper triangular (`AᵀA = RᵀR`) plus the residual left out of it:
/// `|A θ − y|² = |R θ − z|² + rest`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// Number of unknowns in use (`≤ P`).
    pub n: usize,
    /// Upper triangular factor (rows and columns beyond `n` are zero).
    pub r: [[f64; P]; P],
    /// Rotated right-hand side.
    pub z: [f64; P],
    /// Squared residual no choice of θ can remove.
    pub rest: f64,
    /// Rows folded in.
    pub rows: usize,
}

impl Triangle {
    /// An empty problem with `n` unknowns.
    pub fn new(n: usize) -> Triangle {
        Triangle {
            n: n.min(P),
            r: [[0.0; P]; P],
            z: [0.0; P],
            rest: 0.0,
            rows: 0,
        }
    }

    /// Fold in the row `a · θ ≈ y` (one Givens rotation per column).
    pub fn add_row(&mut self, a: &[f64; P], y: f64) {
        let mut row = *a;
        let mut rhs = y;
        for k in 0..self.n {
            if row[k] == 0.0 {
                continue;
            }
            let (rk, xk) = (self.r[k][k], row[k]);
            // √(r² + x²) directly: `hypot`'s scaling costs more than the whole rotation here
            // (and the fit folds ~3 M rows per law); it is the fallback where the squares
            // would overflow or underflow.
            let sq = (rk * rk + xk * xk).sqrt();
            let h = if sq.is_finite() && sq > 1e-150 {
                sq
            } else {
                rk.hypot(xk)
            };
            let (c, s) = (rk / h, xk / h);
            for j in k..self.n {
                let (u, v) = (self.r[k][j], row[j]);
                self.r[k][j] = c * u + s * v;
                row[j] = -s * u + c * v;
            }
            let u = self.z[k];
            self.z[k] = c * u + s * rhs;
            rhs = -s * u + c * rhs;
        }
        self.rest += rhs * rhs;
        self.rows += 1;
    }

    /// Fold in another problem over the same unknowns (the rows of both).
    pub fn merge(&mut self, other: &Triangle) {
        for i in 0..other.n {
            let rows = self.rows;
            self.add_row(&other.r[i], other.z[i]);
            self.rows = rows;
        }
        self.rest += other.rest;
        self.rows += other.rows;
    }

    /// Squared residual `|A θ − y|²` at θ.
    pub fn residual(&self, theta: &[f64; P]) -> f64 {
        let mut sum = self.rest;
        for i in 0..self.n {
            let fit: f64 = (i..self.n).map(|j| self.r[i][j] * theta[j]).sum();
            sum += (fit - self.z[i]).powi(2);
        }
        sum
    }

    /// Least squares with the unknowns in `fixed` held at 0 (a bit mask); `None` if the
    /// remaining columns are rank deficient (a zero pivot after re-triangulation).
    pub fn solve_with_fixed(&self, fixed: u32) -> Option<[f64; P]> {
        let mut t = Triangle::new(self.n);
        for i in 0..self.n {
            let mut row = self.r[i];
            for (j, v) in row.iter_mut().enumerate() {
                if fixed & (1 << j) != 0 {
                    *v = 0.0;
                }
            }
            t.add_row(&row, self.z[i]);
        }
        let scale = (0..self.n).map(|i| self.r[i][i].abs()).fold(0.0, f64::max);
        let mut theta = [0.0; P];
        for i in (0..self.n).rev() {
            if fixed & (1 << i) != 0 {
                continue;
            }
            if t.r[i][i].abs() <= 1e-13 * scale {
                return None;
            }
            let s: f64 = (i + 1..self.n).map(|j| t.r[i][j] * theta[j]).sum();
            theta[i] = (t.z[i] - s) / t.r[i][i];
        }
        Some(theta)
    }

    /// `min |A θ − y|²` subject to `θ_j ≥ 0` for `j` in `bounded` (a bit mask). The problem is
    /// convex, so its minimiser is the unconstrained minimiser on one face `{θ_j = 0, j ∈ S}`;
    /// with at most a handful of bounded unknowns every face is tried and the best feasible
    /// one kept (exact, no iteration). Returns θ and the mask of bounds that are active.
    pub fn solve_bounded(&self, bounded: u32) -> Option<([f64; P], u32)> {
        let bits: Vec<u32> = (0..self.n as u32)
            .filter(|j| bounded & (1 << j) != 0)
            .collect();
        let mut best: Option<([f64; P], u32, f64)> = None;
        for subset in 0..(1u32 << bits.len()) {
            let fixed = bits
                .iter()
                .enumerate()
                .filter(|(k, _)| subset & (1 << k) != 0)
                .fold(0u32, |m, (_, &j)| m | (1 << j));
            let Some(theta) = self.solve_with_fixed(fixed) else {
                continue;
            };
            if bits.iter().any(|&j| theta[j as usize] < 0.0) {
                continue;
            }
            let cost = self.residual(&theta);
            if best.as_ref().is_none_or(|b| cost < b.2) {
                best = Some((theta, fixed, cost));
            }
        }
        best.map(|(theta, fixed, _)| (theta, fixed))
    }

    /// Singular values of `R` (= those of `A`), largest first, and the right singular
    /// vectors (columns of `V`), by one-sided Jacobi on `Rᵀ`'s columns.
    pub fn svd(&self) -> ([f64; P], [[f64; P]; P]) {
        let n = self.n;
        // Work on U = R V: columns of R rotated until orthogonal.
        let mut u = [[0.0; P]; P]; // u[col][row]
        for (col, uc) in u.iter_mut().enumerate().take(n) {
            for (row, v) in uc.iter_mut().enumerate().take(n) {
                *v = self.r[row][col];
            }
        }
        let mut v = [[0.0; P]; P]; // v[col][row]
        for (i, vi) in v.iter_mut().enumerate().take(n) {
            vi[i] = 1.0;
        }
        for _sweep in 0..60 {
            let mut off = 0.0f64;
            for p in 0..n {
                for q in p + 1..n {
                    let alpha: f64 = u[p][..n].iter().map(|x| x * x).sum();
                    let beta: f64 = u[q][..n].iter().map(|x| x * x).sum();
                    let gamma: f64 = (0..n).map(|k| u[p][k] * u[q][k]).sum();
                    if gamma == 0.0 {
                        continue;
                    }
                    off = off.max(gamma.abs() / (alpha * beta).sqrt());
                    let zeta = (beta - alpha) / (2.0 * gamma);
                    let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                    let c = 1.0 / (1.0 + t * t).sqrt();
                    let s = c * t;
                    for m in [&mut u, &mut v] {
                        for k in 0..n {
                            let (a, b) = (m[p][k], m[q][k]);
                            m[p][k] = c * a - s * b;
                            m[q][k] = s * a + c * b;
                        }
                    }
                }
            }
            if off < 1e-15 {
                break;
            }
        }
        let mut order: Vec<usize> = (0..n).collect();
        let norms: Vec<f64> = (0..n)
            .map(|c| u[c][..n].iter().map(|x| x * x).sum::<f64>().sqrt())
            .collect();
        order.sort_by(|&a, &b| norms[b].total_cmp(&norms[a]));
        let mut sigma = [0.0; P];
        let mut vecs = [[0.0; P]; P];
        for (k, &c) in order.iter().enumerate() {
            sigma[k] = norms[c];
            vecs[k] = v[c];
        }
        (sigma, vecs)
    }

    /// Diagonal of `(RᵀR)⁻¹` (the unscaled parameter variances), `None` if `R` is singular.
    pub fn inverse_gram_diagonal(&self) -> Option<[f64; P]> {
        let n = self.n;
        let mut out = [0.0; P];
        // (RᵀR)⁻¹ = R⁻¹ R⁻ᵀ: diag = row norms² of R⁻¹. Solve R x = e_k column by column.
        let mut inv = [[0.0; P]; P];
        for k in 0..n {
            for i in (0..=k).rev() {
                if self.r[i][i] == 0.0 {
                    return None;
                }
                let rhs = if i == k { 1.0 } else { 0.0 };
                let s: f64 = (i + 1..=k).map(|j| self.r[i][j] * inv[j][k]).sum();
                inv[i][k] = (rhs - s) / self.r[i][i];
            }
        }
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = inv[i][i..n].iter().map(|x| x * x).sum();
        }
        Some(out)
    }
}

/// Solve the dense `n × n` system `m x = rhs` in place (Gaussian elimination with partial
/// pivoting); `rhs` holds `x` on return. Used for the filter's initial state.
pub fn solve_dense<const N: usize>(m: &mut [[f64; N]; N], rhs: &mut [f64; N], n: usize) {
    for k in 0..n {
        let pivot = (k..n)
            .max_by(|&a, &b| m[a][k].abs().total_cmp(&m[b][k].abs()))
            .unwrap_or(k);
        m.swap(k, pivot);
        rhs.swap(k, pivot);
        for i in k + 1..n {
            let f = m[i][k] / m[k][k];
            for j in k..n {
                m[i][j] -= f * m[k][j];
            }
            rhs[i] -= f * rhs[k];
        }
    }
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| m[k][j] * rhs[j]).sum();
        rhs[k] = (rhs[k] - s) / m[k][k];
    }
}
