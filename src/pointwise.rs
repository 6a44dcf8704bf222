//! Pointwise passes over complex vectors, vectorised with AVX2 + FMA when the CPU has them
//! (the `avx` functions are called only after `is_x86_feature_detected!`), with portable
//! fallbacks. The `bool` results flag a possibly non-finite input: each pass accumulates
//! a_k·0, which is 0 for finite a_k and NaN for ±∞/NaN.

use num_complex::Complex64 as C;

#[inline]
fn simd() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// dst = a ⊙ b; whether some a_k may be non-finite.
pub(crate) fn mul_to(dst: &mut [C], a: &[C], b: &[C]) -> bool {
    assert!(a.len() == dst.len() && b.len() >= dst.len());
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::mul_to(dst, a, b) };
    }
    let mut acc = 0.0;
    for ((d, a), b) in dst.iter_mut().zip(a).zip(b) {
        acc += a.re * 0.0 + a.im * 0.0;
        *d = a * b;
    }
    acc.is_nan()
}

/// y ⊙= w; whether some y_k (before) may be non-finite.
pub(crate) fn mul_assign(y: &mut [C], w: &[C]) -> bool {
    assert!(w.len() >= y.len());
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::mul_assign(y, w) };
    }
    let mut acc = 0.0;
    for (y, w) in y.iter_mut().zip(w) {
        acc += y.re * 0.0 + y.im * 0.0;
        *y *= w;
    }
    acc.is_nan()
}

/// y += t ⊙ w.
pub(crate) fn mul_add(y: &mut [C], t: &[C], w: &[C]) {
    assert!(t.len() == y.len() && w.len() >= y.len());
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::mul_add(y, t, w) };
    }
    for ((y, t), w) in y.iter_mut().zip(t).zip(w) {
        *y += t * w;
    }
}

/// dst = src; whether some src_k may be non-finite.
pub(crate) fn copy_to(dst: &mut [C], src: &[C]) -> bool {
    assert!(dst.len() == src.len());
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::copy_to(dst, src) };
    }
    dst.copy_from_slice(src);
    any_nonfinite(src)
}

/// Whether some a_k may be non-finite.
pub(crate) fn any_nonfinite(a: &[C]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected.
        return unsafe { avx::any_nonfinite(a) };
    }
    let mut acc = 0.0;
    for a in a {
        acc += a.re * 0.0 + a.im * 0.0;
    }
    acc.is_nan()
}

/// dst_k = src_k·hi\[k >> shift\]·lo\[k mod 2^shift\]; whether some src_k may be non-finite.
///
/// The two-level tables of these `tw_` passes are those of a geometric sequence r^k
/// (hi\[a\] = r^{a·2^shift}, lo\[b\] = r^b), so hi\[0\] = 1, which a single-block table relies
/// on (it is applied as lo alone).
pub(crate) fn tw_mul_to(dst: &mut [C], src: &[C], hi: &[C], lo: &[C], shift: u32) -> bool {
    let b = 1usize << shift;
    assert!(src.len() == dst.len() && lo.len() == b && hi.len() * b >= dst.len());
    if hi.len() == 1 {
        return mul_to(dst, src, lo); // hi[0] = γ⁰ = 1 exactly
    }
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::tw_mul_to(dst, src, hi, lo, shift) };
    }
    let mut acc = 0.0;
    for ((dc, sc), h) in dst.chunks_mut(b).zip(src.chunks(b)).zip(hi) {
        for ((d, s), l) in dc.iter_mut().zip(sc).zip(lo) {
            acc += s.re * 0.0 + s.im * 0.0;
            *d = s * (h * l);
        }
    }
    acc.is_nan()
}

/// copy = src and dst_k = src_k·hi\[k >> shift\]·lo\[k mod 2^shift\] in one pass; whether some
/// src_k may be non-finite.
pub(crate) fn copy_and_tw_mul_to(
    copy: &mut [C],
    dst: &mut [C],
    src: &[C],
    hi: &[C],
    lo: &[C],
    shift: u32,
) -> bool {
    let b = 1usize << shift;
    assert!(src.len() == dst.len() && copy.len() == src.len());
    assert!(lo.len() == b && hi.len() * b >= dst.len());
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::copy_and_tw_mul_to(copy, dst, src, hi, lo, shift) };
    }
    copy.copy_from_slice(src);
    tw_mul_to(dst, src, hi, lo, shift)
}

/// y_k ·= hi\[k >> shift\]·lo\[k mod 2^shift\].
pub(crate) fn tw_mul_assign(y: &mut [C], hi: &[C], lo: &[C], shift: u32) {
    let b = 1usize << shift;
    assert!(lo.len() == b && hi.len() * b >= y.len());
    if hi.len() == 1 {
        mul_assign(y, lo);
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::tw_mul_assign(y, hi, lo, shift) };
    }
    for (yc, h) in y.chunks_mut(b).zip(hi) {
        for (y, l) in yc.iter_mut().zip(lo) {
            *y *= h * l;
        }
    }
}

/// y_k += t_k·hi\[k >> shift\]·lo\[k mod 2^shift\].
pub(crate) fn tw_mul_add(y: &mut [C], t: &[C], hi: &[C], lo: &[C], shift: u32) {
    let b = 1usize << shift;
    assert!(t.len() == y.len() && lo.len() == b && hi.len() * b >= y.len());
    if hi.len() == 1 {
        mul_add(y, t, lo);
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if simd() {
        // SAFETY: AVX2 and FMA were detected; lengths are checked above.
        return unsafe { avx::tw_mul_add(y, t, hi, lo, shift) };
    }
    for ((yc, tc), h) in y.chunks_mut(b).zip(t.chunks(b)).zip(hi) {
        for ((y, t), l) in yc.iter_mut().zip(tc).zip(lo) {
            *y += t * (h * l);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use super::C;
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

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn is_nan(acc: __m256d) -> bool {
        _mm256_movemask_pd(_mm256_cmp_pd(acc, acc, _CMP_UNORD_Q)) != 0
    }

    /// Visits a_k for k < n, two elements at a time through `fv` (given the pair and its
    /// index) and the odd tail through `fs`, with the finiteness check of a fused in; whether
    /// some a_k may be non-finite. Caller: AVX2+FMA present, n elements readable at `a`.
    #[inline(always)]
    unsafe fn scan_checked(
        a: *const C,
        n: usize,
        mut fv: impl FnMut(__m256d, usize),
        mut fs: impl FnMut(C, usize),
    ) -> bool {
        let zero = _mm256_setzero_pd();
        let (mut acc0, mut acc1) = (zero, zero);
        let mut k = 0;
        while k + 4 <= n {
            let a0 = load(a.add(k));
            let a1 = load(a.add(k + 2));
            acc0 = _mm256_fmadd_pd(a0, zero, acc0);
            acc1 = _mm256_fmadd_pd(a1, zero, acc1);
            fv(a0, k);
            fv(a1, k + 2);
            k += 4;
        }
        let mut bad = is_nan(_mm256_add_pd(acc0, acc1));
        while k < n {
            let v = *a.add(k);
            bad |= !(v.re.is_finite() && v.im.is_finite());
            fs(v, k);
            k += 1;
        }
        bad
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
    ) -> bool {
        scan_checked(
            a,
            n,
            |v, k| store(d.add(k), fv(v, k)),
            |v, k| *d.add(k) = fs(v, k),
        )
    }

    /// d_k = f(a_k) for k < n, two elements at a time and the odd tail, without the
    /// finiteness check. `d` may equal `a`, and `fv`/`fs` may read d_k before it is written.
    #[inline(always)]
    unsafe fn map(
        d: *mut C,
        a: *const C,
        n: usize,
        fv: impl Fn(__m256d, usize) -> __m256d,
        fs: impl Fn(C, usize) -> C,
    ) {
        let mut k = 0;
        while k + 2 <= n {
            store(d.add(k), fv(load(a.add(k)), k));
            k += 2;
        }
        if k < n {
            *d.add(k) = fs(*a.add(k), k);
        }
    }

    /// Calls `f(k0, m, hv, h)` for each block of a two-level table over n entries: entries
    /// k0 … k0 + m − 1 share hi = h (`hv` its splat), and entry k0 + j uses lo\[j\].
    #[inline(always)]
    unsafe fn blocks(n: usize, hi: &[C], shift: u32, mut f: impl FnMut(usize, usize, __m256d, C)) {
        let b = 1usize << shift;
        for (a, &h) in hi.iter().enumerate() {
            let k0 = a << shift;
            if k0 >= n {
                break;
            }
            f(k0, b.min(n - k0), splat(h), h);
        }
    }

    /// d_k = a_k·b_k for k < n (see [`map_checked`]); n elements readable at `b`.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn mul_raw(d: *mut C, a: *const C, b: *const C, n: usize) -> bool {
        map_checked(
            d,
            a,
            n,
            |v, k| cmul(v, load(b.add(k))),
            |v, k| v * *b.add(k),
        )
    }

    /// Caller: AVX2+FMA present, a.len() == dst.len() ≤ b.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn mul_to(dst: &mut [C], a: &[C], b: &[C]) -> bool {
        mul_raw(dst.as_mut_ptr(), a.as_ptr(), b.as_ptr(), dst.len())
    }

    /// Caller: AVX2+FMA present, y.len() ≤ w.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn mul_assign(y: &mut [C], w: &[C]) -> bool {
        let p = y.as_mut_ptr();
        mul_raw(p, p, w.as_ptr(), y.len())
    }

    /// Caller: AVX2+FMA present, y.len() == t.len() ≤ w.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn mul_add(y: &mut [C], t: &[C], w: &[C]) {
        let (py, pw) = (y.as_mut_ptr(), w.as_ptr());
        map(
            py,
            t.as_ptr(),
            y.len(),
            |v, k| _mm256_add_pd(load(py.add(k)), cmul(v, load(pw.add(k)))),
            |v, k| *py.add(k) + v * *pw.add(k),
        )
    }

    /// Caller: AVX2+FMA present, dst.len() == src.len().
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn copy_to(dst: &mut [C], src: &[C]) -> bool {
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
    pub(super) unsafe fn any_nonfinite(a: &[C]) -> bool {
        scan_checked(a.as_ptr(), a.len(), |_, _| {}, |_, _| {})
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn splat(z: C) -> __m256d {
        _mm256_setr_pd(z.re, z.im, z.re, z.im)
    }

    // The two-level passes: in block (k0, m, h), s_{k0+j} = h·lo[j].

    /// Caller: AVX2+FMA present, dst.len() == src.len() ≤ hi.len()·2^shift,
    /// lo.len() == 2^shift.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn tw_mul_to(
        dst: &mut [C],
        src: &[C],
        hi: &[C],
        lo: &[C],
        shift: u32,
    ) -> bool {
        let (pd, ps, pl) = (dst.as_mut_ptr(), src.as_ptr(), lo.as_ptr());
        let mut bad = false;
        blocks(dst.len(), hi, shift, |k0, m, hv, h| {
            bad |= map_checked(
                pd.add(k0),
                ps.add(k0),
                m,
                |v, j| cmul(v, cmul(hv, load(pl.add(j)))),
                |v, j| v * (h * *pl.add(j)),
            );
        });
        bad
    }

    /// Caller: AVX2+FMA present, copy.len() == dst.len() == src.len() ≤ hi.len()·2^shift,
    /// lo.len() == 2^shift.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn copy_and_tw_mul_to(
        copy: &mut [C],
        dst: &mut [C],
        src: &[C],
        hi: &[C],
        lo: &[C],
        shift: u32,
    ) -> bool {
        let (pc, pd, ps, pl) = (
            copy.as_mut_ptr(),
            dst.as_mut_ptr(),
            src.as_ptr(),
            lo.as_ptr(),
        );
        let mut bad = false;
        blocks(dst.len(), hi, shift, |k0, m, hv, h| {
            let (c, d) = (pc.add(k0), pd.add(k0));
            bad |= scan_checked(
                ps.add(k0),
                m,
                |v, j| {
                    store(c.add(j), v);
                    store(d.add(j), cmul(v, cmul(hv, load(pl.add(j)))));
                },
                |v, j| {
                    *c.add(j) = v;
                    *d.add(j) = v * (h * *pl.add(j));
                },
            );
        });
        bad
    }

    /// Caller: AVX2+FMA present, y.len() ≤ hi.len()·2^shift, lo.len() == 2^shift.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn tw_mul_assign(y: &mut [C], hi: &[C], lo: &[C], shift: u32) {
        let (py, pl) = (y.as_mut_ptr(), lo.as_ptr());
        blocks(y.len(), hi, shift, |k0, m, hv, h| {
            let d = py.add(k0);
            map(
                d,
                d,
                m,
                |v, j| cmul(v, cmul(hv, load(pl.add(j)))),
                |v, j| v * (h * *pl.add(j)),
            );
        });
    }

    /// Caller: AVX2+FMA present, y.len() == t.len() ≤ hi.len()·2^shift, lo.len() == 2^shift.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn tw_mul_add(y: &mut [C], t: &[C], hi: &[C], lo: &[C], shift: u32) {
        let (py, pt, pl) = (y.as_mut_ptr(), t.as_ptr(), lo.as_ptr());
        blocks(y.len(), hi, shift, |k0, m, hv, h| {
            let d = py.add(k0);
            map(
                d,
                pt.add(k0),
                m,
                |v, j| _mm256_add_pd(load(d.add(j)), cmul(v, cmul(hv, load(pl.add(j))))),
                |v, j| *d.add(j) + v * (h * *pl.add(j)),
            );
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize, seed: f64) -> Vec<C> {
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
    /// loops and their tails) and two-level tables of block 4 (many blocks, a partial last one).
    #[test]
    fn passes_match_their_definitions() {
        let shift = 2;
        for n in 0..=40 {
            let (a, b, t) = (data(n, 0.3), data(n.max(1), 1.1), data(n, 2.3));
            let lo = data(4, 0.9);
            let mut hi = data(n.div_ceil(4).max(1), 1.7);
            hi[0] = C::new(1.0, 0.0); // the tables' precondition
            let s = |k: usize| hi[k >> shift] * lo[k & 3];
            let mut d = vec![C::new(9.0, 9.0); n];

            assert!(!mul_to(&mut d, &a, &b));
            close(&d, &(0..n).map(|k| a[k] * b[k]).collect::<Vec<_>>(), 4.0);
            let mut y = a.clone();
            assert!(!mul_assign(&mut y, &b));
            close(&y, &d, 4.0);
            let mut y = t.clone();
            mul_add(&mut y, &a, &b);
            close(
                &y,
                &(0..n).map(|k| t[k] + a[k] * b[k]).collect::<Vec<_>>(),
                8.0,
            );
            assert!(!copy_to(&mut d, &a));
            assert_eq!(d, a);

            let want: Vec<C> = (0..n).map(|k| a[k] * s(k)).collect();
            assert!(!tw_mul_to(&mut d, &a, &hi, &lo, shift));
            close(&d, &want, 16.0);
            let mut y = a.clone();
            tw_mul_assign(&mut y, &hi, &lo, shift);
            close(&y, &want, 16.0);
            let mut y = t.clone();
            tw_mul_add(&mut y, &a, &hi, &lo, shift);
            close(
                &y,
                &(0..n).map(|k| t[k] + want[k]).collect::<Vec<_>>(),
                16.0,
            );
            let mut c = vec![C::new(9.0, 9.0); n];
            assert!(!copy_and_tw_mul_to(&mut c, &mut d, &a, &hi, &lo, shift));
            assert_eq!(c, a);
            close(&d, &want, 16.0);
        }
    }

    /// A non-finite entry is flagged wherever it sits, by every checked pass.
    #[test]
    fn passes_flag_non_finite_inputs() {
        let n = 37;
        let (b, lo, mut hi) = (data(n, 1.1), data(4, 0.9), data(10, 1.7));
        hi[0] = C::new(1.0, 0.0);
        for at in 0..n {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut a = data(n, 0.3);
                a[at] = if at % 2 == 0 {
                    C::new(bad, 0.0)
                } else {
                    C::new(0.5, bad)
                };
                let (mut d, mut c) = (vec![C::default(); n], vec![C::default(); n]);
                assert!(any_nonfinite(&a), "{at}");
                assert!(mul_to(&mut d, &a, &b), "{at}");
                assert!(mul_assign(&mut a.clone(), &b), "{at}");
                assert!(copy_to(&mut d, &a), "{at}");
                assert!(tw_mul_to(&mut d, &a, &hi, &lo, 2), "{at}");
                assert!(copy_and_tw_mul_to(&mut c, &mut d, &a, &hi, &lo, 2), "{at}");
            }
        }
    }
}
