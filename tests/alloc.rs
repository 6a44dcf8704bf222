//! Products (single, transposed, adjoint, batched, parallel batches included) allocate
//! nothing after their first call (rayon's job queue aside, see `injected`): counted with a
//! #[global_allocator] (this test binary's own) on **every** thread, the rayon pool's included. The same allocator's count of live
//! bytes shows that an operator holds O(N) memory. This file holds one test, so no other test
//! runs beside it while it counts.

use lambdacirc::{Complex64 as C, LambdaCirculant, Method, Op};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
/// Bytes allocated and not yet freed.
static LIVE: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; the counter is a static atomic, so counting never
// allocates or re-enters the allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, SeqCst);
        LIVE.fetch_add(layout.size(), SeqCst);
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, SeqCst);
        LIVE.fetch_add(layout.size(), SeqCst);
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, SeqCst);
        LIVE.fetch_add(new_size, SeqCst);
        LIVE.fetch_sub(layout.size(), SeqCst);
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), SeqCst);
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations<F: FnMut()>(mut f: F) -> usize {
    let before = ALLOCS.load(SeqCst);
    f();
    ALLOCS.load(SeqCst) - before
}

#[test]
fn products_allocate_nothing_after_the_first_call() {
    // Start the rayon pool and wait until every worker has run: a worker that is still
    // starting allocates, concurrently with whatever is being counted.
    rayon::broadcast(|_| ());
    let c = |re: f64, im: f64| C::new(re, im);
    let cases = [
        (12usize, c(0.3, 0.2), Method::Direct),
        (64, c(1.0, 0.0), Method::Diagonal),
        (1000, c(-1.0, 0.0), Method::Diagonal),
        (4096, c(0.0, 1.0), Method::Diagonal),
        (1024, c(1e-8, 0.0), Method::Convolution),
        (4099, c(1.0, 0.0), Method::Convolution),
        (4099, c(1e12, 0.0), Method::Convolution),
        // tfhe-fft's unordered pair, the radix-4 form (scaled, and unscaled from 2^16 or 2^17,
        // with the split kernel's two parts), and the factored (four-step) form.
        (1 << 15, c(1.0, 0.0), Method::Diagonal),
        (1 << 18, c(-1.0, 0.0), Method::Diagonal),
        (1 << 18, c(1e-8, 0.0), Method::Convolution),
        (3 << 16, c(-1.0, 0.0), Method::Diagonal),
    ];
    for (n, lam, method) in cases {
        let row: Vec<C> = (0..n)
            .map(|k| c((k as f64).sin(), 1.0 / (k + 1) as f64))
            .collect();
        let x: Vec<C> = (0..n).map(|k| c((k as f64).cos(), 0.5)).collect();
        let mut y = vec![c(0.0, 0.0); n];
        let mut op = None;
        let live = LIVE.load(SeqCst);
        // The counter works: building an operator allocates.
        assert!(allocations(|| op = Some(LambdaCirculant::new(row.clone(), lam).unwrap())) > 0);
        let op = op.unwrap();
        assert_eq!(op.method(), method);
        // First calls warm the scratch cache.
        op.apply_into(&x, &mut y, Op::Plain).unwrap();
        // O(N) memory, never a dense matrix: the operator with its warm scratch, and the FFT
        // plans its first build of a length adds to the process's cache, hold at most 32
        // complex numbers per entry of the row (kernels of length L < 4N; measured: 4.3–21.8,
        // the most for the first N = 4099, which plans length 8192), where the dense N×N
        // matrix would hold N.
        let held = LIVE.load(SeqCst).saturating_sub(live);
        assert!(
            held <= 32 * std::mem::size_of::<C>() * n + 4096,
            "N = {n}, λ = {lam}: the operator holds {held} bytes"
        );
        let warm = y.clone();
        let count = allocations(|| {
            for _ in 0..10 {
                op.apply_into(&x, &mut y, Op::Plain).unwrap();
            }
        });
        assert!(
            count <= injected(n, 10),
            "apply_into, N = {n}, λ = {lam}: {count}"
        );
        assert_eq!(y, warm);
        // The first transposed product grows the pooled scratch by N (the reversed input).
        op.apply_into(&x, &mut y, Op::Transpose).unwrap();
        let count = allocations(|| {
            op.apply_into(&x, &mut y, Op::Transpose).unwrap();
            op.apply_into(&x, &mut y, Op::Adjoint).unwrap();
            op.apply_into(&x, &mut y, Op::Plain).unwrap();
        });
        assert!(
            count <= injected(n, 3),
            "transpose/adjoint/product, N = {n}, λ = {lam}: {count}"
        );
        // A batch of two: on the calling thread up to 2^15 points, on the rayon pool beyond.
        let xb: Vec<C> = x.iter().chain(&x).copied().collect();
        let mut yb = vec![c(0.0, 0.0); 2 * n];
        batch_allocates_nothing(&op, &xb, &mut yb, &format!("N = {n}, λ = {lam}"));
        // Caller-provided scratch: never allocates, even on the first call.
        let mut s = vec![c(0.0, 0.0); op.scratch_len::<C>().unwrap()];
        let count = allocations(|| {
            op.apply_with_scratch(&x, &mut y, &mut s, Op::Plain)
                .unwrap()
        });
        assert!(
            count <= injected(n, 1),
            "apply_with_scratch, N = {n}, λ = {lam}: {count}"
        );
        assert_eq!(y, warm);
        // scratch_len() is enough for the transposed products and batches too.
        let count = allocations(|| {
            op.apply_with_scratch(&x, &mut y, &mut s, Op::Adjoint)
                .unwrap();
            op.apply_with_scratch(&xb, &mut yb, &mut s, Op::Transpose)
                .unwrap()
        });
        assert!(
            count <= injected(n, 2),
            "apply_with_scratch Φᴴ, Φᵀ batch, N = {n}, λ = {lam}: {count}"
        );
    }
    // The benchmarked batch shapes, each split across the pool (≥ 2^15 points per call).
    for (b, n) in [(4096usize, 64usize), (64, 16384)] {
        let row: Vec<C> = (0..n).map(|k| c(1.0 / (k + 1) as f64, 0.3)).collect();
        let op = LambdaCirculant::new(row, c(-1.0, 0.0)).unwrap();
        let x: Vec<C> = (0..b * n).map(|k| c((k as f64).cos(), 0.5)).collect();
        let mut y = vec![c(0.0, 0.0); b * n];
        batch_allocates_nothing(&op, &x, &mut y, &format!("{b} × {n}"));
    }
}

/// The allocations allowed in `calls` products of size N: none, except rayon's for the
/// products from 2^17 on, which split over the pool (src/fft/parallel.rs) and so are one job
/// each injected into rayon's global queue from this thread, which allocates one block of 63
/// job slots per 63 jobs (see [`batch_allocates_nothing`]): at most one per 63 calls, rounded
/// up.
fn injected(n: usize, calls: usize) -> usize {
    if n >= 1 << 17 {
        calls.div_ceil(63)
    } else {
        0
    }
}

/// After their first call (which starts the rayon pool and takes one scratch buffer with a
/// region per worker), batched products allocate nothing of their own on any thread,
/// whichever workers run the tasks. A batch of more than 2^15 points is split across the rayon
/// pool, and rayon's global job queue (`crossbeam_deque::Injector`) allocates one block of 63
/// job slots (1520 bytes) per 63 jobs injected from a thread outside the pool, i.e. at most
/// one allocation per 63 calls: that is the only allowance, checked over 126 calls.
fn batch_allocates_nothing(op: &LambdaCirculant, x: &[C], y: &mut [C], what: &str) {
    op.apply_into(x, y, Op::Plain).unwrap();
    let warm = y.to_vec();
    let (calls, allowed) = if x.len() > 1 << 15 { (126, 2) } else { (5, 0) };
    let count = allocations(|| {
        for _ in 0..calls {
            op.apply_into(x, y, Op::Plain).unwrap();
        }
    });
    assert!(
        count <= allowed,
        "batch, {what}: {count} allocations in {calls} calls"
    );
    assert_eq!(y, &warm[..]);
}
