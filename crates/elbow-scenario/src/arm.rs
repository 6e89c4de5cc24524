//! The arm file format (TOML): its keys, how its text becomes a validated [`Arm`], and
//! the way back ([`arm_table`]). Every key of the format is in this file.
//!
//! ```toml
//! gravity = 9.81          # m/s^2, optional (default 9.81)
//! friction = [0.0, 0.0]   # N m s/rad, optional viscous joint friction
//! torque_limit = [50, 20] # N m, optional symmetric limits
//! actuated = [true, true] # optional: which joints have a motor ([false, true]: acrobot)
//! coulomb = [0.0, 0.0]    # N m, optional Coulomb friction c (2/pi) atan(qd / coulomb_speed)
//! coulomb_speed = 0.01    # rad/s, optional (default 0.01)
//! coulomb_time = 0.0      # s, optional: the switch widens, atan(qd / (coulomb_speed + coulomb_time |qdd|))
//! rotor_inertia = [0, 0]  # kg m^2, optional motor rotors (default none)
//! gear_ratio = [1, 1]     # optional, signed (default [1, 1])
//! [link1]
//! mass = 1.0              # kg
//! length = 1.0            # m
//! com = 0.5               # m from joint 1, optional (default length/2; may exceed length)
//! inertia = 0.0833        # kg m^2 about the centre of mass, optional (default m l^2/12)
//! [link2]
//! mass = 0.8
//! length = 0.7
//! joint_inertia = 0.14    # kg m^2 about the joint: instead of inertia (not both)
//! ```
//! Unknown keys are errors; every error names the file, line and column.

use crate::error::{Error, Result};
use crate::text::{line_col, num, toml_error, Flags, Pair};
use elbow::{Arm, Inertia, Link};
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

/// One link as written in an arm file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// kg, > 0.
    pub mass: Spanned<f64>,
    /// m, > 0.
    pub length: Spanned<f64>,
    /// Centre of mass from the link's joint (m), default `length / 2`.
    pub com: Option<Spanned<f64>>,
    /// About the centre of mass (kg·m²), default `mass · length² / 12`.
    pub inertia: Option<Spanned<f64>>,
    /// About the link's joint (kg·m²), instead of `inertia`.
    pub joint_inertia: Option<Spanned<f64>>,
}

/// An arm file as written, every value with its position.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// m/s², default 9.81.
    pub gravity: Option<Spanned<f64>>,
    /// Viscous joint friction (N·m·s/rad).
    pub friction: Option<Spanned<Pair>>,
    /// Symmetric joint torque limits (N·m).
    pub torque_limit: Option<Spanned<Pair>>,
    /// Which joints have a motor, default both (`[false, true]`: acrobot).
    pub actuated: Option<Spanned<Flags>>,
    /// Coulomb friction sizes `c` (N·m).
    pub coulomb: Option<Spanned<Pair>>,
    /// Coulomb speed scale `v` (rad/s), default 0.01.
    pub coulomb_speed: Option<Spanned<f64>>,
    /// Coulomb time `κ` (s), default 0: `atan(q̇ / (v + κ |q̈|))`.
    pub coulomb_time: Option<Spanned<f64>>,
    /// Rotor inertias (kg·m²).
    pub rotor_inertia: Option<Spanned<Pair>>,
    /// Gear ratios of the rotors (signed), default `[1, 1]`.
    pub gear_ratio: Option<Spanned<Pair>>,
    /// The first link (base to elbow).
    pub link1: Spanned<LinkSpec>,
    /// The second link (elbow to tip).
    pub link2: Spanned<LinkSpec>,
}

impl ArmSpec {
    /// Build the validated arm; a rule broken points at the value's line and column.
    pub fn to_arm(&self, name: &str, text: &str) -> Result<Arm> {
        self.check_links(name, text)?;
        let arm = self.build().map_err(|e| self.located(name, text, &e))?;
        check_dynamics_finite(name, &arm)?;
        Ok(arm)
    }

    /// What the library cannot say at the value as written: both inertias given, or a
    /// default inertia `m l^2 / 12` that overflows from finite values (said at the mass, not
    /// as "inertia = inf", a value the user never wrote).
    fn check_links(&self, name: &str, text: &str) -> Result<()> {
        for (which, s) in [("link1", &self.link1), ("link2", &self.link2)] {
            let s = s.get_ref();
            if let (Some(_), Some(j)) = (&s.inertia, &s.joint_inertia) {
                let (line, col) = line_col(text, j.span().start);
                return Err(Error::input(format!(
                    "{name}:{line}:{col}: {which}: give inertia (about the centre of mass) or joint_inertia (about the joint), not both"
                )));
            }
            let (m, l) = (zero_signed(&s.mass), zero_signed(&s.length));
            if s.inertia.is_none()
                && s.joint_inertia.is_none()
                && m.is_finite()
                && l.is_finite()
                && !Link::uniform_rod(m, l).inertia.value().is_finite()
            {
                let (line, col) = line_col(text, s.mass.span().start);
                return Err(Error::input(format!(
                    "{name}:{line}:{col}: {which}.mass = {} with length = {}: the default inertia m l^2/12 overflows; give values of a physical size",
                    num(m),
                    num(l)
                )));
            }
        }
        Ok(())
    }

    /// The arm the spec describes, through the library's own checks.
    fn build(&self) -> elbow::Result<Arm> {
        let z = zero_signed;
        let z2 = |v: &Spanned<Pair>| v.get_ref().0.map(|x| x + 0.0);
        let g = self.gravity.as_ref().map_or(9.81, z);
        Arm::new(link(self.link1.get_ref()), link(self.link2.get_ref()), g)
            .and_then(|a| match &self.friction {
                Some(f) => a.with_friction(z2(f)),
                None => Ok(a),
            })
            .and_then(|a| a.with_torque_limits(self.torque_limit.as_ref().map(z2)))
            .and_then(|a| match &self.actuated {
                Some(v) => a.with_actuated(v.get_ref().0),
                None => Ok(a),
            })
            .and_then(|a| match (&self.coulomb, &self.coulomb_speed) {
                (None, None) => Ok(a),
                (c, v) => a.with_coulomb(
                    c.as_ref().map_or([0.0, 0.0], z2),
                    v.as_ref().map_or(Arm::DEFAULT_COULOMB_SPEED, z),
                ),
            })
            .and_then(|a| match (&self.rotor_inertia, &self.gear_ratio) {
                (None, None) => Ok(a),
                (r, n) => a.with_rotors(
                    r.as_ref().map_or([0.0, 0.0], z2),
                    n.as_ref().map_or([1.0, 1.0], z2),
                ),
            })
            .and_then(|a| match &self.coulomb_time {
                Some(k) => a.with_coulomb_time(z(k)),
                None => Ok(a),
            })
    }

    /// The library's error, at the line and column of the value it names where it names one.
    fn located(&self, name: &str, text: &str, e: &elbow::Error) -> Error {
        let span = match e {
            elbow::Error::InvalidParameter { field, .. } => self.span_of(field),
            elbow::Error::IllPosedFriction { .. } => self.span_of("coulomb_time"),
            _ => None,
        };
        match span {
            Some(s) => {
                let (l, c) = line_col(text, s.start);
                Error::input(format!("{name}:{l}:{c}: {e}"))
            }
            None => Error::input(format!("{name}: {e}")),
        }
    }

    fn span_of(&self, field: &str) -> Option<Range<usize>> {
        let link_span = |s: &Spanned<LinkSpec>, f: &str| {
            let l = s.get_ref();
            Some(match f {
                "mass" => l.mass.span(),
                "length" => l.length.span(),
                "com" => l.com.as_ref().map_or(l.length.span(), |v| v.span()),
                "joint_inertia" => l.joint_inertia.as_ref().map_or(l.mass.span(), |v| v.span()),
                _ => l.inertia.as_ref().map_or(l.mass.span(), |v| v.span()),
            })
        };
        match field.split_once('.') {
            Some(("link1", f)) => link_span(&self.link1, f),
            Some(("link2", f)) => link_span(&self.link2, f),
            _ if field == "gravity" => self.gravity.as_ref().map(|g| g.span()),
            _ if field.starts_with("friction") => self.friction.as_ref().map(|g| g.span()),
            _ if field.starts_with("torque_limit") => self.torque_limit.as_ref().map(|g| g.span()),
            _ if field == "actuated" => self.actuated.as_ref().map(|g| g.span()),
            _ if field == "coulomb_speed" => self.coulomb_speed.as_ref().map(|g| g.span()),
            _ if field == "coulomb_time" => self.coulomb_time.as_ref().map(|g| g.span()),
            _ if field.starts_with("coulomb") => self.coulomb.as_ref().map(|g| g.span()),
            _ if field.starts_with("rotor_inertia") => {
                self.rotor_inertia.as_ref().map(|g| g.span())
            }
            _ if field.starts_with("gear_ratio") => self.gear_ratio.as_ref().map(|g| g.span()),
            _ => None,
        }
    }
}

/// Parse an arm file's text.
pub fn parse_arm(name: &str, text: &str) -> Result<Arm> {
    let spec: ArmSpec = toml::from_str(text).map_err(|e| toml_error(name, text, &e))?;
    spec.to_arm(name, text)
}

/// An arm in the arm-file format, as a TOML table ([`parse_arm`] of it gives the same arm).
pub fn arm_table(arm: &Arm) -> toml::Table {
    let link = |l: &Link| {
        let mut t = toml::Table::new();
        for (k, v) in [
            ("mass", l.mass),
            ("length", l.length),
            ("com", l.com),
            (l.inertia.key(), l.inertia.value()),
        ] {
            t.insert(k.into(), toml::Value::Float(v));
        }
        toml::Value::Table(t)
    };
    let pair =
        |v: [f64; 2]| toml::Value::Array(vec![toml::Value::Float(v[0]), toml::Value::Float(v[1])]);
    let mut t = toml::Table::new();
    t.insert("gravity".into(), toml::Value::Float(arm.gravity()));
    t.insert("friction".into(), pair(arm.friction()));
    if let Some(l) = arm.torque_limit() {
        t.insert("torque_limit".into(), pair(l));
    }
    let act = arm.actuated();
    t.insert(
        "actuated".into(),
        toml::Value::Array(act.map(toml::Value::Boolean).to_vec()),
    );
    // Coulomb friction and rotors only when the arm has them (older files have no such keys).
    if arm.has_coulomb() || arm.coulomb_speed() != Arm::DEFAULT_COULOMB_SPEED {
        t.insert("coulomb".into(), pair(arm.coulomb()));
        t.insert(
            "coulomb_speed".into(),
            toml::Value::Float(arm.coulomb_speed()),
        );
    }
    if arm.coulomb_time() != 0.0 {
        t.insert(
            "coulomb_time".into(),
            toml::Value::Float(arm.coulomb_time()),
        );
    }
    if arm.rotor_inertia() != [0.0, 0.0] || arm.gear_ratio() != [1.0, 1.0] {
        t.insert("rotor_inertia".into(), pair(arm.rotor_inertia()));
        t.insert("gear_ratio".into(), pair(arm.gear_ratio()));
    }
    t.insert("link1".into(), link(arm.link1()));
    t.insert("link2".into(), link(arm.link2()));
    t
}

/// A value as written, with a written `-0` turned into 0 (`+ 0.0`), so no output (info,
/// export) says "-0".
fn zero_signed(v: &Spanned<f64>) -> f64 {
    *v.get_ref() + 0.0
}

/// A link from its spec: a uniform rod's COM and inertia where they are not given.
fn link(s: &LinkSpec) -> Link {
    let z = zero_signed;
    let (m, l) = (z(&s.mass), z(&s.length));
    let rod = Link::uniform_rod(m, l);
    let inertia = match (&s.inertia, &s.joint_inertia) {
        (_, Some(j)) => Inertia::AboutJoint(z(j)),
        (Some(i), None) => Inertia::AboutCom(z(i)),
        (None, None) => rod.inertia,
    };
    Link {
        mass: m,
        length: l,
        com: s.com.as_ref().map_or(rod.com, z),
        inertia,
    }
}

/// Values the library accepts one by one can still overflow (or underflow) together in the
/// dynamics: a mass of 1e308, a length of 1e200. Refuse them here, naming the file, rather
/// than let every result be infinite.
fn check_dynamics_finite(name: &str, arm: &Arm) -> Result<()> {
    let (zero, one) = ([0.0, 0.0], [1.0, 1.0]);
    let m = elbow::dynamics::mass_matrix(arm, zero).0;
    let g = elbow::dynamics::gravity(arm, zero);
    let e = elbow::dynamics::energy(arm, zero, one);
    let qdd = elbow::dynamics::forward_dynamics(arm, zero, one, zero);
    let finite = m.iter().flatten().chain(&g).all(|v| v.is_finite())
        && e.total.is_finite()
        && e.kinetic.is_finite()
        && qdd.is_ok_and(|a| a.iter().all(|v| v.is_finite()));
    if finite {
        Ok(())
    } else {
        Err(Error::input(format!(
            "{name}: the arm's masses, lengths, inertias and gravity are too far from a physical size: its dynamics overflow; give values in kg, m, kg m^2 and m/s^2 of a real arm"
        )))
    }
}
