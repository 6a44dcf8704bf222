//! Multilevel λ-circulant preconditioners of a multilevel Toeplitz matrix, level by level,
//! each returned as a [`MultilevelCirculant`] with one factor λ_l per level.
//!
//! # The formulas (checked against a dense least-squares projection in numpy)
//! A multilevel λ-circulant Φ(m, λ) is the multilevel Toeplitz matrix with
//! t_Φ\[d\] = m\[d mod n\]·Π_l (λ_l if d_l < 0): its generator entry m\[e\] serves the offsets
//! d with d_l ∈ {e_l, e_l − n_l} on each level with e_l > 0 (d_l = 0 where e_l = 0). Both
//! preconditioners take m\[e\] = Σ_d Π_l w_l(d_l)·t\[d\] over those 2^{#\{l: e_l>0\}} offsets,
//! with per-level weights:
//! * [`strang`] (every λ_l ≠ 0): the central offsets, w = 1 on d_l = e_l for e_l < n_l/2,
//!   1/λ_l on d_l = e_l − n_l for e_l > n_l/2, and half of each for e_l = n_l/2.
//! * [`optimal`] (any λ_l): the Frobenius-nearest multilevel λ-circulant,
//!   m\[e\] = Σ_d c(d)·conj(w(d))·t\[d\] / Σ_d c(d)·|w(d)|² with c(d) = Π_l (n_l − |d_l|) the
//!   number of entries of offset d and w(d) = Π_l λ_l^{\[d_l<0\]}; the denominator factorises,
//!   Π_l ((n_l − e_l) + e_l|λ_l|²), so the weights are w⁺ = (n_l − e_l)/den_l and
//!   w⁻ = e_l·conj(λ_l)/den_l (λ = 1: T. Chan's (n_l − |d_l|)/n_l per level).
//!
//! Every function returns [`Error::Singular`] when the result is singular (some
//! |μ| ≤ N·ε·max|μ|). The plain formula forms |λ_l|²: factors are accepted within 2^±500
//! ([`Error::InvalidArgument`] outside, where 1-D's scaled form would be needed).

use super::circulant::MultilevelCirculant;
use super::shape::for_each_index;
use super::toeplitz::MultilevelToeplitz;
use crate::alloc::try_filled;
use crate::error::{check_finite, Error, Result};
use crate::scale::cdiv;
use num_complex::Complex64;

type C = Complex64;

/// Per level and e_l: the weights (w⁺ on d_l = e_l, w⁻ on d_l = e_l − n_l).
type Weights = Vec<Vec<(C, C)>>;

/// m\[e\] = Σ_d Π_l w_l(d_l)·t\[d\] (module docs).
fn weighted(t: &MultilevelToeplitz, w: &Weights) -> Result<Vec<C>> {
    let shape = t.shape();
    let mut m = try_filled(
        "the preconditioner's generator",
        "",
        t.n(),
        C::new(0.0, 0.0),
    )?;
    let d = shape.len();
    let mut off = vec![0isize; d];
    for_each_index(shape, |flat, e| {
        let active: Vec<usize> = (0..d).filter(|&l| e[l] > 0).collect();
        let mut sum = C::new(0.0, 0.0);
        for mask in 0u64..(1u64 << active.len()) {
            let mut f = C::new(1.0, 0.0);
            for l in 0..d {
                off[l] = e[l] as isize;
            }
            for (bit, &l) in active.iter().enumerate() {
                let (wp, wm) = w[l][e[l]];
                if mask >> bit & 1 == 1 {
                    off[l] -= shape[l] as isize;
                    f *= wm;
                } else {
                    f *= wp;
                }
            }
            if f != C::new(0.0, 0.0) {
                sum += f * t.coefficient(&off);
            }
        }
        m[flat] = sum;
    });
    Ok(m)
}

/// [`Error::InvalidArgument`] unless there is one finite factor per level within 2^±500.
fn check_lambdas(t: &MultilevelToeplitz, lambdas: &[C]) -> Result<()> {
    if lambdas.len() != t.shape().len() {
        return Err(Error::InvalidArgument(format!(
            "a preconditioner of shape {:?} needs {} factors lambda (one per level), got {}",
            t.shape(),
            t.shape().len(),
            lambdas.len()
        )));
    }
    check_finite("lambdas", lambdas)?;
    if let Some(l) = lambdas.iter().position(|z| {
        *z != C::new(0.0, 0.0) && !(2f64.powi(-500)..=2f64.powi(500)).contains(&z.norm())
    }) {
        return Err(Error::InvalidArgument(format!(
            "multilevel preconditioners take factors of modulus within 2^±500; lambda_{l} = {}",
            lambdas[l]
        )));
    }
    Ok(())
}

/// The multilevel λ-circulant with generator [`weighted`]`(t, w)`; `Err(Singular)` when
/// some |μ| ≤ N·ε·max|μ|.
fn from_weights(t: &MultilevelToeplitz, lambdas: &[C], w: &Weights) -> Result<MultilevelCirculant> {
    let c = MultilevelCirculant::new(weighted(t, w)?, t.shape().to_vec(), lambdas.to_vec())?;
    crate::toeplitz::preconditioners::check_nonsingular(c.eigenvalues())?;
    Ok(c)
}

/// The level-wise Strang multilevel λ-circulant of T (module docs); every λ_l ≠ 0.
///
/// Errors: [`Error::InvalidArgument`] for a λ_l = 0, a wrong number of factors or one
/// beyond 2^±500; [`Error::NonFinite`]; [`Error::Singular`] when the result is singular.
pub fn strang(t: &MultilevelToeplitz, lambdas: &[C]) -> Result<MultilevelCirculant> {
    check_lambdas(t, lambdas)?;
    if let Some(l) = lambdas.iter().position(|z| *z == C::new(0.0, 0.0)) {
        return Err(Error::InvalidArgument(format!(
            "strang needs every lambda_l ≠ 0 (the wrapped entries are t/lambda), but lambda_{l} = 0"
        )));
    }
    let one = C::new(1.0, 0.0);
    let w: Weights = t
        .shape()
        .iter()
        .zip(lambdas)
        .map(|(&n, &lam)| {
            let inv = cdiv(one, lam);
            (0..n)
                .map(|e| match (2 * e).cmp(&n) {
                    _ if e == 0 => (one, C::new(0.0, 0.0)),
                    std::cmp::Ordering::Less => (one, C::new(0.0, 0.0)),
                    std::cmp::Ordering::Greater => (C::new(0.0, 0.0), inv),
                    std::cmp::Ordering::Equal => (one * 0.5, inv * 0.5),
                })
                .collect()
        })
        .collect();
    from_weights(t, lambdas, &w)
}

/// The Frobenius-optimal multilevel λ-circulant of T (T. Chan's per level for λ = 1;
/// module docs). For a Hermitian positive definite T and every |λ_l| = 1 it is Hermitian
/// positive definite.
///
/// Errors: as [`strang`] but λ_l = 0 is allowed.
pub fn optimal(t: &MultilevelToeplitz, lambdas: &[C]) -> Result<MultilevelCirculant> {
    check_lambdas(t, lambdas)?;
    let w: Weights = t
        .shape()
        .iter()
        .zip(lambdas)
        .map(|(&n, &lam)| {
            (0..n)
                .map(|e| {
                    if e == 0 {
                        return (C::new(1.0, 0.0), C::new(0.0, 0.0));
                    }
                    let (a, b) = ((n - e) as f64, e as f64);
                    let den = a + b * lam.norm_sqr();
                    (C::new(a / den, 0.0), lam.conj() * (b / den))
                })
                .collect()
        })
        .collect();
    from_weights(t, lambdas, &w)
}

/// The angles of each level's λ-grid, θ_{l,k} = (2πk − arg λ_l)/n_l in [−π, π) (the 1-D
/// [`crate::toeplitz::preconditioners::lambda_grid`] per level): mode k of the multilevel
/// λ-circulant has the eigenvalue f(θ_{1,k_1}, …, θ_{d,k_d}) in [`from_symbol`].
///
/// Errors: [`Error::InvalidArgument`] for a wrong number of factors or a |λ_l| ≠ 1 (to
/// 1e-12); [`Error::TooLarge`].
pub fn lambda_grids(shape: &[usize], lambdas: &[C]) -> Result<Vec<Vec<f64>>> {
    super::shape::checked_size(shape, "the preconditioner")?;
    if lambdas.len() != shape.len() {
        return Err(Error::InvalidArgument(format!(
            "a preconditioner of shape {shape:?} needs {} factors lambda (one per level), got {}",
            shape.len(),
            lambdas.len()
        )));
    }
    check_finite("lambdas", lambdas)?;
    if let Some(l) = lambdas.iter().position(|z| (z.norm() - 1.0).abs() > 1e-12) {
        return Err(Error::InvalidArgument(format!(
            "from_symbol needs every |lambda_l| = 1 (the eigenvalues are the symbol on the unit \
             circle), got |lambda_{l}| = {}",
            lambdas[l].norm()
        )));
    }
    shape
        .iter()
        .zip(lambdas)
        .map(|(&n, &lam)| crate::toeplitz::preconditioners::lambda_grid(n, lam))
        .collect()
}

/// The multilevel λ-circulant (every |λ_l| = 1) whose eigenvalues are `mu` (C order, shape
/// `shape`, each level in the 1-D mode order): m\[j\] = Π_l γ_l^{−j_l}·(1/N)Σ_k μ\[k\]·Π_l
/// ω_l^{k_l j_l} (γ_l = λ_l^{1/n_l} principal, ω_l = e^{2πi/n_l}), the inverse of the
/// eigenvalue formula of [`MultilevelCirculant::eigenvalues`]. With `mu` the symbol on
/// [`lambda_grids`] it is the symbol preconditioner.
///
/// Errors: those of [`lambda_grids`]; [`Error::LengthMismatch`] for mu,
/// [`Error::NonFinite`]; [`Error::Singular`] when some |μ| ≤ N·ε·max|μ|.
pub fn from_symbol(mu: Vec<C>, shape: &[usize], lambdas: &[C]) -> Result<MultilevelCirculant> {
    lambda_grids(shape, lambdas)?;
    let n: usize = shape.iter().product();
    if mu.len() != n {
        return Err(Error::LengthMismatch {
            expected: n,
            actual: mu.len(),
        });
    }
    check_finite("the symbol's values", &mu)?;
    crate::toeplitz::preconditioners::check_nonsingular(&mu)?;
    let mut m = mu;
    super::fftn::Axes::new(shape).transform_once(&mut m, false)?;
    let inv = 1.0 / n as f64;
    // γ_l^{−j_l} from its exact phase (no powers: their rounding grows with j_l).
    for_each_index(shape, |flat, j| {
        let phase: f64 = (0..shape.len())
            .map(|l| -lambdas[l].arg() * j[l] as f64 / shape[l] as f64)
            .sum();
        m[flat] *= C::from_polar(inv, phase);
    });
    let c = MultilevelCirculant::new(m, shape.to_vec(), lambdas.to_vec())?;
    crate::toeplitz::preconditioners::check_nonsingular(c.eigenvalues())?;
    Ok(c)
}
