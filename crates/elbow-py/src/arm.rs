//! `elbow.Arm`: a validated arm, built from keyword arguments, an arm file (TOML), or a preset.
//!
//! Arm files are read by the command's own reader (`elbow_scenario::parse_arm`: same keys,
//! defaults, unknown keys rejected, errors as `NAME:LINE:COL: message`).

use crate::value_error;
use elbow::{Arm, Inertia, Link};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// A link from the file's or the keywords' values: `com` defaults to `l/2`; the inertia is
/// `inertia` (about the centre of mass) or `joint_inertia` (about the joint), at most one of
/// them, default `m l²/12` about the centre of mass (a uniform rod), as in the arm file format.
fn link_from(
    name: &str,
    mass: f64,
    length: f64,
    com: Option<f64>,
    inertia: Option<f64>,
    joint_inertia: Option<f64>,
) -> PyResult<Link> {
    let rod = Link::uniform_rod(mass, length);
    let inertia = match (inertia, joint_inertia) {
        (Some(_), Some(_)) => {
            return Err(value_error(format!(
                "{name}: give inertia (about the centre of mass) or joint_inertia (about the joint), not both"
            )))
        }
        (Some(i), None) => Inertia::AboutCom(i),
        (None, Some(j)) => Inertia::AboutJoint(j),
        (None, None) => rod.inertia,
    };
    Ok(Link {
        mass,
        length,
        com: com.unwrap_or(rod.com),
        inertia,
    })
}

/// The arm-wide parameters beyond the links, as the keywords give them.
struct Extras {
    friction: [f64; 2],
    torque_limit: Option<[f64; 2]>,
    actuated: [bool; 2],
    coulomb: [f64; 2],
    coulomb_speed: f64,
    coulomb_time: f64,
    rotor_inertia: [f64; 2],
    gear_ratio: [f64; 2],
}

fn build(l1: Link, l2: Link, g: f64, x: &Extras) -> elbow::Result<Arm> {
    Arm::new(l1, l2, g)?
        .with_friction(x.friction)?
        .with_torque_limits(x.torque_limit)?
        .with_actuated(x.actuated)?
        .with_coulomb(x.coulomb, x.coulomb_speed)?
        .with_rotors(x.rotor_inertia, x.gear_ratio)?
        .with_coulomb_time(x.coulomb_time)
}

/// Parse an arm file's `text` with the CLI's own reader; `name` prefixes every message
/// (`NAME:LINE:COL: message`).
pub fn parse_arm(name: &str, text: &str) -> Result<Arm, String> {
    elbow_scenario::parse_arm(name, text).map_err(|e| e.to_string())
}

/// A float as TOML writes it and reads back bit for bit (`1.0`, `0.08333333333333333`, `inf`).
fn toml_float(v: f64) -> String {
    format!("{v:?}")
}

/// Parameters of a planar two-link revolute arm (SI units), validated when built.
///
/// `Arm(link1=None, link2=None, gravity=9.81, friction=(0, 0), torque_limit=None,
/// actuated=(True, True), coulomb=(0, 0), coulomb_speed=0.01, rotor_inertia=(0, 0),
/// gear_ratio=(1, 1))`: each link is a dict with `mass` (kg, > 0), `length` (m, > 0), and
/// optional `com` (m from the link's own joint, default `length/2`, may exceed the length) and
/// either `inertia` (kg·m² about the centre of mass, default `mass·length²/12`) or
/// `joint_inertia` (kg·m² about the joint); `gravity` (m/s², ≥ 0, along −y); `friction`
/// viscous joint coefficients (N·m·s/rad); `torque_limit` symmetric joint torque limits (N·m)
/// or None; `actuated` which joints have a motor; `coulomb` the Coulomb friction sizes `c`
/// (N·m) of `c (2/π) atan(q̇ / coulomb_speed)`; `rotor_inertia` (kg·m²) and `gear_ratio`
/// (signed) of motor rotors (`M11 += n1² Ir1 + Ir2`, `M12 += n2 Ir2`, `M22 += n2² Ir2`).
/// Omitted links are uniform 1 kg, 1 m rods. Also `Arm.from_toml`, `Arm.from_file`,
/// `Arm.preset`.
#[pyclass(frozen, name = "Arm", module = "elbow")]
#[derive(Clone)]
pub struct PyArm {
    /// The library's arm.
    pub inner: Arm,
}

fn link_from_dict(name: &str, d: Option<&Bound<'_, PyAny>>) -> PyResult<Link> {
    let Some(d) = d else {
        return Ok(Link::uniform_rod(1.0, 1.0));
    };
    let d = d.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name} must be a dict with keys mass, length, com, inertia or joint_inertia"
        ))
    })?;
    let mut vals: [Option<f64>; 5] = [None; 5];
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let slot = match key.as_str() {
            "mass" => 0,
            "length" => 1,
            "com" => 2,
            "inertia" => 3,
            "joint_inertia" => 4,
            other => {
                return Err(value_error(format!(
                    "{name}: unknown key '{other}', expected one of mass, length, com, inertia, joint_inertia"
                )))
            }
        };
        vals[slot] = Some(
            v.extract::<f64>()
                .map_err(|_| PyTypeError::new_err(format!("{name}.{key} must be a number")))?,
        );
    }
    let need = |i: usize, key: &str| {
        vals[i].ok_or_else(|| value_error(format!("{name}: missing key '{key}'")))
    };
    link_from(
        name,
        need(0, "mass")?,
        need(1, "length")?,
        vals[2],
        vals[3],
        vals[4],
    )
}

fn link_dict<'py>(py: Python<'py>, l: &Link) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mass", l.mass)?;
    d.set_item("length", l.length)?;
    d.set_item("com", l.com)?;
    d.set_item(l.inertia.key(), l.inertia.value())?;
    Ok(d)
}

fn py_float_repr(v: f64) -> String {
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    format!("{v:?}")
}

#[pymethods]
impl PyArm {
    #[new]
    #[pyo3(signature = (link1=None, link2=None, gravity=9.81, friction=(0.0, 0.0), torque_limit=None,
                        actuated=(true, true), coulomb=(0.0, 0.0), coulomb_speed=Arm::DEFAULT_COULOMB_SPEED,
                        rotor_inertia=(0.0, 0.0), gear_ratio=(1.0, 1.0), coulomb_time=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        link1: Option<&Bound<'_, PyAny>>,
        link2: Option<&Bound<'_, PyAny>>,
        gravity: f64,
        friction: (f64, f64),
        torque_limit: Option<(f64, f64)>,
        actuated: (bool, bool),
        coulomb: (f64, f64),
        coulomb_speed: f64,
        rotor_inertia: (f64, f64),
        gear_ratio: (f64, f64),
        coulomb_time: f64,
    ) -> PyResult<PyArm> {
        let l1 = link_from_dict("link1", link1)?;
        let l2 = link_from_dict("link2", link2)?;
        let pair = |p: (f64, f64)| [p.0, p.1];
        let extras = Extras {
            friction: pair(friction),
            torque_limit: torque_limit.map(pair),
            actuated: [actuated.0, actuated.1],
            coulomb: pair(coulomb),
            coulomb_speed,
            coulomb_time,
            rotor_inertia: pair(rotor_inertia),
            gear_ratio: pair(gear_ratio),
        };
        let inner = build(l1, l2, gravity, &extras).map_err(value_error)?;
        Ok(PyArm { inner })
    }

    /// Parse an arm file's text (the CLI's `--arm FILE` format). `name` prefixes error
    /// messages, which point at `LINE:COL`. Raises ValueError for bad TOML, unknown keys or
    /// invalid parameters.
    #[staticmethod]
    #[pyo3(signature = (text, name="<string>"))]
    fn from_toml(text: &str, name: &str) -> PyResult<PyArm> {
        parse_arm(name, text)
            .map(|inner| PyArm { inner })
            .map_err(value_error)
    }

    /// Read an arm file (TOML) as `elbow --arm FILE` reads it (at most 8 MiB). Raises
    /// ValueError with the command's message: `PATH:LINE:COL: ...` for a bad file, `cannot
    /// read PATH: ...` for one that is missing, unreadable, a folder or too large.
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<PyArm> {
        let text = crate::simulation::read_text(&path)?;
        parse_arm(&path.display().to_string(), &text)
            .map(|inner| PyArm { inner })
            .map_err(value_error)
    }

    /// A built-in arm: `"default"` (two uniform 1 kg, 1 m rods, g = 9.81), `"spong"` (Drake's
    /// acrobot), `"gymnasium"` (Gymnasium's Acrobot-v1 links, g = 9.8), `"dfki-acrobot"` and
    /// `"dfki-pendubot"` (the RealAIGym leaderboard's arms, in elbow's angles: hanging is
    /// `q1 = −π/2`).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<PyArm> {
        Arm::preset_named(name)
            .map(|inner| PyArm { inner })
            .ok_or_else(|| {
                value_error(format!(
                    "unknown preset '{name}' (presets: {})",
                    Arm::PRESET_NAMES.join(", ")
                ))
            })
    }

    /// The names `Arm.preset` accepts.
    #[staticmethod]
    fn presets() -> Vec<&'static str> {
        Arm::PRESET_NAMES.to_vec()
    }

    /// Link 1 (base to elbow): dict of mass (kg), length (m), com (m), and inertia (kg·m²,
    /// about the centre of mass) or joint_inertia (about the joint), whichever it was given.
    #[getter]
    fn link1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        link_dict(py, self.inner.link1())
    }
    /// Link 2 (elbow to tip): dict as for `link1`.
    #[getter]
    fn link2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        link_dict(py, self.inner.link2())
    }
    /// Gravitational acceleration g (m/s²), acting along −y.
    #[getter]
    fn gravity(&self) -> f64 {
        self.inner.gravity()
    }
    /// Viscous joint friction coefficients (N·m·s/rad).
    #[getter]
    fn friction(&self) -> (f64, f64) {
        let f = self.inner.friction();
        (f[0], f[1])
    }
    /// Which joints have a motor, e.g. (False, True) for an acrobot.
    #[getter]
    fn actuated(&self) -> (bool, bool) {
        let a = self.inner.actuated();
        (a[0], a[1])
    }
    /// Coulomb friction sizes c (N·m) of `c (2/π) atan(q̇ / coulomb_speed)`.
    #[getter]
    fn coulomb(&self) -> (f64, f64) {
        let c = self.inner.coulomb();
        (c[0], c[1])
    }
    /// The Coulomb speed scale v (rad/s).
    #[getter]
    fn coulomb_speed(&self) -> f64 {
        self.inner.coulomb_speed()
    }
    /// The Coulomb time κ (s) of `c (2/π) atan(q̇ / (coulomb_speed + κ |q̈|))`.
    #[getter]
    fn coulomb_time(&self) -> f64 {
        self.inner.coulomb_time()
    }
    /// Rotor inertias Ir (kg·m²).
    #[getter]
    fn rotor_inertia(&self) -> (f64, f64) {
        let r = self.inner.rotor_inertia();
        (r[0], r[1])
    }
    /// Gear ratios n of the rotors (signed).
    #[getter]
    fn gear_ratio(&self) -> (f64, f64) {
        let n = self.inner.gear_ratio();
        (n[0], n[1])
    }
    /// Symmetric joint torque limits (N·m), or None.
    #[getter]
    fn torque_limit(&self) -> Option<(f64, f64)> {
        self.inner.torque_limit().map(|t| (t[0], t[1]))
    }
    /// Link lengths (l1, l2) (m).
    #[getter]
    fn lengths(&self) -> (f64, f64) {
        let l = self.inner.lengths();
        (l[0], l[1])
    }
    /// Outer workspace radius l1 + l2 (m).
    #[getter]
    fn reach(&self) -> f64 {
        self.inner.reach()
    }
    /// Inner workspace radius |l1 − l2| (m).
    #[getter]
    fn inner_reach(&self) -> f64 {
        self.inner.inner_reach()
    }

    /// The arm as an arm file (TOML) that `Arm.from_toml` reads back to an equal arm. Keys
    /// at their defaults (no Coulomb friction, no rotors, both joints driven) are left out.
    fn to_toml(&self) -> String {
        let a = &self.inner;
        let pair = |v: [f64; 2]| format!("[{}, {}]", toml_float(v[0]), toml_float(v[1]));
        let mut s = format!("gravity = {}\n", toml_float(a.gravity()));
        s += &format!("friction = {}\n", pair(a.friction()));
        if let Some(t) = a.torque_limit() {
            s += &format!("torque_limit = {}\n", pair(t));
        }
        if a.actuated() != [true, true] {
            let [x, y] = a.actuated();
            s += &format!("actuated = [{x}, {y}]\n");
        }
        if a.has_coulomb() || a.coulomb_speed() != Arm::DEFAULT_COULOMB_SPEED {
            s += &format!("coulomb = {}\n", pair(a.coulomb()));
            s += &format!("coulomb_speed = {}\n", toml_float(a.coulomb_speed()));
        }
        if a.coulomb_time() != 0.0 {
            s += &format!("coulomb_time = {}\n", toml_float(a.coulomb_time()));
        }
        if a.rotor_inertia() != [0.0, 0.0] || a.gear_ratio() != [1.0, 1.0] {
            s += &format!("rotor_inertia = {}\n", pair(a.rotor_inertia()));
            s += &format!("gear_ratio = {}\n", pair(a.gear_ratio()));
        }
        for (name, l) in [("link1", a.link1()), ("link2", a.link2())] {
            s += &format!(
                "\n[{name}]\nmass = {}\nlength = {}\ncom = {}\n{} = {}\n",
                toml_float(l.mass),
                toml_float(l.length),
                toml_float(l.com),
                l.inertia.key(),
                toml_float(l.inertia.value())
            );
        }
        s
    }

    fn __repr__(&self) -> String {
        let a = &self.inner;
        let link = |l: &Link| {
            format!(
                "{{'mass': {}, 'length': {}, 'com': {}, '{}': {}}}",
                py_float_repr(l.mass),
                py_float_repr(l.length),
                py_float_repr(l.com),
                l.inertia.key(),
                py_float_repr(l.inertia.value())
            )
        };
        let pair = |v: [f64; 2]| format!("({}, {})", py_float_repr(v[0]), py_float_repr(v[1]));
        let t = a.torque_limit().map_or("None".into(), pair);
        let mut extra = String::new();
        if a.actuated() != [true, true] {
            let py_bool = |b: bool| if b { "True" } else { "False" };
            let [x, y] = a.actuated();
            extra += &format!(", actuated=({}, {})", py_bool(x), py_bool(y));
        }
        if a.has_coulomb() || a.coulomb_speed() != Arm::DEFAULT_COULOMB_SPEED {
            extra += &format!(
                ", coulomb={}, coulomb_speed={}",
                pair(a.coulomb()),
                py_float_repr(a.coulomb_speed())
            );
        }
        if a.coulomb_time() != 0.0 {
            extra += &format!(", coulomb_time={}", py_float_repr(a.coulomb_time()));
        }
        if a.rotor_inertia() != [0.0, 0.0] || a.gear_ratio() != [1.0, 1.0] {
            extra += &format!(
                ", rotor_inertia={}, gear_ratio={}",
                pair(a.rotor_inertia()),
                pair(a.gear_ratio())
            );
        }
        format!(
            "Arm(link1={}, link2={}, gravity={}, friction={}, torque_limit={t}{extra})",
            link(a.link1()),
            link(a.link2()),
            py_float_repr(a.gravity()),
            pair(a.friction()),
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<PyArm>() {
            Ok(o) => o.get().inner == self.inner,
            Err(_) => false,
        }
    }

    /// Pickling (e.g. to send an arm to Dask workers): rebuilt from `to_toml()`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let ctor = slf.get_type().getattr("from_toml")?;
        let args = PyTuple::new(py, [slf.get().to_toml()])?;
        Ok((ctor, args))
    }
}
