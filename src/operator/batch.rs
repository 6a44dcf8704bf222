//! Running the kernel over x holding one or several vectors of length N back to back: one
//! vector directly, a batch serially or split over the rayon pool (each worker with its own
//! region of one pooled scratch buffer), then the pass that scales the results back and
//! takes the slow path of [`range`](super::range) where a vector needs it.

use super::kernel::{Kernel, Op};
use super::range::{needs_rescale, rescale_exponent};
use super::scratch::{Regions, ScratchCache};
use crate::alloc::{checked_len, try_with_capacity};
use crate::error::{check_finite, Error, Result};
use crate::pow2::{max_exponent, scale_pow2};
use num_complex::Complex64;

type C = Complex64;

/// What the products of one operator need: its kernel (on 2^−exp·Φ), N and its scratch pool.
#[derive(Clone, Copy)]
pub(super) struct Batch<'a> {
    pub(super) kernel: &'a Kernel,
    pub(super) exp: i32,
    pub(super) n: usize,
    pub(super) pool: &'a ScratchCache,
}

impl Batch<'_> {
    /// Scratch for one vector's product with `op`.
    fn scratch_len_for(&self, op: Op) -> usize {
        self.kernel.scratch_len_for(self.n, op)
    }

    /// `op` applied to each vector of x into y, with pooled scratch; batches large enough to
    /// pay for the hand-off run on the rayon pool. On error the contents of `y` are
    /// unspecified.
    pub(super) fn run(self, x: &[C], y: &mut [C], op: Op) -> Result<()> {
        let n = self.n;
        if x.len() == n {
            // One vector: skip the three integer divisions below (a measurable share of a
            // small product).
            return self.pooled(x, y, op);
        }
        self.check_shape(x, y)?;
        let rows = x.len() / n;
        // Split only when each task has enough work to pay for the hand-off (~32k points).
        const MIN_POINTS_PER_TASK: usize = 1 << 15;
        let per_task = (MIN_POINTS_PER_TASK / n).max(1);
        let workers = rayon::current_num_threads();
        let needs_rescale = if rows <= per_task || workers == 1 {
            self.rows(x, y, op)?
        } else {
            use rayon::prelude::*;
            // One pooled buffer holds a scratch region for each worker of the current pool,
            // so that a warm operator's parallel batches allocate nothing, whichever workers
            // happen to run their tasks.
            // Regions start 128 bytes apart at least (padding `GAP`), so that no cache line
            // is written by two workers (adjacent regions run a batch at the serial speed).
            const GAP: usize = 8;
            let len = self.scratch_len_for(op);
            let stride = len.next_multiple_of(GAP) + GAP;
            let all_len = checked_len::<C>("the batch's scratch", "", workers, stride)?;
            let mut all = self.pool.take(all_len)?;
            let regions = Regions::new(all.as_mut_ptr());
            let needs_rescale = x
                .par_chunks(per_task * n)
                .zip(y.par_chunks_mut(per_task * n))
                .map(|(xs, ys)| match rayon::current_thread_index() {
                    Some(i) if i < workers => {
                        // SAFETY: `all` holds workers·stride entries and outlives the parallel
                        // iterator. Worker i of the pool uses only region i; a worker runs one
                        // task at a time to completion (`rows_with` never calls into rayon, so
                        // no other task is stolen onto this thread while it runs), and the
                        // index of a thread is unique within its pool, so tasks that run at
                        // the same time have disjoint regions (len ≤ stride).
                        let s =
                            unsafe { std::slice::from_raw_parts_mut(regions.at(i * stride), len) };
                        Ok(self.rows_with(xs, ys, s, op))
                    }
                    _ => self.rows(xs, ys, op),
                })
                .reduce(|| Ok(false), |a, b| Ok(a? | b?));
            self.pool.give(all);
            needs_rescale?
        };
        self.finish(x, y, op, needs_rescale, None)
    }

    /// `op` applied to each vector of x into y, serially, with the caller's scratch (never
    /// locks; allocates only on the slow path). On error the contents of `y` are unspecified.
    pub(super) fn run_with_scratch(
        self,
        x: &[C],
        y: &mut [C],
        scratch: &mut [C],
        op: Op,
    ) -> Result<()> {
        self.check_shape(x, y)?;
        let len = self.scratch_len_for(op);
        if scratch.len() < len {
            return Err(Error::LengthMismatch {
                expected: len,
                actual: scratch.len(),
            });
        }
        let needs_rescale = self.rows_with(x, y, scratch, op);
        self.finish(x, y, op, needs_rescale, Some(scratch))
    }

    /// A product without the shape checks (callers inside the crate have checked), serially
    /// with pooled scratch; errors only for a non-finite x or when the scratch cannot be
    /// allocated.
    pub(super) fn run_unchecked(self, x: &[C], y: &mut [C], op: Op) -> Result<()> {
        let needs_rescale = self.rows(x, y, op)?;
        self.finish(x, y, op, needs_rescale, None)
    }

    /// One vector with pooled scratch.
    fn pooled(self, x: &[C], y: &mut [C], op: Op) -> Result<()> {
        self.check_len(x, y)?;
        let needs_rescale = self.rows(x, y, op)?;
        self.finish(x, y, op, needs_rescale, None)
    }

    /// x and y of length N.
    fn check_len(&self, x: &[C], y: &[C]) -> Result<()> {
        let n = self.n;
        if x.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: x.len(),
            });
        }
        if y.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: y.len(),
            });
        }
        Ok(())
    }

    /// x of a length that is a multiple of N ([`Error::BatchShape`] otherwise, naming both),
    /// and y of x's length.
    fn check_shape(&self, x: &[C], y: &[C]) -> Result<()> {
        let n = self.n;
        if x.len() == n {
            return self.check_len(x, y);
        }
        if !x.len().is_multiple_of(n) {
            return Err(Error::BatchShape { n, len: x.len() });
        }
        if y.len() != x.len() {
            return Err(Error::LengthMismatch {
                expected: x.len(),
                actual: y.len(),
            });
        }
        Ok(())
    }

    /// Products of consecutive rows with one pooled scratch buffer; whether some row needs
    /// the slow path ([`finish`](Self::finish)).
    fn rows(&self, x: &[C], y: &mut [C], op: Op) -> Result<bool> {
        let mut s = self.pool.take(self.scratch_len_for(op))?;
        let needs_rescale = self.rows_with(x, y, &mut s, op);
        self.pool.give(s);
        Ok(needs_rescale)
    }

    /// Products of consecutive rows with the given scratch (≥ scratch_len_for(op)); whether
    /// some row needs the slow path.
    fn rows_with(&self, x: &[C], y: &mut [C], s: &mut [C], op: Op) -> bool {
        let n = self.n;
        if x.len() == n {
            return needs_rescale(self.kernel.apply(x, y, s, op));
        }
        let mut any = false;
        for (xi, yi) in x.chunks_exact(n).zip(y.chunks_exact_mut(n)) {
            any |= needs_rescale(self.kernel.apply(xi, yi, s, op));
        }
        any
    }

    /// After the kernels ran on every row of x into y: the scaling back by 2^exp of an
    /// operator with extreme entries, and the slow path of "Range" when some row
    /// `needs_rescale`: x is checked for non-finite entries ([`Error::NonFinite`] with the
    /// index), and each row whose largest part lies outside [2^−400, 2^400)
    /// ([`rescale_exponent`]) is recomputed on x·2^−t and scaled by 2^(exp+t). `scratch`: the
    /// caller's, or None for a pooled one.
    fn finish(
        &self,
        x: &[C],
        y: &mut [C],
        op: Op,
        needs_rescale: bool,
        scratch: Option<&mut [C]>,
    ) -> Result<()> {
        if !needs_rescale {
            scale_pow2(y, self.exp);
            return Ok(());
        }
        check_finite("x", x)?;
        let n = self.n;
        let mut pooled: Option<Box<Vec<C>>> = None;
        let mut scaled: Vec<C> = Vec::new();
        let mut scratch = scratch;
        for (xi, yi) in x.chunks_exact(n).zip(y.chunks_exact_mut(n)) {
            match rescale_exponent(max_exponent(xi)) {
                Some(t) => {
                    if scaled.is_empty() {
                        scaled = try_with_capacity("the rescaled x", "", n)?;
                    }
                    scaled.clear();
                    scaled.extend_from_slice(xi);
                    scale_pow2(&mut scaled, -t);
                    let s: &mut [C] = match (scratch.as_deref_mut(), &mut pooled) {
                        (Some(s), _) => s,
                        (None, Some(b)) => b.as_mut_slice(),
                        (None, p @ None) => p
                            .insert(self.pool.take(self.scratch_len_for(op))?)
                            .as_mut_slice(),
                    };
                    self.kernel.apply(&scaled, yi, s, op);
                    // exp + t cannot overflow: both are exponents of doubles.
                    scale_pow2(yi, self.exp + t);
                }
                None => scale_pow2(yi, self.exp),
            }
        }
        if let Some(s) = pooled {
            self.pool.give(s);
        }
        Ok(())
    }
}
