//! The `LambdaCirculant` Python class and the array conversions shared by the bindings.
//!
//! This layer converts and reports errors; every computation is a call into the Rust core.
//! Arrays: a C-contiguous complex128 input is read in place (zero-copy); anything else that
//! numpy can read as a numeric array (real, integer, float32, non-contiguous) is converted
//! once. Products act on the last axis, so x of shape (..., N) is a batch. The GIL is
//! released while the core runs whenever the work reaches [`DETACH_MIN`] points (for
//! smaller products releasing and re-taking it costs more than the product).
//!
//! Thread safety: an array that a call reads or writes with the GIL released is registered
//! with rust-numpy's borrow tracking for the duration, so another call that would write it,
//! or read what it writes, raises `ValueError` instead of racing (see [`Input`]).

use crate::error::Error;
use crate::operator::{LambdaCirculant, Op};
use crate::solve::{Singular, SolveOptions};
use num_complex::Complex64;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyString, PyTuple};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

type C = Complex64;

/// Products of at least this many points release the GIL.
const DETACH_MIN: usize = 4096;

/// The number of calls now writing a caller's `out` with the GIL released (see [`Input`]).
static DETACHED_WRITERS: AtomicUsize = AtomicUsize::new(0);

/// Counts one call in [`DETACHED_WRITERS`] while it lives. Created and dropped with the GIL
/// held, around the stretch in which the call releases it.
struct DetachedWrite;

impl DetachedWrite {
    fn start() -> Self {
        DETACHED_WRITERS.fetch_add(1, Ordering::SeqCst);
        DetachedWrite
    }
}

impl Drop for DetachedWrite {
    fn drop(&mut self) {
        DETACHED_WRITERS.fetch_sub(1, Ordering::SeqCst);
    }
}

/// The one mapping of the core's errors to Python exceptions: `Singular`, `NotConverged` →
/// `numpy.linalg.LinAlgError`, `TooLarge` → `MemoryError`, the rest → `ValueError`.
pub(crate) fn to_pyerr(py: Python<'_>, e: Error) -> PyErr {
    if let Error::Singular { .. } | Error::NotConverged { .. } = e {
        if let Ok(cls) = py
            .import("numpy.linalg")
            .and_then(|m| m.getattr("LinAlgError"))
        {
            return PyErr::from_value(
                cls.call1((e.to_string(),))
                    .unwrap_or_else(|err| err.into_value(py).into_bound(py).into_any()),
            );
        }
    }
    match e {
        Error::TooLarge { .. } => pyo3::exceptions::PyMemoryError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn asarray_fn(py: Python<'_>) -> PyResult<&Bound<'_, PyAny>> {
    static F: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    F.get_or_try_init(py, || {
        Ok::<_, PyErr>(py.import("numpy")?.getattr("asarray")?.unbind())
    })
    .map(|f| f.bind(py))
}

/// A C-contiguous complex128 array to be read, `obj` itself when it already is one
/// (zero-copy), else numpy's conversion of it.
///
/// Its entries are reached only through [`Input::read`], which registers the array with
/// rust-numpy's borrow tracking unless the read cannot race with any call of this module:
/// the array has fewer than [`DETACH_MIN`] entries (so the call holds the GIL throughout)
/// and no call is writing an `out` with the GIL released (so every other call of this module
/// is waiting for the GIL). The registration is a hash-map insert and removal keyed by the
/// array's base; skipping it made `op @ x` at N = 64 take 0.82–0.85 of its time (λ = ±1,
/// interleaved rounds, four runs). Writers are always registered, and free-threaded builds
/// (no GIL) register every read.
pub(crate) struct Input<'py> {
    array: Bound<'py, PyArrayDyn<C>>,
    what: &'static str,
}

impl<'py> Input<'py> {
    /// The shape of the array.
    pub(crate) fn shape(&self) -> &[usize] {
        self.array.shape()
    }

    /// Whether a call on this input releases the GIL while it works: from [`DETACH_MIN`]
    /// entries. The one rule for [`map_last_axis_out`] and for [`read`](Self::read), whose
    /// unregistered reads rely on the GIL being held.
    fn detaches(&self) -> bool {
        self.array.len() >= DETACH_MIN
    }

    /// `f(entries)`. `f` must not run Python code or release the GIL unless
    /// [`detaches`](Self::detaches) (an unregistered read relies on the GIL being held from
    /// the check to the end of `f`).
    pub(crate) fn read<R>(&self, f: impl FnOnce(&[C]) -> R) -> PyResult<R> {
        let unraced = !self.detaches()
            && !cfg!(Py_GIL_DISABLED)
            && DETACHED_WRITERS.load(Ordering::SeqCst) == 0;
        if unraced {
            // SAFETY: the array is C-contiguous. Every call of this module that writes an
            // array either holds the GIL or is counted in DETACHED_WRITERS, which is zero;
            // this thread holds the GIL until `f` returns (it runs no Python code and does not
            // release it), so no such call starts, and none writes the array meanwhile. Code
            // outside this module that writes numpy arrays without the GIL is not seen by
            // rust-numpy's tracking either.
            Ok(f(unsafe { self.array.as_slice()? }))
        } else {
            let r = self.array.try_readonly().map_err(|_| in_use(self.what))?;
            Ok(f(r.as_slice()?))
        }
    }

    /// The entries, copied.
    pub(crate) fn to_vec(&self) -> PyResult<Vec<C>> {
        self.read(<[C]>::to_vec)
    }
}

/// The bytes a C-contiguous array's entries occupy (exactly the memory it covers).
fn byte_span(a: &Bound<'_, PyArrayDyn<C>>) -> std::ops::Range<usize> {
    let start = a.data() as usize;
    start..start + a.len() * std::mem::size_of::<C>()
}

/// `obj` as an [`Input`] named `what` in error messages.
pub(crate) fn complex_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    what: &'static str,
) -> PyResult<Input<'py>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<C>>() {
        if a.is_c_contiguous() {
            return Ok(Input {
                array: a.clone(),
                what,
            });
        }
    }
    if obj.is_none()
        || obj.is_instance_of::<PyString>()
        || obj.is_instance_of::<pyo3::types::PyBytes>()
    {
        return Err(PyTypeError::new_err(format!(
            "{what} must be a numeric array-like, got {}",
            obj.get_type().name()?
        )));
    }
    let np = asarray_fn(py)?;
    let raw = np.call1((obj,)).map_err(|e| {
        PyTypeError::new_err(format!("{what} could not be read as a numeric array: {e}"))
    })?;
    let kind: String = raw.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f" | "c") {
        return Err(PyTypeError::new_err(format!(
            "{what} must hold numbers, got an array of dtype {}",
            raw.getattr("dtype")?.str()?
        )));
    }
    let kw = PyDict::new(py);
    kw.set_item("dtype", "complex128")?;
    kw.set_item("order", "C")?;
    let conv = np.call((raw,), Some(&kw))?;
    Ok(Input {
        array: conv.cast_into::<PyArrayDyn<C>>()?,
        what,
    })
}

/// The error for an input that a call running in another thread (with the GIL released) is
/// writing: it is, or shares memory with, that call's `out`.
fn in_use(what: &str) -> PyErr {
    PyValueError::new_err(format!(
        "{what} is being written by another call: it is, or shares memory with, the out array \
         of a product running in another thread"
    ))
}

fn lambda_arg(obj: &Bound<'_, PyAny>) -> PyResult<C> {
    if obj.is_none() || obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "lam must be a number, got {}",
            obj.get_type().name()?
        )));
    }
    obj.extract::<C>().map_err(|_| {
        PyTypeError::new_err(format!(
            "lam must be a complex number, got {}",
            obj.get_type()
                .name()
                .map(|s| s.to_string())
                .unwrap_or_default()
        ))
    })
}

/// A 1-D complex vector of length ≥ 1 from `obj` (for first rows/columns).
pub(crate) fn vector_arg(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    what: &'static str,
) -> PyResult<Vec<C>> {
    let a = complex_array(py, obj, what)?;
    if a.shape().len() != 1 {
        return Err(PyValueError::new_err(format!(
            "{what} must be 1-D, got an array of shape {:?}",
            a.shape()
        )));
    }
    a.to_vec()
}

/// A new array of x's shape filled by `f(input, output)`, with the GIL released for large
/// work; see [`map_last_axis_out`].
pub(crate) fn map_last_axis<'py, F>(
    py: Python<'py>,
    x: &Input<'py>,
    n: usize,
    f: F,
) -> PyResult<Bound<'py, PyArrayDyn<C>>>
where
    F: FnOnce(&[C], &mut [C]) -> Result<(), Error> + Send,
{
    map_last_axis_out(py, x, n, None, f)
}

/// `f(input, output)` over x of shape (..., n), into the caller's `out` when given (a
/// C-contiguous, writeable complex128 array of x's shape that does not share memory with x)
/// or into a new array. The GIL is released when the work reaches [`DETACH_MIN`] points.
pub(crate) fn map_last_axis_out<'py, F>(
    py: Python<'py>,
    x: &Input<'py>,
    n: usize,
    out: Option<&Bound<'py, PyAny>>,
    f: F,
) -> PyResult<Bound<'py, PyArrayDyn<C>>>
where
    F: FnOnce(&[C], &mut [C]) -> Result<(), Error> + Send,
{
    let (shape, what) = (x.shape(), x.what);
    match shape.last() {
        None => {
            return Err(PyValueError::new_err(format!(
                "{what} must have at least one axis (of length {n}), got a scalar"
            )))
        }
        Some(&last) if last != n => {
            return Err(PyValueError::new_err(format!(
            "{what} has last axis of length {last}, but the operator has N = {n} (shape {shape:?})"
        )))
        }
        _ => {}
    }
    let given = out.filter(|o| !o.is_none());
    let arr = match given {
        // SAFETY: `new` leaves the entries uninitialised; `f` writes every one before the
        // array is returned (on an error the array is dropped unread).
        None => unsafe { PyArrayDyn::<C>::new(py, shape, false) },
        Some(o) => {
            let arr = o.cast::<PyArrayDyn<C>>().map_err(|_| {
                PyTypeError::new_err("out must be a numpy array of dtype complex128")
            })?;
            if arr.shape() != shape {
                return Err(PyValueError::new_err(format!(
                    "out has shape {:?}, but the result has shape {shape:?}",
                    arr.shape()
                )));
            }
            if !arr.is_c_contiguous() {
                return Err(PyValueError::new_err("out must be C-contiguous"));
            }
            let (o, i) = (byte_span(arr), byte_span(&x.array));
            if o.start < i.end && i.start < o.end {
                return Err(PyValueError::new_err(format!(
                    "out shares memory with the input {what}"
                )));
            }
            arr.clone()
        }
    };
    let detach = x.detaches();
    let r = {
        let mut guard = None;
        let ys = match given {
            // SAFETY: the array was created above and not yet handed to Python, so nothing
            // else can read or write it (rust-numpy's borrow tracking would cost ~0.1 µs).
            None => unsafe { arr.as_slice_mut()? },
            Some(_) => guard
                .insert(arr.try_readwrite().map_err(|_| {
                    PyValueError::new_err(
                        "out must be writeable and not in use: a call running in another \
                         thread reads or writes it",
                    )
                })?)
                .as_slice_mut()?,
        };
        // A caller's `out` written with the GIL released is counted, so that no read of a
        // small array goes unregistered meanwhile (see `Input`).
        let _counted = (detach && given.is_some()).then(DetachedWrite::start);
        x.read(|xs| {
            if detach {
                py.detach(|| f(xs, ys))
            } else {
                f(xs, ys)
            }
        })?
    };
    r.map_err(|e| to_pyerr(py, e))?;
    Ok(arr)
}

/// λ-circulant matrix Φ: first row m, each later row shifted right, wrapped entries × λ.
///
/// ``Φ[j, k] = m[(k - j) % N] * (lam if k < j else 1)``. Build with
/// ``LambdaCirculant(m, lam=1.0)``; see the package docs for conventions.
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

    /// Φx, Φᵀx or Φᴴx along the last axis of x.
    fn product<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
        which: Op,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let xa = complex_array(py, x, "x")?;
        let op = &*self.inner;
        map_last_axis_out(py, &xa, op.n(), out, |x, y| op.batch(x, y, which))
    }

    fn other_op(other: &Bound<'_, PyAny>) -> Option<Arc<LambdaCirculant>> {
        other
            .cast::<PyLambdaCirculant>()
            .ok()
            .map(|o| o.get().inner.clone())
    }
}

/// `lam` as passed (so that an explicit `lam=None` is an error, not the default 1).
pub(crate) enum LamArg<'py> {
    Given(Bound<'py, PyAny>),
    Default,
}

impl<'a, 'py> FromPyObject<'a, 'py> for LamArg<'py> {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(LamArg::Given(obj.to_owned()))
    }
}

impl LamArg<'_> {
    /// λ as a complex number (1 when not given).
    fn value(self) -> PyResult<C> {
        match self {
            LamArg::Given(l) => lambda_arg(&l),
            LamArg::Default => Ok(C::new(1.0, 0.0)),
        }
    }
}

#[allow(non_upper_case_globals)]
const LamDefault: LamArg<'static> = LamArg::Default;

fn scalar_arg(obj: &Bound<'_, PyAny>) -> Option<C> {
    if obj.is_instance_of::<PyString>() || obj.is_none() {
        return None;
    }
    obj.extract::<C>().ok()
}

#[pymethods]
impl PyLambdaCirculant {
    #[new]
    #[pyo3(signature = (m, lam = LamDefault))]
    fn py_new(py: Python<'_>, m: &Bound<'_, PyAny>, lam: LamArg<'_>) -> PyResult<Self> {
        let row = vector_arg(py, m, "m")?;
        let lam = lam.value()?;
        LambdaCirculant::new(row, lam)
            .map(Self::wrap)
            .map_err(|e| to_pyerr(py, e))
    }

    /// The column-convention operator Ψ[j,k] = c[(j-k) % N] * (lam if j < k else 1), i.e.
    /// Φ(c, lam)ᵀ — the α-circulant of parallel-in-time preconditioners (λ ≠ 0).
    #[staticmethod]
    #[pyo3(signature = (c, lam = LamDefault))]
    fn from_first_column(py: Python<'_>, c: &Bound<'_, PyAny>, lam: LamArg<'_>) -> PyResult<Self> {
        let col = vector_arg(py, c, "c")?;
        let lam = lam.value()?;
        LambdaCirculant::from_first_column(col, lam)
            .map(Self::wrap)
            .map_err(|e| to_pyerr(py, e))
    }

    /// numpy defers `x @ op` to ``__rmatmul__`` (and ufuncs to us) when this is None.
    #[classattr]
    fn __array_ufunc__(py: Python<'_>) -> Py<PyAny> {
        py.None()
    }

    /// The size N.
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }

    /// (N, N), as for a matrix or scipy LinearOperator.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.inner.n(), self.inner.n())
    }

    /// numpy.dtype('complex128').
    #[getter]
    fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("numpy")?.getattr("dtype")?.call1(("complex128",))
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
    fn first_row<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<C>> {
        PyArray1::from_slice(py, self.inner.first_row())
    }

    /// The first column (m_0, λ m_{N-1}, …, λ m_1).
    #[getter]
    fn first_column<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<C>> {
        PyArray1::from_vec(py, self.inner.first_column())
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
    fn eigenvalues<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<C>> {
        PyArray1::from_slice(py, self.inner.eigenvalues())
    }

    /// The dense N×N matrix (O(N²) memory).
    fn to_dense<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.n();
        let d = self.inner.to_dense();
        // nalgebra is column-major: transpose into row-major order.
        let v: Vec<C> = (0..n * n).map(|i| d[(i / n, i % n)]).collect();
        Ok(PyArray1::from_vec(py, v).reshape([n, n])?.into_any())
    }

    /// Φx along the last axis of x (into `out` when given: complex128, C-contiguous, x's shape,
    /// not overlapping x).
    #[pyo3(signature = (x, out = None))]
    fn matvec<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        self.product(py, x, out, Op::N)
    }

    /// Φᴴx (the adjoint) along the last axis of x (`out` as for `matvec`).
    #[pyo3(signature = (x, out = None))]
    fn rmatvec<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        self.product(py, x, out, Op::H)
    }

    /// Φᵀx along the last axis of x (`out` as for `matvec`).
    #[pyo3(signature = (x, out = None))]
    fn tmatvec<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        self.product(py, x, out, Op::T)
    }

    /// Φ(matrix) when other is an array (…, N); the product in the algebra when other is a
    /// LambdaCirculant.
    fn __matmul__<'py>(
        &self,
        py: Python<'py>,
        other: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if let Some(o) = Self::other_op(other) {
            let p = self.inner.product(&o).map_err(|e| to_pyerr(py, e))?;
            return Ok(Bound::new(py, Self::wrap(p))?.into_any());
        }
        Ok(self.matvec(py, other, None)?.into_any())
    }

    /// x @ Φ: the row vector xᵀΦ, i.e. Φᵀx along the last axis.
    fn __rmatmul__<'py>(
        &self,
        py: Python<'py>,
        other: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(self.tmatvec(py, other, None)?.into_any())
    }

    /// Φᵀ as a LambdaCirculant: for λ ≠ 0 it is the (1/λ)-circulant with first row
    /// (m_0, λm_{N−1}, …, λm_1). λ = 0 raises ValueError (use tmatvec or x @ op).
    #[getter(T)]
    fn transpose(&self, py: Python<'_>) -> PyResult<Self> {
        self.inner
            .transpose()
            .map(Self::wrap)
            .map_err(|e| to_pyerr(py, e))
    }

    /// Φᴴ as a LambdaCirculant (λ ≠ 0; use rmatvec for λ = 0).
    #[getter(H)]
    fn adjoint(&self, py: Python<'_>) -> PyResult<Self> {
        self.inner
            .adjoint()
            .map(Self::wrap)
            .map_err(|e| to_pyerr(py, e))
    }

    /// x with Φx = b along the last axis. singular="raise" (numpy.linalg.LinAlgError) or
    /// "lstsq" (modal pseudo-inverse); rtol: relative singularity tolerance (default N·ε).
    #[pyo3(signature = (b, singular = "raise", rtol = None))]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        b: &Bound<'py, PyAny>,
        singular: &str,
        rtol: Option<f64>,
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
        let opts = SolveOptions { singular, rtol };
        let ba = complex_array(py, b, "b")?;
        let op = &*self.inner;
        map_last_axis(py, &ba, op.n(), |b, x| {
            let r = op.solve_batch(b, opts)?;
            x.copy_from_slice(&r);
            Ok(())
        })
    }

    /// Φ⁻¹ as a LambdaCirculant (LinAlgError if singular).
    fn inv(&self, py: Python<'_>) -> PyResult<Self> {
        self.inner
            .inverse()
            .map(Self::wrap)
            .map_err(|e| to_pyerr(py, e))
    }

    fn __add__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match Self::other_op(other) {
            Some(o) => Ok(Bound::new(
                py,
                Self::wrap(self.inner.sum(&o).map_err(|e| to_pyerr(py, e))?),
            )?
            .into_any()
            .unbind()),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __sub__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match Self::other_op(other) {
            Some(o) => Ok(Bound::new(
                py,
                Self::wrap(self.inner.difference(&o).map_err(|e| to_pyerr(py, e))?),
            )?
            .into_any()
            .unbind()),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __mul__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match scalar_arg(other) {
            Some(s) => Ok(Bound::new(
                py,
                Self::wrap(self.inner.scale(s).map_err(|e| to_pyerr(py, e))?),
            )?
            .into_any()
            .unbind()),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __rmul__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.__mul__(py, other)
    }

    fn __truediv__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match scalar_arg(other) {
            Some(s) if s != C::new(0.0, 0.0) => Ok(Bound::new(
                py,
                Self::wrap(
                    self.inner
                        .scale(C::new(1.0, 0.0) / s)
                        .map_err(|e| to_pyerr(py, e))?,
                ),
            )?
            .into_any()
            .unbind()),
            Some(_) => Err(PyValueError::new_err("division of an operator by zero")),
            None => Ok(py.NotImplemented()),
        }
    }

    fn __neg__(&self, py: Python<'_>) -> PyResult<Self> {
        self.inner
            .scale(C::new(-1.0, 0.0))
            .map(Self::wrap)
            .map_err(|e| to_pyerr(py, e))
    }

    fn __pos__(&self) -> Self {
        Self {
            inner: self.inner.clone(),
        }
    }

    fn __pow__(
        &self,
        py: Python<'_>,
        k: &Bound<'_, PyAny>,
        modulo: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        if modulo.is_some_and(|m| !m.is_none()) {
            return Err(PyTypeError::new_err(
                "pow() with a modulus is not defined for operators",
            ));
        }
        if k.is_instance_of::<pyo3::types::PyBool>() || !k.hasattr("__index__")? {
            return Err(PyTypeError::new_err(format!(
                "operator powers need an integer exponent, got {}",
                k.get_type().name()?
            )));
        }
        let k: i64 = k
            .call_method0("__index__")?
            .extract()
            .map_err(|_| PyValueError::new_err("the exponent does not fit in a 64-bit integer"))?;
        self.inner
            .powi(k)
            .map(Self::wrap)
            .map_err(|e| to_pyerr(py, e))
    }

    /// A scipy.sparse.linalg.LinearOperator for this Φ (needs scipy).
    fn aslinearoperator<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let la = py.import("scipy.sparse.linalg").map_err(|e| {
            pyo3::exceptions::PyImportError::new_err(format!(
                "aslinearoperator needs scipy (pip install scipy): {e}"
            ))
        })?;
        let kw = PyDict::new(py);
        let n = slf.get().inner.n();
        kw.set_item("shape", (n, n))?;
        let vec = py.eval(
            c"lambda f: (lambda x: f(x.reshape(-1)).reshape(x.shape))",
            None,
            None,
        )?;
        kw.set_item("matvec", vec.call1((slf.getattr("matvec")?,))?)?;
        kw.set_item("rmatvec", vec.call1((slf.getattr("rmatvec")?,))?)?;
        kw.set_item(
            "matmat",
            py.eval(c"lambda f: (lambda X: f(X.T).T)", None, None)?
                .call1((slf.getattr("matvec")?,))?,
        )?;
        kw.set_item(
            "rmatmat",
            py.eval(c"lambda f: (lambda X: f(X.T).T)", None, None)?
                .call1((slf.getattr("rmatvec")?,))?,
        )?;
        kw.set_item("dtype", "complex128")?;
        la.getattr("LinearOperator")?.call((), Some(&kw))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let cls = slf.get_type();
        let row = PyArray1::from_slice(py, slf.get().inner.first_row());
        let lam = slf.get().inner.lambda();
        PyTuple::new(
            py,
            [
                cls.into_any(),
                PyTuple::new(py, [row.into_any(), lam.into_pyobject(py)?.into_any()])?.into_any(),
            ],
        )
    }

    fn __repr__(&self) -> String {
        let row = self.inner.first_row();
        let fmt = |z: &C| format!("{}{:+}j", z.re, z.im);
        let shown: Vec<String> = if row.len() <= 8 {
            row.iter().map(fmt).collect()
        } else {
            let mut v: Vec<String> = row[..3].iter().map(fmt).collect();
            v.push("...".into());
            v.extend(row[row.len() - 3..].iter().map(fmt));
            v
        };
        let l = self.inner.lambda();
        format!(
            "LambdaCirculant(n={}, lam={}{:+}j, first_row=[{}])",
            row.len(),
            l.re,
            l.im,
            shown.join(", ")
        )
    }
}
