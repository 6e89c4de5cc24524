//! Forward, differential and inverse kinematics, in closed form.
//!
//! With `c1 = cos q1`, `c12 = cos(q1 + q2)` (likewise `s`):
//!
//! ```text
//! elbow  O1  = l1 [c1, s1]
//! tip    E   = l1 [c1, s1] + l2 [c12, s12]
//! J(q)   = [[−l1 s1 − l2 s12, −l2 s12],
//!           [ l1 c1 + l2 c12,  l2 c12]]          det J = l1 l2 sin q2
//! Ė = J q̇,   Ë = J q̈ + J̇ q̇
//! ```
//!
//! **Elbow branches.** `ElbowBranch::Up` puts the elbow on the left of the directed line from
//! the base to the tip (counter-clockwise side): `cross(E, O1) = −l1 l2 sin q2 > 0`, i.e.
//! `q2 ∈ (−π, 0)`. For a target to the right of the base, the elbow is then above the line.
//! `ElbowBranch::Down` is the mirror image, `q2 ∈ (0, π)`. On the workspace boundary
//! (`sin q2 = 0`) the branches coincide.

use crate::angles::{to_absolute, wrap_angle};
use crate::arm::Arm;
use crate::error::{check_finite, Error, Result};
use crate::linalg::{norm, Mat2, Vec2};
use crate::trig::sin_cos;

/// `|sin q2|` below which the Jacobian counts as singular for the inverting functions.
///
/// At this value the inverse amplifies by about `1e9 / (l1 l2)`: a result that is noise.
pub const SINGULARITY_TOLERANCE: f64 = 1e-9;

/// Position of the elbow (joint 2) in the base frame (m): `l1 [cos q1, sin q1]`.
#[inline]
pub fn elbow_position(arm: &Arm, q: Vec2) -> Vec2 {
    let l1 = arm.link1().length;
    let (s1, c1) = sin_cos(q[0]);
    [l1 * c1, l1 * s1]
}

/// Position of the tip (m): `l1 [c1, s1] + l2 [c12, s12]`.
#[inline]
pub fn tip_position(arm: &Arm, q: Vec2) -> Vec2 {
    let [l1, l2] = arm.lengths();
    let (s1, c1) = sin_cos(q[0]);
    let (s12, c12) = sin_cos(q[0] + q[1]);
    [l1 * c1 + l2 * c12, l1 * s1 + l2 * s12]
}

/// Elbow and tip positions together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Elbow (joint 2) position (m).
    pub elbow: Vec2,
    /// Tip position (m).
    pub tip: Vec2,
}

/// Forward kinematics: elbow and tip positions (m) for joint angles `q` (rad, relative).
#[inline]
pub fn forward_kinematics(arm: &Arm, q: Vec2) -> Pose {
    let [l1, l2] = arm.lengths();
    let (s1, c1) = sin_cos(q[0]);
    let (s12, c12) = sin_cos(q[0] + q[1]);
    let elbow = [l1 * c1, l1 * s1];
    Pose {
        elbow,
        tip: [elbow[0] + l2 * c12, elbow[1] + l2 * s12],
    }
}

/// A planar frame: its origin (m) and the angle of its x axis from the base +x (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Origin in the base frame (m).
    pub origin: Vec2,
    /// Angle of the frame's x axis from the base x axis (rad).
    pub angle: f64,
}

impl Frame {
    /// A point given in this frame, expressed in the base frame: `o + R(angle) p`.
    pub fn to_base(&self, p: Vec2) -> Vec2 {
        let (s, c) = self.angle.sin_cos();
        [
            self.origin[0] + c * p[0] - s * p[1],
            self.origin[1] + s * p[0] + c * p[1],
        ]
    }

    /// The 3×3 homogeneous transform `[[R, o], [0, 1]]`, row-major.
    pub fn homogeneous(&self) -> [[f64; 3]; 3] {
        let (s, c) = self.angle.sin_cos();
        [
            [c, -s, self.origin[0]],
            [s, c, self.origin[1]],
            [0.0, 0.0, 1.0],
        ]
    }
}

/// The link frames (DH convention, x along the link): link 1's at the base with angle
/// `q1`, link 2's at the elbow with angle `q1 + q2`, and the tip frame at the tip with
/// link 2's orientation.
pub fn link_frames(arm: &Arm, q: Vec2) -> [Frame; 3] {
    let pose = forward_kinematics(arm, q);
    let theta = to_absolute(q);
    [
        Frame {
            origin: [0.0, 0.0],
            angle: theta[0],
        },
        Frame {
            origin: pose.elbow,
            angle: theta[1],
        },
        Frame {
            origin: pose.tip,
            angle: theta[1],
        },
    ]
}

/// Tip Jacobian `J = ∂E/∂q` (m/rad), relative convention:
/// `[[−l1 s1 − l2 s12, −l2 s12], [l1 c1 + l2 c12, l2 c12]]`.
#[inline]
pub fn jacobian(arm: &Arm, q: Vec2) -> Mat2 {
    let [l1, l2] = arm.lengths();
    let (s1, c1) = sin_cos(q[0]);
    let (s12, c12) = sin_cos(q[0] + q[1]);
    Mat2([
        [-l1 * s1 - l2 * s12, -l2 * s12],
        [l1 * c1 + l2 * c12, l2 * c12],
    ])
}

/// Tip Jacobian `∂E/∂θ` (m/rad) in absolute angles `θ = [θ1, θ2]`:
/// `[[−l1 sin θ1, −l2 sin θ2], [l1 cos θ1, l2 cos θ2]]`. Equal to `J S` with `S` of [`crate::angles`].
#[inline]
pub fn jacobian_absolute(arm: &Arm, theta: Vec2) -> Mat2 {
    let [l1, l2] = arm.lengths();
    let (s1, c1) = sin_cos(theta[0]);
    let (s2, c2) = sin_cos(theta[1]);
    Mat2([[-l1 * s1, -l2 * s2], [l1 * c1, l2 * c2]])
}

/// Time derivative of the Jacobian `J̇(q, q̇)` (m/(rad·s)), relative convention, with
/// `w12 = q̇1 + q̇2`: `[[−l1 c1 q̇1 − l2 c12 w12, −l2 c12 w12], [−l1 s1 q̇1 − l2 s12 w12, −l2 s12 w12]]`.
#[inline]
pub fn jacobian_dot(arm: &Arm, q: Vec2, qd: Vec2) -> Mat2 {
    let [l1, l2] = arm.lengths();
    let (s1, c1) = sin_cos(q[0]);
    let (s12, c12) = sin_cos(q[0] + q[1]);
    let w12 = qd[0] + qd[1];
    Mat2([
        [-l1 * c1 * qd[0] - l2 * c12 * w12, -l2 * c12 * w12],
        [-l1 * s1 * qd[0] - l2 * s12 * w12, -l2 * s12 * w12],
    ])
}

/// Time derivative of the absolute-angle Jacobian (m/(rad·s)):
/// `[[−l1 cos θ1 θ̇1, −l2 cos θ2 θ̇2], [−l1 sin θ1 θ̇1, −l2 sin θ2 θ̇2]]`.
#[inline]
pub fn jacobian_dot_absolute(arm: &Arm, theta: Vec2, thetad: Vec2) -> Mat2 {
    let [l1, l2] = arm.lengths();
    let (s1, c1) = sin_cos(theta[0]);
    let (s2, c2) = sin_cos(theta[1]);
    Mat2([
        [-l1 * c1 * thetad[0], -l2 * c2 * thetad[1]],
        [-l1 * s1 * thetad[0], -l2 * s2 * thetad[1]],
    ])
}

/// Tip velocity `Ė = J(q) q̇` (m/s).
#[inline]
pub fn tip_velocity(arm: &Arm, q: Vec2, qd: Vec2) -> Vec2 {
    jacobian(arm, q).mul_vec(qd)
}

/// Tip acceleration `Ë = J(q) q̈ + J̇(q, q̇) q̇` (m/s²).
#[inline]
pub fn tip_acceleration(arm: &Arm, q: Vec2, qd: Vec2, qdd: Vec2) -> Vec2 {
    let a = jacobian(arm, q).mul_vec(qdd);
    let b = jacobian_dot(arm, q, qd).mul_vec(qd);
    [a[0] + b[0], a[1] + b[1]]
}

/// Yoshikawa manipulability `w = √det(J Jᵀ) = |det J| = l1 l2 |sin q2|` (m²).
#[inline]
pub fn manipulability(arm: &Arm, q: Vec2) -> f64 {
    let [l1, l2] = arm.lengths();
    (l1 * l2 * q[1].sin()).abs()
}

/// Condition number `σ_max / σ_min` of `J` (dimensionless, ≥ 1); `+∞` at a singularity.
pub fn condition_number(arm: &Arm, q: Vec2) -> f64 {
    let (smax, smin) = jacobian(arm, q).singular_values();
    if smin <= smax * f64::EPSILON {
        f64::INFINITY
    } else {
        smax / smin
    }
}

/// Which side of the base–tip line the elbow lies on. See the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ElbowBranch {
    /// Elbow on the counter-clockwise side of the base→tip line: `q2 ∈ (−π, 0)`.
    Up,
    /// Elbow on the clockwise side of the base→tip line: `q2 ∈ (0, π)`.
    Down,
}

impl ElbowBranch {
    /// The branch a configuration lies on (`q2 = 0` or `π`, the boundary, counts as `Up`).
    pub fn of(q: Vec2) -> ElbowBranch {
        if q[1].sin() > 0.0 {
            ElbowBranch::Down
        } else {
            ElbowBranch::Up
        }
    }

    /// `"up"` or `"down"`.
    pub fn name(self) -> &'static str {
        match self {
            ElbowBranch::Up => "up",
            ElbowBranch::Down => "down",
        }
    }
}

/// One inverse-kinematics solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// The branch it lies on.
    pub branch: ElbowBranch,
    /// Joint angles (rad, relative convention), each in `(−π, π]`.
    pub q: Vec2,
}

/// All inverse-kinematics solutions for a target: two, or one on the workspace boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkSolutions {
    /// On the boundary (`r = l1 + l2` or `r = |l1 − l2|`): both branches coincide.
    One(IkSolution),
    /// Inside the workspace: `[Up, Down]`.
    Two([IkSolution; 2]),
}

impl IkSolutions {
    /// The solutions as a slice.
    pub fn as_slice(&self) -> &[IkSolution] {
        match self {
            IkSolutions::One(s) => std::slice::from_ref(s),
            IkSolutions::Two(s) => s,
        }
    }
}

/// Relative slack on the reach test: a target within `1e-12 (l1 + l2)` beyond the boundary
/// (round-off in a caller's own forward kinematics) is treated as on the boundary.
const BOUNDARY_SLACK: f64 = 1e-12;

/// Both inverse-kinematics solutions for the tip `target` (m).
///
/// Law of cosines: `cos q2 = (r² − l1² − l2²) / (2 l1 l2)`, `r = |E|`. The sine is taken
/// from the factored form `sin² q2 = ((l1+l2)² − r²)(r² − (l1−l2)²) / (2 l1 l2)²`, which
/// keeps full accuracy near the boundary, then `q2 = ±atan2(|s2|, c2)` and
/// `q1 = atan2(y, x) − atan2(l2 s2, l1 + l2 c2)`; both wrapped to `(−π, π]`.
///
/// Errors: [`Error::NonFinite`], [`Error::Unreachable`] (with how far out it is), and
/// [`Error::TargetAtBase`] when the target is the base and `l1 = l2`.
pub fn ik_all(arm: &Arm, target: Vec2) -> Result<IkSolutions> {
    let target = check_finite("target", target)?;
    let [l1, l2] = arm.lengths();
    let r = norm(target);
    let (inner, outer) = (arm.inner_reach(), arm.reach());
    let slack = BOUNDARY_SLACK * outer;
    if r > outer + slack || r < inner - slack {
        return Err(Error::Unreachable {
            target,
            distance: r,
            inner,
            outer,
        });
    }
    if r <= slack && inner <= slack {
        return Err(Error::TargetAtBase);
    }
    let r2 = r * r;
    let c2 = ((r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let s2sq = (((l1 + l2) * (l1 + l2) - r2) * (r2 - (l1 - l2) * (l1 - l2))).max(0.0);
    let s2 = s2sq.sqrt() / (2.0 * l1 * l2);
    let base = target[1].atan2(target[0]);
    let solve = |s: f64, branch| {
        let q2 = s.atan2(c2);
        let q1 = base - (l2 * s).atan2(l1 + l2 * c2);
        IkSolution {
            branch,
            q: [wrap_angle(q1), wrap_angle(q2)],
        }
    };
    if s2 == 0.0 {
        return Ok(IkSolutions::One(solve(0.0, ElbowBranch::Up)));
    }
    Ok(IkSolutions::Two([
        solve(-s2, ElbowBranch::Up),
        solve(s2, ElbowBranch::Down),
    ]))
}

/// The inverse-kinematics solution on one `branch` (the only one on the boundary).
/// See [`ik_all`] for the equations and errors.
pub fn ik(arm: &Arm, target: Vec2, branch: ElbowBranch) -> Result<Vec2> {
    Ok(match ik_all(arm, target)? {
        IkSolutions::One(s) => s.q,
        IkSolutions::Two([up, down]) => match branch {
            ElbowBranch::Up => up.q,
            ElbowBranch::Down => down.q,
        },
    })
}

/// The inverse-kinematics solution nearest `q_ref` (rad): the one minimising the joint-space
/// distance with each angle difference wrapped to `(−π, π]`.
///
/// At the base with `l1 = l2` it returns `[q_ref1, π]`, the solution with no shoulder motion.
/// The result is unwrapped to lie within `π` of `q_ref` joint by joint, so that a path
/// followed by repeated calls is continuous.
pub fn ik_near(arm: &Arm, target: Vec2, q_ref: Vec2) -> Result<IkSolution> {
    let q_ref = check_finite("q_ref", q_ref)?;
    let candidates = match ik_all(arm, target) {
        Err(Error::TargetAtBase) => {
            return Ok(IkSolution {
                branch: ElbowBranch::Up,
                q: [
                    q_ref[0],
                    q_ref[1] + wrap_angle(std::f64::consts::PI - q_ref[1]),
                ],
            })
        }
        other => other?,
    };
    let unwrap = |q: Vec2| {
        [
            q_ref[0] + wrap_angle(q[0] - q_ref[0]),
            q_ref[1] + wrap_angle(q[1] - q_ref[1]),
        ]
    };
    let dist = |q: Vec2| {
        let d = [wrap_angle(q[0] - q_ref[0]), wrap_angle(q[1] - q_ref[1])];
        d[0] * d[0] + d[1] * d[1]
    };
    let best = candidates
        .as_slice()
        .iter()
        .copied()
        .min_by(|a, b| dist(a.q).total_cmp(&dist(b.q)))
        .unwrap_or(candidates.as_slice()[0]);
    Ok(IkSolution {
        branch: best.branch,
        q: unwrap(best.q),
    })
}

fn singular(arm: &Arm, q: Vec2) -> Error {
    Error::Singular {
        what: "jacobian",
        q,
        det: jacobian(arm, q).det(),
    }
}

/// Whether `q` is within [`SINGULARITY_TOLERANCE`] of a kinematic singularity (`sin q2 ≈ 0`).
#[inline]
pub fn is_singular(q: Vec2) -> bool {
    q[1].sin().abs() < SINGULARITY_TOLERANCE
}

/// Velocity inverse kinematics `q̇ = J⁻¹ Ė` (rad/s) for a desired tip velocity `xd` (m/s).
///
/// Errors: [`Error::Singular`] when `|sin q2| <` [`SINGULARITY_TOLERANCE`] (use
/// [`velocity_ik_damped`] there), [`Error::NonFinite`].
pub fn velocity_ik(arm: &Arm, q: Vec2, xd: Vec2) -> Result<Vec2> {
    let q = check_finite("q", q)?;
    let xd = check_finite("tip velocity", xd)?;
    if is_singular(q) {
        return Err(singular(arm, q));
    }
    jacobian(arm, q).solve(xd).ok_or_else(|| singular(arm, q))
}

/// Damped-least-squares velocity inverse kinematics (rad/s), usable through singularities:
///
/// `q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ Ė`, with the damping switched on near the singularity
/// (Nakamura & Hanafusa): `λ² = λ_max² (1 − (w/w0)²)` for manipulability `w < w0`, else 0.
///
/// `lambda_max` (m, ≥ 0) bounds the damping; `w0` (m², > 0) is where it starts. Away from
/// singularities the result equals [`velocity_ik`]; at one it trades tracking accuracy for
/// bounded joint speeds.
pub fn velocity_ik_damped(arm: &Arm, q: Vec2, xd: Vec2, lambda_max: f64, w0: f64) -> Result<Vec2> {
    let q = check_finite("q", q)?;
    let xd = check_finite("tip velocity", xd)?;
    if !(lambda_max >= 0.0 && lambda_max.is_finite()) {
        return Err(Error::InvalidSetting {
            name: "lambda_max",
            value: lambda_max,
            rule: "must be a finite number >= 0 (m)",
        });
    }
    if !(w0 > 0.0 && w0.is_finite()) {
        return Err(Error::InvalidSetting {
            name: "w0",
            value: w0,
            rule: "must be a finite number > 0 (m^2)",
        });
    }
    let j = jacobian(arm, q);
    let w = manipulability(arm, q);
    let lambda2 = if w < w0 {
        lambda_max * lambda_max * (1.0 - (w / w0) * (w / w0))
    } else {
        0.0
    };
    let jjt = j.mul(&j.transpose()).add(&Mat2::IDENTITY.scale(lambda2));
    let y = jjt.solve(xd).ok_or_else(|| singular(arm, q))?;
    Ok(j.tr_mul_vec(y))
}

/// The reachable set of the tip: the closed annulus `inner ≤ |E| ≤ outer` (joints unlimited).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// Inner radius `|l1 − l2|` (m); 0 when the links are equal.
    pub inner: f64,
    /// Outer radius `l1 + l2` (m).
    pub outer: f64,
}

impl Workspace {
    /// The workspace of `arm`.
    pub fn of(arm: &Arm) -> Workspace {
        Workspace {
            inner: arm.inner_reach(),
            outer: arm.reach(),
        }
    }
    /// Whether the point `p` (m) is reachable.
    pub fn contains(&self, p: Vec2) -> bool {
        let r = norm(p);
        r >= self.inner && r <= self.outer
    }
    /// Area `π (outer² − inner²) = 4 π l1 l2` (m²).
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * (self.outer * self.outer - self.inner * self.inner)
    }
}
