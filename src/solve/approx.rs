//! The approximate inverse M⁻¹ that the refinement and GMRES are preconditioned with.

use super::{KAPPA_SOLVE, KAPPA_SOLVE_EXACT};
use crate::error::Result;
use crate::operator::LambdaCirculant;
use crate::scale::cdiv;
use crate::spectrum::{self, ModalBasis};
use num_complex::Complex64;

type C = Complex64;

/// x ↦ T·diag(μ⁺)·T⁻¹·x: the inverse (or modal pseudo-inverse) of a diagonalised
/// λ-circulant, through its [`ModalBasis`].
pub(crate) struct DiagonalInverse {
    basis: ModalBasis,
    inv: Vec<C>,
    scratch: Vec<C>,
}

impl DiagonalInverse {
    /// For the λ-circulant (row, λ), λ ≠ 0; modes with |μ| ≤ tol are dropped.
    pub(crate) fn new(row: &[C], lambda: C, tol: f64) -> Result<Self> {
        let mu = spectrum::eigenvalues(row, lambda);
        Ok(Self::from_basis(ModalBasis::new(lambda, &mu)?, tol))
    }

    /// From an operator's own (cached) basis.
    pub(crate) fn of(op: &LambdaCirculant, tol: f64) -> Result<Self> {
        Ok(Self::from_basis(op.modal_basis()?.clone(), tol))
    }

    fn from_basis(basis: ModalBasis, tol: f64) -> Self {
        let inv = basis
            .eigenvalues()
            .iter()
            .map(|&z| {
                if z.norm() > tol {
                    cdiv(C::new(1.0, 0.0), z)
                } else {
                    C::new(0.0, 0.0)
                }
            })
            .collect();
        let scratch = vec![C::new(0.0, 0.0); basis.scratch_len()];
        Self {
            basis,
            inv,
            scratch,
        }
    }

    pub(crate) fn apply(&mut self, x: &[C], y: &mut [C]) {
        self.basis
            .apply_multipliers(x, &self.inv, y, &mut self.scratch);
    }
}

/// The approximate inverse M⁻¹ of step 3 of the module docs.
pub(super) enum Approx {
    /// M⁻¹ = DiagonalInverse(row, λ or λ').
    Direct(DiagonalInverse),
    /// M⁻¹ r = (1/λ)·J·Ψ'⁻¹·J r.
    Flipped(DiagonalInverse, C),
}

impl Approx {
    pub(super) fn new(op: &LambdaCirculant) -> Result<Self> {
        let n = op.n();
        let lam = op.lambda();
        let delta = 1.0 / KAPPA_SOLVE;
        let near = |l: C| {
            if l.norm() == 0.0 {
                C::new(delta, 0.0)
            } else {
                l / l.norm() * delta
            }
        };
        let kappa = op.scaling_condition();
        Ok(
            if kappa <= KAPPA_SOLVE || (lam.norm() > 1.0 && kappa <= KAPPA_SOLVE_EXACT) {
                Approx::Direct(DiagonalInverse::of(op, 0.0)?)
            } else if lam.norm() < 1.0 {
                Approx::Direct(DiagonalInverse::new(op.first_row(), near(lam), 0.0)?)
            } else {
                let m = op.first_row();
                let mut psi = Vec::with_capacity(n);
                psi.push(cdiv(m[0], lam));
                psi.extend((1..n).map(|k| m[n - k]));
                let inv = cdiv(C::new(1.0, 0.0), lam);
                Approx::Flipped(DiagonalInverse::new(&psi, near(inv), 0.0)?, lam)
            },
        )
    }

    pub(super) fn apply(&mut self, r: &[C], y: &mut [C], tmp: &mut [C]) {
        match self {
            Approx::Direct(d) => d.apply(r, y),
            Approx::Flipped(d, lam) => {
                // y = (1/λ)·J·Ψ'⁻¹·J·r.
                tmp.iter_mut()
                    .zip(r.iter().rev())
                    .for_each(|(t, r)| *t = *r);
                d.apply(tmp, y);
                y.reverse();
                let s = cdiv(C::new(1.0, 0.0), *lam);
                y.iter_mut().for_each(|v| *v *= s);
            }
        }
    }
}
