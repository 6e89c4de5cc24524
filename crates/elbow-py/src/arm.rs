//! `elbow.Arm`: a validated arm, built from keyword arguments, an arm file (TOML), or a preset.
//!
//! Arm files are read by the command's own reader (`elbow_scenario::parse_arm`: same keys,
//! defaults, unknown keys rejected, errors as `NAME:LINE:COL: message`).

use crate::value_error;
use elbow::{Arm, Link};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// A link from the file's or the keywords' values: `com` defaults to `l/2`, `inertia` to
/// `m l²/12` (a uniform rod), as in the arm file format.
fn link_from(mass: f64, length: f64, com: Option<f64>, inertia: Option<f64>) -> Link {
    let rod = Link::uniform_rod(mass, length);
    Link {
        mass,
        length,
        com: com.unwrap_or(rod.com),
        inertia: inertia.unwrap_or(rod.inertia),
    }
}

fn build(
    l1: Link,
    l2: Link,
    g: f64,
    friction: Option<[f64; 2]>,
    limit: Option<[f64; 2]>,
) -> elbow::Result<Arm> {
    Arm::new(l1, l2, g)
        .and_then(|a| match friction {
            Some(f) => a.with_friction(f),
            None => Ok(a),
        })
        .and_then(|a| a.with_torque_limits(limit))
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
/// `Arm(link1=None, link2=None, gravity=9.81, friction=(0, 0), torque_limit=None)`: each link is
/// a dict with `mass` (kg, > 0), `length` (m, > 0), and optional `com` (m from the link's own
/// joint, default `length/2`) and `inertia` (kg·m² about the centre of mass, default
/// `mass·length²/12`); `gravity` (m/s², ≥ 0, along −y); `friction` viscous joint coefficients
/// (N·m·s/rad); `torque_limit` symmetric joint torque limits (N·m) or None. Omitted links are
/// uniform 1 kg, 1 m rods. Also `Arm.from_toml`, `Arm.from_file`, `Arm.preset`.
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
            "{name} must be a dict with keys mass, length, com, inertia"
        ))
    })?;
    let mut vals: [Option<f64>; 4] = [None; 4];
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let slot = match key.as_str() {
            "mass" => 0,
            "length" => 1,
            "com" => 2,
            "inertia" => 3,
            other => {
                return Err(value_error(format!(
                    "{name}: unknown key '{other}', expected one of mass, length, com, inertia"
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
    Ok(link_from(
        need(0, "mass")?,
        need(1, "length")?,
        vals[2],
        vals[3],
    ))
}

fn link_dict<'py>(py: Python<'py>, l: &Link) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mass", l.mass)?;
    d.set_item("length", l.length)?;
    d.set_item("com", l.com)?;
    d.set_item("inertia", l.inertia)?;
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
    #[pyo3(signature = (link1=None, link2=None, gravity=9.81, friction=(0.0, 0.0), torque_limit=None))]
    fn new(
        link1: Option<&Bound<'_, PyAny>>,
        link2: Option<&Bound<'_, PyAny>>,
        gravity: f64,
        friction: (f64, f64),
        torque_limit: Option<(f64, f64)>,
    ) -> PyResult<PyArm> {
        let l1 = link_from_dict("link1", link1)?;
        let l2 = link_from_dict("link2", link2)?;
        let inner = build(
            l1,
            l2,
            gravity,
            Some([friction.0, friction.1]),
            torque_limit.map(|t| [t.0, t.1]),
        )
        .map_err(value_error)?;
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
    /// acrobot), `"gymnasium"` (Gymnasium's Acrobot-v1 links, g = 9.8).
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

    /// Link 1 (base to elbow): dict of mass (kg), length (m), com (m), inertia (kg·m²).
    #[getter]
    fn link1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        link_dict(py, self.inner.link1())
    }
    /// Link 2 (elbow to tip): dict of mass (kg), length (m), com (m), inertia (kg·m²).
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

    /// The arm as an arm file (TOML) that `Arm.from_toml` reads back to an equal arm.
    fn to_toml(&self) -> String {
        let a = &self.inner;
        let mut s = format!("gravity = {}\n", toml_float(a.gravity()));
        let f = a.friction();
        s += &format!("friction = [{}, {}]\n", toml_float(f[0]), toml_float(f[1]));
        if let Some(t) = a.torque_limit() {
            s += &format!(
                "torque_limit = [{}, {}]\n",
                toml_float(t[0]),
                toml_float(t[1])
            );
        }
        for (name, l) in [("link1", a.link1()), ("link2", a.link2())] {
            s += &format!(
                "\n[{name}]\nmass = {}\nlength = {}\ncom = {}\ninertia = {}\n",
                toml_float(l.mass),
                toml_float(l.length),
                toml_float(l.com),
                toml_float(l.inertia)
            );
        }
        s
    }

    fn __repr__(&self) -> String {
        let a = &self.inner;
        let link = |l: &Link| {
            format!(
                "{{'mass': {}, 'length': {}, 'com': {}, 'inertia': {}}}",
                py_float_repr(l.mass),
                py_float_repr(l.length),
                py_float_repr(l.com),
                py_float_repr(l.inertia)
            )
        };
        let f = a.friction();
        let t = match a.torque_limit() {
            Some(t) => format!("({}, {})", py_float_repr(t[0]), py_float_repr(t[1])),
            None => "None".into(),
        };
        format!(
            "Arm(link1={}, link2={}, gravity={}, friction=({}, {}), torque_limit={t})",
            link(a.link1()),
            link(a.link2()),
            py_float_repr(a.gravity()),
            py_float_repr(f[0]),
            py_float_repr(f[1]),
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
