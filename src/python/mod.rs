//! Python bindings (`lambdacirc._core`), compiled only with the `python` feature: argument
//! conversion and error mapping around the Rust core, nothing else.

mod dynamics;
mod operator;

use pyo3::prelude::*;

/// Sets the budget of the process-wide FFT plan cache in bytes (default 64 MiB) and evicts
/// least-recently-used plans down to it; 0 keeps no plan beyond those operators hold.
#[pyfunction]
fn set_plan_cache_budget(bytes: i128) -> PyResult<()> {
    if bytes < 0 {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "the plan cache budget must be ≥ 0 bytes, got {bytes}"
        )));
    }
    crate::plans::set_cache_budget(usize::try_from(bytes).unwrap_or(usize::MAX));
    Ok(())
}

/// The estimated bytes of the plans the FFT plan cache holds now.
#[pyfunction]
fn plan_cache_bytes() -> usize {
    crate::plans::cache_bytes()
}

/// The FFT plan cache's budget in bytes.
#[pyfunction]
fn plan_cache_budget() -> usize {
    crate::plans::cache_budget()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<operator::PyLambdaCirculant>()?;
    m.add("DIRECT_MAX", crate::operator::DIRECT_MAX)?;
    m.add(
        "DIRECT_CONVOLUTION_MAX",
        crate::operator::DIRECT_CONVOLUTION_MAX,
    )?;
    m.add("KAPPA_DIAGONAL", crate::operator::KAPPA_DIAGONAL)?;
    m.add("KAPPA_MODAL", crate::dynamics::KAPPA_MODAL)?;
    m.add_function(wrap_pyfunction!(set_plan_cache_budget, m)?)?;
    m.add_function(wrap_pyfunction!(plan_cache_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(plan_cache_budget, m)?)?;
    dynamics::register(m)?;
    Ok(())
}
