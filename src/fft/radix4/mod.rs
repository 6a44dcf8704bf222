//! The radix-4 form of a spectral product ([`Radix4`]): four products of length L/4, with the
//! scalings and the first butterfly stage of each FFT fused into one pass on each side.
//!
//! Let L = 4M, σ the direction of the first transform, τ = −σ, ω_σ = e^{σ2πi/L}, and
//! S_in(k) = ρ^k, S_out(n) = ρ'^n (ρ = 1 or ρ' = 1 when a scaling is absent). Write
//! k = k' + pM and j = 4r + q (k' < M; p, q < 4). Then ω_σ^{jk} = e^{σ2πi rk'/M}·ω_σ^{qk'}·(σi)^{qp},
//! because ω_σ^{4r·pM} = 1 and ω_σ^{q·pM} = (σi)^{qp}; so
//!
//! ```text
//! (F_σ(S_in ⊙ x))_{4r+q} = (F_σ,M u_q)_r,   u_q(k') = (ρω_σ^q)^{k'} · Σ_p ρ^{pM} (σi)^{qp} x_{k'+pM},
//! ```
//!
//! with F_σ,M the length-M transform. In the same way, with V_q the length-M transform F_τ,M of
//! the spectrum's entries 4r + q (r < M) times w,
//!
//! ```text
//! y_{n'+pM} = ρ'^{pM} · Σ_q (τi)^{qp} (ρ'ω_τ^q)^{n'} V_q(n').
//! ```
//!
//! A product is then three steps: the input pass (scale each x_{k'+pM} by ρ^{pM}, a length-4
//! DFT across p, the twist (ρω_σ^q)^{k'}), for each q the length-M pair with its share of w in
//! the middle (tfhe-fft's unordered plans, w stored in their order), and the output pass (the
//! twist (ρ'ω_τ^q)^{n'}, a length-4 DFT across q, the factor ρ'^{pM}). Each pass costs more
//! than the scaling pass it replaces, but the four quarter-length pairs save more against one
//! full-length pair: each fits L2 while it runs, and one radix-4 stage of every FFT is done in
//! the passes. (In algebra this is the Chinese remainder theorem for
//! z^L − λ = ∏_q (z^M − i^q λ^{1/4}): a λ-circulant is similar to four λ^{1/4}i^q-circulants.)
//!
//! The twists are two-level tables ([`Powers`]), every entry formed directly from its
//! exact angle 2π(q·k' mod L)/L and ρ^{k'} in polar form, like the scalings.
//!
//! One level is kept: splitting the four products again, or a radix-8 form, costs more in the
//! passes than the shorter FFTs save.
//!
//! From [`PARALLEL_MIN`] the form is parallel by construction (see `super::parallel` for
//! when it splits): each pass is split into contiguous ranges of k' (whole blocks of the twist
//! tables), each on its own thread, and the four quarter-length pairs run two by two, each
//! with its own region of the scratch. Every entry is computed as in the serial product, and
//! the four blocks' squared norms are added in the order q = 0…3, so the result is
//! bit-identical whatever the number of threads.

use super::form::{Dest, Form};
use super::parallel::{self, Shared, PARALLEL_MIN};
use super::plans::unordered;
use super::scaling::Scaling;
use super::unordered::Unordered;
use crate::pointwise::{self, Powers};
use num_complex::Complex64 as C;
use rayon::prelude::*;
use rustfft::FftDirection;
use std::f64::consts::PI;
use std::sync::Arc;

/// One side of a [`Radix4`] product: the twists t_q(k') = (ρω^q)^{k'} (k' < M), the factors
/// ρ^{pM} (p = 1, 2, 3) and the sign s of the length-4 DFT's (s·i)^{qp}.
///
/// The twists are two-level tables (t = hi·lo, B ≈ √M, at most 512), not full tables: full
/// tables (4M entries a side) cost 2N more complex entries per operator and were no faster.
#[derive(Clone)]
struct Side {
    twist: [Powers; 4],
    factor: [C; 3],
    positive: bool,
}

impl Side {
    /// The side of a pass in direction `sign` (σ or τ) with scaling `s` (None: ρ = 1), for
    /// L = 4m.
    fn new(s: Option<&Scaling>, m: usize, sign: f64) -> Self {
        let len = 4 * m;
        // B ≈ √M, at most 512: the four lo tables (16·B bytes each) and hi stay in L1.
        let block = ((m as f64).sqrt() as usize)
            .next_power_of_two()
            .clamp(4, 512);
        let twist = [0, 1, 2, 3].map(|q| {
            // (ρω^q)^{k'} = |ρ^{k'}|·e^{i(arg ρ^{k'} ± 2π(q·k' mod L)/L)}
            let entry = |k: usize| {
                let turns = ((q * k) % len) as f64 / len as f64;
                let (l, a) = s.map_or((0.0, 0.0), |s| s.polar(k));
                C::from_polar(l.exp(), sign * 2.0 * PI * turns + a)
            };
            let lo: Vec<C> = (0..block).map(entry).collect();
            Powers::new((0..m / block).map(|a| entry(a * block)).collect(), &lo)
        });
        let factor = [1, 2, 3].map(|p| s.map_or(C::new(1.0, 0.0), |s| s.at(p * m)));
        Self {
            twist,
            factor,
            positive: sign > 0.0,
        }
    }
}

/// A spectral product of length L = 4M in the radix-4 form (see the module docs).
#[derive(Clone)]
pub(super) struct Radix4 {
    m: usize,
    fft: Arc<Unordered>,
    /// Block q (entries qM … qM + M − 1): w_{4r+q} (r < M) in the order of `fft`'s spectrum
    /// ([`Unordered::spectrum_order`]).
    w: Vec<C>,
    pre: Side,
    post: Side,
}

impl Radix4 {
    /// The radix-4 form of the product with multiplier `w` (natural order of F_σ's output,
    /// length L), if L is a power of two and L/4 has an unordered plan.
    pub(super) fn new(
        w: &[C],
        first: FftDirection,
        pre: Option<&Scaling>,
        post: Option<&Scaling>,
    ) -> Option<Self> {
        let len = w.len();
        if !len.is_power_of_two() {
            return None;
        }
        let m = len / 4;
        let fft = unordered(m)?;
        let sigma = match first {
            FftDirection::Forward => -1.0,
            FftDirection::Inverse => 1.0,
        };
        let mut wp = Vec::with_capacity(len);
        for q in 0..4 {
            wp.extend(fft.spectrum_order(first, |r| w[4 * r + q]));
        }
        Some(Self {
            m,
            pre: Side::new(pre, m, sigma),
            post: Side::new(post, m, -sigma),
            fft,
            w: wp,
        })
    }
}

impl Radix4 {
    /// [`Form::apply`], split over the rayon pool when `par` (see the module docs).
    fn run(&self, x: &[C], work: &mut [C], dest: Dest<'_>, scratch: &mut [C], par: bool) -> f64 {
        let (m, len) = (self.m, 4 * self.m);
        assert!(work.len() == len && x.len() <= len);
        assert!(!par || scratch.len() >= 4 * self.fft.scratch_len());
        if x.len() == len {
            pass_in(Operands::Separate(work, x), m, &self.pre, par);
        } else {
            work[..x.len()].copy_from_slice(x);
            work[x.len()..].fill(C::new(0.0, 0.0));
            pass_in(Operands::InPlace(work), m, &self.pre, par);
        }
        // The four blocks hold the spectrum of S_in ⊙ x, so their squared norms sum to
        // L·‖S_in ⊙ x‖² (Parseval); it is taken in the w pass, in L2, not in the input pass.
        // A non-finite x_k makes every u_q(k mod M) non-finite (nonzero coefficients, and
        // ±∞/NaN never turn finite under + and ×), and the transform spreads it through the
        // whole block, so it makes the sum non-finite.
        let mut norms = [0.0; 4];
        self.blocks(work, &self.w, scratch, &mut norms, par);
        // In the order q = 0…3 whichever threads computed them: the same bits as serially.
        let mut q = 0.0;
        for v in norms {
            q += v;
        }
        match dest {
            Dest::Work => pass_out(Operands::InPlace(work), m, &self.post, false, par),
            Dest::Store(y) if y.len() == len => {
                pass_out(Operands::Separate(y, work), m, &self.post, false, par)
            }
            Dest::Add(y) if y.len() == len => {
                pass_out(Operands::Separate(y, work), m, &self.post, true, par)
            }
            Dest::Store(y) => {
                pass_out(Operands::InPlace(work), m, &self.post, false, par);
                y.copy_from_slice(&work[..y.len()]);
            }
            Dest::Add(y) => {
                pass_out(Operands::InPlace(work), m, &self.post, false, par);
                let ny = y.len();
                y.iter_mut().zip(&work[..ny]).for_each(|(y, t)| *y += t);
            }
        }
        q / len as f64
    }

    /// The quarter-length pairs of the blocks of `work` (as many as `norms`), with their
    /// shares of w, each norm into its slot; split in halves over the pool when `par`, each
    /// half with its own regions of `scratch` (one per block).
    fn blocks(&self, work: &mut [C], w: &[C], scratch: &mut [C], norms: &mut [f64], par: bool) {
        let (m, s) = (self.m, self.fft.scratch_len());
        if !par || norms.len() == 1 {
            let scratch = &mut scratch[..s];
            let blocks = work.chunks_exact_mut(m).zip(w.chunks_exact(m));
            for ((block, w), q) in blocks.zip(norms.iter_mut()) {
                self.fft.fwd(block, scratch);
                *q = pointwise::mul_assign(block, w);
                self.fft.inv(block, scratch);
            }
            return;
        }
        let h = norms.len() / 2;
        let (wa, wb) = work.split_at_mut(h * m);
        let (va, vb) = w.split_at(h * m);
        let (sa, sb) = scratch.split_at_mut(h * s);
        let (qa, qb) = norms.split_at_mut(h);
        rayon::join(
            || self.blocks(wa, va, sa, qa, true),
            || self.blocks(wb, vb, sb, qb, true),
        );
    }
}

impl Form for Radix4 {
    /// The FFT's scratch, four times from [`PARALLEL_MIN`] (one region per block, for the
    /// split product), so the length does not depend on the pool.
    fn scratch_len(&self) -> usize {
        let s = self.fft.scratch_len();
        if 4 * self.m >= PARALLEL_MIN {
            4 * s
        } else {
            s
        }
    }

    fn apply(&self, x: &[C], work: &mut [C], dest: Dest<'_>, scratch: &mut [C]) -> f64 {
        if parallel::splits(4 * self.m) {
            parallel::on_pool(|| self.run(x, work, dest, scratch, true))
        } else {
            self.run(x, work, dest, scratch, false)
        }
    }
}

/// Where a pass reads and writes (4M entries each).
enum Operands<'a> {
    /// dst, src.
    Separate(&'a mut [C], &'a [C]),
    InPlace(&'a mut [C]),
}

impl Operands<'_> {
    /// (dst, src) pointers, equal for `InPlace`.
    fn ptrs(&mut self, len: usize) -> (*mut C, *const C) {
        match self {
            Operands::Separate(d, s) => {
                assert!(d.len() == len && s.len() == len);
                (d.as_mut_ptr(), s.as_ptr())
            }
            Operands::InPlace(b) => {
                assert!(b.len() == len);
                let p = b.as_mut_ptr();
                (p, p as *const C)
            }
        }
    }
}

/// The ranges of k' a pass runs: all of 0..m serially, or `parallel::chunks` contiguous
/// ranges of whole twist blocks on the pool when `par`. `f(k0, k1)` must touch only the
/// entries k' + jM with k' in k0..k1 (j < 4), so that the ranges touch disjoint entries.
fn split_pass(m: usize, side: &Side, par: bool, f: impl Fn(usize, usize) + Sync) {
    let unit = 1usize << side.twist[0].shift;
    if !par {
        return f(0, m);
    }
    let n = parallel::chunks(m, unit);
    let chunk = m / n;
    (0..n)
        .into_par_iter()
        .for_each(|i| f(i * chunk, (i + 1) * chunk));
}

/// The input pass: dst_{qM+k'} = t_q(k')·Σ_p c_p(s·i)^{qp} src_{k'+pM} (c_0 = 1).
fn pass_in(mut io: Operands<'_>, m: usize, side: &Side, par: bool) {
    let (d, s) = io.ptrs(4 * m);
    let (d, s) = (Shared(d), Shared(s as *mut C));
    split_pass(m, side, par, |k0, k1| {
        let (d, s) = (d.get(), s.get() as *const C);
        #[cfg(target_arch = "x86_64")]
        if crate::simd::avx2() {
            // SAFETY: AVX2 and FMA were detected; d and s address 4m entries each and are
            // equal or disjoint (borrowed apart); m, k0 and k1 are multiples of the tables'
            // block (powers of two, split_pass); the ranges of concurrent calls touch
            // disjoint entries k' + jM.
            return unsafe { avx::pass_in_range(d, s, m, side, k0, k1) };
        }
        // SAFETY: as above; each group reads its four entries before it writes them.
        unsafe { portable::pass_in_range(d, s, m, side, k0, k1) }
    });
}

/// The output pass: dst_{k'+pM} (+)= c_p·Σ_q (s·i)^{qp} t_q(k') src_{qM+k'}.
fn pass_out(mut io: Operands<'_>, m: usize, side: &Side, add: bool, par: bool) {
    let (d, s) = io.ptrs(4 * m);
    let (d, s) = (Shared(d), Shared(s as *mut C));
    split_pass(m, side, par, |k0, k1| {
        let (d, s) = (d.get(), s.get() as *const C);
        #[cfg(target_arch = "x86_64")]
        if crate::simd::avx2() {
            // SAFETY: as in pass_in.
            return unsafe { avx::pass_out_range(d, s, m, side, add, k0, k1) };
        }
        // SAFETY: as in pass_in.
        unsafe { portable::pass_out_range(d, s, m, side, add, k0, k1) }
    });
}

mod portable {
    use super::{Side, C};

    /// Σ_p (s·i)^{qp} x_p for q < 4.
    #[inline(always)]
    pub(super) fn dft4(x: [C; 4], positive: bool) -> [C; 4] {
        let (a, b, c, d) = (x[0] + x[2], x[0] - x[2], x[1] + x[3], x[1] - x[3]);
        let id = C::new(-d.im, d.re);
        let (u1, u3) = if positive {
            (b + id, b - id)
        } else {
            (b - id, b + id)
        };
        [a + c, u1, a - c, u3]
    }

    /// Caller: see [`super::pass_in`].
    #[cfg(test)]
    pub(super) unsafe fn pass_in(d: *mut C, s: *const C, m: usize, side: &Side) {
        pass_in_range(d, s, m, side, 0, m)
    }

    /// The input pass for k' in k0..k1. Caller: see [`super::pass_in`].
    pub(super) unsafe fn pass_in_range(
        d: *mut C,
        s: *const C,
        m: usize,
        side: &Side,
        k0: usize,
        k1: usize,
    ) {
        for k in k0..k1 {
            let mut x = [C::new(0.0, 0.0); 4];
            for (p, x) in x.iter_mut().enumerate() {
                *x = *s.add(k + p * m);
                if p > 0 {
                    *x *= side.factor[p - 1];
                }
            }
            for (q, u) in dft4(x, side.positive).into_iter().enumerate() {
                *d.add(k + q * m) = u * side.twist[q].at(k);
            }
        }
    }

    /// Caller: see [`super::pass_out`].
    #[cfg(test)]
    pub(super) unsafe fn pass_out(d: *mut C, s: *const C, m: usize, side: &Side, add: bool) {
        pass_out_range(d, s, m, side, add, 0, m)
    }

    /// The output pass for k' in k0..k1. Caller: see [`super::pass_out`].
    pub(super) unsafe fn pass_out_range(
        d: *mut C,
        s: *const C,
        m: usize,
        side: &Side,
        add: bool,
        k0: usize,
        k1: usize,
    ) {
        for k in k0..k1 {
            let mut z = [C::new(0.0, 0.0); 4];
            for (q, z) in z.iter_mut().enumerate() {
                *z = *s.add(k + q * m) * side.twist[q].at(k);
            }
            for (p, y) in dft4(z, side.positive).into_iter().enumerate() {
                let y = if p > 0 { y * side.factor[p - 1] } else { y };
                let at = d.add(k + p * m);
                *at = if add { *at + y } else { y };
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx {
    //! Four k' at a time, each group of four complex values held split, (re, im) of entries
    //! (0, 2, 1, 3) after one unpack of two registers: the order of the split lo tables.
    use super::{Side, C};
    use std::arch::x86_64::*;

    /// Four complex values held split: their real parts, their imaginary parts.
    #[derive(Clone, Copy)]
    struct Split(__m256d, __m256d);

    #[inline(always)]
    unsafe fn load(p: *const C) -> __m256d {
        _mm256_loadu_pd(p as *const f64)
    }

    #[inline(always)]
    unsafe fn store(p: *mut C, v: __m256d) {
        _mm256_storeu_pd(p as *mut f64, v)
    }

    #[inline(always)]
    unsafe fn split(a: __m256d, b: __m256d) -> Split {
        Split(_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b))
    }

    #[inline(always)]
    unsafe fn join(v: Split) -> (__m256d, __m256d) {
        (_mm256_unpacklo_pd(v.0, v.1), _mm256_unpackhi_pd(v.0, v.1))
    }

    #[inline(always)]
    unsafe fn splat(z: C) -> Split {
        Split(_mm256_set1_pd(z.re), _mm256_set1_pd(z.im))
    }

    #[inline(always)]
    unsafe fn mul(a: Split, b: Split) -> Split {
        Split(
            _mm256_fmsub_pd(a.0, b.0, _mm256_mul_pd(a.1, b.1)),
            _mm256_fmadd_pd(a.0, b.1, _mm256_mul_pd(a.1, b.0)),
        )
    }

    #[inline(always)]
    unsafe fn add(a: Split, b: Split) -> Split {
        Split(_mm256_add_pd(a.0, b.0), _mm256_add_pd(a.1, b.1))
    }

    #[inline(always)]
    unsafe fn sub(a: Split, b: Split) -> Split {
        Split(_mm256_sub_pd(a.0, b.0), _mm256_sub_pd(a.1, b.1))
    }

    /// b + i·d and b − i·d.
    #[inline(always)]
    unsafe fn add_sub_i(b: Split, d: Split) -> (Split, Split) {
        (
            Split(_mm256_sub_pd(b.0, d.1), _mm256_add_pd(b.1, d.0)),
            Split(_mm256_add_pd(b.0, d.1), _mm256_sub_pd(b.1, d.0)),
        )
    }

    /// Σ_p (s·i)^{qp} x_p for q < 4.
    #[inline(always)]
    unsafe fn dft4(x: [Split; 4], positive: bool) -> [Split; 4] {
        let (a, b, c, d) = (
            add(x[0], x[2]),
            sub(x[0], x[2]),
            add(x[1], x[3]),
            sub(x[1], x[3]),
        );
        let (plus, minus) = add_sub_i(b, d);
        if positive {
            [add(a, c), plus, sub(a, c), minus]
        } else {
            [add(a, c), minus, sub(a, c), plus]
        }
    }

    /// The twists t_q(k) for k = k0 + j … k0 + j + 3 of block `a` (hi_q[a] in `h`).
    #[inline(always)]
    unsafe fn twists(side: &Side, h: &[Split; 4], j: usize) -> [Split; 4] {
        let mut t = [Split(_mm256_setzero_pd(), _mm256_setzero_pd()); 4];
        for ((t, g), h) in t.iter_mut().zip(&side.twist).zip(h) {
            let lo = Split(
                _mm256_loadu_pd(g.lo_re.as_ptr().add(j)),
                _mm256_loadu_pd(g.lo_im.as_ptr().add(j)),
            );
            *t = mul(*h, lo);
        }
        t
    }

    #[inline(always)]
    unsafe fn his(side: &Side, a: usize) -> [Split; 4] {
        let mut h = [Split(_mm256_setzero_pd(), _mm256_setzero_pd()); 4];
        for (h, g) in h.iter_mut().zip(&side.twist) {
            *h = splat(g.hi[a]);
        }
        h
    }

    /// The factors ρ^{pM}, p = 1, 2, 3.
    #[inline(always)]
    unsafe fn factors(side: &Side) -> [Split; 3] {
        let mut c = [Split(_mm256_setzero_pd(), _mm256_setzero_pd()); 3];
        for (c, f) in c.iter_mut().zip(&side.factor) {
            *c = splat(*f);
        }
        c
    }

    /// Caller: AVX2+FMA present; see [`super::pass_in`].
    #[cfg(test)]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn pass_in(d: *mut C, s: *const C, m: usize, side: &Side) {
        pass_in_range(d, s, m, side, 0, m)
    }

    /// The input pass for k' in k0..k1 (multiples of the tables' block). Caller: AVX2+FMA
    /// present; see [`super::pass_in`].
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn pass_in_range(
        d: *mut C,
        s: *const C,
        m: usize,
        side: &Side,
        k0: usize,
        k1: usize,
    ) {
        let shift = side.twist[0].shift;
        let c = factors(side);
        for a in k0 >> shift..k1 >> shift {
            let h = his(side, a);
            for j in (0..1usize << shift).step_by(4) {
                let k = (a << shift) + j;
                let mut x = [splat(C::new(0.0, 0.0)); 4];
                for p in 0..4 {
                    x[p] = split(load(s.add(k + p * m)), load(s.add(k + p * m + 2)));
                    if p > 0 {
                        x[p] = mul(x[p], c[p - 1]);
                    }
                }
                let u = dft4(x, side.positive);
                let t = twists(side, &h, j);
                for q in 0..4 {
                    let (y0, y1) = join(mul(u[q], t[q]));
                    store(d.add(k + q * m), y0);
                    store(d.add(k + q * m + 2), y1);
                }
            }
        }
    }

    /// Caller: AVX2+FMA present; see [`super::pass_out`].
    #[cfg(test)]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn pass_out(d: *mut C, s: *const C, m: usize, side: &Side, add_to: bool) {
        pass_out_range(d, s, m, side, add_to, 0, m)
    }

    /// The output pass for k' in k0..k1 (multiples of the tables' block). Caller: AVX2+FMA
    /// present; see [`super::pass_out`].
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn pass_out_range(
        d: *mut C,
        s: *const C,
        m: usize,
        side: &Side,
        add_to: bool,
        k0: usize,
        k1: usize,
    ) {
        let shift = side.twist[0].shift;
        let c = factors(side);
        for a in k0 >> shift..k1 >> shift {
            let h = his(side, a);
            for j in (0..1usize << shift).step_by(4) {
                let k = (a << shift) + j;
                let t = twists(side, &h, j);
                let mut z = [splat(C::new(0.0, 0.0)); 4];
                for q in 0..4 {
                    let v = split(load(s.add(k + q * m)), load(s.add(k + q * m + 2)));
                    z[q] = mul(v, t[q]);
                }
                let y = dft4(z, side.positive);
                for p in 0..4 {
                    let v = if p > 0 { mul(y[p], c[p - 1]) } else { y[p] };
                    let (mut y0, mut y1) = join(v);
                    let at = d.add(k + p * m);
                    if add_to {
                        y0 = _mm256_add_pd(load(at), y0);
                        y1 = _mm256_add_pd(load(at.add(2)), y1);
                    }
                    store(at, y0);
                    store(at.add(2), y1);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
