//! The options and the report of [`Toeplitz::solve`](super::Toeplitz::solve): the method,
//! the preconditioner (M ≈ T, or scipy's M ≈ T⁻¹ as [`Preconditioner::Inverse`]), the
//! stopping parameters and [`SolveInfo`]; the methods themselves are in `solve.rs`.

use crate::error::Result;
use crate::operator::{LambdaCirculant, Op};
use crate::scalar::Scalar;
use crate::solve::linop::{LinearOperator, Precond};
use num_complex::Complex64;

type C = Complex64;

/// The solver of [`Toeplitz::solve`](super::Toeplitz::solve).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Triangular → `Triangular`, Hermitian → CG, otherwise GMRES.
    #[default]
    Auto,
    /// Preconditioned conjugate gradients (Hermitian positive definite T and M).
    Cg,
    /// Right-preconditioned restarted GMRES.
    Gmres,
    /// Substitution (or, for large N·nnz, the λ = 0 λ-circulant solve) of a triangular T.
    Triangular,
    /// Levinson's recursion (Hermitian positive definite T, small N).
    Levinson,
}

/// An operator approximating T⁻¹ (scipy's `M`), applied as is ([`Precond::apply_precond`])
/// in the field of the solve: what [`Preconditioner::Inverse`] holds.
pub trait ApproximateInverse: Precond<f64> + Precond<C> + std::fmt::Debug + Send + Sync {}

impl<T: Precond<f64> + Precond<C> + std::fmt::Debug + Send + Sync> ApproximateInverse for T {}

/// The preconditioner M ≈ T of the iterative methods.
#[derive(Debug, Clone, Default)]
pub enum Preconditioner {
    /// None (M = I).
    None,
    /// [`super::preconditioners::strang`] with λ = 1.
    #[default]
    Strang,
    /// [`super::preconditioners::optimal`] with λ = 1 (T. Chan's).
    Optimal,
    /// A given λ-circulant of size N (boxed: the operator is large).
    Given(Box<LambdaCirculant>),
    /// A given operator of size N approximating T⁻¹ (not M ≈ T: it is applied, not
    /// inverted); real when its [`LinearOperator::is_real`] says so.
    Inverse(std::sync::Arc<dyn ApproximateInverse>),
}

/// [`Preconditioner::Inverse`]'s operator as a sized [`Precond`] (the solvers take one).
pub(crate) struct GivenInverse<'a>(pub(crate) &'a (dyn ApproximateInverse + 'static));

impl<S: Scalar> LinearOperator<S> for GivenInverse<'_>
where
    dyn ApproximateInverse: Precond<S>,
{
    fn nrows(&self) -> usize {
        LinearOperator::<S>::nrows(self.0)
    }
    fn ncols(&self) -> usize {
        LinearOperator::<S>::ncols(self.0)
    }
    fn is_real(&self) -> bool {
        LinearOperator::<S>::is_real(self.0)
    }
    fn scratch_len(&self) -> usize {
        LinearOperator::<S>::scratch_len(self.0)
    }
    fn apply_with_scratch(&self, x: &[S], y: &mut [S], scratch: &mut [C], op: Op) -> Result<()> {
        LinearOperator::<S>::apply_with_scratch(self.0, x, y, scratch, op)
    }
}

impl<S: Scalar> Precond<S> for GivenInverse<'_>
where
    dyn ApproximateInverse: Precond<S>,
{
    fn apply_precond(&self, r: &[S], z: &mut [S], scratch: &mut [C]) -> Result<()> {
        Precond::<S>::apply_precond(self.0, r, z, scratch)
    }
}

/// Options of [`Toeplitz::solve`](super::Toeplitz::solve).
#[derive(Debug, Clone)]
pub struct ToeplitzSolveOptions {
    /// The method.
    pub method: Method,
    /// The preconditioner (iterative methods only).
    pub preconditioner: Preconditioner,
    /// The relative residual ‖b − Tx‖/‖b‖ to reach (default 1e-10).
    pub rtol: f64,
    /// Most iterations (Krylov steps, over all restarts); `None`: 10·N + 100 (for GMRES at
    /// most 10 000). GMRES also stops, not converged, when five restart cycles in a row each
    /// reduce the true residual by less than 0.1 % (stagnation).
    pub maxiter: Option<usize>,
    /// GMRES restart length (default 50).
    pub restart: usize,
    /// The initial guess (default 0).
    pub x0: Option<Vec<C>>,
}

impl Default for ToeplitzSolveOptions {
    fn default() -> Self {
        Self {
            method: Method::Auto,
            preconditioner: Preconditioner::Strang,
            rtol: 1e-10,
            maxiter: None,
            restart: 50,
            x0: None,
        }
    }
}

/// What a solve did.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveInfo {
    /// The method that ran (never `Auto`).
    pub method: Method,
    /// Iterations (CG steps, GMRES Krylov steps; 0 for the direct methods).
    pub iterations: usize,
    /// The final relative residual ‖b − Tx‖₂/‖b‖₂ (recomputed with the accurate product).
    pub residual: f64,
    /// Whether `residual ≤ rtol` (for every method, the direct ones included).
    pub converged: bool,
}
