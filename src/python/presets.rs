//! The presets (`crate::presets`: darboux, centroid gathering, cyclic pursuit) and their
//! closed-form spectra, each built with the GIL released.

use super::operator::PyLambdaCirculant;
use crate::presets;
use num_complex::Complex64;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

type C = Complex64;

/// The preset `build` makes, built with the GIL released (its FFTs touch no Python object).
fn wrap(
    py: Python<'_>,
    build: impl FnOnce() -> crate::Result<crate::LambdaCirculant> + Send,
) -> PyResult<PyLambdaCirculant> {
    Ok(PyLambdaCirculant::wrap(py.detach(build)?))
}

/// Generalised Darboux evolution / discrete cyclic pursuit: m = (1/2, 1/2, 0, …, 0).
#[pyfunction]
#[pyo3(signature = (n, lam = C::new(1.0, 0.0)), text_signature = "(n, lam=1.0)")]
pub(crate) fn darboux(py: Python<'_>, n: usize, lam: C) -> PyResult<PyLambdaCirculant> {
    wrap(py, || presets::darboux(n, lam))
}

/// Centroid gathering m = (α, β_F, …, β_F), β_F = (1−α)/(N−1), λ = β_B/β_F.
#[pyfunction]
#[pyo3(signature = (n, alpha, lam = C::new(1.0, 0.0)), text_signature = "(n, alpha, lam=1.0)")]
pub(crate) fn centroid_gathering(
    py: Python<'_>,
    n: usize,
    alpha: f64,
    lam: C,
) -> PyResult<PyLambdaCirculant> {
    wrap(py, || presets::centroid_gathering(n, alpha, lam))
}

/// Centroid gathering with free weights α, β_F, β_B (λ = β_B/β_F).
#[pyfunction]
pub(crate) fn centroid_gathering_weights(
    py: Python<'_>,
    n: usize,
    alpha: C,
    beta_f: C,
    beta_b: C,
) -> PyResult<PyLambdaCirculant> {
    wrap(py, || {
        presets::centroid_gathering_weights(n, alpha, beta_f, beta_b)
    })
}

/// Continuous rotated cyclic pursuit dP_k/dt = e^{i·rotation}(P_{k+1} − P_k), λ on the wrap.
#[pyfunction]
#[pyo3(signature = (n, lam = C::new(1.0, 0.0), rotation = 0.0), text_signature = "(n, lam=1.0, rotation=0.0)")]
pub(crate) fn cyclic_pursuit(
    py: Python<'_>,
    n: usize,
    lam: C,
    rotation: f64,
) -> PyResult<PyLambdaCirculant> {
    wrap(py, || presets::cyclic_pursuit(n, lam, rotation))
}

/// Closed-form eigenvalues of the presets: kind in {"darboux", "centroid_gathering",
/// "cyclic_pursuit"}.
#[pyfunction]
#[pyo3(signature = (kind, n, lam = C::new(1.0, 0.0), alpha = 0.0, rotation = 0.0), text_signature = "(kind, n, lam=1.0, alpha=0.0, rotation=0.0)")]
pub(crate) fn preset_eigenvalues<'py>(
    py: Python<'py>,
    kind: &str,
    n: usize,
    lam: C,
    alpha: f64,
    rotation: f64,
) -> PyResult<Bound<'py, PyArray1<C>>> {
    // The same checks, in the same order, as the presets themselves (n, then the parameters,
    // then the memory), so both raise the same error.
    let v = match kind {
        "darboux" => py.detach(|| presets::darboux_eigenvalues(n, lam)),
        "centroid_gathering" => {
            py.detach(|| crate::presets::centroid_gathering_spectrum(n, alpha, lam))
        }
        "cyclic_pursuit" => py.detach(|| presets::cyclic_pursuit_eigenvalues(n, lam, rotation)),
        other => return Err(PyValueError::new_err(format!("unknown preset {other:?}"))),
    };
    Ok(PyArray1::from_vec(py, v?))
}
