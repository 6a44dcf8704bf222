//! Python bindings (`lambdacirc._core`), compiled only with the `python` feature.
//!
//! This layer does three things and no numerics: it converts arguments (numpy arrays in
//! place or by one conversion, scalars, λ, `time`, `axis`, `trans`), makes one call into the
//! Rust core per Python call (with the GIL released for large work), and maps the core's
//! errors to Python exceptions. Files:
//!
//! * `convert`: arrays in and out, the GIL around the work, rust-numpy's borrow tracking
//!   ([`convert::Input`]); `gather`: products along an inner axis through blocked copies;
//!   `args`: scalar arguments; `choices`: the string options as enums; `errors`: the one `From<Error> for PyErr`;
//! * the classes and functions by topic: `operator` (`LambdaCirculant`) and `products` (its
//!   products and solves on arrays, in numpy's layouts), `dynamics`
//!   (`evolve`, `trajectory`, modes, beacons), `asymptotics` (`Asymptotics`, `classify`),
//!   `planar` (`PlanarSystem`), `presets`, `plans` (the FFT plan cache), `paradiag` (the
//!   private ParaDiag classes that `lambdacirc.paradiag` builds on), `collocation` (the
//!   Runge–Kutta tableaus), `stages` (the private s-stage ParaDiag classes of
//!   `lambdacirc.paradiag.integrate`), `multilevel` (`MultilevelCirculant`),
//!   `multilevel_toeplitz` (`MultilevelToeplitz`).

mod args;
mod asymptotics;
mod choices;
mod collocation;
mod convert;
mod dynamics;
mod errors;
mod gather;
mod multilevel;
mod multilevel_toeplitz;
mod operator;
mod paradiag;
mod planar;
mod plans;
mod preconditioners;
mod presets;
mod products;
mod pyoperator;
mod stages;
mod sweep;
mod toeplitz;
mod toeplitz_solve;

use pyo3::prelude::*;

/// The tuning thresholds of the core, for tests that choose sizes on either side of them
/// (not part of the API: they change with any retune).
#[pyfunction]
fn _thresholds(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(py);
    d.set_item("DIRECT_MAX", crate::operator::DIRECT_MAX)?;
    d.set_item(
        "DIRECT_CONVOLUTION_MAX",
        crate::operator::DIRECT_CONVOLUTION_MAX,
    )?;
    d.set_item("KAPPA_DIAGONAL", crate::operator::KAPPA_DIAGONAL)?;
    d.set_item("KAPPA_MODAL", crate::dynamics::KAPPA_MODAL)?;
    Ok(d)
}

/// The Rust core of lambdacirc: λ-circulant operators and the swarm dynamics they drive.
#[pymodule]
mod _core {
    #[pymodule_export]
    use super::_thresholds;
    #[pymodule_export]
    use super::asymptotics::{_asymptotics_from_state, asymptotics, classify, PyAsymptotics};
    #[pymodule_export]
    use super::collocation::_collocation_tableau;
    #[pymodule_export]
    use super::dynamics::{
        beacon_trajectory, evolve, evolve_about_beacon, evolve_modes, from_modes,
        is_similarity_invariant, modes, trajectory, trajectory_iter, PyTrajectoryIter,
    };
    #[pymodule_export]
    use super::multilevel::PyMultilevelCirculant;
    #[pymodule_export]
    use super::multilevel_toeplitz::PyMultilevelToeplitz;
    #[pymodule_export]
    use super::operator::PyLambdaCirculant;
    #[pymodule_export]
    use super::paradiag::{
        _paradiag_apply_diagonal, _paradiag_time_products, PyParadiagDiagonal, PyParadiagTime,
    };
    #[pymodule_export]
    use super::planar::PyPlanar;
    #[pymodule_export]
    use super::plans::{plan_cache_budget, plan_cache_bytes, set_plan_cache_budget};
    #[pymodule_export]
    use super::preconditioners::{
        _precond_from_symbol, _precond_ml_from_symbol, _precond_ml_optimal, _precond_ml_strang,
        _precond_optimal, _precond_strang, _precond_superoptimal,
    };
    #[pymodule_export]
    use super::presets::{
        centroid_gathering, centroid_gathering_weights, cyclic_pursuit, darboux, preset_eigenvalues,
    };
    #[pymodule_export]
    use super::stages::{PyStageAllAtOnce, PyStageModes};
    #[pymodule_export]
    use super::sweep::_sweep;
    #[pymodule_export]
    use super::toeplitz::PyToeplitz;
}
