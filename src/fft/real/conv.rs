//! The real cyclic convolution by realfft: one forward and one inverse real FFT of length
//! L around the multiplier rfft(h)/L, on reused plans with caller scratch.

use crate::alloc::try_filled;
use crate::error::Result;
use crate::fft::{real_plans, RealPlans};
use num_complex::Complex64;

type C = Complex64;

const ZERO: C = C::new(0.0, 0.0);

/// A real cyclic convolution y = h ⊛ x of length L by realfft (one forward and one inverse
/// real FFT around the multiplier rfft(h)/L).
#[derive(Clone)]
pub(crate) struct RealConv {
    pub(crate) len: usize,
    plans: RealPlans,
    /// rfft(h)/L: L/2 + 1 entries.
    w: Vec<C>,
    fwd_scratch: usize,
    inv_scratch: usize,
}

impl RealConv {
    /// The convolution with kernel `h` (consumed as the FFT's input).
    pub(crate) fn new(mut h: Vec<f64>) -> Result<Self> {
        let len = h.len();
        let plans = real_plans(len);
        let fwd_scratch = plans.fwd.get_scratch_len();
        let inv_scratch = plans.inv.get_scratch_len();
        let mut w = try_filled("the real convolution kernel", "", len / 2 + 1, ZERO)?;
        let mut s = try_filled("the real FFT's scratch", "", fwd_scratch, ZERO)?;
        let r = plans.fwd.process_with_scratch(&mut h, &mut w, &mut s);
        debug_assert!(r.is_ok(), "{r:?}");
        let lf = len as f64;
        w.iter_mut().for_each(|z| *z /= lf);
        Ok(Self {
            len,
            plans,
            w,
            fwd_scratch,
            inv_scratch,
        })
    }

    /// Complex scratch besides the real work buffer: the half spectrum and the FFTs' scratch.
    pub(crate) fn scratch_len(&self) -> usize {
        self.len / 2 + 1 + self.fwd_scratch.max(self.inv_scratch)
    }

    /// out = h ⊛ work, both of length L; `work` is destroyed.
    pub(crate) fn apply(&self, work: &mut [f64], out: &mut [f64], s: &mut [C]) {
        let spec = self.forward(work, s);
        let (spec, fs) = spec;
        let r = self
            .plans
            .inv
            .process_with_scratch(spec, out, &mut fs[..self.inv_scratch]);
        debug_assert!(r.is_ok(), "{r:?}");
    }

    /// The half spectrum of `work` times w (in the front of `s`), and the rest of `s`.
    pub(crate) fn forward<'s>(
        &self,
        work: &mut [f64],
        s: &'s mut [C],
    ) -> (&'s mut [C], &'s mut [C]) {
        let h = self.len / 2 + 1;
        let (spec, fs) = s.split_at_mut(h);
        let r = self
            .plans
            .fwd
            .process_with_scratch(work, spec, &mut fs[..self.fwd_scratch]);
        debug_assert!(r.is_ok(), "{r:?}");
        spec.iter_mut().zip(&self.w).for_each(|(a, b)| *a *= b);
        // The inverse reads X_0 (and X_{L/2} for even L) as real, which they are but for
        // the rounding of a non-finite input (caught afterwards).
        spec[0].im = 0.0;
        if self.len.is_multiple_of(2) {
            spec[h - 1].im = 0.0;
        }
        (spec, fs)
    }
}
