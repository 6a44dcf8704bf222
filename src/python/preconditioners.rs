//! The λ-circulant preconditioners of a Toeplitz matrix (`lambdacirc.preconditioners`:
//! Strang's, T. Chan's optimal, Tyrtyshnikov's superoptimal, from a symbol): each converts
//! its arguments and makes one call into `crate::toeplitz::preconditioners`.

use super::args::{lambda_arg, short_str, LamArg};
use super::operator::PyLambdaCirculant;
use super::toeplitz::{size_arg, symbol_values, PyToeplitz};
use crate::toeplitz::preconditioners::{from_symbol, lambda_grid, optimal, strang, superoptimal};
use crate::toeplitz::Toeplitz;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::sync::Arc;

/// The Strang-type λ-circulant preconditioner of T (see lambdacirc.preconditioners).
#[pyfunction]
#[pyo3(signature = (t, lam = LamArg::Default), text_signature = "(t, lam=1.0)")]
pub(crate) fn _precond_strang(
    t: &Bound<'_, PyAny>,
    lam: LamArg<'_>,
) -> PyResult<PyLambdaCirculant> {
    let t = toeplitz_of(t)?;
    let lam = lam.value()?;
    Ok(PyLambdaCirculant::wrap(strang(&t, lam)?))
}

/// The Frobenius-optimal λ-circulant of T (T. Chan's for λ = 1).
#[pyfunction]
#[pyo3(signature = (t, lam = LamArg::Default), text_signature = "(t, lam=1.0)")]
pub(crate) fn _precond_optimal(
    t: &Bound<'_, PyAny>,
    lam: LamArg<'_>,
) -> PyResult<PyLambdaCirculant> {
    let t = toeplitz_of(t)?;
    let lam = lam.value()?;
    Ok(PyLambdaCirculant::wrap(optimal(&t, lam)?))
}

/// Tyrtyshnikov's superoptimal circulant of T.
#[pyfunction]
pub(crate) fn _precond_superoptimal(t: &Bound<'_, PyAny>) -> PyResult<PyLambdaCirculant> {
    let t = toeplitz_of(t)?;
    Ok(PyLambdaCirculant::wrap(superoptimal(&t)?))
}

/// The λ-circulant with eigenvalues f(θ_l) on the λ-grid θ_l = (2πl − arg λ)/N.
#[pyfunction]
pub(crate) fn _precond_from_symbol(
    py: Python<'_>,
    f: &Bound<'_, PyAny>,
    n: &Bound<'_, PyAny>,
    lam: &Bound<'_, PyAny>,
) -> PyResult<PyLambdaCirculant> {
    let n = size_arg(n, "n")?;
    let lam = lambda_arg(lam)?;
    if (lam.norm() - 1.0).abs() > 1e-12 {
        // Checked before f is called.
        return Err(PyValueError::new_err(format!(
            "from_symbol needs |lam| = 1 (the eigenvalues are the symbol on the unit circle), got |lam| = {}",
            lam.norm()
        )));
    }
    let values = symbol_values(py, f, &lambda_grid(n, lam)?)?;
    Ok(PyLambdaCirculant::wrap(from_symbol(
        |_| Ok(values),
        n,
        lam,
    )?))
}

/// `t` as a Toeplitz.
fn toeplitz_of(t: &Bound<'_, PyAny>) -> PyResult<Arc<Toeplitz>> {
    t.cast::<PyToeplitz>()
        .map(|o| o.get().inner.clone())
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "T must be a lambdacirc.Toeplitz, got {}",
                short_str(t)
            ))
        })
}
