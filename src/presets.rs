//! The paper's interactions, with their closed-form spectra (corrected; see
//! `docs/errata.md`). Throughout, z_l = γe^{−2πil/N} are the N roots of z^N = λ in the
//! paper's order (γ the principal root), and μ_l = m(z_l).
//!
//! | preset | time | first row m, factor | μ_l |
//! |---|---|---|---|
//! | [`darboux`] | discrete | (½, ½, 0, …, 0), λ | ½(1 + z_l) |
//! | [`centroid_gathering`] | discrete | (α, β_F, …, β_F), λ = β_B/β_F | α − β_F + β_F(λ − 1)/(z_l − 1) (z_l ≠ 1); α + (N−1)β_F at z_l = 1 |
//! | [`cyclic_pursuit`] | continuous | e^{iθ}(−1, 1, 0, …, 0), λ | e^{iθ}(z_l − 1) |
//!
//! Limits (principal root; a mode's eigenvector is (z_l^k)_k):
//! * Darboux: |μ_l| = |1 + z_l|/2 is largest for the z_l nearest 1, i.e. l = 0 (|arg λ| < π);
//!   for real λ < 0 the two roots e^{±iπ/N}|λ|^{1/N} tie (modes 0 and 1): the paper's
//!   one-mode limit does not hold there (erratum E12). λ = 1: μ_0 = 1, the swarm gathers at
//!   the centroid; P(t) − centroid is led by the tied modes 1 and N−1 (|μ| = cos(π/N)): an
//!   affine-regular N-gon on an ellipse.
//! * Centroid gathering with β_F = (1−α)/(N−1), λ = 1: μ_0 = 1 and μ_l = (Nα−1)/(N−1) for all
//!   l ≠ 0, so P(t) − c = ((Nα−1)/(N−1))^t (P(0) − c), c the centroid — exactly, for all t
//!   (erratum E16).
//! * Cyclic pursuit: Re μ_l = Re(e^{iθ}(z_l − 1)) is largest at l* = round((Nθ + arg λ)/2π)
//!   mod N; with λ = 1 the swarm converges to the centroid for |θ| < π/N, circles as a
//!   regular polygon for |θ| = π/N and spirals out for |θ| > π/N.

use crate::alloc::{try_filled, try_with_capacity};
use crate::error::{check_finite, Error, Result};
use crate::operator::LambdaCirculant;
use crate::spectrum::principal_root;
use num_complex::Complex64;

type C = Complex64;

fn need_n(n: usize, name: &str) -> Result<()> {
    if n < 2 {
        return Err(Error::InvalidArgument(format!(
            "{name} needs n ≥ 2 agents, got {n}"
        )));
    }
    Ok(())
}

/// The first row of a preset: `n` zeros, reserved fallibly ([`Error::TooLarge`] for an `n`
/// whose row cannot be allocated).
fn zero_row(n: usize) -> Result<Vec<C>> {
    try_filled("the first row", "", n, C::new(0.0, 0.0))
}

/// The closed-form spectrum `f(z_l)` over the roots z_l of z^N = λ, reserved fallibly.
fn over_roots(n: usize, lam: C, f: impl Fn(C) -> C) -> Result<Vec<C>> {
    check_finite("lambda", &[lam])?;
    let g = principal_root(lam, n);
    let mut out = try_with_capacity("the spectrum", "", n)?;
    out.extend(
        (0..n)
            .map(|l| f(g * C::from_polar(1.0, -2.0 * std::f64::consts::PI * l as f64 / n as f64))),
    );
    Ok(out)
}

/// Generalised Darboux polygon evolution / discrete cyclic pursuit:
/// P_k(t+1) = ½(P_k + P_{k+1}), with λ on the wrap-around (P_{N−1} uses λP_0).
pub fn darboux(n: usize, lam: C) -> Result<LambdaCirculant> {
    need_n(n, "darboux")?;
    check_finite("lambda", &[lam])?;
    let mut m = zero_row(n)?;
    m[0] = C::new(0.5, 0.0);
    m[1] = C::new(0.5, 0.0);
    LambdaCirculant::new(m, lam)
}

/// μ_l = ½(1 + z_l), the closed form of [`darboux`]'s spectrum; the errors of [`darboux`].
pub fn darboux_eigenvalues(n: usize, lam: C) -> Result<Vec<C>> {
    need_n(n, "darboux")?;
    over_roots(n, lam, |z| (z + 1.0) * 0.5)
}

/// Centroid gathering with the paper's normalisation β_F = (1−α)/(N−1), β_B = λβ_F:
/// P_k(t+1) = αP_k + β_F Σ_{l>k} P_l + β_B Σ_{l<k} P_l.
pub fn centroid_gathering(n: usize, alpha: f64, lam: C) -> Result<LambdaCirculant> {
    need_n(n, "centroid_gathering")?;
    if !alpha.is_finite() {
        return Err(Error::NonFinite {
            what: "alpha",
            index: 0,
        });
    }
    check_finite("lambda", &[lam])?;
    let bf = (1.0 - alpha) / (n as f64 - 1.0);
    let mut m = try_filled("the first row", "", n, C::new(bf, 0.0))?;
    m[0] = C::new(alpha, 0.0);
    LambdaCirculant::new(m, lam)
}

/// Centroid gathering with free weights: m = (α, β_F, …, β_F) and λ = β_B/β_F (β_F ≠ 0).
pub fn centroid_gathering_weights(
    n: usize,
    alpha: C,
    beta_f: C,
    beta_b: C,
) -> Result<LambdaCirculant> {
    need_n(n, "centroid_gathering_weights")?;
    check_finite("alpha, beta_f, beta_b", &[alpha, beta_f, beta_b])?;
    if beta_f == C::new(0.0, 0.0) {
        return Err(Error::InvalidArgument(
            "beta_f = 0 makes lambda = beta_b/beta_f undefined (the matrix is then lower triangular)".into(),
        ));
    }
    let mut m = try_filled("the first row", "", n, beta_f)?;
    m[0] = alpha;
    LambdaCirculant::new(m, beta_b / beta_f)
}

/// The closed form of the centroid-gathering spectrum for m = (α, β_F, …, β_F) and λ:
/// μ_l = α − β_F + β_F(λ − 1)/(z_l − 1), and α + (N−1)β_F where z_l = 1; the errors of
/// [`centroid_gathering_weights`] (n ≥ 2, finite α, β_F, λ).
pub fn centroid_gathering_eigenvalues(n: usize, alpha: C, beta_f: C, lam: C) -> Result<Vec<C>> {
    need_n(n, "centroid_gathering")?;
    check_finite("alpha", &[alpha])?;
    check_finite("beta_f", &[beta_f])?;
    over_roots(n, lam, |z| {
        if (z - 1.0).norm() < 1e-300 {
            alpha + beta_f * (n as f64 - 1.0)
        } else {
            alpha - beta_f + beta_f * (lam - 1.0) / (z - 1.0)
        }
    })
}

/// Continuous-time rotated cyclic pursuit dP_k/dt = e^{iθ}(P_{k+1} − P_k), with λ on the
/// wrap-around (agent N−1 pursues λP_0); θ = `rotation`.
pub fn cyclic_pursuit(n: usize, lam: C, rotation: f64) -> Result<LambdaCirculant> {
    need_n(n, "cyclic_pursuit")?;
    if !rotation.is_finite() {
        return Err(Error::NonFinite {
            what: "rotation",
            index: 0,
        });
    }
    check_finite("lambda", &[lam])?;
    let r = C::from_polar(1.0, rotation);
    let mut m = zero_row(n)?;
    m[0] = -r;
    m[1] = r;
    LambdaCirculant::new(m, lam)
}

/// μ_l = e^{iθ}(z_l − 1), the closed form of [`cyclic_pursuit`]'s spectrum; the errors of
/// [`cyclic_pursuit`].
pub fn cyclic_pursuit_eigenvalues(n: usize, lam: C, rotation: f64) -> Result<Vec<C>> {
    need_n(n, "cyclic_pursuit")?;
    if !rotation.is_finite() {
        return Err(Error::NonFinite {
            what: "rotation",
            index: 0,
        });
    }
    let r = C::from_polar(1.0, rotation);
    over_roots(n, lam, |z| r * (z - 1.0))
}

/// The closed-form spectrum of [`centroid_gathering`]`(n, alpha, lam)`:
/// [`centroid_gathering_eigenvalues`] with the preset's normalisation
/// β_F = (1−α)/(N−1), and its errors (n ≥ 2 first, then α and λ finite, then the memory).
pub fn centroid_gathering_spectrum(n: usize, alpha: f64, lam: C) -> Result<Vec<C>> {
    // n.max(2): for n < 2 the division is not used (the preset's size check fails first).
    let beta_f = (1.0 - alpha) / (n.max(2) as f64 - 1.0);
    centroid_gathering_eigenvalues(n, C::new(alpha, 0.0), C::new(beta_f, 0.0), lam)
}

#[cfg(test)]
mod tests {
    use num_complex::Complex64 as C;

    #[test]
    fn centroid_gathering_spectrum_is_the_presets_with_its_normalisation() {
        for (n, alpha, lam) in [
            (7, 0.1, C::new(1.0, 0.0)),
            (12, -0.4, C::new(0.5, 0.5)),
            (2, 0.9, C::new(-3.0, 0.0)),
        ] {
            let got = super::centroid_gathering_spectrum(n, alpha, lam).unwrap();
            let bf = (1.0 - alpha) / (n as f64 - 1.0);
            let want =
                super::centroid_gathering_eigenvalues(n, C::new(alpha, 0.0), C::new(bf, 0.0), lam)
                    .unwrap();
            assert_eq!(got, want);
            // And the spectrum of the preset operator itself.
            let mu = super::centroid_gathering(n, alpha, lam).unwrap();
            let big = mu
                .eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(1.0, f64::max);
            for (a, b) in got.iter().zip(mu.eigenvalues()) {
                assert!((a - b).norm() <= 1e-13 * big, "n = {n}: {a} vs {b}");
            }
        }
        // n < 2 is the preset's error, not a division by zero.
        for n in [0, 1] {
            let e = super::centroid_gathering_spectrum(n, 0.5, C::new(1.0, 0.0)).unwrap_err();
            assert!(e.to_string().contains("n ≥ 2"), "{e}");
        }
        assert!(super::centroid_gathering_spectrum(5, f64::NAN, C::new(1.0, 0.0)).is_err());
    }
}
