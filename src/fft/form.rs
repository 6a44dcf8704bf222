//! The interface every form of a spectral product implements: where its result goes
//! ([`Dest`]) and how it is applied with a work buffer and scratch ([`Form`]).

use num_complex::Complex64 as C;

/// Where a product's result goes.
pub(crate) enum Dest<'a> {
    /// Into the work buffer itself (length L).
    Work,
    /// y = result[..y.len()].
    Store(&'a mut [C]),
    /// y += result[..y.len()].
    Add(&'a mut [C]),
}

/// One way to compute y = S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x)) of length L (see `src/fft/mod.rs`).
pub(crate) trait Form {
    /// Length of the scratch [`apply`](Self::apply) needs.
    fn scratch_len(&self) -> usize;

    /// The product of `x` (length ≤ L, zero-padded) into `work` (length L) and then `dest`
    /// (length ≤ L for `Store`/`Add`). Returns a squared norm q of the input, accumulated
    /// alongside a pass the product makes anyway: ‖x‖² (the pair, from its input pass) or
    /// ‖S_in ⊙ x‖² (the four-step and radix-4 forms, from the spectrum's squared norm
    /// L·‖S_in ⊙ x‖² in their w pass, by Parseval). So q lies within the factors
    /// min|S_in|², max|S_in|² of ‖x‖², and it is ∞ or NaN when some x_k is non-finite.
    fn apply(&self, x: &[C], work: &mut [C], dest: Dest<'_>, scratch: &mut [C]) -> f64;
}
