//! Spectral products y = S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x)): two unnormalised DFTs of length L
//! in opposite directions around a multiplier w, with optional geometric scalings
//! S_in(n) = ρ_in^n and S_out(n) = ρ_out^n. Every FFT kernel of [`crate::operator`] is one or
//! two of these: Φ = D·C·D⁻¹ with ρ = γ^{∓1}; the circulant and skew-circulant parts of the
//! split; the zero-padded Toeplitz convolution, where x is shorter than L and y is truncated.
//! So the products Φx, Φᵀx, Φᴴx and every kernel share one implementation of the passes.
//!
//! The passes around the two rustfft plans are fused: S_in and the finiteness check of x into
//! the copy-in, w into one multiply, S_out into the copy-out (or the accumulation); all are
//! AVX2/FMA-vectorised when the CPU has them (see [`crate::pointwise`]).

use super::plan;
use crate::pointwise as pw;
use num_complex::Complex64 as C;
use rustfft::{Fft, FftDirection};
use std::sync::Arc;

/// Largest length for which a [`Scaling`] is one full table (it stays in L1/L2). Measured on
/// the 2-core EPYC: in isolation a pass with a full table at L = 2^16 is faster than with
/// two-level tables (62 against 92 µs), but inside the λ = −1 product it was not (1.46 against
/// 1.44 ms: the extra tables compete with the FFT's data for L3), and from 2^18 on, where the
/// pass streams from DRAM, the two-level tables win in isolation too (371 against 445 µs).
const FULL_TABLE_MAX: usize = 4096;

/// A geometric scaling s_n = ρ^n, ρ = |ρ|e^{iθ}, stored as (ln|ρ|, θ) so that every entry is
/// formed directly as e^{n·ln|ρ|}·e^{i n θ} (a relative error of a few ε, no accumulation).
/// The entries are kept as one table for L ≤ [`FULL_TABLE_MAX`], and beyond as two-level
/// tables s_n = hi[n / B]·lo[n mod B] (B a power of two near √L, O(√L) memory) so that no
/// L-long table is streamed from memory.
#[derive(Clone)]
pub(crate) struct Scaling {
    ln_mod: f64,
    arg: f64,
    shift: u32,
    hi: Vec<C>,
    lo: Vec<C>,
}

impl Scaling {
    /// s_n = ρ^n with ln ρ = `ln_mod` + i·`arg`, for n < `len`.
    pub(crate) fn new(ln_mod: f64, arg: f64, len: usize) -> Self {
        // One block (a full table) up to FULL_TABLE_MAX; beyond, 2048 ≤ B ≈ √L.
        let block = if len <= FULL_TABLE_MAX {
            len.next_power_of_two().max(2)
        } else {
            ((len as f64).sqrt() as usize).next_power_of_two().max(2048)
        };
        let mut s = Self {
            ln_mod,
            arg,
            shift: block.trailing_zeros(),
            hi: Vec::new(),
            lo: Vec::new(),
        };
        s.hi = (0..len.div_ceil(block)).map(|a| s.at(a * block)).collect();
        s.lo = (0..block).map(|b| s.at(b)).collect();
        s
    }

    /// s_m = ρ^m, formed directly.
    fn at(&self, m: usize) -> C {
        let m = m as f64;
        C::from_polar((m * self.ln_mod).exp(), m * self.arg)
    }

    /// dst = s ⊙ src; whether some src_k may be non-finite.
    fn mul_to(&self, dst: &mut [C], src: &[C]) -> bool {
        pw::tw_mul_to(dst, src, &self.hi, &self.lo, self.shift)
    }

    /// y = s ⊙ y.
    fn mul_assign(&self, y: &mut [C]) {
        pw::tw_mul_assign(y, &self.hi, &self.lo, self.shift)
    }

    /// y += s ⊙ t.
    fn mul_add(&self, y: &mut [C], t: &[C]) {
        pw::tw_mul_add(y, t, &self.hi, &self.lo, self.shift)
    }
}

/// Where a product's result goes.
pub(crate) enum Dest<'a> {
    /// Into the work buffer itself (length L).
    Work,
    /// y = result[..y.len()].
    Store(&'a mut [C]),
    /// y += result[..y.len()].
    Add(&'a mut [C]),
}

/// One spectral product of length L (see the module docs).
#[derive(Clone)]
pub(crate) struct SpectralProduct {
    w: Vec<C>,
    pre: Option<Scaling>,
    post: Option<Scaling>,
    first: Arc<dyn Fft<f64>>,
    second: Arc<dyn Fft<f64>>,
}

impl SpectralProduct {
    /// y = S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x)) with F_σ in direction `first`, F_τ the other one
    /// (both unnormalised: fold 1/L into w), w in the natural order of F_σ's output.
    pub(crate) fn new(
        w: Vec<C>,
        first: FftDirection,
        pre: Option<Scaling>,
        post: Option<Scaling>,
    ) -> Self {
        let len = w.len();
        Self {
            w,
            pre,
            post,
            first: plan(len, first),
            second: plan(len, first.opposite_direction()),
        }
    }

    /// Length of the scratch [`apply`](Self::apply) needs.
    pub(crate) fn scratch_len(&self) -> usize {
        self.first
            .get_inplace_scratch_len()
            .max(self.second.get_inplace_scratch_len())
    }

    /// The product of `x` (length ≤ L, zero-padded) into `work` (length L) and then `dest`
    /// (length ≤ L for `Store`/`Add`). Returns whether some x_k may be non-finite.
    pub(crate) fn apply(&self, x: &[C], work: &mut [C], dest: Dest<'_>, scratch: &mut [C]) -> bool {
        debug_assert!(x.len() <= self.w.len() && work.len() == self.w.len());
        let nx = x.len();
        let suspect = match &self.pre {
            Some(s) => s.mul_to(&mut work[..nx], x),
            None => pw::copy_to(&mut work[..nx], x),
        };
        work[nx..].fill(C::new(0.0, 0.0));
        self.first.process_with_scratch(work, scratch);
        pw::mul_assign(work, &self.w);
        self.second.process_with_scratch(work, scratch);
        match (dest, &self.post) {
            (Dest::Work, Some(s)) => s.mul_assign(work),
            (Dest::Work, None) => {}
            (Dest::Store(y), Some(s)) => {
                let ny = y.len();
                s.mul_to(y, &work[..ny]);
            }
            (Dest::Store(y), None) => {
                let ny = y.len();
                y.copy_from_slice(&work[..ny]);
            }
            (Dest::Add(y), Some(s)) => {
                let ny = y.len();
                s.mul_add(y, &work[..ny]);
            }
            (Dest::Add(y), None) => {
                let ny = y.len();
                y.iter_mut().zip(&work[..ny]).for_each(|(y, t)| *y += t);
            }
        }
        suspect
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// y = S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x)) by O(L²) sums.
    fn reference(
        x: &[C],
        w: &[C],
        first: FftDirection,
        pre: (f64, f64),
        post: (f64, f64),
    ) -> Vec<C> {
        let len = w.len();
        let s = |d: FftDirection| {
            if d == FftDirection::Forward {
                -1.0
            } else {
                1.0
            }
        };
        let dft = |v: &[C], sg: f64| -> Vec<C> {
            (0..len)
                .map(|k| {
                    v.iter()
                        .enumerate()
                        .map(|(n, z)| {
                            z * C::from_polar(
                                1.0,
                                sg * 2.0 * PI * ((n * k) % len) as f64 / len as f64,
                            )
                        })
                        .sum()
                })
                .collect()
        };
        let geo = |(l, a): (f64, f64), n: usize| C::from_polar((n as f64 * l).exp(), n as f64 * a);
        let xin: Vec<C> = (0..len)
            .map(|n| x.get(n).copied().unwrap_or_default() * geo(pre, n))
            .collect();
        let mid: Vec<C> = dft(&xin, s(first))
            .iter()
            .zip(w)
            .map(|(a, b)| a * b)
            .collect();
        dft(&mid, -s(first))
            .iter()
            .enumerate()
            .map(|(n, z)| z * geo(post, n))
            .collect()
    }

    fn vec(len: usize, seed: f64) -> Vec<C> {
        (0..len)
            .map(|k| {
                C::new(
                    (seed * k as f64 + 0.3).sin(),
                    (seed * 1.7 * k as f64 - 0.2).cos(),
                )
            })
            .collect()
    }

    fn rel(a: &[C], b: &[C]) -> f64 {
        let d: f64 = a.iter().zip(b).map(|(a, b)| (a - b).norm_sqr()).sum();
        let n: f64 = b.iter().map(|b| b.norm_sqr()).sum();
        (d / n).sqrt()
    }

    /// Against the O(L²) sums, for every destination, with and without scalings, with zero
    /// padding and truncation. Tolerance 1e-13: the FFT error is a few ε·log₂L and the sums
    /// add ε·√L (L ≤ 90 here).
    #[test]
    fn direct_matches_the_sums() {
        for &(len, nx, ny) in &[(64, 64, 64), (90, 50, 45)] {
            let w = vec(len, 0.37);
            let x = vec(nx, 1.3);
            for first in [FftDirection::Forward, FftDirection::Inverse] {
                for (pre, post) in [((0.0, 0.0), (0.0, 0.0)), ((-0.01, -0.03), (0.01, 0.03))] {
                    let scal = |(l, a): (f64, f64)| {
                        (l != 0.0 || a != 0.0).then(|| Scaling::new(l, a, len))
                    };
                    let want = reference(&x, &w, first, pre, post);
                    let p = SpectralProduct::new(w.clone(), first, scal(pre), scal(post));
                    let mut s = vec![C::default(); p.scratch_len()];
                    let mut work = vec![C::default(); len];
                    let mut y = vec![C::new(1.0, -1.0); ny];
                    p.apply(&x, &mut work, Dest::Store(&mut y), &mut s);
                    assert!(
                        rel(&y, &want[..ny]) < 1e-13,
                        "store {len} {first:?} {pre:?}"
                    );
                    let mut z = y.clone();
                    p.apply(&x, &mut work, Dest::Add(&mut z), &mut s);
                    let twice: Vec<C> = want[..ny].iter().map(|v| v * 2.0).collect();
                    assert!(rel(&z, &twice) < 1e-13, "add {len} {first:?} {pre:?}");
                    if nx == len {
                        p.apply(&x, &mut work, Dest::Work, &mut s);
                        assert!(rel(&work, &want) < 1e-13, "work");
                    }
                }
            }
        }
    }
}
