//! A rigid wall to push on: a half-plane with penalty contact.
//!
//! The wall is the half-plane behind the line through `point` with unit normal `n`
//! (pointing out of the wall, towards the arm). With the tip at `p`, penetration
//! `δ = −(p − point)·n` and tip velocity `ṗ`:
//!
//! ```text
//! normal   f_n = max(0, k δ − c (ṗ·n))             only when δ > 0; never pulls
//! tangent  f_t = −μ f_n tanh(v_t / v_s),  v_t = ṗ·t  (Coulomb, smoothed over v_s)
//! force on the tip  N = f_n n + f_t t;   force the tip exerts on the wall  F = −N
//! ```
//! The joints feel `Jᵀ N`. `elbow` records `F`, the quantity statics uses (`τ = Jᵀ F + g`).
//!
//! Every obstacle implements [`Environment`]; the simulator sums the forces of all of them,
//! so a floor or a second wall is one more value in [`crate::sim::SimSetup::environments`],
//! with no change to the loop.

use crate::error::{Error, Result};
use crate::linalg::{dot, Vec2};

/// Tangential speed (m/s) over which Coulomb friction is smoothed; below it the friction
/// force grows linearly with slip, which keeps the contact ODE non-stiff.
pub const FRICTION_SMOOTHING_SPEED: f64 = 1e-3;

/// Something the tip can touch: given the tip's position and velocity, the force the tip
/// exerts on it (N), zero when not touching. Implementations must be pure functions of their
/// inputs (the simulator calls them at every integrator stage) and cheap.
///
/// A force law that switches on at a surface (a jump in the force) costs a fixed-step
/// integrator an error of the order of the jump over one step. Obstacles that say where
/// they switch ([`Environment::gap`]) let the simulator locate the touch-down and lift-off
/// inside a step and split the step there, as event-locating integrators do; between the
/// two it evaluates the law continued across the surface ([`Environment::engaged_force`]),
/// so that rounding at the located instant cannot switch it back.
pub trait Environment: Send + std::fmt::Debug {
    /// The force `F` (N) the tip exerts on this obstacle at tip position `tip` (m) and
    /// velocity `tip_velocity` (m/s); the obstacle pushes back on the tip with `−F`.
    fn contact_force(&self, tip: Vec2, tip_velocity: Vec2) -> Vec2;

    /// The signed gap (m) between the tip and the surface where the force switches on:
    /// `> 0` apart, `≤ 0` in contact. `None` (the default) if the obstacle has no such
    /// surface (then no events are located for it).
    fn gap(&self, _tip: Vec2) -> Option<f64> {
        None
    }

    /// The force while in contact, between a located touch-down and lift-off: the contact
    /// law continued to gaps of either sign (still never pulling). Defaults to
    /// [`Environment::contact_force`].
    fn engaged_force(&self, tip: Vec2, tip_velocity: Vec2) -> Vec2 {
        self.contact_force(tip, tip_velocity)
    }
}

impl Environment for Wall {
    #[inline]
    fn contact_force(&self, tip: Vec2, tip_velocity: Vec2) -> Vec2 {
        Wall::contact_force(self, tip, tip_velocity)
    }
    #[inline]
    fn gap(&self, tip: Vec2) -> Option<f64> {
        Some(self.distance(tip))
    }
    #[inline]
    fn engaged_force(&self, tip: Vec2, tip_velocity: Vec2) -> Vec2 {
        self.force_at_depth(-self.distance(tip), tip_velocity)
    }
}

/// A rigid wall with penalty contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    point: Vec2,
    normal: Vec2,
    stiffness: f64,
    damping: f64,
    friction: f64,
}

impl Wall {
    /// A wall through `point` (m) with `normal` pointing out of the wall towards the arm
    /// (normalised here; must be non-zero), penalty `stiffness` (N/m, > 0), `damping`
    /// (N·s/m, ≥ 0) and Coulomb friction coefficient `friction` (≥ 0, 0 for frictionless).
    pub fn new(
        point: Vec2,
        normal: Vec2,
        stiffness: f64,
        damping: f64,
        friction: f64,
    ) -> Result<Wall> {
        let bad = |name, value, rule| Err(Error::InvalidSetting { name, value, rule });
        if !(point[0].is_finite() && point[1].is_finite()) {
            return bad("wall.point", point[0] + point[1], "must be finite (m)");
        }
        let len = normal[0].hypot(normal[1]);
        if !(len.is_finite() && len > 0.0) {
            return bad("wall.normal", len, "must be a finite, non-zero vector");
        }
        if !(stiffness.is_finite() && stiffness > 0.0) {
            return bad("wall.stiffness", stiffness, "must be finite and > 0 (N/m)");
        }
        if !(damping.is_finite() && damping >= 0.0) {
            return bad("wall.damping", damping, "must be finite and >= 0 (N s/m)");
        }
        if !(friction.is_finite() && friction >= 0.0) {
            return bad("wall.friction", friction, "must be finite and >= 0");
        }
        Ok(Wall {
            point,
            normal: [normal[0] / len, normal[1] / len],
            stiffness,
            damping,
            friction,
        })
    }

    /// A point on the wall's surface (m).
    pub fn point(&self) -> Vec2 {
        self.point
    }
    /// Unit normal, out of the wall towards the arm.
    pub fn normal(&self) -> Vec2 {
        self.normal
    }

    /// Signed distance of `p` from the surface (m): positive on the arm's side.
    #[inline]
    pub fn distance(&self, p: Vec2) -> f64 {
        dot([p[0] - self.point[0], p[1] - self.point[1]], self.normal)
    }

    /// The force the tip exerts on the wall, `F = −N` (N), for tip position `p` (m) and
    /// velocity `v` (m/s). Zero when not touching.
    #[inline]
    pub fn contact_force(&self, p: Vec2, v: Vec2) -> Vec2 {
        let depth = -self.distance(p);
        if depth <= 0.0 {
            return [0.0, 0.0];
        }
        self.force_at_depth(depth, v)
    }

    /// The contact law at penetration `depth` (m, of either sign) and tip velocity `v`:
    /// `F = −(f_n n + f_t t)` with `f_n = max(0, k δ − c ṗ·n)`.
    #[inline]
    fn force_at_depth(&self, depth: f64, v: Vec2) -> Vec2 {
        let n = self.normal;
        let fn_ = (self.stiffness * depth - self.damping * dot(v, n)).max(0.0);
        let t = [-n[1], n[0]];
        let ft = if self.friction > 0.0 {
            -self.friction * fn_ * (dot(v, t) / FRICTION_SMOOTHING_SPEED).tanh()
        } else {
            0.0
        };
        // N = f_n n + f_t t is the wall's push on the tip; the tip pushes back with −N.
        // (+ 0.0 turns a −0 into 0 for printing.)
        [
            0.0 - (fn_ * n[0] + ft * t[0]),
            0.0 - (fn_ * n[1] + ft * t[1]),
        ]
    }
}
