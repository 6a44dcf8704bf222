//! The `Toeplitz` Python class (scipy.linalg.toeplitz's convention) and its products in
//! numpy's layouts: `matvec`/`rmatvec`/`tmatvec` (one vector, scipy's LinearOperator
//! convention), `apply` (every vector along an axis), `T @ x` (the columns) and `x @ T` (the
//! rows), with the same shape rules as `LambdaCirculant` (see `products`). Each converts its
//! arguments and makes one call into `crate::toeplitz`.

use super::args::{axis_index, short_str, trans_arg};
use super::convert::{
    array_of, complex_array, map_axis_out, map_last_axis_out, new_array, tuple_str, vector_arg,
};
use super::products::{real_axis_map, real_input_for};
use super::toeplitz_solve::PrecArg;
use crate::operator::Op;
use crate::toeplitz::{
    piecewise_coefficients, piecewise_rule, symbol_coefficients, symbol_grid, Toeplitz,
};
use num_complex::Complex64;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::Arc;

type C = Complex64;

/// The N×N Toeplitz matrix T with first column ``c`` and first row ``r``.
///
/// ``T[j, k] = c[j - k]`` for j ≥ k and ``r[k - j]`` for j < k, as scipy.linalg.toeplitz:
/// r[0] is ignored (the diagonal is c[0]), and r = conj(c) when omitted (a Hermitian T).
/// Products cost O(N log N) (a circulant embedding of size 2N, FFTs); solves are
/// preconditioned Krylov iterations (PCG for Hermitian T, GMRES otherwise) with a
/// λ-circulant preconditioner, or direct (Levinson, triangular).
///
/// Parameters
/// ----------
/// c : array_like of complex, shape (N,)
///     The first column (finite values, N ≥ 1).
/// r : array_like of complex, shape (N,), optional
///     The first row; default conj(c).
///
/// Operators: ``T @ x`` is Tx (x of shape (N,), or (..., N, K): each column), ``x @ T`` is
/// xᵀT; ``.T`` and ``.H`` are the transpose and adjoint Toeplitz matrices;
/// ``np.asarray(T)`` is the dense matrix. Instances are immutable and pickle.
///
/// Main methods: ``solve`` (Tx = b: ``preconditioner``, ``method``, ``rtol``, ``maxiter``,
/// ``full_output`` as in scipy.sparse.linalg; success only when the true residual meets
/// rtol), ``matvec``/``rmatvec``/``tmatvec``, ``apply`` (along an axis), ``to_dense``,
/// ``aslinearoperator`` (scipy), ``from_symbol`` (T_n(f) from a symbol f); properties
/// ``n``, ``shape``, ``dtype``, ``first_column``, ``first_row``, ``is_real``.
///
/// Examples
/// --------
/// >>> import lambdacirc as lc
/// >>> T = lc.Toeplitz([4.0, 1.0, 0.5, 0.0])       # symmetric positive definite
/// >>> x = T.solve([1.0, 2.0, 3.0, 4.0])            # PCG, Strang preconditioner
/// >>> bool(abs(T @ x - [1, 2, 3, 4]).max() < 1e-8)
/// True
#[pyclass(name = "Toeplitz", module = "lambdacirc._core", frozen)]
pub struct PyToeplitz {
    pub(crate) inner: Arc<Toeplitz>,
}

impl PyToeplitz {
    pub(crate) fn wrap(t: Toeplitz) -> Self {
        Self { inner: Arc::new(t) }
    }
}

fn matmul_scalar() -> PyErr {
    PyValueError::new_err("matmul: x is a scalar (0-d), but matmul needs at least one axis")
}

/// A short list "[a, b, c, ..., x, y, z]" of a vector for repr.
fn short_list(v: &[C]) -> String {
    let f = |z: &C| super::operator::fmt_complex(*z);
    let shown: Vec<String> = if v.len() <= 6 {
        v.iter().map(f).collect()
    } else {
        let mut s: Vec<String> = v[..3].iter().map(f).collect();
        s.push("...".into());
        s.extend(v[v.len() - 3..].iter().map(f));
        s
    };
    format!("[{}]", shown.join(", "))
}

#[pymethods]
impl PyToeplitz {
    #[new]
    #[pyo3(signature = (c, r = None), text_signature = "(c, r=None)")]
    fn py_new(
        py: Python<'_>,
        c: &Bound<'_, PyAny>,
        r: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let col = vector_arg(py, c, "c")?;
        let t = match r {
            Some(r) => Toeplitz::new(col, vector_arg(py, r, "r")?)?,
            None => Toeplitz::hermitian(col)?,
        };
        Ok(Self::wrap(t))
    }

    /// T_n(f): t_k = (1/2π)∫ f(θ) e^{-ikθ} dθ, with f called once on a float64 array of θ in
    /// [-π, π] (returning an array of the same shape); Romberg-extrapolated FFT trapezoid
    /// sums (see docs/toeplitz.md for the rule and its error). The θ grid is symmetric bit
    /// for bit (θ and -θ both sampled). Real values give exactly Hermitian coefficients
    /// (t_{-k} = conj(t_k), by real FFTs); real values with f(θ) == f(-θ) at every sample
    /// (an even symbol, compared exactly) give real coefficients, imaginary parts exactly 0
    /// (cosine sums), so T is real (``is_real``) and real data take the real-FFT path.
    /// Nothing is rounded: a symbol even only up to rounding gives tiny imaginary parts;
    /// ``lambda th: g(np.abs(th))`` is always even.
    ///
    /// ``breakpoints``: points of (-π, π] where f (or a derivative) is not smooth, other than
    /// 0 and ±π. The grid rule needs kinks on its grid (0, ±π) and misses others (|θ − 1|:
    /// 1.1e-9 relative); with breakpoints the coefficients come from composite
    /// Gauss–Legendre quadrature on each piece (f called once on its nodes, n ≤ 4096),
    /// accurate to rounding for f smooth between them, and a ValueError when its error
    /// estimate exceeds 1e-10·max|t_k| (a breakpoint missing).
    #[staticmethod]
    #[pyo3(signature = (f, n, *, breakpoints = None), text_signature = "(f, n, *, breakpoints=None)")]
    fn from_symbol(
        py: Python<'_>,
        f: &Bound<'_, PyAny>,
        n: &Bound<'_, PyAny>,
        breakpoints: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        let n = size_arg(n, "n")?;
        let s = match breakpoints.filter(|b| !b.is_empty()) {
            None => {
                let values = symbol_values(py, f, &symbol_grid(n)?)?;
                symbol_coefficients(&values, n)?
            }
            Some(b) => {
                let rule = piecewise_rule(n, &b)?;
                let values = symbol_values(py, f, &rule.nodes)?;
                piecewise_coefficients(&rule, &values)?
            }
        };
        Ok(Self::wrap(Toeplitz::new(s.column, s.row)?))
    }

    /// x with T x = b for b of shape (N,) or (N, K) (each column). ``preconditioner``:
    /// "strang" (default), "optimal", None or a LambdaCirculant of size N; ``method``: "auto"
    /// (triangular → "triangular", Hermitian → "cg", otherwise "gmres"), "cg", "gmres",
    /// "triangular" (substitution; the λ = 0 solve for large N), "levinson" (refined, then
    /// PCG if needed). Every method succeeds only when its computed true residual
    /// ‖b − Tx‖/‖b‖ ≤ rtol (the direct ones included; GMRES also stops when it stagnates,
    /// default maxiter min(10N + 100, 10000)); not reaching it raises numpy.linalg.LinAlgError unless ``full_output=True``, which returns
    /// (x, info) with info a dict (method, iterations, residual, converged) — a list of
    /// dicts for 2-D b — and never raises for non-convergence (scipy's info > 0). A real T
    /// with real b (float64, float32, integer or bool) gives float64 x, solved in real
    /// arithmetic (real-FFT products) unless x0 or the preconditioner is complex or the
    /// triangular T is too large for substitution (then the complex solve's real part);
    /// otherwise complex128. A solution that overflows is a ValueError ("overflows").
    #[pyo3(
        signature = (b, *, preconditioner = PrecArg::Default, method = "auto", rtol = 1e-10, maxiter = None, restart = 50, x0 = None, full_output = false),
        text_signature = "($self, /, b, *, preconditioner='strang', method='auto', rtol=1e-10, maxiter=None, restart=50, x0=None, full_output=False)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        b: &Bound<'py, PyAny>,
        preconditioner: PrecArg<'py>,
        method: &str,
        rtol: f64,
        maxiter: Option<usize>,
        restart: usize,
        x0: Option<&Bound<'py, PyAny>>,
        full_output: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        super::toeplitz_solve::solve(
            &self.inner,
            py,
            b,
            preconditioner,
            method,
            rtol,
            maxiter,
            restart,
            x0,
            full_output,
        )
    }

    /// numpy defers `x @ T` to ``__rmatmul__`` when this is None.
    #[classattr]
    fn __array_ufunc__(py: Python<'_>) -> Py<PyAny> {
        py.None()
    }

    /// The size N.
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }

    /// (N, N).
    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.inner.n(), self.inner.n())
    }

    /// numpy.dtype('complex128').
    #[getter]
    fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("numpy")?.getattr("dtype")?.call1(("complex128",))
    }

    /// The first column (t_0, t_1, …, t_{N-1}) (a copy).
    #[getter]
    fn first_column<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        array_of(py, self.inner.first_column())
    }

    /// The first row (t_0, t_{-1}, …, t_{-(N-1)}), its first entry the column's.
    #[getter]
    fn first_row<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        array_of(py, self.inner.first_row())
    }

    /// The dense N×N matrix (MemoryError naming its size when it does not fit).
    fn to_dense<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let t = &*self.inner;
        let n = t.n();
        crate::alloc::checked_len::<C>("the dense matrix", "", n, n)?;
        let arr = new_array(py, &[n, n])?;
        // SAFETY: the array was just created and not yet handed to Python.
        let d = unsafe { arr.as_slice_mut()? };
        let (col, row) = (t.first_column(), t.first_row());
        // Row j: t_j, …, t_1 (the column reversed), then t_0, t_{-1}, … (the row).
        for (j, dj) in d.chunks_exact_mut(n).enumerate() {
            let (below, above) = dj.split_at_mut(j);
            for (v, &c) in below.iter_mut().zip(col[1..=j].iter().rev()) {
                *v = c;
            }
            above.copy_from_slice(&row[..n - j]);
        }
        Ok(arr)
    }

    /// ``np.asarray(T)``: the dense matrix (as `to_dense`), cast to `dtype` when given.
    #[pyo3(signature = (dtype = None, copy = None))]
    fn __array__<'py>(
        &self,
        py: Python<'py>,
        dtype: Option<&Bound<'py, PyAny>>,
        copy: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if let Some(c) = copy.filter(|c| !c.is_none()) {
            if !c.is_truthy()? {
                return Err(PyValueError::new_err(
                    "a Toeplitz cannot be converted to an array with copy=False: its dense \
                     matrix is made anew (use np.asarray(T) or T.to_dense())",
                ));
            }
        }
        let dense = self.to_dense(py)?.into_any();
        match dtype.filter(|d| !d.is_none()) {
            Some(d) => dense.call_method1("astype", (d,)),
            None => Ok(dense),
        }
    }

    /// Tx for one vector x of shape (N,) or (N, 1) (scipy's LinearOperator convention).
    fn matvec<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        self.vector_product(py, x, Op::Plain, "matvec")
    }

    /// Tᴴx for one vector x of shape (N,) or (N, 1).
    fn rmatvec<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        self.vector_product(py, x, Op::Adjoint, "rmatvec")
    }

    /// Tᵀx for one vector x of shape (N,) or (N, 1).
    fn tmatvec<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        self.vector_product(py, x, Op::Transpose, "tmatvec")
    }

    /// T (trans="N"), Tᵀ ("T") or Tᴴ ("H") applied to every vector along `axis` of x
    /// (default the last axis), the result of x's shape.
    #[pyo3(
        signature = (x, *, axis = -1, trans = "N"),
        text_signature = "($self, /, x, *, axis=-1, trans='N')"
    )]
    fn apply<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        axis: isize,
        trans: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let which = trans_arg(trans)?;
        let t = &*self.inner;
        if let Some(r) = real_input_for(py, t.is_real(), x, None)? {
            let axis = axis_index(axis, r.shape().len(), "x")?;
            return real_rows(py, t, &r, axis, which);
        }
        let xa = complex_array(py, x, "x")?;
        let axis = axis_index(axis, xa.shape().len(), "x")?;
        Ok(map_axis_out(py, &xa, t.n(), axis, None, |x, y| t.apply_into(x, y, which))?.into_any())
    }

    /// Whether T is real (real first column and first row): its products with real x
    /// (float64, float32, integer or bool arrays) are float64, by real FFTs.
    #[getter]
    fn is_real(&self) -> bool {
        self.inner.is_real()
    }

    /// numpy's matmul: Tx for x of shape (N,), TX for each matrix X of x of shape (..., N, K).
    fn __matmul__<'py>(
        &self,
        py: Python<'py>,
        other: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let t = &*self.inner;
        let n = t.n();
        let real = real_input_for(py, t.is_real(), other, None)?;
        let xa = match real {
            Some(r) => {
                let shape = r.shape();
                let axis = match shape.len() {
                    0 => return Err(matmul_scalar()),
                    1 => 0,
                    d => d - 2,
                };
                if shape[axis] == n {
                    return real_rows(py, t, &r, axis, Op::Plain);
                }
                // The complex path below reports the shape error.
                complex_array(py, other, "x")?
            }
            None => complex_array(py, other, "x")?,
        };
        let shape = xa.shape();
        match shape.len() {
            0 => Err(matmul_scalar()),
            1 if shape[0] == n => {
                Ok(
                    map_last_axis_out(py, &xa, n, None, |x, y| t.apply_into(x, y, Op::Plain))?
                        .into_any(),
                )
            }
            1 => Err(PyValueError::new_err(format!(
                "matmul: x has length {}, but the Toeplitz matrix has N = {n}",
                shape[0]
            ))),
            d if shape[d - 2] == n => Ok(map_axis_out(py, &xa, n, d - 2, None, |x, y| {
                t.apply_into(x, y, Op::Plain)
            })?
            .into_any()),
            d => Err(PyValueError::new_err(format!(
                "matmul: x has {} rows along axis -2 (shape {}), but the Toeplitz matrix has \
                 N = {n}; for a batch of vectors as rows use T.apply(x) or x @ T.T",
                shape[d - 2],
                tuple_str(shape)
            ))),
        }
    }

    /// numpy's matmul x @ T: xᵀT = Tᵀx for x of shape (N,), XT for each matrix X of x of
    /// shape (..., K, N).
    fn __rmatmul__<'py>(
        &self,
        py: Python<'py>,
        other: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let t = &*self.inner;
        let n = t.n();
        if let Some(r) = real_input_for(py, t.is_real(), other, None)? {
            let d = r.shape().len();
            if d > 0 && r.shape()[d - 1] == n {
                return real_rows(py, t, &r, d - 1, Op::Transpose);
            }
        }
        let xa = complex_array(py, other, "x")?;
        let shape = xa.shape();
        match shape.last() {
            None => Err(matmul_scalar()),
            Some(&k) if k != n => Err(PyValueError::new_err(format!(
                "matmul: x has {k} columns along its last axis (shape {}), but the Toeplitz \
                 matrix has N = {n}",
                tuple_str(shape)
            ))),
            Some(_) => {
                Ok(
                    map_last_axis_out(py, &xa, n, None, |x, y| t.apply_into(x, y, Op::Transpose))?
                        .into_any(),
                )
            }
        }
    }

    /// Tᵀ as a Toeplitz (column and row swapped).
    #[getter(T)]
    fn transpose(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.transpose()?))
    }

    /// Tᴴ as a Toeplitz.
    #[getter(H)]
    fn adjoint(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.adjoint()?))
    }

    /// A scipy.sparse.linalg.LinearOperator for T (needs scipy): a
    /// ``lambdacirc._linop.LinearOperatorAdapter`` holding this Toeplitz (the class works
    /// through ``apply(x, axis=, trans=)``, which both types have), which pickles.
    fn aslinearoperator<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let m = py.import("lambdacirc._linop").map_err(|e| {
            pyo3::exceptions::PyImportError::new_err(format!(
                "aslinearoperator needs scipy (pip install scipy): {e}"
            ))
        })?;
        m.getattr("LinearOperatorAdapter")?.call1((slf,))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let t = &slf.get().inner;
        let c = array_of(py, t.first_column())?;
        let r = array_of(py, t.first_row())?;
        PyTuple::new(
            py,
            [
                slf.get_type().into_any(),
                PyTuple::new(py, [c.into_any(), r.into_any()])?.into_any(),
            ],
        )
    }

    /// "Toeplitz(n=…, first_column=[…], first_row=[…])", at most 6 entries of each shown.
    fn __repr__(&self) -> String {
        format!(
            "Toeplitz(n={}, first_column={}, first_row={})",
            self.inner.n(),
            short_list(self.inner.first_column()),
            short_list(self.inner.first_row())
        )
    }
}

impl PyToeplitz {
    fn vector_product<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        which: Op,
        name: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let t = &*self.inner;
        let n = t.n();
        let check = |shape: &[usize]| match shape {
            [k] | [k, 1] if *k == n => Ok(()),
            shape => Err(PyValueError::new_err(format!(
                "{name} takes one vector x of shape (N,) or (N, 1) with N = {n}, got shape \
                 {}; for several vectors use T.apply(x, axis=...) or T @ x (the columns)",
                tuple_str(shape)
            ))),
        };
        if let Some(r) = real_input_for(py, t.is_real(), x, None)? {
            check(r.shape())?;
            return real_rows(py, t, &r, 0, which);
        }
        let xa = complex_array(py, x, "x")?;
        check(xa.shape())?;
        Ok(map_axis_out(py, &xa, n, 0, None, |x, y| t.apply_into(x, y, which))?.into_any())
    }
}

/// T or Tᵀ (= Tᴴ) along `axis` of a float64 x by the real path (`Toeplitz::apply_into` on f64 vectors),
/// the result float64 of x's shape.
fn real_rows<'py>(
    py: Python<'py>,
    t: &Toeplitz,
    x: &Bound<'py, PyArrayDyn<f64>>,
    axis: usize,
    which: Op,
) -> PyResult<Bound<'py, PyAny>> {
    real_axis_map(py, t.n(), x, axis, None, |x, y| t.apply_into(x, y, which))
}

/// A size argument: a non-negative integer (not a bool).
pub(super) fn size_arg(n: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    if n.is_instance_of::<pyo3::types::PyBool>() || !n.hasattr("__index__")? {
        return Err(PyTypeError::new_err(format!(
            "{what} must be an integer, got {}",
            n.get_type().name()?
        )));
    }
    let v: i64 = n.call_method0("__index__")?.extract().map_err(|_| {
        PyValueError::new_err(format!("{what} = {} does not fit in 64 bits", short_str(n)))
    })?;
    if v < 1 {
        return Err(PyValueError::new_err(format!(
            "{what} must be ≥ 1, got {v}"
        )));
    }
    usize::try_from(v).map_err(|_| PyValueError::new_err(format!("{what} = {v} is too large")))
}

/// f called once on the grid (a float64 array), its result read as one complex value per
/// point.
pub(super) fn symbol_values(
    py: Python<'_>,
    f: &Bound<'_, PyAny>,
    grid: &[f64],
) -> PyResult<Vec<C>> {
    if !f.is_callable() {
        return Err(PyTypeError::new_err(format!(
            "the symbol f must be callable, got {}",
            f.get_type().name()?
        )));
    }
    let theta = super::convert::f64_array_of(py, grid)?;
    let out = f.call1((theta,))?;
    let a = complex_array(py, &out, "f(theta)")?;
    if a.shape() != [grid.len()] {
        return Err(PyValueError::new_err(format!(
            "the symbol f must return one value per point of theta (shape ({},)), got shape {}",
            grid.len(),
            tuple_str(a.shape())
        )));
    }
    a.to_vec()
}
