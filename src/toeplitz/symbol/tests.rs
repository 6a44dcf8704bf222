//! The symbol rule against closed forms, numpy-checked values and its error contract.

use super::blocks::Blocks;
use super::*;
use std::f64::consts::PI;

fn coeffs(f: impl Fn(f64) -> f64, n: usize) -> SymbolCoefficients {
    let g = symbol_grid(n).unwrap();
    let v: Vec<C> = g.iter().map(|&x| C::new(f(x), 0.0)).collect();
    symbol_coefficients(&v, n).unwrap()
}

/// The closed forms: θ⁴ + 1: t_0 = π⁴/5 + 1, t_k = (−1)^k(4π²/k² − 24/k⁴); θ²: π²/3,
/// 2(−1)^k/k²; |θ|: π/2, ((−1)^k − 1)/(πk²). All even, so t_{−k} = t_k. Tolerance 1e-13
/// absolute (max|t| ≤ 21: the FFT's own rounding is ~1e-15·max|f|·log M).
#[test]
fn closed_forms() {
    type F = fn(f64) -> f64;
    let cases: [(F, f64, F); 3] = [
        (
            |x| x.powi(4) + 1.0,
            PI.powi(4) / 5.0 + 1.0,
            |k| (-1f64).powi(k as i32) * (4.0 * PI * PI / (k * k) - 24.0 / k.powi(4)),
        ),
        (
            |x| x * x,
            PI * PI / 3.0,
            |k| 2.0 * (-1f64).powi(k as i32) / (k * k),
        ),
        (f64::abs, PI / 2.0, |k| {
            ((-1f64).powi(k as i32) - 1.0) / (PI * k * k)
        }),
    ];
    for n in [1usize, 2, 7, 64, 1000, 4096] {
        for (f, t0, tk) in cases {
            let s = coeffs(f, n);
            assert!((s.column[0].re - t0).abs() < 1e-13, "n={n}");
            for k in 1..n {
                let want = tk(k as f64);
                let e = (s.column[k] - want).norm().max((s.row[k] - want).norm());
                assert!(e < 1e-13, "n={n} k={k} err={e:e}");
            }
            assert!(s.error_estimate < 1e-12);
        }
    }
}

pub(super) type F = fn(f64) -> f64;

/// The five symbols of the PCG table and their closed-form coefficients t_k (k ≥ 0).
pub(super) fn pcg_table_symbols() -> [(F, F); 5] {
    [
        (
            |x| x.powi(4) + 1.0,
            |k| {
                if k == 0.0 {
                    PI.powi(4) / 5.0 + 1.0
                } else {
                    (-1f64).powi(k as i32) * (4.0 * PI * PI / (k * k) - 24.0 / k.powi(4))
                }
            },
        ),
        (
            |x| x.abs().powi(3) + 0.01,
            |k| {
                if k == 0.0 {
                    PI.powi(3) / 4.0 + 0.01
                } else {
                    let s = (-1f64).powi(k as i32);
                    (3.0 * PI * PI * s / (k * k) + 6.0 * (1.0 - s) / k.powi(4)) / PI
                }
            },
        ),
        (
            |x| 2.0 + x.cos() + x.abs(),
            |k| {
                if k == 0.0 {
                    2.0 + PI / 2.0
                } else {
                    let one = if k == 1.0 { 0.5 } else { 0.0 };
                    one + ((-1f64).powi(k as i32) - 1.0) / (PI * k * k)
                }
            },
        ),
        (
            |x| x * x,
            |k| {
                if k == 0.0 {
                    PI * PI / 3.0
                } else {
                    2.0 * (-1f64).powi(k as i32) / (k * k)
                }
            },
        ),
        (
            |x| 1.0 - x.cos(),
            |k| {
                if k == 0.0 {
                    1.0
                } else if k == 1.0 {
                    -0.5
                } else {
                    0.0
                }
            },
        ),
    ]
}

/// The five symbols of the PCG table are even bit for bit on the grid, so T_n(f) is real
/// (imaginary parts exactly 0, t_{−k} = t_k) and matches the closed forms (checked in numpy
/// against scipy.integrate.quad first): |θ|³ + 0.01: t_0 = π³/4 + 0.01,
/// t_k = (3π²(−1)^k/k² + 6(1 − (−1)^k)/k⁴)/π; 2 + cos θ + |θ|: t_0 = 2 + π/2,
/// t_k = [k = 1]/2 + ((−1)^k − 1)/(πk²); 1 − cos θ: 1, −1/2 at k = 1, else 0; θ⁴ + 1 and θ²
/// as in `closed_forms`. Tolerance 1e-13 absolute as there (max|t| ≤ 21).
#[test]
fn even_symbols_give_real_toeplitz() {
    let cases = pcg_table_symbols();
    for n in [1usize, 2, 7, 64, 1000] {
        for (i, (f, tk)) in cases.iter().enumerate() {
            let t = Toeplitz::from_symbol(
                |th: &[f64]| Ok(th.iter().map(|&x| C::new(f(x), 0.0)).collect()),
                n,
            )
            .unwrap();
            assert!(t.is_real(), "case {i} n={n}");
            assert!(t.is_hermitian(), "case {i} n={n}");
            for k in 0..n {
                let (c, r) = (t.first_column()[k], t.first_row()[k]);
                assert_eq!(c.im, 0.0, "case {i} n={n} k={k}");
                assert_eq!(c, r, "case {i} n={n} k={k}");
                let e = (c.re - tk(k as f64)).abs();
                assert!(e < 1e-13, "case {i} n={n} k={k} err={e:e}");
            }
        }
    }
}

/// The grid is symmetric bit for bit, with −π, 0 and π exact.
#[test]
fn grid_is_symmetric() {
    for n in [1usize, 100, 5000] {
        let g = symbol_grid(n).unwrap();
        let m = g.len() - 1;
        assert_eq!((g[0], g[m / 2], g[m]), (-PI, 0.0, PI));
        assert!((0..=m).all(|j| g[m - j] == -g[j]), "n={n}");
    }
}

/// A real symbol that is not even gives an exactly Hermitian T that is not real: f = θ + θ²
/// (t_k = i(−1)^k/k + 2(−1)^k/k², t_{−k} = conj(t_k)); and f(θ) = θ² + 1e-17·θ, whose odd
/// part is at the rounding level of its coefficients, is Hermitian with (tiny) imaginary
/// parts — nothing is rounded away.
#[test]
fn real_symbols_that_are_not_even_give_hermitian_toeplitz() {
    let n = 200;
    let t = Toeplitz::from_symbol(
        |th: &[f64]| Ok(th.iter().map(|&x| C::new(x + x * x, 0.0)).collect()),
        n,
    )
    .unwrap();
    assert!(t.is_hermitian() && !t.is_real());
    for k in 1..n {
        let s = (-1f64).powi(k as i32);
        let kf = k as f64;
        let want = C::new(2.0 * s / (kf * kf), s / kf);
        assert!((t.first_column()[k] - want).norm() < 1e-13, "k={k}");
        assert_eq!(t.first_row()[k], t.first_column()[k].conj());
    }
    let t = Toeplitz::from_symbol(
        |th: &[f64]| Ok(th.iter().map(|&x| C::new(x * x + 1e-17 * x, 0.0)).collect()),
        n,
    )
    .unwrap();
    assert!(t.is_hermitian() && !t.is_real());
    // Complex samples keep the independent rule (θ·i: t_k = −(−1)^k/k real, t_{−k} = −t_k).
    let t = Toeplitz::from_symbol(
        |th: &[f64]| Ok(th.iter().map(|&x| C::new(0.0, x)).collect()),
        n,
    )
    .unwrap();
    for k in 1..n {
        let want = -(-1f64).powi(k as i32) / k as f64;
        assert!((t.first_column()[k] - want).norm() < 1e-13, "k={k}");
        assert!((t.first_row()[k] + want).norm() < 1e-13, "k={k}");
    }
}

/// A non-periodic symbol is fine (its jump at ±π is averaged, and the trapezoid rule
/// on [−π, π] has the same even-power error expansion): f = θ, t_0 = 0,
/// t_k = i(−1)^k/k, t_{−k} = −t_k.
#[test]
fn non_periodic_symbol() {
    let n = 300;
    let g = symbol_grid(n).unwrap();
    let v: Vec<C> = g.iter().map(|&x| C::new(x, 0.0)).collect();
    let s = symbol_coefficients(&v, n).unwrap();
    assert!(s.column[0].norm() < 1e-14);
    for k in 1..n {
        let want = C::new(0.0, (-1f64).powi(k as i32) / k as f64);
        assert!((s.column[k] - want).norm() < 1e-13, "k={k}");
        assert!((s.row[k] + want).norm() < 1e-13, "k={k}");
    }
}

/// Samples near the top of the range: f = 2e304·(1 + cos θ)(2 + cos θ) has t_0 = 5e304,
/// t_{±1} = 3e304, t_{±2} = 5e303 and no others; the unscaled FFT sums overflowed (a
/// non-finite first column). To 1e-13 relative to t_0, as the unscaled closed forms.
#[test]
fn samples_near_the_top_of_the_range() {
    let s = coeffs(|x| 2e304 * (1.0 + x.cos()) * (2.0 + x.cos()), 6);
    let want = [5e304, 3e304, 5e303, 0.0, 0.0, 0.0];
    for (k, w) in want.iter().enumerate() {
        assert!((s.column[k].re - w).abs() <= 1e-13 * 5e304, "k={k}");
        assert!((s.row[k].re - w).abs() <= 1e-13 * 5e304, "k={k}");
    }
    assert!(s.error_estimate.is_finite());
}

/// The blocks of levels 0…4 are every block once, each level's closed under θ → −θ
/// (p ↔ P − p, the pair adjacent), for several shapes.
#[test]
fn blocks_cover_the_finest_grid() {
    for n in [1usize, 300, 1 << 17, 1 << 21] {
        let b = Blocks::new(n);
        let mut seen = vec![0u8; b.count];
        for l in 0..=LEVELS {
            let ps = b.level(l);
            assert_eq!(
                ps.len(),
                if l == 0 {
                    b.count >> LEVELS
                } else {
                    (b.count >> LEVELS) << (l - 1)
                }
            );
            let mut i = 0;
            while i < ps.len() {
                let p = ps[i];
                seen[p] += 1;
                if p != 0 && 2 * p != b.count {
                    assert_eq!(ps[i + 1], b.count - p, "n={n} l={l}");
                    seen[ps[i + 1]] += 1;
                    i += 1;
                }
                i += 1;
            }
        }
        assert!(seen.iter().all(|&c| c == 1), "n={n}");
    }
}

/// An analytic periodic symbol stops after one refinement: FFTs of 2M_0 points in all
/// (two of length M_0; at n = 2^20, M_0 = 2^21, four blocks of 2^20), the work of two FFTs
/// of length 2n.
/// Against the closed form 2 + cos θ: t_0 = 2, t_{±1} = 1/2, the rest 0, to 1e-15
/// (the FFT sums' rounding, ~ε·log M·max|f|), by Romberg (the corrected rule is not
/// consulted). A kink at ±π (θ²) takes the endpoint-corrected rule, also at level 1.
#[test]
fn analytic_symbol_stops_at_level_one() {
    for n in [1usize, 100, 5000, 1 << 20] {
        let s = coeffs(|x| 2.0 + x.cos(), n);
        let m0 = coarsest(n);
        assert_eq!(s.levels, 1, "n={n}");
        assert!(!s.endpoint_corrected, "n={n}");
        assert_eq!(s.transforms * s.transform_len, 2 * m0, "n={n}");
        assert!(
            s.transforms * s.transform_len <= 10 * 2 * n.max(512),
            "n={n}"
        );
        for k in 0..n {
            let want = [2.0, 0.5].get(k).copied().unwrap_or(0.0);
            assert!((s.column[k].re - want).abs() < 1e-15, "n={n} k={k}");
        }
        // The rounding floor ε·log₂M·max|t| (M ≤ 2^22 here).
        assert!(s.error_estimate < 25.0 * f64::EPSILON * 2.0);
    }
    let s = coeffs(|x| x * x, 4096);
    assert!(s.levels == 1 && s.endpoint_corrected);
}

/// The estimate of the level returned exceeds the true error (the closed forms of the
/// PCG table's five symbols) at n = 1, 7, 64, 1000 and 4096 (levels 1 to 4).
#[test]
fn estimate_exceeds_the_error() {
    let cases = pcg_table_symbols();
    for n in [1usize, 7, 64, 1000, 4096] {
        for (f, tk) in cases {
            let s = coeffs(f, n);
            let err = (0..n)
                .map(|k| (s.column[k].re - tk(k as f64)).abs())
                .fold(0.0, f64::max);
            assert!(
                err <= s.error_estimate.max(1e-15),
                "n={n} err={err:e} est={:e}",
                s.error_estimate
            );
        }
    }
}

/// Samples real on the coarsest grid and complex on the finer ones switch the rule
/// mid-way: f = cos θ + i·1e-13·(1 − cos(M_0θ))/2 (its imaginary part exactly 0 on the
/// level-0 points, 1e-13 on level 1's). t_0 = i·5e-14 (the trapezoid sums from level 1
/// on; Romberg moves it by ~1e-20), t_{±1} = 1/2 independently (no Hermitian rule), to
/// 1e-15.
#[test]
fn real_then_complex_samples() {
    let n = 40;
    let m0 = coarsest(n) as f64;
    let g = symbol_grid(n).unwrap();
    let ml = g.len() - 1;
    let v: Vec<C> = g
        .iter()
        .enumerate()
        .map(|(j, &x)| {
            let im = if j % 16 == 0 {
                0.0
            } else {
                1e-13 * (1.0 - (m0 * x).cos()) / 2.0
            };
            C::new(x.cos(), im)
        })
        .collect();
    assert_eq!(v.len(), ml + 1);
    let s = symbol_coefficients(&v, n).unwrap();
    assert!((s.column[0] - C::new(0.0, 5e-14)).norm() < 1e-15);
    assert!((s.column[1] - 0.5).norm() < 1e-15 && (s.row[1] - 0.5).norm() < 1e-15);
    for k in 2..n {
        assert!(
            s.column[k].norm() < 1e-15 && s.row[k].norm() < 1e-15,
            "k={k}"
        );
    }
}

/// A jump at 0 (sampled as one side's value) converges like O(M^{−1}) and is rejected.
#[test]
fn other_singularities_are_rejected() {
    let g = symbol_grid(16).unwrap();
    let v: Vec<C> = g
        .iter()
        .map(|&x| C::new(if x >= 0.0 { 1.0 } else { 0.0 }, 0.0))
        .collect();
    let e = symbol_coefficients(&v, 16).unwrap_err();
    assert!(e.to_string().contains("did not converge"), "{e}");
}
