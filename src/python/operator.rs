//! The `LambdaCirculant` Python class: construction, properties, the products (`@`, `matvec`,
//! `apply`, …), `solve`, the algebra's operators (`+`, `-`, `*`, `/`, `**`, `.T`, `.H`,
//! `inv`), pickling and `repr`. Each method converts its arguments (`args`, `convert`) and
//! makes one call into the core; the shape rules of the products and solves on arrays are in
//! `products`.

use super::args::{power_exponent, scalar_operand, LamArg};
use super::choices::SingularArg;
use super::convert::{array_of, vector_arg};
use super::pyoperator::{operator_pymethods, PyOperator};
use crate::operator::{LambdaCirculant, Op};
use num_complex::Complex64;
use numpy::PyArrayDyn;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::Arc;

type C = Complex64;

/// The N×N λ-circulant matrix Φ with first row ``m`` and factor ``lam``.
///
/// Each row is the previous one shifted right by one place, the entry that wraps around
/// multiplied by λ: ``Φ[j, k] = m[(k - j) % N] * (lam if k < j else 1)``. λ = 1 is a
/// circulant, λ = −1 a skew-circulant; λ = 0 an upper triangular Toeplitz matrix.
/// Products, solves and eigenvalues cost O(N log N) (FFTs), never O(N²) memory.
///
/// Parameters
/// ----------
/// m : array_like of complex, shape (N,)
///     The first row (m_0, …, m_{N−1}); any finite complex values, N ≥ 1.
/// lam : complex, default 1.0
///     The factor λ of the wrapped entries (finite; 0 allowed).
///
/// Notes
/// -----
/// Conventions: the eigenvalues are μ_l = Σ_k m_k (γ ω^{−l})^k with γ = λ^(1/N) (the
/// principal root) and ω = e^{2πi/N} (``eigenvalues()``, l = 0…N−1, the paper's order);
/// ``from_first_column`` builds the column convention Φᵀ (the α-circulant of
/// parallel-in-time methods). Results (products, solves, ``to_dense``) are float64 for a
/// real operator (``is_real``) with real data, else complex128.
///
/// Operators: ``op @ x`` is Φx (x of shape (N,), or (..., N, K): each column), ``x @ op``
/// is xᵀΦ; ``op @ other`` (both λ-circulants with the same λ and N) is the product
/// operator; ``+``, ``-`` with another operator of the same λ; ``*`` and ``/`` by a scalar;
/// ``-op``; ``op ** k`` for an integer k (k < 0: powers of the inverse); ``.T``, ``.H``
/// (λ ≠ 0); ``np.asarray(op)`` is the dense matrix. Instances are immutable and pickle.
///
/// Main methods: ``matvec``/``rmatvec``/``tmatvec`` (Φx, Φᴴx, Φᵀx), ``apply`` (along an
/// axis), ``solve`` (Φx = b), ``inv``, ``eigenvalues``, ``to_dense``,
/// ``aslinearoperator`` (scipy); properties ``n``, ``shape``, ``dtype``, ``lam``,
/// ``first_row``, ``first_column``, ``gamma``, ``method``, ``is_real``.
///
/// Examples
/// --------
/// >>> import lambdacirc as lc
/// >>> op = lc.LambdaCirculant([0.5, 0.5, 0, 0], lam=1j)
/// >>> x = op.solve(op @ [1, 2, 3, 4])   # x ≈ [1, 2, 3, 4]
/// >>> op.eigenvalues().shape
/// (4,)
#[pyclass(name = "LambdaCirculant", module = "lambdacirc._core", frozen)]
pub struct PyLambdaCirculant {
    pub(crate) inner: Arc<LambdaCirculant>,
}

impl PyLambdaCirculant {
    pub(crate) fn wrap(op: LambdaCirculant) -> Self {
        Self {
            inner: Arc::new(op),
        }
    }

    fn other_op(other: &Bound<'_, PyAny>) -> Option<Arc<LambdaCirculant>> {
        other
            .cast::<PyLambdaCirculant>()
            .ok()
            .map(|o| o.get().inner.clone())
    }
}

pub(crate) fn op_of(op: &Bound<'_, PyAny>) -> PyResult<std::sync::Arc<crate::LambdaCirculant>> {
    op.cast::<PyLambdaCirculant>()
        .map(|o| o.get().inner.clone())
        .map_err(|_| PyTypeError::new_err("op must be a lambdacirc.LambdaCirculant"))
}

/// x with 6 significant digits, as Python's `format(x, ".6g")` (fixed notation for decimal
/// exponents −4…5, else "1.5e+300"; trailing zeros dropped).
fn fmt_g(x: f64) -> String {
    if x == 0.0 {
        return if x.is_sign_negative() { "-0" } else { "0" }.into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let e = format!("{x:.5e}");
    let (mant, exp) = e.split_once('e').unwrap_or((&e, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let trim = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    if (-4..6).contains(&exp) {
        trim(&format!("{x:.*}", (5 - exp) as usize))
    } else {
        format!(
            "{}e{}{:02}",
            trim(mant),
            if exp < 0 { '-' } else { '+' },
            exp.abs()
        )
    }
}

/// z as "re+imj" with [`fmt_g`] parts (the sign of a zero imaginary part shown: it decides
/// arg λ on the negative real axis).
pub(crate) fn fmt_complex(z: C) -> String {
    let sign = if z.im.is_sign_negative() { '-' } else { '+' };
    format!("{}{sign}{}j", fmt_g(z.re), fmt_g(z.im.abs()))
}

impl PyOperator for PyLambdaCirculant {
    const CLASS: &'static str = "LambdaCirculant";
    const NOUN: &'static str = "the operator";
    const SYMBOL: &'static str = "op";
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
        let op = &*self.inner;
        let n = op.n();
        let (row, lam) = (op.first_row(), op.lambda());
        // Row j is m shifted right by j, its first j entries (wrapped, k < j) times λ.
        for (j, dj) in d.chunks_exact_mut(n).enumerate() {
            let (below, above) = dj.split_at_mut(j);
            for (v, &m) in below.iter_mut().zip(&row[n - j..]) {
                *v = lam * m;
            }
            above.copy_from_slice(&row[..n - j]);
        }
    }
    /// `op @ other` for another LambdaCirculant: the product operator (same N and λ).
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

operator_pymethods!(PyLambdaCirculant, {
    #[new]
    #[pyo3(signature = (m, lam = LamArg::Default), text_signature = "(m, lam=1.0)")]
    fn py_new(py: Python<'_>, m: &Bound<'_, PyAny>, lam: LamArg<'_>) -> PyResult<Self> {
        let row = vector_arg(py, m, "m")?;
        let lam = lam.value()?;
        Ok(Self::wrap(LambdaCirculant::new(row, lam)?))
    }

    /// The column-convention operator Ψ[j,k] = c[(j-k) % N] * (lam if j < k else 1), i.e.
    /// Φ(c, lam)ᵀ — the α-circulant of parallel-in-time preconditioners (λ ≠ 0).
    #[staticmethod]
    #[pyo3(signature = (c, lam = LamArg::Default), text_signature = "(c, lam=1.0)")]
    fn from_first_column(py: Python<'_>, c: &Bound<'_, PyAny>, lam: LamArg<'_>) -> PyResult<Self> {
        let col = vector_arg(py, c, "c")?;
        let lam = lam.value()?;
        Ok(Self::wrap(LambdaCirculant::from_first_column(col, lam)?))
    }

    /// The factor λ.
    #[getter]
    fn lam(&self) -> C {
        self.inner.lambda()
    }

    /// The principal root γ = λ^(1/N).
    #[getter]
    fn gamma(&self) -> C {
        self.inner.gamma()
    }

    /// The first row m (a copy).
    #[getter]
    fn first_row<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        array_of(py, self.inner.first_row())
    }

    /// The first column (m_0, λ m_{N-1}, …, λ m_1).
    #[getter]
    fn first_column<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        array_of(py, &self.inner.first_column())
    }

    /// Product kernel: "direct", "diagonal" or "convolution".
    #[getter]
    fn method(&self) -> &'static str {
        match self.inner.method() {
            crate::Method::Direct => "direct",
            crate::Method::Diagonal => "diagonal",
            crate::Method::Convolution => "convolution",
        }
    }

    /// κ(D) = max(|λ|, 1/|λ|)^((N−1)/N), the eigenvector scaling's condition number.
    #[getter]
    fn scaling_condition(&self) -> f64 {
        self.inner.scaling_condition()
    }

    /// Eigenvalues μ_l = m(γ e^{−2πil/N}), l = 0…N−1 (the paper's order).
    fn eigenvalues<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        array_of(py, self.inner.eigenvalues())
    }

    /// Φᵀ as a LambdaCirculant: for λ ≠ 0 it is the (1/λ)-circulant with first row
    /// (m_0, λm_{N−1}, …, λm_1). λ = 0 raises ValueError (use tmatvec or x @ op).
    #[getter(T)]
    fn transpose(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.transpose()?))
    }

    /// Φᴴ as a LambdaCirculant (λ ≠ 0; use rmatvec for λ = 0).
    #[getter(H)]
    fn adjoint(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.adjoint()?))
    }

    /// x with Φx = b, as numpy.linalg.solve: b of shape (N,) is one vector, b of shape
    /// (..., N, K) a stack of K right-hand sides each (axis −2); with `axis` given, every
    /// vector along that axis (axis=-1: the rows). singular="raise" (numpy.linalg.LinAlgError)
    /// or "lstsq" (modal pseudo-inverse); rcond: the singularity cutoff, as
    /// numpy.linalg.lstsq's (eigenvalues with |μ| ≤ rcond·max|μ| count as zero; default N·ε).
    /// A real Φ (``is_real``) and a real b give float64 (as scipy.linalg.solve_circulant),
    /// otherwise complex128.
    #[pyo3(
        signature = (b, singular = SingularArg::Raise, rcond = None, *, axis = None),
        text_signature = "($self, /, b, singular='raise', rcond=None, *, axis=None)"
    )]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        b: &Bound<'py, PyAny>,
        singular: SingularArg,
        rcond: Option<f64>,
        axis: Option<isize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        super::products::solve(py, &self.inner, b, singular, rcond, axis)
    }

    /// Φ⁻¹ as a LambdaCirculant (LinAlgError if singular).
    fn inv(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.inverse()?))
    }

    fn __add__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match Self::other_op(other) {
            Some(o) => Ok(Bound::new(py, Self::wrap(self.inner.sum(&o)?))?
                .into_any()
                .unbind()),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __sub__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match Self::other_op(other) {
            Some(o) => Ok(Bound::new(py, Self::wrap(self.inner.difference(&o)?))?
                .into_any()
                .unbind()),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __mul__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match scalar_operand(other)? {
            Some(s) => Ok(Bound::new(py, Self::wrap(self.inner.scale(s)?))?
                .into_any()
                .unbind()),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __rmul__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.__mul__(py, other)
    }

    /// op / s: each entry divided by s directly (so op / 1e-320 works where 1/s overflows).
    fn __truediv__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match scalar_operand(other)? {
            Some(s) => Ok(Bound::new(py, Self::wrap(self.inner.div_scalar(s)?))?
                .into_any()
                .unbind()),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __neg__(&self) -> PyResult<Self> {
        Ok(Self::wrap(self.inner.scale(C::new(-1.0, 0.0))?))
    }

    fn __pos__(&self) -> Self {
        Self {
            inner: self.inner.clone(),
        }
    }

    fn __pow__(&self, k: &Bound<'_, PyAny>, modulo: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let k = power_exponent(k, modulo)?;
        Ok(Self::wrap(self.inner.powi(k)?))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let cls = slf.get_type();
        let row = array_of(py, slf.get().inner.first_row())?;
        let lam = slf.get().inner.lambda();
        PyTuple::new(
            py,
            [
                cls.into_any(),
                PyTuple::new(py, [row.into_any(), lam.into_pyobject(py)?.into_any()])?.into_any(),
            ],
        )
    }

    /// "LambdaCirculant(n=…, lam=…, first_row=[…])" with 6 significant digits per number and
    /// at most 6 entries of the row (the first and last 3), so at most ~280 characters.
    fn __repr__(&self) -> String {
        let row = self.inner.first_row();
        let shown: Vec<String> = if row.len() <= 6 {
            row.iter().map(|&z| fmt_complex(z)).collect()
        } else {
            let mut v: Vec<String> = row[..3].iter().map(|&z| fmt_complex(z)).collect();
            v.push("...".into());
            v.extend(row[row.len() - 3..].iter().map(|&z| fmt_complex(z)));
            v
        };
        format!(
            "LambdaCirculant(n={}, lam={}, first_row=[{}])",
            row.len(),
            fmt_complex(self.inner.lambda()),
            shown.join(", ")
        )
    }
});
