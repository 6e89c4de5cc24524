//! Fixed-size 2-vectors and 2×2 matrices on the stack.
//!
//! A 2-link arm needs nothing bigger, and closed forms on these beat any general
//! linear-algebra crate: every operation here is a handful of multiply-adds.
//!
//! The Riccati solvers ([`crate::lqr`]) need a little more, kept in submodules on stack
//! arrays: `dense` (products, Gauss–Jordan solves, norms, the matrix exponential), `eigen`
//! (symmetric Jacobi, eigenvalues of a real 4×4 matrix) and `complex` (the arithmetic of
//! their roots).

pub(crate) mod complex;
pub(crate) mod dense;
pub(crate) mod eigen;
pub(crate) mod qr_eigen;

pub use complex::Complex;
pub use eigen::eigenvalues4;

/// A 2-vector: joint values `[q1, q2]` or Cartesian values `[x, y]`.
pub type Vec2 = [f64; 2];

/// A 2×2 matrix stored row-major: `m[row][col]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mat2(pub [[f64; 2]; 2]);

impl Mat2 {
    /// The zero matrix.
    pub const ZERO: Mat2 = Mat2([[0.0, 0.0], [0.0, 0.0]]);
    /// The identity matrix.
    pub const IDENTITY: Mat2 = Mat2([[1.0, 0.0], [0.0, 1.0]]);

    /// A diagonal matrix `diag(a, b)`.
    #[inline]
    pub const fn diag(a: f64, b: f64) -> Mat2 {
        Mat2([[a, 0.0], [0.0, b]])
    }

    /// Entry at `row`, `col` (0-based).
    #[inline]
    pub fn get(&self, row: usize, col: usize) -> f64 {
        self.0[row][col]
    }

    /// Matrix–vector product `A v`.
    #[inline]
    pub fn mul_vec(&self, v: Vec2) -> Vec2 {
        let a = &self.0;
        [
            a[0][0] * v[0] + a[0][1] * v[1],
            a[1][0] * v[0] + a[1][1] * v[1],
        ]
    }

    /// Transposed product `Aᵀ v`, without forming `Aᵀ`.
    #[inline]
    pub fn tr_mul_vec(&self, v: Vec2) -> Vec2 {
        let a = &self.0;
        [
            a[0][0] * v[0] + a[1][0] * v[1],
            a[0][1] * v[0] + a[1][1] * v[1],
        ]
    }

    /// Matrix product `A B`.
    #[inline]
    pub fn mul(&self, b: &Mat2) -> Mat2 {
        let a = &self.0;
        let b = &b.0;
        Mat2([
            [
                a[0][0] * b[0][0] + a[0][1] * b[1][0],
                a[0][0] * b[0][1] + a[0][1] * b[1][1],
            ],
            [
                a[1][0] * b[0][0] + a[1][1] * b[1][0],
                a[1][0] * b[0][1] + a[1][1] * b[1][1],
            ],
        ])
    }

    /// Sum `A + B`.
    #[inline]
    pub fn add(&self, b: &Mat2) -> Mat2 {
        let (a, b) = (&self.0, &b.0);
        Mat2([
            [a[0][0] + b[0][0], a[0][1] + b[0][1]],
            [a[1][0] + b[1][0], a[1][1] + b[1][1]],
        ])
    }

    /// Scaled matrix `s A`.
    #[inline]
    pub fn scale(&self, s: f64) -> Mat2 {
        let a = &self.0;
        Mat2([[s * a[0][0], s * a[0][1]], [s * a[1][0], s * a[1][1]]])
    }

    /// Transpose `Aᵀ`.
    #[inline]
    pub fn transpose(&self) -> Mat2 {
        let a = &self.0;
        Mat2([[a[0][0], a[1][0]], [a[0][1], a[1][1]]])
    }

    /// Determinant `a11 a22 − a12 a21`.
    #[inline]
    pub fn det(&self) -> f64 {
        let a = &self.0;
        a[0][0] * a[1][1] - a[0][1] * a[1][0]
    }

    /// Inverse `adj(A) / det(A)`, or `None` when `det(A)` is zero or not finite.
    #[inline]
    pub fn inverse(&self) -> Option<Mat2> {
        let d = self.det();
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        let a = &self.0;
        let k = 1.0 / d;
        Some(Mat2([
            [a[1][1] * k, -a[0][1] * k],
            [-a[1][0] * k, a[0][0] * k],
        ]))
    }

    /// Solve `A x = b` by Cramer's rule, or `None` when `A` is singular.
    #[inline]
    pub fn solve(&self, b: Vec2) -> Option<Vec2> {
        let d = self.det();
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        let a = &self.0;
        Some([
            (b[0] * a[1][1] - a[0][1] * b[1]) / d,
            (a[0][0] * b[1] - a[1][0] * b[0]) / d,
        ])
    }

    /// Singular values `(σ_max, σ_min)`, in closed form for 2×2.
    ///
    /// σ² are the eigenvalues of `AᵀA`: with `s = ‖A‖_F²` and `d = |det A|`,
    /// `σ_max,min = ( √(s + 2d) ± √(s − 2d) ) / 2`.
    pub fn singular_values(&self) -> (f64, f64) {
        let a = &self.0;
        let s = a[0][0] * a[0][0] + a[0][1] * a[0][1] + a[1][0] * a[1][0] + a[1][1] * a[1][1];
        let d = self.det().abs();
        let p = (s + 2.0 * d).max(0.0).sqrt();
        let m = (s - 2.0 * d).max(0.0).sqrt();
        ((p + m) / 2.0, ((p - m) / 2.0).max(0.0))
    }

    /// Whether every entry is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.0.iter().flatten().all(|v| v.is_finite())
    }
}

/// `a + b`.
#[inline]
pub fn add(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] + b[0], a[1] + b[1]]
}

/// `a − b`.
#[inline]
pub fn sub(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] - b[0], a[1] - b[1]]
}

/// `s a`.
#[inline]
pub fn scale(s: f64, a: Vec2) -> Vec2 {
    [s * a[0], s * a[1]]
}

/// Dot product `a · b`.
#[inline]
pub fn dot(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Euclidean norm `‖a‖`.
#[inline]
pub fn norm(a: Vec2) -> f64 {
    a[0].hypot(a[1])
}

/// Whether both components are finite.
#[inline]
pub fn is_finite(a: Vec2) -> bool {
    a[0].is_finite() && a[1].is_finite()
}
