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

use common::{vec, RustfftPair};
use lambdacirc::{Complex64 as C, LambdaCirculant};
use std::hint::black_box;
use std::time::Instant;

/// Rounds per pair.
const ROUNDS: usize = 21;

/// Whether `cargo bench` runs this (it passes `--bench`); `cargo test --all-targets` runs it
/// without, and then each pair is called once, as criterion does in that mode.
fn measuring() -> bool {
    std::env::args().any(|a| a == "--bench")
}

/// Seconds per call of `f`, over `reps` calls.
fn time(reps: usize, f: &mut dyn FnMut()) -> f64 {
    let t = Instant::now();
    for _ in 0..reps {
        f();
    }
    t.elapsed().as_secs_f64() / reps as f64
}

/// Median and 10th/90th percentiles of the per-round ratios a/b, and the medians of a and b.
fn interleaved(n: usize, a: &mut dyn FnMut(), b: &mut dyn FnMut()) -> ([f64; 3], f64, f64) {
    // About 50 ms per side per round; one warm-up call each (plans, scratch pools).
    let reps = (3_000_000 / n).clamp(2, 100_000);
    a();
    b();
    let (mut r, mut ta, mut tb) = (vec![], vec![], vec![]);
    for round in 0..ROUNDS {
        let (x, y) = if round % 2 == 0 {
            let x = time(reps, a);
            (x, time(reps, b))
        } else {
            let y = time(reps, b);
            (time(reps, a), y)
        };
        r.push(x / y);
        ta.push(x);
        tb.push(y);
    }
    let sort = |v: &mut Vec<f64>| v.sort_by(|p, q| p.total_cmp(q));
    sort(&mut r);
    sort(&mut ta);
    sort(&mut tb);
    let k = ROUNDS / 10;
    (
        [r[ROUNDS / 2], r[k], r[ROUNDS - 1 - k]],
        ta[ROUNDS / 2],
        tb[ROUNDS / 2],
    )
}

fn product(n: usize, lambda: f64) -> impl FnMut() {
    let op = LambdaCirculant::new(vec(n, 7), C::new(lambda, 0.0)).unwrap();
    let x = vec(n, 1);
    let mut y = vec![C::new(0.0, 0.0); n];
    move || op.apply_into(black_box(&x), black_box(&mut y)).unwrap()
}

fn floor(n: usize) -> impl FnMut() {
    let mut pair = RustfftPair::new(n);
    let mut buf = vec(n, 1);
    move || pair.run(black_box(&mut buf))
}

fn us(t: f64) -> String {
    if t >= 1e-3 {
        format!("{:.2} ms", t * 1e3)
    } else {
        format!("{:.1} µs", t * 1e6)
    }
}

fn main() {
    // `cargo bench` passes `--bench`; a further argument filters the rows by substring.
    let filter = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    if measuring() {
        println!("| product | baseline | ratio (median) | 10th–90th percentile | product | baseline | target |");
        println!("|---|---|---|---|---|---|---|");
    } else {
        println!("(test mode: each pair called once; `cargo bench --bench targets` measures)");
    }
    let row =
        |name: String, base: String, target: &str, a: &mut dyn FnMut(), b: &mut dyn FnMut(), n| {
            if filter.as_ref().is_some_and(|f| !name.contains(f.as_str())) {
                return;
            }
            if !measuring() {
                a();
                b();
                println!("{name} against {base}: ran");
                return;
            }
            let ([m, lo, hi], ta, tb) = interleaved(n, a, b);
            println!(
                "| {name} | {base} | {m:.2}× | {lo:.2}–{hi:.2}× | {} | {} | {target} |",
                us(ta),
                us(tb)
            );
        };
    for lg in [16u32, 20] {
        let n = 1usize << lg;
        for (lambda, label, target) in [
            (1.0, "1", "≤ 1.2×"),
            (-1.0, "−1", "≤ 1.2×"),
            (1e-8, "1e-8 (robust)", "≤ 2.5×"),
        ] {
            row(
                format!("Φx, N = 2^{lg}, λ = {label}"),
                "rustfft pair".into(),
                target,
                &mut product(n, lambda),
                &mut floor(n),
                n,
            );
        }
    }
    for (n, p) in [(1000usize, 1024usize), (4099, 4096), (100_003, 131_072)] {
        row(
            format!("Φx, N = {n}, λ = 1"),
            format!("Φx, N = {p}, λ = 1"),
            "≤ 3×",
            &mut product(n, 1.0),
            &mut product(p, 1.0),
            n,
        );
    }
}
