//! The RealAIGym leaderboard's score (simulation leaderboard v1, DFKI Underactuated Robotics
//! Lab), computed from a run's rows exactly as the leaderboard defines it
//! (`../shared/data/realaigym-sim-v1/README.md`).
//!
//! A run is `n` rows: time `T_k` (s), state `X_k = (q1, q2, q̇1, q̇2)` in **DFKI's convention**
//! (`q1` from the downward vertical, hanging = 0; `q2` relative; rad, rad/s) and torques
//! `U_k = (u1, u2)` (N·m). Sums run over the rows but the last, `Δ` is the difference
//! between consecutive rows:
//!
//! ```text
//! up_k           = y_k > 0.9 (l1 + l2),   y = −l1 cos q1 − l2 cos(q1 + q2)
//! swingup_time   = T_j, j the earliest row such that rows j ..= n−2 are all up
//!                  (scanning back from row n−2); ∞ when never up or the run is short
//! max_tau        = max_k,i |u_i,k|
//! energy         = Σ |Δq1 u1| + Σ |Δq2 u2|                        (J)
//! integ_tau      = Σ (|u1| + |u2|) ΔT                             (N·m·s)
//! tau_cost       = Σ (u1² + u2²) ΔT                               (N²·m²·s)
//! tau_smoothness = std(Δu1) + std(Δu2)   (population std)         (N·m)
//! velocity_cost  = Σ (q̇1² + q̇2²) ΔT                              (rad²/s)
//! score          = success · (1 − Σ_c w_c c / n_c)
//! ```
//! with the weights and normalisations of [`CRITERIA`]. `success` is 1 when the swing-up
//! time is finite and before the last row's time.

use crate::error::{Error, Result};
use crate::linalg::Vec2;
use std::f64::consts::FRAC_PI_2;

/// The arm a run is scored for: it sets the link lengths of the "up" test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Robot {
    /// DFKI's acrobot (design C.0): `l = (0.2, 0.3)` m, shoulder passive.
    Acrobot,
    /// DFKI's pendubot (design A.0): `l = (0.3, 0.2)` m, elbow passive.
    Pendubot,
}

impl Robot {
    /// By name: `"acrobot"` or `"pendubot"`.
    pub fn from_name(name: &str) -> Option<Robot> {
        match name {
            "acrobot" => Some(Robot::Acrobot),
            "pendubot" => Some(Robot::Pendubot),
            _ => None,
        }
    }

    /// Link lengths `[l1, l2]` (m) of the leaderboard's model parameters.
    pub fn lengths(&self) -> Vec2 {
        match self {
            Robot::Acrobot => [0.2, 0.3],
            Robot::Pendubot => [0.3, 0.2],
        }
    }
}

/// The protocol's run length (s): runs shorter than 0.99 of it do not count as a success.
pub const DURATION: f64 = 10.0;

/// One criterion's place in the score: `score = success (1 − Σ weight · value / normalisation)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criterion {
    /// The criterion's name (the field of [`Scores`]).
    pub name: &'static str,
    /// Its weight `w` (dimensionless).
    pub weight: f64,
    /// Its normalisation `n` (in the criterion's unit).
    pub normalisation: f64,
}

/// The seven criteria of leaderboard v1 with their weights and normalisations, in the order
/// of [`Scores::criteria`].
pub const CRITERIA: [Criterion; 7] = [
    Criterion {
        name: "swingup_time",
        weight: 0.2,
        normalisation: 10.0,
    },
    Criterion {
        name: "max_tau",
        weight: 0.1,
        normalisation: 6.0,
    },
    Criterion {
        name: "energy",
        weight: 0.1,
        normalisation: 100.0,
    },
    Criterion {
        name: "integ_tau",
        weight: 0.1,
        normalisation: 60.0,
    },
    Criterion {
        name: "tau_cost",
        weight: 0.1,
        normalisation: 360.0,
    },
    Criterion {
        name: "tau_smoothness",
        weight: 0.2,
        normalisation: 12.0,
    },
    Criterion {
        name: "velocity_cost",
        weight: 0.2,
        normalisation: 1000.0,
    },
];

/// A run's criteria and score (see the module docs for each definition and unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scores {
    /// 1 when the arm swung up and stayed up, else 0.
    pub success: f64,
    /// Time (s) from which the tip stays above `0.9 (l1 + l2)`; `∞` if never.
    pub swingup_time: f64,
    /// Largest torque magnitude (N·m).
    pub max_tau: f64,
    /// Mechanical work magnitude `Σ |Δq u|` (J).
    pub energy: f64,
    /// Integrated torque magnitude (N·m·s).
    pub integ_tau: f64,
    /// Integrated squared torque (N²·m²·s).
    pub tau_cost: f64,
    /// Sum over joints of the standard deviation of the torque increments (N·m).
    pub tau_smoothness: f64,
    /// Integrated squared joint rate (rad²/s).
    pub velocity_cost: f64,
    /// The RealAI score, in `[0, 1]` for sensible runs (0 without success).
    pub score: f64,
}

impl Scores {
    /// The seven criteria in the order of [`CRITERIA`].
    pub fn criteria(&self) -> [f64; 7] {
        [
            self.swingup_time,
            self.max_tau,
            self.energy,
            self.integ_tau,
            self.tau_cost,
            self.tau_smoothness,
            self.velocity_cost,
        ]
    }
}

/// The state in DFKI's convention from elbow's: `q1 + π/2` (hanging is `q1 = −π/2` here and
/// 0 there); `q2` and the rates are the same.
pub fn state_from_elbow(x: [f64; 4]) -> [f64; 4] {
    [x[0] + FRAC_PI_2, x[1], x[2], x[3]]
}

/// Score a run of `t.len()` rows (see the module docs).
///
/// Errors: [`Error::InvalidSetting`] when the three slices differ in length, there are fewer
/// than two rows, or a value is not finite.
pub fn score(robot: Robot, t: &[f64], x: &[[f64; 4]], u: &[Vec2]) -> Result<Scores> {
    check_rows(t, x, u)?;
    let swingup_time = swingup_time(robot, t, x);
    let last = t[t.len() - 1];
    let success = if swingup_time < last { 1.0 } else { 0.0 };
    let mut s = Scores {
        success,
        swingup_time,
        max_tau: max_tau(u),
        energy: energy(x, u),
        integ_tau: integrated(t, u, |u| u[0].abs() + u[1].abs()),
        tau_cost: integrated(t, u, |u| u[0] * u[0] + u[1] * u[1]),
        tau_smoothness: smoothness(u),
        velocity_cost: integrated(t, x, |x| x[2] * x[2] + x[3] * x[3]),
        score: 0.0,
    };
    let penalty: f64 = CRITERIA
        .iter()
        .zip(s.criteria())
        .map(|(c, v)| c.weight * v / c.normalisation)
        .sum();
    // success · (1 − penalty), except that a failed run scores 0 rather than 0 · ∞ = NaN.
    s.score = if success == 1.0 { 1.0 - penalty } else { 0.0 };
    Ok(s)
}

fn check_rows(t: &[f64], x: &[[f64; 4]], u: &[Vec2]) -> Result<()> {
    let bad = |value, rule| {
        Err(Error::InvalidSetting {
            name: "run rows",
            value,
            rule,
        })
    };
    if t.len() != x.len() || t.len() != u.len() {
        return bad(
            t.len() as f64,
            "time, state and torque columns must have the same length",
        );
    }
    if t.len() < 2 {
        return bad(t.len() as f64, "a run needs at least two rows");
    }
    let finite = t.iter().all(|v| v.is_finite())
        && x.iter().flatten().all(|v| v.is_finite())
        && u.iter().flatten().all(|v| v.is_finite());
    if !finite {
        return bad(f64::NAN, "every time, state and torque must be finite");
    }
    Ok(())
}

/// The leaderboard's swing-up time: scanning back from the second-to-last row while the tip
/// is up, the time of the earliest row of that unbroken run of up rows.
/// `∞` when the second-to-last row is not up or the run is shorter than `0.99 · DURATION`.
fn swingup_time(robot: Robot, t: &[f64], x: &[[f64; 4]]) -> f64 {
    let [l1, l2] = robot.lengths();
    let goal = 0.9 * (l1 + l2);
    let up = |k: usize| {
        let [q1, q2, ..] = x[k];
        -l1 * q1.cos() - l2 * (q1 + q2).cos() > goal
    };
    let n = t.len();
    if t[n - 1] < 0.99 * DURATION || !up(n - 2) {
        return f64::INFINITY;
    }
    let mut k = n - 2;
    while k > 0 && up(k - 1) {
        k -= 1;
    }
    t[k]
}

fn max_tau(u: &[Vec2]) -> f64 {
    u.iter().flatten().fold(0.0, |m, v| m.max(v.abs()))
}

fn energy(x: &[[f64; 4]], u: &[Vec2]) -> f64 {
    x.windows(2)
        .zip(u)
        .map(|(w, u)| ((w[1][0] - w[0][0]) * u[0]).abs() + ((w[1][1] - w[0][1]) * u[1]).abs())
        .sum()
}

/// `Σ_{k < n−1} f(v_k) (T_{k+1} − T_k)`.
fn integrated<V>(t: &[f64], v: &[V], f: impl Fn(&V) -> f64) -> f64 {
    t.windows(2).zip(v).map(|(w, v)| f(v) * (w[1] - w[0])).sum()
}

/// `std(Δu1) + std(Δu2)`, population standard deviations (NumPy's `np.std` default).
fn smoothness(u: &[Vec2]) -> f64 {
    let m = (u.len() - 1) as f64;
    (0..2)
        .map(|i| {
            let d = || u.windows(2).map(move |w| w[1][i] - w[0][i]);
            let mean = d().sum::<f64>() / m;
            (d().map(|v| (v - mean) * (v - mean)).sum::<f64>() / m).sqrt()
        })
        .sum()
}
