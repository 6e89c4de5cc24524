//! The arm file format (TOML): its keys, how its text becomes a validated [`Arm`], and
//! the way back ([`arm_table`]). Every key of the format is in this file.
//!
//! ```toml
//! gravity = 9.81          # m/s^2, optional (default 9.81)
//! friction = [0.0, 0.0]   # N m s/rad, optional viscous joint friction
//! torque_limit = [50, 20] # N m, optional symmetric limits
//! actuated = [true, true] # optional: which joints have a motor ([false, true]: acrobot)
//! [link1]
//! mass = 1.0              # kg
//! length = 1.0            # m
//! com = 0.5               # m from joint 1, optional (default length/2)
//! inertia = 0.0833        # kg m^2 about the centre of mass, optional (default m l^2/12)
//! [link2]
//! mass = 0.8
//! length = 0.7
//! ```
//! Unknown keys are errors; every error names the file, line and column.

use crate::error::{Error, Result};
use crate::text::{line_col, num, toml_error, Pair};
use elbow::{Arm, Link};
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
    pub actuated: Option<Spanned<[bool; 2]>>,
    /// The first link (base to elbow).
    pub link1: Spanned<LinkSpec>,
    /// The second link (elbow to tip).
    pub link2: Spanned<LinkSpec>,
}

impl ArmSpec {
    /// Build the validated arm; a rule broken points at the value's line and column.
    pub fn to_arm(&self, name: &str, text: &str) -> Result<Arm> {
        // `+ 0.0` turns a written -0 into 0, so no output (info, export) says "-0".
        let z = |v: &Spanned<f64>| *v.get_ref() + 0.0;
        let z2 = |v: &Spanned<Pair>| v.get_ref().0.map(|x| x + 0.0);
        let link = |s: &LinkSpec| {
            let (m, l) = (z(&s.mass), z(&s.length));
            let rod = Link::uniform_rod(m, l);
            Link {
                mass: m,
                length: l,
                com: s.com.as_ref().map_or(rod.com, z),
                inertia: s.inertia.as_ref().map_or(rod.inertia, z),
            }
        };
        // The default inertia m l^2 / 12 can overflow from finite values: say so at the
        // mass as written, not as "inertia = inf" (a value the user never wrote).
        for (which, s) in [("link1", &self.link1), ("link2", &self.link2)] {
            let s = s.get_ref();
            let (m, l) = (z(&s.mass), z(&s.length));
            if s.inertia.is_none()
                && m.is_finite()
                && l.is_finite()
                && !Link::uniform_rod(m, l).inertia.is_finite()
            {
                let (line, col) = line_col(text, s.mass.span().start);
                return Err(Error::input(format!(
                    "{name}:{line}:{col}: {which}.mass = {} with length = {}: the default inertia m l^2/12 overflows; give values of a physical size",
                    num(m),
                    num(l)
                )));
            }
        }
        let g = self.gravity.as_ref().map_or(9.81, z);
        let built = Arm::new(link(self.link1.get_ref()), link(self.link2.get_ref()), g)
            .and_then(|a| match &self.friction {
                Some(f) => a.with_friction(z2(f)),
                None => Ok(a),
            })
            .and_then(|a| a.with_torque_limits(self.torque_limit.as_ref().map(z2)))
            .and_then(|a| match &self.actuated {
                Some(v) => a.with_actuated(*v.get_ref()),
                None => Ok(a),
            });
        let arm = built.map_err(|e| {
            let span = match &e {
                elbow::Error::InvalidParameter { field, .. } => self.span_of(field),
                _ => None,
            };
            match span {
                Some(s) => {
                    let (l, c) = line_col(text, s.start);
                    Error::input(format!("{name}:{l}:{c}: {e}"))
                }
                None => Error::input(format!("{name}: {e}")),
            }
        })?;
        // Values the library accepts one by one can still overflow (or underflow) together
        // in the dynamics: a mass of 1e308, a length of 1e200. Refuse them here, naming the
        // file, rather than let every result be infinite.
        let (zero, one) = ([0.0, 0.0], [1.0, 1.0]);
        let m = elbow::dynamics::mass_matrix(&arm, zero).0;
        let g = elbow::dynamics::gravity(&arm, zero);
        let e = elbow::dynamics::energy(&arm, zero, one);
        let qdd = elbow::dynamics::forward_dynamics(&arm, zero, one, zero);
        let finite = m.iter().flatten().chain(&g).all(|v| v.is_finite())
            && e.total.is_finite()
            && e.kinetic.is_finite()
            && qdd.is_ok_and(|a| a.iter().all(|v| v.is_finite()));
        if !finite {
            return Err(Error::input(format!(
                "{name}: the arm's masses, lengths, inertias and gravity are too far from a physical size: its dynamics overflow; give values in kg, m, kg m^2 and m/s^2 of a real arm"
            )));
        }
        Ok(arm)
    }

    fn span_of(&self, field: &str) -> Option<Range<usize>> {
        let link_span = |s: &Spanned<LinkSpec>, f: &str| {
            let l = s.get_ref();
            Some(match f {
                "mass" => l.mass.span(),
                "length" => l.length.span(),
                "com" => l.com.as_ref().map_or(l.length.span(), |v| v.span()),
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
            ("inertia", l.inertia),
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
    t.insert("link1".into(), link(arm.link1()));
    t.insert("link2".into(), link(arm.link2()));
    t
}
