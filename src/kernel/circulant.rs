//! A λ-circulant's product kernels as one value: the complex kernel on 2^−exp·Φ, the real
//! kernel (built on the first real product) and the scratch pool, with the batches that run
//! them. [`crate::LambdaCirculant`] holds one; so does each real skew-circulant part
//! (`real/cyclic.rs`), which is a λ-circulant of half the length.

use super::batch::Batch;
use super::choice::{Kernel, Method};
use super::real::RealKernel;
use super::scratch::ScratchCache;
use crate::alloc::try_with_capacity;
use crate::error::Result;
use crate::pow2::pow2;
use crate::spectrum;
use num_complex::Complex64;
use std::sync::OnceLock;

type C = Complex64;

/// The kernels of one λ-circulant of size n.
pub(crate) struct Circulant {
    n: usize,
    /// The kernels hold 2^−exp·Φ (0 unless Φ's entries are extreme; see "Range" in
    /// [`crate::operator`]).
    exp: i32,
    kernel: Kernel,
    real_kernel: OnceLock<RealKernel>,
    scratch: ScratchCache,
}

impl Clone for Circulant {
    /// Shares the FFT plans and copies the tables; the clone gets its own scratch pool.
    fn clone(&self) -> Self {
        Self {
            n: self.n,
            exp: self.exp,
            kernel: self.kernel.clone(),
            real_kernel: self.real_kernel.clone(),
            scratch: ScratchCache::new(),
        }
    }
}

impl Circulant {
    /// The kernels of the λ-circulant with the (finite, nonempty) first row `row` and the
    /// `method` chosen for it (checked by `preflight`), and the eigenvalues of the kernel's
    /// 2^−exp·Φ.
    pub(crate) fn new(row: &[C], lambda: C, method: Method) -> Result<(Self, Vec<C>)> {
        // The kernels are built from 2^−exp·m; exp = 0 for all but extreme entries, and then
        // nothing is copied.
        let exp = spectrum::scale_exponent(row, lambda);
        let scaled;
        let r: &[C] = if exp == 0 {
            row
        } else {
            scaled = spectrum::scaled_row(row, exp);
            &scaled
        };
        let mu_k = spectrum::eigenvalues_of(r, lambda);
        Ok((Self::from_kernel_data(r, exp, lambda, &mu_k, method)?, mu_k))
    }

    /// [`new`](Self::new) with Φ's eigenvalues `mu` (finite, of `row`'s length) given
    /// instead of computed by an FFT; the kernel takes 2^−exp·μ (a copy only when exp ≠ 0).
    pub(crate) fn with_eigenvalues(row: &[C], mu: &[C], lambda: C, method: Method) -> Result<Self> {
        let exp = spectrum::scale_exponent(row, lambda);
        if exp == 0 {
            return Self::from_kernel_data(row, 0, lambda, mu, method);
        }
        let mut mu_k = try_with_capacity("the operator's eigenvalues", "", mu.len())?;
        mu_k.extend_from_slice(mu);
        crate::pow2::scale_pow2(&mut mu_k, -exp);
        Self::from_kernel_data(&spectrum::scaled_row(row, exp), exp, lambda, &mu_k, method)
    }

    /// The kernels from the scaled row 2^−exp·m and its eigenvalues `mu_k`.
    fn from_kernel_data(r: &[C], exp: i32, lambda: C, mu_k: &[C], method: Method) -> Result<Self> {
        Ok(Self {
            n: r.len(),
            exp,
            kernel: Kernel::new(r, lambda, mu_k, method)?,
            real_kernel: OnceLock::new(),
            scratch: ScratchCache::new(),
        })
    }

    /// The binary exponent the kernels are scaled by.
    pub(crate) fn exp(&self) -> i32 {
        self.exp
    }

    /// The kernel's method.
    pub(crate) fn method(&self) -> Method {
        self.kernel.method()
    }

    /// The complex products.
    #[inline]
    pub(crate) fn batch(&self) -> Batch<'_, Kernel> {
        Batch {
            kernel: &self.kernel,
            exp: self.exp,
            n: self.n,
            pool: &self.scratch,
        }
    }

    /// The real products of a real operator with first row `row` (real parts read) and real
    /// factor `lambda`, building the real kernel on first use.
    pub(crate) fn real_batch(&self, row: &[C], lambda: f64) -> Result<Batch<'_, RealKernel>> {
        let kernel = match self.real_kernel.get() {
            Some(k) => k,
            None => {
                let scaled;
                let r: &[C] = if self.exp == 0 {
                    row
                } else {
                    scaled = spectrum::scaled_row(row, self.exp);
                    &scaled
                };
                let re: Vec<f64> = r.iter().map(|m| m.re).collect();
                let k = RealKernel::new(&re, lambda, self.method())?;
                self.real_kernel.get_or_init(|| k)
            }
        };
        Ok(Batch {
            kernel,
            exp: self.exp,
            n: self.n,
            pool: &self.scratch,
        })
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

/// The first row (c_0, λc_{N−1}, …, λc_1) of the row-convention (1/λ)-circulant that is the
/// column-convention λ-circulant with first column c (nonempty).
pub(crate) fn row_of_column(c: &[C], lambda: C) -> Result<Vec<C>> {
    let n = c.len();
    let mut row = try_with_capacity("the first row", "", n)?;
    row.push(c[0]);
    row.extend((1..n).map(|k| lambda * c[n - k]));
    Ok(row)
}
