//! Scenario files (TOML): everything a simulation needs, validated with line and column.
//!
//! See docs/scenarios.md for the keys. Parsing builds every library object
//! (arm, controller, wall, integrator) before anything runs or is written, so a malformed
//! scenario costs nothing. The stages: [`spec`] reads the file's shape and its values,
//! [`controller`] holds the table of controller kinds, [`trajectory`] the reference paths.

mod controller;
mod optimal;
mod plan_file;
mod replay;
mod spec;
mod trajectory;
mod underactuated;

mod settings;

use crate::arm::{parse_arm, ArmSpec};
use crate::error::{Error, Result};
use crate::source::{FileSystem, Source};
use crate::text::toml_error;
use elbow::control::Controller;
use elbow::{Arm, ElbowBranch, SimConfig, SimSetup, State, Vec2, Wall};
use spec::{Locator, ScenarioSpec, TrajectoryPass, TrajectorySpec};
use std::path::Path;
use toml::Spanned;

pub use controller::{ControllerKind, KINDS as CONTROLLER_KINDS};
pub(crate) use spec::friendly;

/// Everything needed to run, built and validated.
pub struct Scenario {
    /// `name` from the file (default "scenario").
    pub name: String,
    /// `description` from the file.
    pub description: Option<String>,
    /// The arm (the file's, or the command line's `--arm`).
    pub arm: Arm,
    /// Integrator, step, duration, control period, limits, recording.
    pub config: SimConfig,
    /// The state at `t = 0` (rad, rad/s).
    pub initial: State,
    /// The feedback law.
    pub controller: Box<dyn Controller + Send>,
    /// The controller's `kind`.
    pub controller_kind: ControllerKind,
    /// The wall, if the file has one.
    pub wall: Option<Wall>,
    /// The commanded contact force (N), for force control.
    pub force_command: Option<Vec2>,
    /// The equilibrium an `lqr` or `swing_up` controller balances about (rad, relative `q2`).
    pub equilibrium: Option<Vec2>,
    /// `[output] realaigym`: the run is also written and scored in the RealAIGym
    /// leaderboard's format ([`crate::realaigym`]).
    pub realaigym: Option<elbow::realaigym::Robot>,
}

impl Scenario {
    /// The simulator's set-up, lending this scenario's controller (so the scenario, and the
    /// controller's state, stay readable after the run).
    pub fn setup(&mut self) -> SimSetup<'_> {
        SimSetup {
            arm: self.arm.clone(),
            config: self.config,
            controller: Box::new(self.controller.as_mut()),
            environments: self
                .wall
                .iter()
                .map(|w| Box::new(*w) as Box<dyn elbow::Environment>)
                .collect(),
            initial: self.initial,
        }
    }

    /// The simulator's set-up, owning this scenario's controller (for a simulation that
    /// outlives the scenario: the lab's run thread, a Python `Simulation`).
    pub fn into_setup(self) -> SimSetup<'static> {
        SimSetup {
            arm: self.arm,
            config: self.config,
            controller: self.controller,
            environments: self
                .wall
                .into_iter()
                .map(|w| Box::new(w) as Box<dyn elbow::Environment>)
                .collect(),
            initial: self.initial,
        }
    }
}

/// Refuse a start the simulator accepts but that is already non-finite: torques or
/// energies that overflow at `t = 0` (a spring target at 1e308 m, gains of 1e300), which
/// would otherwise put `inf` in the first row and diverge at the first step.
///
/// Checked: every number of the first CSV row, the reference (joint and tip) and the
/// energy stored in the controller (a virtual spring's).
pub fn check_start(sim: &elbow::sim::Simulation<'_>) -> Result<(), String> {
    let s = sim.sample();
    let extra = [s.reference_q, s.reference_tip]
        .into_iter()
        .flatten()
        .flatten()
        .chain(s.controller_energy);
    if s.to_row()
        .iter()
        .chain(&extra.collect::<Vec<_>>())
        .all(|v| v.is_finite())
    {
        Ok(())
    } else {
        Err(
            "at t = 0 the torques or the energy are not finite numbers: a gain, target or \
             initial value is too large; give values of a physical size"
                .to_string(),
        )
    }
}

pub(crate) fn branch(loc: &Locator, b: &Option<Spanned<String>>) -> Result<ElbowBranch> {
    match b {
        None => Ok(ElbowBranch::Up),
        Some(s) => elbow::control::branch_named(s.get_ref()).map_or_else(
            || {
                loc.at(
                    s.span(),
                    format!("branch = \"{}\": use \"up\" or \"down\"", s.get_ref()),
                )
            },
            Ok,
        ),
    }
}

/// A TOML error located in the scenario, in the file's words.
fn located(name: &str, text: &str, e: &toml::de::Error) -> Error {
    let mut err = toml_error(name, text, e);
    if let Some((place, msg)) = err.message.split_once(": ") {
        err.message = format!("{place}: {}", spec::friendly(msg));
    }
    err
}

/// How a scenario's text is read: where an `arm = "FILE"` comes from and which arm it runs.
#[derive(Clone, Copy)]
pub struct Inputs<'a> {
    /// Where an `arm = "FILE"` is read from.
    pub source: &'a dyn Source,
    /// The folder an `arm = "FILE"` path is relative to (and only to it): the scenario
    /// file's folder.
    pub base: &'a Path,
    /// Replaces the scenario's own arm (the command line's `--arm`).
    pub arm_override: Option<&'a Arm>,
    /// The arm of a scenario that names none (absent: [`Arm::default`]).
    pub default_arm: Option<&'a Arm>,
}

impl<'a> Inputs<'a> {
    /// Files from the file system, relative to `base`; the scenario's own arm.
    pub fn files(base: &'a Path) -> Inputs<'a> {
        Inputs {
            source: &FileSystem,
            base,
            arm_override: None,
            default_arm: None,
        }
    }
    /// These inputs with `arm` (if any) replacing the scenario's own arm.
    pub fn with_arm(self, arm: Option<&'a Arm>) -> Inputs<'a> {
        Inputs {
            arm_override: arm,
            ..self
        }
    }
}

/// Parse and build a scenario from its text, read with `inputs` (see [`Inputs`]). `name`
/// names the text in messages (`NAME:LINE:COL: ...`).
pub fn parse(name: &str, text: &str, inputs: &Inputs<'_>) -> Result<Scenario> {
    let loc = Locator {
        name,
        text,
        angle: 1.0,
    };
    let (spec, arm) = read_spec(&loc, inputs)?;
    // `[controller.trajectory]`, a reference path, gets a typed second look; `tvlqr`'s
    // `trajectory = "FILE"` is a string, read by that kind.
    let path_table = spec.controller.as_ref().is_some_and(|c| {
        c.get_ref()
            .iter()
            .any(|(k, v)| k.get_ref() == "trajectory" && v.get_ref().is_table())
    });
    let trajectory = if path_table {
        let pass: TrajectoryPass = toml::from_str(text).map_err(|e| located(name, text, &e))?;
        pass.controller.and_then(|c| c.trajectory)
    } else {
        None
    };
    build(
        &loc,
        spec,
        trajectory.as_ref(),
        inputs.arm_override.cloned().unwrap_or(arm),
        inputs,
    )
}

/// The file's shape, and its arm: is `arm` a path/preset string or an inline table?
fn read_spec(loc: &Locator, inputs: &Inputs<'_>) -> Result<(ScenarioSpec<()>, Arm)> {
    let (name, text) = (loc.name, loc.text);
    let default = || inputs.default_arm.cloned().unwrap_or_default();
    let table: toml::Table = toml::from_str(text).map_err(|e| located(name, text, &e))?;
    Ok(match table.get("arm") {
        Some(toml::Value::Table(_)) => {
            let s: ScenarioSpec<ArmSpec> =
                toml::from_str(text).map_err(|e| located(name, text, &e))?;
            let arm = s
                .arm
                .as_ref()
                .map(|a| a.to_arm(name, text))
                .transpose()?
                .unwrap_or_else(default);
            (strip(s), arm)
        }
        _ => {
            let s: ScenarioSpec<Spanned<String>> =
                toml::from_str(text).map_err(|e| located(name, text, &e))?;
            let arm = match &s.arm {
                None => default(),
                Some(a) => scenario_arm(loc, a, inputs)?,
            };
            (strip(s), arm)
        }
    })
}

/// `arm = "..."` in a scenario: a file next to the scenario, or a preset.
fn scenario_arm(loc: &Locator, a: &Spanned<String>, inputs: &Inputs<'_>) -> Result<Arm> {
    let path = inputs.base.join(a.get_ref());
    if inputs.source.is_file(&path) {
        let t = inputs.source.read(&path)?;
        return parse_arm(&path.display().to_string(), &t);
    }
    if let Some(arm) = Arm::preset_named(a.get_ref()) {
        return Ok(arm);
    }
    loc.at(
        a.span(),
        format!(
            "arm = \"{}\" given in the scenario: no file {} (a path is relative to the scenario file) and not a preset ({})",
            a.get_ref(),
            path.display(),
            Arm::PRESET_NAMES.join(", ")
        ),
    )
}

fn strip<A>(s: ScenarioSpec<A>) -> ScenarioSpec<()> {
    ScenarioSpec {
        name: s.name,
        description: s.description,
        duration: s.duration,
        dt: s.dt,
        integrator: s.integrator,
        rtol: s.rtol,
        atol: s.atol,
        control_rate: s.control_rate,
        max_rate: s.max_rate,
        angles: s.angles,
        arm: None,
        initial: s.initial,
        controller: s.controller,
        wall: s.wall,
        output: s.output,
    }
}

fn build(
    loc: &Locator,
    s: ScenarioSpec<()>,
    trajectory: Option<&Spanned<TrajectorySpec>>,
    arm: Arm,
    inputs: &Inputs<'_>,
) -> Result<Scenario> {
    let loc = &Locator {
        angle: angle_unit(loc, &s)?,
        ..*loc
    };
    let config = settings::config(loc, &s)?;
    // The [initial] table's state, when there is one (a plan starts there).
    let given = match &s.initial {
        Some(_) => Some(initial_state(loc, &s, &arm, None)?),
        None => None,
    };
    let (built, kind) = match &s.controller {
        None => (
            controller::Built::of(elbow::control::Passive)?,
            ControllerKind::None,
        ),
        Some(c) => controller::build(
            loc,
            c,
            trajectory,
            &arm,
            config.control_period,
            inputs,
            given,
        )?,
    };
    if let Some(span) = built
        .max_duration
        .filter(|&m| config.duration > m * (1.0 + 1e-9))
    {
        return loc.at(
            s.duration.span(),
            format!(
                "duration = {} s is longer than the replayed log ({} s): give at most {span}",
                config.duration, span
            ),
        );
    }
    let initial = match given {
        Some(x) => x,
        None => initial_state(loc, &s, &arm, built.start)?,
    };
    let wall = wall(loc, &s)?;
    let realaigym = realaigym(loc, &s)?;
    Ok(Scenario {
        name: s.name.unwrap_or_else(|| "scenario".into()),
        description: s.description,
        arm,
        config,
        initial,
        controller: built.controller,
        controller_kind: kind,
        wall,
        force_command: built.force_command,
        equilibrium: built.equilibrium,
        realaigym,
    })
}

/// `[output] realaigym = "acrobot" | "pendubot"`; every step must be recorded (its rows are
/// the steps).
fn realaigym(loc: &Locator, s: &ScenarioSpec<()>) -> Result<Option<elbow::realaigym::Robot>> {
    let Some(o) = &s.output else {
        return Ok(None);
    };
    let Some(name) = &o.realaigym else {
        return Ok(None);
    };
    let Some(robot) = elbow::realaigym::Robot::from_name(name.get_ref()) else {
        return loc.at(
            name.span(),
            format!(
                "output.realaigym = \"{}\": use \"acrobot\" or \"pendubot\"",
                name.get_ref()
            ),
        );
    };
    if let Some(r) = o.record_every.as_ref().filter(|r| *r.get_ref() != 1) {
        return loc.at(
            r.span(),
            "output.realaigym needs every step as a row: remove record_every",
        );
    }
    Ok(Some(robot))
}

/// Radians per unit of the file's angles: 1 unless `angles = "deg"`.
fn angle_unit(loc: &Locator, s: &ScenarioSpec<()>) -> Result<f64> {
    match &s.angles {
        None => Ok(1.0),
        Some(a) if a.get_ref() == "rad" => Ok(1.0),
        Some(a) if a.get_ref() == "deg" => Ok(std::f64::consts::PI / 180.0),
        Some(a) => loc.at(
            a.span(),
            format!("angles = \"{}\": use \"rad\" or \"deg\"", a.get_ref()),
        ),
    }
}

/// The state at `t = 0`: the `[initial]` table (`q`, or `tip` with `branch`; `qd`), else
/// where the controller's reference starts (`start`).
fn initial_state(
    loc: &Locator,
    s: &ScenarioSpec<()>,
    arm: &Arm,
    start: Option<State>,
) -> Result<State> {
    let Some(init) = &s.initial else {
        return start.map_or_else(
            || {
                loc.at(
                    0..0,
                    "add an [initial] table with q = [q1, q2] (rad) or tip = [x, y] (m)",
                )
            },
            Ok,
        );
    };
    let i = init.get_ref();
    let q = match (&i.q, &i.tip) {
        (Some(q), None) => {
            if i.branch.is_some() {
                return loc.at(init.span(), "branch goes with tip, not with q");
            }
            loc.angles2("initial.q", q)?
        }
        (None, Some(tip)) => {
            let b = branch(loc, &i.branch)?;
            loc.lib(
                tip.span(),
                elbow::ik(arm, loc.finite2("initial.tip", tip)?, b),
            )?
        }
        (Some(q), Some(_)) => {
            return loc.at(q.span(), "give either initial.q or initial.tip, not both")
        }
        (None, None) => {
            return loc.at(
                init.span(),
                "[initial] needs q = [q1, q2] (rad) or tip = [x, y] (m)",
            )
        }
    };
    let qd =
        i.qd.as_ref()
            .map(|v| loc.angles2("initial.qd", v))
            .transpose()?
            .unwrap_or([0.0, 0.0]);
    Ok(State::new(q, qd))
}

/// The `[wall]` table, if any.
fn wall(loc: &Locator, s: &ScenarioSpec<()>) -> Result<Option<Wall>> {
    s.wall
        .as_ref()
        .map(|w| {
            let ws = w.get_ref();
            let r = Wall::new(
                ws.point.get_ref().0,
                ws.normal.get_ref().0,
                *ws.stiffness.get_ref(),
                ws.damping.as_ref().map_or(0.0, |d| *d.get_ref()),
                ws.friction.as_ref().map_or(0.0, |d| *d.get_ref()),
            );
            // An error points at the key it is about, not at the table.
            let span = match &r {
                Err(elbow::Error::InvalidSetting { name, .. }) => match *name {
                    "wall.point" => Some(ws.point.span()),
                    "wall.normal" => Some(ws.normal.span()),
                    "wall.stiffness" => Some(ws.stiffness.span()),
                    "wall.damping" => ws.damping.as_ref().map(Spanned::span),
                    "wall.friction" => ws.friction.as_ref().map(Spanned::span),
                    _ => None,
                },
                _ => None,
            };
            loc.lib(span.unwrap_or_else(|| w.span()), r)
        })
        .transpose()
}
