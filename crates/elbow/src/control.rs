//! Controllers: one trait, and the controllers users reach for first.
//!
//! Every law returns joint torques `τ` (N·m); the simulator saturates them at the arm's
//! limits. Notation: `e = q − q_d`, tip `E`, `Ė = J q̇`, `F` the force the tip exerts on
//! its surroundings (measured), `τ_g(q)` the gravity torques.
//!
//! | controller | law |
//! |---|---|
//! | [`Passive`] | `τ = 0` |
//! | [`GravityCompensation`] | `τ = τ_g(q)` |
//! | [`JointPd`] | `τ = −Kp (q − q_d) − Kd q̇ [+ τ_g(q)]` |
//! | [`ComputedTorque`] | `τ = M (q̈_d − Kd ė − Kp e) + C q̇ + τ_g + B q̇` |
//! | [`CartesianStiffness`] | `τ = Jᵀ (−K (E − E0) − D Ė) [+ τ_g(q)]` (the notes' spring) |
//! | [`CartesianImpedance`] | closed loop `Λ_d Ë + D Ė + K (E − E0) = −F` |
//! | [`ForceControl`] | `τ = Jᵀ (F_d + k_i ∫(F_d − F) dt − D Ė) + τ_g(q)` |
//! | [`replay::Replay`] | `τ = τ_k` for `t_k ≤ t < t_{k+1}`: a log's torques, open loop |

pub mod mpc;
pub mod replay;
pub mod tvlqr;

use crate::arm::Arm;
use crate::dynamics::{bias, gravity, mass_matrix};
use crate::error::{Error, Result};
use crate::kinematics::{is_singular, jacobian, jacobian_dot, tip_position, ElbowBranch};
use crate::linalg::{add, sub, Mat2, Vec2};
use crate::statespace::State;
use crate::trajectory::{CartesianTrajectory, JointReference, JointTrajectory};

/// A feedback law. `torque` must be a pure function of its inputs (the simulator may call
/// it at every integrator stage); state that evolves (integrals, the last reference) changes
/// only in `update`, once per control period.
pub trait Controller {
    /// Joint torques (N·m) at time `t` (s), state `x`, measured contact force `contact`
    /// (N, exerted by the tip on its surroundings).
    fn torque(&self, arm: &Arm, t: f64, x: &State, contact: Vec2) -> Result<Vec2>;

    /// Advance internal state over a control period `dt` (s) that ended at `t`.
    fn update(&mut self, _arm: &Arm, _t: f64, _x: &State, _contact: Vec2, _dt: f64) -> Result<()> {
        Ok(())
    }

    /// The joint configuration the controller is steering to at time `t`, if it has one
    /// (used for the tracking error).
    fn joint_reference(&self, _arm: &Arm, _t: f64) -> Option<Vec2> {
        None
    }

    /// The tip position it is steering to at time `t`, if it has one.
    fn tip_reference(&self, _t: f64) -> Option<Vec2> {
        None
    }

    /// Energy the controller stores (J) at state `x`, if it behaves like a conservative
    /// element (a virtual spring): then `T + V + stored` is the closed loop's energy, which
    /// the controller conserves when it adds no damping.
    fn stored_energy(&self, _arm: &Arm, _t: f64, _x: &State) -> Option<f64> {
        None
    }

    /// For a controller that hands over from one law to another (the swing-up to its LQR):
    /// the time (s) of the first hand-over, once it has happened.
    fn switched_at(&self) -> Option<f64> {
        None
    }

    /// For a regulator that balances the arm at rest at an equilibrium (the LQR, the
    /// swing-up): that configuration `q_eq` (rad). The simulator then reports when the arm
    /// reached it and from when it held it ([`crate::sim::Balance`]).
    fn equilibrium(&self) -> Option<Vec2> {
        None
    }

    /// For a replay of a log's torques ([`replay::Replay`]): the state errors against the
    /// log so far.
    fn replay_error(&self) -> Option<replay::ReplayError> {
        None
    }
    /// For a controller that solves an optimisation on line (MPC): its solve times so far
    /// and the period (s) it has for each solve; the real-time factor is solve time / period.
    fn solve_timing(&self) -> Option<(mpc::SolveTiming, f64)> {
        None
    }
}

/// A controller borrowed mutably is a controller: lets a caller hand `&mut ctl` to a
/// [`crate::sim::Simulation`] and read the controller's state after the run.
impl<C: Controller + ?Sized> Controller for &mut C {
    fn torque(&self, arm: &Arm, t: f64, x: &State, contact: Vec2) -> Result<Vec2> {
        (**self).torque(arm, t, x, contact)
    }
    fn update(&mut self, arm: &Arm, t: f64, x: &State, contact: Vec2, dt: f64) -> Result<()> {
        (**self).update(arm, t, x, contact, dt)
    }
    fn joint_reference(&self, arm: &Arm, t: f64) -> Option<Vec2> {
        (**self).joint_reference(arm, t)
    }
    fn tip_reference(&self, t: f64) -> Option<Vec2> {
        (**self).tip_reference(t)
    }
    fn stored_energy(&self, arm: &Arm, t: f64, x: &State) -> Option<f64> {
        (**self).stored_energy(arm, t, x)
    }
    fn switched_at(&self) -> Option<f64> {
        (**self).switched_at()
    }
    fn equilibrium(&self) -> Option<Vec2> {
        (**self).equilibrium()
    }
    fn replay_error(&self) -> Option<replay::ReplayError> {
        (**self).replay_error()
    }
    fn solve_timing(&self) -> Option<(mpc::SolveTiming, f64)> {
        (**self).solve_timing()
    }
}

fn gain(name: &'static str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(Error::InvalidSetting {
            name,
            value: v,
            rule: "gains must be finite and >= 0",
        })
    }
}

fn gains2(name: &'static str, v: Vec2) -> Result<Vec2> {
    Ok([gain(name, v[0])?, gain(name, v[1])?])
}

/// A symmetric positive semi-definite gain matrix (checked: symmetric, trace ≥ 0, det ≥ 0).
fn gain_matrix(name: &'static str, m: Mat2, definite: bool) -> Result<Mat2> {
    let a = m.0;
    // The message quotes the matrix the user wrote, and names the quantity that fails.
    let bad = |rule: String| {
        Err(Error::InvalidMatrix {
            name,
            matrix: a,
            rule,
        })
    };
    if !m.is_finite() {
        return bad("every entry must be finite".into());
    }
    if (a[0][1] - a[1][0]).abs() > 1e-12 * (a[0][1].abs() + a[1][0].abs()) {
        return bad("must be symmetric (its two off-diagonal entries equal)".into());
    }
    let (tr, det) = (a[0][0] + a[1][1], m.det());
    if a[0][0] < 0.0 || a[1][1] < 0.0 || det < 0.0 || (definite && (det <= 0.0 || tr <= 0.0)) {
        let (kind, op) = if definite {
            ("definite", ">")
        } else {
            ("semi-definite", ">=")
        };
        return bad(format!(
            "must be positive {kind}: its diagonal >= 0 and its determinant {op} 0 (here {})",
            crate::error::num(det)
        ));
    }
    Ok(m)
}

/// No control: `τ = 0`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Passive;

impl Controller for Passive {
    fn torque(&self, _: &Arm, _: f64, _: &State, _: Vec2) -> Result<Vec2> {
        Ok([0.0, 0.0])
    }
}

/// Gravity compensation `τ = τ_g(q)`: the arm floats, keeping any motion it has.
#[derive(Debug, Clone, Copy, Default)]
pub struct GravityCompensation;

impl Controller for GravityCompensation {
    fn torque(&self, arm: &Arm, _: f64, x: &State, _: Vec2) -> Result<Vec2> {
        Ok(gravity(arm, x.q))
    }
}

/// Joint PD to a set-point: `τ = −Kp (q − q_d) − Kd q̇ [+ τ_g(q)]` (N·m), with `Kp`
/// (N·m/rad) and `Kd` (N·m·s/rad) symmetric positive semi-definite 2×2 matrices: diagonal
/// (a gain per joint, [`JointPd::new`]) or full ([`JointPd::with_matrices`], coupling the
/// joints).
#[derive(Debug, Clone, Copy)]
pub struct JointPd {
    kp: Mat2,
    kd: Mat2,
    /// Whether either matrix has an off-diagonal entry; without one the law is evaluated per
    /// joint, exactly as a diagonal gain always was (same bits).
    coupled: bool,
    target: Vec2,
    gravity_compensation: bool,
}

impl JointPd {
    /// Gains per joint, `Kp = diag(kp)`, `Kd = diag(kd)`.
    ///
    /// Errors: negative or non-finite gains, non-finite target.
    pub fn new(kp: Vec2, kd: Vec2, target: Vec2, gravity_compensation: bool) -> Result<JointPd> {
        crate::error::check_finite("target", target)?;
        let (kp, kd) = (gains2("kp", kp)?, gains2("kd", kd)?);
        JointPd::build(
            Mat2::diag(kp[0], kp[1]),
            Mat2::diag(kd[0], kd[1]),
            target,
            gravity_compensation,
        )
    }

    /// Full gain matrices. A diagonal matrix is checked as [`JointPd::new`] checks its
    /// diagonal (and gives the same torques, bit for bit).
    ///
    /// Errors: [`Error::InvalidSetting`] for a negative or non-finite diagonal gain or a
    /// non-finite target; [`Error::InvalidMatrix`] (quoting the matrix) for a matrix that is
    /// not symmetric or not positive semi-definite.
    pub fn with_matrices(
        kp: Mat2,
        kd: Mat2,
        target: Vec2,
        gravity_compensation: bool,
    ) -> Result<JointPd> {
        crate::error::check_finite("target", target)?;
        let check = |name: &'static str, m: Mat2| -> Result<Mat2> {
            if m.0[0][1] == 0.0 && m.0[1][0] == 0.0 {
                let d = gains2(name, [m.0[0][0], m.0[1][1]])?;
                Ok(Mat2::diag(d[0], d[1]))
            } else {
                gain_matrix(name, m, false)
            }
        };
        JointPd::build(
            check("kp", kp)?,
            check("kd", kd)?,
            target,
            gravity_compensation,
        )
    }

    fn build(kp: Mat2, kd: Mat2, target: Vec2, gravity_compensation: bool) -> Result<JointPd> {
        let off = |m: &Mat2| m.0[0][1] != 0.0 || m.0[1][0] != 0.0;
        Ok(JointPd {
            coupled: off(&kp) || off(&kd),
            kp,
            kd,
            target,
            gravity_compensation,
        })
    }

    /// `−Kp e − Kd q̇` (N·m), `e = q − q_d`.
    #[inline]
    fn feedback(&self, e: Vec2, qd: Vec2) -> Vec2 {
        let (p, d) = (&self.kp.0, &self.kd.0);
        if self.coupled {
            let (pe, dq) = (self.kp.mul_vec(e), self.kd.mul_vec(qd));
            [-pe[0] - dq[0], -pe[1] - dq[1]]
        } else {
            [
                -p[0][0] * e[0] - d[0][0] * qd[0],
                -p[1][1] * e[1] - d[1][1] * qd[1],
            ]
        }
    }
}

impl Controller for JointPd {
    fn torque(&self, arm: &Arm, _: f64, x: &State, _: Vec2) -> Result<Vec2> {
        let tau = self.feedback(sub(x.q, self.target), x.qd);
        Ok(if self.gravity_compensation {
            add(tau, gravity(arm, x.q))
        } else {
            tau
        })
    }
    /// The joint springs `½ eᵀ Kp e` (`½ Σ kp_i e_i²` for diagonal gains), and with gravity
    /// compensation also `−V(q)`.
    fn stored_energy(&self, arm: &Arm, _: f64, x: &State) -> Option<f64> {
        let e = sub(x.q, self.target);
        let p = &self.kp.0;
        let spring = if self.coupled {
            0.5 * (p[0][0] * e[0] * e[0] + 2.0 * p[0][1] * e[0] * e[1] + p[1][1] * e[1] * e[1])
        } else {
            0.5 * (p[0][0] * e[0] * e[0] + p[1][1] * e[1] * e[1])
        };
        Some(if self.gravity_compensation {
            spring - crate::dynamics::potential_energy(arm, x.q)
        } else {
            spring
        })
    }
    fn joint_reference(&self, _: &Arm, _: f64) -> Option<Vec2> {
        Some(self.target)
    }
}

/// What a tracking controller follows.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// A fixed joint configuration (rad).
    Setpoint(Vec2),
    /// A joint-space trajectory.
    Joint(JointTrajectory),
    /// A Cartesian path through inverse kinematics.
    Cartesian(CartesianTrajectory),
}

/// Computed torque (inverse dynamics) tracking:
/// `τ = M(q) (q̈_d − Kd (q̇ − q̇_d) − Kp (q − q_d)) + C(q, q̇) q̇ + τ_g(q) + B q̇`.
/// With the exact model the error obeys `ë + Kd ė + Kp e = 0`.
#[derive(Debug, Clone)]
pub struct ComputedTorque {
    kp: Vec2,
    kd: Vec2,
    reference: Reference,
    // The last Cartesian reference's joint angles, for branch continuity.
    last_q: Vec2,
}

impl ComputedTorque {
    /// Errors: negative or non-finite gains.
    pub fn new(kp: Vec2, kd: Vec2, reference: Reference) -> Result<ComputedTorque> {
        let last_q = match &reference {
            Reference::Setpoint(q) => *q,
            Reference::Joint(j) => j.sample(0.0).q,
            Reference::Cartesian(c) => c.start(),
        };
        Ok(ComputedTorque {
            kp: gains2("kp", kp)?,
            kd: gains2("kd", kd)?,
            reference,
            last_q,
        })
    }

    /// The reference `(q_d, q̇_d, q̈_d)` at `t`.
    pub fn reference_at(&self, arm: &Arm, t: f64) -> Result<JointReference> {
        match &self.reference {
            Reference::Setpoint(q) => Ok(JointReference {
                q: *q,
                ..Default::default()
            }),
            Reference::Joint(j) => Ok(j.sample(t)),
            Reference::Cartesian(c) => c.sample_near(arm, t, self.last_q),
        }
    }
}

impl Controller for ComputedTorque {
    fn torque(&self, arm: &Arm, t: f64, x: &State, _: Vec2) -> Result<Vec2> {
        let r = self.reference_at(arm, t)?;
        let a = [
            r.qdd[0] - self.kd[0] * (x.qd[0] - r.qd[0]) - self.kp[0] * (x.q[0] - r.q[0]),
            r.qdd[1] - self.kd[1] * (x.qd[1] - r.qd[1]) - self.kp[1] * (x.q[1] - r.q[1]),
        ];
        Ok(add(mass_matrix(arm, x.q).mul_vec(a), bias(arm, x.q, x.qd)))
    }
    fn update(&mut self, arm: &Arm, t: f64, _: &State, _: Vec2, _: f64) -> Result<()> {
        if let Reference::Cartesian(_) = self.reference {
            self.last_q = self.reference_at(arm, t)?.q;
        }
        Ok(())
    }
    fn joint_reference(&self, arm: &Arm, t: f64) -> Option<Vec2> {
        self.reference_at(arm, t).ok().map(|r| r.q)
    }
    fn tip_reference(&self, t: f64) -> Option<Vec2> {
        match &self.reference {
            Reference::Cartesian(c) => Some(c.path().sample(t).0),
            _ => None,
        }
    }
}

/// Cartesian stiffness, the source notes' "behave like a spring":
/// `τ = Jᵀ (−K (E − E0) − D Ė) [+ τ_g(q)]`, `K` (N/m) and `D` (N·s/m) symmetric PSD.
///
/// With `D = 0` and gravity compensated, `T + ½ (E − E0)ᵀ K (E − E0)` is conserved.
#[derive(Debug, Clone, Copy)]
pub struct CartesianStiffness {
    stiffness: Mat2,
    damping: Mat2,
    x0: Vec2,
    gravity_compensation: bool,
}

impl CartesianStiffness {
    /// Errors: a gain matrix not symmetric positive semi-definite, non-finite `x0` (the anchor `E0`).
    pub fn new(
        stiffness: Mat2,
        damping: Mat2,
        x0: Vec2,
        gravity_compensation: bool,
    ) -> Result<CartesianStiffness> {
        crate::error::check_finite("x0", x0)?;
        Ok(CartesianStiffness {
            stiffness: gain_matrix("stiffness", stiffness, false)?,
            damping: gain_matrix("damping", damping, false)?,
            x0,
            gravity_compensation,
        })
    }

    /// The spring's potential energy `½ (E − E0)ᵀ K (E − E0)` (J) at tip `E`.
    pub fn spring_energy(&self, p: Vec2) -> f64 {
        let e = sub(p, self.x0);
        let ke = self.stiffness.mul_vec(e);
        0.5 * (e[0] * ke[0] + e[1] * ke[1])
    }
}

impl Controller for CartesianStiffness {
    fn torque(&self, arm: &Arm, _: f64, x: &State, _: Vec2) -> Result<Vec2> {
        let j = jacobian(arm, x.q);
        let e = sub(tip_position(arm, x.q), self.x0);
        let v = j.mul_vec(x.qd);
        let ke = self.stiffness.mul_vec(e);
        let dv = self.damping.mul_vec(v);
        let tau = j.tr_mul_vec([-ke[0] - dv[0], -ke[1] - dv[1]]);
        Ok(if self.gravity_compensation {
            add(tau, gravity(arm, x.q))
        } else {
            tau
        })
    }
    /// The virtual spring `½ eᵀ K e`, and with gravity compensation also `−V(q)`: the
    /// compensating torque `g(q)` is the force of that potential.
    fn stored_energy(&self, arm: &Arm, _: f64, x: &State) -> Option<f64> {
        let spring = self.spring_energy(tip_position(arm, x.q));
        Some(if self.gravity_compensation {
            spring - crate::dynamics::potential_energy(arm, x.q)
        } else {
            spring
        })
    }
    fn tip_reference(&self, _: f64) -> Option<Vec2> {
        Some(self.x0)
    }
}

/// Cartesian impedance with a desired apparent inertia `Λ_d` (kg): the tip obeys
/// `Λ_d Ë + D Ė + K (E − E0) = N`, `N = −F` the force the surroundings exert on it.
///
/// `τ = M J⁻¹ (a − J̇ q̇) + C q̇ + τ_g + B q̇ − Jᵀ N`, `a = Λ_d⁻¹ (N − K (E − E0) − D Ė)`.
/// It needs `J⁻¹`: at a singular pose `torque` returns [`Error::Singular`].
#[derive(Debug, Clone, Copy)]
pub struct CartesianImpedance {
    stiffness: Mat2,
    damping: Mat2,
    inertia_inv: Mat2,
    x0: Vec2,
}

impl CartesianImpedance {
    /// Errors: gains not symmetric PSD, `inertia` not symmetric positive definite.
    pub fn new(
        stiffness: Mat2,
        damping: Mat2,
        inertia: Mat2,
        x0: Vec2,
    ) -> Result<CartesianImpedance> {
        crate::error::check_finite("x0", x0)?;
        let inertia = gain_matrix("inertia", inertia, true)?;
        Ok(CartesianImpedance {
            stiffness: gain_matrix("stiffness", stiffness, false)?,
            damping: gain_matrix("damping", damping, false)?,
            inertia_inv: inertia.inverse().ok_or(Error::InvalidSetting {
                name: "inertia",
                value: 0.0,
                rule: "must be invertible",
            })?,
            x0,
        })
    }
}

impl Controller for CartesianImpedance {
    fn torque(&self, arm: &Arm, _: f64, x: &State, contact: Vec2) -> Result<Vec2> {
        let j = jacobian(arm, x.q);
        if is_singular(x.q) {
            return Err(Error::Singular {
                what: "impedance controller's jacobian",
                q: x.q,
                det: j.det(),
            });
        }
        let n = [-contact[0], -contact[1]];
        let e = sub(tip_position(arm, x.q), self.x0);
        let v = j.mul_vec(x.qd);
        let ke = self.stiffness.mul_vec(e);
        let dv = self.damping.mul_vec(v);
        let a = self
            .inertia_inv
            .mul_vec([n[0] - ke[0] - dv[0], n[1] - ke[1] - dv[1]]);
        let jd = jacobian_dot(arm, x.q, x.qd).mul_vec(x.qd);
        let sing = || Error::Singular {
            what: "impedance controller's jacobian",
            q: x.q,
            det: j.det(),
        };
        let qdd = j.solve(sub(a, jd)).ok_or_else(sing)?;
        let tau = add(mass_matrix(arm, x.q).mul_vec(qdd), bias(arm, x.q, x.qd));
        Ok(sub(tau, j.tr_mul_vec(n)))
    }
    fn tip_reference(&self, _: f64) -> Option<Vec2> {
        Some(self.x0)
    }
}

/// Force control against a surface: hold a commanded contact force `F_d` (N, exerted by the
/// tip on the surface):
/// `τ = Jᵀ (F_d + k_i ∫(F_d − F) dt − D Ė) + τ_g(q)`.
///
/// The integral runs only while in contact (no wind-up during the approach), and its
/// correction `k_i ∫` is bounded by `|F_d|`.
#[derive(Debug, Clone, Copy)]
pub struct ForceControl {
    force: Vec2,
    damping: Mat2,
    integral_gain: f64,
    integral: Vec2,
    gravity_compensation: bool,
}

impl ForceControl {
    /// `force` (N), Cartesian `damping` (N·s/m, symmetric PSD), `integral_gain` (1/s, ≥ 0).
    pub fn new(
        force: Vec2,
        damping: Mat2,
        integral_gain: f64,
        gravity_compensation: bool,
    ) -> Result<ForceControl> {
        crate::error::check_finite("force", force)?;
        Ok(ForceControl {
            force,
            damping: gain_matrix("damping", damping, false)?,
            integral_gain: gain("integral_gain", integral_gain)?,
            integral: [0.0, 0.0],
            gravity_compensation,
        })
    }

    /// The commanded force `F_d` (N).
    pub fn command(&self) -> Vec2 {
        self.force
    }
}

impl Controller for ForceControl {
    fn torque(&self, arm: &Arm, _: f64, x: &State, _: Vec2) -> Result<Vec2> {
        let j = jacobian(arm, x.q);
        let dv = self.damping.mul_vec(j.mul_vec(x.qd));
        let f = [
            self.force[0] + self.integral_gain * self.integral[0] - dv[0],
            self.force[1] + self.integral_gain * self.integral[1] - dv[1],
        ];
        let tau = j.tr_mul_vec(f);
        Ok(if self.gravity_compensation {
            add(tau, gravity(arm, x.q))
        } else {
            tau
        })
    }
    fn update(&mut self, _: &Arm, _: f64, _: &State, contact: Vec2, dt: f64) -> Result<()> {
        if self.integral_gain > 0.0 && (contact[0] != 0.0 || contact[1] != 0.0) {
            let bound = self.force[0].hypot(self.force[1]) / self.integral_gain;
            for ((acc, f), c) in self.integral.iter_mut().zip(self.force).zip(contact) {
                *acc = (*acc + dt * (f - c)).clamp(-bound, bound);
            }
        }
        Ok(())
    }
}

/// Which branch a Cartesian reference starts on, by name: `"up"` or `"down"`.
pub fn branch_named(name: &str) -> Option<ElbowBranch> {
    match name {
        "up" => Some(ElbowBranch::Up),
        "down" => Some(ElbowBranch::Down),
        _ => None,
    }
}
