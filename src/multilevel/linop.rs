//! The operator traits of [`crate::linop`] for the multilevel operators: products with
//! caller scratch, in Complex64 and (real operators) f64; a multilevel λ-circulant used as a
//! preconditioner is applied as it is (it holds M⁻¹).

use super::circulant::MultilevelCirculant;
use super::toeplitz::MultilevelToeplitz;
use crate::error::Result;
use crate::operator::Op;
use crate::solve::linop::{square_dims, LinearOperator, Precond};
use num_complex::Complex64;

type C = Complex64;

impl LinearOperator<C> for MultilevelCirculant {
    square_dims!(MultilevelCirculant);
    fn scratch_len(&self) -> usize {
        MultilevelCirculant::scratch_len::<C>(self)
    }
    fn apply_with_scratch(&self, x: &[C], y: &mut [C], s: &mut [C], op: Op) -> Result<()> {
        MultilevelCirculant::apply_with_scratch(self, x, y, s, op)
    }
}

/// The real-data products ([`MultilevelCirculant::apply_with_scratch`] on f64); for an
/// operator that is not real, the product is an `InvalidArgument`.
impl LinearOperator<f64> for MultilevelCirculant {
    square_dims!(MultilevelCirculant);
    fn scratch_len(&self) -> usize {
        self.scratch_len::<f64>()
    }
    fn apply_with_scratch(&self, x: &[f64], y: &mut [f64], s: &mut [C], op: Op) -> Result<()> {
        MultilevelCirculant::apply_with_scratch(self, x, y, s, op)
    }
}

impl Precond<C> for MultilevelCirculant {}

impl Precond<f64> for MultilevelCirculant {}

impl LinearOperator<C> for MultilevelToeplitz {
    square_dims!(MultilevelToeplitz);
    fn scratch_len(&self) -> usize {
        MultilevelToeplitz::scratch_len::<C>(self)
    }
    fn apply_with_scratch(&self, x: &[C], y: &mut [C], s: &mut [C], op: Op) -> Result<()> {
        MultilevelToeplitz::apply_with_scratch(self, x, y, s, op)
    }
}

/// The real-data products ([`MultilevelToeplitz::apply_with_scratch`] on f64).
impl LinearOperator<f64> for MultilevelToeplitz {
    square_dims!(MultilevelToeplitz);
    fn scratch_len(&self) -> usize {
        self.scratch_len::<f64>()
    }
    fn apply_with_scratch(&self, x: &[f64], y: &mut [f64], s: &mut [C], op: Op) -> Result<()> {
        MultilevelToeplitz::apply_with_scratch(self, x, y, s, op)
    }
}
