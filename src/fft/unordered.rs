//! tfhe-fft's *unordered* plans of power-of-two lengths: the forward transform leaves the
//! spectrum in a permuted order that the inverse transform reads back. A product never needs
//! the spectrum in natural order, so it uses the unordered pair and stores its multiplier in
//! the permuted order ([`Unordered::spectrum_order`]). The plans are shared through the cache
//! ([`super::plans`]).

use dyn_stack::PodStack;
use num_complex::Complex64 as C;
use rustfft::FftDirection;
use std::f64::consts::PI;
use tfhe_fft::ordered::FftAlgo;
use tfhe_fft::unordered::{Method, Plan};

/// A tfhe-fft unordered plan of a power-of-two length n, with the order of its spectrum.
///
/// `fwd` computes X_k = Σ_j x_j e^{−2πi jk/n} (rustfft's forward) but stores X_{perm[i]} in
/// slot i; `inv` reads that order and computes Σ_k X_k e^{+2πi jk/n} in natural order. Both
/// are unnormalised.
pub(crate) struct Unordered {
    plan: Plan,
    perm: Vec<usize>,
    scratch_len: usize,
}

impl Unordered {
    /// The plan of length `n` (a power of two ≥ 64), or `None` if its spectrum order cannot be
    /// read off (not expected; products then use rustfft).
    pub(super) fn new(n: usize) -> Option<Self> {
        // A fixed base algorithm and size per length, the fastest found by timing them, keeps
        // results reproducible (tfhe-fft's Method::Measure times candidates as it plans):
        // Dif8 with base 64 at 2^6, Dif16 at 2^7 and 2^8, Dif8 with base 512 at 2^9 and at
        // 2^14 (the quarter length of N = 2^16's radix-4 products), Dif4 with base 1024 (or n)
        // elsewhere.
        let method = match n {
            64 => Method::UserProvided {
                base_algo: FftAlgo::Dif8,
                base_n: 64,
            },
            128 | 256 => Method::UserProvided {
                base_algo: FftAlgo::Dif16,
                base_n: n,
            },
            512 | 16384 => Method::UserProvided {
                base_algo: FftAlgo::Dif8,
                base_n: 512,
            },
            _ => Method::UserProvided {
                base_algo: FftAlgo::Dif4,
                base_n: n.min(1024),
            },
        };
        let plan = Plan::new(n, method);
        // Slot i of the transform of x_j = δ_{j1} holds e^{−2πi·perm[i]/n}; the entries are
        // exact to an ulp, their spacing is 2π/n, so rounding the angle recovers perm[i].
        let mut e1 = vec![C::new(0.0, 0.0); n];
        plan.fwd_monomial(1, &mut e1);
        let mut seen = vec![false; n];
        let mut perm = Vec::with_capacity(n);
        for z in &e1 {
            let k = ((-z.im.atan2(z.re) * n as f64 / (2.0 * PI)).round() as i64)
                .rem_euclid(n as i64) as usize;
            if std::mem::replace(&mut seen[k], true) {
                return None;
            }
            perm.push(k);
        }
        let scratch_len = plan
            .fft_scratch()
            .unaligned_bytes_required()
            .div_ceil(std::mem::size_of::<C>());
        Some(Self {
            plan,
            perm,
            scratch_len,
        })
    }

    /// Slot i of the spectrum holds frequency perm[i].
    #[cfg(test)]
    fn perm(&self) -> &[usize] {
        &self.perm
    }

    /// The multiplier of a pair F_τ(w ⊙ F_σ ·) (F_σ in direction `first`, w(j) its value at
    /// frequency j of F_σ's output), in the order in which [`fwd`](Self::fwd) then w then
    /// [`inv`](Self::inv) compute that pair: slot i holds w(perm\[i\]) for σ = −, and
    /// w(−perm\[i\] mod n) for σ = +, since F₋ = F₊R with R the reversal (Rv)_k = v_{−k mod n},
    /// so F₋(w ⊙ F₊x) = F₊R(w ⊙ F₊x) = F₊((Rw) ⊙ RF₊x) = F₊((Rw) ⊙ F₋x).
    pub(crate) fn spectrum_order<'a>(
        &'a self,
        first: FftDirection,
        w: impl Fn(usize) -> C + 'a,
    ) -> impl Iterator<Item = C> + 'a {
        let n = self.perm.len();
        self.perm.iter().map(move |&k| match first {
            FftDirection::Forward => w(k),
            FftDirection::Inverse => w((n - k) % n),
        })
    }

    /// Length of the scratch [`fwd`](Self::fwd) and [`inv`](Self::inv) need.
    pub(crate) fn scratch_len(&self) -> usize {
        self.scratch_len
    }

    /// The forward transform, in place, into the permuted order.
    pub(crate) fn fwd(&self, buf: &mut [C], scratch: &mut [C]) {
        self.plan.fwd(buf, PodStack::new_any(scratch));
    }

    /// The inverse transform, in place, from the permuted order.
    pub(crate) fn inv(&self, buf: &mut [C], scratch: &mut [C]) {
        self.plan.inv(buf, PodStack::new_any(scratch));
    }
}

#[cfg(test)]
mod tests {
    use super::super::sizes::unordered_min;
    use super::*;
    use rustfft::FftPlanner;

    /// The unordered forward transform is rustfft's forward transform permuted by `perm`, and
    /// the inverse undoes it (n times the identity), for every length from unordered_min()
    /// (2^6 with AVX-512, 2^9 without) to 2^16: up to 2^10 one base transform (Dif8 or Dif16
    /// below 2^9), 2^11 … 2^16 add radix-2, 4 and 8 levels. Tolerance: both transforms are
    /// backward stable with normwise errors below c·ε·log₂n (3.6e-15 at 2^16 for c = 1), so
    /// 1e-14 catches any wrong slot (an O(1) error).
    #[test]
    fn unordered_is_a_permuted_rustfft() {
        let min = unordered_min();
        assert!(min == 64 || min == 512);
        for lg in min.trailing_zeros()..=16 {
            let n = 1usize << lg;
            let u = Unordered::new(n).expect("a power of two");
            let x: Vec<C> = (0..n)
                .map(|k| C::new((0.37 * k as f64).sin(), (1.1 * k as f64 + 0.2).cos()))
                .collect();
            let mut want = x.clone();
            FftPlanner::new()
                .plan_fft(n, FftDirection::Forward)
                .process(&mut want);
            let mut got = x.clone();
            let mut s = vec![C::default(); u.scratch_len()];
            u.fwd(&mut got, &mut s);
            let norm = want.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            let err = got
                .iter()
                .zip(u.perm())
                .map(|(g, &k)| (g - want[k]).norm_sqr())
                .sum::<f64>()
                .sqrt();
            assert!(err < 1e-14 * norm, "fwd n={n}: {err:e}");
            u.inv(&mut got, &mut s);
            let err = got
                .iter()
                .zip(&x)
                .map(|(g, x)| (g / n as f64 - x).norm_sqr())
                .sum::<f64>()
                .sqrt();
            let xn = x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            assert!(err < 1e-14 * xn, "inv n={n}: {err:e}");
        }
    }
}
