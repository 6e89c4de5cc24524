//! Arm parameters: two links (inertia about the centre of mass or about the joint), gravity,
//! viscous and Coulomb joint friction, motor rotors behind gearboxes, torque limits and which
//! joints have motors (an acrobot or a pendubot has one passive joint).
//!
//! Validity is what the dynamics need, no more: masses and lengths `> 0`, `g ≥ 0`, and a mass
//! matrix `M(q)` positive definite at every `q` (a closed-form condition, see
//! [`Error::NotPositiveDefinite`]). An identified arm may have a centre of mass past the tip or
//! an implied negative inertia about a centre of mass ([`Link::is_physically_consistent`]).
//!
//! The arm is constant data. It is validated once, when built, and caches the handful of
//! parameter combinations the dynamics use, so that the hot paths only multiply.

use crate::error::{Error, Result};
use crate::linalg::Vec2;

mod coulomb_time;
mod presets;

pub use coulomb_time::{check_well_posed, coulomb_time_slopes};

/// How a link's moment of inertia (about the axis normal to the plane) is given.
///
/// The two are related by the parallel-axis theorem, `J = I_c + m lc²`. A model identified
/// from measured torques determines `J` directly (it enters the dynamics linearly); such a `J`
/// may be smaller than `m lc²`, an implied `I_c < 0`: the arm is then dynamically valid (its
/// mass matrix is positive definite) without being a physical rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Inertia {
    /// `I_c`, about the link's centre of mass (kg·m²), `≥ 0`.
    AboutCom(f64),
    /// `J = I_c + m lc²`, about the link's own joint (kg·m²), `≥ 0`: the `I` of DFKI's
    /// `double_pendulum` models and of Drake's acrobot equations.
    AboutJoint(f64),
}

impl Inertia {
    /// The number as given (kg·m²), whichever point it is about.
    pub fn value(&self) -> f64 {
        match *self {
            Inertia::AboutCom(v) | Inertia::AboutJoint(v) => v,
        }
    }
    /// The key it is written under in an arm file: `"inertia"` or `"joint_inertia"`.
    pub fn key(&self) -> &'static str {
        match self {
            Inertia::AboutCom(_) => "inertia",
            Inertia::AboutJoint(_) => "joint_inertia",
        }
    }
}

/// Parameters of one link, as a user writes them. Validated when an [`Arm`] is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// Mass `m` (kg), `> 0`.
    pub mass: f64,
    /// Length `l` from this link's joint to the next joint or the tip (m), `> 0`.
    pub length: f64,
    /// Distance `lc` of the centre of mass from this link's own joint, along the link (m),
    /// `≥ 0`; it may exceed `l` (a mass past the tip, as identified models have).
    pub com: f64,
    /// Moment of inertia about the centre of mass or about the joint (kg·m²), `≥ 0`.
    pub inertia: Inertia,
}

impl Link {
    /// A uniform rod: `lc = l/2`, `I_c = m l² / 12`.
    pub fn uniform_rod(mass: f64, length: f64) -> Link {
        Link::about_com(mass, length, length / 2.0, mass * length * length / 12.0)
    }

    /// A link with its inertia `I_c` about the centre of mass (kg, m, m, kg·m²).
    pub fn about_com(mass: f64, length: f64, com: f64, inertia: f64) -> Link {
        Link {
            mass,
            length,
            com,
            inertia: Inertia::AboutCom(inertia),
        }
    }

    /// A link with its inertia `J` about its own joint (kg, m, m, kg·m²).
    pub fn about_joint(mass: f64, length: f64, com: f64, joint_inertia: f64) -> Link {
        Link {
            mass,
            length,
            com,
            inertia: Inertia::AboutJoint(joint_inertia),
        }
    }

    /// Inertia about the link's own joint, `J = I_c + m lc²` (kg·m²) (parallel-axis theorem).
    pub fn inertia_about_joint(&self) -> f64 {
        match self.inertia {
            Inertia::AboutCom(i) => i + self.mass * self.com * self.com,
            Inertia::AboutJoint(j) => j,
        }
    }

    /// Inertia about the centre of mass, `I_c = J − m lc²` (kg·m²). Negative for an
    /// identified `J < m lc²`: see [`Link::is_physically_consistent`].
    pub fn inertia_about_com(&self) -> f64 {
        match self.inertia {
            Inertia::AboutCom(i) => i,
            Inertia::AboutJoint(j) => j - self.mass * self.com * self.com,
        }
    }

    /// Whether a rigid body has these parameters: `I_c ≥ 0`. An arm of links that are not
    /// is still simulated (validity asks only that `M(q)` be positive definite).
    pub fn is_physically_consistent(&self) -> bool {
        self.inertia_about_com() >= 0.0
    }

    fn validate(&self, name: &'static str) -> Result<()> {
        let field = |f: &str| format!("{name}.{f}");
        let bad = |f: &str, value: f64, rule: &'static str| Error::InvalidParameter {
            field: field(f),
            value,
            rule,
        };
        let key = self.inertia.key();
        for (f, v) in [
            ("mass", self.mass),
            ("length", self.length),
            ("com", self.com),
            (key, self.inertia.value()),
        ] {
            if !v.is_finite() {
                return Err(bad(f, v, "must be a finite number"));
            }
        }
        if self.mass <= 0.0 {
            return Err(bad("mass", self.mass, "must be > 0 (kg)"));
        }
        if self.length <= 0.0 {
            return Err(bad("length", self.length, "must be > 0 (m)"));
        }
        if self.com < 0.0 {
            return Err(bad(
                "com",
                self.com,
                "must be >= 0 (m from the link's joint; it may exceed the length)",
            ));
        }
        if self.inertia.value() < 0.0 {
            return Err(bad(key, self.inertia.value(), "must be >= 0 (kg m^2)"));
        }
        Ok(())
    }
}

/// A validated planar 2R arm.
///
/// Conventions: x right, y up, gravity along −y; `q1` is link 1's angle from +x, `q2` is
/// link 2's angle relative to link 1 (counter-clockwise positive).
///
/// ```
/// use elbow::{Arm, Link};
/// let arm = Arm::new(Link::uniform_rod(1.0, 1.0), Link::uniform_rod(0.8, 0.7), 9.81)?;
/// assert_eq!(arm.reach(), 1.7);
/// # Ok::<(), elbow::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    link1: Link,
    link2: Link,
    gravity: f64,
    friction: Vec2,
    torque_limit: Option<Vec2>,
    actuated: [bool; 2],
    coulomb: Vec2,
    coulomb_speed: f64,
    coulomb_time: f64,
    rotor_inertia: Vec2,
    gear_ratio: Vec2,
    pub(crate) k: Coefficients,
}

/// Parameter combinations of the closed-form dynamics, computed once per arm.
///
/// With `c2 = cos q2` and the joint inertias `J1 = I1 + m1 lc1²`, `J2 = I2 + m2 lc2²`:
/// `M11 = a + 2 b c2`, `M12 = e + b c2`, `M22 = d`, `det M = p1 d − (b c2 + r)²`;
/// the gravity vector is `[g1 cos q1 + g2 cos(q1+q2), g2 cos(q1+q2)]`. The rotors
/// (`Ir`, gear ratios `n`) add `n1² Ir1 + Ir2` to `a`, `n2 Ir2` to `e` and `n2² Ir2` to `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Coefficients {
    /// `J1 + J2 + m2 l1² + n1² Ir1 + Ir2` (kg·m²).
    pub a: f64,
    /// `m2 l1 lc2` (kg·m²).
    pub b: f64,
    /// `M22 = J2 + n2² Ir2` (kg·m²).
    pub d: f64,
    /// The constant part of `M12`, `J2 + n2 Ir2` (kg·m²); equal to `d` without rotors.
    pub e: f64,
    /// `e − d = n2 (1 − n2) Ir2` (kg·m²), computed as written (exactly 0 without rotors).
    pub r: f64,
    /// `a − 2e + d = J1 + m2 l1² + n1² Ir1 + (1 − n2)² Ir2` (kg·m²): link 1 plus link 2's
    /// mass at the elbow, about the base (the absolute-angle `M11`).
    pub p1: f64,
    /// `g (m1 lc1 + m2 l1)` (N·m).
    pub g1: f64,
    /// `g m2 lc2` (N·m).
    pub g2: f64,
    /// `(2/π) c_i`, the Coulomb torque's scale (N·m); `[0, 0]` without Coulomb friction.
    pub coulomb: Vec2,
    /// Whether the friction is viscous only (no Coulomb term, no Coulomb time): the
    /// dynamics kernels test this one flag to take their straight-line path (one
    /// predictable branch per call, no out-of-line friction code in the inlined stages).
    pub viscous_only: bool,
}

impl Coefficients {
    const ZERO: Coefficients = Coefficients {
        a: 0.0,
        b: 0.0,
        d: 0.0,
        e: 0.0,
        r: 0.0,
        p1: 0.0,
        g1: 0.0,
        g2: 0.0,
        coulomb: [0.0, 0.0],
        viscous_only: true,
    };

    fn new(arm: &Arm) -> Coefficients {
        let (l1, l2, g) = (&arm.link1, &arm.link2, arm.gravity);
        let (m1, lc1, m2, lc2) = (l1.mass, l1.com, l2.mass, l2.com);
        let ll = l1.length * l1.length;
        let (a, d, p1) = match (l1.inertia, l2.inertia) {
            // Summed as before joint inertias existed, so that such arms keep every digit.
            (Inertia::AboutCom(i1), Inertia::AboutCom(i2)) => (
                i1 + i2 + m1 * lc1 * lc1 + m2 * (ll + lc2 * lc2),
                i2 + m2 * lc2 * lc2,
                i1 + m1 * lc1 * lc1 + m2 * ll,
            ),
            _ => {
                let (j1, j2) = (l1.inertia_about_joint(), l2.inertia_about_joint());
                (j1 + j2 + m2 * ll, j2, j1 + m2 * ll)
            }
        };
        let ([ir1, ir2], [n1, n2]) = (arm.rotor_inertia, arm.gear_ratio);
        Coefficients {
            a: a + (n1 * n1 * ir1 + ir2),
            b: m2 * l1.length * lc2,
            d: d + n2 * n2 * ir2,
            e: d + n2 * ir2,
            r: n2 * (1.0 - n2) * ir2,
            p1: p1 + (n1 * n1 * ir1 + (1.0 - n2) * (1.0 - n2) * ir2),
            g1: g * (m1 * lc1 + m2 * l1.length),
            g2: g * m2 * lc2,
            coulomb: arm.coulomb.map(|c| c * std::f64::consts::FRAC_2_PI),
            viscous_only: arm.coulomb == [0.0, 0.0] && arm.coulomb_time == 0.0,
        }
    }

    /// `M(q)` is positive definite for every `q` iff `M22 = d > 0` and
    /// `det M = p1 d − (b c2 + r)² > 0` for every `c2 ∈ [−1, 1]`; the determinant is smallest
    /// where `|b c2 + r|` is largest, at `c2 = ±1` with the sign of `r` (`b ≥ 0`):
    /// `p1 d − (b + |r|)² > 0`.
    fn check_positive_definite(&self, link2: &Link) -> Result<()> {
        if self.d.is_nan() || self.d <= 0.0 {
            return Err(Error::InvalidParameter {
                field: format!("link2.{}", link2.inertia.key()),
                value: link2.inertia.value(),
                rule: "must make M22 = J2 + n2^2 Ir2 (link 2's inertia about the elbow, plus its rotor's) > 0; \
                       give com > 0 or an inertia > 0",
            });
        }
        let worst = self.b + self.r.abs();
        let det = self.p1 * self.d - worst * worst;
        // An overflowing product (masses of 1e200) says nothing about definiteness: such an
        // arm is judged by its callers' range checks, as before this check existed.
        if det > 0.0 || !det.is_finite() {
            return Ok(());
        }
        Err(Error::NotPositiveDefinite {
            q2: if self.r < 0.0 {
                std::f64::consts::PI
            } else {
                0.0
            },
            det,
            needed: worst * worst,
            have: self.p1 * self.d,
        })
    }
}

impl Arm {
    /// The default Coulomb speed scale `v` (rad/s) of [`Arm::with_coulomb`]: DFKI's
    /// `atan(100 q̇)`.
    pub const DEFAULT_COULOMB_SPEED: f64 = 0.01;

    /// Build and validate an arm from two links and gravity `g` (m/s², `≥ 0`, acting along −y).
    /// No friction, no rotors, no torque limits, both joints actuated.
    ///
    /// Errors: [`Error::InvalidParameter`] for a rule of one link (mass and length `> 0`,
    /// `com ≥ 0`, inertia `≥ 0`, all finite) or of gravity; [`Error::NotPositiveDefinite`]
    /// when the links together have a mass matrix that is singular or indefinite at some `q2`.
    pub fn new(link1: Link, link2: Link, gravity: f64) -> Result<Arm> {
        link1.validate("link1")?;
        link2.validate("link2")?;
        if !gravity.is_finite() || gravity < 0.0 {
            return Err(Error::InvalidParameter {
                field: "gravity".into(),
                value: gravity,
                rule: "must be a finite number >= 0 (m/s^2, acting along -y)",
            });
        }
        let mut arm = Arm {
            link1,
            link2,
            gravity,
            friction: [0.0, 0.0],
            torque_limit: None,
            actuated: [true, true],
            coulomb: [0.0, 0.0],
            coulomb_speed: Self::DEFAULT_COULOMB_SPEED,
            coulomb_time: 0.0,
            rotor_inertia: [0.0, 0.0],
            gear_ratio: [1.0, 1.0],
            k: Coefficients::ZERO,
        };
        arm.k = Coefficients::new(&arm);
        arm.k.check_positive_definite(&arm.link2)?;
        Ok(arm)
    }

    /// Viscous joint friction coefficients `b` (N·m·s/rad, each `≥ 0`): `τ_friction = b ⊙ q̇`.
    pub fn with_friction(mut self, friction: Vec2) -> Result<Arm> {
        for (i, v) in friction.iter().enumerate() {
            if !v.is_finite() || *v < 0.0 {
                return Err(Error::InvalidParameter {
                    field: format!("friction[{i}]"),
                    value: *v,
                    rule: "must be a finite number >= 0 (N m s/rad)",
                });
            }
        }
        self.friction = friction;
        Ok(self)
    }

    /// Coulomb joint friction, smoothed: joint `i` feels
    /// `τ_coulomb,i = c_i (2/π) atan(q̇_i / v)` (N·m), which tends to `c_i sign(q̇_i)` for
    /// `|q̇_i| ≫ v`. `coulomb = [c1, c2]` (N·m, each `≥ 0`), `speed = v` (rad/s, `> 0`; the
    /// default is [`Arm::DEFAULT_COULOMB_SPEED`]). DFKI's `cf atan(100 q̇)` is
    /// `c = cf π/2`, `v = 0.01`.
    ///
    /// The term is stiff near `q̇ = 0` (slope `(2/π) c / v`): see [`crate::integrate`] for the
    /// steps that stay stable.
    ///
    /// ```
    /// let arm = elbow::Arm::default().with_coulomb([0.1, 0.05], 0.01)?;
    /// let f = elbow::dynamics::friction(&arm, [1.0, -1.0]);
    /// assert!((f[0] - 0.1 * (2.0 / std::f64::consts::PI) * 100f64.atan()).abs() < 1e-15);
    /// # Ok::<(), elbow::Error>(())
    /// ```
    pub fn with_coulomb(mut self, coulomb: Vec2, speed: f64) -> Result<Arm> {
        for (i, v) in coulomb.iter().enumerate() {
            if !v.is_finite() || *v < 0.0 {
                return Err(Error::InvalidParameter {
                    field: format!("coulomb[{i}]"),
                    value: *v,
                    rule: "must be a finite number >= 0 (N m)",
                });
            }
        }
        if !speed.is_finite() || speed <= 0.0 {
            return Err(Error::InvalidParameter {
                field: "coulomb_speed".into(),
                value: speed,
                rule: "must be a finite number > 0 (rad/s; the rate at which the Coulomb torque reaches half its size)",
            });
        }
        self.coulomb = coulomb;
        self.coulomb_speed = speed;
        self.k = Coefficients::new(&self);
        self.check_coulomb_time()?;
        Ok(self)
    }

    /// Motor rotors behind gearboxes. Rotor `i` (inertia `Ir_i` about its axis, kg·m², `≥ 0`)
    /// sits on the link before joint `i` (rotor 1 on the base, rotor 2 on link 1) and turns at
    /// `n_i` (signed, dimensionless) times joint `i`'s rate relative to that link, so its
    /// kinetic energy is `½ Ir1 (n1 q̇1)²` and `½ Ir2 (q̇1 + n2 q̇2)²`. Hence
    /// `M11 += n1² Ir1 + Ir2`, `M12 += n2 Ir2`, `M22 += n2² Ir2` (derivation:
    /// `docs/derivation.md`). DFKI's hardware is `Ir = [Ir, Ir]`, `n = [6, −6]`.
    ///
    /// Errors: [`Error::InvalidParameter`] for a negative or non-finite value. (Rotors only
    /// add kinetic energy, so they keep `M` positive definite.)
    pub fn with_rotors(mut self, rotor_inertia: Vec2, gear_ratio: Vec2) -> Result<Arm> {
        for (i, v) in rotor_inertia.iter().enumerate() {
            if !v.is_finite() || *v < 0.0 {
                return Err(Error::InvalidParameter {
                    field: format!("rotor_inertia[{i}]"),
                    value: *v,
                    rule:
                        "must be a finite number >= 0 (kg m^2, the rotor's inertia about its axis)",
                });
            }
        }
        for (i, v) in gear_ratio.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::InvalidParameter {
                    field: format!("gear_ratio[{i}]"),
                    value: *v,
                    rule: "must be a finite number (rotor turns per joint turn, signed)",
                });
            }
        }
        self.rotor_inertia = rotor_inertia;
        self.gear_ratio = gear_ratio;
        self.k = Coefficients::new(&self);
        self.k.check_positive_definite(&self.link2)?;
        self.check_coulomb_time()?;
        Ok(self)
    }

    /// Symmetric joint torque limits `|τ_i| ≤ limit_i` (N·m, each `> 0`), or `None` for none.
    /// A limit of 0 is rejected: a joint without a motor is made with [`Arm::with_actuated`].
    pub fn with_torque_limits(mut self, limit: Option<Vec2>) -> Result<Arm> {
        if let Some(limit) = limit {
            for (i, v) in limit.iter().enumerate() {
                if v.is_nan() || *v <= 0.0 {
                    return Err(Error::InvalidParameter {
                        field: format!("torque_limit[{i}]"),
                        value: *v,
                        rule: "must be > 0 (N m); omit it for no limit; for a joint without a motor use actuated (e.g. [false, true])",
                    });
                }
            }
        }
        self.torque_limit = limit;
        Ok(self)
    }

    /// Which joints have a motor: `[true, true]` (the default) for a fully actuated arm,
    /// `[false, true]` for an acrobot (only the elbow is driven), `[true, false]` for a
    /// pendubot. A passive joint gets `τ_i = 0` whatever a controller asks
    /// ([`Arm::saturate`]); it still has its friction.
    ///
    /// Errors: [`Error::InvalidParameter`] for `[false, false]` (an arm without motors is
    /// simulated with no controller instead).
    ///
    /// ```
    /// let acrobot = elbow::Arm::spong_acrobot().with_actuated([false, true])?;
    /// assert_eq!(acrobot.saturate([3.0, -2.0]), [0.0, -2.0]);
    /// # Ok::<(), elbow::Error>(())
    /// ```
    pub fn with_actuated(mut self, actuated: [bool; 2]) -> Result<Arm> {
        if actuated == [false, false] {
            return Err(Error::InvalidParameter {
                field: "actuated".into(),
                value: 0.0,
                rule: "(the number of joints with a motor) at least one joint needs a motor; for an arm left to swing freely keep \
                       actuated = [true, true] and use no controller (kind = \"none\")",
            });
        }
        self.actuated = actuated;
        Ok(self)
    }

    /// Link 1 (base to elbow).
    #[inline]
    pub fn link1(&self) -> &Link {
        &self.link1
    }
    /// Link 2 (elbow to tip).
    #[inline]
    pub fn link2(&self) -> &Link {
        &self.link2
    }
    /// Gravitational acceleration `g` (m/s²), acting along −y.
    #[inline]
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
    /// Viscous joint friction coefficients `b` (N·m·s/rad).
    #[inline]
    pub fn friction(&self) -> Vec2 {
        self.friction
    }
    /// Coulomb friction sizes `c` (N·m) of [`Arm::with_coulomb`].
    #[inline]
    pub fn coulomb(&self) -> Vec2 {
        self.coulomb
    }
    /// Coulomb speed scale `v` (rad/s) of [`Arm::with_coulomb`].
    #[inline]
    pub fn coulomb_speed(&self) -> f64 {
        self.coulomb_speed
    }
    /// Whether either joint has Coulomb friction (`c ≠ 0`).
    #[inline]
    pub fn has_coulomb(&self) -> bool {
        self.coulomb != [0.0, 0.0]
    }
    /// Rotor inertias `Ir` (kg·m²) of [`Arm::with_rotors`].
    #[inline]
    pub fn rotor_inertia(&self) -> Vec2 {
        self.rotor_inertia
    }
    /// Gear ratios `n` (signed) of [`Arm::with_rotors`], `[1, 1]` by default.
    #[inline]
    pub fn gear_ratio(&self) -> Vec2 {
        self.gear_ratio
    }
    /// Joint torque limits (N·m), if any.
    #[inline]
    pub fn torque_limit(&self) -> Option<Vec2> {
        self.torque_limit
    }
    /// Which joints have a motor (`[true, true]` unless [`Arm::with_actuated`] said otherwise).
    #[inline]
    pub fn actuated(&self) -> [bool; 2] {
        self.actuated
    }
    /// The number of actuated joints, 1 or 2.
    #[inline]
    pub fn actuated_count(&self) -> usize {
        self.actuated.iter().filter(|a| **a).count()
    }
    /// Lengths `[l1, l2]` (m).
    #[inline]
    pub fn lengths(&self) -> Vec2 {
        [self.link1.length, self.link2.length]
    }
    /// Outer radius of the workspace, `l1 + l2` (m).
    #[inline]
    pub fn reach(&self) -> f64 {
        self.link1.length + self.link2.length
    }
    /// Inner radius of the workspace, `|l1 − l2|` (m).
    #[inline]
    pub fn inner_reach(&self) -> f64 {
        (self.link1.length - self.link2.length).abs()
    }

    /// `τ` with a passive joint's entry set to 0 (N·m): what the joints without a motor get,
    /// whatever is asked of them. [`Arm::saturate`] does this, then applies the limits.
    #[inline]
    pub fn without_passive(&self, tau: Vec2) -> Vec2 {
        [
            if self.actuated[0] { tau[0] } else { 0.0 },
            if self.actuated[1] { tau[1] } else { 0.0 },
        ]
    }

    /// The torque the motors can deliver: `τ_i ← 0` at a passive joint, then
    /// `τ_i ← clamp(τ_i, −limit_i, limit_i)` where there are limits. The simulator applies it
    /// to every controller torque.
    #[inline]
    pub fn saturate(&self, tau: Vec2) -> Vec2 {
        let tau = self.without_passive(tau);
        match self.torque_limit {
            None => tau,
            Some(l) => [tau[0].clamp(-l[0], l[0]), tau[1].clamp(-l[1], l[1])],
        }
    }

    /// The standard Denavit–Hartenberg table, one row per joint: `(a, α, d, θ)` with
    /// `a` (m), `α` (rad), `d` (m) and `θ` the joint variable. For a planar 2R arm:
    /// `(l1, 0, 0, q1)` and `(l2, 0, 0, q2)`.
    pub fn dh_table(&self) -> [DhRow; 2] {
        [
            DhRow {
                a: self.link1.length,
                alpha: 0.0,
                d: 0.0,
                theta: "q1",
            },
            DhRow {
                a: self.link2.length,
                alpha: 0.0,
                d: 0.0,
                theta: "q2",
            },
        ]
    }
}

impl Default for Arm {
    fn default() -> Self {
        Arm::uniform_default()
    }
}

/// One row of a standard Denavit–Hartenberg table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Link length `a` (m): distance between joint axes along the common normal.
    pub a: f64,
    /// Link twist `α` (rad).
    pub alpha: f64,
    /// Link offset `d` (m).
    pub d: f64,
    /// Name of the joint variable `θ` (rad).
    pub theta: &'static str,
}
