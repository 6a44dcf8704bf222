//! The direct product against the entry formula, and the AVX2 kernel against the portable
//! loop, on every tier this CPU has.

use super::*;
use crate::simd::{available_tiers, with_tier};

/// The entry formula, summed in the same order (k ascending) in plain complex arithmetic.
fn reference(row: &[C], lambda: C, x: &[C]) -> Vec<C> {
    let n = row.len();
    (0..n)
        .map(|j| {
            (0..n)
                .map(|k| {
                    let m = row[(k + n - j) % n];
                    if k < j {
                        lambda * m * x[k]
                    } else {
                        m * x[k]
                    }
                })
                .sum()
        })
        .collect()
}

fn data(n: usize, s: f64) -> Vec<C> {
    (0..n)
        .map(|k| C::new((0.7 * k as f64 + s).sin(), (1.3 * k as f64 - s).cos()))
        .collect()
}

/// On every tier, every N up to 64 (every count of whole and partial groups of rows), Φx, Φᵀx and Φᴴx
/// against the entry formula. Tolerance: each sum has N terms of size ≤ 2·max(|λ|, 1)
/// (|m_k|, |x_k| ≤ √2), so either way of rounding it is within N·ε·2N·max(|λ|, 1), below
/// the 1e-13·N·max(|λ|, 1) used (2N·ε = 1.4e-14 at N = 64); a wrong index is an O(1)
/// error.
#[test]
fn matches_the_entry_formula() {
    for tier in available_tiers() {
        with_tier(tier, matches_the_entry_formula_here);
    }
}

/// [`matches_the_entry_formula`] on the thread's tier.
fn matches_the_entry_formula_here() {
    for n in 1..=64 {
        for lambda in [C::new(1.0, 0.0), C::new(-0.3, 2.0)] {
            let row = data(n, 0.2);
            let taps = Taps::new(&row, lambda);
            let x = data(n, 1.1);
            let scale = 1e-13 * lambda.norm().max(1.0) * n as f64;
            let mut y = vec![C::new(7.0, 7.0); n];
            let mut s = vec![C::new(7.0, 7.0); taps.scratch_len()];
            let xx: f64 = x.iter().map(|z| z.norm_sqr()).sum();
            assert!((taps.apply(&x, &mut y, false, false, &mut s) - xx).abs() < 1e-14 * xx);
            let want = reference(&row, lambda, &x);
            for (a, b) in y.iter().zip(&want) {
                assert!((a - b).norm() < scale, "Φx n={n} λ={lambda}");
            }
            // Φᵀx = J Φ J x; Φᴴx = J conj(Φ conj(J x)).
            let jx: Vec<C> = x.iter().rev().copied().collect();
            let mut want_t = reference(&row, lambda, &jx);
            want_t.reverse();
            taps.apply(&x, &mut y, true, false, &mut s);
            for (a, b) in y.iter().zip(&want_t) {
                assert!((a - b).norm() < scale, "Φᵀx n={n} λ={lambda}");
            }
            let cjx: Vec<C> = jx.iter().map(|z| z.conj()).collect();
            let want_h: Vec<C> = reference(&row, lambda, &cjx)
                .iter()
                .rev()
                .map(|z| z.conj())
                .collect();
            taps.apply(&x, &mut y, true, true, &mut s);
            for (a, b) in y.iter().zip(&want_h) {
                assert!((a - b).norm() < scale, "Φᴴx n={n} λ={lambda}");
            }
        }
    }
}

/// Every tier's sums against the portable loop's, for every N up to 64 and every map. On the
/// portable tier they are the loop's bit for bit (so the switch ran it); the AVX2/FMA kernel
/// sums in the same order and differs only by the FMA's skipped roundings, at most
/// 2N·ε·Σ|t||x| ≤ 2·64·1.1e-16·64·2.3·1.5 ≈ 3e-12 here (|t| ≤ |λ|·√2 ≈ 2.3, |x| ≤ √2),
/// so 1e-12 has room and still catches any wrong index; it does differ somewhere (so the
/// kernel ran).
#[test]
fn kernel_matches_the_portable_loop() {
    let tiers = available_tiers();
    assert_eq!(tiers[0], Tier::Portable);
    for tier in tiers {
        let mut differs = false;
        for n in 1..=64 {
            let taps = Taps::new(&data(n, 0.3), C::new(0.5, 1.5));
            let x = data(n, 2.2);
            for (rev, conj) in [(false, false), (true, false), (true, true)] {
                let mut a = vec![C::default(); rows(n)];
                let mut b = vec![C::default(); rows(n)];
                with_tier(tier, || taps.sums(&x, rev, conj, &mut a));
                portable::sums(&taps.re, &taps.im, &x, rev, conj, &mut b);
                if tier == Tier::Portable {
                    assert_eq!(a, b, "n={n} rev={rev} conj={conj}");
                }
                for (a, b) in a[..n].iter().zip(&b[..n]) {
                    assert!((a - b).norm() < 1e-12, "n={n} rev={rev} conj={conj}");
                    differs |= a != b;
                }
            }
        }
        assert_eq!(differs, tier != Tier::Portable, "{tier:?}");
    }
}

/// A NaN or infinite x_k at any position, with zero or non-zero taps, makes the squared
/// norm `apply` returns non-finite, on every tier.
#[test]
fn flags_non_finite_inputs() {
    for tier in available_tiers() {
        with_tier(tier, flags_non_finite_inputs_here);
    }
}

/// [`flags_non_finite_inputs`] on the thread's tier.
fn flags_non_finite_inputs_here() {
    for n in [1usize, 3, 4, 13, 32] {
        for zero_taps in [false, true] {
            let row = if zero_taps {
                vec![C::new(0.0, 0.0); n]
            } else {
                data(n, 0.4)
            };
            let taps = Taps::new(&row, C::new(2.0, -1.0));
            let mut s = vec![C::default(); taps.scratch_len()];
            let mut y = vec![C::default(); n];
            for k in 0..n {
                for bad in [
                    C::new(f64::NAN, 0.0),
                    C::new(0.0, f64::INFINITY),
                    C::new(f64::NEG_INFINITY, 1.0),
                ] {
                    let mut x = data(n, 0.9);
                    x[k] = bad;
                    for (rev, conj) in [(false, false), (true, false), (true, true)] {
                        let q = taps.apply(&x, &mut y, rev, conj, &mut s);
                        assert!(!q.is_finite(), "n={n} k={k}");
                    }
                }
            }
        }
    }
}
