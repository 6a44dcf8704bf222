//! The long-run formation of the swarm, read off the dominant modes.
//!
//! # What is computed
//! * The **excited** modes: all l without `p0`; with `p0`, the l whose modal coordinate
//!   |P̃_l| exceeds [`EXCITED_RTOL`]·max|P̃|.
//! * The **dominant** modes: the excited l whose |μ_l| (discrete) or Re μ_l (continuous) ties
//!   the maximum within `tie_rtol`·max|μ| (default [`tie_tolerance`]`(N)`, the eigenvalues'
//!   error bound); ties are exact in the mathematics (e.g. |μ_0| = |μ_1| for Darboux with
//!   λ < 0) and are all reported.
//! * `rate` = |μ| (per step) or Re μ (per unit time), `rotation` = arg μ or Im μ, of the first
//!   dominant mode that is not stationary (of the first dominant mode when all are);
//!   `gap` = |μ_next|/|μ_dom| (discrete; the shape settles like gap^t) or
//!   Re μ_dom − Re μ_next (continuous; like e^{−gap·t}).
//! * The limiting configuration Q = Σ_{l dominant} P̃_l·(z_l^k)_k / √N (for no `p0`, generic
//!   fixed amplitudes), **normalised**: centred differences scaled to unit RMS and rotated so
//!   that agent 0's offset from the centroid lies on the positive real axis (a point
//!   formation is normalised by its position instead).
//! * The `formation` label is derived from Q by [`classify`], never from a table of λ values.
//! * When dominant modes are stationary (μ = 1 discrete, μ = 0 continuous) their part of the
//!   configuration is the fixed `limit` (with `p0`: the actual positions), and `arrival`
//!   describes P(t) − limit (all other excited modes) the same way. When every dominant mode
//!   is stationary the swarm converges to `limit`; when moving modes of the same rate share
//!   the dominant set (continuous pursuit at the critical rotation π/N: μ_0 = 0 and
//!   μ_1 = −2i·sin(π/N)) the swarm keeps moving about `limit`, and `arrival` gives that
//!   motion's formation, rate and rotation.
//!
//! # The tie tolerance
//! μ is the FFT of c_k = m_k γ^k, so its error is about c·ε·log₂N·max|μ| (module
//! [`crate::spectrum`]). Measured against 34-digit eigenvalues (mpmath; the presets, random
//! rows with λ = 1, 0.5 + 0.3i, 10^6, 10^−6; N from 7 to 10^5) the largest error of any μ_l
//! was 0.7·ε·log₂N·max|μ| (random row, λ = 10^6, N = 64), so [`TIE_C`] = 4 covers it with
//! a margin of 5. Two keys closer than that bound cannot be told apart and are a tie; keys
//! further apart are not (a fixed tolerance would merge Darboux's |μ_1| = cos(π/N) with
//! |μ_0| = 1 from N ≈ 7·10^4 on, where 1 − cos(π/N) < 10^−9).

use super::evolve::ModalBasis;
use super::Time;
use crate::error::{check_finite, Error, Result};
use crate::operator::LambdaCirculant;
use crate::pow2::{ilogb, scalbn, scalbn_c};
use num_complex::Complex64;

type C = Complex64;

/// The constant c of the default tie tolerance c·ε·max(1, log₂N) (see the module docs).
pub const TIE_C: f64 = 4.0;

/// The default relative tolerance for tied dominant modes, relative to max|μ|: the
/// eigenvalues' error bound [`TIE_C`]·ε·max(1, log₂N).
pub fn tie_tolerance(n: usize) -> f64 {
    TIE_C * f64::EPSILON * (n as f64).log2().max(1.0)
}
/// Modal amplitudes below this fraction of the largest count as not excited.
pub const EXCITED_RTOL: f64 = 1e-12;
/// Default relative residual below which a formation test passes.
pub const SHAPE_RTOL: f64 = 1e-6;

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

/// Whether the swarm converges (to the origin, or to a fixed limit), stays bounded without
/// settling, or diverges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convergence {
    /// rate < 1 (discrete) / < 0 (continuous), or only stationary dominant modes.
    Converges,
    /// rate = 1 / = 0 with non-stationary dominant modes (e.g. a rotating polygon).
    Bounded,
    /// rate > 1 / > 0.
    Diverges,
}

impl Convergence {
    /// "converges", "bounded" or "diverges".
    pub fn as_str(self) -> &'static str {
        match self {
            Convergence::Converges => "converges",
            Convergence::Bounded => "bounded",
            Convergence::Diverges => "diverges",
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
fn pow2_normalised(q: &[C]) -> (Vec<C>, i32) {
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

/// The asymptotic description of a swarm (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Asymptotics {
    /// Discrete or continuous time.
    pub time: Time,
    /// The dominant mode indices l (paper's order), increasing.
    pub dominant_modes: Vec<usize>,
    /// Their eigenvalues μ_l.
    pub dominant_eigenvalues: Vec<C>,
    /// |μ| per step (discrete) or Re μ per unit time (continuous).
    pub rate: f64,
    /// arg μ per step (discrete) or Im μ per unit time (continuous), of the first dominant mode
    /// that is not stationary (of the first dominant mode when all are).
    pub rotation: f64,
    /// The next excited modes after the dominant ones.
    pub next_modes: Vec<usize>,
    /// |μ_next|/|μ_dom| (discrete) or Re μ_dom − Re μ_next (continuous); `None` when no
    /// other mode is excited.
    pub gap: Option<f64>,
    /// Converges, bounded, diverges.
    pub convergence: Convergence,
    /// The limiting formation.
    pub formation: Formation,
    /// The numbers behind the label.
    pub fit: FormationFit,
    /// The normalised limiting configuration.
    pub configuration: Vec<C>,
    /// The fixed part (positions; for no `p0`, those of the generic amplitudes) when some
    /// dominant modes are stationary: the limit when all are, the centre of the motion when
    /// moving modes of the same rate share the dominant set.
    pub limit: Option<Vec<C>>,
    /// The asymptotics of P(t) − limit (every excited mode but the stationary ones), when there
    /// is a fixed part and other excited modes.
    pub arrival: Option<Box<Asymptotics>>,
}

/// Generic amplitudes for the modes when no start configuration is given (fixed, so the
/// result is deterministic; irrational phases avoid accidental symmetry).
fn generic_amplitude(l: usize) -> C {
    C::from_polar(
        1.0 + 0.37 * l as f64,
        2.399_963_229_728_653 * (l as f64 + 1.0),
    )
}

/// The asymptotics of `op` in `time`, for the start `p0` if given.
pub fn asymptotics(
    op: &LambdaCirculant,
    time: Time,
    p0: Option<&[C]>,
    tie_rtol: Option<f64>,
) -> Result<Asymptotics> {
    let basis = op.modal_basis().map_err(|_| {
        Error::InvalidArgument(
            "asymptotics need the modal decomposition, which lambda = 0 does not have (Φ is \
             triangular Toeplitz with the single eigenvalue m_0); use evolve for λ = 0"
                .into(),
        )
    })?;
    let n = op.n();
    let tie = tie_rtol.unwrap_or_else(|| tie_tolerance(n));
    if !(tie.is_finite() && tie >= 0.0) {
        return Err(Error::InvalidArgument(format!(
            "tie_rtol must be finite and ≥ 0, got {tie}"
        )));
    }
    let amps: Vec<C> = match p0 {
        Some(p) => {
            if p.len() != n {
                return Err(Error::LengthMismatch {
                    expected: n,
                    actual: p.len(),
                });
            }
            check_finite("p0", p)?;
            let mut out = vec![C::new(0.0, 0.0); n];
            let mut s = vec![C::new(0.0, 0.0); basis.scratch_len()];
            basis.to_modes(p, &mut out, &mut s);
            out
        }
        None => (0..n).map(generic_amplitude).collect(),
    };
    let max_amp = amps.iter().map(|z| z.norm()).fold(0.0, f64::max);
    if max_amp == 0.0 {
        return Err(Error::InvalidArgument(
            "p0 is all zeros: no mode is excited".into(),
        ));
    }
    let excited: Vec<usize> = (0..n)
        .filter(|&l| amps[l].norm() > EXCITED_RTOL * max_amp)
        .collect();
    describe(basis, time, &amps, excited, tie)
}

fn describe(
    basis: &ModalBasis,
    time: Time,
    amps: &[C],
    excited: Vec<usize>,
    tie: f64,
) -> Result<Asymptotics> {
    let mu = basis.eigenvalues();
    let key = |l: usize| match time {
        Time::Discrete => mu[l].norm(),
        Time::Continuous => mu[l].re,
    };
    let scale = mu
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    // The modes of `set` whose key ties the largest within tie·scale, and that largest.
    let top = |set: &[usize]| {
        let best = set
            .iter()
            .map(|&l| key(l))
            .fold(f64::NEG_INFINITY, f64::max);
        let members: Vec<usize> = set
            .iter()
            .copied()
            .filter(|&l| best - key(l) <= tie * scale)
            .collect();
        (best, members)
    };
    let (best, dominant) = top(&excited);
    let rest: Vec<usize> = excited
        .iter()
        .copied()
        .filter(|&l| best - key(l) > tie * scale)
        .collect();
    let (next_best, next_modes) = top(&rest);
    let gap = if rest.is_empty() {
        None
    } else {
        Some(match time {
            Time::Discrete => next_best / best,
            Time::Continuous => best - next_best,
        })
    };
    // Stationary modes (μ = 1 / μ = 0 within the tolerance) stay put; the others move.
    let is_stationary = |l: usize| match time {
        Time::Discrete => (mu[l] - 1.0).norm() <= tie * scale.max(1.0),
        Time::Continuous => mu[l].norm() <= tie * scale,
    };
    let (fixed, moving): (Vec<usize>, Vec<usize>) =
        dominant.iter().partition(|&&l| is_stationary(l));
    let stationary = moving.is_empty();
    // Rate and rotation of the motion: of the first moving dominant mode, if any.
    let lead = mu[*moving.first().unwrap_or(&dominant[0])];
    let (rate, rotation) = match time {
        Time::Discrete => (lead.norm(), lead.arg()),
        Time::Continuous => (lead.re, lead.im),
    };
    let neutral = match time {
        Time::Discrete => (rate - 1.0).abs() <= tie * scale.max(1.0),
        Time::Continuous => rate.abs() <= tie * scale,
    };
    let convergence = if stationary {
        Convergence::Converges
    } else if neutral {
        Convergence::Bounded
    } else if (time == Time::Discrete && rate < 1.0) || (time == Time::Continuous && rate < 0.0) {
        Convergence::Converges
    } else {
        Convergence::Diverges
    };
    let (formation, fit, configuration) = shape_of(basis, amps, &dominant)?;
    let (limit, arrival) = if fixed.is_empty() {
        (None, None)
    } else {
        let limit = synthesise(basis, amps, &fixed)?;
        // P(t) − limit: every excited mode that is not a fixed one.
        let others: Vec<usize> = excited
            .iter()
            .copied()
            .filter(|l| !fixed.contains(l))
            .collect();
        let arrival = if others.is_empty() {
            None
        } else {
            Some(Box::new(describe(basis, time, amps, others, tie)?))
        };
        (Some(limit), arrival)
    };
    Ok(Asymptotics {
        time,
        dominant_eigenvalues: dominant.iter().map(|&l| mu[l]).collect(),
        dominant_modes: dominant,
        rate,
        rotation,
        next_modes,
        gap,
        convergence,
        formation,
        fit,
        configuration,
        limit,
        arrival,
    })
}

/// The configuration Σ_{l ∈ keep} P̃_l·(z_l^k)_k / √N of the amplitudes `amps`.
fn synthesise(basis: &ModalBasis, amps: &[C], keep: &[usize]) -> Result<Vec<C>> {
    let n = basis.n();
    let mut masked = vec![C::new(0.0, 0.0); n];
    for &l in keep {
        masked[l] = amps[l];
    }
    let mut q = vec![C::new(0.0, 0.0); n];
    let mut s = vec![C::new(0.0, 0.0); basis.scratch_len()];
    basis.from_modes(&masked, &mut q, &mut s);
    Ok(q)
}

/// The formation, its fit and the normalised configuration of the modes `keep`.
fn shape_of(
    basis: &ModalBasis,
    amps: &[C],
    keep: &[usize],
) -> Result<(Formation, FormationFit, Vec<C>)> {
    let q = synthesise(basis, amps, keep)?;
    let (formation, fit) = classify(&q, SHAPE_RTOL)?;
    let configuration = normalise(&q, formation);
    Ok((formation, fit, configuration))
}

/// Scale and rotation removed (see the module docs); a configuration that is not a point has
/// nonzero spread, so the RMS divides safely.
fn normalise(q: &[C], f: Formation) -> Vec<C> {
    // Scaled by a power of two first, so that |c|² and the squared sums stay finite.
    let (q, _) = pow2_normalised(q);
    let q = &q[..];
    let nf = q.len() as f64;
    let c = q.iter().sum::<C>() / nf;
    if f == Formation::Point {
        let r = c.norm();
        return if r > 0.0 {
            q.iter().map(|z| z / c).collect()
        } else {
            q.to_vec()
        };
    }
    let d: Vec<C> = q.iter().map(|z| z - c).collect();
    let rms = (d.iter().map(|z| z.norm_sqr()).sum::<f64>() / nf).sqrt();
    let pivot = d
        .iter()
        .find(|z| z.norm() > 1e-12 * rms)
        .cloned()
        .unwrap_or(C::new(1.0, 0.0));
    let rot = pivot.conj() / pivot.norm();
    d.iter().map(|z| z * rot / rms).collect()
}

/// Whether the evolution is similarity invariant: Φ1 = 1 (discrete) or Φ1 = 0 (continuous),
/// to within 1e-12·(Σ|m_k|)·max(1,|λ|).
pub fn is_similarity_invariant(op: &LambdaCirculant, time: Time) -> bool {
    let n = op.n();
    let ones = vec![C::new(1.0, 0.0); n];
    let y = match op.apply(&ones, crate::Op::Plain) {
        Ok(y) => y,
        Err(_) => return false,
    };
    let target = match time {
        Time::Discrete => C::new(1.0, 0.0),
        Time::Continuous => C::new(0.0, 0.0),
    };
    let tol = 1e-12
        * op.first_row()
            .iter()
            .map(|z| z.norm())
            .sum::<f64>()
            .max(1.0)
        * op.lambda().norm().max(1.0);
    y.iter().all(|v| (v - target).norm() <= tol)
}
