//! The long-run formation: `asymptotics` (the `Asymptotics` class, its repr, equality and
//! pickled state) and `classify`. The analysis runs in `crate::dynamics` with the GIL
//! released; this file converts arguments and results.

use super::args::time_arg;
use super::convert::vector_arg;
use super::operator::op_of;
use crate::dynamics::{self as dy, Asymptotics, Convergence, Formation, FormationFit, Time};
use num_complex::Complex64;
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

type C = Complex64;

/// The long-run description of a swarm P(t) = Φ^t p0 (discrete) or e^{tΦ} p0 (continuous).
///
/// Made by ``lambdacirc.asymptotics(op, p0=None, time='discrete', tie_rtol=None)`` (and
/// ``PlanarSystem.asymptotics``), not constructed directly; immutable, comparable with ``==``,
/// picklable.
///
/// Attributes
/// ----------
/// time : "discrete" or "continuous"
/// dominant_modes, dominant_eigenvalues : the modes l (paper's order) of largest |μ_l|
///     (discrete) or Re μ_l (continuous) present in p0, and their eigenvalues μ_l
/// rate, rotation : |μ| and arg μ per step (discrete), or Re μ and Im μ per unit time
/// next_modes, gap : the next modes, and |μ_next|/|μ_dom| (discrete) or
///     Re μ_dom − Re μ_next (continuous); None when nothing follows
/// convergence : "converges", "bounded" or "diverges"
/// formation : the shape P(t) tends to (up to similarity): "point", "collinear",
///     "regular_polygon", "ellipse", "spiral", "elliptic_spiral" or "irregular"
/// fit : dict of the numbers behind the label (centre, spread, ratios, residuals)
/// configuration : the normalised limiting configuration (N,)
/// limit : the fixed limit positions when P(t) converges to a non-zero point, else None
/// arrival : the same description of P(t) − limit (how the limit is approached), or None
#[pyclass(name = "Asymptotics", module = "lambdacirc._core", frozen)]
pub struct PyAsymptotics {
    inner: Asymptotics,
}

/// The numbers behind a formation label, as a dict.
pub(crate) fn fit_dict<'py>(py: Python<'py>, f: &dy::FormationFit) -> PyResult<Bound<'py, PyDict>> {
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
    let convergence = Convergence::ALL
        .into_iter()
        .find(|c| c.as_str() == head.7)
        .ok_or_else(bad)?;
    let formation = Formation::ALL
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
pub(crate) fn _asymptotics_from_state(state: &Bound<'_, PyAny>) -> PyResult<PyAsymptotics> {
    from_state(state).map(|inner| PyAsymptotics { inner })
}

/// The long-run formation: asymptotics(op, p0=None, time="discrete", tie_rtol=None).
///
/// The dominant modes of the swarm P(t) = Φ^t p0 (or e^{tΦ} p0) — those of largest |μ_l|
/// (discrete) or Re μ_l (continuous) among the modes p0 excites — give the formation P(t)
/// tends to, its rate and whether it converges, from the N eigenvalues alone (no
/// simulation). Modes tie when their rates differ by at most tie_rtol·max|μ|; the default is
/// the eigenvalues' error bound 4ε·max(1, log₂N). The GIL is released while it runs. A str
/// in p0's place is a TypeError (p0 comes before time, as in evolve(op, p0, t, time)).
///
/// Parameters
/// ----------
/// op : LambdaCirculant
///     Φ, N×N.
/// p0 : array_like of complex, shape (N,), optional
///     The initial configuration; None for the modes of Φ alone (every mode present).
/// time : {"discrete", "continuous"}
///     P(t+1) = ΦP(t) or dP/dt = ΦP(t).
/// tie_rtol : float, optional
///     The relative tolerance under which two rates tie (finite, ≥ 0).
///
/// Returns
/// -------
/// Asymptotics
///     The dominant and next modes, the rate, the convergence, the formation and its fit,
///     and, for a non-zero limit point, the limit and the arrival towards it.
#[pyfunction]
#[pyo3(
    signature = (op, p0 = None, time = None, tie_rtol = None),
    text_signature = "(op, p0=None, time='discrete', tie_rtol=None)"
)]
pub(crate) fn asymptotics(
    py: Python<'_>,
    op: &Bound<'_, PyAny>,
    p0: Option<&Bound<'_, PyAny>>,
    time: Option<&Bound<'_, PyAny>>,
    tie_rtol: Option<f64>,
) -> PyResult<PyAsymptotics> {
    let o = op_of(op)?;
    if let Some(t) = p0.filter(|t| t.is_instance_of::<PyString>()) {
        return Err(PyTypeError::new_err(format!(
            "p0 must be an array of positions, got the str {}: the order is \
             asymptotics(op, p0, time) (or keywords: asymptotics(op, time={}))",
            t.repr()?,
            t.repr()?
        )));
    }
    let tm = match time {
        None => Time::Discrete,
        // PyBackedStr, not &str: abi3 before Python 3.10 cannot borrow a str's UTF-8.
        Some(t) => time_arg(&t.extract::<pyo3::pybacked::PyBackedStr>().map_err(|_| {
            PyTypeError::new_err(format!(
                "time must be 'discrete' or 'continuous', got {}",
                t.get_type()
                    .name()
                    .map(|s| s.to_string())
                    .unwrap_or_default()
            ))
        })?)?,
    };
    let p = match p0 {
        Some(p) if !p.is_none() => Some(vector_arg(py, p, "p0")?),
        _ => None,
    };
    // The core touches no Python object: the GIL is released for the whole analysis.
    let inner = py.detach(|| dy::asymptotics(&o, tm, p.as_deref(), tie_rtol))?;
    Ok(PyAsymptotics { inner })
}

/// Label a configuration: returns (formation, fit dict).
///
/// The first test that passes names it: a point, collinear (σ₂/σ₁ ≤ rtol), a regular polygon
/// or a spiral (Q_{k+1} = aQ_k + b fits, |a| = 1 or not), an ellipse, an elliptic spiral,
/// otherwise irregular. The label is scale invariant (Q and 2^k·Q get the same label and fit).
///
/// Parameters
/// ----------
/// points : array_like of complex, shape (N,)
///     One configuration, finite, N ≥ 1.
/// rtol : float
///     The relative tolerance of every fit (finite, ≥ 0).
///
/// Returns
/// -------
/// formation : FormationName
///     "point", "collinear", "regular_polygon", "ellipse", "spiral", "elliptic_spiral" or
///     "irregular".
/// fit : dict
///     The fits behind the label: ``center``, ``spread``, ``collinearity``, ``ratio``,
///     ``ratio_residual``, ``affine_trace``, ``affine_residual``, ``spiral_recurrence``,
///     ``spiral_residual``.
#[pyfunction]
#[pyo3(signature = (points, rtol = 1e-6))]
pub(crate) fn classify<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    rtol: f64,
) -> PyResult<(&'static str, Bound<'py, PyDict>)> {
    let q = vector_arg(py, points, "points")?;
    let (f, fit) = py.detach(|| dy::classify(&q, rtol))?;
    Ok((f.as_str(), fit_dict(py, &fit)?))
}
