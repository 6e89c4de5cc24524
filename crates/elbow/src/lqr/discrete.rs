//! The discrete-time algebraic Riccati equation (DARE): structure-preserving doubling, then
//! Hewer's Newton steps; and the zero-order-hold discretisation it is designed on.

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use super::checks::{check_inputs, check_stabilizable};
use super::{
    refine, riccati_error, Complex, Mat2x4, Mat4, Mat4x2, Riccati, MAX_ITERATIONS,
    RESIDUAL_TOLERANCE,
};
use crate::error::{Error, Result};
use crate::linalg::dense::{
    add, expm, eye, frobenius, inverse, mul, solve, sub, symmetrize, transpose, unvec,
};
use crate::linalg::eigenvalues4;

/// Solve the DARE `Aᵀ S A − S − Aᵀ S B (R + Bᵀ S B)⁻¹ Bᵀ S A + Q = 0` for its stabilising
/// solution, and `K = (R + Bᵀ S B)⁻¹ Bᵀ S A`.
///
/// Method: structure-preserving doubling (`A ← A (I + G H)⁻¹ A`,
/// `G ← G + A (I + G H)⁻¹ G Aᵀ`, `H ← H + Aᵀ H (I + G H)⁻¹ A`, `H → S`), converged to a
/// relative step below 1e-13, then Hewer's Newton steps while the residual falls.
///
/// Errors: as [`care`](super::care), with `|z| ≥ 1` in place of `Re λ ≥ 0`.
pub fn dare(a: &Mat4, b: &Mat4x2, q: &Mat4, r: &[[f64; 2]; 2]) -> Result<Riccati> {
    let rinv = check_inputs(a, b, q, r)?;
    // As in `care`: the solve decides, the Kalman decomposition explains a failure.
    solve_dare(a, b, q, r, &rinv).or_else(|e| {
        check_stabilizable(a, b, true)?;
        Err(e)
    })
}

/// [`dare`] after its input checks: doubling, Hewer's steps, residual and closed-loop checks.
fn solve_dare(
    a: &Mat4,
    b: &Mat4x2,
    q: &Mat4,
    r: &[[f64; 2]; 2],
    rinv: &[[f64; 2]; 2],
) -> Result<Riccati> {
    let rinv = *rinv;
    let (hk, mut iterations) = doubling(a, &mul(&mul(b, &rinv), &transpose(b)), q)?;
    // Hewer: K from S, then S' = Acᵀ S' Ac + Q + Kᵀ R K.
    let (s, res) = refine(
        hk,
        &mut iterations,
        |s| dare_residual(a, b, q, r, s),
        |s| {
            let k = dare_gain(a, b, r, s)?;
            let ac = sub(a, &mul(b, &k));
            stein(&ac, &add(q, &mul(&mul(&transpose(&k), r), &k)))
        },
    );
    if !(res <= RESIDUAL_TOLERANCE) {
        return Err(riccati_error(
            "discrete",
            "the solution fails the residual check",
            iterations,
            res,
        ));
    }
    let Some(k) = dare_gain(a, b, r, &s) else {
        return Err(riccati_error(
            "discrete",
            "R + B' S B is singular",
            iterations,
            res,
        ));
    };
    let zs = stable_closed_loop(&sub(a, &mul(b, &k)), iterations, res)?;
    Ok(Riccati {
        s,
        k,
        residual: res,
        iterations,
        closed_loop_eigenvalues: zs,
    })
}

/// The structure-preserving doubling iteration from `A_0 = A`, `G_0 = G = B R⁻¹ Bᵀ`,
/// `H_0 = Q`: its limit `H → S` and the iterations it took.
fn doubling(a: &Mat4, g: &Mat4, q: &Mat4) -> Result<(Mat4, usize)> {
    let mut ak = *a;
    let mut gk = *g;
    let mut hk = *q;
    let mut iterations = 0;
    let mut last_step = f64::INFINITY;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let w = add(&eye(), &mul(&gk, &hk));
        let Some((wi, _)) = inverse(&w) else {
            return Err(riccati_error(
                "discrete",
                "I + G H became singular in the doubling iteration",
                iterations,
                f64::NAN,
            ));
        };
        let awi = mul(&ak, &wi);
        let a1 = mul(&awi, &ak);
        let g1 = add(&gk, &mul(&mul(&awi, &gk), &transpose(&ak)));
        let h1 = add(&hk, &mul(&mul(&mul(&transpose(&ak), &hk), &wi), &ak));
        let step = frobenius(&sub(&h1, &hk));
        let size = frobenius(&h1);
        ak = a1;
        gk = symmetrize(&g1);
        hk = symmetrize(&h1);
        if !size.is_finite() {
            break;
        }
        if step <= 1e-13 * size || (step <= 1e-8 * size && step >= last_step) {
            return Ok((hk, iterations));
        }
        last_step = step;
    }
    Err(riccati_error(
        "discrete",
        "the doubling iteration did not converge",
        iterations,
        f64::NAN,
    ))
}

/// The eigenvalues of the closed loop `Ad − Bd K`, or the error naming the one furthest out
/// when any has `|z| ≥ 1`.
fn stable_closed_loop(ac: &Mat4, iterations: usize, res: f64) -> Result<[Complex; 4]> {
    let (zs, stable) = discrete_eigenvalues(ac);
    if !stable {
        // The one furthest out (its |z| may round to 1 even when it is outside).
        let l = zs
            .iter()
            .max_by(|x, y| x[0].hypot(x[1]).total_cmp(&y[0].hypot(y[1])))
            .unwrap_or(&zs[0]);
        return Err(riccati_error(
            "discrete",
            &format!(
                "the closed loop Ad - Bd K is not stable (eigenvalue {} + {}i)",
                l[0], l[1]
            ),
            iterations,
            res,
        ));
    }
    Ok(zs)
}

/// `K = (R + Bᵀ S B)⁻¹ Bᵀ S A`.
fn dare_gain(a: &Mat4, b: &Mat4x2, r: &[[f64; 2]; 2], s: &Mat4) -> Option<Mat2x4> {
    let bts = mul(&transpose(b), s);
    let m = add(r, &mul(&bts, b));
    solve(&m, &mul(&bts, a))
}

/// Relative residual of the DARE: `‖Aᵀ S A − S − Aᵀ S B (R + Bᵀ S B)⁻¹ Bᵀ S A + Q‖_F` over
/// the sum of the terms' norms.
pub fn dare_residual(a: &Mat4, b: &Mat4x2, q: &Mat4, r: &[[f64; 2]; 2], s: &Mat4) -> f64 {
    let atsa = mul(&mul(&transpose(a), s), a);
    let Some(k) = dare_gain(a, b, r, s) else {
        return f64::INFINITY;
    };
    let corr = mul(&mul(&mul(&transpose(a), s), b), &k);
    let res = add(&sub(&sub(&atsa, s), &corr), q);
    let scale = frobenius(&atsa) + frobenius(s) + frobenius(&corr) + frobenius(q);
    frobenius(&res) / scale.max(f64::MIN_POSITIVE)
}

/// Solve the Stein equation `X − Acᵀ X Ac = W`.
fn stein(ac: &Mat4, w: &Mat4) -> Option<Mat4> {
    let mut l = [[0.0; 16]; 16];
    let mut rhs = [[0.0; 1]; 16];
    for i in 0..4 {
        for j in 0..4 {
            let row = 4 * i + j;
            l[row][row] += 1.0;
            // (Acᵀ X Ac)_ij = Σ_kl Ac_ki X_kl Ac_lj.
            for k in 0..4 {
                for m in 0..4 {
                    l[row][4 * k + m] -= ac[k][i] * ac[m][j];
                }
            }
            rhs[row][0] = w[i][j];
        }
    }
    unvec(&solve(&l, &rhs)?)
}

/// Zero-order-hold discretisation over `dt` (s): `[[Ad, Bd], [0, I]] = exp([[A, B], [0, 0]] dt)`
/// (scaling and squaring, Taylor series summed to convergence).
///
/// Errors: [`Error::InvalidSetting`] for a non-finite or non-positive `dt`, or a non-finite result.
pub fn discretize_zoh(a: &Mat4, b: &Mat4x2, dt: f64) -> Result<(Mat4, Mat4x2)> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidSetting {
            name: "dt",
            value: dt,
            rule: "must be finite and > 0 (s)",
        });
    }
    let mut m = [[0.0; 6]; 6];
    for i in 0..4 {
        for j in 0..4 {
            m[i][j] = a[i][j] * dt;
        }
        m[i][4] = b[i][0] * dt;
        m[i][5] = b[i][1] * dt;
    }
    let e = expm(&m).ok_or(Error::InvalidSetting {
        name: "dt",
        value: dt,
        rule: "gives a non-finite matrix exponential; use a smaller control period",
    })?;
    let mut ad = [[0.0; 4]; 4];
    let mut bd = [[0.0; 2]; 4];
    for i in 0..4 {
        ad[i].copy_from_slice(&e[i][..4]);
        bd[i] = [e[i][4], e[i][5]];
    }
    Ok((ad, bd))
}

/// Eigenvalues `z` of a discrete-time closed loop `Ad − Bd K`, computed as `1 + eig(Ad − Bd K − I)`
/// and returned with whether every one is inside the unit circle. At short periods `Ad ≈ I`
/// and the `z` crowd at 1 (`z ≈ 1 + h λ`): the shifted matrix keeps their small distances to 1
/// to full relative precision, and `|z|² < 1` is tested as `2 Re w + |w|² < 0` on `w = z − 1`,
/// where forming `|z|` first would round those distances away.
fn discrete_eigenvalues(ac: &Mat4) -> ([Complex; 4], bool) {
    let w = eigenvalues4(&sub(ac, &eye()));
    let stable = w
        .iter()
        // |z|² − 1 = 2 Re w + |w|² with w = z − 1, below zero by a margin: a mode no input
        // reaches stays on the unit circle (z = −1 at a period of π/ω) and rounds either side.
        .all(|l| 2.0 * l[0] + l[0] * l[0] + l[1] * l[1] < -1e-12);
    (w.map(|l| [1.0 + l[0], l[1]]), stable)
}
