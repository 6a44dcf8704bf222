//! The scaled FFT along time, V⁻¹ = FΓ and V = Γ⁻¹F⁻¹ (see the module docs of
//! [`crate::paradiag`] for the conventions).

use super::tiles::Map;
use super::{check_grid, grid_len};
use crate::alloc::try_with_capacity;
use crate::error::{Error, Result};
use crate::fft::{plan, root_power_polar};
use num_complex::Complex64 as C;
use rustfft::{Fft, FftDirection};
use std::sync::Arc;

/// The largest ε·cond(V) a transform is built for. The round-off floor of P_α⁻¹ is
/// c·ε·cond(V) relative to the result, with c ≤ 8(1 + log₂N_t) (tested) ≤ 480 for any N_t an
/// array can hold, so below this bound the preconditioner keeps a relative error under 1/2
/// (it still contracts the error); beyond it P_α⁻¹ can be wrong in every digit. With
/// cond(V) = max(|α|, 1/|α|)^{(N_t−1)/N_t} this admits about 2.3e-13 ≤ |α| ≤ 4.5e12 for large
/// N_t (wider for small N_t; every α for N_t = 1).
pub const MAX_ROUNDOFF: f64 = 1e-3;

/// The time transform of ParaDiag for N_t steps and the parameter α: Γ = diag(α^{n/N_t})
/// (principal root, each power formed directly from ln|α| and arg α), the forward map
/// V⁻¹ = FΓ ([`to_modes`](Self::to_modes)), the inverse V = Γ⁻¹F⁻¹
/// ([`from_modes`](Self::from_modes), including the 1/N_t) and the shift coefficients
/// d = FΓc of a column c ([`shifts`](Self::shifts)).
///
/// ```
/// use lambdacirc::paradiag::TimeTransform;
/// use lambdacirc::Complex64 as C;
/// let t = TimeTransform::new(4, C::new(0.1, 0.0))?;
/// let r: Vec<C> = (0..8).map(|k| C::new(k as f64, 1.0)).collect(); // (N_t, N_x) = (4, 2)
/// let mut modes = vec![C::new(0.0, 0.0); 8];
/// let mut back = vec![C::new(0.0, 0.0); 8];
/// t.to_modes(&r, 2, &mut modes)?;
/// t.from_modes(&modes, 2, &mut back)?;
/// assert!(r.iter().zip(&back).all(|(a, b)| (a - b).norm() < 1e-13));
/// # Ok::<(), lambdacirc::Error>(())
/// ```
#[derive(Clone)]
pub struct TimeTransform {
    n_t: usize,
    alpha: C,
    /// Γ: α^{n/N_t}.
    gamma: Vec<C>,
    /// Γ⁻¹/N_t: α^{−n/N_t}/N_t.
    gamma_inv: Vec<C>,
    fwd: Arc<dyn Fft<f64>>,
    bwd: Arc<dyn Fft<f64>>,
    fft_scratch: usize,
}

impl std::fmt::Debug for TimeTransform {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TimeTransform")
            .field("n_t", &self.n_t)
            .field("alpha", &self.alpha)
            .finish()
    }
}

impl TimeTransform {
    /// The transform for `n_t` ≥ 1 time steps and α (finite, ≠ 0; complex and negative α
    /// are allowed, with the principal root).
    ///
    /// Errors: [`Error::InvalidArgument`] for n_t = 0, α = 0, a non-finite α, or an α whose
    /// round-off floor ε·cond(V) exceeds [`MAX_ROUNDOFF`] (the message states α and cond(V));
    /// [`Error::Overflow`] when |α|^{−(N_t−1)/N_t} or |α|^{(N_t−1)/N_t} overflows;
    /// [`Error::TooLarge`] when the tables of Γ cannot be allocated (before the FFT is
    /// planned).
    pub fn new(n_t: usize, alpha: C) -> Result<Self> {
        if n_t == 0 {
            return Err(Error::InvalidArgument(
                "paradiag: N_t = 0 time steps (N_t must be ≥ 1)".into(),
            ));
        }
        if !(alpha.re.is_finite() && alpha.im.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "paradiag: alpha = {alpha} is not finite (alpha must be a finite, nonzero number)"
            )));
        }
        if alpha == C::new(0.0, 0.0) {
            return Err(Error::InvalidArgument(
                "paradiag: alpha = 0: the 0-circulant is the lower-triangular Toeplitz matrix \
                 itself, which the time FFT does not diagonalise; use a small nonzero alpha \
                 (e.g. 1e-8; the round-off floor of the preconditioner is about eps/|alpha|)"
                    .into(),
            ));
        }
        // Refused before any work: beyond the bound the transforms' rounding swamps P_α⁻¹
        // (cond is finite: ln|α| is, for finite nonzero α).
        let cond = crate::spectrum::scaling_condition(alpha, n_t);
        if f64::EPSILON * cond > MAX_ROUNDOFF {
            return Err(Error::InvalidArgument(format!(
                "paradiag: alpha = {alpha:e} gives cond(V) = max(|alpha|, 1/|alpha|)^((N_t-1)/N_t) \
                 = {cond:.3e} for N_t = {n_t}, so the round-off floor eps·cond(V) = {:.3e} of \
                 the preconditioner exceeds {MAX_ROUNDOFF:e}: its result would be meaningless; \
                 choose |alpha| nearer 1 (about 1e-12 ≤ |alpha| ≤ 1e12 is accepted for any N_t)",
                f64::EPSILON * cond
            )));
        }
        let mut gamma = try_with_capacity("the time scaling Γ", "", n_t)?;
        let mut gamma_inv = try_with_capacity("the time scaling Γ⁻¹", "", n_t)?;
        let (ln_abs, arg) = (alpha.norm().ln(), alpha.arg());
        let scale = 1.0 / n_t as f64;
        for n in 0..n_t {
            let (l, a) = root_power_polar(ln_abs, arg, n_t, 1.0, n);
            gamma.push(C::from_polar(l.exp(), a));
            gamma_inv.push(C::from_polar((-l).exp() * scale, -a));
        }
        let bad = |v: &[C]| v.iter().any(|z| !(z.re.is_finite() && z.im.is_finite()));
        if bad(&gamma) || bad(&gamma_inv) || gamma_inv.iter().any(|z| *z == C::new(0.0, 0.0)) {
            return Err(Error::Overflow {
                what: "the time scaling Γ = diag(α^{n/N_t}) or its inverse",
            });
        }
        let fwd = plan(n_t, FftDirection::Forward);
        let bwd = plan(n_t, FftDirection::Inverse);
        let fft_scratch = fwd
            .get_inplace_scratch_len()
            .max(bwd.get_inplace_scratch_len());
        Ok(Self {
            n_t,
            alpha,
            gamma,
            gamma_inv,
            fwd,
            bwd,
            fft_scratch,
        })
    }

    /// N_t.
    #[must_use]
    pub fn n_t(&self) -> usize {
        self.n_t
    }

    /// α.
    #[must_use]
    pub fn alpha(&self) -> C {
        self.alpha
    }

    /// Γ's diagonal, α^{n/N_t} for n = 0…N_t−1.
    #[must_use]
    pub fn gamma(&self) -> &[C] {
        &self.gamma
    }

    /// cond₂(V) = max(|α|, 1/|α|)^{(N_t−1)/N_t}: the factor by which the transforms can
    /// amplify rounding errors (the round-off floor of P_α⁻¹ is about ε times this).
    #[must_use]
    pub fn condition(&self) -> f64 {
        crate::spectrum::scaling_condition(self.alpha, self.n_t)
    }

    /// The shift coefficients d_k = (FΓc)_k, k = 0…N_t−1, of the column c: the eigenvalues of
    /// C(α) = `LambdaCirculant::from_first_column(c, α)` in the mode order of
    /// [`to_modes`](Self::to_modes) (μ_l = d_{(N_t−l) mod N_t} in the operator's order).
    ///
    /// Errors: [`Error::LengthMismatch`] when c's length is not N_t, [`Error::NonFinite`]
    /// for NaN/∞ in c, [`Error::Overflow`] when a coefficient overflows.
    pub fn shifts(&self, column: &[C]) -> Result<Vec<C>> {
        if column.len() != self.n_t {
            return Err(Error::LengthMismatch {
                expected: self.n_t,
                actual: column.len(),
            });
        }
        crate::error::check_finite("column", column)?;
        let mut d = try_with_capacity("the shift coefficients", "", self.n_t)?;
        d.extend(column.iter().zip(&self.gamma).map(|(c, g)| c * g));
        self.fwd.process(&mut d);
        if d.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(Error::Overflow {
                what: "the shift coefficients F·Γ·c",
            });
        }
        Ok(d)
    }

    /// out = (V⁻¹ ⊗ I) r = (FΓ ⊗ I) r for the time-major (N_t, N_x) array r: row k of out is
    /// mode k. Tiled over the spatial columns and run on the rayon pool.
    ///
    /// Errors: [`Error::InvalidArgument`] when r does not hold N_t·N_x values,
    /// [`Error::LengthMismatch`] when out does not, [`Error::NonFinite`] for NaN/∞ in r,
    /// [`Error::TooLarge`] when N_t·N_x overflows or the scratch cannot be allocated. On
    /// error `out` is unspecified.
    pub fn to_modes(&self, r: &[C], n_x: usize, out: &mut [C]) -> Result<()> {
        check_grid(self.n_t, n_x, r.len(), out.len())?;
        let (fwd, g) = (&self.fwd, &self.gamma);
        self.map(n_x, Some(g), None, "r", "the modes")
            .run(Some(r), out, |_, tile, scratch| {
                tile.vectors()
                    .for_each(|v| fwd.process_with_scratch(v, scratch));
                Ok(true)
            })
    }

    /// out = (V ⊗ I) r̂ = (Γ⁻¹F⁻¹ ⊗ I) r̂ (with the 1/N_t) for the time-major modes r̂ of
    /// shape (N_t, N_x): the inverse of [`to_modes`](Self::to_modes).
    ///
    /// Errors: as [`to_modes`](Self::to_modes), [`Error::Overflow`] when the result does.
    pub fn from_modes(&self, rhat: &[C], n_x: usize, out: &mut [C]) -> Result<()> {
        check_grid(self.n_t, n_x, rhat.len(), out.len())?;
        self.backward(Some(rhat), n_x, out)
    }

    /// [`from_modes`](Self::from_modes) of `buf` in place.
    pub(super) fn inverse_in_place(&self, buf: &mut [C], n_x: usize) -> Result<()> {
        debug_assert_eq!(Ok(buf.len()), grid_len(self.n_t, n_x));
        self.backward(None, n_x, buf)
    }

    fn backward(&self, src: Option<&[C]>, n_x: usize, out: &mut [C]) -> Result<()> {
        let (bwd, g) = (&self.bwd, &self.gamma_inv);
        self.map(n_x, None, Some(g), "the modes", "V·(modes)")
            .run(src, out, |_, tile, scratch| {
                tile.vectors()
                    .for_each(|v| bwd.process_with_scratch(v, scratch));
                Ok(true)
            })
    }

    /// A tile map over (N_t, n_x) with the FFT's scratch.
    pub(super) fn map<'a>(
        &self,
        n_x: usize,
        pre: Option<&'a [C]>,
        post: Option<&'a [C]>,
        input: &'static str,
        output: &'static str,
    ) -> Map<'a> {
        Map {
            n_t: self.n_t,
            n_x,
            groups: 1,
            pre,
            post,
            vectors: 0,
            scratch: self.fft_scratch,
            input,
            output,
        }
    }
}

impl TimeTransform {
    /// Γ⁻¹/N_t.
    pub(super) fn gamma_inv_scaled(&self) -> &[C] {
        &self.gamma_inv
    }

    /// The forward and inverse plans.
    pub(super) fn plans(&self) -> (&dyn Fft<f64>, &dyn Fft<f64>) {
        (&*self.fwd, &*self.bwd)
    }
}
