//! The λ-circulant operator Φ and its O(N log N) products Φx, Φᵀx, Φᴴx.
//!
//! # Definition (row convention, the paper's)
//! For a first row m = (m_0, …, m_{N−1}) and a factor λ ∈ ℂ,
//!
//! ```text
//! Φ[j,k] = m_{(k−j) mod N}      for k ≥ j
//! Φ[j,k] = λ·m_{(k−j) mod N}    for k < j      (0-based j, k)
//! ```
//!
//! i.e. each row is the previous one shifted right, and entries that wrap around below the
//! diagonal are multiplied by λ (λ = 1: circulant, λ = −1: skew-circulant, λ = 0: upper
//! triangular Toeplitz). Users who put λ in the *upper* corner (as many parallel-in-time
//! "α-circulant" preconditioners do) have Φᵀ: build it with
//! [`LambdaCirculant::from_first_column`].
//!
//! # Algorithms and their accuracy
//! Every product is computed by one of three kernels, chosen once when the operator is built
//! ([`LambdaCirculant::method`]):
//!
//! * [`Method::Direct`] (N ≤ 16, and N ≤ 32 where the FFT kernel would be the convolution):
//!   the O(N²) sum itself, vectorised over rows (`src/direct.rs`).
//! * [`Method::Diagonal`]: Φ = D·C·D⁻¹ with D = diag(γ^k) and C the circulant with first row
//!   m_k γ^k, so Φx = D·F(μ/N ⊙ F⁻¹(D⁻¹x)) with two length-N FFTs. Rounding errors are
//!   amplified by κ(D) = max(|λ|, 1/|λ|)^((N−1)/N) ([`crate::spectrum::scaling_condition`]),
//!   so this kernel is used only when κ(D) ≤ [`KAPPA_DIAGONAL`] and N is 7-smooth.
//! * [`Method::Convolution`], for every other case, in one of two forms. For 7-smooth N,
//!   Φ = C(a) + S(b), a circulant plus a skew-circulant with first rows
//!   a_k = (1+λ)/2·m_k, b_k = (1−λ)/2·m_k (k ≥ 1) and a_0 = b_0 = m_0/2, each diagonalised by a
//!   *unitary* scaling (four length-N FFTs, nothing amplified). Every |a_k|, |b_k| is at most
//!   max(|m_k|, |λm_k|), an entry of Φ, so the normwise error is a few ε·log₂N·‖t‖‖x‖ with
//!   t the Toeplitz symbol (t_d = m_d for d ≥ 0, λm_{N+d} for d < 0); ‖t‖₂ ≤ ‖first row‖ +
//!   ‖first column‖ ≤ 2‖Φ‖₂. This holds for **every** λ, including 0 and |λ| = 1e±12. For
//!   other N the whole symbol t is one cyclic convolution kernel of length L ≥ 2N−1
//!   (7-smooth or a power of two), or a power of two N ≤ L < 2N−1 with the few products of
//!   the aliased corner corrected, with the same bound (the corrections are sums of entries
//!   of Φ times x).
//!
//! Transposes and adjoints reuse the same kernel: a λ-circulant is Toeplitz, hence
//! persymmetric, Φᵀ = JΦJ with J the reversal, and Φᴴ = J·conj(Φ·conj(J·)).
//!
//! # Range: overflow and underflow
//! For finite m, λ and x a product is never NaN. Each component of Φx (Φᵀx, Φᴴx) is ±∞ where
//! its exact value overflows f64 (beyond f64::MAX, to within the normwise error), as in
//! numpy's dense product, and otherwise finite with the normwise accuracy above, for entries
//! and inputs anywhere in the double range, subnormals included; a component whose exact
//! value is subnormal or zero is additionally off by at most half a subnormal ulp
//! (2^−1075) from the final rounding. This costs the common case nothing:
//!
//! * Kernel data: when the largest entry of Φ lies outside [2^−256, 2^256), the kernels
//!   are built from 2^−s·Φ (s its exponent, from the exponents of m and λ alone, so no λ·m_k
//!   is ever formed unscaled; `spectrum::scale_exponent`) and every product is
//!   scaled back by 2^s, one pass over y (only for such operators).
//! * Inputs: the pass of each kernel that already checked x for non-finite entries (fused
//!   into a pass it makes anyway) now accumulates ‖x‖² with the same one FMA per register
//!   (or the spectrum's squared norm, L·‖S_in ⊙ x‖²). Only when it lies outside
//!   [2^−740, 2^780) does the product take a slow path: x is checked for non-finite
//!   entries (an error with the index), and if its largest part lies outside
//!   [2^−400, 2^400) the product is recomputed on x·2^−t (t that part's exponent) and
//!   scaled back by 2^(s+t), each part rounded once; otherwise the result already computed
//!   stands. The two ranges are nested with margins for N < 2^42 and |S_in|² ≤ κ(D)² < 2^14
//!   (see `NORM_SQR_MIN`), so every x beyond [2^−400, 2^400) is caught.
//!
//! Between those ranges no intermediate comes within 2^250 of f64::MAX, nor close enough to
//! the subnormals to matter against ε·‖Φ‖‖x‖.
//!
//! # Performance
//! Every FFT kernel is one or two *spectral products* S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x))
//! (`src/fft/product.rs`), so Φx, Φᵀx and Φᴴx of every kernel run through one implementation
//! of the passes around the two FFTs. Those passes are fused: D⁻¹ and the range check of
//! x into the copy-in, μ/N into one pass, D into the copy-out; all are vectorised with
//! AVX2/FMA, or AVX-512 where the CPU has it (portable loops otherwise), and D, D⁻¹ are
//! two-level O(√N) tables (γ^k = hi[k/B]·lo[k mod B], lo stored split for the AVX passes) for
//! N > 4096.
//!
//! Powers of two from 512 (from 64 where tfhe-fft runs AVX-512 kernels) use tfhe-fft's
//! unordered pair (the spectrum stays permuted and μ is stored in that order); from 2^13 for
//! λ ≠ 1, and for every λ from 2^17 (2^16 where tfhe-fft runs AVX-512 kernels), they take
//! the radix-4 form of `src/fft/crt.rs`: four quarter-length products (the Chinese remainder
//! theorem for z^N − λ), with D⁻¹, D and one radix-4 butterfly stage of each FFT fused into
//! one pass on each side. Other 7-smooth lengths use rustfft, from N = 2^17 on (2^18 for the
//! split kernel's two products) in the four-step (Bailey) factorisation with D, μ and the
//! twiddles folded into three passes whose transforms run in L1. The convolution kernel
//! (N not 7-smooth) takes a power of two when that is cheaper than the 7-smooth length, and
//! may take one shorter than 2N − 1, with the e(e+1)/2 products of the aliased corner
//! corrected directly (e = 2N − 1 − L; `convolution_len` in this file has the rule).
//! Measured (one thread, 2-core EPYC, `benches/apply.rs`, one full run), ratio to a bare
//! rustfft forward + inverse pair of length N: λ = 1 0.74–1.05× for 2^10 ≤ N ≤ 2^20 (0.93× at
//! 2^16, 0.74× at 2^20), λ = −1 0.74–1.19× (0.97×, 0.74×), the split robust kernel 1.50–2.21×.
//!
//! Products allocate nothing after the first call (but on the slow path of "Range", which
//! allocates the rescaled x): scratch comes from a lock-free one-slot
//! cache, with a mutex-guarded overflow list for concurrent products; a parallel batch takes
//! one buffer with a region per rayon worker, so it does not depend on which workers run its
//! tasks. The one exception is rayon's, not ours: a batch split across the pool is one job
//! injected into rayon's global queue, which allocates a 63-slot block once per 63 such calls
//! (`tests/alloc.rs` counts every thread's allocations).

use crate::alloc::{checked_len, try_filled, try_with_capacity};
use crate::direct::Taps;
use crate::error::{check_finite, Error, Result};
use crate::fft::product::{Dest, Scaling, SpectralProduct};
use crate::fft::{is_smooth, next_smooth, plan, tfhe_uses_avx512, unordered_min_for};
use crate::pow2::{max_exponent, pow2, scale_pow2};
use crate::spectrum;
use nalgebra::DMatrix;
use num_complex::Complex64;
use rustfft::FftDirection;
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::Mutex;

type C = Complex64;

/// Largest N for which products use the direct O(N²) sum for every λ.
pub const DIRECT_MAX: usize = 16;

/// Largest N for which products use the direct O(N²) sum where the FFT kernel would be the
/// convolution (N not 7-smooth, or κ(D) > [`KAPPA_DIAGONAL`]). Measured on the 2-core Xeon
/// (AVX2/FMA direct sum against the FFT kernels, median ratio of 31 interleaved rounds, one
/// run): against the convolution, N = 17 0.67, 19 0.59, 23 0.63, 29 0.95, 31 0.91, 37 0.83,
/// 41 1.02, 47 1.06, and for λ = 1e-8 at 7-smooth N, 20 0.42, 24 0.68, 32 0.73, 40 0.76;
/// against the diagonal kernel (λ = 1) it loses from 24 on (24 1.2, 32 1.4, 40 1.5, 64 3.3).
pub const DIRECT_CONVOLUTION_MAX: usize = 32;

/// Largest scaling condition κ(D) for which the diagonalised kernel is used. Its normwise
/// error grows like ε·κ(D): measured at N = 4096, 2.3e-15 at κ = 100, 8e-14 at 1e4 and 3e-10
/// at 1e8. At κ ≤ 100 it stays 40× inside the 1e-13 contract; beyond it the convolution
/// kernel is used.
pub const KAPPA_DIAGONAL: f64 = 100.0;

/// Inputs whose largest part has an exponent in [−X_EXP_SAFE, X_EXP_SAFE) are used as they
/// are (see the module docs, "Range").
const X_EXP_SAFE: i32 = 400;

/// Below this squared norm returned by a kernel's input check, the product takes the slow
/// path (see the module docs). A kernel returns q within [κ⁻², κ²]·‖x‖² (κ² < 2^14), and an
/// x whose parts are all below 2^−400 has ‖x‖² < 2N·2^−800 < 2^−757 for N < 2^42, so
/// q < 2^−743 < 2^−740: every such x is caught, and any x with ‖x‖ ≥ 2^−363 is not.
const NORM_SQR_MIN: f64 = pow2(-740);

/// At or above this squared norm the product takes the slow path: an x with a part of at
/// least 2^400 has ‖x‖² ≥ 2^800, so q ≥ 2^786 > 2^780 (and q is ∞ or NaN for a non-finite
/// or overflowing x).
const NORM_SQR_MAX: f64 = pow2(780);

/// Whether a kernel's squared norm of x sends the product to the slow path.
#[inline(always)]
fn suspect(q: f64) -> bool {
    // NaN is outside every range.
    !(NORM_SQR_MIN..NORM_SQR_MAX).contains(&q)
}

/// Which kernel an operator uses for its products (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The O(N²) sum, for N ≤ [`DIRECT_MAX`], and for N ≤ [`DIRECT_CONVOLUTION_MAX`] where
    /// the FFT kernel would be [`Convolution`](Method::Convolution).
    Direct,
    /// D·F·diag(μ)·F⁻¹·D⁻¹ with two length-N FFTs.
    Diagonal,
    /// Unitary-scaled FFTs only: a circulant plus a skew-circulant part (7-smooth N), or one
    /// zero-padded convolution with the whole Toeplitz symbol (other N).
    Convolution,
}

/// Whether a product applies Φ, Φᵀ or Φᴴ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Op {
    N,
    T,
    H,
}

#[derive(Clone)]
enum Kernel {
    /// The O(N²) sum with the Toeplitz symbol stored once (`src/direct.rs`).
    Direct(Taps),
    /// Φx = D·F(μ/N ⊙ F⁻¹(D⁻¹x)): one spectral product with S_in = D⁻¹, S_out = D (none when
    /// λ = 1), w = μ/N in the order the backward FFT produces (the paper's order).
    Diagonal(SpectralProduct),
    /// [`Method::Convolution`] for 7-smooth N: the length-2N correlation split into its even
    /// and odd frequencies, i.e. Φ = C(a) + S(b), a circulant plus a skew-circulant with first
    /// rows a_k = (1+λ)/2·m_k and b_k = (1−λ)/2·m_k for k ≥ 1 (a_k + b_k = m_k above the
    /// diagonal, a_k − b_k = λm_k below it) and a_0 = b_0 = m_0/2. Each part is diagonalised
    /// by a unitary scaling (D = I for C, D = diag(e^{iπk/N}) for S), so no error is
    /// amplified, and all four FFTs have length N.
    Split {
        /// F(eig(C(a))/N ⊙ F⁻¹x).
        circ: SpectralProduct,
        /// D·F(eig(S(b))/N ⊙ F⁻¹(D⁻¹x)); added to the circulant part's result, with the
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

/// A λ-circulant matrix Φ of size N×N, stored as its first row (O(N) memory; never dense).
///
/// It owns its FFT plans and a pool of scratch buffers, is `Send + Sync`, and can be shared
/// between threads: concurrent products each take their own scratch.
pub struct LambdaCirculant {
    row: Vec<C>,
    lambda: C,
    gamma: C,
    mu: Vec<C>,
    /// The kernel holds 2^−exp·Φ (0 unless Φ's entries are extreme; see "Range").
    exp: i32,
    kernel: Kernel,
    scratch: ScratchCache,
    modal: std::sync::OnceLock<spectrum::ModalBasis>,
}

impl std::fmt::Debug for LambdaCirculant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LambdaCirculant")
            .field("n", &self.n())
            .field("lambda", &self.lambda)
            .field("first_row", &self.row)
            .field("method", &self.method())
            .finish()
    }
}

impl Clone for LambdaCirculant {
    /// Shares the FFT plans and copies the tables (no re-planning, no FFT); the clone gets its
    /// own scratch cache.
    fn clone(&self) -> Self {
        Self {
            row: self.row.clone(),
            lambda: self.lambda,
            gamma: self.gamma,
            mu: self.mu.clone(),
            exp: self.exp,
            kernel: self.kernel.clone(),
            scratch: ScratchCache::new(),
            modal: self.modal.clone(),
        }
    }
}

impl LambdaCirculant {
    /// The λ-circulant with first row `first_row` and factor `lambda`.
    ///
    /// Errors: [`Error::Empty`] for an empty row, [`Error::NonFinite`] for NaN/∞ in the row
    /// or in λ.
    ///
    /// ```
    /// use lambdacirc::{Complex64, LambdaCirculant};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// // The skew-circulant with first row (1, 2, 3).
    /// let phi = LambdaCirculant::new(vec![c(1.0), c(2.0), c(3.0)], c(-1.0))?;
    /// let y = phi.apply(&[c(1.0), c(0.0), c(0.0)])?;   // the first column: (1, −3, −2)
    /// assert!((y[1] - c(-3.0)).norm() < 1e-14 && (y[2] - c(-2.0)).norm() < 1e-14);
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn new(first_row: Vec<C>, lambda: C) -> Result<Self> {
        if first_row.is_empty() {
            return Err(Error::Empty);
        }
        check_finite("first row", &first_row)?;
        check_finite("lambda", &[lambda])?;
        let n = first_row.len();
        let method = Self::choose_method(n, lambda);
        preflight(n, method)?;
        let gamma = spectrum::principal_root(lambda, n);
        // The kernels are built from 2^−exp·m (see "Range"); exp = 0 for all but extreme
        // entries, and then nothing is copied.
        let exp = spectrum::scale_exponent(&first_row, lambda);
        let scaled;
        let row: &[C] = if exp == 0 {
            &first_row
        } else {
            scaled = spectrum::scaled_row(&first_row, exp);
            &scaled
        };
        let mu_k = spectrum::eigenvalues_of(row, lambda);
        let kernel = match method {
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
                let nf = n as f64;
                // Off the diagonal a_k + b_k = m_k and a_k − b_k = λm_k force
                // a_k, b_k = (1 ± λ)/2·m_k, both bounded by max(|m_k|, |λm_k|); the diagonal
                // is free, and m_0 = m_0/2 + m_0/2 avoids the cancellation that
                // (1 ± λ)/2·m_0 would cause for |λ| ≫ 1.
                let part = |s: C, lam: C| -> Vec<C> {
                    let mut r: Vec<C> = row.iter().map(|m| m * s).collect();
                    r[0] = row[0] * 0.5;
                    let mut e = spectrum::eigenvalues_of(&r, lam);
                    e.iter_mut().for_each(|z| *z /= nf);
                    e
                };
                // C::new(-1.0, 0.0), not -one (whose −0.0 imaginary part has arg −π); the
                // eigenvalues and D are both built from this one value, so they share γ.
                let minus_one = C::new(-1.0, 0.0);
                Kernel::Split {
                    circ: SpectralProduct::new_summed(
                        part((one + lambda) * 0.5, one),
                        FftDirection::Inverse,
                        None,
                        None,
                    ),
                    skew: SpectralProduct::new_summed(
                        part((one - lambda) * 0.5, minus_one),
                        FftDirection::Inverse,
                        Some(Scaling::new(minus_one, n, -1.0)),
                        Some(Scaling::new(minus_one, n, 1.0)),
                    ),
                }
            }
            Method::Convolution => {
                let len = convolution_len(n);
                let mut h = try_filled("the convolution kernel", "", len, C::new(0.0, 0.0))?;
                h[0] = row[0];
                // Above first, then below: where they share an index, below wins.
                for d in 1..n {
                    h[len - d] = row[d];
                }
                for d in 1..n {
                    h[d] = lambda * row[n - d];
                }
                let corner = (len + 1 - n..n)
                    .map(|d| row[d] - lambda * row[n + d - len])
                    .collect();
                plan(len, FftDirection::Forward).process(&mut h);
                let lf = len as f64;
                h.iter_mut().for_each(|z| *z /= lf);
                Kernel::Convolution {
                    len,
                    product: SpectralProduct::new(h, FftDirection::Forward, None, None),
                    corner,
                }
            }
        };
        let mu = if exp == 0 {
            mu_k
        } else {
            let mut mu = mu_k;
            scale_pow2(&mut mu, exp);
            mu
        };
        Ok(Self {
            row: first_row,
            lambda,
            gamma,
            mu,
            exp,
            kernel,
            scratch: ScratchCache::new(),
            modal: std::sync::OnceLock::new(),
        })
    }

    /// The operator Ψ of the *column* convention: `first_column` is Ψ's first column, each
    /// later column is the previous one shifted down, and entries that wrap around **above**
    /// the diagonal are multiplied by λ:
    ///
    /// ```text
    /// Ψ[j,k] = c_{(j−k) mod N}     for j ≥ k,     Ψ[j,k] = λ·c_{(j−k) mod N}   for j < k.
    /// ```
    ///
    /// This is the α-circulant of parallel-in-time (ParaDiag) preconditioners, and it is
    /// Φ(c, λ)ᵀ. For λ ≠ 0 it is exactly the row-convention (1/λ)-circulant with first row
    /// (c_0, λc_{N−1}, …, λc_1), which is what is returned (so `lambda()` of the result is
    /// 1/λ). For λ = 0, Ψ is lower-triangular Toeplitz, which has no row-convention form:
    /// that case is an [`Error::InvalidArgument`]; use `LambdaCirculant::new(c, 0)` and
    /// [`apply_transpose`](Self::apply_transpose) instead.
    ///
    /// ```
    /// use lambdacirc::{Complex64, LambdaCirculant};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// let psi = LambdaCirculant::from_first_column(vec![c(1.0), c(2.0), c(3.0)], c(0.5))?;
    /// assert_eq!(psi.first_column(), vec![c(1.0), c(2.0), c(3.0)]);
    /// assert!((psi.to_dense()[(0, 1)] - c(1.5)).norm() < 1e-15); // λ·c_2 above the diagonal
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn from_first_column(first_column: Vec<C>, lambda: C) -> Result<Self> {
        if first_column.is_empty() {
            return Err(Error::Empty);
        }
        check_finite("first column", &first_column)?;
        check_finite("lambda", &[lambda])?;
        if lambda == C::new(0.0, 0.0) {
            return Err(Error::InvalidArgument(
                "from_first_column with lambda = 0 is a lower-triangular Toeplitz matrix, which \
                 has no row-convention form; use LambdaCirculant::new(c, 0) and apply_transpose"
                    .into(),
            ));
        }
        let inv = reciprocal(lambda);
        if !(inv.re.is_finite() && inv.im.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "from_first_column: the column-convention operator with lambda = {lambda} is the \
                 row-convention (1/lambda)-circulant, and 1/lambda overflows double precision \
                 (|lambda| = {:e} < 1/f64::MAX = 5.56e-309); build LambdaCirculant::new(c, lambda) \
                 and use its transposed products (apply_transpose; Python: x @ op) instead",
                lambda.norm()
            )));
        }
        let n = first_column.len();
        let mut row = try_with_capacity("the first row", "", n)?;
        row.push(first_column[0]);
        row.extend((1..n).map(|k| lambda * first_column[n - k]));
        Self::new(row, inv)
    }

    /// The dense N×N matrix, or [`Error::TooLarge`] when its N² entries cannot be allocated
    /// (checked before anything is allocated).
    pub fn try_to_dense(&self) -> Result<DMatrix<C>> {
        let n = self.n();
        let len = checked_len::<C>("the dense matrix", "apply the operator instead", n, n)?;
        // Reserve (and release) the buffer first: DMatrix allocates infallibly.
        drop(try_with_capacity::<C>(
            "the dense matrix",
            "apply the operator instead",
            len,
        )?);
        Ok(self.to_dense())
    }

    fn choose_method(n: usize, lambda: C) -> Method {
        let diagonal = is_smooth(n) && spectrum::scaling_condition(lambda, n) <= KAPPA_DIAGONAL;
        if n <= DIRECT_MAX || (n <= DIRECT_CONVOLUTION_MAX && !diagonal) {
            Method::Direct
        } else if diagonal {
            Method::Diagonal
        } else {
            Method::Convolution
        }
    }

    /// The size N.
    pub fn n(&self) -> usize {
        self.row.len()
    }

    /// The factor λ.
    pub fn lambda(&self) -> C {
        self.lambda
    }

    /// The first row m.
    pub fn first_row(&self) -> &[C] {
        &self.row
    }

    /// The first column: (m_0, λm_{N−1}, …, λm_1).
    pub fn first_column(&self) -> Vec<C> {
        let n = self.n();
        (0..n)
            .map(|j| {
                if j == 0 {
                    self.row[0]
                } else {
                    self.lambda * self.row[n - j]
                }
            })
            .collect()
    }

    /// The principal root γ = λ^(1/N) (see [`crate::spectrum`]).
    pub fn gamma(&self) -> C {
        self.gamma
    }

    /// The eigenvalues μ_l = m(γ e^{−2πil/N}), l = 0…N−1, in the paper's order.
    pub fn eigenvalues(&self) -> &[C] {
        &self.mu
    }

    /// The eigenvector basis T = D·F (built on first use and cached); an
    /// [`Error::InvalidArgument`] for λ = 0, which has no eigenbasis.
    pub fn modal_basis(&self) -> Result<&spectrum::ModalBasis> {
        if let Some(b) = self.modal.get() {
            return Ok(b);
        }
        let b = spectrum::ModalBasis::new(self.lambda, &self.mu)?;
        Ok(self.modal.get_or_init(|| b))
    }

    /// The product kernel this operator uses.
    pub fn method(&self) -> Method {
        match self.kernel {
            Kernel::Direct(_) => Method::Direct,
            Kernel::Diagonal { .. } => Method::Diagonal,
            Kernel::Split { .. } | Kernel::Convolution { .. } => Method::Convolution,
        }
    }

    /// κ(D) = max(|λ|, 1/|λ|)^((N−1)/N), the condition number of the eigenvector scaling.
    pub fn scaling_condition(&self) -> f64 {
        spectrum::scaling_condition(self.lambda, self.n())
    }

    /// The dense N×N matrix (for tests and small N only: O(N²) memory). For an N whose N²
    /// entries may not fit in memory use [`try_to_dense`](Self::try_to_dense), which reports
    /// that as an error where this aborts.
    pub fn to_dense(&self) -> DMatrix<C> {
        let n = self.n();
        DMatrix::from_fn(n, n, |j, k| {
            let m = self.row[(k + n - j) % n];
            if k >= j {
                m
            } else {
                self.lambda * m
            }
        })
    }

    /// Length of the scratch buffer [`apply_with_scratch`](Self::apply_with_scratch) needs
    /// (the buffers of Φx's kernel; for the direct sum N rounded up to a multiple of 4).
    pub fn scratch_len(&self) -> usize {
        match &self.kernel {
            Kernel::Direct(taps) => taps.scratch_len(),
            Kernel::Diagonal(p) => p.scratch_len(),
            Kernel::Split { circ, skew } => self.n() + circ.scratch_len().max(skew.scratch_len()),
            Kernel::Convolution { len, product, .. } => len + product.scratch_len(),
        }
    }

    /// Scratch for `op`: Φᵀx and Φᴴx need N more, in front, for the reversed input. The
    /// pool's buffers grow to this on the first transposed product, so an operator used only
    /// for Φx never holds those N.
    fn scratch_len_for(&self, op: Op) -> usize {
        match (&self.kernel, op) {
            (Kernel::Direct(_), _) | (_, Op::N) => self.scratch_len(),
            _ => self.n() + self.scratch_len(),
        }
    }

    /// Φx, allocating the result.
    pub fn apply(&self, x: &[C]) -> Result<Vec<C>> {
        let mut y = vec![C::new(0.0, 0.0); self.n()];
        self.apply_into(x, &mut y)?;
        Ok(y)
    }

    /// Φx into `y`. Allocates nothing once the operator's scratch pool is warm (after the
    /// first call on a thread that is not running another product concurrently).
    pub fn apply_into(&self, x: &[C], y: &mut [C]) -> Result<()> {
        self.pooled(x, y, Op::N)
    }

    /// Φᵀx, allocating the result.
    pub fn apply_transpose(&self, x: &[C]) -> Result<Vec<C>> {
        let mut y = vec![C::new(0.0, 0.0); self.n()];
        self.apply_transpose_into(x, &mut y)?;
        Ok(y)
    }

    /// Φᵀx into `y`.
    pub fn apply_transpose_into(&self, x: &[C], y: &mut [C]) -> Result<()> {
        self.pooled(x, y, Op::T)
    }

    /// Φᴴx (the adjoint), allocating the result.
    pub fn apply_adjoint(&self, x: &[C]) -> Result<Vec<C>> {
        let mut y = vec![C::new(0.0, 0.0); self.n()];
        self.apply_adjoint_into(x, &mut y)?;
        Ok(y)
    }

    /// Φᴴx into `y`.
    pub fn apply_adjoint_into(&self, x: &[C], y: &mut [C]) -> Result<()> {
        self.pooled(x, y, Op::H)
    }

    /// Φx into `y` with caller-provided scratch of length ≥ [`scratch_len`](Self::scratch_len)
    /// (rustfft style; never locks, and allocates only on the slow path of "Range", for an x
    /// whose largest part lies outside [2^−400, 2^400)). On error the contents of `y` are
    /// unspecified.
    pub fn apply_with_scratch(&self, x: &[C], y: &mut [C], scratch: &mut [C]) -> Result<()> {
        self.check_len(x, y)?;
        if scratch.len() < self.scratch_len() {
            return Err(Error::LengthMismatch {
                expected: self.scratch_len(),
                actual: scratch.len(),
            });
        }
        let q = self.kernel_apply(x, y, scratch, Op::N);
        self.finish(x, y, Op::N, suspect(q), Some(scratch))
    }

    /// Φ applied to each of the B vectors stored contiguously (row-major B×N) in `x`, into `y`.
    /// Large batches are split over the rayon thread pool. On error the contents of `y` are
    /// unspecified.
    pub fn apply_batch_into(&self, x: &[C], y: &mut [C]) -> Result<()> {
        self.batch(x, y, Op::N)
    }

    /// Φᵀ applied to each vector of a B×N batch.
    pub fn apply_transpose_batch_into(&self, x: &[C], y: &mut [C]) -> Result<()> {
        self.batch(x, y, Op::T)
    }

    /// Φᴴ applied to each vector of a B×N batch.
    pub fn apply_adjoint_batch_into(&self, x: &[C], y: &mut [C]) -> Result<()> {
        self.batch(x, y, Op::H)
    }

    pub(crate) fn batch(&self, x: &[C], y: &mut [C], op: Op) -> Result<()> {
        let n = self.n();
        if x.len() == n {
            // One vector: skip the three integer divisions below. Measured at N = 64
            // (interleaved A/B runs): `apply_into` took 0.95–0.96 of its time without this
            // shortcut (and the one in `rows_with`), Python's `op @ x` 0.96–0.97.
            return self.pooled(x, y, op);
        }
        if !x.len().is_multiple_of(n) {
            return Err(Error::BatchShape { n, len: x.len() });
        }
        if y.len() != x.len() {
            return Err(Error::LengthMismatch {
                expected: x.len(),
                actual: y.len(),
            });
        }
        let rows = x.len() / n;
        // Split only when each task has enough work to pay for the hand-off (~32k points).
        const MIN_POINTS_PER_TASK: usize = 1 << 15;
        let per_task = (MIN_POINTS_PER_TASK / n).max(1);
        let workers = rayon::current_num_threads();
        let suspect = if rows <= per_task || workers == 1 {
            self.rows(x, y, op)?
        } else {
            use rayon::prelude::*;
            // One pooled buffer holds a scratch region for each worker of the current pool,
            // so that a warm operator's parallel batches allocate nothing, whichever workers
            // happen to run their tasks.
            // Regions start 128 bytes apart at least (padding `GAP`), so that no cache line
            // is written by two workers (with adjacent regions, (4096, 64) batches ran at the
            // serial speed: 1.70 against 0.91 ms).
            const GAP: usize = 8;
            let len = self.scratch_len_for(op);
            let stride = len.next_multiple_of(GAP) + GAP;
            let all_len = checked_len::<C>("the batch's scratch", "", workers, stride)?;
            let mut all = self.scratch.take(all_len)?;
            let regions = Regions(all.as_mut_ptr());
            let suspect = x
                .par_chunks(per_task * n)
                .zip(y.par_chunks_mut(per_task * n))
                .map(|(xs, ys)| match rayon::current_thread_index() {
                    Some(i) if i < workers => {
                        // SAFETY: `all` holds workers·stride entries and outlives the parallel
                        // iterator. Worker i of the pool uses only region i; a worker runs one
                        // task at a time to completion (`rows_with` never calls into rayon, so
                        // no other task is stolen onto this thread while it runs), and the
                        // index of a thread is unique within its pool, so tasks that run at
                        // the same time have disjoint regions (len ≤ stride).
                        let s =
                            unsafe { std::slice::from_raw_parts_mut(regions.at(i * stride), len) };
                        Ok(self.rows_with(xs, ys, s, op))
                    }
                    _ => self.rows(xs, ys, op),
                })
                .reduce(|| Ok(false), |a, b| Ok(a? | b?));
            self.scratch.give(all);
            suspect?
        };
        self.finish(x, y, op, suspect, None)
    }

    /// Products of consecutive rows with one pooled scratch buffer; whether some row needs
    /// the slow path ([`finish`](Self::finish)).
    fn rows(&self, x: &[C], y: &mut [C], op: Op) -> Result<bool> {
        let mut s = self.scratch.take(self.scratch_len_for(op))?;
        let suspect = self.rows_with(x, y, &mut s, op);
        self.scratch.give(s);
        Ok(suspect)
    }

    /// Products of consecutive rows with the given scratch (≥ scratch_len_for(op)); whether
    /// some row needs the slow path.
    fn rows_with(&self, x: &[C], y: &mut [C], s: &mut [C], op: Op) -> bool {
        let n = self.n();
        if x.len() == n {
            return suspect(self.kernel_apply(x, y, s, op));
        }
        let mut any = false;
        for (xi, yi) in x.chunks_exact(n).zip(y.chunks_exact_mut(n)) {
            any |= suspect(self.kernel_apply(xi, yi, s, op));
        }
        any
    }

    /// After the kernels ran on every row of x into y: the scaling back by 2^exp of an
    /// operator with extreme entries, and the slow path of "Range" when some row was
    /// `suspect`: x is checked for non-finite entries ([`Error::NonFinite`] with the index),
    /// and each row whose largest part lies outside [2^−X_EXP_SAFE, 2^X_EXP_SAFE) is
    /// recomputed on x·2^−t and scaled by 2^(exp+t). `scratch`: the caller's, or None for a
    /// pooled one.
    fn finish(
        &self,
        x: &[C],
        y: &mut [C],
        op: Op,
        suspect: bool,
        scratch: Option<&mut [C]>,
    ) -> Result<()> {
        if !suspect {
            scale_pow2(y, self.exp);
            return Ok(());
        }
        check_finite("x", x)?;
        let n = self.n();
        let mut pooled: Option<Box<Vec<C>>> = None;
        let mut scaled: Vec<C> = Vec::new();
        let mut scratch = scratch;
        for (xi, yi) in x.chunks_exact(n).zip(y.chunks_exact_mut(n)) {
            match max_exponent(xi) {
                Some(t) if !(-X_EXP_SAFE..X_EXP_SAFE).contains(&t) => {
                    if scaled.is_empty() {
                        scaled = try_with_capacity("the rescaled x", "", n)?;
                    }
                    scaled.clear();
                    scaled.extend_from_slice(xi);
                    scale_pow2(&mut scaled, -t);
                    let s: &mut [C] = match (scratch.as_deref_mut(), &mut pooled) {
                        (Some(s), _) => s,
                        (None, Some(b)) => b.as_mut_slice(),
                        (None, p @ None) => p
                            .insert(self.scratch.take(self.scratch_len_for(op))?)
                            .as_mut_slice(),
                    };
                    self.kernel_apply(&scaled, yi, s, op);
                    // exp + t cannot overflow: both are exponents of doubles.
                    scale_pow2(yi, self.exp + t);
                }
                _ => scale_pow2(yi, self.exp),
            }
        }
        if let Some(s) = pooled {
            self.scratch.give(s);
        }
        Ok(())
    }

    fn check_len(&self, x: &[C], y: &[C]) -> Result<()> {
        let n = self.n();
        if x.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: x.len(),
            });
        }
        if y.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: y.len(),
            });
        }
        Ok(())
    }

    fn pooled(&self, x: &[C], y: &mut [C], op: Op) -> Result<()> {
        self.check_len(x, y)?;
        let suspect = self.rows(x, y, op)?;
        self.finish(x, y, op, suspect, None)
    }

    /// A product without the length checks (callers inside the crate have checked); errors
    /// only for a non-finite x or when the scratch cannot be allocated.
    pub(crate) fn apply_unchecked(&self, x: &[C], y: &mut [C], op: Op) -> Result<()> {
        let suspect = self.rows(x, y, op)?;
        self.finish(x, y, op, suspect, None)
    }

    /// The kernels, on the kernel data 2^−exp·Φ. `x`, `y` have length N, `scratch` length ≥
    /// scratch_len_for(op). Returns a squared norm q of x accumulated alongside a pass the
    /// kernel makes anyway, within [κ⁻², κ²]·‖x‖² and non-finite for a non-finite x (see
    /// [`SpectralProduct::apply`]); [`suspect`] reads it.
    ///
    /// Φᵀ = JΦJ and Φᴴ = J·conj(Φ·conj(J·)) (J the reversal): the input is reversed (and
    /// conjugated) into the first N of `scratch`, Φ is applied with the rest, and the map is
    /// undone on y.
    fn kernel_apply(&self, x: &[C], y: &mut [C], scratch: &mut [C], op: Op) -> f64 {
        let n = self.n();
        if let Kernel::Direct(taps) = &self.kernel {
            return taps.apply(x, y, op != Op::N, op == Op::H, scratch);
        }
        if op == Op::N {
            return self.kernel_n(x, y, scratch);
        }
        let (xin, rest) = scratch.split_at_mut(n);
        let conj = op == Op::H;
        for (d, s) in xin.iter_mut().zip(x.iter().rev()) {
            *d = if conj { s.conj() } else { *s };
        }
        let q = self.kernel_n(xin, y, rest);
        unmap(y, conj);
        q
    }

    /// y = Φx by the FFT kernels.
    fn kernel_n(&self, x: &[C], y: &mut [C], scratch: &mut [C]) -> f64 {
        match &self.kernel {
            Kernel::Direct(_) => unreachable!("the direct kernel has no FFT form"),
            Kernel::Diagonal(p) => p.apply(x, y, Dest::Work, scratch),
            Kernel::Split { circ, skew } => {
                let (t, s) = scratch.split_at_mut(self.n());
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
                let off = *len + 1 - self.n();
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

/// The most bytes [`LambdaCirculant::new`] allocates for N with `method` besides the row it
/// owns (u128: exact for every N), from the buffers it builds (16 bytes per complex entry):
/// μ and the temporary γ^k (2N), then the direct sum's taps (2N); the diagonal kernel's μ/N,
/// its copy in the plans' order (2N) and the FFT plans (rustfft's two ≤ 5N, tfhe-fft's
/// ≤ 4N, by the estimates of [`crate::plans`]) with D, D⁻¹ (≤ 2·4096 or O(√N) entries);
/// the split kernel's two parts (a row, its γ^k, μ and its copy each: 8N) with their plans
/// (5N); the convolution's symbol of length L, its spectrum's copy (2L) and the plans of L
/// (three, 7.5L). The allocation itself is infallible in places (rustfft's plans, nalgebra),
/// so [`preflight`] checks this total first.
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
fn preflight(n: usize, method: Method) -> Result<()> {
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
fn convolution_len(n: usize) -> usize {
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
/// AVX-512 and 0.65·P with it:
///
/// * On the 2-core EPYC (AVX2; standalone harness, one run), rustfft's pair of the 7-smooth
///   lengths in (P/2, P) against tfhe-fft's unordered pair of length P: at 0.55–0.65·P
///   0.56–0.95× (0.99–1.08× for a few from 2^17 on, where products use the factored form
///   instead), at 0.75·P 0.84–0.96×, at 0.85·P and above 1.13–1.77×.
/// * On the 2-core Xeon (Skylake-SP, AVX-512; the whole λ = 1 product, interleaved rounds,
///   median ratio to the 2^16 or 2^17 product of the same run, 7-smooth against P): at
///   0.55·P N = 18137 0.70 against 0.83 and 72568 4.14 against 5.33 (7-smooth faster), at
///   0.65·P 1315, 5280 and 21166 equal within 5% and 85737 6.82 against 5.36, at 0.69·P
///   90001 2.68 against 2.20, at 0.74–0.77·P 12007 0.22 against 0.17, 25013 0.63 against
///   0.50 and 100003 2.75–3.31 against 2.38–2.78 (three runs; P faster). Below 512 (one
///   run each, the product with P or P/2 against the one with the 7-smooth length, the only
///   lengths before tfhe-fft's pair came down to 64): N = 23 (64 against 48) 0.84, 33 (64 with
///   e = 1, against 70) 0.45, 53 (128 against 112) 0.72, 97 (256 against 196) 0.52 and 101
///   (256 against 210) 0.48.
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

/// 1/λ, as `1/λ` in complex arithmetic where that is safe (|λ| ∈ [2^−500, 2^500], so the
/// result is bit-identical to it), and by Smith's algorithm elsewhere, which forms no |λ|²
/// and so neither overflows nor underflows where 1/λ fits (λ = 1e−200: 1e200, where
/// 1/λ gives ∞). λ ≠ 0.
pub(crate) fn reciprocal(lambda: C) -> C {
    let (a, b) = (lambda.re, lambda.im);
    let m = a.abs().max(b.abs());
    if (pow2(-500)..=pow2(500)).contains(&m) {
        return C::new(1.0, 0.0) / lambda;
    }
    if a.abs() >= b.abs() {
        let r = b / a;
        let d = a + b * r;
        C::new(1.0 / d, -r / d)
    } else {
        let r = a / b;
        let d = a * r + b;
        C::new(r / d, -1.0 / d)
    }
}

/// Undo the input map of Φᵀ/Φᴴ in [`LambdaCirculant::kernel_apply`] on y: reverse, and
/// conjugate for Φᴴ.
fn unmap(y: &mut [C], conj: bool) {
    y.reverse();
    if conj {
        y.iter_mut().for_each(|z| *z = z.conj());
    }
}

/// The base of a scratch buffer shared by the tasks of a parallel batch, each of which uses
/// its own region (see `batch`).
struct Regions(*mut C);

// SAFETY: the pointer is only used to form disjoint regions, one per rayon worker (see the
// SAFETY comment in `batch`).
unsafe impl Sync for Regions {}
unsafe impl Send for Regions {}

impl Regions {
    /// The pointer to entry `offset`.
    fn at(&self, offset: usize) -> *mut C {
        self.0.wrapping_add(offset)
    }
}

/// A cache of scratch buffers: one lock-free slot (the common case of one product at a
/// time costs two atomic swaps) and a mutex-guarded overflow list for concurrent products.
///
/// Buffers travel as `Box<Vec<C>>`: the box is the thin pointer the atomic slot needs, and
/// keeping it boxed in the overflow list means moving a buffer never allocates.
#[allow(clippy::vec_box, clippy::box_collection)]
struct ScratchCache {
    slot: AtomicPtr<Vec<C>>,
    spare: Mutex<Vec<Box<Vec<C>>>>,
}

#[allow(clippy::box_collection)]
impl ScratchCache {
    fn new() -> Self {
        Self {
            slot: AtomicPtr::new(std::ptr::null_mut()),
            spare: Mutex::new(Vec::new()),
        }
    }

    /// A buffer of at least `len` entries (a pooled one, grown if it is shorter), or
    /// [`Error::TooLarge`] if it cannot be grown (the pooled buffer is kept).
    fn take(&self, len: usize) -> Result<Box<Vec<C>>> {
        let p = self.slot.swap(std::ptr::null_mut(), Ordering::Acquire);
        let mut s = if p.is_null() {
            let spare = self.spare.lock().unwrap_or_else(|e| e.into_inner()).pop();
            spare.unwrap_or_else(|| Box::new(Vec::new()))
        } else {
            // SAFETY: a non-null slot pointer always comes from `Box::into_raw` in `give`, and
            // the swap transferred its unique ownership to this thread.
            unsafe { Box::from_raw(p) }
        };
        if s.len() < len {
            if s.try_reserve_exact(len - s.len()).is_err() {
                self.give(s);
                return Err(Error::TooLarge {
                    what: "the product's scratch",
                    bytes: crate::alloc::bytes_of::<C>(len as u128),
                    hint: "",
                });
            }
            s.resize(len, C::new(0.0, 0.0));
        }
        Ok(s)
    }

    fn give(&self, s: Box<Vec<C>>) {
        let p = Box::into_raw(s);
        let published = self
            .slot
            .compare_exchange(
                std::ptr::null_mut(),
                p,
                Ordering::Release,
                Ordering::Relaxed,
            )
            .is_ok();
        if !published {
            // SAFETY: `p` came from `Box::into_raw` just above and was not published (the
            // exchange failed, so the slot still holds another buffer).
            let s = unsafe { Box::from_raw(p) };
            self.spare.lock().unwrap_or_else(|e| e.into_inner()).push(s);
        }
    }
}

impl Drop for ScratchCache {
    fn drop(&mut self) {
        let p = *self.slot.get_mut();
        if !p.is_null() {
            // SAFETY: as in `take`; `&mut self` means no other thread can see the slot.
            drop(unsafe { Box::from_raw(p) });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// try_to_dense of an operator whose dense matrix needs 256 GiB is an error before
    /// anything is allocated (to_dense aborts); a small one is the dense matrix.
    #[test]
    fn huge_dense_matrices_are_too_large() {
        let n = 1 << 17;
        let op = LambdaCirculant::new(vec![C::new(1.0, 0.0); n], C::new(-1.0, 0.0)).unwrap();
        let e = op.try_to_dense().unwrap_err();
        assert_eq!(
            e.to_string(),
            "the dense matrix needs 274877906944 bytes (256.0 GiB), more than can be \
             allocated; apply the operator instead"
        );
        let small =
            LambdaCirculant::new(vec![C::new(1.0, 0.0), C::new(2.0, 0.0)], C::new(3.0, 0.0))
                .unwrap();
        assert_eq!(small.try_to_dense().unwrap(), small.to_dense());
    }

    /// The lengths the tests in `tests/accuracy.rs` rely on, and the rule's three branches.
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
        // 7-smooth 131712 = 0.50·262144, with and without (tests/accuracy.rs: the factored form).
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
