//! The direct sums with AVX2 + FMA, vectorised over rows (see the [module docs](super)).

use super::rows;
use num_complex::Complex64 as C;
use std::arch::x86_64::*;

/// See [`super::Taps::sums`]. Caller: AVX2+FMA present, re.len() = im.len() ≥
/// rows(N) + N − 1 with N = x.len(), and z.len() ≥ rows(N) (or z.len() = N, a multiple
/// of four).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn sums(re: &[f64], im: &[f64], x: &[C], rev: bool, conj: bool, z: &mut [C]) {
    let n = x.len();
    let total = rows(n);
    assert!(re.len() >= total + n - 1 && im.len() >= total + n - 1 && z.len() >= total);
    // x'_k at x0 + k·step; the sign bit flipped on its imaginary part and on the sums'.
    let (x0, step) = if rev { (n as isize - 1, -1) } else { (0, 1) };
    let flip = _mm256_set1_pd(if conj { -0.0 } else { 0.0 });
    let a = Args {
        re: re.as_ptr(),
        im: im.as_ptr(),
        x: x.as_ptr().offset(x0),
        step,
        n,
        flip,
        z: z.as_mut_ptr(),
    };
    let mut j0 = 0;
    while j0 < total {
        let groups = ((total - j0) / 4).min(4);
        match groups {
            4 => block::<4>(&a, j0),
            3 => block::<3>(&a, j0),
            2 => block::<2>(&a, j0),
            _ => block::<1>(&a, j0),
        }
        j0 += 4 * groups;
    }
}

struct Args {
    re: *const f64,
    im: *const f64,
    x: *const C,
    step: isize,
    n: usize,
    flip: __m256d,
    z: *mut C,
}

/// Rows j0 … j0 + 4G − 1: G groups of four rows, their real and imaginary sums in
/// registers; stored interleaved (one unpack and one lane permute per pair of entries).
#[inline(always)]
unsafe fn block<const G: usize>(a: &Args, j0: usize) {
    let n = a.n;
    let mut sr = [_mm256_setzero_pd(); G];
    let mut si = [_mm256_setzero_pd(); G];
    for k in 0..n {
        let v = a.x.offset(k as isize * a.step);
        let br = _mm256_broadcast_sd(&(*v).re);
        let bi = _mm256_xor_pd(_mm256_broadcast_sd(&(*v).im), a.flip);
        // Row j reads t at j − k + N − 1 ≤ j0 + 4G − 1 + N − 1 < rows(N) + N − 1.
        let base = j0 + n - 1 - k;
        for g in 0..G {
            let tr = _mm256_loadu_pd(a.re.add(base + 4 * g));
            let ti = _mm256_loadu_pd(a.im.add(base + 4 * g));
            sr[g] = _mm256_fnmadd_pd(ti, bi, _mm256_fmadd_pd(tr, br, sr[g]));
            si[g] = _mm256_fmadd_pd(ti, br, _mm256_fmadd_pd(tr, bi, si[g]));
        }
    }
    for g in 0..G {
        let im = _mm256_xor_pd(si[g], a.flip);
        // (r0 i0 r2 i2), (r1 i1 r3 i3) → (r0 i0 r1 i1), (r2 i2 r3 i3).
        let (lo, hi) = (_mm256_unpacklo_pd(sr[g], im), _mm256_unpackhi_pd(sr[g], im));
        let p = a.z.add(j0 + 4 * g) as *mut f64;
        _mm256_storeu_pd(p, _mm256_permute2f128_pd::<0x20>(lo, hi));
        _mm256_storeu_pd(p.add(4), _mm256_permute2f128_pd::<0x31>(lo, hi));
    }
}
