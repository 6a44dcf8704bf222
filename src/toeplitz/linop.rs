//! [`Toeplitz`] as a [`LinearOperator`] of [`crate::solve::linop`] (complex, and real where
//! T is real), so the Krylov solvers of [`crate::solve`] run on it.

use super::Toeplitz;
use crate::error::Result;
use crate::operator::Op;
use crate::solve::linop::{square_dims, LinearOperator};
use num_complex::Complex64 as C;

/// Toeplitz products take their scratch from the kernels' pools (`scratch_len` 0).
impl LinearOperator<C> for Toeplitz {
    square_dims!(Toeplitz);
    fn scratch_len(&self) -> usize {
        0
    }
    fn apply_with_scratch(&self, x: &[C], y: &mut [C], _: &mut [C], op: Op) -> Result<()> {
        self.apply_into(x, y, op)
    }
}

/// The real-data products ([`Toeplitz::apply_into`] on f64 vectors); [`crate::error::Error::InvalidArgument`] for a
/// T that is not real.
impl LinearOperator<f64> for Toeplitz {
    square_dims!(Toeplitz);
    fn scratch_len(&self) -> usize {
        0
    }
    fn apply_with_scratch(&self, x: &[f64], y: &mut [f64], _: &mut [C], op: Op) -> Result<()> {
        self.apply_into(x, y, op)
    }
}
