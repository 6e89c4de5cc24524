//! A scenario run in the RealAIGym leaderboard's format (`[output] realaigym = "acrobot"` or
//! `"pendubot"`): `sim_swingup.csv` and the `realaigym` block of `summary.json`.
//!
//! The leaderboard's rows (`../shared/data/realaigym-sim-v1/README.md`): one per step, from
//! `t = dt` to the end, each the state at that time in DFKI's convention (`q1` from the
//! downward vertical: `q1_dfki = q1 + π/2`; `q2` and the rates as elbow's) and the torque
//! applied over the step leading to it:
//!
//! ```text
//! row k (k = 1 … n):  t_k, x_k (DFKI), τ_{k−1}      τ_{k−1} held over [t_{k−1}, t_k]
//! header: time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2
//! ```
//! Numbers are written as NumPy's `savetxt` writes them (`%.18e`), which round-trips every
//! `f64`. The torques are the held ones, so the scenario must hold them over each step
//! (`control_rate = 1 / dt`); every step is a row (no `record_every`).

use elbow::realaigym::{score, state_from_elbow, Robot, Scores};
use elbow::sim::{Recorder, Sample};
use serde::Serialize;

/// `sim_swingup.csv`'s header.
pub const HEADER: &str = "time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2";

/// The rows of a run, in the leaderboard's convention (collect them as a [`Recorder`]).
#[derive(Debug, Clone, Default)]
pub struct Rows {
    /// `t_k` (s).
    pub t: Vec<f64>,
    /// `x_k` in DFKI's convention (rad, rad/s).
    pub x: Vec<[f64; 4]>,
    /// `τ_{k−1}` (N·m).
    pub u: Vec<[f64; 2]>,
    held: Option<[f64; 2]>,
}

impl Recorder for Rows {
    fn record(&mut self, s: &Sample) {
        if let Some(tau) = self.held {
            self.t.push(s.t);
            self.x.push(state_from_elbow(s.state.to_array()));
            self.u.push(tau);
        }
        self.held = Some(s.tau);
    }
}

/// `%.18e` as C (and NumPy) writes it: the exponent with a sign and at least two digits.
fn numpy(v: f64) -> String {
    let s = format!("{v:.18e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let (sign, digits) = e.strip_prefix('-').map_or(("+", e), |d| ("-", d));
            format!("{m}e{sign}{digits:0>2}")
        }
        None => s,
    }
}

impl Rows {
    /// `sim_swingup.csv`'s text.
    pub fn csv(&self) -> String {
        let mut out = String::with_capacity(180 * (self.t.len() + 1));
        out.push_str(HEADER);
        out.push('\n');
        for ((t, x), u) in self.t.iter().zip(&self.x).zip(&self.u) {
            let row = [*t, x[0], x[1], x[2], x[3], u[0], u[1]].map(numpy);
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }

    /// The leaderboard's score of these rows (`None` with fewer than two rows or a
    /// non-finite value: a run that ended early).
    pub fn score(&self, robot: Robot) -> Option<RealaigymReport> {
        let s = score(robot, &self.t, &self.x, &self.u).ok()?;
        Some(RealaigymReport::of(robot, self.t.len(), &s))
    }
}

/// `summary.json`'s `realaigym` block: the shape of `elbow score --json`.
#[derive(Debug, Clone, Serialize)]
pub struct RealaigymReport {
    /// `acrobot` or `pendubot`.
    pub robot: &'static str,
    /// Rows scored.
    pub rows: usize,
    /// 1 when the arm swung up and stayed up.
    pub success: f64,
    /// Time (s) from which the tip stays up; `null` if never.
    pub swingup_time: Option<f64>,
    /// Largest torque magnitude (N·m).
    pub max_tau: f64,
    /// `Σ |Δq u|` (J).
    pub energy: f64,
    /// `Σ (|u1| + |u2|) Δt` (N·m·s).
    pub integ_tau: f64,
    /// `Σ (u1² + u2²) Δt` (N²·m²·s).
    pub tau_cost: f64,
    /// `std(Δu1) + std(Δu2)` (N·m).
    pub tau_smoothness: f64,
    /// `Σ (q̇1² + q̇2²) Δt` (rad²/s).
    pub velocity_cost: f64,
    /// The RealAI score.
    pub score: f64,
}

impl RealaigymReport {
    fn of(robot: Robot, rows: usize, s: &Scores) -> RealaigymReport {
        RealaigymReport {
            robot: match robot {
                Robot::Acrobot => "acrobot",
                Robot::Pendubot => "pendubot",
            },
            rows,
            success: s.success,
            swingup_time: s.swingup_time.is_finite().then_some(s.swingup_time),
            max_tau: s.max_tau,
            energy: s.energy,
            integ_tau: s.integ_tau,
            tau_cost: s.tau_cost,
            tau_smoothness: s.tau_smoothness,
            velocity_cost: s.velocity_cost,
            score: s.score,
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// NumPy's `'%.18e' % v` for a few values (from Python).
    #[test]
    fn numbers_are_written_as_numpy_writes_them() {
        assert_eq!(numpy(0.002), "2.000000000000000042e-03");
        assert_eq!(numpy(-0.4031252370580787), "-4.031252370580786781e-01");
        assert_eq!(numpy(0.0), "0.000000000000000000e+00");
        assert_eq!(numpy(10.0), "1.000000000000000000e+01");
        assert_eq!(numpy(1.5e-120), "1.500000000000000054e-120");
    }
}
