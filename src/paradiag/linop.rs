//! ParaDiag's K ([`AllAtOnce`]) and P_α⁻¹ ([`DiagonalPreconditioner`]) as
//! [`LinearOperator`]s of [`crate::solve::linop`] on the flattened (N_t, N_x) grid.

use super::{AllAtOnce, DiagonalPreconditioner};
use crate::error::{Error, Result};
use crate::operator::Op;
use crate::solve::linop::{LinearOperator, Precond};
use num_complex::Complex64 as C;

/// [`Error::InvalidArgument`] for the transposed products ParaDiag's operators do not have.
fn plain_only(what: &str, op: Op) -> Result<()> {
    if op == Op::Plain {
        return Ok(());
    }
    Err(Error::InvalidArgument(format!(
        "{what} has only the plain product, not {op:?}"
    )))
}

/// A ParaDiag operator on the time-major (N_t, N_x) grid, flattened (size N_t·N_x), by its
/// `method` (`what` names it in errors): complex, its own scratch pool, only [`Op::Plain`].
macro_rules! grid_operator {
    ($t:ty, $method:ident, $what:literal) => {
        impl LinearOperator<C> for $t {
            fn nrows(&self) -> usize {
                self.n_t() * self.n_x()
            }
            fn ncols(&self) -> usize {
                self.n_t() * self.n_x()
            }
            fn is_real(&self) -> bool {
                false
            }
            fn scratch_len(&self) -> usize {
                0
            }
            fn apply_with_scratch(&self, x: &[C], y: &mut [C], _: &mut [C], op: Op) -> Result<()> {
                plain_only($what, op)?;
                self.$method(x, y)
            }
        }
    };
}

// K ([`AllAtOnce::apply_into`]).
grid_operator!(AllAtOnce, apply_into, "the all-at-once operator K");
// P_α⁻¹: the operator is the preconditioner's inverse ([`DiagonalPreconditioner::solve_into`]).
grid_operator!(
    DiagonalPreconditioner,
    solve_into,
    "the ParaDiag preconditioner P_α⁻¹"
);

impl Precond<C> for DiagonalPreconditioner {}
