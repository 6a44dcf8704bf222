//! Python bindings (`lambdacirc._core`), compiled only with the `python` feature: argument
//! conversion and error mapping around the Rust core, nothing else.

mod dynamics;
mod operator;

use pyo3::prelude::*;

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
    dynamics::register(m)?;
    Ok(())
}
