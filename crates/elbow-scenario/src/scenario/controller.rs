//! Stage 2 of a scenario: the controller kinds, one table entry each (name, the keys it
//! takes, its builder). A new controller is one entry; a kind not in the table is an error
//! that lists the table, so an unknown kind can never silently become another.

use super::optimal;
use super::spec::{nearest, ControllerTable, Locator, TrajectorySpec};
use super::trajectory;
use super::underactuated;
use super::{replay, Inputs};
use crate::error::{Error, Result};
use elbow::control::{
    CartesianImpedance, CartesianStiffness, ComputedTorque, Controller, ForceControl,
    GravityCompensation, JointPd, Passive, Reference,
};
use elbow::{Arm, Mat2, State, Vec2};
use std::ops::Range;
use toml::Spanned;

/// What a builder makes.
pub struct Built {
    pub controller: Box<dyn Controller + Send>,
    /// The commanded contact force, for force control (drawn and compared in the summary).
    pub force_command: Option<Vec2>,
    /// Where the arm starts when the file has no `[initial]` table (on a trajectory's start).
    pub start: Option<State>,
    /// The equilibrium an `lqr` or `swing_up` controller balances about (rad): the pictures
    /// mark it and draw its energy.
    pub equilibrium: Option<Vec2>,
    /// The longest run the controller can drive (s): a replay's log span.
    pub max_duration: Option<f64>,
}

impl Built {
    pub(super) fn of(c: impl Controller + Send + 'static) -> Result<Built> {
        Ok(Built {
            controller: Box::new(c),
            force_command: None,
            start: None,
            equilibrium: None,
            max_duration: None,
        })
    }
}

/// A controller kind a scenario can name (`kind = "..."`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerKind {
    /// `none`: no torque.
    None,
    /// `gravity_compensation`: `tau = g(q)`.
    GravityCompensation,
    /// `pd`: joint PD about a target.
    Pd,
    /// `computed_torque`: inverse dynamics along a reference.
    ComputedTorque,
    /// `stiffness`: a virtual Cartesian spring (`tau = J^T (K (x0 - x) - D xd)`).
    Stiffness,
    /// `impedance`: a Cartesian impedance with a desired inertia.
    Impedance,
    /// `force`: a commanded contact force.
    Force,
    /// `lqr`: a linear-quadratic regulator about an equilibrium.
    Lqr,
    /// `swing_up`: energy pumping, then an LQR.
    SwingUp,
    /// `replay`: a log's torques, open loop.
    Replay,
    /// `tvlqr`: a plan followed with time-varying LQR gains, then an LQR.
    Tvlqr,
    /// `mpc`: receding-horizon iLQR.
    Mpc,
}

impl ControllerKind {
    /// The name a scenario file writes (`kind = "pd"`).
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::None => "none",
            ControllerKind::GravityCompensation => "gravity_compensation",
            ControllerKind::Pd => "pd",
            ControllerKind::ComputedTorque => "computed_torque",
            ControllerKind::Stiffness => "stiffness",
            ControllerKind::Impedance => "impedance",
            ControllerKind::Force => "force",
            ControllerKind::Lqr => "lqr",
            ControllerKind::SwingUp => "swing_up",
            ControllerKind::Replay => "replay",
            ControllerKind::Tvlqr => "tvlqr",
            ControllerKind::Mpc => "mpc",
        }
    }

    /// Whether the controller is a virtual spring about a set point `x0` (`stiffness`,
    /// `impedance`): its tip reference is that set point, not a path to track, so it is
    /// drawn as a point and kept out of the CSV's reference columns.
    pub fn is_spring(self) -> bool {
        matches!(self, ControllerKind::Stiffness | ControllerKind::Impedance)
    }
}

/// One controller kind: its keys and builder.
pub struct Kind {
    /// Which kind (its name is what the file writes).
    pub kind: ControllerKind,
    /// The keys it takes besides `kind`.
    pub keys: &'static [&'static str],
    /// Those of them it cannot do without.
    pub required: &'static [&'static str],
    /// Builds it from the keys given.
    pub build: fn(&Params) -> Result<Built>,
}

/// Every controller kind a scenario can name.
pub const KINDS: &[Kind] = &[
    Kind {
        kind: ControllerKind::None,
        keys: &[],
        required: &[],
        build: |_| Built::of(Passive),
    },
    Kind {
        kind: ControllerKind::GravityCompensation,
        keys: &[],
        required: &[],
        build: |_| Built::of(GravityCompensation),
    },
    Kind {
        kind: ControllerKind::Pd,
        keys: &["kp", "kd", "target", "gravity_compensation"],
        required: &["kp", "kd", "target"],
        build: pd,
    },
    Kind {
        kind: ControllerKind::ComputedTorque,
        keys: &["kp", "kd", "target", "trajectory"],
        required: &["kp", "kd"],
        build: computed_torque,
    },
    Kind {
        kind: ControllerKind::Stiffness,
        keys: &["stiffness", "damping", "x0", "gravity_compensation"],
        required: &["stiffness", "x0"],
        build: stiffness,
    },
    Kind {
        kind: ControllerKind::Impedance,
        keys: &["stiffness", "damping", "inertia", "x0"],
        required: &["stiffness", "inertia", "x0"],
        build: impedance,
    },
    Kind {
        kind: ControllerKind::Force,
        keys: &["force", "damping", "integral_gain", "gravity_compensation"],
        required: &["force"],
        build: force,
    },
    Kind {
        kind: ControllerKind::Lqr,
        keys: underactuated::LQR_KEYS,
        required: &[],
        build: underactuated::lqr,
    },
    Kind {
        kind: ControllerKind::SwingUp,
        keys: underactuated::SWING_UP_KEYS,
        required: &[],
        build: underactuated::swing_up,
    },
    Kind {
        kind: ControllerKind::Replay,
        keys: replay::KEYS,
        required: &["file"],
        build: replay::build,
    },
    Kind {
        kind: ControllerKind::Tvlqr,
        keys: optimal::TVLQR_KEYS,
        // `plan` or `trajectory`: optimal::tvlqr says which is missing.
        required: &[],
        build: optimal::tvlqr,
    },
    Kind {
        kind: ControllerKind::Mpc,
        keys: optimal::MPC_KEYS,
        required: &["horizon", "plan_dt"],
        build: optimal::mpc,
    },
];

/// The `[controller]` table of one scenario, with the arm it drives.
pub struct Params<'a> {
    pub loc: &'a Locator<'a>,
    pub kind: &'a str,
    pub table: &'a ControllerTable,
    /// The whole table's position, for errors about missing keys.
    pub span: Range<usize>,
    pub trajectory: Option<&'a Spanned<TrajectorySpec>>,
    pub arm: &'a Arm,
    /// The scenario's control period (s), if the controller is sampled.
    pub control_period: Option<f64>,
    /// Where files the controller names are read from (a replay's log).
    pub inputs: &'a Inputs<'a>,
    /// The `[initial]` state, when the file gives one (a plan starts there).
    pub initial: Option<State>,
}

impl Params<'_> {
    pub(crate) fn get(&self, key: &str) -> Option<&Spanned<toml::Value>> {
        self.table
            .iter()
            .find(|(k, _)| k.get_ref() == key)
            .map(|(_, v)| v)
    }
    fn missing(&self, what: &str) -> Error {
        self.loc.err(
            self.span.clone(),
            format!("controller kind = \"{}\" needs {what}", self.kind),
        )
    }
    fn need(&self, key: &str) -> Result<&Spanned<toml::Value>> {
        self.get(key).ok_or_else(|| self.missing(key))
    }
    fn key(&self, key: &str) -> String {
        format!("controller.{key}")
    }
    fn gain2(&self, key: &str) -> Result<Vec2> {
        self.loc.gain2(&self.key(key), self.need(key)?)
    }
    fn joint_gain(&self, key: &str) -> Result<Mat2> {
        self.loc.joint_gain(&self.key(key), self.need(key)?)
    }
    fn matrix(&self, key: &str) -> Result<Option<Mat2>> {
        self.get(key)
            .map(|v| self.loc.gain_matrix(&self.key(key), v))
            .transpose()
    }
    fn point(&self, key: &str) -> Result<Vec2> {
        self.loc.pair(&self.key(key), self.need(key)?)
    }
    pub(super) fn angles(&self, key: &str) -> Result<Vec2> {
        let q = self.point(key)?;
        Ok([q[0] * self.loc.angle, q[1] * self.loc.angle])
    }
    fn flag(&self, key: &str, default: bool) -> Result<bool> {
        self.get(key)
            .map_or(Ok(default), |v| self.loc.boolean(&self.key(key), v))
    }
    /// The position to blame for a library error about these keys.
    pub(super) fn span_of(&self, key: &str) -> Range<usize> {
        self.get(key).map_or(self.span.clone(), |v| v.span())
    }
}

/// Build the controller of a `[controller]` table: the kind from the table, every key
/// checked against what that kind takes (with a suggestion for a misspelt one).
pub fn build(
    loc: &Locator,
    table: &Spanned<ControllerTable>,
    trajectory: Option<&Spanned<TrajectorySpec>>,
    arm: &Arm,
    control_period: Option<f64>,
    inputs: &Inputs<'_>,
    initial: Option<State>,
) -> Result<(Built, ControllerKind)> {
    let kind = kind_of(loc, table)?;
    check_keys(loc, table, kind)?;
    let params = Params {
        loc,
        kind: kind.kind.name(),
        table: table.get_ref(),
        span: table.span(),
        trajectory,
        arm,
        control_period,
        inputs,
        initial,
    };
    Ok(((kind.build)(&params)?, kind.kind))
}

/// The table entry of `kind = "..."`; an unknown kind lists the known ones.
fn kind_of(loc: &Locator, table: &Spanned<ControllerTable>) -> Result<&'static Kind> {
    let t = table.get_ref();
    let Some((_, kind_value)) = t.iter().find(|(k, _)| k.get_ref() == "kind") else {
        return loc.at(
            table.span(),
            format!("[controller] needs kind = one of {}", names()),
        );
    };
    let Some(kind_name) = kind_value.get_ref().as_str() else {
        return loc.at(
            kind_value.span(),
            format!("controller kind must be a string: one of {}", names()),
        );
    };
    KINDS
        .iter()
        .find(|k| k.kind.name() == kind_name)
        .map_or_else(
            || {
                let names: Vec<&str> = KINDS.iter().map(|k| k.kind.name()).collect();
                let hint = nearest(kind_name, &names)
                    .map(|n| format!("did you mean \"{n}\"? "))
                    .unwrap_or_default();
                loc.at(
                    kind_value.span(),
                    format!(
                        "controller kind = \"{kind_name}\" is not known: {hint}use one of {}",
                        self::names()
                    ),
                )
            },
            Ok,
        )
}

/// Every key of the table is one `kind` takes, and the keys it needs are there.
fn check_keys(loc: &Locator, table: &Spanned<ControllerTable>, kind: &Kind) -> Result<()> {
    let (t, kind_name) = (table.get_ref(), kind.kind.name());
    for key in t.keys() {
        let k = key.get_ref().as_str();
        if k == "kind" || kind.keys.contains(&k) {
            continue;
        }
        let takes = if kind.keys.is_empty() {
            "no parameters".to_string()
        } else {
            kind.keys.join(", ")
        };
        let hint = nearest(k, kind.keys)
            .map(|n| format!("did you mean {n}? "))
            .unwrap_or_default();
        return loc.at(
            key.span(),
            format!(
                "controller.{k} does not apply to kind = \"{kind_name}\": {hint}(it takes {takes})"
            ),
        );
    }
    let missing = kind
        .required
        .iter()
        .any(|r| !t.keys().any(|k| k.get_ref() == r));
    if missing {
        let list = match kind.required {
            [one] => one.to_string(),
            [init @ .., last] => format!("{} and {last}", init.join(", ")),
            [] => String::new(),
        };
        return loc.at(
            table.span(),
            format!("controller kind = \"{kind_name}\" needs {list}"),
        );
    }
    Ok(())
}

fn names() -> String {
    KINDS
        .iter()
        .map(|k| k.kind.name())
        .collect::<Vec<_>>()
        .join(", ")
}

fn pd(p: &Params) -> Result<Built> {
    // Gains as docs/scenarios.md allows them: a number, a diagonal [a, b] or a full
    // symmetric [[a, b], [c, d]] (a diagonal gives the per-joint law's bits).
    let (kp, kd) = (p.joint_gain("kp")?, p.joint_gain("kd")?);
    let target = p.angles("target")?;
    let gc = p.flag("gravity_compensation", false)?;
    Built::of(
        p.loc
            .lib(p.span_of("kp"), JointPd::with_matrices(kp, kd, target, gc))?,
    )
}

fn computed_torque(p: &Params) -> Result<Built> {
    let (kp, kd) = (p.gain2("kp")?, p.gain2("kd")?);
    if let (None, Some(v)) = (p.trajectory, p.get("trajectory")) {
        // Only tvlqr's trajectory is a file name; here it is a path table.
        return p.loc.at(
            v.span(),
            "controller.trajectory must be a [controller.trajectory] table (the reference path)",
        );
    }
    let reference = match (p.trajectory, p.get("target")) {
        (Some(t), None) => trajectory::build(p.loc, t, p.arm)?,
        (None, Some(_)) => Reference::Setpoint(p.angles("target")?),
        _ => return Err(p.missing("either a [controller.trajectory] table or target")),
    };
    // Without an [initial] table the arm starts on the reference, moving with it.
    let start = match &reference {
        Reference::Setpoint(_) => None,
        Reference::Joint(j) => Some(State::new(j.sample(0.0).q, j.sample(0.0).qd)),
        Reference::Cartesian(c) => {
            let span = p.trajectory.map_or(p.span.clone(), |t| t.span());
            let r = p.loc.lib(span, c.sample_near(p.arm, 0.0, c.start()))?;
            Some(State::new(r.q, r.qd))
        }
    };
    let ct = p
        .loc
        .lib(p.span_of("kp"), ComputedTorque::new(kp, kd, reference))?;
    Ok(Built {
        start,
        ..Built::of(ct)?
    })
}

fn stiffness(p: &Params) -> Result<Built> {
    let k = p
        .matrix("stiffness")?
        .ok_or_else(|| p.missing("stiffness"))?;
    let x0 = p.point("x0")?;
    let d = p.matrix("damping")?.unwrap_or(Mat2::ZERO);
    let gc = p.flag("gravity_compensation", true)?;
    let span = p.span_of("stiffness");
    Built::of(p.loc.lib(span, CartesianStiffness::new(k, d, x0, gc))?)
}

fn impedance(p: &Params) -> Result<Built> {
    let k = p
        .matrix("stiffness")?
        .ok_or_else(|| p.missing("stiffness"))?;
    let m = p.matrix("inertia")?.ok_or_else(|| p.missing("inertia"))?;
    let x0 = p.point("x0")?;
    let d = p.matrix("damping")?.unwrap_or(Mat2::ZERO);
    let span = p.span_of("inertia");
    Built::of(p.loc.lib(span, CartesianImpedance::new(k, d, m, x0))?)
}

fn force(p: &Params) -> Result<Built> {
    let f = p
        .get("force")
        .ok_or_else(|| p.missing("force = [fx, fy] (N, pushed by the tip)"))?;
    let f = p.loc.pair("controller.force", f)?;
    let d = p.matrix("damping")?.unwrap_or(Mat2::ZERO);
    let ki = p
        .get("integral_gain")
        .map_or(Ok(0.0), |v| p.loc.scalar("controller.integral_gain", v))?;
    let gc = p.flag("gravity_compensation", true)?;
    let span = p.span_of("damping");
    let ctl = p.loc.lib(span, ForceControl::new(f, d, ki, gc))?;
    Ok(Built {
        force_command: Some(f),
        ..Built::of(ctl)?
    })
}
