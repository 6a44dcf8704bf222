//! Solving Φx = b accurately for every λ, including λ = 0.
//!
//! # Method
//! 1. **Singularity.** Φ is singular iff some μ_l = 0. With the tolerance
//!    τ = rtol·max|μ| (default rtol = N·ε, as `scipy.linalg.solve_circulant`), an operator with
//!    min|μ| ≤ τ is singular: [`LambdaCirculant::solve`] returns [`Error::Singular`], and
//!    [`SolveOptions::singular`] = [`Singular::LeastSquares`] gives instead the *modal*
//!    pseudo-inverse solution x = T·diag(μ⁺)·T⁻¹·b (μ⁺_l = 1/μ_l, or 0 on the singular modes;
//!    T = D·F is the eigenvector matrix). For |λ| = 1, T is unitary and this is the
//!    minimum-norm least-squares solution (scipy's `singular='lstsq'`); for |λ| ≠ 1 it is the
//!    solution on the non-singular modes, which differs from the Moore–Penrose one.
//! 2. **Approximate inverse.** M⁻¹ = T'·diag(1/μ')·T'⁻¹ for a nearby well-scaled operator:
//!    * κ(D) ≤ [`KAPPA_SOLVE`]: Φ itself.
//!    * |λ| < 1 with κ(D) larger (this includes λ = 0, where Φ has no diagonalisation): the
//!      λ'-circulant with the same row and λ' = δ·λ/|λ| (λ' = δ for λ = 0), δ = 1/KAPPA_SOLVE.
//!      Then M⁻¹Φ − I = (λ − λ')·M⁻¹L (L the strictly lower part of the Toeplitz matrix of m)
//!      is of size about δ·‖M⁻¹L‖.
//!    * |λ| > 1 with κ(D) larger: Φ = λ·Ψᵀ = λ·JΨJ, where Ψ is the (1/λ)-circulant with first
//!      row ψ_0 = m_0/λ, ψ_{N−k} = m_k, and Ψ is approximated as in the previous case.
//! 3. **Refinement.** x ← x + M⁻¹(b − Φx) with the accurate product of
//!    [`crate::operator`], until the correction is below 2ε‖x‖ or stops shrinking. Each step
//!    contracts the error by about max(δ‖M⁻¹L‖, ε·κ(D')·κ(C')) ≈ 1e-6, so two to four steps
//!    reach the forward error κ(Φ)·ε that a backward-stable dense solve would give.
//!
//! When κ(D) ≤ [`KAPPA_NO_REFINE`] (|λ| ≈ 1) the first approximation is already as accurate
//! as a dense solve and no refinement is done.

use crate::error::{check_finite, Error, Result};
use crate::operator::{LambdaCirculant, Op};
use crate::spectrum::{self, ModalBasis};
use num_complex::Complex64;

type C = Complex64;

/// Largest κ(D) at which the approximate inverse is built from Φ's own λ.
pub const KAPPA_SOLVE: f64 = 1e6;

/// Largest κ(D) at which the first approximation is returned without refinement.
pub const KAPPA_NO_REFINE: f64 = 4.0;

/// What [`LambdaCirculant::solve_with`] does with a singular operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Singular {
    /// Return [`Error::Singular`].
    #[default]
    Error,
    /// Return the modal pseudo-inverse solution (see the module docs).
    LeastSquares,
}

/// Options for [`LambdaCirculant::solve_with`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveOptions {
    /// What to do when Φ is singular.
    pub singular: Singular,
    /// Relative singularity tolerance; `None` means N·ε.
    pub rtol: Option<f64>,
}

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
                    1.0 / z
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

/// The approximate inverse M⁻¹ of step 2 of the module docs.
enum Approx {
    /// M⁻¹ = DiagonalInverse(row, λ or λ').
    Direct(DiagonalInverse),
    /// M⁻¹ r = (1/λ)·J·Ψ'⁻¹·J r.
    Flipped(DiagonalInverse, C),
}

impl Approx {
    fn new(op: &LambdaCirculant) -> Result<Self> {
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
        Ok(if op.scaling_condition() <= KAPPA_SOLVE {
            Approx::Direct(DiagonalInverse::of(op, 0.0)?)
        } else if lam.norm() < 1.0 {
            Approx::Direct(DiagonalInverse::new(op.first_row(), near(lam), 0.0)?)
        } else {
            let m = op.first_row();
            let mut psi = Vec::with_capacity(n);
            psi.push(m[0] / lam);
            psi.extend((1..n).map(|k| m[n - k]));
            let inv = C::new(1.0, 0.0) / lam;
            Approx::Flipped(DiagonalInverse::new(&psi, near(inv), 0.0)?, lam)
        })
    }

    fn apply(&mut self, r: &[C], y: &mut [C], tmp: &mut [C]) {
        match self {
            Approx::Direct(d) => d.apply(r, y),
            Approx::Flipped(d, lam) => {
                // y = (1/λ)·J·Ψ'⁻¹·J·r.
                tmp.iter_mut()
                    .zip(r.iter().rev())
                    .for_each(|(t, r)| *t = *r);
                d.apply(tmp, y);
                y.reverse();
                let s = C::new(1.0, 0.0) / *lam;
                y.iter_mut().for_each(|v| *v *= s);
            }
        }
    }
}

fn norm(v: &[C]) -> f64 {
    v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

impl LambdaCirculant {
    /// The singularity tolerance τ = rtol·max|μ| and the index and modulus of the smallest μ.
    fn singular_mode(&self, rtol: Option<f64>) -> (f64, usize, f64) {
        let mu = self.eigenvalues();
        let max = mu.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let tol = rtol.unwrap_or(self.n() as f64 * f64::EPSILON) * max;
        let (l, m) = mu
            .iter()
            .enumerate()
            .map(|(l, z)| (l, z.norm()))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        (tol, l, m)
    }

    /// The [`Error::Singular`] describing the smallest eigenvalue.
    pub(crate) fn singular_error(&self) -> Error {
        let (tolerance, mode, modulus) = self.singular_mode(None);
        Error::Singular {
            mode,
            modulus,
            tolerance,
        }
    }

    /// Whether Φ is singular to the default tolerance N·ε·max|μ|.
    pub fn is_singular(&self) -> bool {
        let (tol, _, m) = self.singular_mode(None);
        m <= tol
    }

    /// x with Φx = b; [`Error::Singular`] if Φ is singular. See [`crate::solve`] for the
    /// method and its accuracy.
    ///
    /// ```
    /// use lambdacirc::{Complex64, LambdaCirculant};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// // λ = 0: an upper-triangular Toeplitz matrix, which has no eigenbasis.
    /// let phi = LambdaCirculant::new(vec![c(2.0), c(1.0), c(0.5)], c(0.0))?;
    /// let x = phi.solve(&[c(1.0), c(1.0), c(1.0)])?;
    /// let r = phi.apply(&x)?;
    /// assert!(r.iter().all(|ri| (ri - c(1.0)).norm() < 1e-14));
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn solve(&self, b: &[C]) -> Result<Vec<C>> {
        self.solve_with(b, SolveOptions::default())
    }

    /// [`solve`](Self::solve) with options (singular handling, tolerance).
    pub fn solve_with(&self, b: &[C], opts: SolveOptions) -> Result<Vec<C>> {
        let n = self.n();
        if b.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: b.len(),
            });
        }
        check_finite("b", b)?;
        if let Some(r) = opts.rtol {
            if !(r.is_finite() && r >= 0.0) {
                return Err(Error::InvalidArgument(format!(
                    "rtol must be finite and ≥ 0, got {r}"
                )));
            }
        }
        let (tol, mode, modulus) = self.singular_mode(opts.rtol);
        if modulus <= tol {
            return match opts.singular {
                Singular::Error => Err(Error::Singular {
                    mode,
                    modulus,
                    tolerance: tol,
                }),
                Singular::LeastSquares => {
                    if self.lambda() == C::new(0.0, 0.0) {
                        return Err(Error::InvalidArgument(
                            "a singular operator with lambda = 0 is nilpotent and has no modal \
                             decomposition, so it has no modal least-squares solution"
                                .into(),
                        ));
                    }
                    let mut d = DiagonalInverse::of(self, tol)?;
                    let mut x = vec![C::new(0.0, 0.0); n];
                    d.apply(b, &mut x);
                    Ok(x)
                }
            };
        }
        let mut x = vec![C::new(0.0, 0.0); n];
        if let Some(lu) = self.small_dense_solve(b) {
            return Ok(lu);
        }
        let mut approx = Approx::new(self)?;
        let mut tmp = vec![C::new(0.0, 0.0); n];
        approx.apply(b, &mut x, &mut tmp);
        if self.scaling_condition() <= KAPPA_NO_REFINE {
            return Ok(x);
        }
        let mut r = vec![C::new(0.0, 0.0); n];
        let mut dx = vec![C::new(0.0, 0.0); n];
        let mut last = f64::INFINITY;
        for _ in 0..50 {
            self.apply_unchecked(&x, &mut r, Op::N)?;
            r.iter_mut().zip(b).for_each(|(r, b)| *r = b - *r);
            approx.apply(&r, &mut dx, &mut tmp);
            let ndx = norm(&dx);
            if !ndx.is_finite() || ndx >= last {
                break;
            }
            x.iter_mut().zip(&dx).for_each(|(x, d)| *x += d);
            if ndx <= 2.0 * f64::EPSILON * norm(&x) {
                break;
            }
            last = ndx;
        }
        if x.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(Error::Overflow {
                what: "the solution",
            });
        }
        Ok(x)
    }

    /// For N ≤ 16 a dense LU solve with partial pivoting (nalgebra) is both exact enough and
    /// cheapest.
    fn small_dense_solve(&self, b: &[C]) -> Option<Vec<C>> {
        if self.n() > crate::operator::DIRECT_MAX {
            return None;
        }
        let a = self.to_dense();
        let rhs = nalgebra::DVector::from_column_slice(b);
        a.lu().solve(&rhs).map(|v| v.as_slice().to_vec())
    }

    /// Solve for each of the B right-hand sides stored contiguously (B×N, row-major).
    pub fn solve_batch(&self, b: &[C], opts: SolveOptions) -> Result<Vec<C>> {
        let n = self.n();
        if !b.len().is_multiple_of(n) {
            return Err(Error::BatchShape { n, len: b.len() });
        }
        let mut out = Vec::with_capacity(b.len());
        for bi in b.chunks_exact(n) {
            out.extend(self.solve_with(bi, opts)?);
        }
        Ok(out)
    }
}
