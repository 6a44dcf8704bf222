//! T_n(f) from a symbol: the Fourier coefficients t_k = (1/2π)∫_{−π}^{π} f(θ)e^{−ikθ} dθ.
//!
//! # The rule and its error
//! The trapezoid rule on M equispaced points of the period, θ_j = 2πj/M (taken in [−π, π)),
//! is t_k ≈ R_M(k) = (1/M)·Σ_j f(θ_j)e^{−ikθ_j}: one length-M FFT gives every k. At θ = ±π
//! the sample is (f(−π) + f(π))/2, so f need not be periodic. For f smooth on [−π, 0] and
//! [0, π] (one-sided derivatives at 0 and ±π: the kinks of |θ|, θ⁴ + 1, 1 − cos θ, … are
//! allowed) and continuous at 0, the breakpoints 0 and ±π are grid points, so the
//! Euler–Maclaurin formula on each half gives R_M(k) − t_k = Σ_{j≥1} c_j(k)·M^{−2j}, with
//! c_j(k) = O(k^{2j−1}) times the jumps of f's odd derivatives. Romberg extrapolation over
//! M_0, 2M_0, …, 16M_0 (M_0 the power of two ≥ max(4n, 1024); 2n for n > 2^16) removes the
//! terms j = 1…4: the remaining error is O((k/M_0)^{10}·max|f|/k), at most ~1e-15·max|f| for
//! the symbols above at every k < n.
//!
//! # Adaptive refinement
//! The levels come one at a time: level 0 is f on the M_0 + 1 points of the coarsest grid,
//! level l ≥ 1 adds only the M_0·2^{l−1} new (odd) points of the grid of M_0·2^l, whose
//! trapezoid sum is the previous one plus theirs (no sample is taken twice). After each
//! level the Romberg table gains a row T_{l,0…l}; refinement stops at the first l ≥ 1 whose
//! difference max_k |T_{l,l} − T_{l,l−1}| (the new row's two best entries) is at most
//! 1e-15·max|t_k|, else after level 4, and T_{l,l} is returned — unless, at level 1, the
//! endpoint-corrected rule below is accepted. The error estimate is that difference, but
//! never less than the FFT sums' own rounding, ε·log₂(M_l)·max|t_k|
//! (M_l = 2^l·M_0): the difference alone fell below the true error where both are at the
//! rounding level (θ⁴ + 1 at n = 64: error 3.6e-15, difference 2.8e-17), never where the
//! truncation dominates. A symbol analytic and periodic (2 + cos θ) stops at level 1 by
//! Romberg: f on 2M_0 + 1 points, FFTs of 2M_0 points in all (two blocks of M_0, or of 2^20
//! each when M_0 is larger: at n = 2^20 four FFTs of length n).
//!
//! # Kinks at 0 and ±π: the endpoint-corrected rule
//! At a kink the Euler–Maclaurin terms c_j(k)M^{−2j} grow like (k/M)^{2j}, so for k near n
//! Romberg needs levels 3–4 (16 blocks of 2^20 points at n = 2^20). Instead, when Romberg
//! has not converged at level 1, the samples of levels 0 and 1 (no new calls of f) give
//! the integral of the piecewise cubic interpolant I of f on [−π, 0] and on [0, π]
//! (cubic through the four nearest nodes, one-sided in each piece's end intervals; the
//! Filon-type DFT integral, as Numerical Recipes §13.9's `dftint`, derived here afresh):
//! with h = 2π/M and θ = kh,
//!
//! ```text
//! t_k ≈ W(θ)·R_M(k) + (1/M)·Σ_{j=0}^{3} [β_j(−θ)f(jh) + β_j(θ)f(−jh)
//!                          + (−1)^k(β_j(−θ)f(−π + jh) + β_j(θ)f(π − jh))],
//! ```
//!
//! W(θ) = ∫ψ(s)e^{iθs} ds = (1 + θ²/6)·(sin(θ/2)/(θ/2))⁴ for the interpolation kernel ψ,
//! β_j(θ) the weight of the sample j steps inside a piece beyond W times the trapezoid's
//! (θ⁴β_j = Σ_m e^{imθ}p_{jm}(θ), p_{jm} of degree ≤ 3: `endpoint::P`; β_j(−θ) =
//! conj β_j(θ); at θ = 0 the cubic end corrections −1/6, 7/24, −1/6, 1/24). The 1/θ⁴ cancels
//! catastrophically near 0 (at θ = 1e-6 the closed forms lose everything), so β_j comes from
//! its Taylor series of degree 31 for |θ| < 1.5 (truncation < 1e-17 at 1.5), the closed
//! forms above (rounding ~ε·10/θ⁴ ≤ 2e-16 there); W, written with sin(θ/2), has no
//! cancellation. W and β_j match mpmath's quadrature of the cubic pieces to 1e-15 for |θ| ≤ π (test
//! `end_weights_match_high_precision`). The rule is exact for f cubic on each piece, and
//! its error is O(h⁴·max|f⁗|) uniformly in k (the interpolant's), k ≤ n − 1 giving θ < π
//! on the level-0 grid (M_0 ≥ 2n). Both grids' estimates are formed; level 1's is accepted
//! when they agree to 1e-15·max|t_k|, and that difference (at least the rounding floor) is
//! the error estimate, the error of the finer being ~1/16 of it once h⁴ dominates. At
//! n = 2^20, θ⁴ + 1, |θ|³ + 0.01, 2 + cos θ + |θ| and θ² are accepted at level 1 (four
//! FFTs of 2^20, f on 4.2e6 points; errors against the closed forms ≤ 1.3e-16·max|t_k|, at
//! k = n − 1 too), and from n = 4096 up (tested); at n = 64 (h = 2π/1024) the h⁴ term of
//! θ⁴ + 1 is above the target and Romberg continues. Symbols that are not smooth on the two pieces
//! (a kink or a jump elsewhere, a jump at 0) make the two estimates disagree and continue
//! with Romberg's levels 2–4 exactly as before.
//!
//! The estimate exceeds the true error in all tested cases (θ⁴ + 1, θ², |θ|,
//! |θ|³ + 0.01, 2 + cos θ + |θ|, 1 − cos θ, 2 + cos θ against their closed forms, n from 1 to
//! 2^20, every level). A jump (at 0, or anywhere off ±π) converges like O(M^{−1}), which the
//! estimate shows: above 1e-10·max|t| after level 4 it is an error. A kink at a grid point
//! away from 0 and ±π (|θ − π/2|) converges by Romberg as those at 0; a kink between grid
//! points converges like O(M^{−2}) and is **not** reliably detected: such symbols get
//! coefficients with that error (give it as a breakpoint: `piecewise`).
//!
//! # Blocks: bounded memory
//! The finest grid's M = 16M_0 points (periodic index i, θ = 2πi/M) are P blocks of
//! L = min(M_0, max(2^20, n)) points, block p holding i = qP + p, q = 0…L−1. The sum over
//! block p is e^{−2πipk/M}·Y_p(k), Y_p the length-L FFT of its samples, so each block is
//! evaluated (one call of f per block, or per level while a level has at most 2^20 points),
//! transformed, added to the running sums and dropped. Level 0 is the blocks p ≡ 0 mod 16,
//! level l the odd multiples of 2^{4−l}. The phases e^{−2πim/M} come from two tables of √M
//! entries (one product, a few ε). Memory: the Romberg row and the running sums, at most
//! 6·n complex values for real samples (12·n for complex ones), plus one call's points
//! (index, θ, value: 32 bytes each, at most max(2^20, n) + 1 of them) and the FFT buffers
//! of length L, plus the callable's own arrays in Python.
//!
//! # Real and even symbols: real coefficients by construction
//! The grid is symmetric bit for bit: θ_j = (2π·(j − M/2))/M, j = 0…M (M a power of two, so
//! the division is exact and θ_{M−j} = −θ_j, θ_{M/2} = 0, θ_0 = −π, θ_M = π exactly). Which
//! transform runs depends only on the samples:
//! * **Real samples** (every imaginary part ±0): the periodic samples g_j are real, and the
//!   sums are real FFTs (realfft); only t_k, k ≥ 0, is computed and t_{−k} = conj(t_k), t_0
//!   real, are set exactly, so T_n(f) is exactly Hermitian ([`Toeplitz::is_hermitian`]).
//! * **Real and even samples** (in addition f(θ_j) == f(−θ_j) for every j, compared as
//!   numbers, so the periodic samples satisfy g_j = g_{M−j}): the sine sum Σ_j g_j·sin(2πjk/M)
//!   cancels pair by pair, and t_k = t_{−k} is the cosine sum (1/M)·Σ_j g_j·cos(2πjk/M), the
//!   real part of the same sums. The coefficients are real, imaginary parts exactly 0, so
//!   T_n(f) is real and symmetric ([`Toeplitz::is_real`]: its products with real data take
//!   the real-FFT path). Checked in numpy against the complex FFT: the cosine sums agree with
//!   the real parts of the complex computation to ≤ 6e-15 for θ⁴ + 1, |θ|³ + 0.01,
//!   2 + cos θ + |θ|, θ², 1 − cos θ (n ≤ 4096), within the error stated above.
//! * **Complex samples**: one complex FFT per level (t_k and t_{−k} independent).
//!
//! Nothing is rounded away: a symbol that is even in exact arithmetic but whose computed
//! values are not bit-symmetric (a sum of terms whose odd parts cancel only in exact
//! arithmetic, say) gets the Hermitian rule and rounding-sized imaginary parts; evaluating it
//! as f(|θ|) makes it even bit for bit, since |θ_j| = |θ_{M−j}| on this grid. The Romberg
//! extrapolation and the error estimate (on t_0…t_{n−1}, which determine the rest) are the
//! same in all three cases.
//!
//! The samples arrive block by block, and so does the detection, exactly: θ → −θ maps each
//! level's new points onto themselves (block p onto block P − p, processed next to each
//! other; blocks 0 and P/2 onto themselves), so "every sample so far real and even" is
//! decided pair by pair, each level on its own points. Real blocks take real FFTs; the
//! first complex block switches the running sums to both signs of k (for the real blocks
//! before it, S(−k) = conj(S(k)) exactly). The rule applied at the end is the one every
//! sample taken allows (the levels not reached are never computed).

use super::Toeplitz;
use crate::alloc::try_with_capacity;
use crate::error::{Error, Result};
use crate::pow2::{max_exponent, scalbn, scalbn_c, scale_pow2};
use num_complex::Complex64;
use rustfft::FftDirection;

mod blocks;
mod endpoint;
mod quadrature;

use quadrature::quadrature;
pub(crate) use quadrature::romberg;

type C = Complex64;

/// Romberg levels above the coarsest grid.
const LEVELS: usize = 4;

/// A coefficient set whose estimated error exceeds this times max|t_k| is an error.
const REL_TOL: f64 = 1e-10;

/// Refinement stops at the first level whose Romberg difference is at most this times
/// max|t_k|.
const TARGET: f64 = 1e-15;

/// Most grid points transformed as one block (and evaluated in one call of f), unless n is
/// larger: bounds the memory of the finest grids.
const BLOCK: usize = 1 << 20;

/// The symbol's Fourier coefficients and the error estimate of their quadrature.
#[derive(Debug, Clone)]
pub struct SymbolCoefficients {
    /// t_0, t_1, …, t_{n−1} (the first column of T_n(f)).
    pub column: Vec<C>,
    /// t_0, t_{−1}, …, t_{−(n−1)} (the first row of T_n(f)).
    pub row: Vec<C>,
    /// The estimated absolute error max_k |Δt_k| (see the module docs).
    pub error_estimate: f64,
    /// Romberg levels used above the coarsest grid (0 when the rule has none).
    pub levels: usize,
    /// Whether the coefficients are the endpoint-corrected rule's (level 1's grid, kinks at
    /// 0 and ±π) rather than Romberg's.
    pub endpoint_corrected: bool,
    /// FFTs computed, each of length [`SymbolCoefficients::transform_len`] (0 for rules
    /// without FFTs).
    pub transforms: usize,
    /// The length of each FFT.
    pub transform_len: usize,
}

/// The grid θ_j = 2π(j − M/2)/M, j = 0…M (from −π to π, both ends included; symmetric bit
/// for bit, θ_{M−j} = −θ_j), of the finest level for size n.
/// Errors: [`Error::TooLarge`] when n > 2^30 or the grid cannot be allocated.
pub fn symbol_grid(n: usize) -> Result<Vec<f64>> {
    check_size(n)?;
    periodic_grid(finest(n))
}

fn check_size(n: usize) -> Result<()> {
    if n > 1 << 30 {
        return Err(Error::TooLarge {
            what: "the symbol's quadrature grid",
            bytes: (n as u128) * 32 * 16 * 8,
            hint: "",
        });
    }
    Ok(())
}

/// θ_j = 2π(j − M/2)/M, j = 0…M, for a power of two M: the grid of [`symbol_grid`] with M
/// intervals (also each level's grid of the multilevel rule).
pub(crate) fn periodic_grid(m: usize) -> Result<Vec<f64>> {
    let mut v = try_with_capacity("the symbol's quadrature grid", "", m + 1)?;
    v.extend((0..=m).map(|j| grid_point(j, m)));
    Ok(v)
}

/// θ_j = 2π(j − M/2)/M.
fn grid_point(j: usize, m: usize) -> f64 {
    // (2π·i)/M with i = j − M/2: the product rounds symmetrically in i and the division by
    // the power of two M is exact, so the grid is symmetric bit for bit (module docs).
    2.0 * std::f64::consts::PI * (j as f64 - (m / 2) as f64) / m as f64
}

fn coarsest(n: usize) -> usize {
    let factor = if n > 1 << 16 { 2 } else { 4 };
    n.saturating_mul(factor).max(1024).next_power_of_two()
}

fn finest(n: usize) -> usize {
    coarsest(n) << LEVELS
}

/// The Fourier coefficients t_{−(n−1)}, …, t_{n−1} of a symbol from its samples `values` on
/// [`symbol_grid`]`(n)` (see the module docs for the rule and its error; only the samples
/// of the levels the adaptive rule reaches are read).
///
/// Errors: [`Error::InvalidArgument`] for n = 0, a wrong number of samples, or a quadrature
/// that did not converge (estimate above 1e-10·max|t_k|); [`Error::NonFinite`] for NaN/∞
/// samples; [`Error::TooLarge`] when the grids cannot be allocated.
pub fn symbol_coefficients(values: &[C], n: usize) -> Result<SymbolCoefficients> {
    check_n(n)?;
    let ml = finest(n);
    if values.len() != ml + 1 {
        return Err(Error::InvalidArgument(format!(
            "the symbol returned {} values for a grid of {} points",
            values.len(),
            ml + 1
        )));
    }
    crate::error::check_finite("the symbol's values", values)?;
    quadrature(n, |idx| {
        let mut v = try_with_capacity("the symbol's samples", "", idx.len())?;
        v.extend(idx.iter().map(|&j| values[j]));
        Ok(v)
    })
}

/// The Fourier coefficients of the symbol f (see the module docs), f called on slices of
/// the points of [`symbol_grid`]`(n)` that the adaptive rule reaches, level by level (a
/// few calls of at most max(2^20, n) + 1 points each), returning one value per point.
///
/// Errors: those of [`symbol_coefficients`], a wrong number of values from f, and f's own.
pub fn symbol_coefficients_of<F>(mut f: F, n: usize) -> Result<SymbolCoefficients>
where
    F: FnMut(&[f64]) -> Result<Vec<C>>,
{
    check_n(n)?;
    let ml = finest(n);
    quadrature(n, |idx| {
        let mut theta = try_with_capacity("the symbol's quadrature grid", "", idx.len())?;
        theta.extend(idx.iter().map(|&j| grid_point(j, ml)));
        let v = f(&theta)?;
        if v.len() != idx.len() {
            return Err(Error::InvalidArgument(format!(
                "the symbol returned {} values for a grid of {} points",
                v.len(),
                idx.len()
            )));
        }
        crate::error::check_finite("the symbol's values", &v)?;
        Ok(v)
    })
}

fn check_n(n: usize) -> Result<()> {
    if n == 0 {
        return Err(Error::InvalidArgument("from_symbol needs n ≥ 1".into()));
    }
    check_size(n)
}

impl Toeplitz {
    /// T_n(f): T\[j,k\] = t_{j−k}, t_k = (1/2π)∫_{−π}^{π} f(θ)e^{−ikθ} dθ, with f called on
    /// slices of the points of [`symbol_grid`]`(n)` (returning one value per point), a few
    /// times, level by level ([`symbol_coefficients_of`]). See the module docs of `symbol`
    /// for the quadrature (adaptive Romberg on FFT trapezoid sums) and its error.
    ///
    /// ```
    /// use lambdacirc::Complex64;
    /// use lambdacirc::toeplitz::Toeplitz;
    /// // f = θ², t_0 = π²/3, t_k = 2(−1)^k/k².
    /// let t = Toeplitz::from_symbol(|th: &[f64]| Ok(th.iter().map(|x| Complex64::new(x * x, 0.0)).collect()), 8)?;
    /// assert!((t.first_column()[3].re + 2.0 / 9.0).abs() < 1e-13);
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn from_symbol<F>(f: F, n: usize) -> Result<Self>
    where
        F: FnMut(&[f64]) -> Result<Vec<C>>,
    {
        let s = symbol_coefficients_of(f, n)?;
        Toeplitz::new(s.column, s.row)
    }
}

#[cfg(test)]
mod endpoint_tests;
#[cfg(test)]
mod tests;
