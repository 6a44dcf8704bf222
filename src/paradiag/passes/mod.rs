//! The passes of the diagonal preconditioner's tile engine, each with a portable form and
//! an AVX2 + FMA form (`portable.rs`, `avx2.rs`), the latter taken where the thread's tier
//! has it ([`crate::simd::avx2`]); the forms are tested against each other (`tests.rs`).
//!
//! * [`divide`]: v_k ← v_k / Σ_j d_{j,k} a_j, the denominators formed on the fly. Both forms
//!   compute 1/den = conj(den)·(1/|den|²) (one real division per entry; the caller
//!   guarantees |den|² is normal and finite) and then v·(1/den), so no intermediate exceeds
//!   the quotient. The AVX2 form divides four |den|² in one instruction (the same values).
//! * [`mul_add`]: acc ← acc + c·x entry by entry (the s-stage kernel's mixes, along k).
//! * [`gather`], [`scatter`]: the transposing copies, with the time scalings fused in:
//!   `gather` reads columns i0…i0+nb−1 of a time-major array into time vectors (times
//!   pre[n]), `scatter` writes them back (times post[n]) and reports whether every value
//!   written is finite. The AVX2 form moves 2×2 blocks of complex values (two rows, two
//!   columns) and prefetches the tile's part of the rows [`PREFETCH_ROWS`] ahead (the runs of
//!   a row are short and far apart, which the hardware prefetchers do not follow). The finiteness check accumulates Σ v·0, which stays 0 for finite values and
//!   becomes NaN at the first ±∞ or NaN (exact, and it cannot overflow).

use num_complex::Complex64 as C;

/// How many rows ahead the AVX2 gather and scatter prefetch their runs: about the time of 8
/// rows' moves covers a miss to memory (measured at (1024, 4096): 1.67× → 1.48× the floor).
#[cfg(target_arch = "x86_64")]
const PREFETCH_ROWS: usize = 8;

#[cfg(target_arch = "x86_64")]
mod avx2;
mod portable;
#[cfg(test)]
mod tests;

/// Where a tile's data lie: N_t rows of the array with N_x columns, columns i0…i0+nb−1;
/// time vector b at tile\[b·ld…\].
#[derive(Clone, Copy)]
pub(super) struct Span {
    pub(super) n_t: usize,
    pub(super) n_x: usize,
    pub(super) i0: usize,
    pub(super) nb: usize,
    pub(super) ld: usize,
}

/// v[k] ← v[k] / Σ_j s[j·n + k]·a[j] for k < n = v.len() (s holds J = a.len() rows of n).
pub(super) fn divide(v: &mut [C], s: &[C], a: &[C]) {
    let n = v.len();
    assert!(!a.is_empty() && s.len() >= a.len() * n);
    #[cfg(target_arch = "x86_64")]
    if crate::simd::avx2() {
        // SAFETY: the thread's tier runs AVX2 + FMA only where the CPU has them; the lengths
        // were checked above.
        unsafe { avx2::divide(v, s, a) };
        return;
    }
    portable::divide(v, s, a);
}

/// acc[k] += c[k]·x[k] for k < acc.len() (the stage mixes along the modes; the AVX2 form
/// with FMA, within an ulp or two of the portable one per term).
pub(super) fn mul_add(acc: &mut [C], c: &[C], x: &[C]) {
    assert!(c.len() >= acc.len() && x.len() >= acc.len());
    #[cfg(target_arch = "x86_64")]
    if crate::simd::avx2() {
        // SAFETY: the thread's tier runs AVX2 + FMA only where the CPU has them; the lengths
        // were checked above.
        unsafe { avx2::mul_add(acc, c, x) };
        return;
    }
    portable::mul_add(acc, c, x);
}

/// tile[b·ld + n] = pre[n]·src[n·N_x + i0 + b] (pre = None: ·1).
///
/// # Safety
/// `src` holds N_t·N_x values, i0 + nb ≤ N_x, tile holds (nb − 1)·ld + N_t values, pre
/// (if given) N_t, and no other thread writes columns i0..i0+nb of `src` meanwhile.
pub(super) unsafe fn gather(src: *const C, s: Span, tile: &mut [C], pre: Option<&[C]>) {
    debug_assert!(s.nb == 0 || tile.len() >= (s.nb - 1) * s.ld + s.n_t);
    #[cfg(target_arch = "x86_64")]
    if crate::simd::avx2() {
        // SAFETY: AVX2 + FMA are present (the tier); the caller's guarantees.
        return unsafe { avx2::gather(src, s, tile, pre) };
    }
    // SAFETY: the caller's guarantees.
    unsafe { portable::gather(src, s, tile, pre) }
}

/// dst[n·N_x + i0 + b] = post[n]·tile[b·ld + n] (post = None: ·1); whether every value
/// written is finite.
///
/// # Safety
/// As [`gather`], for `dst` (no other thread reads or writes its columns i0..i0+nb).
pub(super) unsafe fn scatter(tile: &[C], dst: *mut C, s: Span, post: Option<&[C]>) -> bool {
    debug_assert!(s.nb == 0 || tile.len() >= (s.nb - 1) * s.ld + s.n_t);
    #[cfg(target_arch = "x86_64")]
    if crate::simd::avx2() {
        // SAFETY: AVX2 + FMA are present (the tier); the caller's guarantees.
        return unsafe { avx2::scatter(tile, dst, s, post) };
    }
    // SAFETY: the caller's guarantees.
    unsafe { portable::scatter(tile, dst, s, post) }
}
