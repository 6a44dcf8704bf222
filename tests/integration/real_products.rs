//! The real-data products (`apply_real` and its siblings) against a double-double reference
//! and against the complex products on the same data.
//!
//! Tolerance: normwise relative error ≤ 1e-13 against the double-double direct product, the
//! contract of the complex products (tests/integration/accuracy.rs); the real and complex results agree
//! to 2e-13 (each within 1e-13 of the exact one). Measured errors are ~1e-15.

use crate::common;
use crate::common::*;
use lambdacirc::{Error, LambdaCirculant, Op};
use proptest::prelude::*;

const TOL: f64 = 1e-13;

/// Every real λ of the accuracy tests' kind: 0, ±1, tiny, huge, negative, |λ| = 1e±12.
fn real_lambdas() -> Vec<f64> {
    vec![
        1.0, -1.0, 0.5, 3.0, -7.0, 0.0, 1e-12, -1e-12, 1e12, -1e12, 1e-6, -0.3, 100.0, 1e4,
    ]
}

fn to_c(v: &[f64]) -> Vec<C> {
    v.iter().map(|&r| C::new(r, 0.0)).collect()
}

fn real_vec(rng: &mut common::Rng, n: usize, scale: f64) -> Vec<f64> {
    (0..n).map(|_| rng.unit() * scale).collect()
}

/// ‖got − want‖/‖want‖, computed on both divided by max|want| (so that 1e±300 neither
/// overflows nor underflows the norms).
fn err_real(got: &[f64], want: &[C]) -> f64 {
    let m = want
        .iter()
        .fold(0.0f64, |m, z| m.max(z.re.abs()).max(z.im.abs()));
    let m = if m > 0.0 { m } else { 1.0 };
    let e: f64 = got
        .iter()
        .zip(want)
        .map(|(g, w)| ((C::new(*g, 0.0) - w) / m).norm_sqr())
        .sum();
    let w = norm(&want.iter().map(|z| z / m).collect::<Vec<_>>());
    if w == 0.0 {
        e.sqrt()
    } else {
        e.sqrt() / w
    }
}

/// The exact (double-double) Φx, Φᵀx of a real operator on real x.
fn reference(row: &[f64], lam: f64, x: &[f64], op: Op) -> Vec<C> {
    let n = row.len();
    let (rc, lc) = (to_c(row), C::new(lam, 0.0));
    let idx: Vec<usize> = (0..n).collect();
    match op {
        Op::Plain => apply_dd(&rc, lc, &to_c(x), &idx),
        _ => {
            // Φᵀx = J·Φ·(Jx).
            let mut xr = x.to_vec();
            xr.reverse();
            let mut y = apply_dd(&rc, lc, &to_c(&xr), &idx);
            y.reverse();
            y
        }
    }
}

/// One operator: Φx, Φᵀx, Φᴴx of the real path against the reference and the complex path,
/// one vector and a batch of three.
fn check(row: &[f64], lam: f64, x: &[f64], what: &str) {
    let n = row.len();
    let op = LambdaCirculant::new(to_c(row), C::new(lam, 0.0)).unwrap();
    assert!(op.is_real());
    for which in [Op::Plain, Op::Transpose, Op::Adjoint] {
        let y = op.apply(x, which).unwrap();
        let want = reference(row, lam, x, which);
        let e = err_real(&y, &want);
        assert!(
            e <= TOL,
            "{what}: n={n} λ={lam} {which:?} method={:?} err={e:e}",
            op.method()
        );
        let yc = op.apply(&to_c(x), which).unwrap();
        let re: Vec<f64> = yc.iter().map(|z| z.re).collect();
        let d = err_real(&re, &want);
        assert!(d <= TOL, "complex path: n={n} λ={lam} err={d:e}");
        assert!(y.iter().all(|v| v.is_finite()), "{what}: n={n} λ={lam}");
    }
    // A batch of three: each vector as alone (bit for bit: the same kernel on each).
    let mut xs = x.to_vec();
    xs.extend(x.iter().map(|v| -2.0 * v));
    xs.extend_from_slice(x);
    let ys = op.apply(&xs, Op::Plain).unwrap();
    let y = op.apply(x, Op::Plain).unwrap();
    assert_eq!(ys[..n], y[..], "n={n} λ={lam}");
    assert_eq!(ys[2 * n..], y[..], "n={n} λ={lam}");
    // With the caller's scratch: the same values.
    let mut s = vec![C::new(0.0, 0.0); op.scratch_len::<f64>().unwrap()];
    let mut yw = vec![0.0; 3 * n];
    op.apply_with_scratch(&xs, &mut yw, &mut s, Op::Plain)
        .unwrap();
    assert_eq!(yw, ys);
}

/// Sizes 1…300: all up to 70 (direct sums, odd, even, primes), then powers of two, 7-smooth
/// even and odd sizes (the diagonal, split and fallback convolution forms) and primes.
fn sizes() -> Vec<usize> {
    let mut v: Vec<usize> = (1..=70).collect();
    v.extend([
        72, 81, 96, 97, 100, 105, 127, 128, 131, 135, 189, 210, 243, 256, 257, 263, 264, 265, 300,
    ]);
    v
}

#[test]
fn real_products_match_the_exact_ones() {
    let mut rng = common::Rng(21);
    for n in sizes() {
        for lam in real_lambdas() {
            let row = real_vec(&mut rng, n, 1.0);
            let x = real_vec(&mut rng, n, 1.0);
            check(&row, lam, &x, "unit");
        }
    }
}

/// Entries and inputs of 1e±150 (the operator's internal 2^−exp scaling), and inputs of
/// 1e280, 1e-300 (the slow path that rescales x; 1e280 keeps λ = 1e12 products finite).
#[test]
fn extreme_entries_and_inputs() {
    let mut rng = common::Rng(7);
    for n in [1, 5, 17, 33, 64, 100, 128, 135, 257, 300] {
        for lam in real_lambdas() {
            for (rs, xs) in [
                (1e150, 1.0),
                (1e-150, 1.0),
                (1.0, 1e280),
                (1.0, 1e-300),
                (1e150, 1e-150),
                (1e-150, 1e150),
            ] {
                let row = real_vec(&mut rng, n, rs);
                let x = real_vec(&mut rng, n, xs);
                check(&row, lam, &x, &format!("row {rs:e} x {xs:e}"));
            }
        }
    }
}

/// Large sizes (sampled reference): the powers of two of the benchmarks' kinds and a
/// non-smooth N, for λ = 1, −1, 1e-6 (split kernel), 3 (the scaled CRT form: D by period
/// N/4), −7 (the scaled skew form: D by period N/2) and 1e12.
#[test]
fn large_sizes() {
    let mut rng = common::Rng(3);
    for n in [1 << 12, 1 << 16, 65_537, 3 * 5 * 7 * 64] {
        for lam in [1.0, -1.0, 1e-6, 3.0, -7.0, 1e12] {
            let row = real_vec(&mut rng, n, 1.0);
            let x = real_vec(&mut rng, n, 1.0);
            let op = LambdaCirculant::new(to_c(&row), C::new(lam, 0.0)).unwrap();
            for which in [Op::Plain, Op::Transpose] {
                let y = op.apply(&x, which).unwrap();
                let yc = op.apply(&to_c(&x), which).unwrap();
                // Sampled rows against the double-double reference, and the whole vector
                // against the complex path (within both tolerances).
                let idx: Vec<usize> = (0..8)
                    .chain(n - 8..n)
                    .chain((0..64).map(|i| (i * 7919 + 13) % n))
                    .collect();
                let (xin, map): (Vec<f64>, Box<dyn Fn(usize) -> usize>) = match which {
                    Op::Plain => (x.clone(), Box::new(|j| j)),
                    _ => (
                        x.iter().rev().copied().collect(),
                        Box::new(move |j| n - 1 - j),
                    ),
                };
                let ridx: Vec<usize> = idx.iter().map(|&j| map(j)).collect();
                let want = apply_dd(&to_c(&row), C::new(lam, 0.0), &to_c(&xin), &ridx);
                let yc_norm = norm(&yc);
                let yr = to_c(&y);
                let e = rel_err_sampled(&yr, &want, &idx, yc_norm);
                assert!(e <= TOL, "n={n} λ={lam} {which:?} err={e:e}");
                let re: Vec<f64> = yc.iter().map(|z| z.re).collect();
                let d = err_real(&y, &to_c(&re));
                assert!(d <= 2.0 * TOL, "n={n} λ={lam} vs complex {d:e}");
            }
        }
    }
}

#[test]
fn errors_name_the_problem() {
    let c = |re: f64, im: f64| C::new(re, im);
    let op =
        LambdaCirculant::new(vec![c(1.0, 0.0), c(2.0, 0.5), c(3.0, 0.0)], c(2.0, 0.0)).unwrap();
    assert!(!op.is_real());
    match op.apply(&[1.0, 2.0, 3.0], Op::Plain) {
        Err(Error::InvalidArgument(m)) => {
            assert!(m.contains("first row entry 1"), "{m}");
            assert!(
                m.contains("products on real vectors need a real operator"),
                "{m}"
            );
        }
        r => panic!("{r:?}"),
    }
    let op = LambdaCirculant::new(vec![c(1.0, 0.0); 4], c(0.0, 1.0)).unwrap();
    match op.apply(&[1.0; 4], Op::Plain) {
        Err(Error::InvalidArgument(m)) => assert!(m.contains("lambda = 0+1i is complex"), "{m}"),
        r => panic!("{r:?}"),
    }
    assert!(op.scratch_len::<f64>().is_err());

    // −0.0 imaginary parts are real.
    let op = LambdaCirculant::new(vec![c(1.0, -0.0); 40], c(-1.0, -0.0)).unwrap();
    assert!(op.is_real());
    assert_eq!(
        op.apply(&[1.0; 41], Op::Plain),
        Err(Error::BatchShape { n: 40, len: 41 })
    );
    assert_eq!(
        op.apply::<f64>(&[], Op::Plain),
        Err(Error::BatchShape { n: 40, len: 0 })
    );
    let mut y = vec![0.0; 79];
    assert_eq!(
        op.apply_into(&[1.0; 80], &mut y, Op::Plain),
        Err(Error::LengthMismatch {
            expected: 80,
            actual: 79
        })
    );
    let mut x = vec![1.0; 80];
    x[57] = f64::NAN;
    let mut y = vec![0.0; 80];
    assert_eq!(
        op.apply_into(&x, &mut y, Op::Transpose),
        Err(Error::NonFinite {
            what: "x",
            index: 57
        })
    );
    x[57] = f64::INFINITY;
    assert_eq!(
        op.apply(&x, Op::Plain),
        Err(Error::NonFinite {
            what: "x",
            index: 57
        })
    );
    let mut s = vec![C::new(0.0, 0.0); op.scratch_len::<f64>().unwrap() - 1];
    let x = vec![1.0; 40];
    let mut y = vec![0.0; 40];
    assert!(matches!(
        op.apply_with_scratch(&x, &mut y, &mut s, Op::Transpose),
        Err(Error::LengthMismatch { .. })
    ));
}

/// Overflow: components whose exact value exceeds f64::MAX are ±∞, the others finite (to
/// the normwise error ε·‖Φ‖‖x‖ = 1e300·1e10·ε) and never NaN (as the complex products).
#[test]
fn overflow_is_infinite_not_nan() {
    for n in [8, 64, 100, 128] {
        for lam in [1.0, -1.0, 1e-6, 3.0] {
            let row: Vec<f64> = (0..n).map(|k| if k == 0 { 1e300 } else { 0.0 }).collect();
            let op = LambdaCirculant::new(to_c(&row), C::new(lam, 0.0)).unwrap();
            let mut x = vec![1.0; n];
            x[3] = 1e10;
            let y = op.apply(&x, Op::Plain).unwrap();
            assert!(y.iter().all(|v| !v.is_nan()), "n={n} λ={lam}");
            assert_eq!(y[3], f64::INFINITY, "n={n} λ={lam}");
            assert!((y[0] - 1e300).abs() <= 1e297, "n={n} λ={lam} {}", y[0]);
        }
    }
}

/// A large batch runs on the rayon pool: the same values as one at a time.
#[test]
fn parallel_batches() {
    let n = 256;
    let mut rng = common::Rng(5);
    let row = real_vec(&mut rng, n, 1.0);
    for lam in [1.0, -1.0, 1e-6] {
        let op = LambdaCirculant::new(to_c(&row), C::new(lam, 0.0)).unwrap();
        let x = real_vec(&mut rng, n * 300, 1.0);
        let y = op.apply(&x, Op::Transpose).unwrap();
        for (xi, yi) in x.chunks(n).zip(y.chunks(n)) {
            assert_eq!(op.apply(xi, Op::Transpose).unwrap(), yi);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Random sizes, λ and data: the real path within 1e-13 of the exact product.
    #[test]
    fn real_products_proptest(
        n in 1usize..300,
        li in 0usize..14,
        seed in any::<u64>(),
        ex in -150i32..150,
    ) {
        let lam = real_lambdas()[li];
        let mut rng = common::Rng(seed);
        let row = real_vec(&mut rng, n, 10f64.powi(ex));
        let x = real_vec(&mut rng, n, 1.0);
        check(&row, lam, &x, "proptest");
    }
}
