//! The product kernels: which of the three an operator uses ([`Method`], with its
//! thresholds and the convolution-length rule), how each is built from the first row, and the
//! product of one vector, Φx, Φᵀx or Φᴴx ([`Op`]), on the kernel data.

use crate::alloc::{try_filled, try_with_capacity};
use crate::direct::Taps;
use crate::error::{Error, Result};
use crate::fft::{
    is_smooth, next_smooth, plan, tfhe_uses_avx512, unordered_min_for, Dest, Scaling,
    SpectralProduct,
};
use crate::spectrum;
use num_complex::Complex64;
use rustfft::FftDirection;

type C = Complex64;

/// Largest N for which products use the direct O(N²) sum for every λ: below it the sum,
/// vectorised over rows, is cheaper than any FFT kernel.
pub(crate) const DIRECT_MAX: usize = 16;

/// Largest N for which products use the direct O(N²) sum where the FFT kernel would be the
/// convolution (N not 7-smooth, or κ(D) > [`KAPPA_DIAGONAL`]): the convolution's two
/// transforms of length ≥ 2N−1 cost more than the sum up to here, while the diagonal kernel
/// (two transforms of length N) overtakes the sum sooner, so it is not replaced.
pub(crate) const DIRECT_CONVOLUTION_MAX: usize = 32;

/// Largest scaling condition κ(D) for which the diagonalised kernel is used: its normwise
/// error grows like ε·κ(D), and up to this κ it stays well inside the 1e-13 contract; beyond
/// it the convolution kernel, whose error does not depend on λ, is used.
pub(crate) const KAPPA_DIAGONAL: f64 = 100.0;

/// Which kernel an operator uses for its products (see the module docs of
/// [`crate::operator`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The O(N²) sum, for N ≤ 16, and for N ≤ 32 where the FFT kernel would be
    /// [`Convolution`](Method::Convolution).
    Direct,
    /// D·F·diag(μ)·F⁻¹·D⁻¹ with two length-N FFTs.
    Diagonal,
    /// Unitary-scaled FFTs only: a circulant plus a skew-circulant part (7-smooth N), or one
    /// zero-padded convolution with the whole Toeplitz symbol (other N).
    Convolution,
}

/// Which product of the operator to compute: Φx, Φᵀx or Φᴴx (the argument of
/// [`LambdaCirculant::apply`](crate::LambdaCirculant::apply) and its siblings).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// Φx.
    Plain,
    /// Φᵀx, the transpose (no conjugation).
    Transpose,
    /// Φᴴx, the adjoint (conjugate transpose).
    Adjoint,
}

/// The kernel an operator's products run, holding 2^−exp·Φ's data (see "Range" in the
/// module docs of [`crate::operator`]).
#[derive(Clone)]
pub(crate) enum Kernel {
    /// The O(N²) sum with the Toeplitz symbol stored once (`src/direct/`).
    Direct(Taps),
    /// Φx = D·F(μ/N ⊙ F⁻¹(D⁻¹x)): one spectral product with S_in = D⁻¹, S_out = D (none when
    /// λ = 1), w = μ/N in the order the backward FFT produces (the paper's order).
    Diagonal(SpectralProduct),
    /// [`Method::Convolution`] for 7-smooth N: the length-2N correlation split into its even
    /// and odd frequencies, i.e. Φ = Circ(a) + Skew(b), a circulant plus a skew-circulant with
    /// first rows a_k = (1+λ)/2·m_k and b_k = (1−λ)/2·m_k for k ≥ 1 (a_k + b_k = m_k above the
    /// diagonal, a_k − b_k = λm_k below it) and a_0 = b_0 = m_0/2. Each part is diagonalised
    /// by a unitary scaling (D = I for Circ, D = diag(e^{iπk/N}) for Skew), so no error is
    /// amplified, and all four FFTs have length N.
    Split {
        /// F(eig(Circ(a))/N ⊙ F⁻¹x).
        circ: SpectralProduct,
        /// D·F(eig(Skew(b))/N ⊙ F⁻¹(D⁻¹x)); added to the circulant part's result, with the
        /// input pass shared ([`SpectralProduct::apply_sum`]).
        skew: SpectralProduct,
    },
    /// The zero-padded cyclic convolution of length L ([`convolution_len`]) with the whole
    /// Toeplitz symbol (N not 7-smooth): w = FFT(h)/L with h_0 = m_0, h_{L−d} = m_d (the
    /// diagonals above), h_d = λ·m_{N−d} (below), 0 < d < N. For L ≥ 2N−1 no two diagonals
    /// share an index. For a power of two N ≤ L < 2N−1, the e = 2N−1−L indices
    /// i ∈ [L−N+1, N−1] are shared by the diagonal i below and d = L−i above: h_i holds the
    /// one below, and the e(e+1)/2 products with the diagonals above that this gets wrong
    /// (rows j < e, d ∈ [L−N+1, N−1−j]) are corrected afterwards,
    /// y_j += Σ_t corner_t·x_{j+L−N+1+t} with corner_t = m_d − λ·m_{N−L+d}, d = L−N+1+t.
    Convolution {
        len: usize,
        product: SpectralProduct,
        /// corner_t for t < e (empty when L ≥ 2N−1).
        corner: Vec<C>,
    },
}

/// The kernel for size N and factor λ: the direct sum for small N, the diagonalised kernel
/// where κ(D) is small and N 7-smooth, the convolution otherwise.
pub(crate) fn choose_method(n: usize, lambda: C) -> Method {
    let diagonal = is_smooth(n) && spectrum::scaling_condition(lambda, n) <= KAPPA_DIAGONAL;
    if n <= DIRECT_MAX || (n <= DIRECT_CONVOLUTION_MAX && !diagonal) {
        Method::Direct
    } else if diagonal {
        Method::Diagonal
    } else {
        Method::Convolution
    }
}

impl Kernel {
    /// The kernel of `method` for the (scaled) first row `row` and factor λ, whose
    /// eigenvalues are `mu_k`. Errors only when the convolution's symbol cannot be allocated.
    pub(crate) fn new(row: &[C], lambda: C, mu_k: &[C], method: Method) -> Result<Self> {
        let n = row.len();
        Ok(match method {
            Method::Direct => Kernel::Direct(Taps::new(row, lambda)),
            Method::Diagonal => {
                let nf = n as f64;
                let one = lambda == C::new(1.0, 0.0);
                Kernel::Diagonal(SpectralProduct::new(
                    mu_k.iter().map(|z| z / nf).collect(),
                    FftDirection::Inverse,
                    (!one).then(|| Scaling::new(lambda, n, -1.0)),
                    (!one).then(|| Scaling::new(lambda, n, 1.0)),
                ))
            }
            Method::Convolution if is_smooth(n) => {
                let one = C::new(1.0, 0.0);
                // Off the diagonal a_k + b_k = m_k and a_k − b_k = λm_k force
                // a_k, b_k = (1 ± λ)/2·m_k, both bounded by max(|m_k|, |λm_k|); the diagonal
                // is free, and m_0 = m_0/2 + m_0/2 avoids the cancellation that
                // (1 ± λ)/2·m_0 would cause for |λ| ≫ 1.
                let part = |s: C| -> Vec<C> {
                    let mut r: Vec<C> = row.iter().map(|m| m * s).collect();
                    r[0] = row[0] * 0.5;
                    r
                };
                Kernel::split(&part((one + lambda) * 0.5), &part((one - lambda) * 0.5))
            }
            Method::Convolution => Kernel::convolution(n, |e| row[e], |d| lambda * row[n - d])?,
        })
    }

    /// The split kernel Circ(a) + Skew(b) of [`Kernel::Split`] for the first rows `a` (of the
    /// circulant) and `b` (of the skew-circulant), of one 7-smooth length N.
    pub(crate) fn split(a: &[C], b: &[C]) -> Self {
        let nf = a.len() as f64;
        let part = |r: &[C], lam: C| -> Vec<C> {
            let mut e = spectrum::eigenvalues_of(r, lam);
            e.iter_mut().for_each(|z| *z /= nf);
            e
        };
        let n = a.len();
        // C::new(-1.0, 0.0), not -one (whose −0.0 imaginary part has arg −π); the
        // eigenvalues and D are both built from this one value, so they share γ.
        let minus_one = C::new(-1.0, 0.0);
        Kernel::Split {
            circ: SpectralProduct::new_summed(
                part(a, C::new(1.0, 0.0)),
                FftDirection::Inverse,
                None,
                None,
            ),
            skew: SpectralProduct::new_summed(
                part(b, minus_one),
                FftDirection::Inverse,
                Some(Scaling::new(minus_one, n, -1.0)),
                Some(Scaling::new(minus_one, n, 1.0)),
            ),
        }
    }

    /// The convolution kernel of [`Kernel::Convolution`] for the N×N Toeplitz matrix with
    /// entries `above(e)` at offset e = k − j ≥ 0 (e < N; `above(0)` the diagonal) and
    /// `below(d)` at d = j − k ≥ 1 (d < N). Errors only when the symbol cannot be allocated.
    pub(crate) fn convolution(
        n: usize,
        above: impl Fn(usize) -> C,
        below: impl Fn(usize) -> C,
    ) -> Result<Self> {
        let len = convolution_len(n);
        let mut h = try_filled("the convolution kernel", "", len, C::new(0.0, 0.0))?;
        h[0] = above(0);
        // Above first, then below: where they share an index, below wins.
        for d in 1..n {
            h[len - d] = above(d);
        }
        for (d, v) in h.iter_mut().enumerate().take(n).skip(1) {
            *v = below(d);
        }
        let corner = (len + 1 - n..n)
            .map(|d| above(d) - below(len - d))
            .collect();
        plan(len, FftDirection::Forward).process(&mut h);
        let lf = len as f64;
        h.iter_mut().for_each(|z| *z /= lf);
        Ok(Kernel::Convolution {
            len,
            product: SpectralProduct::new(h, FftDirection::Forward, None, None),
            corner,
        })
    }

    /// The [`Method`] this kernel implements.
    pub(crate) fn method(&self) -> Method {
        match self {
            Kernel::Direct(_) => Method::Direct,
            Kernel::Diagonal { .. } => Method::Diagonal,
            Kernel::Split { .. } | Kernel::Convolution { .. } => Method::Convolution,
        }
    }

    /// Length of the scratch Φx needs for size N (the buffers of the kernel; for the direct
    /// sum N rounded up to a multiple of 4).
    pub(crate) fn scratch_len(&self, n: usize) -> usize {
        match self {
            Kernel::Direct(taps) => taps.scratch_len(),
            Kernel::Diagonal(p) => p.scratch_len(),
            Kernel::Split { circ, skew } => n + circ.scratch_len().max(skew.scratch_len()),
            Kernel::Convolution { len, product, .. } => len + product.scratch_len(),
        }
    }

    /// Scratch for `op`: Φᵀx and Φᴴx need N more, in front, for the reversed input. The
    /// pool's buffers grow to this on the first transposed product, so an operator used only
    /// for Φx never holds those N.
    pub(crate) fn scratch_len_for(&self, n: usize, op: Op) -> usize {
        match (self, op) {
            (Kernel::Direct(_), _) | (_, Op::Plain) => self.scratch_len(n),
            _ => n + self.scratch_len(n),
        }
    }

    /// The product of one vector on the kernel data 2^−exp·Φ. `x`, `y` have length N,
    /// `scratch` length ≥ [`scratch_len_for`](Self::scratch_len_for)(N, op). Returns a squared
    /// norm q of x accumulated alongside a pass the kernel makes anyway, within [κ⁻², κ²]·‖x‖²
    /// and non-finite for a non-finite x (see [`SpectralProduct::apply`]);
    /// [`needs_rescale`](super::range::needs_rescale) reads it.
    ///
    /// Φᵀ = JΦJ and Φᴴ = J·conj(Φ·conj(J·)) (J the reversal): the input is reversed (and
    /// conjugated) into the first N of `scratch`, Φ is applied with the rest, and the map is
    /// undone on y.
    pub(crate) fn apply(&self, x: &[C], y: &mut [C], scratch: &mut [C], op: Op) -> f64 {
        let n = x.len();
        if let Kernel::Direct(taps) = self {
            return taps.apply(x, y, op != Op::Plain, op == Op::Adjoint, scratch);
        }
        if op == Op::Plain {
            return self.apply_plain(x, y, scratch);
        }
        let (xin, rest) = scratch.split_at_mut(n);
        let conj = op == Op::Adjoint;
        for (d, s) in xin.iter_mut().zip(x.iter().rev()) {
            *d = if conj { s.conj() } else { *s };
        }
        let q = self.apply_plain(xin, y, rest);
        unmap(y, conj);
        q
    }

    /// y = Φx by the FFT kernels.
    fn apply_plain(&self, x: &[C], y: &mut [C], scratch: &mut [C]) -> f64 {
        let n = x.len();
        match self {
            Kernel::Direct(_) => unreachable!("the direct kernel has no FFT form"),
            Kernel::Diagonal(p) => p.apply(x, y, Dest::Work, scratch),
            Kernel::Split { circ, skew } => {
                let (t, s) = scratch.split_at_mut(n);
                SpectralProduct::apply_sum(circ, skew, x, y, t, s)
            }
            Kernel::Convolution {
                len,
                product,
                corner,
            } => {
                // The kernel holds the whole Toeplitz symbol, so work[j] = (Φx)_j for j < N,
                // except in the corner of an aliased length.
                let (work, s) = scratch.split_at_mut(*len);
                let q = product.apply(x, work, Dest::Store(y), s);
                let off = *len + 1 - n;
                for (j, yj) in y.iter_mut().take(corner.len()).enumerate() {
                    let xs = &x[j + off..];
                    *yj += corner[..corner.len() - j]
                        .iter()
                        .zip(xs)
                        .map(|(c, x)| c * x)
                        .sum::<C>();
                }
                q
            }
        }
    }
}

/// Undo the input map of Φᵀ/Φᴴ in [`Kernel::apply`] on y: reverse, and conjugate for Φᴴ.
fn unmap(y: &mut [C], conj: bool) {
    y.reverse();
    if conj {
        y.iter_mut().for_each(|z| *z = z.conj());
    }
}

/// The most bytes [`LambdaCirculant::new`](crate::LambdaCirculant::new) allocates for N with
/// `method` besides the row it owns (u128: exact for every N), from the buffers it builds (16
/// bytes per complex entry): μ and the temporary γ^k (2N), then the direct sum's taps (2N);
/// the diagonal kernel's μ/N, its copy in the plans' order (2N) and the FFT plans (rustfft's
/// two ≤ 5N, tfhe-fft's ≤ 4N, by the estimates of [`crate::plans`]) with D, D⁻¹ (≤ 2·4096
/// or O(√N) entries); the split kernel's two parts (a row, its γ^k, μ and its copy each: 8N)
/// with their plans (5N); the convolution's symbol of length L, its spectrum's copy (2L) and
/// the plans of L (three, 7.5L). The allocation itself is infallible in places (rustfft's
/// plans, nalgebra), so [`preflight`] checks this total first.
fn construction_bytes(n: usize, method: Method) -> u128 {
    let (n, entry) = (n as u128, 16u128);
    entry
        * match method {
            Method::Direct => 4 * n,
            Method::Diagonal => 2 * n + 2 * n + 2 * n + 5 * n + 2 * 4096,
            Method::Convolution if is_smooth(n as usize) => 2 * n + 8 * n + 5 * n + 4 * 4096,
            Method::Convolution => {
                let l = convolution_len(n as usize) as u128;
                2 * n + 2 * l + 8 * l
            }
        }
}

/// Below this many bytes the constructor's buffers are not checked first (a failure there
/// is an allocator out of memory altogether).
const PREFLIGHT_MIN: u128 = 1 << 26;

/// [`Error::TooLarge`] when the buffers of an operator of size N with `method`
/// ([`construction_bytes`]) cannot be allocated: reserved fallibly and released before any
/// of them is built (the row itself is the caller's).
pub(crate) fn preflight(n: usize, method: Method) -> Result<()> {
    let bytes = construction_bytes(n, method);
    if bytes < PREFLIGHT_MIN {
        return Ok(());
    }
    let what = "the operator's tables and FFT plans";
    let too_large = || Error::TooLarge {
        what,
        bytes,
        hint: "",
    };
    let len = usize::try_from(bytes).map_err(|_| too_large())?;
    if bytes > isize::MAX as u128 {
        return Err(too_large());
    }
    drop(try_with_capacity::<u8>(what, "", len).map_err(|_| too_large())?);
    Ok(())
}

/// The length L of the convolution kernel for N (not 7-smooth, N > [`DIRECT_CONVOLUTION_MAX`]),
/// on this CPU ([`convolution_len_for`]).
pub(crate) fn convolution_len(n: usize) -> usize {
    convolution_len_for(n, tfhe_uses_avx512())
}

/// The length L of the convolution kernel for N, where `avx512` says whether tfhe-fft's
/// power-of-two transforms use AVX-512 (rustfft's never do).
///
/// Candidates: the smallest even 7-smooth L ≥ 2N−1 (rustfft), the power of two P ≥ 2N−1, and
/// the power of two P/2 if P/2 ≥ N and its corner correction of e(e+1)/2 terms,
/// e = 2N−1−P/2, is at most P/8 (a few percent of the FFTs). Powers of two are candidates
/// only from [`unordered_min_for`]`(avx512)` (512, or 64 with AVX-512), where products use
/// tfhe-fft's unordered pair. P is taken when the 7-smooth length exceeds 0.8·P without
/// AVX-512 and 0.65·P with it: tfhe-fft's unordered pair of length P is faster than
/// rustfft's pair of a 7-smooth length above those fractions of P, and slower below them.
fn convolution_len_for(n: usize, avx512: bool) -> usize {
    let need = 2 * n - 1;
    let p = need.next_power_of_two();
    let half = p / 2;
    let e = need - half;
    let pow2_min = unordered_min_for(avx512);
    if half >= n && half >= pow2_min && e * (e + 1) / 2 <= p / 8 {
        return half;
    }
    let smooth = next_smooth(need);
    let (num, den) = if avx512 { (13, 20) } else { (4, 5) };
    if p >= pow2_min && smooth * den > p * num {
        p
    } else {
        smooth
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alloc::checked_len;

    /// The constructor's sizes are checked before anything is built: an N whose tables
    /// cannot exist is an Error::TooLarge with their bytes (u128, so exact beyond usize),
    /// for every method; an ordinary N passes. (A row of such an N cannot be passed in;
    /// `preflight` is what `new` runs first on its length.)
    #[test]
    fn huge_sizes_are_too_large() {
        for method in [Method::Direct, Method::Diagonal, Method::Convolution] {
            for n in [1usize << 40, 1 << 56, (isize::MAX as usize) / 16] {
                let e = preflight(n, method).unwrap_err();
                match e {
                    Error::TooLarge { bytes, what, .. } => {
                        assert_eq!(bytes, construction_bytes(n, method));
                        assert!(bytes >= 16 * 4 * n as u128, "{n}");
                        assert_eq!(what, "the operator's tables and FFT plans");
                    }
                    e => panic!("{e}"),
                }
            }
            assert_eq!(preflight(1 << 20, method), Ok(()));
        }
        // 2^56 + 1 is not 7-smooth: its convolution length is computed without overflow.
        assert!(preflight((1 << 56) + 1, Method::Convolution).is_err());
        // N² of the dense matrix overflows usize for N = 2^32: checked, not wrapped.
        let e = checked_len::<C>("the dense matrix", "", 1 << 32, 1 << 32).unwrap_err();
        assert!(matches!(e, Error::TooLarge { bytes, .. } if bytes == 16u128 << 64));
    }

    /// The lengths the tests in `tests/integration/accuracy.rs` rely on, and the rule's three branches.
    #[test]
    fn convolution_lengths() {
        // Aliased powers of two (the corner correction), e = 2N − 1 − L.
        assert_eq!(convolution_len(257), 512); // e = 1
        assert_eq!(convolution_len(264), 512); // e = 15, 120 terms ≤ 1024/8
        assert_eq!(convolution_len(1031), 2048); // e = 13
        assert_eq!(convolution_len(4099), 8192); // e = 5

        // e = 17 is too many for 512: 7-smooth 540 ≤ 0.65·1024.
        assert_eq!(convolution_len(265), 540);
        // 7-smooth 2000 > 0.8·2048: the power of two.
        assert_eq!(convolution_len(1000), 2048);
        // 7-smooth 200704 = 0.77·262144: ≤ 0.8·P, but > 0.65·P, P with AVX-512.
        assert_eq!(convolution_len_for(100_003, false), 200_704);
        assert_eq!(convolution_len_for(100_003, true), 262_144);
        // 7-smooth 131712 = 0.50·262144, with and without (tests/integration/accuracy.rs: the factored form).
        assert_eq!(convolution_len_for(65_677, false), 131_712);
        assert_eq!(convolution_len_for(65_677, true), 131_712);
        // Below 512 always 7-smooth without AVX-512; with it, powers of two from 64:
        // 7-smooth 196 = 0.77·256, and 64 = P/2 with e = 1 for N = 33 (7-smooth 70).
        assert_eq!(convolution_len_for(97, false), 196);
        assert_eq!(convolution_len_for(97, true), 256);
        assert_eq!(convolution_len_for(33, false), 70);
        assert_eq!(convolution_len_for(33, true), 64);
        for n in 17..5000 {
            let len = convolution_len(n);
            assert!(len >= n, "{n}");
            if len < 2 * n - 1 {
                let e = 2 * n - 1 - len;
                assert!(len.is_power_of_two() && e * (e + 1) / 2 <= len / 4, "{n}");
            }
        }
    }
}
