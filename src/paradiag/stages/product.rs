//! K U for the stage form with diagonal spatial matrices (see [`super`]).

use super::super::all_at_once::{time_operators, time_product_into};
use super::super::check_grid;
use super::{check_terms, Spatial, StageTerm};
use crate::alloc::{checked_len, try_filled};
use crate::error::{Error, Result};
use crate::operator::LambdaCirculant;
use num_complex::Complex64 as C;

/// K = Σ_j B_j ⊗ S_j ⊗ A_j with diagonal M = diag(m), A = diag(a): the all-at-once operator
/// of an s-stage method whose spatial operators are already diagonalised.
#[derive(Clone, Debug)]
pub struct StageAllAtOnce {
    n_t: usize,
    stages: usize,
    terms: Vec<StageTerm>,
    /// B_j as λ = 0 time operators, built once (their plans and kernels reused per product).
    ops: Vec<LambdaCirculant>,
    m: Vec<C>,
    a: Vec<C>,
    /// N_t·s·N_x, checked at construction.
    size: usize,
}

impl StageAllAtOnce {
    /// The operator of the terms with M = diag(m), A = diag(a).
    ///
    /// # Errors
    /// As [`StageModes::new`](super::StageModes::new) for the terms; [`Error::LengthMismatch`]
    /// when m and a differ in length or a column's length is not that of the first,
    /// [`Error::InvalidArgument`] for empty m or columns, [`Error::NonFinite`] for NaN/∞.
    pub fn new(stages: usize, terms: &[StageTerm], m: &[C], a: &[C]) -> Result<Self> {
        check_terms(stages, terms)?;
        let n_t = terms[0].column.len();
        if n_t == 0 || m.is_empty() {
            return Err(Error::InvalidArgument(
                "the stage form needs N_t ≥ 1 and N_x ≥ 1".into(),
            ));
        }
        for t in terms {
            if t.column.len() != n_t {
                return Err(Error::LengthMismatch {
                    expected: n_t,
                    actual: t.column.len(),
                });
            }
            crate::error::check_finite("the time columns", &t.column)?;
        }
        if a.len() != m.len() {
            return Err(Error::LengthMismatch {
                expected: m.len(),
                actual: a.len(),
            });
        }
        crate::error::check_finite("the mass diagonal", m)?;
        crate::error::check_finite("the stiffness diagonal", a)?;
        let width = checked_len::<C>("the stage layout", "", stages, m.len())?;
        let size = checked_len::<C>("the (N_t, s, N_x) array", "", n_t, width)?;
        let columns: Vec<Vec<C>> = terms.iter().map(|t| t.column.clone()).collect();
        Ok(Self {
            n_t,
            stages,
            terms: terms.to_vec(),
            ops: time_operators(&columns)?,
            m: m.to_vec(),
            a: a.to_vec(),
            size,
        })
    }

    /// N_t·s·N_x, the length of U.
    #[must_use]
    pub fn size(&self) -> usize {
        self.size
    }

    /// K U for U of shape (N_t, s, N_x), flat.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] when U has the wrong length, [`Error::NonFinite`] for NaN/∞
    /// in U, [`Error::Overflow`] when the product overflows; allocation failures as
    /// [`Error::TooLarge`].
    pub fn apply(&self, u: &[C]) -> Result<Vec<C>> {
        let (s, n_x) = (self.stages, self.m.len());
        let width = s * n_x; // ≤ size, checked at construction
        check_grid(self.n_t, width, u.len(), self.size)?;
        let mut out = try_filled("K U", "", self.size, C::new(0.0, 0.0))?;
        // One term at a time: B_j U along time on the (N_t, s·N_x) layout, then S_j ⊗ A_j.
        let mut bu = try_filled("B_j U", "", self.size, C::new(0.0, 0.0))?;
        for ((t, op), diag) in self
            .terms
            .iter()
            .zip(&self.ops)
            .zip(self.terms.iter().map(|t| match t.spatial {
                Spatial::Mass => &self.m,
                Spatial::Stiffness => &self.a,
            }))
        {
            time_product_into(op, u, width, &mut bu)?;
            for (o, b) in out.chunks_mut(width).zip(bu.chunks(width)) {
                for i in 0..s {
                    let oi = &mut o[i * n_x..(i + 1) * n_x];
                    for l in 0..s {
                        let sil = t.stage[i * s + l];
                        if sil == C::new(0.0, 0.0) {
                            continue;
                        }
                        let bl = &b[l * n_x..(l + 1) * n_x];
                        for ((y, x), d) in oi.iter_mut().zip(bl).zip(diag) {
                            *y += sil * d * x;
                        }
                    }
                }
            }
        }
        if out.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(Error::Overflow { what: "K U" });
        }
        Ok(out)
    }
}
