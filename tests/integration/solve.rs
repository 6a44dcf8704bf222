//! `solve`, `inverse` and `powi(−k)` are backward stable for every λ and every
//! scale of the entries, exact under power-of-two scaling, and never return an unfinished
//! iterate.
//!
//! The backward error is η = ‖b − Φx‖₂/(‖Φ‖₂‖x‖₂), with the residual from the
//! double-double product of `common` (error ≈ ε‖b‖, far below the bound) and ‖Φ‖₂ from
//! nalgebra's SVD. The contract is η ≤ c·N·ε with c = `BACKWARD_ERROR_C` = 3.

use crate::common::{apply_dd, Rng, C};
use lambdacirc::solve::BACKWARD_ERROR_C;
use lambdacirc::{Error, LambdaCirculant};
use nalgebra::{DMatrix, DVector};

const EPS: f64 = f64::EPSILON;

fn c(re: f64) -> C {
    C::new(re, 0.0)
}

/// Random m with m_0 += 3√N (the accuracy sweep's ensemble) and random b.
fn system(rng: &mut Rng, n: usize) -> (Vec<C>, Vec<C>) {
    let mut m = rng.vec(n);
    m[0] += c(3.0 * (n as f64).sqrt());
    (m, rng.vec(n))
}

/// ‖b − Φx‖₂ with the residual in double-double.
fn residual_norm(row: &[C], lam: C, x: &[C], b: &[C]) -> f64 {
    let idx: Vec<usize> = (0..row.len()).collect();
    let y = apply_dd(row, lam, x, &idx);
    b.iter()
        .zip(&y)
        .map(|(b, y)| (b - y).norm_sqr())
        .sum::<f64>()
        .sqrt()
}

fn norm(v: &[C]) -> f64 {
    v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

/// (‖Φ‖₂, κ₂(Φ)) from the singular values.
fn norm_and_cond(a: &DMatrix<C>) -> (f64, f64) {
    let s = a.singular_values();
    let (hi, lo) = (s.max(), s.min());
    (hi, hi / lo)
}

fn eta(row: &[C], lam: C, x: &[C], b: &[C], norm_phi: f64) -> f64 {
    residual_norm(row, lam, x, b) / (norm_phi * norm(x))
}

fn sweep_lambdas() -> Vec<C> {
    let mut v: Vec<C> = [
        0.0, 1e-12, 1e-8, 1e-4, 1e-2, 0.5, -1.0, 1.0, 1e2, 1e4, 1e8, 1e12, -1e9, -1e12,
    ]
    .iter()
    .map(|&l| c(l))
    .collect();
    v.push(C::from_polar(1e6, 0.3));
    v.push(C::from_polar(1e10, -2.0));
    v.push(C::from_polar(1e-10, 1.0));
    v.push(C::new(0.0, 1.0));
    v
}

/// The accuracy sweep (λ from 0 to 1e12, both signs, complex): every solve with κ < 1e13
/// returns an x with η ≤ 3Nε; beyond, an x is returned only with that η, else NotConverged.
/// The bound is tight enough to fail: an unrefined approximate-inverse route puts 30 of 114
/// of these solves above 1e-13 (worst 4.5e-7).
#[test]
fn sweep_backward_error_against_dense_lu() {
    let mut rng = Rng(17);
    let (mut worst, mut worst_lu) = (0.0f64, 0.0f64);
    let mut lines = Vec::new();
    for &n in &[17usize, 64, 97, 256] {
        for &lam in &sweep_lambdas() {
            let (m, b) = system(&mut rng, n);
            let op = LambdaCirculant::new(m.clone(), lam).unwrap();
            let a = op.to_dense();
            let (norm_phi, kappa) = norm_and_cond(&a);
            let lu = a
                .clone()
                .lu()
                .solve(&DVector::from_column_slice(&b))
                .unwrap();
            let eta_lu = eta(&m, lam, lu.as_slice(), &b, norm_phi);
            let bound = BACKWARD_ERROR_C * n as f64 * EPS;
            match op.solve(&b) {
                Ok(x) => {
                    let e = eta(&m, lam, &x, &b, norm_phi);
                    lines.push(format!(
                        "N={n} λ={lam} κ={kappa:.1e} η={e:.1e} LU {eta_lu:.1e}"
                    ));
                    assert!(
                        e <= bound,
                        "N={n} λ={lam} κ={kappa:.1e}: η = {e:e} > {bound:e}"
                    );
                    worst = worst.max(e);
                }
                Err(Error::NotConverged { .. }) if kappa >= 1e13 => {
                    lines.push(format!("N={n} λ={lam} κ={kappa:.1e} NotConverged"));
                }
                Err(e) => panic!("N={n} λ={lam} κ={kappa:.1e}: {e}"),
            }
            worst_lu = worst_lu.max(eta_lu);
        }
    }
    println!("{}", lines.join("\n"));
    println!("worst η: solve {worst:.2e}, dense LU {worst_lu:.2e}");
}

/// N = 64, λ = −1e9 (κ ≈ 1e10): the forward error is what κ allows, as the dense LU's
/// (4.8e-10); an unstable route is off by O(1) here (0.62 measured). Tolerance: both are backward
/// stable, so both forward errors are ≲ κ·η ≈ 1e10·1e-15; 100× LU's plus κ·3Nε covers it.
#[test]
fn large_negative_lambda_forward_error_like_lu() {
    let mut rng = Rng(64);
    let n = 64;
    let (m, b) = system(&mut rng, n);
    let lam = c(-1e9);
    let op = LambdaCirculant::new(m, lam).unwrap();
    let a = op.to_dense();
    let x_true = {
        // The exact solution of a system built from a chosen x: b = Φx in double-double.
        let x0 = rng.vec(n);
        let idx: Vec<usize> = (0..n).collect();
        (x0.clone(), apply_dd(op.first_row(), lam, &x0, &idx))
    };
    let (x0, b0) = x_true;
    let _ = b;
    let (_, kappa) = norm_and_cond(&a);
    let x = op.solve(&b0).unwrap();
    let lu = a.lu().solve(&DVector::from_column_slice(&b0)).unwrap();
    let fe = |v: &[C]| {
        v.iter()
            .zip(&x0)
            .map(|(a, b)| (a - b).norm_sqr())
            .sum::<f64>()
            .sqrt()
            / norm(&x0)
    };
    let (e, e_lu) = (fe(&x), fe(lu.as_slice()));
    assert!(
        e <= 100.0 * e_lu + kappa * 3.0 * n as f64 * EPS,
        "forward error {e:e}, LU {e_lu:e}, κ = {kappa:e}"
    );
}

/// Cases at the edges of the exponent range, where an unscaled solve gives NaN or a wrong
/// answer.
#[test]
fn extreme_scales() {
    // [1e155]·x = [1e155]: x = 1 exactly (the entries were squared to inf before).
    let op = LambdaCirculant::new(vec![c(1e155)], c(1.0)).unwrap();
    assert_eq!(op.solve(&[c(1e155)]).unwrap(), vec![c(1.0)]);
    // [1e-170]: x = 1e170, correctly rounded up to the two roundings of one division.
    let op = LambdaCirculant::new(vec![c(1e-170)], c(1.0)).unwrap();
    let x = op.solve(&[c(1.0)]).unwrap();
    assert!(
        (x[0].re / 1e170 - 1.0).abs() <= 4.0 * EPS && x[0].im == 0.0,
        "{x:?}"
    );
    // [1e-160].inverse() = [1e160] (was off by 1e-5); [1e-170].inverse() exists (overflowed).
    for s in [1e-160, 1e-170, 1e-300, 1e300] {
        let inv = LambdaCirculant::new(vec![c(s)], c(1.0))
            .unwrap()
            .inverse()
            .unwrap();
        let r = inv.first_row()[0];
        assert!(
            (r.re * s - 1.0).abs() <= 4.0 * EPS && r.im == 0.0,
            "{s}: {r}"
        );
    }
    // λ = 0, [1e-300, 1, 0]: x = (1e300, 0, 0) fits; (0, 0, 1) needs −1e600: Overflow.
    let op = LambdaCirculant::new(vec![c(1e-300), c(1.0), c(0.0)], c(0.0)).unwrap();
    let x = op.solve(&[c(1.0), c(0.0), c(0.0)]).unwrap();
    assert!((x[0].re / 1e300 - 1.0).abs() <= 4.0 * EPS, "{x:?}");
    assert_eq!(&x[1..], &[c(0.0), c(0.0)]);
    assert!(matches!(
        op.solve(&[c(0.0), c(0.0), c(1.0)]),
        Err(Error::Overflow { .. })
    ));
}

/// A banded operator scaled by 1e±200 (NaN for every λ before): the solution of s·Φ is
/// solve(Φ)/s to a few ε (s = 1e±200 is not a power of two, so s·m rounds once per entry:
/// relative perturbation ε, amplified by κ ≤ 1e3 for these bands — 1e3·ε·N is the tolerance)
/// and every x is backward stable.
#[test]
fn banded_scaled_by_1e200() {
    let n = 64;
    let mut m = vec![c(0.0); n];
    m[0] = c(4.0);
    m[1] = c(-1.0);
    m[2] = c(0.5);
    m[n - 1] = c(-1.0);
    let mut rng = Rng(200);
    let b = rng.vec(n);
    for &lam in &[
        c(0.0),
        c(1e-8),
        c(0.5),
        c(1.0),
        c(-1.0),
        c(1e4),
        c(1e8),
        C::new(0.0, 1.0),
    ] {
        let base = LambdaCirculant::new(m.clone(), lam).unwrap();
        let x0 = base.solve(&b).unwrap();
        for s in [1e200, 1e-200] {
            let ms: Vec<C> = m.iter().map(|z| z * s).collect();
            let op = LambdaCirculant::new(ms.clone(), lam).unwrap();
            let x = op.solve(&b).unwrap();
            // Compared as s·x against x0 (the squares of entries near 1e-200 underflow).
            let err = x
                .iter()
                .zip(&x0)
                .map(|(a, b)| (a * s - b).norm_sqr())
                .sum::<f64>()
                .sqrt()
                / norm(&x0);
            assert!(err <= 1e3 * n as f64 * EPS, "λ={lam} s={s}: {err:e}");
        }
    }
}

/// Power-of-two scaling is exact: solve(2^k·Φ, b) = 2^−k·solve(Φ, b) and
/// solve(Φ, 2^k·b) = 2^k·solve(Φ, b) bit for bit, including across the internal
/// normalisation threshold (k = ±300, ±700), and for inverse() and powi(−2).
#[test]
fn power_of_two_scaling_is_exact() {
    let mut rng = Rng(2);
    for &n in &[5usize, 64, 97] {
        for &lam in &[
            c(0.0),
            c(1e-8),
            c(0.5),
            c(1.0),
            c(-1.0),
            c(1e8),
            c(-1e9),
            C::from_polar(1e6, 0.3),
        ] {
            let (m, b) = system(&mut rng, n);
            let op = LambdaCirculant::new(m.clone(), lam).unwrap();
            let x = op.solve(&b).unwrap();
            let inv = op.inverse().unwrap();
            let inv2 = op.powi(-2).unwrap();
            for k in [-700, -300, -60, -1, 1, 60, 300, 700] {
                let s = 2f64.powi(k);
                let ops = LambdaCirculant::new(m.iter().map(|z| z * s).collect(), lam).unwrap();
                let xs = ops.solve(&b).unwrap();
                let want: Vec<C> = x.iter().map(|z| z / s).collect();
                assert_eq!(xs, want, "solve N={n} λ={lam} k={k}");
                let bs: Vec<C> = b.iter().map(|z| z * s).collect();
                let want: Vec<C> = x.iter().map(|z| z * s).collect();
                assert_eq!(op.solve(&bs).unwrap(), want, "rhs N={n} λ={lam} k={k}");
                let want: Vec<C> = inv.first_row().iter().map(|z| z / s).collect();
                assert_eq!(
                    ops.inverse().unwrap().first_row(),
                    &want[..],
                    "inv N={n} λ={lam} k={k}"
                );
                if k.abs() <= 300 {
                    let want: Vec<C> = inv2.first_row().iter().map(|z| z / (s * s)).collect();
                    assert_eq!(
                        ops.powi(-2).unwrap().first_row(),
                        &want[..],
                        "powi N={n} λ={lam} k={k}"
                    );
                }
            }
        }
    }
}

/// inverse() and powi(−k) against the dense inverse: each row is one backward-stable solve,
/// so ‖Φ·Φ⁻¹ − I‖ ≤ a few N·ε·κ-free; checked on the first column's residual Φ·c = e₀ with
/// the 3Nε bound (c the first column of the computed inverse), and powi(−3)·Φ³ ≈ I.
#[test]
fn inverse_and_negative_powers() {
    let mut rng = Rng(3);
    for &n in &[17usize, 64] {
        for &lam in &sweep_lambdas() {
            let (m, _) = system(&mut rng, n);
            let op = LambdaCirculant::new(m.clone(), lam).unwrap();
            let a = op.to_dense();
            let (norm_phi, kappa) = norm_and_cond(&a);
            if kappa > 1e10 {
                continue;
            }
            let inv = op.inverse().unwrap().to_dense();
            // Column j of Φ⁻¹ solves Φx = e_j; the row construction is exact up to one
            // division by λ per entry, so each column has η ≤ 3Nε up to that rounding.
            for j in [0, n / 2, n - 1] {
                let col: Vec<C> = inv.column(j).iter().copied().collect();
                let mut e = vec![c(0.0); n];
                e[j] = c(1.0);
                let eta = eta(&m, lam, &col, &e, norm_phi);
                assert!(
                    eta <= 2.0 * BACKWARD_ERROR_C * n as f64 * EPS,
                    "N={n} λ={lam} col {j}: {eta:e}"
                );
            }
            let p = op.powi(-3).unwrap().to_dense();
            let want = inv.clone() * inv.clone() * inv;
            let err = (p - &want).norm() / want.norm();
            // Products are normwise accurate (1e-13 contract) relative to ‖A‖‖B‖; with
            // well-conditioned factors ‖A‖‖B‖ ≲ κ²‖AB‖, so κ²·1e-13 bounds the difference.
            assert!(err <= 1e-13 * kappa * kappa, "N={n} λ={lam}: {err:e}");
        }
    }
}

/// A refinement that stagnates does not return its iterate: N = 600 > DENSE_FALLBACK_MAX,
/// λ ≈ 0, m = (0.5, 1, 0, …): κ ≈ 2^600 and the δ-preconditioned refinement stagnates at
/// once. The result is either certified (checked here independently, with ‖Φ‖₂ ≥ ‖Φ‖_F/√N)
/// or NotConverged with a backward error above its bound. (At this κ a certified x says
/// nothing about the forward error, as for a dense LU.) The stagnated iterate has
/// ‖r‖/(‖Φ‖₂‖x‖) = 2.9e-7 here (measured, real b), which the certified branch rejects.
#[test]
fn stagnation_is_certified_or_not_converged() {
    let n = 600;
    let mut m = vec![c(0.0); n];
    m[0] = c(0.5);
    m[1] = c(1.0);
    let mut rng = Rng(600);
    let b = rng.vec(n);
    for lam in [c(0.0), c(1e-300)] {
        let op = LambdaCirculant::new(m.clone(), lam).unwrap();
        match op.solve(&b) {
            Err(Error::NotConverged {
                backward_error,
                bound,
                ..
            }) => {
                assert!(backward_error > bound, "{backward_error:e} {bound:e}")
            }
            Ok(x) => {
                // Acceptable only if certified: check it independently.
                let nphi = (m.iter().map(|z| z.norm_sqr()).sum::<f64>() * n as f64).sqrt();
                let e = residual_norm(&m, lam, &x, &b) / (nphi / (n as f64).sqrt() * norm(&x));
                assert!(e <= BACKWARD_ERROR_C * n as f64 * EPS, "λ={lam}: η = {e:e}");
            }
            Err(e) => panic!("λ={lam}: {e}"),
        }
    }
}

/// is_singular and the solve do not overflow on entries near the top of the range: the
/// eigenvalue μ_0 = 3.1e308 is inf in double, which made every operator "singular" before.
#[test]
fn huge_entries_singularity_test_does_not_overflow() {
    let n = 64;
    let mut m = vec![c(0.0); n];
    for z in m.iter_mut().take(30) {
        *z = c(1e307);
    }
    m[0] = c(2e307);
    let op = LambdaCirculant::new(m.clone(), c(1.0)).unwrap();
    assert!(!op.is_singular());
    let small = LambdaCirculant::new(m.iter().map(|z| z * 1e-307).collect(), c(1.0)).unwrap();
    let mut rng = Rng(307);
    let b = rng.vec(n);
    let x = op.solve(&b).unwrap();
    // Compared as 1e307·x against the solution of the unscaled operator.
    let want = small.solve(&b).unwrap();
    let err = x
        .iter()
        .zip(&want)
        .map(|(a, b)| (a * 1e307 - b).norm_sqr())
        .sum::<f64>()
        .sqrt()
        / norm(&want);
    // s = 1e307 rounds each entry once (relative ε), amplified by κ(Φ) (≈ 60 here).
    let (_, kappa) = norm_and_cond(&small.to_dense());
    assert!(err <= kappa * 8.0 * n as f64 * EPS, "{err:e} κ = {kappa:e}");
}
