//! The passes with AVX-512F: [`avx2`](super::avx2)'s bodies four complex values per register,
//! with masked loads and stores for the tails, the same operations in the same order, so they
//! give the AVX2 passes' results bit for bit wherever those run their vector loops. The
//! products with w and with a table of powers, and the checked copy, have an AVX-512 form
//! (the passes around the FFTs of a product); the squared norm and the strided copies are
//! AVX2's, and so are the products with a table whose blocks hold fewer than
//! [`MIN_BLOCK`] entries. Every function is `unsafe`: the caller guarantees the CPU has
//! AVX-512F, AVX2 and FMA (and the lengths each states).

use super::{Powers, C};
use std::arch::x86_64::*;

pub(super) use super::avx2::{from_strided, norm_sqr, to_strided};

/// The fewest entries a block of a table must hold for the AVX-512 form, which reads them
/// eight at a time.
const MIN_BLOCK: usize = 8;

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

/// Four complex products, as `avx2::cmul`.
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

/// As `avx2::powers_scan`, eight values at a time: `fv(k, s0, s1, y0, y1, m0, m1)` for the
/// entries k … k+7 of a block (those outside the masks m0, m1 of s0, s1 are 0 and must
/// not be stored). Caller: AVX-512F present, g's blocks hold ≥ 8 entries, n ≤ g.len()
/// elements readable at `src`.
#[inline(always)]
unsafe fn powers_scan(
    src: *const C,
    n: usize,
    g: &Powers,
    fv: impl FnMut(usize, __m512d, __m512d, __m512d, __m512d, __mmask8, __mmask8),
) -> f64 {
    if g.hi.len() == 1 {
        powers_scan_blocks::<false>(src, n, g, fv)
    } else {
        powers_scan_blocks::<true>(src, n, g, fv)
    }
}

#[inline(always)]
unsafe fn powers_scan_blocks<const HI: bool>(
    src: *const C,
    n: usize,
    g: &Powers,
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
        // features, which made the pass many times slower.)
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
unsafe fn mul_powers_raw(d: *mut C, s: *const C, n: usize, g: &Powers) -> f64 {
    powers_scan(s, n, g, |k, _, _, y0, y1, m0, m1| {
        store(d.add(k), y0, m0);
        store(d.wrapping_add(k + 4), y1, m1);
    })
}

/// Caller: AVX-512F, AVX2 and FMA present, dst.len() == src.len() ≤ g.len().
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn mul_powers_to(dst: &mut [C], src: &[C], g: &Powers) -> f64 {
    if g.lo_re.len() < MIN_BLOCK {
        return super::avx2::mul_powers_to(dst, src, g);
    }
    mul_powers_raw(dst.as_mut_ptr(), src.as_ptr(), dst.len(), g)
}

/// Caller: as for [`mul_powers_to`], copy.len() == dst.len().
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn copy_and_mul_powers_to(
    copy: &mut [C],
    dst: &mut [C],
    src: &[C],
    g: &Powers,
) -> f64 {
    if g.lo_re.len() < MIN_BLOCK {
        return super::avx2::copy_and_mul_powers_to(copy, dst, src, g);
    }
    let (c, d) = (copy.as_mut_ptr(), dst.as_mut_ptr());
    powers_scan(src.as_ptr(), dst.len(), g, |k, s0, s1, y0, y1, m0, m1| {
        store(c.add(k), s0, m0);
        store(c.wrapping_add(k + 4), s1, m1);
        store(d.add(k), y0, m0);
        store(d.wrapping_add(k + 4), y1, m1);
    })
}

/// Caller: AVX-512F, AVX2 and FMA present, y.len() ≤ g.len().
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn mul_powers_assign(y: &mut [C], g: &Powers) {
    if g.lo_re.len() < MIN_BLOCK {
        return super::avx2::mul_powers_assign(y, g);
    }
    let p = y.as_mut_ptr();
    mul_powers_raw(p, p, y.len(), g);
}

/// Caller: AVX-512F, AVX2 and FMA present, y.len() == t.len() ≤ g.len().
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn mul_powers_add(y: &mut [C], t: &[C], g: &Powers) {
    if g.lo_re.len() < MIN_BLOCK {
        return super::avx2::mul_powers_add(y, t, g);
    }
    let d = y.as_mut_ptr();
    powers_scan(t.as_ptr(), y.len(), g, |k, _, _, y0, y1, m0, m1| {
        let (p0, p1) = (d.add(k), d.wrapping_add(k + 4));
        store(p0, _mm512_add_pd(load(p0, m0), y0), m0);
        store(p1, _mm512_add_pd(load(p1, m1), y1), m1);
    });
}
