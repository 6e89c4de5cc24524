//! The linear-in-parameters regressor `τ = Y(q, q̇, q̈) θ` of the two-link arm with viscous and
//! Coulomb friction and geared rotors (elbow's convention: q1 from +x, q2 relative).
//!
//! ```text
//! τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + b ∘ q̇ + c ∘ (2/π) atan(q̇ / (v + κ |q̈|))
//! M11 = J1 + J2 + m2 l1² + 2 m2 l1 lc2 cos q2 + n1² Ir1 + Ir2
//! M12 = J2 + m2 l1 lc2 cos q2 + n2 Ir2,      M22 = J2 + n2² Ir2
//! g   = [(m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2),  m2 lc2 g cos(q1 + q2)]
//! ```
//! `J1, J2` are the links' inertias about their joints; rotor 1 sits on the base and turns at
//! `n1 q̇1`, rotor 2 on link 1 at `q̇1 + n2 q̇2` relative to the base. With the lengths, `g`, the
//! gear ratios and `v` known, the torques are linear in the nine base parameters of
//! [`BASE_NAMES`]; nothing else about the masses can be learnt from torques (`m1`, `m2`,
//! `lc1`, `J1` and `Ir1` enter only through these sums).

use super::lsq::P;

/// Names of the base parameters, in the order of θ and of the regressor's columns.
pub const BASE_NAMES: [&str; P] = [
    "J1 + m2 l1² + n1² Ir1",
    "J2",
    "m2 lc2",
    "m1 lc1 + m2 l1",
    "b1",
    "b2",
    "c1",
    "c2",
    "Ir2",
];

/// Units of the base parameters, in the order of [`BASE_NAMES`].
pub const BASE_UNITS: [&str; P] = [
    "kg m²", "kg m²", "kg m", "kg m", "N m s", "N m s", "N m", "N m", "kg m²",
];

/// Which terms the fit may use. Each model's parameters are a prefix of [`BASE_NAMES`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Model {
    /// Rigid bodies only: θ₀ … θ₃.
    Rigid,
    /// Plus viscous friction `b`.
    Viscous,
    /// Plus Coulomb friction `c (2/π) atan(q̇/v)`.
    Coulomb,
    /// Plus the elbow rotor `Ir2` (the richest model; the default).
    Rotor,
}

impl Model {
    /// Number of base parameters of this model.
    pub fn parameters(self) -> usize {
        match self {
            Model::Rigid => 4,
            Model::Viscous => 6,
            Model::Coulomb => 8,
            Model::Rotor => 9,
        }
    }

    /// Bit mask of the parameters bounded below by 0 (frictions and rotor inertia).
    pub fn nonnegative(self) -> u32 {
        (0b1_1111_0000u32) & ((1u32 << self.parameters()) - 1)
    }

    /// Parse `rigid | viscous | coulomb | rotor`.
    pub fn parse(name: &str) -> Option<Model> {
        match name {
            "rigid" => Some(Model::Rigid),
            "viscous" => Some(Model::Viscous),
            "coulomb" => Some(Model::Coulomb),
            "rotor" => Some(Model::Rotor),
            _ => None,
        }
    }

    /// The name [`Model::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Model::Rigid => "rigid",
            Model::Viscous => "viscous",
            Model::Coulomb => "coulomb",
            Model::Rotor => "rotor",
        }
    }
}

/// What the regressor needs to know and the torques cannot tell: the first link's length
/// `l1` (m), gravity `g` (m/s²), the gear ratios `n` and the Coulomb rate scale `v` (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Known {
    /// Length of link 1 (m).
    pub l1: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity: f64,
    /// Gear ratios `[n1, n2]` (signed; DFKI's hardware `[6, −6]`).
    pub gear: [f64; 2],
    /// Coulomb rate scale `v` (rad/s) of `c (2/π) atan(q̇ / (v + κ |q̈|))`.
    pub coulomb_speed: f64,
    /// Coulomb time `κ` (s, ≥ 0): the switch widens by `κ |q̈|` (0: the rate-only law).
    pub coulomb_time: f64,
}

/// The regressor rows `[Y₁; Y₂]` (each of [`P`] columns) at one sample, in elbow's
/// convention: `τ_j = Σ_k Y[j][k] θ_k`. Allocation-free.
pub fn regressor(known: &Known, q: [f64; 2], qd: [f64; 2], qdd: [f64; 2]) -> [[f64; P]; 2] {
    let (l1, g, [_, n2]) = (known.l1, known.gravity, known.gear);
    let (v, kappa) = (known.coulomb_speed, known.coulomb_time);
    let (s2, c2) = q[1].sin_cos();
    let c1 = q[0].cos();
    let c12 = (q[0] + q[1]).cos();
    let [a1, a2] = qdd;
    let coulomb = |w: f64, a: f64| std::f64::consts::FRAC_2_PI * (w / (v + kappa * a.abs())).atan();
    [
        [
            a1,      // J1 + m2 l1² + n1² Ir1
            a1 + a2, // J2
            l1 * (c2 * (2.0 * a1 + a2) - s2 * (2.0 * qd[0] * qd[1] + qd[1] * qd[1])) + g * c12, // m2 lc2
            g * c1, // m1 lc1 + m2 l1
            qd[0],  // b1
            0.0,
            coulomb(qd[0], a1), // c1
            0.0,
            a1 + n2 * a2, // Ir2
        ],
        [
            0.0,
            a1 + a2,
            l1 * (c2 * a1 + s2 * qd[0] * qd[0]) + g * c12,
            0.0,
            0.0,
            qd[1], // b2
            0.0,
            coulomb(qd[1], a2), // c2
            n2 * a1 + n2 * n2 * a2,
        ],
    ]
}

/// `τ = Y θ` at one sample (N·m).
pub fn torque(
    known: &Known,
    theta: &[f64; P],
    q: [f64; 2],
    qd: [f64; 2],
    qdd: [f64; 2],
) -> [f64; 2] {
    let y = regressor(known, q, qd, qdd);
    let dot = |row: &[f64; P]| row.iter().zip(theta).map(|(a, b)| a * b).sum::<f64>();
    [dot(&y[0]), dot(&y[1])]
}
