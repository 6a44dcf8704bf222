//! Solving Tx = b: preconditioned conjugate gradients (Hermitian positive definite T),
//! right-preconditioned restarted GMRES (any T), the triangular solve (substitution, or
//! the λ = 0 λ-circulant solve for large N) and Levinson's recursion.
//!
//! # Methods ([`Method`])
//! * `Auto`: triangular T → `Triangular`; Hermitian T → `Cg`; otherwise `Gmres`.
//! * `Triangular`: substitution over the nonzero entries of the triangle when N·nnz ≤
//!   2^25 or nnz ≤ 64 (`triangular.rs`: componentwise backward stable, so accurate for solutions that
//!   grow, x_k = 1.3^k say, where a normwise stable solve is not; its residual summed the
//!   same way); beyond, a lower-triangular T is Φ(c, 0)ᵀ = J·Φ(c, 0)·J (Φ(c, 0) the
//!   upper-triangular λ = 0 λ-circulant with first row c, J the reversal), so
//!   x = J·Φ(c, 0)⁻¹·Jb, an upper one Φ(r, 0), by the crate's certified λ = 0 solve
//!   ([`LambdaCirculant::solve`]) refined with the accurate product. [`Error::Singular`]
//!   for a zero diagonal, [`Error::Overflow`] when x overflows.
//! * `Cg`: PCG with M⁻¹ the inverse λ-circulant (one λ-circulant product per iteration, next
//!   to the Toeplitz product; for |λ| = 1 built from the reciprocal eigenvalues, else by
//!   the algebra's inverse); T must be Hermitian and M Hermitian positive definite (its
//!   eigenvalues real and > 0 to 1e-10 relative), or [`Error::NotPositiveDefinite`]. A
//!   pᴴTp ≤ 0 during the iteration is the same error.
//! * `Gmres`: right-preconditioned GMRES(restart) with modified Gram–Schmidt.
//! * `Levinson`: Hermitian positive definite T, N ≤ [`super::levinson::LEVINSON_MAX`]; the
//!   recursion's x is refined (x ← x + Levinson(b − Tx), the residual by the accurate
//!   product) and, if that stalls above rtol (its error grows like ε·κ(T)²), continued by
//!   PCG from it with the requested preconditioner.
//!
//! # Stopping and the result
//! Every method succeeds only when the relative residual ‖b − Tx‖₂/‖b‖₂ of its result,
//! computed (the accurate product; the substitution's own sum for triangular T) and finite,
//! is ≤ rtol — the direct methods included: a triangular solve whose solution grows beyond
//! what rtol·‖b‖ can resolve, or a Levinson solve of an ill-conditioned T, is not converged.
//! The iterative methods stop on the true residual (recomputed with the accurate product
//! when the recursive one says so; CG then continues from the true residual if that is not
//! yet below rtol). GMRES also stops when five restart cycles in a row each leave more than
//! 99.9 % of the true residual (stagnation), and its default `maxiter` is
//! min(10N + 100, 10 000) Krylov steps (CG's 10N + 100).
//! [`Toeplitz::solve`] returns [`Error::NotConverged`] (Python: numpy.linalg.LinAlgError)
//! when rtol is not reached within `maxiter` iterations (its `backward_error` field is the
//! relative residual reached); [`Toeplitz::solve_info`] returns the last iterate and a
//! [`SolveInfo`] with `converged = false` instead, as scipy's `info > 0`.
//!
//! # Scaling
//! CG and GMRES iterate on 2^−e·b (and 2^−e·x0), e the binary exponent of ‖b‖₂, and scale
//! x back by 2^e (exact; [`Error::Overflow`] if x overflows): CG's inner products rᴴM⁻¹r
//! and pᴴTp scale like ‖b‖²/‖T‖ and would otherwise underflow for extreme scales of T and b
//! (a false [`Error::NotPositiveDefinite`]). The relative residual is unchanged by it.
//!
//! # Real data
//! [`Toeplitz::solve`] / [`Toeplitz::solve_info`] of real b solve a real T
//! ([`Toeplitz::is_real`]) with a real b (`&[f64]`, the result `Vec<f64>`), with the same
//! options, stopping rule and errors. PCG, GMRES and Levinson then run in real arithmetic
//! (the same code as the complex solve, generic over the field): every product is a
//! real-FFT one, [`Toeplitz::apply_into`] and [`LambdaCirculant::apply_into`] on f64 vectors.
//! This needs a real M⁻¹: the `Strang` and `Optimal` preconditioners of a real T are real
//! (λ = 1), and the inverse of a real λ-circulant is the real λ-circulant with the same λ
//! (Φ⁻¹ commutes with the λ-shift, and a real matrix has a real inverse), so M⁻¹'s row is
//! the real part of the computed one — the imaginary parts the FFTs leave are rounding
//! errors of exact zeros (this is done for real M in the complex solve too, so both solves
//! use the same M⁻¹). The triangular substitution runs in the field of the solve. Three
//! cases still run in complex arithmetic and return the real part of the complex solution
//! (whose residual b − T·Re x = Re(b − Tx) is never larger): a complex
//! `Preconditioner::Given`, a complex `x0` (some imaginary part nonzero), and the
//! `Triangular` method beyond the substitution's budget (the crate's certified λ = 0 solve
//! is complex only).

use super::levinson::levinson;
use super::options::{
    ApproximateInverse, GivenInverse, Method, Preconditioner, SolveInfo, ToeplitzSolveOptions,
};
use super::triangular::substitution;
use super::Toeplitz;
use crate::alloc::{try_filled, try_with_capacity};
use crate::error::{Error, Result};
use crate::operator::LambdaCirculant;
use crate::pow2::exponent;
use crate::scalar::{Scalar, Slice};
use crate::scale::cdiv;
use crate::solve::cg::{conjugate_gradient, CgParams};
use crate::solve::gmres::{gmres, GmresParams};
use crate::solve::linop::{relative_residual, Identity, LinearOperator, Precond};
use num_complex::Complex64;

type C = Complex64;

/// Most refinement steps of a direct solve (Levinson, the λ = 0 triangular solve): each
/// kept step at least halves the residual, so a few suffice or the solve cannot reach rtol.
const MAX_REFINE: usize = 8;

impl Toeplitz {
    /// x with Tx = b for complex or real b (S = [`Complex64`] or f64; see the module docs of `solve`
    /// for the methods, the stopping rule and "Real data"); [`Error::NotConverged`] when
    /// rtol is not reached, and the errors of [`solve_info`](Self::solve_info).
    ///
    /// ```
    /// use lambdacirc::Complex64;
    /// use lambdacirc::toeplitz::{Toeplitz, ToeplitzSolveOptions};
    /// // T = [[4, 1, 0], [1, 4, 1], [0, 1, 4]]: symmetric positive definite, so PCG.
    /// let c: Vec<Complex64> = [4.0, 1.0, 0.0].iter().map(|&v| Complex64::new(v, 0.0)).collect();
    /// let t = Toeplitz::hermitian(c)?;
    /// // Real b: the solve runs in real arithmetic.
    /// let x = t.solve(&[5.0, 6.0, 5.0], &ToeplitzSolveOptions::default())?;
    /// assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-9));
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn solve<S: Scalar>(&self, b: &[S], opts: &ToeplitzSolveOptions) -> Result<Vec<S>> {
        let (x, info) = self.solve_info(b, opts)?;
        converged(x, &info, opts)
    }

    /// x and what the solve did, for complex or real b (S = [`Complex64`] or f64); a solve that does
    /// not reach rtol returns its last iterate with `converged = false`. Real b is solved in
    /// real arithmetic (see "Real data" in the module docs of `solve`) for a real T, M and
    /// x0, and as Re of the complex solution for a complex M or x0.
    ///
    /// Errors: only for invalid input, a preconditioner or T unfit for the method, singular
    /// triangular T, or allocation; for real b, [`Error::InvalidArgument`] naming the complex
    /// entry when T is not real ([`is_real`](Self::is_real)).
    pub fn solve_info<S: Scalar>(
        &self,
        b: &[S],
        opts: &ToeplitzSolveOptions,
    ) -> Result<(Vec<S>, SolveInfo)> {
        // The result is of b's field; the maps below are the identity on it.
        match S::view(b) {
            Slice::Complex(b) => {
                let (x, info) = self.solve_in(b, opts.x0.as_deref(), opts)?;
                Ok((x.into_iter().map(S::from_complex).collect(), info))
            }
            Slice::Real(b) => {
                let (x, info) = self.solve_real(b, opts)?;
                Ok((x.into_iter().map(S::from_re).collect(), info))
            }
        }
    }

    /// [`solve_info`](Self::solve_info) of a real b.
    fn solve_real(&self, b: &[f64], opts: &ToeplitzSolveOptions) -> Result<(Vec<f64>, SolveInfo)> {
        self.check_real()?;
        let real_x0 = opts
            .x0
            .as_ref()
            .is_none_or(|v| v.iter().all(|z| z.im == 0.0));
        let real_preconditioner = match &opts.preconditioner {
            Preconditioner::Given(m) => m.is_real(),
            Preconditioner::Inverse(m) => LinearOperator::<C>::is_real(&**m),
            _ => true,
        };
        if real_x0 && real_preconditioner {
            let x0: Option<Vec<f64>> = opts.x0.as_ref().map(|v| v.iter().map(|z| z.re).collect());
            return self.solve_in(b, x0.as_deref(), opts);
        }
        // A complex M or x0 (module docs): Re of the complex solution.
        let mut bc = try_with_capacity("the complex right-hand side", "", b.len())?;
        bc.extend(b.iter().map(|&v| C::new(v, 0.0)));
        let (x, info) = self.solve_in(&bc, opts.x0.as_deref(), opts)?;
        Ok((x.iter().map(|z| z.re).collect(), info))
    }

    /// The solve in the field S (module docs), x0 already of that field.
    fn solve_in<S: Scalar>(
        &self,
        b: &[S],
        x0: Option<&[S]>,
        opts: &ToeplitzSolveOptions,
    ) -> Result<(Vec<S>, SolveInfo)>
    where
        Toeplitz: LinearOperator<S>,
        LambdaCirculant: Precond<S>,
        dyn ApproximateInverse: Precond<S>,
    {
        let n = self.n();
        if b.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: b.len(),
            });
        }
        check_finite("b", b)?;
        if !(opts.rtol.is_finite() && opts.rtol > 0.0) {
            return Err(Error::InvalidArgument(format!(
                "rtol must be finite and > 0, got {}",
                opts.rtol
            )));
        }
        if let Some(x0) = x0 {
            if x0.len() != n {
                return Err(Error::LengthMismatch {
                    expected: n,
                    actual: x0.len(),
                });
            }
            check_finite("x0", x0)?;
        }
        let method = match opts.method {
            Method::Auto if self.is_lower_triangular() || self.is_upper_triangular() => {
                Method::Triangular
            }
            Method::Auto if self.is_hermitian() => Method::Cg,
            Method::Auto => Method::Gmres,
            m => m,
        };
        // CG on a Hermitian positive definite T converges in N steps in exact arithmetic, so
        // 10N + 100 is generous; GMRES has no such bound, and its default is capped as
        // scipy's (min(10N, 10000)) so that a slowly converging solve returns.
        let maxiter = opts.maxiter.unwrap_or(match method {
            Method::Gmres => GmresParams::for_size(n).maxiter,
            _ => CgParams::for_size(n).maxiter,
        });
        // A direct method's x succeeds only when its residual (computed, finite) meets rtol.
        let direct = |(x, residual): (Vec<S>, f64)| -> Result<(Vec<S>, SolveInfo)> {
            Ok((
                x,
                SolveInfo {
                    method,
                    iterations: 0,
                    residual,
                    converged: residual <= opts.rtol,
                },
            ))
        };
        match method {
            Method::Triangular => match substitution(self, b)? {
                Some(solved) => direct(solved),
                None => {
                    let x = self.triangular_in(b)?;
                    direct(self.refine(b, x, opts.rtol, |r| self.triangular_in(r))?)
                }
            },
            Method::Levinson => {
                let x = levinson(self, b)?;
                let (x, residual) = self.refine(b, x, opts.rtol, |r| levinson(self, r))?;
                if residual <= opts.rtol {
                    return direct((x, residual));
                }
                // Levinson's forward error grows like ε·κ(T)², so for an ill-conditioned T
                // its refinement stalls: PCG from its x (T is Hermitian positive definite, or
                // the recursion had failed) with the requested preconditioner, kept if
                // better; a preconditioner unfit for CG leaves the Levinson result.
                match self.krylov(b, Some(&x), opts, Method::Cg, maxiter) {
                    Ok((xc, info)) if info.residual < residual => {
                        Ok((xc, SolveInfo { method, ..info }))
                    }
                    _ => direct((x, residual)),
                }
            }
            Method::Cg | Method::Gmres => self.krylov(b, x0, opts, method, maxiter),
            Method::Auto => unreachable!("Auto is resolved above"),
        }
    }

    /// PCG or GMRES (`method`) from x0 (default 0) by the solvers of [`crate::solve::cg`]
    /// and [`crate::solve::gmres`] (module docs, "Scaling"), the result's true residual
    /// computed with the accurate product.
    fn krylov<S: Scalar>(
        &self,
        b: &[S],
        x0: Option<&[S]>,
        opts: &ToeplitzSolveOptions,
        method: Method,
        maxiter: usize,
    ) -> Result<(Vec<S>, SolveInfo)>
    where
        Toeplitz: LinearOperator<S>,
        LambdaCirculant: Precond<S>,
        dyn ApproximateInverse: Precond<S>,
    {
        let n = self.n();
        if S::norm2(b) == 0.0 {
            return Ok((
                try_filled("the solution", "", n, S::ZERO)?,
                SolveInfo {
                    method,
                    iterations: 0,
                    residual: 0.0,
                    converged: true,
                },
            ));
        }
        let mut x = try_filled("the solution", "", n, S::ZERO)?;
        if let Some(v) = x0 {
            x.copy_from_slice(v);
        }
        let given = match &opts.preconditioner {
            Preconditioner::Inverse(m) => {
                let m = GivenInverse(&**m);
                let size = LinearOperator::<S>::nrows(&m);
                if size != n || LinearOperator::<S>::ncols(&m) != n {
                    return Err(Error::SizeMismatch {
                        left: n,
                        right: size,
                    });
                }
                Some(m)
            }
            _ => None,
        };
        let minv = match given {
            Some(_) => None,
            None => self.preconditioner_inverse(&opts.preconditioner, method)?,
        };
        if method == Method::Cg && !self.is_hermitian() {
            return Err(Error::InvalidArgument(
                "conjugate gradients need a Hermitian Toeplitz matrix (first row = conj(first \
                 column), real diagonal); use method gmres"
                    .into(),
            ));
        }
        let (iterations, residual, converged) = match (&given, &minv) {
            (Some(m), _) => krylov_with(self, m, b, &mut x, opts, method, maxiter)?,
            (None, Some(m)) => krylov_with(self, m, b, &mut x, opts, method, maxiter)?,
            (None, None) => krylov_with(self, &Identity::new(n), b, &mut x, opts, method, maxiter)?,
        };
        Ok((
            x,
            SolveInfo {
                method,
                iterations,
                residual,
                converged,
            },
        ))
    }

    /// x refined by x ← x + step(b − Tx) (the residual with the accurate product, `step` a
    /// direct solve of T) until the relative residual meets rtol, at most [`MAX_REFINE`]
    /// steps, each kept only if it at least halves the residual; returns x and its relative
    /// residual. The correction solves 2^−e·r (‖2^−e·r‖ in [1, 2); exact and the solve is
    /// linear), so a tiny residual neither underflows nor is lost in the solve.
    fn refine<S: Scalar>(
        &self,
        b: &[S],
        mut x: Vec<S>,
        rtol: f64,
        step: impl Fn(&[S]) -> Result<Vec<S>>,
    ) -> Result<(Vec<S>, f64)>
    where
        Toeplitz: LinearOperator<S>,
    {
        let n = self.n();
        let mut r = try_filled("the residual", "", n, S::ZERO)?;
        let mut res = relative_residual(self, b, &x, &mut r, &mut [])?;
        let mut trial = try_filled("the refined solution", "", n, S::ZERO)?;
        let mut r2 = try_filled("the residual", "", n, S::ZERO)?;
        for _ in 0..MAX_REFINE {
            if res <= rtol || !res.is_finite() {
                break;
            }
            let Some(e) = exponent(S::norm2(&r)) else {
                break;
            };
            r.iter_mut().for_each(|z| *z = z.scale2(-e));
            let Ok(dx) = step(&r) else {
                break;
            };
            trial
                .iter_mut()
                .zip(&x)
                .zip(&dx)
                .for_each(|((t, xi), di)| *t = *xi + di.scale2(e));
            if !trial.iter().all(|z| z.is_finite()) {
                break;
            }
            let res2 = relative_residual(self, b, &trial, &mut r2, &mut [])?;
            // A NaN residual fails this too.
            if res2.is_nan() || res2 > 0.5 * res {
                break;
            }
            std::mem::swap(&mut x, &mut trial);
            std::mem::swap(&mut r, &mut r2);
            res = res2;
        }
        Ok((x, res))
    }

    /// The λ = 0 λ-circulant solve of a triangular T in the field S: the certified λ = 0
    /// solve is complex only, so a real b gives Re of its solution (module docs).
    fn triangular_in<S: Scalar>(&self, b: &[S]) -> Result<Vec<S>> {
        let mut bc = try_with_capacity("the complex right-hand side", "", b.len())?;
        bc.extend(b.iter().map(|v| v.to_complex()));
        let x = self.triangular_solve(&bc)?;
        let mut out = try_with_capacity("the solution", "", x.len())?;
        out.extend(x.iter().map(|z| S::from_complex(*z)));
        Ok(out)
    }

    /// The λ = 0 λ-circulant solve of a triangular T (module docs; for N·nnz beyond the
    /// substitution's budget).
    fn triangular_solve(&self, b: &[C]) -> Result<Vec<C>> {
        let zero = C::new(0.0, 0.0);
        if self.is_upper_triangular() {
            let phi = LambdaCirculant::new(self.first_row().to_vec(), zero)?;
            return phi.solve(b);
        }
        if !self.is_lower_triangular() {
            return Err(Error::InvalidArgument(
                "method triangular needs a lower- or upper-triangular Toeplitz matrix".into(),
            ));
        }
        let phi = LambdaCirculant::new(self.first_column().to_vec(), zero)?;
        let jb: Vec<C> = b.iter().rev().copied().collect();
        let mut x = phi.solve(&jb)?;
        x.reverse();
        Ok(x)
    }

    /// M⁻¹ as a λ-circulant (None for no preconditioner), checked for the method; real
    /// when M is (module docs, "Real data"). Strang's and T. Chan's M are not built: M⁻¹ comes
    /// from the eigenvalues of their first row (one FFT), which is all PCG and GMRES use of M.
    fn preconditioner_inverse(
        &self,
        p: &Preconditioner,
        method: Method,
    ) -> Result<Option<LambdaCirculant>> {
        let one = C::new(1.0, 0.0);
        let row = match p {
            Preconditioner::None => return Ok(None),
            Preconditioner::Strang => super::preconditioners::strang_row(self, one)?,
            Preconditioner::Optimal => super::preconditioners::optimal_row(self, one)?,
            // Applied as given (`krylov`), never inverted.
            Preconditioner::Inverse(_) => return Ok(None),
            Preconditioner::Given(m) => {
                if m.n() != self.n() {
                    return Err(Error::SizeMismatch {
                        left: self.n(),
                        right: m.n(),
                    });
                }
                return self.given_inverse(m, method).map(Some);
            }
        };
        crate::error::check_finite("the preconditioner's first row", &row)?;
        let mu = crate::spectrum::eigenvalues(&row, one);
        let real = row.iter().all(|z| z.im == 0.0);
        // Singular before not positive definite, as strang()/optimal() report it.
        let inv = inverse_from_eigenvalues(&mu, one, real)?;
        if method == Method::Cg {
            check_positive(&mu)?;
        }
        Ok(Some(inv))
    }

    /// M⁻¹ of a given preconditioner M, checked for the method; real when M is.
    fn given_inverse(&self, m: &LambdaCirculant, method: Method) -> Result<LambdaCirculant> {
        if method == Method::Cg {
            check_positive(m.eigenvalues())?;
        }
        // |λ| = 1: M⁻¹ from the reciprocal eigenvalues (one FFT; a preconditioner needs no
        // more accuracy than that); otherwise the algebra's inverse.
        let inv = if (m.lambda().norm() - 1.0).abs() <= 1e-12 {
            inverse_from_eigenvalues(m.eigenvalues(), m.lambda(), m.is_real())?
        } else {
            m.inverse()?
        };
        if m.is_real() && !inv.is_real() {
            // As in `inverse_from_eigenvalues`, for the algebra's inverse.
            let row = inv.first_row().iter().map(|z| C::new(z.re, 0.0)).collect();
            return LambdaCirculant::new(row, m.lambda());
        }
        Ok(inv)
    }
}

/// PCG or GMRES (`method`) of T with M⁻¹ = `m` from x (overwritten by the result):
/// (iterations, relative residual, converged).
fn krylov_with<S: Scalar>(
    t: &Toeplitz,
    m: &impl Precond<S>,
    b: &[S],
    x: &mut [S],
    opts: &ToeplitzSolveOptions,
    method: Method,
    maxiter: usize,
) -> Result<(usize, f64, bool)>
where
    Toeplitz: LinearOperator<S>,
    LambdaCirculant: Precond<S>,
{
    if method == Method::Cg {
        let params = CgParams {
            rtol: opts.rtol,
            atol: 0.0,
            maxiter,
        };
        let info = conjugate_gradient(t, m, b, x, params)?;
        return Ok((info.iterations, info.residual, info.converged));
    }
    let params = GmresParams {
        rtol: opts.rtol,
        atol: 0.0,
        maxiter,
        restart: opts.restart.max(1),
    };
    let info = gmres(t, m, b, x, params)?;
    Ok((info.iterations, info.residual, info.converged))
}

/// x, or [`Error::NotConverged`] when the solve did not reach rtol.
fn converged<S>(x: Vec<S>, info: &SolveInfo, opts: &ToeplitzSolveOptions) -> Result<Vec<S>> {
    if !info.converged {
        return Err(Error::NotConverged {
            what: "the Toeplitz solve (relative residual)",
            backward_error: info.residual,
            bound: opts.rtol,
        });
    }
    Ok(x)
}

/// [`Error::NonFinite`] at the first NaN/∞ of v.
fn check_finite<S: Scalar>(what: &'static str, v: &[S]) -> Result<()> {
    match v.iter().position(|z| !z.is_finite()) {
        Some(index) => Err(Error::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// `Err(NotPositiveDefinite)` unless every eigenvalue of CG's preconditioner is real (to
/// 1e-10 relative) and positive.
fn check_positive(mu: &[C]) -> Result<()> {
    let big = mu.iter().map(|z| z.norm()).fold(0.0, f64::max);
    if let Some((l, z)) = mu
        .iter()
        .enumerate()
        .find(|(_, z)| z.re.is_nan() || z.re <= 0.0 || z.im.abs() > 1e-10 * big)
    {
        return Err(Error::NotPositiveDefinite {
            what: "conjugate gradients' preconditioner",
            detail: format!("eigenvalue μ_{l} = {z}; use method gmres or another preconditioner"),
        });
    }
    Ok(())
}

/// The |λ| = 1 λ-circulant with eigenvalues 1/μ_l (the inverse of the one with eigenvalues
/// μ), real when `real` says the original is: a real M has a real inverse (module docs), so
/// the row's imaginary parts are rounding and are dropped. `Err(Singular)` (naming the
/// smallest mode) when some |μ_l| ≤ N·ε·max|μ|, as the preconditioners' own check.
fn inverse_from_eigenvalues(mu: &[C], lambda: C, real: bool) -> Result<LambdaCirculant> {
    super::preconditioners::check_nonsingular(mu)?;
    // cdiv: 1/z without |z|², which underflows for |z| < 2^−511.
    let inv: Vec<C> = mu.iter().map(|z| cdiv(C::new(1.0, 0.0), *z)).collect();
    let mut row = super::preconditioners::row_from_eigenvalues(inv, lambda);
    if real {
        row.iter_mut().for_each(|z| z.im = 0.0);
    }
    LambdaCirculant::new(row, lambda)
}
