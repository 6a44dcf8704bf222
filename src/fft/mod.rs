//! Shared FFT plans (rustfft), cached process-wide so that building many operators of one
//! size (e.g. in the algebra or a λ-plane sweep) plans each length once.

pub(crate) mod product;

use rustfft::{Fft, FftDirection, FftPlanner};
use std::sync::{Arc, Mutex, OnceLock};

fn planner() -> &'static Mutex<FftPlanner<f64>> {
    static P: OnceLock<Mutex<FftPlanner<f64>>> = OnceLock::new();
    P.get_or_init(|| Mutex::new(FftPlanner::new()))
}

/// An FFT plan of length `n` (unnormalised, rustfft's sign convention: forward uses e^{−2πi jk/n}).
pub(crate) fn plan(n: usize, dir: FftDirection) -> Arc<dyn Fft<f64>> {
    let mut p = planner().lock().unwrap_or_else(|e| e.into_inner());
    p.plan_fft(n, dir)
}

/// Whether every prime factor of `n` is at most 7 (lengths rustfft transforms fastest).
pub(crate) fn is_smooth(mut n: usize) -> bool {
    if n == 0 {
        return false;
    }
    for p in [2, 3, 5, 7] {
        while n % p == 0 {
            n /= p;
        }
    }
    n == 1
}

/// The smallest 7-smooth integer ≥ `n` that is even (rustfft is fastest on even lengths).
pub(crate) fn next_smooth(n: usize) -> usize {
    let mut m = n.max(2);
    loop {
        if m % 2 == 0 && is_smooth(m) {
            return m;
        }
        m += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_sizes() {
        assert!(is_smooth(1024));
        assert!(is_smooth(2 * 3 * 5 * 7 * 7));
        assert!(!is_smooth(4099));
        assert_eq!(next_smooth(2 * 4099 - 1), 8232);
        assert_eq!(next_smooth(127), 128);
    }
}
