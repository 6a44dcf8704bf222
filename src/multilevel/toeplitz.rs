//! The multilevel Toeplitz matrix T[j,k] = t[k − j] and its O(N log N) products.

use super::kernel::{Kernel, Level};
use super::shape::{checked_size, strides};
use crate::alloc::{try_filled, try_with_capacity};
use crate::error::{check_finite, Error, Result};
use crate::operator::Op;
use crate::pow2::{max_exponent, scale_pow2};
use crate::scalar::Scalar;
use nalgebra::DMatrix;
use num_complex::Complex64;

type C = Complex64;

/// Coefficients beyond 2^±ENTRY_EXP are scaled by a power of two inside the kernel (as the
/// λ-circulants').
const ENTRY_EXP: i32 = 256;

/// A d-level Toeplitz matrix of shape (n_1, …, n_d): T[j, k] = t[k − j], the offsets
/// k_l − j_l ∈ (−n_l, n_l).
///
/// # Conventions
/// * Multi-indices are flattened in C order (the first level slowest), as
///   [`super::MultilevelCirculant`]; N = Π n_l.
/// * The coefficients t are stored as an array of shape (2n_1 − 1, …, 2n_d − 1) in C order,
///   offset d_l at index d_l + n_l − 1: the centre holds t\[0\] (the diagonal), index 0 along
///   a level the offset −(n_l − 1) (below the diagonal of that level).
/// * So T's first row (j = 0) is t at the offsets d_l ≥ 0, and a multilevel λ-circulant
///   Φ(m, λ) is the T with t\[d\] = m\[d mod n\]·Π_l (λ_l if d_l < 0). For d = 1, T\[j,k\] =
///   t\[k − j\] is [`crate::toeplitz::Toeplitz`] with first row t\[0..\] and first column
///   t\[0\], t\[−1\], … .
///
/// # Products
/// T is embedded in a multilevel circulant of shape (L_l), L_l ≥ 2n_l − 1 (7-smooth): one
/// d-dimensional FFT pair on the zero-padded input (the padded levels of the λ-circulants'
/// kernel), unitary, so the normwise error is a few ε·log₂N·‖t‖·‖x‖. Tᵀ = JTJ and
/// Tᴴ = J·conj(T·conj(Jx)) (J the flat reversal) run on the same kernel.
#[derive(Clone)]
pub struct MultilevelToeplitz {
    t: Vec<C>,
    shape: Vec<usize>,
    n: usize,
    kernel: Kernel,
    real: bool,
    hermitian: bool,
}

impl std::fmt::Debug for MultilevelToeplitz {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MultilevelToeplitz")
            .field("shape", &self.shape)
            .field("hermitian", &self.hermitian)
            .finish()
    }
}

/// The coefficient array's shape (2n_l − 1) and length, checked.
fn coefficient_shape(shape: &[usize]) -> Result<(Vec<usize>, usize)> {
    checked_size(shape, "the multilevel Toeplitz matrix")?;
    let cs: Vec<usize> = shape.iter().map(|&n| 2 * n - 1).collect();
    let len = checked_size(&cs, "the multilevel Toeplitz coefficients")?;
    Ok((cs, len))
}

impl MultilevelToeplitz {
    /// The multilevel Toeplitz matrix of `shape` with coefficients `t` (type docs for the
    /// storage: shape (2n_1 − 1, …, 2n_d − 1), offset d_l at index d_l + n_l − 1).
    ///
    /// Errors: [`Error::InvalidArgument`] for d = 0 or a level of size 0,
    /// [`Error::LengthMismatch`] when t's length is not Π(2n_l − 1), [`Error::NonFinite`]
    /// for NaN/∞ in t, [`Error::TooLarge`] when a size overflows or the kernel cannot be
    /// allocated.
    ///
    /// ```
    /// use lambdacirc::multilevel::MultilevelToeplitz;
    /// use lambdacirc::{Complex64, Op};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// // The 5-point Laplacian on a 3×3 grid: t[0,0] = 4, t[±1,0] = t[0,±1] = −1.
    /// let mut t = vec![c(0.0); 25];
    /// t[12] = c(4.0);
    /// for i in [7, 17, 11, 13] {
    ///     t[i] = c(-1.0);
    /// }
    /// let lap = MultilevelToeplitz::new(t, vec![3, 3])?;
    /// let y = lap.apply(&[c(1.0); 9], Op::Plain)?;
    /// assert!((y[4] - c(0.0)).norm() < 1e-14 && (y[0] - c(2.0)).norm() < 1e-14);
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn new(t: Vec<C>, shape: Vec<usize>) -> Result<Self> {
        let n = checked_size(&shape, "the multilevel Toeplitz matrix")?;
        let (cs, len) = coefficient_shape(&shape)?;
        if t.len() != len {
            return Err(Error::LengthMismatch {
                expected: len,
                actual: t.len(),
            });
        }
        check_finite("coefficients", &t)?;
        let exp = match max_exponent(&t) {
            Some(e) if !(-ENTRY_EXP..ENTRY_EXP).contains(&e) => e,
            _ => 0,
        };
        let mut ts = try_with_capacity::<C>("the scaled coefficients", "", len)?;
        ts.extend_from_slice(&t);
        scale_pow2(&mut ts, -exp);
        let levels: Vec<Level> = shape.iter().map(|&nl| Level::padded(nl)).collect();
        Kernel::transform_len(&levels)?;
        let st = strides(&cs);
        let kernel = Kernel::new(levels, exp, |d| {
            let flat: usize = d
                .iter()
                .zip(&shape)
                .zip(&st)
                .map(|((&dl, &nl), &s)| (dl + nl as isize - 1) as usize * s)
                .sum();
            ts[flat]
        })?;
        let real = t.iter().all(|z| z.im == 0.0);
        let hermitian = (0..len).all(|i| t[i] == t[len - 1 - i].conj());
        Ok(Self {
            t,
            shape,
            n,
            kernel,
            real,
            hermitian,
        })
    }

    /// The shape (n_1, …, n_d).
    #[must_use]
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// N = Π n_l.
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }

    /// The coefficient array (type docs for its layout).
    #[must_use]
    pub fn coefficients(&self) -> &[C] {
        &self.t
    }

    /// t\[d\] for offsets d_l ∈ (−n_l, n_l) (0 outside).
    #[must_use]
    pub fn coefficient(&self, d: &[isize]) -> C {
        let mut flat = 0usize;
        for (l, &dl) in d.iter().enumerate() {
            let nl = self.shape[l] as isize;
            if dl <= -nl || dl >= nl {
                return C::new(0.0, 0.0);
            }
            flat = flat * (2 * self.shape[l] - 1) + (dl + nl - 1) as usize;
        }
        self.t[flat]
    }

    /// Whether every coefficient is real.
    #[must_use]
    pub fn is_real(&self) -> bool {
        self.real
    }

    /// Whether T is Hermitian: t\[−d\] = conj(t\[d\]) for every d (exactly).
    #[must_use]
    pub fn is_hermitian(&self) -> bool {
        self.hermitian
    }

    /// Tᵀ: t\[d\] ↦ t\[−d\] (the coefficient array reversed; T\[k,j\] = t\[j − k\]).
    ///
    /// Errors: [`Error::TooLarge`] when the copy cannot be allocated.
    pub fn transpose(&self) -> Result<Self> {
        self.reflected(false)
    }

    /// Tᴴ: t\[d\] ↦ conj(t\[−d\]).
    ///
    /// Errors: as [`transpose`](Self::transpose).
    pub fn adjoint(&self) -> Result<Self> {
        self.reflected(true)
    }

    /// The reversed (and conjugated) coefficients: in the C-order layout offset −d sits at
    /// the flat reversal of offset d.
    fn reflected(&self, conj: bool) -> Result<Self> {
        let mut t = try_with_capacity::<C>("the transposed coefficients", "", self.t.len())?;
        t.extend(
            self.t
                .iter()
                .rev()
                .map(|z| if conj { z.conj() } else { *z }),
        );
        Self::new(t, self.shape.clone())
    }

    /// The dense N×N matrix, or [`Error::TooLarge`] when it cannot be allocated (checked
    /// first).
    pub fn try_to_dense(&self) -> Result<DMatrix<C>> {
        crate::alloc::check_dense(self.n)?;
        let st = strides(&self.shape);
        let d = self.shape.len();
        let mut off = vec![0isize; d];
        Ok(DMatrix::from_fn(self.n, self.n, |j, k| {
            for l in 0..d {
                let (jl, kl) = ((j / st[l]) % self.shape[l], (k / st[l]) % self.shape[l]);
                off[l] = kl as isize - jl as isize;
            }
            self.coefficient(&off)
        }))
    }

    /// The scratch (complex entries) [`apply_with_scratch`](Self::apply_with_scratch) needs
    /// on vectors of the field S (for real x also the complex copies of x and y).
    #[must_use]
    pub fn scratch_len<S: Scalar>(&self) -> usize {
        self.kernel.scratch_len_for::<S>()
    }

    /// Tx, Tᵀx or Tᴴx (`op`) on complex or real vectors (S = `Complex64` or f64; real x
    /// needs a real T and there [`Op::Adjoint`] = [`Op::Transpose`]), allocating the result;
    /// x one vector or several back to back.
    ///
    /// Errors: [`Error::InvalidArgument`] for real x on a complex T, [`Error::BatchShape`],
    /// [`Error::NonFinite`] (naming the index), [`Error::TooLarge`].
    pub fn apply<S: Scalar>(&self, x: &[S], op: Op) -> Result<Vec<S>> {
        let mut y = try_filled("the product", "", x.len(), S::ZERO)?;
        self.apply_into(x, &mut y, op)?;
        Ok(y)
    }

    /// As [`apply`](Self::apply) into `y` (of x's length), allocating the scratch; on error
    /// y is unspecified. Errors: as [`apply`](Self::apply), and [`Error::LengthMismatch`]
    /// when y's length is not x's.
    pub fn apply_into<S: Scalar>(&self, x: &[S], y: &mut [S], op: Op) -> Result<()> {
        let mut s = try_filled(
            "the product's scratch",
            "",
            self.scratch_len::<S>(),
            C::new(0.0, 0.0),
        )?;
        self.apply_with_scratch(x, y, &mut s, op)
    }

    /// As [`apply`](Self::apply) into `y` with caller scratch of length ≥
    /// [`scratch_len::<S>`](Self::scratch_len), on the complex kernel for either field.
    pub fn apply_with_scratch<S: Scalar>(
        &self,
        x: &[S],
        y: &mut [S],
        scratch: &mut [C],
        op: Op,
    ) -> Result<()> {
        self.kernel.apply_field(
            x,
            y,
            scratch,
            op,
            self.real,
            "real multilevel Toeplitz coefficients",
        )
    }
}
