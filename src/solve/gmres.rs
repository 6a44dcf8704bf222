//! Right-preconditioned restarted GMRES with modified Gram–Schmidt for any
//! [`LinearOperator`] A and preconditioner M ([`Precond`], applied as M⁻¹), in f64 or
//! Complex64: [`gmres`] with [`GmresParams`] in and [`GmresInfo`] out (its errors are
//! [`crate::Error`]). One cycle is the shared Arnoldi process of
//! `src/solve/krylov.rs` (`Arnoldi`); each restart begins from the TRUE residual b − Ax.
//!
//! # Stopping and the result (scipy's `gmres` vocabulary)
//! The target is ‖b − Ax‖₂ ≤ max(rtol·‖b‖₂, atol); `restart` is the Krylov dimension of a
//! cycle and `maxiter` counts Krylov steps over all cycles. A cycle aims at half the target
//! (the recursive residual may be optimistic), and the solve stops when the true residual
//! meets the target, after `maxiter` steps, on a non-finite residual or correction, or on
//! stagnation: [`STAGNATION_CYCLES`] cycles in a row that each leave more than
//! [`STAGNATION_FACTOR`] of the best true residual so far. `converged` is true only when the
//! residual recomputed on the returned x is finite and meets the target.
//!
//! The iteration runs on 2^−e·b, e the binary exponent of ‖b‖₂, and x is scaled back (as
//! [`super::cg`]; [`crate::Error::Overflow`] if x overflows).
//!
//! # Errors
//! [`crate::Error::LengthMismatch`] for b or x of the wrong length, [`crate::Error::TooLarge`] when the
//! Krylov basis cannot be allocated, [`crate::Error::Overflow`] when x overflows, and the
//! products' errors.

use super::cg::Scaled;
use super::krylov::{Arnoldi, KrylovInfo, Scalar};
use crate::alloc::try_filled;
use crate::error::Result;
use crate::operator::Op;
use crate::solve::linop::{LinearOperator, Precond};

/// GMRES's stagnation test: a restart cycle that leaves more than this fraction of the true
/// residual makes no useful progress (at that rate 1e-10 is ~23 000 cycles away).
pub const STAGNATION_FACTOR: f64 = 0.999;

/// GMRES stops (not converged) after this many stagnating cycles in a row.
pub const STAGNATION_CYCLES: usize = 5;

/// The largest default `maxiter` ([`GmresParams::for_size`]), in Krylov steps.
pub const DEFAULT_MAXITER_CAP: usize = 10_000;

/// The parameters of [`gmres`] (scipy's meanings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmresParams {
    /// The relative residual ‖b − Ax‖/‖b‖ to reach.
    pub rtol: f64,
    /// The absolute residual ‖b − Ax‖ that also suffices (0: rtol alone).
    pub atol: f64,
    /// Most Krylov steps over all restart cycles.
    pub maxiter: usize,
    /// The Krylov dimension of one cycle (≥ 1; 0 is taken as 1).
    pub restart: usize,
}

impl GmresParams {
    /// rtol = 1e-10, atol = 0, restart = 50 and maxiter = min(10·n + 100,
    /// [`DEFAULT_MAXITER_CAP`]) for a system of size n: GMRES has no finite-step bound, and
    /// the cap (as scipy's min(10n, 10000)) makes a slowly converging solve return.
    #[must_use]
    pub fn for_size(n: usize) -> Self {
        Self {
            rtol: 1e-10,
            atol: 0.0,
            maxiter: n
                .saturating_mul(10)
                .saturating_add(100)
                .min(DEFAULT_MAXITER_CAP),
            restart: 50,
        }
    }
}

/// What [`gmres`] did (iterations are Krylov steps over all cycles).
pub type GmresInfo = KrylovInfo;

/// Solves Ax = b by right-preconditioned GMRES(restart) from the initial guess in `x`
/// (overwritten by the result; module docs for the stopping rule and the errors). b = 0
/// gives x = 0.
pub fn gmres<S: Scalar>(
    a: &impl LinearOperator<S>,
    m: &impl Precond<S>,
    b: &[S],
    x: &mut [S],
    params: GmresParams,
) -> Result<GmresInfo> {
    let Some(mut sys) = Scaled::new(a, m, b, x, params.rtol, params.atol)? else {
        return Ok(KrylovInfo::zero());
    };
    let (n, target) = (b.len(), sys.target);
    let (bs, sa, sm) = (&sys.b, &mut sys.sa, &mut sys.sm);
    let maxiter = params.maxiter;
    let dim = params.restart.max(1).min(n).min(maxiter.max(1));
    let mut arnoldi = Arnoldi::<S>::new(n, dim)?;
    let mut r = try_filled("the GMRES vectors", "", n, S::ZERO)?;
    let mut z = try_filled("the GMRES vectors", "", n, S::ZERO)?;
    let mut u = try_filled("the GMRES vectors", "", n, S::ZERO)?;
    let mut it = 0;
    let (mut last, mut stalled) = (f64::INFINITY, 0);
    loop {
        a.apply_with_scratch(x, &mut r, sa, Op::Plain)?;
        r.iter_mut().zip(bs).for_each(|(ri, bi)| *ri = *bi - *ri);
        let beta = S::norm2(&r);
        if beta <= target || it >= maxiter || !beta.is_finite() {
            break;
        }
        // Stagnation (module docs): at that rate rtol is thousands of cycles away, and a
        // restarted GMRES that stalls completely would otherwise run to maxiter.
        if beta > STAGNATION_FACTOR * last {
            stalled += 1;
            if stalled >= STAGNATION_CYCLES {
                break;
            }
        } else {
            stalled = 0;
        }
        last = last.min(beta);
        // Aim below the target: the recursive residual may be optimistic.
        it += arnoldi.cycle(
            &r,
            beta,
            maxiter - it,
            0.5 * target,
            &mut z,
            &mut u,
            |v, w| a.apply_with_scratch(v, w, sa, Op::Plain),
            |v, w| m.apply_precond(v, w, sm),
        )?;
        // x += M⁻¹·V·y.
        m.apply_precond(&u, &mut z, sm)?;
        if !z.iter().all(|zi| zi.is_finite()) {
            break;
        }
        x.iter_mut().zip(&z).for_each(|(xi, zi)| *xi += *zi);
    }
    sys.finish(a, b, x, it)
}

#[cfg(test)]
mod tests {
    use super::super::cg::tests::Dense;
    use super::*;
    use crate::solve::linop::Identity;
    use num_complex::Complex64 as C;

    /// A nonsymmetric complex system against nalgebra's LU, with restart 3 < n (several
    /// cycles): relative error 1e-9 (rtol 1e-12, κ below 10 for this diagonally dominant
    /// matrix); the reported residual is finite and meets rtol.
    #[test]
    fn gmres_matches_dense_lu() {
        let n = 12;
        let a: Vec<C> = (0..n * n)
            .map(|i| {
                let (j, k) = (i / n, i % n);
                if j == k {
                    C::new(6.0, 1.0)
                } else {
                    C::new(
                        ((j * 5 + k * 3) % 7) as f64 / 7.0 - 0.5,
                        ((j + 2 * k) % 3) as f64 / 6.0,
                    )
                }
            })
            .collect();
        let b: Vec<C> = (0..n).map(|j| C::new(j as f64, 1.0 - j as f64)).collect();
        let want = nalgebra::DMatrix::from_row_slice(n, n, &a)
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&b))
            .unwrap();
        let op = Dense { n, a };
        let mut x = vec![C::ZERO; n];
        let params = GmresParams {
            rtol: 1e-12,
            restart: 3,
            ..GmresParams::for_size(n)
        };
        let info = gmres(&op, &Identity::new(n), &b, &mut x, params).unwrap();
        assert!(
            info.converged && info.residual <= 1e-12 && info.iterations > 3,
            "{info:?}"
        );
        for j in 0..n {
            assert!((x[j] - want[j]).norm() < 1e-9 * want.norm(), "{j}");
        }
    }

    /// GMRES(1) on a rotation makes no progress: the stagnation rule ends the solve after
    /// STAGNATION_CYCLES cycles, not converged, long before maxiter.
    #[test]
    fn gmres_stagnation_stops() {
        let op = Dense {
            n: 2,
            a: vec![0.0, 1.0, -1.0, 0.0],
        };
        let mut x = vec![0.0; 2];
        let params = GmresParams {
            restart: 1,
            maxiter: 1000,
            ..GmresParams::for_size(2)
        };
        let info = gmres(&op, &Identity::new(2), &[1.0, 0.0], &mut x, params).unwrap();
        assert!(
            !info.converged && info.iterations <= STAGNATION_CYCLES + 1,
            "{info:?}"
        );
    }
}
