//! The FFT plan cache (`crate::plans`): its budget and the bytes it holds.

use pyo3::prelude::*;

/// Sets the budget of the process-wide FFT plan cache in bytes (default 64 MiB) and evicts
/// least-recently-used plans down to it; 0 keeps no plan beyond those operators hold.
///
/// Parameters
/// ----------
/// bytes : int
///     The budget, ≥ 0 (a budget beyond the address space means no limit).
///
/// See Also
/// --------
/// plan_cache_bytes, plan_cache_budget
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
///
/// Returns
/// -------
/// int
///     At most ``plan_cache_budget()`` once the cache has evicted down to its budget.
#[pyfunction]
pub(crate) fn plan_cache_bytes() -> usize {
    crate::plans::cache_bytes()
}

/// The FFT plan cache's budget in bytes (64 MiB unless ``set_plan_cache_budget`` changed it).
///
/// Returns
/// -------
/// int
#[pyfunction]
pub(crate) fn plan_cache_budget() -> usize {
    crate::plans::cache_budget()
}
