//! Scalar and string arguments: λ (an explicit `lam=None` is an error, not the default), the
//! scalar factor of `op * s`, `axis`, `time` and t (the option strings are `choices`). A number too large for a double
//! raises `OverflowError` naming it; an argument of the wrong kind `TypeError`; a value out
//! of range `ValueError`.

use crate::dynamics::Time;
use num_complex::Complex64;
use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyString;

type C = Complex64;

pub(crate) fn lambda_arg(obj: &Bound<'_, PyAny>) -> PyResult<C> {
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
pub(crate) fn short_str(obj: &Bound<'_, PyAny>) -> String {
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
pub(crate) fn too_large_for_double(what: &str, obj: &Bound<'_, PyAny>) -> PyErr {
    PyOverflowError::new_err(format!(
        "{what} = {} is too large for a double (|{what}| must be below 1.8e308)",
        short_str(obj)
    ))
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
    pub(crate) fn value(self) -> PyResult<C> {
        match self {
            LamArg::Given(l) => lambda_arg(&l),
            LamArg::Default => Ok(C::new(1.0, 0.0)),
        }
    }
}

/// A scalar factor s of `op * s`: `None` for a non-number (Python then tries the other
/// operand), an `OverflowError` naming s for a number too large for a double.
pub(crate) fn scalar_operand(obj: &Bound<'_, PyAny>) -> PyResult<Option<C>> {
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

pub(crate) fn time_arg(time: &str) -> PyResult<Time> {
    match time {
        "discrete" => Ok(Time::Discrete),
        "continuous" => Ok(Time::Continuous),
        other => Err(PyValueError::new_err(format!(
            "time must be 'discrete' or 'continuous', got {other:?}"
        ))),
    }
}

/// t as an integer for discrete time (int, numpy integer, or an integral float).
pub(crate) fn discrete_t(t: &Bound<'_, PyAny>) -> PyResult<i64> {
    if t.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err("t must be a number, got bool"));
    }
    if let Ok(k) = t.extract::<i64>() {
        return Ok(k);
    }
    let f: f64 = t.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "t must be a number, got {}",
            t.get_type()
                .name()
                .map(|s| s.to_string())
                .unwrap_or_default()
        ))
    })?;
    if !f.is_finite() || f.fract() != 0.0 || f.abs() > 9.0e15 {
        return Err(PyValueError::new_err(format!(
            "discrete time needs an integer t, got {f}"
        )));
    }
    Ok(f as i64)
}

pub(crate) fn real_t(t: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    if t.is_instance_of::<pyo3::types::PyBool>() || t.is_none() {
        return Err(PyTypeError::new_err(format!(
            "{what} must be a real number"
        )));
    }
    let f: f64 = t
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{what} must be a real number")))?;
    if !f.is_finite() {
        return Err(PyValueError::new_err(format!(
            "{what} must be finite, got {f}"
        )));
    }
    Ok(f)
}

/// The time kind and t (an integer-valued t in discrete time).
pub(crate) fn time_and_t(time: &str, t: &Bound<'_, PyAny>) -> PyResult<(Time, f64)> {
    let tm = time_arg(time)?;
    let t = match tm {
        Time::Discrete => discrete_t(t)? as f64,
        Time::Continuous => real_t(t, "t")?,
    };
    Ok((tm, t))
}

/// The exponent of `op ** k` (and `pow(op, k)`): an integer (``__index__``, not bool) that
/// fits in i64; a modulus is a TypeError.
pub(crate) fn power_exponent(
    k: &Bound<'_, PyAny>,
    modulo: Option<&Bound<'_, PyAny>>,
) -> PyResult<i64> {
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
    k.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "the exponent k = {} does not fit in a 64-bit integer",
            short_str(&k)
        ))
    })
}
