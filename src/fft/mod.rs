//! Spectral products y = S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x)): two unnormalised DFTs of length L
//! in opposite directions around a multiplier w, with optional geometric scalings
//! S_in(n) = ρ_in^n and S_out(n) = ρ_out^n. Every FFT kernel of the operator is one or two of
//! these: Φ = D·C·D⁻¹ with ρ = γ^{∓1}; the circulant and skew-circulant parts of the split;
//! the zero-padded Toeplitz convolution, where x is shorter than L and y is truncated. So the
//! products Φx, Φᵀx, Φᴴx and every kernel share one implementation of the passes.
//!
//! The passes around the two FFTs are fused: S_in and the check of ‖x‖² into the copy-in, w
//! into one multiply, S_out into the copy-out (or the accumulation); all are vectorised (see
//! `crate::pointwise`). The split kernel's two products share their input pass
//! ([`SpectralProduct::apply_sum`]): one read of x writes both the circulant part's copy and
//! the skew part's S_in ⊙ x.
//!
//! Three forms, each behind one interface ([`form::Form`]: apply into a [`Dest`] with a work
//! buffer and scratch; the scratch length), chosen once per length by [`SpectralProduct`]
//! (thresholds in [`sizes`]):
//!
//! * **radix-4** (`radix4.rs`; L a power of two from [`sizes::RADIX4_MIN`] with a scaling,
//!   from [`sizes::radix4_unscaled_min`] without): four products of length L/4 on tfhe-fft's
//!   unordered pairs, with the scalings and one radix-4 butterfly stage of each FFT fused into
//!   the input and output passes;
//! * **pair** (`pair.rs`): two FFTs of length L, tfhe-fft's unordered pair for the other
//!   powers of two from [`unordered_min`](sizes::unordered_min) (its forward transform leaves
//!   the spectrum permuted and its inverse reads it back, with w stored permuted, which skips
//!   the reordering an FFT in natural order needs), rustfft's plans otherwise;
//! * **four-step** (`four_step.rs`; other L ≥ [`sizes::FOUR_STEP_MIN`] that factor): the
//!   four-step (Bailey) factorisation of each DFT into length-R and length-C rustfft
//!   transforms (L = R·C), with the transpose left out, because a product never needs the
//!   spectrum in natural order.
//!
//! From [`parallel::PARALLEL_MIN`] the radix-4 and four-step forms split one product over the
//! rayon pool (`parallel.rs` says when; the results are bit-identical to the serial ones).
//!
//! The other files: `scaling.rs`, the tables of D and D⁻¹ every form reads; `plans.rs`, the
//! process-wide plan cache (public as `lambdacirc::plans`); `unordered.rs`, tfhe-fft's
//! unordered plans; `sizes.rs`, the length rules. Dependencies run one way: product → forms →
//! scaling → pointwise, and forms → plans → unordered.

mod form;
mod four_step;
mod pair;
mod parallel;
pub mod plans;
mod product;
mod radix4;
pub(crate) mod real;
#[cfg(test)]
mod reference;
mod scaling;
mod sizes;
mod unordered;

pub(crate) use form::Dest;
pub(crate) use parallel::serial;
pub(crate) use plans::{plan, real_plans, RealPlans};
pub(crate) use product::SpectralProduct;
pub(crate) use scaling::root_power_polar;
pub(crate) use scaling::Scaling;
pub(crate) use sizes::{is_smooth, next_smooth, tfhe_uses_avx512, unordered_min_for};
