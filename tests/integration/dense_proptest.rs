//! Property tests against the dense nalgebra matrix over random N (1–300, primes included)
//! and λ (0, tiny, huge, negative, unit-modulus, complex).
//!
//! Tolerances: the dense product itself carries an error ≤ N·ε·‖Φ‖·‖x‖, so products are
//! compared normwise with 1e-13 (N ≤ 300: N·ε ≤ 7e-14); algebra results (first rows) with
//! 1e-12 relative to ‖A‖·‖B‖ (the algebra's contract); solves of well-conditioned Φ (diagonally
//! dominant, κ ≤ 10) with 1e-12.

use crate::common;
use crate::common::*;
use lambdacirc::{Error, LambdaCirculant, Op};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn lambda_strategy() -> impl Strategy<Value = C> {
    prop_oneof![
        Just(C::new(0.0, 0.0)),
        Just(C::new(1.0, 0.0)),
        Just(C::new(-1.0, 0.0)),
        (-12i32..=12, 0.0..std::f64::consts::TAU)
            .prop_map(|(e, a)| C::from_polar(10f64.powi(e), a)),
        (-12i32..=12).prop_map(|e| C::new(-(10f64.powi(e)), 0.0)),
        (0.0..std::f64::consts::TAU).prop_map(|a| C::from_polar(1.0, a)),
    ]
}

fn n_strategy() -> impl Strategy<Value = usize> {
    prop_oneof![
        1usize..=40,
        Just(97usize),
        Just(127usize),
        Just(257usize),
        41usize..=300
    ]
}

fn case() -> impl Strategy<Value = (usize, C, u64)> {
    (n_strategy(), lambda_strategy(), any::<u64>())
}

/// Diagonally dominant in the (1 + |λ|)-weighted sense, so κ(Φ) ≤ ~3 for every λ.
fn well_conditioned(rng: &mut common::Rng, n: usize, lam: C) -> LambdaCirculant {
    let scale = (0.3 / n as f64) / (1.0 + lam.norm());
    let mut row: Vec<C> = rng.vec(n).iter().map(|z| z * scale).collect();
    row[0] = C::new(1.0, 0.5);
    LambdaCirculant::new(row, lam).unwrap()
}

fn frob(a: &DMatrix<C>) -> f64 {
    a.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn products_match_dense((n, lam, seed) in case()) {
        let mut rng = Rng(seed);
        let op = LambdaCirculant::new(rng.vec(n), lam).unwrap();
        let x = rng.vec(n);
        let a = op.to_dense();
        let v = DVector::from_column_slice(&x);
        let want = &a * &v;
        prop_assert!(rel_err(&op.apply(&x, Op::Plain).unwrap(), want.as_slice()) <= 1e-13);
        let want_t = a.transpose() * &v;
        prop_assert!(rel_err(&op.apply(&x, Op::Transpose).unwrap(), want_t.as_slice()) <= 1e-13);
        let want_h = a.adjoint() * &v;
        prop_assert!(rel_err(&op.apply(&x, Op::Adjoint).unwrap(), want_h.as_slice()) <= 1e-13);
        // Batched products equal the single ones bit for bit.
        let xb: Vec<C> = x.iter().chain(x.iter().rev()).cloned().collect();
        let mut yb = vec![C::new(0.0, 0.0); 2 * n];
        op.apply_into(&xb, &mut yb, Op::Plain).unwrap();
        prop_assert_eq!(&yb[..n], &op.apply(&x, Op::Plain).unwrap()[..]);
        // apply (one vector or a batch) and apply_with_scratch (with scratch_len(), enough for
        // every op) give the same bits for every op.
        let mut s = vec![C::new(0.0, 0.0); op.scratch_len::<C>().unwrap()];
        for which in [Op::Plain, Op::Transpose, Op::Adjoint] {
            let single = op.apply(&x, which).unwrap();
            let batch = op.apply(&xb, which).unwrap();
            prop_assert_eq!(&batch[..n], &single[..]);
            prop_assert_eq!(&batch[n..], &op.apply(&xb[n..], which).unwrap()[..]);
            let mut y = vec![C::new(0.0, 0.0); n];
            op.apply_with_scratch(&x, &mut y, &mut s, which).unwrap();
            prop_assert_eq!(&y, &single);
            op.apply_with_scratch(&xb, &mut yb, &mut s, which).unwrap();
            prop_assert_eq!(&yb, &batch);
        }
    }

    #[test]
    fn algebra_matches_dense((n, lam, seed) in case()) {
        let mut rng = Rng(seed);
        let a = LambdaCirculant::new(rng.vec(n), lam).unwrap();
        let b = LambdaCirculant::new(rng.vec(n), lam).unwrap();
        let (da, db) = (a.to_dense(), b.to_dense());
        let p = a.product(&b).unwrap().to_dense();
        let want = &da * &db;
        prop_assert!(frob(&(&p - &want)) <= 1e-12 * frob(&da) * frob(&db));
        // They commute.
        let q = b.product(&a).unwrap().to_dense();
        prop_assert!(frob(&(&q - &want)) <= 1e-12 * frob(&da) * frob(&db));
        let s = a.sum(&b).unwrap().to_dense();
        prop_assert!(frob(&(&s - (&da + &db))) <= 1e-15 * (frob(&da) + frob(&db)));
        let c = C::new(0.3, -2.0);
        let sc = a.scale(c).unwrap().to_dense();
        prop_assert!(frob(&(&sc - &da * c)) <= 1e-15 * frob(&da) * c.norm());
    }

    /// The std::ops operators against the dense products, with the tolerances of
    /// `algebra_matches_dense`, and equal bit for bit to the named methods they stand for.
    #[test]
    fn operators_match_dense((n, lam, seed) in case()) {
        let mut rng = Rng(seed);
        let a = LambdaCirculant::new(rng.vec(n), lam).unwrap();
        let b = LambdaCirculant::new(rng.vec(n), lam).unwrap();
        let (da, db) = (a.to_dense(), b.to_dense());
        let scale = frob(&da) * frob(&db);
        let p = (&a * &b).unwrap();
        prop_assert!(frob(&(p.to_dense() - &da * &db)) <= 1e-12 * scale);
        prop_assert_eq!(p.first_row().to_vec(), a.product(&b).unwrap().first_row().to_vec());
        let s = (&a + &b).unwrap();
        prop_assert!(frob(&(s.to_dense() - (&da + &db))) <= 1e-15 * (frob(&da) + frob(&db)));
        prop_assert_eq!(s.first_row().to_vec(), a.sum(&b).unwrap().first_row().to_vec());
        let d = (&a - &b).unwrap();
        prop_assert!(frob(&(d.to_dense() - (&da - &db))) <= 1e-15 * (frob(&da) + frob(&db)));
        prop_assert_eq!(d.first_row().to_vec(), a.difference(&b).unwrap().first_row().to_vec());
        // Negation is exact.
        let neg = (-&a).unwrap();
        prop_assert_eq!(neg.to_dense(), -&da);
        prop_assert_eq!(neg.lambda(), lam);
        let c = C::new(0.3, -2.0);
        let sc = (&a * c).unwrap();
        prop_assert!(frob(&(sc.to_dense() - &da * c)) <= 1e-15 * frob(&da) * c.norm());
        prop_assert_eq!(sc.first_row().to_vec(), (c * &a).unwrap().first_row().to_vec());
        prop_assert_eq!(sc.first_row().to_vec(), a.scale(c).unwrap().first_row().to_vec());
        let q = (&a / c).unwrap();
        prop_assert!(frob(&(q.to_dense() - &da / c)) <= 1e-15 * frob(&da) / c.norm());
        prop_assert_eq!(q.first_row().to_vec(), a.div_scalar(c).unwrap().first_row().to_vec());
        // A compound expression: (a·b − a)·2 = a·(b − I)·2.
        let lhs = (&(&(&a * &b).unwrap() - &a).unwrap() * C::new(2.0, 0.0)).unwrap();
        let id = DMatrix::<C>::identity(n, n);
        let want = &da * (&db - &id) * C::new(2.0, 0.0);
        prop_assert!(frob(&(lhs.to_dense() - &want)) <= 1e-12 * 2.0 * frob(&da) * (frob(&db) + frob(&id)));
    }

    #[test]
    fn solve_well_conditioned((n, lam, seed) in case()) {
        let mut rng = Rng(seed);
        let op = well_conditioned(&mut rng, n, lam);
        let b = rng.vec(n);
        let x = op.solve(&b).unwrap();
        let a = op.to_dense();
        let want = a.lu().solve(&DVector::from_column_slice(&b)).unwrap();
        prop_assert!(rel_err(&x, want.as_slice()) <= 1e-12, "err {}", rel_err(&x, want.as_slice()));
    }

    #[test]
    fn inverse_and_powers((n, lam, seed) in (1usize..=60, lambda_strategy(), any::<u64>())) {
        let mut rng = Rng(seed);
        let op = well_conditioned(&mut rng, n, lam);
        let a = op.to_dense();
        let inv = op.inverse().unwrap().to_dense();
        let id = DMatrix::<C>::identity(n, n);
        prop_assert!(frob(&(&a * &inv - &id)) <= 1e-12 * (n as f64).sqrt());
        let p5 = op.powi(5).unwrap().to_dense();
        let want = &a * &a * &a * &a * &a;
        prop_assert!(frob(&(&p5 - &want)) <= 1e-12 * frob(&want).max(1.0));
        let m2 = op.powi(-2).unwrap().to_dense();
        prop_assert!(frob(&(&m2 * &a * &a - &id)) <= 1e-12 * (n as f64).sqrt());
    }
}

#[test]
fn errors_name_what_is_wrong() {
    let c = |re: f64| C::new(re, 0.0);
    assert_eq!(
        LambdaCirculant::new(vec![], c(1.0)).unwrap_err(),
        Error::Empty
    );
    assert_eq!(
        LambdaCirculant::new(vec![c(1.0), c(f64::NAN)], c(1.0)).unwrap_err(),
        Error::NonFinite {
            what: "first row",
            index: 1
        }
    );
    assert_eq!(
        LambdaCirculant::new(vec![c(1.0)], c(f64::INFINITY)).unwrap_err(),
        Error::NonFinite {
            what: "lambda",
            index: 0
        }
    );
    let op = LambdaCirculant::new(vec![c(1.0), c(2.0), c(3.0)], c(1.0)).unwrap();
    assert_eq!(
        op.apply(&[c(1.0)], Op::Plain).unwrap_err(),
        Error::BatchShape { n: 3, len: 1 }
    );
    // y of another length than x: both lengths named.
    assert_eq!(
        op.apply_into(&[c(1.0); 3], &mut [c(0.0); 6], Op::Plain)
            .unwrap_err(),
        Error::LengthMismatch {
            expected: 3,
            actual: 6
        }
    );
    assert_eq!(
        op.apply(&[c(1.0), c(f64::NAN), c(0.0)], Op::Plain)
            .unwrap_err(),
        Error::NonFinite {
            what: "x",
            index: 1
        }
    );
    let other = LambdaCirculant::new(vec![c(1.0), c(2.0), c(3.0)], c(-1.0)).unwrap();
    assert!(matches!(
        op.product(&other),
        Err(Error::LambdaMismatch { .. })
    ));
    let small = LambdaCirculant::new(vec![c(1.0), c(2.0)], c(1.0)).unwrap();
    assert_eq!(
        op.sum(&small).unwrap_err(),
        Error::SizeMismatch { left: 3, right: 2 }
    );
    // The operators report the same errors as the methods.
    for e in [&op * &small, &op + &small, &op - &small] {
        assert_eq!(e.unwrap_err(), Error::SizeMismatch { left: 3, right: 2 });
    }
    for e in [&op * &other, &op + &other, &op - &other] {
        assert!(matches!(e, Err(Error::LambdaMismatch { .. })));
    }
    assert!(matches!(&op / c(0.0), Err(Error::InvalidArgument(_))));
    assert!(matches!(
        &op * c(f64::NAN),
        Err(Error::NonFinite { what: "scalar", .. })
    ));
    let huge = LambdaCirculant::new(vec![c(f64::MAX), c(1.0), c(1.0)], c(1.0)).unwrap();
    assert!(matches!(&huge * c(4.0), Err(Error::Overflow { .. })));
    let mut buf = vec![c(0.0); 4];
    assert_eq!(
        op.apply_into(&[c(0.0); 4], &mut buf, Op::Plain)
            .unwrap_err(),
        Error::BatchShape { n: 3, len: 4 }
    );
    // Caller scratch shorter than the product needs: an error with both lengths.
    let mut y = [c(0.0); 3];
    let err = op
        .apply_with_scratch(&[c(1.0); 3], &mut y, &mut [], Op::Transpose)
        .unwrap_err();
    assert!(
        matches!(err, Error::LengthMismatch { actual: 0, .. }),
        "{err}"
    );
    // Zero vectors are an empty batch, as before.
    assert_eq!(op.apply::<C>(&[], Op::Plain).unwrap(), vec![]);
    // Every error displays its numbers.
    let msg = Error::LengthMismatch {
        expected: 3,
        actual: 1,
    }
    .to_string();
    assert!(msg.contains('3') && msg.contains('1'));
}

#[test]
fn singular_solve_and_lstsq() {
    use lambdacirc::{Singular, SolveOptions};
    // Continuous cyclic pursuit: Φ1 = 0, μ_0 = 0.
    let c = |re: f64| C::new(re, 0.0);
    let mut row = vec![c(0.0); 6];
    row[0] = c(-1.0);
    row[1] = c(1.0);
    let op = LambdaCirculant::new(row, c(1.0)).unwrap();
    let b: Vec<C> = (0..6).map(|k| C::new(k as f64, 1.0)).collect();
    assert!(matches!(op.solve(&b), Err(Error::Singular { mode: 0, .. })));
    let x = op
        .solve_with(
            &b,
            SolveOptions {
                singular: Singular::LeastSquares,
                rtol: None,
            },
        )
        .unwrap();
    // For λ = 1 the modal pseudo-inverse is the Moore–Penrose one: compare with nalgebra's.
    let a = op.to_dense();
    let pinv = a.clone().pseudo_inverse(1e-10).unwrap();
    let want = pinv * DVector::from_column_slice(&b);
    assert!(rel_err(&x, want.as_slice()) <= 1e-12);
}

#[test]
fn column_convention_is_the_transpose() {
    let mut rng = Rng(3);
    for lam in lambdas().into_iter().filter(|l| l.norm() != 0.0) {
        let c = rng.vec(11);
        let psi = LambdaCirculant::from_first_column(c.clone(), lam).unwrap();
        let phi = LambdaCirculant::new(c, lam).unwrap();
        let d = psi.to_dense() - phi.to_dense().transpose();
        let scale = frob(&phi.to_dense());
        assert!(frob(&d) <= 1e-15 * scale, "λ={lam}");
    }
    let zero = LambdaCirculant::from_first_column(vec![C::new(1.0, 0.0); 3], C::new(0.0, 0.0));
    assert!(matches!(zero, Err(Error::InvalidArgument(_))));
}

#[test]
fn transpose_and_adjoint_operators() {
    let mut rng = Rng(5);
    for lam in lambdas().into_iter().filter(|l| l.norm() != 0.0) {
        let phi = LambdaCirculant::new(rng.vec(9), lam).unwrap();
        let d = phi.to_dense();
        let scale = frob(&d);
        // Each entry of Φᵀ's stored form is λ·m_k rounded once, and 1/λ is rounded once, so
        // the dense forms agree to a few ulps of ‖Φ‖.
        let t = phi.transpose().unwrap();
        assert!(t.lambda() == C::new(1.0, 0.0) / lam);
        assert!(
            frob(&(t.to_dense() - d.transpose())) <= 4e-16 * scale,
            "Φᵀ, λ={lam}"
        );
        let h = phi.adjoint().unwrap();
        assert!(
            frob(&(h.to_dense() - d.adjoint())) <= 4e-16 * scale,
            "Φᴴ, λ={lam}"
        );
    }
    let c = |re: f64| C::new(re, 0.0);
    let zero = LambdaCirculant::new(vec![c(1.0), c(2.0), c(3.0)], c(0.0)).unwrap();
    for e in [zero.transpose().unwrap_err(), zero.adjoint().unwrap_err()] {
        assert!(
            matches!(&e, Error::InvalidArgument(m) if m.contains("apply(x, Op::")),
            "{e}"
        );
    }
    // 1/λ overflows for a subnormal λ; λ·m_k overflows for a huge λ.
    let tiny = LambdaCirculant::new(vec![c(1.0), c(2.0)], c(1e-310)).unwrap();
    assert!(matches!(tiny.transpose(), Err(Error::Overflow { .. })));
    let huge = LambdaCirculant::new(vec![c(1.0), c(1e300)], c(1e300)).unwrap();
    assert!(matches!(huge.transpose(), Err(Error::Overflow { .. })));
}

#[test]
fn dense_has_the_definition() {
    // Φ[j,k] = m_{(k−j) mod N} (k ≥ j), λ·m_{(k−j) mod N} (k < j).
    let row: Vec<C> = (0..4).map(|k| C::new(k as f64 + 1.0, 0.0)).collect();
    let lam = C::new(0.0, 2.0);
    let a = LambdaCirculant::new(row.clone(), lam).unwrap().to_dense();
    assert_eq!(a[(0, 3)], row[3]);
    assert_eq!(a[(1, 0)], lam * row[3]);
    assert_eq!(a[(3, 1)], lam * row[2]);
    assert_eq!(a[(2, 2)], row[0]);
}
