//! Evolution bindings: `evolve`, `evolve_modes`, `modes`, `from_modes`, `trajectory`,
//! `trajectory_iter` (the `TrajectoryIter` class), `is_similarity_invariant`,
//! `evolve_about_beacon` and `beacon_trajectory`. Each converts its arguments, calls
//! `crate::dynamics` (with the GIL released for the long ones) and wraps the result; sizes
//! are checked by the core, the hints of its `MemoryError`s name the Python calls.

use super::args::{time_and_t, time_arg};
use super::convert::{complex_array, map_last_axis, vector_arg};
use super::errors::with_hint;
use super::operator::op_of;
use crate::dynamics::{self as dy, Time};
use crate::error::Error;
use num_complex::Complex64;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyInt};

type C = Complex64;

/// Rows of length N of `p` (shape (..., N)) mapped by `f`, keeping the shape.
fn per_row<'py>(
    py: Python<'py>,
    op: &crate::LambdaCirculant,
    p: &Bound<'py, PyAny>,
    what: &'static str,
    f: impl Fn(&[C]) -> crate::Result<Vec<C>> + Send + Sync,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let a = complex_array(py, p, what)?;
    map_last_axis(py, &a, op.n(), |x, y| {
        for (xi, yi) in x.chunks_exact(op.n()).zip(y.chunks_exact_mut(op.n())) {
            yi.copy_from_slice(&f(xi)?);
        }
        Ok(())
    })
}

/// P(t): Φ^t p0 (discrete, integer t) or exp(tΦ) p0 (continuous), along the last axis of p0.
///
/// One evolution costs O(N log N) whatever t (no time stepping).
///
/// Parameters
/// ----------
/// op : LambdaCirculant
///     Φ, N×N.
/// p0 : array_like of complex, shape (..., N)
///     The initial configuration, or a batch of them as rows (B, N).
/// t : int or float
///     The time: an integer ≥ 0 for ``time="discrete"``, any finite real for "continuous".
/// time : {"discrete", "continuous"}
///     P(t+1) = ΦP(t) or dP/dt = ΦP(t).
///
/// Returns
/// -------
/// ndarray of complex128, shape of p0
///     P(t), row by row.
#[pyfunction]
#[pyo3(signature = (op, p0, t, time = "discrete"))]
pub(crate) fn evolve<'py>(
    py: Python<'py>,
    op: &Bound<'py, PyAny>,
    p0: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    time: &str,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let o = op_of(op)?;
    let (tm, t) = time_and_t(time, t)?;
    per_row(py, &o, p0, "p0", |p| match tm {
        Time::Discrete => dy::evolve_discrete(&o, p, t as i64),
        Time::Continuous => dy::evolve_continuous(&o, p, t),
    })
}

/// Modal coordinates P̃ = T⁻¹P along the last axis (λ ≠ 0).
///
/// T = D F is the eigenvector matrix of Φ (D = diag(γ^k), F the unitary DFT), so entry l of
/// P̃ is the weight of mode l, in the order of ``op.eigenvalues()``; ``from_modes`` inverts it.
///
/// Parameters
/// ----------
/// op : LambdaCirculant
///     Φ (λ ≠ 0: λ = 0 has no eigenvector basis).
/// p : array_like of complex, shape (..., N)
///     Configurations as rows.
///
/// Returns
/// -------
/// ndarray of complex128, shape of p
#[pyfunction]
pub(crate) fn modes<'py>(
    py: Python<'py>,
    op: &Bound<'py, PyAny>,
    p: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let o = op_of(op)?;
    per_row(py, &o, p, "p", |x| dy::modes(&o, x))
}

/// The configuration P = T·P̃ of modal coordinates along the last axis (λ ≠ 0).
///
/// The inverse of ``modes``: T = D F, D = diag(γ^k), F the unitary DFT.
///
/// Parameters
/// ----------
/// op : LambdaCirculant
///     Φ (λ ≠ 0).
/// pt : array_like of complex, shape (..., N)
///     Modal coordinates as rows, mode l at index l.
///
/// Returns
/// -------
/// ndarray of complex128, shape of pt
#[pyfunction]
pub(crate) fn from_modes<'py>(
    py: Python<'py>,
    op: &Bound<'py, PyAny>,
    pt: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let o = op_of(op)?;
    per_row(py, &o, pt, "pt", |x| dy::from_modes(&o, x))
}

/// P(t) restricted to the given modes (modal route; λ ≠ 0).
///
/// The part of ``evolve(op, p0, t, time)`` that the modes ``keep`` carry: p0's modal
/// coordinates outside ``keep`` are set to 0 before evolving.
///
/// Parameters
/// ----------
/// op : LambdaCirculant
///     Φ (λ ≠ 0).
/// p0 : array_like of complex, shape (..., N)
///     Initial configurations as rows.
/// t : int or float
///     The time (an integer ≥ 0 for "discrete").
/// keep : sequence of int
///     Mode numbers in 0…N−1, as ``op.eigenvalues()`` orders them.
/// time : {"discrete", "continuous"}
///
/// Returns
/// -------
/// ndarray of complex128, shape of p0
#[pyfunction]
#[pyo3(signature = (op, p0, t, keep, time = "discrete"))]
pub(crate) fn evolve_modes<'py>(
    py: Python<'py>,
    op: &Bound<'py, PyAny>,
    p0: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    keep: Vec<usize>,
    time: &str,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let o = op_of(op)?;
    let (tm, t) = time_and_t(time, t)?;
    per_row(py, &o, p0, "p0", |p| {
        dy::evolve_modes(&o, p, tm, t, Some(&keep))
    })
}

/// What to call instead of asking for a trajectory too large to hold.
const TRAJECTORY_HINT: &str = "iterate with lc.trajectory_iter(op, p0, steps) (one (N,) array \
                               at a time), or compute the configurations you need with \
                               lc.evolve(op, p0, t) (any t in O(N log N))";

/// `steps` as a count; a Python int beyond 64 bits is a request no memory can hold.
fn steps_arg(s: &Bound<'_, PyAny>) -> PyResult<usize> {
    match s.extract::<i64>() {
        Ok(k) if k < 0 => Err(PyValueError::new_err(format!("steps must be ≥ 0, got {k}"))),
        Ok(k) => usize::try_from(k)
            .map_err(|_| PyValueError::new_err(format!("steps = {k} does not fit in a usize"))),
        Err(_) if s.is_instance_of::<PyInt>() => {
            if s.lt(0)? {
                return Err(PyValueError::new_err(format!("steps must be ≥ 0, got {s}")));
            }
            Err(pyo3::exceptions::PyMemoryError::new_err(format!(
                "steps = {s} needs a trajectory larger than can be allocated; \
                 {TRAJECTORY_HINT}"
            )))
        }
        Err(_) => Err(PyTypeError::new_err("steps must be a non-negative integer")),
    }
}

/// Trajectory as an array of shape (T+1, N) (or (T+1, B, N) for p0 of shape (B, N)).
///
/// Give exactly one of ``steps`` (P(0), P(dt), …, P(steps·dt)) or ``times`` (P at each of
/// them). A trajectory too large to hold raises MemoryError naming ``trajectory_iter`` (one
/// configuration at a time) and ``evolve`` (any t directly).
///
/// Parameters
/// ----------
/// op : LambdaCirculant
///     Φ, N×N.
/// p0 : array_like of complex, shape (N,) or (B, N)
///     The initial configuration, or B of them as rows.
/// steps : int, optional
///     The number of steps T ≥ 0.
/// times : sequence of float, optional
///     The times (integers for "discrete").
/// time : {"discrete", "continuous"}
///     P(t+1) = ΦP(t) or dP/dt = ΦP(t).
/// dt : float
///     The step of a continuous trajectory (finite, > 0).
///
/// Returns
/// -------
/// ndarray of complex128, shape (T+1, N) or (T+1, B, N)
///     Row t is the configuration at step t.
#[pyfunction]
#[pyo3(signature = (op, p0, steps = None, times = None, time = "discrete", dt = 1.0))]
pub(crate) fn trajectory<'py>(
    py: Python<'py>,
    op: &Bound<'py, PyAny>,
    p0: &Bound<'py, PyAny>,
    steps: Option<&Bound<'py, PyAny>>,
    times: Option<&Bound<'py, PyAny>>,
    time: &str,
    dt: f64,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let o = op_of(op)?;
    let tm = time_arg(time)?;
    let a = complex_array(py, p0, "p0")?;
    let shape = a.shape().to_vec();
    if shape.is_empty() || *shape.last().unwrap() != o.n() || shape.len() > 2 {
        return Err(PyValueError::new_err(format!(
            "p0 must have shape (N,) or (B, N) with N = {}, got {:?}",
            o.n(),
            shape
        )));
    }
    let p = a.to_vec()?;
    let n = o.n();
    let b = p.len() / n;
    let (rows, data): (usize, Vec<C>) = match (steps, times) {
        (Some(_), Some(_)) | (None, None) => {
            return Err(PyValueError::new_err(
                "give exactly one of steps= or times=",
            ));
        }
        (Some(s), None) => {
            if s.is_instance_of::<PyFloat>() || s.is_instance_of::<pyo3::types::PyBool>() {
                return Err(PyTypeError::new_err("steps must be a non-negative integer"));
            }
            let s = steps_arg(s)?;
            if tm == Time::Continuous && !(dt.is_finite() && dt > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "dt must be finite and > 0, got {dt}"
                )));
            }
            let out = py.detach(|| dy::trajectory_batch(&o, &p, s, tm, dt));
            let out = out.map_err(|e| with_hint(e, "the trajectory", TRAJECTORY_HINT))?;
            // trajectory_batch returned, so steps + 1 did not overflow.
            (s + 1, out)
        }
        (None, Some(ts)) => {
            let ts: Vec<f64> = ts
                .extract()
                .or_else(|_| ts.call_method0("tolist").and_then(|l| l.extract()))
                .map_err(|_| PyTypeError::new_err("times must be a sequence of real numbers"))?;
            let out = py.detach(|| dy::trajectory_at_batch(&o, &p, &ts, tm));
            let out = out.map_err(|e| with_hint(e, "the trajectory", TRAJECTORY_HINT))?;
            (ts.len(), out)
        }
    };
    let mut shp = vec![rows];
    if shape.len() == 2 {
        shp.push(b);
    }
    shp.push(n);
    PyArray1::from_vec(py, data).reshape(shp)
}

/// An iterator over P(0), P(dt), …, P(steps·dt), one (N,) array at a time: the streaming form
/// of `trajectory` (memory O(N) whatever the number of steps).
///
/// Made by ``lambdacirc.trajectory_iter(op, p0, steps, time='discrete', dt=1.0)``, not
/// constructed directly; ``for p in it`` yields steps + 1 complex arrays of shape (N,), and a
/// position that leaves the double range raises ValueError at that step.
#[pyclass(name = "TrajectoryIter", module = "lambdacirc._core")]
pub struct PyTrajectoryIter {
    inner: std::sync::Mutex<dy::Trajectory>,
    n: usize,
}

#[pymethods]
impl PyTrajectoryIter {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray1<C>>>> {
        let mut out = vec![C::new(0.0, 0.0); self.n];
        let more = py.detach(|| {
            let mut tr = self.inner.lock().map_err(|_| {
                Error::InvalidArgument("the trajectory iterator is unusable".into())
            })?;
            tr.next_into(&mut out)
        })?;
        Ok(more.then(|| PyArray1::from_vec(py, out)))
    }
}

/// trajectory_iter(op, p0, steps, time="discrete", dt=1.0)
///
/// P(0), P(dt), …, P(steps·dt) for p0 of shape (N,), one configuration at a time: the
/// streaming form of ``trajectory`` (memory O(N) whatever ``steps``).
///
/// Parameters
/// ----------
/// op : LambdaCirculant
///     Φ, N×N.
/// p0 : array_like of complex, shape (N,)
///     The initial configuration.
/// steps : int
///     The number of steps ≥ 0 (up to 2^64 − 1).
/// time : {"discrete", "continuous"}
/// dt : float
///     The step of a continuous trajectory (finite, > 0).
///
/// Returns
/// -------
/// TrajectoryIter
///     ``for p in it`` yields steps + 1 complex arrays of shape (N,); a position that leaves
///     the double range raises ValueError at that step.
#[pyfunction]
#[pyo3(signature = (op, p0, steps, time = "discrete", dt = 1.0))]
pub(crate) fn trajectory_iter(
    py: Python<'_>,
    op: &Bound<'_, PyAny>,
    p0: &Bound<'_, PyAny>,
    steps: &Bound<'_, PyAny>,
    time: &str,
    dt: f64,
) -> PyResult<PyTrajectoryIter> {
    let o = op_of(op)?;
    let tm = time_arg(time)?;
    if steps.is_instance_of::<PyFloat>() || steps.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err("steps must be a non-negative integer"));
    }
    let s: usize = match steps.extract::<i64>() {
        Ok(k) if k < 0 => return Err(PyValueError::new_err(format!("steps must be ≥ 0, got {k}"))),
        Ok(k) => k as usize,
        Err(_) => steps.extract::<usize>().map_err(|_| {
            PyValueError::new_err(format!(
                "steps must be an integer in 0 … 2^64 − 1, got {steps}"
            ))
        })?,
    };
    if tm == Time::Continuous && !(dt.is_finite() && dt > 0.0) {
        return Err(PyValueError::new_err(format!(
            "dt must be finite and > 0, got {dt}"
        )));
    }
    let p = vector_arg(py, p0, "p0")?;
    let tr = py.detach(|| match tm {
        Time::Discrete => dy::Trajectory::discrete(&o, &p, s),
        Time::Continuous => dy::Trajectory::continuous(&o, &p, s, dt),
    })?;
    Ok(PyTrajectoryIter {
        inner: std::sync::Mutex::new(tr),
        n: o.n(),
    })
}

/// Whether the dynamics commute with translations: Φ1 = 1 (discrete) or Φ1 = 0 (continuous).
///
/// Then Φ(aP + c1) = aΦP + c1 (discrete; likewise for the flow): a swarm moved, rotated or
/// scaled as a whole evolves moved, rotated or scaled the same way (similarity invariance).
///
/// Parameters
/// ----------
/// op : LambdaCirculant
///     Φ.
/// time : {"discrete", "continuous"}
///
/// Returns
/// -------
/// bool
#[pyfunction]
#[pyo3(signature = (op, time = "discrete"))]
pub(crate) fn is_similarity_invariant(op: &Bound<'_, PyAny>, time: &str) -> PyResult<bool> {
    Ok(dy::is_similarity_invariant(&*op_of(op)?, time_arg(time)?))
}

/// P(t) = B1 + Φ^t(P(0) − B1) (or with exp(tΦ)): evolution about a stationary beacon.
///
/// Parameters
/// ----------
/// op : LambdaCirculant
///     Φ.
/// p0 : array_like of complex, shape (..., N)
///     Initial configurations as rows.
/// beacon : complex
///     The beacon's position B.
/// t : int or float
///     The time (an integer ≥ 0 for "discrete").
/// time : {"discrete", "continuous"}
///
/// Returns
/// -------
/// ndarray of complex128, shape of p0
#[pyfunction]
#[pyo3(signature = (op, p0, beacon, t, time = "discrete"))]
pub(crate) fn evolve_about_beacon<'py>(
    py: Python<'py>,
    op: &Bound<'py, PyAny>,
    p0: &Bound<'py, PyAny>,
    beacon: C,
    t: &Bound<'py, PyAny>,
    time: &str,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let o = op_of(op)?;
    let (tm, t) = time_and_t(time, t)?;
    per_row(py, &o, p0, "p0", |p| {
        dy::evolve_about_beacon(&o, p, beacon, t, tm)
    })
}

/// P(0…T) for P(t+1) = ΦP(t) + (I − Φ)1·B(t), B the given path of length T: shape (T+1, N).
///
/// A swarm following a moving beacon (discrete time).
///
/// Parameters
/// ----------
/// op : LambdaCirculant
///     Φ, N×N.
/// p0 : array_like of complex, shape (N,)
///     The initial configuration.
/// path : array_like of complex, shape (T,)
///     The beacon's position B(t) at each step.
///
/// Returns
/// -------
/// ndarray of complex128, shape (T+1, N)
///     Row t is P(t).
#[pyfunction]
pub(crate) fn beacon_trajectory<'py>(
    py: Python<'py>,
    op: &Bound<'py, PyAny>,
    p0: &Bound<'py, PyAny>,
    path: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let o = op_of(op)?;
    let p = vector_arg(py, p0, "p0")?;
    let b = vector_arg(py, path, "path")?;
    let out = py.detach(|| dy::beacon_trajectory(&o, &p, &b))?;
    Ok(PyArray1::from_vec(py, out)
        .reshape([b.len() + 1, o.n()])?
        .into_any())
}
