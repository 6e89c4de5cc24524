//! The WebSocket protocol: JSON text messages, one command or reply each (crates/elbow-lab/README.md, "Protocol"; docs/lab.md).
//!
//! Every number a reply carries comes from the `elbow` library; nothing here derives physics.

use elbow::dynamics::{energy, gravity};
use elbow::kinematics::{forward_kinematics, is_singular, manipulability};
use elbow::{jacobian, Arm, State, Vec2};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Largest magnitude accepted for an angle (rad): beyond it `sin`/`cos` lose all precision.
pub const MAX_ANGLE: f64 = 1e6;
/// Largest magnitude accepted for a position (m) or a force (N).
pub const MAX_MAGNITUDE: f64 = 1e9;
/// Range of the free-body diagrams' width (px) a `statics` command may ask for.
pub const FBD_WIDTH: (f64, f64) = (480.0, 1400.0);
/// Range of the speed factor (simulated seconds per wall second).
pub const SPEED_RANGE: (f64, f64) = (1e-3, 100.0);

/// Which IK branch a `tip` command asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum BranchChoice {
    /// Elbow up (`q2 ≥ 0`... see [`elbow::ElbowBranch`]).
    Up,
    /// Elbow down.
    Down,
    /// The solution nearest the current pose.
    #[default]
    Near,
}

/// A client command. The optional `"id"` is taken off before this is parsed, and echoed.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "cmd", rename_all = "lowercase", deny_unknown_fields)]
pub enum Command {
    /// Set the arm from arm-file TOML.
    Arm {
        /// The arm file's text.
        toml: String,
    },
    /// Set the pose `q` (rad, relative `q2`); stops a running simulation.
    Pose {
        /// Joint angles (rad).
        q: Vec2,
    },
    /// Solve IK for a tip target (m) and take the chosen branch as the pose.
    Tip {
        /// Target (m).
        target: Vec2,
        /// `up`, `down` or `near` (default).
        #[serde(default)]
        branch: BranchChoice,
    },
    /// Joint torques holding pose `q` against a tip force `force` (N, exerted by the tip).
    Statics {
        /// Joint angles (rad).
        q: Vec2,
        /// Force the tip exerts on its surroundings (N).
        force: Vec2,
        /// Width (px) to lay the free-body diagrams out for, so their text shows at its own
        /// size; clamped to [`FBD_WIDTH`]; default 1100.
        #[serde(default)]
        width: Option<f64>,
    },
    /// Start a live simulation of a scenario (scenario-file TOML).
    Run {
        /// The scenario file's text.
        scenario: String,
    },
    /// Parse a scenario as `run` would and say what it runs (arm, controller, wall, start);
    /// changes nothing.
    Describe {
        /// The scenario file's text.
        scenario: String,
    },
    /// Pause the running simulation.
    Pause,
    /// Resume a paused simulation.
    Resume,
    /// Advance a paused simulation by one frame (1/60 s of wall time at the current speed).
    Step,
    /// Hold a force ON the tip (N) until changed or released.
    Push {
        /// Force on the tip (N).
        force: Vec2,
    },
    /// Release the push: the external tip force becomes zero.
    Release,
    /// Simulated seconds per wall second.
    Speed {
        /// The factor, within [`SPEED_RANGE`].
        factor: f64,
    },
}

/// Parse one text message: `(id, command)`, or `(id, error message)`.
pub fn parse(text: &str) -> (Option<Value>, Result<Command, String>) {
    let mut value: Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => return (None, Err(format!("not a JSON message: {e}"))),
    };
    let Some(obj) = value.as_object_mut() else {
        return (
            None,
            Err("a message must be a JSON object with \"cmd\"".into()),
        );
    };
    let id = obj.remove("id");
    if let Some(id) = &id {
        if !(id.is_string() || id.is_number() || id.is_null()) {
            return (None, Err("\"id\" must be a number or a string".into()));
        }
    }
    if !obj.contains_key("cmd") {
        return (id, Err("missing \"cmd\"".into()));
    }
    let cmd = serde_json::from_value::<Command>(value).map_err(|e| format!("bad command: {e}"));
    (id, cmd.and_then(validate))
}

/// A number for a message: the shortest text that reads back to `x`, in exponent form
/// beyond `1e6` or below `1e-4` (Rust's `{}` prints `1e300` as 301 digits).
pub fn short(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e6).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn check(what: &str, v: Vec2, limit: f64, unit: &str) -> Result<(), String> {
    if v.iter().all(|c| c.is_finite() && c.abs() <= limit) {
        Ok(())
    } else {
        Err(format!(
            "{what} must be finite with |{what}| <= {limit:e} {unit}, got [{}, {}]",
            short(v[0]),
            short(v[1])
        ))
    }
}

fn validate(c: Command) -> Result<Command, String> {
    match &c {
        Command::Pose { q } => check("q", *q, MAX_ANGLE, "rad")?,
        Command::Tip { target, .. } => check("target", *target, MAX_MAGNITUDE, "m")?,
        Command::Statics { q, force, width } => {
            if let Some(w) = width {
                if !w.is_finite() {
                    return Err(format!(
                        "width must be a finite number of px, got {}",
                        short(*w)
                    ));
                }
            }
            check("q", *q, MAX_ANGLE, "rad")?;
            check("force", *force, MAX_MAGNITUDE, "N")?;
        }
        Command::Push { force } => check("force", *force, MAX_MAGNITUDE, "N")?,
        Command::Speed { factor } => {
            let (lo, hi) = SPEED_RANGE;
            if !(factor.is_finite() && *factor >= lo && *factor <= hi) {
                return Err(format!(
                    "speed factor must be within [{lo}, {hi}], got {}",
                    short(*factor)
                ));
            }
        }
        _ => {}
    }
    Ok(c)
}

/// Kinetic, potential and total mechanical energy (J), from `elbow::dynamics::energy`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct EnergyMsg {
    /// `T` (J).
    pub kinetic: f64,
    /// `V` (J), zero at `y = 0` for both centres of mass.
    pub potential: f64,
    /// `T + V` (J).
    pub total: f64,
}

/// What a simulation is doing, in a `state` message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SimStatus {
    /// No simulation: a static pose.
    Idle,
    /// Running live.
    Running,
    /// Paused.
    Paused,
    /// Reached its duration.
    Completed,
    /// Stopped by divergence or a controller error (an `error` message says why).
    Failed,
}

/// The `state` reply and stream frame.
#[derive(Debug, Clone, Serialize)]
pub struct StateMsg {
    /// Always `"state"`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// The id of the command this answers, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub id: Option<Value>,
    /// Simulated time (s); 0 for a static pose.
    pub t: f64,
    /// Joint angles (rad, relative `q2`).
    pub q: Vec2,
    /// Joint rates (rad/s).
    pub qd: Vec2,
    /// Elbow position (m).
    pub elbow: Vec2,
    /// Tip position (m).
    pub tip: Vec2,
    /// Motor torques (N·m): the controller's, saturated, while simulating; the gravity load
    /// `τ_g(q)` that holds a static pose otherwise. Always 0 for a passive joint (it has no
    /// motor: a static pose of an acrobot that needs shoulder torque would fall).
    pub tau: Vec2,
    /// Which joints have a motor (the arm file's `actuated`): `[true, true]`, or an acrobot's
    /// `[false, true]`, a pendubot's `[true, false]`.
    pub actuated: [bool; 2],
    /// Mechanical energy of the arm.
    pub energy: EnergyMsg,
    /// Force the tip exerts on the wall (N).
    pub contact_force: Vec2,
    /// External force held ON the tip by `push` (N).
    pub push: Vec2,
    /// The tip Jacobian `J(q)`, rows `[∂x/∂q, ∂y/∂q]` (m/rad).
    pub jacobian: [[f64; 2]; 2],
    /// `det J = l1 l2 sin q2` (m²).
    pub det: f64,
    /// Yoshikawa manipulability `|det J|` (m²).
    pub manipulability: f64,
    /// `J⁻ᵀ` (1/m): maps the unit circle of joint torques to the force ellipse at the tip
    /// (`F = J⁻ᵀ τ`); `null` at a singular pose.
    pub force_map: Option<[[f64; 2]; 2]>,
    /// Whether the pose is singular (`sin q2 ≈ 0`, [`elbow::SINGULARITY_TOLERANCE`]).
    pub singular: bool,
    /// Workspace radii `[|l1 − l2|, l1 + l2]` (m).
    pub workspace: Vec2,
    /// What the simulation is doing.
    pub sim: SimStatus,
    /// Simulated seconds per wall second.
    pub speed: f64,
    /// Work done on the arm since the run's `t = 0` (J); zeros for a static pose.
    pub work: WorkMsg,
}

/// Work done on the arm since `t = 0` (J), by the motors, external tip forces (wall, push)
/// and joint friction (≤ 0), from `elbow::sim::Sample::work`: `energy.total − E(0)` equals
/// their sum up to the integrator's error.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct WorkMsg {
    /// `∫ τ_motor · q̇ dt` (J).
    pub actuator: f64,
    /// `∫ (Jᵀ F_ext) · q̇ dt` (J).
    pub external: f64,
    /// `−∫ q̇ · F_friction(q̇) dt` (J).
    pub friction: f64,
}

impl StateMsg {
    /// The message for state `x` at time `t` with motor torques `tau`, contact force and push.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        arm: &Arm,
        t: f64,
        x: State,
        tau: Vec2,
        contact_force: Vec2,
        push: Vec2,
        sim: SimStatus,
        speed: f64,
    ) -> StateMsg {
        let pose = forward_kinematics(arm, x.q);
        let j = jacobian(arm, x.q);
        let e = energy(arm, x.q, x.qd);
        let singular = is_singular(x.q);
        let force_map = if singular {
            None
        } else {
            j.transpose().inverse().map(|m| m.0)
        };
        StateMsg {
            kind: "state",
            id: None,
            t,
            q: x.q,
            qd: x.qd,
            elbow: pose.elbow,
            tip: pose.tip,
            tau: arm.without_passive(tau),
            actuated: arm.actuated(),
            energy: EnergyMsg {
                kinetic: e.kinetic,
                potential: e.potential,
                total: e.total,
            },
            contact_force,
            push,
            jacobian: j.0,
            det: j.det(),
            manipulability: manipulability(arm, x.q),
            force_map,
            singular,
            workspace: [arm.inner_reach(), arm.reach()],
            sim,
            speed,
            work: WorkMsg::default(),
        }
    }

    /// With the work done since `t = 0`.
    pub fn with_work(mut self, w: elbow::integrate::Work) -> StateMsg {
        self.work = WorkMsg {
            actuator: w.actuator,
            external: w.external,
            friction: w.friction,
        };
        self
    }

    /// A static pose: at rest, holding torque `τ_g(q)` (0 at a passive joint), no contact,
    /// no push.
    pub fn at_rest(arm: &Arm, q: Vec2, speed: f64) -> StateMsg {
        let x = State::new(q, [0.0, 0.0]);
        StateMsg::new(
            arm,
            0.0,
            x,
            gravity(arm, q),
            [0.0, 0.0],
            [0.0, 0.0],
            SimStatus::Idle,
            speed,
        )
    }

    /// With the id of the command it answers.
    pub fn with_id(mut self, id: Option<Value>) -> StateMsg {
        self.id = id;
        self
    }

    /// As JSON text.
    pub fn to_json(&self) -> String {
        to_json(self)
    }
}

/// One IK solution in an `ik` reply.
#[derive(Debug, Clone, Serialize)]
pub struct IkEntry {
    /// `"up"` or `"down"`.
    pub branch: &'static str,
    /// Joint angles (rad).
    pub q: Vec2,
    /// Elbow position for that solution (m), to draw the ghost.
    pub elbow: Vec2,
}

/// The `ik` reply.
#[derive(Debug, Clone, Serialize)]
pub struct IkMsg {
    /// Always `"ik"`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// The id of the `tip` command.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub id: Option<Value>,
    /// The target (m).
    pub target: Vec2,
    /// Every solution (two, or one on the workspace boundary).
    pub solutions: Vec<IkEntry>,
    /// The branch taken as the new pose.
    pub chosen: &'static str,
}

/// The `statics` reply.
#[derive(Debug, Clone, Serialize)]
pub struct StaticsMsg {
    /// Always `"statics"`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// The id of the `statics` command.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub id: Option<Value>,
    /// `Jᵀ F` (N·m), as `elbow statics`.
    pub tau: Vec2,
    /// The gravity load `g(q)` (N·m).
    pub gravity: Vec2,
    /// `Jᵀ F + g(q)` (N·m), as `elbow statics --with-gravity`.
    pub total: Vec2,
    /// The free-body diagrams of both links as SVG, drawn by `elbow draw fbd`'s code.
    pub fbd_svg: String,
}

/// The `arm` reply, after the `state` that answers an `arm` command: the arm the session
/// now holds, in `/api/setup`'s shape (every number exact, so a page can check its copy).
#[derive(Debug, Clone, Serialize)]
pub struct ArmMsg {
    /// Always `"arm"`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// The id of the `arm` command.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub id: Option<Value>,
    /// `{"gravity","friction","torque_limit","actuated","link1","link2"}`.
    pub arm: Value,
}

/// The `error` reply.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorMsg {
    /// Always `"error"`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// The id of the command that failed, when it could be read.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub id: Option<Value>,
    /// One line saying what is wrong.
    pub message: String,
}

/// An `error` message as JSON text.
pub fn error_json(id: Option<Value>, message: impl Into<String>) -> String {
    to_json(&ErrorMsg {
        kind: "error",
        id,
        message: message.into(),
    })
}

/// Serialise a reply; the reply types hold only numbers, strings and arrays, so this cannot
/// fail, and a non-finite number (which JSON cannot carry) is turned into an error message.
pub fn to_json<T: Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(value) if all_finite(&value) => value.to_string(),
        Ok(_) => error_json(None, "a result was not finite (the input is too extreme)"),
        Err(e) => error_json(None, format!("internal: cannot encode a reply: {e}")),
    }
}

fn all_finite(v: &Value) -> bool {
    match v {
        // serde_json turns NaN and ±∞ into null; the fields that may be null are handled by
        // the caller (Option), so a null number here came from a non-finite value.
        Value::Array(a) => a.iter().all(|x| !x.is_null() && all_finite(x)),
        Value::Object(o) => o.iter().all(|(k, x)| {
            (matches!(k.as_str(), "force_map" | "id" | "torque_limit" | "wall") || !x.is_null())
                && all_finite(x)
        }),
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn short_numbers_read_back_exactly() {
        for x in [
            0.0,
            1.5,
            -2.5e15,
            1e300,
            1e-300,
            123456.75,
            5e-5,
            f64::MAX,
            f64::MIN_POSITIVE,
        ] {
            let s = short(x);
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>(), Ok(x), "{s}");
        }
        assert_eq!(short(1e300), "1e300");
        assert_eq!(short(0.25), "0.25");
    }
}
