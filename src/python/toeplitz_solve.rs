//! `Toeplitz.solve`: the arguments (method, preconditioner or M, tolerances, x0, b's shape
//! and field) converted, every column of b solved by `crate::toeplitz`, and the result as
//! numpy's array or a `lambdacirc.SolveResult`.

use super::args::short_str;
use super::choices::{method_name, MethodArg, PrecName};
use super::convert::{complex_array, new_array, tuple_str, vector_arg};
use super::products::real_input_for;
use crate::operator::Op;
use crate::solve::linop::{LinearOperator, Precond};
use crate::solve::Scalar;
use crate::toeplitz::{Method, Preconditioner, SolveInfo, Toeplitz, ToeplitzSolveOptions};
use num_complex::Complex64;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

type C = Complex64;

/// The keyword arguments of `Toeplitz.solve` (its docstring states the rules).
pub(super) struct SolveArgs<'py> {
    pub m: Option<Bound<'py, PyAny>>,
    pub preconditioner: PrecArg<'py>,
    pub method: MethodArg,
    pub rtol: f64,
    pub atol: f64,
    pub maxiter: Option<usize>,
    pub restart: usize,
    pub x0: Option<Bound<'py, PyAny>>,
    pub check: bool,
    pub full_output: bool,
}

/// The body of `Toeplitz.solve`.
pub(super) fn solve<'py>(
    t: &Toeplitz,
    py: Python<'py>,
    b: &Bound<'py, PyAny>,
    args: SolveArgs<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    let n = t.n();
    let given = matches!(args.preconditioner, PrecArg::Given(_));
    let preconditioner = match check_atol_and_m(py, args.atol, args.m.as_ref(), given, n)? {
        Some(m) => Preconditioner::Inverse(m),
        None => args.preconditioner.value()?,
    };
    let method: Method = args.method.into();
    let x0 = match &args.x0 {
        Some(x) => Some(vector_arg(py, x, "x0")?),
        None => None,
    };
    // scipy's maxiter: GMRES counts restart cycles, the core Krylov steps.
    let restart = args.restart.max(1);
    let gmres = method == Method::Gmres
        || (method == Method::Auto
            && !(t.is_lower_triangular() || t.is_upper_triangular() || t.is_hermitian()));
    let maxiter = match args.maxiter {
        Some(m) if gmres => Some(m.saturating_mul(restart)),
        m => m,
    };
    let opts = ToeplitzSolveOptions {
        method,
        preconditioner,
        rtol: args.rtol,
        maxiter,
        restart,
        x0,
    };
    // The result-dtype rule of every product and solve (`real_input_for`): a real T and a
    // real b solve in real arithmetic (Toeplitz::solve_real_info) and x is float64;
    // otherwise complex, complex128.
    let rhs = match real_input_for(py, t.is_real(), b, None)? {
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
    let atol = args.atol;
    let (arr, infos) = match rhs {
        Ok(a) => {
            // Row-major (logical order, whatever the strides).
            let bv: Vec<f64> = a.readonly().as_array().iter().copied().collect();
            let run = || solve_columns(&bv, n, cols, &opts, atol, |col, o| t.solve_info(col, o));
            let (x, infos) = if n >= 4096 { py.detach(run)? } else { run()? };
            let arr = numpy::PyArray1::from_vec(py, x)
                .reshape(shape.clone())?
                .into_any();
            (arr, infos)
        }
        Err(ba) => {
            let bv = ba.to_vec()?;
            let run = || solve_columns(&bv, n, cols, &opts, atol, |col, o| t.solve_info(col, o));
            let (x, infos) = if n >= 4096 { py.detach(run)? } else { run()? };
            let arr = new_array(py, &shape)?;
            // SAFETY: the array was just created and not yet handed to Python.
            unsafe { arr.as_slice_mut()? }.copy_from_slice(&x);
            (arr.into_any(), infos)
        }
    };
    let outcomes: Vec<ColumnOutcome> = infos
        .iter()
        .map(|i| ColumnOutcome {
            method: method_name(i.method),
            iterations: i.iterations,
            residual: i.residual,
            converged: i.converged,
        })
        .collect();
    let flags = ResultFlags {
        single: shape.len() == 1,
        check: args.check,
        full_output: args.full_output,
        rtol: args.rtol,
        atol,
        default_method: method_name(method),
    };
    finish(py, arr, &outcomes, &flags, "the Toeplitz")
}

/// One column's outcome of an iterative solve, as `lambdacirc.SolveResult` reports it.
pub(super) struct ColumnOutcome {
    pub method: &'static str,
    pub iterations: usize,
    pub residual: f64,
    pub converged: bool,
}

/// How a solve reports: one vector (scalars in the result) or columns (arrays), `check=`,
/// `full_output=`, the tolerances for the error, the method named when nothing ran.
pub(super) struct ResultFlags {
    pub single: bool,
    pub check: bool,
    pub full_output: bool,
    pub rtol: f64,
    pub atol: f64,
    pub default_method: &'static str,
}

/// The end of every iterative solve of the bindings: with `check`, the LinAlgError of the
/// first column that did not converge ("`what` cg solve of column j", the iterations and
/// residual reached); then x, or the `lambdacirc.SolveResult` with `full_output`.
pub(super) fn finish<'py>(
    py: Python<'py>,
    arr: Bound<'py, PyAny>,
    outcomes: &[ColumnOutcome],
    flags: &ResultFlags,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let result = py.import("lambdacirc._result")?;
    let converged = outcomes.iter().all(|i| i.converged);
    if flags.check && !converged {
        let (j, i) = outcomes
            .iter()
            .enumerate()
            .find(|(_, i)| !i.converged)
            .expect("some column did not converge");
        let what = if outcomes.len() == 1 {
            format!("{what} {} solve", i.method)
        } else {
            format!("{what} {} solve of column {j}", i.method)
        };
        let err = result.getattr("not_converged")?.call1((
            what,
            i.iterations,
            i.residual,
            flags.rtol,
            flags.atol,
            "preconditioner",
        ))?;
        return Err(PyErr::from_value(err));
    }
    if !flags.full_output {
        return Ok(arr);
    }
    let kw = PyDict::new(py);
    kw.set_item("x", &arr)?;
    kw.set_item("converged", converged)?;
    let np = py.import("numpy")?;
    if flags.single {
        kw.set_item("iterations", outcomes[0].iterations)?;
        kw.set_item("residual", outcomes[0].residual)?;
    } else {
        let its: Vec<i64> = outcomes.iter().map(|i| i.iterations as i64).collect();
        let res: Vec<f64> = outcomes.iter().map(|i| i.residual).collect();
        kw.set_item("iterations", numpy::PyArray1::from_vec(py, its))?;
        kw.set_item("residual", numpy::PyArray1::from_vec(py, res))?;
    }
    // The core's solvers keep no residual history.
    kw.set_item(
        "residuals",
        np.call_method1("zeros", (0, np.getattr("float64")?))?,
    )?;
    let ran = outcomes.first().map_or(flags.default_method, |i| i.method);
    kw.set_item("method", ran)?;
    result.getattr("SolveResult")?.call((), Some(&kw))
}

/// The atol check and the M-or-preconditioner rule of every binding's solve: M given (an
/// approximation of T⁻¹ for n unknowns) as an operator, or None.
pub(super) fn check_atol_and_m<'py>(
    py: Python<'py>,
    atol: f64,
    m: Option<&Bound<'py, PyAny>>,
    preconditioner_given: bool,
    n: usize,
) -> PyResult<Option<Arc<PyInverse>>> {
    if !(atol.is_finite() && atol >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "atol must be finite and ≥ 0, got {atol}"
        )));
    }
    match m.filter(|m| !m.is_none()) {
        Some(_) if preconditioner_given => Err(PyValueError::new_err(
            "give M (an approximation of T⁻¹, applied as is) or preconditioner (an \
             approximation of T, inverted), not both",
        )),
        Some(m) => Ok(Some(Arc::new(PyInverse::new(py, m, n)?))),
        None => Ok(None),
    }
}

/// The solve of every column of the row-major n×cols b by `info`, each with the target
/// ‖b − Tx‖ ≤ max(rtol·‖b‖, atol) as the core's relative one, rtol' = max(rtol, atol/‖b‖);
/// the columns gathered back into row-major x, and their infos.
fn solve_columns<S: Scalar>(
    b: &[S],
    n: usize,
    cols: usize,
    opts: &ToeplitzSolveOptions,
    atol: f64,
    info: impl Fn(&[S], &ToeplitzSolveOptions) -> Result<(Vec<S>, SolveInfo), crate::Error>,
) -> Result<(Vec<S>, Vec<SolveInfo>), crate::Error> {
    let mut x = vec![S::ZERO; b.len()];
    let mut infos = Vec::with_capacity(cols);
    let mut col = vec![S::ZERO; n];
    let mut own = None;
    for j in 0..cols {
        for i in 0..n {
            col[i] = b[i * cols + j];
        }
        let norm = S::norm2(&col);
        let o = if atol > 0.0 && norm > 0.0 {
            // atol/‖b‖ = ∞ (‖b‖ subnormal): every residual meets it; the core takes a
            // finite rtol.
            let r = opts.rtol.max(atol / norm).min(f64::MAX);
            let o = own.get_or_insert_with(|| opts.clone());
            o.rtol = r;
            &*o
        } else {
            opts
        };
        let (xj, i) = info(&col, o)?;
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
        if obj.is_instance_of::<pyo3::types::PyString>() {
            return Ok(match obj.extract::<PrecName>()? {
                PrecName::Strang => Preconditioner::Strang,
                PrecName::Optimal => Preconditioner::Optimal,
            });
        }
        match obj.cast::<super::operator::PyLambdaCirculant>() {
            Ok(p) => Ok(Preconditioner::Given(Box::new((*p.get().inner).clone()))),
            Err(_) => Err(PyTypeError::new_err(format!(
                "preconditioner must be 'strang', 'optimal', None or a LambdaCirculant \
                 (for an operator approximating T⁻¹ use M=), got {}",
                short_str(&obj)
            ))),
        }
    }
}

/// scipy's `M` of `Toeplitz.solve`: any operator scipy.sparse.linalg.aslinearoperator
/// takes, applied by its `matvec` (with the GIL, which the solve otherwise releases).
#[derive(Debug)]
pub(super) struct PyInverse {
    op: Py<PyAny>,
    n: usize,
    real: bool,
}

impl PyInverse {
    /// `m` as a scipy LinearOperator of shape (n, n) (TypeError for what scipy refuses,
    /// ValueError for another shape).
    pub(super) fn new(py: Python<'_>, m: &Bound<'_, PyAny>, n: usize) -> PyResult<Self> {
        let lin = py
            .import("scipy.sparse.linalg")
            .map_err(|e| {
                pyo3::exceptions::PyImportError::new_err(format!(
                    "M= needs scipy (pip install scipy): {e}"
                ))
            })?
            .call_method1("aslinearoperator", (m,))
            .map_err(|e| {
                PyTypeError::new_err(format!(
                    "M must be an operator approximating T⁻¹ that \
                     scipy.sparse.linalg.aslinearoperator takes (a matrix or a \
                     LinearOperator), got {} ({e})",
                    short_str(m)
                ))
            })?;
        let shape: (usize, usize) = lin.getattr("shape")?.extract()?;
        if shape != (n, n) {
            return Err(PyValueError::new_err(format!(
                "M has shape ({}, {}), but T has N = {n} (M approximates T⁻¹: ({n}, {n}))",
                shape.0, shape.1
            )));
        }
        let kind: String = lin.getattr("dtype")?.getattr("kind")?.extract()?;
        Ok(Self {
            op: lin.unbind(),
            n,
            real: kind != "c",
        })
    }

    /// y = M x in the field S: x handed to `matvec` as float64 or complex128, the result
    /// read back (an error for a result of another length, a complex result in a real
    /// solve, or a NaN/∞).
    fn matvec<S: Scalar>(&self, x: &[S], y: &mut [S]) -> crate::Result<()> {
        let failed = |e: PyErr| crate::Error::InvalidArgument(format!("M's matvec failed: {e}"));
        // The field: f64 keeps no imaginary part.
        let real_field = S::from_complex(C::new(0.0, 1.0)).im() == 0.0;
        Python::attach(|py| -> crate::Result<()> {
            let xs: Vec<C> = x.iter().map(|v| v.to_complex()).collect();
            let arg = numpy::PyArray1::from_vec(py, xs).into_any();
            let arg = if real_field {
                arg.getattr("real").map_err(failed)?
            } else {
                arg
            };
            let r = self
                .op
                .bind(py)
                .call_method1("matvec", (arg,))
                .map_err(failed)?;
            let r = py
                .import("numpy")
                .and_then(|np| np.call_method1("asarray", (r, "complex128")))
                .and_then(|a| a.call_method1("reshape", (-1,)))
                .map_err(failed)?;
            let r = r
                .cast_into::<PyArrayDyn<C>>()
                .map_err(|e| failed(e.into()))?;
            let v = r.to_vec().map_err(|e| failed(e.into()))?;
            if v.len() != self.n {
                return Err(crate::Error::InvalidArgument(format!(
                    "M's matvec returned {} entries, but T has N = {}",
                    v.len(),
                    self.n
                )));
            }
            for (k, (yk, z)) in y.iter_mut().zip(&v).enumerate() {
                if !(z.re.is_finite() && z.im.is_finite()) {
                    return Err(crate::Error::NonFinite {
                        what: "M's matvec",
                        index: k,
                    });
                }
                if real_field && z.im != 0.0 {
                    return Err(crate::Error::InvalidArgument(
                        "M's matvec returned complex values for a real operator".into(),
                    ));
                }
                *yk = S::from_complex(*z);
            }
            Ok(())
        })
    }
}

impl<S: Scalar> LinearOperator<S> for PyInverse {
    fn nrows(&self) -> usize {
        self.n
    }
    fn ncols(&self) -> usize {
        self.n
    }
    fn is_real(&self) -> bool {
        self.real
    }
    fn scratch_len(&self) -> usize {
        0
    }
    fn apply_with_scratch(&self, x: &[S], y: &mut [S], _: &mut [C], op: Op) -> crate::Result<()> {
        if op != Op::Plain {
            return Err(crate::Error::InvalidArgument(
                "M is applied only as M x".into(),
            ));
        }
        self.matvec(x, y)
    }
}

impl<S: Scalar> Precond<S> for PyInverse {}
