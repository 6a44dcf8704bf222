//! Multilevel λ-circulants against dense references: the definition entry by entry, the
//! Kronecker product for separable generators, 1-D's `LambdaCirculant` for d = 1.
//!
//! Tolerances: products are compared normwise, ‖y − y_ref‖ ≤ 1e-13·‖Φ‖₂‖x‖ (the contract;
//! the dense reference itself errs by ≤ N·ε·‖Φ‖‖x‖ ≤ 6e-15 at N ≤ 27); eigenvalues relative
//! to max|μ| with 1e-13 (the reference sum errs by ≤ N·ε·max|m|·Π max(1,|γ|)^{n−1}); solves by
//! the contract's backward error 3·N·ε; algebra results relative to the dense product's
//! scale ‖A‖‖B‖ with 1e-12 (1-D's algebra contract).

use crate::common::*;
use lambdacirc::multilevel::MultilevelCirculant;
use lambdacirc::{Error, LambdaCirculant, Op, Singular, SolveOptions};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// Φ[j,k] from the definition, multi-indices in C order.
pub fn dense(m: &[C], shape: &[usize], lams: &[C]) -> DMatrix<C> {
    let n: usize = shape.iter().product();
    let unflat = |mut f: usize| {
        let mut idx = vec![0; shape.len()];
        for l in (0..shape.len()).rev() {
            idx[l] = f % shape[l];
            f /= shape[l];
        }
        idx
    };
    DMatrix::from_fn(n, n, |j, k| {
        let (jj, kk) = (unflat(j), unflat(k));
        let mut flat = 0;
        let mut f = C::new(1.0, 0.0);
        for l in 0..shape.len() {
            flat = flat * shape[l] + (kk[l] + shape[l] - jj[l]) % shape[l];
            if kk[l] < jj[l] {
                f *= lams[l];
            }
        }
        m[flat] * f
    })
}

fn spectral_norm(a: &DMatrix<C>) -> f64 {
    a.clone().svd(false, false).singular_values.max()
}

fn dense_op(a: &DMatrix<C>, op: Op) -> DMatrix<C> {
    match op {
        Op::Plain => a.clone(),
        Op::Transpose => a.transpose(),
        Op::Adjoint => a.adjoint(),
    }
}

const OPS: [Op; 3] = [Op::Plain, Op::Transpose, Op::Adjoint];

/// The λ classes of the contract: 1, −1, i, 0, tiny, huge, e^{0.3i}, 1e-8, a generic one.
fn lambda_classes() -> Vec<C> {
    vec![
        C::new(1.0, 0.0),
        C::new(-1.0, 0.0),
        C::new(0.0, 1.0),
        C::new(0.0, 0.0),
        C::new(1e-300, 0.0),
        C::new(1e8, 0.0),
        C::from_polar(1.0, 0.3),
        C::new(1e-8, 0.0),
        C::new(0.3, -2.5),
    ]
}

fn shape_strategy() -> impl Strategy<Value = Vec<usize>> {
    prop_oneof![
        (1usize..5, 1usize..5).prop_map(|(a, b)| vec![a, b]),
        Just(vec![2, 3, 4]),
        (1usize..4, 1usize..4, 1usize..4).prop_map(|(a, b, c)| vec![a, b, c]),
        (1usize..20).prop_map(|a| vec![a]),
        (5usize..12, 5usize..12).prop_map(|(a, b)| vec![a, b]),
    ]
}

/// The worst normwise error of Φx, Φᵀx, Φᴴx against the dense matrix.
fn product_error(m: &[C], shape: &[usize], lams: &[C], seed: u64) -> f64 {
    let n: usize = shape.iter().product();
    let phi = MultilevelCirculant::new(m.to_vec(), shape.to_vec(), lams.to_vec()).unwrap();
    let a = dense(m, shape, lams);
    let nrm = spectral_norm(&a);
    let mut rng = Rng(seed);
    let x = rng.vec(n);
    let mut worst: f64 = 0.0;
    for op in OPS {
        let y = phi.apply(&x, op).unwrap();
        let want = dense_op(&a, op) * DVector::from_column_slice(&x);
        let err: f64 = y
            .iter()
            .zip(want.iter())
            .map(|(a, b)| (a - b).norm_sqr())
            .sum::<f64>()
            .sqrt();
        if nrm > 0.0 {
            worst = worst.max(err / (nrm * norm(&x)));
        } else {
            assert_eq!(err, 0.0);
        }
    }
    worst
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Products of every Op against the dense definition, λ_l from every class mixed
    /// across levels.
    #[test]
    fn products_match_dense(shape in shape_strategy(), li in proptest::collection::vec(0usize..9, 3), seed in any::<u64>()) {
        let classes = lambda_classes();
        let lams: Vec<C> = (0..shape.len()).map(|l| classes[li[l]]).collect();
        let n: usize = shape.iter().product();
        let m = Rng(seed ^ 0x55).vec(n);
        let err = product_error(&m, &shape, &lams, seed);
        prop_assert!(err <= 1e-13, "shape {shape:?} lambdas {lams:?}: {err:e}");
    }
}

/// The worst product error over every pair of λ classes on two levels (and a third level
/// from the classes), against the contract's 1e-13; the worst per class (over the pairs
/// that hold it) is printed for docs/multilevel.md.
#[test]
fn every_lambda_class_on_every_level() {
    let classes = lambda_classes();
    let mut per_class = vec![0.0f64; classes.len()];
    for shape in [vec![5usize, 7], vec![3, 4, 5], vec![11, 6]] {
        let n: usize = shape.iter().product();
        let m = Rng(n as u64).vec(n);
        for (ia, a) in classes.iter().enumerate() {
            for (ib, b) in classes.iter().enumerate() {
                let lams: Vec<C> = match shape.len() {
                    2 => vec![*a, *b],
                    _ => vec![*a, *b, classes[(n + 3) % classes.len()]],
                };
                let err = product_error(&m, &shape, &lams, 7);
                assert!(err <= 1e-13, "{shape:?} {lams:?}: {err:e}");
                per_class[ia] = per_class[ia].max(err);
                per_class[ib] = per_class[ib].max(err);
            }
        }
    }
    for (c, e) in classes.iter().zip(&per_class) {
        println!("multilevel products, lambda_l = {c:.1e}: worst normwise error {e:.1e}");
    }
}

/// d = 1 is 1-D's λ-circulant (row convention), entry by entry and product by product.
#[test]
fn one_level_is_lambda_circulant() {
    for lam in lambda_classes() {
        for n in [1usize, 2, 5, 17, 40] {
            let m = Rng(n as u64).vec(n);
            let phi = MultilevelCirculant::new(m.clone(), vec![n], vec![lam]).unwrap();
            let one = LambdaCirculant::new(m.clone(), lam).unwrap();
            assert_eq!(phi.try_to_dense().unwrap(), one.to_dense());
            let x = Rng(3).vec(n);
            let scale = spectral_norm(&one.to_dense()) * norm(&x);
            for op in OPS {
                let (a, b) = (phi.apply(&x, op).unwrap(), one.apply(&x, op).unwrap());
                let err = norm(&a.iter().zip(&b).map(|(a, b)| a - b).collect::<Vec<_>>());
                assert!(err <= 1e-13 * scale, "n {n} λ {lam}: {err:e}");
            }
            let (mu, mu1) = (phi.eigenvalues(), one.eigenvalues());
            let big = mu1.iter().map(|z| z.norm()).fold(0.0, f64::max);
            for (a, b) in mu.iter().zip(mu1) {
                assert!((a - b).norm() <= 1e-13 * big, "n {n} λ {lam}");
            }
        }
    }
}

/// A separable generator a ⊗ b ⊗ c gives the Kronecker product of the 1-D λ-circulants.
#[test]
fn separable_is_kronecker() {
    let shape = [3usize, 4, 2];
    let lams = [C::new(0.5, 0.5), C::new(-1.0, 0.0), C::new(1e3, 0.0)];
    let parts: Vec<Vec<C>> = shape.iter().map(|&n| Rng(n as u64 + 9).vec(n)).collect();
    let mut m = Vec::new();
    for a in &parts[0] {
        for b in &parts[1] {
            for c in &parts[2] {
                m.push(a * b * c);
            }
        }
    }
    let ones: Vec<DMatrix<C>> = parts
        .iter()
        .zip(lams)
        .map(|(p, l)| LambdaCirculant::new(p.clone(), l).unwrap().to_dense())
        .collect();
    let k = ones[0].kronecker(&ones[1]).kronecker(&ones[2]);
    let phi = MultilevelCirculant::new(m, shape.to_vec(), lams.to_vec()).unwrap();
    let d = phi.try_to_dense().unwrap();
    let scale = k.iter().map(|z| z.norm()).fold(0.0, f64::max);
    assert!((d - &k).iter().all(|z| z.norm() <= 1e-15 * scale));
}

/// The eigenvalues against their defining sum, and Φv = μv for the eigenvectors
/// v = ⊗ (z_l^k) of two modes.
#[test]
fn eigenvalues_match_definition() {
    use std::f64::consts::PI;
    for lams in [
        vec![C::new(1.0, 0.0), C::new(1.0, 0.0)],
        vec![C::new(-1.0, 0.0), C::new(0.0, 1.0)],
        vec![C::new(1e8, 0.0), C::new(0.0, 0.0)],
        vec![C::new(1e-300, 0.0), C::new(0.3, -2.5)],
    ] {
        let shape = [4usize, 5];
        let m = Rng(11).vec(20);
        let phi = MultilevelCirculant::new(m.clone(), shape.to_vec(), lams.clone()).unwrap();
        let mu = phi.eigenvalues();
        let z = |l: usize, i: usize| {
            lambdacirc::spectrum::principal_root(lams[l], shape[l])
                * C::from_polar(1.0, -2.0 * PI * i as f64 / shape[l] as f64)
        };
        let mut want = vec![C::new(0.0, 0.0); 20];
        for (a, w) in want.iter_mut().enumerate() {
            let (l0, l1) = (a / 5, a % 5);
            for k0 in 0..4 {
                for k1 in 0..5 {
                    *w += m[k0 * 5 + k1] * z(0, l0).powu(k0 as u32) * z(1, l1).powu(k1 as u32);
                }
            }
        }
        let big = want.iter().map(|z| z.norm()).fold(0.0, f64::max);
        for (a, b) in mu.iter().zip(&want) {
            assert!((a - b).norm() <= 1e-13 * big, "{lams:?}: {a} vs {b}");
        }
    }
}

/// Backward error of solves at every λ class pair, a diagonally dominant generator.
#[test]
fn solves_are_backward_stable() {
    let classes = lambda_classes();
    for shape in [vec![4usize, 5], vec![2, 3, 4], vec![9, 8]] {
        let n: usize = shape.iter().product();
        let mut m = Rng(n as u64 + 1).vec(n);
        m[0] = C::new(3.0 * n as f64, 1.0);
        let mut worst: f64 = 0.0;
        for a in &classes {
            for b in &classes {
                let mut lams = vec![*a, *b];
                if shape.len() == 3 {
                    lams.push(C::new(-1.0, 0.0));
                }
                // Huge λ_l make the wrapped part dominant; keep the operator well
                // conditioned by scaling the diagonal with the largest entry.
                let big = lams.iter().map(|l| l.norm()).fold(1.0, f64::max);
                let mut mm = m.clone();
                mm[0] *= big;
                let phi =
                    MultilevelCirculant::new(mm.clone(), shape.clone(), lams.clone()).unwrap();
                let bvec = Rng(5).vec(n);
                let x = match phi.solve(&bvec) {
                    Ok(x) => x,
                    Err(e) => panic!("{shape:?} {lams:?}: {e}"),
                };
                let ad = dense(&mm, &shape, &lams);
                let r = &ad * DVector::from_column_slice(&x) - DVector::from_column_slice(&bvec);
                let eta = r.norm() / (spectral_norm(&ad) * norm(&x));
                assert!(
                    eta <= 3.0 * n as f64 * f64::EPSILON,
                    "{shape:?} {lams:?}: {eta:e}"
                );
                worst = worst.max(eta);
            }
        }
        println!("multilevel solve {shape:?}: worst backward error {worst:e}");
    }
}

/// A singular operator is Error::Singular; with LeastSquares and |λ_l| = 1 the modal
/// solution is the minimum-norm least-squares one (the dense pseudo-inverse's).
#[test]
fn singular_solves() {
    let shape = vec![3usize, 4];
    // m = e_0 − e_1 along the last level: the all-ones vector is in the null space.
    let mut m = vec![C::new(0.0, 0.0); 12];
    m[0] = C::new(1.0, 0.0);
    m[1] = C::new(-1.0, 0.0);
    let lams = vec![C::new(-1.0, 0.0), C::new(1.0, 0.0)];
    let phi = MultilevelCirculant::new(m.clone(), shape.clone(), lams.clone()).unwrap();
    assert!(phi.is_singular());
    let b = Rng(2).vec(12);
    assert!(matches!(phi.solve(&b), Err(Error::Singular { .. })));
    let opts = SolveOptions {
        singular: Singular::LeastSquares,
        rtol: None,
    };
    let x = phi.solve_with(&b, opts).unwrap();
    let pinv = dense(&m, &shape, &lams).pseudo_inverse(1e-12).unwrap();
    let want = pinv * DVector::from_column_slice(&b);
    let err = norm(
        &x.iter()
            .zip(want.iter())
            .map(|(a, b)| a - b)
            .collect::<Vec<_>>(),
    );
    assert!(err <= 1e-12 * norm(&b), "{err:e}");
    // With λ_l = 0 there is no modal decomposition.
    let z = MultilevelCirculant::new(m, shape, vec![C::new(0.0, 0.0), C::new(1.0, 0.0)]).unwrap();
    assert!(matches!(
        z.solve_with(&b, opts),
        Err(Error::InvalidArgument(_))
    ));
}

fn max_diff(a: &DMatrix<C>, b: &DMatrix<C>) -> f64 {
    (a - b).iter().map(|z| z.norm()).fold(0.0, f64::max)
}

fn max_abs(a: &DMatrix<C>) -> f64 {
    a.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// Products, sums, scalar multiples, powers, inverses, transposes and adjoints against
/// the dense matrices.
#[test]
fn algebra_matches_dense() {
    for lams in [
        vec![C::new(1.0, 0.0), C::new(-1.0, 0.0)],
        vec![C::new(0.0, 1.0), C::new(0.0, 0.0)],
        vec![C::new(1e8, 0.0), C::new(1e-8, 0.0)],
        vec![C::new(0.3, -2.5), C::from_polar(1.0, 0.3)],
    ] {
        let shape = vec![3usize, 5];
        let mut ma = Rng(1).vec(15);
        ma[0] = C::new(20.0, 0.0);
        let mb = Rng(2).vec(15);
        let a = MultilevelCirculant::new(ma.clone(), shape.clone(), lams.clone()).unwrap();
        let b = MultilevelCirculant::new(mb.clone(), shape.clone(), lams.clone()).unwrap();
        let (da, db) = (dense(&ma, &shape, &lams), dense(&mb, &shape, &lams));
        let scale = max_abs(&da) * max_abs(&db) * 15.0;
        let p = a.product(&b).unwrap().try_to_dense().unwrap();
        assert!(
            max_diff(&p, &(&da * &db)) <= 1e-12 * scale,
            "{lams:?} product"
        );
        let s = a.sum(&b).unwrap().try_to_dense().unwrap();
        assert!(max_diff(&s, &(&da + &db)) <= 1e-15 * scale);
        let d = a.difference(&b).unwrap().try_to_dense().unwrap();
        assert!(max_diff(&d, &(&da - &db)) <= 1e-15 * scale);
        let k = C::new(0.5, -2.0);
        let sc = a.scale(k).unwrap().try_to_dense().unwrap();
        assert!(max_diff(&sc, &(&da * k)) <= 1e-15 * max_abs(&da) * 3.0);
        let p3 = a.powi(3).unwrap().try_to_dense().unwrap();
        let d3 = &da * &da * &da;
        assert!(
            max_diff(&p3, &d3) <= 1e-12 * max_abs(&da).powi(3) * 225.0,
            "{lams:?} cube"
        );
        assert_eq!(
            a.powi(0).unwrap().try_to_dense().unwrap(),
            DMatrix::identity(15, 15)
        );
        let inv = a.inverse().unwrap().try_to_dense().unwrap();
        let id = &inv * &da;
        assert!(
            max_diff(&id, &DMatrix::identity(15, 15))
                <= 1e-12 * max_abs(&inv) * max_abs(&da) * 15.0,
            "{lams:?} inverse"
        );
        assert_eq!(
            a.powi(-1).unwrap().generator(),
            a.inverse().unwrap().generator()
        );
        if !lams.contains(&C::new(0.0, 0.0)) {
            let t = a.transpose().unwrap().try_to_dense().unwrap();
            assert!(max_diff(&t, &da.transpose()) <= 1e-15 * max_abs(&da));
            let h = a.adjoint().unwrap().try_to_dense().unwrap();
            assert!(max_diff(&h, &da.adjoint()) <= 1e-15 * max_abs(&da));
            let col: Vec<C> = ma.clone();
            let psi =
                MultilevelCirculant::from_first_column(col.clone(), shape.clone(), lams.clone())
                    .unwrap()
                    .try_to_dense()
                    .unwrap();
            let first_col: Vec<C> = psi.column(0).iter().copied().collect();
            let e = norm(
                &first_col
                    .iter()
                    .zip(&col)
                    .map(|(a, b)| a - b)
                    .collect::<Vec<_>>(),
            );
            assert!(e <= 1e-15 * norm(&col));
        } else {
            assert!(matches!(a.transpose(), Err(Error::InvalidArgument(_))));
            assert!(matches!(
                MultilevelCirculant::from_first_column(ma.clone(), shape.clone(), lams.clone()),
                Err(Error::InvalidArgument(_))
            ));
        }
    }
}

/// Every bad input is a clear error, never a panic.
#[test]
fn bad_inputs_are_errors() {
    let c1 = C::new(1.0, 0.0);
    let m = vec![c1; 6];
    let e = MultilevelCirculant::new(m.clone(), vec![], vec![]).unwrap_err();
    assert!(e.to_string().contains("d = 0"), "{e}");
    let e = MultilevelCirculant::new(m.clone(), vec![2, 0, 3], vec![c1; 3]).unwrap_err();
    assert!(e.to_string().contains("level 1"), "{e}");
    let e = MultilevelCirculant::new(m.clone(), vec![2, 4], vec![c1; 2]).unwrap_err();
    assert_eq!(
        e,
        Error::LengthMismatch {
            expected: 8,
            actual: 6
        }
    );
    let e = MultilevelCirculant::new(m.clone(), vec![2, 3], vec![c1; 3]).unwrap_err();
    assert!(e.to_string().contains("needs 2 factors"), "{e}");
    let e = MultilevelCirculant::new(m.clone(), vec![usize::MAX, 2, 2], vec![c1; 3]).unwrap_err();
    assert!(matches!(e, Error::TooLarge { .. }), "{e}");
    let e = MultilevelCirculant::new(m.clone(), vec![1 << 40, 1 << 40], vec![c1; 2]).unwrap_err();
    assert!(matches!(e, Error::TooLarge { .. }), "{e}");
    let mut bad = m.clone();
    bad[4] = C::new(f64::NAN, 0.0);
    let e = MultilevelCirculant::new(bad, vec![2, 3], vec![c1; 2]).unwrap_err();
    assert_eq!(
        e,
        Error::NonFinite {
            what: "generator",
            index: 4
        }
    );
    let e = MultilevelCirculant::new(m.clone(), vec![2, 3], vec![c1, C::new(f64::INFINITY, 0.0)])
        .unwrap_err();
    assert_eq!(
        e,
        Error::NonFinite {
            what: "lambdas",
            index: 1
        }
    );
    let phi = MultilevelCirculant::new(m.clone(), vec![2, 3], vec![c1; 2]).unwrap();
    assert_eq!(
        phi.apply(&m[..5], Op::Plain).unwrap_err(),
        Error::BatchShape { n: 6, len: 5 }
    );
    let mut x = m.clone();
    x[2] = C::new(0.0, f64::NAN);
    assert_eq!(
        phi.apply(&x, Op::Adjoint).unwrap_err(),
        Error::NonFinite {
            what: "x",
            index: 2
        }
    );
    assert!(matches!(
        phi.solve(&m[..4]),
        Err(Error::LengthMismatch { .. })
    ));
    // The algebra needs one shape and one set of factors.
    let other = MultilevelCirculant::new(m.clone(), vec![3, 2], vec![c1; 2]).unwrap();
    let e = phi.product(&other).unwrap_err();
    assert!(e.to_string().contains("[2, 3] and [3, 2]"), "{e}");
    let other = MultilevelCirculant::new(m.clone(), vec![2, 3], vec![c1, -c1]).unwrap();
    assert!(matches!(phi.sum(&other), Err(Error::LambdaMismatch { .. })));
    // A real product of a complex operator.
    let cplx = MultilevelCirculant::new(m.clone(), vec![2, 3], vec![c1, C::new(0.0, 1.0)]).unwrap();
    assert!(matches!(
        cplx.apply(&[1.0f64; 6], Op::Plain),
        Err(Error::InvalidArgument(_))
    ));
    // A dense matrix that cannot be allocated.
    let big =
        MultilevelCirculant::new(vec![c1; 1 << 18], vec![1 << 9, 1 << 9], vec![c1; 2]).unwrap();
    assert!(matches!(big.try_to_dense(), Err(Error::TooLarge { .. })));
}

/// Batches map each vector; the real path equals the complex one on real data; entries
/// near the ends of the double range give no NaN.
#[test]
fn batches_real_data_and_range() {
    let shape = vec![4usize, 3];
    let m: Vec<C> = Rng(4).vec(12).iter().map(|z| C::new(z.re, 0.0)).collect();
    let lams = vec![C::new(-0.5, 0.0), C::new(1e8, 0.0)];
    let phi = MultilevelCirculant::new(m.clone(), shape.clone(), lams.clone()).unwrap();
    assert!(phi.is_real());
    let x = Rng(6).vec(24);
    let y = phi.apply(&x, Op::Transpose).unwrap();
    assert_eq!(y[..12], phi.apply(&x[..12], Op::Transpose).unwrap()[..]);
    assert_eq!(y[12..], phi.apply(&x[12..], Op::Transpose).unwrap()[..]);
    let xr: Vec<f64> = x.iter().map(|z| z.re).collect();
    let xc: Vec<C> = xr.iter().map(|&r| C::new(r, 0.0)).collect();
    for op in OPS {
        let yr = phi.apply(&xr, op).unwrap();
        let yc = phi.apply(&xc, op).unwrap();
        assert!(yr.iter().zip(&yc).all(|(a, b)| *a == b.re));
    }
    // Entries scaled by 2^±900 and inputs by 2^±600: the products scale exactly.
    for (em, ex) in [(900, 0), (-900, 0), (0, 600), (0, -600), (-500, -500)] {
        let s = |v: &[C], e: i32| v.iter().map(|z| z * 2f64.powi(e)).collect::<Vec<C>>();
        let big = MultilevelCirculant::new(s(&m, em), shape.clone(), lams.clone()).unwrap();
        let yb = big.apply(&s(&x[..12], ex), Op::Plain).unwrap();
        let y0 = phi.apply(&x[..12], Op::Plain).unwrap();
        let want = s(&y0, em + ex);
        let err = norm(&yb.iter().zip(&want).map(|(a, b)| a - b).collect::<Vec<_>>());
        assert!(err <= 1e-13 * norm(&want), "2^{em}, 2^{ex}: {err:e}");
    }
}

/// Solves beyond the dense fallback (N = 768 > 512), where the refinement and GMRES must
/// certify: the certificate's bound √N‖r‖/(‖Φ‖_F‖x‖) ≤ 3Nε (an upper bound of the backward
/// error, ‖Φ‖₂ ≥ ‖Φ‖_F/√N) is checked here with r from the accurate product and ‖Φ‖_F
/// summed entry by entry. Generators with a dominant diagonal and without one (random m,
/// where the refinement stagnates for some λ and GMRES certifies).
#[test]
fn large_solves_certify_without_dense_fallback() {
    let shape = vec![32usize, 24];
    let n = 768;
    let classes = lambda_classes();
    let mut worst: f64 = 0.0;
    let pairs = classes.iter().flat_map(|a| {
        [
            C::new(1.0, 0.0),
            C::new(0.0, 0.0),
            C::new(1e8, 0.0),
            C::new(0.0, 1.0),
        ]
        .map(|b| (*a, b))
    });
    for dominance in [1.0, 0.0] {
        for (a, b) in pairs.clone() {
            let lams = vec![a, b];
            let big = lams.iter().map(|l| l.norm()).fold(1.0, f64::max);
            let mut m = Rng(21).vec(n);
            m[0] = C::new(2.0 * n as f64 * big * dominance, 0.5);
            let phi = MultilevelCirculant::new(m.clone(), shape.clone(), lams.clone()).unwrap();
            let rhs = Rng(22).vec(n);
            let x = phi.solve(&rhs).unwrap_or_else(|e| panic!("{lams:?}: {e}"));
            let px = phi.apply(&x, Op::Plain).unwrap();
            let r: Vec<C> = rhs.iter().zip(&px).map(|(b, p)| b - p).collect();
            let mut f2 = 0.0;
            for (i, mi) in m.iter().enumerate() {
                let (e0, e1) = (i / 24, i % 24);
                let w0 = (32 - e0) as f64 + e0 as f64 * lams[0].norm_sqr();
                let w1 = (24 - e1) as f64 + e1 as f64 * lams[1].norm_sqr();
                f2 += mi.norm_sqr() * w0 * w1;
            }
            let eta = (n as f64).sqrt() * norm(&r) / (f2.sqrt() * norm(&x));
            assert!(eta <= 3.0 * n as f64 * f64::EPSILON, "{lams:?}: {eta:e}");
            worst = worst.max(eta);
        }
    }
    println!("multilevel solve (32, 24): worst certified backward-error bound {worst:e}");
}
