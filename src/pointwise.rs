//! Pointwise passes over complex vectors, vectorised with AVX2 + FMA when the CPU has them
//! (the `avx` functions are called only after `is_x86_feature_detected!`), with portable
//! fallbacks. The checked passes return the squared norm Σ|a_k|² of their input a (one FMA per
//! register, accumulated alongside the pass): it is ∞ or NaN when some a_k is non-finite, and
//! it tells the operator whether a product may have overflowed or underflowed
//! ([`crate::operator`] rescales x then). The vector and portable loops sum in different
//! orders, so these sums agree to rounding only; the passes' results agree bit for bit.
//!
//! Where the CPU has AVX-512F, the passes around the FFTs of a product (the products with w
//! and with the scaling tables, and the checked copy) run four complex values per register
//! instead of two (`avx512`), with the same operations in the same order, so they give the
//! AVX2 passes' results bit for bit wherever those run their vector loops. Measured on the
//! 2-core Xeon (Skylake-SP), interleaved rounds against the AVX2 passes: alone, the scaling
//! pass took 0.64–0.90 of their time at N = 64 (two runs) and 0.75–0.76 at 256 (one run), the
//! product with w 0.67–0.82 and 0.68–0.69; in whole products (`apply_into`, median of 7
//! rounds, one run) λ = −1 took 0.83 at N = 64, 128 and 256, 0.86 at 1024 and 0.89 at 4096,
//! λ = 1 0.87–0.92 at 64–256 and 0.95–0.98 at 1024–16384 (N = 1000, rustfft's lengths: 0.99).

use num_complex::Complex64 as C;

/// Whether the AVX2 + FMA passes can run on this CPU.
#[inline]
pub(crate) fn simd() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether the AVX-512 passes can run on this CPU (AVX-512F, besides AVX2 + FMA).
#[cfg(target_arch = "x86_64")]
#[inline]
fn wide() -> bool {
    simd() && std::arch::is_x86_feature_detected!("avx512f")
}

/// Whether the AVX-512 passes can run with the table `g` (whose blocks they read eight
/// entries at a time).
#[cfg(target_arch = "x86_64")]
#[inline]
fn wide_for(g: &Geometric) -> bool {
    g.lo_re.len() >= 8 && wide()
}

/// y ⊙= w; Σ|y_k|² (before).
pub(crate) fn mul_assign(y: &mut [C], w: &[C]) -> f64 {
    assert!(w.len() >= y.len());
    #[cfg(target_arch = "x86_64")]
    if wide() {
        // SAFETY: AVX-512F was detected; lengths are checked above.
        return unsafe { avx512::mul_assign(y, w) };
    }
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::mul_assign(y, w) };
    }
    let mut acc = 0.0;
    for (y, w) in y.iter_mut().zip(w) {
        acc += y.norm_sqr();
        *y *= w;
    }
    acc
}

/// dst = src; Σ|src_k|².
pub(crate) fn copy_to(dst: &mut [C], src: &[C]) -> f64 {
    assert!(dst.len() == src.len());
    #[cfg(target_arch = "x86_64")]
    if wide() {
        // SAFETY: AVX-512F was detected; lengths are checked above.
        return unsafe { avx512::copy_to(dst, src) };
    }
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::copy_to(dst, src) };
    }
    dst.copy_from_slice(src);
    norm_sqr(src)
}

/// Σ|a_k|².
pub(crate) fn norm_sqr(a: &[C]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected.
        return unsafe { avx::norm_sqr(a) };
    }
    a.iter().map(|a| a.norm_sqr()).sum()
}

/// The two-level table of a geometric sequence r^k (k < hi.len()·B, B = 2^shift a power of
/// two ≥ 4): r^k = hi\[k >> shift\]·lo\[k mod B\], with hi\[a\] = r^{a·B} and lo\[b\] = r^b
/// formed directly by the caller (no recurrence), O(hi.len() + B) memory.
///
/// lo is stored split into real and imaginary parts, each group of four in the order 0, 2, 1, 3:
/// the order in which the AVX passes hold four complex values in two registers after one
/// in-lane unpack (re of (0, 2, 1, 3) and im of (0, 2, 1, 3)), so a product with the table needs
/// no shuffle of the table and two per four values of the data, against three per two with
/// interleaved tables. Measured on the 2-core EPYC, one D pass x_k·hi·lo at N = 2^16:
/// 69 µs split against 94 µs interleaved (a copy takes 33 µs).
#[derive(Clone)]
pub(crate) struct Geometric {
    pub(crate) hi: Vec<C>,
    pub(crate) lo_re: Vec<f64>,
    pub(crate) lo_im: Vec<f64>,
    pub(crate) shift: u32,
}

/// Where lo\[j\] is stored: groups of four in the order 0, 2, 1, 3.
#[inline(always)]
fn slot(j: usize) -> usize {
    (j & !3) | ((j & 1) << 1) | ((j >> 1) & 1)
}

impl Geometric {
    /// From hi\[a\] = r^{a·B} and lo\[b\] = r^b (B = lo.len()). hi\[0\] = r⁰ = 1 is
    /// required (a single-block table is applied as lo alone).
    pub(crate) fn new(hi: Vec<C>, lo: &[C]) -> Self {
        let b = lo.len();
        assert!(b.is_power_of_two() && b >= 4 && !hi.is_empty());
        debug_assert!(hi[0] == C::new(1.0, 0.0));
        let (mut lo_re, mut lo_im) = (vec![0.0; b], vec![0.0; b]);
        for (j, l) in lo.iter().enumerate() {
            lo_re[slot(j)] = l.re;
            lo_im[slot(j)] = l.im;
        }
        Self {
            hi,
            lo_re,
            lo_im,
            shift: b.trailing_zeros(),
        }
    }

    /// How many entries the table covers (hi.len()·B).
    pub(crate) fn len(&self) -> usize {
        self.hi.len() << self.shift
    }

    /// lo\[j\].
    #[inline(always)]
    fn lo(&self, j: usize) -> C {
        C::new(self.lo_re[slot(j)], self.lo_im[slot(j)])
    }

    /// r^k = hi\[k >> shift\]·lo\[k mod B\], as the passes form it.
    #[inline(always)]
    pub(crate) fn at(&self, k: usize) -> C {
        let l = self.lo(k & ((1 << self.shift) - 1));
        if self.hi.len() == 1 {
            l
        } else {
            self.hi[k >> self.shift] * l
        }
    }
}

/// dst_k = src_k·r^k for the table `g`; Σ|src_k|².
pub(crate) fn tw_mul_to(dst: &mut [C], src: &[C], g: &Geometric) -> f64 {
    assert!(src.len() == dst.len() && g.len() >= dst.len());
    #[cfg(target_arch = "x86_64")]
    if wide_for(g) {
        // SAFETY: AVX-512F was detected and g's blocks hold ≥ 8 entries; lengths are checked
        // above.
        return unsafe { avx512::tw_mul_to(dst, src, g) };
    }
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::tw_mul_to(dst, src, g) };
    }
    let mut acc = 0.0;
    for (k, (d, s)) in dst.iter_mut().zip(src).enumerate() {
        acc += s.norm_sqr();
        *d = s * g.at(k);
    }
    acc
}

/// copy = src and dst_k = src_k·r^k in one pass; Σ|src_k|².
pub(crate) fn copy_and_tw_mul_to(copy: &mut [C], dst: &mut [C], src: &[C], g: &Geometric) -> f64 {
    assert!(src.len() == dst.len() && copy.len() == src.len() && g.len() >= dst.len());
    #[cfg(target_arch = "x86_64")]
    if wide_for(g) {
        // SAFETY: AVX-512F was detected and g's blocks hold ≥ 8 entries; lengths are checked
        // above.
        return unsafe { avx512::copy_and_tw_mul_to(copy, dst, src, g) };
    }
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::copy_and_tw_mul_to(copy, dst, src, g) };
    }
    copy.copy_from_slice(src);
    tw_mul_to(dst, src, g)
}

/// y_k ·= r^k.
pub(crate) fn tw_mul_assign(y: &mut [C], g: &Geometric) {
    assert!(g.len() >= y.len());
    #[cfg(target_arch = "x86_64")]
    if wide_for(g) {
        // SAFETY: AVX-512F was detected and g's blocks hold ≥ 8 entries; lengths are checked
        // above.
        return unsafe { avx512::tw_mul_assign(y, g) };
    }
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::tw_mul_assign(y, g) };
    }
    for (k, y) in y.iter_mut().enumerate() {
        *y *= g.at(k);
    }
}

/// y_k += t_k·r^k.
pub(crate) fn tw_mul_add(y: &mut [C], t: &[C], g: &Geometric) {
    assert!(t.len() == y.len() && g.len() >= y.len());
    #[cfg(target_arch = "x86_64")]
    if wide_for(g) {
        // SAFETY: AVX-512F was detected and g's blocks hold ≥ 8 entries; lengths are checked
        // above.
        return unsafe { avx512::tw_mul_add(y, t, g) };
    }
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::tw_mul_add(y, t, g) };
    }
    for (k, (y, t)) in y.iter_mut().zip(t).enumerate() {
        *y += t * g.at(k);
    }
}

/// dst\[j·stride\] = p·src\[j\] for j < src.len() (p = None: a plain copy): a row written
/// into a column of a tile.
pub(crate) fn to_strided(dst: &mut [C], stride: usize, src: &[C], p: Option<C>) {
    assert!(src.is_empty() || (src.len() - 1) * stride < dst.len());
    match p {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: AVX2 and FMA were detected; bounds are checked above.
        Some(p) if simd() && stride > 0 => unsafe { avx::to_strided(dst, stride, src, p) },
        Some(p) => (0..src.len()).for_each(|j| dst[j * stride] = p * src[j]),
        None => {
            let d = dst.as_mut_ptr();
            // SAFETY: j·stride < dst.len() for j < src.len(), checked above.
            src.iter()
                .enumerate()
                .for_each(|(j, v)| unsafe { *d.add(j * stride) = *v });
        }
    }
}

/// dst\[j\] = p·src\[j·stride\] for j < dst.len(), or dst\[j\] += p·src\[j·stride\] if `add`
/// (p = None: ·1): a column of a tile written into a row.
pub(crate) fn from_strided(dst: &mut [C], src: &[C], stride: usize, p: Option<C>, add: bool) {
    assert!(dst.is_empty() || (dst.len() - 1) * stride < src.len());
    match p {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: AVX2 and FMA were detected; bounds are checked above.
        Some(p) if simd() && stride > 0 => unsafe { avx::from_strided(dst, src, stride, p, add) },
        Some(p) if add => (0..dst.len()).for_each(|j| dst[j] += p * src[j * stride]),
        Some(p) => (0..dst.len()).for_each(|j| dst[j] = p * src[j * stride]),
        None => {
            let s = src.as_ptr();
            // SAFETY: j·stride < src.len() for j < dst.len(), checked above.
            let at = |j: usize| unsafe { *s.add(j * stride) };
            if add {
                dst.iter_mut().enumerate().for_each(|(j, d)| *d += at(j));
            } else {
                dst.iter_mut().enumerate().for_each(|(j, d)| *d = at(j));
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{Geometric, C};
    use std::arch::x86_64::*;

    /// Two complex products (a0·b0, a1·b1) of interleaved (re, im) pairs.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn cmul(a: __m256d, b: __m256d) -> __m256d {
        let ar = _mm256_movedup_pd(a); // (a.re, a.re)
        let ai = _mm256_permute_pd(a, 0b1111); // (a.im, a.im)
        let bs = _mm256_permute_pd(b, 0b0101); // (b.im, b.re)
        _mm256_fmaddsub_pd(ar, b, _mm256_mul_pd(ai, bs))
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn load(p: *const C) -> __m256d {
        _mm256_loadu_pd(p as *const f64)
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn store(p: *mut C, v: __m256d) {
        _mm256_storeu_pd(p as *mut f64, v)
    }

    /// The sum of the four lanes.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn sum(acc: __m256d) -> f64 {
        let s = _mm_add_pd(_mm256_castpd256_pd128(acc), _mm256_extractf128_pd(acc, 1));
        _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
    }

    /// Visits a_k for k < n, two elements at a time through `fv` (given the pair and its
    /// index) and the odd tail through `fs`, with Σ|a_k|² accumulated alongside (returned).
    /// Caller: AVX2+FMA present, n elements readable at `a`.
    #[inline(always)]
    unsafe fn scan_checked(
        a: *const C,
        n: usize,
        mut fv: impl FnMut(__m256d, usize),
        mut fs: impl FnMut(C, usize),
    ) -> f64 {
        let zero = _mm256_setzero_pd();
        let (mut acc0, mut acc1) = (zero, zero);
        let mut k = 0;
        while k + 4 <= n {
            let a0 = load(a.add(k));
            let a1 = load(a.add(k + 2));
            acc0 = _mm256_fmadd_pd(a0, a0, acc0);
            acc1 = _mm256_fmadd_pd(a1, a1, acc1);
            fv(a0, k);
            fv(a1, k + 2);
            k += 4;
        }
        let mut total = sum(_mm256_add_pd(acc0, acc1));
        while k < n {
            let v = *a.add(k);
            total += v.norm_sqr();
            fs(v, k);
            k += 1;
        }
        total
    }

    /// d_k = f(a_k) for k < n (see [`scan_checked`]). `d` may equal `a` (each element is
    /// read before it is written). Caller: as for `scan_checked`, n elements writable at `d`.
    #[inline(always)]
    unsafe fn map_checked(
        d: *mut C,
        a: *const C,
        n: usize,
        fv: impl Fn(__m256d, usize) -> __m256d,
        fs: impl Fn(C, usize) -> C,
    ) -> f64 {
        scan_checked(
            a,
            n,
            |v, k| store(d.add(k), fv(v, k)),
            |v, k| *d.add(k) = fs(v, k),
        )
    }

    /// d_k = a_k·b_k for k < n (see [`map_checked`]); n elements readable at `b`.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn mul_raw(d: *mut C, a: *const C, b: *const C, n: usize) -> f64 {
        map_checked(
            d,
            a,
            n,
            |v, k| cmul(v, load(b.add(k))),
            |v, k| v * *b.add(k),
        )
    }

    /// Caller: AVX2+FMA present, y.len() ≤ w.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn mul_assign(y: &mut [C], w: &[C]) -> f64 {
        let p = y.as_mut_ptr();
        mul_raw(p, p, w.as_ptr(), y.len())
    }

    /// Caller: AVX2+FMA present, dst.len() == src.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn copy_to(dst: &mut [C], src: &[C]) -> f64 {
        map_checked(
            dst.as_mut_ptr(),
            src.as_ptr(),
            dst.len(),
            |v, _| v,
            |v, _| v,
        )
    }

    /// Caller: AVX2+FMA present.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn norm_sqr(a: &[C]) -> f64 {
        scan_checked(a.as_ptr(), a.len(), |_, _| {}, |_, _| {})
    }

    // The two-level passes. Four values at a time are held split, (re, im) of entries
    // (0, 2, 1, 3) after one unpack of two registers, the order of the split lo table.

    /// Visits s_k = src_k for k < n with y_k = s_k·r^k: groups of four (within a block) through
    /// `fv(k, s0, s1, y0, y1)` (entries k, k+1 in s0/y0 and k+2, k+3 in s1/y1), the rest
    /// through `fs(k, s_k, y_k)`, with Σ|s_k|² accumulated alongside (returned). Caller:
    /// AVX2+FMA present, n ≤ g.len() elements readable at `src`.
    #[inline(always)]
    unsafe fn tw_scan(
        src: *const C,
        n: usize,
        g: &Geometric,
        fv: impl FnMut(usize, __m256d, __m256d, __m256d, __m256d),
        fs: impl FnMut(usize, C, C),
    ) -> f64 {
        // A single block (hi = [1]) is lo alone.
        if g.hi.len() == 1 {
            tw_scan_blocks::<false>(src, n, g, fv, fs)
        } else {
            tw_scan_blocks::<true>(src, n, g, fv, fs)
        }
    }

    #[inline(always)]
    unsafe fn tw_scan_blocks<const HI: bool>(
        src: *const C,
        n: usize,
        g: &Geometric,
        mut fv: impl FnMut(usize, __m256d, __m256d, __m256d, __m256d),
        mut fs: impl FnMut(usize, C, C),
    ) -> f64 {
        let (pr, pi) = (g.lo_re.as_ptr(), g.lo_im.as_ptr());
        let (mut acc0, mut acc1) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        let mut tail = 0.0;
        for (a, &h) in g.hi.iter().enumerate() {
            let k0 = a << g.shift;
            if k0 >= n {
                break;
            }
            let m = (1usize << g.shift).min(n - k0);
            let (hr, hi) = (_mm256_set1_pd(h.re), _mm256_set1_pd(h.im));
            let mut j = 0;
            while j + 4 <= m {
                let k = k0 + j;
                let (s0, s1) = (load(src.add(k)), load(src.add(k + 2)));
                acc0 = _mm256_fmadd_pd(s0, s0, acc0);
                acc1 = _mm256_fmadd_pd(s1, s1, acc1);
                let (mut tr, mut ti) = (_mm256_loadu_pd(pr.add(j)), _mm256_loadu_pd(pi.add(j)));
                if HI {
                    (tr, ti) = (
                        _mm256_fmsub_pd(tr, hr, _mm256_mul_pd(ti, hi)),
                        _mm256_fmadd_pd(tr, hi, _mm256_mul_pd(ti, hr)),
                    );
                }
                let (sr, si) = (_mm256_unpacklo_pd(s0, s1), _mm256_unpackhi_pd(s0, s1));
                let yr = _mm256_fmsub_pd(sr, tr, _mm256_mul_pd(si, ti));
                let yi = _mm256_fmadd_pd(sr, ti, _mm256_mul_pd(si, tr));
                fv(
                    k,
                    s0,
                    s1,
                    _mm256_unpacklo_pd(yr, yi),
                    _mm256_unpackhi_pd(yr, yi),
                );
                j += 4;
            }
            while j < m {
                let s = *src.add(k0 + j);
                tail += s.norm_sqr();
                let t = if HI { h * g.lo(j) } else { g.lo(j) };
                fs(k0 + j, s, s * t);
                j += 1;
            }
        }
        sum(_mm256_add_pd(acc0, acc1)) + tail
    }

    /// d_k = s_k·r^k for k < n (see [`tw_scan`]); `d` may equal `s`, n elements writable at `d`.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn tw_mul_raw(d: *mut C, s: *const C, n: usize, g: &Geometric) -> f64 {
        tw_scan(
            s,
            n,
            g,
            |k, _, _, y0, y1| {
                store(d.add(k), y0);
                store(d.add(k + 2), y1);
            },
            |k, _, y| *d.add(k) = y,
        )
    }

    /// Caller: AVX2+FMA present, dst.len() == src.len() ≤ g.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn tw_mul_to(dst: &mut [C], src: &[C], g: &Geometric) -> f64 {
        tw_mul_raw(dst.as_mut_ptr(), src.as_ptr(), dst.len(), g)
    }

    /// Caller: AVX2+FMA present, copy.len() == dst.len() == src.len() ≤ g.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn copy_and_tw_mul_to(
        copy: &mut [C],
        dst: &mut [C],
        src: &[C],
        g: &Geometric,
    ) -> f64 {
        let (c, d) = (copy.as_mut_ptr(), dst.as_mut_ptr());
        tw_scan(
            src.as_ptr(),
            dst.len(),
            g,
            |k, s0, s1, y0, y1| {
                store(c.add(k), s0);
                store(c.add(k + 2), s1);
                store(d.add(k), y0);
                store(d.add(k + 2), y1);
            },
            |k, s, y| {
                *c.add(k) = s;
                *d.add(k) = y;
            },
        )
    }

    /// Caller: AVX2+FMA present, y.len() ≤ g.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn tw_mul_assign(y: &mut [C], g: &Geometric) {
        let p = y.as_mut_ptr();
        tw_mul_raw(p, p, y.len(), g);
    }

    /// Caller: AVX2+FMA present, y.len() == t.len() ≤ g.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn tw_mul_add(y: &mut [C], t: &[C], g: &Geometric) {
        let d = y.as_mut_ptr();
        tw_scan(
            t.as_ptr(),
            y.len(),
            g,
            |k, _, _, y0, y1| {
                store(d.add(k), _mm256_add_pd(load(d.add(k)), y0));
                store(d.add(k + 2), _mm256_add_pd(load(d.add(k + 2)), y1));
            },
            |k, _, y| *d.add(k) += y,
        );
    }

    /// Caller: AVX2+FMA present, stride > 0, (src.len() − 1)·stride < dst.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn to_strided(dst: &mut [C], stride: usize, src: &[C], p: C) {
        let (d, pv) = (dst.as_mut_ptr() as *mut f64, splat(p));
        let mut j = 0;
        while j + 2 <= src.len() {
            let v = cmul(pv, load(src.as_ptr().add(j)));
            _mm_storeu_pd(d.add(2 * j * stride), _mm256_castpd256_pd128(v));
            _mm_storeu_pd(d.add(2 * (j + 1) * stride), _mm256_extractf128_pd(v, 1));
            j += 2;
        }
        if j < src.len() {
            *dst.as_mut_ptr().add(j * stride) = p * src[j];
        }
    }

    /// Caller: AVX2+FMA present, stride > 0, (dst.len() − 1)·stride < src.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn from_strided(dst: &mut [C], src: &[C], stride: usize, p: C, add: bool) {
        let (d, s, pv) = (dst.as_mut_ptr(), src.as_ptr() as *const f64, splat(p));
        let mut j = 0;
        while j + 2 <= dst.len() {
            let lo = _mm_loadu_pd(s.add(2 * j * stride));
            let hi = _mm_loadu_pd(s.add(2 * (j + 1) * stride));
            let mut v = cmul(pv, _mm256_insertf128_pd(_mm256_castpd128_pd256(lo), hi, 1));
            if add {
                v = _mm256_add_pd(load(d.add(j)), v);
            }
            store(d.add(j), v);
            j += 2;
        }
        if j < dst.len() {
            let v = p * *src.as_ptr().add(j * stride);
            *d.add(j) = if add { *d.add(j) + v } else { v };
        }
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn splat(z: C) -> __m256d {
        _mm256_setr_pd(z.re, z.im, z.re, z.im)
    }
}

/// The AVX-512 passes (see the module docs): [`avx`]'s bodies four complex values per
/// register, with masked loads and stores for the tails.
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Geometric, C};
    use std::arch::x86_64::*;

    /// All eight doubles of a register.
    const FULL: __mmask8 = 0xff;

    /// The doubles of the first min(n, 4) complex values of a register.
    #[inline(always)]
    fn mask(n: usize) -> __mmask8 {
        ((1u32 << (2 * n.min(4))) - 1) as __mmask8
    }

    /// Four complex values at `p`, the ones outside `m` read as 0 (and not accessed).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn load(p: *const C, m: __mmask8) -> __m512d {
        _mm512_maskz_loadu_pd(m, p as *const f64)
    }

    /// The values of `v` inside `m` stored at `p` (the others not accessed).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn store(p: *mut C, v: __m512d, m: __mmask8) {
        _mm512_mask_storeu_pd(p as *mut f64, m, v)
    }

    /// The sum of the eight lanes.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn sum(acc: __m512d) -> f64 {
        _mm512_reduce_add_pd(acc)
    }

    /// Four complex products, as `avx::cmul`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn cmul(a: __m512d, b: __m512d) -> __m512d {
        let ar = _mm512_movedup_pd(a);
        let ai = _mm512_permute_pd::<0b1111_1111>(a);
        let bs = _mm512_permute_pd::<0b0101_0101>(b);
        _mm512_fmaddsub_pd(ar, b, _mm512_mul_pd(ai, bs))
    }

    /// d_k = f(a_k) for k < n, four at a time through `fv(a, k)` (masked in the tail), with
    /// Σ|a_k|² accumulated alongside (returned). `d` may equal `a`. Caller: AVX-512F present,
    /// n elements readable at `a` and writable at `d`.
    #[inline(always)]
    unsafe fn map_checked(
        d: *mut C,
        a: *const C,
        n: usize,
        fv: impl Fn(__m512d, usize, __mmask8) -> __m512d,
    ) -> f64 {
        let zero = _mm512_setzero_pd();
        let (mut acc0, mut acc1) = (zero, zero);
        let mut k = 0;
        while k + 8 <= n {
            let (a0, a1) = (load(a.add(k), FULL), load(a.add(k + 4), FULL));
            acc0 = _mm512_fmadd_pd(a0, a0, acc0);
            acc1 = _mm512_fmadd_pd(a1, a1, acc1);
            store(d.add(k), fv(a0, k, FULL), FULL);
            store(d.add(k + 4), fv(a1, k + 4, FULL), FULL);
            k += 8;
        }
        while k < n {
            let m = mask(n - k);
            let v = load(a.add(k), m);
            acc0 = _mm512_fmadd_pd(v, v, acc0);
            store(d.add(k), fv(v, k, m), m);
            k += 4;
        }
        sum(_mm512_add_pd(acc0, acc1))
    }

    /// Caller: AVX-512F present, y.len() ≤ w.len().
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn mul_assign(y: &mut [C], w: &[C]) -> f64 {
        let (p, b) = (y.as_mut_ptr(), w.as_ptr());
        map_checked(p, p, y.len(), |v, k, m| cmul(v, load(b.add(k), m)))
    }

    /// Caller: AVX-512F present, dst.len() == src.len().
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn copy_to(dst: &mut [C], src: &[C]) -> f64 {
        map_checked(dst.as_mut_ptr(), src.as_ptr(), dst.len(), |v, _, _| v)
    }

    // The two-level passes: eight values at a time, as two registers s0 (entries k … k+3) and
    // s1 (k+4 … k+7), split by one two-source permute each into re and im in the table's
    // order (0, 2, 1, 3, 4, 6, 5, 7), and the products permuted back.

    /// Double indices into (s0, s1) of re and im in the table's order, and of (yr, yi) back to
    /// interleaved entries 0–3 and 4–7.
    const TO_RE: [i64; 8] = [0, 4, 2, 6, 8, 12, 10, 14];
    const TO_IM: [i64; 8] = [1, 5, 3, 7, 9, 13, 11, 15];
    const BACK_LO: [i64; 8] = [0, 8, 2, 10, 1, 9, 3, 11];
    const BACK_HI: [i64; 8] = [4, 12, 6, 14, 5, 13, 7, 15];

    /// As `avx::tw_scan`, eight values at a time: `fv(k, s0, s1, y0, y1, m0, m1)` for the
    /// entries k … k+7 of a block (those outside the masks m0, m1 of s0, s1 are 0 and must
    /// not be stored). Caller: AVX-512F present, g's blocks hold ≥ 8 entries, n ≤ g.len()
    /// elements readable at `src`.
    #[inline(always)]
    unsafe fn tw_scan(
        src: *const C,
        n: usize,
        g: &Geometric,
        fv: impl FnMut(usize, __m512d, __m512d, __m512d, __m512d, __mmask8, __mmask8),
    ) -> f64 {
        if g.hi.len() == 1 {
            tw_scan_blocks::<false>(src, n, g, fv)
        } else {
            tw_scan_blocks::<true>(src, n, g, fv)
        }
    }

    #[inline(always)]
    unsafe fn tw_scan_blocks<const HI: bool>(
        src: *const C,
        n: usize,
        g: &Geometric,
        mut fv: impl FnMut(usize, __m512d, __m512d, __m512d, __m512d, __mmask8, __mmask8),
    ) -> f64 {
        let (pr, pi) = (g.lo_re.as_ptr(), g.lo_im.as_ptr());
        let (to_re, to_im) = (
            _mm512_loadu_epi64(TO_RE.as_ptr()),
            _mm512_loadu_epi64(TO_IM.as_ptr()),
        );
        let (back_lo, back_hi) = (
            _mm512_loadu_epi64(BACK_LO.as_ptr()),
            _mm512_loadu_epi64(BACK_HI.as_ptr()),
        );
        let (mut acc0, mut acc1) = (_mm512_setzero_pd(), _mm512_setzero_pd());
        for (a, &h) in g.hi.iter().enumerate() {
            let k0 = a << g.shift;
            if k0 >= n {
                break;
            }
            let m = (1usize << g.shift).min(n - k0);
            let (hr, hi) = (_mm512_set1_pd(h.re), _mm512_set1_pd(h.im));
            // Entries j … j+7 of the block, masked by (m0, m1). j runs in steps of 8 below
            // m ≤ B, and B is a multiple of 8: the table reads at j … j+7 stay in the block.
            // (A macro, not a closure: a closure is compiled without the caller's target
            // features, and the pass ran 20× slower.)
            macro_rules! step {
                ($j:expr, $m0:expr, $m1:expr) => {{
                    let (j, m0, m1): (usize, __mmask8, __mmask8) = ($j, $m0, $m1);
                    let k = k0 + j;
                    let (s0, s1) = (load(src.add(k), m0), load(src.wrapping_add(k + 4), m1));
                    acc0 = _mm512_fmadd_pd(s0, s0, acc0);
                    acc1 = _mm512_fmadd_pd(s1, s1, acc1);
                    let (mut tr, mut ti) = (_mm512_loadu_pd(pr.add(j)), _mm512_loadu_pd(pi.add(j)));
                    if HI {
                        (tr, ti) = (
                            _mm512_fmsub_pd(tr, hr, _mm512_mul_pd(ti, hi)),
                            _mm512_fmadd_pd(tr, hi, _mm512_mul_pd(ti, hr)),
                        );
                    }
                    let sr = _mm512_permutex2var_pd(s0, to_re, s1);
                    let si = _mm512_permutex2var_pd(s0, to_im, s1);
                    let yr = _mm512_fmsub_pd(sr, tr, _mm512_mul_pd(si, ti));
                    let yi = _mm512_fmadd_pd(sr, ti, _mm512_mul_pd(si, tr));
                    fv(
                        k,
                        s0,
                        s1,
                        _mm512_permutex2var_pd(yr, back_lo, yi),
                        _mm512_permutex2var_pd(yr, back_hi, yi),
                        m0,
                        m1,
                    );
                }};
            }
            let mut j = 0;
            while j + 8 <= m {
                step!(j, FULL, FULL);
                j += 8;
            }
            if j < m {
                step!(j, mask(m - j), mask((m - j).saturating_sub(4)));
            }
        }
        sum(_mm512_add_pd(acc0, acc1))
    }

    /// d_k = s_k·r^k for k < n; `d` may equal `s`, n elements writable at `d`.
    #[target_feature(enable = "avx512f")]
    unsafe fn tw_mul_raw(d: *mut C, s: *const C, n: usize, g: &Geometric) -> f64 {
        tw_scan(s, n, g, |k, _, _, y0, y1, m0, m1| {
            store(d.add(k), y0, m0);
            store(d.wrapping_add(k + 4), y1, m1);
        })
    }

    /// Caller: AVX-512F present, g's blocks hold ≥ 8 entries, dst.len() == src.len() ≤
    /// g.len().
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn tw_mul_to(dst: &mut [C], src: &[C], g: &Geometric) -> f64 {
        tw_mul_raw(dst.as_mut_ptr(), src.as_ptr(), dst.len(), g)
    }

    /// Caller: as for `tw_mul_to`, copy.len() == dst.len().
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn copy_and_tw_mul_to(
        copy: &mut [C],
        dst: &mut [C],
        src: &[C],
        g: &Geometric,
    ) -> f64 {
        let (c, d) = (copy.as_mut_ptr(), dst.as_mut_ptr());
        tw_scan(src.as_ptr(), dst.len(), g, |k, s0, s1, y0, y1, m0, m1| {
            store(c.add(k), s0, m0);
            store(c.wrapping_add(k + 4), s1, m1);
            store(d.add(k), y0, m0);
            store(d.wrapping_add(k + 4), y1, m1);
        })
    }

    /// Caller: AVX-512F present, g's blocks hold ≥ 8 entries, y.len() ≤ g.len().
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn tw_mul_assign(y: &mut [C], g: &Geometric) {
        let p = y.as_mut_ptr();
        tw_mul_raw(p, p, y.len(), g);
    }

    /// Caller: AVX-512F present, g's blocks hold ≥ 8 entries, y.len() == t.len() ≤ g.len().
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn tw_mul_add(y: &mut [C], t: &[C], g: &Geometric) {
        let d = y.as_mut_ptr();
        tw_scan(t.as_ptr(), y.len(), g, |k, _, _, y0, y1, m0, m1| {
            let (p0, p1) = (d.add(k), d.wrapping_add(k + 4));
            store(p0, _mm512_add_pd(load(p0, m0), y0), m0);
            store(p1, _mm512_add_pd(load(p1, m1), y1), m1);
        });
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Deterministic test data of length n.
    pub(crate) fn data(n: usize, seed: f64) -> Vec<C> {
        (0..n)
            .map(|k| {
                C::new(
                    (seed * (k as f64 + 1.0)).sin(),
                    (seed * 0.7 * k as f64).cos(),
                )
            })
            .collect()
    }

    /// Elementwise within 8ε of the scale of the product (the AVX path rounds with FMA, the
    /// reference without: each complex product differs by a few ulps of |a||b|).
    fn close(got: &[C], want: &[C], scale: f64) {
        assert_eq!(got.len(), want.len());
        for (k, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(
                (g - w).norm() <= 8.0 * f64::EPSILON * scale,
                "k={k}: {g} vs {w}"
            );
        }
    }

    /// Every pass against its scalar definition, for every length up to 40 (the 8/4/2-wide
    /// loops and their tails) and two-level tables of blocks 4 and 8 (one and two groups of
    /// four per block, many blocks, a partial last one) and of a single block.
    #[test]
    fn passes_match_their_definitions() {
        for n in 0..=40 {
            let (a, b, t) = (data(n, 0.3), data(n.max(1), 1.1), data(n, 2.3));
            let mut d = vec![C::new(9.0, 9.0); n];

            // The squared norm the checked passes return (summed in another order).
            let sq: f64 = a.iter().map(|z| z.norm_sqr()).sum();
            let norm_ok = |v: f64| assert!((v - sq).abs() <= 1e-14 * sq.max(1.0), "n={n}: {v}");
            let mut y = a.clone();
            norm_ok(mul_assign(&mut y, &b));
            close(&y, &(0..n).map(|k| a[k] * b[k]).collect::<Vec<_>>(), 4.0);
            norm_ok(copy_to(&mut d, &a));
            assert_eq!(d, a);
            norm_ok(norm_sqr(&a));

            let single = n.next_power_of_two().max(4).trailing_zeros();
            for shift in [2, 3, single] {
                let bl = 1usize << shift;
                let lo = data(bl, 0.9);
                let mut hi = data(n.div_ceil(bl).max(1), 1.7);
                hi[0] = C::new(1.0, 0.0); // the tables' precondition
                let g = Geometric::new(hi.clone(), &lo);
                let want: Vec<C> = (0..n)
                    .map(|k| a[k] * (hi[k >> shift] * lo[k % bl]))
                    .collect();
                norm_ok(tw_mul_to(&mut d, &a, &g));
                close(&d, &want, 16.0);
                let mut y = a.clone();
                tw_mul_assign(&mut y, &g);
                close(&y, &want, 16.0);
                let mut y = t.clone();
                tw_mul_add(&mut y, &a, &g);
                close(
                    &y,
                    &(0..n).map(|k| t[k] + want[k]).collect::<Vec<_>>(),
                    16.0,
                );
                let mut c = vec![C::new(9.0, 9.0); n];
                norm_ok(copy_and_tw_mul_to(&mut c, &mut d, &a, &g));
                assert_eq!(c, a);
                close(&d, &want, 16.0);
            }
        }
    }

    /// The strided copies against their definitions: every length up to 12, strides 1 … 5,
    /// with and without a factor, storing and accumulating; nothing outside the strided
    /// positions is written.
    #[test]
    fn strided_copies_match_their_definitions() {
        let p = C::new(0.6, -0.8);
        for n in 0..=12 {
            for stride in 1..=5 {
                let len = if n == 0 { 0 } else { (n - 1) * stride + 1 };
                let (row, col) = (data(n, 0.4), data(len, 1.3));
                for f in [None, Some(p)] {
                    let g = |v: C| f.map_or(v, |p| p * v);
                    let mut d = vec![C::new(9.0, 9.0); len];
                    to_strided(&mut d, stride, &row, f);
                    for (i, v) in d.iter().enumerate() {
                        let want = if i % stride == 0 {
                            g(row[i / stride])
                        } else {
                            C::new(9.0, 9.0)
                        };
                        assert!((v - want).norm() <= 4.0 * f64::EPSILON, "{n} {stride} {i}");
                    }
                    for add in [false, true] {
                        let mut d = data(n, 2.1);
                        from_strided(&mut d, &col, stride, f, add);
                        let base = data(n, 2.1);
                        for (j, v) in d.iter().enumerate() {
                            let t = g(col[j * stride]);
                            let want = if add { base[j] + t } else { t };
                            assert!((v - want).norm() <= 8.0 * f64::EPSILON, "{n} {stride} {j}");
                        }
                    }
                }
            }
        }
    }

    /// A non-finite entry makes every checked pass's squared norm non-finite, wherever it sits.
    #[test]
    fn passes_flag_non_finite_inputs() {
        let n = 37;
        let b = data(n, 1.1);
        let mut hi = data(10, 1.7);
        hi[0] = C::new(1.0, 0.0);
        let tables = [
            Geometric::new(hi.clone(), &data(4, 0.9)),
            Geometric::new(hi[..5].to_vec(), &data(8, 0.9)),
            Geometric::new(vec![C::new(1.0, 0.0)], &data(64, 0.9)),
        ];
        for at in 0..n {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut a = data(n, 0.3);
                a[at] = if at % 2 == 0 {
                    C::new(bad, 0.0)
                } else {
                    C::new(0.5, bad)
                };
                let (mut d, mut c) = (vec![C::default(); n], vec![C::default(); n]);
                let bad = |v: f64| !v.is_finite();
                assert!(bad(norm_sqr(&a)), "{at}");
                assert!(bad(mul_assign(&mut a.clone(), &b)), "{at}");
                assert!(bad(copy_to(&mut d, &a)), "{at}");
                for g in &tables {
                    assert!(bad(tw_mul_to(&mut d, &a, g)), "{at}");
                    assert!(bad(copy_and_tw_mul_to(&mut c, &mut d, &a, g)), "{at}");
                }
            }
        }
    }

    /// Where the CPU has AVX-512F, its passes give the AVX2 passes' results bit for bit on
    /// lengths that are multiples of 4 (which the AVX2 passes run entirely in their vector
    /// loops), for one-block and two-level tables. (Without AVX-512F there is nothing to
    /// compare; `passes_match_their_definitions` covers whichever passes run.)
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn wide_passes_match_the_avx2_passes() {
        if !wide() {
            return;
        }
        for n in (0..=72).step_by(4) {
            let (a, b, t) = (data(n, 0.3), data(n, 1.1), data(n, 2.3));
            // SAFETY (every call below): AVX-512F, AVX2 and FMA were detected; the lengths
            // match and the tables cover n with blocks of ≥ 8 entries.
            unsafe {
                let (mut y1, mut y2) = (a.clone(), a.clone());
                // The squared norms are summed in other orders: equal to rounding.
                let (q1, q2) = (
                    avx512::mul_assign(&mut y1, &b),
                    avx::mul_assign(&mut y2, &b),
                );
                assert!((q1 - q2).abs() <= 1e-14 * q2.max(1.0), "n = {n}");
                assert_eq!(y1, y2, "mul_assign, n = {n}");
                for shift in [3, 4, n.next_power_of_two().max(8).trailing_zeros()] {
                    let mut hi = data(n.div_ceil(1 << shift).max(1), 1.7);
                    hi[0] = C::new(1.0, 0.0);
                    let g = Geometric::new(hi, &data(1 << shift, 0.9));
                    let (mut d1, mut d2) = (vec![C::default(); n], vec![C::default(); n]);
                    avx512::tw_mul_to(&mut d1, &a, &g);
                    avx::tw_mul_to(&mut d2, &a, &g);
                    assert_eq!(d1, d2, "tw_mul_to, n = {n}, shift {shift}");
                    let (mut y1, mut y2) = (t.clone(), t.clone());
                    avx512::tw_mul_add(&mut y1, &a, &g);
                    avx::tw_mul_add(&mut y2, &a, &g);
                    assert_eq!(y1, y2, "tw_mul_add, n = {n}, shift {shift}");
                    let (mut y1, mut y2) = (a.clone(), a.clone());
                    avx512::tw_mul_assign(&mut y1, &g);
                    avx::tw_mul_assign(&mut y2, &g);
                    assert_eq!(y1, y2, "tw_mul_assign, n = {n}, shift {shift}");
                    let mut c = vec![C::default(); n];
                    avx512::copy_and_tw_mul_to(&mut c, &mut d1, &a, &g);
                    assert_eq!((c, &d1), (a.clone(), &d2), "copy_and_tw_mul_to, n = {n}");
                }
            }
        }
    }
}
