//! Controllers for balancing and swinging up an arm, including underactuated ones (acrobot:
//! only the elbow driven; pendubot: only the shoulder).
//!
//! | controller | law |
//! |---|---|
//! | [`Lqr`] | `τ = τ_eq − K (x − x_eq)`, angle errors wrapped ([`crate::lqr`]) |
//! | [`SwingUp`] | energy pumping plus collocated partial feedback linearisation; the LQR inside its basin `δxᵀ S δx < threshold` |
//!
//! Swing-up (Spong 1994; the structure and default gains of Drake's
//! `examples/acrobot/spong_controller.h`). With `a` the actuated joint, `p` the passive one,
//! `M⁻¹ = [[a11, a12], [a12, a22]]` and the bias `n = C q̇ + g + B q̇`:
//!
//! ```text
//! Ẽ   = E(q, q̇) − E_eq                      E_eq = V(q_eq): the energy at rest at the top
//! u_e = −k_e Ẽ q̇_a                          Ė = q̇_a τ_a  ⇒  energy flows towards E_eq
//! y   = −k_p (q_a − q_a,eq) − k_d q̇_a       the actuated joint's commanded q̈_a
//! u_p = (y + M⁻¹_ap n_p) / M⁻¹_aa + n_a      makes q̈_a = y exactly (collocated PFL)
//! τ_a = u_e + u_p,  τ_p = 0
//! ```
//!
//! Drake's acrobot (`a = 2`, `p = 1`) reads `u_p = (a2 C0 + y) / a3 + C1`, the same formula.
//! For the pendubot (`a = 1`, `p = 2`) the same law pumps energy through the shoulder while
//! it holds link 1 near upright.
//!
//! As in Drake, the switch is by the cost-to-go: `δxᵀ S δx < threshold` picks the LQR (for a
//! discrete-time LQR, `h δxᵀ S_d δx` with its period `h`: [`SwingUp::in_basin`]). Unlike
//! Drake it is decided once per control update (each step, or each control period), not at
//! every integrator stage: a law that switches inside a step chatters on the switching surface
//! (an adaptive integrator then stalls, a fixed one loses its order). Before the first update
//! the cost decides directly. The first update at which the LQR takes over is recorded
//! ([`SwingUp::switched_at`]).

use crate::arm::Arm;
use crate::control::Controller;
use crate::dynamics::potential_energy;
use crate::error::{Error, Result};
use crate::linalg::Vec2;
use crate::lqr::LqrDesign;
use crate::statespace::State;
use crate::trig::sin_cos;

/// Balance about an equilibrium with an LQR gain: `τ = τ_eq − K (x − x_eq)` (N·m), both angle
/// errors wrapped into `[−π, π]`. A discrete-time design is meant to run at its own control
/// period (`SimConfig::control_period = dt`).
#[derive(Debug, Clone, Copy)]
pub struct Lqr {
    design: LqrDesign,
}

impl Lqr {
    /// The controller of a design from [`crate::lqr::design`].
    pub fn new(design: LqrDesign) -> Lqr {
        Lqr { design }
    }
    /// The design (gain, cost-to-go, equilibrium).
    pub fn design(&self) -> &LqrDesign {
        &self.design
    }
}

impl Controller for Lqr {
    #[inline]
    fn torque(&self, _: &Arm, _: f64, x: &State, _: Vec2) -> Result<Vec2> {
        Ok(self.design.torque(x))
    }
    fn joint_reference(&self, _: &Arm, _: f64) -> Option<Vec2> {
        Some(self.design.equilibrium)
    }
    fn equilibrium(&self) -> Option<Vec2> {
        Some(self.design.equilibrium)
    }
}

/// Gains of the swing-up law (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingUpGains {
    /// Energy-pumping gain `k_e` (1/(J·s)·N·m·s, i.e. N·m per J per rad/s).
    pub k_e: f64,
    /// Stiffness of the actuated joint's commanded acceleration `k_p` (1/s²).
    pub k_p: f64,
    /// Damping of the actuated joint's commanded acceleration `k_d` (1/s).
    pub k_d: f64,
    /// Cost-to-go `δxᵀ S δx` below which the LQR balances (dimensionless).
    pub threshold: f64,
}

impl Default for SwingUpGains {
    /// Drake's acrobot example: `k_e = 5`, `k_p = 50`, `k_d = 5`, threshold `1e3`.
    fn default() -> Self {
        SwingUpGains {
            k_e: 5.0,
            k_p: 50.0,
            k_d: 5.0,
            threshold: 1e3,
        }
    }
}

impl SwingUpGains {
    /// Gains for a pendubot (shoulder driven): `k_e = 10`, `k_p = 20`, `k_d = 5`, threshold
    /// `1e3`. Chosen on the Spong links with `b = 0.1` N·m·s/rad friction and a 20 N·m limit:
    /// from each of 36 perturbed hanging starts the arm was balanced within 60 s (Drake's
    /// acrobot gains managed 20 of them on the pendubot).
    pub fn pendubot() -> SwingUpGains {
        SwingUpGains {
            k_e: 10.0,
            k_p: 20.0,
            k_d: 5.0,
            threshold: 1e3,
        }
    }
    /// The default for an arm's actuation: [`SwingUpGains::pendubot`] when only the shoulder
    /// is driven, Drake's acrobot gains otherwise.
    pub fn for_arm(arm: &Arm) -> SwingUpGains {
        match arm.actuated() {
            [true, false] => Self::pendubot(),
            _ => Self::default(),
        }
    }
}

/// Energy-based swing-up of an arm with one passive joint, handing over to an LQR near the
/// top (module docs).
#[derive(Debug, Clone, Copy)]
pub struct SwingUp {
    lqr: LqrDesign,
    gains: SwingUpGains,
    /// The actuated joint's index.
    a: usize,
    /// Energy at rest at the equilibrium (J).
    e_eq: f64,
    switched_at: Option<f64>,
    /// The law chosen at the last update (`true`: the LQR); `None` before the first.
    balancing: Option<bool>,
}

impl SwingUp {
    /// A swing-up towards the equilibrium of `lqr` (designed for `arm`).
    ///
    /// Errors: [`Error::InvalidSetting`] when the arm does not have exactly one passive joint,
    /// when the design is for a different actuation, or for negative or non-finite gains
    /// (the threshold must be `> 0`).
    pub fn new(arm: &Arm, lqr: LqrDesign, gains: SwingUpGains) -> Result<SwingUp> {
        let act = arm.actuated();
        let a = match act {
            [false, true] => 1,
            [true, false] => 0,
            _ => {
                return Err(Error::InvalidSetting {
                    name: "actuated",
                    value: arm.actuated_count() as f64,
                    rule: "(the number of joints with a motor) the swing-up is for an arm with one passive joint \
                           (actuated = [false, true] or [true, false]); a fully actuated arm balances with kind = \"lqr\"",
                })
            }
        };
        if lqr.actuated != act {
            return Err(Error::InvalidSetting {
                name: "lqr",
                value: f64::NAN,
                rule: "the LQR was designed for a different actuation than this arm's",
            });
        }
        for (name, v) in [("k_e", gains.k_e), ("k_p", gains.k_p), ("k_d", gains.k_d)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidSetting {
                    name,
                    value: v,
                    rule: "gains must be finite and >= 0",
                });
            }
        }
        if !(gains.threshold.is_finite() && gains.threshold > 0.0) {
            return Err(Error::InvalidSetting {
                name: "threshold",
                value: gains.threshold,
                rule: "the hand-over cost must be finite and > 0",
            });
        }
        Ok(SwingUp {
            lqr,
            gains,
            a,
            e_eq: potential_energy(arm, lqr.equilibrium),
            switched_at: None,
            balancing: None,
        })
    }

    /// The first control update (s) at which the state was inside the LQR's basin, if any.
    pub fn switched_at(&self) -> Option<f64> {
        self.switched_at
    }
    /// Whether `x` is inside the LQR's basin: `δxᵀ S δx < threshold`, the cost-to-go of the
    /// continuous-time design. For a discrete-time design sampled every `h` seconds the cost
    /// is `h δxᵀ S_d δx`: `S_d` sums `δxᵀ Q δx` once per period where `S` integrates it over
    /// time, so `h S_d ≈ S` and one threshold means the same basin at any control rate.
    #[inline]
    pub fn in_basin(&self, x: &State) -> bool {
        self.lqr.cost(x) * self.lqr.dt.unwrap_or(1.0) < self.gains.threshold
    }
    /// Whether the LQR acts at `x`: as decided at the last update, or by [`SwingUp::in_basin`]
    /// before the first.
    #[inline]
    pub fn balancing(&self, x: &State) -> bool {
        self.balancing.unwrap_or_else(|| self.in_basin(x))
    }
    /// The LQR it hands over to.
    pub fn lqr(&self) -> &LqrDesign {
        &self.lqr
    }
    /// The gains.
    pub fn gains(&self) -> &SwingUpGains {
        &self.gains
    }
    /// The target energy `E_eq = V(q_eq)` (J).
    pub fn target_energy(&self) -> f64 {
        self.e_eq
    }

    /// The swing-up law alone (module docs), before saturation (N·m).
    ///
    /// Written out on one evaluation of the sines and cosines (this runs at every integrator
    /// stage): with `c2 = cos q2` etc., `M = [[a + 2 b c2, e + b c2], [e + b c2, d]]`,
    /// `n = C q̇ + g + F(q̇)` as in [`crate::dynamics::bias`], and `E = ½ q̇ᵀ M q̇ + g1 s1 + g2 s12`
    /// as in [`crate::dynamics::energy`].
    #[inline]
    pub fn pump(&self, arm: &Arm, x: &State) -> Vec2 {
        let (a, p) = (self.a, 1 - self.a);
        let g = &self.gains;
        let k = &arm.k;
        let fr = crate::dynamics::friction(arm, x.qd);
        let [w1, w2] = x.qd;
        let (s1, c1) = sin_cos(x.q[0]);
        let (s2, c2) = sin_cos(x.q[1]);
        let (s12, c12) = (s1 * c2 + c1 * s2, c1 * c2 - s1 * s2);
        // M(q).
        let bc = k.b * c2;
        let m = [[k.a + 2.0 * bc, k.e + bc], [k.e + bc, k.d]];
        // Bias n = C q̇ + g + F(q̇).
        let h = k.b * s2;
        let gt2 = k.g2 * c12;
        let n = [
            -h * (2.0 * w1 * w2 + w2 * w2) + k.g1 * c1 + gt2 + fr[0],
            h * w1 * w1 + gt2 + fr[1],
        ];
        // Energy T + V, with V = 0 at the base's height.
        let kinetic = 0.5 * (m[0][0] * w1 * w1 + 2.0 * m[0][1] * w1 * w2 + m[1][1] * w2 * w2);
        let e = kinetic + k.g1 * s1 + k.g2 * s12 - self.e_eq;
        let u_e = -g.k_e * e * x.qd[a];
        let y = -g.k_p * (x.q[a] - self.lqr.equilibrium[a]) - g.k_d * x.qd[a];
        // With M⁻¹_aa = M_pp / det and M⁻¹_ap = −M_ap / det: 1 / M⁻¹_aa = det / M_pp, the Schur
        // complement M_aa − M_ap² / M_pp, and M⁻¹_ap / M⁻¹_aa = −M_ap / M_pp.
        let ratio = m[a][p] / m[p][p];
        let schur = m[a][a] - m[a][p] * ratio;
        let u_p = y * schur - ratio * n[p] + n[a];
        let mut tau = [0.0, 0.0];
        tau[a] = u_e + u_p;
        tau
    }
}

impl Controller for SwingUp {
    #[inline]
    fn torque(&self, arm: &Arm, _: f64, x: &State, _: Vec2) -> Result<Vec2> {
        Ok(if self.balancing(x) {
            self.lqr.torque(x)
        } else {
            self.pump(arm, x)
        })
    }
    fn switched_at(&self) -> Option<f64> {
        self.switched_at
    }
    fn equilibrium(&self) -> Option<Vec2> {
        Some(self.lqr.equilibrium)
    }
    fn update(&mut self, _: &Arm, t: f64, x: &State, _: Vec2, _: f64) -> Result<()> {
        let inside = self.in_basin(x);
        self.balancing = Some(inside);
        if self.switched_at.is_none() && inside {
            self.switched_at = Some(t);
        }
        Ok(())
    }
}
