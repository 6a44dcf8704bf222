//! The real-data products allocate nothing after their first call (one vector, a serial
//! batch, transposed, with the caller's scratch), counted with this test binary's own
//! #[global_allocator] on every thread. One test in the file, so nothing runs beside it.

use lambdacirc::{Complex64 as C, LambdaCirculant, Op};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; the counter is a static atomic.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, SeqCst);
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, SeqCst);
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, SeqCst);
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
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
fn real_products_allocate_nothing_after_the_first_call() {
    // Start the rayon pool and wait until every worker has run, as tests/alloc.rs does: a
    // worker still starting allocates (its deque, its thread data) on its own thread, inside
    // a measured window.
    rayon::broadcast(|_| ());
    // Every kernel form: direct, circulant (realfft; CRT from 4096), skew (packed), split,
    // zero-padded convolution (aliased power of two at 4099), D-scaled.
    let cases = [
        (12usize, 0.3),
        (64, 1.0),
        (1000, -1.0),
        (8192, 1.0),
        (8192, -1.0),
        (8192, 3.0),
        (4096, 1e-6),
        (135, -2.0),
        (4099, 1.0),
        (1001, 0.0),
    ];
    for (n, lam) in cases {
        let row: Vec<C> = (0..n)
            .map(|k| C::new((k as f64).sin() + 0.5, 0.0))
            .collect();
        let op = LambdaCirculant::new(row, C::new(lam, 0.0)).unwrap();
        let x: Vec<f64> = (0..3 * n).map(|k| (k as f64 * 0.37).cos()).collect();
        let mut y = vec![0.0; 3 * n];
        let mut s = vec![C::new(0.0, 0.0); op.scratch_len::<f64>().unwrap()];
        for op_kind in [Op::Plain, Op::Transpose] {
            // Warm up: the kernel, the pool's buffer (grown for the transposed products).
            op.apply_into(&x[..n], &mut y[..n], op_kind).unwrap();
            op.apply_into(&x, &mut y, op_kind).unwrap();
            let a = allocations(|| {
                op.apply_into(&x[..n], &mut y[..n], op_kind).unwrap();
                op.apply_into(&x, &mut y, op_kind).unwrap();
                op.apply_with_scratch(&x, &mut y, &mut s, op_kind).unwrap();
            });
            assert_eq!(a, 0, "n={n} λ={lam} {op_kind:?}");
        }
    }
}
