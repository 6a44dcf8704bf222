//! The `Toeplitz` Python class (scipy.linalg.toeplitz's convention) and its products in
//! numpy's layouts: `matvec`/`rmatvec`/`tmatvec` (one vector, scipy's LinearOperator
//! convention), `apply` (every vector along an axis), `T @ x` (the columns) and `x @ T` (the
//! rows), with the same shape rules as `LambdaCirculant` (see `products`). Each converts its
//! arguments and makes one call into `crate::toeplitz`.

use super::args::short_str;
use super::choices::MethodArg;
use super::convert::{array_of, complex_array, tuple_str, vector_arg};
use super::errors::Raised;
use super::pyoperator::{operator_pymethods, PyOperator};
use super::toeplitz_solve::PrecArg;
use crate::operator::Op;
use crate::toeplitz::{piecewise_coefficients, piecewise_rule, symbol_coefficients_of, Toeplitz};
use num_complex::Complex64;
use numpy::PyArrayDyn;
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
/// Notes
/// -----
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

impl PyOperator for PyToeplitz {
    const CLASS: &'static str = "Toeplitz";
    const NOUN: &'static str = "the Toeplitz matrix";
    const SYMBOL: &'static str = "T";
    fn size(&self) -> usize {
        self.inner.n()
    }
    fn is_real(&self) -> bool {
        self.inner.is_real()
    }
    fn apply_complex(&self, x: &[C], y: &mut [C], op: Op) -> crate::Result<()> {
        self.inner.apply_into(x, y, op)
    }
    fn apply_real(&self, x: &[f64], y: &mut [f64], op: Op) -> crate::Result<()> {
        self.inner.apply_into(x, y, op)
    }
    fn dense(&self, d: &mut [C]) {
        let t = &*self.inner;
        let n = t.n();
        let (col, row) = (t.first_column(), t.first_row());
        // Row j: t_j, …, t_1 (the column reversed), then t_0, t_{-1}, … (the row).
        for (j, dj) in d.chunks_exact_mut(n).enumerate() {
            let (below, above) = dj.split_at_mut(j);
            for (v, &c) in below.iter_mut().zip(col[1..=j].iter().rev()) {
                *v = c;
            }
            above.copy_from_slice(&row[..n - j]);
        }
    }
}

operator_pymethods!(PyToeplitz, {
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

    /// T_n(f): t_k = (1/2π)∫ f(θ) e^{-ikθ} dθ, with f called a few times on float64 arrays
    /// of θ in [-π, π] (returning an array of the same shape each): adaptive
    /// Romberg-extrapolated FFT trapezoid sums, each level evaluating only its new points
    /// and stopping once the last Romberg row agrees to 1e-15·max|t_k|, or, for kinks at 0
    /// and ±π, once the endpoint-corrected rule agrees on the first two levels (see
    /// docs/toeplitz.md for the rules and their error). The θ grid is symmetric bit for bit
    /// (θ and -θ both sampled). Real values give exactly Hermitian coefficients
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
                // f is called a few times (level by level); its own exception is re-raised
                // as is.
                let mut raised = Raised::default();
                let s = symbol_coefficients_of(|th| raised.keep(symbol_values(py, f, th)), n);
                raised.finish(s)?
            }
            Some(b) => {
                let rule = piecewise_rule(n, &b)?;
                let values = symbol_values(py, f, &rule.nodes)?;
                piecewise_coefficients(&rule, &values)?
            }
        };
        Ok(Self::wrap(Toeplitz::new(s.column, s.row)?))
    }

    /// x with T x = b for b of shape (N,) or (N, K) (each column).
    ///
    /// ``method``: "auto" (triangular → "triangular", Hermitian → "cg", otherwise "gmres"),
    /// "cg", "gmres", "triangular" (substitution; the λ = 0 solve for large N), "levinson"
    /// (refined, then PCG if needed). Preconditioning (CG and GMRES): ``preconditioner``,
    /// an approximation of T — "strang" (default), "optimal", None or a LambdaCirculant of
    /// size N — whose inverse is applied; or ``M``, scipy's: an operator approximating T⁻¹
    /// (a matrix, a LinearOperator or anything scipy.sparse.linalg.aslinearoperator takes),
    /// applied as is. Giving both is a ValueError.
    ///
    /// Every method succeeds only when its computed true residual meets
    /// ‖b − Tx‖ ≤ max(rtol·‖b‖, atol) (the direct ones included). ``maxiter`` and
    /// ``restart`` are scipy's: for CG the most iterations, for GMRES the most restart
    /// cycles of ``restart`` Arnoldi steps each (default None: at most min(10N + 100, 10000)
    /// steps in all, for CG 10N + 100; GMRES also stops when it stagnates). Not converged:
    /// ``check=True`` raises numpy.linalg.LinAlgError naming the iterations and the residual
    /// reached; ``check=False`` returns the unconverged x. ``full_output=True`` returns a
    /// ``lambdacirc.SolveResult`` (x, converged, iterations, residual, residuals, method;
    /// for 2-D b, iterations and residual per column) instead of x.
    ///
    /// A real T with real b (float64, float32, integer or bool) gives float64 x, solved in
    /// real arithmetic (real-FFT products) unless x0 or the preconditioner is complex or the
    /// triangular T is too large for substitution (then the complex solve's real part);
    /// otherwise complex128. A solution that overflows is a ValueError ("overflows").
    #[pyo3(
        signature = (b, *, M = None, preconditioner = PrecArg::Default, method = MethodArg::Auto, rtol = 1e-10, atol = 0.0, maxiter = None, restart = 50, x0 = None, check = true, full_output = false),
        text_signature = "($self, /, b, *, M=None, preconditioner='strang', method='auto', rtol=1e-10, atol=0.0, maxiter=None, restart=50, x0=None, check=True, full_output=False)"
    )]
    #[allow(clippy::too_many_arguments, non_snake_case)]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        b: &Bound<'py, PyAny>,
        M: Option<&Bound<'py, PyAny>>,
        preconditioner: PrecArg<'py>,
        method: MethodArg,
        rtol: f64,
        atol: f64,
        maxiter: Option<usize>,
        restart: usize,
        x0: Option<&Bound<'py, PyAny>>,
        check: bool,
        full_output: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let args = super::toeplitz_solve::SolveArgs {
            m: M.filter(|m| !m.is_none()).cloned(),
            preconditioner,
            method,
            rtol,
            atol,
            maxiter,
            restart,
            x0: x0.filter(|x| !x.is_none()).cloned(),
            check,
            full_output,
        };
        super::toeplitz_solve::solve(&self.inner, py, b, args)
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
});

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

/// f called on the grid (a float64 array), its result read as one complex value per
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
