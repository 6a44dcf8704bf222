//! `_collocation_tableau`: the Butcher tableaus of `lambdacirc::paradiag::collocation` as
//! numpy arrays (private; see `lambdacirc.paradiag.tableau`).

use crate::paradiag::collocation::{Family, Tableau};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A family by its name: "gauss", "radau-iia" or "lobatto-iiic" (ValueError otherwise).
pub(crate) struct FamilyArg(Family);

impl<'a, 'py> FromPyObject<'a, 'py> for FamilyArg {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let name: String = obj.extract()?;
        match name.as_str() {
            "gauss" => Ok(FamilyArg(Family::Gauss)),
            "radau-iia" => Ok(FamilyArg(Family::RadauIIA)),
            "lobatto-iiic" => Ok(FamilyArg(Family::LobattoIIIC)),
            _ => Err(PyValueError::new_err(format!(
                "scheme must be one of 'gauss', 'radau-iia', 'lobatto-iiic', got {name:?}"
            ))),
        }
    }
}

/// Q (s, s), b (s,), c (s,) and the order.
type TableauArrays<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    usize,
);

/// (Q, b, c, order) of the s-stage method: Q of shape (s, s), b and c of shape (s,).
#[pyfunction]
pub fn _collocation_tableau<'py>(
    py: Python<'py>,
    scheme: FamilyArg,
    stages: usize,
) -> PyResult<TableauArrays<'py>> {
    let t = Tableau::new(scheme.0, stages)?;
    let q = PyArray1::from_slice(py, t.q()).reshape([stages, stages])?;
    Ok((
        q,
        PyArray1::from_slice(py, t.b()),
        PyArray1::from_slice(py, t.c()),
        scheme.0.order(stages),
    ))
}
