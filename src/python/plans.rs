//! The FFT plan cache (`crate::plans`): its budget and the bytes it holds.

use pyo3::prelude::*;

/// Sets the budget of the process-wide FFT plan cache in bytes (default 64 MiB) and evicts
/// least-recently-used plans down to it; 0 keeps no plan beyond those operators hold.
#[pyfunction]
pub(crate) fn set_plan_cache_budget(bytes: i128) -> PyResult<()> {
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
pub(crate) fn plan_cache_bytes() -> usize {
    crate::plans::cache_bytes()
}

/// The FFT plan cache's budget in bytes.
#[pyfunction]
pub(crate) fn plan_cache_budget() -> usize {
    crate::plans::cache_budget()
}
