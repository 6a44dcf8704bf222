//! The algebra of λ-circulants with one λ: ℂ\[z\]/(z^N − λ).
//!
//! Φ(m) = m(Z) where Z is the λ-shift (ones on the superdiagonal, λ in the lower-left corner,
//! Z^N = λI). Hence λ-circulants of one size and one λ commute, and
//!
//! * sum and scalar multiple act on first rows;
//! * the product Φ(a)Φ(b) = Φ(a·b mod (z^N − λ)). Its first row is e₀ᵀΦ(a)Φ(b) = aᵀΦ(b), i.e.
//!   Φ(b)ᵀa, which the accurate product of [`crate::operator`] computes as one linear
//!   convolution folded with λ — no eigenvector scaling, so it is accurate for every λ;
//! * Φ^k for k ≥ 0 by repeated squaring (⌈log₂k⌉ products), Φ^{−k} = (Φ⁻¹)^k;
//! * for |λ| > 1 the first row holds the *small* entries (the wrapped ones are λ times
//!   larger), so products are computed on the transposes, (1/λ)-circulants whose
//!   first rows are the first columns, and converted back entry by entry (relative error ε);
//! * Φ⁻¹ is a λ-circulant whose first row r satisfies rᵀ = e₀ᵀΦ⁻¹, i.e. r = Φ⁻ᵀe₀ = JΦ⁻¹Je₀:
//!   one backward-stable solve ([`crate::solve`]) with the last unit vector, reversed (for
//!   |λ| > 1 the first column Φ⁻¹e₀ instead, its wrapped entries divided by λ).
//!
//! # Operators
//! `&a * &b`, `&a + &b`, `&a - &b`, `-&a`, `&a * s`, `s * &a` and `&a / s` (s a
//! [`Complex64`]) are [`product`](LambdaCirculant::product),
//! [`sum`](LambdaCirculant::sum), [`difference`](LambdaCirculant::difference), the negation,
//! [`scale`](LambdaCirculant::scale) and [`div_scalar`](LambdaCirculant::div_scalar), as
//! nalgebra writes matrix algebra. Unlike nalgebra's, every one has
//! `type Output = Result<LambdaCirculant>`: operands of different N or λ are no element of one
//! algebra, a result can overflow, and the new operator's tables are allocated, and the crate
//! reports each of these as an [`Error`] rather than a panic. Negation cannot overflow, but
//! returns a `Result` too (it builds a new operator), so that every expression is written the
//! same way, `(&a * &b)?`. They are implemented on references, so no operand is consumed.
//!
//! ```
//! use lambdacirc::{Complex64, LambdaCirculant};
//! let c = |re: f64| Complex64::new(re, 0.0);
//! let a = LambdaCirculant::new(vec![c(1.0), c(2.0), c(0.0)], c(-1.0))?;
//! let b = LambdaCirculant::new(vec![c(0.0), c(1.0), c(3.0)], c(-1.0))?;
//! let p = (&a * &b)?;                   // (1 + 2z)(z + 3z²) mod (z³ + 1)
//! assert!((p.first_row()[0] - c(-6.0)).norm() < 1e-14);
//! let q = (&(&p - &a)? * c(2.0))?;      // 2(Φ(a)Φ(b) − Φ(a))
//! assert!((q.first_row()[0] - c(-14.0)).norm() < 1e-14);
//! let other = LambdaCirculant::new(vec![c(1.0), c(0.0)], c(-1.0))?;
//! assert!((&a + &other).is_err());      // sizes 3 and 2: not one algebra
//! # Ok::<(), lambdacirc::Error>(())
//! ```

use crate::error::{Error, Result};
use crate::operator::{LambdaCirculant, Op};
use num_complex::Complex64;
use std::ops::{Add, Div, Mul, Neg, Sub};

type C = Complex64;

impl LambdaCirculant {
    fn same_algebra(&self, other: &LambdaCirculant) -> Result<()> {
        if self.n() != other.n() {
            return Err(Error::SizeMismatch {
                left: self.n(),
                right: other.n(),
            });
        }
        if self.lambda() != other.lambda() {
            let (a, b) = (self.lambda(), other.lambda());
            return Err(Error::LambdaMismatch {
                left: (a.re, a.im),
                right: (b.re, b.im),
            });
        }
        Ok(())
    }

    fn finite_row(row: Vec<C>, lambda: C, what: &'static str) -> Result<Self> {
        if row.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(Error::Overflow { what });
        }
        LambdaCirculant::new(row, lambda)
    }

    /// The product Φ(self)·Φ(other) (they commute). Errors on different N or λ.
    ///
    /// ```
    /// use lambdacirc::{Complex64, LambdaCirculant};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// let a = LambdaCirculant::new(vec![c(1.0), c(2.0), c(0.0)], c(-1.0))?;
    /// let b = LambdaCirculant::new(vec![c(0.0), c(1.0), c(3.0)], c(-1.0))?;
    /// // (1 + 2z)(z + 3z²) = z + 5z² + 6z³ and z³ = −1: first row (−6, 1, 5).
    /// let p = a.product(&b)?;
    /// assert!((p.first_row()[0] - c(-6.0)).norm() < 1e-14);
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn product(&self, other: &LambdaCirculant) -> Result<Self> {
        self.same_algebra(other)?;
        if self.lambda().norm() > 1.0 {
            // The first row holds the small entries when |λ| > 1: multiply the transposes
            // (1/λ-circulants whose first rows are the first columns, the large entries),
            // (AB)ᵀ = BᵀAᵀ, and read the first row back off the product's first column.
            let p = other.transpose()?.product(&self.transpose()?)?;
            return Self::from_column_exact(p.first_row().to_vec(), self.lambda(), "the product");
        }
        let mut row = vec![C::new(0.0, 0.0); self.n()];
        other.apply_unchecked(self.first_row(), &mut row, Op::Transpose)?;
        Self::finite_row(row, self.lambda(), "the product")
    }

    /// Φᵀ as a λ-circulant: for λ ≠ 0 the (1/λ)-circulant whose first row is Φ's first
    /// column (m_0, λm_{N−1}, …, λm_1), each entry and 1/λ rounded once. For λ = 0, Φ is
    /// upper-triangular Toeplitz and Φᵀ lower-triangular, which no row-convention λ-circulant
    /// is: an [`Error::InvalidArgument`] (apply Φᵀ with
    /// [`apply`](Self::apply) with [`Op::Transpose`] instead, which works for every λ).
    ///
    /// ```
    /// use lambdacirc::{Complex64, LambdaCirculant};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// let t = LambdaCirculant::new(vec![c(1.0), c(2.0), c(3.0)], c(2.0))?.transpose()?;
    /// assert_eq!(t.first_row(), &[c(1.0), c(6.0), c(4.0)][..]);
    /// assert_eq!(t.lambda(), c(0.5));
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn transpose(&self) -> Result<Self> {
        self.has_row_form(
            "transpose",
            "apply(x, Op::Transpose) (Python: tmatvec, or x @ op)",
        )?;
        let inv = C::new(1.0, 0.0) / self.lambda();
        if !(inv.re.is_finite() && inv.im.is_finite()) {
            return Err(Error::Overflow {
                what: "1/λ of the transpose",
            });
        }
        Self::finite_row(self.first_column(), inv, "the transpose")
    }

    /// Φᴴ = conj(Φ)ᵀ as a λ-circulant (the conjugate first row and λ̄, transposed as in
    /// [`transpose`](Self::transpose)); for λ = 0 an [`Error::InvalidArgument`] (use
    /// [`apply`](Self::apply) with [`Op::Adjoint`]).
    pub fn adjoint(&self) -> Result<Self> {
        self.has_row_form("adjoint", "apply(x, Op::Adjoint) (Python: rmatvec)")?;
        let row = self.first_row().iter().map(|z| z.conj()).collect();
        LambdaCirculant::new(row, self.lambda().conj())?.transpose()
    }

    /// Whether Φ's `what` (transpose or adjoint) is a row-convention λ-circulant, i.e. λ ≠ 0;
    /// otherwise the error names the product to `use_instead`.
    fn has_row_form(&self, what: &str, use_instead: &str) -> Result<()> {
        if self.lambda() != C::new(0.0, 0.0) {
            return Ok(());
        }
        Err(Error::InvalidArgument(format!(
            "the {what} of a λ = 0 operator (upper-triangular Toeplitz) is lower-triangular \
             Toeplitz, which is not a row-convention λ-circulant; apply it with {use_instead}"
        )))
    }

    /// The λ-circulant whose first column is `col`: row (c_0, c_{N−1}/λ, …, c_1/λ).
    fn from_column_exact(col: Vec<C>, lambda: C, what: &'static str) -> Result<Self> {
        let n = col.len();
        let mut row = Vec::with_capacity(n);
        row.push(col[0]);
        row.extend((1..n).map(|k| col[n - k] / lambda));
        Self::finite_row(row, lambda, what)
    }

    /// The sum Φ(self) + Φ(other).
    pub fn sum(&self, other: &LambdaCirculant) -> Result<Self> {
        self.same_algebra(other)?;
        let row = self
            .first_row()
            .iter()
            .zip(other.first_row())
            .map(|(a, b)| a + b)
            .collect();
        Self::finite_row(row, self.lambda(), "the sum")
    }

    /// The difference Φ(self) − Φ(other).
    pub fn difference(&self, other: &LambdaCirculant) -> Result<Self> {
        self.same_algebra(other)?;
        let row = self
            .first_row()
            .iter()
            .zip(other.first_row())
            .map(|(a, b)| a - b)
            .collect();
        Self::finite_row(row, self.lambda(), "the difference")
    }

    /// The scalar multiple s·Φ.
    pub fn scale(&self, s: C) -> Result<Self> {
        crate::error::check_finite("scalar", &[s])?;
        let row = self.first_row().iter().map(|a| a * s).collect();
        Self::finite_row(row, self.lambda(), "the scalar multiple")
    }

    /// The quotient Φ/s, each entry m_k/s divided directly (never formed as m_k·(1/s),
    /// which overflows for |s| < 1/f64::MAX, 5.6e−309, where m_k/s may fit), by Smith's
    /// algorithm for complex s, which neither overflows nor underflows in |s|².
    /// Errors: [`Error::InvalidArgument`] for s = 0, [`Error::NonFinite`] for a non-finite s,
    /// [`Error::Overflow`] naming the division when an entry overflows.
    ///
    /// ```
    /// use lambdacirc::{Complex64, LambdaCirculant};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// let phi = LambdaCirculant::new(vec![c(1e-300), c(-2e-300)], c(1.0))?;
    /// let tiny = 1e-320; // subnormal: 1/tiny overflows, m_k/tiny fits
    /// let q = phi.div_scalar(c(tiny))?;
    /// assert_eq!(q.first_row()[1], c(-2e-300 / tiny)); // the quotient, rounded once
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn div_scalar(&self, s: C) -> Result<Self> {
        crate::error::check_finite("scalar", &[s])?;
        if s == C::new(0.0, 0.0) {
            return Err(Error::InvalidArgument(
                "division of an operator by the scalar 0".into(),
            ));
        }
        let row = self.first_row().iter().map(|m| divide(*m, s)).collect();
        Self::finite_row(row, self.lambda(), "the operator divided by the scalar")
    }

    /// Φ + s·I.
    pub fn shift(&self, s: C) -> Result<Self> {
        crate::error::check_finite("scalar", &[s])?;
        let mut row = self.first_row().to_vec();
        row[0] += s;
        Self::finite_row(row, self.lambda(), "the shifted operator")
    }

    /// The identity in this algebra (same N and λ).
    pub fn identity(n: usize, lambda: C) -> Result<Self> {
        if n == 0 {
            return Err(Error::Empty);
        }
        let mut row = vec![C::new(0.0, 0.0); n];
        row[0] = C::new(1.0, 0.0);
        LambdaCirculant::new(row, lambda)
    }

    /// Φ^k for any integer k (k < 0 needs an invertible Φ). Repeated squaring; an
    /// [`Error::Overflow`] if an intermediate row overflows.
    pub fn powi(&self, k: i64) -> Result<Self> {
        if k < 0 {
            return self.inverse()?.powi(k.checked_neg().ok_or_else(|| {
                Error::InvalidArgument("power exponent i64::MIN is out of range".into())
            })?);
        }
        let mut result = LambdaCirculant::identity(self.n(), self.lambda())?;
        let mut base = self.clone();
        let mut e = k as u64;
        while e > 0 {
            if e & 1 == 1 {
                result = result.product(&base)?;
            }
            e >>= 1;
            if e > 0 {
                base = base.product(&base)?;
            }
        }
        Ok(result)
    }

    /// Φ⁻¹ as a λ-circulant; [`Error::Singular`] if Φ is singular, [`Error::NotConverged`]
    /// or [`Error::Overflow`] as [`solve`](Self::solve). One solve, so backward stable and
    /// exact under power-of-two scaling: inverse(2^k·Φ) = 2^−k·inverse(Φ) bit for bit.
    pub fn inverse(&self) -> Result<Self> {
        let n = self.n();
        let mut e = vec![C::new(0.0, 0.0); n];
        if self.lambda().norm() > 1.0 {
            // For |λ| > 1 the first row holds the small entries (the wrapped ones are λ times
            // larger), so solve for the first column, Φ⁻¹e₀, and divide the wrapped entries
            // by λ (relative error ε each): r_0 = c_0, r_k = c_{N−k}/λ.
            e[0] = C::new(1.0, 0.0);
            let col = self.solve(&e)?;
            let lam = self.lambda();
            let mut row = Vec::with_capacity(n);
            row.push(col[0]);
            row.extend((1..n).map(|k| crate::scale::cdiv(col[n - k], lam)));
            return Self::finite_row(row, lam, "the inverse");
        }
        // r = Φ⁻ᵀe₀ = JΦ⁻¹Je₀: the solve with the last unit vector, reversed.
        e[n - 1] = C::new(1.0, 0.0);
        let mut x = self.solve(&e)?;
        x.reverse();
        Self::finite_row(x, self.lambda(), "the inverse")
    }
}

/// a/b for b ≠ 0: by parts for real b (each rounded once), else by Smith's algorithm
/// (b = c + di, |c| ≥ |d|: r = d/c, a/b = (a·(1, −r))/(c + d·r), and symmetrically), which
/// forms neither |b|² nor a·b̄ and so is finite wherever the quotient is.
fn divide(a: C, b: C) -> C {
    let (c, d) = (b.re, b.im);
    if d == 0.0 {
        return C::new(a.re / c, a.im / c);
    }
    if c == 0.0 {
        return C::new(a.im / d, -a.re / d);
    }
    if c.abs() >= d.abs() {
        let r = d / c;
        let den = c + d * r;
        C::new((a.re + a.im * r) / den, (a.im - a.re * r) / den)
    } else {
        let r = c / d;
        let den = c * r + d;
        C::new((a.re * r + a.im) / den, (a.im * r - a.re) / den)
    }
}

impl Mul for &LambdaCirculant {
    type Output = Result<LambdaCirculant>;

    /// Φ(a)·Φ(b), as [`LambdaCirculant::product`].
    fn mul(self, rhs: &LambdaCirculant) -> Self::Output {
        self.product(rhs)
    }
}

impl Add for &LambdaCirculant {
    type Output = Result<LambdaCirculant>;

    /// Φ(a) + Φ(b), as [`LambdaCirculant::sum`].
    fn add(self, rhs: &LambdaCirculant) -> Self::Output {
        self.sum(rhs)
    }
}

impl Sub for &LambdaCirculant {
    type Output = Result<LambdaCirculant>;

    /// Φ(a) − Φ(b), as [`LambdaCirculant::difference`].
    fn sub(self, rhs: &LambdaCirculant) -> Self::Output {
        self.difference(rhs)
    }
}

impl Neg for &LambdaCirculant {
    type Output = Result<LambdaCirculant>;

    /// −Φ: the negated first row, exactly (errors only when the new operator's tables cannot
    /// be allocated).
    fn neg(self) -> Self::Output {
        let row = self.first_row().iter().map(|z| -z).collect();
        LambdaCirculant::new(row, self.lambda())
    }
}

impl Mul<Complex64> for &LambdaCirculant {
    type Output = Result<LambdaCirculant>;

    /// s·Φ, as [`LambdaCirculant::scale`].
    fn mul(self, s: Complex64) -> Self::Output {
        self.scale(s)
    }
}

impl Mul<&LambdaCirculant> for Complex64 {
    type Output = Result<LambdaCirculant>;

    /// s·Φ, as [`LambdaCirculant::scale`].
    fn mul(self, phi: &LambdaCirculant) -> Self::Output {
        phi.scale(self)
    }
}

impl Div<Complex64> for &LambdaCirculant {
    type Output = Result<LambdaCirculant>;

    /// Φ/s, as [`LambdaCirculant::div_scalar`] (each entry divided directly).
    fn div(self, s: Complex64) -> Self::Output {
        self.div_scalar(s)
    }
}
