//! Reference motions: joint-space polynomials through via points, and Cartesian lines and
//! circles mapped to joint space by inverse kinematics with branch continuity.
//!
//! Every reference yields `(q, q̇, q̈)` at any time; before the start it holds the first
//! point, after the end the last.

use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::kinematics::{ik_near, is_singular, jacobian, jacobian_dot, ElbowBranch, Workspace};
use crate::linalg::Vec2;

/// Joint reference at one instant: angles (rad), rates (rad/s), accelerations (rad/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointReference {
    /// `q_d` (rad).
    pub q: Vec2,
    /// `q̇_d` (rad/s).
    pub qd: Vec2,
    /// `q̈_d` (rad/s²).
    pub qdd: Vec2,
}

/// Polynomial degree of each segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Cubic segments: continuous velocity; via velocities from the neighbouring slopes.
    Cubic,
    /// Quintic segments: also continuous acceleration (zero at the vias and ends).
    Quintic,
}

/// A joint-space path through via points at given times, at rest at both ends.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrajectory {
    times: Vec<f64>,
    points: Vec<Vec2>,
    velocities: Vec<Vec2>,
    kind: Interpolation,
}

impl JointTrajectory {
    /// Through `points` (rad) at strictly increasing `times` (s), starting and ending at rest.
    ///
    /// Via velocities: the mean of the two neighbouring segment slopes, or zero where the slope
    /// changes sign (no overshoot between vias). Errors: fewer than 2 points, mismatched
    /// lengths, non-finite values, times not strictly increasing.
    pub fn new(times: Vec<f64>, points: Vec<Vec2>, kind: Interpolation) -> Result<JointTrajectory> {
        let err = |reason: String| Err(Error::Trajectory { reason });
        if times.len() != points.len() {
            return err(format!("{} times for {} points", times.len(), points.len()));
        }
        if points.len() < 2 {
            return err("needs at least 2 points".into());
        }
        for (i, (t, p)) in times.iter().zip(&points).enumerate() {
            if !t.is_finite() || !p[0].is_finite() || !p[1].is_finite() {
                return err(format!("point {i} is not finite"));
            }
            if i > 0 && *t <= times[i - 1] {
                return err(format!(
                    "times must increase strictly: times[{i}] = {t} <= {}",
                    times[i - 1]
                ));
            }
        }
        let n = points.len();
        let mut velocities = vec![[0.0; 2]; n];
        for i in 1..n - 1 {
            for j in 0..2 {
                let a = (points[i][j] - points[i - 1][j]) / (times[i] - times[i - 1]);
                let b = (points[i + 1][j] - points[i][j]) / (times[i + 1] - times[i]);
                velocities[i][j] = if a * b > 0.0 { 0.5 * (a + b) } else { 0.0 };
            }
        }
        Ok(JointTrajectory {
            times,
            points,
            velocities,
            kind,
        })
    }

    /// Start and end times (s).
    pub fn span(&self) -> (f64, f64) {
        (self.times[0], self.times[self.times.len() - 1])
    }

    /// `(q, q̇, q̈)` at time `t` (s).
    pub fn sample(&self, t: f64) -> JointReference {
        let (t0, t1) = self.span();
        let n = self.times.len();
        if t <= t0 || t.is_nan() {
            return JointReference {
                q: self.points[0],
                ..Default::default()
            };
        }
        if t >= t1 {
            return JointReference {
                q: self.points[n - 1],
                ..Default::default()
            };
        }
        let i = self.times.partition_point(|&ti| ti <= t) - 1;
        let h = self.times[i + 1] - self.times[i];
        let s = (t - self.times[i]) / h;
        let mut out = JointReference::default();
        for j in 0..2 {
            let (p0, p1) = (self.points[i][j], self.points[i + 1][j]);
            let (v0, v1) = (self.velocities[i][j] * h, self.velocities[i + 1][j] * h);
            let (p, dp, ddp) = match self.kind {
                Interpolation::Cubic => hermite3(p0, p1, v0, v1, s),
                Interpolation::Quintic => hermite5(p0, p1, v0, v1, s),
            };
            out.q[j] = p;
            out.qd[j] = dp / h;
            out.qdd[j] = ddp / (h * h);
        }
        out
    }
}

/// Cubic Hermite on `s ∈ [0, 1]` with end slopes `v0, v1` (per unit `s`): value, d/ds, d²/ds².
fn hermite3(p0: f64, p1: f64, v0: f64, v1: f64, s: f64) -> (f64, f64, f64) {
    let (s2, s3) = (s * s, s * s * s);
    let d = p1 - p0;
    let p = p0 + v0 * s + (3.0 * d - 2.0 * v0 - v1) * s2 + (-2.0 * d + v0 + v1) * s3;
    let dp = v0 + 2.0 * (3.0 * d - 2.0 * v0 - v1) * s + 3.0 * (-2.0 * d + v0 + v1) * s2;
    let ddp = 2.0 * (3.0 * d - 2.0 * v0 - v1) + 6.0 * (-2.0 * d + v0 + v1) * s;
    (p, dp, ddp)
}

/// Quintic Hermite with zero end accelerations: value, d/ds, d²/ds².
fn hermite5(p0: f64, p1: f64, v0: f64, v1: f64, s: f64) -> (f64, f64, f64) {
    // Basis: h0 = 1 − 10s³ + 15s⁴ − 6s⁵, h1 = s − 6s³ + 8s⁴ − 3s⁵, h2 = −4s³ + 7s⁴ − 3s⁵,
    // h3 = 10s³ − 15s⁴ + 6s⁵ (with value p0, slope v0, slope v1, value p1 respectively).
    let (s2, s3, s4, s5) = (s * s, s * s * s, s.powi(4), s.powi(5));
    let h0 = [
        1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5,
        -30.0 * s2 + 60.0 * s3 - 30.0 * s4,
        -60.0 * s + 180.0 * s2 - 120.0 * s3,
    ];
    let h1 = [
        s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
        1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4,
        -36.0 * s + 96.0 * s2 - 60.0 * s3,
    ];
    let h2 = [
        -4.0 * s3 + 7.0 * s4 - 3.0 * s5,
        -12.0 * s2 + 28.0 * s3 - 15.0 * s4,
        -24.0 * s + 84.0 * s2 - 60.0 * s3,
    ];
    let h3 = [
        10.0 * s3 - 15.0 * s4 + 6.0 * s5,
        30.0 * s2 - 60.0 * s3 + 30.0 * s4,
        60.0 * s - 180.0 * s2 + 120.0 * s3,
    ];
    let f = |k: usize| p0 * h0[k] + v0 * h1[k] + v1 * h2[k] + p1 * h3[k];
    (f(0), f(1), f(2))
}

/// A Cartesian tip path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CartesianPath {
    /// Straight line from `from` to `to` (m) in `duration` (s), with a quintic time law
    /// `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` (at rest at both ends).
    Line {
        /// Start point (m).
        from: Vec2,
        /// End point (m).
        to: Vec2,
        /// Travel time (s).
        duration: f64,
    },
    /// Circle of `radius` (m) about `center` (m), starting at angle `phase` (rad) and going
    /// counter-clockwise once every `period` (s), forever.
    Circle {
        /// Centre (m).
        center: Vec2,
        /// Radius (m).
        radius: f64,
        /// Period of one turn (s); negative for clockwise.
        period: f64,
        /// Starting angle on the circle (rad).
        phase: f64,
    },
}

impl CartesianPath {
    /// Tip position, velocity and acceleration at time `t` (s).
    pub fn sample(&self, t: f64) -> (Vec2, Vec2, Vec2) {
        match *self {
            CartesianPath::Line { from, to, duration } => {
                let tau = (t / duration).clamp(0.0, 1.0);
                let (s, ds, dds) = if t <= 0.0 || t >= duration {
                    (tau, 0.0, 0.0)
                } else {
                    let (t2, t3) = (tau * tau, tau * tau * tau);
                    (
                        10.0 * t3 - 15.0 * t2 * t2 + 6.0 * t2 * t3,
                        (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2) / duration,
                        (60.0 * tau - 180.0 * t2 + 120.0 * t3) / (duration * duration),
                    )
                };
                let d = [to[0] - from[0], to[1] - from[1]];
                (
                    [from[0] + s * d[0], from[1] + s * d[1]],
                    [ds * d[0], ds * d[1]],
                    [dds * d[0], dds * d[1]],
                )
            }
            CartesianPath::Circle {
                center,
                radius,
                period,
                phase,
            } => {
                let w = 2.0 * std::f64::consts::PI / period;
                let (s, c) = (phase + w * t).sin_cos();
                (
                    [center[0] + radius * c, center[1] + radius * s],
                    [-radius * w * s, radius * w * c],
                    [-radius * w * w * c, -radius * w * w * s],
                )
            }
        }
    }

    /// Check the whole path lies in the workspace, or say where it leaves it.
    pub fn check(&self, arm: &Arm) -> Result<()> {
        let ws = Workspace::of(arm);
        let leave = |p: Vec2, what: &str| Error::Trajectory {
            reason: format!(
                "{what} ({}, {}) is {} m from the base, outside the workspace {}..{} m",
                crate::error::num(p[0]),
                crate::error::num(p[1]),
                crate::error::num(p[0].hypot(p[1])),
                crate::error::num(ws.inner),
                crate::error::num(ws.outer)
            ),
        };
        match *self {
            CartesianPath::Line { from, to, duration } => {
                if !(duration.is_finite() && duration > 0.0) {
                    return Err(Error::Trajectory {
                        reason: format!("line duration must be > 0, got {duration}"),
                    });
                }
                for (p, w) in [(from, "line start"), (to, "line end")] {
                    if !ws.contains(p) {
                        return Err(leave(p, w));
                    }
                }
                // The closest point of the segment to the base.
                let d = [to[0] - from[0], to[1] - from[1]];
                let l2 = d[0] * d[0] + d[1] * d[1];
                let s = if l2 > 0.0 {
                    (-(from[0] * d[0] + from[1] * d[1]) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let c = [from[0] + s * d[0], from[1] + s * d[1]];
                if !ws.contains(c) {
                    return Err(leave(c, "the line's point nearest the base"));
                }
            }
            CartesianPath::Circle {
                center,
                radius,
                period,
                ..
            } => {
                if !(radius.is_finite() && radius > 0.0 && period.is_finite() && period != 0.0) {
                    return Err(Error::Trajectory {
                        reason: format!(
                            "circle needs radius > 0 and period != 0, got {}, {}",
                            crate::error::num(radius),
                            crate::error::num(period)
                        ),
                    });
                }
                let r = center[0].hypot(center[1]);
                let dir = if r > 0.0 {
                    [center[0] / r, center[1] / r]
                } else {
                    [1.0, 0.0]
                };
                let far = [center[0] + radius * dir[0], center[1] + radius * dir[1]];
                let near = [center[0] - radius * dir[0], center[1] - radius * dir[1]];
                for (p, w) in [
                    (far, "the circle's point farthest from the base"),
                    (near, "the circle's point nearest the base"),
                ] {
                    if !ws.contains(p) {
                        return Err(leave(p, w));
                    }
                }
            }
        }
        Ok(())
    }
}

/// A Cartesian path followed in joint space: IK with branch continuity (each sample picks the
/// solution nearest the previous one), `q̇ = J⁻¹ Ė`, `q̈ = J⁻¹ (Ë − J̇ q̇)`.
#[derive(Debug, Clone, PartialEq)]
pub struct CartesianTrajectory {
    path: CartesianPath,
    q_start: Vec2,
}

impl CartesianTrajectory {
    /// Follow `path` on the elbow `branch` it starts on. Errors: a path leaving the
    /// workspace (naming where), or starting on a singularity.
    pub fn new(arm: &Arm, path: CartesianPath, branch: ElbowBranch) -> Result<CartesianTrajectory> {
        path.check(arm)?;
        let (p0, _, _) = path.sample(0.0);
        let q_start = crate::kinematics::ik(arm, p0, branch)?;
        Ok(CartesianTrajectory { path, q_start })
    }

    /// The path.
    pub fn path(&self) -> &CartesianPath {
        &self.path
    }

    /// The joint configuration at `t = 0` (rad).
    pub fn start(&self) -> Vec2 {
        self.q_start
    }

    /// `(q, q̇, q̈)` at time `t`, continuing from `q_prev` (the previous sample's angles).
    ///
    /// Errors: a singular configuration on the path (the tip on the workspace boundary).
    pub fn sample_near(&self, arm: &Arm, t: f64, q_prev: Vec2) -> Result<JointReference> {
        let (p, v, a) = self.path.sample(t);
        let q = ik_near(arm, p, q_prev)?.q;
        if is_singular(q) {
            return Err(Error::Trajectory {
                reason: format!(
                    "the path reaches a singular pose at t = {t} s, tip ({:.4}, {:.4})",
                    p[0], p[1]
                ),
            });
        }
        let j = jacobian(arm, q);
        let sing = || Error::Singular {
            what: "jacobian",
            q,
            det: j.det(),
        };
        let qd = j.solve(v).ok_or_else(sing)?;
        let jdqd = jacobian_dot(arm, q, qd).mul_vec(qd);
        let qdd = j.solve([a[0] - jdqd[0], a[1] - jdqd[1]]).ok_or_else(sing)?;
        Ok(JointReference { q, qd, qdd })
    }
}
