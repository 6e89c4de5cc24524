//! Scenario files (TOML): everything a simulation needs, validated with line and column.
//!
//! See README.md ("Scenario files") for the keys. Parsing builds every library object
//! (arm, controller, wall, integrator) before anything runs or is written, so a malformed
//! scenario costs nothing.

mod underactuated;

use crate::error::{CliError, CliResult};
use crate::files::{line_col, parse_arm, resolve_arm, toml_error, ArmSpec};
use elbow::control::{
    CartesianImpedance, CartesianStiffness, ComputedTorque, Controller, ForceControl,
    GravityCompensation, JointPd, Passive, Reference,
};
use elbow::trajectory::{CartesianPath, CartesianTrajectory, Interpolation, JointTrajectory};
use elbow::{Arm, ElbowBranch, Integrator, Mat2, SimConfig, State, Vec2, Wall};
use serde::Deserialize;
use std::path::Path;
use toml::Spanned;

/// A gain given as a scalar or per axis.
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(untagged)]
pub enum Gain2 {
    Scalar(f64),
    Pair([f64; 2]),
}

impl Gain2 {
    fn get(self) -> Vec2 {
        match self {
            Gain2::Scalar(v) => [v, v],
            Gain2::Pair(p) => p,
        }
    }
}

/// A gain matrix given as a scalar (`k I`), a diagonal `[a, b]` or a full `[[a, b], [c, d]]`.
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(untagged)]
pub enum GainMatrix {
    Scalar(f64),
    Diagonal([f64; 2]),
    Full([[f64; 2]; 2]),
}

impl GainMatrix {
    fn get(self) -> Mat2 {
        match self {
            GainMatrix::Scalar(v) => Mat2::diag(v, v),
            GainMatrix::Diagonal([a, b]) => Mat2::diag(a, b),
            GainMatrix::Full(m) => Mat2(m),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    q: Option<Spanned<[f64; 2]>>,
    qd: Option<Spanned<[f64; 2]>>,
    tip: Option<Spanned<[f64; 2]>>,
    branch: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    kind: Spanned<String>,
    times: Option<Spanned<Vec<f64>>>,
    points: Option<Spanned<Vec<[f64; 2]>>>,
    from: Option<Spanned<[f64; 2]>>,
    to: Option<Spanned<[f64; 2]>>,
    duration: Option<Spanned<f64>>,
    center: Option<Spanned<[f64; 2]>>,
    radius: Option<Spanned<f64>>,
    period: Option<Spanned<f64>>,
    phase: Option<Spanned<f64>>,
    branch: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    kind: Spanned<String>,
    kp: Option<Spanned<Gain2>>,
    kd: Option<Spanned<Gain2>>,
    target: Option<Spanned<[f64; 2]>>,
    gravity_compensation: Option<Spanned<bool>>,
    x0: Option<Spanned<[f64; 2]>>,
    stiffness: Option<Spanned<GainMatrix>>,
    damping: Option<Spanned<GainMatrix>>,
    inertia: Option<Spanned<GainMatrix>>,
    force: Option<Spanned<[f64; 2]>>,
    integral_gain: Option<Spanned<f64>>,
    trajectory: Option<Spanned<TrajectorySpec>>,
    q: Option<Spanned<[f64; 4]>>,
    r: Option<Spanned<Weights>>,
    at: Option<Spanned<[f64; 2]>>,
    k_e: Option<Spanned<f64>>,
    k_p: Option<Spanned<f64>>,
    k_d: Option<Spanned<f64>>,
    threshold: Option<Spanned<f64>>,
}

/// Torque weights: one for all actuated joints, or a list.
#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum Weights {
    Scalar(f64),
    List(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    point: Spanned<[f64; 2]>,
    normal: Spanned<[f64; 2]>,
    stiffness: Spanned<f64>,
    damping: Option<Spanned<f64>>,
    friction: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    record_every: Option<Spanned<u64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec<A> {
    name: Option<String>,
    description: Option<String>,
    duration: Spanned<f64>,
    dt: Spanned<f64>,
    integrator: Option<Spanned<String>>,
    rtol: Option<Spanned<f64>>,
    atol: Option<Spanned<f64>>,
    control_rate: Option<Spanned<f64>>,
    max_rate: Option<Spanned<f64>>,
    angles: Option<Spanned<String>>,
    arm: Option<A>,
    initial: Option<Spanned<InitialSpec>>,
    controller: Option<Spanned<ControllerSpec>>,
    wall: Option<Spanned<WallSpec>>,
    output: Option<OutputSpec>,
}

/// Everything needed to run, built and validated.
pub struct Scenario {
    pub name: String,
    pub description: Option<String>,
    pub arm: Arm,
    pub config: SimConfig,
    pub initial: State,
    pub controller: Box<dyn Controller>,
    pub controller_kind: String,
    pub wall: Option<Wall>,
    /// The commanded contact force, for force control.
    pub force_command: Option<Vec2>,
}

/// Errors located in the scenario text.
struct Locator<'a> {
    name: &'a str,
    text: &'a str,
    /// Radians per unit of the angles written in the file (1, or π/180 with `angles = "deg"`).
    angle: f64,
}

impl Locator<'_> {
    fn err(&self, span: std::ops::Range<usize>, msg: impl std::fmt::Display) -> CliError {
        let (l, c) = line_col(self.text, span.start);
        CliError::input(format!("{}:{l}:{c}: {msg}", self.name))
    }
    fn at<T>(&self, span: std::ops::Range<usize>, msg: impl std::fmt::Display) -> CliResult<T> {
        Err(self.err(span, msg))
    }
    /// Map a library error to the place that caused it.
    fn lib<T>(&self, span: std::ops::Range<usize>, r: elbow::Result<T>) -> CliResult<T> {
        match r {
            Ok(v) => Ok(v),
            Err(e) => self.at(span, e),
        }
    }
}

fn finite2(loc: &Locator, what: &str, v: &Spanned<[f64; 2]>) -> CliResult<Vec2> {
    let x = *v.get_ref();
    if x.iter().all(|c| c.is_finite()) {
        Ok(x)
    } else {
        loc.at(v.span(), format!("{what} must be finite"))
    }
}

/// An angle pair (or rate pair) as written, in radians.
fn angles2(loc: &Locator, what: &str, v: &Spanned<[f64; 2]>) -> CliResult<Vec2> {
    let x = finite2(loc, what, v)?;
    Ok([x[0] * loc.angle, x[1] * loc.angle])
}

fn branch(loc: &Locator, b: &Option<Spanned<String>>) -> CliResult<ElbowBranch> {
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

/// Parse and build a scenario from its text. `base` is the folder relative paths start from;
/// `arm_override` (the command line's `--arm`) replaces the scenario's own arm.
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
    let table: toml::Table = toml::from_str(text).map_err(|e| toml_error(name, text, &e))?;
    let (spec, arm): (ScenarioSpec<()>, Arm) = match table.get("arm") {
        Some(toml::Value::Table(_)) => {
            let s: ScenarioSpec<ArmSpec> =
                toml::from_str(text).map_err(|e| toml_error(name, text, &e))?;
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
                toml::from_str(text).map_err(|e| toml_error(name, text, &e))?;
            let arm = match &s.arm {
                None => Arm::default(),
                Some(a) => {
                    let path = base.join(a.get_ref());
                    if path.exists() {
                        let t = crate::files::read_text(&path)?;
                        parse_arm(&path.display().to_string(), &t)?
                    } else {
                        match resolve_arm(Some(a.get_ref())) {
                            Ok(arm) => arm,
                            Err(e) => {
                                return loc.at(
                                    a.span(),
                                    format!("arm = \"{}\": {}", a.get_ref(), e.message),
                                )
                            }
                        }
                    }
                }
            };
            (strip(s), arm)
        }
    };
    build(&loc, spec, arm_override.cloned().unwrap_or(arm))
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

fn build(loc: &Locator, s: ScenarioSpec<()>, arm: Arm) -> CliResult<Scenario> {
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
    if duration / dt > 1e10 {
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
        .unwrap_or(1e4);
    let record_every = match s.output.as_ref().and_then(|o| o.record_every.as_ref()) {
        None => 1,
        Some(r) if *r.get_ref() >= 1 => *r.get_ref() as usize,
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
    let (controller, kind, force_command, reference_start) = match &s.controller {
        None => (
            Box::new(Passive) as Box<dyn Controller>,
            "none".to_string(),
            None,
            None,
        ),
        Some(c) => controller(loc, c, &arm, control_period)?,
    };

    // Initial state.
    let initial = match &s.initial {
        None => match reference_start {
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
                    angles2(loc, "initial.q", q)?
                }
                (None, Some(tip)) => {
                    let b = branch(loc, &i.branch)?;
                    loc.lib(
                        tip.span(),
                        elbow::ik(&arm, finite2(loc, "initial.tip", tip)?, b),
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
                    .map(|v| angles2(loc, "initial.qd", v))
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
                *ws.point.get_ref(),
                *ws.normal.get_ref(),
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
        controller,
        controller_kind: kind,
        wall,
        force_command,
    })
}

type Built = (Box<dyn Controller>, String, Option<Vec2>, Option<State>);

fn t_span(spec: &ControllerSpec) -> std::ops::Range<usize> {
    spec.trajectory
        .as_ref()
        .map_or(spec.kind.span(), |t| t.span())
}

fn controller(
    loc: &Locator,
    c: &Spanned<ControllerSpec>,
    arm: &Arm,
    control_period: Option<f64>,
) -> CliResult<Built> {
    let spec = c.get_ref();
    let kind = spec.kind.get_ref().as_str();
    // The keys each kind takes; anything else given is an error at its own position.
    let allowed: &[&str] = match kind {
        "none" | "gravity_compensation" => &[],
        "pd" => &["kp", "kd", "target", "gravity_compensation"],
        "computed_torque" => &["kp", "kd", "target", "trajectory"],
        "stiffness" => &["stiffness", "damping", "x0", "gravity_compensation"],
        "impedance" => &["stiffness", "damping", "inertia", "x0"],
        "force" => &["force", "damping", "integral_gain", "gravity_compensation"],
        "lqr" => underactuated::LQR_KEYS,
        "swing_up" => underactuated::SWING_UP_KEYS,
        other => {
            return loc.at(
                spec.kind.span(),
                format!("controller kind = \"{other}\": use none, gravity_compensation, pd, computed_torque, stiffness, impedance, force, lqr or swing_up"),
            )
        }
    };
    let given: [(&str, Option<std::ops::Range<usize>>); 18] = [
        ("kp", spec.kp.as_ref().map(|v| v.span())),
        ("kd", spec.kd.as_ref().map(|v| v.span())),
        ("target", spec.target.as_ref().map(|v| v.span())),
        (
            "gravity_compensation",
            spec.gravity_compensation.as_ref().map(|v| v.span()),
        ),
        ("x0", spec.x0.as_ref().map(|v| v.span())),
        ("stiffness", spec.stiffness.as_ref().map(|v| v.span())),
        ("damping", spec.damping.as_ref().map(|v| v.span())),
        ("inertia", spec.inertia.as_ref().map(|v| v.span())),
        ("force", spec.force.as_ref().map(|v| v.span())),
        (
            "integral_gain",
            spec.integral_gain.as_ref().map(|v| v.span()),
        ),
        ("trajectory", spec.trajectory.as_ref().map(|v| v.span())),
        ("q", spec.q.as_ref().map(|v| v.span())),
        ("r", spec.r.as_ref().map(|v| v.span())),
        ("at", spec.at.as_ref().map(|v| v.span())),
        ("k_e", spec.k_e.as_ref().map(|v| v.span())),
        ("k_p", spec.k_p.as_ref().map(|v| v.span())),
        ("k_d", spec.k_d.as_ref().map(|v| v.span())),
        ("threshold", spec.threshold.as_ref().map(|v| v.span())),
    ];
    for (key, span) in &given {
        if let Some(span) = span {
            if !allowed.contains(key) {
                let takes = if allowed.is_empty() {
                    "no parameters".to_string()
                } else {
                    allowed.join(", ")
                };
                return loc.at(
                    span.clone(),
                    format!(
                        "controller.{key} does not apply to kind = \"{kind}\" (it takes {takes})"
                    ),
                );
            }
        }
    }
    let need = |key: &str| {
        loc.err(
            c.span(),
            format!("controller kind = \"{kind}\" needs {key}"),
        )
    };
    let gc = |default: bool| {
        spec.gravity_compensation
            .as_ref()
            .map_or(default, |v| *v.get_ref())
    };
    let mat =
        |m: &Option<Spanned<GainMatrix>>| m.as_ref().map_or(Mat2::ZERO, |v| v.get_ref().get());
    let span_of = |m: &Option<Spanned<GainMatrix>>| m.as_ref().map_or(c.span(), |v| v.span());
    Ok(match kind {
        "none" => (Box::new(Passive), kind.into(), None, None),
        "gravity_compensation" => (Box::new(GravityCompensation), kind.into(), None, None),
        "pd" => {
            let (Some(kp), Some(kd), Some(t)) = (&spec.kp, &spec.kd, &spec.target) else {
                return Err(need("kp, kd and target"));
            };
            let target = angles2(loc, "controller.target", t)?;
            let pd = loc.lib(
                kp.span(),
                JointPd::new(kp.get_ref().get(), kd.get_ref().get(), target, gc(false)),
            )?;
            (Box::new(pd), kind.into(), None, None)
        }
        "computed_torque" => {
            let (Some(kp), Some(kd)) = (&spec.kp, &spec.kd) else {
                return Err(need("kp and kd"));
            };
            let reference = match (&spec.trajectory, &spec.target) {
                (Some(t), None) => trajectory(loc, t, arm)?,
                (None, Some(q)) => Reference::Setpoint(angles2(loc, "controller.target", q)?),
                _ => return Err(need("either a [controller.trajectory] table or target")),
            };
            // Without an [initial] table the arm starts on the reference, moving with it.
            let start = match &reference {
                Reference::Setpoint(_) => None,
                Reference::Joint(j) => Some(State::new(j.sample(0.0).q, j.sample(0.0).qd)),
                Reference::Cartesian(c) => {
                    let r = loc.lib(t_span(spec), c.sample_near(arm, 0.0, c.start()))?;
                    Some(State::new(r.q, r.qd))
                }
            };
            let ct = loc.lib(
                kp.span(),
                ComputedTorque::new(kp.get_ref().get(), kd.get_ref().get(), reference),
            )?;
            (Box::new(ct), kind.into(), None, start)
        }
        "stiffness" => {
            let (Some(k), Some(x0)) = (&spec.stiffness, &spec.x0) else {
                return Err(need("stiffness and x0"));
            };
            let x0 = finite2(loc, "controller.x0", x0)?;
            let ctl = loc.lib(
                k.span(),
                CartesianStiffness::new(k.get_ref().get(), mat(&spec.damping), x0, gc(true)),
            )?;
            (Box::new(ctl), kind.into(), None, None)
        }
        "impedance" => {
            let (Some(k), Some(m), Some(x0)) = (&spec.stiffness, &spec.inertia, &spec.x0) else {
                return Err(need("stiffness, inertia and x0"));
            };
            let x0 = finite2(loc, "controller.x0", x0)?;
            let ctl = loc.lib(
                m.span(),
                CartesianImpedance::new(
                    k.get_ref().get(),
                    mat(&spec.damping),
                    m.get_ref().get(),
                    x0,
                ),
            )?;
            (Box::new(ctl), kind.into(), None, None)
        }
        "lqr" | "swing_up" => {
            let keys = underactuated::Keys {
                q: spec.q.as_ref().map(|v| *v.get_ref()),
                r: spec.r.as_ref().map(|v| match v.get_ref() {
                    Weights::Scalar(x) => vec![*x],
                    Weights::List(l) => l.clone(),
                }),
                at: spec
                    .at
                    .as_ref()
                    .map(|v| angles2(loc, "controller.at", v))
                    .transpose()?,
                k_e: spec.k_e.as_ref().map(|v| *v.get_ref()),
                k_p: spec.k_p.as_ref().map(|v| *v.get_ref()),
                k_d: spec.k_d.as_ref().map(|v| *v.get_ref()),
                threshold: spec.threshold.as_ref().map(|v| *v.get_ref()),
            };
            // A failure points at the key it is about, else at the table.
            let span_for = |e: &elbow::Error| {
                let key = match e {
                    elbow::Error::InvalidSetting { name, .. } => *name,
                    _ => "",
                };
                let named = match key {
                    n if n.starts_with("q[") => spec.q.as_ref().map(|v| v.span()),
                    n if n.starts_with("r[") || n == "number of r weights" => {
                        spec.r.as_ref().map(|v| v.span())
                    }
                    "equilibrium" => spec.at.as_ref().map(|v| v.span()),
                    "k_e" => spec.k_e.as_ref().map(|v| v.span()),
                    "k_p" => spec.k_p.as_ref().map(|v| v.span()),
                    "k_d" => spec.k_d.as_ref().map(|v| v.span()),
                    "threshold" => spec.threshold.as_ref().map(|v| v.span()),
                    _ => None,
                };
                named.unwrap_or(c.span())
            };
            let built: elbow::Result<Box<dyn Controller>> = if kind == "lqr" {
                underactuated::build_lqr(arm, &keys, control_period).map(|c| Box::new(c) as _)
            } else {
                underactuated::build_swing_up(arm, &keys, control_period).map(|c| Box::new(c) as _)
            };
            match built {
                Ok(ctl) => (ctl, kind.into(), None, None),
                Err(e) => return loc.at(span_for(&e), e),
            }
        }
        _ => {
            let Some(f) = &spec.force else {
                return Err(need("force = [fx, fy] (N, pushed by the tip)"));
            };
            let f = finite2(loc, "controller.force", f)?;
            let ki = spec.integral_gain.as_ref().map_or(0.0, |v| *v.get_ref());
            let ctl = loc.lib(
                span_of(&spec.damping),
                ForceControl::new(f, mat(&spec.damping), ki, gc(true)),
            )?;
            (Box::new(ctl), kind.into(), Some(f), None)
        }
    })
}

fn trajectory(loc: &Locator, t: &Spanned<TrajectorySpec>, arm: &Arm) -> CliResult<Reference> {
    let s = t.get_ref();
    let kind = s.kind.get_ref().as_str();
    let need = |what: &str| {
        loc.err(
            t.span(),
            format!("trajectory kind = \"{kind}\" needs {what}"),
        )
    };
    let reject = |present: &[(&str, bool)]| -> CliResult<()> {
        for (k, p) in present {
            if *p {
                return loc.at(
                    t.span(),
                    format!("trajectory.{k} does not apply to kind = \"{kind}\""),
                );
            }
        }
        Ok(())
    };
    match kind {
        "cubic" | "quintic" => {
            reject(&[
                ("from", s.from.is_some()),
                ("to", s.to.is_some()),
                ("center", s.center.is_some()),
                ("radius", s.radius.is_some()),
                ("period", s.period.is_some()),
                ("phase", s.phase.is_some()),
                ("duration", s.duration.is_some()),
                ("branch", s.branch.is_some()),
            ])?;
            let (Some(times), Some(points)) = (&s.times, &s.points) else {
                return Err(need("times = [...] and points = [[q1, q2], ...]"));
            };
            let interp = if kind == "cubic" {
                Interpolation::Cubic
            } else {
                Interpolation::Quintic
            };
            let j = loc.lib(
                points.span(),
                JointTrajectory::new(
                    times.get_ref().clone(),
                    points
                        .get_ref()
                        .iter()
                        .map(|p| [p[0] * loc.angle, p[1] * loc.angle])
                        .collect(),
                    interp,
                ),
            )?;
            Ok(Reference::Joint(j))
        }
        "line" | "circle" => {
            reject(&[("times", s.times.is_some()), ("points", s.points.is_some())])?;
            let path = if kind == "line" {
                reject(&[
                    ("center", s.center.is_some()),
                    ("radius", s.radius.is_some()),
                    ("period", s.period.is_some()),
                    ("phase", s.phase.is_some()),
                ])?;
                let (Some(from), Some(to), Some(d)) = (&s.from, &s.to, &s.duration) else {
                    return Err(need("from, to and duration"));
                };
                CartesianPath::Line {
                    from: finite2(loc, "from", from)?,
                    to: finite2(loc, "to", to)?,
                    duration: *d.get_ref(),
                }
            } else {
                reject(&[
                    ("from", s.from.is_some()),
                    ("to", s.to.is_some()),
                    ("duration", s.duration.is_some()),
                ])?;
                let (Some(c), Some(r), Some(p)) = (&s.center, &s.radius, &s.period) else {
                    return Err(need("center, radius and period"));
                };
                CartesianPath::Circle {
                    center: finite2(loc, "center", c)?,
                    radius: *r.get_ref(),
                    period: *p.get_ref(),
                    phase: s.phase.as_ref().map_or(0.0, |v| *v.get_ref() * loc.angle),
                }
            };
            let b = branch(loc, &s.branch)?;
            Ok(Reference::Cartesian(
                loc.lib(t.span(), CartesianTrajectory::new(arm, path, b))?,
            ))
        }
        other => loc.at(
            s.kind.span(),
            format!("trajectory kind = \"{other}\": use cubic, quintic, line or circle"),
        ),
    }
}
