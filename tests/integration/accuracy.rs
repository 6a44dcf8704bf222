//! Accuracy contracts of the operator, each with its tolerance.
//!
//! Products: normwise relative error ≤ 1e-13 against the exact product rounded once (data on
//! a 2^−16 grid, whose sums are exact in double precision: `apply_component_exact`), for every λ of `common::lambdas()` (0, ±1e±12,
//! ±1e±8, …, unit-modulus, complex) and N from 1 to 1e5 including primes. The measured errors
//! are ~1e-15: the tolerance leaves a margin of ~100 for unlucky data but would catch the
//! textbook D-scaled route, whose error at |λ| = 1e±8 is ~3e-10.

use crate::common::*;
use lambdacirc::{LambdaCirculant, Op};

const PRODUCT_TOL: f64 = 1e-13;

fn check_products(n: usize, sample: Option<usize>, seed: u64) {
    let mut rng = Rng(seed);
    for lam in lambdas() {
        let row = rng.grid_vec(n);
        let x = rng.grid_vec(n);
        let op = LambdaCirculant::new(row.clone(), lam).unwrap();
        let idx: Vec<usize> = match sample {
            None => (0..n).collect(),
            // The first and last 8 rows (where an aliased convolution length has its
            // corner correction, see `convolution_len`), then a stride through the rest.
            Some(s) => (0..8)
                .chain(n - 8..n)
                .chain((0..s).map(|i| (i * 7919 + 13) % n))
                .collect(),
        };
        let y = op.apply(&x, Op::Plain).unwrap();
        let want = apply_exact(&row, lam, &x, &idx);
        let want_norm = match sample {
            None => norm(&want),
            // The full ‖y‖ is known to double precision from y itself.
            Some(_) => norm(&y),
        };
        let e = rel_err_sampled(&y, &want, &idx, want_norm);
        assert!(
            e <= PRODUCT_TOL,
            "Φx: n={n} λ={lam} method={:?} err={e:e}",
            op.method()
        );

        // Φᵀx = (row-convention) reference through the dense transpose identity Φᵀ = JΦJ,
        // checked independently: (Φᵀx)_k = Σ_j Φ[j,k] x_j.
        let yt = op.apply(&x, Op::Transpose).unwrap();
        let mut xr = x.clone();
        xr.reverse();
        let idx_r: Vec<usize> = idx.iter().map(|&k| n - 1 - k).collect();
        let want_t: Vec<C> = apply_exact(&row, lam, &xr, &idx_r);
        let e = rel_err_sampled(
            &yt,
            &want_t,
            &idx,
            match sample {
                None => norm(&want_t),
                Some(_) => norm(&yt),
            },
        );
        assert!(e <= PRODUCT_TOL, "Φᵀx: n={n} λ={lam} err={e:e}");

        let yh = op.apply(&x, Op::Adjoint).unwrap();
        let xc: Vec<C> = xr.iter().map(|z| z.conj()).collect();
        let want_h: Vec<C> = apply_exact(&row, lam, &xc, &idx_r)
            .iter()
            .map(|z| z.conj())
            .collect();
        let e = rel_err_sampled(
            &yh,
            &want_h,
            &idx,
            match sample {
                None => norm(&want_h),
                Some(_) => norm(&yh),
            },
        );
        assert!(e <= PRODUCT_TOL, "Φᴴx: n={n} λ={lam} err={e:e}");
    }
}

#[test]
fn exact_reference_agrees_with_the_double_double_one() {
    // Both are the exact product rounded (once; Dot2 to ~1e-21 before its last rounding), so
    // on grid data they agree to one rounding: ≤ 2ε normwise.
    let mut rng = Rng(99);
    for n in [1usize, 2, 7, 64, 257, 1031] {
        let idx: Vec<usize> = (0..n).collect();
        for lam in lambdas() {
            let (row, x) = (rng.grid_vec(n), rng.grid_vec(n));
            let exact = apply_exact(&row, lam, &x, &idx);
            let dd = apply_dd(&row, lam, &x, &idx);
            let e = rel_err(&exact, &dd);
            assert!(e <= 2.0 * f64::EPSILON, "n={n} λ={lam} err={e:e}");
        }
    }
}

#[test]
fn products_small_and_prime_sizes() {
    for (i, n) in [
        // 45 and 135: odd 7-smooth lengths (the FFT kernels' odd tails). 257, 263, 264,
        // 521, 1031: convolution lengths 512, 512, 512, 1024, 2048, shorter than 2N − 1 (the
        // corner correction, e = 1, 13, 15, 17, 13); 265: e = 17 is too many, length 540.
        // With AVX-512, 33 convolves with length 64 (e = 1; 70 without) and 53 with 128 (112).
        1usize, 2, 3, 5, 7, 8, 16, 17, 31, 33, 45, 53, 64, 97, 100, 127, 128, 135, 257, 263, 264,
        265, 521, 1000, 1024, 1031,
    ]
    .into_iter()
    .enumerate()
    {
        check_products(n, None, 100 + i as u64);
    }
}

// Full exact references are O(N²); for N ≥ 4096 the first and last 8 components and
// 64 more are checked and the normwise error is estimated from them (see `rel_err_sampled`).
// Powers of two take tfhe-fft's unordered pair or, for λ ≠ 1 from 2^13 and every λ from
// 2^17 (2^16 with AVX-512), the radix-4 form (four quarter-length products); N = 3·2^16
// takes the factored (four-step) form, and so does the convolution of the prime 65677
// (7-smooth length 131712).
// The prime 100003's convolution has length 200704 (factored) without AVX-512 and 2^18
// (radix-4, zero-padded and truncated) with it (see `convolution_len_for`).
// At 2^18 and 3·2^16, 16 strided components keep the reference cost (samples × N per λ) near
// that of the other sizes. One test per size, so that the harness runs them in parallel.

#[test]
fn products_4096_and_prime_4099_sampled() {
    check_products(4096, Some(64), 200);
    check_products(4099, Some(64), 201);
}

#[test]
fn products_65536_sampled() {
    check_products(65536, Some(64), 202);
}

#[test]
fn products_prime_100003_sampled() {
    check_products(100_003, Some(64), 203);
}

#[test]
fn products_prime_65677_sampled() {
    check_products(65_677, Some(64), 206);
}

#[test]
fn products_2_pow_18_sampled() {
    check_products(1 << 18, Some(16), 204);
}

#[test]
fn products_factored_3_times_2_pow_16_sampled() {
    check_products(3 << 16, Some(16), 205);
}

#[test]
fn dense_transpose_identity() {
    // Φᵀ = JΦJ (every Toeplitz matrix is persymmetric), which the kernels rely on.
    let mut rng = Rng(7);
    for lam in lambdas() {
        let op = LambdaCirculant::new(rng.vec(9), lam).unwrap();
        let a = op.to_dense();
        for j in 0..9 {
            for k in 0..9 {
                assert_eq!(a[(k, j)], a[(8 - j, 8 - k)]);
            }
        }
    }
}

/// Eigenvalues: ≤ 1e-13 relative to max|μ|, against μ_l = Σ m_k z_l^k summed in
/// double-double with z_l^k formed from ln|λ| and arg λ in double precision (relative error
/// of each z^k a few ε, so the reference is good to ~1e-15·N^0 relative to max|μ|·‖m‖₁/‖m‖₂).
#[test]
fn eigenvalues_every_lambda() {
    let mut rng = Rng(11);
    for n in [1usize, 2, 7, 16, 64, 127, 1000] {
        for lam in lambdas() {
            let row = rng.vec(n);
            let op = LambdaCirculant::new(row.clone(), lam).unwrap();
            let mu = op.eigenvalues();
            let max = mu.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let (r, th) = (lam.norm(), lam.arg());
            for l in (0..n).step_by((n / 16).max(1)) {
                let zk: Vec<C> = (0..n)
                    .map(|k| {
                        if r == 0.0 {
                            if k == 0 {
                                C::new(1.0, 0.0)
                            } else {
                                C::new(0.0, 0.0)
                            }
                        } else {
                            let t = k as f64 / n as f64;
                            let ang = t * th
                                - 2.0 * std::f64::consts::PI * ((k * l) % n) as f64 / n as f64;
                            C::from_polar((t * r.ln()).exp(), ang)
                        }
                    })
                    .collect();
                let (re, im) = dot_dd(row.iter().cloned(), zk.into_iter());
                let want = C::new(re.value(), im.value());
                let e = (mu[l] - want).norm() / max;
                assert!(e <= 1e-13, "μ_{l}: n={n} λ={lam} err={e:e}");
            }
        }
    }
}

#[test]
fn method_selection_is_documented() {
    use lambdacirc::Method;
    let c = |re: f64| C::new(re, 0.0);
    assert_eq!(
        LambdaCirculant::new(vec![c(1.0); 16], c(1.0))
            .unwrap()
            .method(),
        Method::Direct
    );
    assert_eq!(
        LambdaCirculant::new(vec![c(1.0); 64], c(1.0))
            .unwrap()
            .method(),
        Method::Diagonal
    );
    // Up to DIRECT_CONVOLUTION_MAX = 32 the direct sum replaces the convolution (N = 31 not
    // 7-smooth; κ(D) > 100 at λ = 1e-8), not the diagonal kernel (N = 32, λ = 1).
    for (n, lam, method) in [
        (31, 1.0, Method::Direct),
        (32, 1e-8, Method::Direct),
        (32, 1.0, Method::Diagonal),
        (33, 1.0, Method::Convolution),
        (40, 1e-8, Method::Convolution),
    ] {
        let op = LambdaCirculant::new(vec![c(1.0); n], c(lam)).unwrap();
        assert_eq!(op.method(), method, "n={n} λ={lam}");
    }
    assert_eq!(
        LambdaCirculant::new(vec![c(1.0); 64], c(1e-8))
            .unwrap()
            .method(),
        Method::Convolution
    );
    assert_eq!(
        LambdaCirculant::new(vec![c(1.0); 64], c(0.0))
            .unwrap()
            .method(),
        Method::Convolution
    );
    assert_eq!(
        LambdaCirculant::new(vec![c(1.0); 4099], c(1.0))
            .unwrap()
            .method(),
        Method::Convolution
    );
}
