//! The algebra of multilevel λ-circulants of one shape and one set of factors: the tensor
//! product of the rings ℂ\[z_l\]/(z_l^{n_l} − λ_l). Products, sums, scalar multiples and
//! powers stay in it (the generator of Φ_1Φ_2 is its first row m_1ᵀΦ_2 = (Φ_2ᵀm_1)ᵀ,
//! computed with the accurate product); the transpose and adjoint change λ_l to 1/λ_l.

use super::circulant::MultilevelCirculant;
use super::shape::{for_each_index, strides};
use crate::alloc::try_with_capacity;
use crate::error::{Error, Result};
use crate::operator::Op;
use num_complex::Complex64;

type C = Complex64;

impl MultilevelCirculant {
    /// [`Error::InvalidArgument`] naming both shapes when they differ, [`Error::LambdaMismatch`]
    /// (the first level whose factors differ) when the factors do.
    fn check_same_algebra(&self, other: &Self) -> Result<()> {
        if self.shape() != other.shape() {
            return Err(Error::InvalidArgument(format!(
                "multilevel operators of shapes {:?} and {:?} do not form one algebra (the \
                 shapes must be equal)",
                self.shape(),
                other.shape()
            )));
        }
        if let Some(l) =
            (0..self.lambdas().len()).find(|&l| self.lambdas()[l] != other.lambdas()[l])
        {
            let (a, b) = (self.lambdas()[l], other.lambdas()[l]);
            return Err(Error::LambdaMismatch {
                left: (a.re, a.im),
                right: (b.re, b.im),
            });
        }
        Ok(())
    }

    /// The operator with generator `m` and this one's shape and factors.
    fn with_generator(&self, m: Vec<C>) -> Result<Self> {
        Self::new(m, self.shape().to_vec(), self.lambdas().to_vec())
    }

    /// Φ_1·Φ_2 (the algebra is commutative). Errors: shapes or factors differ
    /// ([`Error::InvalidArgument`], [`Error::LambdaMismatch`]), or an entry overflows
    /// ([`Error::NonFinite`] naming the generator).
    pub fn product(&self, other: &Self) -> Result<Self> {
        self.check_same_algebra(other)?;
        let m = other.apply(self.generator(), Op::Transpose)?;
        self.with_generator(m)
    }

    /// Φ_1 + Φ_2 (errors as [`product`](Self::product)).
    pub fn sum(&self, other: &Self) -> Result<Self> {
        self.check_same_algebra(other)?;
        let m = self
            .generator()
            .iter()
            .zip(other.generator())
            .map(|(a, b)| a + b)
            .collect();
        self.with_generator(m)
    }

    /// Φ_1 − Φ_2 (errors as [`product`](Self::product)).
    pub fn difference(&self, other: &Self) -> Result<Self> {
        self.check_same_algebra(other)?;
        let m = self
            .generator()
            .iter()
            .zip(other.generator())
            .map(|(a, b)| a - b)
            .collect();
        self.with_generator(m)
    }

    /// s·Φ ([`Error::NonFinite`] for a non-finite s or an entry that overflows).
    pub fn scale(&self, s: C) -> Result<Self> {
        crate::error::check_finite("the scalar", &[s])?;
        let m = self.generator().iter().map(|a| a * s).collect();
        self.with_generator(m)
    }

    /// The identity of a shape and factors (generator e_0).
    pub fn identity(shape: Vec<usize>, lambdas: Vec<C>) -> Result<Self> {
        let n = super::shape::checked_size(&shape, "the multilevel operator")?;
        let mut m = crate::alloc::try_filled("the generator", "", n, C::new(0.0, 0.0))?;
        m[0] = C::new(1.0, 0.0);
        Self::new(m, shape, lambdas)
    }

    /// Φ^k for any integer k (k < 0: the inverse's power; [`Error::Singular`] when Φ is
    /// singular), by repeated squaring with the accurate product.
    pub fn powi(&self, k: i64) -> Result<Self> {
        let base = if k < 0 { self.inverse()? } else { self.clone() };
        let mut e = k.unsigned_abs();
        if e == 0 {
            return Self::identity(self.shape().to_vec(), self.lambdas().to_vec());
        }
        let mut acc: Option<Self> = None;
        let mut sq = base;
        loop {
            if e & 1 == 1 {
                acc = Some(match acc {
                    None => sq.clone(),
                    Some(a) => a.product(&sq)?,
                });
            }
            e >>= 1;
            if e == 0 {
                break;
            }
            sq = sq.product(&sq)?;
        }
        Ok(acc.expect("e ≥ 1 sets a bit"))
    }

    /// Φ⁻¹, in the same algebra: its first row r solves Φᵀr = e_0, i.e. (Φᵀ = JΦJ)
    /// r = J·solve(Φ, e_{N−1}), one certified solve. Errors: as [`solve`](Self::solve).
    pub fn inverse(&self) -> Result<Self> {
        let n = self.n();
        let mut e = crate::alloc::try_filled("the right-hand side", "", n, C::new(0.0, 0.0))?;
        e[n - 1] = C::new(1.0, 0.0);
        let mut r = self.solve(&e)?;
        r.reverse();
        self.with_generator(r)
    }

    /// Φᵀ, as the row-convention operator with factors 1/λ_l and generator
    /// m′\[e\] = m\[−e mod n\]·Π_{l: e_l ≠ 0} λ_l (checked against the dense transpose).
    ///
    /// Errors: [`Error::InvalidArgument`] for a λ_l = 0 (Φᵀ is lower triangular on that
    /// level; use [`Op::Transpose`] products instead) or a 1/λ_l that overflows.
    pub fn transpose(&self) -> Result<Self> {
        let lambdas = self.lambdas();
        let mut inv = Vec::with_capacity(lambdas.len());
        for (l, &lam) in lambdas.iter().enumerate() {
            if lam == C::new(0.0, 0.0) {
                return Err(Error::InvalidArgument(format!(
                    "the transpose of a multilevel lambda-circulant with lambda_{l} = 0 is lower \
                     triangular on level {l} and has no row-convention form; use apply(x, \
                     Op::Transpose) instead"
                )));
            }
            let r = crate::scale::cdiv(C::new(1.0, 0.0), lam);
            if !(r.re.is_finite() && r.im.is_finite()) {
                return Err(Error::InvalidArgument(format!(
                    "the transpose has factor 1/lambda_{l}, which overflows double precision \
                     (|lambda_{l}| = {:e}); use apply(x, Op::Transpose) instead",
                    lam.norm()
                )));
            }
            inv.push(r);
        }
        let shape = self.shape();
        let st = strides(shape);
        let m = self.generator();
        let mut mt = try_with_capacity("the generator", "", m.len())?;
        mt.resize(m.len(), C::new(0.0, 0.0));
        for_each_index(shape, |flat, e| {
            let mut src = 0;
            let mut v = C::new(1.0, 0.0);
            for (l, &el) in e.iter().enumerate() {
                src += ((shape[l] - el) % shape[l]) * st[l];
                if el != 0 {
                    v *= lambdas[l];
                }
            }
            mt[flat] = m[src] * v;
        });
        Self::new(mt, shape.to_vec(), inv)
    }

    /// Φᴴ (the conjugate of [`transpose`](Self::transpose); factors conj(1/λ_l)).
    pub fn adjoint(&self) -> Result<Self> {
        let t = self.transpose()?;
        let m = t.generator().iter().map(|z| z.conj()).collect();
        let l = t.lambdas().iter().map(|z| z.conj()).collect();
        Self::new(m, self.shape().to_vec(), l)
    }
}
