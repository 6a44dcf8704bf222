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
//! * the real path (`apply` on f64 vectors, real c, r, x): the same double-double check and tolerance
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
