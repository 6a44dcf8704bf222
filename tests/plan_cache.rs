//! The process-wide FFT plan cache is bounded. Counted with a #[global_allocator]
//! (this test binary's own): live bytes after building and dropping operators of 1000
//! distinct N stay within the budget plus a stated slack; the cache's byte estimates bound
//! the plans' live bytes; a held operator's plans survive eviction. One test, so nothing
//! else allocates beside it.

use lambdacirc::{plans, Complex64 as C, LambdaCirculant, Op};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering::SeqCst};

struct Counting;

/// Bytes allocated and not yet freed.
static LIVE: AtomicIsize = AtomicIsize::new(0);

// SAFETY: forwards to the system allocator; the counter is a static atomic, so counting never
// allocates or re-enters the allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, SeqCst);
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, SeqCst);
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LIVE.fetch_add(new_size as isize - layout.size() as isize, SeqCst);
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, SeqCst);
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn live() -> isize {
    LIVE.load(SeqCst)
}

fn row(n: usize) -> Vec<C> {
    (0..n)
        .map(|k| C::new((k as f64).sin(), 1.0 / (k + 1) as f64))
        .collect()
}

/// Builds the operator of size n and factor λ, applies it once (its scratch and any lazily
/// made plan), and drops it.
fn build_and_drop(n: usize, lam: C) {
    let op = LambdaCirculant::new(row(n), lam).unwrap();
    let x = row(n);
    let mut y = vec![C::default(); n];
    op.apply_into(&x, &mut y, Op::Plain).unwrap();
}

#[test]
fn the_plan_cache_is_bounded() {
    assert_eq!(plans::cache_budget(), plans::DEFAULT_CACHE_BUDGET);
    // Warm everything that is allocated once per process (rayon is not started here; CPU
    // feature caches, the cache's own map) with one operator, then start from an empty cache.
    build_and_drop(1000, C::new(1.0, 0.0));
    plans::set_cache_budget(0);
    assert_eq!(plans::cache_bytes(), 0);

    // 1. The estimates bound the live bytes of what the cache keeps. With a budget that
    //    holds everything, the bytes left after each operator is dropped are its plans (and
    //    the cache's entries, a few hundred bytes each): at most the estimate (per operator,
    //    with 4 KiB for the maps' growth), and over all of them at least half of it (so the
    //    estimate is not vacuous; small plans are dominated by its constant).
    plans::set_cache_budget(usize::MAX);
    let lengths = [
        17,
        64,
        97,
        100,
        257,
        1000,
        1031,
        4096,
        4099,
        10007,
        1 << 15,
        3 << 14,
    ];
    let (mut all_held, mut all_est) = (0, 0);
    for &n in &lengths {
        for lam in [C::new(1.0, 0.0), C::new(-1.0, 0.0), C::new(1e-8, 0.0)] {
            let (l0, c0) = (live(), plans::cache_bytes() as isize);
            build_and_drop(n, lam);
            let (held, est) = (live() - l0, plans::cache_bytes() as isize - c0);
            println!("N = {n}, λ = {lam}: plans {held} bytes live, {est} estimated");
            assert!(
                held <= est + 4096,
                "N = {n}, λ = {lam}: {held} bytes live, {est} estimated"
            );
            all_held += held;
            all_est += est;
        }
    }
    println!("all: {all_held} bytes live, {all_est} estimated");
    assert!(
        2 * all_held >= all_est,
        "{all_held} bytes live, {all_est} estimated"
    );
    plans::set_cache_budget(0);

    // 2. 1000 distinct N under a 16 MiB budget: once every operator is dropped, the cache
    //    (≤ the budget by its estimates, which bound the live bytes) and its bookkeeping are
    //    all that is left. Slack: 1 MiB for the maps' entries (about 100 bytes each for the
    //    ≤ 4000 plans live at a time), allocator rounding and the warm-up's leftovers.
    let budget = 16 << 20;
    plans::set_cache_budget(budget);
    plans::reset_cache_peak();
    let base = live();
    for i in 0..1000 {
        // Lengths 33 … 4026: direct-sum sizes are skipped (no plans); every kernel and
        // many plan lengths (N, 2N − 1 … 2^k, 7-smooth, primes).
        let n = 33 + 4 * i - (i % 3);
        let lam = [C::new(1.0, 0.0), C::new(-1.0, 0.0), C::new(0.0, 1e-9)][i % 3];
        build_and_drop(n, lam);
        assert!(plans::cache_bytes() <= budget);
    }
    let peak = plans::cache_peak_bytes();
    let left = live() - base;
    println!(
        "plan cache: budget {budget} bytes, peak {peak} bytes (estimated), {left} live bytes \
         after 1000 distinct N"
    );
    assert!(peak <= budget);
    assert!(
        left <= (budget + (1 << 20)) as isize,
        "{left} live bytes after 1000 distinct N"
    );

    // 3. A held operator keeps its plans through eviction: with the budget at 0 the cache
    //    holds nothing, the operator still applies them (same result), and a second operator
    //    of the same size plans again.
    let n = 4096;
    let op = LambdaCirculant::new(row(n), C::new(-1.0, 0.0)).unwrap();
    let x = row(n);
    let y = op.apply(&x, Op::Plain).unwrap();
    plans::set_cache_budget(0);
    assert_eq!(plans::cache_bytes(), 0);
    assert_eq!(op.apply(&x, Op::Plain).unwrap(), y);
    let again = LambdaCirculant::new(row(n), C::new(-1.0, 0.0)).unwrap();
    assert_eq!(again.apply(&x, Op::Plain).unwrap(), y);
    drop((op, again));

    // 4. With a budget of 0 nothing stays: after dropping every operator the live bytes
    //    return to where they were (the maps keep their capacity: up to 1 MiB, as above).
    let base = live();
    for n in 500..600 {
        build_and_drop(n, C::new(1.0, 0.0));
    }
    assert!(live() - base <= 1 << 20, "{} bytes left", live() - base);
    plans::set_cache_budget(plans::DEFAULT_CACHE_BUDGET);
}
