//! The direct O(N²) product for small N: the operator's kernel for sizes of a few dozen and
//! below, where N² multiply-adds cost less than the FFTs of a spectral product (the
//! operator's thresholds say where).
//!
//! Φ is Toeplitz in (j, k): Φ[j, k] = c(j − k) with c(d) = m_{−d} for d ≤ 0 and λ·m_{N−d} for
//! d > 0, so y_j = Σ_k c(j − k)·x_k. The 2N − 1 values of c are stored once, reversed, as
//! t_i = c(i − (N − 1)) split into real and imaginary parts, so that for a fixed k the values
//! needed by four consecutive rows j, …, j + 3 are the four consecutive t_{j−k+N−1}, ….
//! The sums have two forms with the same signature, chosen per product by the tier of
//! [`crate::pointwise`] ([`crate::simd`]; the AVX-512 tier runs the AVX2 form):
//! - [`portable`]: each row j < N in turn, in plain Rust, with separate multiplies and adds
//!   (`mul_add` is a slow library call on CPUs without FMA);
//! - `avx2` (AVX2 + FMA): vectorised over rows: up to 16 rows at a time keep their sums in
//!   registers while k runs over the input, one broadcast of x_k serving all of them, so it
//!   needs no horizontal sums, and shuffles only to store the sums; an FMA per real product
//!   pair.
//!
//! Both sum each row in order k = 0, 1, …, N − 1, so they differ only by the FMA's skipped
//! roundings.

use crate::simd::{tier, Tier};
use num_complex::Complex64 as C;

#[cfg(target_arch = "x86_64")]
mod avx2;
mod portable;
#[cfg(test)]
mod tests;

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
        Self::toeplitz(n, |e| row[e], |d| lambda * row[n - d])
    }

    /// The symbol of the N×N Toeplitz matrix with entries `above(e)` at offset e = k − j ≥ 0
    /// (on and above the diagonal, e < N) and `below(d)` at d = j − k ≥ 1 (d < N).
    pub(crate) fn toeplitz(
        n: usize,
        above: impl Fn(usize) -> C,
        below: impl Fn(usize) -> C,
    ) -> Self {
        assert!(n >= 1);
        let len = rows(n) + n - 1;
        let (mut re, mut im) = (vec![0.0; len], vec![0.0; len]);
        for i in 0..2 * n - 1 {
            // c(d) at d = i − (N − 1): above(N − 1 − i) for d ≤ 0, below(d) for d > 0.
            let v = if i < n {
                above(n - 1 - i)
            } else {
                below(i + 1 - n)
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
    /// L1 (N is small): fusing it into the sums would cost two FMAs per x_k and row block, more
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
    /// the output map; conj conjugates z as well, so z = conj(Φ·conj(x'_rev))). The portable
    /// form computes the rows j < N only.
    fn sums(&self, x: &[C], rev: bool, conj: bool, z: &mut [C]) {
        let n = self.n;
        assert!(z.len() >= rows(n));
        match tier() {
            // SAFETY: the tier has AVX2 and FMA only where the CPU does; `re`, `im` have
            // rows(N) + N − 1 entries, the most the kernel reads, x has N entries and z
            // rows(N).
            #[cfg(target_arch = "x86_64")]
            Tier::Avx2 | Tier::Avx512 => unsafe { avx2::sums(&self.re, &self.im, x, rev, conj, z) },
            _ => portable::sums(&self.re, &self.im, x, rev, conj, z),
        }
    }
}
