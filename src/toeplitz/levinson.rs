//! Levinson's recursion for Hermitian positive definite Toeplitz systems (O(N²), N ≤
//! [`LEVINSON_MAX`]).
//!
//! With P = T/t_0 (ρ_k = t_k/t_0, ρ_0 = 1) and r = (ρ_1, …, ρ_k), the leading blocks satisfy
//! P_{k+1} = [[P_k, J·conj(r)], [(J·r)ᵀ, 1]] (J the reversal). Carrying x = P_k⁻¹b_{0..k} and
//! the Yule–Walker vector y = −P_k⁻¹r, Hermitian symmetry (J·P_k·J = conj(P_k)) gives
//! P_k⁻¹J·conj(r) = −J·conj(y), so with β = 1 + Σ_i ρ_{i+1}·conj(y_i) (the ratio of
//! successive leading minors, real and > 0 exactly when P_{k+1} is positive definite):
//!
//! ```text
//! μ = (b_k − Σ_i ρ_{k−i} x_i)/β,           x ← [x + μ·J·conj(y); μ]
//! α = (−ρ_{k+1} − Σ_i ρ_{k−i} y_i)/β,      y ← [y + α·J·conj(y); α]
//! ```
//!
//! A β that is not real positive (to rounding: Re β ≤ N·ε, or |Im β| > √ε) means that the
//! leading block of size k + 1 is not positive definite: [`Error::NotPositiveDefinite`]
//! naming k + 1. Its forward error is that of a weakly stable method, ‖Δx‖/‖x‖ ≲ ε·κ(T)²
//! in the worst case (Cybenko, 1980: Levinson's recursion is as stable as Cholesky for
//! positive definite T up to that factor), so it is for small, well-conditioned systems.

use super::Toeplitz;
use crate::error::{Error, Result};
use crate::solve::Scalar;

/// Largest N of the Levinson solver: its O(N²) work (N = 8192: 1.3·10⁸ flops) is already
/// far more than the preconditioned CG of a well-conditioned system needs.
pub const LEVINSON_MAX: usize = 8192;

/// x with Tx = b by Levinson's recursion, for Hermitian positive definite T, N ≤
/// [`LEVINSON_MAX`], in the field S (f64 for a real T and b: conj is then the identity).
pub(super) fn levinson<S: Scalar>(t: &Toeplitz, b: &[S]) -> Result<Vec<S>> {
    let n = t.n();
    if n > LEVINSON_MAX {
        return Err(Error::InvalidArgument(format!(
            "the Levinson solver is O(N²) and limited to N ≤ {LEVINSON_MAX}, got N = {n}; use \
             method cg"
        )));
    }
    if !t.is_hermitian() {
        return Err(Error::InvalidArgument(
            "the Levinson solver needs a Hermitian Toeplitz matrix (first row = conj(first \
             column), real diagonal); use method gmres"
                .into(),
        ));
    }
    let t0 = t.first_column()[0].re;
    let not_pd = |k: usize, v: String| Error::NotPositiveDefinite {
        what: "the Levinson recursion",
        detail: format!("leading block of size {k}: {v}"),
    };
    if t0.is_nan() || t0 <= 0.0 {
        return Err(not_pd(1, format!("t_0 = {t0:e} ≤ 0")));
    }
    let rho: Vec<S> = t
        .first_column()
        .iter()
        .map(|z| S::from_complex(*z) / t0)
        .collect();
    let mut x = Vec::with_capacity(n);
    let mut y = Vec::with_capacity(n);
    x.push(b[0] / t0);
    if n > 1 {
        y.push(-rho[1]);
    }
    let tol = n as f64 * f64::EPSILON;
    let mut tmp = vec![S::ZERO; n];
    for k in 1..n {
        let beta: S = S::from_re(1.0) + (0..k).map(|i| rho[i + 1] * y[i].conj()).sum::<S>();
        if beta.re().is_nan()
            || beta.re() <= tol
            || beta.im().abs() > f64::EPSILON.sqrt()
            || !beta.re().is_finite()
        {
            return Err(not_pd(
                k + 1,
                format!("the ratio of leading minors is {beta}"),
            ));
        }
        let beta = beta.re();
        let s: S = (0..k).map(|i| rho[k - i] * x[i]).sum();
        let mu = (b[k] / t0 - s) / beta;
        for i in 0..k {
            tmp[i] = x[i] + mu * y[k - 1 - i].conj();
        }
        x[..k].copy_from_slice(&tmp[..k]);
        x.push(mu);
        if k + 1 < n {
            let s: S = (0..k).map(|i| rho[k - i] * y[i]).sum();
            let alpha = (-rho[k + 1] - s) / beta;
            for i in 0..k {
                tmp[i] = y[i] + alpha * y[k - 1 - i].conj();
            }
            y[..k].copy_from_slice(&tmp[..k]);
            y.push(alpha);
        }
    }
    if !x.iter().all(|z| z.is_finite()) {
        return Err(Error::Overflow {
            what: "the Levinson solution",
        });
    }
    Ok(x)
}
