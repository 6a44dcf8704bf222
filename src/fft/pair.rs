//! The pair form of a spectral product: two FFTs of length L around the w pass, with S_in
//! fused into the copy-in (and the check of ‖x‖²) and S_out into the copy-out or the
//! accumulation. The FFTs are tfhe-fft's unordered pair for the powers of two that have one
//! (it skips the reordering an FFT in natural order needs; w is stored permuted), rustfft's
//! plans otherwise.

use super::form::{Dest, Form};
use super::plans::plan;
use super::scaling::Scaling;
use super::unordered::Unordered;
use crate::pointwise;
use num_complex::Complex64 as C;
use rustfft::{Fft, FftDirection};
use std::sync::Arc;

/// The pair form: two FFTs of length L around the w pass.
#[derive(Clone)]
pub(super) struct Pair {
    /// w in the order of `ffts`' spectrum.
    w: Vec<C>,
    pre: Option<Box<Scaling>>,
    post: Option<Box<Scaling>>,
    ffts: Transforms,
}

/// The two FFTs of a [`Pair`].
#[derive(Clone)]
enum Transforms {
    /// rustfft plans in directions σ (`first`) and τ, spectrum in natural order.
    Ordered {
        first: Arc<dyn Fft<f64>>,
        second: Arc<dyn Fft<f64>>,
    },
    /// A tfhe-fft unordered plan (L a power of two ≥
    /// [`unordered_min`](super::sizes::unordered_min)): always the forward transform first,
    /// spectrum in the plan's permuted order; for σ = + this is F₊((Rw) ⊙ F₋x) with w reversed
    /// (see [`Unordered::spectrum_order`]).
    Unordered(Arc<Unordered>),
}

impl Transforms {
    /// The transforms for length `len` with F_σ in direction `first`, and w rearranged into
    /// the order of their spectrum.
    /// `u` is [`unordered`](super::plans::unordered)`(len)`, looked up once by the caller.
    fn new(w: Vec<C>, first: FftDirection, u: Option<Arc<Unordered>>) -> (Self, Vec<C>) {
        let len = w.len();
        match u {
            Some(u) => {
                let wp = u.spectrum_order(first, |k| w[k]).collect();
                (Transforms::Unordered(u), wp)
            }
            None => (
                Transforms::Ordered {
                    first: plan(len, first),
                    second: plan(len, first.opposite_direction()),
                },
                w,
            ),
        }
    }

    fn scratch_len(&self) -> usize {
        match self {
            Transforms::Ordered { first, second } => first
                .get_inplace_scratch_len()
                .max(second.get_inplace_scratch_len()),
            Transforms::Unordered(u) => u.scratch_len(),
        }
    }

    /// work = F_τ(w ⊙ F_σ work).
    fn transform(&self, work: &mut [C], w: &[C], scratch: &mut [C]) {
        match self {
            Transforms::Ordered { first, second } => {
                first.process_with_scratch(work, scratch);
                pointwise::mul_assign(work, w);
                second.process_with_scratch(work, scratch);
            }
            Transforms::Unordered(u) => {
                u.fwd(work, scratch);
                pointwise::mul_assign(work, w);
                u.inv(work, scratch);
            }
        }
    }
}

impl Pair {
    /// The pair form of the product with multiplier `w` (natural order of F_σ's output, F_σ in
    /// direction `first`) on tfhe-fft's unordered plan `u` if given, else on rustfft's plans.
    pub(super) fn new(
        w: Vec<C>,
        first: FftDirection,
        pre: Option<Scaling>,
        post: Option<Scaling>,
        u: Option<Arc<Unordered>>,
    ) -> Self {
        let (ffts, w) = Transforms::new(w, first, u);
        Self {
            w,
            pre: pre.map(Box::new),
            post: post.map(Box::new),
            ffts,
        }
    }

    /// Whether the FFTs are tfhe-fft's unordered pair.
    #[cfg(test)]
    pub(super) fn is_unordered(&self) -> bool {
        matches!(self.ffts, Transforms::Unordered(_))
    }

    /// y = a(x) + b(x) for two pairs of length N = x.len() = y.len() = t.len(), with x read
    /// once, by one pass that writes x into y and S_in ⊙ x into t, if `a` has no input scaling
    /// and `b` has one (else `None`, and nothing is written). Returns ‖x‖².
    pub(super) fn apply_sum(
        a: &Self,
        b: &Self,
        x: &[C],
        y: &mut [C],
        t: &mut [C],
        scratch: &mut [C],
    ) -> Option<f64> {
        let (None, Some(s)) = (&a.pre, &b.pre) else {
            return None;
        };
        let q = s.copy_and_mul_to(y, t, x);
        a.transform(y, Dest::Work, scratch);
        b.transform(t, Dest::Add(y), scratch);
        Some(q)
    }

    /// Everything after the input pass: `work` holds S_in ⊙ x, zero-padded.
    fn transform(&self, work: &mut [C], dest: Dest<'_>, scratch: &mut [C]) {
        self.ffts.transform(work, &self.w, scratch);
        match (dest, &self.post) {
            (Dest::Work, Some(s)) => s.mul_assign(work),
            (Dest::Work, None) => {}
            (Dest::Store(y), Some(s)) => {
                let ny = y.len();
                s.mul_to(y, &work[..ny]);
            }
            (Dest::Store(y), None) => {
                let ny = y.len();
                y.copy_from_slice(&work[..ny]);
            }
            (Dest::Add(y), Some(s)) => {
                let ny = y.len();
                s.mul_add(y, &work[..ny]);
            }
            (Dest::Add(y), None) => {
                let ny = y.len();
                y.iter_mut().zip(&work[..ny]).for_each(|(y, t)| *y += t);
            }
        }
    }
}

impl Form for Pair {
    fn scratch_len(&self) -> usize {
        self.ffts.scratch_len()
    }

    fn apply(&self, x: &[C], work: &mut [C], dest: Dest<'_>, scratch: &mut [C]) -> f64 {
        let nx = x.len();
        let q = match &self.pre {
            Some(s) => s.mul_to(&mut work[..nx], x),
            None => pointwise::copy_to(&mut work[..nx], x),
        };
        work[nx..].fill(C::new(0.0, 0.0));
        self.transform(work, dest, scratch);
        q
    }
}

#[cfg(test)]
mod tests {
    use super::super::plans::unordered;
    use super::super::reference::check_against_sums;
    use super::*;

    /// The pair form with rustfft's plans (L = 32, 64, 90, 512, 1024) and with tfhe-fft's
    /// unordered pair where L has one (512, 1024, and 64 with AVX-512), with zero padding and
    /// truncation.
    #[test]
    fn pair_matches_the_sums() {
        for &(len, nx, ny) in &[
            (32, 32, 32),
            (64, 64, 64),
            (90, 50, 45),
            (512, 512, 512),
            (1024, 1000, 700),
        ] {
            for u in [None].into_iter().chain(unordered(len).map(Some)) {
                let unordered = u.is_some();
                check_against_sums(len, nx, ny, |w, first, pre, post| {
                    let p = Pair::new(w.to_vec(), first, pre, post, u.clone());
                    assert_eq!(p.is_unordered(), unordered);
                    Box::new(p)
                });
            }
        }
    }
}
