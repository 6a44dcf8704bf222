//! What every Python operator class shares, written once: the [`PyOperator`] trait (size,
//! realness, the complex and real products for each [`Op`], the dense matrix) and the
//! [`operator_pymethods!`] macro, which generates a class's one `#[pymethods]` block: the
//! shared methods (`n`, `shape`, `dtype`, `is_real`, `to_dense`, `__array__`, `matvec`,
//! `rmatvec`, `tmatvec`, `apply`, `@` both ways, `aslinearoperator`) around the class's
//! own. A new operator class gets them by one `impl PyOperator` and one macro invocation.
//! (pyo3 allows one `#[pymethods]` block per class without its `multiple-pymethods`
//! feature, which the abi3 build does not use.)

use super::convert::new_array;
use crate::operator::Op;
use num_complex::Complex64;
use numpy::PyArrayMethods;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

type C = Complex64;

/// A Python-visible square operator A, as the shared methods need it.
pub(crate) trait PyOperator: Sync {
    /// The class's name in messages ("LambdaCirculant").
    const CLASS: &'static str;
    /// What the messages call an instance ("the operator").
    const NOUN: &'static str;
    /// Its symbol in the messages' advice ("op").
    const SYMBOL: &'static str;
    /// The size N of A (N×N).
    fn size(&self) -> usize;
    /// Whether A is real: its products with real data are float64 (real FFTs).
    fn is_real(&self) -> bool;
    /// y = A x, Aᵀx or Aᴴx for one or several vectors back to back.
    fn apply_complex(&self, x: &[C], y: &mut [C], op: Op) -> crate::Result<()>;
    /// The same for a real A and real x (only called when [`is_real`](Self::is_real)).
    fn apply_real(&self, x: &[f64], y: &mut [f64], op: Op) -> crate::Result<()>;
    /// Writes the dense N×N matrix, row-major, into `d` (length N²).
    fn dense(&self, d: &mut [C]);
    /// The levels (n_1, …, n_d) of a multilevel operator (None: a 1-D one): `apply` then
    /// also takes X whose trailing axes are the levels.
    fn levels(&self) -> Option<&[usize]> {
        None
    }
    /// `A @ other` when other is an operator that multiplies with A in its algebra (None:
    /// other is data).
    fn operator_product<'py>(
        &self,
        _py: Python<'py>,
        _other: &Bound<'py, PyAny>,
    ) -> PyResult<Option<Bound<'py, PyAny>>> {
        Ok(None)
    }
}

/// numpy's dtype of A: float64 for a real A (what `to_dense` and the products with real
/// data give), else complex128.
pub(crate) fn dtype<'py>(py: Python<'py>, a: &impl PyOperator) -> PyResult<Bound<'py, PyAny>> {
    let name = if a.is_real() { "float64" } else { "complex128" };
    py.import("numpy")?.getattr("dtype")?.call1((name,))
}

/// The dense matrix, float64 for a real A (`MemoryError` naming its size when it does not
/// fit).
pub(crate) fn to_dense<'py>(py: Python<'py>, a: &impl PyOperator) -> PyResult<Bound<'py, PyAny>> {
    let n = a.size();
    crate::alloc::checked_len::<C>("the dense matrix", "", n, n)?;
    let arr = new_array(py, &[n, n])?;
    // SAFETY: the array was just created and not yet handed to Python.
    a.dense(unsafe { arr.as_slice_mut()? });
    if !a.is_real() {
        return Ok(arr.into_any());
    }
    // The entries of a real A are real: the real parts are its entries exactly.
    py.import("numpy")?
        .call_method1("ascontiguousarray", (arr.getattr("real")?,))
}

/// numpy's array protocol (`np.asarray(A)`, `np.array(A, dtype=...)`): the dense matrix as
/// [`to_dense`], cast to `dtype` when given; `copy=False` raises ValueError (the matrix is
/// made anew, so there is nothing to share).
pub(crate) fn array<'py, A: PyOperator>(
    py: Python<'py>,
    a: &A,
    dtype: Option<&Bound<'py, PyAny>>,
    copy: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some(c) = copy.filter(|c| !c.is_none()) {
        let c: bool = c.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "copy must be True, False or None, got {}",
                super::args::short_str(c)
            ))
        })?;
        if !c {
            return Err(PyValueError::new_err(format!(
                "a {} cannot be converted to an array with copy=False: its dense matrix is \
                 made anew (use np.asarray({s}) or {s}.to_dense())",
                A::CLASS,
                s = A::SYMBOL
            )));
        }
    }
    let dense = to_dense(py, a)?;
    match dtype.filter(|d| !d.is_none()) {
        Some(d) => dense.call_method1("astype", (d,)),
        None => Ok(dense),
    }
}

/// A scipy.sparse.linalg.LinearOperator for A (needs scipy): the one adapter,
/// ``lambdacirc._linop.LinearOperatorAdapter``, which holds A and pickles.
pub(crate) fn aslinearoperator<'py>(a: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = a.py();
    let m = py.import("lambdacirc._linop").map_err(|e| {
        pyo3::exceptions::PyImportError::new_err(format!(
            "aslinearoperator needs scipy (pip install scipy): {e}"
        ))
    })?;
    m.getattr("LinearOperatorAdapter")?.call1((a,))
}

/// The shared `#[pymethods]` of an operator class `$class` (which implements
/// [`PyOperator`]), with the class's own methods `$($own)*` in the same block.
macro_rules! operator_pymethods {
    ($class:ty, { $($own:tt)* }) => {
        #[pymethods]
        impl $class {
            $($own)*

            /// numpy defers `x @ A` to ``__rmatmul__`` when this is None.
            #[classattr]
            fn __array_ufunc__(py: Python<'_>) -> Py<PyAny> {
                py.None()
            }

            /// The size N.
            #[getter]
            fn n(&self) -> usize {
                $crate::python::pyoperator::PyOperator::size(self)
            }

            /// (N, N).
            #[getter]
            fn shape(&self) -> (usize, usize) {
                let n = $crate::python::pyoperator::PyOperator::size(self);
                (n, n)
            }

            /// numpy.dtype('float64') for a real operator (``is_real``: its dense matrix and
            /// its products with real data are float64), else numpy.dtype('complex128').
            #[getter]
            fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                $crate::python::pyoperator::dtype(py, self)
            }

            /// Whether the operator is real: its products with real x (float64, float32,
            /// integer or bool arrays) are float64, by real FFTs.
            #[getter]
            fn is_real(&self) -> bool {
                $crate::python::pyoperator::PyOperator::is_real(self)
            }

            /// The dense N×N matrix (float64 for a real operator, else complex128; O(N²)
            /// memory, ``MemoryError`` naming its size when it does not fit).
            fn to_dense<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                $crate::python::pyoperator::to_dense(py, self)
            }

            /// numpy's array protocol: ``np.asarray(A)``, ``np.array(A, dtype=...)`` give the
            /// dense matrix (as `to_dense`, with its size check), cast to `dtype` when given.
            /// ``copy=False`` raises ValueError (the matrix is made anew: nothing to share).
            #[pyo3(signature = (dtype = None, copy = None))]
            fn __array__<'py>(
                &self,
                py: Python<'py>,
                dtype: Option<&Bound<'py, PyAny>>,
                copy: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<Bound<'py, PyAny>> {
                $crate::python::pyoperator::array(py, self, dtype, copy)
            }

            /// Ax for one vector x of shape (N,) or (N, 1), the result of x's shape (scipy's
            /// LinearOperator convention; into `out` when given: x's shape, not overlapping
            /// x, float64 for a real product or complex128). Batches: ``A @ X`` (columns) or
            /// ``A.apply(X)`` (rows).
            #[pyo3(signature = (x, out = None))]
            fn matvec<'py>(
                &self,
                py: Python<'py>,
                x: &Bound<'py, PyAny>,
                out: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<Bound<'py, PyAny>> {
                $crate::python::products::vector_product(py, self, x, out, Op::Plain, "matvec")
            }

            /// Aᴴx (the adjoint) for one vector x of shape (N,) or (N, 1) (`out` as for
            /// `matvec`).
            #[pyo3(signature = (x, out = None))]
            fn rmatvec<'py>(
                &self,
                py: Python<'py>,
                x: &Bound<'py, PyAny>,
                out: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<Bound<'py, PyAny>> {
                $crate::python::products::vector_product(py, self, x, out, Op::Adjoint, "rmatvec")
            }

            /// Aᵀx for one vector x of shape (N,) or (N, 1) (`out` as for `matvec`).
            #[pyo3(signature = (x, out = None))]
            fn tmatvec<'py>(
                &self,
                py: Python<'py>,
                x: &Bound<'py, PyAny>,
                out: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<Bound<'py, PyAny>> {
                $crate::python::products::vector_product(py, self, x, out, Op::Transpose, "tmatvec")
            }

            /// A (trans="N"), Aᵀ ("T") or Aᴴ ("H") applied to every vector along `axis` of x
            /// (default the last axis: the rows of a (B, N) batch), the result of x's shape
            /// (into `out` as for `matvec`). The last axis is the fast layout; other axes
            /// are gathered in blocks.
            #[pyo3(
                signature = (x, *, axis = -1, trans = $crate::python::choices::Trans::N, out = None),
                text_signature = "($self, /, x, *, axis=-1, trans='N', out=None)"
            )]
            fn apply<'py>(
                &self,
                py: Python<'py>,
                x: &Bound<'py, PyAny>,
                axis: isize,
                trans: $crate::python::choices::Trans,
                out: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<Bound<'py, PyAny>> {
                $crate::python::products::apply(py, self, x, axis, trans.into(), out)
            }

            /// numpy's matmul: Ax for x of shape (N,), AX for each matrix X of x of shape
            /// (..., N, K); the product in the algebra when the class has one for other.
            fn __matmul__<'py>(
                &self,
                py: Python<'py>,
                other: &Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyAny>> {
                if let Some(p) = $crate::python::pyoperator::PyOperator::operator_product(self, py, other)? {
                    return Ok(p);
                }
                $crate::python::products::matmul(py, self, other)
            }

            /// numpy's matmul x @ A: the row vector xᵀA = Aᵀx for x of shape (N,), XA for
            /// each matrix X of x of shape (..., K, N) (Aᵀ along the last axis).
            fn __rmatmul__<'py>(
                &self,
                py: Python<'py>,
                other: &Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyAny>> {
                $crate::python::products::rmatmul(py, self, other)
            }

            /// A scipy.sparse.linalg.LinearOperator for this operator (needs scipy): an
            /// instance of ``lambdacirc._linop.LinearOperatorAdapter``, which holds it and
            /// pickles.
            fn aslinearoperator<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
                $crate::python::pyoperator::aslinearoperator(slf.as_any())
            }
        }
    };
}
pub(crate) use operator_pymethods;
