//! The 2-variable box-constrained QP of a box-DDP backward pass, solved exactly.
//!
//! ```text
//! min_δ ½ δᵀ H δ + gᵀ δ    subject to  lo ≤ δ ≤ hi,   H symmetric positive definite
//! ```
//! Each variable is free, at its lower bound or at its upper bound (a variable with
//! `lo = hi`, a passive joint, is always at its bound): at most 9 active sets. For each, the
//! free variables solve the reduced system; the feasible candidate of least objective is the
//! minimiser (the minimiser's own active set is among the candidates, and it is no worse
//! than any other feasible point). No iteration, no tolerance.

use crate::linalg::{Mat2, Vec2};

/// The minimiser and which variables are free there (strictly inside their bounds); the
/// feedback gain of a clamped variable is zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BoxSolution {
    pub delta: Vec2,
    pub free: [bool; 2],
}

/// Where a variable sits in a candidate active set.
#[derive(Clone, Copy, PartialEq)]
enum Place {
    Free,
    Lower,
    Upper,
}

/// Solve the box QP; `None` when `H` is not positive definite on the variables that can
/// move (then the caller regularises and retries).
pub(crate) fn solve(h: &Mat2, g: Vec2, lo: Vec2, hi: Vec2) -> Option<BoxSolution> {
    let movable = [lo[0] < hi[0], lo[1] < hi[1]];
    let h = h.0;
    let pd = match movable {
        [true, true] => h[0][0] > 0.0 && h[0][0] * h[1][1] - h[0][1] * h[1][0] > 0.0,
        [true, false] => h[0][0] > 0.0,
        [false, true] => h[1][1] > 0.0,
        [false, false] => true,
    };
    if !pd {
        return None;
    }
    let objective = |d: Vec2| {
        0.5 * (d[0] * (h[0][0] * d[0] + h[0][1] * d[1]) + d[1] * (h[1][0] * d[0] + h[1][1] * d[1]))
            + g[0] * d[0]
            + g[1] * d[1]
    };
    let places = |i: usize| -> &'static [Place] {
        if movable[i] {
            &[Place::Free, Place::Lower, Place::Upper]
        } else {
            &[Place::Lower]
        }
    };
    let mut best: Option<(f64, BoxSolution)> = None;
    for &p0 in places(0) {
        for &p1 in places(1) {
            let Some(d) = candidate([p0, p1], &h, g, lo, hi) else {
                continue;
            };
            let feasible = (0..2).all(|i| d[i] >= lo[i] && d[i] <= hi[i]);
            if !feasible {
                continue;
            }
            let f = objective(d);
            if best.is_none_or(|(b, _)| f < b) {
                let free = [p0 == Place::Free, p1 == Place::Free];
                best = Some((f, BoxSolution { delta: d, free }));
            }
        }
    }
    best.map(|(_, s)| s)
}

/// The stationary point of the objective with the clamped variables at their bounds.
fn candidate(p: [Place; 2], h: &[[f64; 2]; 2], g: Vec2, lo: Vec2, hi: Vec2) -> Option<Vec2> {
    let bound = |i: usize| match p[i] {
        Place::Lower => lo[i],
        _ => hi[i],
    };
    match p {
        [Place::Free, Place::Free] => {
            let s = Mat2(*h).solve([-g[0], -g[1]])?;
            Some(s)
        }
        [Place::Free, _] => {
            let d1 = bound(1);
            Some([-(g[0] + h[0][1] * d1) / h[0][0], d1])
        }
        [_, Place::Free] => {
            let d0 = bound(0);
            Some([d0, -(g[1] + h[1][0] * d0) / h[1][1]])
        }
        _ => Some([bound(0), bound(1)]),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Against a fine grid search over the box: no grid point does better.
    #[test]
    fn no_grid_point_beats_it() {
        let cases = [
            (
                Mat2([[2.0, 0.5], [0.5, 1.0]]),
                [3.0, -4.0],
                [-1.0, -1.0],
                [1.0, 1.0],
            ),
            (
                Mat2([[1.0, 0.9], [0.9, 1.0]]),
                [-0.3, 0.2],
                [-0.1, -2.0],
                [0.5, 0.0],
            ),
            (
                Mat2([[5.0, -1.0], [-1.0, 0.3]]),
                [1.0, 1.0],
                [0.0, -3.0],
                [0.0, 3.0],
            ),
        ];
        for (h, g, lo, hi) in cases {
            let s = solve(&h, g, lo, hi).unwrap();
            let f = |d: Vec2| {
                0.5 * (d[0] * h.mul_vec(d)[0] + d[1] * h.mul_vec(d)[1]) + g[0] * d[0] + g[1] * d[1]
            };
            let n = 400;
            for i in 0..=n {
                for j in 0..=n {
                    let d = [
                        lo[0] + (hi[0] - lo[0]) * i as f64 / n as f64,
                        lo[1] + (hi[1] - lo[1]) * j as f64 / n as f64,
                    ];
                    assert!(f(s.delta) <= f(d) + 1e-12, "{d:?} beats {:?}", s.delta);
                }
            }
        }
    }

    #[test]
    fn indefinite_hessians_are_refused() {
        let h = Mat2([[1.0, 2.0], [2.0, 1.0]]);
        assert!(solve(&h, [0.0, 0.0], [-1.0, -1.0], [1.0, 1.0]).is_none());
        // ... unless the bad direction cannot move.
        let h = Mat2([[1.0, 0.0], [0.0, -1.0]]);
        let s = solve(&h, [1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]).unwrap();
        assert_eq!(s.delta, [-1.0, 0.0]);
        assert_eq!(s.free, [true, false]);
    }
}
