//! `apply_into` (and the transposed/adjoint/small-batch products) allocate nothing after
//! their first call: counted with a #[global_allocator] (this test binary's own).

use lambdacirc::{Complex64 as C, LambdaCirculant, Method};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread, so that the test harness's own threads do not disturb the count.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; the counter is a const-initialised thread local
// without a destructor, so touching it never allocates or re-enters the allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations<F: FnMut()>(mut f: F) -> usize {
    let before = ALLOCS.with(|c| c.get());
    f();
    ALLOCS.with(|c| c.get()) - before
}

#[test]
fn products_allocate_nothing_after_the_first_call() {
    let c = |re: f64, im: f64| C::new(re, im);
    let cases = [
        (12usize, c(0.3, 0.2), Method::Direct),
        (64, c(1.0, 0.0), Method::Diagonal),
        (1000, c(-1.0, 0.0), Method::Diagonal),
        (4096, c(0.0, 1.0), Method::Diagonal),
        (1024, c(1e-8, 0.0), Method::Convolution),
        (4099, c(1.0, 0.0), Method::Convolution),
        (4099, c(1e12, 0.0), Method::Convolution),
        // The factored (four-step) form of the FFT kernels.
        (1 << 18, c(-1.0, 0.0), Method::Diagonal),
        (1 << 18, c(1e-8, 0.0), Method::Convolution),
    ];
    for (n, lam, method) in cases {
        let row: Vec<C> = (0..n)
            .map(|k| c((k as f64).sin(), 1.0 / (k + 1) as f64))
            .collect();
        let x: Vec<C> = (0..n).map(|k| c((k as f64).cos(), 0.5)).collect();
        let mut y = vec![c(0.0, 0.0); n];
        let mut op = None;
        // The counter works: building an operator allocates.
        assert!(allocations(|| op = Some(LambdaCirculant::new(row.clone(), lam).unwrap())) > 0);
        let op = op.unwrap();
        assert_eq!(op.method(), method);
        // First calls warm the scratch cache.
        op.apply_into(&x, &mut y).unwrap();
        let warm = y.clone();
        let count = allocations(|| {
            for _ in 0..10 {
                op.apply_into(&x, &mut y).unwrap();
            }
        });
        assert_eq!(count, 0, "apply_into, N = {n}, λ = {lam}");
        assert_eq!(y, warm);
        let count = allocations(|| {
            op.apply_transpose_into(&x, &mut y).unwrap();
            op.apply_adjoint_into(&x, &mut y).unwrap();
        });
        assert_eq!(count, 0, "transpose/adjoint, N = {n}, λ = {lam}");
        // A small batch (≤ 2^15 points) runs on the calling thread with the same scratch;
        // larger ones are handed to the rayon pool, whose job hand-off allocates.
        if 2 * n <= 1 << 15 {
            let xb: Vec<C> = x.iter().chain(&x).copied().collect();
            let mut yb = vec![c(0.0, 0.0); 2 * n];
            let count = allocations(|| op.apply_batch_into(&xb, &mut yb).unwrap());
            assert_eq!(count, 0, "batch, N = {n}, λ = {lam}");
        }
        // Caller-provided scratch: never allocates, even on the first call.
        let mut s = vec![c(0.0, 0.0); op.scratch_len()];
        let count = allocations(|| op.apply_with_scratch(&x, &mut y, &mut s).unwrap());
        assert_eq!(count, 0, "apply_with_scratch, N = {n}, λ = {lam}");
        assert_eq!(y, warm);
    }
}
