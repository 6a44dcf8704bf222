//! The `MultilevelCirculant` Python class on the shared operator methods (`pyoperator`):
//! construction from a d-dimensional generator, its levels and factors, eigenvalues, solve,
//! inverse, the algebra (`@`, `+`, `-`, `*`, `**`, `.T`, `.H`), pickling and `repr`.

use super::args::{lambda_arg, power_exponent, scalar_operand};
use super::convert::{complex_array, new_array, tuple_str};
use super::operator::fmt_complex;
use super::pyoperator::{operator_pymethods, PyOperator};
use crate::multilevel::MultilevelCirculant;
use crate::operator::Op;
use num_complex::Complex64;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::Arc;

type C = Complex64;

/// The d-level λ-circulant Φ of shape (n_1, …, n_d) with generator ``m`` and one factor per
/// level ``lams``.
///
/// ``Φ[j, k] = m[(k − j) mod n] · Π_l (lams[l] if k_l < j_l else 1)`` for multi-indices j, k
/// flattened in C order (the first level varies slowest), so N = n_1·…·n_d. For d = 1 it is
/// ``LambdaCirculant(m, lams[0])`` (row convention); for a separable m the Kronecker product
/// of the levels' λ-circulants. Products, solves and eigenvalues cost O(N log N).
///
/// Parameters
/// ----------
/// m : array_like of complex, shape (n_1, …, n_d)
///     The generator (finite), every n_l ≥ 1, d ≥ 1.
/// lams : sequence of d complex
///     The factor λ_l of each level (finite; 0 allowed).
///
/// Notes
/// -----
/// Vectors are flat (N,) in C order (``x.reshape(levels)`` is the grid); ``op @ x`` for x of
/// shape (N,) or (..., N, K) follows numpy's matmul, ``op.apply(X)`` maps the rows of X of
/// shape (..., N) or the grids of X of shape (..., n_1, …, n_d) (the result of X's shape).
/// ``eigenvalues()`` has shape ``levels``, each level in the 1-D mode order. Results are
/// float64 for a real operator (``is_real``) with real data, else complex128.
///
/// Examples
/// --------
/// >>> import numpy as np, lambdacirc as lc
/// >>> op = lc.MultilevelCirculant(np.arange(6.0).reshape(2, 3), [1.0, -1.0])
/// >>> op.levels, op.n
/// ((2, 3), 6)
/// >>> bool(np.allclose(op.to_dense() @ np.ones(6), op @ np.ones(6)))
/// True
#[pyclass(name = "MultilevelCirculant", module = "lambdacirc._core", frozen)]
pub struct PyMultilevelCirculant {
    pub(crate) inner: Arc<MultilevelCirculant>,
}

impl PyMultilevelCirculant {
    pub(crate) fn wrap(op: MultilevelCirculant) -> Self {
        Self {
            inner: Arc::new(op),
        }
    }

    fn other_op(other: &Bound<'_, PyAny>) -> Option<Arc<MultilevelCirculant>> {
        other
            .cast::<PyMultilevelCirculant>()
            .ok()
            .map(|o| o.get().inner.clone())
    }

    /// A new Python object of `op` (the algebra's results).
    fn new_op(op: MultilevelCirculant, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(Bound::new(py, Self::wrap(op))?.into_any().unbind())
    }

    /// The generator as an array of shape `levels`.
    fn grid<'py>(&self, py: Python<'py>, v: &[C]) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let arr = new_array(py, self.inner.shape())?;
        // SAFETY: the array was just created and not yet handed to Python.
        unsafe { arr.as_slice_mut()? }.copy_from_slice(v);
        Ok(arr)
    }
}

/// The generator and the factors of the constructors: m of any shape with d ≥ 1 axes, one
/// factor per axis.
fn parts(
    py: Python<'_>,
    m: &Bound<'_, PyAny>,
    lams: &Bound<'_, PyAny>,
    what: &'static str,
) -> PyResult<(Vec<C>, Vec<usize>, Vec<C>)> {
    let a = complex_array(py, m, what)?;
    let shape = a.shape().to_vec();
    if shape.is_empty() {
        return Err(PyValueError::new_err(format!(
            "{what} must have at least one axis (one per level), got a scalar"
        )));
    }
    if lams.is_instance_of::<pyo3::types::PyString>() || !lams.hasattr("__len__")? {
        return Err(PyTypeError::new_err(format!(
            "lams must be a sequence of {} numbers (one per level), got {}",
            shape.len(),
            lams.get_type().name()?
        )));
    }
    let mut factors = Vec::with_capacity(shape.len());
    for l in lams.try_iter()? {
        factors.push(lambda_arg(&l?)?);
    }
    if factors.len() != shape.len() {
        return Err(PyValueError::new_err(format!(
            "lams must have one factor per level of {what} (shape {}): expected {}, got {}",
            tuple_str(&shape),
            shape.len(),
            factors.len()
        )));
    }
    Ok((a.to_vec()?, shape, factors))
}

impl PyOperator for PyMultilevelCirculant {
    const CLASS: &'static str = "MultilevelCirculant";
    const NOUN: &'static str = "the operator";
    const SYMBOL: &'static str = "op";
    fn size(&self) -> usize {
        self.inner.n()
    }
    fn is_real(&self) -> bool {
        self.inner.is_real()
    }
    fn levels(&self) -> Option<&[usize]> {
        Some(self.inner.shape())
    }
    fn apply_complex(&self, x: &[C], y: &mut [C], op: Op) -> crate::Result<()> {
        self.inner.apply_into(x, y, op)
    }
    fn apply_real(&self, x: &[f64], y: &mut [f64], op: Op) -> crate::Result<()> {
        self.inner.apply_into(x, y, op)
    }
    fn dense(&self, d: &mut [C]) {
        let n = self.inner.n();
        for (j, row) in d.chunks_exact_mut(n).enumerate() {
            for (k, v) in row.iter_mut().enumerate() {
                *v = self.inner.entry(j, k);
            }
        }
    }
    /// `op @ other` for another MultilevelCirculant of the same levels and factors.
    fn operator_product<'py>(
        &self,
        py: Python<'py>,
        other: &Bound<'py, PyAny>,
    ) -> PyResult<Option<Bound<'py, PyAny>>> {
        match Self::other_op(other) {
            Some(o) => Ok(Some(
                Bound::new(py, Self::wrap(self.inner.product(&o)?))?.into_any(),
            )),
            None => Ok(None),
        }
    }
}

operator_pymethods!(PyMultilevelCirculant, {
    #[new]
    #[pyo3(signature = (m, lams), text_signature = "(m, lams)")]
    fn py_new(py: Python<'_>, m: &Bound<'_, PyAny>, lams: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (m, shape, lams) = parts(py, m, lams, "m")?;
        Ok(Self::wrap(MultilevelCirculant::new(m, shape, lams)?))
    }

    /// The column convention: Ψ[j, k] = c[(j − k) mod n]·Π_l (lams[l] if j_l < k_l else 1),
    /// i.e. Φ(c, 1/lams)ᵀ (every factor nonzero).
    #[staticmethod]
    #[pyo3(signature = (c, lams), text_signature = "(c, lams)")]
    fn from_first_column(
        py: Python<'_>,
        c: &Bound<'_, PyAny>,
        lams: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let (c, shape, lams) = parts(py, c, lams, "c")?;
        Ok(Self::wrap(MultilevelCirculant::from_first_column(
            c, shape, lams,
        )?))
    }

    /// (n_1, …, n_d).
    #[getter]
    fn levels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.inner.shape())
    }

    /// The factors (λ_1, …, λ_d).
    #[getter]
    fn lams<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.inner.lambdas())
    }

    /// The generator m, shape ``levels`` (a copy).
    #[getter]
    fn generator<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        self.grid(py, self.inner.generator())
    }

    /// The eigenvalues, shape ``levels``: μ[k] = Σ_j m[j]·Π_l (γ_l ω_l^{−k_l})^{j_l},
    /// γ_l = λ_l^(1/n_l) (principal root), ω_l = e^{2πi/n_l}; each level in the 1-D order.
    fn eigenvalues<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        self.grid(py, self.inner.eigenvalues())
    }

    /// Φᵀ as a MultilevelCirculant (every factor nonzero).
    #[getter(T)]
    fn transpose(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.transpose()?))
    }

    /// Φᴴ as a MultilevelCirculant (every factor nonzero).
    #[getter(H)]
    fn adjoint(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.adjoint()?))
    }

    /// x with Φx = b for b of shape (N,) (flat, C order) or of shape ``levels``; the result
    /// has b's shape. A singular Φ, or a solve whose backward error cannot be certified,
    /// raises numpy.linalg.LinAlgError.
    fn solve<'py>(&self, py: Python<'py>, b: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let a = complex_array(py, b, "b")?;
        let n = self.inner.n();
        if a.shape() != [n] && a.shape() != self.inner.shape() {
            return Err(PyValueError::new_err(format!(
                "b must have shape ({n},) or the levels' shape {}, got {}",
                tuple_str(self.inner.shape()),
                tuple_str(a.shape())
            )));
        }
        let x = self.inner.solve(&a.to_vec()?)?;
        let arr = new_array(py, a.shape())?;
        // SAFETY: the array was just created and not yet handed to Python.
        unsafe { arr.as_slice_mut()? }.copy_from_slice(&x);
        Ok(arr.into_any())
    }

    /// Φ⁻¹ as a MultilevelCirculant (LinAlgError if singular).
    fn inv(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.inverse()?))
    }

    fn __add__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match Self::other_op(other) {
            Some(o) => Self::new_op(self.inner.sum(&o)?, py),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __sub__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match Self::other_op(other) {
            Some(o) => Self::new_op(self.inner.difference(&o)?, py),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __mul__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match scalar_operand(other)? {
            Some(s) => Self::new_op(self.inner.scale(s)?, py),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __rmul__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.__mul__(py, other)
    }

    fn __neg__(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.scale(C::new(-1.0, 0.0))?))
    }

    fn __pow__(&self, k: &Bound<'_, PyAny>, modulo: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let k = power_exponent(k, modulo)?;
        Ok(Self::wrap(self.inner.powi(k)?))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let m = me.grid(py, me.inner.generator())?;
        let lams = PyTuple::new(py, me.inner.lambdas())?;
        PyTuple::new(
            py,
            [
                slf.get_type().into_any(),
                PyTuple::new(py, [m.into_any(), lams.into_any()])?.into_any(),
            ],
        )
    }

    /// "MultilevelCirculant(levels=(…), lams=(…))".
    fn __repr__(&self) -> String {
        let lams: Vec<String> = self
            .inner
            .lambdas()
            .iter()
            .map(|&z| fmt_complex(z))
            .collect();
        format!(
            "MultilevelCirculant(levels={}, lams=({}{}))",
            tuple_str(self.inner.shape()),
            lams.join(", "),
            if lams.len() == 1 { "," } else { "" }
        )
    }
});
