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
//! M_0, 2M_0, …, 16M_0 (M_0 the power of two ≥ max(4n, 1024); 2n for n > 2^16, to bound
//! the memory) removes the terms j = 1…4: the remaining error is
//! O((k/M_0)^{10}·max|f|/k), at most ~1e-15·max|f| for the symbols above at every k < n.
//! The estimate returned is max_k |R^{(4)} − R^{(3)}| (the last two diagonal entries of the
//! Romberg table); it exceeds the true error in all tested cases (θ⁴ + 1, θ², |θ| against
//! their closed forms). A jump (at 0, or anywhere off ±π) converges like O(M^{−1}), which
//! the estimate shows: above 1e-10·max|t| it is an error. A kink away from 0 and ±π
//! converges like O(M^{−2}) (M = 16·M_0 the finest grid) and is **not** reliably detected:
//! such symbols get coefficients with that error.
//!
//! # Real and even symbols: real coefficients by construction
//! The grid is symmetric bit for bit: θ_j = (2π·(j − M/2))/M, j = 0…M (M a power of two, so
//! the division is exact and θ_{M−j} = −θ_j, θ_{M/2} = 0, θ_0 = −π, θ_M = π exactly). Which
//! transform runs depends only on the samples:
//! * **Real samples** (every imaginary part ±0): the periodic samples g_j are real, and the
//!   sums are one real FFT (realfft) per level, whose outputs X_{M−k} = conj(X_k) are one
//!   value: t_{−k} = conj(t_k) and t_0 real hold exactly, so T_n(f) is exactly Hermitian
//!   ([`Toeplitz::is_hermitian`]).
//! * **Real and even samples** (in addition f(θ_j) == f(−θ_j) for every j, compared as
//!   numbers, so the periodic samples satisfy g_j = g_{M−j}): the sine sum Σ_j g_j·sin(2πjk/M)
//!   cancels pair by pair, and t_k = t_{−k} is the cosine sum (1/M)·Σ_j g_j·cos(2πjk/M), the
//!   real part of the same real FFT. The coefficients are real, imaginary parts exactly 0, so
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
//! f is evaluated once, on the finest grid (16·M_0 + 1 points, −π and π both included).
//! Memory: the grid, the samples and the FFT buffers, 40 bytes per point of the finest grid
//! (64n points for n ≤ 2^16: 2.5 KiB·n; 32n points beyond: 1.25 KiB·n, so 1.25 GiB at
//! n = 2^20), plus the callable's own arrays in Python.

use super::Toeplitz;
use crate::alloc::try_with_capacity;
use crate::error::{Error, Result};
use crate::pow2::{max_exponent, scalbn, scalbn_c, scale_pow2};
use num_complex::Complex64;
use rustfft::FftDirection;

type C = Complex64;

/// Romberg levels above the coarsest grid.
const LEVELS: usize = 4;

/// A coefficient set whose estimated error exceeds this times max|t_k| is an error.
const REL_TOL: f64 = 1e-10;

/// The symbol's Fourier coefficients and the error estimate of their quadrature.
#[derive(Debug, Clone)]
pub struct SymbolCoefficients {
    /// t_0, t_1, …, t_{n−1} (the first column of T_n(f)).
    pub column: Vec<C>,
    /// t_0, t_{−1}, …, t_{−(n−1)} (the first row of T_n(f)).
    pub row: Vec<C>,
    /// The estimated absolute error max_k |Δt_k| (see the module docs).
    pub error_estimate: f64,
}

/// The grid θ_j = 2π(j − M/2)/M, j = 0…M (from −π to π, both ends included; symmetric bit
/// for bit, θ_{M−j} = −θ_j), of the finest level for size n.
/// Errors: [`Error::TooLarge`] when n > 2^30 or the grid cannot be allocated.
pub fn symbol_grid(n: usize) -> Result<Vec<f64>> {
    if n > 1 << 30 {
        return Err(Error::TooLarge {
            what: "the symbol's quadrature grid",
            bytes: (n as u128) * 32 * 16 * 8,
            hint: "",
        });
    }
    periodic_grid(finest(n))
}

/// θ_j = 2π(j − M/2)/M, j = 0…M, for a power of two M: the grid of [`symbol_grid`] with M
/// intervals (also each level's grid of the multilevel rule).
pub(crate) fn periodic_grid(m: usize) -> Result<Vec<f64>> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let half = (m / 2) as f64;
    let mut v = try_with_capacity("the symbol's quadrature grid", "", m + 1)?;
    // (2π·i)/M with i = j − M/2: the product rounds symmetrically in i and the division by
    // the power of two M is exact, so the grid is symmetric bit for bit (module docs).
    v.extend((0..=m).map(|j| two_pi * (j as f64 - half) / m as f64));
    Ok(v)
}

fn coarsest(n: usize) -> usize {
    let factor = if n > 1 << 16 { 2 } else { 4 };
    n.saturating_mul(factor).max(1024).next_power_of_two()
}

fn finest(n: usize) -> usize {
    coarsest(n) << LEVELS
}

/// The Fourier coefficients t_{−(n−1)}, …, t_{n−1} of a symbol from its samples `values` on
/// [`symbol_grid`]`(n)` (see the module docs for the rule and its error).
///
/// Errors: [`Error::InvalidArgument`] for n = 0, a wrong number of samples, or a quadrature
/// that did not converge (estimate above 1e-10·max|t_k|); [`Error::NonFinite`] for NaN/∞
/// samples; [`Error::TooLarge`] when the grids cannot be allocated.
pub fn symbol_coefficients(values: &[C], n: usize) -> Result<SymbolCoefficients> {
    if n == 0 {
        return Err(Error::InvalidArgument("from_symbol needs n ≥ 1".into()));
    }
    if n > 1 << 30 {
        return Err(Error::InvalidArgument(format!(
            "from_symbol: n = {n} > 2^30"
        )));
    }
    let ml = finest(n);
    if values.len() != ml + 1 {
        return Err(Error::InvalidArgument(format!(
            "the symbol returned {} values for a grid of {} points",
            values.len(),
            ml + 1
        )));
    }
    crate::error::check_finite("the symbol's values", values)?;
    // Everything below at once, checked before anything is filled (a MemoryError naming the
    // bytes rather than an abort inside a later allocation or the FFT's plan): 3·(LEVELS + 1)
    // coefficient sets of 2n − 1 values (the levels, the Romberg columns, the result) and two
    // values per point of the finest grid (the FFT buffer, the plan's twiddles and scratch).
    let coeffs =
        crate::alloc::checked_len::<C>("the symbol's quadrature", "", 3 * (LEVELS + 1), 2 * n - 1)?;
    let total = crate::alloc::checked_len::<C>("the symbol's quadrature", "", 2, ml)?
        .checked_add(coeffs)
        .ok_or(Error::TooLarge {
            what: "the symbol's quadrature",
            bytes: u128::MAX,
            hint: "",
        })?;
    drop(try_with_capacity::<C>(
        "the symbol's quadrature",
        "",
        total,
    )?);
    // Periodic samples g_j = f(2πj/M), j = 0…M−1: θ = 2πj/M − 2π for j > M/2; θ = ±π averaged.
    let half = ml / 2;
    // g_i = values[(i + M/2) mod M], read in place (no copy of the finest grid).
    // Samples whose largest part lies outside 2^±256 are scaled by 2^−shift (exact; a sample
    // that underflows is below ε of the largest) and the coefficients scaled back: the sums
    // of M samples of size ~1e305 would overflow though the coefficients fit.
    let shift = match max_exponent(values) {
        Some(e) if !(-256..=256).contains(&e) => e,
        _ => 0,
    };
    let sample = |i: usize| {
        let v = if i == half {
            // Halves first: (f(−π) + f(π))/2 even where the sum overflows.
            values[0] * 0.5 + values[ml] * 0.5
        } else {
            values[(i + half) % ml]
        };
        if shift == 0 {
            v
        } else {
            scalbn_c(v, -shift)
        }
    };
    // Real samples: real FFTs (exactly Hermitian output); even ones: their real parts, the
    // cosine sums (module docs). f(−π) and f(π) are values[0] and values[ml].
    let real = values.iter().all(|z| z.im == 0.0);
    let even = real && (0..=half).all(|j| values[j].re == values[ml - j].re);
    // R[l] = the trapezoid coefficients on the grid of level l (M_0·2^l points): for complex
    // samples 2n−1 each, stored as t_0…t_{n−1}, t_{−1}…t_{−(n−1)}; for real ones t_0…t_{n−1}
    // (t_{−k} = conj(t_k)).
    let mut levels: Vec<Vec<C>> = Vec::with_capacity(LEVELS + 1);
    if real {
        let mut input: Vec<f64> = try_with_capacity("the quadrature's FFT buffer", "", ml)?;
        let mut out: Vec<C> = try_with_capacity("the quadrature's FFT buffer", "", ml / 2 + 1)?;
        for l in 0..=LEVELS {
            let step = 1 << (LEVELS - l);
            let m = ml / step;
            input.clear();
            input.extend((0..m).map(|j| sample(j * step).re));
            out.clear();
            out.resize(m / 2 + 1, C::new(0.0, 0.0));
            // The buffers have the plan's lengths, realfft's only error.
            let status = crate::fft::real_plans(m).fwd.process(&mut input, &mut out);
            debug_assert!(status.is_ok(), "{status:?}");
            let inv = 1.0 / m as f64;
            // n − 1 < M_0/2 ≤ m/2: every t_k is one output of the real FFT.
            let r: Vec<C> = out[..n]
                .iter()
                .enumerate()
                .map(|(k, z)| {
                    if even || k == 0 {
                        C::new(z.re * inv, 0.0)
                    } else {
                        z * inv
                    }
                })
                .collect();
            levels.push(r);
        }
    } else {
        let mut buf = try_with_capacity("the quadrature's FFT buffer", "", ml)?;
        for l in 0..=LEVELS {
            let step = 1 << (LEVELS - l);
            let m = ml / step;
            buf.clear();
            buf.extend((0..m).map(|j| sample(j * step)));
            crate::fft::plan(m, FftDirection::Forward).process(&mut buf);
            let inv = 1.0 / m as f64;
            let mut r = Vec::with_capacity(2 * n - 1);
            r.extend(buf[..n].iter().map(|z| z * inv));
            r.extend((1..n).map(|k| buf[m - k] * inv));
            levels.push(r);
        }
    }
    let (best, est) = romberg(levels);
    let big = best.iter().map(|z| z.norm()).fold(0.0, f64::max);
    if est > REL_TOL * big {
        return Err(Error::InvalidArgument(format!(
            "from_symbol: the quadrature of the symbol's Fourier coefficients did not converge \
             (estimated error {est:e} against max|t_k| = {big:e}); the symbol must be smooth on \
             [-pi, 0] and [0, pi] and continuous at 0 (kinks at 0 and ±pi are fine)"
        )));
    }
    let mut best = best;
    scale_pow2(&mut best, shift);
    if !best.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        return Err(Error::Overflow {
            what: "the symbol's Fourier coefficients",
        });
    }
    let est = scalbn(est, shift);
    let column = best[..n].to_vec();
    let row = if even {
        // Real and symmetric (a copy: conj would write −0 imaginary parts).
        column.clone()
    } else if real {
        // Hermitian by construction.
        column.iter().map(|z| z.conj()).collect()
    } else {
        let mut row = Vec::with_capacity(n);
        row.push(best[0]);
        row.extend_from_slice(&best[n..]);
        row
    };
    Ok(SymbolCoefficients {
        column,
        row,
        error_estimate: est,
    })
}

/// Romberg extrapolation of trapezoid results on grids of M_0, 2M_0, …, 2^L·M_0 points
/// (`levels[l]` on 2^l·M_0, each a set of coefficients): column j eliminates the M^{−2j}
/// term. Returns the extrapolated set and the estimate max|R^{(L)} − R^{(L−1)}| (the last
/// two diagonal entries of the table); one level: no extrapolation, estimate 0.
pub(crate) fn romberg(levels: Vec<Vec<C>>) -> (Vec<C>, f64) {
    let depth = levels.len().saturating_sub(1);
    let mut prev = levels;
    let mut second = Vec::new();
    for j in 1..=depth {
        let w = 4f64.powi(j as i32);
        let cur: Vec<Vec<C>> = prev
            .windows(2)
            .map(|p| {
                p[1].iter()
                    .zip(&p[0])
                    .map(|(fine, coarse)| (fine * w - coarse) / (w - 1.0))
                    .collect()
            })
            .collect();
        if j == depth {
            // The previous column's finest entry R^{(L−1)}.
            second = prev.pop().unwrap_or_default();
        }
        prev = cur;
    }
    let best = prev.pop().unwrap_or_default();
    let est = best
        .iter()
        .zip(&second)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    (best, est)
}

impl Toeplitz {
    /// T_n(f): T\[j,k\] = t_{j−k}, t_k = (1/2π)∫_{−π}^{π} f(θ)e^{−ikθ} dθ, with f called once on
    /// the slice of [`symbol_grid`]`(n)` (returning one value per point). See the module docs
    /// of `symbol` for the quadrature (Romberg on FFT trapezoid sums) and its error.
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
        F: FnOnce(&[f64]) -> Result<Vec<C>>,
    {
        if n == 0 {
            return Err(Error::InvalidArgument("from_symbol needs n ≥ 1".into()));
        }
        let grid = symbol_grid(n)?;
        let values = f(&grid)?;
        let s = symbol_coefficients(&values, n)?;
        Toeplitz::new(s.column, s.row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn coeffs(f: impl Fn(f64) -> f64, n: usize) -> SymbolCoefficients {
        let g = symbol_grid(n).unwrap();
        let v: Vec<C> = g.iter().map(|&x| C::new(f(x), 0.0)).collect();
        symbol_coefficients(&v, n).unwrap()
    }

    /// The closed forms: θ⁴ + 1: t_0 = π⁴/5 + 1, t_k = (−1)^k(4π²/k² − 24/k⁴); θ²: π²/3,
    /// 2(−1)^k/k²; |θ|: π/2, ((−1)^k − 1)/(πk²). All even, so t_{−k} = t_k. Tolerance 1e-13
    /// absolute (max|t| ≤ 21: the FFT's own rounding is ~1e-15·max|f|·log M).
    #[test]
    fn closed_forms() {
        type F = fn(f64) -> f64;
        let cases: [(F, f64, F); 3] = [
            (
                |x| x.powi(4) + 1.0,
                PI.powi(4) / 5.0 + 1.0,
                |k| (-1f64).powi(k as i32) * (4.0 * PI * PI / (k * k) - 24.0 / k.powi(4)),
            ),
            (
                |x| x * x,
                PI * PI / 3.0,
                |k| 2.0 * (-1f64).powi(k as i32) / (k * k),
            ),
            (f64::abs, PI / 2.0, |k| {
                ((-1f64).powi(k as i32) - 1.0) / (PI * k * k)
            }),
        ];
        for n in [1usize, 2, 7, 64, 1000, 4096] {
            for (f, t0, tk) in cases {
                let s = coeffs(f, n);
                assert!((s.column[0].re - t0).abs() < 1e-13, "n={n}");
                for k in 1..n {
                    let want = tk(k as f64);
                    let e = (s.column[k] - want).norm().max((s.row[k] - want).norm());
                    assert!(e < 1e-13, "n={n} k={k} err={e:e}");
                }
                assert!(s.error_estimate < 1e-12);
            }
        }
    }

    /// The five symbols of the PCG table are even bit for bit on the grid, so T_n(f) is real
    /// (imaginary parts exactly 0, t_{−k} = t_k) and matches the closed forms (checked in numpy
    /// against scipy.integrate.quad first): |θ|³ + 0.01: t_0 = π³/4 + 0.01,
    /// t_k = (3π²(−1)^k/k² + 6(1 − (−1)^k)/k⁴)/π; 2 + cos θ + |θ|: t_0 = 2 + π/2,
    /// t_k = [k = 1]/2 + ((−1)^k − 1)/(πk²); 1 − cos θ: 1, −1/2 at k = 1, else 0; θ⁴ + 1 and θ²
    /// as in `closed_forms`. Tolerance 1e-13 absolute as there (max|t| ≤ 21).
    #[test]
    fn even_symbols_give_real_toeplitz() {
        type F = fn(f64) -> f64;
        let cases: [(F, F); 5] = [
            (
                |x| x.powi(4) + 1.0,
                |k| {
                    if k == 0.0 {
                        PI.powi(4) / 5.0 + 1.0
                    } else {
                        (-1f64).powi(k as i32) * (4.0 * PI * PI / (k * k) - 24.0 / k.powi(4))
                    }
                },
            ),
            (
                |x| x.abs().powi(3) + 0.01,
                |k| {
                    if k == 0.0 {
                        PI.powi(3) / 4.0 + 0.01
                    } else {
                        let s = (-1f64).powi(k as i32);
                        (3.0 * PI * PI * s / (k * k) + 6.0 * (1.0 - s) / k.powi(4)) / PI
                    }
                },
            ),
            (
                |x| 2.0 + x.cos() + x.abs(),
                |k| {
                    if k == 0.0 {
                        2.0 + PI / 2.0
                    } else {
                        let one = if k == 1.0 { 0.5 } else { 0.0 };
                        one + ((-1f64).powi(k as i32) - 1.0) / (PI * k * k)
                    }
                },
            ),
            (
                |x| x * x,
                |k| {
                    if k == 0.0 {
                        PI * PI / 3.0
                    } else {
                        2.0 * (-1f64).powi(k as i32) / (k * k)
                    }
                },
            ),
            (
                |x| 1.0 - x.cos(),
                |k| {
                    if k == 0.0 {
                        1.0
                    } else if k == 1.0 {
                        -0.5
                    } else {
                        0.0
                    }
                },
            ),
        ];
        for n in [1usize, 2, 7, 64, 1000] {
            for (i, (f, tk)) in cases.iter().enumerate() {
                let t = Toeplitz::from_symbol(
                    |th: &[f64]| Ok(th.iter().map(|&x| C::new(f(x), 0.0)).collect()),
                    n,
                )
                .unwrap();
                assert!(t.is_real(), "case {i} n={n}");
                assert!(t.is_hermitian(), "case {i} n={n}");
                for k in 0..n {
                    let (c, r) = (t.first_column()[k], t.first_row()[k]);
                    assert_eq!(c.im, 0.0, "case {i} n={n} k={k}");
                    assert_eq!(c, r, "case {i} n={n} k={k}");
                    let e = (c.re - tk(k as f64)).abs();
                    assert!(e < 1e-13, "case {i} n={n} k={k} err={e:e}");
                }
            }
        }
    }

    /// The grid is symmetric bit for bit, with −π, 0 and π exact.
    #[test]
    fn grid_is_symmetric() {
        for n in [1usize, 100, 5000] {
            let g = symbol_grid(n).unwrap();
            let m = g.len() - 1;
            assert_eq!((g[0], g[m / 2], g[m]), (-PI, 0.0, PI));
            assert!((0..=m).all(|j| g[m - j] == -g[j]), "n={n}");
        }
    }

    /// A real symbol that is not even gives an exactly Hermitian T that is not real: f = θ + θ²
    /// (t_k = i(−1)^k/k + 2(−1)^k/k², t_{−k} = conj(t_k)); and f(θ) = θ² + 1e-17·θ, whose odd
    /// part is at the rounding level of its coefficients, is Hermitian with (tiny) imaginary
    /// parts — nothing is rounded away.
    #[test]
    fn real_symbols_that_are_not_even_give_hermitian_toeplitz() {
        let n = 200;
        let t = Toeplitz::from_symbol(
            |th: &[f64]| Ok(th.iter().map(|&x| C::new(x + x * x, 0.0)).collect()),
            n,
        )
        .unwrap();
        assert!(t.is_hermitian() && !t.is_real());
        for k in 1..n {
            let s = (-1f64).powi(k as i32);
            let kf = k as f64;
            let want = C::new(2.0 * s / (kf * kf), s / kf);
            assert!((t.first_column()[k] - want).norm() < 1e-13, "k={k}");
            assert_eq!(t.first_row()[k], t.first_column()[k].conj());
        }
        let t = Toeplitz::from_symbol(
            |th: &[f64]| Ok(th.iter().map(|&x| C::new(x * x + 1e-17 * x, 0.0)).collect()),
            n,
        )
        .unwrap();
        assert!(t.is_hermitian() && !t.is_real());
        // Complex samples keep the independent rule (θ·i: t_k = −(−1)^k/k real, t_{−k} = −t_k).
        let t = Toeplitz::from_symbol(
            |th: &[f64]| Ok(th.iter().map(|&x| C::new(0.0, x)).collect()),
            n,
        )
        .unwrap();
        for k in 1..n {
            let want = -(-1f64).powi(k as i32) / k as f64;
            assert!((t.first_column()[k] - want).norm() < 1e-13, "k={k}");
            assert!((t.first_row()[k] + want).norm() < 1e-13, "k={k}");
        }
    }

    /// A non-periodic symbol is fine (its jump at ±π is averaged, and the trapezoid rule
    /// on [−π, π] has the same even-power error expansion): f = θ, t_0 = 0,
    /// t_k = i(−1)^k/k, t_{−k} = −t_k.
    #[test]
    fn non_periodic_symbol() {
        let n = 300;
        let g = symbol_grid(n).unwrap();
        let v: Vec<C> = g.iter().map(|&x| C::new(x, 0.0)).collect();
        let s = symbol_coefficients(&v, n).unwrap();
        assert!(s.column[0].norm() < 1e-14);
        for k in 1..n {
            let want = C::new(0.0, (-1f64).powi(k as i32) / k as f64);
            assert!((s.column[k] - want).norm() < 1e-13, "k={k}");
            assert!((s.row[k] + want).norm() < 1e-13, "k={k}");
        }
    }

    /// Samples near the top of the range: f = 2e304·(1 + cos θ)(2 + cos θ) has t_0 = 5e304,
    /// t_{±1} = 3e304, t_{±2} = 5e303 and no others; the unscaled FFT sums overflowed (a
    /// non-finite first column). To 1e-13 relative to t_0, as the unscaled closed forms.
    #[test]
    fn samples_near_the_top_of_the_range() {
        let s = coeffs(|x| 2e304 * (1.0 + x.cos()) * (2.0 + x.cos()), 6);
        let want = [5e304, 3e304, 5e303, 0.0, 0.0, 0.0];
        for (k, w) in want.iter().enumerate() {
            assert!((s.column[k].re - w).abs() <= 1e-13 * 5e304, "k={k}");
            assert!((s.row[k].re - w).abs() <= 1e-13 * 5e304, "k={k}");
        }
        assert!(s.error_estimate.is_finite());
    }

    /// A jump at 0 (sampled as one side's value) converges like O(M^{−1}) and is rejected.
    #[test]
    fn other_singularities_are_rejected() {
        let g = symbol_grid(16).unwrap();
        let v: Vec<C> = g
            .iter()
            .map(|&x| C::new(if x >= 0.0 { 1.0 } else { 0.0 }, 0.0))
            .collect();
        let e = symbol_coefficients(&v, 16).unwrap_err();
        assert!(e.to_string().contains("did not converge"), "{e}");
    }
}
