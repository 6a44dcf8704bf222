//! The contract of the direct solves and the range of the preconditioners: success only
//! with a computed residual that meets rtol, accurate triangular solves of growing
//! solutions, overflow as an error, a GMRES that stops when it stagnates.

use crate::common::*;
use lambdacirc::preconditioners::{optimal, strang};
use lambdacirc::toeplitz::{Method, Preconditioner, Toeplitz, ToeplitzSolveOptions};
use lambdacirc::Error;

fn bidiagonal(a: f64, n: usize) -> Toeplitz {
    let mut c = vec![C::new(0.0, 0.0); n];
    c[0] = C::new(1.0, 0.0);
    c[1] = C::new(-a, 0.0);
    Toeplitz::new(c, vec![C::new(0.0, 0.0); n]).unwrap()
}

/// x_k = a^k for T = (1, −a, 0, …) lower triangular and b = e_0. The substitution's
/// forward error is ~k·ε per component, so 1e-12 relative; a λ = 0 FFT solve alone has
/// 1.1e-5 at (1.3, 100) and 1.0 at (2, 60), and must not report those converged.
#[test]
fn triangular_growing_solutions() {
    for (a, n) in [(1.3, 100), (2.0, 60), (-1.7, 90)] {
        let t = bidiagonal(a, n);
        let mut b = vec![C::new(0.0, 0.0); n];
        b[0] = C::new(1.0, 0.0);
        let (x, info) = t.solve_info(&b, &ToeplitzSolveOptions::default()).unwrap();
        assert!(info.converged && info.residual <= 1e-10, "{info:?}");
        for (k, xk) in x.iter().enumerate() {
            let want = a.powi(k as i32);
            assert!((xk.re - want).abs() <= 1e-12 * want.abs(), "a={a} k={k}");
        }
        // The real path: the same substitution in f64.
        let br: Vec<f64> = b.iter().map(|z| z.re).collect();
        let xr = t.solve(&br, &ToeplitzSolveOptions::default()).unwrap();
        assert!(xr.iter().zip(&x).all(|(u, v)| *u == v.re));
    }
    // 2^k past 1e308: Err(Overflow), never a finite x.
    let n = 1100;
    let mut b = vec![C::new(0.0, 0.0); n];
    b[0] = C::new(1.0, 0.0);
    assert!(matches!(
        bidiagonal(2.0, n).solve_info(&b, &ToeplitzSolveOptions::default()),
        Err(Error::Overflow { .. })
    ));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// Substitution against the dense LU (nalgebra) on random lower and upper triangular
    /// T (diagonal 2 + |z|, so κ stays below ~1e3 for these N) with a random band: the
    /// dense solve's own error is ~κ·N·ε, so 1e-11 relative.
    #[test]
    fn triangular_matches_dense(n in 1usize..60, band in 1usize..60, upper: bool, seed: u64) {
        let mut rng = Rng(seed);
        let mut tri = rng.vec(n);
        tri[0] = C::new(2.0 + tri[0].norm(), 0.0);
        for (d, z) in tri.iter_mut().enumerate() {
            if d > band {
                *z = C::new(0.0, 0.0);
            } else if d > 0 {
                *z *= 1.0 / (d * d) as f64;
            }
        }
        let zero = vec![C::new(0.0, 0.0); n];
        let t = if upper {
            let mut c = zero.clone();
            c[0] = tri[0];
            Toeplitz::new(c, tri).unwrap()
        } else {
            Toeplitz::new(tri, zero).unwrap()
        };
        let b = rng.vec(n);
        let (x, info) = t.solve_info(&b, &ToeplitzSolveOptions::default()).unwrap();
        proptest::prop_assert_eq!(info.method, Method::Triangular);
        proptest::prop_assert!(info.converged);
        let want = t
            .to_dense()
            .unwrap()
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&b))
            .unwrap();
        proptest::prop_assert!(rel_err(&x, want.as_slice()) < 1e-11);
    }
}

/// Levinson on T_n(θ⁴ + δ): either the reported (accurate-product) residual meets rtol,
/// or solve is Err(NotConverged) and solve_info says not converged — never converged
/// above rtol (at δ = 1e-8 an unchecked result has residual 2.5e-7).
#[test]
fn levinson_checks_its_residual() {
    let n = 300;
    for delta in [1e-2, 1e-4, 1e-8] {
        let t = Toeplitz::from_symbol(
            |th: &[f64]| Ok(th.iter().map(|x| C::new(x.powi(4) + delta, 0.0)).collect()),
            n,
        )
        .unwrap();
        let b = vec![C::new(1.0, 0.0); n];
        let opts = ToeplitzSolveOptions {
            method: Method::Levinson,
            ..ToeplitzSolveOptions::default()
        };
        let (_, info) = t.solve_info(&b, &opts).unwrap();
        assert_eq!(info.converged, info.residual <= opts.rtol, "{info:?}");
        if delta >= 1e-4 {
            assert!(info.converged, "delta={delta}: {info:?}");
        } else {
            assert!(matches!(
                t.solve(&b, &opts),
                Err(Error::NotConverged { .. })
            ));
        }
    }
}

/// The cyclic shift (restarted GMRES without preconditioner makes no progress on
/// Zx = e_0): the stagnation test ends the solve after five cycles, not converged; the
/// former default budget ran 10N + 100 steps.
#[test]
fn gmres_stagnation_stops() {
    let n = 2000;
    let mut c = vec![C::new(0.0, 0.0); n];
    let mut r = c.clone();
    c[1] = C::new(1.0, 0.0);
    r[n - 1] = C::new(1.0, 0.0);
    let t = Toeplitz::new(c, r).unwrap();
    let mut b = vec![C::new(0.0, 0.0); n];
    b[0] = C::new(1.0, 0.0);
    let opts = ToeplitzSolveOptions {
        method: Method::Gmres,
        preconditioner: Preconditioner::None,
        ..ToeplitzSolveOptions::default()
    };
    let (_, info) = t.solve_info(&b, &opts).unwrap();
    assert!(!info.converged);
    assert!(info.iterations <= 6 * 50, "{info:?}");
}

/// strang/optimal at |λ| far outside 2^±511 against the formulas in double-double-free
/// closed form: for a T with t_{−d} = 0 (d ≥ 1) the optimal row is
/// m_d = d·conj(λ)·t_{N−d}/((N−d) + d|λ|²) ≈ t_{N−d}/λ for huge |λ|, and strang's is
/// t_{N−d}/λ; both to 1e-14 relative. Forming |λ|² would give ∞ at 1e200, so m_d = 0.
#[test]
fn preconditioners_at_extreme_lambda() {
    let n = 6;
    let mut rng = Rng(9);
    let col = rng.vec(n);
    let mut row = vec![C::new(0.0, 0.0); n];
    row[0] = col[0];
    let t = Toeplitz::new(col.clone(), row).unwrap();
    for lam in [
        C::new(1e200, 0.0),
        C::new(0.0, 1e200),
        C::new(-3e250, 1e250),
    ] {
        let s = strang(&t, lam).unwrap();
        let o = optimal(&t, lam).unwrap();
        for d in 1..n {
            let want_s = col[n - d] / lam.scale(1e-200) * 1e-200;
            if 2 * d > n {
                let got = s.first_row()[d];
                assert!((got - want_s).norm() <= 1e-14 * want_s.norm(), "{lam} {d}");
            }
            // d·conj(λ)t/(a + d|λ|²) = t/λ · 1/(1 + a/(d|λ|²)), the correction below ε.
            let got = o.first_row()[d];
            assert!((got - want_s).norm() <= 1e-14 * want_s.norm(), "{lam} {d}");
        }
    }
    // An entry t/λ that overflows is an error naming lambda.
    let e = strang(&t, C::new(1e-310, 0.0)).unwrap_err();
    assert!(e.to_string().contains("lambda"), "{e}");
}
