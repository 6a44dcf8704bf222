//! The Rust targets of the performance issue as ratios measured in interleaved rounds
//! (`cargo bench --bench targets`), for shared machines whose speed drifts by tens of percent
//! within seconds: criterion times each benchmark in its own stretch of time, so a ratio of two
//! criterion medians mixes two machine states. Here each round times the product and its
//! baseline back to back (in alternating order), and the ratio is taken per round; the median
//! over the rounds and its range (10th to 90th percentile) are printed.
//!
//! Pairs: the fast path (λ = 1, −1) and the robust path (λ = 1e-8) against the bare rustfft
//! pair of the same N, at 2^16 and 2^20 (targets ≤ 1.2× and ≤ 2.5×); the awkward sizes 1000,
//! 4099 and 100003 against the λ = 1 product of the nearest power of two (target ≤ 3×); the
//! real-data products against the complex ones. Single thread, except the last rows: one
//! product on a rayon pool of two threads against the same product on a pool of one (target
//! at 2^20 and 2^22: ≤ 0.625×, i.e. ≥ 1.6× faster; the smaller sizes place the threshold
//! from which a product splits, `PARALLEL_MIN` in src/fft/parallel.rs). Filter with an
//! argument, e.g. `cargo bench --bench targets -- "2 threads"`. Under
//! `cargo test --all-targets` (as in CI) each pair is only called once.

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

/// The complex (or, with `real`, the real-data) product on a rayon pool of `threads` threads.
fn on_threads(n: usize, lambda: f64, real: bool, threads: usize) -> Box<dyn FnMut()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut f: Box<dyn FnMut() + Send> = if real {
        Box::new(real_product(n, lambda))
    } else {
        Box::new(product(n, lambda))
    };
    Box::new(move || pool.install(&mut f))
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
    // One product on two threads against one thread (the same pool machinery both sides).
    for lg in [14u32, 15, 16, 17, 18, 20, 22] {
        let n = 1usize << lg;
        let target = if lg >= 20 {
            "≤ 0.625× (1.6× faster)"
        } else {
            "threshold"
        };
        for (lambda, label) in [(1.0, "1"), (-1.0, "−1"), (1e-8, "1e-8 (robust)")] {
            run.row(
                format!("Φx on 2 threads, N = 2^{lg}, λ = {label}"),
                "Φx on 1 thread",
                target,
                n,
                || {
                    (
                        on_threads(n, lambda, false, 2),
                        on_threads(n, lambda, false, 1),
                    )
                },
            );
        }
        if lg >= 18 {
            for (lambda, label) in [(1.0, "1"), (-1.0, "−1")] {
                run.row(
                    format!("real Φx on 2 threads, N = 2^{lg}, λ = {label}"),
                    "real Φx on 1 thread",
                    "",
                    n,
                    || {
                        (
                            on_threads(n, lambda, true, 2),
                            on_threads(n, lambda, true, 1),
                        )
                    },
                );
            }
        }
    }
}
