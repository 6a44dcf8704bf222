//! Triangular Toeplitz solves by substitution, with the residual of the same summation.
//!
//! A lower-triangular T (t_{−d} = 0 for d ≥ 1) gives x_j = (b_j − Σ_{d=1}^{j} t_d·x_{j−d})/t_0,
//! j = 0, 1, …; an upper one x_j = (b_j − Σ_{d≥1} t_{−d}·x_{j+d})/t_0 from j = N−1 down. The
//! sums run over the nonzero t_d only, so the work is N·nnz (nnz the nonzero off-diagonal
//! entries of the triangle): O(N) for a banded T, O(N²) for a full one, which is why it is
//! used up to [`SUBSTITUTION_MAX_WORK`] (or for at most [`SUBSTITUTION_BAND`] nonzeros) and
//! the λ = 0 λ-circulant solve beyond.
//!
//! Why substitution and not the λ = 0 solve everywhere: substitution is componentwise
//! backward stable, (T + ΔT)x̂ = b with |ΔT| ≤ nnz·ε·|T| (Higham, *Accuracy and Stability*,
//! Thm. 8.5), so its forward error is bounded by cond(T, x)·nnz·ε. For a solution that grows
//! (t = (1, −1.3, 0, …), x_k = 1.3^k) cond(T, x) is small while ‖T‖‖x‖/‖b‖ is huge; a
//! normwise backward stable solve (the FFT-based λ = 0 solve) then has a forward error of
//! ε·‖T‖‖x‖/‖b‖·κ, measured 1.1e-5 at N = 100, against 1e-15 by substitution. The residual
//! b − Tx is summed the same way (direct products, no FFT), so it is as accurate as the
//! substitution and exactly 0 where every step was exact (t = (1, −2, 0, …), x_k = 2^k).
//!
//! Range: T and b are scaled by powers of two (exact) to largest entries in [1, 2) first
//! and x scaled back, so only an x that itself overflows (or whose substitution overflows
//! on the way) is an error, [`Error::Overflow`]; a zero diagonal is [`Error::Singular`].

use super::Toeplitz;
use crate::alloc::try_with_capacity;
use crate::error::{Error, Result};
use crate::pow2::exponent;
use crate::solve::Scalar;

/// Largest N·nnz solved by substitution: 2^25 complex multiply-adds take ~0.1 s (measured:
/// N = 11 000 with a full column, 1.2e8, took 0.3 s against 8 ms for the λ = 0 solve), a
/// cost bounded to a few times a large FFT-based solve; beyond, the λ = 0 solve is used.
pub(super) const SUBSTITUTION_MAX_WORK: usize = 1 << 25;

/// At most this many nonzero off-diagonal entries, substitution is used at every N: its
/// O(64·N) work is below the λ = 0 solve's (measured at N = 2^20: 50 nonzeros by
/// substitution 0.28 s, by the λ = 0 solve 0.74 s).
pub(super) const SUBSTITUTION_BAND: usize = 64;

/// x with Tx = b for a triangular T by substitution, and the relative residual
/// ‖b − Tx‖₂/‖b‖₂ of the same summation; `None` when N·nnz exceeds
/// [`SUBSTITUTION_MAX_WORK`] and nnz exceeds [`SUBSTITUTION_BAND`] (or T is not
/// triangular).
pub(super) fn substitution<S: Scalar>(t: &Toeplitz, b: &[S]) -> Result<Option<(Vec<S>, f64)>> {
    let n = t.n();
    let lower = t.is_lower_triangular();
    if !lower && !t.is_upper_triangular() {
        return Ok(None);
    }
    // The triangle's entries t_0, t_{±1}, …: the column for a lower T, the row for an upper.
    let tri = if lower {
        t.first_column()
    } else {
        t.first_row()
    };
    let t0 = tri[0];
    if t0.re == 0.0 && t0.im == 0.0 {
        return Err(Error::Singular {
            mode: 0,
            modulus: 0.0,
            tolerance: 0.0,
        });
    }
    let nnz = tri[1..]
        .iter()
        .filter(|z| z.re != 0.0 || z.im != 0.0)
        .count();
    if n.saturating_mul(nnz) > SUBSTITUTION_MAX_WORK && nnz > SUBSTITUTION_BAND {
        return Ok(None);
    }
    // Scale T to a largest part in [1, 2) and b likewise (exact), so that no product or sum
    // of a representable solution leaves the range.
    let et = crate::pow2::max_exponent(tri).unwrap_or(0);
    let bmax = b.iter().fold(0.0f64, |m, z| m.max(z.abs()));
    let eb = exponent(bmax).unwrap_or(0);
    let mut nz: Vec<(usize, S)> = try_with_capacity("the triangle's entries", "", nnz)?;
    nz.extend(
        tri.iter()
            .enumerate()
            .skip(1)
            .filter(|(_, z)| z.re != 0.0 || z.im != 0.0)
            .map(|(d, z)| (d, S::from_complex(crate::pow2::scalbn_c(*z, -et)))),
    );
    let d0 = S::from_complex(crate::pow2::scalbn_c(t0, -et));
    let mut bs: Vec<S> = try_with_capacity("the scaled right-hand side", "", n)?;
    bs.extend(b.iter().map(|z| z.scale2(-eb)));
    // Work in the order of the substitution: index i = j (lower) or N−1−j (upper), so that
    // x_i depends on x_{i−d}.
    let idx = |i: usize| if lower { i } else { n - 1 - i };
    let mut x: Vec<S> = try_with_capacity("the triangular solution", "", n)?;
    for i in 0..n {
        let mut s = bs[idx(i)];
        for &(d, td) in &nz {
            if d > i {
                break;
            }
            s -= td * x[i - d];
        }
        let xi = s.hdiv(d0);
        if !xi.is_finite() {
            return Err(Error::Overflow {
                what: "the triangular solution",
            });
        }
        x.push(xi);
    }
    // r = b − Tx, summed the same way (in the substitution's order; its norm is unchanged).
    let mut r: Vec<S> = try_with_capacity("the residual", "", n)?;
    for i in 0..n {
        let mut s = bs[idx(i)] - d0 * x[i];
        for &(d, td) in &nz {
            if d > i {
                break;
            }
            s -= td * x[i - d];
        }
        r.push(s);
    }
    let (rn, bn) = (S::norm2(&r), S::norm2(&bs));
    let residual = if bn == 0.0 { 0.0 } else { rn / bn };
    // Back to the caller's order and scale: x = 2^(eb − et)·x_s.
    if !lower {
        x.reverse();
    }
    let e = eb - et;
    for z in &mut x {
        *z = z.scale2(e);
        if !z.is_finite() {
            return Err(Error::Overflow {
                what: "the triangular solution",
            });
        }
    }
    Ok(Some((x, residual)))
}
