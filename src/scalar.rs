//! The field of the crate's operators and solvers: [`Scalar`], implemented by f64 (real
//! data) and Complex64 only (sealed). Every family's generic products and solves
//! (`apply::<S>`, `solve::<S>`) reach their real or complex path through [`Scalar::split`]
//! and [`Scalar::view`], which the compiler resolves per type (no run-time dispatch).
//!
//! Every norm and division here is homogeneous (see `src/scale.rs`): a power-of-two
//! scaling of the operator or the right-hand side scales the iterates exactly, which the
//! λ-circulant solve's scaling step relies on.

use crate::pow2::{exponent, scalbn, scalbn_c};
use crate::scale::{cabs, cdiv, norm2};
use num_complex::Complex64;
use std::iter::Sum;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

type C = Complex64;

mod sealed {
    /// Only f64 and Complex64 are fields of the crate's solvers.
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for num_complex::Complex64 {}
}

/// The field of a Krylov iteration and of a [`crate::solve::linop::LinearOperator`]: f64 (real
/// data, conj the identity) or Complex64. Sealed: only these two implement it.
pub trait Scalar:
    sealed::Sealed
    + Copy
    + PartialEq
    + std::fmt::Debug
    + std::fmt::Display
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + MulAssign<f64>
    + DivAssign<f64>
    + Sum
    + Send
    + Sync
{
    /// 0.
    const ZERO: Self;
    /// The scalar with real part x (imaginary part 0).
    fn from_re(x: f64) -> Self;
    /// The complex conjugate (the identity for f64).
    fn conj(self) -> Self;
    /// The real part.
    fn re(self) -> f64;
    /// The imaginary part (0 for f64).
    fn im(self) -> f64;
    /// |z|, homogeneous and free of overflow before |z| itself overflows.
    fn abs(self) -> f64;
    /// Whether every part is finite.
    fn is_finite(self) -> bool;
    /// a/b, homogeneous (never forms |b|² of a raw b).
    fn hdiv(self, b: Self) -> Self;
    /// ‖v‖₂, homogeneous (as `norm2` of `src/scale.rs`).
    fn norm2(v: &[Self]) -> f64;
    /// 2^k·z, exact unless it under- or overflows.
    fn scale2(self, k: i32) -> Self;
    /// z as an element of this field: z itself, or Re z for f64 (for data known real).
    fn from_complex(z: C) -> Self;
    /// The value as a complex number.
    fn to_complex(self) -> C;
    /// Whether this is the real field (f64).
    const REAL: bool;
    /// x as the slice of its field: how a generic call reaches the family's real or complex
    /// path (resolved at compile time).
    fn view(x: &[Self]) -> Slice<'_>;
    /// x and y (of one field) as the slices of that field, as [`view`](Self::view).
    fn split<'a>(x: &'a [Self], y: &'a mut [Self]) -> Pair<'a>;
}

/// A slice of a [`Scalar`] as the slice of its field ([`Scalar::view`]).
#[derive(Debug)]
pub enum Slice<'a> {
    /// Real data.
    Real(&'a [f64]),
    /// Complex data.
    Complex(&'a [C]),
}

/// An input and an output slice of one [`Scalar`] as slices of its field
/// ([`Scalar::split`]).
#[derive(Debug)]
pub enum Pair<'a> {
    /// Real data: x and y.
    Real(&'a [f64], &'a mut [f64]),
    /// Complex data: x and y.
    Complex(&'a [C], &'a mut [C]),
}

impl Scalar for f64 {
    const ZERO: Self = 0.0;
    const REAL: bool = true;
    fn view(x: &[Self]) -> Slice<'_> {
        Slice::Real(x)
    }
    fn split<'a>(x: &'a [Self], y: &'a mut [Self]) -> Pair<'a> {
        Pair::Real(x, y)
    }
    fn from_re(x: f64) -> Self {
        x
    }
    fn conj(self) -> Self {
        self
    }
    fn re(self) -> f64 {
        self
    }
    fn im(self) -> f64 {
        0.0
    }
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    fn hdiv(self, b: Self) -> Self {
        self / b
    }
    fn norm2(v: &[Self]) -> f64 {
        norm2_real(v)
    }
    fn scale2(self, k: i32) -> Self {
        scalbn(self, k)
    }
    fn from_complex(z: C) -> Self {
        z.re
    }
    fn to_complex(self) -> C {
        C::new(self, 0.0)
    }
}

impl Scalar for C {
    const ZERO: Self = C::new(0.0, 0.0);
    const REAL: bool = false;
    fn view(x: &[Self]) -> Slice<'_> {
        Slice::Complex(x)
    }
    fn split<'a>(x: &'a [Self], y: &'a mut [Self]) -> Pair<'a> {
        Pair::Complex(x, y)
    }
    fn from_re(x: f64) -> Self {
        C::new(x, 0.0)
    }
    fn conj(self) -> Self {
        C::conj(&self)
    }
    fn re(self) -> f64 {
        self.re
    }
    fn im(self) -> f64 {
        self.im
    }
    fn abs(self) -> f64 {
        cabs(self)
    }
    fn is_finite(self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
    fn hdiv(self, b: Self) -> Self {
        cdiv(self, b)
    }
    fn norm2(v: &[Self]) -> f64 {
        norm2(v)
    }
    fn scale2(self, k: i32) -> Self {
        scalbn_c(self, k)
    }
    fn from_complex(z: C) -> Self {
        z
    }
    fn to_complex(self) -> C {
        self
    }
}

/// ‖v‖₂ of a real vector, as `norm2` of `src/scale.rs`: one pass when Σv_k² lies safely inside
/// the normal range, else after scaling by the power of two of max|v_k|.
pub(crate) fn norm2_real(v: &[f64]) -> f64 {
    let s: f64 = v.iter().map(|x| x * x).sum();
    if (2f64.powi(-900)..=2f64.powi(900)).contains(&s) {
        return s.sqrt();
    }
    let a = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let Some(e) = exponent(a) else {
        // All zero, or a non-finite entry.
        return if a == 0.0 { 0.0 } else { f64::NAN };
    };
    let s: f64 = v
        .iter()
        .map(|x| {
            let w = scalbn(*x, -e);
            w * w
        })
        .sum();
    scalbn(s.sqrt(), e)
}
