//! The `PlanarSystem` class: x and y evolving under two real λ-circulants
//! (`crate::dynamics::PlanarSystem`), with pickling.

use super::args::{time_and_t, time_arg};
use super::asymptotics::fit_dict;
use super::convert::vector_arg;
use super::errors::with_hint;
use super::operator::{op_of, PyLambdaCirculant};
use crate::dynamics as dy;
use num_complex::Complex64;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

type C = Complex64;

/// Planar real-linear dynamics: x(t+1) = A x(t) and y(t+1) = B y(t) (discrete), or
/// x' = A x, y' = B y (continuous), for two real λ-circulants A = ``x_op``, B = ``y_op``.
///
/// Positions are complex numbers x + iy, as everywhere in lambdacirc; with A = B the system
/// is the complex swarm of A. Both operators must be real and of the same size N.
///
/// Parameters
/// ----------
/// x_op, y_op : LambdaCirculant
///     The real operators of the x and y coordinates.
///
/// Notes
/// -----
/// Methods: ``evolve(p0, t, time='discrete')`` (P(t)), ``trajectory(p0, steps=None,
/// times=None, time='discrete', dt=1.0)`` (every P(t), shape (T+1, N)) and
/// ``asymptotics(p0, time='discrete')`` (a dict: the formation, the rate of each coordinate,
/// the limiting configuration and its fit).
#[pyclass(name = "PlanarSystem", module = "lambdacirc._core", frozen)]
pub struct PyPlanar {
    inner: dy::PlanarSystem,
}

#[pymethods]
impl PyPlanar {
    #[new]
    #[pyo3(text_signature = "(x_op, y_op)")]
    fn py_new(x_op: &Bound<'_, PyAny>, y_op: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (x, y) = ((*op_of(x_op)?).clone(), (*op_of(y_op)?).clone());
        Ok(Self {
            inner: dy::PlanarSystem::new(x, y)?,
        })
    }

    /// P(t) for p0 (N,) complex positions x + iy.
    ///
    /// x(t) = A^t x(0), y(t) = B^t y(0) (or the flows e^{tA}, e^{tB}), returned as x + iy.
    ///
    /// Parameters
    /// ----------
    /// p0 : array_like of complex, shape (N,)
    ///     The initial positions x + iy.
    /// t : int or float
    ///     The time (an integer ≥ 0 for "discrete").
    /// time : {"discrete", "continuous"}
    ///
    /// Returns
    /// -------
    /// ndarray of complex128, shape (N,)
    #[pyo3(signature = (p0, t, time = "discrete"))]
    fn evolve<'py>(
        &self,
        py: Python<'py>,
        p0: &Bound<'py, PyAny>,
        t: &Bound<'py, PyAny>,
        time: &str,
    ) -> PyResult<Bound<'py, PyArray1<C>>> {
        let (tm, t) = time_and_t(time, t)?;
        let p = vector_arg(py, p0, "p0")?;
        let r = py.detach(|| self.inner.evolve(&p, t, tm))?;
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
        let r = match (steps, times) {
            (Some(s), None) => {
                let p = vector_arg(py, p0, "p0")?;
                py.detach(|| self.inner.trajectory_steps(&p, s, tm, dt))
                    .map_err(|e| with_hint(e, "the planar trajectory", PLANAR_HINT))?
            }
            (None, Some(ts)) => {
                let p = vector_arg(py, p0, "p0")?;
                py.detach(|| self.inner.trajectory(&p, &ts, tm))?
            }
            _ => {
                return Err(PyValueError::new_err(
                    "give exactly one of steps= or times=",
                ))
            }
        };
        let rows = r.len() / n;
        Ok(PyArray1::from_vec(py, r).reshape([rows, n])?.into_any())
    }

    /// dict(formation, rate_x, rate_y, configuration, fit).
    ///
    /// The long-run behaviour of each coordinate (``rate_x``, ``rate_y``: as
    /// ``Asymptotics.rate`` of A and of B for p0's x and y), and the formation and fit of the
    /// limiting configuration they make together.
    ///
    /// Parameters
    /// ----------
    /// p0 : array_like of complex, shape (N,)
    ///     The initial positions x + iy.
    /// time : {"discrete", "continuous"}
    ///
    /// Returns
    /// -------
    /// dict
    ///     ``formation`` (a label as ``classify`` gives), ``rate_x``, ``rate_y``,
    ///     ``configuration`` (the normalised limiting configuration, shape (N,)) and ``fit``.
    #[pyo3(signature = (p0, time = "discrete"))]
    fn asymptotics<'py>(
        &self,
        py: Python<'py>,
        p0: &Bound<'py, PyAny>,
        time: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let tm = time_arg(time)?;
        let p = vector_arg(py, p0, "p0")?;
        let (f, fit, rx, ry, q) = py.detach(|| self.inner.asymptotics(&p, tm))?;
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
