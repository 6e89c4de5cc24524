//! Arm parameters: two links, gravity, joint friction, torque limits and which joints have
//! motors (an acrobot or a pendubot has one passive joint).
//!
//! The arm is constant data. It is validated once, when built, and caches the handful of
//! parameter combinations the dynamics use, so that the hot paths only multiply.

use crate::error::{Error, Result};
use crate::linalg::Vec2;

/// Parameters of one link, as a user writes them. Validated when an [`Arm`] is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// Mass `m` (kg), `> 0`.
    pub mass: f64,
    /// Length `l` from this link's joint to the next joint or the tip (m), `> 0`.
    pub length: f64,
    /// Distance `lc` of the centre of mass from this link's own joint, along the link (m),
    /// `0 ≤ lc ≤ l`.
    pub com: f64,
    /// Moment of inertia `I` about the centre of mass, about the axis normal to the plane
    /// (kg·m²), `≥ 0`.
    pub inertia: f64,
}

impl Link {
    /// A uniform rod: `lc = l/2`, `I = m l² / 12`.
    pub fn uniform_rod(mass: f64, length: f64) -> Link {
        Link {
            mass,
            length,
            com: length / 2.0,
            inertia: mass * length * length / 12.0,
        }
    }

    /// Inertia about the link's own joint, `I + m lc²` (kg·m²) (parallel-axis theorem).
    pub fn inertia_about_joint(&self) -> f64 {
        self.inertia + self.mass * self.com * self.com
    }

    fn validate(&self, name: &'static str) -> Result<()> {
        let field = |f: &str| format!("{name}.{f}");
        let bad = |f: &str, value: f64, rule: &'static str| Error::InvalidParameter {
            field: field(f),
            value,
            rule,
        };
        for (f, v) in [
            ("mass", self.mass),
            ("length", self.length),
            ("com", self.com),
            ("inertia", self.inertia),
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
        if self.com < 0.0 || self.com > self.length {
            return Err(bad("com", self.com, "must satisfy 0 <= com <= length (m)"));
        }
        if self.inertia < 0.0 {
            return Err(bad("inertia", self.inertia, "must be >= 0 (kg m^2)"));
        }
        // With I = 0 and lc = 0 the link has no inertia about its joint and the mass matrix
        // becomes singular at q2 = 0: the arm would have no defined motion.
        if self.inertia_about_joint() <= 0.0 {
            return Err(bad(
                "inertia",
                self.inertia,
                "inertia + mass*com^2 (inertia about the joint) must be > 0; give com > 0 or inertia > 0",
            ));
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
    pub(crate) k: Coefficients,
}

/// Parameter combinations of the closed-form dynamics, computed once per arm.
///
/// With `c2 = cos q2`: `M11 = a + 2 b c2`, `M12 = d + b c2`, `M22 = d`;
/// the gravity vector is `[g1 cos q1 + g2 cos(q1+q2), g2 cos(q1+q2)]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Coefficients {
    /// `I1 + I2 + m1 lc1² + m2 (l1² + lc2²)` (kg·m²).
    pub a: f64,
    /// `m2 l1 lc2` (kg·m²).
    pub b: f64,
    /// `I2 + m2 lc2²` (kg·m²).
    pub d: f64,
    /// `I1 + m1 lc1² + m2 l1²` (kg·m²): link 1 plus link 2's mass at the elbow, about the base.
    pub p1: f64,
    /// `g (m1 lc1 + m2 l1)` (N·m).
    pub g1: f64,
    /// `g m2 lc2` (N·m).
    pub g2: f64,
}

impl Arm {
    /// Build and validate an arm from two links and gravity `g` (m/s², `≥ 0`, acting along −y).
    /// No friction, no torque limits, both joints actuated.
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
        let (m1, l1, lc1, i1) = (link1.mass, link1.length, link1.com, link1.inertia);
        let (m2, l2c, i2) = (link2.mass, link2.com, link2.inertia);
        let k = Coefficients {
            a: i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + l2c * l2c),
            b: m2 * l1 * l2c,
            d: i2 + m2 * l2c * l2c,
            p1: i1 + m1 * lc1 * lc1 + m2 * l1 * l1,
            g1: gravity * (m1 * lc1 + m2 * l1),
            g2: gravity * m2 * l2c,
        };
        Ok(Arm {
            link1,
            link2,
            gravity,
            friction: [0.0, 0.0],
            torque_limit: None,
            actuated: [true, true],
            k,
        })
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

    /// The built-in default: two uniform rods, 1 kg and 1 m each, `g = 9.81` m/s².
    pub fn uniform_default() -> Arm {
        Self::preset(
            Link::uniform_rod(1.0, 1.0),
            Link::uniform_rod(1.0, 1.0),
            9.81,
        )
    }

    /// The Spong acrobot as in Drake's `AcrobotParams`: `m = 1, 1` kg; `l = 1, 2` m;
    /// `lc = 0.5, 1` m; `I = 0.083, 0.33` kg·m² about the centres of mass; `g = 9.81` m/s².
    pub fn spong_acrobot() -> Arm {
        Self::preset(
            Link {
                mass: 1.0,
                length: 1.0,
                com: 0.5,
                inertia: 0.083,
            },
            Link {
                mass: 1.0,
                length: 2.0,
                com: 1.0,
                inertia: 0.33,
            },
            9.81,
        )
    }

    /// The links of Gymnasium's `Acrobot-v1`: `m = 1`, `l = 1`, `lc = 0.5`, `I = 1` kg·m²
    /// for both links, `g = 9.8` m/s².
    ///
    /// Gymnasium measures `θ1` from the downward vertical; here `q1` is from +x, so its
    /// hanging rest pose `θ = (0, 0)` is `q = (−π/2, 0)`.
    pub fn gymnasium_acrobot() -> Arm {
        let link = Link {
            mass: 1.0,
            length: 1.0,
            com: 0.5,
            inertia: 1.0,
        };
        Self::preset(link, link, 9.8)
    }

    /// Look a preset up by name: `"default"`, `"spong"` (also `"drake"`), `"gymnasium"`.
    pub fn preset_named(name: &str) -> Option<Arm> {
        match name {
            "default" => Some(Self::uniform_default()),
            "spong" | "drake" => Some(Self::spong_acrobot()),
            "gymnasium" | "acrobot-v1" => Some(Self::gymnasium_acrobot()),
            _ => None,
        }
    }

    /// The names [`Arm::preset_named`] accepts.
    pub const PRESET_NAMES: [&'static str; 3] = ["default", "spong", "gymnasium"];

    // Presets are constants known to be valid; a failure here is a bug in this file.
    fn preset(l1: Link, l2: Link, g: f64) -> Arm {
        match Arm::new(l1, l2, g) {
            Ok(arm) => arm,
            Err(e) => unreachable!("built-in preset is invalid: {e}"),
        }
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
