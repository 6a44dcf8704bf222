//! One operator abstraction for every family of the crate, in the shape of faer's
//! `LinOp`/`Precond` and realfft's `make_scratch_vec`: [`LinearOperator`] (y = Ax, Aᵀx or
//! Aᴴx with caller-provided scratch) and [`Precond`] (z = M⁻¹r), so that the Krylov solvers
//! of [`crate::solve`] are written once ([`crate::solve::cg`], [`crate::solve::gmres`]).
//!
//! # Conventions
//! * The field S is f64 or [`Complex64`] ([`Scalar`]). An operator implements the f64 form
//!   only where its data can be real; applying it to real vectors when it is not real
//!   ([`LinearOperator::is_real`] false) is [`Error::InvalidArgument`] naming the complex
//!   entry, never the real part of a complex product.
//! * Scratch is always complex ([`Complex64`]; real kernels carve their real buffers out of
//!   it, two reals per entry), of length ≥ [`LinearOperator::scratch_len`]; an operator
//!   that takes its scratch from its own pool reports 0 and ignores the slice.
//!   [`LinearOperator::make_scratch_vec`] and [`LinearOperator::make_output_vec`] allocate
//!   through the crate's checked allocation ([`Error::TooLarge`] instead of an abort).
//! * x has length `ncols` (`nrows` for [`Op::Transpose`]/[`Op::Adjoint`]), y the other one;
//!   every operator here is square. A real operator's [`Op::Adjoint`] is its
//!   [`Op::Transpose`]. Errors are those of the family's own product (a NaN/∞ in x is
//!   [`Error::NonFinite`]); on error y is unspecified.
//! * [`Precond::apply_precond`] applies the preconditioner's *inverse*, M⁻¹ (scipy's `M=`
//!   is the same thing: an operator approximating A⁻¹). A λ-circulant used as a
//!   preconditioner is applied as it is, so it is passed as the inverse M⁻¹ (the Toeplitz
//!   solves build it from M, `src/toeplitz/solve.rs`); [`Identity`] is M = I.

use crate::alloc::try_filled;
use crate::error::{Error, Result};
use crate::operator::{LambdaCirculant, Op};
use crate::solve::Scalar;
use num_complex::Complex64;

type C = Complex64;

/// A linear operator A on vectors of the field S (module docs for the conventions).
pub trait LinearOperator<S: Scalar>: Sync {
    /// Rows of A (the length of y = Ax).
    fn nrows(&self) -> usize;
    /// Columns of A (the length of x in y = Ax).
    fn ncols(&self) -> usize;
    /// Whether A is real (then the f64 form applies, where the family has one).
    fn is_real(&self) -> bool;
    /// The scratch (complex entries) [`apply_with_scratch`](Self::apply_with_scratch) needs
    /// for every [`Op`]; 0 for an operator with its own scratch pool.
    fn scratch_len(&self) -> usize;
    /// y = Ax, Aᵀx or Aᴴx (`op`) with scratch of length ≥
    /// [`scratch_len`](Self::scratch_len).
    fn apply_with_scratch(&self, x: &[S], y: &mut [S], scratch: &mut [C], op: Op) -> Result<()>;

    /// A zeroed scratch vector of [`scratch_len`](Self::scratch_len);
    /// [`Error::TooLarge`] when it cannot be allocated.
    fn make_scratch_vec(&self) -> Result<Vec<C>> {
        try_filled(
            "the operator's scratch",
            "",
            self.scratch_len(),
            C::new(0.0, 0.0),
        )
    }

    /// A zeroed output vector of length [`nrows`](Self::nrows); [`Error::TooLarge`] when it
    /// cannot be allocated.
    fn make_output_vec(&self) -> Result<Vec<S>> {
        try_filled("the operator's output", "", self.nrows(), S::ZERO)
    }
}

/// A preconditioner: z = M⁻¹r for an M ≈ A (module docs).
pub trait Precond<S: Scalar>: LinearOperator<S> {
    /// z = M⁻¹r with scratch of length ≥ [`LinearOperator::scratch_len`]; by default the
    /// operator's own product ([`Op::Plain`]): the operator is M⁻¹.
    fn apply_precond(&self, r: &[S], z: &mut [S], scratch: &mut [C]) -> Result<()> {
        self.apply_with_scratch(r, z, scratch, Op::Plain)
    }
}

/// The identity of size n: M = I (no preconditioner).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Identity {
    n: usize,
}

impl Identity {
    /// The n×n identity.
    #[must_use]
    pub fn new(n: usize) -> Self {
        Self { n }
    }
}

impl<S: Scalar> LinearOperator<S> for Identity {
    fn nrows(&self) -> usize {
        self.n
    }
    fn ncols(&self) -> usize {
        self.n
    }
    fn is_real(&self) -> bool {
        true
    }
    fn scratch_len(&self) -> usize {
        0
    }
    fn apply_with_scratch(&self, x: &[S], y: &mut [S], _: &mut [C], _: Op) -> Result<()> {
        check_lengths(self.n, x, y)?;
        y.copy_from_slice(x);
        Ok(())
    }
}

impl<S: Scalar> Precond<S> for Identity {}

/// [`Error::LengthMismatch`] unless x and y both have length n.
fn check_lengths<S>(n: usize, x: &[S], y: &[S]) -> Result<()> {
    for len in [x.len(), y.len()] {
        if len != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: len,
            });
        }
    }
    Ok(())
}

/// nrows = ncols = n() and is_real of a square family `$t` (inside its impl).
macro_rules! square_dims {
    ($t:ty) => {
        fn nrows(&self) -> usize {
            self.n()
        }
        fn ncols(&self) -> usize {
            self.n()
        }
        fn is_real(&self) -> bool {
            <$t>::is_real(self)
        }
    };
}
pub(crate) use square_dims;

impl LinearOperator<C> for LambdaCirculant {
    square_dims!(LambdaCirculant);
    fn scratch_len(&self) -> usize {
        self.complex_scratch_len()
    }
    fn apply_with_scratch(&self, x: &[C], y: &mut [C], scratch: &mut [C], op: Op) -> Result<()> {
        LambdaCirculant::apply_with_scratch(self, x, y, scratch, op)
    }
}

/// The real-data products ([`LambdaCirculant::apply_with_scratch`] on f64 vectors); for an operator
/// that is not real, `scratch_len` is 0 and the product is [`Error::InvalidArgument`].
impl LinearOperator<f64> for LambdaCirculant {
    square_dims!(LambdaCirculant);
    fn scratch_len(&self) -> usize {
        LambdaCirculant::scratch_len::<f64>(self).unwrap_or(0)
    }
    fn apply_with_scratch(
        &self,
        x: &[f64],
        y: &mut [f64],
        scratch: &mut [C],
        op: Op,
    ) -> Result<()> {
        LambdaCirculant::apply_with_scratch(self, x, y, scratch, op)
    }
}

/// A λ-circulant preconditioner is applied as it is: it holds M⁻¹ (module docs).
impl Precond<C> for LambdaCirculant {}

/// As for the complex form, on real data.
impl Precond<f64> for LambdaCirculant {}

/// ‖b − Ax‖₂/‖b‖₂ with r = b − Ax written into r (0 for b = 0 and r = 0, ∞ for b = 0 and
/// r ≠ 0): the true relative residual every solver's success is judged by.
pub(crate) fn relative_residual<S: Scalar>(
    a: &impl LinearOperator<S>,
    b: &[S],
    x: &[S],
    r: &mut [S],
    scratch: &mut [C],
) -> Result<f64> {
    a.apply_with_scratch(x, r, scratch, Op::Plain)?;
    r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = *bi - *ri);
    let bn = S::norm2(b);
    let rn = S::norm2(r);
    Ok(if bn == 0.0 {
        if rn == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    } else {
        rn / bn
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    // The families above `solve` that implement the trait (test code only: the library's
    // dependencies run from them to here).
    use crate::paradiag::{AllAtOnce, DiagonalPreconditioner};
    use crate::toeplitz::Toeplitz;

    /// Each family's trait product is its own product, bit for bit, in both fields; the
    /// transposed products of ParaDiag's operators are errors.
    #[test]
    fn trait_products_are_the_families_products() {
        let c = |re: f64, im: f64| C::new(re, im);
        let n = 12;
        let row: Vec<C> = (0..n).map(|k| c(1.0 / (k + 1) as f64, 0.0)).collect();
        let phi = LambdaCirculant::new(row.clone(), c(0.5, 0.0)).unwrap();
        let x: Vec<C> = (0..n).map(|k| c(k as f64 - 3.0, 0.5 * k as f64)).collect();
        let xr: Vec<f64> = x.iter().map(|z| z.re).collect();
        for op in [Op::Plain, Op::Transpose, Op::Adjoint] {
            let mut y = LinearOperator::<C>::make_output_vec(&phi).unwrap();
            let mut s = LinearOperator::<C>::make_scratch_vec(&phi).unwrap();
            LinearOperator::apply_with_scratch(&phi, &x, &mut y, &mut s, op).unwrap();
            assert_eq!(y, phi.apply(&x, op).unwrap());
            let mut yr = LinearOperator::<f64>::make_output_vec(&phi).unwrap();
            let mut s = LinearOperator::<f64>::make_scratch_vec(&phi).unwrap();
            LinearOperator::apply_with_scratch(&phi, &xr, &mut yr, &mut s, op).unwrap();
            assert_eq!(yr, phi.apply(&xr, op).unwrap());
        }
        let t = Toeplitz::new(row.clone(), row.iter().map(|z| z * 2.0).collect()).unwrap();
        let mut y = vec![C::ZERO; n];
        LinearOperator::apply_with_scratch(&t, &x, &mut y, &mut [], Op::Transpose).unwrap();
        assert_eq!(y, t.apply(&x, Op::Transpose).unwrap());
        let mut yr = vec![0.0; n];
        LinearOperator::apply_with_scratch(&t, &xr, &mut yr, &mut [], Op::Plain).unwrap();
        assert_eq!(yr, t.apply(&xr, Op::Plain).unwrap());
        // A complex λ-circulant has no real products.
        let cplx = LambdaCirculant::new(row, c(0.0, 1.0)).unwrap();
        let err = LinearOperator::apply_with_scratch(&cplx, &xr, &mut yr, &mut [], Op::Plain);
        assert!(matches!(err, Err(Error::InvalidArgument(_))), "{err:?}");
        // ParaDiag: K and P_α⁻¹ on a 4×3 grid.
        let cols = vec![vec![c(1.0, 0.0), c(-1.0, 0.0), c(0.0, 0.0), c(0.0, 0.0)]];
        let diags = vec![vec![c(1.0, 0.0), c(2.0, 0.0), c(3.0, 0.0)]];
        let k = AllAtOnce::new(&cols, &diags).unwrap();
        let u: Vec<C> = x.clone();
        let mut ku = vec![C::ZERO; n];
        LinearOperator::apply_with_scratch(&k, &u, &mut ku, &mut [], Op::Plain).unwrap();
        assert_eq!(ku, k.apply(&u).unwrap());
        assert!(LinearOperator::apply_with_scratch(&k, &u, &mut ku, &mut [], Op::Adjoint).is_err());
        let p = DiagonalPreconditioner::new(&cols, &diags, c(1e-3, 0.0)).unwrap();
        let mut z = vec![C::ZERO; n];
        p.apply_precond(&u, &mut z, &mut []).unwrap();
        assert_eq!(z, p.solve(&u).unwrap());
        // The identity copies, and checks lengths.
        Precond::<f64>::apply_precond(&Identity::new(n), &xr, &mut yr, &mut []).unwrap();
        assert_eq!(yr, xr);
        assert!(Precond::<f64>::apply_precond(&Identity::new(3), &xr, &mut yr, &mut []).is_err());
    }
}
