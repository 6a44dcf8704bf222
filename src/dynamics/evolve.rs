//! Modal coordinates and evolution to any time (see the module docs of [`crate::dynamics`]).

use crate::error::{check_finite, Error, Result};
use crate::operator::LambdaCirculant;
pub use crate::spectrum::ModalBasis;
use num_complex::Complex64;

type C = Complex64;

/// Largest κ(D) for which an operator with |λ| < 1 takes the modal route: the modal route's
/// error is about ε·κ(D) relative to the largest modal contribution, so ≤ 1e-13 here.
pub(crate) const KAPPA_MODAL: f64 = 1e3;

/// Which algorithm [`evolve_discrete`]/[`evolve_continuous`] use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Route {
    /// T·diag(μ^t)·T⁻¹.
    Modal,
    /// Powers / exponentials in the λ-circulant algebra.
    Algebra,
}

/// The route evolution takes for `op`.
///
/// Modal when λ ≠ 0 and either κ(D) ≤ 10³ or |λ| > 1; the algebra otherwise (λ = 0, and
/// |λ| < 1 with κ(D) > 10³). Each side of the split takes the route whose error does not
/// grow with κ(D) there: for |λ| > 1 scaling and squaring of the strongly non-normal matrix
/// loses digits, for tiny |λ| the ill-conditioned eigenbasis T does.
pub fn route(op: &LambdaCirculant) -> Route {
    let lam = op.lambda();
    if lam == C::new(0.0, 0.0) || (lam.norm() < 1.0 && op.scaling_condition() > KAPPA_MODAL) {
        Route::Algebra
    } else {
        Route::Modal
    }
}

fn check_p(op: &LambdaCirculant, p: &[C], what: &'static str) -> Result<()> {
    if p.len() != op.n() {
        return Err(Error::LengthMismatch {
            expected: op.n(),
            actual: p.len(),
        });
    }
    check_finite(what, p)
}

/// The modal coordinates P̃ = T⁻¹P (λ ≠ 0).
pub fn modes(op: &LambdaCirculant, p: &[C]) -> Result<Vec<C>> {
    check_p(op, p, "p")?;
    let b = op.modal_basis()?;
    let mut out = vec![C::new(0.0, 0.0); op.n()];
    let mut s = vec![C::new(0.0, 0.0); b.scratch_len()];
    b.to_modes(p, &mut out, &mut s);
    Ok(out)
}

/// The configuration P = T·P̃ of modal coordinates P̃ (λ ≠ 0).
pub fn from_modes(op: &LambdaCirculant, pt: &[C]) -> Result<Vec<C>> {
    check_p(op, pt, "modal coordinates")?;
    let b = op.modal_basis()?;
    let mut out = vec![C::new(0.0, 0.0); op.n()];
    let mut s = vec![C::new(0.0, 0.0); b.scratch_len()];
    b.from_modes(pt, &mut out, &mut s);
    Ok(out)
}

/// μ^t = |μ|^t·e^{it·arg μ} for real t (0^0 = 1, 0^t = 0 for t > 0).
pub(crate) fn power(mu: C, t: f64) -> C {
    if t == 0.0 {
        return C::new(1.0, 0.0);
    }
    let r = mu.norm();
    if r == 0.0 {
        return C::new(0.0, 0.0);
    }
    C::from_polar(r.powf(t), mu.arg() * t)
}

fn finite_or_overflow(v: Vec<C>) -> Result<Vec<C>> {
    if v.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        Err(Error::Overflow {
            what: "the evolved configuration",
        })
    } else {
        Ok(v)
    }
}

/// f(Φ)·p0 restricted to the modes in `keep` (all modes when `None`): the modal coordinates
/// of p0 multiplied by `f(μ_l)` (zero outside `keep`) and mapped back. Modal route only
/// (λ ≠ 0); `f` is applied to each eigenvalue in double precision.
pub fn evolve_with<F: Fn(C) -> C>(
    op: &LambdaCirculant,
    p0: &[C],
    f: F,
    keep: Option<&[usize]>,
) -> Result<Vec<C>> {
    check_p(op, p0, "p0")?;
    let m = op.eigenvalues().iter().map(|&m| f(m)).collect();
    apply_multipliers(op, p0, masked(m, keep)?)
}

/// P(t) restricted to the modes in `keep` (all when `None`), with the same multipliers as
/// [`evolve_discrete`]/[`evolve_continuous`] (double-double refined for large t); `t` must be
/// integral in discrete time. Modal route only (λ ≠ 0).
pub fn evolve_modes(
    op: &LambdaCirculant,
    p0: &[C],
    time: super::Time,
    t: f64,
    keep: Option<&[usize]>,
) -> Result<Vec<C>> {
    check_p(op, p0, "p0")?;
    let kind = match time {
        super::Time::Discrete => {
            if !t.is_finite() || t.fract() != 0.0 || t.abs() > 9.0e15 {
                return Err(Error::InvalidArgument(format!(
                    "discrete time needs an integer t, got {t}"
                )));
            }
            Mult::Power(t as i64)
        }
        super::Time::Continuous => {
            if !t.is_finite() {
                return Err(Error::NonFinite {
                    what: "t",
                    index: 0,
                });
            }
            Mult::Exp(t)
        }
    };
    op.modal_basis()?;
    apply_multipliers(op, p0, masked(multipliers(op, kind), keep)?)
}

/// `mult` with the modes outside `keep` set to zero.
fn masked(mut mult: Vec<C>, keep: Option<&[usize]>) -> Result<Vec<C>> {
    let Some(keep) = keep else {
        return Ok(mult);
    };
    let n = mult.len();
    let mut on = vec![false; n];
    for &l in keep {
        if l >= n {
            return Err(Error::InvalidArgument(format!(
                "mode index {l} out of range for N = {n}"
            )));
        }
        on[l] = true;
    }
    mult.iter_mut()
        .zip(&on)
        .filter(|(_, &on)| !on)
        .for_each(|(m, _)| *m = C::new(0.0, 0.0));
    Ok(mult)
}

/// P(t) = Φ^t·P(0) for integer t (t < 0 needs an invertible Φ). O(N log N) for any t.
pub fn evolve_discrete(op: &LambdaCirculant, p0: &[C], t: i64) -> Result<Vec<C>> {
    check_p(op, p0, "p0")?;
    if t == 0 {
        return Ok(p0.to_vec());
    }
    if t < 0 && op.is_singular() {
        return Err(op.singular_error());
    }
    match route(op) {
        Route::Modal => apply_multipliers(op, p0, multipliers(op, Mult::Power(t))),
        Route::Algebra => in_algebra(op, p0, |a| a.powi(t)),
    }
}

/// P(t) = exp(tΦ)·P(0) for real t. O(N log N) for the modal route; O(N log N·log(t‖Φ‖))
/// for the algebra route.
pub fn evolve_continuous(op: &LambdaCirculant, p0: &[C], t: f64) -> Result<Vec<C>> {
    check_p(op, p0, "p0")?;
    if !t.is_finite() {
        return Err(Error::NonFinite {
            what: "t",
            index: 0,
        });
    }
    match route(op) {
        Route::Modal => apply_multipliers(op, p0, multipliers(op, Mult::Exp(t))),
        Route::Algebra => in_algebra(op, p0, |a| expm(a, t)),
    }
}

/// Above this |t| (discrete) or |t|·max|μ| (continuous) the modes that matter get their
/// eigenvalue powers in double-double (module `precise`): below it t·ε ≤ 1e-13.
pub(crate) const PRECISE_ABOVE: f64 = 1e3;

/// At most this many modes are refined (a tie of more modes than this at a huge t keeps
/// the double-precision powers for the rest, with their t·ε error).
pub(crate) const PRECISE_MAX_MODES: usize = 64;

#[derive(Clone, Copy)]
pub(crate) enum Mult {
    Power(i64),
    Exp(f64),
}

/// The modal multipliers μ_l^t or e^{tμ_l}, refined in double-double for large t.
pub(crate) fn multipliers(op: &LambdaCirculant, kind: Mult) -> Vec<C> {
    let mu = op.eigenvalues();
    let mut out: Vec<C> = match kind {
        Mult::Power(t) => match op.modal_basis() {
            Ok(b) => (0..mu.len()).map(|l| b.power(l, t as f64)).collect(),
            Err(_) => mu.iter().map(|&m| power(m, t as f64)).collect(),
        },
        Mult::Exp(t) => mu.iter().map(|&m| (m * t).exp()).collect(),
    };
    let big = match kind {
        Mult::Power(t) => (t as f64).abs() > PRECISE_ABOVE,
        Mult::Exp(t) => t.abs() * mu.iter().map(|z| z.norm()).fold(0.0, f64::max) > PRECISE_ABOVE,
    };
    if !big {
        return out;
    }
    // log|multiplier| of each mode; refine those within e^{−41.4} = 1e-18 of the largest.
    let logs: Vec<f64> = match kind {
        Mult::Power(t) => mu.iter().map(|m| t as f64 * m.norm().ln()).collect(),
        Mult::Exp(t) => mu.iter().map(|m| t * m.re).collect(),
    };
    let top = logs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let mut idx: Vec<usize> = (0..mu.len()).filter(|&l| logs[l] >= top - 41.5).collect();
    idx.sort_by(|&a, &b| logs[b].total_cmp(&logs[a]));
    idx.truncate(PRECISE_MAX_MODES);
    for l in idx {
        out[l] = match kind {
            Mult::Power(t) => super::precise::power(op.first_row(), op.lambda(), l, t),
            Mult::Exp(t) => super::precise::exp(op.first_row(), op.lambda(), l, t),
        };
    }
    out
}

/// T·diag(mult)·T⁻¹·p0.
fn apply_multipliers(op: &LambdaCirculant, p0: &[C], mult: Vec<C>) -> Result<Vec<C>> {
    let b = op.modal_basis()?;
    let mut s = vec![C::new(0.0, 0.0); b.scratch_len()];
    let mut out = vec![C::new(0.0, 0.0); op.n()];
    b.apply_multipliers(p0, &mult, &mut out, &mut s);
    finite_or_overflow(out)
}

/// f(Φ)·p0 for f a power or the exponential, computed in the λ-circulant algebra.
///
/// A λ-circulant is stored by its first row, which for |λ| > 1 holds the *small* entries
/// (the wrapped part is λ times larger), so products of such rows cancel badly. Then we use
/// the transpose: Φᵀ is the (1/λ)-circulant whose first row is Φ's first column (the large
/// entries), f(Φ) = f(Φᵀ)ᵀ, and f(Φ)p0 = f(Φᵀ).apply(p0, Op::Transpose).
fn in_algebra<F>(op: &LambdaCirculant, p0: &[C], f: F) -> Result<Vec<C>>
where
    F: Fn(&LambdaCirculant) -> Result<LambdaCirculant>,
{
    if op.lambda().norm() > 1.0 {
        let t = LambdaCirculant::new(op.first_column(), C::new(1.0, 0.0) / op.lambda())?;
        finite_or_overflow(f(&t)?.apply(p0, crate::Op::Transpose)?)
    } else {
        finite_or_overflow(f(op)?.apply(p0, crate::Op::Plain)?)
    }
}

/// Φ^t applied to each of B configurations stored contiguously (B×N).
pub fn evolve_discrete_batch(op: &LambdaCirculant, p0: &[C], t: i64) -> Result<Vec<C>> {
    batch(op, p0, |p| evolve_discrete(op, p, t))
}

/// exp(tΦ) applied to each of B configurations stored contiguously (B×N).
pub fn evolve_continuous_batch(op: &LambdaCirculant, p0: &[C], t: f64) -> Result<Vec<C>> {
    batch(op, p0, |p| evolve_continuous(op, p, t))
}

fn batch<F: Fn(&[C]) -> Result<Vec<C>>>(op: &LambdaCirculant, p0: &[C], f: F) -> Result<Vec<C>> {
    let n = op.n();
    if !p0.len().is_multiple_of(n) {
        return Err(Error::BatchShape { n, len: p0.len() });
    }
    let mut out = Vec::with_capacity(p0.len());
    for p in p0.chunks_exact(n) {
        out.extend(f(p)?);
    }
    Ok(out)
}

/// exp(tΦ) as a λ-circulant, by scaling and squaring in the algebra: with
/// B = tΦ/2^s and s chosen so that ‖B‖₁ ≤ 1/2 (‖Φ‖₁ ≤ max(1,|λ|)·Σ|m_k|), exp(B) is summed
/// as a Taylor series until the terms fall below ε, then squared s times.
pub fn expm(op: &LambdaCirculant, t: f64) -> Result<LambdaCirculant> {
    if !t.is_finite() {
        return Err(Error::NonFinite {
            what: "t",
            index: 0,
        });
    }
    let bound = t.abs()
        * op.lambda().norm().max(1.0)
        * op.first_row().iter().map(|z| z.norm()).sum::<f64>();
    let s = if bound > 0.5 {
        (bound / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let b = op.scale(C::new(t / 2f64.powi(s), 0.0))?;
    let mut e = LambdaCirculant::identity(op.n(), op.lambda())?;
    let mut term = e.clone();
    for k in 1..=30 {
        term = term.product(&b)?.scale(C::new(1.0 / k as f64, 0.0))?;
        e = e.sum(&term)?;
        let tn: f64 = term.first_row().iter().map(|z| z.norm()).sum();
        let en: f64 = e.first_row().iter().map(|z| z.norm()).sum();
        if tn <= f64::EPSILON * en * 0.1 {
            break;
        }
    }
    for _ in 0..s {
        e = e.product(&e)?;
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Time;

    fn op(lam: C) -> LambdaCirculant {
        let m = vec![
            C::new(0.4, 0.1),
            C::new(0.3, -0.2),
            C::new(0.0, 0.0),
            C::new(-0.1, 0.05),
            C::new(0.2, 0.0),
        ];
        LambdaCirculant::new(m, lam).unwrap()
    }

    fn rel_err(a: &[C], b: &[C]) -> f64 {
        let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_sqr()).sum();
        let s: f64 = b.iter().map(|y| y.norm_sqr()).sum();
        (d / s).sqrt()
    }

    #[test]
    fn evolve_modes_with_every_mode_is_evolution() {
        let p0: Vec<C> = (0..5)
            .map(|k| C::new(k as f64 - 1.5, 0.5 * k as f64))
            .collect();
        for lam in [C::new(1.0, 0.0), C::new(0.5, 0.3), C::new(-2.0, 0.0)] {
            let op = op(lam);
            for t in [0i64, 1, 7, -3] {
                let want = evolve_discrete(&op, &p0, t).unwrap();
                let all = evolve_modes(&op, &p0, Time::Discrete, t as f64, None).unwrap();
                assert!(rel_err(&all, &want) <= 1e-12, "λ = {lam}, t = {t}");
                let with = evolve_with(&op, &p0, |m| power(m, t as f64), None).unwrap();
                assert!(rel_err(&with, &want) <= 1e-12, "λ = {lam}, t = {t}");
            }
            let want = evolve_continuous(&op, &p0, 0.7).unwrap();
            let all = evolve_modes(&op, &p0, Time::Continuous, 0.7, None).unwrap();
            assert!(rel_err(&all, &want) <= 1e-12, "λ = {lam}");
            // Restricted to complementary sets of modes, the parts sum to the whole.
            let a = evolve_modes(&op, &p0, Time::Discrete, 4.0, Some(&[0, 2])).unwrap();
            let b = evolve_modes(&op, &p0, Time::Discrete, 4.0, Some(&[1, 3, 4])).unwrap();
            let sum: Vec<C> = a.iter().zip(&b).map(|(x, y)| x + y).collect();
            assert!(rel_err(&sum, &evolve_discrete(&op, &p0, 4).unwrap()) <= 1e-12);
        }
        let op = op(C::new(1.0, 0.0));
        assert!(evolve_modes(&op, &[C::new(0.0, 0.0); 5], Time::Discrete, 0.5, None).is_err());
        assert!(evolve_with(&op, &[C::new(0.0, 0.0); 5], |m| m, Some(&[5])).is_err());
    }
}
