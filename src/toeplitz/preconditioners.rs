//! λ-circulant preconditioners of Toeplitz matrices, each returned as a [`LambdaCirculant`].
//!
//! # Conventions
//! T\[j,k\] = t_{j−k} ([`Toeplitz`]). A λ-circulant in the crate's row convention,
//! Φ\[j,k\] = m_{(k−j) mod N}·(λ if k < j), is the Toeplitz matrix with t_{−d} = m_d above the
//! diagonal (offset d = k − j ≥ 0) and t_{N−d} = λ·m_d below it (distance N − d). Its
//! eigenvalues are μ_l = m(γz_l), z_l = e^{−2πil/N}, γ = λ^{1/N} (principal root); for
//! |λ| = 1 they are the values at θ_l of the symbol Σ_k t_k e^{ikθ}, on the **λ-grid**
//!
//! ```text
//! θ_l = (2πl − arg λ)/N,   l = 0 … N−1        (λ = 1: 2πl/N;  λ = −1: (2l − 1)π/N)
//! ```
//!
//! (γz_l = e^{−iθ_l}). λ = −1 never samples θ = 0, where symbols such as θ² vanish.
//!
//! # The preconditioners (every formula checked against a dense minimisation in numpy)
//! * [`strang`] (λ ≠ 0): copies the central diagonals, m_d = t_{−d} for d < N/2,
//!   m_d = t_{N−d}/λ for d > N/2, and m_{N/2} = (t_{−N/2} + t_{N/2}/λ)/2 for even N. λ = 1 is
//!   G. Strang's circulant.
//! * [`optimal`] (any λ): the λ-circulant nearest to T in the Frobenius norm,
//!   m_d = ((N−d)·t_{−d} + d·conj(λ)·t_{N−d}) / ((N−d) + d·|λ|²); λ = 1 is T. Chan's
//!   circulant, m_d = ((N−d)t_{−d} + d·t_{N−d})/N. For |λ| = 1 its eigenvalues are the
//!   Rayleigh quotients w_lᴴTw_l of the unit eigenvectors w_l, so for a Hermitian positive
//!   definite T it is Hermitian positive definite.
//! * [`superoptimal`] (λ = 1, Tyrtyshnikov): the circulant C minimising ‖I − C⁻¹T‖_F,
//!   with eigenvalues σ_l = ‖Tᴴw_l‖² / conj(w_lᴴTw_l) (the row-wise least-squares solution
//!   of that problem), i.e. s(T) = c(TTᴴ)·c(Tᴴ)⁻¹ (R. Chan, Jin & Yeung; Tismenetsky).
//!   ‖Tᴴw_l‖² for all l from T's split into a circulant and a skew-circulant part, five FFTs
//!   of length N (`src/toeplitz/superoptimal.rs`), so O(N log N) in all.
//! * [`from_symbol`] (|λ| = 1): the λ-circulant with eigenvalues μ_l = f(θ_l) on the λ-grid
//!   (θ_l taken in [−π, π) by subtracting 2π).
//!
//! For a Hermitian T and |λ| = 1, the Strang and optimal λ-circulants are Hermitian (λ·m_{N−d}
//! = conj(m_d)); they are positive definite when their eigenvalues are (always for
//! `optimal` of a positive definite T; for `strang` when the truncated Fourier sums of the
//! symbol stay positive, as for a positive symbol and n large enough). Every function returns
//! [`Error::Singular`] when the result is singular: some |μ_l| ≤ N·ε·max|μ|.

use super::Toeplitz;
use crate::alloc::try_with_capacity;
use crate::error::{Error, Result};
use crate::operator::LambdaCirculant;
use crate::pow2::{exponent, max_exponent, pow2, scalbn, scalbn_c, scale_pow2};
use crate::scale::{cdiv, max_part};
use num_complex::Complex64;
use rustfft::FftDirection;

pub use super::superoptimal::superoptimal;

type C = Complex64;

/// `Err(Singular)` if some |μ_l| ≤ N·ε·max|μ| (or every μ_l is 0).
fn nonsingular(p: LambdaCirculant) -> Result<LambdaCirculant> {
    check_nonsingular(p.eigenvalues())?;
    Ok(p)
}

/// `Err(Singular)` if some |μ_l| ≤ N·ε·max|μ| (or every μ_l is 0), for the eigenvalues μ of a
/// preconditioner.
///
/// One pass over |μ_l|² (no square root) when max|μ|² lies in [2^−900, 2^900], where no
/// |μ_l|² overflows and one that underflows is far below the tolerance (N·ε·max|μ| ≥
/// 2^−502); the moduli otherwise. Comparing squares decides as the moduli do but for a tie
/// within a rounding of the tolerance.
pub(crate) fn check_nonsingular(mu: &[C]) -> Result<()> {
    let n = mu.len();
    let tol_of = |big: f64| n as f64 * f64::EPSILON * big;
    let (big2, mode2, small2) =
        mu.iter()
            .enumerate()
            .fold((0.0f64, 0, f64::INFINITY), |(big, mode, small), (l, z)| {
                let v = z.norm_sqr();
                let (mode, small) = if v < small { (l, v) } else { (mode, small) };
                (big.max(v), mode, small)
            });
    let (mode, small, big) = if (pow2(-900)..=pow2(900)).contains(&big2) {
        if small2 > tol_of(1.0).powi(2) * big2 {
            return Ok(());
        }
        (mode2, mu[mode2].norm(), big2.sqrt())
    } else {
        let big = mu.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let (mode, small) =
            mu.iter()
                .map(|z| z.norm())
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |a, (l, v)| if v < a.1 { (l, v) } else { a },
                );
        (mode, small, big)
    };
    let tol = tol_of(big);
    if small <= tol || big == 0.0 {
        return Err(Error::Singular {
            mode,
            modulus: small,
            tolerance: tol,
        });
    }
    Ok(())
}

fn check_lambda(lambda: C) -> Result<()> {
    crate::error::check_finite("lambda", &[lambda])
}

/// The Strang-type λ-circulant of T (central diagonals copied; see the module docs); λ ≠ 0.
///
/// Errors: [`Error::InvalidArgument`] for λ = 0 or when an entry t_{N−d}/λ overflows (naming
/// λ), [`Error::NonFinite`] for a non-finite λ, [`Error::Singular`] when the result is
/// singular.
pub fn strang(t: &Toeplitz, lambda: C) -> Result<LambdaCirculant> {
    nonsingular(LambdaCirculant::new(strang_row(t, lambda)?, lambda)?)
}

/// The first row of [`strang`]'s λ-circulant (errors as [`strang`], but for singularity).
///
/// Range: T's entries are scaled by the power of two 2^−s of their largest part first (exact)
/// and the row scaled back, and t/λ is the division of [`cdiv`] (no |λ|², which under- or
/// overflows for |λ| outside 2^±511), so every entry is correctly rounded to a few ε for any
/// finite λ ≠ 0; an entry that overflows (|t_{N−d}/λ| > f64::MAX) is
/// [`Error::InvalidArgument`] naming λ.
pub(crate) fn strang_row(t: &Toeplitz, lambda: C) -> Result<Vec<C>> {
    check_lambda(lambda)?;
    if lambda == C::new(0.0, 0.0) {
        return Err(Error::InvalidArgument(
            "strang needs lambda ≠ 0 (the entries below the diagonal are t_{N-d}/lambda)".into(),
        ));
    }
    let n = t.n();
    let (col, row, s) = scaled_entries(t)?;
    let mut m = try_with_capacity("the preconditioner's first row", "", n)?;
    m.extend((0..n).map(|d| {
        if 2 * d < n {
            row[d]
        } else if 2 * d > n {
            cdiv(col[n - d], lambda)
        } else {
            row[d] * 0.5 + cdiv(col[n - d], lambda) * 0.5
        }
    }));
    unscaled(m, s, lambda)
}

/// The binary exponent of T's largest part (0 for T = 0): the preconditioners scale T's
/// entries by its power of two.
pub(super) fn entries_exponent(t: &Toeplitz) -> i32 {
    max_exponent(t.first_column())
        .into_iter()
        .chain(max_exponent(t.first_row()))
        .max()
        .unwrap_or(0)
}

/// T's first column and row scaled by 2^−s (s = [`entries_exponent`]; exact), and s.
fn scaled_entries(t: &Toeplitz) -> Result<(Vec<C>, Vec<C>, i32)> {
    let (col, row) = (t.first_column(), t.first_row());
    let s = entries_exponent(t);
    let scale = |v: &[C]| -> Result<Vec<C>> {
        let mut w = try_with_capacity("the preconditioner's first row", "", v.len())?;
        w.extend_from_slice(v);
        scale_pow2(&mut w, -s);
        Ok(w)
    };
    Ok((scale(col)?, scale(row)?, s))
}

/// The row m scaled back by 2^s, or [`Error::Overflow`] naming λ when an entry overflows.
fn unscaled(mut m: Vec<C>, s: i32, lambda: C) -> Result<Vec<C>> {
    scale_pow2(&mut m, s);
    if m.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        return Ok(m);
    }
    Err(Error::InvalidArgument(format!(
        "the preconditioner's first row overflows double precision for lambda = {lambda} \
         (its entries below the diagonal are about t_(N-d)/lambda); use a lambda of modulus \
         closer to 1"
    )))
}

/// The Frobenius-optimal λ-circulant of T (T. Chan's circulant for λ = 1; see the module docs).
///
/// Errors: [`Error::NonFinite`] for a non-finite λ, [`Error::Singular`] when the result is
/// singular, [`Error::InvalidArgument`] naming λ when an entry overflows.
pub fn optimal(t: &Toeplitz, lambda: C) -> Result<LambdaCirculant> {
    nonsingular(LambdaCirculant::new(optimal_row(t, lambda)?, lambda)?)
}

/// The first row of [`optimal`]'s λ-circulant (errors as [`optimal`], but for singularity).
///
/// Range: with T scaled as in [`strang_row`] and λ = 2^k·ν (1 ≤ max(|re ν|, |im ν|) < 2),
/// m_d = (a·t_{−d} + d·conj(λ)·t_{N−d})/(a + d·|λ|²), a = N − d, is evaluated as
/// (a·t_{−d}·4^−k + d·conj(ν)t_{N−d}·2^−k)/(a·4^−k + d·|ν|²) for k ≥ 0 and as
/// (a·t_{−d} + d·conj(ν)t_{N−d}·2^k)/(a + d·|ν|²·4^k) for k < 0: each power of two is applied
/// once to a product of numbers of size ≤ 4N, so nothing overflows, and a part that
/// underflows is below ε of the denominator (≥ 1) or of the other part. (The plain formula
/// forms |λ|², which is 0 or ∞ for |λ| outside 2^±537: λ = 1e200 gave 0 for every
/// off-diagonal entry.)
pub(crate) fn optimal_row(t: &Toeplitz, lambda: C) -> Result<Vec<C>> {
    check_lambda(lambda)?;
    let n = t.n();
    let (col, row, s) = scaled_entries(t)?;
    let k = exponent(max_part(lambda)).unwrap_or(0);
    let nu = scalbn_c(lambda, -k);
    let nc = nu.conj();
    let l2 = nu.norm_sqr();
    let mut m = try_with_capacity("the preconditioner's first row", "", n)?;
    m.extend((0..n).map(|d| {
        if d == 0 {
            return row[0];
        }
        let (a, b) = ((n - d) as f64, d as f64);
        let (num, den) = if k >= 0 {
            (
                scalbn_c(row[d] * a, -2 * k) + scalbn_c(nc * col[n - d] * b, -k),
                scalbn(a, -2 * k) + b * l2,
            )
        } else {
            (
                row[d] * a + scalbn_c(nc * col[n - d] * b, k),
                a + scalbn(b * l2, 2 * k),
            )
        };
        num / den
    }));
    unscaled(m, s, lambda)
}

/// The λ-grid θ_l = (2πl − arg λ)/N of the module docs, each in [−π, π); [`Error::TooLarge`]
/// when its N values cannot be allocated (checked before any is written).
pub fn lambda_grid(n: usize, lambda: C) -> Result<Vec<f64>> {
    let pi = std::f64::consts::PI;
    let arg = lambda.arg();
    let mut v = try_with_capacity("the symbol's grid", "", n)?;
    v.extend((0..n).map(|l| {
        let th = (2.0 * pi * l as f64 - arg) / n as f64;
        if th >= pi {
            th - 2.0 * pi
        } else {
            th
        }
    }));
    Ok(v)
}

/// The λ-circulant (|λ| = 1) whose eigenvalues are μ_l = f(θ_l) on the λ-grid (module docs);
/// f is called once on [`lambda_grid`]`(n, λ)` and returns one value per point.
///
/// Errors: [`Error::InvalidArgument`] for n = 0, |λ| ≠ 1 (to 1e-12), or a wrong number of
/// values; [`Error::NonFinite`] for non-finite values; [`Error::Singular`] when some f(θ_l)
/// is (relatively) zero — for a symbol vanishing at 0 take λ = −1.
pub fn from_symbol<F>(f: F, n: usize, lambda: C) -> Result<LambdaCirculant>
where
    F: FnOnce(&[f64]) -> Result<Vec<C>>,
{
    check_lambda(lambda)?;
    if n == 0 {
        return Err(Error::InvalidArgument("from_symbol needs n ≥ 1".into()));
    }
    if (lambda.norm() - 1.0).abs() > 1e-12 {
        return Err(Error::InvalidArgument(format!(
            "from_symbol needs |lambda| = 1 (the eigenvalues are the symbol on the unit circle), \
             got |lambda| = {}",
            lambda.norm()
        )));
    }
    let grid = lambda_grid(n, lambda)?;
    let mu = f(&grid)?;
    if mu.len() != n {
        return Err(Error::InvalidArgument(format!(
            "the symbol returned {} values for a grid of {n} points",
            mu.len()
        )));
    }
    crate::error::check_finite("the symbol's values", &mu)?;
    nonsingular(from_eigenvalues(mu, lambda)?)
}

/// The λ-circulant (|λ| = 1) with eigenvalues `mu` in the crate's order: μ_l = Σ_d m_d γ^d
/// z_l^d = DFT(m ⊙ γ^d)_l, so m_d = γ^{−d}·IDFT(μ)_d/N (two O(N log N) passes; the unitary
/// scalings amplify nothing).
pub(crate) fn from_eigenvalues(mu: Vec<C>, lambda: C) -> Result<LambdaCirculant> {
    LambdaCirculant::new(row_from_eigenvalues(mu, lambda), lambda)
}

/// The first row m of [`from_eigenvalues`] (|λ| = 1), before the operator is built.
pub(crate) fn row_from_eigenvalues(mu: Vec<C>, lambda: C) -> Vec<C> {
    let n = mu.len();
    let mut m = mu;
    crate::fft::plan(n, FftDirection::Inverse).process(&mut m);
    let arg = lambda.arg();
    let inv = 1.0 / n as f64;
    for (d, z) in m.iter_mut().enumerate() {
        *z *= C::from_polar(inv, -arg * d as f64 / n as f64);
    }
    m
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A random complex T (entries in [−1/2, 1/2)² from the seed).
    pub(crate) fn toeplitz(n: usize, seed: u64) -> Toeplitz {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let c: Vec<C> = (0..n).map(|_| C::new(next(), next())).collect();
        let r: Vec<C> = (0..n).map(|_| C::new(next(), next())).collect();
        Toeplitz::new(c, r).unwrap()
    }

    fn frob(a: &nalgebra::DMatrix<C>) -> f64 {
        a.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
    }

    /// optimal is the minimiser: ‖Φ − T‖_F grows under random perturbations of its row;
    /// strang copies the central diagonals.
    #[test]
    fn optimal_minimises_and_strang_copies() {
        for n in [5usize, 8, 13] {
            let t = toeplitz(n, n as u64);
            let td = t.to_dense().unwrap();
            for lam in [
                C::new(1.0, 0.0),
                C::new(-1.0, 0.0),
                C::from_polar(1.0, 0.7),
                C::new(2.0, 1.0),
            ] {
                let p = optimal(&t, lam).unwrap();
                let base = frob(&(p.to_dense() - &td));
                for k in 0..10 {
                    let mut row = p.first_row().to_vec();
                    row[k % n] += C::from_polar(1e-6, k as f64);
                    let q = LambdaCirculant::new(row, lam).unwrap();
                    assert!(frob(&(q.to_dense() - &td)) > base);
                }
                let s = strang(&t, lam).unwrap().to_dense();
                for j in 0..n {
                    for k in 0..n {
                        if 2 * j.abs_diff(k) < n {
                            assert!((s[(j, k)] - td[(j, k)]).norm() < 1e-15);
                        }
                    }
                }
            }
        }
    }

    /// from_symbol's eigenvalues are f on the λ-grid; for a trigonometric polynomial of
    /// degree < N/2 that is exactly the Strang λ-circulant of T_N(f).
    #[test]
    fn symbol_grid_matches_strang() {
        let n = 32;
        // f = 2 + cos θ + sin 2θ/2: t_0 = 2, t_{±1} = 1/2, t_{±2} = ∓i/4.
        let f = |th: &[f64]| -> Result<Vec<C>> {
            Ok(th
                .iter()
                .map(|x| C::new(2.0 + x.cos() + 0.5 * (2.0 * x).sin(), 0.0))
                .collect())
        };
        let mut c = vec![C::new(0.0, 0.0); n];
        let mut r = c.clone();
        c[0] = C::new(2.0, 0.0);
        c[1] = C::new(0.5, 0.0);
        r[1] = C::new(0.5, 0.0);
        c[2] = C::new(0.0, -0.25);
        r[2] = C::new(0.0, 0.25);
        let t = Toeplitz::new(c, r).unwrap();
        for lam in [C::new(1.0, 0.0), C::new(-1.0, 0.0), C::from_polar(1.0, 2.0)] {
            let a = from_symbol(f, n, lam).unwrap();
            let b = strang(&t, lam).unwrap();
            let e = a
                .first_row()
                .iter()
                .zip(b.first_row())
                .map(|(x, y)| (x - y).norm())
                .fold(0.0, f64::max);
            assert!(e < 1e-14, "lam={lam} err={e:e}");
        }
    }

    /// check_nonsingular decides at |μ_l| = N·ε·max|μ| on both of its paths: the squares (max|μ|
    /// near 1) and the moduli (max|μ| = 2^±600, whose squares over- or underflow); a spectrum
    /// of zeros is singular at mode 0.
    #[test]
    fn nonsingular_threshold_on_both_paths() {
        let n = 64;
        let tol = n as f64 * f64::EPSILON;
        for scale in [1.0, 2f64.powi(600), 2f64.powi(-600)] {
            let mut mu: Vec<C> = (0..n)
                .map(|l| C::from_polar(scale * (1.0 + l as f64 / n as f64), l as f64))
                .collect();
            let big = scale * (2.0 - 1.0 / n as f64);
            assert!(check_nonsingular(&mu).is_ok());
            mu[9] = C::new(0.0, 1.01 * tol * big);
            assert!(check_nonsingular(&mu).is_ok(), "scale={scale:e}");
            mu[9] = C::new(0.99 * tol * big, 0.0);
            assert!(
                matches!(check_nonsingular(&mu), Err(Error::Singular { mode: 9, .. })),
                "scale={scale:e}"
            );
        }
        assert!(matches!(
            check_nonsingular(&[C::new(0.0, 0.0); 3]),
            Err(Error::Singular { mode: 0, .. })
        ));
    }

    #[test]
    fn singular_and_invalid() {
        // θ² vanishes at θ_0 = 0 of the λ = 1 grid; λ = −1 avoids it.
        let f =
            |th: &[f64]| -> Result<Vec<C>> { Ok(th.iter().map(|x| C::new(x * x, 0.0)).collect()) };
        assert!(matches!(
            from_symbol(f, 16, C::new(1.0, 0.0)),
            Err(Error::Singular { mode: 0, .. })
        ));
        assert!(from_symbol(f, 16, C::new(-1.0, 0.0)).is_ok());
        assert!(matches!(
            from_symbol(f, 16, C::new(2.0, 0.0)),
            Err(Error::InvalidArgument(_))
        ));
        let t = Toeplitz::new(vec![C::new(0.0, 0.0); 4], vec![C::new(0.0, 0.0); 4]).unwrap();
        assert!(matches!(
            strang(&t, C::new(1.0, 0.0)),
            Err(Error::Singular { .. })
        ));
        assert!(matches!(
            strang(&t, C::new(0.0, 0.0)),
            Err(Error::InvalidArgument(_))
        ));
    }
}
