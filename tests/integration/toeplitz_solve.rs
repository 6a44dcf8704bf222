//! Toeplitz solves (PCG, GMRES, Levinson, triangular; complex and real data) against dense
//! solutions and their stated residuals; the products are in `toeplitz.rs`, the contract of
//! the direct solves in `toeplitz_contract.rs`.

use crate::common::*;
use lambdacirc::toeplitz::{Method, Preconditioner, Toeplitz, ToeplitzSolveOptions};
use lambdacirc::Error;

fn symbol(f: fn(f64) -> f64, n: usize) -> Toeplitz {
    Toeplitz::from_symbol(
        |th: &[f64]| Ok(th.iter().map(|&x| C::new(f(x), 0.0)).collect()),
        n,
    )
    .unwrap()
}

/// The dense LU solution (double precision; the systems here have κ ≤ ~1e7, so it is
/// accurate to ~1e-9 relative).
fn dense_solve(t: &Toeplitz, b: &[C]) -> Vec<C> {
    let a = t.to_dense().unwrap();
    a.lu()
        .solve(&nalgebra::DVector::from_column_slice(b))
        .unwrap()
        .as_slice()
        .to_vec()
}

fn opts(method: Method, p: Preconditioner) -> ToeplitzSolveOptions {
    ToeplitzSolveOptions {
        method,
        preconditioner: p,
        ..ToeplitzSolveOptions::default()
    }
}

#[test]
fn pcg_matches_dense() {
    let n = 256;
    let t = symbol(|x| x.powi(4) + 1.0, n);
    let b = vec![C::new(1.0, 0.0); n];
    let want = dense_solve(&t, &b);
    for p in [
        Preconditioner::Strang,
        Preconditioner::Optimal,
        Preconditioner::None,
    ] {
        let (x, info) = t.solve_info(&b, &opts(Method::Auto, p.clone())).unwrap();
        assert_eq!(info.method, Method::Cg);
        assert!(info.converged && info.residual <= 1e-10, "{p:?} {info:?}");
        // κ(T) ≈ 1e9 at n = 256, so the forward error is up to κ·rtol.
        assert!(rel_err(&x, &want) < 1e-6, "{p:?} {}", rel_err(&x, &want));
    }
}

#[test]
fn gmres_and_levinson_match_dense() {
    let n = 120;
    let mut rng = Rng(9);
    let mut c: Vec<C> = rng.vec(n).iter().map(|z| z * (0.3 / n as f64)).collect();
    c[0] = C::new(2.0, 0.5);
    let r: Vec<C> = rng.vec(n).iter().map(|z| z * (0.3 / n as f64)).collect();
    let t = Toeplitz::new(c, r).unwrap();
    let b = rng.vec(n);
    let want = dense_solve(&t, &b);
    for p in [
        Preconditioner::Strang,
        Preconditioner::Optimal,
        Preconditioner::None,
    ] {
        let (x, info) = t.solve_info(&b, &opts(Method::Auto, p)).unwrap();
        assert_eq!(info.method, Method::Gmres);
        assert!(info.converged);
        assert!(rel_err(&x, &want) < 1e-9);
    }
    // Hermitian positive definite: Levinson, and CG refuses a non-Hermitian T.
    let h = symbol(|x| x * x + 1.0, 64);
    let b = rng.vec(64);
    let x = h
        .solve(&b, &opts(Method::Levinson, Preconditioner::None))
        .unwrap();
    assert!(rel_err(&x, &dense_solve(&h, &b)) < 1e-12);
    assert!(matches!(
        t.solve(&rng.vec(n), &opts(Method::Cg, Preconditioner::None)),
        Err(Error::InvalidArgument(_))
    ));
}

#[test]
fn triangular_is_exact() {
    let n = 50;
    let mut rng = Rng(4);
    let zero = vec![C::new(0.0, 0.0); n];
    let mut c = rng.vec(n);
    c[0] = C::new(3.0, 0.0);
    let lower = Toeplitz::new(c.clone(), zero.clone()).unwrap();
    let upper = Toeplitz::new(zero.clone(), {
        let mut r = c.clone();
        r[0] = C::new(0.0, 0.0);
        r
    })
    .unwrap();
    let b = rng.vec(n);
    let (x, info) = lower
        .solve_info(&b, &ToeplitzSolveOptions::default())
        .unwrap();
    assert_eq!(info.method, Method::Triangular);
    assert!(rel_err(&x, &dense_solve(&lower, &b)) < 1e-12);
    // The upper one has a zero diagonal: singular.
    assert!(matches!(
        upper.solve(&b, &ToeplitzSolveOptions::default()),
        Err(Error::Singular { .. })
    ));
    let mut c2 = zero.clone();
    c2[0] = C::new(2.0, 0.0);
    let mut r2 = c.clone();
    r2[0] = C::new(2.0, 0.0);
    let upper = Toeplitz::new(c2, r2).unwrap();
    let x = upper.solve(&b, &ToeplitzSolveOptions::default()).unwrap();
    assert!(rel_err(&x, &dense_solve(&upper, &b)) < 1e-10);
}

#[test]
fn failures_are_errors() {
    let n = 128;
    let t = symbol(|x| x.powi(4) + 1.0, n);
    let b = vec![C::new(1.0, 0.0); n];
    let o = ToeplitzSolveOptions {
        preconditioner: Preconditioner::None,
        maxiter: Some(3),
        ..ToeplitzSolveOptions::default()
    };
    let (_, info) = t.solve_info(&b, &o).unwrap();
    assert!(!info.converged && info.iterations == 3);
    assert!(matches!(t.solve(&b, &o), Err(Error::NotConverged { .. })));
    // Levinson on an indefinite matrix: [[1, 2], [2, 1]].
    let ind = Toeplitz::new(
        vec![C::new(1.0, 0.0), C::new(2.0, 0.0)],
        vec![C::new(1.0, 0.0), C::new(2.0, 0.0)],
    )
    .unwrap();
    assert!(matches!(
        ind.solve(
            &[C::new(1.0, 0.0); 2],
            &opts(Method::Levinson, Preconditioner::None)
        ),
        Err(Error::NotPositiveDefinite { .. })
    ));
    // CG on it breaks down (pᴴTp ≤ 0 for b = (1, −1)).
    assert!(matches!(
        ind.solve(
            &[C::new(1.0, 0.0), C::new(-1.0, 0.0)],
            &opts(Method::Cg, Preconditioner::None)
        ),
        Err(Error::NotPositiveDefinite { .. })
    ));
}

// The real solves (solve / solve_info of f64 vectors).

fn real_vec(rng: &mut Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.unit()).collect()
}

fn complexify(v: &[f64]) -> Vec<C> {
    v.iter().map(|&x| C::new(x, 0.0)).collect()
}

/// ‖a − b‖/‖b‖ of a real a against a complex b (whose imaginary part must be small).
fn rel_err_real(a: &[f64], b: &[C]) -> f64 {
    rel_err(&complexify(a), b)
}

/// PCG in real arithmetic on the real T_n(f) of even symbols matches the complex solve
/// and the dense LU. 2 + cos θ + |θ| (κ(T) < 5, rtol 1e-12): forward errors ≤ κ·rtol, so
/// 1e-10 against both. θ⁴ + 1 (κ ≈ 1e9 at n = 256, rtol 1e-10): 1e-6 against the dense
/// solution as the complex test above, and the two solves run the same iteration on the
/// same M⁻¹, so their iterates agree far better than κ·rtol: 1e-8.
#[test]
fn real_pcg_matches_complex_and_dense() {
    type Symbol = fn(f64) -> f64;
    // (f, rtol, tolerance against the dense LU, tolerance against the complex solve)
    let cases: [(Symbol, f64, f64, f64); 2] = [
        (|x| 2.0 + x.cos() + x.abs(), 1e-12, 1e-10, 1e-10),
        (|x| x.powi(4) + 1.0, 1e-10, 1e-6, 1e-8),
    ];
    let mut rng = Rng(21);
    for (f, rtol, tol_dense, tol_complex) in cases {
        let n = 256;
        let t = symbol(f, n);
        assert!(t.is_real());
        let b = real_vec(&mut rng, n);
        let want = dense_solve(&t, &complexify(&b));
        for p in [
            Preconditioner::Strang,
            Preconditioner::Optimal,
            Preconditioner::None,
        ] {
            let o = ToeplitzSolveOptions {
                rtol,
                ..opts(Method::Auto, p.clone())
            };
            let (x, info) = t.solve_info(&b, &o).unwrap();
            let (xc, infoc) = t.solve_info(&complexify(&b), &o).unwrap();
            assert_eq!(info.method, Method::Cg);
            assert!(info.converged && info.residual <= rtol, "{p:?} {info:?}");
            assert!(
                info.iterations.abs_diff(infoc.iterations) <= 1,
                "{info:?} {infoc:?}"
            );
            let (ed, ec) = (rel_err_real(&x, &want), rel_err_real(&x, &xc));
            assert!(ed < tol_dense, "{p:?} dense {ed:e}");
            assert!(ec < tol_complex, "{p:?} complex {ec:e}");
            assert_eq!(t.solve(&b, &o).unwrap(), x);
        }
    }
}

/// GMRES in real arithmetic on a real nonsymmetric T (κ < 10: diagonal 2, off-diagonal
/// entries ≤ 0.3/n), Levinson on a real symmetric positive definite T, and the triangular
/// solve of a real lower-triangular T: each against the dense LU and the complex solve to
/// 1e-9 (GMRES, rtol 1e-10: κ·rtol) and 1e-12 (the direct solves: κ·ε-sized).
#[test]
fn real_gmres_levinson_triangular_match_dense() {
    let n = 120;
    let mut rng = Rng(31);
    let mut c: Vec<f64> = real_vec(&mut rng, n)
        .iter()
        .map(|v| v * 0.3 / n as f64)
        .collect();
    c[0] = 2.0;
    let r: Vec<f64> = real_vec(&mut rng, n)
        .iter()
        .map(|v| v * 0.3 / n as f64)
        .collect();
    let t = Toeplitz::new(complexify(&c), complexify(&r)).unwrap();
    assert!(t.is_real() && !t.is_hermitian());
    let b = real_vec(&mut rng, n);
    let want = dense_solve(&t, &complexify(&b));
    for p in [
        Preconditioner::Strang,
        Preconditioner::Optimal,
        Preconditioner::None,
    ] {
        let o = opts(Method::Auto, p.clone());
        let (x, info) = t.solve_info(&b, &o).unwrap();
        assert_eq!(info.method, Method::Gmres);
        assert!(info.converged, "{p:?} {info:?}");
        let xc = t.solve(&complexify(&b), &o).unwrap();
        assert!(rel_err_real(&x, &want) < 1e-9, "{p:?}");
        assert!(rel_err_real(&x, &xc) < 1e-9, "{p:?}");
    }
    // GMRES with restarts (restart 3) still converges in real arithmetic.
    let o = ToeplitzSolveOptions {
        restart: 3,
        ..opts(Method::Gmres, Preconditioner::None)
    };
    let (x, info) = t.solve_info(&b, &o).unwrap();
    assert!(info.converged && info.iterations > 3, "{info:?}");
    assert!(rel_err_real(&x, &want) < 1e-9);

    let h = symbol(|x| x * x + 1.0, 64);
    let b = real_vec(&mut rng, 64);
    let o = opts(Method::Levinson, Preconditioner::None);
    let x = h.solve(&b, &o).unwrap();
    assert!(rel_err_real(&x, &dense_solve(&h, &complexify(&b))) < 1e-12);
    assert!(rel_err_real(&x, &h.solve(&complexify(&b), &o).unwrap()) < 1e-12);

    let mut lc = real_vec(&mut rng, 50);
    lc[0] = 3.0;
    let lower = Toeplitz::new(complexify(&lc), vec![C::new(0.0, 0.0); 50]).unwrap();
    let b = real_vec(&mut rng, 50);
    let (x, info) = lower
        .solve_info(&b, &ToeplitzSolveOptions::default())
        .unwrap();
    assert_eq!(info.method, Method::Triangular);
    assert!(rel_err_real(&x, &dense_solve(&lower, &complexify(&b))) < 1e-12);
}

/// A real x0 is used (a start at the solution converges at once), a complex preconditioner
/// or x0 falls back to the complex solve's real part (κ ≈ 1e8 at n = 128, rtol 1e-10:
/// 1e-5 between the two solutions), and the real path's errors are those of the complex
/// one, plus InvalidArgument for a complex T.
#[test]
fn real_solve_options_and_errors() {
    let n = 128;
    let t = symbol(|x| x.powi(4) + 1.0, n);
    let b = vec![1.0; n];
    let x = t.solve(&b, &ToeplitzSolveOptions::default()).unwrap();
    let o = ToeplitzSolveOptions {
        x0: Some(complexify(&x)),
        ..ToeplitzSolveOptions::default()
    };
    let (x1, info) = t.solve_info(&b, &o).unwrap();
    assert!(
        info.iterations <= 1 && rel_err_real(&x1, &complexify(&x)) < 1e-9,
        "{info:?}"
    );
    // A complex x0: the complex solve, Re x (the same solution); a complex T is rejected
    // by name.
    let mut x0 = complexify(&x);
    x0[5].im = 1e-3;
    let o = ToeplitzSolveOptions {
        x0: Some(x0),
        ..ToeplitzSolveOptions::default()
    };
    let (x2, info) = t.solve_info(&b, &o).unwrap();
    assert!(info.converged, "{info:?}");
    assert!(rel_err_real(&x2, &complexify(&x)) < 1e-5);
    let mut cc = vec![C::new(1.0, 0.0); 4];
    cc[2] = C::new(0.1, 0.1);
    let tc = Toeplitz::hermitian(cc).unwrap();
    assert!(matches!(
        tc.solve(&[1.0; 4], &ToeplitzSolveOptions::default()),
        Err(Error::InvalidArgument(m)) if m.contains("complex")
    ));
    // A complex (Hermitian positive definite) preconditioner: the complex solve, Re x.
    let strang = lambdacirc::preconditioners::strang(&t, C::new(1.0, 0.0)).unwrap();
    let ph = C::from_polar(1.0, 0.25);
    let row: Vec<C> = strang.first_row().to_vec();
    let given = lambdacirc::LambdaCirculant::new(row, ph).unwrap();
    assert!(!given.is_real());
    let o = ToeplitzSolveOptions {
        preconditioner: Preconditioner::Given(Box::new(given)),
        method: Method::Gmres,
        ..ToeplitzSolveOptions::default()
    };
    let (xg, info) = t.solve_info(&b, &o).unwrap();
    assert!(info.converged, "{info:?}");
    assert!(rel_err_real(&xg, &complexify(&x)) < 1e-5);
    // Not converged: Err from solve_real, converged = false from solve_real_info.
    let o = ToeplitzSolveOptions {
        preconditioner: Preconditioner::None,
        maxiter: Some(3),
        ..ToeplitzSolveOptions::default()
    };
    let (_, info) = t.solve_info(&b, &o).unwrap();
    assert!(!info.converged && info.iterations == 3);
    assert!(matches!(t.solve(&b, &o), Err(Error::NotConverged { .. })));
    // Not positive definite: Levinson and CG on [[1, 2], [2, 1]].
    let ind = Toeplitz::new(complexify(&[1.0, 2.0]), complexify(&[1.0, 2.0])).unwrap();
    assert!(matches!(
        ind.solve(&[1.0; 2], &opts(Method::Levinson, Preconditioner::None)),
        Err(Error::NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        ind.solve(&[1.0, -1.0], &opts(Method::Cg, Preconditioner::None)),
        Err(Error::NotPositiveDefinite { .. })
    ));
    // b: length and finiteness.
    assert!(matches!(
        t.solve(&[1.0; 3], &ToeplitzSolveOptions::default()),
        Err(Error::LengthMismatch { .. })
    ));
    let mut bn = b.clone();
    bn[7] = f64::NAN;
    assert_eq!(
        t.solve(&bn, &ToeplitzSolveOptions::default()).unwrap_err(),
        Error::NonFinite {
            what: "b",
            index: 7
        }
    );
}

/// Extreme scales: T and b scaled by 2^±500 and 1e±150 (T's entries down to ~1e-300, the
/// tiny-entry pre-scaling of the products included). The real solve of the scaled system is
/// the unscaled solution scaled back, to 1e-10 relative (κ(T) < 5, rtol 1e-12: both are
/// within κ·rtol of the exact solution), for CG and GMRES, real and complex. (CG failed
/// here with a false NotPositiveDefinite before the solve normalised b: rᴴM⁻¹r and pᴴTp
/// scale like ‖b‖²/‖T‖ and underflowed; and M⁻¹'s 1/μ underflowed for |μ| < 2^−511.)
#[test]
fn real_solve_at_extreme_scales() {
    let n = 100;
    let t = symbol(|x| 2.0 + x.cos() + x.abs(), n);
    let mut rng = Rng(77);
    let b = real_vec(&mut rng, n);
    for method in [Method::Cg, Method::Gmres] {
        let o = ToeplitzSolveOptions {
            rtol: 1e-12,
            ..opts(method, Preconditioner::Strang)
        };
        let x = t.solve(&b, &o).unwrap();
        for (st, sb) in [
            (2f64.powi(500), 2f64.powi(-500)),
            (2f64.powi(-500), 2f64.powi(500)),
            (1e150, 1e-150),
            (1e-150, 1e150),
            (1e-300, 1.0),
        ] {
            let c: Vec<C> = t.first_column().iter().map(|z| z * st).collect();
            let ts = Toeplitz::hermitian(c).unwrap();
            assert!(ts.is_real());
            let bs: Vec<f64> = b.iter().map(|v| v * sb).collect();
            let xs = ts.solve(&bs, &o).unwrap();
            let back: Vec<f64> = xs.iter().map(|v| v * (st / sb)).collect();
            let e = rel_err_real(&back, &complexify(&x));
            assert!(e < 1e-10, "{method:?} {st:e} {sb:e}: {e:e}");
            // The complex solve shares the scaling (its inner products failed here before).
            let xc = ts.solve(&complexify(&bs), &o).unwrap();
            let back: Vec<C> = xc.iter().map(|v| v * (st / sb)).collect();
            let e = rel_err(&back, &complexify(&x));
            assert!(e < 1e-10, "complex {method:?} {st:e} {sb:e}: {e:e}");
        }
    }
}

/// `Preconditioner::Inverse` applies its operator as M⁻¹: given the inverse of Strang's
/// λ-circulant it runs the same preconditioned iteration as `Given(strang)` (the same
/// counts; solutions within rtol's reach, 1e-8 for κ(T) < 100), in both fields; one of
/// another size is `SizeMismatch`.
#[test]
fn inverse_preconditioner_is_applied_as_given() {
    use std::sync::Arc;
    let n = 96;
    let t = symbol(|x| x.powi(4) + 1.0, n);
    let strang = lambdacirc::preconditioners::strang(&t, C::new(1.0, 0.0)).unwrap();
    let inv = strang.inverse().unwrap();
    // A real M⁻¹ (the real part: a real matrix has a real inverse), so the real solve
    // stays in real arithmetic.
    let row: Vec<C> = inv.first_row().iter().map(|z| C::new(z.re, 0.0)).collect();
    let inv = lambdacirc::LambdaCirculant::new(row, C::new(1.0, 0.0)).unwrap();
    let b: Vec<f64> = (0..n).map(|k| ((k * 7) % 11) as f64 - 5.0).collect();
    let bc = complexify(&b);
    for method in [Method::Cg, Method::Gmres] {
        let given = opts(method, Preconditioner::Given(Box::new(strang.clone())));
        let inverse = opts(method, Preconditioner::Inverse(Arc::new(inv.clone())));
        let (xg, ig) = t.solve_info(&bc, &given).unwrap();
        let (xi, ii) = t.solve_info(&bc, &inverse).unwrap();
        assert!(ig.converged && ii.converged, "{ig:?} {ii:?}");
        assert!(ig.iterations.abs_diff(ii.iterations) <= 1, "{ig:?} {ii:?}");
        assert!(rel_err(&xi, &xg) < 1e-8);
        let (xr, ir) = t.solve_info(&b, &inverse).unwrap();
        assert!(
            ir.converged && rel_err(&complexify(&xr), &xg) < 1e-8,
            "{ir:?}"
        );
    }
    let small =
        lambdacirc::LambdaCirculant::new(vec![C::new(1.0, 0.0); 4], C::new(1.0, 0.0)).unwrap();
    assert!(matches!(
        t.solve_info(
            &bc,
            &opts(Method::Cg, Preconditioner::Inverse(Arc::new(small)))
        ),
        Err(Error::SizeMismatch { .. })
    ));
}
