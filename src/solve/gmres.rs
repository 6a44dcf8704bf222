//! Right-preconditioned, restarted GMRES with modified Gram–Schmidt Arnoldi: the fallback
//! when the refinement stagnates.
//!
//! It minimises ‖b − Φ(x₀ + M⁻¹Vy)‖ over the Krylov space of ΦM⁻¹, with every product Φv
//! the accurate one of [`crate::operator`], so MGS-GMRES's backward stability (Paige,
//! Rozložník & Strakoš, 2006) carries over up to the preconditioner's rounding; the caller
//! certifies each restart's x by its true residual anyway. Every norm and rotation is built
//! from the homogeneous helpers of [`super::scale`], so a power-of-two scaling of Φ or b
//! scales the iterates exactly.

use super::approx::Approx;
use super::scale::{cabs, cdiv, norm2};
use super::Certificate;
use crate::alloc::{checked_len, try_filled};
use crate::error::Result;
use crate::operator::LambdaCirculant;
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
    let len = checked_len::<C>("the GMRES basis", "", dim + 1, n)?;
    let zero = C::new(0.0, 0.0);
    let mut v = try_filled("the GMRES basis", "", len, zero)?;
    let mut h = vec![zero; (dim + 1) * dim];
    let (mut cs, mut sn) = (vec![0.0; dim], vec![zero; dim]);
    let mut g = vec![zero; dim + 1];
    let mut r = vec![zero; n];
    let mut z = vec![zero; n];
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
        v[..n]
            .iter_mut()
            .zip(&r)
            .for_each(|(vi, ri)| *vi = ri / beta);
        g.iter_mut().for_each(|gi| *gi = zero);
        g[0] = C::new(beta, 0.0);
        let mut k = 0;
        while k < dim {
            let (done, next) = v.split_at_mut((k + 1) * n);
            approx.apply(&done[k * n..], &mut z, &mut tmp);
            let w = &mut next[..n];
            super::product(op, &z, w)?;
            for i in 0..=k {
                let vi = &done[i * n..(i + 1) * n];
                let hik: C = vi.iter().zip(w.iter()).map(|(a, b)| a.conj() * b).sum();
                w.iter_mut().zip(vi).for_each(|(wj, vj)| *wj -= hik * vj);
                h[i * dim + k] = hik;
            }
            let hn = norm2(w);
            // The previous rotations, then a new one that zeroes h[k+1][k].
            for i in 0..k {
                let (a, bb) = (h[i * dim + k], h[(i + 1) * dim + k]);
                h[i * dim + k] = a * cs[i] + sn[i] * bb;
                h[(i + 1) * dim + k] = -sn[i].conj() * a + bb * cs[i];
            }
            let a = h[k * dim + k];
            let (c, s, rho) = givens(a, hn);
            cs[k] = c;
            sn[k] = s;
            h[k * dim + k] = rho;
            g[k + 1] = -s.conj() * g[k];
            g[k] *= c;
            k += 1;
            if !(hn > 0.0 && hn.is_finite()) || cabs(g[k]) <= target {
                break;
            }
            w.iter_mut().for_each(|wj| *wj /= hn);
        }
        // y = H⁻¹g (upper triangular k×k), u = V·y, x += M⁻¹u.
        let mut y = vec![zero; k];
        for i in (0..k).rev() {
            let s: C = (i + 1..k).map(|j| h[i * dim + j] * y[j]).sum();
            y[i] = cdiv(g[i] - s, h[i * dim + i]);
        }
        r.iter_mut().for_each(|ri| *ri = zero);
        for (i, yi) in y.iter().enumerate() {
            r.iter_mut()
                .zip(&v[i * n..(i + 1) * n])
                .for_each(|(ri, vi)| *ri += yi * vi);
        }
        approx.apply(&r, &mut z, &mut tmp);
        x.iter_mut().zip(&z).for_each(|(xi, zi)| *xi += zi);
    }
    x.copy_from_slice(&best_x);
    Ok(best)
}

/// (c, s, ρ) with [c s; −s̄ c]·(a, b) = (ρ, 0), c real, b real ≥ 0.
fn givens(a: C, b: f64) -> (f64, C, C) {
    let aa = cabs(a);
    if aa == 0.0 {
        return (0.0, C::new(1.0, 0.0), C::new(b, 0.0));
    }
    let r = cabs(C::new(aa, b));
    let alpha = a / aa;
    (aa / r, alpha * (b / r), alpha * r)
}
