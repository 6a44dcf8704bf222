//! The products and solves of `LambdaCirculant` on arrays, as numpy lays them out: one vector
//! (`matvec`, scipy's convention), every vector along an axis (`apply`), numpy's matmul
//! (`op @ x` maps the columns, `x @ op` the rows) and `numpy.linalg.solve`'s layout. Each
//! checks the shape, then runs one batch kernel of the core through `convert`.

use super::args::axis_index;
use super::choices::SingularArg;
use super::convert::{complex_array, map_axis_out, map_last_axis_out, tuple_str};
use super::pyoperator::PyOperator;
use crate::operator::{LambdaCirculant, Op};
use crate::solve::SolveOptions;
use num_complex::Complex64;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

type C = Complex64;

/// Ax, Aᵀx or Aᴴx for one vector x of shape (N,) or (N, 1), as scipy's
/// `LinearOperator.matvec` takes it; `name` is the method's name, for the error.
pub(crate) fn vector_product<'py, A: PyOperator>(
    py: Python<'py>,
    a: &A,
    x: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
    which: Op,
    name: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let n = a.size();
    if let Some(r) = real_input_for(py, a.is_real(), x, out)? {
        vector_shape::<A>(r.shape(), n, name)?;
        return real_axis_product(py, a, &r, 0, out, which);
    }
    let xa = complex_array(py, x, "x")?;
    vector_shape::<A>(xa.shape(), n, name)?;
    Ok(map_axis_out(py, &xa, n, 0, out, |x, y| a.apply_complex(x, y, which))?.into_any())
}

/// The shape check of [`vector_product`].
fn vector_shape<A: PyOperator>(shape: &[usize], n: usize, name: &str) -> PyResult<()> {
    match shape {
        [k] | [k, 1] if *k == n => {}
        shape => {
            return Err(PyValueError::new_err(format!(
                "{name} takes one vector x of shape (N,) or (N, 1) with N = {n} (as scipy's \
                 LinearOperator.{name}), got shape {}; for several vectors use \
                 {s}.apply(x, axis=...) (axis=-1: the rows of x) or {s} @ x (the columns)",
                tuple_str(shape),
                s = A::SYMBOL
            )))
        }
    }
    Ok(())
}

/// A, Aᵀ or Aᴴ along `axis` of x (`apply`), into `out` when given.
pub(crate) fn apply<'py>(
    py: Python<'py>,
    a: &impl PyOperator,
    x: &Bound<'py, PyAny>,
    axis: isize,
    which: Op,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some(y) = apply_grid(py, a, x, axis, which, out)? {
        return Ok(y);
    }
    if let Some(r) = real_input_for(py, a.is_real(), x, out)? {
        let axis = axis_index(axis, r.shape().len(), "x")?;
        return real_axis_product(py, a, &r, axis, out, which);
    }
    let xa = complex_array(py, x, "x")?;
    let axis = axis_index(axis, xa.shape().len(), "x")?;
    Ok(map_axis_out(py, &xa, a.size(), axis, out, |x, y| {
        a.apply_complex(x, y, which)
    })?
    .into_any())
}

/// `apply` of a multilevel operator to X of shape (…, n_1, …, n_d) (axis = −1, d ≥ 2, the
/// trailing axes the levels): the flat product of X reshaped to (…, N), reshaped back (into
/// `out`, of X's shape, when given). None when X is not of that form (the flat rules apply),
/// a ValueError naming both accepted shapes when its last axis fits neither.
fn apply_grid<'py>(
    py: Python<'py>,
    a: &impl PyOperator,
    x: &Bound<'py, PyAny>,
    axis: isize,
    which: Op,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    let Some(levels) = a.levels().filter(|l| l.len() >= 2) else {
        return Ok(None);
    };
    if axis != -1 {
        return Ok(None);
    }
    let np = py.import("numpy")?;
    let xa = np.call_method1("asarray", (x,))?;
    let shape: Vec<usize> = xa.getattr("shape")?.extract()?;
    let d = levels.len();
    let n = a.size();
    if shape.len() < d || shape[shape.len() - d..] != *levels {
        if shape.last().is_some_and(|&k| k != n) {
            return Err(PyValueError::new_err(format!(
                "apply takes x of shape (..., N) with N = {n} or (..., {}) (the levels), got \
                 shape {}",
                levels
                    .iter()
                    .map(|l| l.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                tuple_str(&shape)
            )));
        }
        return Ok(None);
    }
    let mut flat = shape[..shape.len() - d].to_vec();
    flat.push(n);
    let xf = xa.call_method1("reshape", (flat,))?;
    let y = apply(py, a, &xf, -1, which, None)?.call_method1("reshape", (shape.clone(),))?;
    match out {
        None => Ok(Some(y)),
        Some(o) => {
            let oshape: Vec<usize> = o.getattr("shape")?.extract()?;
            if oshape != shape {
                return Err(PyValueError::new_err(format!(
                    "out must have x's shape {}, got {}",
                    tuple_str(&shape),
                    tuple_str(&oshape)
                )));
            }
            let kw = pyo3::types::PyDict::new(py);
            kw.set_item("casting", "same_kind")?;
            np.getattr("copyto")?.call((o, &y), Some(&kw))?;
            Ok(Some(o.clone()))
        }
    }
}

/// numpy's matmul `A @ x` for an array x: Ax for x of shape (N,), AX for each matrix X of x
/// of shape (..., N, K).
pub(crate) fn matmul<'py, A: PyOperator>(
    py: Python<'py>,
    a: &A,
    other: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let n = a.size();
    let plain = |x: &[C], y: &mut [C]| a.apply_complex(x, y, Op::Plain);
    if let Some(r) = real_input_for(py, a.is_real(), other, None)? {
        let shape = r.shape().to_vec();
        return match shape.len() {
            0 => Err(matmul_scalar::<A>()),
            1 if shape[0] == n => real_axis_product(py, a, &r, 0, None, Op::Plain),
            1 => Err(matmul_length::<A>(shape[0], n)),
            d if shape[d - 2] == n => real_axis_product(py, a, &r, d - 2, None, Op::Plain),
            _ => Err(matmul_rows::<A>(&shape, n)),
        };
    }
    // A Fortran-ordered complex128 (N, K) matrix (such as P.T for a C-ordered P of
    // shape (K, N)) holds its columns contiguously: its transpose is a row batch, mapped
    // in place of a gather, and the result is returned as the transpose of that batch.
    if let Ok(x) = other.cast::<PyArrayDyn<C>>() {
        if x.ndim() == 2 && x.shape()[0] == n && !x.is_c_contiguous() && x.is_fortran_contiguous() {
            let rows = complex_array(py, &x.getattr("T")?, "x")?;
            let y = map_last_axis_out(py, &rows, n, None, plain)?;
            return y.getattr("T");
        }
    }
    let xa = complex_array(py, other, "x")?;
    let shape = xa.shape();
    match shape.len() {
        0 => Err(matmul_scalar::<A>()),
        1 if shape[0] == n => Ok(map_last_axis_out(py, &xa, n, None, plain)?.into_any()),
        1 => Err(matmul_length::<A>(shape[0], n)),
        d if shape[d - 2] == n => Ok(map_axis_out(py, &xa, n, d - 2, None, plain)?.into_any()),
        _ => Err(matmul_rows::<A>(shape, n)),
    }
}

/// numpy's error for a vector of the wrong length in `A @ x`.
fn matmul_length<A: PyOperator>(len: usize, n: usize) -> PyErr {
    PyValueError::new_err(format!(
        "matmul: x has length {len}, but {} has N = {n}",
        A::NOUN
    ))
}

/// numpy's error for matrices of the wrong row count in `A @ x`.
fn matmul_rows<A: PyOperator>(shape: &[usize], n: usize) -> PyErr {
    let d = shape.len();
    PyValueError::new_err(format!(
        "matmul: x has {} rows along axis -2 (shape {}), but {} has N = {n}; for a batch \
         of vectors as rows use {s}.apply(x) or x @ {s}.T",
        shape[d - 2],
        tuple_str(shape),
        A::NOUN,
        s = A::SYMBOL
    ))
}

/// numpy's matmul `x @ A`: the row vector xᵀA = Aᵀx for x of shape (N,), XA for each matrix
/// X of x of shape (..., K, N) (Aᵀ along the last axis).
pub(crate) fn rmatmul<'py, A: PyOperator>(
    py: Python<'py>,
    a: &A,
    other: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let n = a.size();
    let columns = |shape: &[usize], k: usize| {
        PyValueError::new_err(format!(
            "matmul: x has {k} columns along its last axis (shape {}), but {} has N = {n}",
            tuple_str(shape),
            A::NOUN
        ))
    };
    if let Some(r) = real_input_for(py, a.is_real(), other, None)? {
        let shape = r.shape().to_vec();
        return match shape.last() {
            None => Err(matmul_scalar::<A>()),
            Some(&k) if k != n => Err(columns(&shape, k)),
            Some(_) => real_axis_product(py, a, &r, shape.len() - 1, None, Op::Transpose),
        };
    }
    let xa = complex_array(py, other, "x")?;
    let shape = xa.shape();
    match shape.last() {
        None => Err(matmul_scalar::<A>()),
        Some(&k) if k != n => Err(columns(shape, k)),
        Some(_) => Ok(map_last_axis_out(py, &xa, n, None, |x, y| {
            a.apply_complex(x, y, Op::Transpose)
        })?
        .into_any()),
    }
}

/// x with Φx = b in numpy.linalg.solve's layout (see `LambdaCirculant.solve`): float64 when
/// [`real_input_for`] says so (a real Φ and a real b), else complex128.
pub(crate) fn solve<'py>(
    py: Python<'py>,
    op: &LambdaCirculant,
    b: &Bound<'py, PyAny>,
    singular: SingularArg,
    rcond: Option<f64>,
    axis: Option<isize>,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some(r) = rcond {
        // Checked here as well, so that an empty b does not accept it.
        if !(r.is_finite() && r >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "rcond must be finite and ≥ 0, got {r}"
            )));
        }
    }
    let opts = SolveOptions {
        singular: singular.into(),
        rtol: rcond,
    };
    let real = real_input_for(py, op.is_real(), b, None)?;
    let ba = match &real {
        Some(r) => complex_array(py, r.as_any(), "b")?,
        None => complex_array(py, b, "b")?,
    };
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
    let x = map_axis_out(py, &ba, n, axis, None, |b, x| {
        let r = op.solve_batch(b, opts)?;
        x.copy_from_slice(&r);
        Ok(())
    })?;
    if real.is_none() {
        return Ok(x.into_any());
    }
    // A real Φ has a real inverse (and a real modal pseudo-inverse: the modes of μ and of
    // conj μ pair up), so the imaginary parts of the complex solve are rounding errors of
    // exact zeros; the residual of Re x, b − Φ·Re x = Re(b − Φx), is never larger.
    py.import("numpy")?
        .call_method1("ascontiguousarray", (x.getattr("real")?,))
}

/// The result-dtype rule of every product and solve, in one place: x as a float64 array
/// when the real-data path applies — a real operator (`real`), an x of a real dtype (bool,
/// integer or floating; lists of Python floats and ints included) and no `out`, or an `out`
/// of dtype float64 — so the result is float64. `None` otherwise (a complex operator or x,
/// or a complex128 `out`, which keeps the complex product): the complex path runs, its
/// result complex128 (and it reports what it cannot read).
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
    a: &impl PyOperator,
    x: &Bound<'py, PyArrayDyn<f64>>,
    axis: usize,
    out: Option<&Bound<'py, PyAny>>,
    which: Op,
) -> PyResult<Bound<'py, PyAny>> {
    real_axis_map(py, a.size(), x, axis, out, |x, y| a.apply_real(x, y, which))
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
fn matmul_scalar<A: PyOperator>() -> PyErr {
    PyValueError::new_err(format!(
        "matmul: x is a scalar (0-d), but matmul needs at least one axis; to scale {} use \
         {} * x",
        A::NOUN,
        A::SYMBOL
    ))
}
