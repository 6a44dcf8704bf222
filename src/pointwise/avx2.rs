//! The passes with AVX2 + FMA: two complex values per 256-bit register. Every function is
//! `unsafe`: the caller guarantees the CPU has AVX2 and FMA (and the lengths each states).

use super::{Powers, C};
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
unsafe fn powers_scan(
    src: *const C,
    n: usize,
    g: &Powers,
    fv: impl FnMut(usize, __m256d, __m256d, __m256d, __m256d),
    fs: impl FnMut(usize, C, C),
) -> f64 {
    // A single block (hi = [1]) is lo alone.
    if g.hi.len() == 1 {
        powers_scan_blocks::<false>(src, n, g, fv, fs)
    } else {
        powers_scan_blocks::<true>(src, n, g, fv, fs)
    }
}

#[inline(always)]
unsafe fn powers_scan_blocks<const HI: bool>(
    src: *const C,
    n: usize,
    g: &Powers,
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

/// d_k = s_k·r^k for k < n (see [`powers_scan`]); `d` may equal `s`, n elements writable at `d`.
#[target_feature(enable = "avx2,fma")]
unsafe fn mul_powers_raw(d: *mut C, s: *const C, n: usize, g: &Powers) -> f64 {
    powers_scan(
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
pub(super) unsafe fn mul_powers_to(dst: &mut [C], src: &[C], g: &Powers) -> f64 {
    mul_powers_raw(dst.as_mut_ptr(), src.as_ptr(), dst.len(), g)
}

/// Caller: AVX2+FMA present, copy.len() == dst.len() == src.len() ≤ g.len().
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn copy_and_mul_powers_to(
    copy: &mut [C],
    dst: &mut [C],
    src: &[C],
    g: &Powers,
) -> f64 {
    let (c, d) = (copy.as_mut_ptr(), dst.as_mut_ptr());
    powers_scan(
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
pub(super) unsafe fn mul_powers_assign(y: &mut [C], g: &Powers) {
    let p = y.as_mut_ptr();
    mul_powers_raw(p, p, y.len(), g);
}

/// Caller: AVX2+FMA present, y.len() == t.len() ≤ g.len().
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn mul_powers_add(y: &mut [C], t: &[C], g: &Powers) {
    let d = y.as_mut_ptr();
    powers_scan(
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

/// A factor p and stride > 0 run the vector loop; the plain copy (p = None) and stride 0 are
/// the portable pass. Caller: AVX2+FMA present, (src.len() − 1)·stride < dst.len() if src is
/// not empty.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn to_strided(dst: &mut [C], stride: usize, src: &[C], p: Option<C>) {
    let p = match p {
        Some(p) if stride > 0 => p,
        _ => return super::portable::to_strided(dst, stride, src, p),
    };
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

/// As [`to_strided`] for p and the stride. Caller: AVX2+FMA present,
/// (dst.len() − 1)·stride < src.len() if dst is not empty.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn from_strided(
    dst: &mut [C],
    src: &[C],
    stride: usize,
    p: Option<C>,
    add: bool,
) {
    let p = match p {
        Some(p) if stride > 0 => p,
        _ => return super::portable::from_strided(dst, src, stride, p, add),
    };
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
