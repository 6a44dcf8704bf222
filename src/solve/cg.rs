//! Preconditioned conjugate gradients for a Hermitian positive definite
//! [`LinearOperator`] A and a Hermitian positive definite preconditioner M ([`Precond`],
//! applied as M⁻¹), in f64 or Complex64: [`conjugate_gradient`] with [`CgParams`] in and
//! [`CgInfo`] out (faer's `conjugate_gradient` triple; its errors are [`crate::Error`]).
//!
//! # Stopping and the result (scipy's `cg` vocabulary)
//! The target is ‖b − Ax‖₂ ≤ max(rtol·‖b‖₂, atol). The recursive residual r decides when
//! to look; the TRUE residual b − Ax (A's own product) is then recomputed, and the
//! iteration continues (restarted from that true residual) if it does not yet meet the
//! target, until `maxiter` steps. The result's residual is computed once more on the
//! returned x, and `converged` is true only when it is finite and meets the target.
//!
//! # Scaling
//! The iteration runs on 2^−e·b and 2^−e·x0, e the binary exponent of ‖b‖₂, and x is scaled
//! back by 2^e (exact; [`Error::Overflow`] if x overflows): the inner products rᴴM⁻¹r and
//! pᴴAp scale like ‖b‖² and would otherwise under- or overflow for extreme scales of A and
//! b (a false [`Error::NotPositiveDefinite`]). The relative residual is unchanged by it.
//!
//! # Errors
//! [`Error::LengthMismatch`] for b or x of the wrong length, [`Error::NotPositiveDefinite`]
//! when pᴴAp ≤ 0 or rᴴM⁻¹r ≤ 0 (or NaN) before the target is met (A or M not positive
//! definite), [`Error::Overflow`] when x overflows, and the products' errors.

use super::krylov::{dot, KrylovInfo, Scalar};
use crate::alloc::try_filled;
use crate::error::{Error, Result};
use crate::operator::Op;
use crate::pow2::exponent;
use crate::solve::linop::{relative_residual, LinearOperator, Precond};
use num_complex::Complex64;

/// The parameters of [`conjugate_gradient`] (scipy's meanings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgParams {
    /// The relative residual ‖b − Ax‖/‖b‖ to reach.
    pub rtol: f64,
    /// The absolute residual ‖b − Ax‖ that also suffices (0: rtol alone).
    pub atol: f64,
    /// Most CG steps.
    pub maxiter: usize,
}

impl CgParams {
    /// rtol = 1e-10, atol = 0 and maxiter = 10·n + 100 for a system of size n (CG on a
    /// Hermitian positive definite A converges in n steps in exact arithmetic, so this is
    /// generous).
    #[must_use]
    pub fn for_size(n: usize) -> Self {
        Self {
            rtol: 1e-10,
            atol: 0.0,
            maxiter: n.saturating_mul(10).saturating_add(100),
        }
    }
}

/// What [`conjugate_gradient`] did (iterations are CG steps).
pub type CgInfo = KrylovInfo;

/// Solves Ax = b by PCG from the initial guess in `x` (overwritten by the result; module
/// docs for the stopping rule, the scaling and the errors). b = 0 gives x = 0.
pub fn conjugate_gradient<S: Scalar>(
    a: &impl LinearOperator<S>,
    m: &impl Precond<S>,
    b: &[S],
    x: &mut [S],
    params: CgParams,
) -> Result<CgInfo> {
    let Some(mut sys) = Scaled::new(a, m, b, x, params.rtol, params.atol)? else {
        return Ok(KrylovInfo::zero());
    };
    let iterations = iterate(
        a,
        m,
        &sys.b,
        x,
        sys.target,
        params.maxiter,
        &mut sys.sa,
        &mut sys.sm,
    )?;
    sys.finish(a, b, x, iterations)
}

/// [`Error::LengthMismatch`] unless `len` is n.
pub(super) fn check_len(n: usize, len: usize) -> Result<()> {
    if len != n {
        return Err(Error::LengthMismatch {
            expected: n,
            actual: len,
        });
    }
    Ok(())
}

/// The system scaled by 2^−e, e the binary exponent of ‖b‖ (module docs, "Scaling"): 2^−e·b,
/// the target ‖r‖ of the scaled system and the scratch of A and M.
pub(super) struct Scaled<S> {
    /// 2^−e·b.
    pub(super) b: Vec<S>,
    /// max(rtol·‖2^−e·b‖, 2^−e·atol).
    pub(super) target: f64,
    /// A's scratch.
    pub(super) sa: Vec<Complex64>,
    /// M's scratch.
    pub(super) sm: Vec<Complex64>,
    e: i32,
    rtol: f64,
    atol: f64,
}

impl<S: Scalar> Scaled<S> {
    /// The scaled system with x ← 2^−e·x in place, after the length checks; None (and
    /// x = 0) for b = 0.
    pub(super) fn new(
        a: &impl LinearOperator<S>,
        m: &impl Precond<S>,
        b: &[S],
        x: &mut [S],
        rtol: f64,
        atol: f64,
    ) -> Result<Option<Self>> {
        let n = a.ncols();
        check_len(n, b.len())?;
        check_len(n, x.len())?;
        let bn = S::norm2(b);
        if bn == 0.0 {
            x.fill(S::ZERO);
            return Ok(None);
        }
        let e = exponent(bn).unwrap_or(0);
        let mut bs = try_filled("the scaled right-hand side", "", n, S::ZERO)?;
        bs.iter_mut().zip(b).for_each(|(s, v)| *s = v.scale2(-e));
        x.iter_mut().for_each(|z| *z = z.scale2(-e));
        let mut target = rtol * S::norm2(&bs);
        if atol > 0.0 {
            target = target.max(atol.scale2(-e));
        }
        Ok(Some(Self {
            b: bs,
            target,
            sa: a.make_scratch_vec()?,
            sm: m.make_scratch_vec()?,
            e,
            rtol,
            atol,
        }))
    }

    /// x ← 2^e·x ([`Error::Overflow`] if it overflows) and what the solve did: the true
    /// relative residual of the unscaled system, converged when it is finite and meets
    /// max(rtol, atol/‖b‖).
    pub(super) fn finish(
        mut self,
        a: &impl LinearOperator<S>,
        b: &[S],
        x: &mut [S],
        iterations: usize,
    ) -> Result<KrylovInfo> {
        x.iter_mut().for_each(|z| *z = z.scale2(self.e));
        if !x.iter().all(|z| z.is_finite()) {
            return Err(Error::Overflow {
                what: "the solution",
            });
        }
        let residual = relative_residual(a, b, x, &mut self.b, &mut self.sa)?;
        let absolute_ok = self.atol > 0.0 && residual * S::norm2(b) <= self.atol;
        Ok(KrylovInfo {
            iterations,
            residual,
            converged: residual <= self.rtol || absolute_ok,
        })
    }
}

/// The PCG iteration on the scaled system from x; returns the number of steps.
#[allow(clippy::too_many_arguments)]
fn iterate<S: Scalar>(
    a: &impl LinearOperator<S>,
    m: &impl Precond<S>,
    b: &[S],
    x: &mut [S],
    target: f64,
    maxiter: usize,
    sa: &mut [Complex64],
    sm: &mut [Complex64],
) -> Result<usize> {
    let n = b.len();
    let mut r = try_filled("the CG vectors", "", n, S::ZERO)?;
    let mut z = try_filled("the CG vectors", "", n, S::ZERO)?;
    let mut p = try_filled("the CG vectors", "", n, S::ZERO)?;
    let mut q = try_filled("the CG vectors", "", n, S::ZERO)?;
    let residual = |x: &[S], r: &mut [S], sa: &mut [_]| -> Result<f64> {
        a.apply_with_scratch(x, r, sa, Op::Plain)?;
        r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = *bi - *ri);
        Ok(S::norm2(r))
    };
    let mut rn = residual(x, &mut r, sa)?;
    let mut it = 0;
    while rn > target && it < maxiter {
        // (Re)start from the true residual.
        m.apply_precond(&r, &mut z, sm)?;
        p.copy_from_slice(&z);
        let mut rz: f64 = dot(&r, &z).re();
        while it < maxiter {
            a.apply_with_scratch(&p, &mut q, sa, Op::Plain)?;
            let pq = dot(&p, &q);
            if pq.re().is_nan() || pq.re() <= 0.0 || rz.is_nan() || rz <= 0.0 {
                if rn <= target {
                    break;
                }
                return Err(Error::NotPositiveDefinite {
                    what: "conjugate gradients",
                    detail: format!(
                        "at iteration {it}: pᴴTp = {pq}, rᴴM⁻¹r = {rz:e}; use method gmres"
                    ),
                });
            }
            let alpha = rz / pq.re();
            x.iter_mut().zip(&p).for_each(|(xi, pi)| *xi += *pi * alpha);
            r.iter_mut().zip(&q).for_each(|(ri, qi)| *ri -= *qi * alpha);
            it += 1;
            rn = S::norm2(&r);
            if rn <= target {
                break;
            }
            m.apply_precond(&r, &mut z, sm)?;
            let rz_new = dot(&r, &z).re();
            let beta = rz_new / rz;
            rz = rz_new;
            p.iter_mut()
                .zip(&z)
                .for_each(|(pi, zi)| *pi = *zi + *pi * beta);
        }
        let true_rn = residual(x, &mut r, sa)?;
        if true_rn <= target || it >= maxiter {
            break;
        }
        rn = true_rn;
    }
    Ok(it)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::solve::linop::Identity;
    use num_complex::Complex64 as C;

    /// A dense row-major n×n matrix as an operator (the reference of these tests).
    pub(in crate::solve) struct Dense<S> {
        pub n: usize,
        pub a: Vec<S>,
    }

    impl<S: Scalar> LinearOperator<S> for Dense<S> {
        fn nrows(&self) -> usize {
            self.n
        }
        fn ncols(&self) -> usize {
            self.n
        }
        fn is_real(&self) -> bool {
            self.a.iter().all(|z| z.im() == 0.0)
        }
        fn scratch_len(&self) -> usize {
            0
        }
        fn apply_with_scratch(&self, x: &[S], y: &mut [S], _: &mut [C], op: Op) -> Result<()> {
            let n = self.n;
            for (j, yj) in y.iter_mut().enumerate() {
                *yj = (0..n)
                    .map(|k| match op {
                        Op::Plain => self.a[j * n + k] * x[k],
                        Op::Transpose => self.a[k * n + j] * x[k],
                        Op::Adjoint => self.a[k * n + j].conj() * x[k],
                    })
                    .sum();
            }
            Ok(())
        }
    }

    impl<S: Scalar> Precond<S> for Dense<S> {}

    /// The SPD matrix AᵀA + n·I of a fixed pseudo-random A.
    pub(in crate::solve) fn spd(n: usize) -> Dense<f64> {
        let g: Vec<f64> = (0..n * n)
            .map(|i| ((i * 7919 + 13) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let mut a = vec![0.0; n * n];
        for j in 0..n {
            for k in 0..n {
                a[j * n + k] = (0..n).map(|l| g[l * n + j] * g[l * n + k]).sum::<f64>()
                    + if j == k { n as f64 } else { 0.0 };
            }
        }
        Dense { n, a }
    }

    /// PCG solves an SPD system against nalgebra's LU at every scale of b (the power-of-two
    /// scaling): relative error 1e-9, what rtol = 1e-12 allows for κ ≤ 10 here; its
    /// reported residual is the true one. b = 0 gives x = 0.
    #[test]
    fn cg_matches_dense_lu() {
        let n = 20;
        let a = spd(n);
        let b: Vec<f64> = (0..n).map(|j| (j as f64).sin()).collect();
        let want = nalgebra::DMatrix::from_row_slice(n, n, &a.a)
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&b))
            .unwrap();
        let params = CgParams {
            rtol: 1e-12,
            ..CgParams::for_size(n)
        };
        for k in [-1000, 0, 1000] {
            let bk: Vec<f64> = b.iter().map(|v| v.scale2(k)).collect();
            let mut x = vec![0.0; n];
            let info = conjugate_gradient(&a, &Identity::new(n), &bk, &mut x, params).unwrap();
            assert!(info.converged && info.residual <= 1e-12, "{info:?}");
            let mut r = vec![0.0; n];
            let res = relative_residual(&a, &bk, &x, &mut r, &mut []).unwrap();
            assert_eq!(res, info.residual);
            for j in 0..n {
                assert!(
                    (x[j].scale2(-k) - want[j]).abs() < 1e-9 * want.norm(),
                    "{k} {j}"
                );
            }
        }
        let mut x = vec![1.0; n];
        let info = conjugate_gradient(&a, &a, &[0.0; 20], &mut x, params).unwrap();
        assert!(info.converged && x.iter().all(|v| *v == 0.0));
    }

    /// atol alone stops the iteration (rtol unreachable); maxiter = 0 is not converged.
    #[test]
    fn cg_atol_and_maxiter() {
        let n = 20;
        let a = spd(n);
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        let p = CgParams {
            rtol: 1e-300,
            atol: 1e-6,
            maxiter: 1000,
        };
        let info = conjugate_gradient(&a, &Identity::new(n), &b, &mut x, p).unwrap();
        let bn = (n as f64).sqrt();
        assert!(info.converged && info.residual * bn <= 1e-6, "{info:?}");
        let mut x = vec![0.0; n];
        let p = CgParams {
            maxiter: 0,
            ..CgParams::for_size(n)
        };
        let info = conjugate_gradient(&a, &Identity::new(n), &b, &mut x, p).unwrap();
        assert!(!info.converged && info.iterations == 0, "{info:?}");
    }

    /// An indefinite A is NotPositiveDefinite, never a converged answer.
    #[test]
    fn cg_indefinite_is_an_error() {
        let a = Dense {
            n: 2,
            a: vec![1.0, 0.0, 0.0, -1.0],
        };
        let mut x = vec![0.0; 2];
        let err = conjugate_gradient(
            &a,
            &Identity::new(2),
            &[1.0, 1.0],
            &mut x,
            CgParams::for_size(2),
        );
        assert!(
            matches!(err, Err(Error::NotPositiveDefinite { .. })),
            "{err:?}"
        );
    }
}
