//! Toeplitz products against references.
//!
//! * proptest against the dense nalgebra product (N ≤ 200; the dense product carries
//!   ≤ N·ε‖T‖‖x‖ itself, so 1e-13 normwise);
//! * accuracy against a double-double reference (about 32 digits, exact to the f64 result's
//!   rounding): normwise relative error ‖y − y_dd‖/‖y_dd‖ ≤ 1e-14 for N = 1 … 1e5 (every
//!   component up to N = 2000, beyond that the first and last rows and a stride of 64
//!   rows, the error energy scaled by N/rows), real and complex data, entries scaled by 1,
//!   1e150 and 1e−150, all three of Tx, Tᵀx, Tᴴx;
//! * the range: no NaN where the two halves overflow, ∞ only where the exact value does.
//! * the real path (`apply_real`, real c, r, x): the same double-double check and tolerance
//!   at every N and scale above, the same range tests, batches equal to single products,
//!   `Err` naming the complex entry of a complex T.

use crate::common::Rng;
use crate::common::*;
use lambdacirc::toeplitz::Toeplitz;
use lambdacirc::Op;
use proptest::prelude::*;

const TOL: f64 = 1e-14;

/// (Tx)_j in double-double: Σ_k t_{j−k} x_k.
fn row_dd(c: &[C], r: &[C], x: &[C], j: usize) -> C {
    let n = c.len();
    let t = |k: usize| if j >= k { c[j - k] } else { r[k - j] };
    let (re, im) = dot_dd((0..n).map(t), x.iter().copied());
    C::new(re.value(), im.value())
}

/// The reference of `op`: Tᵀ swaps c and r; Tᴴ is conj(Tᵀ conj(x)).
fn reference(c: &[C], r: &[C], x: &[C], op: Op, idx: &[usize]) -> Vec<C> {
    let conj = |v: &[C]| -> Vec<C> { v.iter().map(|z| z.conj()).collect() };
    match op {
        Op::Plain => idx.iter().map(|&j| row_dd(c, r, x, j)).collect(),
        Op::Transpose => idx.iter().map(|&j| row_dd(r, c, x, j)).collect(),
        Op::Adjoint => {
            let xc = conj(x);
            idx.iter().map(|&j| row_dd(r, c, &xc, j).conj()).collect()
        }
    }
}

fn data(rng: &mut Rng, n: usize, real: bool, scale: f64) -> Vec<C> {
    rng.vec(n)
        .into_iter()
        .map(|z| if real { C::new(z.re, 0.0) } else { z } * scale)
        .collect()
}

fn check(n: usize, real: bool, scale: f64, seed: u64) {
    check_x(n, real, scale, 1.0, seed)
}

fn check_x(n: usize, real: bool, scale: f64, xscale: f64, seed: u64) {
    let mut rng = Rng(seed);
    let c = data(&mut rng, n, real, scale);
    let mut r = data(&mut rng, n, real, scale);
    r[0] = c[0];
    let x = data(&mut rng, n, real, xscale);
    let t = Toeplitz::new(c.clone(), r.clone()).unwrap();
    let idx: Vec<usize> = if n <= 2000 {
        (0..n).collect()
    } else {
        (0..8)
            .chain(n - 8..n)
            .chain((8..n - 8).step_by(n / 64))
            .collect()
    };
    for op in [Op::Plain, Op::Transpose, Op::Adjoint] {
        let y = t.apply(&x, op).unwrap();
        let want = reference(&c, &r, &x, op, &idx);
        let wn = if n <= 2000 { norm(&want) } else { norm(&y) };
        let e = rel_err_sampled(&y, &want, &idx, wn);
        assert!(
            e <= TOL,
            "n={n} real={real} scale={scale:e} op={op:?} err={e:e}"
        );
        if real {
            assert!(y.iter().all(|z| z.im == 0.0 || z.im.abs() <= 1e-14 * wn));
            // The real path: the same reference, the same tolerance.
            let xr: Vec<f64> = x.iter().map(|z| z.re).collect();
            let yr = as_complex(&t.apply(&xr, op).unwrap());
            let e = rel_err_sampled(&yr, &want, &idx, wn);
            assert!(
                e <= TOL,
                "real path: n={n} scale={scale:e} op={op:?} err={e:e}"
            );
        }
    }
}

fn as_complex(v: &[f64]) -> Vec<C> {
    v.iter().map(|&re| C::new(re, 0.0)).collect()
}

#[test]
fn accurate_for_small_and_medium_n() {
    // Each kernel and its real form: the direct sum (N ≤ 32), the split kernel (7-smooth N;
    // its real form for even N, the real convolution for odd N such as 35, 45, 2187), and the
    // convolution (other N, aliased powers of two included).
    for n in [
        1, 2, 3, 4, 7, 16, 17, 31, 32, 33, 35, 45, 64, 97, 100, 255, 256, 257, 1000, 1024, 2000,
        2187,
    ] {
        for real in [false, true] {
            for scale in [1.0, 1e150, 1e-150] {
                check(n, real, scale, n as u64 * 7 + real as u64);
            }
        }
    }
}

#[test]
fn accurate_for_large_n() {
    for n in [4096, 65536, 65537, 100_000] {
        for real in [false, true] {
            for scale in [1.0, 1e150, 1e-150] {
                check(n, real, scale, n as u64 + real as u64);
            }
        }
    }
}

/// Entries below 2^−1000 (the pre-scaled path) and subnormal ones, with x ~ 1e300 so that
/// ‖y‖² does not underflow in the reference's norm.
#[test]
fn tiny_entries() {
    for scale in [1e-305, 1e-310] {
        check_x(100, false, scale, 1e300, 5);
        check_x(100, true, scale, 1e300, 6);
    }
}

#[test]
fn range_never_nan() {
    let n = 8;
    let zero = C::new(0.0, 0.0);
    // The two halves of row 0 are ±(c_{N−1}·x_1)/2 = ±3e308, which overflow, but (Tx)_0 =
    // c_0·x_0 = 1 is tiny.
    let mut c = vec![zero; n];
    c[0] = C::new(1.0, 0.0);
    c[n - 1] = C::new(1.5e308, 0.0);
    let r = vec![zero; n];
    let t = Toeplitz::new(c.clone(), r.clone()).unwrap();
    let mut x = vec![zero; n];
    x[0] = C::new(1.0, 0.0);
    x[1] = C::new(4.0, 0.0);
    let y = t.apply(&x, Op::Plain).unwrap();
    assert!(y.iter().all(|z| !z.re.is_nan() && !z.im.is_nan()), "{y:?}");
    // Normwise accuracy only (the halves cancel): |error| ≤ 1e-14·‖t‖‖x‖.
    let bound = 1e-14 * 1.5e308 * 4.2;
    assert!((y[0] - C::new(1.0, 0.0)).norm() < bound);
    // (Tx)_{N−1} = c_{N−1}x_0 + c_{N−2}x_1 = 1.5e308; (Tx)_{N−1} with x_0 = 2 overflows.
    assert!((y[n - 1].re - 1.5e308).abs() <= 1e-15 * 1.5e308);
    x[0] = C::new(2.0, 0.0);
    let y = t.apply(&x, Op::Plain).unwrap();
    assert_eq!(y[n - 1].re, f64::INFINITY);
    assert!(y.iter().all(|z| !z.re.is_nan() && !z.im.is_nan()));
}

/// The real path's rescue: the same matrix and vectors as `range_never_nan`, for the split
/// (N = 8) and the 2N embedding (N = 4096).
#[test]
fn range_never_nan_real() {
    for n in [8, 4096] {
        range_never_nan_real_n(n);
    }
}

fn range_never_nan_real_n(n: usize) {
    let zero = C::new(0.0, 0.0);
    let mut c = vec![zero; n];
    c[0] = C::new(1.0, 0.0);
    c[n - 1] = C::new(1.5e308, 0.0);
    let t = Toeplitz::new(c, vec![zero; n]).unwrap();
    let mut x = vec![0.0; n];
    x[0] = 1.0;
    x[1] = 4.0;
    let y = t.apply(&x, Op::Plain).unwrap();
    assert!(y.iter().all(|v| !v.is_nan()), "{y:?}");
    assert!((y[0] - 1.0).abs() < 1e-14 * 1.5e308 * 4.2);
    assert!((y[n - 1] - 1.5e308).abs() <= 1e-15 * 1.5e308);
    // Tᵀx: the halves of row 1 are ±(c_{N−1}·x_0)/2 = ±3e308, but (Tᵀx)_1 = x_1 = 1.
    let mut xt = vec![0.0; n];
    xt[0] = 4.0;
    xt[1] = 1.0;
    let yt = t.apply(&xt, Op::Transpose).unwrap();
    assert!(yt.iter().all(|v| !v.is_nan()), "{yt:?}");
    assert!((yt[1] - 1.0).abs() < 1e-14 * 1.5e308 * 4.2);
    assert!((yt[0] - 4.0).abs() < 1e-14 * 1.5e308 * 4.2);
    x[0] = 2.0;
    let y = t.apply(&x, Op::Plain).unwrap();
    assert_eq!(y[n - 1], f64::INFINITY);
    assert!(y.iter().all(|v| !v.is_nan()));
}

#[test]
fn real_path_batches_and_errors() {
    let mut rng = Rng(11);
    let n = 97;
    let c = data(&mut rng, n, true, 1.0);
    let r = data(&mut rng, n, true, 1.0);
    let t = Toeplitz::new(c, r).unwrap();
    assert!(t.is_real());
    let x: Vec<f64> = (0..3 * n).map(|_| rng.unit() - 0.5).collect();
    for op in [Op::Plain, Op::Transpose, Op::Adjoint] {
        let y = t.apply(&x, op).unwrap();
        for (xi, yi) in x.chunks(n).zip(y.chunks(n)) {
            assert_eq!(t.apply(xi, op).unwrap(), yi);
            // The complex path on the same data, within the contract's tolerance.
            let yc = t.apply(&as_complex(xi), op).unwrap();
            assert!(rel_err(&as_complex(yi), &yc) <= TOL);
        }
        let mut y2 = vec![0.0; x.len()];
        t.apply_into(&x, &mut y2, op).unwrap();
        assert_eq!(y2, y);
    }
    // The adjoint is the transpose for real T.
    assert_eq!(
        t.apply(&x, Op::Adjoint).unwrap(),
        t.apply(&x, Op::Transpose).unwrap()
    );
    use lambdacirc::Error;
    assert!(matches!(
        t.apply(&x[..n + 1], Op::Plain),
        Err(Error::BatchShape { n: 97, len: 98 })
    ));
    assert!(matches!(
        t.apply::<f64>(&[], Op::Plain),
        Err(Error::BatchShape { .. })
    ));
    let mut y = vec![0.0; n - 1];
    assert!(matches!(
        t.apply_into(&x[..n], &mut y, Op::Plain),
        Err(Error::LengthMismatch { .. })
    ));
    let mut xn = x[..n].to_vec();
    xn[5] = f64::NAN;
    assert!(matches!(
        t.apply(&xn, Op::Plain),
        Err(Error::NonFinite {
            what: "x",
            index: 5
        })
    ));
    // A complex entry: Err naming it (first column, then first row).
    let one = C::new(1.0, 0.0);
    let mut cc = vec![one; 4];
    cc[2] = C::new(1.0, 2.0);
    let tc = Toeplitz::new(cc, vec![one; 4]).unwrap();
    assert!(!tc.is_real());
    match tc.apply(&[1.0; 4], Op::Plain) {
        Err(Error::InvalidArgument(m)) => assert!(m.contains("first column entry 2"), "{m}"),
        other => panic!("{other:?}"),
    }
    let mut rc = vec![one; 4];
    rc[3] = C::new(0.0, -1.0);
    let tc = Toeplitz::new(vec![one; 4], rc).unwrap();
    match tc.apply_into(&[1.0; 4], &mut [0.0; 4], Op::Transpose) {
        Err(Error::InvalidArgument(m)) => assert!(m.contains("first row entry 3"), "{m}"),
        other => panic!("{other:?}"),
    }
    // r[0] is ignored, so a complex r[0] leaves T real.
    let mut r0 = vec![one; 4];
    r0[0] = C::new(0.0, 5.0);
    assert!(Toeplitz::new(vec![one; 4], r0).unwrap().is_real());
}

#[test]
fn errors() {
    let one = C::new(1.0, 0.0);
    let t = Toeplitz::new(vec![one; 4], vec![one; 4]).unwrap();
    assert!(matches!(
        t.apply(&[one; 5], Op::Plain),
        Err(lambdacirc::Error::BatchShape { n: 4, len: 5 })
    ));
    let mut x = vec![one; 4];
    x[3] = C::new(f64::INFINITY, 0.0);
    assert!(matches!(
        t.apply(&x, Op::Plain),
        Err(lambdacirc::Error::NonFinite { .. })
    ));
    let big = Toeplitz::new(vec![one; 1 << 17], vec![one; 1 << 17]).unwrap();
    assert!(matches!(
        big.to_dense(),
        Err(lambdacirc::Error::TooLarge { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn products_match_dense(n in 1usize..200, k in 1usize..4, seed in any::<u64>()) {
        let mut rng = Rng(seed);
        let c = rng.vec(n);
        let r = rng.vec(n);
        let t = Toeplitz::new(c, r).unwrap();
        let a = t.to_dense().unwrap();
        let x = rng.vec(n * k);
        for (op, m) in [
            (Op::Plain, a.clone()),
            (Op::Transpose, a.transpose()),
            (Op::Adjoint, a.adjoint()),
        ] {
            let y = t.apply(&x, op).unwrap();
            for (xi, yi) in x.chunks(n).zip(y.chunks(n)) {
                let want = &m * nalgebra::DVector::from_column_slice(xi);
                let e = rel_err(yi, want.as_slice());
                prop_assert!(e <= 1e-13, "n={} op={:?} err={:e}", n, op, e);
            }
        }
        // The transpose and adjoint operators agree with the transposed products.
        let tt = t.transpose().unwrap();
        let th = t.adjoint().unwrap();
        let x1 = &x[..n];
        prop_assert!(rel_err(&tt.apply(x1, Op::Plain).unwrap(), &t.apply(x1, Op::Transpose).unwrap()) <= 1e-13);
        prop_assert!(rel_err(&th.apply(x1, Op::Plain).unwrap(), &t.apply(x1, Op::Adjoint).unwrap()) <= 1e-13);
    }
}

mod solves {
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

    // --- The real solves (solve_real / solve_real_info) ---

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
}

/// The contract of the direct solves and the range of the preconditioners: success only
/// with a computed residual that meets rtol, accurate triangular solves of growing
/// solutions, overflow as an error, a GMRES that stops when it stagnates.
mod contract {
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
}
