//! The formation of a configuration: point, collinear, regular polygon, ellipse, spiral,
//! elliptic spiral or irregular, decided by least-squares fits of the recurrences that define
//! each shape ([`classify`]), scale invariant by exact power-of-two normalisation.

use crate::error::{check_finite, Error, Result};
use crate::pow2::{ilogb, scalbn, scalbn_c};
use num_complex::Complex64;

type C = Complex64;

/// The limiting formation (see [`classify`] for the tests, applied in this order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Formation {
    /// All agents at one point.
    Point,
    /// All agents on one line.
    Collinear,
    /// Q_k − c = r·w^k with |w| = 1: the vertices of a regular (possibly star or repeated)
    /// polygon.
    RegularPolygon,
    /// Q_k − c = A cos kθ + B sin kθ: an affine image of a regular polygon, on an ellipse
    /// (the paper's discrete ellipse; arcs of it when θ does not divide 2π evenly).
    Ellipse,
    /// Q_k − c = r·a^k with |a| ≠ 1: points on a logarithmic spiral.
    Spiral,
    /// Q_k − c = ρ^k(A cos kθ + B sin kθ) with ρ ≠ 1: an affine image of a logarithmic spiral,
    /// the agents marching along shrinking or growing elliptic arcs (e.g. two tied modes of
    /// equal modulus ≠ 1, as for Darboux with real λ < 0, λ ≠ −1).
    EllipticSpiral,
    /// None of the above (e.g. several tied modes of unrelated shapes).
    Irregular,
}

impl Formation {
    /// The label used in Python and the CLI.
    pub fn as_str(self) -> &'static str {
        match self {
            Formation::Point => "point",
            Formation::Collinear => "collinear",
            Formation::RegularPolygon => "regular_polygon",
            Formation::Ellipse => "ellipse",
            Formation::Spiral => "spiral",
            Formation::EllipticSpiral => "elliptic_spiral",
            Formation::Irregular => "irregular",
        }
    }
}

/// The numbers behind a [`Formation`] label.
#[derive(Debug, Clone, PartialEq)]
pub struct FormationFit {
    /// Centroid of the configuration.
    pub center: C,
    /// RMS distance of the agents from the centroid.
    pub spread: f64,
    /// σ₂/σ₁ of the centred 2×N coordinates (0 for collinear points).
    pub collinearity: f64,
    /// Best a in Q_{k+1} = a·Q_k + b (the similarity carrying each agent to the next).
    pub ratio: Option<C>,
    /// Relative residual of that fit.
    pub ratio_residual: f64,
    /// Best real s in Q_{k+1} + Q_{k−1} = s·Q_k + d (s = 2 cos θ for an affine-regular
    /// polygon).
    pub affine_trace: Option<f64>,
    /// Relative residual of that fit.
    pub affine_residual: f64,
    /// Best real (s, q) in Q_{k+1} = s·Q_k − q·Q_{k−1} + d (q = ρ² for an affine image of a
    /// logarithmic spiral with ratio ρ; q = 1 is the ellipse).
    pub spiral_recurrence: Option<(f64, f64)>,
    /// Relative residual of that fit.
    pub spiral_residual: f64,
}

/// Label a configuration (agents in order). Tests, in order, with relative tolerance `rtol`:
/// 1. point: spread ≤ rtol·RMS|Q|;
/// 2. collinear: σ₂/σ₁ ≤ rtol (always for N ≤ 2);
/// 3. regular polygon / spiral: Q_{k+1} = aQ_k + b fits with residual ≤ rtol (needs N ≥ 4 to
///    be a test): |a| = 1 (within rtol) gives a regular polygon, else a spiral;
/// 4. ellipse: Q_{k+1} + Q_{k−1} = sQ_k + d with real s, |s| < 2, fits (needs N ≥ 4);
/// 5. elliptic spiral: Q_{k+1} = sQ_k − qQ_{k−1} + d with real s, q, s² < 4q, fits (needs
///    N ≥ 5);
/// 6. otherwise irregular.
///
/// Scale invariant: Q is scaled by the power of two 2^−e that brings its largest coordinate
/// into [½, 1) before any sum is formed (exact, also for subnormal Q), so Q and 2^k·Q get the
/// same label and fit for every k, and no squared sum over- or underflows; `center` and
/// `spread` are scaled back (`spread` is +∞ only when the true spread exceeds f64::MAX).
///
/// Errors: [`Error::InvalidArgument`] for an `rtol` that is negative or not finite,
/// [`Error::NonFinite`] for a non-finite point, [`Error::Empty`] for no points.
pub fn classify(q: &[C], rtol: f64) -> Result<(Formation, FormationFit)> {
    if !(rtol.is_finite() && rtol >= 0.0) {
        return Err(Error::InvalidArgument(format!(
            "rtol must be finite and ≥ 0, got {rtol}"
        )));
    }
    if q.is_empty() {
        return Err(Error::Empty);
    }
    check_finite("points", q)?;
    let (scaled, e) = pow2_normalised(q);
    let (f, mut fit) = classify_unit(&scaled, rtol);
    fit.center = scalbn_c(fit.center, e);
    fit.spread = scalbn(fit.spread, e);
    Ok((f, fit))
}

/// `q·2^−e` with e the exponent of max_k max(|Re q_k|, |Im q_k|) (so every coordinate lies in
/// (−1, 1) and the largest in [½, 1)), and e; `q` itself and 0 when it is all 0.
pub(super) fn pow2_normalised(q: &[C]) -> (Vec<C>, i32) {
    let big = q
        .iter()
        .map(|z| z.re.abs().max(z.im.abs()))
        .fold(0.0, f64::max);
    if big == 0.0 {
        return (q.to_vec(), 0);
    }
    // ⌊log₂ big⌋ + 1, so that big·2^−e lies in [½, 1).
    let e = ilogb(big) + 1;
    let scaled = q.iter().map(|z| scalbn_c(*z, -e)).collect();
    (scaled, e)
}

fn classify_unit(q: &[C], rtol: f64) -> (Formation, FormationFit) {
    let n = q.len();
    let nf = n as f64;
    let center = q.iter().sum::<C>() / nf;
    let rms_all = (q.iter().map(|z| z.norm_sqr()).sum::<f64>() / nf).sqrt();
    let d: Vec<C> = q.iter().map(|z| z - center).collect();
    let spread = (d.iter().map(|z| z.norm_sqr()).sum::<f64>() / nf).sqrt();
    let mut fit = FormationFit {
        center,
        spread,
        collinearity: 0.0,
        ratio: None,
        ratio_residual: f64::INFINITY,
        affine_trace: None,
        affine_residual: f64::INFINITY,
        spiral_recurrence: None,
        spiral_residual: f64::INFINITY,
    };
    if n <= 1 || spread <= rtol * rms_all.max(f64::MIN_POSITIVE) {
        return (Formation::Point, fit);
    }
    let (sxx, syy, sxy) = d.iter().fold((0.0, 0.0, 0.0), |(a, b, c), z| {
        (a + z.re * z.re, b + z.im * z.im, c + z.re * z.im)
    });
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let disc = ((tr * tr / 4.0 - det).max(0.0)).sqrt();
    let (l1, l2) = (tr / 2.0 + disc, (tr / 2.0 - disc).max(0.0));
    fit.collinearity = (l2 / l1).sqrt();
    if n <= 2 || fit.collinearity <= rtol {
        return (Formation::Collinear, fit);
    }
    // The recurrences, fitted by real least squares on the centred data; each complex
    // equation contributes its real and imaginary parts. Residuals are relative to spread·√N.
    let scale = spread * nf.sqrt();
    // Similarity: d_{k+1} = a·d_k + b (complex a, b):
    // re: a_re·x_re − a_im·x_im + b_re;  im: a_re·x_im + a_im·x_re + b_im.
    let eqs: Vec<(C, C)> = (0..n - 1).map(|k| (d[k], d[k + 1])).collect();
    let similarity = |x: &C, im: bool| {
        if im {
            [x.im, x.re, 0.0, 1.0]
        } else {
            [x.re, -x.im, 1.0, 0.0]
        }
    };
    if let Some((u, res)) = real_lstsq(&eqs, similarity) {
        fit.ratio = Some(C::new(u[0], u[1]));
        fit.ratio_residual = res / scale;
    }
    // Affine-regular: d_{k+1} + d_{k−1} = s·d_k + c (real s, complex c).
    let eqs: Vec<(C, C)> = (1..n - 1).map(|k| (d[k], d[k + 1] + d[k - 1])).collect();
    let affine = |x: &C, im: bool| {
        if im {
            [x.im, 0.0, 1.0]
        } else {
            [x.re, 1.0, 0.0]
        }
    };
    if let Some((u, res)) = real_lstsq(&eqs, affine) {
        fit.affine_trace = Some(u[0]);
        fit.affine_residual = res / scale;
    }
    // Affine spiral: d_{k+1} = s·d_k − q·d_{k−1} + c (real s, q; complex c); N ≥ 5 so that
    // it is a test (2(N−2) real equations for 4 unknowns).
    if n >= 5 {
        let eqs: Vec<([C; 2], C)> = (1..n - 1).map(|k| ([d[k], d[k - 1]], d[k + 1])).collect();
        let spiral = |v: &[C; 2], im: bool| {
            if im {
                [v[0].im, -v[1].im, 0.0, 1.0]
            } else {
                [v[0].re, -v[1].re, 1.0, 0.0]
            }
        };
        if let Some((u, res)) = real_lstsq(&eqs, spiral) {
            fit.spiral_recurrence = Some((u[0], u[1]));
            fit.spiral_residual = res / scale;
        }
    }
    if n >= 4 {
        if let Some(a) = fit.ratio {
            if fit.ratio_residual <= rtol {
                let f = if (a.norm() - 1.0).abs() <= rtol {
                    Formation::RegularPolygon
                } else {
                    Formation::Spiral
                };
                return (f, fit);
            }
        }
        if let Some(s) = fit.affine_trace {
            if fit.affine_residual <= rtol && s.abs() < 2.0 {
                return (Formation::Ellipse, fit);
            }
        }
        if let Some((s, q)) = fit.spiral_recurrence {
            // Complex characteristic roots ρe^{±iθ}: s² < 4q (so q > 0), ρ = √q ≠ 1.
            if fit.spiral_residual <= rtol && s * s < 4.0 * q {
                return (Formation::EllipticSpiral, fit);
            }
        }
    }
    (Formation::Irregular, fit)
}

/// Real least squares: each equation (v, y) gives two real rows, `row(v, false)`·u = Re y and
/// `row(v, true)`·u = Im y. Returns u and the residual norm, or `None` when the system is
/// rank-deficient (smallest singular value below 1e-12 of the largest).
fn real_lstsq<V, const K: usize>(
    eqs: &[(V, C)],
    row: impl Fn(&V, bool) -> [f64; K],
) -> Option<(Vec<f64>, f64)> {
    let m = 2 * eqs.len();
    if m < K {
        return None;
    }
    let a = nalgebra::DMatrix::from_fn(m, K, |i, j| row(&eqs[i / 2].0, i % 2 == 1)[j]);
    let b = nalgebra::DVector::from_fn(m, |i, _| {
        let y = eqs[i / 2].1;
        if i % 2 == 1 {
            y.im
        } else {
            y.re
        }
    });
    let svd = a.clone().svd(true, true);
    let (hi, lo) = svd
        .singular_values
        .iter()
        .fold((0.0f64, f64::INFINITY), |(h, l), &s| (h.max(s), l.min(s)));
    if lo.is_nan() || lo <= 1e-12 * hi {
        return None;
    }
    let u = svd.solve(&b, 0.0).ok()?;
    let res = (&a * &u - &b).norm();
    Some((u.iter().cloned().collect(), res))
}
