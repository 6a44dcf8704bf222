//! Arrays in and out of the bindings, and the GIL around the work on them.
//!
//! In: a C-contiguous, aligned complex128 array is read in place (zero-copy); anything else
//! that numpy can read as a numeric array (real, integer, float32, non-contiguous, a
//! misaligned buffer) is converted or copied once
//! ([`complex_array`], [`vector_arg`]). Out: results are new numpy arrays ([`new_array`],
//! [`array_of`]) or the caller's `out`. [`map_last_axis_out`] and [`map_axis_out`] run a
//! batch kernel of the core over the vectors along one axis (an inner axis through the
//! blocked gather of [`super::gather`]), releasing the GIL when the work reaches
//! [`DETACH_MIN`] points (for smaller products releasing and re-taking it costs more than the
//! product).
//!
//! Sizes: every buffer this layer allocates is reserved fallibly (a copy of an input, the
//! gather buffers) or created through numpy's allocator, so a request too large for memory
//! is a `MemoryError` naming its size, never an abort.
//!
//! Thread safety: an array that a call reads or writes with the GIL released is registered
//! with rust-numpy's borrow tracking for the duration, so another call that would write it,
//! or read what it writes, raises `ValueError` instead of racing (see [`Input`]).

use super::gather::{strided, take_gather, BLOCK_POINTS, GATHER};
use crate::error::Error;
use num_complex::Complex64;
use numpy::npyffi::{npy_intp, NpyTypes, PY_ARRAY_API};
use numpy::{Element, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyString};
use std::sync::atomic::{AtomicUsize, Ordering};

type C = Complex64;

/// Products of at least this many points release the GIL.
pub(crate) const DETACH_MIN: usize = 4096;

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
/// array's base, a cost comparable to a whole small product, so it is skipped where it
/// cannot matter. Writers are always registered, and free-threaded builds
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
        let mut v = crate::alloc::try_with_capacity(self.what, "", self.array.len())?;
        self.read(|xs| v.extend_from_slice(xs))?;
        Ok(v)
    }
}

/// A float64 array holding `v`, allocated by numpy (`numpy.empty`, so a length too large for
/// memory raises numpy's `MemoryError`, where `PyArray1::from_slice` panics on the null
/// pointer), then filled.
pub(crate) fn f64_array_of<'py>(
    py: Python<'py>,
    v: &[f64],
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    let a = py
        .import("numpy")?
        .getattr("empty")?
        .call1((v.len(), "float64"))?
        .cast_into::<numpy::PyArray1<f64>>()?;
    // SAFETY: the array was just created (C-contiguous, of v's length) and not yet handed
    // to Python.
    unsafe { a.as_slice_mut()? }.copy_from_slice(v);
    Ok(a)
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
        if a.is_c_contiguous() && is_aligned(a) {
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
    let conv = np.call((raw,), Some(&kw))?.cast_into::<PyArrayDyn<C>>()?;
    // numpy keeps an array that already has the dtype and order, also on a misaligned buffer
    // (Dask's zero-copy deserialisation makes them), which cannot be borrowed as a slice: it
    // is copied into numpy's own (aligned) memory instead.
    let array = if is_aligned(&conv) {
        conv
    } else {
        conv.call_method0("copy")?.cast_into::<PyArrayDyn<C>>()?
    };
    Ok(Input { array, what })
}

/// Whether the array's data is aligned for `Complex64`, as borrowing it as a slice needs.
fn is_aligned(a: &Bound<'_, PyArrayDyn<C>>) -> bool {
    (a.data() as usize).is_multiple_of(std::mem::align_of::<C>())
}

/// The error for an input that a call running in another thread (with the GIL released) is
/// writing: it is, or shares memory with, that call's `out`.
fn in_use(what: &str) -> PyErr {
    PyValueError::new_err(format!(
        "{what} is being written by another call: it is, or shares memory with, the out array \
         of a product running in another thread"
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
    let mut buffers = take_gather(what, 2 * block)?;
    // The closure runs on this thread (with the GIL released or not), so the buffers go back
    // to this thread's GATHER, also after an error.
    run_into(py, x, out, move |xs, ys| {
        let (a, b) = buffers[..2 * block].split_at_mut(block);
        let r = strided(xs, ys, n, inner, &f, a, b);
        GATHER.with(|g| g.set(buffers));
        r
    })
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
            if !is_aligned(arr) {
                return Err(PyValueError::new_err(format!(
                    "out must be aligned for complex128 (its data starts at an address that is                      not a multiple of {}); pass an array numpy allocated, e.g. np.empty_like(x)",
                    std::mem::align_of::<C>()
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
            // else can read or write it (so rust-numpy's borrow tracking is not needed).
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
    r?;
    Ok(arr)
}

/// A shape (or strides) as Python prints a tuple: "(3, 4)", "(5,)", "()".
pub(crate) fn tuple_str<T: std::fmt::Display>(dims: &[T]) -> String {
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
