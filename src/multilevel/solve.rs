//! Φx = b for a multilevel λ-circulant, backward stable for every λ_l, with 1-D's
//! singularity and least-squares semantics ([`crate::solve`]).
//!
//! # Method
//! 1. Entries and b are scaled by powers of two into 2^±100 (exact; x scaled back).
//! 2. Singular iff min|μ| ≤ τ = rtol·max|μ| (rtol default N·ε): [`Error::Singular`] naming
//!    the flat mode index, or with [`Singular::LeastSquares`] the modal pseudo-inverse
//!    x = V·diag(μ⁺)·V⁻¹b (the minimum-norm least-squares solution when every |λ_l| = 1); a
//!    λ_l = 0 has no modal decomposition ([`Error::InvalidArgument`]).
//! 3. An approximate inverse M⁻¹ = V′·diag(1/μ′)·V′⁻¹ of the operator with the same
//!    generator and nearby well-scaled factors λ′_l: λ_l itself where κ(D_l) ≤ 1e6 or
//!    |λ_l| > 1, else λ′_l = 10⁻⁶·λ_l/|λ_l| (10⁻⁶ for λ_l = 0), as 1-D for |λ| < 1. (1-D's
//!    transposed form for |λ| > 1e12 is not used: there the refinement may stagnate, and
//!    GMRES and the dense LU take over.)
//! 4. Refinement x ← x + M⁻¹(b − Φx) with the accurate product, accepted as soon as
//!    η̂ = √N‖r‖/(‖Φ‖_F‖x‖) ≤ 2Nε (which bounds the backward error; ‖Φ‖_F is exact from m);
//!    if it stagnates, the crate's GMRES ([`crate::solve::gmres`]) preconditioned with M⁻¹,
//!    certified the same way; then, for N ≤ 512, a dense LU refined and certified; otherwise
//!    [`Error::NotConverged`]. N ≤ 16 takes the dense LU directly.

use super::circulant::MultilevelCirculant;
use super::kernel::Kernel;
use super::shape::for_each_index;
use crate::alloc::try_filled;
use crate::error::{Error, Result};
use crate::operator::Op;
use crate::pow2::scalbn_c;
use crate::scale::norm2;
use crate::solve::gmres::{gmres, GmresParams};
use crate::solve::linop::{LinearOperator, Precond};
use crate::solve::{Singular, SolveOptions};
use num_complex::Complex64;
use std::borrow::Cow;

type C = Complex64;

/// Entries and right-hand sides beyond 2^±SAFE_EXPONENT are scaled first (as 1-D).
const SAFE_EXPONENT: i32 = 100;
/// κ(D_l) up to which the approximate inverse keeps λ_l (|λ_l| < 1), as 1-D's KAPPA_SOLVE.
const KAPPA_SOLVE: f64 = 1e6;
/// Largest N solved by a dense LU when the iterations stagnate.
const DENSE_FALLBACK_MAX: usize = 512;
/// Largest N solved by the dense LU directly.
const DENSE_DIRECT_MAX: usize = 16;
/// Most refinement steps.
const MAX_REFINE: usize = 30;

/// M⁻¹ = V′·diag(w)·V′⁻¹ as a preconditioner of the crate's Krylov solvers.
pub(crate) struct ModalInverse {
    kernel: Kernel,
    n: usize,
}

impl LinearOperator<C> for ModalInverse {
    fn nrows(&self) -> usize {
        self.n
    }
    fn ncols(&self) -> usize {
        self.n
    }
    fn is_real(&self) -> bool {
        false
    }
    fn scratch_len(&self) -> usize {
        self.kernel.scratch_len()
    }
    fn apply_with_scratch(&self, x: &[C], y: &mut [C], s: &mut [C], op: Op) -> Result<()> {
        self.kernel.apply(x, y, s, op)
    }
}

impl Precond<C> for ModalInverse {}

impl ModalInverse {
    /// Φ⁻¹ = V·diag(1/μ)·V⁻¹ of a multilevel λ-circulant (the inverse of a preconditioner
    /// M ≈ A, applied as M⁻¹): [`Error::InvalidArgument`] for a λ_l = 0 (no eigenbasis),
    /// [`Error::Singular`] when some |μ| ≤ N·ε·max|μ|.
    pub(crate) fn of(c: &MultilevelCirculant) -> Result<Self> {
        if let Some(l) = c.lambdas().iter().position(|z| *z == C::new(0.0, 0.0)) {
            return Err(Error::InvalidArgument(format!(
                "a multilevel preconditioner needs every lambda_l ≠ 0 (it is applied through \
                 its eigenvalues), but lambda_{l} = 0"
            )));
        }
        let (tol, mode, modulus) = c.singular_mode(None);
        if modulus <= tol || modulus == 0.0 {
            return Err(Error::Singular {
                mode,
                modulus,
                tolerance: tol,
            });
        }
        let w: Vec<C> = c
            .eigenvalues()
            .iter()
            .map(|&mu| crate::scale::cdiv(C::new(1.0, 0.0), mu))
            .collect();
        Ok(Self {
            kernel: Kernel::modal(c.shape(), c.lambdas(), &w)?,
            n: c.n(),
        })
    }
}

/// The backward-error certificate (module docs, step 4).
struct Certificate {
    frobenius: f64,
    sqrt_n: f64,
    bound: f64,
}

impl Certificate {
    fn new(op: &MultilevelCirculant) -> Self {
        let (shape, lam) = (op.shape(), op.lambdas());
        let mut f2 = 0.0;
        // m[e] appears Π_l (n_l − e_l) times unscaled and, per level, e_l times times λ_l.
        for_each_index(shape, |flat, e| {
            let a = op.generator()[flat].norm_sqr();
            if a > 0.0 {
                let w: f64 = e
                    .iter()
                    .enumerate()
                    .map(|(l, &el)| (shape[l] - el) as f64 + el as f64 * lam[l].norm_sqr())
                    .product();
                f2 += a * w;
            }
        });
        let n = op.n() as f64;
        Self {
            frobenius: f2.sqrt(),
            sqrt_n: n.sqrt(),
            bound: 2.0 * n * f64::EPSILON,
        }
    }

    fn eta(&self, r: &[C], x: &[C]) -> f64 {
        let nr = norm2(r);
        if nr == 0.0 {
            return 0.0;
        }
        nr / norm2(x) / self.frobenius * self.sqrt_n
    }
}

/// `v`·2^−f with f the exponent of its largest part when that lies beyond 2^±SAFE_EXPONENT.
fn normalized(v: &[C]) -> (Cow<'_, [C]>, i32) {
    match crate::pow2::max_exponent(v).filter(|f| f.abs() > SAFE_EXPONENT) {
        Some(f) => (Cow::Owned(v.iter().map(|z| scalbn_c(*z, -f)).collect()), f),
        None => (Cow::Borrowed(v), 0),
    }
}

/// x·2^k; [`Error::Overflow`] when an entry overflows.
fn unscale(x: &mut [C], k: i32) -> Result<()> {
    if k != 0 {
        x.iter_mut().for_each(|z| *z = scalbn_c(*z, k));
    }
    if x.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(Error::Overflow {
            what: "the solution",
        });
    }
    Ok(())
}

/// y = Φx with a non-finite x (a diverged iterate) read as NaN, not as the caller's error.
fn product(op: &MultilevelCirculant, x: &[C], y: &mut [C], s: &mut [C]) -> Result<()> {
    match op.apply_with_scratch(x, y, s, Op::Plain) {
        Err(Error::NonFinite { .. }) => {
            y.fill(C::new(f64::NAN, f64::NAN));
            Ok(())
        }
        r => r,
    }
}

impl MultilevelCirculant {
    /// The operator with entries scaled into 2^±SAFE_EXPONENT (itself when they are), and
    /// the exponent e with Φ = 2^e·(returned operator).
    fn normalized_op(&self) -> Result<(Cow<'_, Self>, i32)> {
        // The largest entry's exponent, λ products included (from exponents only).
        let e = match super::circulant::entry_exponent(
            self.generator(),
            self.shape(),
            self.lambdas(),
        ) {
            Some(e) if e.abs() > SAFE_EXPONENT => e,
            _ => return Ok((Cow::Borrowed(self), 0)),
        };
        let m = self.generator().iter().map(|z| scalbn_c(*z, -e)).collect();
        let op = Self::new(m, self.shape().to_vec(), self.lambdas().to_vec())?;
        Ok((Cow::Owned(op), e))
    }

    /// (τ, the flat index of the smallest |μ|, that modulus) for this operator's own entries:
    /// 1-D's rule, [`crate::solve::smallest_mode`].
    fn singular_mode(&self, rtol: Option<f64>) -> (f64, usize, f64) {
        crate::solve::smallest_mode(self.eigenvalues(), self.n(), rtol)
    }

    /// Whether Φ is singular to the default tolerance N·ε·max|μ|.
    #[must_use]
    pub fn is_singular(&self) -> bool {
        match self.normalized_op() {
            Ok((op, _)) => {
                let (tol, _, m) = op.singular_mode(None);
                m <= tol
            }
            Err(_) => false,
        }
    }

    /// x with Φx = b, backward stable: ‖Φx − b‖/(‖Φ‖₂‖x‖) ≤ 3Nε (module docs of
    /// `multilevel::solve` for the method). Errors: [`Error::LengthMismatch`],
    /// [`Error::NonFinite`] for b; [`Error::Singular`] (the flat C-order mode index) when
    /// Φ is singular; [`Error::NotConverged`] when no method reached the bound;
    /// [`Error::Overflow`] when x overflows.
    pub fn solve(&self, b: &[C]) -> Result<Vec<C>> {
        self.solve_with(b, SolveOptions::default())
    }

    /// [`solve`](Self::solve) with 1-D's options: the singularity tolerance and
    /// [`Singular::LeastSquares`] (the modal pseudo-inverse solution).
    pub fn solve_with(&self, b: &[C], opts: SolveOptions) -> Result<Vec<C>> {
        let n = self.n();
        super::shape::check_rhs(n, b)?;
        if let Some(r) = opts.rtol {
            if !(r.is_finite() && r >= 0.0) {
                return Err(Error::InvalidArgument(format!(
                    "rtol must be finite and ≥ 0, got {r}"
                )));
            }
        }
        let (op, e) = self.normalized_op()?;
        let (bs, f) = normalized(b);
        let (tol, mode, modulus) = op.singular_mode(opts.rtol);
        if modulus <= tol {
            if opts.singular == Singular::Error {
                return Err(Error::Singular {
                    mode,
                    modulus: crate::pow2::scalbn(modulus, e),
                    tolerance: crate::pow2::scalbn(tol, e),
                });
            }
            if self.lambdas().contains(&C::new(0.0, 0.0)) {
                return Err(Error::InvalidArgument(
                    "a singular multilevel operator with a lambda_l = 0 has no modal \
                     decomposition, so it has no modal least-squares solution"
                        .into(),
                ));
            }
            let w: Vec<C> = op
                .eigenvalues()
                .iter()
                .map(|&mu| {
                    if mu.norm() <= tol {
                        C::new(0.0, 0.0)
                    } else {
                        crate::scale::cdiv(C::new(1.0, 0.0), mu)
                    }
                })
                .collect();
            let k = Kernel::modal(op.shape(), op.lambdas(), &w)?;
            let mut x = try_filled("the solution", "", n, C::new(0.0, 0.0))?;
            let mut s = try_filled("the scratch", "", k.scratch_len(), C::new(0.0, 0.0))?;
            k.apply(&bs, &mut x, &mut s, Op::Plain)?;
            unscale(&mut x, f - e)?;
            return Ok(x);
        }
        let mut x = certified_solve(&op, &bs)?;
        unscale(&mut x, f - e)?;
        Ok(x)
    }
}

/// The approximate inverse of step 3 (module docs).
fn approximate_inverse(op: &MultilevelCirculant) -> Result<ModalInverse> {
    let lam: Vec<C> = op
        .shape()
        .iter()
        .zip(op.lambdas())
        .map(|(&n, &l)| {
            let kappa = crate::spectrum::scaling_condition(l, n);
            let a = l.norm();
            // |λ_l| > 1 keeps λ_l: a smaller factor would change the dominant wrapped part.
            if kappa <= KAPPA_SOLVE || a > 1.0 {
                l
            } else if a == 0.0 {
                C::new(1.0 / KAPPA_SOLVE, 0.0)
            } else {
                l / a / KAPPA_SOLVE
            }
        })
        .collect();
    let near = MultilevelCirculant::new(op.generator().to_vec(), op.shape().to_vec(), lam.clone())?;
    let w: Vec<C> = near
        .eigenvalues()
        .iter()
        .map(|&mu| {
            if mu == C::new(0.0, 0.0) {
                mu
            } else {
                crate::scale::cdiv(C::new(1.0, 0.0), mu)
            }
        })
        .collect();
    Ok(ModalInverse {
        kernel: Kernel::modal(op.shape(), &lam, &w)?,
        n: op.n(),
    })
}

/// Steps 3–5 of the module docs for a normalized, non-singular Φ and a normalized b.
fn certified_solve(op: &MultilevelCirculant, b: &[C]) -> Result<Vec<C>> {
    let n = op.n();
    let zero = C::new(0.0, 0.0);
    if b.iter().all(|z| *z == zero) {
        return Ok(vec![zero; n]);
    }
    let cert = Certificate::new(op);
    if n <= DENSE_DIRECT_MAX {
        return dense_solve(op, b, &cert);
    }
    let approx = approximate_inverse(op)?;
    let mut sa = try_filled("the scratch", "", op.scratch_len::<C>(), zero)?;
    let mut sm = try_filled("the scratch", "", approx.scratch_len(), zero)?;
    let mut x = try_filled("the solution", "", n, zero)?;
    let mut r = try_filled("the residual", "", n, zero)?;
    let mut dx = try_filled("the correction", "", n, zero)?;
    approx.apply_with_scratch(b, &mut x, &mut sm, Op::Plain)?;
    let mut last = f64::INFINITY;
    let mut best = f64::INFINITY;
    for _ in 0..MAX_REFINE {
        product(op, &x, &mut r, &mut sa)?;
        r.iter_mut().zip(b).for_each(|(r, b)| *r = b - *r);
        let eta = cert.eta(&r, &x);
        if eta <= cert.bound {
            return Ok(x);
        }
        if eta.is_nan() || eta > 0.5 * last {
            if eta > last || eta.is_nan() {
                x.iter_mut().zip(&dx).for_each(|(x, d)| *x -= d);
            }
            break;
        }
        last = eta;
        best = best.min(eta);
        if approx
            .apply_with_scratch(&r, &mut dx, &mut sm, Op::Plain)
            .is_err()
        {
            break;
        }
        x.iter_mut().zip(&dx).for_each(|(x, d)| *x += d);
    }
    if !x.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        x.fill(zero);
    }
    // GMRES on the residual target the certificate accepts for an x of x's size (the
    // true residual is then certified once more).
    let nb = norm2(b);
    let nx = norm2(&x).max(nb / cert.frobenius);
    let rtol = 0.5 * cert.bound / cert.sqrt_n * cert.frobenius * nx / nb;
    let mut params = GmresParams::for_size(n);
    params.rtol = rtol;
    params.maxiter = params.maxiter.min(2000);
    if gmres(op, &approx, b, &mut x, params).is_ok() {
        product(op, &x, &mut r, &mut sa)?;
        r.iter_mut().zip(b).for_each(|(r, b)| *r = b - *r);
        let eta = cert.eta(&r, &x);
        if eta <= cert.bound {
            return Ok(x);
        }
        if !eta.is_nan() {
            best = best.min(eta);
        }
    }
    if n <= DENSE_FALLBACK_MAX {
        match dense_solve(op, b, &cert) {
            Ok(x) => return Ok(x),
            Err(Error::NotConverged { backward_error, .. }) => best = best.min(backward_error),
            Err(e) => return Err(e),
        }
    }
    Err(Error::NotConverged {
        what: "the multilevel solve",
        backward_error: best,
        bound: cert.bound,
    })
}

/// Dense LU (nalgebra, partial pivoting), refined with the accurate residual and certified.
fn dense_solve(op: &MultilevelCirculant, b: &[C], cert: &Certificate) -> Result<Vec<C>> {
    let n = op.n();
    let a = op.try_to_dense()?;
    let lu = a.lu();
    let solve = |v: &[C]| -> Option<Vec<C>> {
        let rhs = nalgebra::DVector::from_column_slice(v);
        lu.solve(&rhs).map(|s| s.as_slice().to_vec())
    };
    let Some(mut x) = solve(b) else {
        return Err(Error::Singular {
            mode: 0,
            modulus: 0.0,
            tolerance: 0.0,
        });
    };
    if !x.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        return Err(Error::Overflow {
            what: "the solution",
        });
    }
    let mut s = try_filled("the scratch", "", op.scratch_len::<C>(), C::new(0.0, 0.0))?;
    let mut r = vec![C::new(0.0, 0.0); n];
    let mut best = f64::INFINITY;
    for _ in 0..4 {
        product(op, &x, &mut r, &mut s)?;
        r.iter_mut().zip(b).for_each(|(r, b)| *r = b - *r);
        let eta = cert.eta(&r, &x);
        if eta <= cert.bound {
            return Ok(x);
        }
        if eta.is_nan() || eta >= best {
            break;
        }
        best = eta;
        let Some(dx) = solve(&r) else { break };
        x.iter_mut().zip(&dx).for_each(|(x, d)| *x += d);
    }
    Err(Error::NotConverged {
        what: "the multilevel solve",
        backward_error: best,
        bound: cert.bound,
    })
}
