//! Bindings for `crate::dynamics` and `crate::presets`.

use super::operator::{complex_array, to_pyerr, PyLambdaCirculant};
use crate::alloc::{checked_len, try_filled, try_with_capacity};
use crate::dynamics::{self as dy, Asymptotics, Convergence, Formation, FormationFit, Time};
use crate::error::Error;
use crate::presets;
use num_complex::Complex64;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt, PyTuple};

type C = Complex64;

pub(crate) fn time_arg(time: &str) -> PyResult<Time> {
    match time {
        "discrete" => Ok(Time::Discrete),
        "continuous" => Ok(Time::Continuous),
        other => Err(PyValueError::new_err(format!(
            "time must be 'discrete' or 'continuous', got {other:?}"
        ))),
    }
}

/// t as an integer for discrete time (int, numpy integer, or an integral float).
fn discrete_t(t: &Bound<'_, PyAny>) -> PyResult<i64> {
    if t.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err("t must be a number, got bool"));
    }
    if let Ok(k) = t.extract::<i64>() {
        return Ok(k);
    }
    let f: f64 = t.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "t must be a number, got {}",
            t.get_type()
                .name()
                .map(|s| s.to_string())
                .unwrap_or_default()
        ))
    })?;
    if !f.is_finite() || f.fract() != 0.0 || f.abs() > 9.0e15 {
        return Err(PyValueError::new_err(format!(
            "discrete time needs an integer t, got {f}"
        )));
    }
    Ok(f as i64)
}

fn real_t(t: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    if t.is_instance_of::<pyo3::types::PyBool>() || t.is_none() {
        return Err(PyTypeError::new_err(format!(
            "{what} must be a real number"
        )));
    }
    let f: f64 = t
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{what} must be a real number")))?;
    if !f.is_finite() {
        return Err(PyValueError::new_err(format!(
            "{what} must be finite, got {f}"
        )));
    }
    Ok(f)
}

/// The time kind and t (an integer-valued t in discrete time).
fn time_and_t(time: &str, t: &Bound<'_, PyAny>) -> PyResult<(Time, f64)> {
    let tm = time_arg(time)?;
    let t = match tm {
        Time::Discrete => discrete_t(t)? as f64,
        Time::Continuous => real_t(t, "t")?,
    };
    Ok((tm, t))
}

fn op_of(op: &Bound<'_, PyAny>) -> PyResult<std::sync::Arc<crate::LambdaCirculant>> {
    op.cast::<PyLambdaCirculant>()
        .map(|o| o.get().inner.clone())
        .map_err(|_| PyTypeError::new_err("op must be a lambdacirc.LambdaCirculant"))
}

/// Rows of length N of `p` (shape (..., N)) mapped by `f`, keeping the shape.
fn per_row<'py>(
    py: Python<'py>,
    op: &crate::LambdaCirculant,
    p: &Bound<'py, PyAny>,
    what: &'static str,
    f: impl Fn(&[C]) -> crate::Result<Vec<C>> + Send + Sync,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let a = complex_array(py, p, what)?;
    super::operator::map_last_axis(py, &a, op.n(), |x, y| {
        for (xi, yi) in x.chunks_exact(op.n()).zip(y.chunks_exact_mut(op.n())) {
            yi.copy_from_slice(&f(xi)?);
        }
        Ok(())
    })
}

/// P(t): Φ^t p0 (discrete, integer t) or exp(tΦ) p0 (continuous), along the last axis of p0.
#[pyfunction]
#[pyo3(signature = (op, p0, t, time = "discrete"))]
fn evolve<'py>(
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
#[pyfunction]
fn modes<'py>(
    py: Python<'py>,
    op: &Bound<'py, PyAny>,
    p: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let o = op_of(op)?;
    per_row(py, &o, p, "p", |x| dy::modes(&o, x))
}

/// The configuration P = T·P̃ of modal coordinates along the last axis (λ ≠ 0).
#[pyfunction]
fn from_modes<'py>(
    py: Python<'py>,
    op: &Bound<'py, PyAny>,
    pt: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let o = op_of(op)?;
    per_row(py, &o, pt, "pt", |x| dy::from_modes(&o, x))
}

/// P(t) restricted to the given modes (modal route; λ ≠ 0).
#[pyfunction]
#[pyo3(signature = (op, p0, t, keep, time = "discrete"))]
fn evolve_modes<'py>(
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
        dy::evolve_kept(&o, p, tm, t, Some(&keep))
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

/// The error for steps + 1 overflowing a usize.
fn steps_too_large(py: Python<'_>, s: usize, per_step: usize) -> PyErr {
    to_pyerr(
        py,
        Error::TooLarge {
            what: "the trajectory",
            bytes: (s as u128 + 1) * per_step as u128 * std::mem::size_of::<C>() as u128,
            hint: TRAJECTORY_HINT,
        },
    )
}

/// Trajectory as an array of shape (T+1, N) (or (T+1, B, N) for p0 of shape (B, N)).
#[pyfunction]
#[pyo3(signature = (op, p0, steps = None, times = None, time = "discrete", dt = 1.0))]
fn trajectory<'py>(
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
            // (steps + 1)·B·N values, sized with checked arithmetic and reserved before any
            // step is computed.
            let rows = s
                .checked_add(1)
                .ok_or_else(|| steps_too_large(py, s, b * n))?;
            let len = checked_len::<C>("the trajectory", TRAJECTORY_HINT, rows, b * n)
                .map_err(|e| to_pyerr(py, e))?;
            // Each step is written straight into its (k, i) slot of the (T+1, B, N) result.
            let out = py.detach(|| -> crate::Result<Vec<C>> {
                let mut out = try_filled("the trajectory", TRAJECTORY_HINT, len, C::new(0.0, 0.0))?;
                for (i, pi) in p.chunks_exact(n).enumerate() {
                    let mut tr = match tm {
                        Time::Discrete => dy::Trajectory::discrete(&o, pi, s)?,
                        Time::Continuous => dy::Trajectory::continuous(&o, pi, s, dt)?,
                    };
                    for k in 0..rows {
                        let at = (k * b + i) * n;
                        tr.next_into(&mut out[at..at + n])?;
                    }
                }
                Ok(out)
            });
            (rows, out.map_err(|e| to_pyerr(py, e))?)
        }
        (None, Some(ts)) => {
            let ts: Vec<f64> = ts
                .extract()
                .or_else(|_| ts.call_method0("tolist").and_then(|l| l.extract()))
                .map_err(|_| PyTypeError::new_err("times must be a sequence of real numbers"))?;
            let len = checked_len::<C>("the trajectory", TRAJECTORY_HINT, ts.len(), b * n)
                .map_err(|e| to_pyerr(py, e))?;
            let out = py.detach(|| -> crate::Result<Vec<C>> {
                let mut out = try_with_capacity("the trajectory", TRAJECTORY_HINT, len)?;
                for (k, &t) in ts.iter().enumerate() {
                    for pi in p.chunks_exact(n) {
                        out.extend(dy::configuration_at(&o, pi, k, t, tm)?);
                    }
                }
                Ok(out)
            });
            (ts.len(), out.map_err(|e| to_pyerr(py, e))?)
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
        let more = py
            .detach(|| {
                let mut tr = self.inner.lock().map_err(|_| {
                    Error::InvalidArgument("the trajectory iterator is unusable".into())
                })?;
                tr.next_into(&mut out)
            })
            .map_err(|e| to_pyerr(py, e))?;
        Ok(more.then(|| PyArray1::from_vec(py, out)))
    }
}

/// trajectory_iter(op, p0, steps, time="discrete", dt=1.0): P(0…steps) for p0 of shape (N,),
/// one configuration at a time.
#[pyfunction]
#[pyo3(signature = (op, p0, steps, time = "discrete", dt = 1.0))]
fn trajectory_iter(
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
    let p = super::operator::vector_arg(py, p0, "p0")?;
    let tr = py
        .detach(|| match tm {
            Time::Discrete => dy::Trajectory::discrete(&o, &p, s),
            Time::Continuous => dy::Trajectory::continuous(&o, &p, s, dt),
        })
        .map_err(|e| to_pyerr(py, e))?;
    Ok(PyTrajectoryIter {
        inner: std::sync::Mutex::new(tr),
        n: o.n(),
    })
}

/// The asymptotic description (see `lambdacirc.asymptotics`).
#[pyclass(name = "Asymptotics", module = "lambdacirc._core", frozen)]
pub struct PyAsymptotics {
    inner: Asymptotics,
}

/// The numbers behind a formation label, as a dict.
fn fit_dict<'py>(py: Python<'py>, f: &dy::FormationFit) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("center", f.center)?;
    d.set_item("spread", f.spread)?;
    d.set_item("collinearity", f.collinearity)?;
    d.set_item("ratio", f.ratio)?;
    d.set_item("ratio_residual", f.ratio_residual)?;
    d.set_item("affine_trace", f.affine_trace)?;
    d.set_item("affine_residual", f.affine_residual)?;
    d.set_item("spiral_recurrence", f.spiral_recurrence)?;
    d.set_item("spiral_residual", f.spiral_residual)?;
    Ok(d)
}

#[pymethods]
impl PyAsymptotics {
    /// "discrete" or "continuous".
    #[getter]
    fn time(&self) -> &'static str {
        match self.inner.time {
            Time::Discrete => "discrete",
            Time::Continuous => "continuous",
        }
    }
    /// Tuple of dominant mode indices l (paper's order).
    #[getter]
    fn dominant_modes(&self) -> Vec<usize> {
        self.inner.dominant_modes.clone()
    }
    /// Their eigenvalues.
    #[getter]
    fn dominant_eigenvalues<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<C>> {
        PyArray1::from_slice(py, &self.inner.dominant_eigenvalues)
    }
    /// |μ| per step (discrete) or Re μ per unit time (continuous).
    #[getter]
    fn rate(&self) -> f64 {
        self.inner.rate
    }
    /// arg μ per step (discrete) or Im μ per unit time (continuous).
    #[getter]
    fn rotation(&self) -> f64 {
        self.inner.rotation
    }
    /// The next modes after the dominant ones.
    #[getter]
    fn next_modes(&self) -> Vec<usize> {
        self.inner.next_modes.clone()
    }
    /// |μ_next|/|μ_dom| (discrete) or Re μ_dom − Re μ_next (continuous), or None.
    #[getter]
    fn gap(&self) -> Option<f64> {
        self.inner.gap
    }
    /// "converges", "bounded" or "diverges".
    #[getter]
    fn convergence(&self) -> &'static str {
        self.inner.convergence.as_str()
    }
    /// "point", "collinear", "regular_polygon", "ellipse", "spiral", "elliptic_spiral" or
    /// "irregular".
    #[getter]
    fn formation(&self) -> &'static str {
        self.inner.formation.as_str()
    }
    /// The numbers behind the label (dict).
    #[getter]
    fn fit<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        fit_dict(py, &self.inner.fit)
    }
    /// The normalised limiting configuration.
    #[getter]
    fn configuration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<C>> {
        PyArray1::from_slice(py, &self.inner.configuration)
    }
    /// The fixed limit positions, or None.
    #[getter]
    fn limit<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<C>>> {
        self.inner
            .limit
            .as_ref()
            .map(|l| PyArray1::from_slice(py, l))
    }
    /// The asymptotics of P(t) − limit, or None.
    #[getter]
    fn arrival(&self) -> Option<PyAsymptotics> {
        self.inner.arrival.as_ref().map(|a| PyAsymptotics {
            inner: (**a).clone(),
        })
    }
    /// A Python-style repr: the fields' own reprs, the arrival's in full.
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        asymptotics_repr(py, &self.inner)
    }

    /// Equal when every field is (the normalised configuration and the fit included).
    fn __eq__(&self, other: PyRef<'_, PyAsymptotics>) -> bool {
        self.inner == other.inner
    }

    /// Pickling: rebuilt from its fields by `_asymptotics_from_state`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let rebuild = py
            .import("lambdacirc._core")?
            .getattr("_asymptotics_from_state")?;
        PyTuple::new(
            py,
            [
                rebuild,
                PyTuple::new(py, [state_of(py, &self.inner)?])?.into_any(),
            ],
        )
    }
}

/// `repr` of a value as Python prints it.
fn py_repr<'py>(py: Python<'py>, v: impl IntoPyObject<'py>) -> PyResult<String> {
    use pyo3::IntoPyObjectExt;
    Ok(v.into_bound_py_any(py)?.repr()?.to_string())
}

fn asymptotics_repr(py: Python<'_>, a: &Asymptotics) -> PyResult<String> {
    let time = match a.time {
        Time::Discrete => "discrete",
        Time::Continuous => "continuous",
    };
    let arrival = match &a.arrival {
        Some(b) => asymptotics_repr(py, b)?,
        None => "None".into(),
    };
    Ok(format!(
        "Asymptotics(time={}, dominant_modes={}, rate={}, rotation={}, gap={}, convergence={}, \
         formation={}, arrival={arrival})",
        py_repr(py, time)?,
        py_repr(py, a.dominant_modes.clone())?,
        py_repr(py, a.rate)?,
        py_repr(py, a.rotation)?,
        py_repr(py, a.gap)?,
        py_repr(py, a.convergence.as_str())?,
        py_repr(py, a.formation.as_str())?,
    ))
}

/// The pickled form of a `FormationFit`.
type FitState = (
    C,
    f64,
    f64,
    Option<C>,
    f64,
    Option<f64>,
    f64,
    Option<(f64, f64)>,
    f64,
);

/// An `Asymptotics` as nested tuples of plain Python values (exact: floats are pickled as
/// their 64 bits).
fn state_of<'py>(py: Python<'py>, a: &Asymptotics) -> PyResult<Bound<'py, PyAny>> {
    let f = &a.fit;
    let fit: FitState = (
        f.center,
        f.spread,
        f.collinearity,
        f.ratio,
        f.ratio_residual,
        f.affine_trace,
        f.affine_residual,
        f.spiral_recurrence,
        f.spiral_residual,
    );
    let arrival = match &a.arrival {
        Some(b) => state_of(py, b)?,
        None => py.None().into_bound(py),
    };
    let head = (
        a.time == Time::Continuous,
        a.dominant_modes.clone(),
        a.dominant_eigenvalues.clone(),
        a.rate,
        a.rotation,
        a.next_modes.clone(),
        a.gap,
        a.convergence.as_str(),
        a.formation.as_str(),
    );
    let tail = (fit, a.configuration.clone(), a.limit.clone(), arrival);
    Ok((head, tail).into_pyobject(py)?.into_any())
}

fn from_state(state: &Bound<'_, PyAny>) -> PyResult<Asymptotics> {
    type Head = (
        bool,
        Vec<usize>,
        Vec<C>,
        f64,
        f64,
        Vec<usize>,
        Option<f64>,
        String,
        String,
    );
    let bad = || PyValueError::new_err("not a pickled lambdacirc.Asymptotics state");
    let (head, tail): (Head, Bound<'_, PyTuple>) = state.extract().map_err(|_| bad())?;
    let (fit, configuration, limit, arrival): (FitState, Vec<C>, Option<Vec<C>>, Bound<'_, PyAny>) =
        tail.extract().map_err(|_| bad())?;
    let convergence = [
        Convergence::Converges,
        Convergence::Bounded,
        Convergence::Diverges,
    ]
    .into_iter()
    .find(|c| c.as_str() == head.7)
    .ok_or_else(bad)?;
    let formation = [
        Formation::Point,
        Formation::Collinear,
        Formation::RegularPolygon,
        Formation::Ellipse,
        Formation::Spiral,
        Formation::EllipticSpiral,
        Formation::Irregular,
    ]
    .into_iter()
    .find(|f| f.as_str() == head.8)
    .ok_or_else(bad)?;
    let arrival = if arrival.is_none() {
        None
    } else {
        Some(Box::new(from_state(&arrival)?))
    };
    Ok(Asymptotics {
        time: if head.0 {
            Time::Continuous
        } else {
            Time::Discrete
        },
        dominant_modes: head.1,
        dominant_eigenvalues: head.2,
        rate: head.3,
        rotation: head.4,
        next_modes: head.5,
        gap: head.6,
        convergence,
        formation,
        fit: FormationFit {
            center: fit.0,
            spread: fit.1,
            collinearity: fit.2,
            ratio: fit.3,
            ratio_residual: fit.4,
            affine_trace: fit.5,
            affine_residual: fit.6,
            spiral_recurrence: fit.7,
            spiral_residual: fit.8,
        },
        configuration,
        limit,
        arrival,
    })
}

/// Rebuilds a pickled `Asymptotics` (the inverse of its `__reduce__`).
#[pyfunction]
fn _asymptotics_from_state(state: &Bound<'_, PyAny>) -> PyResult<PyAsymptotics> {
    from_state(state).map(|inner| PyAsymptotics { inner })
}

/// The long-run formation: asymptotics(op, time="discrete"|"continuous", p0=None, tie_rtol=None).
///
/// Modes tie when their rates differ by at most tie_rtol·max|μ|; the default is the
/// eigenvalues' error bound 4ε·max(1, log₂N). The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (op, time = "discrete", p0 = None, tie_rtol = None))]
fn asymptotics(
    py: Python<'_>,
    op: &Bound<'_, PyAny>,
    time: &str,
    p0: Option<&Bound<'_, PyAny>>,
    tie_rtol: Option<f64>,
) -> PyResult<PyAsymptotics> {
    let o = op_of(op)?;
    let tm = time_arg(time)?;
    let p = match p0 {
        Some(p) if !p.is_none() => Some(super::operator::vector_arg(py, p, "p0")?),
        _ => None,
    };
    // The core touches no Python object: the GIL is released for the whole analysis.
    py.detach(|| dy::asymptotics(&o, tm, p.as_deref(), tie_rtol))
        .map(|inner| PyAsymptotics { inner })
        .map_err(|e| to_pyerr(py, e))
}

/// Label a configuration: returns (formation, fit dict).
#[pyfunction]
#[pyo3(signature = (points, rtol = 1e-6))]
fn classify<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    rtol: f64,
) -> PyResult<(&'static str, Bound<'py, PyDict>)> {
    let q = super::operator::vector_arg(py, points, "points")?;
    let (f, fit) = py
        .detach(|| dy::classify(&q, rtol))
        .map_err(|e| to_pyerr(py, e))?;
    Ok((f.as_str(), fit_dict(py, &fit)?))
}

/// Φ1 = 1 (discrete) or Φ1 = 0 (continuous).
#[pyfunction]
#[pyo3(signature = (op, time = "discrete"))]
fn is_similarity_invariant(op: &Bound<'_, PyAny>, time: &str) -> PyResult<bool> {
    Ok(dy::is_similarity_invariant(&*op_of(op)?, time_arg(time)?))
}

/// P(t) = B1 + Φ^t(P(0) − B1) (or with exp(tΦ)): evolution about a stationary beacon.
#[pyfunction]
#[pyo3(signature = (op, p0, beacon, t, time = "discrete"))]
fn evolve_about_beacon<'py>(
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

/// What to call instead of asking for a beacon trajectory too large to hold.
const BEACON_HINT: &str = "steer the swarm along shorter pieces of the path, each started from \
                           the last configuration of the one before";

/// P(0…T) for P(t+1) = ΦP(t) + (I − Φ)1·B(t), B the given path of length T: shape (T+1, N).
#[pyfunction]
fn beacon_trajectory<'py>(
    py: Python<'py>,
    op: &Bound<'py, PyAny>,
    p0: &Bound<'py, PyAny>,
    path: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let o = op_of(op)?;
    let p = super::operator::vector_arg(py, p0, "p0")?;
    let b = super::operator::vector_arg(py, path, "path")?;
    let out = py
        .detach(|| -> crate::Result<Vec<C>> {
            let tr = dy::BeaconTrajectory::new(&o, &p, &b)?;
            let len = checked_len::<C>("the beacon trajectory", BEACON_HINT, tr.len(), o.n())?;
            let mut out = try_with_capacity("the beacon trajectory", BEACON_HINT, len)?;
            for s in tr {
                out.extend(s?);
            }
            Ok(out)
        })
        .map_err(|e| to_pyerr(py, e))?;
    Ok(PyArray1::from_vec(py, out)
        .reshape([b.len() + 1, o.n()])?
        .into_any())
}

/// The preset `build` makes, built with the GIL released (its FFTs touch no Python object).
fn wrap(
    py: Python<'_>,
    build: impl FnOnce() -> crate::Result<crate::LambdaCirculant> + Send,
) -> PyResult<PyLambdaCirculant> {
    py.detach(build)
        .map(PyLambdaCirculant::wrap)
        .map_err(|e| to_pyerr(py, e))
}

/// Generalised Darboux evolution / discrete cyclic pursuit: m = (1/2, 1/2, 0, …, 0).
#[pyfunction]
#[pyo3(signature = (n, lam = C::new(1.0, 0.0)))]
fn darboux(py: Python<'_>, n: usize, lam: C) -> PyResult<PyLambdaCirculant> {
    wrap(py, || presets::darboux(n, lam))
}

/// Centroid gathering m = (α, β_F, …, β_F), β_F = (1−α)/(N−1), λ = β_B/β_F.
#[pyfunction]
#[pyo3(signature = (n, alpha, lam = C::new(1.0, 0.0)))]
fn centroid_gathering(py: Python<'_>, n: usize, alpha: f64, lam: C) -> PyResult<PyLambdaCirculant> {
    wrap(py, || presets::centroid_gathering(n, alpha, lam))
}

/// Centroid gathering with free weights α, β_F, β_B (λ = β_B/β_F).
#[pyfunction]
fn centroid_gathering_weights(
    py: Python<'_>,
    n: usize,
    alpha: C,
    beta_f: C,
    beta_b: C,
) -> PyResult<PyLambdaCirculant> {
    wrap(py, || {
        presets::centroid_gathering_weights(n, alpha, beta_f, beta_b)
    })
}

/// Continuous rotated cyclic pursuit dP_k/dt = e^{i·rotation}(P_{k+1} − P_k), λ on the wrap.
#[pyfunction]
#[pyo3(signature = (n, lam = C::new(1.0, 0.0), rotation = 0.0))]
fn cyclic_pursuit(py: Python<'_>, n: usize, lam: C, rotation: f64) -> PyResult<PyLambdaCirculant> {
    wrap(py, || presets::cyclic_pursuit(n, lam, rotation))
}

/// Closed-form eigenvalues of the presets: kind in {"darboux", "centroid_gathering",
/// "cyclic_pursuit"}.
#[pyfunction]
#[pyo3(signature = (kind, n, lam = C::new(1.0, 0.0), alpha = 0.0, rotation = 0.0))]
fn preset_eigenvalues<'py>(
    py: Python<'py>,
    kind: &str,
    n: usize,
    lam: C,
    alpha: f64,
    rotation: f64,
) -> PyResult<Bound<'py, PyArray1<C>>> {
    // The same checks, in the same order, as the presets themselves (n, then the parameters,
    // then the memory), so both raise the same error.
    let v = match kind {
        "darboux" => py.detach(|| presets::darboux_eigenvalues(n, lam)),
        "centroid_gathering" => py.detach(|| {
            presets::centroid_gathering_eigenvalues(
                n,
                C::new(alpha, 0.0),
                C::new((1.0 - alpha) / (n.max(2) as f64 - 1.0), 0.0),
                lam,
            )
        }),
        "cyclic_pursuit" => py.detach(|| presets::cyclic_pursuit_eigenvalues(n, lam, rotation)),
        other => return Err(PyValueError::new_err(format!("unknown preset {other:?}"))),
    };
    Ok(PyArray1::from_vec(py, v.map_err(|e| to_pyerr(py, e))?))
}

/// Planar real-linear dynamics: x and y evolve under two real λ-circulants.
#[pyclass(name = "PlanarSystem", module = "lambdacirc._core", frozen)]
pub struct PyPlanar {
    inner: dy::PlanarSystem,
}

#[pymethods]
impl PyPlanar {
    #[new]
    fn py_new(py: Python<'_>, x_op: &Bound<'_, PyAny>, y_op: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (x, y) = ((*op_of(x_op)?).clone(), (*op_of(y_op)?).clone());
        dy::PlanarSystem::new(x, y)
            .map(|inner| Self { inner })
            .map_err(|e| to_pyerr(py, e))
    }

    /// P(t) for p0 (N,) complex positions x + iy.
    #[pyo3(signature = (p0, t, time = "discrete"))]
    fn evolve<'py>(
        &self,
        py: Python<'py>,
        p0: &Bound<'py, PyAny>,
        t: &Bound<'py, PyAny>,
        time: &str,
    ) -> PyResult<Bound<'py, PyArray1<C>>> {
        let (tm, t) = time_and_t(time, t)?;
        let p = super::operator::vector_arg(py, p0, "p0")?;
        let r = py
            .detach(|| self.inner.evolve(&p, t, tm))
            .map_err(|e| to_pyerr(py, e))?;
        Ok(PyArray1::from_vec(py, r))
    }

    /// (T+1, N) trajectory at steps 0…steps·dt or at the given times.
    #[pyo3(signature = (p0, steps = None, times = None, time = "discrete", dt = 1.0))]
    fn trajectory<'py>(
        &self,
        py: Python<'py>,
        p0: &Bound<'py, PyAny>,
        steps: Option<usize>,
        times: Option<Vec<f64>>,
        time: &str,
        dt: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let tm = time_arg(time)?;
        let n = self.inner.n();
        let ts: Vec<f64> = match (steps, times) {
            (Some(s), None) => {
                // The result's size is checked (and its memory found) before the times are
                // listed, so an impossible request costs nothing.
                let rows = s.checked_add(1).ok_or_else(|| steps_too_large(py, s, n))?;
                let len = checked_len::<C>("the planar trajectory", PLANAR_HINT, rows, n)
                    .map_err(|e| to_pyerr(py, e))?;
                drop(
                    try_with_capacity::<C>("the planar trajectory", PLANAR_HINT, len)
                        .map_err(|e| to_pyerr(py, e))?,
                );
                let step = if tm == Time::Discrete { 1.0 } else { dt };
                (0..rows).map(|k| k as f64 * step).collect()
            }
            (None, Some(t)) => t,
            _ => {
                return Err(PyValueError::new_err(
                    "give exactly one of steps= or times=",
                ))
            }
        };
        let p = super::operator::vector_arg(py, p0, "p0")?;
        let r = py
            .detach(|| self.inner.trajectory(&p, &ts, tm))
            .map_err(|e| to_pyerr(py, e))?;
        Ok(PyArray1::from_vec(py, r).reshape([ts.len(), n])?.into_any())
    }

    /// dict(formation, rate_x, rate_y, configuration, fit).
    #[pyo3(signature = (p0, time = "discrete"))]
    fn asymptotics<'py>(
        &self,
        py: Python<'py>,
        p0: &Bound<'py, PyAny>,
        time: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let tm = time_arg(time)?;
        let p = super::operator::vector_arg(py, p0, "p0")?;
        let (f, fit, rx, ry, q) = py
            .detach(|| self.inner.asymptotics(&p, tm))
            .map_err(|e| to_pyerr(py, e))?;
        let d = PyDict::new(py);
        d.set_item("formation", f.as_str())?;
        d.set_item("rate_x", rx)?;
        d.set_item("rate_y", ry)?;
        d.set_item("configuration", PyArray1::from_vec(py, q))?;
        d.set_item("fit", fit_dict(py, &fit)?)?;
        Ok(d)
    }

    /// Pickling: rebuilt as PlanarSystem(x_op, y_op).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let inner = &slf.get().inner;
        let x = Bound::new(py, PyLambdaCirculant::wrap(inner.x_operator().clone()))?;
        let y = Bound::new(py, PyLambdaCirculant::wrap(inner.y_operator().clone()))?;
        PyTuple::new(
            py,
            [
                slf.get_type().into_any(),
                PyTuple::new(py, [x.into_any(), y.into_any()])?.into_any(),
            ],
        )
    }
}

/// What to call instead of asking for a planar trajectory too large to hold.
const PLANAR_HINT: &str = "compute the configurations you need one at a time with \
                           PlanarSystem.evolve(p0, t), or fewer steps at once";

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyAsymptotics>()?;
    m.add_class::<PyPlanar>()?;
    m.add_class::<PyTrajectoryIter>()?;
    m.add_function(wrap_pyfunction!(trajectory_iter, m)?)?;
    m.add_function(wrap_pyfunction!(evolve, m)?)?;
    m.add_function(wrap_pyfunction!(evolve_modes, m)?)?;
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(from_modes, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(asymptotics, m)?)?;
    m.add_function(wrap_pyfunction!(_asymptotics_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(classify, m)?)?;
    m.add_function(wrap_pyfunction!(is_similarity_invariant, m)?)?;
    m.add_function(wrap_pyfunction!(evolve_about_beacon, m)?)?;
    m.add_function(wrap_pyfunction!(beacon_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(darboux, m)?)?;
    m.add_function(wrap_pyfunction!(centroid_gathering, m)?)?;
    m.add_function(wrap_pyfunction!(centroid_gathering_weights, m)?)?;
    m.add_function(wrap_pyfunction!(cyclic_pursuit, m)?)?;
    m.add_function(wrap_pyfunction!(preset_eigenvalues, m)?)?;
    Ok(())
}
