//! The library's per-state functions, vectorised over leading array axes.
//!
//! Each input is an array-like of shape `(..., 2)` (converted to float64; any layout or
//! strides); the leading shapes broadcast as in NumPy. Each output is a new C-contiguous
//! array of shape `lead + out`. The loop runs with the GIL released, split over threads
//! (rayon) above [`PARALLEL_MIN`] states; forward dynamics goes through
//! [`elbow::batch::forward_dynamics`] (SIMD), everything else through the scalar closed forms.
//!
//! Errors: the first bad row (in C order) raises `ValueError` with the library's message,
//! followed by ` (at index (i, j))` when the input has leading axes. Inputs that are not real
//! numbers raise `TypeError`; sizes are checked before allocating (`ValueError` when a
//! size overflows, `MemoryError` when the memory is refused); an input that another thread
//! is writing raises `RuntimeError`.

use crate::arm::PyArm;
use crate::parallel;
use crate::value_error;
use elbow::batch::Batch;
use elbow::{Error, Vec2};
use numpy::ndarray::{ArrayD, ArrayViewD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyMemoryError, PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use rayon::prelude::*;
use std::borrow::Cow;

/// An input as Python passes it: an array-like of real numbers (see [`input`]).
pub(crate) type In<'py> = Bound<'py, PyAny>;

/// The error for an array that another thread is writing (a vector env being stepped there):
/// NumPy arrays shared between threads are read here only while nobody writes them.
pub(crate) fn busy(name: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "{name} is in use by another thread (an env being stepped there?): use an env and \
         its arrays from one thread at a time"
    ))
}

/// Input `name` as a float64 array to read: a float64 array as it is (any strides), any
/// other array-like through `numpy.asarray` and then float64. Only real numbers are taken
/// (NumPy dtype kinds float, integer, unsigned, bool): strings, bytes, complex numbers,
/// dates and objects raise TypeError rather than being converted silently.
pub(crate) fn input<'py>(
    name: &str,
    ob: &Bound<'py, PyAny>,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let array = match ob.cast::<PyArrayDyn<f64>>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let a = ob.py().import("numpy")?.call_method1("asarray", (ob,))?;
            let dtype = a.getattr("dtype")?;
            let kind: String = dtype.getattr("kind")?.extract()?;
            if !matches!(kind.as_str(), "f" | "i" | "u" | "b") && !real_objects(&a)? {
                return Err(PyTypeError::new_err(format!(
                    "{name} must hold real numbers, got an array of dtype {}",
                    dtype.str()?
                )));
            }
            a.call_method1("astype", ("float64",))?
                .cast_into::<PyArrayDyn<f64>>()?
        }
    };
    array.try_readonly().map_err(|_| busy(name))
}

/// Whether `a` is an object array of real numbers only (Python ints beyond 64 bits,
/// fractions, decimals): NumPy gives those dtype `object`, and they convert to float64.
fn real_objects(a: &Bound<'_, PyAny>) -> PyResult<bool> {
    if a.getattr("dtype")?.getattr("kind")?.extract::<String>()? != "O" {
        return Ok(false);
    }
    let real = a.py().import("numbers")?.getattr("Real")?;
    for x in a.getattr("flat")?.try_iter()? {
        if !x?.is_instance(&real)? {
            return Ok(false);
        }
    }
    Ok(true)
}

/// `count` elements of `T` as one zeroed buffer, or MemoryError (as NumPy raises it) when
/// the memory cannot be had: a failed allocation must not abort the interpreter.
pub(crate) fn try_zeroed<T: Clone + Default>(count: usize, what: &str) -> PyResult<Vec<T>> {
    let mut v = Vec::new();
    if v.try_reserve_exact(count).is_err() {
        let gib = count as f64 * std::mem::size_of::<T>() as f64 / (1u64 << 30) as f64;
        return Err(PyMemoryError::new_err(format!(
            "unable to allocate {gib:.1} GiB for {what}"
        )));
    }
    v.resize(count, T::default());
    Ok(v)
}

/// The number of elements of an array of `shape`, or ValueError when it overflows `isize`
/// (NumPy's and ndarray's limit on an array's size).
pub(crate) fn checked_size(shape: &[usize]) -> PyResult<usize> {
    shape
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .filter(|&n| isize::try_from(n).is_ok())
        .ok_or_else(|| value_error(format!("shape {} is too large", shape_str(shape))))
}
/// The error of flat row `i` of a batch of leading shape `lead`: the library's message,
/// with the row's index when batched.
pub(crate) fn row_error(lead: &[usize], i: usize, e: &Error) -> PyErr {
    if lead.is_empty() {
        return value_error(e);
    }
    let mut idx = vec![0; lead.len()];
    let mut r = i;
    for (d, slot) in lead.iter().zip(idx.iter_mut()).rev() {
        *slot = r % d;
        r /= d;
    }
    value_error(format!("{e} (at index {})", shape_str(&idx)))
}

/// An output array.
pub(crate) type Out<'py> = Bound<'py, PyArrayDyn<f64>>;

/// Inputs of at least this many states are split over the thread pool.
pub const PARALLEL_MIN: usize = 1 << 14;
/// States per parallel task.
pub(crate) const CHUNK: usize = 4096;
/// Outputs of at least this many elements (256 KiB) are made by `numpy.empty`.
const LARGE_OUTPUT: usize = 1 << 15;
/// `numpy.empty`, looked up once.
static NUMPY_EMPTY: pyo3::sync::PyOnceLock<Py<PyAny>> = pyo3::sync::PyOnceLock::new();
/// States per batch call of forward dynamics: its eight arrays (64 KiB) stay in L1/L2.
const FD_CHUNK: usize = 1024;

/// Inputs brought to one broadcast leading shape, each as `n × 2` contiguous values.
pub(crate) struct Prepared<'a> {
    lead: Vec<usize>,
    n: usize,
    names: Vec<&'static str>,
    data: Vec<Cow<'a, [f64]>>,
}

pub(crate) fn shape_str(s: &[usize]) -> String {
    match s.len() {
        1 => format!("({},)", s[0]),
        _ => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

impl<'a> Prepared<'a> {
    pub(crate) fn new(
        inputs: &[(&'static str, &'a ArrayViewD<'a, f64>)],
    ) -> PyResult<Prepared<'a>> {
        let mut lead: Vec<usize> = Vec::new();
        for (name, v) in inputs {
            let s = v.shape();
            if s.last() != Some(&2) {
                return Err(value_error(format!(
                    "{name} must have shape (..., 2), got {}",
                    shape_str(s)
                )));
            }
            let l = &s[..s.len() - 1];
            // NumPy broadcasting, aligned on the right.
            let k = lead.len().max(l.len());
            let mut out = vec![1; k];
            for (i, o) in out.iter_mut().enumerate() {
                let a = (i + lead.len())
                    .checked_sub(k)
                    .map(|j| lead[j])
                    .unwrap_or(1);
                let b = (i + l.len()).checked_sub(k).map(|j| l[j]).unwrap_or(1);
                *o = if a == b || b == 1 {
                    a
                } else if a == 1 {
                    b
                } else {
                    let shapes: Vec<String> = inputs
                        .iter()
                        .map(|(n, v)| format!("{n} {}", shape_str(v.shape())))
                        .collect();
                    return Err(value_error(format!(
                        "shapes do not broadcast: {}",
                        shapes.join(", ")
                    )));
                };
            }
            lead = out;
        }
        let mut full = lead.clone();
        full.push(2);
        // Sizes checked before anything is allocated (a broadcasting slip such as (N, 1, 2)
        // against (N, 2) asks for N² rows): ValueError on overflow, MemoryError if refused.
        let n = checked_size(&lead)?;
        checked_size(&full)?;
        let mut data = Vec::with_capacity(inputs.len());
        for (_, v) in inputs {
            let b = v
                .broadcast(IxDyn(&full))
                .ok_or_else(|| value_error("shapes do not broadcast"))?;
            data.push(match b.to_slice() {
                Some(s) => Cow::Borrowed(s),
                None => {
                    let what = format!("the broadcast input of shape {}", shape_str(&full));
                    let mut copy = try_zeroed::<f64>(2 * n, &what)?;
                    for (c, x) in copy.iter_mut().zip(b.iter()) {
                        *c = *x;
                    }
                    Cow::Owned(copy)
                }
            });
        }
        Ok(Prepared {
            lead,
            n,
            names: inputs.iter().map(|(n, _)| *n).collect(),
            data,
        })
    }

    #[inline]
    fn get(&self, k: usize, i: usize) -> Vec2 {
        [self.data[k][2 * i], self.data[k][2 * i + 1]]
    }

    /// Row `i`'s inputs, checked finite (the library's [`Error::NonFinite`] otherwise).
    #[inline]
    fn row(&self, i: usize) -> Result<[Vec2; 3], Error> {
        let mut x = [[0.0; 2]; 3];
        for (k, slot) in x.iter_mut().enumerate().take(self.data.len()) {
            let v = self.get(k, i);
            if !(v[0].is_finite() && v[1].is_finite()) {
                return Err(Error::NonFinite {
                    what: self.names[k],
                    value: v,
                });
            }
            *slot = v;
        }
        Ok(x)
    }

    /// The error message for row `i`: the library's, with the row's index when batched.
    fn error(&self, i: usize, e: &Error) -> PyErr {
        row_error(&self.lead, i, e)
    }

    /// `f(row)` for every row into a new array of shape `lead + dims` (`W` values per row,
    /// `dims` their shape), GIL released, threads above the threshold.
    pub(crate) fn run<'py, const W: usize, F>(
        &self,
        py: Python<'py>,
        dims: &[usize],
        f: F,
    ) -> PyResult<Out<'py>>
    where
        F: Fn(&[Vec2; 3]) -> Result<[f64; W], Error> + Sync,
    {
        let out = self.alloc(py, dims, W)?;
        {
            let mut guard = out.try_readwrite().map_err(|_| busy("the output"))?;
            let buf = guard.as_slice_mut().map_err(value_error)?;
            let n = self.n;
            let err = py.detach(|| {
                let chunk = |start: usize, buf: &mut [f64]| -> Option<(usize, Error)> {
                    for (j, o) in buf.chunks_exact_mut(W).enumerate() {
                        let i = start + j;
                        match self.row(i).and_then(|x| f(&x)) {
                            Ok(v) => o.copy_from_slice(&v),
                            Err(e) => return Some((i, e)),
                        }
                    }
                    None
                };
                if n < PARALLEL_MIN {
                    chunk(0, buf)
                } else {
                    parallel::install(|| {
                        buf.par_chunks_mut(CHUNK * W)
                            .enumerate()
                            .filter_map(|(c, buf)| chunk(c * CHUNK, buf))
                            .min_by_key(|(i, _)| *i)
                    })
                }
            });
            if let Some((i, e)) = err {
                return Err(self.error(i, &e));
            }
        }
        Ok(out)
    }

    /// A new float64 array of shape `lead + dims` (`width` values per row) to fill whole.
    /// A large one by `numpy.empty`, as NumPy's outputs (untouched pages marked for huge
    /// pages, faulted in by the filling threads; no zeroing pass; NumPy's MemoryError), a
    /// small one a zeroed buffer. ValueError when the size overflows.
    fn alloc<'py>(&self, py: Python<'py>, dims: &[usize], width: usize) -> PyResult<Out<'py>> {
        debug_assert_eq!(dims.iter().product::<usize>(), width);
        let mut shape = self.lead.clone();
        shape.extend_from_slice(dims);
        let count = checked_size(&shape)?;
        if count > isize::MAX as usize / std::mem::size_of::<f64>() {
            return Err(value_error(format!(
                "shape {} is too large",
                shape_str(&shape)
            )));
        }
        if count < LARGE_OUTPUT {
            let buf = try_zeroed::<f64>(count, "an output")?;
            let a = ArrayD::from_shape_vec(IxDyn(&shape), buf).map_err(value_error)?;
            return Ok(a.into_pyarray(py));
        }
        let empty = NUMPY_EMPTY.get_or_try_init(py, || {
            py.import("numpy")?.getattr("empty").map(Bound::unbind)
        })?;
        let shape = pyo3::types::PyTuple::new(py, &shape)?;
        Ok(empty
            .bind(py)
            .call1((shape,))?
            .cast_into::<PyArrayDyn<f64>>()?)
    }

    /// `f(row)` for every row into two new arrays, `lead + da` (`A` values per row) and
    /// `lead + db` (`B`): both allocated once and filled in one pass over the rows, each
    /// value written where it stays (no copies afterwards), as [`Prepared::run`].
    fn run2<'py, const A: usize, const B: usize, F>(
        &self,
        py: Python<'py>,
        (da, db): (&[usize], &[usize]),
        f: F,
    ) -> PyResult<(Out<'py>, Out<'py>)>
    where
        F: Fn(&[Vec2; 3]) -> Result<([f64; A], [f64; B]), Error> + Sync,
    {
        let (a, b) = (self.alloc(py, da, A)?, self.alloc(py, db, B)?);
        {
            let mut ga = a.try_readwrite().map_err(|_| busy("the output"))?;
            let mut gb = b.try_readwrite().map_err(|_| busy("the output"))?;
            let out_a = ga.as_slice_mut().map_err(value_error)?;
            let out_b = gb.as_slice_mut().map_err(value_error)?;
            let n = self.n;
            let err = py.detach(|| {
                let chunk =
                    |start: usize, ba: &mut [f64], bb: &mut [f64]| -> Option<(usize, Error)> {
                        let rows = ba.chunks_exact_mut(A).zip(bb.chunks_exact_mut(B));
                        for (j, (oa, ob)) in rows.enumerate() {
                            let i = start + j;
                            match self.row(i).and_then(|x| f(&x)) {
                                Ok((va, vb)) => {
                                    oa.copy_from_slice(&va);
                                    ob.copy_from_slice(&vb);
                                }
                                Err(e) => return Some((i, e)),
                            }
                        }
                        None
                    };
                if n < PARALLEL_MIN {
                    chunk(0, out_a, out_b)
                } else {
                    parallel::install(|| {
                        (
                            out_a.par_chunks_mut(CHUNK * A),
                            out_b.par_chunks_mut(CHUNK * B),
                        )
                            .into_par_iter()
                            .enumerate()
                            .filter_map(|(c, (ba, bb))| chunk(c * CHUNK, ba, bb))
                            .min_by_key(|(i, _)| *i)
                    })
                }
            });
            if let Some((i, e)) = err {
                return Err(self.error(i, &e));
            }
        }
        Ok((a, b))
    }
}

fn flat2(m: elbow::Mat2) -> [f64; 4] {
    [m.0[0][0], m.0[0][1], m.0[1][0], m.0[1][1]]
}

/// Forward kinematics: `(elbow, tip)` positions (m), each of shape `(..., 2)`.
///
/// `elbow = l1 (cos q1, sin q1)`, `tip = elbow + l2 (cos(q1+q2), sin(q1+q2))`; `q` (rad) of
/// shape `(..., 2)`, relative convention.
#[pyfunction]
fn forward_kinematics<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    q: In<'py>,
) -> PyResult<(Out<'py>, Out<'py>)> {
    let q = input("q", &q)?;
    let (arm, q) = (&arm.inner, q.as_array());
    let p = Prepared::new(&[("q", &q)])?;
    p.run2::<2, 2, _>(py, (&[2], &[2]), |x| {
        let pose = elbow::forward_kinematics(arm, x[0]);
        Ok((pose.elbow, pose.tip))
    })
}

/// Tip Jacobian `J = ∂tip/∂q` (m/rad), shape `(..., 2, 2)`, rows x and y.
#[pyfunction]
fn jacobian<'py>(py: Python<'py>, arm: PyRef<'_, PyArm>, q: In<'py>) -> PyResult<Out<'py>> {
    let q = input("q", &q)?;
    let (arm, q) = (&arm.inner, q.as_array());
    let p = Prepared::new(&[("q", &q)])?;
    p.run::<4, _>(py, &[2, 2], |x| Ok(flat2(elbow::jacobian(arm, x[0]))))
}

fn parse_branch(branch: &str) -> PyResult<elbow::ElbowBranch> {
    match branch {
        "up" => Ok(elbow::ElbowBranch::Up),
        "down" => Ok(elbow::ElbowBranch::Down),
        other => Err(value_error(format!(
            "branch must be 'up' or 'down', got '{other}'"
        ))),
    }
}

fn parse_errors(errors: &str) -> PyResult<bool> {
    match errors {
        "raise" => Ok(false),
        "nan" => Ok(true),
        other => Err(value_error(format!(
            "errors must be 'raise' or 'nan', got '{other}'"
        ))),
    }
}

/// With `errors="nan"`, an unreachable target gives NaN angles instead of an error.
fn nan_if_unreachable<const W: usize>(
    r: Result<[f64; W], Error>,
    nan: bool,
) -> Result<[f64; W], Error> {
    match r {
        Err(Error::Unreachable { .. } | Error::TargetAtBase) if nan => Ok([f64::NAN; W]),
        r => r,
    }
}

/// Inverse kinematics on one elbow branch: joint angles `q` (rad, each in (−π, π]) that put
/// the tip at `target` (m), shape `(..., 2)`.
///
/// `branch="up"|"down"` (on the workspace boundary both are the one solution). An unreachable
/// target raises ValueError, or with `errors="nan"` gives a NaN row.
#[pyfunction]
#[pyo3(signature = (arm, target, branch="up", errors="raise"))]
fn ik<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    target: In<'py>,
    branch: &str,
    errors: &str,
) -> PyResult<Out<'py>> {
    let (b, nan) = (parse_branch(branch)?, parse_errors(errors)?);
    let target = input("target", &target)?;
    let (arm, t) = (&arm.inner, target.as_array());
    let p = Prepared::new(&[("target", &t)])?;
    p.run::<2, _>(py, &[2], |x| {
        nan_if_unreachable(elbow::ik(arm, x[0], b), nan)
    })
}

/// Both inverse-kinematics solutions, shape `(..., 2, 2)`: `[..., 0, :]` the elbow-up and
/// `[..., 1, :]` the elbow-down joint angles (rad); equal on the workspace boundary.
/// Errors as for `ik`.
#[pyfunction]
#[pyo3(signature = (arm, target, errors="raise"))]
fn ik_all<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    target: In<'py>,
    errors: &str,
) -> PyResult<Out<'py>> {
    let nan = parse_errors(errors)?;
    let target = input("target", &target)?;
    let (arm, t) = (&arm.inner, target.as_array());
    let p = Prepared::new(&[("target", &t)])?;
    p.run::<4, _>(py, &[2, 2], |x| {
        nan_if_unreachable(
            elbow::ik_all(arm, x[0]).map(|s| {
                let s = s.as_slice();
                let (u, d) = (s[0].q, s[s.len() - 1].q);
                [u[0], u[1], d[0], d[1]]
            }),
            nan,
        )
    })
}

/// Joint torques (N·m) that hold pose `q` while the tip exerts `force` (N) on its
/// surroundings: `τ = Jᵀ F`, plus the gravity load `g(q)` when `with_gravity`.
#[pyfunction]
#[pyo3(signature = (arm, q, force, with_gravity=false))]
fn joint_torques<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    q: In<'py>,
    force: In<'py>,
    with_gravity: bool,
) -> PyResult<Out<'py>> {
    let q = input("q", &q)?;
    let force = input("force", &force)?;
    let (arm, q, f) = (&arm.inner, q.as_array(), force.as_array());
    let p = Prepared::new(&[("q", &q), ("force", &f)])?;
    p.run::<2, _>(py, &[2], |x| {
        elbow::statics::joint_torques(arm, x[0], x[1], with_gravity)
    })
}

/// Joint-space mass matrix `M(q)` (kg·m²), shape `(..., 2, 2)`.
#[pyfunction]
fn mass_matrix<'py>(py: Python<'py>, arm: PyRef<'_, PyArm>, q: In<'py>) -> PyResult<Out<'py>> {
    let q = input("q", &q)?;
    let (arm, q) = (&arm.inner, q.as_array());
    let p = Prepared::new(&[("q", &q)])?;
    p.run::<4, _>(py, &[2, 2], |x| {
        Ok(flat2(elbow::dynamics::mass_matrix(arm, x[0])))
    })
}

/// Coriolis and centrifugal torques `C(q, q̇) q̇` (N·m), shape `(..., 2)`.
#[pyfunction]
fn coriolis<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    q: In<'py>,
    qd: In<'py>,
) -> PyResult<Out<'py>> {
    let q = input("q", &q)?;
    let qd = input("qd", &qd)?;
    let (arm, q, qd) = (&arm.inner, q.as_array(), qd.as_array());
    let p = Prepared::new(&[("q", &q), ("qd", &qd)])?;
    p.run::<2, _>(py, &[2], |x| Ok(elbow::dynamics::coriolis(arm, x[0], x[1])))
}

/// Gravity torques `g(q)` (N·m), shape `(..., 2)`: what the joints must supply to hold `q`.
#[pyfunction]
fn gravity<'py>(py: Python<'py>, arm: PyRef<'_, PyArm>, q: In<'py>) -> PyResult<Out<'py>> {
    let q = input("q", &q)?;
    let (arm, q) = (&arm.inner, q.as_array());
    let p = Prepared::new(&[("q", &q)])?;
    p.run::<2, _>(py, &[2], |x| Ok(elbow::dynamics::gravity(arm, x[0])))
}

/// Reusable buffers of one batch chunk (struct of arrays).
struct FdScratch {
    x: Batch,
    t1: Vec<f64>,
    t2: Vec<f64>,
    a1: Vec<f64>,
    a2: Vec<f64>,
}

impl FdScratch {
    fn new() -> FdScratch {
        FdScratch {
            x: Batch::zeros(0),
            t1: Vec::new(),
            t2: Vec::new(),
            a1: Vec::new(),
            a2: Vec::new(),
        }
    }

    /// Forward dynamics of rows `start..start + buf.len() / 2` of `p` (inputs q, qd, tau)
    /// into `buf` (`q̈1, q̈2` per row), through the batch code; the first bad row's index
    /// and error otherwise.
    fn forward_dynamics(
        &mut self,
        arm: &elbow::Arm,
        p: &Prepared<'_>,
        start: usize,
        buf: &mut [f64],
    ) -> Option<(usize, Error)> {
        let s = self;
        let m = buf.len() / 2;
        for v in [
            &mut s.x.q1,
            &mut s.x.q2,
            &mut s.x.qd1,
            &mut s.x.qd2,
            &mut s.t1,
            &mut s.t2,
            &mut s.a1,
            &mut s.a2,
        ] {
            v.resize(m, 0.0);
        }
        let (q, qd, tau) = (&p.data[0], &p.data[1], &p.data[2]);
        let mut finite = true;
        for j in 0..m {
            let i = 2 * (start + j);
            let v = [q[i], q[i + 1], qd[i], qd[i + 1], tau[i], tau[i + 1]];
            finite &= v.iter().fold(true, |ok, x| ok & x.is_finite());
            s.x.q1[j] = v[0];
            s.x.q2[j] = v[1];
            s.x.qd1[j] = v[2];
            s.x.qd2[j] = v[3];
            s.t1[j] = v[4];
            s.t2[j] = v[5];
        }
        if !finite {
            for j in 0..m {
                if let Err(e) = p.row(start + j) {
                    return Some((start + j, e));
                }
            }
        }
        if let Err(e) =
            elbow::batch::forward_dynamics(arm, &s.x, &s.t1, &s.t2, &mut s.a1, &mut s.a2)
        {
            return Some((start, e));
        }
        for j in 0..m {
            buf[2 * j] = s.a1[j];
            buf[2 * j + 1] = s.a2[j];
        }
        None
    }
}

/// Forward dynamics `q̈ = M⁻¹ (τ − C q̇ − g − F(q̇))` (rad/s², `F` the viscous and Coulomb
/// friction), shape `(..., 2)`, from joint
/// angles `q` (rad), rates `qd` (rad/s) and joint torques `tau` (N·m), through the batch (SIMD)
/// code. Torque limits are not applied (saturate first if wanted).
#[pyfunction]
fn forward_dynamics<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    q: In<'py>,
    qd: In<'py>,
    tau: In<'py>,
) -> PyResult<Out<'py>> {
    let q = input("q", &q)?;
    let qd = input("qd", &qd)?;
    let tau = input("tau", &tau)?;
    let (arm, q, qd, tau) = (&arm.inner, q.as_array(), qd.as_array(), tau.as_array());
    let p = Prepared::new(&[("q", &q), ("qd", &qd), ("tau", &tau)])?;
    let out = p.alloc(py, &[2], 2)?;
    {
        let mut guard = out.try_readwrite().map_err(|_| busy("the output"))?;
        let buf = guard.as_slice_mut().map_err(value_error)?;
        if let Some((i, e)) = py.detach(|| forward_dynamics_into(arm, &p, buf)) {
            return Err(p.error(i, &e));
        }
    }
    Ok(out)
}

/// Forward dynamics of every row of `p` into `out` (`n × 2`), in batch chunks, on threads
/// above the threshold; the first bad row's index and error otherwise.
fn forward_dynamics_into(
    arm: &elbow::Arm,
    p: &Prepared<'_>,
    out: &mut [f64],
) -> Option<(usize, Error)> {
    if p.n < PARALLEL_MIN {
        let mut s = FdScratch::new();
        out.chunks_mut(2 * FD_CHUNK)
            .enumerate()
            .find_map(|(c, buf)| s.forward_dynamics(arm, p, c * FD_CHUNK, buf))
    } else {
        parallel::install(|| {
            out.par_chunks_mut(2 * FD_CHUNK)
                .enumerate()
                .map_init(FdScratch::new, |s, (c, buf)| {
                    s.forward_dynamics(arm, p, c * FD_CHUNK, buf)
                })
                .flatten()
                .min_by_key(|(i, _)| *i)
        })
    }
}

/// Inverse dynamics `τ = M q̈ + C q̇ + g + b ⊙ q̇` (N·m), shape `(..., 2)`, from `q` (rad),
/// `qd` (rad/s) and `qdd` (rad/s²).
#[pyfunction]
fn inverse_dynamics<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    q: In<'py>,
    qd: In<'py>,
    qdd: In<'py>,
) -> PyResult<Out<'py>> {
    let q = input("q", &q)?;
    let qd = input("qd", &qd)?;
    let qdd = input("qdd", &qdd)?;
    let (arm, q, qd, qdd) = (&arm.inner, q.as_array(), qd.as_array(), qdd.as_array());
    let p = Prepared::new(&[("q", &q), ("qd", &qd), ("qdd", &qdd)])?;
    p.run::<2, _>(py, &[2], |x| {
        elbow::dynamics::inverse_dynamics(arm, x[0], x[1], x[2])
    })
}

/// Energies (J): `(kinetic, potential)`, each of the leading shape. `T = ½ q̇ᵀ M q̇`,
/// `V = g (m1 y_c1 + m2 y_c2)` with the base at height 0.
#[pyfunction]
fn energy<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    q: In<'py>,
    qd: In<'py>,
) -> PyResult<(Out<'py>, Out<'py>)> {
    let q = input("q", &q)?;
    let qd = input("qd", &qd)?;
    let (arm, q, qd) = (&arm.inner, q.as_array(), qd.as_array());
    let p = Prepared::new(&[("q", &q), ("qd", &qd)])?;
    p.run2::<1, 1, _>(py, (&[], &[]), |x| {
        let e = elbow::dynamics::energy(arm, x[0], x[1]);
        Ok(([e.kinetic], [e.potential]))
    })
}

/// Linearisation of `ẋ = f(x, τ)`, `x = (q1, q2, q̇1, q̇2)`, about `(q, qd, tau)`:
/// `(A, B)` with `A = ∂f/∂x` of shape `(..., 4, 4)` (1/s, 1/s²) and `B = ∂f/∂τ` of shape
/// `(..., 4, 2)` (rad/(N·m·s²) in the lower rows).
#[pyfunction]
fn linearize<'py>(
    py: Python<'py>,
    arm: PyRef<'_, PyArm>,
    q: In<'py>,
    qd: In<'py>,
    tau: In<'py>,
) -> PyResult<(Out<'py>, Out<'py>)> {
    let q = input("q", &q)?;
    let qd = input("qd", &qd)?;
    let tau = input("tau", &tau)?;
    let (arm, q, qd, tau) = (&arm.inner, q.as_array(), qd.as_array(), tau.as_array());
    let p = Prepared::new(&[("q", &q), ("qd", &qd), ("tau", &tau)])?;
    p.run2::<16, 8, _>(py, (&[4, 4], &[4, 2]), |x| {
        let l = elbow::statespace::linearize(arm, &elbow::State::new(x[0], x[1]), x[2])?;
        let (mut a, mut b) = ([0.0; 16], [0.0; 8]);
        for r in 0..4 {
            a[4 * r..4 * r + 4].copy_from_slice(&l.a[r]);
            b[2 * r..2 * r + 2].copy_from_slice(&l.b[r]);
        }
        Ok((a, b))
    })
}

/// Seconds per call of the library's own batch loop, [`elbow::batch::forward_dynamics`], on
/// `n` states already in struct-of-arrays form (one thread; the median of `repeats`). For
/// `benches/python`, to measure what the Python layer adds.
#[pyfunction]
fn _bench_batch_forward_dynamics(
    py: Python<'_>,
    arm: PyRef<'_, PyArm>,
    n: usize,
    repeats: usize,
) -> PyResult<f64> {
    let arm = arm.inner.clone();
    py.detach(|| {
        let mut x = Batch::zeros(n);
        for i in 0..n {
            let f = i as f64 / n.max(1) as f64;
            x.q1[i] = 6.0 * f - 3.0;
            x.q2[i] = 2.5 - 5.0 * f;
            x.qd1[i] = f;
            x.qd2[i] = -f;
        }
        let (t1, t2) = (vec![0.5; n], vec![-0.2; n]);
        let (mut a1, mut a2) = (vec![0.0; n], vec![0.0; n]);
        let mut times = Vec::new();
        for _ in 0..repeats.max(1) {
            let t = std::time::Instant::now();
            elbow::batch::forward_dynamics(&arm, &x, &t1, &t2, &mut a1, &mut a2)
                .map_err(value_error)?;
            times.push(t.elapsed().as_secs_f64());
            std::hint::black_box(&a1);
        }
        times.sort_by(f64::total_cmp);
        Ok(times[times.len() / 2])
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_bench_batch_forward_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(forward_kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(ik, m)?)?;
    m.add_function(wrap_pyfunction!(ik_all, m)?)?;
    m.add_function(wrap_pyfunction!(joint_torques, m)?)?;
    m.add_function(wrap_pyfunction!(mass_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(coriolis, m)?)?;
    m.add_function(wrap_pyfunction!(gravity, m)?)?;
    m.add_function(wrap_pyfunction!(forward_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(inverse_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(energy, m)?)?;
    m.add_function(wrap_pyfunction!(linearize, m)?)?;
    m.add("PARALLEL_MIN", PARALLEL_MIN)?;
    Ok(())
}
