//! Square Toeplitz matrices T\[j,k\] = t_{j−k} and their O(N log N) products Tx, Tᵀx, Tᴴx.
//!
//! # Convention (scipy.linalg.toeplitz's)
//! [`Toeplitz::new(c, r)`](Toeplitz::new) takes the first column c = (t_0, t_1, …, t_{N−1})
//! and the first row r = (t_0, t_{−1}, …, t_{−(N−1)}); r\[0\] is **ignored** (not even checked
//! for finiteness) and c\[0\] is the diagonal, exactly as scipy.linalg.toeplitz does when
//! r\[0\] ≠ c\[0\]. Only square N×N matrices are supported (c and r of one length N ≥ 1).
//!
//! # Products: the circulant + skew-circulant split
//! T = C₊ + C₋ with C₊ a circulant (λ = 1) and C₋ a skew-circulant (λ = −1) of size N, in the
//! crate's row convention, with first rows
//!
//! ```text
//! a_0 = b_0 = t_0/2,   a_d = (t_{−d} + t_{N−d})/2,   b_d = (t_{−d} − t_{N−d})/2   (1 ≤ d < N),
//! ```
//!
//! so that above the diagonal (offset d = k − j) a_d + b_d = t_{−d} and below it (distance
//! N − d) a_d − b_d = t_{N−d}. This is the λ-circulants' own split kernel (module docs of
//! [`crate::operator`]) with T's symbol: for 7-smooth N both parts are diagonalised by
//! unitary scalings and computed together (two length-N FFTs each, one pass over x, the
//! second part added into the first's output); N ≤ 32 takes the direct sum, and other N one
//! zero-padded convolution with the whole symbol. Tᵀx = JTJx and Tᴴx = J·conj(T·conj(Jx))
//! (J the reversal: T is persymmetric) run on the same kernel. Every |a_d|, |b_d| ≤
//! max(|t_{−d}|, |t_{N−d}|), so the normwise error is a few ε·log₂N·‖t‖₂‖x‖₂ (t the 2N−1
//! entries of the symbol; ‖t‖₂ ≤ 2‖T‖₂), for any entries, with the range handling of the
//! λ-circulants ("Range" in [`crate::operator`]): the kernel holds 2^−s·T when T's largest
//! entry lies outside [2^−256, 2^256), and inputs outside [2^−400, 2^400) are rescaled, so a
//! product of finite data is never NaN, and a component is ±∞ only where its exact value
//! overflows.
//!
//! # Real data
//! C₊ and C₋ are real exactly when c and r are ([`Toeplitz::is_real`]); then
//! [`Toeplitz::apply`] / [`Toeplitz::apply_into`] on f64 vectors map real x by the real forms of the
//! same kernels (the circulant part by real FFTs, the skew-circulant part as a complex
//! product of half the length; odd N by the real convolution), with the same accuracy and
//! range, at about half the cost of the complex products.

use crate::alloc::{try_filled, try_with_capacity};
use crate::error::{Error, Result};
use crate::operator::{Op, ToeplitzProducts};
use crate::scalar::{Pair, Scalar};
use nalgebra::DMatrix;
use num_complex::Complex64;

mod levinson;
mod linop;
mod options;
mod piecewise;
pub mod preconditioners;
mod solve;
mod superoptimal;
mod symbol;
mod triangular;

pub use levinson::LEVINSON_MAX;
pub(crate) use options::GivenInverse;
pub use options::{ApproximateInverse, Method, Preconditioner, SolveInfo, ToeplitzSolveOptions};
pub use piecewise::{piecewise_coefficients, piecewise_rule, PiecewiseRule, PIECEWISE_MAX};
pub(crate) use symbol::{periodic_grid, romberg};
pub use symbol::{symbol_coefficients, symbol_coefficients_of, symbol_grid, SymbolCoefficients};

type C = Complex64;

/// A square Toeplitz matrix T\[j,k\] = t_{j−k} of size N×N, stored as its first column and
/// first row (O(N) memory; never dense) and as the kernels of its products (the
/// circulant + skew-circulant split; see the module docs).
pub struct Toeplitz {
    col: Vec<C>,
    row: Vec<C>,
    /// Whether every entry is real ([`Toeplitz::is_real`]).
    real: bool,
    products: ToeplitzProducts,
}

impl std::fmt::Debug for Toeplitz {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Toeplitz")
            .field("n", &self.n())
            .field("first_column", &self.col)
            .field("first_row", &self.row)
            .finish()
    }
}

impl Clone for Toeplitz {
    fn clone(&self) -> Self {
        Self {
            col: self.col.clone(),
            row: self.row.clone(),
            real: self.real,
            products: self.products.clone(),
        }
    }
}

impl Toeplitz {
    /// The N×N Toeplitz matrix with first column `c` and first row `r` (scipy.linalg.toeplitz's
    /// convention: T\[j,k\] = c\[j−k\] for j ≥ k, r\[k−j\] for k > j; r\[0\] is ignored).
    ///
    /// Errors: [`Error::InvalidArgument`] for an empty c or an r of another length (square
    /// matrices only), [`Error::NonFinite`] for NaN/∞ in c or in r\[1..\] (the index is r's).
    ///
    /// ```
    /// use lambdacirc::{Complex64, Op};
    /// use lambdacirc::toeplitz::Toeplitz;
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// let t = Toeplitz::new(vec![c(1.0), c(2.0), c(3.0)], vec![c(9.0), c(4.0), c(5.0)])?;
    /// // [[1, 4, 5], [2, 1, 4], [3, 2, 1]] · (1, 1, 1)
    /// let y = t.apply(&[c(1.0), c(1.0), c(1.0)], Op::Plain)?;
    /// assert!((y[0] - c(10.0)).norm() < 1e-14 && (y[2] - c(6.0)).norm() < 1e-14);
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn new(c: Vec<C>, r: Vec<C>) -> Result<Self> {
        let n = c.len();
        if n == 0 {
            return Err(Error::InvalidArgument(
                "the first column is empty: a Toeplitz matrix needs N ≥ 1".into(),
            ));
        }
        if r.len() != n {
            return Err(Error::InvalidArgument(format!(
                "the first row has length {} but the first column has length {n}: only square \
                 Toeplitz matrices are supported",
                r.len()
            )));
        }
        crate::error::check_finite("first column", &c)?;
        if let Err(Error::NonFinite { what, index }) =
            crate::error::check_finite("first row", &r[1..])
        {
            return Err(Error::NonFinite {
                what,
                index: index + 1,
            });
        }
        let mut row = r;
        row[0] = c[0];
        let products = ToeplitzProducts::new(&c, &row)?;
        let real = c.iter().chain(&row).all(|z| z.im == 0.0);
        Ok(Self {
            col: c,
            row,
            real,
            products,
        })
    }

    /// The Hermitian Toeplitz matrix with first column c (first row conj(c), so T = Tᴴ;
    /// scipy.linalg.toeplitz(c) with r omitted). c\[0\] is used as it is (its imaginary part is
    /// not dropped).
    pub fn hermitian(c: Vec<C>) -> Result<Self> {
        let r = c.iter().map(|z| z.conj()).collect();
        Self::new(c, r)
    }

    /// The size N.
    #[must_use]
    pub fn n(&self) -> usize {
        self.col.len()
    }

    /// The first column (t_0, t_1, …, t_{N−1}).
    #[must_use]
    pub fn first_column(&self) -> &[C] {
        &self.col
    }

    /// The first row (t_0, t_{−1}, …, t_{−(N−1)}), its first entry the first column's.
    #[must_use]
    pub fn first_row(&self) -> &[C] {
        &self.row
    }

    /// t_d for −(N−1) ≤ d ≤ N−1.
    #[must_use]
    pub fn entry(&self, d: isize) -> C {
        if d >= 0 {
            self.col[d as usize]
        } else {
            self.row[d.unsigned_abs()]
        }
    }

    /// Whether T is lower triangular (t_{−d} = 0 for d ≥ 1).
    #[must_use]
    pub fn is_lower_triangular(&self) -> bool {
        self.row[1..].iter().all(|z| *z == C::new(0.0, 0.0))
    }

    /// Whether T is upper triangular (t_d = 0 for d ≥ 1).
    #[must_use]
    pub fn is_upper_triangular(&self) -> bool {
        self.col[1..].iter().all(|z| *z == C::new(0.0, 0.0))
    }

    /// Whether T is Hermitian (t_{−d} = conj(t_d) exactly, t_0 real).
    #[must_use]
    pub fn is_hermitian(&self) -> bool {
        self.col[0].im == 0.0 && self.col.iter().zip(&self.row).all(|(c, r)| *r == c.conj())
    }

    /// The dense N×N matrix, or [`Error::TooLarge`] when its N² entries cannot be allocated
    /// (checked before anything is allocated).
    pub fn to_dense(&self) -> Result<DMatrix<C>> {
        let n = self.n();
        let len =
            crate::alloc::checked_len::<C>("the dense matrix", "apply the operator instead", n, n)?;
        drop(try_with_capacity::<C>(
            "the dense matrix",
            "apply the operator instead",
            len,
        )?);
        Ok(DMatrix::from_fn(n, n, |j, k| {
            if j >= k {
                self.col[j - k]
            } else {
                self.row[k - j]
            }
        }))
    }

    /// Tx, Tᵀx or Tᴴx (`op`) on complex or real vectors (S = [`Complex64`] or f64), allocating the
    /// result; x holds one vector of length N or several back to back. Real x (S = f64)
    /// takes the real-FFT products of the two parts of a real T ([`is_real`](Self::is_real);
    /// there [`Op::Adjoint`] = [`Op::Transpose`]), with the same accuracy and range. Errors
    /// as [`apply_into`](Self::apply_into).
    ///
    /// ```
    /// use lambdacirc::{Complex64, Op};
    /// use lambdacirc::toeplitz::Toeplitz;
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// let t = Toeplitz::new(vec![c(1.0), c(2.0), c(3.0)], vec![c(9.0), c(4.0), c(5.0)])?;
    /// assert!(t.is_real());
    /// // [[1, 4, 5], [2, 1, 4], [3, 2, 1]] · (1, 1, 1) = (10, 7, 6)
    /// let y = t.apply(&[1.0, 1.0, 1.0], Op::Plain)?;
    /// assert!((y[0] - 10.0).abs() < 1e-14 && (y[2] - 6.0).abs() < 1e-14);
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn apply<S: Scalar>(&self, x: &[S], op: Op) -> Result<Vec<S>> {
        if S::REAL {
            // T is checked first, so a complex one is named whatever x's length.
            self.check_real()?;
        }
        let n = self.n();
        if (S::REAL && x.is_empty()) || !x.len().is_multiple_of(n) {
            return Err(Error::BatchShape { n, len: x.len() });
        }
        let mut y = try_filled("the product", "", x.len(), S::ZERO)?;
        self.apply_into(x, &mut y, op)?;
        Ok(y)
    }

    /// Tx, Tᵀx or Tᴴx (`op`; for real x [`Op::Adjoint`] = [`Op::Transpose`]) into y (of x's
    /// length): x holds one vector of length N, or several back to back, each mapped. On
    /// error the contents of y are unspecified.
    ///
    /// Errors: [`Error::BatchShape`] when x's length is not a multiple of N (or, for real x,
    /// x is empty), [`Error::LengthMismatch`] when y's is not x's, [`Error::NonFinite`] for
    /// NaN/∞ in x, [`Error::TooLarge`] when the scratch cannot be allocated; for real x,
    /// [`Error::InvalidArgument`] naming the complex entry when T is not real.
    pub fn apply_into<S: Scalar>(&self, x: &[S], y: &mut [S], op: Op) -> Result<()> {
        if S::REAL {
            self.check_real()?;
        }
        let n = self.n();
        if (S::REAL && x.is_empty()) || !x.len().is_multiple_of(n) {
            return Err(Error::BatchShape { n, len: x.len() });
        }
        if y.len() != x.len() {
            return Err(Error::LengthMismatch {
                expected: x.len(),
                actual: y.len(),
            });
        }
        match S::split(x, y) {
            Pair::Complex(x, y) => self.products.apply_into(x, y, op),
            Pair::Real(x, y) => self
                .products
                .apply_real_into(&self.col, &self.row, x, y, op),
        }
    }

    /// Whether T is real: every entry of the first column and first row has imaginary part ±0
    /// (then both parts C₊, C₋ are real and [`apply`](Self::apply) and
    /// [`solve`](Self::solve) take real vectors).
    #[must_use]
    pub fn is_real(&self) -> bool {
        self.real
    }

    /// [`Error::InvalidArgument`] naming the first complex entry when T is not real.
    fn check_real(&self) -> Result<()> {
        if self.real {
            return Ok(());
        }
        let find = |v: &[C]| v.iter().position(|z| z.im != 0.0);
        let why = if let Some(k) = find(&self.col) {
            format!("first column entry {k} = {} is complex", self.col[k])
        } else if let Some(k) = find(&self.row) {
            format!("first row entry {k} = {} is complex", self.row[k])
        } else {
            return Ok(());
        };
        Err(Error::InvalidArgument(format!(
            "real vectors need a real Toeplitz matrix (real first column and first row), but \
             {why}; use complex vectors instead"
        )))
    }

    /// Tᵀ (first column and first row swapped).
    pub fn transpose(&self) -> Result<Self> {
        Self::new(self.row.clone(), self.col.clone())
    }

    /// Tᴴ (the conjugated first row as first column and vice versa).
    pub fn adjoint(&self) -> Result<Self> {
        let conj = |v: &[C]| v.iter().map(|z| z.conj()).collect();
        Self::new(conj(&self.row), conj(&self.col))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense_apply(t: &Toeplitz, x: &[C]) -> Vec<C> {
        let a = t.to_dense().unwrap();
        (a * nalgebra::DVector::from_column_slice(x))
            .as_slice()
            .to_vec()
    }

    #[test]
    fn small_products_match_dense() {
        for n in [1usize, 2, 3, 5, 8, 17, 40] {
            let c: Vec<C> = (0..n)
                .map(|k| C::new(k as f64 + 1.0, 0.5 * k as f64))
                .collect();
            let r: Vec<C> = (0..n)
                .map(|k| C::new(-(k as f64), 2.0 - k as f64))
                .collect();
            let t = Toeplitz::new(c, r).unwrap();
            let x: Vec<C> = (0..n).map(|k| C::new((k * k % 7) as f64, 1.0)).collect();
            let y = t.apply(&x, Op::Plain).unwrap();
            let want = dense_apply(&t, &x);
            let e: f64 = y
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            assert!(e < 1e-12 * (n as f64 + 1.0).powi(2), "n={n} e={e}");
        }
    }

    #[test]
    fn rejects_bad_input() {
        let one = C::new(1.0, 0.0);
        assert!(matches!(
            Toeplitz::new(vec![], vec![]),
            Err(Error::InvalidArgument(_))
        ));
        assert!(matches!(
            Toeplitz::new(vec![one; 3], vec![one; 2]),
            Err(Error::InvalidArgument(_))
        ));
        let mut r = vec![one; 3];
        r[2] = C::new(f64::NAN, 0.0);
        assert_eq!(
            Toeplitz::new(vec![one; 3], r).unwrap_err(),
            Error::NonFinite {
                what: "first row",
                index: 2
            }
        );
        // r[0] is ignored, as scipy does.
        let mut r = vec![one; 3];
        r[0] = C::new(f64::NAN, 0.0);
        assert_eq!(Toeplitz::new(vec![one; 3], r).unwrap().first_row()[0], one);
    }
}
