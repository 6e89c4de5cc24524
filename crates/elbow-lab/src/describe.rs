//! The `describe` command: what a scenario runs, as the page must draw it (issue 20, item 7).
//!
//! A scenario loaded on the page can carry its own arm, controller and wall; the page shows
//! what the server simulates only if it learns them from the server. `describe` parses the
//! scenario exactly as `run` does and answers with the arm it runs (exact, the `arm` reply's
//! shape), where that arm comes from, the controller table as written, the wall and the
//! start; it changes nothing in the session.

use crate::protocol::{error_json, to_json};
use elbow::Arm;
use serde::Serialize;
use serde_json::Value;

/// A wall as the simulation holds it: `point` (m), unit `normal` (out of the wall, towards
/// the arm), penalty `stiffness` (N/m), `damping` (N·s/m), Coulomb `friction` (1).
#[derive(Debug, Clone, Serialize)]
pub struct WallMsg {
    /// A point on the surface (m).
    pub point: [f64; 2],
    /// Unit normal (1).
    pub normal: [f64; 2],
    /// Penalty stiffness (N/m).
    pub stiffness: f64,
    /// Penalty damping (N·s/m).
    pub damping: f64,
    /// Friction coefficient (1).
    pub friction: f64,
}

/// The start of a run: `q` (rad, relative `q2`), `qd` (rad/s).
#[derive(Debug, Clone, Serialize)]
pub struct InitialMsg {
    /// Joint angles (rad).
    pub q: [f64; 2],
    /// Joint rates (rad/s).
    pub qd: [f64; 2],
}

/// The `scenario` reply to `describe`.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioMsg {
    /// Always `"scenario"`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// The id of the `describe` command.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub id: Option<Value>,
    /// The scenario's `name`.
    pub name: String,
    /// The arm the run simulates, in `/api/setup`'s shape, every number exact.
    pub arm: Value,
    /// `"scenario"` (the file names an arm) or `"session"` (it names none: the run uses the
    /// arm the session holds, the page's).
    pub arm_source: &'static str,
    /// The `[controller]` table as written (numbers in the file's `angles` unit), with its
    /// `kind` (`"none"` when the file has no controller).
    pub controller: Value,
    /// The file's `angles`: `"rad"` (the default) or `"deg"`.
    pub angles: String,
    /// The wall or floor, `null` without one.
    pub wall: Option<WallMsg>,
    /// The state at `t = 0`.
    pub initial: InitialMsg,
    /// Simulated duration (s) and step (s).
    pub duration: f64,
    /// Integrator step (s).
    pub dt: f64,
}

/// Answer `describe`: the `scenario` message, or an `error` saying why the scenario does
/// not run (the same message `run` would give).
pub fn describe(text: &str, session_arm: &Arm, id: Option<Value>) -> String {
    let sc = match crate::inputs::parsed_scenario(text, session_arm) {
        Ok(s) => s,
        Err(e) => return error_json(id, e),
    };
    // It parsed as a scenario, so it is a TOML table; read what the file wrote.
    let raw: toml::Table = text.parse().unwrap_or_default();
    let mut controller = raw
        .get("controller")
        .and_then(|c| serde_json::to_value(c).ok())
        .filter(Value::is_object)
        .unwrap_or_else(|| serde_json::json!({}));
    controller["kind"] = Value::from(sc.controller_kind.name());
    let angles = raw
        .get("angles")
        .and_then(toml::Value::as_str)
        .unwrap_or("rad")
        .to_string();
    let wall_table = raw.get("wall").and_then(toml::Value::as_table);
    let wall_number = |key: &str| {
        wall_table
            .and_then(|w| w.get(key))
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
            .unwrap_or(0.0)
    };
    let wall = sc.wall.map(|w| WallMsg {
        point: w.point(),
        normal: w.normal(),
        stiffness: wall_number("stiffness"),
        damping: wall_number("damping"),
        friction: wall_number("friction"),
    });
    to_json(&ScenarioMsg {
        kind: "scenario",
        id,
        name: sc.name,
        arm: crate::arm_json(&sc.arm),
        arm_source: if raw.contains_key("arm") {
            "scenario"
        } else {
            "session"
        },
        controller,
        angles,
        wall,
        initial: InitialMsg {
            q: sc.initial.q,
            qd: sc.initial.qd,
        },
        duration: sc.config.duration,
        dt: sc.config.dt,
    })
}
