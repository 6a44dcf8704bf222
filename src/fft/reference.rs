//! Test references for the forms: the product y = S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x)) by O(L²)
//! sums, and a check of a form against them.

use super::form::{Dest, Form};
use super::scaling::Scaling;
use num_complex::Complex64 as C;
use rustfft::FftDirection;
use std::f64::consts::PI;

/// (ln|ρ|, arg ρ) of ρ = γ^{sign}, γ = λ^{1/len} the principal root (ρ = 1 for no λ).
fn geometric(lam: Option<C>, len: usize, sign: f64) -> (f64, f64) {
    lam.map_or((0.0, 0.0), |l| {
        (
            sign * l.norm().ln() / len as f64,
            sign * l.arg() / len as f64,
        )
    })
}

/// y = S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x)) by O(L²) sums.
fn reference(x: &[C], w: &[C], first: FftDirection, pre: (f64, f64), post: (f64, f64)) -> Vec<C> {
    let len = w.len();
    let s = |d: FftDirection| {
        if d == FftDirection::Forward {
            -1.0
        } else {
            1.0
        }
    };
    let dft = |v: &[C], sg: f64| -> Vec<C> {
        (0..len)
            .map(|k| {
                v.iter()
                    .enumerate()
                    .map(|(n, z)| {
                        z * C::from_polar(1.0, sg * 2.0 * PI * ((n * k) % len) as f64 / len as f64)
                    })
                    .sum()
            })
            .collect()
    };
    let geo = |(l, a): (f64, f64), n: usize| C::from_polar((n as f64 * l).exp(), n as f64 * a);
    let xin: Vec<C> = (0..len)
        .map(|n| x.get(n).copied().unwrap_or_default() * geo(pre, n))
        .collect();
    let mid: Vec<C> = dft(&xin, s(first))
        .iter()
        .zip(w)
        .map(|(a, b)| a * b)
        .collect();
    dft(&mid, -s(first))
        .iter()
        .enumerate()
        .map(|(n, z)| z * geo(post, n))
        .collect()
}

/// Deterministic test data of length `len`.
pub(super) fn vec(len: usize, seed: f64) -> Vec<C> {
    (0..len)
        .map(|k| {
            C::new(
                (seed * k as f64 + 0.3).sin(),
                (seed * 1.7 * k as f64 - 0.2).cos(),
            )
        })
        .collect()
}

fn rel(a: &[C], b: &[C]) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(a, b)| (a - b).norm_sqr()).sum();
    let n: f64 = b.iter().map(|b| b.norm_sqr()).sum();
    (d / n).sqrt()
}

/// One product form against the O(L²) sums, for both directions, without scalings and
/// with D⁻¹ / D for λ = 1.5e^{0.7i} (κ(D) = 1.5), into every destination (Work only when
/// x is not zero-padded). `build(w, first, pre, post)` returns the form. Tolerance 1e-13:
/// the FFT error is a few ε·log₂L and the sums add ε·√L (L ≤ 4096 here).
pub(super) fn check_against_sums(
    len: usize,
    nx: usize,
    ny: usize,
    build: impl Fn(&[C], FftDirection, Option<Scaling>, Option<Scaling>) -> Box<dyn Form>,
) {
    let w = vec(len, 0.37);
    let x = vec(nx, 1.3);
    for first in [FftDirection::Forward, FftDirection::Inverse] {
        for lam in [None, Some(C::from_polar(1.5, 0.7))] {
            let scal = |sign: f64| lam.map(|l| Scaling::new(l, len, sign));
            let (pre, post) = (geometric(lam, len, -1.0), geometric(lam, len, 1.0));
            let want = reference(&x, &w, first, pre, post);
            let form = build(&w, first, scal(-1.0), scal(1.0));
            let mut s = vec![C::default(); form.scratch_len()];
            let mut work = vec![C::default(); len];
            let mut y = vec![C::new(1.0, -1.0); ny];
            // The squared norm: ‖x‖² (the pair) or ‖S_in ⊙ x‖², within
            // |S_in|² ∈ [1/2.25, 2.25] (|ρ| = 1.5^{1/L}, L ≥ 32: within 1.5^{±2}) of it.
            let q = form.apply(&x, &mut work, Dest::Store(&mut y), &mut s);
            let xx: f64 = x.iter().map(|z| z.norm_sqr()).sum();
            assert!(
                q >= xx / 2.25 && q <= xx * 2.25,
                "L={len}: {q} against {xx}"
            );
            let e = rel(&y, &want[..ny]);
            assert!(e < 1e-13, "store L={len} {first:?} {pre:?}: {e:e}");
            let mut z = y.clone();
            form.apply(&x, &mut work, Dest::Add(&mut z), &mut s);
            let twice: Vec<C> = want[..ny].iter().map(|v| v * 2.0).collect();
            assert!(rel(&z, &twice) < 1e-13, "add L={len} {first:?} {pre:?}");
            if nx == len {
                form.apply(&x, &mut work, Dest::Work, &mut s);
                assert!(rel(&work, &want) < 1e-13, "work L={len} {first:?} {pre:?}");
            }
        }
    }
}
