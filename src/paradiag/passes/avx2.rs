//! The AVX2 + FMA forms of the passes (module docs of [`super`]); callers have checked
//! that the CPU has both.

use super::{Span, C, PREFETCH_ROWS};
use std::arch::x86_64::*;

/// a·b for two complex values per register (interleaved re, im).
#[inline]
#[target_feature(enable = "avx2,fma")]
fn cmul(a: __m256d, b: __m256d) -> __m256d {
    let br = _mm256_movedup_pd(b);
    let bi = _mm256_permute_pd(b, 0xF);
    let asw = _mm256_permute_pd(a, 0x5);
    _mm256_fmaddsub_pd(a, br, _mm256_mul_pd(asw, bi))
}

/// A prefetch of the cache lines of `nb` complex values from `p` (a hint: nothing is read).
#[inline]
#[target_feature(enable = "avx2,fma")]
fn prefetch(p: *const f64, nb: usize) {
    let p = p as *const i8;
    for off in (0..nb * 16).step_by(64) {
        _mm_prefetch(p.wrapping_add(off), _MM_HINT_T0);
    }
}

/// [`super::divide`], four entries per step (then two, then one). Caller: AVX2 + FMA present, s.len() ≥ a.len()·v.len(),
/// a not empty.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn divide(v: &mut [C], s: &[C], a: &[C]) {
    let n = v.len();
    let vp = v.as_mut_ptr() as *mut f64;
    let sp = s.as_ptr() as *const f64;
    let conj = _mm256_set_pd(-0.0, 0.0, -0.0, 0.0);
    let splat = |z: C| _mm256_set_pd(z.im, z.re, z.im, z.re);
    // The first four a_j in registers (J is small); any further ones splatted per use.
    let mut first = [_mm256_setzero_pd(); 4];
    for (f, &z) in first.iter_mut().zip(a) {
        *f = splat(z);
    }
    let aj = |j: usize| if j < 4 { first[j] } else { splat(a[j]) };
    let mut k = 0;
    // Four entries per step: one division for the four |den|² (hadd of two registers).
    while k + 4 <= n {
        // SAFETY: k + 4 ≤ n, so entries k…k+3 of v and of every row j of s exist.
        unsafe {
            let mut d0 = cmul(_mm256_loadu_pd(sp.add(2 * k)), aj(0));
            let mut d1 = cmul(_mm256_loadu_pd(sp.add(2 * k + 4)), aj(0));
            for j in 1..a.len() {
                let o = 2 * (j * n + k);
                d0 = _mm256_add_pd(d0, cmul(_mm256_loadu_pd(sp.add(o)), aj(j)));
                d1 = _mm256_add_pd(d1, cmul(_mm256_loadu_pd(sp.add(o + 4)), aj(j)));
            }
            // [|d_k|², |d_{k+2}|², |d_{k+1}|², |d_{k+3}|²]
            let norm = _mm256_hadd_pd(_mm256_mul_pd(d0, d0), _mm256_mul_pd(d1, d1));
            let inv = _mm256_div_pd(_mm256_set1_pd(1.0), norm);
            let r0 = _mm256_xor_pd(_mm256_mul_pd(d0, _mm256_unpacklo_pd(inv, inv)), conj);
            let r1 = _mm256_xor_pd(_mm256_mul_pd(d1, _mm256_unpackhi_pd(inv, inv)), conj);
            let x0 = _mm256_loadu_pd(vp.add(2 * k));
            let x1 = _mm256_loadu_pd(vp.add(2 * k + 4));
            _mm256_storeu_pd(vp.add(2 * k), cmul(x0, r0));
            _mm256_storeu_pd(vp.add(2 * k + 4), cmul(x1, r1));
        }
        k += 4;
    }
    while k + 2 <= n {
        // SAFETY: k + 2 ≤ n, so entries k, k+1 of v and of every row j of s exist.
        unsafe {
            let mut den = cmul(_mm256_loadu_pd(sp.add(2 * k)), aj(0));
            for j in 1..a.len() {
                den = _mm256_add_pd(den, cmul(_mm256_loadu_pd(sp.add(2 * (j * n + k))), aj(j)));
            }
            let sq = _mm256_mul_pd(den, den);
            let norm = _mm256_hadd_pd(sq, sq);
            let inv = _mm256_div_pd(_mm256_set1_pd(1.0), norm);
            let rec = _mm256_xor_pd(_mm256_mul_pd(den, inv), conj);
            let x = _mm256_loadu_pd(vp.add(2 * k));
            _mm256_storeu_pd(vp.add(2 * k), cmul(x, rec));
        }
        k += 2;
    }
    if k < n {
        // The last entry of an odd length: the portable formula.
        let mut den = s[k] * a[0];
        for (j, aj) in a.iter().enumerate().skip(1) {
            den += s[j * n + k] * aj;
        }
        let inv = 1.0 / (den.re * den.re + den.im * den.im);
        v[k] *= C::new(den.re * inv, -den.im * inv);
    }
}

/// [`super::mul_add`], two entries per register. Caller: AVX2 + FMA present, c and x at least
/// as long as acc.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn mul_add(acc: &mut [C], c: &[C], x: &[C]) {
    let n = acc.len();
    let (ap, cp, xp) = (
        acc.as_mut_ptr() as *mut f64,
        c.as_ptr() as *const f64,
        x.as_ptr() as *const f64,
    );
    let mut k = 0;
    while k + 2 <= n {
        // SAFETY: k + 2 ≤ n ≤ the lengths of acc, c and x.
        unsafe {
            let p = cmul(
                _mm256_loadu_pd(cp.add(2 * k)),
                _mm256_loadu_pd(xp.add(2 * k)),
            );
            let a = _mm256_loadu_pd(ap.add(2 * k));
            _mm256_storeu_pd(ap.add(2 * k), _mm256_add_pd(a, p));
        }
        k += 2;
    }
    if k < n {
        acc[k] += c[k] * x[k];
    }
}

/// As [`super::gather`]. Caller: AVX2 + FMA present, and the guarantees of
/// [`super::gather`].
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn gather(src: *const C, s: Span, tile: &mut [C], pre: Option<&[C]>) {
    let (src, t) = (src as *const f64, tile.as_mut_ptr() as *mut f64);
    let (n_x, i0, nb, ld) = (s.n_x, s.i0, s.nb, s.ld);
    let mut n = 0;
    // SAFETY (the whole block): every index stays within rows n, n+1 < N_t of columns
    // i0..i0+nb of src, and within time vectors b < nb (entries n, n+1 < N_t) of tile.
    unsafe {
        while n + 2 <= s.n_t {
            if n + PREFETCH_ROWS + 1 < s.n_t {
                prefetch(src.add(2 * ((n + PREFETCH_ROWS) * n_x + i0)), nb);
                prefetch(src.add(2 * ((n + PREFETCH_ROWS + 1) * n_x + i0)), nb);
            }
            let g = pre.map(|p| _mm256_loadu_pd(p.as_ptr().add(n) as *const f64));
            let r0 = src.add(2 * (n * n_x + i0));
            let r1 = src.add(2 * ((n + 1) * n_x + i0));
            let mut b = 0;
            while b + 2 <= nb {
                let a = _mm256_loadu_pd(r0.add(2 * b));
                let c = _mm256_loadu_pd(r1.add(2 * b));
                let mut lo = _mm256_permute2f128_pd(a, c, 0x20);
                let mut hi = _mm256_permute2f128_pd(a, c, 0x31);
                if let Some(g) = g {
                    lo = cmul(lo, g);
                    hi = cmul(hi, g);
                }
                _mm256_storeu_pd(t.add(2 * (b * ld + n)), lo);
                _mm256_storeu_pd(t.add(2 * ((b + 1) * ld + n)), hi);
                b += 2;
            }
            if b < nb {
                let lo = _mm256_insertf128_pd(
                    _mm256_castpd128_pd256(_mm_loadu_pd(r0.add(2 * b))),
                    _mm_loadu_pd(r1.add(2 * b)),
                    1,
                );
                let lo = match g {
                    Some(g) => cmul(lo, g),
                    None => lo,
                };
                _mm256_storeu_pd(t.add(2 * (b * ld + n)), lo);
            }
            n += 2;
        }
    }
    if n < s.n_t {
        let g = pre.map_or(C::new(1.0, 0.0), |p| p[n]);
        for b in 0..nb {
            // SAFETY: row n < N_t, column i0 + b < N_x.
            let x = unsafe { *(src as *const C).add(n * n_x + i0 + b) };
            tile[b * ld + n] = if pre.is_some() { x * g } else { x };
        }
    }
}

/// As [`super::scatter`]. Caller: AVX2 + FMA present, and the guarantees of
/// [`super::scatter`].
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn scatter(tile: &[C], dst: *mut C, s: Span, post: Option<&[C]>) -> bool {
    let (d, t) = (dst as *mut f64, tile.as_ptr() as *const f64);
    let (n_x, i0, nb, ld) = (s.n_x, s.i0, s.nb, s.ld);
    let zero = _mm256_setzero_pd();
    let mut acc = _mm256_setzero_pd();
    let mut n = 0;
    // SAFETY (the whole block): as in `gather`, for dst.
    unsafe {
        while n + 2 <= s.n_t {
            if n + PREFETCH_ROWS + 1 < s.n_t {
                prefetch(d.add(2 * ((n + PREFETCH_ROWS) * n_x + i0)), nb);
                prefetch(d.add(2 * ((n + PREFETCH_ROWS + 1) * n_x + i0)), nb);
            }
            let g = post.map(|p| _mm256_loadu_pd(p.as_ptr().add(n) as *const f64));
            let r0 = d.add(2 * (n * n_x + i0));
            let r1 = d.add(2 * ((n + 1) * n_x + i0));
            let mut b = 0;
            while b + 2 <= nb {
                let mut x0 = _mm256_loadu_pd(t.add(2 * (b * ld + n)));
                let mut x1 = _mm256_loadu_pd(t.add(2 * ((b + 1) * ld + n)));
                if let Some(g) = g {
                    x0 = cmul(x0, g);
                    x1 = cmul(x1, g);
                }
                acc = _mm256_fmadd_pd(x0, zero, acc);
                acc = _mm256_fmadd_pd(x1, zero, acc);
                _mm256_storeu_pd(r0.add(2 * b), _mm256_permute2f128_pd(x0, x1, 0x20));
                _mm256_storeu_pd(r1.add(2 * b), _mm256_permute2f128_pd(x0, x1, 0x31));
                b += 2;
            }
            if b < nb {
                let mut x0 = _mm256_loadu_pd(t.add(2 * (b * ld + n)));
                if let Some(g) = g {
                    x0 = cmul(x0, g);
                }
                acc = _mm256_fmadd_pd(x0, zero, acc);
                _mm_storeu_pd(r0.add(2 * b), _mm256_castpd256_pd128(x0));
                _mm_storeu_pd(r1.add(2 * b), _mm256_extractf128_pd(x0, 1));
            }
            n += 2;
        }
    }
    let mut finite = _mm256_movemask_pd(_mm256_cmp_pd(acc, acc, _CMP_UNORD_Q)) == 0;
    if n < s.n_t {
        let g = post.map_or(C::new(1.0, 0.0), |p| p[n]);
        for b in 0..nb {
            let v = tile[b * ld + n];
            let v = if post.is_some() { v * g } else { v };
            finite &= v.re.is_finite() && v.im.is_finite();
            // SAFETY: row n < N_t, column i0 + b < N_x.
            unsafe { *dst.add(n * n_x + i0 + b) = v };
        }
    }
    finite
}
