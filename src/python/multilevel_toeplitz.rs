//! The `MultilevelToeplitz` Python class on the shared operator methods (`pyoperator`):
//! construction from the coefficient array or a symbol, its levels and coefficients,
//! `.T`/`.H`, the preconditioned Krylov solve (returning `lambdacirc.SolveResult` as
//! `Toeplitz.solve` does), pickling and `repr`. Each converts its arguments and makes one
//! call into `crate::multilevel`.

use super::args::short_str;
use super::choices::{MultilevelMethodArg, PrecName};
use super::convert::{complex_array, f64_array_of, new_array, tuple_str, vector_arg};
use super::errors::Raised;
use super::multilevel::PyMultilevelCirculant;
use super::pyoperator::{operator_pymethods, PyOperator};
use super::toeplitz_solve::{check_atol_and_m, finish, ColumnOutcome, PrecArg, ResultFlags};
use crate::multilevel::{
    MultilevelMethod, MultilevelPreconditioner, MultilevelSolveOptions, MultilevelSymbolRule,
    MultilevelToeplitz,
};
use crate::operator::Op;
use num_complex::Complex64;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::Arc;

type C = Complex64;

/// The d-level Toeplitz matrix T of shape (n_1, …, n_d): ``T[j, k] = t[k − j]``.
///
/// Multi-indices j, k are flattened in C order (the first level varies slowest), N = Π n_l.
/// ``t`` is the array of shape (2n_1 − 1, …, 2n_d − 1) of the offsets k_l − j_l ∈ (−n_l, n_l):
/// offset d sits at index ``d + (n − 1)`` per level, so ``t[n_1 − 1, …, n_d − 1]`` (the
/// centre) is the diagonal and index 0 along level l the offset −(n_l − 1). For d = 1,
/// ``MultilevelToeplitz(t, (n,))`` is ``Toeplitz(c=t[n-1::-1], r=t[n-1:])``. Products cost
/// O(N log N) (a zero-padded multilevel circulant, d-dimensional FFTs).
///
/// Parameters
/// ----------
/// t : array_like of complex, shape (2n_1 − 1, …, 2n_d − 1)
///     The coefficients (finite).
/// shape : sequence of d ≥ 1 positive int
///     (n_1, …, n_d).
///
/// Notes
/// -----
/// Vectors are flat (N,) in C order; ``T @ x`` for x of shape (N,) or (..., N, K) follows
/// numpy's matmul, ``T.apply(X)`` maps the rows of X of shape (..., N) or (..., n_1, …, n_d).
/// ``from_symbol(f, shape)`` is T_n(f), ``solve`` PCG/GMRES with a multilevel circulant
/// preconditioner (``lambdacirc.preconditioners`` makes the λ-circulant ones).
///
/// Examples
/// --------
/// >>> import numpy as np, lambdacirc as lc
/// >>> t = np.zeros((5, 5)); t[2, 2] = 4.0; t[1, 2] = t[3, 2] = t[2, 1] = t[2, 3] = -1.0
/// >>> T = lc.MultilevelToeplitz(t, (3, 3))      # the 5-point Laplacian on a 3×3 grid
/// >>> x = T.solve(np.ones(9))
/// >>> bool(np.allclose(T @ x, 1.0))
/// True
#[pyclass(name = "MultilevelToeplitz", module = "lambdacirc._core", frozen)]
pub struct PyMultilevelToeplitz {
    pub(crate) inner: Arc<MultilevelToeplitz>,
}

impl PyMultilevelToeplitz {
    fn wrap(t: MultilevelToeplitz) -> Self {
        Self { inner: Arc::new(t) }
    }

    /// The coefficients as an array of shape (2n_l − 1).
    fn coefficient_array<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let cs: Vec<usize> = self.inner.shape().iter().map(|&n| 2 * n - 1).collect();
        let arr = new_array(py, &cs)?;
        // SAFETY: the array was just created and not yet handed to Python.
        unsafe { arr.as_slice_mut()? }.copy_from_slice(self.inner.coefficients());
        Ok(arr)
    }
}

/// A shape argument: a sequence of d ≥ 1 positive integers.
pub(super) fn shape_arg(shape: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    if shape.is_instance_of::<pyo3::types::PyString>() || !shape.hasattr("__len__")? {
        return Err(PyTypeError::new_err(format!(
            "shape must be a sequence of positive integers (one per level), got {}",
            short_str(shape)
        )));
    }
    let mut v = Vec::new();
    for (l, s) in shape.try_iter()?.enumerate() {
        v.push(super::toeplitz::size_arg(&s?, &format!("shape[{l}]"))?);
    }
    if v.is_empty() {
        return Err(PyValueError::new_err(
            "shape must have at least one level, got ()",
        ));
    }
    Ok(v)
}

impl PyOperator for PyMultilevelToeplitz {
    const CLASS: &'static str = "MultilevelToeplitz";
    const NOUN: &'static str = "the multilevel Toeplitz matrix";
    const SYMBOL: &'static str = "T";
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
        let shape = self.inner.shape();
        let n = self.inner.n();
        let mut st = vec![1usize; shape.len()];
        for l in (0..shape.len().saturating_sub(1)).rev() {
            st[l] = st[l + 1] * shape[l + 1];
        }
        let mut off = vec![0isize; shape.len()];
        for (j, row) in d.chunks_exact_mut(n).enumerate() {
            for (k, v) in row.iter_mut().enumerate() {
                for l in 0..shape.len() {
                    let (jl, kl) = ((j / st[l]) % shape[l], (k / st[l]) % shape[l]);
                    off[l] = kl as isize - jl as isize;
                }
                *v = self.inner.coefficient(&off);
            }
        }
    }
}

/// f called once on the open grids of `grids` (level l's angles along axis l, length 1
/// elsewhere: numpy broadcasting gives the tensor grid), its result broadcast to the grid's
/// shape and read in C order.
pub(super) fn symbol_values_nd(
    py: Python<'_>,
    f: &Bound<'_, PyAny>,
    grids: &[Vec<f64>],
) -> PyResult<Vec<C>> {
    if !f.is_callable() {
        return Err(PyTypeError::new_err(format!(
            "the symbol f must be callable, got {}",
            f.get_type().name()?
        )));
    }
    let d = grids.len();
    let full: Vec<usize> = grids.iter().map(Vec::len).collect();
    let mut args = Vec::with_capacity(d);
    for (l, g) in grids.iter().enumerate() {
        let mut s = vec![1usize; d];
        s[l] = g.len();
        args.push(f64_array_of(py, g)?.call_method1("reshape", (s,))?);
    }
    let out = f.call1(PyTuple::new(py, args)?)?;
    let np = py.import("numpy")?;
    let out = np
        .call_method1("broadcast_to", (out, full.clone()))
        .map_err(|e| {
            PyValueError::new_err(format!(
                "the symbol f must return values broadcastable to the grid's shape {} (it is \
                 called with one array of angles per level, level l's along axis l): {e}",
                tuple_str(&full)
            ))
        })?;
    complex_array(py, &out, "f(theta)")?.to_vec()
}

/// The preconditioner argument of `MultilevelToeplitz.solve`.
fn preconditioner_of(p: PrecArg<'_>) -> PyResult<MultilevelPreconditioner> {
    let obj = match p {
        PrecArg::Default => return Ok(MultilevelPreconditioner::Strang),
        PrecArg::Given(o) => o,
    };
    if obj.is_none() {
        return Ok(MultilevelPreconditioner::None);
    }
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Ok(match obj.extract::<PrecName>()? {
            PrecName::Strang => MultilevelPreconditioner::Strang,
            PrecName::Optimal => MultilevelPreconditioner::Optimal,
        });
    }
    match obj.cast::<PyMultilevelCirculant>() {
        Ok(c) => Ok(MultilevelPreconditioner::Given(Box::new(
            (*c.get().inner).clone(),
        ))),
        Err(_) => Err(PyTypeError::new_err(format!(
            "preconditioner must be 'strang', 'optimal', None or a MultilevelCirculant of T's \
             levels (for an operator approximating T⁻¹ use M=), got {}",
            short_str(&obj)
        ))),
    }
}

operator_pymethods!(PyMultilevelToeplitz, {
    #[new]
    #[pyo3(signature = (t, shape), text_signature = "(t, shape)")]
    fn py_new(py: Python<'_>, t: &Bound<'_, PyAny>, shape: &Bound<'_, PyAny>) -> PyResult<Self> {
        let shape = shape_arg(shape)?;
        let a = complex_array(py, t, "t")?;
        let want: Vec<u128> = shape.iter().map(|&n| 2 * n as u128 - 1).collect();
        let got: Vec<u128> = a.shape().iter().map(|&k| k as u128).collect();
        if got != want {
            return Err(PyValueError::new_err(format!(
                "t must have shape (2n_1 - 1, ..., 2n_d - 1) = {} for shape {}, got {}",
                tuple_str(&want),
                tuple_str(&shape),
                tuple_str(a.shape())
            )));
        }
        Ok(Self::wrap(MultilevelToeplitz::new(a.to_vec()?, shape)?))
    }

    /// T_n(f) of ``shape``: ``T[j, k] = f̂(j − k)`` (as ``Toeplitz.from_symbol`` for d = 1),
    /// f̂(k) = (2π)^{−d}∫ f(θ)e^{−ik·θ} dθ over [−π, π]^d. f is called as
    /// ``f(theta_1, …, theta_d)`` with level l's angles along axis l (arrays of shape
    /// (M_l + 1, 1, …), (1, M_l + 1, …), …: numpy broadcasting makes the tensor grid) and
    /// returns values broadcastable to it, once per Romberg level the rule reaches (each
    /// grid twice as fine per level as the one before; a smooth periodic symbol needs one
    /// call). The rule: the tensor trapezoid rule with Romberg extrapolation (kinks on the
    /// planes θ_l ∈ {0, ±π} allowed), stopping at the first level whose estimate is
    /// 1e-15·max|f̂|, f sampled on at most 2^24 points (256 MiB) per call; a quadrature
    /// whose error estimate exceeds 1e-10·max|f̂| is a ValueError, a shape whose grid exceeds
    /// the budget a MemoryError. Real values give Hermitian coefficients, real values even in
    /// θ (compared exactly) real ones.
    #[staticmethod]
    #[pyo3(signature = (f, shape), text_signature = "(f, shape)")]
    fn from_symbol(
        py: Python<'_>,
        f: &Bound<'_, PyAny>,
        shape: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let shape = shape_arg(shape)?;
        let rule = MultilevelSymbolRule::new(&shape)?;
        // f is called once per Romberg level; its own exception is re-raised as is.
        let mut raised = Raised::default();
        let t = rule.coefficients_of(|grids| raised.keep(symbol_values_nd(py, f, grids)));
        let (t, _) = raised.finish(t)?;
        Ok(Self::wrap(MultilevelToeplitz::new(t, shape)?))
    }

    /// (n_1, …, n_d).
    #[getter]
    fn levels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.inner.shape())
    }

    /// The coefficients t, shape (2n_1 − 1, …, 2n_d − 1) (a copy; offset d at d + n − 1).
    #[getter]
    fn coefficients<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        self.coefficient_array(py)
    }

    /// Whether T is Hermitian (t[−d] = conj(t[d]) exactly).
    #[getter]
    fn is_hermitian(&self) -> bool {
        self.inner.is_hermitian()
    }

    /// Tᵀ as a MultilevelToeplitz (t reversed on every level).
    #[getter(T)]
    fn transpose(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.transpose()?))
    }

    /// Tᴴ as a MultilevelToeplitz.
    #[getter(H)]
    fn adjoint(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.adjoint()?))
    }

    /// x with T x = b for b of shape (N,), ``levels`` or (N, K) (each column).
    ///
    /// ``method``: "auto" (Hermitian T → "cg", otherwise "gmres"), "cg", "gmres".
    /// ``preconditioner``, an approximation of T whose inverse is applied: "strang"
    /// (default: the level-wise Strang circulant), "optimal" (T. Chan's per level), None or
    /// a MultilevelCirculant of T's levels (``lambdacirc.preconditioners``); or ``M``,
    /// scipy's: an operator approximating T⁻¹ (anything scipy.sparse.linalg.aslinearoperator
    /// takes), applied as is. Giving both is a ValueError.
    ///
    /// Success only when the true residual, recomputed on the returned x, meets
    /// ‖b − Tx‖ ≤ max(rtol·‖b‖, atol). ``maxiter``: for CG the most iterations, for GMRES
    /// the most restart cycles of ``restart`` steps (scipy's). Not converged: ``check=True``
    /// raises numpy.linalg.LinAlgError naming the iterations and the residual reached;
    /// ``check=False`` returns the unconverged x. ``full_output=True`` returns a
    /// ``lambdacirc.SolveResult``. A real T with real b gives float64 x (the real part of
    /// the complex solve, whose residual is at most the complex one's), else complex128.
    #[pyo3(
        signature = (b, *, M = None, preconditioner = PrecArg::Default, method = MultilevelMethodArg::Auto, rtol = 1e-10, atol = 0.0, maxiter = None, restart = 50, x0 = None, check = true, full_output = false),
        text_signature = "($self, /, b, *, M=None, preconditioner='strang', method='auto', rtol=1e-10, atol=0.0, maxiter=None, restart=50, x0=None, check=True, full_output=False)"
    )]
    #[allow(clippy::too_many_arguments, non_snake_case)]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        b: &Bound<'py, PyAny>,
        M: Option<&Bound<'py, PyAny>>,
        preconditioner: PrecArg<'py>,
        method: MultilevelMethodArg,
        rtol: f64,
        atol: f64,
        maxiter: Option<usize>,
        restart: usize,
        x0: Option<&Bound<'py, PyAny>>,
        check: bool,
        full_output: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let t = &*self.inner;
        let n = t.n();
        let given = matches!(preconditioner, PrecArg::Given(_));
        let preconditioner = match check_atol_and_m(py, atol, M, given, n)? {
            Some(m) => MultilevelPreconditioner::Inverse(m),
            None => preconditioner_of(preconditioner)?,
        };
        let method: MultilevelMethod = method.into();
        let x0 = match x0.filter(|x| !x.is_none()) {
            Some(x) => Some(vector_arg(py, x, "x0")?),
            None => None,
        };
        let restart = restart.max(1);
        let gmres = method == MultilevelMethod::Gmres
            || (method == MultilevelMethod::Auto && !t.is_hermitian());
        // scipy's maxiter: GMRES counts restart cycles, the core Krylov steps.
        let maxiter = maxiter.map(|m| if gmres { m.saturating_mul(restart) } else { m });
        let mut opts = MultilevelSolveOptions {
            method,
            preconditioner,
            rtol,
            maxiter,
            restart,
            x0,
        };
        let np = py.import("numpy")?;
        let ba = complex_array(py, b, "b")?;
        let shape = ba.shape().to_vec();
        let single = shape == [n] || (shape.len() > 1 && shape == t.shape());
        let cols = if single {
            1
        } else if shape.len() == 2 && shape[0] == n {
            shape[1]
        } else {
            return Err(PyValueError::new_err(format!(
                "solve: b must have shape ({n},), the levels' shape {} or ({n}, K), got {}",
                tuple_str(t.shape()),
                tuple_str(&shape)
            )));
        };
        let real = t.is_real()
            && np
                .call_method1("iscomplexobj", (b,))?
                .extract::<bool>()
                .map(|c| !c)?;
        let bv = ba.to_vec()?;
        let mut x = vec![C::new(0.0, 0.0); bv.len()];
        let mut infos = Vec::with_capacity(cols);
        let base_rtol = rtol;
        for j in 0..cols {
            let col: Vec<C> = (0..n).map(|i| bv[i * cols + j]).collect();
            let norm = col.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            // ‖b − Tx‖ ≤ max(rtol‖b‖, atol) as the core's relative target.
            opts.rtol = if atol > 0.0 && norm > 0.0 {
                base_rtol.max(atol / norm).min(f64::MAX)
            } else {
                base_rtol
            };
            let run = || t.solve_info(&col, &opts);
            let (xj, info) = if n >= 4096 { py.detach(run)? } else { run()? };
            for i in 0..n {
                x[i * cols + j] = xj[i];
            }
            infos.push(info);
        }
        let arr = new_array(py, &shape)?;
        // SAFETY: the array was just created and not yet handed to Python.
        unsafe { arr.as_slice_mut()? }.copy_from_slice(&x);
        let arr = if real {
            np.call_method1("ascontiguousarray", (arr.getattr("real")?,))?
        } else {
            arr.into_any()
        };
        let name = |m: MultilevelMethod| match m {
            MultilevelMethod::Cg => "cg",
            MultilevelMethod::Gmres => "gmres",
            MultilevelMethod::Auto => "auto",
        };
        let outcomes: Vec<ColumnOutcome> = infos
            .iter()
            .map(|i| ColumnOutcome {
                method: name(i.method),
                iterations: i.iterations,
                residual: i.residual,
                converged: i.converged,
            })
            .collect();
        let flags = ResultFlags {
            single,
            check,
            full_output,
            rtol: base_rtol,
            atol,
            default_method: name(method),
        };
        finish(py, arr, &outcomes, &flags, "the multilevel Toeplitz")
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let t = me.coefficient_array(py)?;
        let shape = PyTuple::new(py, me.inner.shape())?;
        PyTuple::new(
            py,
            [
                slf.get_type().into_any(),
                PyTuple::new(py, [t.into_any(), shape.into_any()])?.into_any(),
            ],
        )
    }

    /// "MultilevelToeplitz(levels=(…), hermitian=…)".
    fn __repr__(&self) -> String {
        format!(
            "MultilevelToeplitz(levels={}, hermitian={})",
            tuple_str(self.inner.shape()),
            if self.inner.is_hermitian() {
                "True"
            } else {
                "False"
            }
        )
    }
});
