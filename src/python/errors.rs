//! The one mapping of the core's errors to Python exceptions, as `impl From<Error> for PyErr`
//! so that `?` raises them: [`Error::Singular`], [`Error::ShiftedSingular`],
//! [`Error::NotConverged`] and [`Error::NotPositiveDefinite`] →
//! `numpy.linalg.LinAlgError`, [`Error::TooLarge`] → `MemoryError`, every other error →
//! `ValueError`. (`TypeError` and `OverflowError` for arguments that are not of the right
//! kind, or do not fit in a double, are raised where the arguments are read, in `args` and
//! `convert`.)

use crate::error::Error;
use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        if let Error::Singular { .. }
        | Error::ShiftedSingular { .. }
        | Error::NotConverged { .. }
        | Error::NotPositiveDefinite { .. } = e
        {
            let linalg = Python::attach(|py| {
                let cls = py
                    .import("numpy.linalg")
                    .and_then(|m| m.getattr("LinAlgError"))
                    .ok()?;
                Some(PyErr::from_value(
                    cls.call1((e.to_string(),))
                        .unwrap_or_else(|err| err.into_value(py).into_bound(py).into_any()),
                ))
            });
            if let Some(err) = linalg {
                return err;
            }
        }
        match e {
            Error::TooLarge { .. } => PyMemoryError::new_err(e.to_string()),
            _ => PyValueError::new_err(e.to_string()),
        }
    }
}

/// `e` with the hint of an [`Error::TooLarge`] for `what` replaced by `hint` (what to call
/// instead, in Python's terms); any other error unchanged.
pub(crate) fn with_hint(e: Error, what: &str, hint: &'static str) -> Error {
    match e {
        Error::TooLarge { what: w, bytes, .. } if w == what => Error::TooLarge {
            what: w,
            bytes,
            hint,
        },
        e => e,
    }
}

/// A Python callable's exception inside a core routine that calls it (a symbol f sampled
/// level by level): [`keep`](Self::keep) turns the callback's `PyResult` into the core's
/// `Result`, stopping the routine on an exception; [`finish`](Self::finish) re-raises that
/// exception as is, or maps the routine's own error.
#[derive(Default)]
pub(crate) struct Raised(Option<PyErr>);

impl Raised {
    /// The callback's value, or its exception kept and a core error that stops the routine.
    pub(crate) fn keep<T>(&mut self, r: PyResult<T>) -> Result<T, Error> {
        r.map_err(|e| {
            self.0 = Some(e);
            Error::InvalidArgument("the Python callback raised".into())
        })
    }

    /// The routine's result, the callback's exception first.
    pub(crate) fn finish<T>(self, r: Result<T, Error>) -> PyResult<T> {
        match self.0 {
            Some(e) => Err(e),
            None => Ok(r?),
        }
    }
}
