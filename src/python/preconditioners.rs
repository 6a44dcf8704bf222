//! The λ-circulant preconditioners of a Toeplitz matrix (`lambdacirc.preconditioners`:
//! Strang's, T. Chan's optimal, Tyrtyshnikov's superoptimal, from a symbol): each converts
//! its arguments and makes one call into `crate::toeplitz::preconditioners`.

use super::args::{lambda_arg, short_str, LamArg};
use super::multilevel::PyMultilevelCirculant;
use super::multilevel_toeplitz::{shape_arg, symbol_values_nd, PyMultilevelToeplitz};
use super::operator::PyLambdaCirculant;
use super::toeplitz::{size_arg, symbol_values, PyToeplitz};
use crate::multilevel::preconditioners as ml;
use crate::multilevel::MultilevelToeplitz;
use crate::toeplitz::preconditioners::{from_symbol, lambda_grid, optimal, strang, superoptimal};
use crate::toeplitz::Toeplitz;
use num_complex::Complex64;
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

/// The factors of a multilevel preconditioner: one number for every level, or a sequence
/// of d.
fn level_lambdas(lam: &Bound<'_, PyAny>, d: usize) -> PyResult<Vec<Complex64>> {
    if lam.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyTypeError::new_err(format!(
            "lam must be a number or a sequence of {d} numbers (one per level), got {}",
            short_str(lam)
        )));
    }
    if !lam.hasattr("__len__")? {
        return Ok(vec![lambda_arg(lam)?; d]);
    }
    let mut v = Vec::new();
    for l in lam.try_iter()? {
        v.push(lambda_arg(&l?)?);
    }
    if v.len() != d {
        return Err(PyValueError::new_err(format!(
            "lam must have one factor per level: expected {d}, got {}",
            v.len()
        )));
    }
    Ok(v)
}

/// `t` as a MultilevelToeplitz.
fn multilevel_of(t: &Bound<'_, PyAny>) -> PyResult<Arc<MultilevelToeplitz>> {
    t.cast::<PyMultilevelToeplitz>()
        .map(|o| o.get().inner.clone())
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "T must be a lambdacirc.MultilevelToeplitz, got {}",
                short_str(t)
            ))
        })
}

/// The level-wise Strang multilevel λ-circulant of a multilevel Toeplitz T.
#[pyfunction]
pub(crate) fn _precond_ml_strang(
    t: &Bound<'_, PyAny>,
    lam: &Bound<'_, PyAny>,
) -> PyResult<PyMultilevelCirculant> {
    let t = multilevel_of(t)?;
    let lams = level_lambdas(lam, t.shape().len())?;
    Ok(PyMultilevelCirculant::wrap(ml::strang(&t, &lams)?))
}

/// The level-wise Frobenius-optimal multilevel λ-circulant of T.
#[pyfunction]
pub(crate) fn _precond_ml_optimal(
    t: &Bound<'_, PyAny>,
    lam: &Bound<'_, PyAny>,
) -> PyResult<PyMultilevelCirculant> {
    let t = multilevel_of(t)?;
    let lams = level_lambdas(lam, t.shape().len())?;
    Ok(PyMultilevelCirculant::wrap(ml::optimal(&t, &lams)?))
}

/// The multilevel λ-circulant whose eigenvalues are f on the levels' λ-grids.
#[pyfunction]
pub(crate) fn _precond_ml_from_symbol(
    py: Python<'_>,
    f: &Bound<'_, PyAny>,
    shape: &Bound<'_, PyAny>,
    lam: &Bound<'_, PyAny>,
) -> PyResult<PyMultilevelCirculant> {
    let shape = shape_arg(shape)?;
    let lams = level_lambdas(lam, shape.len())?;
    // Checked before f is called.
    let grids = ml::lambda_grids(&shape, &lams)?;
    let values = symbol_values_nd(py, f, &grids)?;
    Ok(PyMultilevelCirculant::wrap(ml::from_symbol(
        values, &shape, &lams,
    )?))
}
