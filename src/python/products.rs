//! The products and solves of `LambdaCirculant` on arrays, as numpy lays them out: one vector
//! (`matvec`, scipy's convention), every vector along an axis (`apply`), numpy's matmul
//! (`op @ x` maps the columns, `x @ op` the rows) and `numpy.linalg.solve`'s layout. Each
//! checks the shape, then runs one batch kernel of the core through `convert`.

use super::args::axis_index;
use super::convert::{complex_array, map_axis_out, map_last_axis_out, tuple_str, Input};
use crate::operator::{LambdaCirculant, Op};
use crate::solve::{Singular, SolveOptions};
use num_complex::Complex64;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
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
) -> PyResult<Bound<'py, PyAny>> {
    let real = real_input(py, op, x, out)?;
    let n = op.n();
    let shape = match &real {
        Some(r) => r.shape().to_vec(),
        None => Vec::new(),
    };
    let xa = match real {
        Some(r) => {
            vector_shape(&shape, n, name)?;
            return real_axis_product(py, op, &r, 0, out, which);
        }
        None => complex_array(py, x, "x")?,
    };
    vector_shape(xa.shape(), n, name)?;
    Ok(map_axis_out(py, &xa, n, 0, out, |x, y| op.apply_into(x, y, which))?.into_any())
}

/// The shape check of [`vector_product`].
fn vector_shape(shape: &[usize], n: usize, name: &str) -> PyResult<()> {
    match shape {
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
    Ok(())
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
    if let Some(r) = real_input(py, op, other, None)? {
        let shape = r.shape().to_vec();
        return match shape.len() {
            0 => Err(matmul_scalar()),
            1 if shape[0] == n => real_axis_product(py, op, &r, 0, None, Op::Plain),
            1 => Err(PyValueError::new_err(format!(
                "matmul: x has length {}, but the operator has N = {n}",
                shape[0]
            ))),
            d if shape[d - 2] == n => real_axis_product(py, op, &r, d - 2, None, Op::Plain),
            d => Err(PyValueError::new_err(format!(
                "matmul: x has {} rows along axis -2 (shape {}), but the operator has N = \
                 {n}; for a batch of vectors as rows use op.apply(x) or x @ op.T",
                shape[d - 2],
                tuple_str(&shape)
            ))),
        };
    }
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
    let n = op.n();
    if let Some(r) = real_input(py, op, other, None)? {
        let shape = r.shape().to_vec();
        return match shape.last() {
            None => Err(matmul_scalar()),
            Some(&k) if k != n => Err(PyValueError::new_err(format!(
                "matmul: x has {k} columns along its last axis (shape {}), but the \
                 operator has N = {n}",
                tuple_str(&shape)
            ))),
            Some(_) => real_axis_product(py, op, &r, shape.len() - 1, None, Op::Transpose),
        };
    }
    let xa = complex_array(py, other, "x")?;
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

/// x as a float64 array when the real-data path applies (`LambdaCirculant::apply` on f64 vectors): a
/// real operator, an x of a real dtype (bool, integer or floating; lists of Python floats
/// and ints included) and no `out`, or an `out` of dtype float64. `None` otherwise: a complex
/// operator or x, or a complex128 `out` (which keeps the complex product), and then the
/// complex path runs as before (and reports what it cannot read).
pub(crate) fn real_input<'py>(
    py: Python<'py>,
    op: &LambdaCirculant,
    x: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
    real_input_for(py, op.is_real(), x, out)
}

/// [`real_input`] for any operator: `real` says whether it is real (so the Toeplitz class
/// follows the same rules).
pub(crate) fn real_input_for<'py>(
    py: Python<'py>,
    real: bool,
    x: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
    if !real {
        return Ok(None);
    }
    if let Some(o) = out.filter(|o| !o.is_none()) {
        if o.cast::<PyArrayDyn<f64>>().is_err() {
            return Ok(None);
        }
    }
    if let Ok(a) = x.cast::<PyArrayDyn<f64>>() {
        return Ok(Some(a.clone()));
    }
    if x.is_none()
        || x.is_instance_of::<pyo3::types::PyString>()
        || x.is_instance_of::<pyo3::types::PyBytes>()
    {
        return Ok(None);
    }
    let np = py.import("numpy")?;
    let Ok(raw) = np.call_method1("asarray", (x,)) else {
        return Ok(None);
    };
    let kind: String = raw.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        return Ok(None);
    }
    let f = np.call_method1("asarray", (raw, "float64"))?;
    Ok(Some(f.cast_into::<PyArrayDyn<f64>>()?))
}

/// Φ, Φᵀ (= Φᴴ) along `axis` of a float64 x by the real path, the result float64 of x's
/// shape (into `out` when given: float64 of x's shape). The axis is moved last and made
/// contiguous (a copy unless it already is), the rows mapped, and the axis moved back.
pub(crate) fn real_axis_product<'py>(
    py: Python<'py>,
    op: &LambdaCirculant,
    x: &Bound<'py, PyArrayDyn<f64>>,
    axis: usize,
    out: Option<&Bound<'py, PyAny>>,
    which: Op,
) -> PyResult<Bound<'py, PyAny>> {
    real_axis_map(py, op.n(), x, axis, out, |x, y| op.apply_into(x, y, which))
}

/// [`real_axis_product`] for any real kernel `f` mapping rows of length `n` (x holding one
/// vector or several back to back, y of x's length).
pub(crate) fn real_axis_map<'py>(
    py: Python<'py>,
    n: usize,
    x: &Bound<'py, PyArrayDyn<f64>>,
    axis: usize,
    out: Option<&Bound<'py, PyAny>>,
    f: impl Fn(&[f64], &mut [f64]) -> crate::Result<()> + Sync,
) -> PyResult<Bound<'py, PyAny>> {
    let shape = x.shape().to_vec();
    if shape[axis] != n {
        return Err(PyValueError::new_err(format!(
            "x has length {} along axis {axis}, but the operator has N = {n} (shape {})",
            shape[axis],
            tuple_str(&shape)
        )));
    }
    let out = out.filter(|o| !o.is_none());
    let out_arr = match out {
        None => None,
        Some(o) => {
            let a = o.cast::<PyArrayDyn<f64>>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "out must be a numpy array of dtype float64 (real operator and real x) or \
                     complex128 (the complex product), and shape {}",
                    tuple_str(&shape)
                ))
            })?;
            if a.shape() != shape.as_slice() {
                return Err(PyValueError::new_err(format!(
                    "out has shape {}, but the result has shape {}",
                    tuple_str(a.shape()),
                    tuple_str(&shape)
                )));
            }
            Some(a.clone())
        }
    };
    let last = shape.len() - 1;
    // The common case (the last axis of a C-contiguous array) makes no numpy call.
    let xc = if axis == last && x.is_c_contiguous() {
        x.clone()
    } else {
        let np = py.import("numpy")?;
        let moved = np.call_method1("moveaxis", (x, axis, -1))?;
        np.call_method1("ascontiguousarray", (moved,))?
            .cast_into::<PyArrayDyn<f64>>()?
    };
    // SAFETY: every entry of y is written by the product below before y is returned (or y
    // is dropped on error); an empty y has no entries.
    let y = unsafe { PyArrayDyn::<f64>::new(py, xc.shape(), false) };
    if xc.len() > 0 {
        let xr = xc.try_readonly()?;
        let mut yw = y.try_readwrite()?;
        let (xs, ys) = (xr.as_slice()?, yw.as_slice_mut()?);
        let mut run = || f(xs, ys);
        if xs.len() >= super::convert::DETACH_MIN {
            py.detach(run)?;
        } else {
            run()?;
        }
    }
    let res = if axis == last {
        y.into_any()
    } else {
        py.import("numpy")?
            .call_method1("moveaxis", (y, -1, axis))?
    };
    match out_arr {
        None => Ok(res),
        Some(o) => {
            py.import("numpy")?.call_method1("copyto", (&o, res))?;
            Ok(o.into_any())
        }
    }
}

/// numpy's error for a 0-d operand of matmul.
fn matmul_scalar() -> PyErr {
    PyValueError::new_err(
        "matmul: x is a scalar (0-d), but matmul needs at least one axis; to scale the \
         operator use op * x",
    )
}
