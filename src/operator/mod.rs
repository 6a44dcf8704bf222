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
//!   the O(N²) sum itself, vectorised over rows (`src/direct/`).
//! * [`Method::Diagonal`]: Φ = D·Circ·D⁻¹ with D = diag(γ^k) and Circ the circulant with first
//!   row m_k γ^k, so Φx = D·F(μ/N ⊙ F⁻¹(D⁻¹x)) with two length-N FFTs. Rounding errors are
//!   amplified by κ(D) = max(|λ|, 1/|λ|)^((N−1)/N) ([`crate::spectrum::scaling_condition`]),
//!   so this kernel is used only when κ(D) ≤ 100 (`KAPPA_DIAGONAL` in `src/kernel/choice.rs`) and N is
//!   7-smooth.
//! * [`Method::Convolution`], for every other case, in one of two forms. For 7-smooth N,
//!   Φ = Circ(a) + Skew(b), a circulant plus a skew-circulant with first rows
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
//!   (see `NORM_SQR_MIN` in `range.rs`), so every x beyond [2^−400, 2^400) is caught.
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
//! λ ≠ 1, and for every λ from 2^16, they take
//! the radix-4 form of `src/fft/radix4/`: four quarter-length products (the Chinese remainder
//! theorem for z^N − λ), with D⁻¹, D and one radix-4 butterfly stage of each FFT fused into
//! one pass on each side. Other 7-smooth lengths use rustfft, from N = 2^17 on (2^18 for the
//! split kernel's two products) in the four-step (Bailey) factorisation with D, μ and the
//! twiddles folded into three passes whose transforms run in L1. The convolution kernel
//! (N not 7-smooth) takes a power of two when that is cheaper than the 7-smooth length, and
//! may take one shorter than 2N − 1, with the e(e+1)/2 products of the aliased corner
//! corrected directly (e = 2N − 1 − L; `convolution_len` in `src/kernel/choice.rs` has the rule).
//! The reference for speed is a bare rustfft forward + inverse pair of length N
//! (`benches/targets.rs`; figures in `docs/performance.md`).
//!
//! Products allocate nothing after the first call (but on the slow path of "Range", which
//! allocates the rescaled x): scratch comes from a lock-free one-slot
//! cache, with a mutex-guarded overflow list for concurrent products; a parallel batch takes
//! one buffer with a region per rayon worker, so it does not depend on which workers run its
//! tasks. The one exception is rayon's, not ours: a batch split across the pool is one job
//! injected into rayon's global queue, which allocates a 63-slot block once per 63 such calls
//! (`tests/alloc.rs` counts every thread's allocations).
//!
//! # Layout
//! This file holds the type, its constructors and accessors, and the product API
//! ([`LambdaCirculant::apply`], [`apply_into`](LambdaCirculant::apply_into),
//! [`apply_with_scratch`](LambdaCirculant::apply_with_scratch), with [`Op`] choosing Φ, Φᵀ
//! or Φᴴ). The kernels live in `src/kernel/`: `choice.rs` chooses and builds the kernel and
//! applies it to one vector; `real.rs` the real-data kernels; `batch.rs` runs either over
//! one or several vectors (serially or on rayon) and finishes each product; `range.rs` says
//! when an input must be rescaled; `scratch.rs` is the scratch pool.

pub(crate) use crate::kernel::ToeplitzProducts;
pub(crate) use crate::kernel::DIRECT_MAX;
pub use crate::kernel::{Method, Op};
// Read by the Python module's constants (which the bindings are dropping).
#[cfg(feature = "python")]
pub(crate) use crate::kernel::{DIRECT_CONVOLUTION_MAX, KAPPA_DIAGONAL};

use crate::alloc::{checked_len, try_filled, try_with_capacity};
use crate::error::{check_finite, Error, Result};
use crate::kernel::{
    choose_method, preflight, reciprocal, row_of_column, Batch, Circulant, RealKernel,
};
use crate::pow2::scale_pow2;
use crate::scalar::{Pair, Scalar};
use crate::spectrum;
use nalgebra::DMatrix;
use num_complex::Complex64;

type C = Complex64;

/// A λ-circulant matrix Φ of size N×N, stored as its first row (O(N) memory; never dense).
///
/// It owns its FFT plans and a pool of scratch buffers, is `Send + Sync`, and can be shared
/// between threads: concurrent products each take their own scratch.
pub struct LambdaCirculant {
    row: Vec<C>,
    lambda: C,
    gamma: C,
    mu: Vec<C>,
    /// The product kernels (complex, and real built on the first real product) and the
    /// scratch pool (`src/kernel/`).
    product: Circulant,
    modal: std::sync::OnceLock<spectrum::ModalBasis>,
    /// Whether the first row and λ are real ([`LambdaCirculant::is_real`]).
    real: bool,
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
            product: self.product.clone(),
            modal: self.modal.clone(),
            real: self.real,
        }
    }
}

/// The memory check [`LambdaCirculant::new`] makes for size `n` and factor `lambda` before it
/// builds anything (its only error that depends on λ for a given finite first row): an
/// [`Error::TooLarge`] when the tables and plans of the kernel it would choose cannot be
/// allocated. For callers that need the spectrum at many λ without the product kernel.
pub(crate) fn construction_check(n: usize, lambda: C) -> Result<()> {
    preflight(n, choose_method(n, lambda))
}

impl LambdaCirculant {
    /// The λ-circulant with first row `first_row` and factor `lambda`.
    ///
    /// Errors: [`Error::Empty`] for an empty row, [`Error::NonFinite`] for NaN/∞ in the row
    /// or in λ.
    ///
    /// ```
    /// use lambdacirc::{Complex64, LambdaCirculant, Op};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// // The skew-circulant with first row (1, 2, 3).
    /// let phi = LambdaCirculant::new(vec![c(1.0), c(2.0), c(3.0)], c(-1.0))?;
    /// let y = phi.apply(&[c(1.0), c(0.0), c(0.0)], Op::Plain)?; // the first column: (1, −3, −2)
    /// assert!((y[1] - c(-3.0)).norm() < 1e-14 && (y[2] - c(-2.0)).norm() < 1e-14);
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn new(first_row: Vec<C>, lambda: C) -> Result<Self> {
        Self::build(first_row, None, lambda)
    }

    /// The λ-circulant with first row `first_row` whose eigenvalues `eigenvalues` (in the
    /// order of [`eigenvalues`](Self::eigenvalues)) the caller has already: as
    /// [`new`](Self::new), but the kernel takes them as given instead of computing them by
    /// an FFT, and [`eigenvalues`](Self::eigenvalues) returns them as given. For a caller
    /// that made the row as the inverse FFT of the spectrum (a preconditioner given by its
    /// eigenvalues); the two must agree to rounding (a few ε·log₂N·max|μ|), which is the
    /// caller's to ensure.
    ///
    /// Errors: those of [`new`](Self::new), [`Error::InvalidArgument`] when the lengths
    /// differ, [`Error::NonFinite`] for NaN/∞ among the eigenvalues.
    pub(crate) fn with_eigenvalues(
        first_row: Vec<C>,
        eigenvalues: Vec<C>,
        lambda: C,
    ) -> Result<Self> {
        if eigenvalues.len() != first_row.len() {
            return Err(Error::InvalidArgument(format!(
                "{} eigenvalues for a first row of length {}",
                eigenvalues.len(),
                first_row.len()
            )));
        }
        check_finite("eigenvalues", &eigenvalues)?;
        Self::build(first_row, Some(eigenvalues), lambda)
    }

    /// [`new`](Self::new), or [`with_eigenvalues`](Self::with_eigenvalues) when `given` holds
    /// the (checked) eigenvalues.
    fn build(first_row: Vec<C>, given: Option<Vec<C>>, lambda: C) -> Result<Self> {
        if first_row.is_empty() {
            return Err(Error::Empty);
        }
        check_finite("first row", &first_row)?;
        check_finite("lambda", &[lambda])?;
        let n = first_row.len();
        let method = choose_method(n, lambda);
        preflight(n, method)?;
        let gamma = spectrum::principal_root(lambda, n);
        // The kernels are built from 2^−exp·m (see "Range").
        let (product, mu) = match given {
            Some(mu) => (
                Circulant::with_eigenvalues(&first_row, &mu, lambda, method)?,
                mu,
            ),
            None => {
                let (product, mut mu_k) = Circulant::new(&first_row, lambda, method)?;
                scale_pow2(&mut mu_k, product.exp());
                (product, mu_k)
            }
        };
        let real = lambda.im == 0.0 && first_row.iter().all(|m| m.im == 0.0);
        Ok(Self {
            row: first_row,
            lambda,
            gamma,
            mu,
            product,
            modal: std::sync::OnceLock::new(),
            real,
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
    /// [`apply`](Self::apply) with [`Op::Transpose`] instead.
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
                 has no row-convention form; use LambdaCirculant::new(c, 0) and apply(x, Op::Transpose)"
                    .into(),
            ));
        }
        let inv = reciprocal(lambda);
        if !(inv.re.is_finite() && inv.im.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "from_first_column: the column-convention operator with lambda = {lambda} is the \
                 row-convention (1/lambda)-circulant, and 1/lambda overflows double precision \
                 (|lambda| = {:e} < 1/f64::MAX = 5.56e-309); build LambdaCirculant::new(c, lambda) \
                 and use its transposed products (apply(x, Op::Transpose); Python: x @ op) instead",
                lambda.norm()
            )));
        }
        let row = row_of_column(&first_column, lambda)?;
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

    /// The size N.
    #[must_use]
    pub fn n(&self) -> usize {
        self.row.len()
    }

    /// The factor λ.
    #[must_use]
    pub fn lambda(&self) -> C {
        self.lambda
    }

    /// The first row m.
    #[must_use]
    pub fn first_row(&self) -> &[C] {
        &self.row
    }

    /// The first column: (m_0, λm_{N−1}, …, λm_1).
    #[must_use]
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
    #[must_use]
    pub fn gamma(&self) -> C {
        self.gamma
    }

    /// The eigenvalues μ_l = m(γ e^{−2πil/N}), l = 0…N−1, in the paper's order.
    #[must_use]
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
    #[must_use]
    pub fn method(&self) -> Method {
        self.product.method()
    }

    /// κ(D) = max(|λ|, 1/|λ|)^((N−1)/N), the condition number of the eigenvector scaling.
    #[must_use]
    pub fn scaling_condition(&self) -> f64 {
        spectrum::scaling_condition(self.lambda, self.n())
    }

    /// The dense N×N matrix (for tests and small N only: O(N²) memory). For an N whose N²
    /// entries may not fit in memory use [`try_to_dense`](Self::try_to_dense), which reports
    /// that as an error where this aborts.
    #[must_use]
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

    /// Length of the (complex) scratch buffer
    /// [`apply_with_scratch`](Self::apply_with_scratch) needs on vectors of the field S for
    /// every [`Op`]: for complex vectors the buffers of the kernel, and for Φᵀx, Φᴴx of the
    /// FFT kernels N more for the reversed input (Φx alone is content with N less, which is
    /// what `apply_with_scratch` checks); for real vectors the real kernel's buffers (carved
    /// out of the complex scratch, two reals per entry), building that kernel.
    ///
    /// Errors: for S = f64, [`Error::InvalidArgument`] naming the complex entry (or λ) when
    /// the operator is not real ([`is_real`](Self::is_real)); never for complex vectors.
    pub fn scratch_len<S: Scalar>(&self) -> Result<usize> {
        if S::REAL {
            Ok(self.real_batch()?.scratch_len_for::<f64>(Op::Transpose))
        } else {
            Ok(self.complex_scratch_len())
        }
    }

    /// [`scratch_len`](Self::scratch_len) of the complex products.
    pub(crate) fn complex_scratch_len(&self) -> usize {
        self.product.batch().scratch_len_for::<C>(Op::Transpose)
    }

    /// Φx, Φᵀx or Φᴴx (`op`) on complex or real vectors (S = [`Complex64`] or f64),
    /// allocating the result: x holds one vector of length N, or several back to back (a
    /// length that is a multiple of N; each is mapped, as by [`apply_into`](Self::apply_into)).
    ///
    /// Real x (S = f64) takes the real-data products of a real operator
    /// ([`is_real`](Self::is_real)), by real FFTs (about half the work of the complex product
    /// on the same data; `src/fft/real/` has the kernels, built on the first call); there
    /// [`Op::Adjoint`] is [`Op::Transpose`] (Φ is real). Same accuracy and range as the
    /// complex products (module docs).
    ///
    /// Errors: [`Error::BatchShape`] (naming both lengths) when x's length is not a multiple
    /// of N (or, for real x, x is empty), [`Error::NonFinite`] with the index for NaN/∞ in x,
    /// [`Error::TooLarge`] when the result or the scratch cannot be allocated; for real x,
    /// [`Error::InvalidArgument`] naming the complex entry (or λ) when the operator is not
    /// real.
    ///
    /// ```
    /// use lambdacirc::{Complex64, LambdaCirculant, Op};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// let phi = LambdaCirculant::new(vec![c(1.0), c(2.0), c(3.0)], c(-1.0))?;
    /// let y = phi.apply(&[c(1.0), c(0.0), c(0.0)], Op::Transpose)?; // the first row
    /// assert!((y[1] - c(2.0)).norm() < 1e-14 && (y[2] - c(3.0)).norm() < 1e-14);
    /// // Two vectors back to back: each is mapped.
    /// let yy = phi.apply(&[c(1.0), c(0.0), c(0.0), c(1.0), c(0.0), c(0.0)], Op::Plain)?;
    /// assert_eq!(yy[..3], yy[3..]);
    /// // Real data on a real operator: the real products.
    /// assert!(phi.is_real());
    /// let y = phi.apply(&[1.0, 0.0, 0.0], Op::Plain)?; // the first column: (1, −3, −2)
    /// assert!((y[1] + 3.0).abs() < 1e-14 && (y[2] + 2.0).abs() < 1e-14);
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn apply<S: Scalar>(&self, x: &[S], op: Op) -> Result<Vec<S>> {
        let n = self.n();
        if S::REAL {
            // The operator is checked first, so a complex one is named whatever x's length.
            self.real_batch()?;
            if x.is_empty() {
                return Err(Error::BatchShape { n, len: 0 });
            }
        }
        let mut y = if x.len() == n {
            vec![S::ZERO; n]
        } else {
            if !x.len().is_multiple_of(n) {
                return Err(Error::BatchShape { n, len: x.len() });
            }
            try_filled("the product", "", x.len(), S::ZERO)?
        };
        self.apply_into(x, &mut y, op)?;
        Ok(y)
    }

    /// Φx, Φᵀx or Φᴴx (`op`; for real x [`Op::Adjoint`] = [`Op::Transpose`]) into `y` (of
    /// x's length): x holds one vector of length N, or several back to back, each mapped;
    /// batches large enough to pay for the hand-off are split over the rayon thread pool.
    /// Allocates nothing once the operator's scratch pool is warm (after the first call on a
    /// thread that is not running another product concurrently), but on the slow path for an
    /// x whose largest part lies outside [2^−400, 2^400). On error the contents of `y` are
    /// unspecified.
    ///
    /// Errors: as [`apply`](Self::apply), and [`Error::LengthMismatch`] when y's length is
    /// not x's.
    pub fn apply_into<S: Scalar>(&self, x: &[S], y: &mut [S], op: Op) -> Result<()> {
        match S::split(x, y) {
            Pair::Complex(x, y) => self.product.batch().run(x, y, op),
            Pair::Real(x, y) => self.real_batch()?.run(x, y, op),
        }
    }

    /// Φx, Φᵀx or Φᴴx (`op`) into `y` with caller-provided (complex) scratch of length ≥
    /// [`scratch_len::<S>`](Self::scratch_len) (rustfft style): x holds one vector or
    /// several back to back, mapped one after the other on this thread. Never locks, and
    /// allocates only on the slow path of "Range" (an x whose largest part lies outside
    /// [2^−400, 2^400)); for real x the half-length complex products inside (skew-circulant
    /// parts of the real kernels) take their scratch from their own pool, so the first call
    /// may allocate. On error the contents of `y` are unspecified.
    ///
    /// Errors: as [`apply_into`](Self::apply_into), and [`Error::LengthMismatch`] when the
    /// scratch is shorter than `op` needs.
    pub fn apply_with_scratch<S: Scalar>(
        &self,
        x: &[S],
        y: &mut [S],
        scratch: &mut [C],
        op: Op,
    ) -> Result<()> {
        match S::split(x, y) {
            Pair::Complex(x, y) => self.product.batch().run_with_scratch(x, y, scratch, op),
            Pair::Real(x, y) => self.real_batch()?.run_with_scratch(x, y, scratch, op),
        }
    }

    /// A product without the length checks (callers inside the crate have checked); errors
    /// only for a non-finite x or when the scratch cannot be allocated.
    pub(crate) fn apply_unchecked(&self, x: &[C], y: &mut [C], op: Op) -> Result<()> {
        self.product.batch().run_unchecked(x, y, op)
    }

    /// Whether the operator is real: every entry of the first row and λ have imaginary part
    /// zero (±0). A real operator has the real-data products: [`apply`](Self::apply) and its
    /// siblings on f64 vectors.
    #[must_use]
    pub fn is_real(&self) -> bool {
        self.real
    }

    /// The real kernel, built on first use; [`Error::InvalidArgument`] naming the complex
    /// entry (or λ) when the operator is not real.
    fn real_batch(&self) -> Result<Batch<'_, RealKernel>> {
        if !self.real {
            let why = if self.lambda.im != 0.0 {
                format!("lambda = {} is complex", self.lambda)
            } else {
                let k = self.row.iter().position(|m| m.im != 0.0).unwrap_or(0);
                format!("first row entry {k} = {} is complex", self.row[k])
            };
            return Err(Error::InvalidArgument(format!(
                "products on real vectors need a real operator (real first row and real \
                 lambda), but {why}; use complex vectors instead"
            )));
        }
        self.product.real_batch(&self.row, self.lambda.re)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
