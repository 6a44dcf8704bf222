//! `Toeplitz.solve`: the arguments (method, preconditioner, x0, b's shape and field)
//! converted, every column of b solved by `crate::toeplitz`, and the result as numpy's
//! array (with scipy-style info dicts for ``full_output``).

use super::args::short_str;
use super::convert::{complex_array, new_array, tuple_str, vector_arg};
use super::products::real_input_for;
use crate::toeplitz::{Method, Preconditioner, SolveInfo, Toeplitz, ToeplitzSolveOptions};
use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// The body of `Toeplitz.solve` (its docstring states the rules).
#[allow(clippy::too_many_arguments)]
pub(super) fn solve<'py>(
    t: &Toeplitz,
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
    let n = t.n();
    let method = match method {
        "auto" => Method::Auto,
        "cg" => Method::Cg,
        "gmres" => Method::Gmres,
        "triangular" => Method::Triangular,
        "levinson" => Method::Levinson,
        other => {
            return Err(PyValueError::new_err(format!(
                "method must be 'auto', 'cg', 'gmres', 'triangular' or 'levinson', got {other:?}"
            )))
        }
    };
    let preconditioner = preconditioner.value()?;
    let x0 = match x0 {
        Some(x) if !x.is_none() => {
            let v = vector_arg(py, x, "x0")?;
            Some(v)
        }
        _ => None,
    };
    let opts = ToeplitzSolveOptions {
        method,
        preconditioner,
        rtol,
        maxiter,
        restart,
        x0,
    };
    // A real T and a real b: Toeplitz::solve_info of f64 (real arithmetic, but for the
    // cases of its docs) and x is float64; otherwise complex, complex128.
    let real_b = real_input_for(py, t.is_real(), b, None)?;
    // Ok: the float64 b of the real solve; Err: the complex128 b of the complex one.
    let rhs = match real_b {
        Some(a) => Ok(a),
        None => Err(complex_array(py, b, "b")?),
    };
    let shape: Vec<usize> = match &rhs {
        Ok(a) => a.shape().to_vec(),
        Err(a) => a.shape().to_vec(),
    };
    let cols = match shape.as_slice() {
        [k] if *k == n => 1,
        [k, m] if *k == n => *m,
        _ => {
            return Err(PyValueError::new_err(format!(
                "solve: b must have shape (N,) or (N, K) with N = {n}, got shape {}",
                tuple_str(&shape)
            )))
        }
    };
    let (arr, infos) = match rhs {
        Ok(a) => {
            // Row-major (logical order, whatever the strides).
            let bv: Vec<f64> = a.readonly().as_array().iter().copied().collect();
            let run = || {
                solve_columns(
                    &bv,
                    n,
                    cols,
                    full_output,
                    method,
                    |col| t.solve_info(col, &opts),
                    |col| t.solve(col, &opts),
                )
            };
            let (x, infos) = if n >= 4096 { py.detach(run)? } else { run()? };
            let arr = numpy::PyArray1::from_vec(py, x)
                .reshape(shape.clone())?
                .into_any();
            (arr, infos)
        }
        Err(ba) => {
            let bv = ba.to_vec()?;
            let run = || {
                solve_columns(
                    &bv,
                    n,
                    cols,
                    full_output,
                    method,
                    |col| t.solve_info(col, &opts),
                    |col| t.solve(col, &opts),
                )
            };
            let (x, infos) = if n >= 4096 { py.detach(run)? } else { run()? };
            let arr = new_array(py, &shape)?;
            // SAFETY: the array was just created and not yet handed to Python.
            unsafe { arr.as_slice_mut()? }.copy_from_slice(&x);
            (arr.into_any(), infos)
        }
    };
    if !full_output {
        return Ok(arr);
    }
    let dicts: Vec<Bound<'py, PyDict>> = infos
        .iter()
        .map(|i| info_dict(py, i))
        .collect::<PyResult<_>>()?;
    let info = if shape.len() == 1 {
        dicts[0].clone().into_any()
    } else {
        pyo3::types::PyList::new(py, dicts)?.into_any()
    };
    Ok(PyTuple::new(py, [arr, info])?.into_any())
}

/// The solve of every column of the row-major n×cols b: `info` (full_output) or `solve` per
/// column, the columns gathered back into row-major x, and their infos.
#[allow(clippy::type_complexity)]
fn solve_columns<S: Copy + Default>(
    b: &[S],
    n: usize,
    cols: usize,
    full_output: bool,
    method: Method,
    info: impl Fn(&[S]) -> Result<(Vec<S>, SolveInfo), crate::Error>,
    solve: impl Fn(&[S]) -> Result<Vec<S>, crate::Error>,
) -> Result<(Vec<S>, Vec<SolveInfo>), crate::Error> {
    let mut x = vec![S::default(); b.len()];
    let mut infos = Vec::with_capacity(cols);
    let mut col = vec![S::default(); n];
    for j in 0..cols {
        for i in 0..n {
            col[i] = b[i * cols + j];
        }
        let (xj, i) = if full_output {
            info(&col)?
        } else {
            (
                solve(&col)?,
                SolveInfo {
                    method,
                    iterations: 0,
                    residual: 0.0,
                    converged: true,
                },
            )
        };
        for i in 0..n {
            x[i * cols + j] = xj[i];
        }
        infos.push(i);
    }
    Ok((x, infos))
}

/// `preconditioner` as passed: "strang", "optimal", None or a LambdaCirculant.
pub(crate) enum PrecArg<'py> {
    Given(Bound<'py, PyAny>),
    Default,
}

impl<'a, 'py> FromPyObject<'a, 'py> for PrecArg<'py> {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(PrecArg::Given(obj.to_owned()))
    }
}

impl PrecArg<'_> {
    fn value(self) -> PyResult<Preconditioner> {
        let obj = match self {
            PrecArg::Default => return Ok(Preconditioner::Strang),
            PrecArg::Given(o) => o,
        };
        if obj.is_none() {
            return Ok(Preconditioner::None);
        }
        if let Ok(s) = obj.extract::<String>() {
            return match s.as_str() {
                "strang" => Ok(Preconditioner::Strang),
                "optimal" => Ok(Preconditioner::Optimal),
                other => Err(PyValueError::new_err(format!(
                    "preconditioner must be 'strang', 'optimal', None or a LambdaCirculant, got {other:?}"
                ))),
            };
        }
        match obj.cast::<super::operator::PyLambdaCirculant>() {
            Ok(p) => Ok(Preconditioner::Given(Box::new((*p.get().inner).clone()))),
            Err(_) => Err(PyTypeError::new_err(format!(
                "preconditioner must be 'strang', 'optimal', None or a LambdaCirculant, got {}",
                short_str(&obj)
            ))),
        }
    }
}

fn info_dict<'py>(py: Python<'py>, i: &SolveInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let m = match i.method {
        Method::Auto => "auto",
        Method::Cg => "cg",
        Method::Gmres => "gmres",
        Method::Triangular => "triangular",
        Method::Levinson => "levinson",
    };
    d.set_item("method", m)?;
    d.set_item("iterations", i.iterations)?;
    d.set_item("residual", i.residual)?;
    d.set_item("converged", i.converged)?;
    Ok(d)
}
