//! Right-preconditioned, restarted GMRES with modified Gram–Schmidt Arnoldi: the fallback
//! when the refinement stagnates. The Arnoldi cycle is the shared one of
//! [`super::krylov::Arnoldi`] (also [`super::gmres`]'s); this file holds the restarts and
//! their certificate.
//!
//! It minimises ‖b − Φ(x₀ + M⁻¹Vy)‖ over the Krylov space of ΦM⁻¹, with every product Φv
//! the accurate one of [`crate::operator`], so MGS-GMRES's backward stability (Paige,
//! Rozložník & Strakoš, 2006) carries over up to the preconditioner's rounding; the caller
//! certifies each restart's x by its true residual anyway. Every norm and rotation is built
//! from the homogeneous helpers of `src/scale.rs`, so a power-of-two scaling of Φ or b
//! scales the iterates exactly.

use super::approx::Approx;
use super::krylov::Arnoldi;
use super::Certificate;
use crate::alloc::try_filled;
use crate::error::Result;
use crate::operator::LambdaCirculant;
use crate::scale::norm2;
use num_complex::Complex64;

type C = Complex64;

/// Largest Krylov dimension of one cycle.
const MAX_DIM: usize = 256;

/// The Krylov basis holds at most this many complex values (64 MiB).
const MAX_BASIS: usize = 1 << 22;

/// Largest number of restarts.
const MAX_CYCLES: usize = 20;

/// Improves `x` in place; returns the certified backward error of the final x (or the
/// smallest one reached, with `x` that iterate). Stops when a cycle fails to halve it.
pub(super) fn gmres(
    op: &LambdaCirculant,
    approx: &mut Approx,
    b: &[C],
    x: &mut [C],
    cert: &Certificate,
) -> Result<f64> {
    let n = op.n();
    let dim = n.min(MAX_DIM).min((MAX_BASIS / n).max(8));
    let zero = C::new(0.0, 0.0);
    let mut arnoldi = Arnoldi::<C>::new(n, dim)?;
    let mut r = try_filled("the GMRES vectors", "", n, zero)?;
    let mut z = vec![zero; n];
    let mut u = vec![zero; n];
    let mut tmp = vec![zero; n];
    let mut best = f64::INFINITY;
    let mut best_x = x.to_vec();
    for _ in 0..MAX_CYCLES {
        cert.residual(op, b, x, &mut r)?;
        let eta = cert.eta(&r, x);
        if eta.is_nan() || eta >= best {
            break;
        }
        let improved = eta <= 0.5 * best;
        best = eta;
        best_x.copy_from_slice(x);
        if cert.accepts(eta) || !improved {
            break;
        }
        let beta = norm2(&r);
        if !(beta > 0.0 && beta.is_finite()) {
            break;
        }
        // Aim below the bound: the recursive residual may be optimistic near ε.
        let nx = norm2(x).max(norm2(b) / cert.frobenius());
        let target = 0.25 * cert.bound_residual(nx);
        arnoldi.cycle(
            &r,
            beta,
            dim,
            target,
            &mut z,
            &mut u,
            |v, w| super::product(op, v, w),
            |v, w| {
                approx.apply(v, w, &mut tmp);
                Ok(())
            },
        )?;
        // x += M⁻¹u.
        approx.apply(&u, &mut z, &mut tmp);
        x.iter_mut().zip(&z).for_each(|(xi, zi)| *xi += zi);
    }
    x.copy_from_slice(&best_x);
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// GMRES alone (from x₀ = M⁻¹b, as the solve starts) with a deliberately poor
    /// preconditioner — M = m_0·I, the inverse of the operator's diagonal, so each cycle takes
    /// many Arnoldi steps — reaches the certified backward error and agrees with a dense LU
    /// (nalgebra) to 1e-12 relative (κ(Φ) is below 10 for this row, whose off-diagonal
    /// entries sum to less than half the diagonal).
    #[test]
    fn gmres_alone_certifies_with_a_poor_preconditioner() {
        let n = 64;
        let mut s = 7u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut row: Vec<C> = (0..n).map(|_| C::new(next(), next()) * 0.012).collect();
        row[0] = C::new(1.0, 0.2);
        let lam = C::new(0.9, 0.0);
        let op = LambdaCirculant::new(row.clone(), lam).unwrap();
        let mut diag = vec![C::new(0.0, 0.0); n];
        diag[0] = row[0];
        let other = LambdaCirculant::new(diag, lam).unwrap();
        let mut approx = Approx::new(&other).unwrap();
        let b: Vec<C> = (0..n).map(|_| C::new(next(), next())).collect();
        let mut x = vec![C::new(0.0, 0.0); n];
        let mut tmp = vec![C::new(0.0, 0.0); n];
        approx.apply(&b, &mut x, &mut tmp);
        let cert = Certificate::new(&op);
        let mut r = vec![C::new(0.0, 0.0); n];
        cert.residual(&op, &b, &x, &mut r).unwrap();
        assert!(cert.eta(&r, &x) > 1e-6, "the start is far from certified");
        let eta = gmres(&op, &mut approx, &b, &mut x, &cert).unwrap();
        assert!(cert.accepts(eta), "η = {eta:e}");
        let want = op
            .to_dense()
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&b))
            .unwrap();
        let err = (nalgebra::DVector::from_column_slice(&x) - &want).norm() / want.norm();
        assert!(err < 1e-12, "{err:e}");
    }
}
