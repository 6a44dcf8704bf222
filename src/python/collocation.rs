//! `_collocation_tableau`: the Butcher tableaus of `lambdacirc::paradiag::collocation` as
//! numpy arrays (private; see `lambdacirc.paradiag.tableau`).

use super::choices::SchemeArg;
use crate::paradiag::collocation::{Family, Tableau};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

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
    scheme: SchemeArg,
    stages: usize,
) -> PyResult<TableauArrays<'py>> {
    let family = Family::from(scheme);
    let t = Tableau::new(family, stages)?;
    let q = PyArray1::from_slice(py, t.q()).reshape([stages, stages])?;
    Ok((
        q,
        PyArray1::from_slice(py, t.b()),
        PyArray1::from_slice(py, t.c()),
        family.order(stages),
    ))
}
