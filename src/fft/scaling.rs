//! The geometric scalings of a spectral product, D = diag(γ^k) and D⁻¹ (γ = λ^{1/N}), as
//! tables the pointwise passes read: one full table for short lengths, two-level tables
//! s_k = hi[k / B]·lo[k mod B] beyond. Every entry is formed directly from ln|λ| and arg λ
//! ([`root_power_polar`]), never by repeated multiplication.

use crate::pointwise::{self, Powers};
use num_complex::Complex64 as C;

/// γ^{s·k} (γ = λ^{1/n} the principal root, λ ≠ 0) in polar form, (ln|γ^{s·k}|, arg γ^{s·k})
/// = (t·ln|λ|, t·arg λ) with t = s·k/n: every power is formed directly from ln|λ| and arg λ,
/// so it carries a relative error of a few ε whatever k (no accumulation).
pub(crate) fn root_power_polar(ln_abs: f64, arg: f64, n: usize, sign: f64, k: usize) -> (f64, f64) {
    let t = sign * k as f64 / n as f64;
    (t * ln_abs, t * arg)
}

/// e^{l + ia} from (l, a).
pub(super) fn from_log_polar((l, a): (f64, f64)) -> C {
    C::from_polar(l.exp(), a)
}

/// Largest length for which a [`Scaling`] is one full table: up to here the table stays in
/// L1/L2, beyond it the two-level tables cost less than streaming an N-long table alongside
/// the FFT's data.
const FULL_TABLE_MAX: usize = 4096;

/// A scaling s_k = γ^{σ·k} (k < N, σ = ±1, γ = λ^{1/N} the principal root, λ ≠ 0): D or D⁻¹.
/// Every entry is formed directly from ln|λ| and arg λ ([`root_power_polar`], a relative
/// error of a few ε, no accumulation). The entries are kept as one table for
/// N ≤ [`FULL_TABLE_MAX`], and beyond as two-level tables s_k = hi[k / B]·lo[k mod B] (B a
/// power of two near √N, O(√N) memory) so that no N-long table is streamed from memory; both
/// are a [`Powers`] (one block or many).
#[derive(Clone)]
pub(crate) struct Scaling {
    ln_abs: f64,
    arg: f64,
    n: usize,
    sign: f64,
    table: Powers,
}

impl Scaling {
    /// s_k = γ^{sign·k} for the principal root γ of `lambda` (≠ 0) of order `n`.
    pub(crate) fn new(lambda: C, n: usize, sign: f64) -> Self {
        debug_assert!(lambda != C::new(0.0, 0.0));
        // One block (a full table) up to FULL_TABLE_MAX; beyond, 2048 ≤ B ≈ √N.
        let block = if n <= FULL_TABLE_MAX {
            n.next_power_of_two().max(4)
        } else {
            ((n as f64).sqrt() as usize).next_power_of_two().max(2048)
        };
        let (ln_abs, arg) = (lambda.norm().ln(), lambda.arg());
        let at = |m| from_log_polar(root_power_polar(ln_abs, arg, n, sign, m));
        let lo: Vec<C> = (0..block).map(at).collect();
        let hi = (0..n.div_ceil(block)).map(|a| at(a * block)).collect();
        Self {
            ln_abs,
            arg,
            n,
            sign,
            table: Powers::new(hi, &lo),
        }
    }

    /// s_m in polar form (ln|s_m|, arg s_m).
    pub(super) fn polar(&self, m: usize) -> (f64, f64) {
        root_power_polar(self.ln_abs, self.arg, self.n, self.sign, m)
    }

    /// s_m, formed directly.
    pub(super) fn at(&self, m: usize) -> C {
        from_log_polar(self.polar(m))
    }

    /// dst = s ⊙ src; Σ|src_k|².
    pub(super) fn mul_to(&self, dst: &mut [C], src: &[C]) -> f64 {
        pointwise::mul_powers_to(dst, src, &self.table)
    }

    /// y = s ⊙ y.
    pub(crate) fn mul_assign(&self, y: &mut [C]) {
        pointwise::mul_powers_assign(y, &self.table)
    }

    /// y += s ⊙ t.
    pub(super) fn mul_add(&self, y: &mut [C], t: &[C]) {
        pointwise::mul_powers_add(y, t, &self.table)
    }

    /// copy = src and dst = s ⊙ src in one pass; Σ|src_k|².
    pub(super) fn copy_and_mul_to(&self, copy: &mut [C], dst: &mut [C], src: &[C]) -> f64 {
        pointwise::copy_and_mul_powers_to(copy, dst, src, &self.table)
    }
}
