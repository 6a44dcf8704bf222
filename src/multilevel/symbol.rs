//! T_n(f) of shape (n_1, …, n_d) from a d-variate symbol: the d-dimensional Fourier
//! coefficients f̂(k) = (2π)^{−d}∫_{[−π,π]^d} f(θ)e^{−i k·θ} dθ, stored so that
//! T\[j, k\] = f̂(j − k) (t\[d\] = f̂(−d) in [`MultilevelToeplitz`]'s layout, which makes d = 1
//! the 1-D [`crate::toeplitz::Toeplitz::from_symbol`]).
//!
//! # The rule and its error
//! The tensor trapezoid rule on M_l equispaced points per level (each level's grid the
//! bit-symmetric grid of the 1-D rule, −π and π both sampled and averaged) gives every
//! f̂(k) from one d-dimensional FFT. For f smooth on each orthant (kinks allowed on the
//! planes θ_l ∈ {0, ±π}) the Euler–Maclaurin expansion of the tensor rule in each variable
//! gives R − f̂ = Σ_{j≥1} c_j(k)·M^{−2j} when every M_l = M_{0,l}·2^s is refined together
//! (the cross terms M_a^{−2i}M_b^{−2j} are powers of 2^{−2s} too), so the 1-D Romberg table
//! ([`crate::toeplitz::romberg`]) over s = 0…L removes the terms j = 1…L. M_{0,l} is the
//! power of two ≥ max(4n_l, 32); L is the largest of 4, 3, 2, 1 whose finest tensor grid
//! has at most [`GRID_BUDGET`] cells, Π 2^L·M_{0,l} ≤ 2^24.
//!
//! The levels come one at a time: f is evaluated on the whole tensor grid of level s = 1
//! (level 0 is its every other point), then of s = 2, … (each grid holds the coarser ones,
//! so a level's evaluation repeats a 2^−d share of the points), and refinement stops at the
//! first s whose estimate max|R^{(s)} − R^{(s−1)}| (the last Romberg row's two best entries)
//! is at most 1e-15·max|f̂|, or at s = L. A trigonometric polynomial or a smooth periodic
//! symbol stops at s = 1, a kinked one after a few levels; with L = 4 (2-D up to n_l = 64
//! per level) the error is at the rounding level for the symbols of `docs/multilevel.md`.
//! An estimate above 1e-10·max|f̂| after level L is an error (a larger shape, fewer levels
//! within the budget, needs the coefficients given directly).
//!
//! # Real and even symbols
//! Real samples give exactly Hermitian coefficients (t\[−d\] = conj(t\[d\]): the two computed
//! values averaged, which changes them by rounding only), real samples invariant under
//! θ → −θ (compared exactly) real ones (the imaginary parts, rounding of an exactly zero sine
//! sum, dropped), as the 1-D rule gives them.

use super::fftn::Axes;
use super::shape::{checked_size, strides};
use super::toeplitz::MultilevelToeplitz;
use crate::alloc::{bytes_of, try_with_capacity};
use crate::error::{check_finite, Error, Result};
use crate::pow2::{max_exponent, scalbn, scale_pow2};
use num_complex::Complex64;

type C = Complex64;

/// Most cells Π M_l of the finest tensor grid (f is sampled on its Π(M_l + 1) points, about
/// 256 MiB of complex values at the limit).
pub const GRID_BUDGET: usize = 1 << 24;

/// Most Romberg levels above the coarsest grid.
const LEVELS: usize = 4;

/// An estimated error above this times max|f̂| is an error.
const REL_TOL: f64 = 1e-10;

/// Refinement stops at the first level whose estimate is at most this times max|f̂| (the
/// 1-D rule's target).
const TARGET: f64 = 1e-15;

/// The grids of the multilevel symbol rule for one shape (module docs).
#[derive(Debug, Clone)]
pub struct MultilevelSymbolRule {
    shape: Vec<usize>,
    /// M_{0,l}·2^L per level (the finest grid's intervals).
    finest: Vec<usize>,
    levels: usize,
}

impl MultilevelSymbolRule {
    /// The rule for `shape`.
    ///
    /// Errors: [`Error::InvalidArgument`] for an invalid shape; [`Error::TooLarge`] (naming
    /// the bytes of f's samples) when even one Romberg level exceeds [`GRID_BUDGET`] points.
    pub fn new(shape: &[usize]) -> Result<Self> {
        checked_size(shape, "the multilevel Toeplitz matrix")?;
        let coarse: Vec<u128> = shape
            .iter()
            .map(|&n| (n as u128 * 4).max(32).next_power_of_two())
            .collect();
        let cells =
            |l: usize| -> u128 { coarse.iter().fold(1u128, |p, &m| p.saturating_mul(m << l)) };
        let Some(levels) = (1..=LEVELS)
            .rev()
            .find(|&l| cells(l) <= GRID_BUDGET as u128)
        else {
            return Err(Error::TooLarge {
                what: "the symbol's quadrature grid",
                bytes: bytes_of::<C>(cells(1)),
                hint: "",
            });
        };
        let finest = coarse.iter().map(|&m| (m as usize) << levels).collect();
        Ok(Self {
            shape: shape.to_vec(),
            finest,
            levels,
        })
    }

    /// The finest grid of each level: θ_j = 2π(j − M_l/2)/M_l, j = 0…M_l (−π and π
    /// included, the grid symmetric bit for bit), M_l = M_{0,l}·2^L; the values that
    /// [`coefficients`](Self::coefficients) takes are f on their tensor product, in C order.
    pub fn grids(&self) -> Result<Vec<Vec<f64>>> {
        self.level_grids(self.levels)
    }

    /// The grid of each level at Romberg level s ≤ L (M_{0,l}·2^s intervals), as
    /// [`grids`](Self::grids) for s = L.
    fn level_grids(&self, s: usize) -> Result<Vec<Vec<f64>>> {
        self.intervals(s)
            .into_iter()
            .map(crate::toeplitz::periodic_grid)
            .collect()
    }

    /// M_{0,l}·2^s per level.
    fn intervals(&self, s: usize) -> Vec<usize> {
        self.finest
            .iter()
            .map(|&m| m >> (self.levels - s))
            .collect()
    }

    /// The finest tensor grid's shape (M_l + 1 per level).
    #[must_use]
    pub fn grid_shape(&self) -> Vec<usize> {
        self.finest.iter().map(|&m| m + 1).collect()
    }

    /// The most Romberg levels L (module docs).
    #[must_use]
    pub fn romberg_levels(&self) -> usize {
        self.levels
    }

    /// The coefficients (in [`MultilevelToeplitz`]'s layout, T\[j,k\] = f̂(j − k)) and the
    /// error estimate from f's `values` on the finest tensor grid ([`grids`](Self::grids),
    /// C order); the levels the rule reaches are read from them (module docs).
    ///
    /// Errors: [`Error::LengthMismatch`] for a wrong number of values, [`Error::NonFinite`],
    /// [`Error::InvalidArgument`] when the estimate exceeds 1e-10·max|f̂|,
    /// [`Error::Overflow`] when a coefficient overflows, [`Error::TooLarge`].
    pub fn coefficients(&self, values: Vec<C>) -> Result<(Vec<C>, f64)> {
        let gshape = self.grid_shape();
        let len: usize = gshape.iter().product();
        if values.len() != len {
            return Err(Error::LengthMismatch {
                expected: len,
                actual: values.len(),
            });
        }
        let mut values = Some(values);
        let (t, est, _) = self.adaptive(|s, _| {
            let step = 1usize << (self.levels - s);
            match values.take_if(|_| step == 1) {
                Some(v) => Ok(v),
                None => {
                    let v = values.as_deref().unwrap_or_default();
                    let dims: Vec<usize> = self.intervals(s).iter().map(|m| m + 1).collect();
                    subsample(v, &gshape, step, &dims)
                }
            }
        })?;
        Ok((t, est))
    }

    /// The coefficients and the error estimate with f evaluated level by level: `f`
    /// receives each level's grid (as [`grids`](Self::grids) gives the finest) and returns
    /// its values on their tensor product in C order; it is called once per level the rule
    /// reaches, from the second (module docs).
    ///
    /// Errors: those of [`coefficients`](Self::coefficients) and f's own.
    pub fn coefficients_of<F>(&self, mut f: F) -> Result<(Vec<C>, f64)>
    where
        F: FnMut(&[Vec<f64>]) -> Result<Vec<C>>,
    {
        let (t, est, _) = self.adaptive(|s, expected| {
            let v = f(&self.level_grids(s)?)?;
            if v.len() != expected {
                return Err(Error::LengthMismatch {
                    expected,
                    actual: v.len(),
                });
            }
            Ok(v)
        })?;
        Ok((t, est))
    }

    /// The adaptive rule (module docs): `eval(s, len)` gives f's `len` values on the closed
    /// tensor grid of level s ≥ 1. Returns the coefficients, the estimate and the last level.
    fn adaptive(
        &self,
        mut eval: impl FnMut(usize, usize) -> Result<Vec<C>>,
    ) -> Result<(Vec<C>, f64, usize)> {
        let cshape: Vec<usize> = self.shape.iter().map(|&n| 2 * n - 1).collect();
        // Each level's trapezoid sums with the power of two its samples were scaled by.
        let mut levels: Vec<(Vec<C>, i32)> = Vec::with_capacity(self.levels + 1);
        let (mut real, mut even) = (true, true);
        let mut s = 1;
        loop {
            let gshape: Vec<usize> = self.intervals(s).iter().map(|m| m + 1).collect();
            let len: usize = gshape.iter().product();
            let mut values = eval(s, len)?;
            check_finite("the symbol's values", &values)?;
            let r = values.iter().all(|z| z.im == 0.0);
            // The grid is symmetric, so θ → −θ is the flat reversal of the C-order samples.
            even &= r && (0..len / 2).all(|i| values[i].re == values[len - 1 - i].re);
            real &= r;
            // Samples beyond 2^±256 scaled by a power of two (exact), as the 1-D rule does.
            let shift = match max_exponent(&values) {
                Some(e) if !(-256..=256).contains(&e) => e,
                _ => 0,
            };
            scale_pow2(&mut values, -shift);
            let g = periodic(values, &gshape)?;
            let dims = self.intervals(s);
            if s == 1 {
                let coarse = self.intervals(0);
                let g0 = subsample(&g, &dims, 2, &coarse)?;
                levels.push((self.trapezoid(g0, &coarse, &cshape)?, shift));
            }
            levels.push((self.trapezoid(g, &dims, &cshape)?, shift));
            // One scale for the table: the largest, the others' sums scaled down to it.
            let top = levels.iter().map(|l| l.1).max().unwrap_or(0);
            let mut table = Vec::with_capacity(levels.len());
            for (sums, sh) in &levels {
                let mut v = try_with_capacity("the symbol's Fourier coefficients", "", sums.len())?;
                v.extend_from_slice(sums);
                scale_pow2(&mut v, sh - top);
                table.push(v);
            }
            let (best, est) = crate::toeplitz::romberg(table);
            let big = best.iter().map(|z| z.norm()).fold(0.0, f64::max);
            if est <= TARGET * big || s >= self.levels {
                return self.finish(best, est, big, top, real, even, s);
            }
            s += 1;
        }
    }

    /// The trapezoid sums of one level: the d-dimensional DFT of its periodic samples g
    /// (shape `dims`), the coefficients extracted (shape `cshape`).
    fn trapezoid(&self, mut g: Vec<C>, dims: &[usize], cshape: &[usize]) -> Result<Vec<C>> {
        Axes::new(dims).transform_once(&mut g, true)?;
        extract(&g, dims, &self.shape, cshape)
    }

    /// The extrapolated coefficients checked, symmetrised and scaled back by 2^shift.
    #[allow(clippy::too_many_arguments)]
    fn finish(
        &self,
        mut best: Vec<C>,
        est: f64,
        big: f64,
        shift: i32,
        real: bool,
        even: bool,
        level: usize,
    ) -> Result<(Vec<C>, f64, usize)> {
        if est > REL_TOL * big {
            return Err(Error::InvalidArgument(format!(
                "from_symbol: the quadrature of the symbol's Fourier coefficients did not \
                 converge (estimated error {:e} against max|t| = {:e}, {} Romberg levels on a \
                 {:?} grid); the symbol must be smooth on each orthant of [-pi, pi]^d (kinks \
                 on the planes theta_l = 0, ±pi are fine), and a shape this large leaves \
                 fewer levels within the grid budget: give the coefficients directly",
                scalbn(est, shift),
                scalbn(big, shift),
                level,
                self.grid_shape()
            )));
        }
        let n = best.len();
        if real {
            for i in 0..n / 2 {
                let a = (best[i] + best[n - 1 - i].conj()) * 0.5;
                best[i] = a;
                best[n - 1 - i] = a.conj();
            }
            best[n / 2].im = 0.0;
        }
        if even {
            best.iter_mut().for_each(|z| z.im = 0.0);
        }
        scale_pow2(&mut best, shift);
        if !best.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
            return Err(Error::Overflow {
                what: "the symbol's Fourier coefficients",
            });
        }
        Ok((best, scalbn(est, shift), level))
    }
}

/// The periodic samples g (shape M_l per level) from the samples on the closed grid (shape
/// M_l + 1): along each level, g_i = v_{(i + M/2) mod M} with the θ = ±π sample the mean of
/// v_0 and v_M (halves first, so it cannot overflow).
fn periodic(mut v: Vec<C>, gshape: &[usize]) -> Result<Vec<C>> {
    let mut dims = gshape.to_vec();
    for a in 0..dims.len() {
        let m = dims[a] - 1;
        let half = m / 2;
        let inner: usize = dims[a + 1..].iter().product();
        let outer: usize = dims[..a].iter().product();
        let mut out = try_with_capacity("the periodic samples", "", outer * m * inner)?;
        for o in 0..outer {
            let base = o * dims[a] * inner;
            for i in 0..m {
                let row = |j: usize| &v[base + j * inner..base + (j + 1) * inner];
                if i == half {
                    out.extend(row(0).iter().zip(row(m)).map(|(x, y)| x * 0.5 + y * 0.5));
                } else {
                    out.extend_from_slice(row((i + half) % m));
                }
            }
        }
        dims[a] = m;
        v = out;
    }
    Ok(v)
}

/// Every `step`-th sample of g (shape `full`) along every level: shape `dims` (periodic
/// grids, dims = full/step, or closed ones, dims = (full − 1)/step + 1).
fn subsample(g: &[C], full: &[usize], step: usize, dims: &[usize]) -> Result<Vec<C>> {
    let st = strides(full);
    let total: usize = dims.iter().product();
    let mut out = try_with_capacity("the quadrature's FFT buffer", "", total)?;
    super::shape::for_each_index(dims, |_, idx| {
        let flat: usize = idx.iter().zip(&st).map(|(&i, &s)| i * step * s).sum();
        out.push(g[flat]);
    });
    Ok(out)
}

/// The coefficient array (shape 2n_l − 1, offset d_l at index d_l + n_l − 1) from the
/// unnormalised DFT `buf` of shape `dims`: t\[d\] = f̂(−d) = DFT\[(−d) mod M\]/ΠM.
fn extract(buf: &[C], dims: &[usize], shape: &[usize], cshape: &[usize]) -> Result<Vec<C>> {
    let st = strides(dims);
    let total: usize = cshape.iter().product();
    let inv = 1.0 / dims.iter().map(|&m| m as f64).product::<f64>();
    let mut out = try_with_capacity("the symbol's Fourier coefficients", "", total)?;
    super::shape::for_each_index(cshape, |_, idx| {
        let flat: usize = (0..dims.len())
            .map(|l| {
                let d = idx[l] as isize - (shape[l] as isize - 1);
                (-d).rem_euclid(dims[l] as isize) as usize * st[l]
            })
            .sum();
        out.push(buf[flat] * inv);
    });
    Ok(out)
}

impl MultilevelToeplitz {
    /// T_n(f) of `shape`: T\[j,k\] = f̂(j − k), the d-dimensional Fourier coefficients of f
    /// by the tensor trapezoid rule with Romberg extrapolation (module docs of the rule and
    /// its error). `f` receives the grid of each level (as [`MultilevelSymbolRule::grids`]
    /// gives the finest) and returns its values on their tensor product in C order; it is
    /// called once per Romberg level the rule reaches
    /// ([`MultilevelSymbolRule::coefficients_of`]).
    ///
    /// ```
    /// use lambdacirc::multilevel::MultilevelToeplitz;
    /// use lambdacirc::Complex64;
    /// // f = 4 − 2cos θ_1 − 2cos θ_2: the 5-point Laplacian.
    /// let lap = MultilevelToeplitz::from_symbol(
    ///     |g: &[Vec<f64>]| {
    ///         let mut v = Vec::new();
    ///         for a in &g[0] {
    ///             for b in &g[1] {
    ///                 v.push(Complex64::new(4.0 - 2.0 * a.cos() - 2.0 * b.cos(), 0.0));
    ///             }
    ///         }
    ///         Ok(v)
    ///     },
    ///     vec![3, 4],
    /// )?;
    /// assert!((lap.coefficient(&[0, 0]).re - 4.0).abs() < 1e-14);
    /// assert!((lap.coefficient(&[1, 0]).re + 1.0).abs() < 1e-14);
    /// assert!(lap.coefficient(&[1, 1]).norm() < 1e-14);
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    ///
    /// Errors: those of [`MultilevelSymbolRule::new`] and
    /// [`MultilevelSymbolRule::coefficients_of`], and f's own.
    pub fn from_symbol<F>(f: F, shape: Vec<usize>) -> Result<Self>
    where
        F: FnMut(&[Vec<f64>]) -> Result<Vec<C>>,
    {
        let rule = MultilevelSymbolRule::new(&shape)?;
        let (t, _) = rule.coefficients_of(f)?;
        Self::new(t, shape)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sampled(shape: Vec<usize>, f: impl Fn(f64, f64) -> C) -> MultilevelToeplitz {
        MultilevelToeplitz::from_symbol(
            |g: &[Vec<f64>]| {
                let mut v = Vec::new();
                for a in &g[0] {
                    for b in &g[1] {
                        v.push(f(*a, *b));
                    }
                }
                Ok(v)
            },
            shape,
        )
        .unwrap()
    }

    /// θ_1² + θ_2² + 0.01 against its closed form f̂(0,0) = 2π²/3 + 0.01,
    /// f̂(k,0) = f̂(0,k) = 2(−1)^k/k², 0 elsewhere (a kink at ±π on both levels: the Romberg
    /// levels matter). Tolerance 1e-13·max|t|: the rule's stated accuracy.
    #[test]
    fn closed_form_of_a_sum_of_squares() {
        let t = sampled(vec![9, 12], |a, b| C::new(a * a + b * b + 0.01, 0.0));
        assert!(t.is_real() && t.is_hermitian());
        let big = 2.0 * PI * PI / 3.0 + 0.01;
        for d1 in -8isize..=8 {
            for d2 in -11isize..=11 {
                let want = match (d1, d2) {
                    (0, 0) => big,
                    (k, 0) | (0, k) => 2.0 * (-1f64).powi(k as i32) / (k * k) as f64,
                    _ => 0.0,
                };
                let got = t.coefficient(&[d1, d2]);
                assert!((got - want).norm() <= 1e-13 * big, "{d1} {d2}: {got}");
            }
        }
    }

    /// f on the tensor product of two grids, in C order.
    fn tensor(g: &[Vec<f64>], f: impl Fn(f64, f64) -> f64) -> Vec<C> {
        g[0].iter()
            .flat_map(|&a| g[1].iter().map(move |&b| (a, b)))
            .map(|(a, b)| C::new(f(a, b), 0.0))
            .collect()
    }

    /// The levels come one at a time: the 5-point Laplacian's symbol (a trigonometric
    /// polynomial: every level's sums are exact, so the first estimate is at rounding) is
    /// evaluated once, on the level-1 grid; θ_1² + θ_2² (kinks at ±π) needs finer ones.
    /// Given the finest grid's values, `coefficients` reads the same levels and gives the
    /// same bits.
    #[test]
    fn levels_come_one_at_a_time() {
        let rule = MultilevelSymbolRule::new(&[9, 12]).unwrap();
        assert_eq!(rule.romberg_levels(), 4);
        let lap = |a: f64, b: f64| 4.0 - 2.0 * a.cos() - 2.0 * b.cos();
        let squares = |a: f64, b: f64| a * a + b * b + 0.01;
        let mut used = Vec::new();
        for f in [&lap as &dyn Fn(f64, f64) -> f64, &squares] {
            let mut calls = Vec::new();
            let (t, est) = rule
                .coefficients_of(|g: &[Vec<f64>]| {
                    calls.push((g[0].len(), g[1].len()));
                    Ok(tensor(g, f))
                })
                .unwrap();
            let (given, est_given) = rule
                .coefficients(tensor(&rule.grids().unwrap(), f))
                .unwrap();
            assert!(given == t && est_given == est);
            used.push(calls);
        }
        // M_{0,l} = 64 for both levels (4·12 → 64), so level s has 64·2^s + 1 points.
        assert_eq!(used[0], [(129, 129)]);
        assert!(used[1].len() > 1 && used[1].len() <= 4, "{:?}", used[1]);
        assert_eq!(used[1][..2], [(129, 129), (257, 257)]);
    }

    /// The sign convention T[j,k] = f̂(j − k): f = e^{iθ_1} puts 1 at offset (−1, 0) of t
    /// (the first level's subdiagonal), as the 1-D `Toeplitz::from_symbol` (first column
    /// t_1 = 1).
    #[test]
    fn sign_convention() {
        let t = sampled(vec![3, 2], |a, _| C::from_polar(1.0, a));
        assert!((t.coefficient(&[-1, 0]) - 1.0).norm() < 1e-14);
        assert!(t.coefficient(&[1, 0]).norm() < 1e-14);
        assert!(!t.is_hermitian());
    }

    /// A shape whose grid exceeds the budget even at one Romberg level is TooLarge, naming
    /// the bytes; a symbol with a jump off the planes is rejected by the estimate.
    #[test]
    fn errors() {
        match MultilevelSymbolRule::new(&[4096, 4096]) {
            Err(Error::TooLarge { bytes, .. }) => assert!(bytes > 1 << 30),
            other => panic!("{other:?}"),
        }
        let r = MultilevelToeplitz::from_symbol(
            |g: &[Vec<f64>]| {
                let mut v = Vec::new();
                for a in &g[0] {
                    for _ in &g[1] {
                        v.push(C::new(if *a > 1.0 { 1.0 } else { 0.0 }, 0.0));
                    }
                }
                Ok(v)
            },
            vec![4, 4],
        );
        assert!(matches!(r, Err(Error::InvalidArgument(_))), "{r:?}");
        let rule = MultilevelSymbolRule::new(&[2, 3]).unwrap();
        assert!(matches!(
            rule.coefficients(vec![C::new(1.0, 0.0); 5]),
            Err(Error::LengthMismatch { .. })
        ));
    }
}
