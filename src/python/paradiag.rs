//! The private ParaDiag bindings that `lambdacirc.paradiag` builds on: `_ParadiagTime` (the
//! scaled time FFT), `_ParadiagDiagonal` (the one-pass P_α⁻¹ for diagonal spatial blocks),
//! `_paradiag_time_products` (B_j U) and `_paradiag_apply_diagonal` (K U). Arrays are
//! time-major (N_t, N_x) (or (N_t,), N_x = 1); any numeric array is accepted (converted once
//! to C-contiguous complex128), results are complex128; the numerics run with the GIL
//! released from [`DETACH_MIN`] points.

use super::convert::{complex_array, map_last_axis_out, new_array, tuple_str, Input, DETACH_MIN};
use crate::paradiag::{time_products, AllAtOnce, DiagonalPreconditioner, TimeTransform};
use num_complex::Complex64;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};
use std::sync::Arc;

type C = Complex64;

/// α as a complex number (TypeError for a non-number, OverflowError beyond a double).
pub(crate) fn alpha_arg(obj: &Bound<'_, PyAny>) -> PyResult<C> {
    if obj.is_none() || obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "alpha must be a number, got {}",
            obj.get_type().name()?
        )));
    }
    obj.extract::<C>().map_err(|e| {
        if e.is_instance_of::<PyOverflowError>(obj.py()) {
            super::args::too_large_for_double("alpha", obj)
        } else {
            PyTypeError::new_err(format!(
                "alpha must be a complex number, got {}",
                obj.get_type()
                    .name()
                    .map(|s| s.to_string())
                    .unwrap_or_default()
            ))
        }
    })
}

/// A (J, L) table (columns or diagonals) as J vectors.
fn table(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &'static str) -> PyResult<Vec<Vec<C>>> {
    let a = complex_array(py, obj, what)?;
    let (j, l) = match a.shape() {
        &[j, l] => (j, l),
        s => {
            return Err(PyValueError::new_err(format!(
                "{what} must be a 2-D array of shape (J, length), one row per term, got shape {}",
                tuple_str(s)
            )))
        }
    };
    let flat = a.to_vec()?;
    if l == 0 {
        return Ok(vec![Vec::new(); j]);
    }
    Ok(flat.chunks(l).map(<[C]>::to_vec).collect())
}

/// (N_t, N_x) of a time-major array of shape (N_t, N_x) or (N_t,).
fn grid(x: &Input<'_>, n_t: usize, what: &str) -> PyResult<usize> {
    match x.shape() {
        &[n] if n == n_t => Ok(1),
        &[n, nx] if n == n_t => Ok(nx),
        s => Err(PyValueError::new_err(format!(
            "{what} must have shape (N_t, N_x) or (N_t,) with N_t = {n_t} (time-major: row n is \
             time step n), got shape {}",
            tuple_str(s)
        ))),
    }
}

/// A new (rows, cols) array holding the row-major `v`.
fn matrix<'py>(
    py: Python<'py>,
    v: &[C],
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let arr = new_array(py, &[rows, cols])?;
    // SAFETY: the array was just created and not yet handed to Python.
    unsafe { arr.as_slice_mut()? }.copy_from_slice(v);
    Ok(arr)
}

/// The scaled FFT along time of ParaDiag (private; see ``lambdacirc.paradiag``):
/// Γ = diag(alpha**(n/N_t)) (principal root), ``to_modes(r)`` = F·Γ·r and
/// ``from_modes(rhat)`` = Γ⁻¹·F⁻¹·rhat (with the 1/N_t) along axis 0 of time-major arrays.
#[pyclass(name = "_ParadiagTime", module = "lambdacirc._core", frozen)]
pub struct PyParadiagTime {
    inner: Arc<TimeTransform>,
}

#[pymethods]
impl PyParadiagTime {
    #[new]
    #[pyo3(text_signature = "(n_t, alpha)")]
    fn py_new(n_t: usize, alpha: &Bound<'_, PyAny>) -> PyResult<Self> {
        let alpha = alpha_arg(alpha)?;
        Ok(Self {
            inner: Arc::new(TimeTransform::new(n_t, alpha)?),
        })
    }

    /// N_t.
    #[getter]
    fn n_t(&self) -> usize {
        self.inner.n_t()
    }

    /// α.
    #[getter]
    fn alpha(&self) -> C {
        self.inner.alpha()
    }

    /// cond(V) = max(|α|, 1/|α|)**((N_t-1)/N_t).
    #[getter]
    fn condition(&self) -> f64 {
        self.inner.condition()
    }

    /// F·Γ·r along axis 0 of r, shape (N_t, N_x) or (N_t,): row k is mode k.
    fn to_modes<'py>(
        &self,
        py: Python<'py>,
        r: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let x = complex_array(py, r, "r")?;
        let n_x = grid(&x, self.inner.n_t(), "r")?;
        let last = *x.shape().last().unwrap_or(&0);
        let t = &self.inner;
        map_last_axis_out(py, &x, last, None, |xs, ys| t.to_modes(xs, n_x, ys))
    }

    /// Γ⁻¹·F⁻¹·rhat (with the 1/N_t) along axis 0: the inverse of ``to_modes``.
    // The name is the interface's (the pair to_modes / from_modes of the whole crate).
    #[allow(clippy::wrong_self_convention)]
    fn from_modes<'py>(
        &self,
        py: Python<'py>,
        rhat: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let x = complex_array(py, rhat, "rhat")?;
        let n_x = grid(&x, self.inner.n_t(), "rhat")?;
        let last = *x.shape().last().unwrap_or(&0);
        let t = &self.inner;
        map_last_axis_out(py, &x, last, None, |xs, ys| t.from_modes(xs, n_x, ys))
    }

    /// The shift coefficients d[k, j] = (F·Γ·c_j)[k] of columns of shape (J, N_t): shape
    /// (N_t, J).
    fn shifts<'py>(
        &self,
        py: Python<'py>,
        columns: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let cols = table(py, columns, "columns")?;
        let n_t = self.inner.n_t();
        let j = cols.len();
        let mut out = crate::alloc::try_filled(
            "the shift coefficients",
            "",
            crate::alloc::checked_len::<C>("the shift coefficients", "", n_t, j)?,
            C::new(0.0, 0.0),
        )?;
        for (jj, c) in cols.iter().enumerate() {
            if c.len() != n_t {
                return Err(PyValueError::new_err(format!(
                    "columns must have shape (J, N_t) with N_t = {n_t}, got rows of length {}",
                    c.len()
                )));
            }
            let d = self.inner.shifts(c)?;
            for (k, v) in d.into_iter().enumerate() {
                out[k * j + jj] = v;
            }
        }
        matrix(py, &out, n_t, j)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let t = &slf.get().inner;
        let args = (t.n_t(), t.alpha()).into_pyobject(py)?;
        PyTuple::new(py, [slf.get_type().into_any(), args.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "_ParadiagTime(n_t={}, alpha={})",
            self.inner.n_t(),
            self.inner.alpha()
        )
    }
}

/// P_α⁻¹ for diagonal spatial blocks (private; see ``lambdacirc.paradiag``): columns of shape
/// (J, N_t) (the c_j), diagonals of shape (J, N_x) (the a_j), alpha. ``solve(r)`` applies
/// P_α⁻¹ to a time-major r of shape (N_t, N_x) (or flat, (N_t·N_x,)) in one pass.
#[pyclass(name = "_ParadiagDiagonal", module = "lambdacirc._core", frozen)]
pub struct PyParadiagDiagonal {
    inner: Arc<DiagonalPreconditioner>,
}

#[pymethods]
impl PyParadiagDiagonal {
    #[new]
    #[pyo3(text_signature = "(columns, diagonals, alpha)")]
    fn py_new(
        py: Python<'_>,
        columns: &Bound<'_, PyAny>,
        diagonals: &Bound<'_, PyAny>,
        alpha: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let cols = table(py, columns, "columns")?;
        let diags = table(py, diagonals, "diagonals")?;
        let alpha = alpha_arg(alpha)?;
        let p = py.detach(|| DiagonalPreconditioner::new(&cols, &diags, alpha))?;
        Ok(Self { inner: Arc::new(p) })
    }

    /// N_t.
    #[getter]
    fn n_t(&self) -> usize {
        self.inner.n_t()
    }

    /// N_x.
    #[getter]
    fn n_x(&self) -> usize {
        self.inner.n_x()
    }

    /// α.
    #[getter]
    fn alpha(&self) -> C {
        self.inner.alpha()
    }

    /// cond(V) = max(|α|, 1/|α|)**((N_t-1)/N_t).
    #[getter]
    fn condition(&self) -> f64 {
        self.inner.transform().condition()
    }

    /// The shift coefficients d[k, j], shape (N_t, J).
    #[getter]
    fn shifts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        matrix(
            py,
            self.inner.shifts(),
            self.inner.n_t(),
            self.inner.terms(),
        )
    }

    /// The columns c_j, shape (J, N_t).
    #[getter]
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        matrix(
            py,
            self.inner.columns(),
            self.inner.terms(),
            self.inner.n_t(),
        )
    }

    /// The diagonals a_j, shape (J, N_x).
    #[getter]
    fn diagonals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        matrix(
            py,
            self.inner.diagonals(),
            self.inner.terms(),
            self.inner.n_x(),
        )
    }

    /// P_α⁻¹ r for r of shape (N_t, N_x) or (N_t·N_x,) (time-major), the result of r's shape;
    /// into ``out`` when given (complex128, r's shape, C-contiguous, aligned, writeable, not
    /// overlapping r), so that an iteration reuses one result array.
    #[pyo3(signature = (r, out=None))]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        r: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let x = complex_array(py, r, "r")?;
        let (n_t, n_x) = (self.inner.n_t(), self.inner.n_x());
        let ok = match *x.shape() {
            [a, b] => a == n_t && b == n_x,
            [a] => Some(a) == n_t.checked_mul(n_x),
            _ => false,
        };
        if !ok {
            return Err(PyValueError::new_err(format!(
                "r must have shape (N_t, N_x) = ({n_t}, {n_x}) (time-major) or ({},), got shape {}",
                n_t.saturating_mul(n_x),
                tuple_str(x.shape())
            )));
        }
        let last = *x.shape().last().unwrap_or(&0);
        let p = &self.inner;
        map_last_axis_out(py, &x, last, out, |xs, ys| p.solve_into(xs, ys))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let this = slf.get();
        let args = PyTuple::new(
            py,
            [
                this.columns(py)?.into_any(),
                this.diagonals(py)?.into_any(),
                this.inner.alpha().into_pyobject(py)?.into_any(),
            ],
        )?;
        PyTuple::new(py, [slf.get_type().into_any(), args.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "_ParadiagDiagonal(n_t={}, n_x={}, terms={}, alpha={})",
            self.inner.n_t(),
            self.inner.n_x(),
            self.inner.terms(),
            self.inner.alpha()
        )
    }
}

/// B_j U for columns of shape (J, N_t) and a time-major u of shape (N_t, N_x) (or (N_t,)):
/// shape (J,) + u.shape. B_j is lower-triangular Toeplitz with first column c_j (private;
/// see ``lambdacirc.paradiag``).
#[pyfunction]
pub fn _paradiag_time_products<'py>(
    py: Python<'py>,
    columns: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let cols = table(py, columns, "columns")?;
    let n_t = cols.first().map_or(0, Vec::len);
    let x = complex_array(py, u, "u")?;
    let n_x = grid(&x, n_t, "u")?;
    let mut shape = vec![cols.len()];
    shape.extend_from_slice(x.shape());
    let total: usize = x.shape().iter().product();
    let prods = x.read(|xs| {
        if total >= DETACH_MIN {
            py.detach(|| time_products(&cols, xs, n_x))
        } else {
            time_products(&cols, xs, n_x)
        }
    })??;
    let arr = new_array(py, &shape)?;
    // SAFETY: the array was just created and not yet handed to Python.
    let out = unsafe { arr.as_slice_mut()? };
    if total > 0 {
        for (o, p) in out.chunks_mut(total).zip(&prods) {
            o.copy_from_slice(p);
        }
    }
    Ok(arr)
}

/// K U = Σ_j (B_j ⊗ diag(a_j)) U for columns (J, N_t), diagonals (J, N_x) and a time-major u
/// of shape (N_t, N_x) (or flat (N_t·N_x,)): the result of u's shape (private; see
/// ``lambdacirc.paradiag``).
#[pyfunction]
pub fn _paradiag_apply_diagonal<'py>(
    py: Python<'py>,
    columns: &Bound<'py, PyAny>,
    diagonals: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let cols = table(py, columns, "columns")?;
    let diags = table(py, diagonals, "diagonals")?;
    let k = AllAtOnce::new(&cols, &diags)?;
    let x = complex_array(py, u, "u")?;
    let (n_t, n_x) = (k.n_t(), k.n_x());
    let ok = match *x.shape() {
        [a, b] => a == n_t && b == n_x,
        [a] => Some(a) == n_t.checked_mul(n_x),
        _ => false,
    };
    if !ok {
        return Err(PyValueError::new_err(format!(
            "u must have shape (N_t, N_x) = ({n_t}, {n_x}) (time-major) or ({},), got shape {}",
            n_t.saturating_mul(n_x),
            tuple_str(x.shape())
        )));
    }
    let last = *x.shape().last().unwrap_or(&0);
    map_last_axis_out(py, &x, last, None, |xs, ys| k.apply_into(xs, ys))
}
