//! Tx = b for a multilevel Toeplitz T by the crate's PCG (Hermitian positive definite T) or
//! GMRES ([`crate::solve::cg`], [`crate::solve::gmres`]) with a multilevel circulant
//! preconditioner. Success only when the true relative residual ‖b − Tx‖/‖b‖ (T's own
//! product, recomputed on the returned x) is finite and ≤ rtol.

use super::circulant::MultilevelCirculant;
use super::preconditioners::{optimal, strang};
use super::solve::ModalInverse;
use super::toeplitz::MultilevelToeplitz;
use crate::error::{check_finite, Error, Result};
use crate::solve::cg::{conjugate_gradient, CgParams};
use crate::solve::gmres::{gmres, GmresParams};
use crate::solve::linop::{Identity, Precond};
use crate::solve::KrylovInfo;
use crate::toeplitz::{ApproximateInverse, GivenInverse};
use num_complex::Complex64;

type C = Complex64;

/// The Krylov method of [`MultilevelToeplitz::solve`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MultilevelMethod {
    /// CG for a Hermitian T, GMRES otherwise.
    #[default]
    Auto,
    /// Preconditioned conjugate gradients (T and M Hermitian positive definite).
    Cg,
    /// Right-preconditioned restarted GMRES.
    Gmres,
}

/// The preconditioner M ≈ T (applied as M⁻¹ through its eigenvalues).
#[derive(Debug, Clone, Default)]
pub enum MultilevelPreconditioner {
    /// None (M = I).
    None,
    /// The level-wise Strang circulant ([`strang`] with every λ_l = 1).
    #[default]
    Strang,
    /// The level-wise T. Chan optimal circulant ([`optimal`] with every λ_l = 1).
    Optimal,
    /// A given multilevel λ-circulant M of T's shape (every λ_l ≠ 0).
    Given(Box<MultilevelCirculant>),
    /// A given operator of size N approximating T⁻¹ (scipy's `M`: applied, not inverted).
    Inverse(std::sync::Arc<dyn ApproximateInverse>),
}

/// Options of [`MultilevelToeplitz::solve`] (scipy's vocabulary).
#[derive(Debug, Clone)]
pub struct MultilevelSolveOptions {
    /// The method.
    pub method: MultilevelMethod,
    /// The preconditioner.
    pub preconditioner: MultilevelPreconditioner,
    /// The relative residual ‖b − Tx‖/‖b‖ to reach (default 1e-10).
    pub rtol: f64,
    /// Most iterations; `None`: the solver's default for N (CG 10N + 100, GMRES
    /// min(10N + 100, 10⁴)).
    pub maxiter: Option<usize>,
    /// GMRES restart length (default 50).
    pub restart: usize,
    /// The initial guess (default 0).
    pub x0: Option<Vec<C>>,
}

impl Default for MultilevelSolveOptions {
    fn default() -> Self {
        Self {
            method: MultilevelMethod::Auto,
            preconditioner: MultilevelPreconditioner::Strang,
            rtol: 1e-10,
            maxiter: None,
            restart: 50,
            x0: None,
        }
    }
}

/// What a solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultilevelSolveInfo {
    /// The method that ran (never `Auto`).
    pub method: MultilevelMethod,
    /// Iterations (CG steps, GMRES Krylov steps).
    pub iterations: usize,
    /// The true relative residual ‖b − Tx‖/‖b‖ of the returned x.
    pub residual: f64,
    /// Whether it is finite and ≤ rtol.
    pub converged: bool,
}

impl MultilevelToeplitz {
    /// x with ‖b − Tx‖ ≤ rtol·‖b‖, or [`Error::NotConverged`] (with the residual reached).
    /// Errors: as [`solve_info`](Self::solve_info).
    pub fn solve(&self, b: &[C], opts: &MultilevelSolveOptions) -> Result<Vec<C>> {
        let (x, info) = self.solve_info(b, opts)?;
        if !info.converged {
            return Err(Error::NotConverged {
                what: "the multilevel Toeplitz solve",
                backward_error: info.residual,
                bound: opts.rtol,
            });
        }
        Ok(x)
    }

    /// The iterate and what the solve did (`converged` false is not an error here, as
    /// scipy's `info`). Errors: [`Error::LengthMismatch`] for b or x0,
    /// [`Error::NonFinite`], [`Error::InvalidArgument`] for an rtol outside (0, 1) or a
    /// preconditioner of another shape, the preconditioner's errors ([`Error::Singular`]),
    /// [`Error::NotPositiveDefinite`] when CG meets an indefinite T or M.
    pub fn solve_info(
        &self,
        b: &[C],
        opts: &MultilevelSolveOptions,
    ) -> Result<(Vec<C>, MultilevelSolveInfo)> {
        let n = self.n();
        super::shape::check_rhs(n, b)?;
        if !(opts.rtol.is_finite() && opts.rtol > 0.0) {
            return Err(Error::InvalidArgument(format!(
                "rtol must be finite and > 0, got {}",
                opts.rtol
            )));
        }
        let mut x = match &opts.x0 {
            Some(x0) if x0.len() != n => {
                return Err(Error::LengthMismatch {
                    expected: n,
                    actual: x0.len(),
                })
            }
            Some(x0) => {
                check_finite("x0", x0)?;
                x0.clone()
            }
            None => crate::alloc::try_filled("the solution", "", n, C::new(0.0, 0.0))?,
        };
        let method = match opts.method {
            MultilevelMethod::Auto if self.is_hermitian() => MultilevelMethod::Cg,
            MultilevelMethod::Auto => MultilevelMethod::Gmres,
            m => m,
        };
        let ones = vec![C::new(1.0, 0.0); self.shape().len()];
        if let MultilevelPreconditioner::Inverse(m) = &opts.preconditioner {
            let size = crate::solve::linop::LinearOperator::<C>::nrows(&**m);
            if size != n {
                return Err(Error::InvalidArgument(format!(
                    "M has size {size}, the matrix N = {n}"
                )));
            }
            let info = run(self, &GivenInverse(&**m), b, &mut x, method, opts)?;
            return Ok((x, MultilevelSolveInfo::of(method, info)));
        }
        let m = match &opts.preconditioner {
            MultilevelPreconditioner::None | MultilevelPreconditioner::Inverse(_) => None,
            MultilevelPreconditioner::Strang => Some(ModalInverse::of(&strang(self, &ones)?)?),
            MultilevelPreconditioner::Optimal => Some(ModalInverse::of(&optimal(self, &ones)?)?),
            MultilevelPreconditioner::Given(c) => {
                if c.shape() != self.shape() {
                    return Err(Error::InvalidArgument(format!(
                        "the preconditioner has shape {:?}, the matrix {:?}",
                        c.shape(),
                        self.shape()
                    )));
                }
                Some(ModalInverse::of(c)?)
            }
        };
        let info = match m {
            Some(m) => run(self, &m, b, &mut x, method, opts)?,
            None => run(self, &Identity::new(n), b, &mut x, method, opts)?,
        };
        Ok((x, MultilevelSolveInfo::of(method, info)))
    }
}

impl MultilevelSolveInfo {
    fn of(method: MultilevelMethod, info: KrylovInfo) -> Self {
        Self {
            method,
            iterations: info.iterations,
            residual: info.residual,
            converged: info.converged,
        }
    }
}

/// The Krylov solve with preconditioner `m`.
fn run(
    t: &MultilevelToeplitz,
    m: &impl Precond<C>,
    b: &[C],
    x: &mut [C],
    method: MultilevelMethod,
    opts: &MultilevelSolveOptions,
) -> Result<KrylovInfo> {
    let n = t.n();
    if method == MultilevelMethod::Cg {
        let mut p = CgParams::for_size(n);
        p.rtol = opts.rtol;
        if let Some(k) = opts.maxiter {
            p.maxiter = k;
        }
        conjugate_gradient(t, m, b, x, p)
    } else {
        let mut p = GmresParams::for_size(n);
        p.rtol = opts.rtol;
        p.restart = opts.restart.max(1);
        if let Some(k) = opts.maxiter {
            p.maxiter = k;
        }
        gmres(t, m, b, x, p)
    }
}
