//! The `LambdaCirculant` Python class and the array conversions shared by the bindings.
//!
//! This layer converts and reports errors; every computation is a call into the Rust core.
//! Arrays: a C-contiguous complex128 input is read in place (zero-copy); anything else that
//! numpy can read as a numeric array (real, integer, float32, non-contiguous) is converted
//! once. `op @ x` follows numpy's matmul: Φ maps the vector x of shape (N,), and the columns
//! of x of shape (..., N, K) (axis −2); `x @ op` maps rows (the last axis). A product along
//! any other axis than the last ([`map_axis_out`]) copies blocks of the vectors into a
//! contiguous batch, runs the batch kernel, and copies the results back. The GIL is
//! released while the core runs whenever the work reaches [`DETACH_MIN`] points (for
//! smaller products releasing and re-taking it costs more than the product).
//!
//! Sizes: every buffer this layer allocates is reserved fallibly (a copy of an input, the
//! gather buffers) or created through numpy's allocator, so a request too large for memory
//! is a `MemoryError` naming its size, never an abort. A thread that ran a product along an
//! inner axis keeps its gather buffers (at most 4 MiB) for the next one.
//!
//! Thread safety: an array that a call reads or writes with the GIL released is registered
//! with rust-numpy's borrow tracking for the duration, so another call that would write it,
//! or read what it writes, raises `ValueError` instead of racing (see [`Input`]).

use crate::error::Error;
use crate::operator::{LambdaCirculant, Op};
use crate::solve::{Singular, SolveOptions};
use num_complex::Complex64;
use numpy::npyffi::{npy_intp, NpyTypes, PY_ARRAY_API};
use numpy::{Element, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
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

    /// The entries, copied into a vector reserved fallibly (`MemoryError` naming the size
    /// when it cannot be allocated).
    pub(crate) fn to_vec(&self) -> PyResult<Vec<C>> {
        let py = self.array.py();
        let mut v = crate::alloc::try_with_capacity(self.what, "", self.array.len())
            .map_err(|e| to_pyerr(py, e))?;
        self.read(|xs| v.extend_from_slice(xs))?;
        Ok(v)
    }
}

/// A new, uninitialised C-contiguous complex128 array of `shape`, allocated by numpy: a shape
/// too large for memory raises numpy's `MemoryError` ("Unable to allocate 4.00 TiB for an
/// array with shape …"), where `PyArrayDyn::new` would panic on the null pointer.
pub(crate) fn new_array<'py>(
    py: Python<'py>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    // numpy's NPY_MAXDIMS is 64; the shapes here are those of existing numpy arrays.
    let mut dims = [0 as npy_intp; 64];
    if shape.len() > dims.len() {
        return Err(PyValueError::new_err(format!(
            "an array of {} dimensions is more than numpy supports",
            shape.len()
        )));
    }
    for (d, &s) in dims.iter_mut().zip(shape) {
        *d = s as npy_intp;
    }
    // SAFETY: the arguments are those of `PyArrayDyn::new` (rust-numpy's `new_uninit`): the
    // array type, a complex128 descriptor (its reference is stolen by numpy), `shape.len()`
    // valid dimensions, no strides or data (numpy allocates C-ordered memory). A null
    // result carries a Python exception, which `from_owned_ptr_or_err` returns.
    unsafe {
        let ptr = PY_ARRAY_API.PyArray_NewFromDescr(
            py,
            PY_ARRAY_API.get_type_object(py, NpyTypes::PyArray_Type),
            C::get_dtype(py).into_dtype_ptr(),
            shape.len() as std::os::raw::c_int,
            dims.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            0,
            std::ptr::null_mut(),
        );
        Ok(Bound::from_owned_ptr_or_err(py, ptr)?.cast_into_unchecked())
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
    obj.extract::<C>().map_err(|e| {
        if e.is_instance_of::<PyOverflowError>(obj.py()) {
            too_large_for_double("lam", obj)
        } else {
            PyTypeError::new_err(format!(
                "lam must be a complex number, got {}",
                obj.get_type()
                    .name()
                    .map(|s| s.to_string())
                    .unwrap_or_default()
            ))
        }
    })
}

/// `str(obj)`, its middle elided when longer than 40 characters (a 400-digit integer).
fn short_str(obj: &Bound<'_, PyAny>) -> String {
    let s = obj.str().map(|s| s.to_string()).unwrap_or_default();
    let chars: Vec<char> = s.chars().collect();
    if chars.len() <= 40 {
        return s;
    }
    let head: String = chars[..12].iter().collect();
    let tail: String = chars[chars.len() - 6..].iter().collect();
    format!("{head}…{tail} ({} characters)", chars.len())
}

/// The `OverflowError` for a number that does not fit in a double, naming it.
fn too_large_for_double(what: &str, obj: &Bound<'_, PyAny>) -> PyErr {
    PyOverflowError::new_err(format!(
        "{what} = {} is too large for a double (|{what}| must be below 1.8e308)",
        short_str(obj)
    ))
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
            "{what} must be 1-D, got an array of shape {}",
            tuple_str(a.shape())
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
                "{what} has last axis of length {last}, but the operator has N = {n} (shape {})",
                tuple_str(shape)
            )))
        }
        _ => {}
    }
    run_into(py, x, out, f)
}

/// `axis` (numpy's convention: negative counts from the end) of an array of `ndim`
/// dimensions, or the `ValueError` numpy's AxisError gives.
pub(crate) fn axis_index(axis: isize, ndim: usize, what: &str) -> PyResult<usize> {
    let a = if axis < 0 {
        axis.checked_add(ndim as isize)
    } else {
        Some(axis)
    };
    match a {
        Some(a) if a >= 0 && (a as usize) < ndim => Ok(a as usize),
        _ => Err(PyValueError::new_err(format!(
            "axis {axis} is out of bounds for {what} of {ndim} dimension{}",
            if ndim == 1 { "" } else { "s" }
        ))),
    }
}

/// Entries per block of a product along an inner axis: the gather and the result buffer
/// each hold this many (2 MiB), enough that the batch kernel splits a block of short
/// vectors over four threads, and a bounded amount whatever the size of x.
const BLOCK_POINTS: usize = 1 << 17;

thread_local! {
    /// The gather and result buffers of the last product along an inner axis on this thread
    /// (at most 2·[`BLOCK_POINTS`] entries, 4 MiB), kept for the next: fresh buffers cost
    /// their page faults on every call.
    static GATHER: std::cell::Cell<Vec<C>> = const { std::cell::Cell::new(Vec::new()) };
}

/// This thread's [`GATHER`] buffer with at least `len` entries (grown fallibly).
fn take_gather(what: &'static str, len: usize) -> Result<Vec<C>, Error> {
    let mut v = GATHER.with(|g| g.take());
    if v.len() < len {
        v.clear();
        v.try_reserve_exact(len).map_err(|_| Error::TooLarge {
            what,
            bytes: crate::alloc::bytes_of::<C>(len as u128),
            hint: "",
        })?;
        v.resize(len, C::new(0.0, 0.0));
    }
    Ok(v)
}

/// `f` applied to the vectors of length n along axis `axis` of x, i.e. to x[o, :, i] for x
/// viewed as (outer, n, inner) with inner = the product of the later axes; into `out` as for
/// [`map_last_axis_out`]. `f` is a batch kernel: it maps each row of length n of its
/// contiguous (rows, n) input. When inner = 1 (the last axis, or only unit axes after it)
/// the vectors are contiguous and `f` runs on x itself; otherwise blocks of vectors are
/// copied into a contiguous batch, mapped, and copied back (see [`strided`]).
pub(crate) fn map_axis_out<'py, F>(
    py: Python<'py>,
    x: &Input<'py>,
    n: usize,
    axis: usize,
    out: Option<&Bound<'py, PyAny>>,
    f: F,
) -> PyResult<Bound<'py, PyArrayDyn<C>>>
where
    F: Fn(&[C], &mut [C]) -> Result<(), Error> + Send + Sync,
{
    let (shape, what) = (x.shape(), x.what);
    if shape[axis] != n {
        return Err(PyValueError::new_err(format!(
            "{what} has length {} along axis {axis}, but the operator has N = {n} (shape \
             {})",
            shape[axis],
            tuple_str(shape)
        )));
    }
    let inner: usize = shape[axis + 1..].iter().product();
    let total = x.array.len();
    if inner == 1 || total == 0 {
        return run_into(py, x, out, f);
    }
    // Whole vectors per block; for n > BLOCK_POINTS one vector.
    let block = (BLOCK_POINTS / n).max(1) * n;
    let block = block.min(total);
    let mut buffers = take_gather(what, 2 * block).map_err(|e| to_pyerr(py, e))?;
    // The closure runs on this thread (with the GIL released or not), so the buffers go back
    // to this thread's GATHER, also after an error.
    run_into(py, x, out, move |xs, ys| {
        let (a, b) = buffers[..2 * block].split_at_mut(block);
        let r = strided(xs, ys, n, inner, &f, a, b);
        GATHER.with(|g| g.set(buffers));
        r
    })
}

/// The blocked gather, batch product and scatter of [`map_axis_out`]: x and y of shape
/// (outer, n, inner) (C order), `a` and `b` buffers of a whole number of vectors. Vector c
/// (c = o·inner + i) is x[o, :, i]; the vectors c0..c1 of a block are gathered into the rows
/// of `a`, reading runs of consecutive i (contiguous in x), mapped into `b` by `f`, and
/// scattered back in the same order. A non-finite entry reported by `f` at an index of the
/// batch is reported at its index in x.
fn strided<F>(
    xs: &[C],
    ys: &mut [C],
    n: usize,
    inner: usize,
    f: &F,
    a: &mut [C],
    b: &mut [C],
) -> Result<(), Error>
where
    F: Fn(&[C], &mut [C]) -> Result<(), Error>,
{
    let vectors = xs.len() / n;
    let per_block = a.len() / n;
    let mut c0 = 0;
    while c0 < vectors {
        let c1 = vectors.min(c0 + per_block);
        let rows = c1 - c0;
        runs(c0, c1, n, inner, |base, i0, i1, r0| {
            transpose(&xs[base + i0..], inner, &mut a[r0 * n..], n, n, i1 - i0);
        });
        f(&a[..rows * n], &mut b[..rows * n]).map_err(|e| match e {
            Error::NonFinite { what, index } => {
                let (c, j) = (c0 + index / n, index % n);
                Error::NonFinite {
                    what,
                    index: (c / inner) * n * inner + j * inner + c % inner,
                }
            }
            e => e,
        })?;
        runs(c0, c1, n, inner, |base, i0, i1, r0| {
            transpose(&b[r0 * n..], n, &mut ys[base + i0..], inner, i1 - i0, n);
        });
        c0 = c1;
    }
    Ok(())
}

/// dst[c·dst_stride + r] = src[r·src_stride + c] for r < rows, c < cols: a transpose in
/// tiles of 8 × 8. The tiles sweep the shorter dimension within the longer one, so the
/// entries in play (8 × the shorter dimension: 8 KiB for N = 64) stay in cache; within a
/// tile the inner loop runs along the side with the larger stride, so at most 8 lines of the
/// other side are in play (strides of a power of two times 4 KiB map them to one cache set).
/// Entry by entry, a (64, 4096) column product took 10× the row product.
fn transpose(
    src: &[C],
    src_stride: usize,
    dst: &mut [C],
    dst_stride: usize,
    rows: usize,
    cols: usize,
) {
    const TILE: usize = 8;
    let along_src = src_stride >= dst_stride;
    let mut tile = |r0: usize, c0: usize| {
        let (r1, c1) = ((r0 + TILE).min(rows), (c0 + TILE).min(cols));
        if along_src {
            for r in r0..r1 {
                let s = &src[r * src_stride + c0..r * src_stride + c1];
                for (c, &v) in (c0..c1).zip(s) {
                    dst[c * dst_stride + r] = v;
                }
            }
        } else {
            for c in c0..c1 {
                let d = &mut dst[c * dst_stride + r0..c * dst_stride + r1];
                for (r, v) in (r0..r1).zip(d) {
                    *v = src[r * src_stride + c];
                }
            }
        }
    };
    if cols >= rows {
        for c0 in (0..cols).step_by(TILE) {
            for r0 in (0..rows).step_by(TILE) {
                tile(r0, c0);
            }
        }
    } else {
        for r0 in (0..rows).step_by(TILE) {
            for c0 in (0..cols).step_by(TILE) {
                tile(r0, c0);
            }
        }
    }
}

/// Visits the vectors c0..c1 of [`strided`] as runs of consecutive i within one o:
/// `visit(offset of x[o, 0, 0], i0, i1, index of vector (o, i0) in the block)`.
fn runs(
    c0: usize,
    c1: usize,
    n: usize,
    inner: usize,
    mut visit: impl FnMut(usize, usize, usize, usize),
) {
    let mut c = c0;
    while c < c1 {
        let (o, i0) = (c / inner, c % inner);
        let i1 = inner.min(i0 + (c1 - c));
        visit(o * n * inner, i0, i1, c - c0);
        c += i1 - i0;
    }
}

/// `f(x's entries, output)` into the caller's `out` when given (a C-contiguous, writeable
/// complex128 array of x's shape that does not share memory with x) or into a new array
/// ([`new_array`]). The GIL is released when x reaches [`DETACH_MIN`] points.
fn run_into<'py, F>(
    py: Python<'py>,
    x: &Input<'py>,
    out: Option<&Bound<'py, PyAny>>,
    f: F,
) -> PyResult<Bound<'py, PyArrayDyn<C>>>
where
    F: FnOnce(&[C], &mut [C]) -> Result<(), Error> + Send,
{
    let (shape, what) = (x.shape(), x.what);
    let given = out.filter(|o| !o.is_none());
    let arr = match given {
        // The entries are uninitialised; `f` writes every one before the array is returned
        // (on an error the array is dropped unread).
        None => new_array(py, shape)?,
        Some(o) => {
            let arr = o.cast::<PyArrayDyn<C>>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "out must be a numpy array of dtype complex128 and shape {}, got {}",
                    tuple_str(shape),
                    describe(o)
                ))
            })?;
            if arr.shape() != shape {
                return Err(PyValueError::new_err(format!(
                    "out has shape {}, but the result has shape {}",
                    tuple_str(arr.shape()),
                    tuple_str(shape)
                )));
            }
            if !arr.is_c_contiguous() {
                return Err(PyValueError::new_err(format!(
                    "out must be C-contiguous, got an array of shape {} with strides {}",
                    tuple_str(shape),
                    tuple_str(arr.strides())
                )));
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

/// A shape (or strides) as Python prints a tuple: "(3, 4)", "(5,)", "()".
fn tuple_str<T: std::fmt::Display>(dims: &[T]) -> String {
    match dims {
        [d] => format!("({d},)"),
        _ => format!(
            "({})",
            dims.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A new 1-D array holding a copy of `v` ([`new_array`]: `MemoryError`, not a panic, when it
/// cannot be allocated).
pub(crate) fn array_of<'py>(py: Python<'py>, v: &[C]) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let arr = new_array(py, &[v.len()])?;
    // SAFETY: the array was just created and not yet handed to Python.
    unsafe { arr.as_slice_mut()? }.copy_from_slice(v);
    Ok(arr)
}

/// "an array of dtype float64 and shape (3, 4)", or the type of a non-array, for messages.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    match (obj.getattr("dtype"), obj.getattr("shape")) {
        (Ok(d), Ok(s)) => format!(
            "an array of dtype {} and shape {}",
            d.str().map(|s| s.to_string()).unwrap_or_default(),
            s.str().map(|s| s.to_string()).unwrap_or_default()
        ),
        _ => obj
            .get_type()
            .name()
            .map(|s| s.to_string())
            .unwrap_or_default(),
    }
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

    /// Φx, Φᵀx or Φᴴx for one vector x of shape (N,) or (N, 1), as scipy's
    /// `LinearOperator.matvec` takes it; `name` is the method's name, for the error.
    fn vector_product<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
        which: Op,
        name: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let xa = complex_array(py, x, "x")?;
        let op = &*self.inner;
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
    fn axis_product<'py>(
        &self,
        py: Python<'py>,
        xa: &Input<'py>,
        axis: usize,
        out: Option<&Bound<'py, PyAny>>,
        which: Op,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let op = &*self.inner;
        map_axis_out(py, xa, op.n(), axis, out, |x, y| op.apply_into(x, y, which))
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

/// A scalar factor s of `op * s`: `None` for a non-number (Python then tries the other
/// operand), an `OverflowError` naming s for a number too large for a double.
fn scalar_operand(obj: &Bound<'_, PyAny>) -> PyResult<Option<C>> {
    if obj.is_instance_of::<PyString>() || obj.is_none() {
        return Ok(None);
    }
    match obj.extract::<C>() {
        Ok(s) => Ok(Some(s)),
        Err(e) if e.is_instance_of::<PyOverflowError>(obj.py()) => {
            Err(too_large_for_double("s", obj))
        }
        Err(_) => Ok(None),
    }
}

/// The operator a `trans` argument names: "N" (Φ), "T" (Φᵀ) or "H" (Φᴴ).
fn trans_arg(trans: &str) -> PyResult<Op> {
    match trans {
        "N" => Ok(Op::Plain),
        "T" => Ok(Op::Transpose),
        "H" => Ok(Op::Adjoint),
        other => Err(PyValueError::new_err(format!(
            "trans must be 'N' (Φ), 'T' (Φᵀ) or 'H' (Φᴴ), got {other:?}"
        ))),
    }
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
fn fmt_complex(z: C) -> String {
    let sign = if z.im.is_sign_negative() { '-' } else { '+' };
    format!("{}{sign}{}j", fmt_g(z.re), fmt_g(z.im.abs()))
}

/// numpy's error for a 0-d operand of matmul.
fn matmul_scalar() -> PyErr {
    PyValueError::new_err(
        "matmul: x is a scalar (0-d), but matmul needs at least one axis; to scale the \
         operator use op * x",
    )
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

    /// The dense N×N matrix (O(N²) memory; `MemoryError` naming its size when it does not fit).
    fn to_dense<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let op = &*self.inner;
        let n = op.n();
        crate::alloc::checked_len::<C>("the dense matrix", "", n, n)
            .map_err(|e| to_pyerr(py, e))?;
        let arr = new_array(py, &[n, n])?;
        // SAFETY: the array was just created and not yet handed to Python.
        let d = unsafe { arr.as_slice_mut()? };
        let (row, lam) = (op.first_row(), op.lambda());
        // Row j is m shifted right by j, its first j entries (wrapped, k < j) times λ.
        for (j, dj) in d.chunks_exact_mut(n).enumerate() {
            let (below, above) = dj.split_at_mut(j);
            for (v, &m) in below.iter_mut().zip(&row[n - j..]) {
                *v = lam * m;
            }
            above.copy_from_slice(&row[..n - j]);
        }
        Ok(arr)
    }

    /// Φx for one vector x of shape (N,) or (N, 1), the result of x's shape (scipy's
    /// LinearOperator convention; into `out` when given: complex128, C-contiguous, x's shape,
    /// not overlapping x). Batches: ``op @ X`` (columns) or ``op.apply(X)`` (rows).
    #[pyo3(signature = (x, out = None))]
    fn matvec<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        self.vector_product(py, x, out, Op::Plain, "matvec")
    }

    /// Φᴴx (the adjoint) for one vector x of shape (N,) or (N, 1) (`out` as for `matvec`).
    #[pyo3(signature = (x, out = None))]
    fn rmatvec<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        self.vector_product(py, x, out, Op::Adjoint, "rmatvec")
    }

    /// Φᵀx for one vector x of shape (N,) or (N, 1) (`out` as for `matvec`).
    #[pyo3(signature = (x, out = None))]
    fn tmatvec<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        self.vector_product(py, x, out, Op::Transpose, "tmatvec")
    }

    /// Φ (trans="N"), Φᵀ ("T") or Φᴴ ("H") applied to every vector along `axis` of x (default
    /// the last axis: the rows of a (B, N) swarm batch), the result of x's shape (into `out`
    /// as for `matvec`). The last axis is the fast layout; other axes are gathered in blocks.
    #[pyo3(signature = (x, *, axis = -1, trans = "N", out = None))]
    fn apply<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        axis: isize,
        trans: &str,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let which = trans_arg(trans)?;
        let xa = complex_array(py, x, "x")?;
        let axis = axis_index(axis, xa.shape().len(), "x")?;
        self.axis_product(py, &xa, axis, out, which)
    }

    /// numpy's matmul: Φx for x of shape (N,), ΦX for each matrix X of x of shape (..., N, K);
    /// the product in the algebra when other is a LambdaCirculant.
    fn __matmul__<'py>(
        &self,
        py: Python<'py>,
        other: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if let Some(o) = Self::other_op(other) {
            let p = self.inner.product(&o).map_err(|e| to_pyerr(py, e))?;
            return Ok(Bound::new(py, Self::wrap(p))?.into_any());
        }
        let op = &*self.inner;
        let n = op.n();
        // A Fortran-ordered complex128 (N, K) matrix (such as P.T for a C-ordered P of
        // shape (K, N)) holds its columns contiguously: its transpose is a row batch, mapped
        // in place of a gather, and the result is returned as the transpose of that batch.
        if let Ok(a) = other.cast::<PyArrayDyn<C>>() {
            if a.ndim() == 2
                && a.shape()[0] == n
                && !a.is_c_contiguous()
                && a.is_fortran_contiguous()
            {
                let rows = complex_array(py, &a.getattr("T")?, "x")?;
                let y =
                    map_last_axis_out(py, &rows, n, None, |x, y| op.apply_into(x, y, Op::Plain))?;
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
            d if shape[d - 2] == n => Ok(self
                .axis_product(py, &xa, d - 2, None, Op::Plain)?
                .into_any()),
            d => Err(PyValueError::new_err(format!(
                "matmul: x has {} rows along axis -2 (shape {}), but the operator has N = \
                 {n}; for a batch of vectors as rows use op.apply(x) or x @ op.T",
                shape[d - 2],
                tuple_str(shape)
            ))),
        }
    }

    /// numpy's matmul x @ Φ: the row vector xᵀΦ = Φᵀx for x of shape (N,), XΦ for each
    /// matrix X of x of shape (..., K, N) (Φᵀ along the last axis).
    fn __rmatmul__<'py>(
        &self,
        py: Python<'py>,
        other: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let xa = complex_array(py, other, "x")?;
        let op = &*self.inner;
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

    /// x with Φx = b, as numpy.linalg.solve: b of shape (N,) is one vector, b of shape
    /// (..., N, K) a stack of K right-hand sides each (axis −2); with `axis` given, every
    /// vector along that axis (axis=-1: the rows). singular="raise" (numpy.linalg.LinAlgError)
    /// or "lstsq" (modal pseudo-inverse); rtol: relative singularity tolerance (default N·ε).
    #[pyo3(signature = (b, singular = "raise", rtol = None, *, axis = None))]
    fn solve<'py>(
        &self,
        py: Python<'py>,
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
        let op = &*self.inner;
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
        match scalar_operand(other)? {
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

    /// op / s: each entry divided by s directly (so op / 1e-320 works where 1/s overflows).
    fn __truediv__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        match scalar_operand(other)? {
            Some(s) => Ok(Bound::new(
                py,
                Self::wrap(self.inner.div_scalar(s).map_err(|e| to_pyerr(py, e))?),
            )?
            .into_any()
            .unbind()),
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
        let k = k.call_method0("__index__")?;
        let k: i64 = k.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "the exponent k = {} does not fit in a 64-bit integer",
                short_str(&k)
            ))
        })?;
        self.inner
            .powi(k)
            .map(Self::wrap)
            .map_err(|e| to_pyerr(py, e))
    }

    /// A scipy.sparse.linalg.LinearOperator for this Φ (needs scipy): an instance of
    /// ``lambdacirc._linop.LambdaCirculantOperator``, which holds this operator and pickles.
    fn aslinearoperator<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let m = py.import("lambdacirc._linop").map_err(|e| {
            pyo3::exceptions::PyImportError::new_err(format!(
                "aslinearoperator needs scipy (pip install scipy): {e}"
            ))
        })?;
        m.getattr("LambdaCirculantOperator")?.call1((slf,))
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
}
