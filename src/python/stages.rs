//! The private bindings of the s-stage ParaDiag core that `lambdacirc.paradiag.integrate`
//! builds on: `_StageModes` (the per-mode factors W_k, Λ_k of P_α⁻¹: the two halves around
//! the N_t·s shifted solves, which Python makes with its factorisations, and the whole
//! P_α⁻¹ for diagonal M, A) and `_StageAllAtOnce` (K U for diagonal M, A). Arrays have the
//! stage layout (N_t, s, N_x) (or flat); results are complex128 of the input's shape.

use super::convert::{complex_array, map_last_axis_out, new_array, tuple_str, vector_arg, Input};
use crate::paradiag::{Spatial, StageAllAtOnce, StageModes, StageTerm};
use num_complex::Complex64;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;

type C = Complex64;

/// The terms B_j ⊗ S_j ⊗ A_j from columns (J, N_t), stage matrices (J, s, s) and, per term,
/// whether its spatial matrix is M (True) or A (False). Returns (s, terms).
fn terms(
    py: Python<'_>,
    columns: &Bound<'_, PyAny>,
    stage_matrices: &Bound<'_, PyAny>,
    mass: Vec<bool>,
) -> PyResult<(usize, Vec<StageTerm>)> {
    let cols = complex_array(py, columns, "columns")?;
    let st = complex_array(py, stage_matrices, "stage_matrices")?;
    let (j, n_t) = match *cols.shape() {
        [j, n] => (j, n),
        _ => {
            return Err(PyValueError::new_err(format!(
                "columns must have shape (J, N_t), one row per term, got shape {}",
                tuple_str(cols.shape())
            )))
        }
    };
    let s = match *st.shape() {
        [jj, a, b] if jj == j && a == b => a,
        _ => {
            return Err(PyValueError::new_err(format!(
                "stage_matrices must have shape (J, s, s) with J = {j} (one per column), got \
                 shape {}",
                tuple_str(st.shape())
            )))
        }
    };
    if mass.len() != j {
        return Err(PyValueError::new_err(format!(
            "mass must have one entry per term (J = {j}), got {}",
            mass.len()
        )));
    }
    let (c, m) = (cols.to_vec()?, st.to_vec()?);
    let terms = (0..j)
        .map(|t| StageTerm {
            column: c[t * n_t..(t + 1) * n_t].to_vec(),
            stage: m[t * s * s..(t + 1) * s * s].to_vec(),
            spatial: if mass[t] {
                Spatial::Mass
            } else {
                Spatial::Stiffness
            },
        })
        .collect();
    Ok((s, terms))
}

/// The length of a stage-layout array: (N_t, s, N_x) or flat (N_t·s·N_x,).
fn stage_input(x: &Input<'_>, n_t: usize, s: usize, n_x: usize, what: &str) -> PyResult<()> {
    let ok = match *x.shape() {
        [a, b, c] => a == n_t && b == s && c == n_x,
        [a] => n_t.checked_mul(s).and_then(|v| v.checked_mul(n_x)) == Some(a),
        _ => false,
    };
    if ok {
        return Ok(());
    }
    Err(PyValueError::new_err(format!(
        "{what} must have shape (N_t, s, N_x) = ({n_t}, {s}, {n_x}) or flat, got shape {}",
        tuple_str(x.shape())
    )))
}

/// `f(input, output)` on the whole of x (all its entries, in order) into a new array of
/// x's shape, with the GIL released for large work: the stage layout's blocks are not along
/// the last axis, so the kernels take the flat arrays.
fn whole<'py>(
    py: Python<'py>,
    x: &Input<'py>,
    f: impl FnOnce(&[C], &mut [C]) -> crate::error::Result<()> + Send,
) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
    let last = *x.shape().last().unwrap_or(&0);
    map_last_axis_out(py, x, last, None, f)
}

/// The per-mode factors of P_α⁻¹ for an s-stage all-at-once system (private; see
/// ``lambdacirc.paradiag.integrate``): ``_StageModes(n_t, columns, stage_matrices, mass,
/// alpha)`` with columns (J, N_t), stage matrices (J, s, s) and ``mass[j]`` whether term j
/// carries M (else A).
#[pyclass(name = "_StageModes", module = "lambdacirc._core", frozen)]
pub struct PyStageModes {
    inner: Arc<StageModes>,
}

#[pymethods]
impl PyStageModes {
    #[new]
    #[pyo3(text_signature = "(n_t, columns, stage_matrices, mass, alpha)")]
    fn py_new(
        py: Python<'_>,
        n_t: usize,
        columns: &Bound<'_, PyAny>,
        stage_matrices: &Bound<'_, PyAny>,
        mass: Vec<bool>,
        alpha: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let (s, terms) = terms(py, columns, stage_matrices, mass)?;
        let alpha = super::paradiag::alpha_arg(alpha)?;
        let modes = py.detach(|| StageModes::new(n_t, s, &terms, alpha))?;
        Ok(Self {
            inner: Arc::new(modes),
        })
    }

    /// N_t.
    #[getter]
    fn n_t(&self) -> usize {
        self.inner.n_t()
    }

    /// s.
    #[getter]
    fn stages(&self) -> usize {
        self.inner.stages()
    }

    /// max_k cond₁(W_k).
    #[getter]
    fn condition(&self) -> f64 {
        self.inner.condition()
    }

    /// cond(V) = max(|α|, 1/|α|)**((N_t-1)/N_t).
    #[getter]
    fn time_condition(&self) -> f64 {
        self.inner.transform().condition()
    }

    /// λ_{k,i}, shape (N_t, s): the shifted systems are M + λ_{k,i}A.
    #[getter]
    fn shifts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let (n_t, s) = (self.inner.n_t(), self.inner.stages());
        let arr = new_array(py, &[n_t, s])?;
        // SAFETY: the array was just created and not yet handed to Python.
        unsafe { arr.as_slice_mut()? }.copy_from_slice(self.inner.shifts());
        Ok(arr)
    }

    /// (W_k⁻¹G_M⁻¹ ⊗ I)·V⁻¹r for r of shape (N_t, s, N_x) (or flat): row [k, i] is the
    /// right-hand side of the shifted system M + λ_{k,i}A.
    fn to_modes<'py>(
        &self,
        py: Python<'py>,
        r: &Bound<'py, PyAny>,
        n_x: usize,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let x = complex_array(py, r, "r")?;
        stage_input(&x, self.inner.n_t(), self.inner.stages(), n_x, "r")?;
        let m = &self.inner;
        whole(py, &x, |xs, ys| m.to_stage_modes(xs, n_x, ys))
    }

    /// V·(W_k ⊗ I)·y for y of shape (N_t, s, N_x) (or flat) holding the shifted solutions:
    /// the inverse half of ``to_modes``.
    #[allow(clippy::wrong_self_convention)]
    fn from_modes<'py>(
        &self,
        py: Python<'py>,
        y: &Bound<'py, PyAny>,
        n_x: usize,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let x = complex_array(py, y, "y")?;
        stage_input(&x, self.inner.n_t(), self.inner.stages(), n_x, "y")?;
        let m = &self.inner;
        whole(py, &x, |xs, ys| {
            ys.copy_from_slice(xs);
            m.from_stage_modes(ys, n_x)
        })
    }

    /// P_α⁻¹ r for diagonal M = diag(m), A = diag(a) (length N_x), r of shape (N_t, s, N_x)
    /// or flat: in the core, each shifted solve a division.
    fn solve_diagonal<'py>(
        &self,
        py: Python<'py>,
        r: &Bound<'py, PyAny>,
        m: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let mv = vector_arg(py, m, "m")?;
        let av = vector_arg(py, a, "a")?;
        let x = complex_array(py, r, "r")?;
        stage_input(&x, self.inner.n_t(), self.inner.stages(), mv.len(), "r")?;
        let p = &self.inner;
        whole(py, &x, |xs, ys| p.solve_diagonal_into(xs, &mv, &av, ys))
    }

    fn __repr__(&self) -> String {
        format!(
            "_StageModes(n_t={}, stages={}, alpha={})",
            self.inner.n_t(),
            self.inner.stages(),
            self.inner.transform().alpha()
        )
    }
}

/// K = Σ_j B_j ⊗ S_j ⊗ A_j with diagonal M = diag(m), A = diag(a) (private; see
/// ``lambdacirc.paradiag.integrate``): ``_StageAllAtOnce(columns, stage_matrices, mass, m,
/// a)``; ``apply(u)`` for u of shape (N_t, s, N_x) or flat.
#[pyclass(name = "_StageAllAtOnce", module = "lambdacirc._core", frozen)]
pub struct PyStageAllAtOnce {
    inner: Arc<StageAllAtOnce>,
    shape: (usize, usize, usize),
}

#[pymethods]
impl PyStageAllAtOnce {
    #[new]
    #[pyo3(text_signature = "(columns, stage_matrices, mass, m, a)")]
    fn py_new(
        py: Python<'_>,
        columns: &Bound<'_, PyAny>,
        stage_matrices: &Bound<'_, PyAny>,
        mass: Vec<bool>,
        m: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let (s, terms) = terms(py, columns, stage_matrices, mass)?;
        let mv = vector_arg(py, m, "m")?;
        let av = vector_arg(py, a, "a")?;
        let n_t = terms.first().map_or(0, |t| t.column.len());
        let k = StageAllAtOnce::new(s, &terms, &mv, &av)?;
        Ok(Self {
            inner: Arc::new(k),
            shape: (n_t, s, mv.len()),
        })
    }

    /// K u, the result of u's shape.
    fn apply<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<C>>> {
        let x = complex_array(py, u, "u")?;
        let (n_t, s, n_x) = self.shape;
        stage_input(&x, n_t, s, n_x, "u")?;
        let k = &self.inner;
        whole(py, &x, |xs, ys| {
            ys.copy_from_slice(&k.apply(xs)?);
            Ok(())
        })
    }

    fn __repr__(&self) -> String {
        let (n_t, s, n_x) = self.shape;
        format!("_StageAllAtOnce(n_t={n_t}, stages={s}, n_x={n_x})")
    }
}
