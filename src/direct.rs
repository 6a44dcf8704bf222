//! The direct O(N²) product for small N, the operator's kernel for N ≤
//! [`DIRECT_MAX`](crate::operator::DIRECT_MAX) (and up to
//! [`DIRECT_CONVOLUTION_MAX`](crate::operator::DIRECT_CONVOLUTION_MAX) in place of the
//! convolution kernel).
//!
//! Φ is Toeplitz in (j, k): Φ[j, k] = c(j − k) with c(d) = m_{−d} for d ≤ 0 and λ·m_{N−d} for
//! d > 0, so y_j = Σ_k c(j − k)·x_k. The 2N − 1 values of c are stored once, reversed, as
//! t_i = c(i − (N − 1)) split into real and imaginary parts, so that for a fixed k the values
//! needed by four consecutive rows j, …, j + 3 are the four consecutive t_{j−k+N−1}, ….
//! The AVX2/FMA kernel is vectorised over rows: up to 16 rows at a time keep their sums in
//! registers while k runs over the input, one broadcast of x_k serving all of them, so it
//! needs no horizontal sums, and shuffles only to store the sums. Each row is summed in order
//! k = 0, 1, …, N − 1, with an FMA per real product pair; the portable loop sums in the same
//! order with separate multiplies and adds.

use num_complex::Complex64 as C;

/// Rows rounded up to a multiple of four (the kernel computes whole groups of four).
fn rows(n: usize) -> usize {
    n.div_ceil(4) * 4
}

/// The reversed Toeplitz symbol t_i = c(i − (N − 1)) of Φ, zero-padded to the length the
/// kernel reads (the rows of the last group of four beyond N read up to index
/// rows(N) + N − 2).
#[derive(Clone)]
pub(crate) struct Taps {
    n: usize,
    re: Vec<f64>,
    im: Vec<f64>,
}

impl Taps {
    /// The symbol of the λ-circulant with first row `row` (N ≥ 1; O(N) memory, O(N²) work
    /// per product, so meant for small N).
    pub(crate) fn new(row: &[C], lambda: C) -> Self {
        let n = row.len();
        assert!(n >= 1);
        let len = rows(n) + n - 1;
        let (mut re, mut im) = (vec![0.0; len], vec![0.0; len]);
        for i in 0..2 * n - 1 {
            // d = i − (N − 1): m_{−d} = m_{N−1−i} for d ≤ 0 (on and above the diagonal),
            // λ·m_{N−d} = λ·m_{2N−1−i} for d > 0 (below it).
            let v = if i < n {
                row[n - 1 - i]
            } else {
                lambda * row[2 * n - 1 - i]
            };
            re[i] = v.re;
            im[i] = v.im;
        }
        Self { n, re, im }
    }

    /// Scratch [`apply`](Self::apply) needs: rows(N) entries.
    pub(crate) fn scratch_len(&self) -> usize {
        rows(self.n)
    }

    /// y = Φx' with x'_k = x_{N−1−k} if `rev` (else x_k), conjugated if `conj`, and y_j
    /// stored at N − 1 − j if `rev`, conjugated if `conj`: Φx, Φᵀx = JΦJx (rev) and
    /// Φᴴx = J·conj(Φ·conj(Jx)) (rev and conj), J the reversal. x, y have length N.
    ///
    /// Returns ‖x‖² ([`crate::pointwise::norm_sqr`], ∞ or NaN when some x_k is not finite),
    /// which the operator reads to decide whether x needs rescaling. It is one scan of x, in
    /// L1 (N ≤ 32): fusing it into the sums would cost two FMAs per x_k and row block, more
    /// than the scan's one per two x_k.
    pub(crate) fn apply(
        &self,
        x: &[C],
        y: &mut [C],
        rev: bool,
        conj: bool,
        scratch: &mut [C],
    ) -> f64 {
        let n = self.n;
        assert!(x.len() == n && y.len() == n && scratch.len() >= rows(n));
        // The sums go straight into y when no row is padding and no output map is needed.
        let direct = !rev && n.is_multiple_of(4);
        let z: &mut [C] = if direct { y } else { &mut scratch[..rows(n)] };
        self.sums(x, rev, conj, z);
        let q = crate::pointwise::norm_sqr(x);
        if !direct {
            let z = &scratch[..n];
            if rev {
                y.iter_mut().zip(z.iter().rev()).for_each(|(d, s)| *d = *s);
            } else {
                y.copy_from_slice(z);
            }
        }
        q
    }

    /// z_j = Σ_k t_{j−k+N−1}·x'_k for j < rows(N) (x' as in [`apply`](Self::apply), without
    /// the output map; conj conjugates z as well, so z = conj(Φ·conj(x'_rev))).
    fn sums(&self, x: &[C], rev: bool, conj: bool, z: &mut [C]) {
        let n = self.n;
        assert!(z.len() >= rows(n));
        #[cfg(target_arch = "x86_64")]
        if crate::pointwise::simd() {
            // SAFETY: AVX2 and FMA were detected; `re`, `im` have rows(N) + N − 1 entries, the
            // most the kernel reads, x has N entries and z rows(N).
            unsafe { avx::sums(&self.re, &self.im, x, rev, conj, z) };
            return;
        }
        self.sums_portable(x, rev, conj, z);
    }

    /// [`sums`](Self::sums) without SIMD (rows j < N only, in the same order; separate
    /// multiplies and adds, since `mul_add` is a slow library call on CPUs without FMA).
    fn sums_portable(&self, x: &[C], rev: bool, conj: bool, z: &mut [C]) {
        let n = self.n;
        let sign = if conj { -1.0 } else { 1.0 };
        for (j, zj) in z.iter_mut().enumerate().take(n) {
            let (mut sr, mut si) = (0.0f64, 0.0f64);
            for k in 0..n {
                let v = if rev { x[n - 1 - k] } else { x[k] };
                let (xr, xi) = (v.re, sign * v.im);
                let i = j + n - 1 - k;
                let (tr, ti) = (self.re[i], self.im[i]);
                sr += tr * xr - ti * xi;
                si += tr * xi + ti * xr;
            }
            *zj = C::new(sr, sign * si);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The entry formula, summed in the same order (k ascending) in plain complex arithmetic.
    fn reference(row: &[C], lambda: C, x: &[C]) -> Vec<C> {
        let n = row.len();
        (0..n)
            .map(|j| {
                (0..n)
                    .map(|k| {
                        let m = row[(k + n - j) % n];
                        if k < j {
                            lambda * m * x[k]
                        } else {
                            m * x[k]
                        }
                    })
                    .sum()
            })
            .collect()
    }

    fn data(n: usize, s: f64) -> Vec<C> {
        (0..n)
            .map(|k| C::new((0.7 * k as f64 + s).sin(), (1.3 * k as f64 - s).cos()))
            .collect()
    }

    /// Every N up to 64 (every count of whole and partial groups of rows), Φx, Φᵀx and Φᴴx
    /// against the entry formula. Tolerance: each sum has N terms of size ≤ 2·max(|λ|, 1)
    /// (|m_k|, |x_k| ≤ √2), so either way of rounding it is within N·ε·2N·max(|λ|, 1), below
    /// the 1e-13·N·max(|λ|, 1) used (2N·ε = 1.4e-14 at N = 64); a wrong index is an O(1)
    /// error.
    #[test]
    fn matches_the_entry_formula() {
        for n in 1..=64 {
            for lambda in [C::new(1.0, 0.0), C::new(-0.3, 2.0)] {
                let row = data(n, 0.2);
                let taps = Taps::new(&row, lambda);
                let x = data(n, 1.1);
                let scale = 1e-13 * lambda.norm().max(1.0) * n as f64;
                let mut y = vec![C::new(7.0, 7.0); n];
                let mut s = vec![C::new(7.0, 7.0); taps.scratch_len()];
                let xx: f64 = x.iter().map(|z| z.norm_sqr()).sum();
                assert!((taps.apply(&x, &mut y, false, false, &mut s) - xx).abs() < 1e-14 * xx);
                let want = reference(&row, lambda, &x);
                for (a, b) in y.iter().zip(&want) {
                    assert!((a - b).norm() < scale, "Φx n={n} λ={lambda}");
                }
                // Φᵀx = J Φ J x; Φᴴx = J conj(Φ conj(J x)).
                let jx: Vec<C> = x.iter().rev().copied().collect();
                let mut want_t = reference(&row, lambda, &jx);
                want_t.reverse();
                taps.apply(&x, &mut y, true, false, &mut s);
                for (a, b) in y.iter().zip(&want_t) {
                    assert!((a - b).norm() < scale, "Φᵀx n={n} λ={lambda}");
                }
                let cjx: Vec<C> = jx.iter().map(|z| z.conj()).collect();
                let want_h: Vec<C> = reference(&row, lambda, &cjx)
                    .iter()
                    .rev()
                    .map(|z| z.conj())
                    .collect();
                taps.apply(&x, &mut y, true, true, &mut s);
                for (a, b) in y.iter().zip(&want_h) {
                    assert!((a - b).norm() < scale, "Φᴴx n={n} λ={lambda}");
                }
            }
        }
    }

    /// The AVX2/FMA kernel and the portable loop agree for every N up to 64 and every map.
    /// They sum in the same order and differ only by the FMA's skipped roundings, at most
    /// 2N·ε·Σ|t||x| ≤ 2·64·1.1e-16·64·2.3·1.5 ≈ 3e-12 here (|t| ≤ |λ|·√2 ≈ 2.3, |x| ≤ √2);
    /// measured, at most 5.7e-14, so 1e-12 has room and still catches any wrong index.
    #[test]
    fn kernel_matches_the_portable_loop() {
        for n in 1..=64 {
            let taps = Taps::new(&data(n, 0.3), C::new(0.5, 1.5));
            let x = data(n, 2.2);
            for (rev, conj) in [(false, false), (true, false), (true, true)] {
                let mut a = vec![C::default(); rows(n)];
                let mut b = vec![C::default(); rows(n)];
                taps.sums(&x, rev, conj, &mut a);
                taps.sums_portable(&x, rev, conj, &mut b);
                for (a, b) in a[..n].iter().zip(&b[..n]) {
                    assert!((a - b).norm() < 1e-12, "n={n} rev={rev} conj={conj}");
                }
            }
        }
    }

    /// A NaN or infinite x_k at any position, with zero or non-zero taps, makes the squared
    /// norm `apply` returns non-finite.
    #[test]
    fn flags_non_finite_inputs() {
        for n in [1usize, 3, 4, 13, 32] {
            for zero_taps in [false, true] {
                let row = if zero_taps {
                    vec![C::new(0.0, 0.0); n]
                } else {
                    data(n, 0.4)
                };
                let taps = Taps::new(&row, C::new(2.0, -1.0));
                let mut s = vec![C::default(); taps.scratch_len()];
                let mut y = vec![C::default(); n];
                for k in 0..n {
                    for bad in [
                        C::new(f64::NAN, 0.0),
                        C::new(0.0, f64::INFINITY),
                        C::new(f64::NEG_INFINITY, 1.0),
                    ] {
                        let mut x = data(n, 0.9);
                        x[k] = bad;
                        for (rev, conj) in [(false, false), (true, false), (true, true)] {
                            let q = taps.apply(&x, &mut y, rev, conj, &mut s);
                            assert!(!q.is_finite(), "n={n} k={k}");
                        }
                    }
                }
            }
        }
    }
}
