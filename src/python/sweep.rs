//! `_sweep`, one chunk of `lambdacirc.sweep`: the preset's asymptotics over a 1-D array of λ
//! computed by `crate::dynamics::sweep` with the GIL released, returned as a dict of numpy
//! arrays of codes and numbers (`lambdacirc.sweep` turns the codes into labels).

use super::args::time_arg;
use super::convert::vector_arg;
use crate::dynamics::{
    self as dy, convergence_code, formation_code, Sweep, SweepError, SweepPoint, SweepPreset,
    SweepSummary,
};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The Python exception of `e`: the type `errors` gives its source, the message naming the λ
/// (its index counted from `offset`, the chunk's start in the whole sweep).
fn sweep_err(py: Python<'_>, e: SweepError, offset: usize) -> PyErr {
    let e = SweepError {
        index: e.index.map(|i| i + offset),
        ..e
    };
    let msg = e.to_string();
    let base: PyErr = e.source.into();
    match base.get_type(py).call1((msg,)) {
        Ok(v) => PyErr::from_value(v),
        Err(_) => base,
    }
}

/// The columns of one side (main or arrival) of the points.
struct Columns {
    formation: Vec<i8>,
    rate: Vec<f64>,
    rotation: Vec<f64>,
    gap: Vec<f64>,
    convergence: Vec<i8>,
    modes: Vec<Option<Vec<usize>>>,
}

impl Columns {
    fn new(len: usize) -> Self {
        Columns {
            formation: Vec::with_capacity(len),
            rate: Vec::with_capacity(len),
            rotation: Vec::with_capacity(len),
            gap: Vec::with_capacity(len),
            convergence: Vec::with_capacity(len),
            modes: Vec::with_capacity(len),
        }
    }

    /// One row: the summary's fields, or the markers (−1 codes, NaN) for none.
    fn push(&mut self, s: Option<&SweepSummary>) {
        match s {
            Some(s) => {
                self.formation.push(formation_code(s.formation) as i8);
                self.rate.push(s.rate);
                self.rotation.push(s.rotation);
                self.gap.push(s.gap.unwrap_or(f64::NAN));
                self.convergence.push(convergence_code(s.convergence) as i8);
                self.modes.push(Some(s.dominant_modes.clone()));
            }
            None => {
                self.formation.push(-1);
                self.rate.push(f64::NAN);
                self.rotation.push(f64::NAN);
                self.gap.push(f64::NAN);
                self.convergence.push(-1);
                self.modes.push(None);
            }
        }
    }

    /// The columns into `d`, each key prefixed by `prefix`; the dominant modes as a
    /// (len, width) int64 array padded with −1, width the most modes of any row.
    fn into_dict(self, py: Python<'_>, d: &Bound<'_, PyDict>, prefix: &str) -> PyResult<()> {
        let width = self
            .modes
            .iter()
            .map(|m| m.as_ref().map_or(0, |v| v.len()))
            .max()
            .unwrap_or(0);
        let rows: Vec<Vec<i64>> = self
            .modes
            .iter()
            .map(|m| {
                let mut r = vec![-1i64; width];
                for (slot, &l) in r.iter_mut().zip(m.iter().flatten()) {
                    *slot = l as i64;
                }
                r
            })
            .collect();
        let modes = if rows.is_empty() {
            PyArray2::<i64>::zeros(py, [0, 0], false)
        } else {
            PyArray2::from_vec2(py, &rows)
                .map_err(|e| PyValueError::new_err(format!("dominant modes: {e}")))?
        };
        d.set_item(
            format!("{prefix}formation"),
            PyArray1::from_vec(py, self.formation),
        )?;
        d.set_item(format!("{prefix}rate"), PyArray1::from_vec(py, self.rate))?;
        d.set_item(
            format!("{prefix}rotation"),
            PyArray1::from_vec(py, self.rotation),
        )?;
        d.set_item(format!("{prefix}gap"), PyArray1::from_vec(py, self.gap))?;
        d.set_item(
            format!("{prefix}convergence"),
            PyArray1::from_vec(py, self.convergence),
        )?;
        d.set_item(format!("{prefix}dominant_modes"), modes)?;
        Ok(())
    }
}

/// One chunk of `lambdacirc.sweep` (private; use `lambdacirc.sweep`): the asymptotics of
/// `preset` over `lams` (1-D complex), in Rust, with the GIL released (rayon's threads when
/// `parallel`). Returns a dict of arrays: `defined` (False at λ = 0), and for the
/// asymptotics and (prefix `arrival_`) its arrival: `formation` and `convergence` codes (−1
/// for none), `rate`, `rotation`, `gap` (NaN for none), `dominant_modes` (padded with −1).
/// Error messages count the λ index from `offset`.
#[pyfunction]
#[pyo3(signature = (preset, lams, n, alpha = None, rotation = None, time = None, p0 = None, offset = 0, parallel = true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn _sweep<'py>(
    py: Python<'py>,
    preset: &str,
    lams: &Bound<'py, PyAny>,
    n: usize,
    alpha: Option<f64>,
    rotation: Option<f64>,
    time: Option<&str>,
    p0: Option<&Bound<'py, PyAny>>,
    offset: usize,
    parallel: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let unused = |name: &str| {
        PyValueError::new_err(format!(
            "{name} is not a parameter of the preset {preset:?} (alpha is used by \
             centroid_gathering, rotation by cyclic_pursuit)"
        ))
    };
    let kind = match preset {
        "darboux" => SweepPreset::Darboux,
        "centroid_gathering" => SweepPreset::CentroidGathering {
            alpha: alpha.ok_or_else(|| {
                PyValueError::new_err("the preset \"centroid_gathering\" needs alpha")
            })?,
        },
        "cyclic_pursuit" => SweepPreset::CyclicPursuit {
            rotation: rotation.unwrap_or(0.0),
        },
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown preset {other:?} (expected one of darboux, centroid_gathering, \
                 cyclic_pursuit)"
            )))
        }
    };
    if alpha.is_some() && !matches!(kind, SweepPreset::CentroidGathering { .. }) {
        return Err(unused("alpha"));
    }
    if rotation.is_some() && !matches!(kind, SweepPreset::CyclicPursuit { .. }) {
        return Err(unused("rotation"));
    }
    let time = match time {
        None => kind.natural_time(),
        Some(t) => time_arg(t)?,
    };
    let lams = vector_arg(py, lams, "lams")?;
    let p0 = match p0 {
        Some(p) if !p.is_none() => Some(vector_arg(py, p, "p0")?),
        _ => None,
    };
    let spec = Sweep {
        preset: kind,
        n,
        time,
        p0: p0.as_deref(),
    };
    // The core touches no Python object: the GIL is released for the whole chunk.
    let points: Vec<Option<SweepPoint>> = py
        .detach(|| dy::sweep(&spec, &lams, parallel))
        .map_err(|e| sweep_err(py, e, offset))?;
    let mut main = Columns::new(points.len());
    let mut arrival = Columns::new(points.len());
    let mut defined = Vec::with_capacity(points.len());
    for p in &points {
        defined.push(p.is_some());
        main.push(p.as_ref().map(|p| &p.main));
        arrival.push(p.as_ref().and_then(|p| p.arrival.as_ref()));
    }
    let d = PyDict::new(py);
    d.set_item("defined", PyArray1::from_vec(py, defined))?;
    main.into_dict(py, &d, "")?;
    arrival.into_dict(py, &d, "arrival_")?;
    Ok(d)
}
