//! The products and solves of `LambdaCirculant` on arrays, as numpy lays them out: one vector
//! (`matvec`, scipy's convention), every vector along an axis (`apply`), numpy's matmul
//! (`op @ x` maps the columns, `x @ op` the rows) and `numpy.linalg.solve`'s layout. Each
//! checks the shape, then runs one batch kernel of the core through `convert`.

use super::args::axis_index;
use super::convert::{complex_array, map_axis_out, map_last_axis_out, tuple_str, Input};
use crate::operator::{LambdaCirculant, Op};
use crate::solve::{Singular, SolveOptions};
use num_complex::Complex64;
use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

type C = Complex64;

/// Φx, Φᵀx or Φᴴx for one vector x of shape (N,) or (N, 1), as scipy's
/// `LinearOperator.matvec` takes it; `name` is the method's name, for the error.
pub(crate) fn vector_product<'py>(
    py: Python<'py>,
    op: &LambdaCirculant,
    x: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
    which: Op,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let xa = complex_array(py, x, "x")?;
    let n = op.n();
    match xa.shape() {
        [k] | [k, 1] if *k == n => {}
        shape => {
            return Err(PyValueError::new_err(format!(
                "{name} takes one vector x of shape (N,) or (N, 1) with N = {n} (as scipy's \
                 LinearOperator.{name}), got shape {}; for several vectors use \
                 op.apply(x, axis=...) (axis=-1: the rows of x) or op @ x (the columns)",
                tuple_str(shape)
            )))
        }
    }
    map_axis_out(py, &xa, n, 0, out, |x, y| op.apply_into(x, y, which))
}

/// Φ, Φᵀ or Φᴴ along `axis` of x.
pub(crate) fn axis_product<'py>(
    py: Python<'py>,
    op: &LambdaCirculant,
    xa: &Input<'py>,
    axis: usize,
    out: Option<&Bound<'py, PyAny>>,
    which: Op,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    map_axis_out(py, xa, op.n(), axis, out, |x, y| op.apply_into(x, y, which))
}

/// numpy's matmul `op @ x` for an array x: Φx for x of shape (N,), ΦX for each matrix X of x
/// of shape (..., N, K).
pub(crate) fn matmul<'py>(
    py: Python<'py>,
    op: &LambdaCirculant,
    other: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let n = op.n();
    // A Fortran-ordered complex128 (N, K) matrix (such as P.T for a C-ordered P of
    // shape (K, N)) holds its columns contiguously: its transpose is a row batch, mapped
    // in place of a gather, and the result is returned as the transpose of that batch.
    if let Ok(a) = other.cast::<PyArrayDyn<C>>() {
        if a.ndim() == 2 && a.shape()[0] == n && !a.is_c_contiguous() && a.is_fortran_contiguous() {
            let rows = complex_array(py, &a.getattr("T")?, "x")?;
            let y = map_last_axis_out(py, &rows, n, None, |x, y| op.apply_into(x, y, Op::Plain))?;
            return y.getattr("T");
        }
    }
    let xa = complex_array(py, other, "x")?;
    let shape = xa.shape();
    match shape.len() {
        0 => Err(matmul_scalar()),
        1 if shape[0] == n => {
            Ok(
                map_last_axis_out(py, &xa, n, None, |x, y| op.apply_into(x, y, Op::Plain))?
                    .into_any(),
            )
        }
        1 => Err(PyValueError::new_err(format!(
            "matmul: x has length {}, but the operator has N = {n}",
            shape[0]
        ))),
        d if shape[d - 2] == n => Ok(axis_product(py, op, &xa, d - 2, None, Op::Plain)?.into_any()),
        d => Err(PyValueError::new_err(format!(
            "matmul: x has {} rows along axis -2 (shape {}), but the operator has N = \
             {n}; for a batch of vectors as rows use op.apply(x) or x @ op.T",
            shape[d - 2],
            tuple_str(shape)
        ))),
    }
}

/// numpy's matmul `x @ op`: the row vector xᵀΦ = Φᵀx for x of shape (N,), XΦ for each matrix
/// X of x of shape (..., K, N) (Φᵀ along the last axis).
pub(crate) fn rmatmul<'py>(
    py: Python<'py>,
    op: &LambdaCirculant,
    other: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let xa = complex_array(py, other, "x")?;
    let n = op.n();
    let shape = xa.shape();
    match shape.last() {
        None => Err(matmul_scalar()),
        Some(&k) if k != n => Err(PyValueError::new_err(format!(
            "matmul: x has {k} columns along its last axis (shape {}), but the \
             operator has N = {n}",
            tuple_str(shape)
        ))),
        Some(_) => {
            Ok(
                map_last_axis_out(py, &xa, n, None, |x, y| op.apply_into(x, y, Op::Transpose))?
                    .into_any(),
            )
        }
    }
}

/// x with Φx = b in numpy.linalg.solve's layout (see `LambdaCirculant.solve`).
pub(crate) fn solve<'py>(
    py: Python<'py>,
    op: &LambdaCirculant,
    b: &Bound<'py, PyAny>,
    singular: &str,
    rtol: Option<f64>,
    axis: Option<isize>,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let singular = match singular {
        "raise" => Singular::Error,
        "lstsq" => Singular::LeastSquares,
        other => {
            return Err(PyValueError::new_err(format!(
                "singular must be 'raise' or 'lstsq', got {other:?}"
            )))
        }
    };
    if let Some(r) = rtol {
        // Checked here as well, so that an empty b does not accept it.
        if !(r.is_finite() && r >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "rtol must be finite and ≥ 0, got {r}"
            )));
        }
    }
    let opts = SolveOptions { singular, rtol };
    let ba = complex_array(py, b, "b")?;
    let n = op.n();
    let shape = ba.shape();
    let axis = match (axis, shape.len()) {
        (Some(a), d) => axis_index(a, d, "b")?,
        (None, 0) => {
            return Err(PyValueError::new_err(
                "b must have at least one axis (of length N), got a scalar",
            ))
        }
        (None, 1) => 0,
        (None, d) if shape[d - 2] == n => d - 2,
        (None, d) => {
            return Err(PyValueError::new_err(format!(
                "solve: b has {} rows along axis -2 (shape {}), but the operator has \
                 N = {n} (as numpy.linalg.solve, a b of 2 or more dimensions holds its \
                 right-hand sides as columns; for rows use solve(b, axis=-1))",
                shape[d - 2],
                tuple_str(shape)
            )))
        }
    };
    map_axis_out(py, &ba, n, axis, None, |b, x| {
        let r = op.solve_batch(b, opts)?;
        x.copy_from_slice(&r);
        Ok(())
    })
}

/// numpy's error for a 0-d operand of matmul.
fn matmul_scalar() -> PyErr {
    PyValueError::new_err(
        "matmul: x is a scalar (0-d), but matmul needs at least one axis; to scale the \
         operator use op * x",
    )
}
