//! The continuous-time algebraic Riccati equation (CARE): the sign function of the
//! Hamiltonian, then Newton–Kleinman refinement (see the [module](super) for the equations).

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use super::checks::{check_inputs, check_stabilizable, lyapunov_certificate};
use super::{refine, riccati_error, Mat4, Mat4x2, Riccati, MAX_ITERATIONS, RESIDUAL_TOLERANCE};
use crate::error::Result;
use crate::linalg::dense::{
    add, frobenius, inverse, least_squares, mul, scale, solve, sub, symmetrize, transpose, unvec,
};
use crate::linalg::eigen::{balancing_scales, symmetric_eigen};
use crate::linalg::eigenvalues4;

/// Solve the CARE `Aᵀ S + S A − S B R⁻¹ Bᵀ S + Q = 0` for its stabilising solution, and
/// `K = R⁻¹ Bᵀ S`. `Q` symmetric positive semi-definite, `R` symmetric positive definite.
///
/// Method: sign function of the Hamiltonian with determinant scaling (converged to a relative
/// step below 1e-12), then Newton–Kleinman steps while the residual falls.
///
/// Errors: [`Error::InvalidSetting`](crate::Error::InvalidSetting) for a non-finite input, an `R` that is not positive
/// definite or a `Q` that is not symmetric; [`Error::Unstabilizable`](crate::Error::Unstabilizable) with the mode no input
/// reaches; [`Error::Riccati`](crate::Error::Riccati) when an iteration does not converge within
/// [`MAX_ITERATIONS`] or the relative residual exceeds [`RESIDUAL_TOLERANCE`], or when the
/// closed loop `A − B K` is not stable.
pub fn care(a: &Mat4, b: &Mat4x2, q: &Mat4, r: &[[f64; 2]; 2]) -> Result<Riccati> {
    let rinv = check_inputs(a, b, q, r)?;
    // The solve is the test of stabilisability: a rank test on [B, AB, A²B, A³B] alone
    // refused damped and badly scaled arms that SciPy balances (issue 18, item 9). Only when
    // the solve fails does the Kalman decomposition say which mode no input reaches.
    let solved = match state_units(a) {
        None => solve_care(a, b, q, &rinv),
        Some(d) => solve_in_units(a, b, q, &rinv, &d),
    };
    // A failure is tried once more in the Hamiltonian's own balanced units, which weigh G and
    // Q as well as A (a milligram arm: ‖G‖ ~ 1e24 against ‖A‖ ~ 1e4). Only then, so that the
    // designs the first solve finds keep their bits.
    let solved = solved.or_else(|e| match hamiltonian_units(a, b, q, &rinv) {
        Some(d) => solve_in_units(a, b, q, &rinv, &d).map_err(|_| e),
        None => Err(e),
    });
    solved.or_else(|e| {
        check_stabilizable(a, b, false)?;
        Err(e)
    })
}

/// Benner's symplectic balancing of the Hamiltonian (as SciPy's
/// `solve_continuous_are(balanced=True)`): the Parlett–Reinsch scales `t` of `|H|` (its
/// diagonal left out), made symplectic as `T = diag(D, D⁻¹)` with
/// `d_i = 2^(−round((log₂ t_{i+4} − log₂ t_i) / 2))`; `T⁻¹ H T` is the Hamiltonian of the
/// same CARE in the state units `x = D x'`. `None` when `D = I`.
fn hamiltonian_units(a: &Mat4, b: &Mat4x2, q: &Mat4, rinv: &[[f64; 2]; 2]) -> Option<[f64; 4]> {
    let g = mul(&mul(b, rinv), &transpose(b));
    let mut m = hamiltonian(a, &g, q);
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = if i == j { 0.0 } else { v.abs() };
        }
    }
    let t = balancing_scales(&m);
    let d: [f64; 4] =
        std::array::from_fn(|i| 2f64.powf(-((t[i + 4].log2() - t[i].log2()) / 2.0).round()));
    d.iter().any(|v| *v != 1.0).then_some(d)
}

/// The balancing scales of `A` (`x = D x'`) when they span more than `2^6`, else `None`:
/// well-scaled arms are solved as they are, so the designs that worked keep their bits.
fn state_units(a: &Mat4) -> Option<[f64; 4]> {
    let d = balancing_scales(a);
    let (lo, hi) = d.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(*v), hi.max(*v))
    });
    (hi / lo > 64.0).then_some(d)
}

/// [`solve_care`] in the balanced state units `x = D x'`: `A' = D⁻¹ A D`, `B' = D⁻¹ B`,
/// `Q' = D Q D`, then back, `S = D⁻¹ S' D⁻¹`, `K = K' D⁻¹` (the closed loop is similar, so
/// its eigenvalues are the same); the residual is that of `S` in the original units.
fn solve_in_units(
    a: &Mat4,
    b: &Mat4x2,
    q: &Mat4,
    rinv: &[[f64; 2]; 2],
    d: &[f64; 4],
) -> Result<Riccati> {
    let mut a1 = *a;
    let mut b1 = *b;
    let mut q1 = *q;
    for i in 0..4 {
        for j in 0..4 {
            a1[i][j] *= d[j] / d[i];
            q1[i][j] *= d[i] * d[j];
        }
        for j in 0..2 {
            b1[i][j] /= d[i];
        }
    }
    let mut r = solve_care(&a1, &b1, &q1, rinv)?;
    for i in 0..4 {
        for j in 0..4 {
            r.s[i][j] /= d[i] * d[j];
        }
    }
    for row in r.k.iter_mut() {
        for j in 0..4 {
            row[j] /= d[j];
        }
    }
    let g = mul(&mul(b, rinv), &transpose(b));
    r.residual = care_residual(a, &g, q, &r.s);
    if !(r.residual <= RESIDUAL_TOLERANCE) {
        return Err(riccati_error(
            "continuous",
            "the solution fails the residual check",
            r.iterations,
            r.residual,
        ));
    }
    Ok(r)
}

/// [`care`] after its input checks: sign iteration, Newton–Kleinman, residual and
/// closed-loop checks.
fn solve_care(a: &Mat4, b: &Mat4x2, q: &Mat4, rinv: &[[f64; 2]; 2]) -> Result<Riccati> {
    let rinv = *rinv;
    let g = mul(&mul(b, &rinv), &transpose(b));
    // Balance the Hamiltonian's off-diagonal blocks: with S = σ S̃ the equation reads
    // Aᵀ S̃ + S̃ A − S̃ (σ G) S̃ + Q/σ = 0, i.e. the similarity diag(I, I/σ) of H. Expensive
    // torque (r = 1e6) or a milligram arm (G ~ 1e24) put ‖G‖ and ‖Q‖ dozens of decades apart,
    // and the sign iteration then converged to a non-stabilising S. σ is a power of two
    // (exact), and 1 where it would be within 2^8 of 1, so the designs that
    // worked before keep their bits.
    let sigma = hamiltonian_balance(&g, q);
    let (gs, qs) = (scale(&g, sigma), scale(q, 1.0 / sigma));
    let mut z = hamiltonian(a, &gs, &qs);
    let mut iterations = sign_iteration(&mut z)?;
    let s0 = scale(&stable_subspace(&z, iterations)?, sigma);
    // Newton–Kleinman: (A − G S)ᵀ S' + S' (A − G S) = −(Q + S G S).
    let (s, res) = refine(
        symmetrize(&s0),
        &mut iterations,
        |s| care_residual(a, &g, q, s),
        |s| lyapunov(&sub(a, &mul(&g, s)), &add(q, &mul(&mul(s, &g), s))),
    );
    if !(res <= RESIDUAL_TOLERANCE) {
        return Err(riccati_error(
            "continuous",
            "the solution fails the residual check",
            iterations,
            res,
        ));
    }
    let k = mul(&mul(&rinv, &transpose(b)), &s);
    let eig = eigenvalues4(&sub(a, &mul(b, &k)));
    // A mode no input reaches keeps its eigenvalue in the closed loop; on the imaginary axis
    // it comes out as ±1e-16 either side, so "stable" needs a margin of a few ulps of the
    // spectrum's size.
    let size = eig.iter().map(|l| l[0].hypot(l[1])).fold(0.0, f64::max);
    // A spectrum spanning many decades (a milligram arm's) reads its smallest eigenvalues to
    // less than that margin; then the Lyapunov certificate `S ≻ 0`, `−(Acᵀ S + S Ac) ≻ 0`
    // decides.
    let unstable = eig.iter().find(|l| !(l[0] < 0.0)).or_else(|| {
        let marginal = eig.iter().find(|l| !(l[0] < -1e-12 * size));
        marginal.filter(|_| !lyapunov_certificate(&sub(a, &mul(b, &k)), &s, false))
    });
    if let Some(l) = unstable {
        return Err(riccati_error(
            "continuous",
            &format!(
                "the closed loop A - B K is not stable (eigenvalue {} + {}i)",
                l[0], l[1]
            ),
            iterations,
            res,
        ));
    }
    Ok(Riccati {
        s,
        k,
        residual: res,
        iterations,
        closed_loop_eigenvalues: eig,
    })
}

/// The Hamiltonian `H = [[A, −G], [−Q, −Aᵀ]]` (8×8), `G = B R⁻¹ Bᵀ`.
fn hamiltonian(a: &Mat4, g: &Mat4, q: &Mat4) -> [[f64; 8]; 8] {
    let mut z = [[0.0; 8]; 8];
    for i in 0..4 {
        for j in 0..4 {
            z[i][j] = a[i][j];
            z[i][j + 4] = -g[i][j];
            z[i + 4][j] = -q[i][j];
            z[i + 4][j + 4] = -a[j][i];
        }
    }
    z
}

/// Newton's iteration for the matrix sign function, `Z ← (Z / c + c Z⁻¹) / 2` with the
/// determinant scaling `c = |det Z|^(1/8)`, in place, from `Z = H` to `sign H`; the iterations
/// it took.
fn sign_iteration(z: &mut [[f64; 8]; 8]) -> Result<usize> {
    let mut iterations = 0;
    let mut last_step = f64::INFINITY;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let Some((zi, det)) = inverse(z) else {
            return Err(riccati_error(
                "continuous",
                "the Hamiltonian has eigenvalues on the imaginary axis (singular in the sign iteration); \
                 give positive state weights",
                iterations,
                f64::NAN,
            ));
        };
        // Determinant scaling c = |det Z|^(1/8) makes the iteration converge in a few steps.
        let c = det.abs().powf(1.0 / 8.0);
        let c = if c.is_finite() && c > 0.0 { c } else { 1.0 };
        let mut step = 0.0;
        let mut size = 0.0;
        for i in 0..8 {
            for j in 0..8 {
                let new = 0.5 * (z[i][j] / c + c * zi[i][j]);
                step += (new - z[i][j]).abs();
                size += new.abs();
                z[i][j] = new;
            }
        }
        // Quadratic convergence ends at round-off: stop there, or when the steps stop
        // shrinking once they are already small.
        if step <= 1e-12 * size || (step <= 1e-8 * size && step >= last_step) {
            return Ok(iterations);
        }
        last_step = step;
    }
    Err(riccati_error(
        "continuous",
        "the sign iteration did not converge: the Hamiltonian is too ill-conditioned, as with \
         torque weights R many orders of magnitude away from the state weights Q; give weights \
         closer in size",
        iterations,
        f64::NAN,
    ))
}

/// The first estimate of `S` from `W = sign H`: the stable invariant subspace `[I; S]`
/// satisfies `(W + I)[I; S] = 0`, i.e. `[W12; W22 + I] S = −[W11 + I; W21]`, solved in the
/// least-squares sense (normal equations where `[W12; W22 + I]` is well conditioned,
/// Householder QR where it is not).
fn stable_subspace(z: &[[f64; 8]; 8], iterations: usize) -> Result<Mat4> {
    let mut lhs = [[0.0; 4]; 8];
    let mut rhs = [[0.0; 4]; 8];
    for i in 0..4 {
        for j in 0..4 {
            let id = if i == j { 1.0 } else { 0.0 };
            lhs[i][j] = z[i][j + 4];
            lhs[i + 4][j] = z[i + 4][j + 4] + id;
            rhs[i][j] = -(z[i][j] + id);
            rhs[i + 4][j] = -z[i + 4][j];
        }
    }
    // The normal equations square the condition number of L = [W12; W22 + I]. While
    // cond(L)² < 1e12 they keep 4 digits or more, which the Newton steps then restore (the
    // usual weights give 1e8 to 1e11), and they are kept there so the designs that worked keep
    // their bits. Past that (expensive torque: r = 1e6 gives cond(L)² ~ 1e18, no digit left)
    // Householder QR, which does not square it.
    let lt = transpose(&lhs);
    let gram = mul(&lt, &lhs);
    let (vals, _) = symmetric_eigen(&gram);
    let (lo, hi) = vals.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(*v), hi.max(*v))
    });
    let solved = if lo > 1e-12 * hi {
        solve(&gram, &mul(&lt, &rhs))
    } else {
        least_squares(&lhs, &rhs)
    };
    solved.ok_or_else(|| {
        riccati_error(
            "continuous",
            "the stable invariant subspace has no graph form [I; S]",
            iterations,
            f64::NAN,
        )
    })
}

/// The scale `σ = 2^k` that brings `‖σ G‖_F` and `‖Q / σ‖_F` together,
/// `σ ≈ sqrt(‖Q‖_F / ‖G‖_F)`, or 1 when that is within `2^8` of 1 (or either norm is zero).
fn hamiltonian_balance(g: &Mat4, q: &Mat4) -> f64 {
    let (ng, nq) = (frobenius(g), frobenius(q));
    if !(ng > 0.0 && nq > 0.0) {
        return 1.0;
    }
    let k = (0.5 * (nq / ng).log2()).round();
    if k.abs() <= 8.0 || !k.is_finite() {
        1.0
    } else {
        2f64.powi(k as i32)
    }
}

/// Relative residual of the CARE: `‖Aᵀ S + S A − S G S + Q‖_F` over the sum of the terms' norms.
pub fn care_residual(a: &Mat4, g: &Mat4, q: &Mat4, s: &Mat4) -> f64 {
    let ats = mul(&transpose(a), s);
    let sa = mul(s, a);
    let sgs = mul(&mul(s, g), s);
    let res = add(&sub(&add(&ats, &sa), &sgs), q);
    let scale = frobenius(&ats) + frobenius(&sa) + frobenius(&sgs) + frobenius(q);
    frobenius(&res) / scale.max(f64::MIN_POSITIVE)
}

/// Solve the Lyapunov equation `Acᵀ X + X Ac = −W` (16 unknowns, Gaussian elimination).
fn lyapunov(ac: &Mat4, w: &Mat4) -> Option<Mat4> {
    let mut l = [[0.0; 16]; 16];
    let mut rhs = [[0.0; 1]; 16];
    for i in 0..4 {
        for j in 0..4 {
            let row = 4 * i + j;
            for k in 0..4 {
                // (Acᵀ X)_ij = Σ_k Ac_ki X_kj;  (X Ac)_ij = Σ_k X_ik Ac_kj.
                l[row][4 * k + j] += ac[k][i];
                l[row][4 * i + k] += ac[k][j];
            }
            rhs[row][0] = -w[i][j];
        }
    }
    unvec(&solve(&l, &rhs)?)
}
