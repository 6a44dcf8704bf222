//! The Rust targets of the performance issue as ratios measured in interleaved rounds
//! (`cargo bench --bench targets`), for shared machines whose speed drifts by tens of percent
//! within seconds: criterion times each benchmark in its own stretch of time, so a ratio of two
//! criterion medians mixes two machine states. Here each round times the product and its
//! baseline back to back (in alternating order), and the ratio is taken per round; the median
//! over the rounds and its range (10th to 90th percentile) are printed.
//!
//! Pairs: the fast path (λ = 1, −1) and the robust path (λ = 1e-8) against the bare rustfft
//! pair of the same N, at 2^16 and 2^20 (targets ≤ 1.2× and ≤ 2.5×); the awkward sizes 1000,
//! 4099 and 100003 against the λ = 1 product of the nearest power of two (target ≤ 3×).
//! Single thread. Under `cargo test --all-targets` (as in CI) each pair is only called once.

mod common;

use common::{vec, Run, RustfftPair};
use lambdacirc::{Complex64 as C, LambdaCirculant, Op};
use std::hint::black_box;

fn product(n: usize, lambda: f64) -> impl FnMut() {
    let op = LambdaCirculant::new(vec(n, 7), C::new(lambda, 0.0)).unwrap();
    let x = vec(n, 1);
    let mut y = vec![C::new(0.0, 0.0); n];
    move || {
        op.apply_into(black_box(&x), black_box(&mut y), Op::Plain)
            .unwrap()
    }
}

/// The real-data product (`apply_into` on f64 vectors) of a real operator on real x.
fn real_product(n: usize, lambda: f64) -> impl FnMut() {
    let row: Vec<C> = vec(n, 7).iter().map(|z| C::new(z.re, 0.0)).collect();
    let op = LambdaCirculant::new(row, C::new(lambda, 0.0)).unwrap();
    let x: Vec<f64> = vec(n, 1).iter().map(|z| z.re).collect();
    let mut y = vec![0.0; n];
    move || {
        op.apply_into(black_box(&x), black_box(&mut y), Op::Plain)
            .unwrap()
    }
}

/// The complex product of the same real operator on the same real x (as complex vectors).
fn complex_of_real(n: usize, lambda: f64) -> impl FnMut() {
    let row: Vec<C> = vec(n, 7).iter().map(|z| C::new(z.re, 0.0)).collect();
    let op = LambdaCirculant::new(row, C::new(lambda, 0.0)).unwrap();
    let x: Vec<C> = vec(n, 1).iter().map(|z| C::new(z.re, 0.0)).collect();
    let mut y = vec![C::new(0.0, 0.0); n];
    move || {
        op.apply_into(black_box(&x), black_box(&mut y), Op::Plain)
            .unwrap()
    }
}

fn floor(n: usize) -> impl FnMut() {
    let mut pair = RustfftPair::new(n);
    let mut buf = vec(n, 1);
    move || pair.run(black_box(&mut buf))
}

fn main() {
    let run = Run::from_args("product", "targets");
    for lg in [16u32, 20] {
        let n = 1usize << lg;
        for (lambda, label, target) in [
            (1.0, "1", "≤ 1.2×"),
            (-1.0, "−1", "≤ 1.2×"),
            (1e-8, "1e-8 (robust)", "≤ 2.5×"),
        ] {
            run.row(
                format!("Φx, N = 2^{lg}, λ = {label}"),
                "rustfft pair",
                target,
                n,
                || (product(n, lambda), floor(n)),
            );
        }
    }
    for (n, p) in [(1000usize, 1024usize), (4099, 4096), (100_003, 131_072)] {
        run.row(
            format!("Φx, N = {n}, λ = 1"),
            &format!("Φx, N = {p}, λ = 1"),
            "≤ 3×",
            n,
            || (product(n, 1.0), product(p, 1.0)),
        );
    }
    // Real data: the real path against the complex path on the same real data.
    for lg in [16u32, 20] {
        let n = 1usize << lg;
        for (lambda, label) in [
            (1.0, "1"),
            (-1.0, "−1"),
            (1e-6, "1e-6 (robust)"),
            (3.0, "3"),
        ] {
            run.row(
                format!("real Φx, N = 2^{lg}, λ = {label}"),
                "complex Φx, same data",
                "≤ 0.625× (1.6× faster)",
                n,
                || (real_product(n, lambda), complex_of_real(n, lambda)),
            );
        }
    }
}
