//! The endpoint-corrected rule: its weights against high precision, the symbols that take
//! it, and a kink elsewhere that must not.

use super::endpoint::{end_weights, folded_matches_weights, main_weight, SERIES_BELOW};
use super::tests::pcg_table_symbols;
use super::*;
use std::f64::consts::PI;

/// β_0…β_3 as (re, im).
type Betas = [(f64, f64); 4];

/// (θ, W(θ), β_0…β_3(θ)) by mpmath (40 digits) from their definition, not the closed forms:
/// quadrature of the piecewise cubic Lagrange interpolant's cardinal functions times e^{iθs}
/// on a piece of 10 unit steps, W = c_5(θ)e^{−5iθ}, β_j = c_j(θ) − W·w_j·e^{ijθ}
/// (w_0 = 1/2, else 1). θ = 10⁻⁶, 0.3 and 1.000001 take the series, 1.499999 and 1.500001
/// straddle the switch, the last is π(1 − 2^−20), level 0's largest kh at n = 2^20.
#[allow(clippy::excessive_precision)] // mpmath's 17 digits, as printed.
const REFERENCE: [(f64, f64, Betas); 7] = [
    (
        1.0e-6,
        1.0,
        [
            (-0.16666666666664444, 4.4444444444463492e-8),
            (0.29166666666662778, 9.722222222221627e-8),
            (-0.16666666666664444, -7.7777777777773016e-8),
            (0.041666666666661111, 1.9444444444443254e-8),
        ],
    ),
    (
        0.3,
        0.99987735391679801,
        [
            (-0.16467335185673583, 0.013840801970479946),
            (0.28817836574928771, 0.02900632021008103),
            (-0.16467335185673583, -0.023205056168064824),
            (0.041168337964183958, 0.0058012640420162059),
        ],
    ),
    (
        1.000001,
        0.98616914071434604,
        [
            (-0.14525586471989465, 0.060847086665192992),
            (0.25419776325981563, 0.091419335395140598),
            (-0.14525586471989465, -0.073135468316112479),
            (0.036313966179973662, 0.01828386707902812),
        ],
    ),
    (
        1.499999,
        0.93815548795201534,
        [
            (-0.12068062721328558, 0.11240285045763718),
            (0.21119109762324976, 0.12685859945573425),
            (-0.12068062721328558, -0.1014868795645874),
            (0.030170156803321394, 0.025371719891146849),
        ],
    ),
    (
        1.500001,
        0.93815519491355438,
        [
            (-0.12068051484205164, 0.11240307984651968),
            (0.21119090097359038, 0.12685872087888872),
            (-0.12068051484205164, -0.10148697670311098),
            (0.030170128710512911, 0.025371744175777744),
        ],
    ),
    (
        2.0,
        0.83561327610936617,
        [
            (-0.090061181894642661, 0.17116640673875747),
            (0.15760706831562466, 0.15140759019495745),
            (-0.090061181894642661, -0.12112607215596596),
            (0.022515295473660665, 0.03028151803899149),
        ],
    ),
    (
        3.1415896575335669,
        0.43444668105348522,
        [
            (-0.014580586732359437, 0.25380677363319652),
            (0.025516026781629014, 0.16125772677043955),
            (-0.014580586732359437, -0.12900618141635164),
            (0.0036451466830898592, 0.032251545354087909),
        ],
    ),
];

/// W and β_j against [`REFERENCE`], and β_j(−θ) = conj(β_j(θ)). Tolerance 1e-15 absolute
/// (the weights are O(1); measured ≤ 2e-16 in numpy): W multiplies the trapezoid sum, so its error is relative to
/// t_k at TARGET's level; the β_j are divided by M ≥ 1024 before they reach t_k.
#[test]
fn end_weights_match_high_precision() {
    for (theta, w, beta) in REFERENCE {
        assert!((main_weight(theta) - w).abs() < 1e-15, "θ={theta}");
        assert_eq!(main_weight(-theta), main_weight(theta));
        let (b, neg) = (end_weights(theta), end_weights(-theta));
        for j in 0..4 {
            let want = C::new(beta[j].0, beta[j].1);
            let e = (b[j] - want).norm().max((neg[j] - want.conj()).norm());
            assert!(e < 1e-15, "θ={theta} j={j} err={e:e}");
        }
    }
    // The rule's form, the samples folded into the weights' coefficients, is the same sum
    // (sample combinations of size ≤ 7: 1e-14).
    let e = folded_matches_weights();
    assert!(e < 1e-14, "folded {e:e}");
    // The series and the closed forms meet at the switch.
    let (below, above) = (
        end_weights(SERIES_BELOW.next_down()),
        end_weights(SERIES_BELOW),
    );
    for j in 0..4 {
        assert!((below[j] - above[j]).norm() < 2e-15, "j={j}");
    }
}

/// The coefficients of f evaluated only where the rule asks.
fn coeffs_of(f: impl Fn(f64) -> f64, n: usize) -> SymbolCoefficients {
    symbol_coefficients_of(
        |th: &[f64]| Ok(th.iter().map(|&x| C::new(f(x), 0.0)).collect()),
        n,
    )
    .unwrap()
}

/// The four kinked symbols of the PCG table (θ⁴ + 1, |θ|³ + 0.01, 2 + cos θ + |θ|, θ²:
/// kinks at 0 or ±π) take the endpoint-corrected rule at level 1 (two grids, the FFTs of
/// 2M_0 points in all; Romberg needed levels 3 and 4 here), against the closed forms of
/// `pcg_table_symbols` (mpmath-checked), every k, so also the largest kh at k = n − 1.
/// Tolerance TARGET·max|t_k| (measured ≤ 1.7e-16·max|t_k|), and the estimate exceeds the
/// error.
#[test]
fn kinks_at_zero_and_pi_take_the_corrected_rule() {
    let kinked = &pcg_table_symbols()[..4];
    for n in [4096usize, 1 << 17, 1 << 20] {
        for (i, (f, tk)) in kinked.iter().enumerate() {
            let s = coeffs_of(f, n);
            assert!(s.endpoint_corrected && s.levels == 1, "case {i} n={n}");
            assert_eq!(s.transforms * s.transform_len, 2 * coarsest(n), "n={n}");
            let big = (0..n).map(|k| tk(k as f64).abs()).fold(0.0, f64::max);
            let err = (0..n)
                .map(|k| (s.column[k] - tk(k as f64)).norm())
                .fold(0.0, f64::max);
            assert!(err <= TARGET * big, "case {i} n={n} err={err:e}");
            assert!(err <= s.error_estimate, "case {i} n={n}");
            assert!(s.error_estimate <= 1e-14 * big, "case {i} n={n}");
        }
    }
}

/// t_k of |θ − c|: (π² + c²)/(2π) at k = 0, else
/// (−2ic(−1)^k/k + 2((−1)^k − e^{−ikc})/k²)/(2π) (by parts; mpmath-checked for c = 1, π/2).
fn shifted_abs(c: f64, k: usize) -> C {
    if k == 0 {
        return C::new((PI * PI + c * c) / (2.0 * PI), 0.0);
    }
    let (kf, s) = (k as f64, if k.is_multiple_of(2) { 1.0 } else { -1.0 });
    let by_parts = C::new(0.0, -2.0 * c * s / kf)
        + (C::new(2.0 * s, 0.0) - 2.0 * C::from_polar(1.0, -kf * c)) / (kf * kf);
    by_parts / (2.0 * PI)
}

/// A kink away from 0 and ±π is no case for the corrected rule (its interpolant spans the
/// kink: error O(h²), so the two grids disagree) and falls back to Romberg: |θ − π/2|, the
/// kink on every grid, converges there as the kinks at 0 do (to 1e-14·max|t_k|, the
/// estimate above the error). |θ − 1| (the kink between grid points, O(M^{−2}), not
/// removed by the extrapolation, nor detected) gets Romberg's level 4 as before.
#[test]
fn kink_elsewhere_falls_back_to_romberg() {
    for n in [64usize, 4096, 1 << 17] {
        for c in [PI / 2.0, 1.0] {
            let s = coeffs_of(|x| (x - c).abs(), n);
            assert!(!s.endpoint_corrected && s.levels == LEVELS, "c={c} n={n}");
            let big = shifted_abs(c, 0).norm();
            let err = (0..n)
                .map(|k| (s.column[k] - shifted_abs(c, k)).norm())
                .fold(0.0, f64::max);
            if c == PI / 2.0 {
                assert!(err <= s.error_estimate, "n={n} err={err:e}");
                assert!(err <= 1e-14 * big, "n={n} err={err:e}");
            } else {
                // Romberg's documented O(M^{−2}) error (1.9e-9 at n = 64), unchanged.
                assert!(err < 3e-9, "n={n} err={err:e}");
            }
        }
    }
}

/// Complex samples take the corrected rule on both signs of k: f = |θ|³ + 0.01 + iθ (kink
/// at 0, θ jumps at ±π — the corrections read f(−π) and f(π) apart). Closed forms: the
/// |θ|³ + 0.01 ones (even) plus i·t_k(θ), t_k(θ) = i(−1)^k/k, so −(−1)^k/k at k and
/// (−1)^k/k at −k. Tolerance TARGET·max|t_k|, as for the real symbols.
#[test]
fn complex_kinked_symbol_takes_the_corrected_rule() {
    let (_, even) = pcg_table_symbols()[1];
    for n in [4096usize, 1 << 17] {
        let s = symbol_coefficients_of(
            |th: &[f64]| {
                Ok(th
                    .iter()
                    .map(|&x| C::new(x.abs().powi(3) + 0.01, x))
                    .collect())
            },
            n,
        )
        .unwrap();
        assert!(s.endpoint_corrected && s.levels == 1, "n={n}");
        let odd = |k: usize| {
            if k == 0 {
                0.0
            } else {
                (-1f64).powi(k as i32) / k as f64
            }
        };
        let big = even(0.0);
        let mut err = 0.0f64;
        for k in 0..n {
            let e = even(k as f64);
            err = err
                .max((s.column[k] - C::new(e - odd(k), 0.0)).norm())
                .max((s.row[k] - C::new(e + odd(k), 0.0)).norm());
        }
        assert!(err <= TARGET * big, "n={n} err={err:e}");
        assert!(err <= s.error_estimate, "n={n}");
    }
}
