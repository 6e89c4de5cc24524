//! Scenario files (TOML): everything a simulation needs, validated with line and column.
//!
//! See README.md ("Scenario files") for the keys. Parsing builds every library object
//! (arm, controller, wall, integrator) before anything runs or is written, so a malformed
//! scenario costs nothing. The stages: [`spec`] reads the file's shape and its values,
//! [`controller`] holds the table of controller kinds, [`trajectory`] the reference paths.

mod controller;
mod spec;
mod trajectory;
mod underactuated;

use crate::error::{CliError, CliResult};
use crate::files::{parse_arm, toml_error, ArmSpec};
use elbow::control::{Controller, Passive};
use elbow::{Arm, ElbowBranch, Integrator, SimConfig, SimSetup, State, Vec2, Wall};
use spec::{Locator, ScenarioSpec, TrajectoryPass, TrajectorySpec};
use std::path::Path;
use toml::Spanned;

pub use controller::KINDS as CONTROLLER_KINDS;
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
    /// The controller's `kind` as written.
    pub controller_kind: String,
    /// The wall, if the file has one.
    pub wall: Option<Wall>,
    /// The commanded contact force (N), for force control.
    pub force_command: Option<Vec2>,
    /// The equilibrium an `lqr` or `swing_up` controller balances about (rad, relative `q2`).
    pub equilibrium: Option<Vec2>,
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

pub(crate) fn branch(loc: &Locator, b: &Option<Spanned<String>>) -> CliResult<ElbowBranch> {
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
fn located(name: &str, text: &str, e: &toml::de::Error) -> CliError {
    let mut err = toml_error(name, text, e);
    if let Some((place, msg)) = err.message.split_once(": ") {
        err.message = format!("{place}: {}", spec::friendly(msg));
    }
    err
}

/// Parse and build a scenario from its text. `base` is the folder the scenario file is in:
/// an `arm = "file.toml"` path is relative to it (and only to it). `arm_override` (the
/// command line's `--arm`) replaces the scenario's own arm.
pub fn parse(
    name: &str,
    text: &str,
    base: &Path,
    arm_override: Option<&Arm>,
) -> CliResult<Scenario> {
    let loc = Locator {
        name,
        text,
        angle: 1.0,
    };
    // First pass: is `arm` a path/preset string or an inline table?
    let table: toml::Table = toml::from_str(text).map_err(|e| located(name, text, &e))?;
    let (spec, arm): (ScenarioSpec<()>, Arm) = match table.get("arm") {
        Some(toml::Value::Table(_)) => {
            let s: ScenarioSpec<ArmSpec> =
                toml::from_str(text).map_err(|e| located(name, text, &e))?;
            let arm = s
                .arm
                .as_ref()
                .map(|a| a.to_arm(name, text))
                .transpose()?
                .unwrap_or_default();
            (strip(s), arm)
        }
        _ => {
            let s: ScenarioSpec<Spanned<String>> =
                toml::from_str(text).map_err(|e| located(name, text, &e))?;
            let arm = match &s.arm {
                None => Arm::default(),
                Some(a) => scenario_arm(&loc, a, base)?,
            };
            (strip(s), arm)
        }
    };
    let pass: TrajectoryPass = toml::from_str(text).map_err(|e| located(name, text, &e))?;
    let trajectory = pass.controller.and_then(|c| c.trajectory);
    build(
        &loc,
        spec,
        trajectory.as_ref(),
        arm_override.cloned().unwrap_or(arm),
    )
}

/// `arm = "..."` in a scenario: a file next to the scenario, or a preset.
fn scenario_arm(loc: &Locator, a: &Spanned<String>, base: &Path) -> CliResult<Arm> {
    let path = base.join(a.get_ref());
    if path.is_file() {
        let t = crate::files::read_text(&path)?;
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
) -> CliResult<Scenario> {
    // Angle unit of the file: radians unless `angles = "deg"`.
    let angle = match &s.angles {
        None => 1.0,
        Some(a) if a.get_ref() == "rad" => 1.0,
        Some(a) if a.get_ref() == "deg" => std::f64::consts::PI / 180.0,
        Some(a) => {
            return loc.at(
                a.span(),
                format!("angles = \"{}\": use \"rad\" or \"deg\"", a.get_ref()),
            )
        }
    };
    let loc = &Locator { angle, ..*loc };
    // Integrator.
    let integrator = match &s.integrator {
        None => Integrator::Rk4,
        Some(n) => match Integrator::from_name(n.get_ref()) {
            Some(Integrator::DormandPrince45(tol)) => {
                let rtol = s.rtol.as_ref().map_or(tol.rtol, |v| *v.get_ref());
                let atol = s.atol.as_ref().map_or(tol.atol, |v| *v.get_ref());
                let span = s.rtol.as_ref().or(s.atol.as_ref()).map_or(n.span(), |v| v.span());
                loc.lib(span, Integrator::dormand_prince(rtol, atol))?
            }
            Some(i) => i,
            None => {
                return loc.at(
                    n.span(),
                    format!("integrator = \"{}\": use \"euler\", \"semi_implicit_euler\", \"rk4\" or \"dopri45\"", n.get_ref()),
                )
            }
        },
    };
    if !matches!(integrator, Integrator::DormandPrince45(_)) {
        if let Some(r) = s.rtol.as_ref().or(s.atol.as_ref()) {
            return loc.at(
                r.span(),
                "rtol and atol apply only to integrator = \"dopri45\"",
            );
        }
    }
    let positive = |v: &Spanned<f64>, what: &str| -> CliResult<f64> {
        let x = *v.get_ref();
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            loc.at(
                v.span(),
                format!("{what} = {x}: must be a finite number > 0"),
            )
        }
    };
    let dt = positive(&s.dt, "dt")?;
    let duration = positive(&s.duration, "duration")?;
    if duration / dt > SimConfig::MAX_STEPS {
        return loc.at(
            s.dt.span(),
            format!(
                "dt = {dt} gives {:.1e} steps; use a larger dt",
                duration / dt
            ),
        );
    }
    let control_period = s
        .control_rate
        .as_ref()
        .map(|r| positive(r, "control_rate").map(|hz| 1.0 / hz))
        .transpose()?;
    let max_rate = s
        .max_rate
        .as_ref()
        .map(|r| positive(r, "max_rate"))
        .transpose()?
        .unwrap_or(SimConfig::DEFAULT_MAX_RATE);
    let record_every = match s.output.as_ref().and_then(|o| o.record_every.as_ref()) {
        None => 1,
        Some(r) if *r.get_ref() >= 1 => usize::try_from(*r.get_ref()).unwrap_or(usize::MAX),
        Some(r) => return loc.at(r.span(), "record_every must be >= 1"),
    };
    let config = SimConfig {
        integrator,
        dt,
        duration,
        control_period,
        max_rate,
        record_every,
    };

    // Controller.
    let (built, kind) = match &s.controller {
        None => (
            controller::Built {
                controller: Box::new(Passive),
                force_command: None,
                start: None,
                equilibrium: None,
            },
            "none".to_string(),
        ),
        Some(c) => controller::build(loc, c, trajectory, &arm, control_period)?,
    };

    // Initial state.
    let initial = match &s.initial {
        None => match built.start {
            Some(x) => x,
            None => {
                return loc.at(
                    0..0,
                    "add an [initial] table with q = [q1, q2] (rad) or tip = [x, y] (m)",
                );
            }
        },
        Some(init) => {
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
                        elbow::ik(&arm, loc.finite2("initial.tip", tip)?, b),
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
            State::new(q, qd)
        }
    };

    // Wall.
    let wall = s
        .wall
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
            loc.lib(w.span(), r)
        })
        .transpose()?;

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
    })
}
