//! Solving Φx = b, backward stable for every λ (including 0) and every scale of the entries.
//!
//! # Contract
//! Every x that [`LambdaCirculant::solve`] returns has the normwise backward error
//! η = ‖Φx − b‖₂/(‖Φ‖₂‖x‖₂) ≤ [`BACKWARD_ERROR_C`]·N·ε, so its forward error is what κ(Φ)
//! allows (≈ κ(Φ)·η, as a dense LU solve). Where the method below cannot reach that, the
//! result is an error that says so — [`Error::NotConverged`] with the backward error reached
//! — never the unfinished iterate; an x that overflows is [`Error::Overflow`].
//! NotConverged can occur only for N > 512 (beyond the dense fallback, step 5) where neither
//! the refinement nor GMRES reaches the bound (very large κ(Φ), or |λ| > 1e12 with an
//! unfavourable row).
//!
//! # Method
//! 1. **Scaling.** Entries and right-hand side are scaled by powers of two, exactly: if the
//!    largest entry of Φ (the larger of |m_k| and |λm_k|, from the binary exponents, so that
//!    λm_k is never formed) lies outside 2^±100 (`SAFE_EXPONENT`), Φ is replaced by 2^−e·Φ with
//!    entries of size about 1, and likewise b by 2^−f·b; x is scaled back by 2^(f−e) at the
//!    end. Every step below is homogeneous (a power-of-two scaling of Φ or b scales its result
//!    exactly), so solve(2^k·Φ, b) = 2^−k·solve(Φ, b) bit for bit wherever nothing under- or
//!    overflows, with or without this step; norms and divisions never form |z|² of a raw
//!    entry (`src/solve/scale.rs`).
//! 2. **Singularity.** Φ is singular iff some μ_l = 0. With the tolerance
//!    τ = rtol·max|μ| (default rtol = N·ε, as `scipy.linalg.solve_circulant`), an operator with
//!    min|μ| ≤ τ is singular: [`LambdaCirculant::solve`] returns [`Error::Singular`], and
//!    [`SolveOptions::singular`] = [`Singular::LeastSquares`] gives instead the *modal*
//!    pseudo-inverse solution x = T·diag(μ⁺)·T⁻¹·b (μ⁺_l = 1/μ_l, or 0 on the singular modes;
//!    T = D·F is the eigenvector matrix). For |λ| = 1, T is unitary and this is the
//!    minimum-norm least-squares solution (scipy's `singular='lstsq'`); for |λ| ≠ 1 it is the
//!    solution on the non-singular modes, which differs from the Moore–Penrose one.
//! 3. **Approximate inverse.** M⁻¹ = T'·diag(1/μ')·T'⁻¹ for a nearby well-scaled operator:
//!    * κ(D) ≤ `KAPPA_SOLVE` = 1e6, or |λ| > 1 and κ(D) ≤ `KAPPA_SOLVE_EXACT` = 1e12: Φ
//!      itself. Its rounding errors grow like ε·κ(D), so ‖I − M⁻¹Φ‖ grows like ε·κ(D) and
//!      the refinement still contracts up to these κ.
//!    * |λ| < 1 with κ(D) larger (this includes λ = 0, where Φ has no diagonalisation): the
//!      λ'-circulant with the same row and λ' = δ·λ/|λ| (λ' = δ for λ = 0), δ = 1/KAPPA_SOLVE.
//!      Then M⁻¹Φ − I = (λ − λ')·M⁻¹L (L the strictly lower part of the Toeplitz matrix of m)
//!      is of size about δ·‖M⁻¹L‖.
//!    * |λ| > 1 with κ(D) > KAPPA_SOLVE_EXACT: Φ = λ·Ψᵀ = λ·JΨJ, where Ψ is the
//!      (1/λ)-circulant with first row ψ_0 = m_0/λ, ψ_{N−k} = m_k, approximated as in the
//!      previous case. (Below KAPPA_SOLVE_EXACT Φ itself is much better: Ψ's diagonal m_0/λ
//!      is small, so moving 1/λ to δ perturbs Ψ by more than its smallest singular value, and
//!      ‖I − M⁻¹Φ‖ exceeds 1.)
//! 4. **Certified refinement.** r = b − Φx with the accurate product of [`crate::operator`],
//!    whose normwise error is a few ε·‖Φ‖‖x‖; x is accepted as soon as
//!    η̂ = √N·‖r‖/(‖Φ‖_F·‖x‖) ≤ 2·N·ε. Since ‖Φ‖₂ ≤ ‖Φ‖_F, η̂ bounds the backward error η
//!    (up to the residual's own rounding, which [`BACKWARD_ERROR_C`] = 3 leaves room for);
//!    ‖Φ‖_F is exact from the row (m_d appears N−d times, λm_d d times). Otherwise
//!    x ← x + M⁻¹r, as long as each step at least halves η̂. Each step contracts the error by
//!    ‖I − M⁻¹Φ‖ (above), so well-conditioned systems take one to three steps.
//! 5. **Fallbacks.** If the refinement stagnates above the bound: GMRES right-preconditioned
//!    with M⁻¹ (`src/solve/fallback.rs`), certified the same way; then, for N ≤ 512
//!    (`DENSE_FALLBACK_MAX`), a dense LU with partial pivoting refined and certified the same
//!    way; otherwise [`Error::NotConverged`]. For N ≤ 16 (where products use the direct sum)
//!    the dense LU is the method (it is cheapest there).
//!
//! When κ(D) ≤ 4 (`KAPPA_NO_REFINE`; |λ| ≈ 1) the first approximation is returned without a
//! residual: there it is backward stable by construction. With Φ = D·Circ·D⁻¹ and Circ
//! normal, the rounding errors of the two FFTs and the division contribute at most
//! κ(D)²·c·log₂N·ε·‖Φ‖‖x‖ to the residual (the error of F·D⁻¹b is mapped back through
//! D·F⁻¹, never through diag(1/μ)), which is ≤ 16·c·log₂N·ε, inside the contract.
//!
//! # Krylov solvers for any operator
//! [`cg`] (preconditioned conjugate gradients) and [`gmres`] (right-preconditioned restarted
//! GMRES) solve Ax = b for any [`crate::solve::linop::LinearOperator`] A and
//! [`crate::solve::linop::Precond`] M⁻¹, in f64 or Complex64 ([`Scalar`]); the Toeplitz solves use
//! them.
//!
//! The thresholds named above are private tuning constants (a retune is not an API change);
//! only [`BACKWARD_ERROR_C`], the contract, is public.

mod approx;
pub mod cg;
mod dense;
mod fallback;
pub mod gmres;
pub(crate) mod krylov;
pub mod linop;

use crate::error::{check_finite, Error, Result};
use crate::operator::{LambdaCirculant, Op, DIRECT_MAX};
use crate::pow2::{exponent, scalbn, scalbn_c};
use crate::scale::{max_abs, max_part, norm2};
use approx::Approx;
pub(crate) use approx::DiagonalInverse;
use num_complex::Complex64;
use std::borrow::Cow;

pub use krylov::{KrylovInfo, Scalar};

type C = Complex64;

/// Largest κ(D) at which the approximate inverse is built from Φ's own λ for |λ| < 1: its
/// error grows like ε·κ(D), and up to here the refinement contracts in a few steps; beyond,
/// the λ' = δ·λ/|λ| neighbour (δ = 1/KAPPA_SOLVE) is the better approximation.
pub(crate) const KAPPA_SOLVE: f64 = 1e6;

/// Largest κ(D) at which the approximate inverse is built from Φ's own λ for |λ| > 1: its
/// error ε·κ(D) still lets the refinement contract up to here, where the transposed
/// alternative (1/λ moved to δ) perturbs Ψ's small diagonal m_0/λ by more than Ψ's smallest
/// singular value.
pub(crate) const KAPPA_SOLVE_EXACT: f64 = 1e12;

/// Largest κ(D) at which the first approximation is returned without refinement: its residual
/// is at most κ(D)²·c·log₂N·ε·‖Φ‖‖x‖ (module docs), inside the contract up to here.
pub(crate) const KAPPA_NO_REFINE: f64 = 4.0;

/// The solve contract: every returned x has η ≤ BACKWARD_ERROR_C·N·ε (module docs). The
/// certificate accepts η̂ ≤ 2Nε, and one more N·ε covers the rounding of the residual that
/// certifies it. Public so that callers can state or check the bound.
pub const BACKWARD_ERROR_C: f64 = 3.0;

/// Entries (and right-hand sides) whose largest binary exponent lies in
/// [−SAFE_EXPONENT, SAFE_EXPONENT] are used as they are; others are scaled by a power of two
/// first. Inside this range no square, product or sum the solver forms can leave the normal
/// range of f64 for N ≤ 2^40 and κ(Φ) ≤ 2^300.
pub(crate) const SAFE_EXPONENT: i32 = 100;

/// Largest N for which a dense LU is the last fallback: its N² entries and O(N³) work stay
/// small next to a solve's other costs up to here.
pub(crate) const DENSE_FALLBACK_MAX: usize = 512;

/// Largest number of refinement steps.
const MAX_REFINE: usize = 30;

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

/// The backward-error certificate of step 4 of the module docs.
pub(crate) struct Certificate {
    frobenius: f64,
    sqrt_n: f64,
    bound: f64,
}

impl Certificate {
    fn new(op: &LambdaCirculant) -> Self {
        let n = op.n();
        let lam = op.lambda().norm();
        // ‖Φ‖_F² = Σ_d (N−d)|m_d|² + d|λm_d|²; the entries are within 2^±SAFE_EXPONENT here.
        let f2: f64 = op
            .first_row()
            .iter()
            .enumerate()
            .map(|(d, m)| {
                let a = m.norm();
                let w = lam * a;
                (n - d) as f64 * a * a + d as f64 * w * w
            })
            .sum();
        Self {
            frobenius: f2.sqrt(),
            sqrt_n: (n as f64).sqrt(),
            bound: 2.0 * n as f64 * f64::EPSILON,
        }
    }

    fn frobenius(&self) -> f64 {
        self.frobenius
    }

    /// r = b − Φx with the accurate product ([`product`]).
    fn residual(&self, op: &LambdaCirculant, b: &[C], x: &[C], r: &mut [C]) -> Result<()> {
        product(op, x, r)?;
        r.iter_mut().zip(b).for_each(|(r, b)| *r = b - *r);
        Ok(())
    }

    /// η̂ = √N·‖r‖/(‖Φ‖_F‖x‖) (NaN for a non-finite x, ∞ for x = 0 ≠ r).
    fn eta(&self, r: &[C], x: &[C]) -> f64 {
        let nr = norm2(r);
        if nr == 0.0 {
            return 0.0;
        }
        nr / norm2(x) / self.frobenius * self.sqrt_n
    }

    fn accepts(&self, eta: f64) -> bool {
        eta <= self.bound
    }

    /// The largest ‖r‖ accepted for an x of norm `nx`.
    fn bound_residual(&self, nx: f64) -> f64 {
        self.bound / self.sqrt_n * self.frobenius * nx
    }
}

/// An operator with entries of size about 1: Φ itself, or 2^−e·Φ (step 1 of the module docs).
struct Normalized<'a> {
    op: Cow<'a, LambdaCirculant>,
    exp: i32,
}

impl<'a> Normalized<'a> {
    fn of(op: &'a LambdaCirculant) -> Result<Self> {
        let row = op.first_row();
        let n = row.len();
        let lam = op.lambda();
        // The binary exponent of the largest entry, from exponents only (λm_k is not formed).
        let e_lam = exponent(max_part(lam)).unwrap_or(i32::MIN / 2).max(0);
        let e_row = |v: &[C]| exponent(max_abs(v));
        let e = match (
            e_row(&row[..1]),
            (n > 1).then(|| e_row(&row[1..])).flatten(),
        ) {
            (a, Some(b)) => Some(a.unwrap_or(i32::MIN).max(b + e_lam)),
            (a, None) => a,
        };
        let Some(e) = e.filter(|e| e.abs() > SAFE_EXPONENT) else {
            return Ok(Self {
                op: Cow::Borrowed(op),
                exp: 0,
            });
        };
        let scaled = row.iter().map(|z| scalbn_c(*z, -e)).collect();
        Ok(Self {
            op: Cow::Owned(LambdaCirculant::new(scaled, lam)?),
            exp: e,
        })
    }
}

/// `v` scaled by 2^−f into 2^±SAFE_EXPONENT (or as it is), and f.
fn normalized_vec(v: &[C]) -> (Cow<'_, [C]>, i32) {
    // (For v = 0 there is no exponent: v stays as it is.)
    match exponent(max_abs(v)).filter(|f| f.abs() > SAFE_EXPONENT) {
        Some(f) => (Cow::Owned(v.iter().map(|z| scalbn_c(*z, -f)).collect()), f),
        None => (Cow::Borrowed(v), 0),
    }
}

/// x·2^k in place for a finite x; [`Error::Overflow`] if an entry overflows.
fn unscale(x: &mut [C], k: i32) -> Result<()> {
    if k == 0 {
        return Ok(());
    }
    x.iter_mut().for_each(|z| *z = scalbn_c(*z, k));
    if x.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(Error::Overflow {
            what: "the solution",
        });
    }
    Ok(())
}

/// The singularity tolerance τ = rtol·max|μ| (rtol default N·ε) and the index and modulus
/// of the smallest |μ| among the eigenvalues `mu` of an operator of size n: the one rule of
/// "singular" for the λ-circulants of every level count.
pub(crate) fn smallest_mode(mu: &[C], n: usize, rtol: Option<f64>) -> (f64, usize, f64) {
    let max = mu.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let tol = rtol.unwrap_or(n as f64 * f64::EPSILON) * max;
    let (l, m) = mu
        .iter()
        .enumerate()
        .map(|(l, z)| (l, z.norm()))
        .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
    (tol, l, m)
}

impl LambdaCirculant {
    /// [`smallest_mode`] of this operator's own eigenvalues (no scaling).
    fn singular_mode_unscaled(&self, rtol: Option<f64>) -> (f64, usize, f64) {
        smallest_mode(self.eigenvalues(), self.n(), rtol)
    }

    /// [`singular_mode_unscaled`](Self::singular_mode_unscaled) of the normalized operator,
    /// with τ and |μ| scaled back (they may then over- or underflow, but not the test).
    fn singular_mode(&self, rtol: Option<f64>) -> Result<(bool, Error)> {
        let norm = Normalized::of(self)?;
        let (tol, mode, modulus) = norm.op.singular_mode_unscaled(rtol);
        Ok((
            modulus <= tol,
            Error::Singular {
                mode,
                modulus: scalbn(modulus, norm.exp),
                tolerance: scalbn(tol, norm.exp),
            },
        ))
    }

    /// The [`Error::Singular`] describing the smallest eigenvalue.
    pub(crate) fn singular_error(&self) -> Error {
        match self.singular_mode(None) {
            Ok((_, e)) | Err(e) => e,
        }
    }

    /// Whether Φ is singular to the default tolerance N·ε·max|μ| (computed on 2^−e·Φ for
    /// entries outside 2^±100, so it does not overflow).
    pub fn is_singular(&self) -> bool {
        self.singular_mode(None).map(|(s, _)| s).unwrap_or(false)
    }

    /// x with Φx = b, backward stable (see [`crate::solve`] for the method and its contract);
    /// [`Error::Singular`] if Φ is singular, [`Error::NotConverged`] if no method reached the
    /// backward-error bound, [`Error::Overflow`] if x overflows.
    ///
    /// ```
    /// use lambdacirc::{Complex64, LambdaCirculant, Op};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// // λ = 0: an upper-triangular Toeplitz matrix, which has no eigenbasis.
    /// let phi = LambdaCirculant::new(vec![c(2.0), c(1.0), c(0.5)], c(0.0))?;
    /// let x = phi.solve(&[c(1.0), c(1.0), c(1.0)])?;
    /// let r = phi.apply(&x, Op::Plain)?;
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
        let norm = Normalized::of(self)?;
        let op: &LambdaCirculant = &norm.op;
        let (bs, f) = normalized_vec(b);
        let (tol, mode, modulus) = op.singular_mode_unscaled(opts.rtol);
        if modulus <= tol {
            return match opts.singular {
                Singular::Error => Err(Error::Singular {
                    mode,
                    modulus: scalbn(modulus, norm.exp),
                    tolerance: scalbn(tol, norm.exp),
                }),
                Singular::LeastSquares => {
                    if self.lambda() == C::new(0.0, 0.0) {
                        return Err(Error::InvalidArgument(
                            "a singular operator with lambda = 0 is nilpotent and has no modal \
                             decomposition, so it has no modal least-squares solution"
                                .into(),
                        ));
                    }
                    let mut d = DiagonalInverse::of(op, tol)?;
                    let mut x = vec![C::new(0.0, 0.0); n];
                    d.apply(&bs, &mut x);
                    if !x.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
                        return Err(Error::Overflow {
                            what: "the solution",
                        });
                    }
                    unscale(&mut x, f - norm.exp)?;
                    Ok(x)
                }
            };
        }
        let mut x = certified_solve(op, &bs)?;
        unscale(&mut x, f - norm.exp)?;
        Ok(x)
    }

    /// Solve for each of the B right-hand sides stored contiguously (B×N, row-major).
    pub fn solve_batch(&self, b: &[C], opts: SolveOptions) -> Result<Vec<C>> {
        let n = self.n();
        if !b.len().is_multiple_of(n) {
            return Err(Error::BatchShape { n, len: b.len() });
        }
        let mut out = crate::alloc::try_with_capacity("the batched solution", "", b.len())?;
        for bi in b.chunks_exact(n) {
            out.extend(self.solve_with(bi, opts)?);
        }
        Ok(out)
    }
}

/// x with Φx = b and certified backward error, for a normalized, non-singular Φ and a
/// normalized b (steps 3–5 of the module docs). The x returned is finite: a certified one
/// has a finite η̂, and the unrefined one of |λ| ≈ 1 is bounded by
/// κ(D)²·‖b‖/min|μ| ≤ κ(D)²·‖b‖/(N·ε·max|μ|) (every |μ| exceeds the singularity
/// tolerance), far inside the range for normalized Φ and b.
fn certified_solve(op: &LambdaCirculant, b: &[C]) -> Result<Vec<C>> {
    let n = op.n();
    let zero = C::new(0.0, 0.0);
    if b.iter().all(|z| *z == zero) {
        return Ok(vec![zero; n]);
    }
    if n <= DIRECT_MAX {
        return dense_solve(op, b, &Certificate::new(op));
    }
    let mut x = vec![zero; n];
    let mut approx = Approx::new(op)?;
    let mut tmp = vec![zero; n];
    approx.apply(b, &mut x, &mut tmp);
    if op.scaling_condition() <= KAPPA_NO_REFINE {
        return Ok(x);
    }
    let cert = Certificate::new(op);
    let mut r = vec![zero; n];
    let mut dx = vec![zero; n];
    let mut last = f64::INFINITY;
    for _ in 0..MAX_REFINE {
        cert.residual(op, b, &x, &mut r)?;
        let eta = cert.eta(&r, &x);
        if cert.accepts(eta) {
            return Ok(x);
        }
        if eta.is_nan() || eta > 0.5 * last {
            // Stagnated (or diverged): step back to the better iterate.
            if eta > last {
                x.iter_mut().zip(&dx).for_each(|(x, d)| *x -= d);
            }
            break;
        }
        last = eta;
        approx.apply(&r, &mut dx, &mut tmp);
        x.iter_mut().zip(&dx).for_each(|(x, d)| *x += d);
    }
    if !x.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        x.iter_mut().for_each(|z| *z = zero);
    }
    let mut eta = fallback::gmres(op, &mut approx, b, &mut x, &cert)?;
    if cert.accepts(eta) {
        return Ok(x);
    }
    if n <= DENSE_FALLBACK_MAX {
        match dense_solve(op, b, &cert) {
            Ok(x) => return Ok(x),
            Err(Error::NotConverged { backward_error, .. }) => eta = eta.min(backward_error),
            Err(e) => return Err(e),
        }
    }
    Err(Error::NotConverged {
        what: "the solve",
        backward_error: eta,
        bound: cert.bound,
    })
}

/// y = Φx with the accurate product. A non-finite x (a diverged iterate, never the caller's
/// b, which is checked) gives a NaN y, which the callers read as failure through η, rather
/// than an error about an input the caller never gave; other errors (scratch) propagate.
pub(super) fn product(op: &LambdaCirculant, x: &[C], y: &mut [C]) -> Result<()> {
    match op.apply_unchecked(x, y, Op::Plain) {
        Err(Error::NonFinite { .. }) => {
            y.fill(C::new(f64::NAN, f64::NAN));
            Ok(())
        }
        r => r,
    }
}

/// Dense LU with partial pivoting, refined with the accurate residual and certified.
fn dense_solve(op: &LambdaCirculant, b: &[C], cert: &Certificate) -> Result<Vec<C>> {
    let n = op.n();
    let Some(lu) = dense::Lu::new(op)? else {
        return Err(op.singular_error());
    };
    let zero = C::new(0.0, 0.0);
    let (mut x, mut r, mut dx) = (vec![zero; n], vec![zero; n], vec![zero; n]);
    lu.solve(b, &mut x);
    if !x.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        // Triangular substitution with normalized entries and b overflows only with x itself.
        return Err(Error::Overflow {
            what: "the solution",
        });
    }
    let mut best = f64::INFINITY;
    for _ in 0..4 {
        cert.residual(op, b, &x, &mut r)?;
        let eta = cert.eta(&r, &x);
        if cert.accepts(eta) {
            return Ok(x);
        }
        if eta.is_nan() || eta >= best {
            break;
        }
        best = eta;
        lu.solve(&r, &mut dx);
        x.iter_mut().zip(&dx).for_each(|(x, d)| *x += d);
    }
    Err(Error::NotConverged {
        what: "the solve",
        backward_error: best,
        bound: cert.bound,
    })
}
