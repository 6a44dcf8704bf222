//! No NaN from finite input. Products and eigenvalues of operators and inputs
//! anywhere in the double range (entries and x from the subnormals to near f64::MAX) are
//! accurate where the exact result fits, ±∞ where it overflows, never NaN.
//!
//! References: the double-double product of `common` on data scaled by powers of two, so the
//! reference of Φ(2^a·m)·(2^b·x) is 2^(a+b)·Φ(m)x with Φ(m)x computed at O(1) scale and the
//! scaling exact (or rounded once, into the subnormals).
//!
//! Tolerance: the products' contract, normwise 1e-13 relative to ‖Φx‖ (`tests/integration/accuracy.rs`;
//! measured ~1e-15), plus, where the result reaches the subnormals, the final rounding of
//! each component (≤ 2^−1075 each, in the product and in the reference's scaling), so
//! 4·√N·2^−1074 absolutely.

use crate::common::*;
use lambdacirc::{spectrum, Error, LambdaCirculant, Op};

const PRODUCT_TOL: f64 = 1e-13;

/// v·2^e, each part rounded once (v·2^e in two exact steps where e is beyond one power).
fn scaled(v: &[C], e: i32) -> Vec<C> {
    let f = |x: f64| {
        let (a, b) = (e / 2, e - e / 2);
        x * 2f64.powi(a) * 2f64.powi(b)
    };
    // Two half-steps are exact unless the result is subnormal; then the second rounds once
    // (the first stays normal for the |e| ≤ 1100 used here with O(1) data).
    v.iter().map(|z| C::new(f(z.re), f(z.im))).collect()
}

fn no_nan(v: &[C]) -> bool {
    v.iter().all(|z| !z.re.is_nan() && !z.im.is_nan())
}

/// Φ(2^a·m)·(2^b·x), Φᵀ and Φᴴ included, against 2^(a+b)·Φ(m)x for every λ of
/// `common::lambdas()` and N through every kernel, with the row and x scaled so that the
/// exact result fits (|λ| ≤ 1e12 < 2^40 and N·|m||x| < 2^12 leave 2^(a+b) ≤ 2^960 room).
fn check_scaled(n: usize, a: i32, b: i32, seed: u64) {
    let mut rng = Rng(seed);
    let idx: Vec<usize> = if n <= 128 {
        (0..n).collect()
    } else {
        (0..8)
            .chain(n - 8..n)
            .chain((0..24).map(|i| (i * 7919 + 13) % n))
            .collect()
    };
    for lam in lambdas() {
        let (row0, x0) = (rng.vec(n), rng.vec(n));
        // The operator and input as the library sees them (rounded once into the
        // subnormals where 2^a or 2^b is tiny), and their O(1) images, exactly.
        let (row, x) = (scaled(&row0, a), scaled(&x0, b));
        let (row1, x1) = (scaled(&row, -a), scaled(&x, -b));
        let op = LambdaCirculant::new(row, lam).unwrap();
        let floor = 4.0 * (n as f64).sqrt() * 5e-324;
        let check = |got: Vec<C>, x1: &[C], idx_ref: &[usize], post: &dyn Fn(C) -> C, what| {
            assert!(no_nan(&got), "{what}: NaN, n={n} λ={lam} 2^{a}, 2^{b}");
            let want: Vec<C> = scaled(&apply_dd(&row1, lam, x1, idx_ref), a + b)
                .into_iter()
                .map(post)
                .collect();
            let err = idx
                .iter()
                .zip(&want)
                .map(|(&k, w)| (got[k] - w).norm_sqr())
                .sum::<f64>()
                .sqrt();
            let size = norm(&want);
            assert!(
                err <= PRODUCT_TOL * size + floor,
                "{what}: n={n} λ={lam} m·2^{a} x·2^{b} method={:?}: error {err:e} against \
                 ‖y‖ = {size:e}",
                op.method()
            );
        };
        check(op.apply(&x, Op::Plain).unwrap(), &x1, &idx, &|z| z, "Φx");
        let xr: Vec<C> = x1.iter().rev().copied().collect();
        let idx_r: Vec<usize> = idx.iter().map(|&k| n - 1 - k).collect();
        check(
            op.apply(&x, Op::Transpose).unwrap(),
            &xr,
            &idx_r,
            &|z| z,
            "Φᵀx",
        );
        let xc: Vec<C> = xr.iter().map(|z| z.conj()).collect();
        check(
            op.apply(&x, Op::Adjoint).unwrap(),
            &xc,
            &idx_r,
            &|z: C| z.conj(),
            "Φᴴx",
        );
    }
}

/// (a, b): huge entries with O(1) and tiny x, tiny (and subnormal) entries with huge x,
/// huge or subnormal x alone, and products that land near the subnormals.
const SCALES: [(i32, i32); 10] = [
    (960, 0),
    (0, 960),
    (1000, -990),
    (-1000, 960),
    (-1060, 0),
    (0, -1060),
    (960, -1060),
    (-1060, 1000),
    (-500, -500),
    (-1030, -20),
];

#[test]
fn extreme_scales_direct_and_small() {
    for n in [1, 8, 24, 31] {
        for (i, &(a, b)) in SCALES.iter().enumerate() {
            check_scaled(n, a, b, 100 + i as u64);
        }
    }
}

#[test]
fn extreme_scales_fft_kernels() {
    // 64, 1000: diagonal (and the split for far λ); 97, 1031: convolution (7-smooth,
    // aliased power of two); 8192: the radix-4 form.
    for n in [64, 97, 1000, 1031, 8192] {
        for (i, &(a, b)) in SCALES.iter().enumerate() {
            // The longest lengths with the scales that reach the slow path both ways.
            if n < 1000 || i % 3 == 0 {
                check_scaled(n, a, b, 200 + i as u64);
            }
        }
    }
}

/// `LambdaCirculant(np.full(64, 1e308)) @ np.ones(64)`, which an unscaled kernel turns into
/// NaN: every exact component is 64e308, so +∞ (numpy's dense product too).
#[test]
fn overflowing_products_are_infinite() {
    let c = |re: f64| C::new(re, 0.0);
    for n in [8, 64, 97, 1000, 4096] {
        let op = LambdaCirculant::new(vec![c(1e308); n], c(1.0)).unwrap();
        let y = op.apply(&vec![c(1.0); n], Op::Plain).unwrap();
        assert!(
            y.iter().all(|z| z.re == f64::INFINITY),
            "n = {n}: {:?}",
            &y[..2]
        );
        assert!(no_nan(&y), "n = {n}");
        // Negative entries overflow to −∞, and Φᵀ, Φᴴ and batches do the same.
        let op = LambdaCirculant::new(vec![c(-1e308); n], c(1.0)).unwrap();
        let ones = vec![c(1.0); 2 * n];
        for y in [
            op.apply(&ones[..n], Op::Transpose).unwrap(),
            op.apply(&ones[..n], Op::Adjoint).unwrap(),
        ] {
            assert!(y.iter().all(|z| z.re == f64::NEG_INFINITY), "n = {n}");
        }
        let mut yb = vec![c(0.0); 2 * n];
        op.apply_into(&ones, &mut yb, Op::Plain).unwrap();
        assert!(yb.iter().all(|z| z.re == f64::NEG_INFINITY), "n = {n}");
    }
    // `LambdaCirculant(np.arange(64.), 1e308) @ x`: λ·m_k overflowed while the kernel was
    // built. Every row j ≥ 1 holds λ·m_d ≥ 1e308 for d ≥ 1 and positive x sums them: +∞; row
    // 0 is Σ m_d = 2016 (finite; its error is normwise, against ∞).
    for n in [8, 64, 97, 1000] {
        let row: Vec<C> = (0..n).map(|k| c(k as f64)).collect();
        let op = LambdaCirculant::new(row, c(1e308)).unwrap();
        let y = op.apply(&vec![c(1.0); n], Op::Plain).unwrap();
        assert!(no_nan(&y), "n = {n}");
        assert!(y[0].re.is_finite(), "n = {n}");
        assert!(y[1..].iter().all(|z| z.re == f64::INFINITY), "n = {n}");
    }
}

/// A huge x takes the slow path, whatever the kernel, and matches the dense product scaled
/// exactly (x in the subnormals: `SCALES` in `check_scaled`).
#[test]
fn huge_inputs() {
    let c = |re: f64, im: f64| C::new(re, im);
    for n in [12, 64, 97, 4096] {
        let mut rng = Rng(n as u64);
        let row = rng.vec(n);
        let op = LambdaCirculant::new(row.clone(), c(-1.0, 0.0)).unwrap();
        // Nearly constant x: its transform's first entry is ≈ L·x_0, which overflows at
        // 2^1015 for every FFT length L ≥ 512 (N = 97 and 4096 here), while Φx fits.
        let x: Vec<C> = rng.vec(n).iter().map(|z| c(1.0, 0.5) + z * 0.01).collect();
        let want = apply_dd(&row, c(-1.0, 0.0), &x, &(0..n).collect::<Vec<_>>());
        // x·2^1015: its FFT overflowed (NaN); Φx itself fits (|Φx| ≤ Σ|m_k|·|x| < 2^8·|x|).
        let xs = scaled(&x, 1015);
        let got = scaled(&op.apply(&xs, Op::Plain).unwrap(), -1015);
        assert!(no_nan(&got), "n = {n}");
        let err = rel_err(&got, &want);
        assert!(err <= PRODUCT_TOL, "n = {n}, x·2^1015: {err:e}");
    }
}

/// Non-finite x is still rejected with its index (the slow path's check), in every kernel
/// and in batches, and an all-zero x (which takes the slow path) gives exact zeros.
#[test]
fn non_finite_and_zero_inputs() {
    let c = |re: f64| C::new(re, 0.0);
    for n in [8, 64, 97, 8192] {
        let op = LambdaCirculant::new(vec![c(0.5); n], c(2.0)).unwrap();
        let mut x = vec![c(1.0); n];
        x[n / 2] = C::new(0.0, f64::INFINITY);
        assert_eq!(
            op.apply(&x, Op::Plain).unwrap_err(),
            Error::NonFinite {
                what: "x",
                index: n / 2
            }
        );
        let xb: Vec<C> = vec![c(1.0); n].into_iter().chain(x).collect();
        let mut yb = vec![c(0.0); 2 * n];
        assert_eq!(
            op.apply_into(&xb, &mut yb, Op::Plain).unwrap_err(),
            Error::NonFinite {
                what: "x",
                index: n + n / 2
            }
        );
        assert!(op
            .apply(&vec![c(0.0); n], Op::Plain)
            .unwrap()
            .iter()
            .all(|z| *z == c(0.0)));
    }
}

/// One extreme row in a batch of ordinary ones: only that row takes the slow path, and every
/// row is its single product.
#[test]
fn batches_with_an_extreme_row() {
    let mut rng = Rng(7);
    for n in [16, 64, 1000] {
        let op = LambdaCirculant::new(rng.vec(n), C::new(0.3, 0.4)).unwrap();
        let mut x = rng.vec(3 * n);
        for z in &mut x[n..2 * n] {
            *z *= 1e307;
        }
        let mut y = vec![C::default(); 3 * n];
        op.apply_into(&x, &mut y, Op::Plain).unwrap();
        for (xi, yi) in x.chunks(n).zip(y.chunks(n)) {
            assert_eq!(op.apply(xi, Op::Plain).unwrap(), yi, "n = {n}");
        }
        assert!(no_nan(&y));
    }
}

/// `eigenvalues()` of 1e308 entries was NaN: μ_0 = N·1e308 overflows (+∞), the other μ_l are
/// 0 to the normwise accuracy (finite). Where μ fits, it matches the O(1) spectrum scaled
/// exactly, to 1e-13 relative to max|μ| (the spectrum's contract).
#[test]
fn eigenvalues_at_extreme_scales() {
    let c = |re: f64| C::new(re, 0.0);
    for n in [8, 64, 97] {
        let mu = LambdaCirculant::new(vec![c(1e308); n], c(1.0))
            .unwrap()
            .eigenvalues()
            .to_vec();
        assert_eq!(mu[0].re, f64::INFINITY, "n = {n}");
        assert!(
            mu[1..].iter().all(|z| z.re.is_finite() && z.im.is_finite()),
            "n = {n}"
        );
        let mut rng = Rng(n as u64 + 1);
        for lam in lambdas() {
            let row = rng.vec(n);
            let want = spectrum::eigenvalues(&row, lam);
            let top = want.iter().map(|z| z.norm()).fold(0.0, f64::max);
            // |μ| ≤ N·|λ|·max|m| < 2^47 at O(1) scale: 2^950 keeps it finite.
            for e in [950, -1000] {
                let got = scaled(&spectrum::eigenvalues(&scaled(&row, e), lam), -e);
                let err = got
                    .iter()
                    .zip(&want)
                    .map(|(g, w)| (g - w).norm())
                    .fold(0.0, f64::max);
                assert!(err <= 1e-13 * top, "n = {n}, λ = {lam}, 2^{e}: {err:e}");
                let op = LambdaCirculant::new(scaled(&row, e), lam).unwrap();
                assert!(no_nan(op.eigenvalues()), "n = {n}, λ = {lam}");
            }
        }
    }
}

/// from_first_column with |λ| below 1/f64::MAX: 1/λ overflows, and the error says so (it
/// said "lambda holds a non-finite value"); where 1/λ fits but |λ|² underflows (1e-200),
/// the operator is built (1/λ in complex arithmetic gave ∞).
#[test]
fn from_first_column_with_tiny_lambda() {
    let c = |re: f64, im: f64| C::new(re, im);
    let e = LambdaCirculant::from_first_column(vec![c(1.0, 0.0), c(2.0, 0.0)], c(1e-320, 0.0))
        .unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("1/lambda overflows"), "{msg}");
    assert!(msg.contains("Op::Transpose"), "{msg}");
    for lam in [c(1e-200, 0.0), c(0.0, -1e-300), c(3e-250, 4e-250)] {
        let psi = LambdaCirculant::from_first_column(vec![c(1.0, 0.0), c(2.0, 0.0)], lam).unwrap();
        let got = psi.lambda();
        // 1/λ = λ̄/|λ|², formed here at a scale where |λ|² does not underflow.
        let s = 1.0 / lam.norm();
        let r = lam.conj() * s * s;
        assert!(
            (got - r).norm() <= 4.0 * f64::EPSILON * r.norm(),
            "{lam}: {got} vs {r}"
        );
        let col = psi.first_column();
        assert!(
            (col[1] - c(2.0, 0.0)).norm() <= 8.0 * f64::EPSILON,
            "{lam}: {col:?}"
        );
    }
}

/// `op / 1e-320` computed 1/s = ∞ and reported "holds a non-finite value": div_scalar divides
/// each entry directly, and names the division when an entry does overflow. Tolerance: one
/// division (Smith's for complex s) is within a few ε of the exact quotient.
#[test]
fn division_by_tiny_scalars() {
    let c = |re: f64, im: f64| C::new(re, im);
    let op = LambdaCirculant::new(vec![c(1e-300, 0.0), c(-2e-300, 3e-300)], c(0.5, 0.0)).unwrap();
    for s in [
        c(1e-320, 0.0),
        c(0.0, 1e-310),
        c(3e-200, -4e-200),
        c(2.0, 0.0),
    ] {
        let q = op.div_scalar(s).unwrap();
        for (got, m) in q.first_row().iter().zip(op.first_row()) {
            // m/s = 2^e·m/s' with s' = 2^e·s of O(1) (powers of two: exact), and m/s' =
            // m·s̄'/|s'|² at that scale.
            let e = -s.norm().log2().round() as i32;
            let s1 = scaled(&[s], e)[0];
            let want = scaled(&[m * s1.conj() / s1.norm_sqr()], e)[0];
            assert!(
                (got - want).norm() <= 8.0 * f64::EPSILON * want.norm(),
                "{s}: {got} {want}"
            );
        }
        assert_eq!(q.lambda(), op.lambda());
    }
    assert!(matches!(
        op.div_scalar(c(0.0, 0.0)),
        Err(Error::InvalidArgument(m)) if m.contains("by the scalar 0")
    ));
    assert_eq!(
        op.div_scalar(c(f64::NAN, 0.0)).unwrap_err(),
        Error::NonFinite {
            what: "scalar",
            index: 0
        }
    );
    let big = LambdaCirculant::new(vec![c(1e300, 0.0)], c(1.0, 0.0)).unwrap();
    let e = big.div_scalar(c(1e-10, 0.0)).unwrap_err();
    assert!(
        e.to_string().contains("divided by the scalar overflows"),
        "{e}"
    );
}
