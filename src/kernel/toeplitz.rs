//! The products of a general N×N Toeplitz matrix T\[j,k\] = t_{j−k} on the operator's own
//! kernels, for [`crate::toeplitz::Toeplitz`].
//!
//! A λ-circulant's convolution kernel already computes a whole Toeplitz symbol (module docs
//! of [`crate::operator`]), so T takes the same kernels with its own symbol, chosen by N
//! alone (λ plays no part):
//!
//! * N ≤ `DIRECT_CONVOLUTION_MAX` (32): the direct O(N²) sum.
//! * 7-smooth N: the split kernel T = Circ(a) + Skew(b), with a_0 = b_0 = t_0/2,
//!   a_d = (t_{−d} + t_{N−d})/2 and b_d = (t_{−d} − t_{N−d})/2 (1 ≤ d < N), so that a_d + b_d
//!   = t_{−d} above the diagonal and a_d − b_d = t_{N−d} below it. Both parts are
//!   diagonalised by unitary scalings and share the pass over x (one spectral product each,
//!   the second adding into the first's output), so Tx costs one product of the split
//!   kernel, not two λ-circulant products and a sum. Every |a_d|, |b_d| ≤ max(|t_{−d}|,
//!   |t_{N−d}|): the normwise error is a few ε·log₂N·‖t‖₂‖x‖₂, as for the λ-circulants.
//! * Other N: the whole symbol as one zero-padded cyclic convolution (with the corner
//!   correction of an aliased power of two).
//!
//! Real data (real t and real x) take the real forms of the same kernels (`real/`: the
//! circulant part by real FFTs, the skew-circulant part as a complex product of half the
//! length; the convolution by real FFTs; odd N the convolution), the result real.
//!
//! Range: as for the λ-circulants ("Range" in [`crate::operator`]): the kernel is built from
//! 2^−exp·T when T's largest entry lies outside [2^−256, 2^256), and inputs outside
//! [2^−400, 2^400) are rescaled, so a product is never NaN for finite input and a component
//! is ±∞ only where its exact value overflows.

use super::batch::Batch;
use super::choice::{preflight, Kernel, Method, Op, DIRECT_CONVOLUTION_MAX};
use super::real::RealKernel;
use super::scratch::ScratchCache;
use crate::alloc::try_with_capacity;
use crate::direct::Taps;
use crate::error::Result;
use crate::fft::is_smooth;
use crate::pow2::ilogb;
use crate::spectrum::{scaled_row, KERNEL_EXP_MAX};
use num_complex::Complex64;
use std::sync::OnceLock;

type C = Complex64;

/// The product kernels of one Toeplitz matrix (complex, and real built on first use).
pub(crate) struct ToeplitzProducts {
    n: usize,
    /// The kernels hold 2^−exp·T (0 unless T's entries are extreme).
    exp: i32,
    kernel: Kernel,
    real_kernel: OnceLock<RealKernel>,
    scratch: ScratchCache,
}

impl Clone for ToeplitzProducts {
    /// Shares the FFT plans and copies the tables; the clone gets its own scratch cache.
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

/// The exponent s with 2^−s·T's largest entry in [2^−256, 2^256), 0 when it is there already
/// (or T is zero); from the exponents of the entries alone.
fn entries_exponent(col: &[C], row: &[C]) -> i32 {
    let e = col
        .iter()
        .chain(&row[1..])
        .filter_map(|z| {
            let a = z.re.abs().max(z.im.abs());
            (a > 0.0).then(|| ilogb(a))
        })
        .max();
    match e {
        Some(e) if !(-KERNEL_EXP_MAX..KERNEL_EXP_MAX).contains(&e) => e,
        _ => 0,
    }
}

/// The kernel of the module docs for N = col.len().
fn method_for(n: usize) -> Method {
    if n <= DIRECT_CONVOLUTION_MAX {
        Method::Direct
    } else {
        Method::Convolution
    }
}

impl ToeplitzProducts {
    /// The kernels of the Toeplitz matrix with first column `col` (t_0, t_1, …, t_{N−1}) and
    /// first row `row` (t_0, t_{−1}, …; row\[0\] = col\[0\]), both finite, of one length N ≥ 1.
    /// Errors: [`crate::Error::TooLarge`] when the tables and plans cannot be allocated
    /// (checked before they are built).
    pub(crate) fn new(col: &[C], row: &[C]) -> Result<Self> {
        let n = col.len();
        debug_assert!(n >= 1 && row.len() == n);
        let method = method_for(n);
        preflight(n, method)?;
        let exp = entries_exponent(col, row);
        let (sc, sr);
        let (col, row) = if exp == 0 {
            (col, row)
        } else {
            (sc, sr) = (scaled_row(col, exp), scaled_row(row, exp));
            (&sc[..], &sr[..])
        };
        let kernel = match method {
            Method::Direct => Kernel::Direct(Taps::toeplitz(n, |e| row[e], |d| col[d])),
            _ if is_smooth(n) => {
                let (a, b) = split_rows(n, |d| row[d], |d| col[d], |z| z * 0.5)?;
                Kernel::split(&a, &b)
            }
            _ => Kernel::convolution(n, |e| row[e], |d| col[d])?,
        };
        Ok(Self {
            n,
            exp,
            kernel,
            real_kernel: OnceLock::new(),
            scratch: ScratchCache::new(),
        })
    }

    /// Tx, Tᵀx or Tᴴx (`op`) into y: x holds one vector of length N or several back to back
    /// (errors as [`crate::LambdaCirculant::apply_into`]).
    pub(crate) fn apply_into(&self, x: &[C], y: &mut [C], op: Op) -> Result<()> {
        Batch {
            kernel: &self.kernel,
            exp: self.exp,
            n: self.n,
            pool: &self.scratch,
        }
        .run(x, y, op)
    }

    /// Tx or Tᵀx (`op`; the adjoint is the transpose) of a real T, given again by its first
    /// column and row (the same as [`new`](Self::new)'s, all imaginary parts zero), on real x
    /// into y; the real kernels are built on the first call (errors as
    /// [`crate::LambdaCirculant::apply_real_into`]).
    pub(crate) fn apply_real_into(
        &self,
        col: &[C],
        row: &[C],
        x: &[f64],
        y: &mut [f64],
        op: Op,
    ) -> Result<()> {
        let kernel = match self.real_kernel.get() {
            Some(k) => k,
            None => {
                let k = self.real_kernel_of(col, row)?;
                self.real_kernel.get_or_init(|| k)
            }
        };
        Batch {
            kernel,
            exp: self.exp,
            n: self.n,
            pool: &self.scratch,
        }
        .run(x, y, op)
    }

    fn real_kernel_of(&self, col: &[C], row: &[C]) -> Result<RealKernel> {
        let n = self.n;
        let scale = |v: &[C]| -> Vec<f64> {
            if self.exp == 0 {
                v.iter().map(|z| z.re).collect()
            } else {
                scaled_row(v, self.exp).iter().map(|z| z.re).collect()
            }
        };
        let (col, row) = (scale(col), scale(row));
        match method_for(n) {
            Method::Direct => RealKernel::direct(n, |e| row[e], |d| col[d]),
            _ if is_smooth(n) && n.is_multiple_of(2) => {
                let (a, b) = split_rows(n, |d| row[d], |d| col[d], |z| z * 0.5)?;
                RealKernel::split(&a, &b)
            }
            _ => RealKernel::conv(n, |e| row[e], |d| col[d]),
        }
    }
}

/// The first rows a (circulant) and b (skew-circulant) of T = Circ(a) + Skew(b) from
/// `above(d)` = t_{−d} and `below(d)` = t_d: a_0 = b_0 = t_0/2, a_d, b_d = (t_{−d} ± t_{N−d})/2
/// (each entry halved before the sum, so nothing overflows).
fn split_rows<T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T>>(
    n: usize,
    above: impl Fn(usize) -> T,
    below: impl Fn(usize) -> T,
    half: impl Fn(T) -> T,
) -> Result<(Vec<T>, Vec<T>)> {
    let mut a = try_with_capacity("the circulant part", "", n)?;
    let mut b = try_with_capacity("the skew-circulant part", "", n)?;
    a.push(half(above(0)));
    b.push(half(above(0)));
    for d in 1..n {
        let (up, down) = (half(above(d)), half(below(n - d)));
        a.push(up + down);
        b.push(up - down);
    }
    Ok((a, b))
}
