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
///
/// P_k(t+1) = ½(P_k + P_{k+1}), with λ on the wrap-around (agent N−1 uses λP_0); the
/// eigenvalues are μ_l = ½(1 + z_l).
///
/// Parameters
/// ----------
/// n : int
///     The number of agents N ≥ 2.
/// lam : complex
///     λ, the factor of the wrap-around.
///
/// Returns
/// -------
/// LambdaCirculant
#[pyfunction]
#[pyo3(signature = (n, lam = C::new(1.0, 0.0)), text_signature = "(n, lam=1.0)")]
pub(crate) fn darboux(py: Python<'_>, n: usize, lam: C) -> PyResult<PyLambdaCirculant> {
    wrap(py, || presets::darboux(n, lam))
}

/// Centroid gathering m = (α, β_F, …, β_F), β_F = (1−α)/(N−1), λ = β_B/β_F.
///
/// P_k(t+1) = αP_k + β_F Σ_{l>k} P_l + β_B Σ_{l<k} P_l with the paper's normalisation
/// β_F = (1−α)/(N−1), β_B = λβ_F.
///
/// Parameters
/// ----------
/// n : int
///     The number of agents N ≥ 2.
/// alpha : float
///     α, the weight an agent keeps on itself.
/// lam : complex
///     λ = β_B/β_F, the factor of the agents behind.
///
/// Returns
/// -------
/// LambdaCirculant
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
///
/// m = (α, β_F, …, β_F) and λ = β_B/β_F: P_k(t+1) = αP_k + β_F Σ_{l>k} P_l + β_B Σ_{l<k} P_l.
///
/// Parameters
/// ----------
/// n : int
///     The number of agents N ≥ 2.
/// alpha, beta_f, beta_b : complex
///     α (on itself), β_F (on each agent ahead, ≠ 0) and β_B (on each agent behind).
///
/// Returns
/// -------
/// LambdaCirculant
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
///
/// Agent N−1 pursues λP_0; the eigenvalues are μ_l = e^{iθ}(z_l − 1), θ = ``rotation``. Use it
/// with ``time="continuous"``.
///
/// Parameters
/// ----------
/// n : int
///     The number of agents N ≥ 2.
/// lam : complex
///     λ, the factor of the wrap-around.
/// rotation : float
///     θ, the angle (radians) each agent turns its pursuit direction by.
///
/// Returns
/// -------
/// LambdaCirculant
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
