//! The identified arm: physical parameters that reproduce the fitted base parameters, chosen
//! where the data leave freedom, and checked to be dynamically valid.
//!
//! Torques determine only θ (see [`super::regressor`]). With `m1`, `m2` taken from the base
//! arm and `Ir1 = Ir2` (the same motor behind both gearboxes) when a rotor is fitted:
//! `lc2 = θ₂ / m2`, `lc1 = (θ₃ − m2 l1) / m1`, `J2 = θ₁`, `J1 = θ₀ − m2 l1² − n1² Ir1`.
//! Valid means masses > 0, lengths > 0, `g ≥ 0`, frictions and rotor inertias ≥ 0, centres of
//! mass ≥ 0 from their joints, and `M(q)` positive definite for every `q`: `M22 > 0` and
//! `det M = (A + 2hc) D − (B + hc)² > 0` for `c = cos q2 ∈ [−1, 1]`, a concave quadratic in
//! `c`, so checking `c = ±1` suffices (`A = M11 − 2hc`, `B = M12 − hc`, `D = M22`,
//! `h = m2 l1 lc2`).

use super::fit::Fit;
use super::lsq::P;
use super::regressor::{Known, Model};
use super::SysidError;

/// A two-link arm in the identification's parameterisation (inertias about the joints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifiedArm {
    /// Link lengths `[l1, l2]` (m).
    pub length: [f64; 2],
    /// Gravitational acceleration (m/s²).
    pub gravity: f64,
    /// Masses `[m1, m2]` (kg).
    pub mass: [f64; 2],
    /// Centre-of-mass distances from each link's joint `[lc1, lc2]` (m).
    pub com: [f64; 2],
    /// Inertias about the joints `[J1, J2]` (kg·m²).
    pub joint_inertia: [f64; 2],
    /// Viscous friction `[b1, b2]` (N·m·s/rad).
    pub friction: [f64; 2],
    /// Coulomb friction `[c1, c2]` (N·m) of `c (2/π) atan(q̇/v)`.
    pub coulomb: [f64; 2],
    /// Coulomb rate scale `v` (rad/s).
    pub coulomb_speed: f64,
    /// Coulomb time `κ` (s): the switch widens by `κ |q̈|`.
    pub coulomb_time: f64,
    /// Rotor inertias `[Ir1, Ir2]` (kg·m²).
    pub rotor_inertia: [f64; 2],
    /// Gear ratios `[n1, n2]`.
    pub gear_ratio: [f64; 2],
}

/// What the torques cannot tell, taken from the base arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseArm {
    /// Link lengths (m).
    pub length: [f64; 2],
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Masses (kg): kept unless they contradict θ.
    pub mass: [f64; 2],
    /// Gear ratios.
    pub gear_ratio: [f64; 2],
}

impl BaseArm {
    /// The regressor's known values at Coulomb rate scale `v`.
    pub fn known(&self, coulomb_speed: f64) -> Known {
        Known {
            l1: self.length[0],
            gravity: self.gravity,
            gear: self.gear_ratio,
            coulomb_speed,
            coulomb_time: 0.0,
        }
    }
}

impl IdentifiedArm {
    /// Its base parameters θ (see [`super::regressor::BASE_NAMES`]).
    pub fn base_parameters(&self) -> [f64; P] {
        let [m1, m2] = self.mass;
        let l1 = self.length[0];
        let n1 = self.gear_ratio[0];
        [
            self.joint_inertia[0] + m2 * l1 * l1 + n1 * n1 * self.rotor_inertia[0],
            self.joint_inertia[1],
            m2 * self.com[1],
            m1 * self.com[0] + m2 * l1,
            self.friction[0],
            self.friction[1],
            self.coulomb[0],
            self.coulomb[1],
            self.rotor_inertia[1],
        ]
    }

    /// The regressor's known values.
    pub fn known(&self) -> Known {
        Known {
            l1: self.length[0],
            gravity: self.gravity,
            gear: self.gear_ratio,
            coulomb_speed: self.coulomb_speed,
            coulomb_time: self.coulomb_time,
        }
    }

    /// Mass matrix `[[M11, M12], [M12, M22]]` at `cos q2 = c` (kg·m²).
    pub fn mass_matrix(&self, c: f64) -> [[f64; 2]; 2] {
        let [ir1, ir2] = self.rotor_inertia;
        let [n1, n2] = self.gear_ratio;
        let [j1, j2] = self.joint_inertia;
        let (m2, l1) = (self.mass[1], self.length[0]);
        let h = m2 * l1 * self.com[1];
        let m11 = j1 + j2 + m2 * l1 * l1 + 2.0 * h * c + n1 * n1 * ir1 + ir2;
        let m12 = j2 + h * c + n2 * ir2;
        [[m11, m12], [m12, j2 + n2 * n2 * ir2]]
    }

    /// Check validity (module doc); the error names the first failing condition and value.
    pub fn validate(&self) -> Result<(), SysidError> {
        let bad = |reason: String| Err(SysidError::InvalidArm { reason });
        let checks: [(&str, f64, bool, &str); 13] = [
            (
                "coulomb_time",
                self.coulomb_time,
                self.coulomb_time >= 0.0,
                ">= 0",
            ),
            ("link1.length", self.length[0], self.length[0] > 0.0, "> 0"),
            ("link2.length", self.length[1], self.length[1] > 0.0, "> 0"),
            ("gravity", self.gravity, self.gravity >= 0.0, ">= 0"),
            ("link1.mass", self.mass[0], self.mass[0] > 0.0, "> 0"),
            ("link2.mass", self.mass[1], self.mass[1] > 0.0, "> 0"),
            ("link1.com", self.com[0], self.com[0] >= 0.0, ">= 0"),
            ("link2.com", self.com[1], self.com[1] >= 0.0, ">= 0"),
            (
                "friction",
                self.friction[0].min(self.friction[1]),
                self.friction.iter().all(|&b| b >= 0.0),
                ">= 0",
            ),
            (
                "coulomb",
                self.coulomb[0].min(self.coulomb[1]),
                self.coulomb.iter().all(|&c| c >= 0.0),
                ">= 0",
            ),
            (
                "coulomb_speed",
                self.coulomb_speed,
                self.coulomb_speed > 0.0,
                "> 0",
            ),
            (
                "rotor_inertia",
                self.rotor_inertia[0].min(self.rotor_inertia[1]),
                self.rotor_inertia.iter().all(|&r| r >= 0.0),
                ">= 0",
            ),
            (
                "joint_inertia",
                self.joint_inertia[0].min(self.joint_inertia[1]),
                self.joint_inertia.iter().all(|v| v.is_finite()),
                "finite",
            ),
        ];
        for (name, value, ok, rule) in checks {
            if !ok || !value.is_finite() {
                return bad(format!("{name} = {value} must be {rule}"));
            }
        }
        let m22 = self.mass_matrix(1.0)[1][1];
        if m22 <= 0.0 {
            return bad(format!("M22 = J2 + n2² Ir2 = {m22:.6e} kg m² must be > 0"));
        }
        for c in [-1.0, 1.0] {
            let m = self.mass_matrix(c);
            let det = m[0][0] * m[1][1] - m[0][1] * m[0][1];
            if det <= 0.0 {
                return bad(format!(
                    "det M = {det:.6e} kg² m⁴ at cos q2 = {c} must be > 0 (M positive definite)"
                ));
            }
        }
        let d =
            crate::arm::coulomb_time_slopes(self.coulomb, self.coulomb_speed, self.coulomb_time);
        crate::arm::check_well_posed(&|c| self.mass_matrix(c), d).map_err(|e| {
            SysidError::InvalidArm {
                reason: e.to_string(),
            }
        })
    }

    /// The same arm as an [`crate::Arm`] (inertias about the joints, viscous and Coulomb
    /// friction, rotors), validated by the arm's own rules.
    pub fn to_arm(&self) -> crate::Result<crate::Arm> {
        let link = |i: usize| {
            crate::Link::about_joint(
                self.mass[i],
                self.length[i],
                self.com[i],
                self.joint_inertia[i],
            )
        };
        crate::Arm::new(link(0), link(1), self.gravity)?
            .with_friction(self.friction)?
            .with_coulomb(self.coulomb, self.coulomb_speed)?
            .with_rotors(self.rotor_inertia, self.gear_ratio)?
            .with_coulomb_time(self.coulomb_time)
    }

    /// An [`crate::Arm`]'s parameters in the identification's terms.
    pub fn from_arm(arm: &crate::Arm) -> IdentifiedArm {
        let (l1, l2) = (arm.link1(), arm.link2());
        IdentifiedArm {
            length: arm.lengths(),
            gravity: arm.gravity(),
            mass: [l1.mass, l2.mass],
            com: [l1.com, l2.com],
            joint_inertia: [l1.inertia_about_joint(), l2.inertia_about_joint()],
            friction: arm.friction(),
            coulomb: arm.coulomb(),
            coulomb_speed: arm.coulomb_speed(),
            coulomb_time: arm.coulomb_time(),
            rotor_inertia: arm.rotor_inertia(),
            gear_ratio: arm.gear_ratio(),
        }
    }

    /// Inertias about the centres of mass `J − m lc²` (kg·m²); a negative one is dynamically
    /// valid but not physically consistent.
    pub fn com_inertia(&self) -> [f64; 2] {
        [0, 1].map(|i| self.joint_inertia[i] - self.mass[i] * self.com[i] * self.com[i])
    }
}

/// A valid arm reproducing the fit's θ, and the list of values fixed by a choice rather than
/// by the data.
///
/// Errors: [`SysidError::InvalidArm`] when no choice within the rules reproduces θ (e.g. a
/// negative `m2 lc2`, or `M` not positive definite).
pub fn choose_arm(fit: &Fit, base: &BaseArm) -> Result<(IdentifiedArm, Vec<String>), SysidError> {
    let th = fit.theta;
    let l1 = base.length[0];
    let mut choices = vec![format!("link1.mass = {} kg (base arm)", base.mass[0])];
    let mut m2 = base.mass[1];
    if th[3] - m2 * l1 < 0.0 {
        m2 = th[3] / l1;
        choices.push(format!(
            "link2.mass = (m1 lc1 + m2 l1) / l1 = {m2} kg (the base arm's {} kg would put link 1's centre of mass behind its joint)",
            base.mass[1]
        ));
    } else {
        choices.push(format!("link2.mass = {m2} kg (base arm)"));
    }
    if m2 <= 0.0 {
        return Err(SysidError::InvalidArm {
            reason: format!(
                "m1 lc1 + m2 l1 = {} kg m leaves no positive link2.mass",
                th[3]
            ),
        });
    }
    let rotor = fit.model >= Model::Rotor;
    let ir2 = if rotor { th[8] } else { 0.0 };
    let ir1 = ir2;
    if rotor {
        choices.push("rotor_inertia[0] = rotor_inertia[1] (the same motor at both joints)".into());
    }
    let pick = |model: Model, k: usize| if fit.model >= model { th[k] } else { 0.0 };
    let arm = IdentifiedArm {
        length: base.length,
        gravity: base.gravity,
        mass: [base.mass[0], m2],
        com: [(th[3] - m2 * l1) / base.mass[0], th[2] / m2],
        joint_inertia: [
            th[0] - m2 * l1 * l1 - base.gear_ratio[0].powi(2) * ir1,
            th[1],
        ],
        friction: [pick(Model::Viscous, 4), pick(Model::Viscous, 5)],
        coulomb: [pick(Model::Coulomb, 6), pick(Model::Coulomb, 7)],
        coulomb_speed: fit.known.coulomb_speed,
        coulomb_time: fit.known.coulomb_time,
        rotor_inertia: [ir1, ir2],
        gear_ratio: base.gear_ratio,
    };
    arm.validate()?;
    Ok((arm, choices))
}
