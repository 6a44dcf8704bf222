//! One operator shared by several threads gives bit-identical results to serial calls, plus
//! the accuracy and error-reporting checks of the optimised product kernels.

use crate::common::{apply_dd, dense_apply, lambdas, norm, rel_err, rel_err_sampled, Rng, C};
use lambdacirc::{Error, LambdaCirculant, Method, Op};

const SIZES: [usize; 4] = [17, 64, 1000, 4099];

fn sample_idx(n: usize) -> Vec<usize> {
    if n <= 1000 {
        (0..n).collect()
    } else {
        (0..n).step_by(n / 97).chain([n - 1]).collect()
    }
}

#[test]
fn products_are_accurate_for_every_lambda() {
    let mut rng = Rng(11);
    let mut extra = vec![
        C::new(1e-12, 0.0),
        C::new(1e12, 0.0),
        C::from_polar(0.5, std::f64::consts::FRAC_PI_4),
    ];
    extra.extend(lambdas());
    for n in SIZES {
        let row = rng.vec(n);
        let x = rng.vec(n);
        let idx = sample_idx(n);
        for &lam in &extra {
            let op = LambdaCirculant::new(row.clone(), lam).unwrap();
            let y = op.apply(&x, Op::Plain).unwrap();
            let want = apply_dd(&row, lam, &x, &idx);
            // ‖Φx‖ from the sampled exact components (all of them for n ≤ 1000).
            let want_norm = norm(&want) * (n as f64 / idx.len() as f64).sqrt();
            let e = rel_err_sampled(&y, &want, &idx, want_norm);
            assert!(
                e <= 1e-13,
                "N = {n}, λ = {lam}, {:?}: error {e:e}",
                op.method()
            );
            // The batched product is the same computation, row by row.
            let xb: Vec<C> = x.iter().chain(x.iter()).copied().collect();
            let mut yb = vec![C::new(0.0, 0.0); 2 * n];
            op.apply_into(&xb, &mut yb, Op::Plain).unwrap();
            assert_eq!(&yb[..n], &y[..]);
            assert_eq!(&yb[n..], &y[..]);
        }
    }
}

#[test]
fn transposes_and_adjoints_match_dense() {
    let mut rng = Rng(12);
    for n in [17usize, 64, 1000] {
        let row = rng.vec(n);
        let x = rng.vec(n);
        for lam in lambdas() {
            let op = LambdaCirculant::new(row.clone(), lam).unwrap();
            let a = op.to_dense();
            let v = nalgebra::DVector::from_column_slice(&x);
            let want_t = (a.transpose() * &v).as_slice().to_vec();
            let want_h = (a.adjoint() * &v).as_slice().to_vec();
            let et = rel_err(&op.apply(&x, Op::Transpose).unwrap(), &want_t);
            let eh = rel_err(&op.apply(&x, Op::Adjoint).unwrap(), &want_h);
            assert!(
                et <= 1e-13 && eh <= 1e-13,
                "N = {n}, λ = {lam}: {et:e} {eh:e}"
            );
            let e = rel_err(&op.apply(&x, Op::Plain).unwrap(), &dense_apply(&op, &x));
            assert!(e <= 1e-13, "N = {n}, λ = {lam}: {e:e}");
        }
    }
}

#[test]
fn non_finite_inputs_are_reported_with_their_index() {
    let mut rng = Rng(13);
    for (n, lam) in [
        (8usize, C::new(1.0, 0.0)),
        (64, C::new(1.0, 0.0)),
        (64, C::new(-1.0, 0.0)),
        (64, C::new(1e-8, 0.0)),
        (4099, C::new(1.0, 0.0)),
    ] {
        let op = LambdaCirculant::new(rng.vec(n), lam).unwrap();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in [0, n / 2, n - 1] {
                let mut x = rng.vec(n);
                x[at] = C::new(0.5, bad);
                let mut y = vec![C::new(0.0, 0.0); n];
                let r = op.apply_into(&x, &mut y, Op::Plain);
                assert!(
                    matches!(r, Err(Error::NonFinite { what: "x", index }) if index == at),
                    "N = {n}, λ = {lam}, {:?}: {r:?}",
                    op.method()
                );
                for r in [
                    op.apply(&x, Op::Transpose).map(|_| ()),
                    op.apply(&x, Op::Adjoint).map(|_| ()),
                ] {
                    assert!(matches!(r, Err(Error::NonFinite { index, .. }) if index == at));
                }
                // In a batch the index is the flat one.
                let mut xb = rng.vec(3 * n);
                xb[n + at] = C::new(bad, 0.0);
                let mut yb = vec![C::new(0.0, 0.0); 3 * n];
                let r = op.apply_into(&xb, &mut yb, Op::Plain);
                assert!(matches!(r, Err(Error::NonFinite { index, .. }) if index == n + at));
            }
        }
        // Finite inputs whose product overflows are not an error.
        let x = vec![C::new(1e308, 1e308); n];
        assert!(op.apply(&x, Op::Plain).is_ok());
    }
}

#[test]
fn shared_operator_is_bit_identical_to_serial() {
    let mut rng = Rng(14);
    for (n, lam) in [
        (12usize, C::new(0.3, 0.1)),
        (64, C::new(1.0, 0.0)),
        (1024, C::new(-1.0, 0.0)),
        (4099, C::new(1e-8, 0.0)),
        (16384, C::new(0.0, 1.0)),    // the radix-4 form (scaled)
        (1 << 15, C::new(1.0, 0.0)),  // tfhe-fft's unordered pair
        (1 << 18, C::new(-1.0, 0.0)), // the radix-4 form
        (3 << 16, C::new(-1.0, 0.0)), // the factored form
    ] {
        let op = LambdaCirculant::new(rng.vec(n), lam).unwrap();
        let xs: Vec<Vec<C>> = (0..8).map(|_| rng.vec(n)).collect();
        let serial: Vec<[Vec<C>; 3]> = xs
            .iter()
            .map(|x| {
                [
                    op.apply(x, Op::Plain).unwrap(),
                    op.apply(x, Op::Transpose).unwrap(),
                    op.apply(x, Op::Adjoint).unwrap(),
                ]
            })
            .collect();
        let flat: Vec<C> = xs.concat();
        let mut serial_batch = vec![C::new(0.0, 0.0); flat.len()];
        op.apply_into(&flat, &mut serial_batch, Op::Plain).unwrap();
        assert_eq!(
            serial_batch,
            serial
                .iter()
                .map(|s| s[0].clone())
                .collect::<Vec<_>>()
                .concat()
        );
        std::thread::scope(|s| {
            for t in 0..4 {
                let (op, xs, serial, flat, serial_batch) =
                    (&op, &xs, &serial, &flat, &serial_batch);
                s.spawn(move || {
                    let mut y = vec![C::new(0.0, 0.0); n];
                    for rep in 0..20 {
                        let i = (t + rep) % xs.len();
                        op.apply_into(&xs[i], &mut y, Op::Plain).unwrap();
                        assert_eq!(y, serial[i][0], "N = {n}, thread {t}");
                        op.apply_into(&xs[i], &mut y, Op::Transpose).unwrap();
                        assert_eq!(y, serial[i][1]);
                        op.apply_into(&xs[i], &mut y, Op::Adjoint).unwrap();
                        assert_eq!(y, serial[i][2]);
                        if rep % 5 == 0 {
                            let mut yb = vec![C::new(0.0, 0.0); flat.len()];
                            op.apply_into(flat, &mut yb, Op::Plain).unwrap();
                            assert_eq!(&yb, serial_batch);
                        }
                    }
                });
            }
        });
        let _ = Method::Direct;
    }
}

/// One long product splits over the rayon pool (from 2^17, the radix-4 form for powers of two,
/// the four-step form otherwise; the split kernel for λ = 1e-8 runs two of them): on pools of
/// one and two threads its results are the same bits, for Φx, Φᵀx, Φᴴx, complex and real data,
/// and a batch of one vector inside a batch of several (whose tasks keep their products on
/// their threads) gives the bits of the lone product.
#[test]
fn long_products_are_bit_identical_across_thread_counts() {
    let pool = |t| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
    };
    let (one, two) = (pool(1), pool(2));
    let mut rng = Rng(15);
    for (n, lam) in [
        (1 << 17, C::new(1.0, 0.0)),
        (1 << 18, C::new(-1.0, 0.0)),
        (1 << 18, C::new(1e-8, 0.0)),
        (1 << 20, C::new(0.0, 1.0)),
        (3 << 17, C::new(-1.0, 0.0)),
        (3 << 17, C::new(1e-8, 0.0)),
    ] {
        let row = rng.vec(n);
        let op = LambdaCirculant::new(row.clone(), lam).unwrap();
        let x = rng.vec(n);
        for o in [Op::Plain, Op::Transpose, Op::Adjoint] {
            let a = one.install(|| op.apply(&x, o).unwrap());
            let b = two.install(|| op.apply(&x, o).unwrap());
            assert!(a == b, "N = {n}, λ = {lam}, {o:?}");
            // From outside either pool (the global pool, on the calling thread's behalf).
            assert!(op.apply(&x, o).unwrap() == a, "N = {n}, λ = {lam}, {o:?}");
        }
        let xb: Vec<C> = x.iter().chain(&rng.vec(n)).copied().collect();
        let yb = two.install(|| op.apply(&xb, Op::Plain).unwrap());
        assert!(yb[..n] == one.install(|| op.apply(&x, Op::Plain).unwrap())[..]);
        // The real-data product of a real operator (its negacyclic parts are long complex
        // products of half and a quarter of the length).
        if lam.im == 0.0 {
            let re: Vec<C> = row.iter().map(|z| C::new(z.re, 0.0)).collect();
            let op = LambdaCirculant::new(re, lam).unwrap();
            let xr: Vec<f64> = x.iter().map(|z| z.re).collect();
            for o in [Op::Plain, Op::Transpose] {
                let mut a = vec![0.0; n];
                let mut b = vec![0.0; n];
                one.install(|| op.apply_into(&xr, &mut a, o).unwrap());
                two.install(|| op.apply_into(&xr, &mut b, o).unwrap());
                assert!(a == b, "real, N = {n}, λ = {lam}, {o:?}");
            }
        }
    }
}
