//! Inputs and the floor shared by the benches.

use lambdacirc::plans::{self, Fft, FftDirection};
use lambdacirc::Complex64 as C;
use std::sync::Arc;

/// Deterministic pseudo-random complex vector (SplitMix64).
pub fn vec(n: usize, seed: u64) -> Vec<C> {
    let mut s = seed;
    let mut unit = move || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    (0..n).map(|_| C::new(unit(), unit())).collect()
}

/// The floor: a bare rustfft forward + inverse pair of length N, in place, with its plans
/// and scratch made once (rustfft's plans, through lambdacirc's plan cache: the planning is
/// the same, and the benches do not compile rustfft's planner again).
pub struct RustfftPair {
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    scratch: Vec<C>,
}

impl RustfftPair {
    /// The pair of length `n`.
    pub fn new(n: usize) -> Self {
        let fwd = plans::plan(n, FftDirection::Forward);
        let inv = plans::plan(n, FftDirection::Inverse);
        let len = fwd
            .get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len());
        Self {
            fwd,
            inv,
            scratch: vec![C::new(0.0, 0.0); len],
        }
    }

    /// One forward and one inverse transform of `buf`, unnormalised: the values grow by N per
    /// pair and eventually overflow, which costs nothing on x86 (no inf/NaN penalty; values
    /// never become subnormal).
    pub fn run(&mut self, buf: &mut [C]) {
        self.fwd.process_with_scratch(buf, &mut self.scratch);
        self.inv.process_with_scratch(buf, &mut self.scratch);
    }
}
