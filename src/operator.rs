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
//! * [`Method::Direct`] (N ≤ 16): the O(N²) sum itself.
//! * [`Method::Diagonal`]: Φ = D·C·D⁻¹ with D = diag(γ^k) and C the circulant with first row
//!   m_k γ^k, so Φx = D·F(μ/N ⊙ F⁻¹(D⁻¹x)) with two length-N FFTs. Rounding errors are
//!   amplified by κ(D) = max(|λ|, 1/|λ|)^((N−1)/N) ([`crate::spectrum::scaling_condition`]),
//!   so this kernel is used only when κ(D) ≤ [`KAPPA_DIAGONAL`] and N is 7-smooth.
//! * [`Method::Convolution`]: one linear correlation c_j = Σ_k m_{k−j} x_k (−N < j < N)
//!   computed by a zero-padded cyclic convolution of 7-smooth length L ≥ 2N−1, then
//!   y_j = c_j + λ·c_{j−N}. No scaling is involved, so the normwise error is a few
//!   ε·log₂L·(1+|λ|)‖m‖‖x‖ for **every** λ, including 0 and |λ| = 1e±12.
//!
//! Transposes and adjoints reuse the same kernel: a λ-circulant is Toeplitz, hence
//! persymmetric, Φᵀ = JΦJ with J the reversal, and Φᴴ = J·conj(Φ·conj(J·)).

use crate::error::{check_finite, Error, Result};
use crate::fft::{is_smooth, next_smooth, plan};
use crate::spectrum;
use nalgebra::DMatrix;
use num_complex::Complex64;
use rustfft::{Fft, FftDirection};
use std::sync::{Arc, Mutex};

type C = Complex64;

/// Largest N for which products use the direct O(N²) sum.
pub const DIRECT_MAX: usize = 16;

/// Largest scaling condition κ(D) for which the diagonalised kernel is used. Its normwise
/// error grows like ε·κ(D): measured at N = 4096, 2.3e-15 at κ = 100, 8e-14 at 1e4 and 3e-10
/// at 1e8. At κ ≤ 100 it stays 40× inside the 1e-13 contract; beyond it the convolution
/// kernel is used.
pub const KAPPA_DIAGONAL: f64 = 100.0;

/// Which kernel an operator uses for its products (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The O(N²) sum, for N ≤ [`DIRECT_MAX`].
    Direct,
    /// D·F·diag(μ)·F⁻¹·D⁻¹ with two length-N FFTs.
    Diagonal,
    /// A linear correlation of length L ≥ 2N−1 folded with λ.
    Convolution,
}

/// Whether a product applies Φ, Φᵀ or Φᴴ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Op {
    N,
    T,
    H,
}

enum Kernel {
    Direct,
    Diagonal {
        /// γ^k, or `None` when λ = 1 (D = I).
        d: Option<Vec<C>>,
        /// γ^{−k}.
        dinv: Option<Vec<C>>,
        /// μ_l / N in the order the backward FFT produces (the paper's order).
        w: Vec<C>,
        fwd: Arc<dyn Fft<f64>>,
        bwd: Arc<dyn Fft<f64>>,
    },
    Convolution {
        len: usize,
        /// FFT of the correlation kernel h (h[0] = m_0, h[L−i] = m_i), divided by L.
        hhat: Vec<C>,
        fwd: Arc<dyn Fft<f64>>,
        bwd: Arc<dyn Fft<f64>>,
    },
}

/// Work space for one product. Get its size from [`LambdaCirculant::scratch_len`].
struct Scratch(Vec<C>);

/// A λ-circulant matrix Φ of size N×N, stored as its first row (O(N) memory; never dense).
///
/// It owns its FFT plans and a pool of scratch buffers, is `Send + Sync`, and can be shared
/// between threads: concurrent products each take their own scratch.
pub struct LambdaCirculant {
    row: Vec<C>,
    lambda: C,
    gamma: C,
    mu: Vec<C>,
    kernel: Kernel,
    pool: Mutex<Vec<Scratch>>,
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
    fn clone(&self) -> Self {
        Self::new(self.row.clone(), self.lambda).expect("a valid operator rebuilds")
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
        let gamma = spectrum::principal_root(lambda, n);
        let mu = spectrum::eigenvalues(&first_row, lambda);
        let method = Self::choose_method(n, lambda);
        let kernel = match method {
            Method::Direct => Kernel::Direct,
            Method::Diagonal => {
                let one = lambda == C::new(1.0, 0.0);
                let nf = n as f64;
                Kernel::Diagonal {
                    d: (!one).then(|| spectrum::root_powers(lambda, n, 1.0)),
                    dinv: (!one).then(|| spectrum::root_powers(lambda, n, -1.0)),
                    w: mu.iter().map(|z| z / nf).collect(),
                    fwd: plan(n, FftDirection::Forward),
                    bwd: plan(n, FftDirection::Inverse),
                }
            }
            Method::Convolution => {
                let len = next_smooth(2 * n - 1);
                let mut h = vec![C::new(0.0, 0.0); len];
                h[0] = first_row[0];
                for i in 1..n {
                    h[len - i] = first_row[i];
                }
                let fwd = plan(len, FftDirection::Forward);
                fwd.process(&mut h);
                let lf = len as f64;
                h.iter_mut().for_each(|z| *z /= lf);
                Kernel::Convolution {
                    len,
                    hhat: h,
                    fwd,
                    bwd: plan(len, FftDirection::Inverse),
                }
            }
        };
        Ok(Self {
            row: first_row,
            lambda,
            gamma,
            mu,
            kernel,
            pool: Mutex::new(Vec::new()),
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
        let n = first_column.len();
        let mut row = Vec::with_capacity(n);
        row.push(first_column[0]);
        row.extend((1..n).map(|k| lambda * first_column[n - k]));
        Self::new(row, C::new(1.0, 0.0) / lambda)
    }

    fn choose_method(n: usize, lambda: C) -> Method {
        if n <= DIRECT_MAX {
            Method::Direct
        } else if is_smooth(n) && spectrum::scaling_condition(lambda, n) <= KAPPA_DIAGONAL {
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

    /// The product kernel this operator uses.
    pub fn method(&self) -> Method {
        match self.kernel {
            Kernel::Direct => Method::Direct,
            Kernel::Diagonal { .. } => Method::Diagonal,
            Kernel::Convolution { .. } => Method::Convolution,
        }
    }

    /// κ(D) = max(|λ|, 1/|λ|)^((N−1)/N), the condition number of the eigenvector scaling.
    pub fn scaling_condition(&self) -> f64 {
        spectrum::scaling_condition(self.lambda, self.n())
    }

    /// The dense N×N matrix (for tests and small N only: O(N²) memory).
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

    /// Length of the scratch buffer [`apply_with_scratch`](Self::apply_with_scratch) needs.
    pub fn scratch_len(&self) -> usize {
        match &self.kernel {
            Kernel::Direct => 0,
            Kernel::Diagonal { fwd, bwd, .. } => {
                self.n()
                    + fwd
                        .get_inplace_scratch_len()
                        .max(bwd.get_inplace_scratch_len())
            }
            Kernel::Convolution { len, fwd, bwd, .. } => {
                len + fwd
                    .get_inplace_scratch_len()
                    .max(bwd.get_inplace_scratch_len())
            }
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
    /// (rustfft style; never allocates, never locks).
    pub fn apply_with_scratch(&self, x: &[C], y: &mut [C], scratch: &mut [C]) -> Result<()> {
        self.check_io(x, y)?;
        if scratch.len() < self.scratch_len() {
            return Err(Error::LengthMismatch {
                expected: self.scratch_len(),
                actual: scratch.len(),
            });
        }
        self.kernel_apply(x, y, scratch, Op::N);
        Ok(())
    }

    /// Φ applied to each of the B vectors stored contiguously (row-major B×N) in `x`, into `y`.
    /// Large batches are split over the rayon thread pool.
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
        if x.len() % n != 0 {
            return Err(Error::BatchShape { n, len: x.len() });
        }
        if y.len() != x.len() {
            return Err(Error::LengthMismatch {
                expected: x.len(),
                actual: y.len(),
            });
        }
        check_finite("x", x)?;
        let rows = x.len() / n;
        // Split only when each task has enough work to pay for the hand-off (~64k points).
        const MIN_POINTS_PER_TASK: usize = 1 << 15;
        let per_task = (MIN_POINTS_PER_TASK / n).max(1);
        if rows <= per_task || rayon::current_num_threads() == 1 {
            let mut s = self.take_scratch();
            for (xi, yi) in x.chunks_exact(n).zip(y.chunks_exact_mut(n)) {
                self.kernel_apply(xi, yi, &mut s.0, op);
            }
            self.give_scratch(s);
        } else {
            use rayon::prelude::*;
            x.par_chunks(per_task * n)
                .zip(y.par_chunks_mut(per_task * n))
                .for_each(|(xs, ys)| {
                    let mut s = self.take_scratch();
                    for (xi, yi) in xs.chunks_exact(n).zip(ys.chunks_exact_mut(n)) {
                        self.kernel_apply(xi, yi, &mut s.0, op);
                    }
                    self.give_scratch(s);
                });
        }
        Ok(())
    }

    fn check_io(&self, x: &[C], y: &[C]) -> Result<()> {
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
        check_finite("x", x)
    }

    fn pooled(&self, x: &[C], y: &mut [C], op: Op) -> Result<()> {
        self.check_io(x, y)?;
        let mut s = self.take_scratch();
        self.kernel_apply(x, y, &mut s.0, op);
        self.give_scratch(s);
        Ok(())
    }

    /// A product without input checks (callers inside the crate have checked).
    pub(crate) fn apply_unchecked(&self, x: &[C], y: &mut [C], op: Op) {
        let mut s = self.take_scratch();
        self.kernel_apply(x, y, &mut s.0, op);
        self.give_scratch(s);
    }

    fn take_scratch(&self) -> Scratch {
        let popped = self.pool.lock().unwrap_or_else(|e| e.into_inner()).pop();
        popped.unwrap_or_else(|| Scratch(vec![C::new(0.0, 0.0); self.scratch_len()]))
    }

    fn give_scratch(&self, s: Scratch) {
        self.pool.lock().unwrap_or_else(|e| e.into_inner()).push(s);
    }

    /// The kernels. `x`, `y` have length N, `scratch` length ≥ scratch_len().
    fn kernel_apply(&self, x: &[C], y: &mut [C], scratch: &mut [C], op: Op) {
        let n = self.n();
        // Input index map and conjugation for Φᵀ = JΦJ and Φᴴ = J conj(Φ conj(J ·)).
        let rev = op != Op::N;
        let conj = op == Op::H;
        let load = |k: usize| -> C {
            let v = if rev { x[n - 1 - k] } else { x[k] };
            if conj {
                v.conj()
            } else {
                v
            }
        };
        match &self.kernel {
            Kernel::Direct => {
                let m = &self.row;
                let lam = self.lambda;
                for j in 0..n {
                    let mut up = C::new(0.0, 0.0);
                    for k in j..n {
                        up += m[k - j] * load(k);
                    }
                    let mut lo = C::new(0.0, 0.0);
                    for k in 0..j {
                        lo += m[n + k - j] * load(k);
                    }
                    store(y, j, up + lam * lo, rev, conj);
                }
            }
            Kernel::Diagonal {
                d,
                dinv,
                w,
                fwd,
                bwd,
            } => {
                let (buf, fs) = scratch.split_at_mut(n);
                match dinv {
                    Some(dinv) => (0..n).for_each(|k| buf[k] = load(k) * dinv[k]),
                    None => (0..n).for_each(|k| buf[k] = load(k)),
                }
                bwd.process_with_scratch(buf, fs);
                buf.iter_mut().zip(w).for_each(|(b, w)| *b *= w);
                fwd.process_with_scratch(buf, fs);
                match d {
                    Some(d) => (0..n).for_each(|j| store(y, j, buf[j] * d[j], rev, conj)),
                    None => (0..n).for_each(|j| store(y, j, buf[j], rev, conj)),
                }
            }
            Kernel::Convolution {
                len,
                hhat,
                fwd,
                bwd,
            } => {
                let len = *len;
                let (buf, fs) = scratch.split_at_mut(len);
                (0..n).for_each(|k| buf[k] = load(k));
                buf[n..].iter_mut().for_each(|z| *z = C::new(0.0, 0.0));
                fwd.process_with_scratch(buf, fs);
                buf.iter_mut().zip(hhat).for_each(|(b, h)| *b *= h);
                bwd.process_with_scratch(buf, fs);
                // buf[j] = c_j (0 ≤ j < N), buf[L−s] = c_{−s} (0 < s < N).
                store(y, 0, buf[0], rev, conj);
                let lam = self.lambda;
                for j in 1..n {
                    store(y, j, buf[j] + lam * buf[len - n + j], rev, conj);
                }
            }
        }
    }
}

#[inline(always)]
fn store(y: &mut [C], j: usize, v: C, rev: bool, conj: bool) {
    let n = y.len();
    let v = if conj { v.conj() } else { v };
    if rev {
        y[n - 1 - j] = v;
    } else {
        y[j] = v;
    }
}
