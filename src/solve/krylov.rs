//! The scalar-generic pieces of the crate's Krylov solvers: the [`Scalar`] trait (f64 and
//! Complex64), inner products and norms, and one cycle of right-preconditioned GMRES with
//! modified Gram–Schmidt ([`Arnoldi::cycle`]) over an operator closure. Used by the
//! λ-circulant solve's GMRES fallback (`src/solve/fallback.rs`, complex) and by the
//! operator-generic restarted GMRES (`src/solve/gmres.rs`, real and complex), so both run the
//! same Arnoldi process.
//!
//! Every norm, rotation and division is homogeneous (see `src/scale.rs`): a power-of-two
//! scaling of the operator or the right-hand side scales the iterates exactly, which the
//! λ-circulant solve's scaling step relies on.

use crate::alloc::{checked_len, try_filled};
use crate::error::Result;
pub use crate::scalar::Scalar;
use crate::scale::cabs;
use num_complex::Complex64;

type C = Complex64;

/// What a Krylov solve did ([`super::cg::CgInfo`], [`super::gmres::GmresInfo`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KrylovInfo {
    /// Steps taken (CG steps; GMRES Krylov steps over all cycles).
    pub iterations: usize,
    /// The final relative residual ‖b − Ax‖₂/‖b‖₂, recomputed with A's product.
    pub residual: f64,
    /// Whether that residual is finite and meets max(rtol, atol/‖b‖).
    pub converged: bool,
}

impl KrylovInfo {
    /// The solve of b = 0: x = 0, exactly.
    pub(crate) fn zero() -> Self {
        Self {
            iterations: 0,
            residual: 0.0,
            converged: true,
        }
    }
}

/// Σ conj(a_i)·b_i.
pub(crate) fn dot<S: Scalar>(a: &[S], b: &[S]) -> S {
    a.iter().zip(b).map(|(x, y)| x.conj() * *y).sum()
}

/// (c, s, ρ) with [c s; −s̄ c]·(a, b) = (ρ, 0), c real, b real ≥ 0.
fn givens<S: Scalar>(a: S, b: f64) -> (f64, S, S) {
    let aa = a.abs();
    if aa == 0.0 {
        return (0.0, S::from_re(1.0), S::from_re(b));
    }
    let r = cabs(C::new(aa, b));
    let alpha = a / aa;
    (aa / r, alpha * (b / r), alpha * r)
}

/// The workspace of restarted GMRES of dimension `dim` on vectors of length `n`: the Krylov
/// basis V (dim + 1 vectors), the rotated Hessenberg matrix H, the rotations and the rotated
/// right-hand side g.
pub(crate) struct Arnoldi<S> {
    n: usize,
    dim: usize,
    v: Vec<S>,
    h: Vec<S>,
    cs: Vec<f64>,
    sn: Vec<S>,
    g: Vec<S>,
}

impl<S: Scalar> Arnoldi<S> {
    /// The workspace; [`crate::Error::TooLarge`] when the basis cannot be allocated.
    pub(crate) fn new(n: usize, dim: usize) -> Result<Self> {
        let dim = dim.max(1);
        let len = checked_len::<S>("the GMRES basis", "", dim + 1, n)?;
        Ok(Self {
            n,
            dim,
            v: try_filled("the GMRES basis", "", len, S::ZERO)?,
            h: vec![S::ZERO; (dim + 1) * dim],
            cs: vec![0.0; dim],
            sn: vec![S::ZERO; dim],
            g: vec![S::ZERO; dim + 1],
        })
    }

    /// One cycle of right-preconditioned GMRES from the residual r (‖r‖ = beta, finite,
    /// positive): at most min(`steps`, dim) Arnoldi steps w = A·M⁻¹v_k, orthogonalised by modified
    /// Gram–Schmidt, stopping early when the recursive residual |g_k| ≤ `target` or on a
    /// (lucky or non-finite) breakdown. Writes u = V·y, y the least-squares solution, into `u`
    /// (the caller applies M⁻¹ and adds it to x) and returns the number of steps taken (≥ 1
    /// when steps ≥ 1). `z` is scratch of length n.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn cycle(
        &mut self,
        r: &[S],
        beta: f64,
        steps: usize,
        target: f64,
        z: &mut [S],
        u: &mut [S],
        mut op: impl FnMut(&[S], &mut [S]) -> Result<()>,
        mut precond: impl FnMut(&[S], &mut [S]) -> Result<()>,
    ) -> Result<usize> {
        let (n, dim) = (self.n, self.dim);
        let (v, h, cs, sn, g) = (
            &mut self.v,
            &mut self.h,
            &mut self.cs,
            &mut self.sn,
            &mut self.g,
        );
        v[..n]
            .iter_mut()
            .zip(r)
            .for_each(|(vi, ri)| *vi = *ri / beta);
        g.iter_mut().for_each(|gi| *gi = S::ZERO);
        g[0] = S::from_re(beta);
        let steps = steps.min(dim);
        let mut k = 0;
        while k < steps {
            let (done, next) = v.split_at_mut((k + 1) * n);
            precond(&done[k * n..], z)?;
            let w = &mut next[..n];
            op(z, w)?;
            for i in 0..=k {
                let vi = &done[i * n..(i + 1) * n];
                let hik = dot(vi, w);
                w.iter_mut().zip(vi).for_each(|(wj, vj)| *wj -= hik * *vj);
                h[i * dim + k] = hik;
            }
            let hn = S::norm2(w);
            // The previous rotations, then a new one that zeroes h[k+1][k].
            for i in 0..k {
                let (a, bb) = (h[i * dim + k], h[(i + 1) * dim + k]);
                h[i * dim + k] = a * cs[i] + sn[i] * bb;
                h[(i + 1) * dim + k] = -sn[i].conj() * a + bb * cs[i];
            }
            let (c, s, rho) = givens(h[k * dim + k], hn);
            cs[k] = c;
            sn[k] = s;
            h[k * dim + k] = rho;
            g[k + 1] = -s.conj() * g[k];
            g[k] *= c;
            k += 1;
            if !(hn > 0.0 && hn.is_finite()) || g[k].abs() <= target {
                break;
            }
            w.iter_mut().for_each(|wj| *wj /= hn);
        }
        // y = H⁻¹g (upper triangular k×k), u = V·y.
        let mut y = vec![S::ZERO; k];
        for i in (0..k).rev() {
            let s: S = (i + 1..k).map(|j| h[i * dim + j] * y[j]).sum();
            y[i] = (g[i] - s).hdiv(h[i * dim + i]);
        }
        u.iter_mut().for_each(|ui| *ui = S::ZERO);
        for (i, yi) in y.iter().enumerate() {
            u.iter_mut()
                .zip(&v[i * n..(i + 1) * n])
                .for_each(|(ui, vi)| *ui += *yi * *vi);
        }
        Ok(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pow2::scalbn;
    use crate::scalar::norm2_real;
    use crate::scale::norm2;

    /// The real norm is homogeneous bit for bit and safe at extreme scales.
    #[test]
    fn real_norm_at_extreme_scales() {
        let v = [0.3, -1.7, 2.5, 0.1];
        for k in [-1060, -1000, -600, -3, 1, 7, 600, 1000] {
            let w: Vec<f64> = v.iter().map(|x| scalbn(*x, k)).collect();
            if k > -1000 {
                assert_eq!(norm2_real(&w), scalbn(norm2_real(&v), k), "k = {k}");
            } else {
                let rel = norm2_real(&w) / scalbn(norm2_real(&v), k) - 1.0;
                assert!(rel.abs() < 1e-3, "k = {k}: {rel}");
            }
        }
        assert_eq!(norm2_real(&[3e300, 4e300]), 5e300);
        assert_eq!(norm2_real(&[0.0, 0.0]), 0.0);
    }

    /// One full cycle of dimension n solves a small nonsymmetric system exactly (to
    /// rounding), in both fields, against a dense LU (nalgebra). Tolerance 1e-12 relative:
    /// κ of this diagonally dominant 6×6 matrix is below 10.
    #[test]
    fn one_cycle_of_full_dimension_solves_exactly() {
        let n = 6;
        let a: Vec<f64> = (0..n * n)
            .map(|i| {
                let (j, k) = (i / n, i % n);
                if j == k {
                    8.0
                } else {
                    ((j * 7 + k * 3) % 5) as f64 - 2.0
                }
            })
            .collect();
        let b: Vec<f64> = (0..n).map(|j| j as f64 - 1.5).collect();
        let dense = nalgebra::DMatrix::from_row_slice(n, n, &a);
        let want = dense
            .clone()
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&b))
            .unwrap();
        let mut ws = Arnoldi::<f64>::new(n, n).unwrap();
        let (mut z, mut u) = (vec![0.0; n], vec![0.0; n]);
        let beta = norm2_real(&b);
        let matvec = |x: &[f64], y: &mut [f64]| {
            for j in 0..n {
                y[j] = (0..n).map(|k| a[j * n + k] * x[k]).sum();
            }
            Ok(())
        };
        let id = |x: &[f64], y: &mut [f64]| {
            y.copy_from_slice(x);
            Ok(())
        };
        let k = ws
            .cycle(&b, beta, n, 0.0, &mut z, &mut u, matvec, id)
            .unwrap();
        assert_eq!(k, n);
        for j in 0..n {
            assert!((u[j] - want[j]).abs() < 1e-12 * want.norm(), "{j}");
        }
        // The same system in complex arithmetic (times e^{0.3i}: x the same).
        let rot = C::from_polar(1.0, 0.3);
        let bc: Vec<C> = b.iter().map(|x| rot * x).collect();
        let mut ws = Arnoldi::<C>::new(n, n).unwrap();
        let (mut z, mut u) = (vec![C::ZERO; n], vec![C::ZERO; n]);
        let matvec = |x: &[C], y: &mut [C]| {
            for j in 0..n {
                y[j] = (0..n).map(|k| x[k] * a[j * n + k]).sum();
            }
            Ok(())
        };
        let id = |x: &[C], y: &mut [C]| {
            y.copy_from_slice(x);
            Ok(())
        };
        ws.cycle(&bc, norm2(&bc), n, 0.0, &mut z, &mut u, matvec, id)
            .unwrap();
        for j in 0..n {
            assert!((u[j] - rot * want[j]).norm() < 1e-12 * want.norm(), "{j}");
        }
    }
}
