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
//! 1e-15·max|t_k|, else after level 4, and T_{l,l} is returned. The error estimate is that
//! difference, but never less than the FFT sums' own rounding, ε·log₂(M_l)·max|t_k|
//! (M_l = 2^l·M_0): the difference alone fell below the true error where both are at the
//! rounding level (θ⁴ + 1 at n = 64: error 3.6e-15, difference 2.8e-17), never where the
//! truncation dominates. A symbol analytic and periodic (2 + cos θ) stops at level 1: f on
//! 2M_0 + 1 points, FFTs of 2M_0 points in all (two blocks of M_0, or of 2^20 each when
//! M_0 is larger: at n = 2^20 four FFTs of length n). The kinks at 0 and ±π that the expansion above
//! allows need the extrapolation, not a finer grid: at n = 2^20, θ⁴ + 1, |θ|³ + 0.01,
//! 2 + cos θ + |θ| and θ² stop at level 3 (measured in numpy against the closed forms:
//! errors 1.8e-15, 8.9e-16, 8.3e-17, 2.2e-16 absolute, as with all four levels), at n = 4096
//! after level 4. The estimate exceeds the true error in all tested cases (θ⁴ + 1, θ², |θ|,
//! |θ|³ + 0.01, 2 + cos θ + |θ|, 1 − cos θ, 2 + cos θ against their closed forms, n from 1 to
//! 2^20, every level). A jump (at 0, or anywhere off ±π) converges like O(M^{−1}), which the
//! estimate shows: above 1e-10·max|t| after level 4 it is an error. A kink away from 0 and
//! ±π converges like O(M^{−2}) and is **not** reliably detected: such symbols get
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

/// The shape of the block decomposition: the finest grid's M points (periodic index
/// i = 0…M−1, θ = 2πi/M) are P blocks of L points, block p holding i = qP + p.
struct Blocks {
    /// Points of the finest grid.
    m: usize,
    /// Points per block.
    len: usize,
    /// Blocks.
    count: usize,
}

impl Blocks {
    fn new(n: usize) -> Self {
        let m0 = coarsest(n);
        let len = m0.min(BLOCK.max(n.next_power_of_two()));
        let m = m0 << LEVELS;
        Blocks {
            m,
            len,
            count: m / len,
        }
    }

    /// The blocks new at level l (level 0: p ≡ 0 mod 2^LEVELS; level l ≥ 1: p an odd
    /// multiple of 2^(LEVELS − l)), each followed by its mirror P − p (θ → −θ maps block p
    /// onto block P − p, so evenness is checked pair by pair).
    fn level(&self, l: usize) -> Vec<usize> {
        let (first, stride) = if l == 0 {
            (0, 1 << LEVELS)
        } else {
            (1 << (LEVELS - l), 2 << (LEVELS - l))
        };
        let mut out = Vec::new();
        let mut p = first;
        while p <= self.count / 2 {
            out.push(p);
            if p != 0 && 2 * p != self.count {
                out.push(self.count - p);
            }
            p += stride;
        }
        out
    }

    /// The symmetric-grid index j (θ_j = 2π(j − M/2)/M) of block p's point q; for block 0
    /// the extra point −π (j = 0) follows its L points, θ = ±π being their average.
    fn indices(&self, p: usize, out: &mut Vec<usize>) {
        let half = self.m / 2;
        out.extend((0..self.len).map(|q| {
            let i = q * self.count + p;
            if i == half {
                self.m
            } else {
                (i + half) % self.m
            }
        }));
        if p == 0 {
            out.push(0);
        }
    }
}

/// e^{−2πi·m/M} for a power of two M from two tables of √M entries (one product: an error
/// of a few ε, whatever m).
struct Twiddles {
    shift: u32,
    lo: Vec<C>,
    hi: Vec<C>,
}

impl Twiddles {
    fn new(m: usize) -> Self {
        let bits = m.trailing_zeros();
        let shift = bits / 2;
        let w = |k: usize| C::from_polar(1.0, -2.0 * std::f64::consts::PI * (k as f64 / m as f64));
        Twiddles {
            shift,
            lo: (0..1usize << shift).map(w).collect(),
            hi: (0..1usize << (bits - shift))
                .map(|k| w(k << shift))
                .collect(),
        }
    }

    fn get(&self, k: usize) -> C {
        self.hi[k >> self.shift] * self.lo[k & ((1 << self.shift) - 1)]
    }
}

/// The adaptive rule (module docs): `sample(j)` returns f at the symmetric-grid indices j of
/// one call. Level 0 (the coarsest grid) first; each further level adds the odd points of
/// the next grid, block by block; Romberg extrapolation after each level, stopping once the
/// Romberg difference is at most [`TARGET`]·max|t_k|.
fn quadrature<S>(n: usize, mut sample: S) -> Result<SymbolCoefficients>
where
    S: FnMut(&[usize]) -> Result<Vec<C>>,
{
    let b = Blocks::new(n);
    let m0 = b.m >> LEVELS;
    let per_call = (BLOCK / b.len).max(1);
    // Everything below at once, checked before anything is filled (a MemoryError naming the
    // bytes rather than an abort inside a later allocation or the FFT's plan): LEVELS + 3
    // coefficient sets of 2n − 1 values (the Romberg row, the running sums, the result), and
    // per call its points (index, θ, value, a copy for the mirror check) plus the FFT
    // buffers and the plan's twiddles and scratch, 4 values per block point.
    let coeffs =
        crate::alloc::checked_len::<C>("the symbol's quadrature", "", LEVELS + 3, 2 * n - 1)?;
    let call =
        crate::alloc::checked_len::<C>("the symbol's quadrature", "", 3, per_call * b.len + 1)?;
    let fft = crate::alloc::checked_len::<C>("the symbol's quadrature", "", 4, b.len)?;
    let total = coeffs
        .checked_add(call)
        .and_then(|t| t.checked_add(fft))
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
    let tw = Twiddles::new(b.m);
    let mut real = true;
    let mut even = true;
    // Running sums S(k) = Σ_i g_i e^{−2πiik/M} over the points so far: t_0…t_{n−1}, and for
    // complex samples t_{−1}…t_{−(n−1)} after them (for real ones S(−k) = conj(S(k))).
    let mut acc: Vec<C> =
        crate::alloc::try_filled("the symbol's quadrature", "", n, C::new(0.0, 0.0))?;
    // The last row of the Romberg table (module docs).
    let mut row: Vec<Vec<C>> = Vec::with_capacity(LEVELS + 1);
    let mut est = 0.0;
    let mut ffts = 0;
    // Samples scaled by 2^−shift when the largest lies outside 2^±256 (module docs).
    let mut top: Option<i32> = None;
    let mut shift = 0;
    // The block buffers, allocated fallibly once (the complex one when first needed).
    let what = "the quadrature's FFT buffers";
    let mut real_in: Vec<f64> = try_with_capacity(what, "", b.len)?;
    let mut real_out: Vec<C> = try_with_capacity(what, "", b.len / 2 + 1)?;
    let mut cbuf: Vec<C> = Vec::new();
    let mut pending: Vec<f64> = try_with_capacity(what, "", b.len)?;
    let mut idx: Vec<usize> = Vec::new();
    let mut levels = 0;
    // The plans are held for the whole rule (the cache may evict a long plan between blocks,
    // and planning 2^22 points again per block cost more than its transform).
    let mut real_plan = None;
    let mut complex_plan = None;
    let mut scratch: Vec<C> = Vec::new();
    for l in 0..=LEVELS {
        let blocks = b.level(l);
        for group in blocks.chunks(per_call) {
            idx.clear();
            idx.try_reserve_exact(group.len() * b.len + 1)
                .map_err(|_| Error::TooLarge {
                    what: "the symbol's quadrature grid",
                    bytes: crate::alloc::bytes_of::<usize>((group.len() * b.len + 1) as u128),
                    hint: "",
                })?;
            for &p in group {
                b.indices(p, &mut idx);
            }
            let values = sample(&idx)?;
            if let Some(e) = max_exponent(&values) {
                let e = top.map_or(e, |t| t.max(e));
                top = Some(e);
                let s = if (-256..=256).contains(&e) { 0 } else { e };
                if s != shift {
                    // Exact (a sum that underflows is below ε of the largest).
                    scale_pow2(&mut acc, shift - s);
                    row.iter_mut().for_each(|r| scale_pow2(r, shift - s));
                    shift = s;
                }
            }
            let mut at = 0;
            for &p in group {
                let count = b.len + usize::from(p == 0);
                let v = &values[at..at + count];
                at += count;
                if real && v.iter().any(|z| z.im != 0.0) {
                    real = false;
                    even = false;
                    // Complex from here on: the negative frequencies of the sums so far.
                    let conj: Vec<C> = acc[1..n].iter().map(|z| z.conj()).collect();
                    acc.extend(conj);
                    for r in row.iter_mut() {
                        let conj: Vec<C> = r[1..n].iter().map(|z| z.conj()).collect();
                        r.extend(conj);
                    }
                }
                if even {
                    even = mirror_check(&b, p, v, &mut pending);
                }
                let g = |q: usize| {
                    let z = if p == 0 && q == b.len / 2 {
                        // Halves first: (f(−π) + f(π))/2 even where the sum overflows.
                        v[q] * 0.5 + v[b.len] * 0.5
                    } else {
                        v[q]
                    };
                    if shift == 0 {
                        z
                    } else {
                        scalbn_c(z, -shift)
                    }
                };
                ffts += 1;
                if real {
                    real_in.clear();
                    real_in.extend((0..b.len).map(|q| g(q).re));
                    real_out.clear();
                    real_out.resize(b.len / 2 + 1, C::new(0.0, 0.0));
                    // The buffers have the plan's lengths, realfft's only error.
                    let plan = real_plan.get_or_insert_with(|| crate::fft::real_plans(b.len).fwd);
                    let need = plan.get_scratch_len();
                    grow(&mut scratch, need)?;
                    let status = plan.process_with_scratch(
                        &mut real_in,
                        &mut real_out,
                        &mut scratch[..need],
                    );
                    debug_assert!(status.is_ok(), "{status:?}");
                    let y = |k: usize| {
                        if k <= b.len / 2 {
                            real_out[k]
                        } else {
                            real_out[b.len - k].conj()
                        }
                    };
                    // Block p: Σ_q g_{qP+p} e^{−2πi(qP+p)k/M} = e^{−2πipk/M}·Y_p(k).
                    let mut m = 0;
                    for (k, a) in acc.iter_mut().enumerate() {
                        *a += tw.get(m) * y(k);
                        m = wrap_add(m, p, b.m);
                    }
                } else {
                    cbuf.clear();
                    grow(&mut cbuf, b.len)?;
                    cbuf.clear();
                    cbuf.extend((0..b.len).map(g));
                    let plan = complex_plan
                        .get_or_insert_with(|| crate::fft::plan(b.len, FftDirection::Forward));
                    let need = plan.get_inplace_scratch_len();
                    grow(&mut scratch, need)?;
                    plan.process_with_scratch(&mut cbuf, &mut scratch[..need]);
                    let mut m = 0;
                    for k in 0..n {
                        let w = tw.get(m);
                        acc[k] += w * cbuf[k];
                        if k > 0 {
                            acc[n - 1 + k] += w.conj() * cbuf[b.len - k];
                        }
                        m = wrap_add(m, p, b.m);
                    }
                }
            }
        }
        // The trapezoid sums of level l and one more row of the Romberg table.
        let inv = 1.0 / (m0 << l) as f64;
        let mut last = 0.0f64;
        let width = acc.len();
        row.push(crate::alloc::try_filled(
            "the symbol's quadrature",
            "",
            width,
            C::new(0.0, 0.0),
        )?);
        for (k, a) in acc.iter().enumerate() {
            let mut carry = a * inv;
            for j in 1..=l {
                let w = 4f64.powi(j as i32);
                let old = row[j - 1][k];
                row[j - 1][k] = carry;
                let before = carry;
                carry = (carry * w - old) / (w - 1.0);
                if j == l {
                    // |T_{l,l} − T_{l,l−1}|: the last row's two best entries.
                    last = last.max((carry - before).norm());
                }
            }
            row[l][k] = carry;
        }
        levels = l;
        let big = row[l].iter().map(|z| z.norm()).fold(0.0, f64::max);
        // The FFT sums' own rounding, ε·log₂M·max|t_k|: the estimate never claims less.
        let floor = f64::EPSILON * ((m0 << l).trailing_zeros() as f64) * big;
        est = last.max(floor);
        if l > 0 && last <= TARGET * big {
            break;
        }
    }
    let mut best = row.pop().unwrap_or_default();
    drop(row);
    let big = best.iter().map(|z| z.norm()).fold(0.0, f64::max);
    if est > REL_TOL * big {
        return Err(Error::InvalidArgument(format!(
            "from_symbol: the quadrature of the symbol's Fourier coefficients did not converge \
             (estimated error {est:e} against max|t_k| = {big:e}); the symbol must be smooth on \
             [-pi, 0] and [0, pi] and continuous at 0 (kinks at 0 and ±pi are fine)"
        )));
    }
    scale_pow2(&mut best, shift);
    if !best.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        return Err(Error::Overflow {
            what: "the symbol's Fourier coefficients",
        });
    }
    let est = scalbn(est, shift);
    let column: Vec<C> = if real {
        // Real samples: t_0 real; even ones: the cosine sums, imaginary parts exactly 0.
        best[..n]
            .iter()
            .enumerate()
            .map(|(k, z)| {
                if even || k == 0 {
                    C::new(z.re, 0.0)
                } else {
                    *z
                }
            })
            .collect()
    } else {
        best[..n].to_vec()
    };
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
        levels,
        transforms: ffts,
        transform_len: b.len,
    })
}

/// `v` with at least `len` values (zeros appended), allocated fallibly.
fn grow(v: &mut Vec<C>, len: usize) -> Result<()> {
    if v.len() < len {
        v.try_reserve_exact(len - v.len())
            .map_err(|_| Error::TooLarge {
                what: "the quadrature's FFT buffers",
                bytes: crate::alloc::bytes_of::<C>(len as u128),
                hint: "",
            })?;
        v.resize(len, C::new(0.0, 0.0));
    }
    Ok(())
}

/// (m + p) mod M for m < M, p < M.
fn wrap_add(m: usize, p: usize, modulus: usize) -> usize {
    let s = m + p;
    if s >= modulus {
        s - modulus
    } else {
        s
    }
}

/// Whether block p's real samples `v` keep the symbol even: f(θ) == f(−θ) compared as
/// numbers. Block 0 and block P/2 are their own mirrors; for the pair (p, P − p) the first
/// one's samples wait in `pending` for the second's.
fn mirror_check(b: &Blocks, p: usize, v: &[C], pending: &mut Vec<f64>) -> bool {
    let len = b.len;
    if p == 0 {
        // θ_{qP} mirrors θ_{(L−q)P}; at q = L/2 f(π) (v[L/2]) against f(−π) (v[L]).
        return (0..len).all(|q| v[q].re == v[(len - q) % len].re) && v[len / 2].re == v[len].re;
    }
    // θ of block p, point q, mirrors block P − p, point L − 1 − q.
    if 2 * p == b.count {
        return (0..len).all(|q| v[q].re == v[len - 1 - q].re);
    }
    if p < b.count / 2 {
        pending.clear();
        pending.extend(v.iter().map(|z| z.re));
        true
    } else {
        let ok = (0..len).all(|q| v[q].re == pending[len - 1 - q]);
        pending.clear();
        ok
    }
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

    type F = fn(f64) -> f64;

    /// The five symbols of the PCG table and their closed-form coefficients t_k (k ≥ 0).
    fn pcg_table_symbols() -> [(F, F); 5] {
        [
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
        ]
    }

    /// The five symbols of the PCG table are even bit for bit on the grid, so T_n(f) is real
    /// (imaginary parts exactly 0, t_{−k} = t_k) and matches the closed forms (checked in numpy
    /// against scipy.integrate.quad first): |θ|³ + 0.01: t_0 = π³/4 + 0.01,
    /// t_k = (3π²(−1)^k/k² + 6(1 − (−1)^k)/k⁴)/π; 2 + cos θ + |θ|: t_0 = 2 + π/2,
    /// t_k = [k = 1]/2 + ((−1)^k − 1)/(πk²); 1 − cos θ: 1, −1/2 at k = 1, else 0; θ⁴ + 1 and θ²
    /// as in `closed_forms`. Tolerance 1e-13 absolute as there (max|t| ≤ 21).
    #[test]
    fn even_symbols_give_real_toeplitz() {
        let cases = pcg_table_symbols();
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

    /// The blocks of levels 0…4 are every block once, each level's closed under θ → −θ
    /// (p ↔ P − p, the pair adjacent), for several shapes.
    #[test]
    fn blocks_cover_the_finest_grid() {
        for n in [1usize, 300, 1 << 17, 1 << 21] {
            let b = Blocks::new(n);
            let mut seen = vec![0u8; b.count];
            for l in 0..=LEVELS {
                let ps = b.level(l);
                assert_eq!(
                    ps.len(),
                    if l == 0 {
                        b.count >> LEVELS
                    } else {
                        (b.count >> LEVELS) << (l - 1)
                    }
                );
                let mut i = 0;
                while i < ps.len() {
                    let p = ps[i];
                    seen[p] += 1;
                    if p != 0 && 2 * p != b.count {
                        assert_eq!(ps[i + 1], b.count - p, "n={n} l={l}");
                        seen[ps[i + 1]] += 1;
                        i += 1;
                    }
                    i += 1;
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "n={n}");
        }
    }

    /// An analytic periodic symbol stops after one refinement: FFTs of 2M_0 points in all
    /// (two of length M_0; at n = 2^20, M_0 = 2^21, four blocks of 2^20), the work of two FFTs
    /// of length 2n.
    /// Against the closed form 2 + cos θ: t_0 = 2, t_{±1} = 1/2, the rest 0, to 1e-15
    /// (the FFT sums' rounding, ~ε·log M·max|f|). A kink at ±π (θ²) needs more levels but at
    /// most four.
    #[test]
    fn analytic_symbol_stops_at_level_one() {
        for n in [1usize, 100, 5000, 1 << 20] {
            let s = coeffs(|x| 2.0 + x.cos(), n);
            let m0 = coarsest(n);
            assert_eq!(s.levels, 1, "n={n}");
            assert_eq!(s.transforms * s.transform_len, 2 * m0, "n={n}");
            assert!(
                s.transforms * s.transform_len <= 10 * 2 * n.max(512),
                "n={n}"
            );
            for k in 0..n {
                let want = [2.0, 0.5].get(k).copied().unwrap_or(0.0);
                assert!((s.column[k].re - want).abs() < 1e-15, "n={n} k={k}");
            }
            // The rounding floor ε·log₂M·max|t| (M ≤ 2^22 here).
            assert!(s.error_estimate < 25.0 * f64::EPSILON * 2.0);
        }
        let s = coeffs(|x| x * x, 4096);
        assert!(s.levels > 1 && s.levels <= LEVELS);
    }

    /// The estimate of the level returned exceeds the true error (the closed forms of the
    /// PCG table's five symbols) at n = 1, 7, 64, 1000 and 4096 (levels 1 to 4).
    #[test]
    fn estimate_exceeds_the_error() {
        let cases = pcg_table_symbols();
        for n in [1usize, 7, 64, 1000, 4096] {
            for (f, tk) in cases {
                let s = coeffs(f, n);
                let err = (0..n)
                    .map(|k| (s.column[k].re - tk(k as f64)).abs())
                    .fold(0.0, f64::max);
                assert!(
                    err <= s.error_estimate.max(1e-15),
                    "n={n} err={err:e} est={:e}",
                    s.error_estimate
                );
            }
        }
    }

    /// Samples real on the coarsest grid and complex on the finer ones switch the rule
    /// mid-way: f = cos θ + i·1e-13·(1 − cos(M_0θ))/2 (its imaginary part exactly 0 on the
    /// level-0 points, 1e-13 on level 1's). t_0 = i·5e-14 (the trapezoid sums from level 1
    /// on; Romberg moves it by ~1e-20), t_{±1} = 1/2 independently (no Hermitian rule), to
    /// 1e-15.
    #[test]
    fn real_then_complex_samples() {
        let n = 40;
        let m0 = coarsest(n) as f64;
        let g = symbol_grid(n).unwrap();
        let ml = g.len() - 1;
        let v: Vec<C> = g
            .iter()
            .enumerate()
            .map(|(j, &x)| {
                let im = if j % 16 == 0 {
                    0.0
                } else {
                    1e-13 * (1.0 - (m0 * x).cos()) / 2.0
                };
                C::new(x.cos(), im)
            })
            .collect();
        assert_eq!(v.len(), ml + 1);
        let s = symbol_coefficients(&v, n).unwrap();
        assert!((s.column[0] - C::new(0.0, 5e-14)).norm() < 1e-15);
        assert!((s.column[1] - 0.5).norm() < 1e-15 && (s.row[1] - 0.5).norm() < 1e-15);
        for k in 2..n {
            assert!(
                s.column[k].norm() < 1e-15 && s.row[k].norm() < 1e-15,
                "k={k}"
            );
        }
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
