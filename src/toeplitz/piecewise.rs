//! T_n(f) for a symbol that is smooth only between given breakpoints: the Fourier
//! coefficients t_k = (1/2π)∫_{−π}^{π} f(θ)e^{−ikθ} dθ by composite Gauss–Legendre
//! quadrature on each piece.
//!
//! # The rule and its error
//! The pieces are [−π, π] cut at the breakpoints and at 0 (0 is always a cut: it costs
//! nothing and keeps the kinks at 0 that the grid rule of `symbol` allows). Each piece of
//! length L is split into P = ⌈L·K/[`PHASE`]⌉ equal panels (K = max(n − 1, 1), at least
//! [`MIN_PANELS`] per piece), each with the [`ORDER`]-point Gauss–Legendre rule. On a panel of
//! width h the integrand f(θ)e^{−ikθ} is resolved to rounding when f is smooth there and
//! k·h ≤ PHASE: the 16-point rule integrates e^{iωx} on [−1, 1] to ≤ 1.2e-15 for ω ≤ 6
//! (checked in numpy against 2 sin ω/ω), and PHASE = 6 is ω = 3. Convergence is spectral
//! in the panel width for f analytic on each closed piece (no periodicity needed, so ±π
//! need not match), whatever the position of the breakpoints — which the equispaced grid
//! of `symbol` cannot give for a kink off its grid (|θ − 1|: 1.1e-9 relative there,
//! against 1e-16 here).
//!
//! The error estimate is the difference between this rule with P and with 2P panels per
//! piece (f is called once on the nodes of both); an estimate above 1e-10·max|t_k| (f not
//! smooth on some piece: a breakpoint missing) is an error. The finer result is returned.
//!
//! # Cost
//! The sums run over every node for every k (no FFT: the nodes are not equispaced), about
//! 50·K nodes and 50·K·n complex multiply-adds per sum (n = 4096: 6.7 s measured in
//! Python, against 0.05 s for the grid rule), so N ≤ [`PIECEWISE_MAX`]. e^{−ikθ_q} is the recurrence p ← p·e^{−iθ_q}, reseeded every
//! [`RESEED`] steps with e^{−ikθ_q} from the exact phase k·θ_q (its rounding recovered by
//! an fma), so the phase error stays a few ε instead of growing like k·ε.
//!
//! Real samples give exactly Hermitian coefficients (t_{−k} = conj(t_k), t_0 real), as the
//! grid rule does.

use super::symbol::SymbolCoefficients;
use super::Toeplitz;
use crate::alloc::{checked_len, try_filled, try_with_capacity};
use crate::error::{Error, Result};
use num_complex::Complex64;
use std::f64::consts::PI;

type C = Complex64;

/// Largest N of the piecewise rule (its O(N²) sums: N = 4096 takes seconds).
pub const PIECEWISE_MAX: usize = 4096;

/// Gauss–Legendre points per panel.
const ORDER: usize = 16;

/// Largest k·h (k the highest frequency, h the panel width): the 16-point rule is exact to
/// rounding for e^{iωx}, ω = k·h/2 ≤ 6 (module docs); 6 leaves a factor 2.
const PHASE: f64 = 6.0;

/// Fewest panels per piece, so that f itself is resolved on pieces where k·h is small.
const MIN_PANELS: usize = 4;

/// Steps of the recurrence e^{−i(k+1)θ} = e^{−ikθ}·e^{−iθ} between exact reseeds.
const RESEED: usize = 32;

/// An estimated error above this times max|t_k| is an error.
const REL_TOL: f64 = 1e-10;

/// The nodes and weights of the piecewise rule for size n and the given breakpoints: the
/// coarse rule (P panels per piece) first, then the fine one (2P panels).
#[derive(Debug, Clone)]
pub struct PiecewiseRule {
    /// Every node θ (coarse rule, then fine rule), in [−π, π]; f is called on these.
    pub nodes: Vec<f64>,
    weights: Vec<f64>,
    coarse: usize,
    n: usize,
}

/// The Gauss–Legendre nodes and weights of order [`ORDER`] on [−1, 1], by Newton's method on
/// the three-term recurrence of P_ORDER from the Chebyshev-like initial guesses
/// cos(π(i + 3/4)/(ORDER + 1/2)) (each converges quadratically; ten steps are ample).
fn gauss_legendre() -> ([f64; ORDER], [f64; ORDER]) {
    let (mut x, mut w) = ([0.0; ORDER], [0.0; ORDER]);
    let m = ORDER as f64;
    for i in 0..ORDER {
        let mut z = (PI * (i as f64 + 0.75) / (m + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..10 {
            // P_ORDER(z) and its derivative.
            let (mut p0, mut p1) = (1.0, z);
            for j in 2..=ORDER {
                let jf = j as f64;
                let p2 = ((2.0 * jf - 1.0) * z * p1 - (jf - 1.0) * p0) / jf;
                p0 = p1;
                p1 = p2;
            }
            dp = m * (z * p1 - p0) / (z * z - 1.0);
            z -= p1 / dp;
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// The rule for size n and `breakpoints` (points of (−π, π] where f is not smooth; π is the
/// period's end and always a cut, as is 0).
///
/// Errors: [`Error::InvalidArgument`] for n = 0, n > [`PIECEWISE_MAX`], or a breakpoint
/// that is not finite or lies outside (−π, π]; [`Error::TooLarge`] when the nodes cannot be
/// allocated.
pub fn piecewise_rule(n: usize, breakpoints: &[f64]) -> Result<PiecewiseRule> {
    if n == 0 {
        return Err(Error::InvalidArgument("from_symbol needs n ≥ 1".into()));
    }
    if n > PIECEWISE_MAX {
        return Err(Error::InvalidArgument(format!(
            "from_symbol with breakpoints sums over the quadrature nodes for every k (O(n²)) \
             and is limited to n ≤ {PIECEWISE_MAX}, got n = {n}"
        )));
    }
    if let Some(b) = breakpoints
        .iter()
        .find(|b| !(b.is_finite() && **b > -PI && **b <= PI))
    {
        return Err(Error::InvalidArgument(format!(
            "breakpoints must be finite and in (-pi, pi], got {b}"
        )));
    }
    let mut cuts = try_with_capacity("the breakpoints", "", breakpoints.len() + 3)?;
    cuts.push(-PI);
    cuts.push(0.0);
    cuts.push(PI);
    cuts.extend(breakpoints.iter().copied().filter(|b| *b < PI));
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let k = (n - 1).max(1) as f64;
    let (gx, gw) = gauss_legendre();
    let panels: Vec<usize> = cuts
        .windows(2)
        .map(|p| (((p[1] - p[0]) * k / PHASE).ceil() as usize).max(MIN_PANELS))
        .collect();
    let coarse_panels: usize = panels.iter().sum();
    let total = checked_len::<f64>("the quadrature nodes", "", 3 * ORDER, coarse_panels)?;
    let mut nodes = try_with_capacity("the quadrature nodes", "", total)?;
    let mut weights = try_with_capacity("the quadrature nodes", "", total)?;
    for refine in [1usize, 2] {
        for (p, &count) in cuts.windows(2).zip(&panels) {
            let count = count * refine;
            let h = (p[1] - p[0]) / count as f64;
            for j in 0..count {
                let (a, b) = (
                    p[0] + j as f64 * h,
                    if j + 1 == count {
                        p[1]
                    } else {
                        p[0] + (j + 1) as f64 * h
                    },
                );
                let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
                for (x, w) in gx.iter().zip(&gw) {
                    nodes.push(mid + half * x);
                    weights.push(half * w);
                }
            }
        }
    }
    Ok(PiecewiseRule {
        nodes,
        weights,
        coarse: ORDER * coarse_panels,
        n,
    })
}

/// e^{−ikθ} from the exact phase k·θ: its rounding e = fma(k, θ, −fl(kθ)) is recovered and
/// applied as e^{−ie} ≈ 1 − ie (|e| ≤ ulp(kθ)/2, so e² is below ε).
fn cis_neg(k: usize, theta: f64) -> C {
    let kf = k as f64;
    let hi = kf * theta;
    let lo = kf.mul_add(theta, -hi);
    let (s, c) = hi.sin_cos();
    C::new(c, -s) * C::new(1.0, -lo)
}

/// The sums (1/2π)Σ_q a_q e^{∓ikθ_q}, k = 0…n−1, over the nodes of one rule: (column, row).
fn sums(nodes: &[f64], a: &[C], n: usize, real: bool) -> Result<(Vec<C>, Vec<C>)> {
    let mut col = try_filled("the symbol's Fourier coefficients", "", n, C::new(0.0, 0.0))?;
    let mut row = try_filled(
        "the symbol's Fourier coefficients",
        "",
        if real { 0 } else { n },
        C::new(0.0, 0.0),
    )?;
    for (&th, &aq) in nodes.iter().zip(a) {
        let step = cis_neg(1, th);
        let mut p = C::new(1.0, 0.0);
        for k in 0..n {
            if k % RESEED == 0 && k > 0 {
                p = cis_neg(k, th);
            }
            col[k] += aq * p;
            if !real {
                row[k] += aq * p.conj();
            }
            p *= step;
        }
    }
    let inv = 0.5 / PI;
    col.iter_mut().for_each(|z| *z *= inv);
    if real {
        // Exactly Hermitian: t_{−k} = conj(t_k), t_0 real (a real sum).
        col[0].im = 0.0;
        row = col.iter().map(|z| z.conj()).collect();
    } else {
        row.iter_mut().for_each(|z| *z *= inv);
    }
    Ok((col, row))
}

/// The Fourier coefficients of a symbol from its values on `rule.nodes` (module docs).
///
/// Errors: [`Error::InvalidArgument`] for a wrong number of values or a quadrature whose
/// estimated error exceeds 1e-10·max|t_k| (f not smooth on some piece);
/// [`Error::NonFinite`] for NaN/∞ values, [`Error::Overflow`] when a coefficient overflows.
pub fn piecewise_coefficients(rule: &PiecewiseRule, values: &[C]) -> Result<SymbolCoefficients> {
    let n = rule.n;
    if values.len() != rule.nodes.len() {
        return Err(Error::InvalidArgument(format!(
            "the symbol returned {} values for {} quadrature nodes",
            values.len(),
            rule.nodes.len()
        )));
    }
    crate::error::check_finite("the symbol's values", values)?;
    // Values scaled by a power of two (exact) so that the sums cannot overflow.
    let shift = crate::pow2::max_exponent(values).unwrap_or(0);
    let mut a = try_with_capacity("the weighted samples", "", values.len())?;
    a.extend(
        values
            .iter()
            .zip(&rule.weights)
            .map(|(v, w)| crate::pow2::scalbn_c(*v, -shift) * *w),
    );
    let real = values.iter().all(|z| z.im == 0.0);
    let (c0, r0) = sums(&rule.nodes[..rule.coarse], &a[..rule.coarse], n, real)?;
    let (mut col, mut row) = sums(&rule.nodes[rule.coarse..], &a[rule.coarse..], n, real)?;
    let est = col
        .iter()
        .zip(&c0)
        .chain(row.iter().zip(&r0))
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    let big = col.iter().chain(&row).map(|z| z.norm()).fold(0.0, f64::max);
    if est > REL_TOL * big {
        return Err(Error::InvalidArgument(format!(
            "from_symbol: the piecewise quadrature did not converge (estimated error {:e} \
             against max|t_k| = {:e}); f must be smooth between the breakpoints — add the \
             points where it is not",
            crate::pow2::scalbn(est, shift),
            crate::pow2::scalbn(big, shift)
        )));
    }
    crate::pow2::scale_pow2(&mut col, shift);
    crate::pow2::scale_pow2(&mut row, shift);
    if !col
        .iter()
        .chain(&row)
        .all(|z| z.re.is_finite() && z.im.is_finite())
    {
        return Err(Error::Overflow {
            what: "the symbol's Fourier coefficients",
        });
    }
    Ok(SymbolCoefficients {
        column: col,
        row,
        error_estimate: crate::pow2::scalbn(est, shift),
        levels: 0,
        endpoint_corrected: false,
        transforms: 0,
        transform_len: 0,
    })
}

impl Toeplitz {
    /// T_n(f) for f smooth between `breakpoints` (points of (−π, π] where f or a derivative
    /// jumps), by composite Gauss–Legendre on each piece (module docs of `piecewise`), f
    /// called once on the rule's nodes; N ≤ [`PIECEWISE_MAX`].
    ///
    /// ```
    /// use lambdacirc::Complex64;
    /// use lambdacirc::toeplitz::Toeplitz;
    /// // f = |θ − 1|: t_0 = ((π − 1)² + (π + 1)²)/(4π) = (π² + 1)/(2π).
    /// let f = |th: &[f64]| Ok(th.iter().map(|x| Complex64::new((x - 1.0).abs(), 0.0)).collect());
    /// let t = Toeplitz::from_symbol_with_breakpoints(f, 8, &[1.0])?;
    /// let pi = std::f64::consts::PI;
    /// assert!((t.first_column()[0].re - (pi * pi + 1.0) / (2.0 * pi)).abs() < 1e-14);
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn from_symbol_with_breakpoints<F>(f: F, n: usize, breakpoints: &[f64]) -> Result<Self>
    where
        F: FnOnce(&[f64]) -> Result<Vec<C>>,
    {
        let rule = piecewise_rule(n, breakpoints)?;
        let values = f(&rule.nodes)?;
        let s = piecewise_coefficients(&rule, &values)?;
        Toeplitz::new(s.column, s.row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 16-point rule integrates x^j exactly for j ≤ 31 (to rounding).
    #[test]
    fn gauss_legendre_is_exact_to_degree_31() {
        let (x, w) = gauss_legendre();
        for j in 0..32 {
            let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(j)).sum();
            let want = if j % 2 == 0 {
                2.0 / (j as f64 + 1.0)
            } else {
                0.0
            };
            assert!((got - want).abs() < 1e-14, "j={j}: {got} vs {want}");
        }
    }

    /// f = |θ − β|: t_k = (F(π) + F(−π) − 2F(β))/(2π), F(θ) = e^{−ikθ}(i(θ − β)/k + 1/k²),
    /// t_0 = ((π − β)² + (π + β)²)/(4π). To 1e-13 absolute, as the grid rule's closed forms
    /// (max|t| ≈ 1.7; the running sums over ~50·n nodes round like √(nodes)·ε·Σ|w f|, measured
    /// 1.2e-14 at n = 300); the grid rule without breakpoints is 1.9e-9 off here.
    #[test]
    fn kink_off_the_grid() {
        let beta = 1.0;
        for n in [1usize, 16, 300] {
            let f = |th: &[f64]| Ok(th.iter().map(|x| C::new((x - beta).abs(), 0.0)).collect());
            let t = Toeplitz::from_symbol_with_breakpoints(f, n, &[beta]).unwrap();
            assert!(t.is_hermitian());
            for k in 0..n {
                let want = if k == 0 {
                    C::new(
                        ((PI - beta).powi(2) + (PI + beta).powi(2)) / (4.0 * PI),
                        0.0,
                    )
                } else {
                    let kf = k as f64;
                    let ff = |th: f64| {
                        C::from_polar(1.0, -kf * th) * C::new(1.0 / (kf * kf), (th - beta) / kf)
                    };
                    (ff(PI) + ff(-PI) - ff(beta) * 2.0) / (2.0 * PI)
                };
                let e = (t.first_column()[k] - want).norm();
                assert!(e < 1e-13, "n={n} k={k} err={e:e}");
            }
        }
    }

    /// A missing breakpoint (a jump at 1) is reported, not returned; bad breakpoints and n
    /// are errors.
    #[test]
    fn errors() {
        let jump = |th: &[f64]| {
            Ok(th
                .iter()
                .map(|x| C::new(f64::from(*x > 1.0), 0.0))
                .collect())
        };
        let e = Toeplitz::from_symbol_with_breakpoints(jump, 64, &[0.5]).unwrap_err();
        assert!(e.to_string().contains("did not converge"), "{e}");
        assert!(Toeplitz::from_symbol_with_breakpoints(jump, 64, &[1.0]).is_ok());
        for bad in [f64::NAN, -PI, 4.0] {
            assert!(matches!(
                piecewise_rule(8, &[bad]),
                Err(Error::InvalidArgument(_))
            ));
        }
        assert!(matches!(
            piecewise_rule(PIECEWISE_MAX + 1, &[1.0]),
            Err(Error::InvalidArgument(_))
        ));
    }
}
