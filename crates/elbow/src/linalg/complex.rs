//! Complex arithmetic on `[re, im]` pairs: just what the eigenvalue solvers need.

/// A complex number `[re, im]` (an eigenvalue).
pub type Complex = [f64; 2];

/// `a + b`.
pub(crate) fn cadd(a: Complex, b: Complex) -> Complex {
    [a[0] + b[0], a[1] + b[1]]
}
/// `a − b`.
pub(crate) fn csub(a: Complex, b: Complex) -> Complex {
    [a[0] - b[0], a[1] - b[1]]
}
/// `a b`.
pub(crate) fn cmul(a: Complex, b: Complex) -> Complex {
    [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]]
}
/// `a / b = a b̄ / |b|²` (no guard: a zero `b` gives non-finite parts, which callers test).
pub(crate) fn cdiv(a: Complex, b: Complex) -> Complex {
    let d = b[0] * b[0] + b[1] * b[1];
    [
        (a[0] * b[0] + a[1] * b[1]) / d,
        (a[1] * b[0] - a[0] * b[1]) / d,
    ]
}
