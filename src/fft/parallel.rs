//! When one product splits its own work over the rayon pool: from [`PARALLEL_MIN`], on a pool
//! of more than one thread, and not inside a task that must stay on its thread
//! ([`serial`]: a parallel batch's, whose scratch region belongs to the worker running it).
//!
//! A split never changes a result: every entry is computed by the same operations in the same
//! order whichever thread computes it, and the sums the forms return are added in a fixed
//! order (see [`super::radix4`], [`super::four_step`]), so products are bit-identical across
//! thread counts.

use std::cell::Cell;

/// Smallest length L from which a product's passes and transforms run on the rayon pool:
/// below it the hand-off (waking a worker, a join per pass) costs more than half the product
/// saves (measured in docs/performance.md, "One product on every core").
pub(crate) const PARALLEL_MIN: usize = 1 << 17;

thread_local! {
    /// Set while this thread runs a task of a parallel batch ([`serial`]).
    static SERIAL: Cell<bool> = const { Cell::new(false) };
}

/// `f()` with every product it runs on this thread kept on this thread. A parallel batch
/// runs its tasks so: each task uses the scratch region of the worker that runs it, and a
/// product that called into rayon there could have another task of the same batch stolen
/// onto that worker while it waits, which would use the same region; the batch already keeps
/// every thread busy, so nothing is lost.
pub(crate) fn serial<R>(f: impl FnOnce() -> R) -> R {
    /// Restores the previous state, also when `f` panics.
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            SERIAL.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(SERIAL.with(|c| c.replace(true)));
    f()
}

/// Whether a product of length `len` splits its work over the rayon pool (see the module
/// docs).
#[inline]
pub(crate) fn splits(len: usize) -> bool {
    len >= PARALLEL_MIN && !SERIAL.with(Cell::get) && rayon::current_num_threads() > 1
}

/// `f()` on the rayon pool: called from outside the pool, the whole product is handed to it
/// as one job (rayon's global queue allocates a block of 63 job slots per 63 jobs injected
/// from outside, so one injection per product rather than one per pass), and its passes then
/// split on the workers' own queues.
pub(crate) fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    if rayon::current_thread_index().is_some() {
        f()
    } else {
        rayon::scope(|_| f())
    }
}

/// A base pointer that the tasks of one split pass share: each task reads and writes only
/// its own entries (the SAFETY comment at each use says which).
#[derive(Clone, Copy)]
pub(crate) struct Shared<T>(pub(crate) *mut T);

// SAFETY: the tasks sharing the pointer access disjoint entries (see each use).
unsafe impl<T> Send for Shared<T> {}
// SAFETY: as above.
unsafe impl<T> Sync for Shared<T> {}

impl<T> Shared<T> {
    /// The pointer (a method, so that closures capture the `Sync` wrapper, not the field).
    #[inline]
    pub(crate) fn get(self) -> *mut T {
        self.0
    }
}

/// Chunks a pass over `m` entries (a multiple of `unit`) is split into: one per thread of the
/// pool, rounded up to a power of two, at most `m / unit`.
pub(crate) fn chunks(m: usize, unit: usize) -> usize {
    rayon::current_num_threads()
        .next_power_of_two()
        .min((m / unit).max(1))
}

/// A rayon pool of `threads` threads, for the tests that compare thread counts.
#[cfg(test)]
pub(crate) fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Inside `serial` (nested too) nothing splits; outside, lengths from PARALLEL_MIN split
    /// on a pool of two threads and never on a pool of one.
    #[test]
    fn splits_only_where_allowed() {
        let (one, two) = (pool(1), pool(2));
        two.install(|| {
            assert!(splits(PARALLEL_MIN) && !splits(PARALLEL_MIN / 2));
            serial(|| {
                assert!(!splits(PARALLEL_MIN));
                serial(|| assert!(!splits(PARALLEL_MIN)));
                assert!(!splits(PARALLEL_MIN));
            });
            assert!(splits(PARALLEL_MIN));
        });
        one.install(|| assert!(!splits(PARALLEL_MIN)));
    }
}
