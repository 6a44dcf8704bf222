//! Running a kernel over x holding one or several vectors of length N back to back, for
//! complex and real data alike (one driver generic over the field, [`RowKernel`]): one
//! vector directly, a batch serially or split over the rayon pool (each worker with its own
//! region of one pooled scratch buffer), then the pass that scales the results back and
//! takes the slow path of [`range`](super::range) where a vector needs it.

use super::choice::{Kernel, Op};
use super::range::{needs_rescale, rescale_exponent};
use super::real::RealKernel;
use super::scratch::{Regions, ScratchCache};
use crate::alloc::{checked_len, try_with_capacity};
use crate::error::{Error, Result};
use crate::pow2::{ilogb, max_exponent, pow2, scalbn, scale_pow2};
use crate::scalar::Scalar;
use num_complex::Complex64;

type C = Complex64;

/// The per-field pieces of the driver: scaling by 2^e and the largest exponent of a vector.
pub(crate) trait Entry: Scalar {
    /// v_k ·= 2^e, each rounded once; nothing for e = 0.
    fn scale_pow2(v: &mut [Self], e: i32);
    /// ⌊log₂ of the largest part⌋, `None` when every entry is 0 (v finite).
    fn max_exponent(v: &[Self]) -> Option<i32>;
}

impl Entry for C {
    fn scale_pow2(v: &mut [C], e: i32) {
        scale_pow2(v, e);
    }
    fn max_exponent(v: &[C]) -> Option<i32> {
        max_exponent(v)
    }
}

impl Entry for f64 {
    fn scale_pow2(v: &mut [f64], e: i32) {
        if e == 0 {
        } else if (-1022..=1023).contains(&e) {
            let f = pow2(e);
            v.iter_mut().for_each(|z| *z *= f);
        } else {
            v.iter_mut().for_each(|z| *z = scalbn(*z, e));
        }
    }
    fn max_exponent(v: &[f64]) -> Option<i32> {
        let m = v.iter().fold(0.0f64, |m, z| m.max(z.abs()));
        (m > 0.0).then(|| ilogb(m))
    }
}

/// A kernel mapping one vector of length N of the field S with complex scratch (the real
/// kernels carve their real buffers out of it). Inside [`crate::fft::serial`] its products
/// never call into rayon (the parallel batches below rely on it); outside, one long product
/// may split over the pool (`src/fft/parallel.rs`).
pub(crate) trait RowKernel<S: Entry>: Sync {
    /// Scratch for one vector's product with `op`.
    fn scratch_len_for(&self, n: usize, op: Op) -> usize;
    /// y = op(Φ)·x for one vector; returns what [`needs_rescale`] reads.
    fn apply_row(&self, x: &[S], y: &mut [S], s: &mut [C], op: Op) -> Result<f64>;
}

impl RowKernel<C> for Kernel {
    #[inline]
    fn scratch_len_for(&self, n: usize, op: Op) -> usize {
        Kernel::scratch_len_for(self, n, op)
    }
    #[inline]
    fn apply_row(&self, x: &[C], y: &mut [C], s: &mut [C], op: Op) -> Result<f64> {
        Ok(self.apply(x, y, s, op))
    }
}

impl RowKernel<f64> for RealKernel {
    #[inline]
    fn scratch_len_for(&self, n: usize, op: Op) -> usize {
        RealKernel::scratch_len_for(self, n, op)
    }
    #[inline]
    fn apply_row(&self, x: &[f64], y: &mut [f64], s: &mut [C], op: Op) -> Result<f64> {
        self.apply(x, y, s, op)
    }
}

/// What the products of one operator need: its kernel (on 2^−exp·Φ), N and its scratch pool.
pub(crate) struct Batch<'a, K> {
    pub(crate) kernel: &'a K,
    pub(crate) exp: i32,
    pub(crate) n: usize,
    pub(crate) pool: &'a ScratchCache,
}

impl<K> Clone for Batch<'_, K> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<K> Copy for Batch<'_, K> {}

impl<K> Batch<'_, K> {
    /// Scratch for one vector's product with `op`.
    pub(crate) fn scratch_len_for<S: Entry>(&self, op: Op) -> usize
    where
        K: RowKernel<S>,
    {
        self.kernel.scratch_len_for(self.n, op)
    }

    /// `op` applied to each vector of x into y, with pooled scratch; batches large enough to
    /// pay for the hand-off run on the rayon pool. On error the contents of `y` are
    /// unspecified.
    pub(crate) fn run<S: Entry>(self, x: &[S], y: &mut [S], op: Op) -> Result<()>
    where
        K: RowKernel<S>,
    {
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
            let len = self.scratch_len_for::<S>(op);
            let stride = len.next_multiple_of(GAP) + GAP;
            let all_len = checked_len::<C>("the batch's scratch", "", workers, stride)?;
            let mut all = self.pool.take(all_len)?;
            let regions = Regions::new(all.as_mut_ptr());
            let needs_rescale = x
                .par_chunks(per_task * n)
                .zip(y.par_chunks_mut(per_task * n))
                // Each task keeps its products on its thread (`serial`): the batch already
                // uses every worker, and a product waiting on a split could have another task
                // of this batch stolen onto its worker, which would reuse its region.
                .map(|(xs, ys)| {
                    crate::fft::serial(|| match rayon::current_thread_index() {
                        Some(i) if i < workers => {
                            // SAFETY: `all` holds workers·stride entries and outlives the parallel
                            // iterator. Worker i of the pool uses only region i; a worker runs one
                            // task at a time to completion (`rows_with` never calls into rayon, by
                            // the contract of `RowKernel`: the real kernels' inner complex products
                            // are single vectors, which run on the calling thread; so no other
                            // task is stolen onto this thread while it runs; `serial` keeps the
                            // long products' splits off), and the
                            // index of a thread is unique within its pool, so tasks that run at
                            // the same time have disjoint regions (len ≤ stride).
                            let s = unsafe {
                                std::slice::from_raw_parts_mut(regions.at(i * stride), len)
                            };
                            self.rows_with(xs, ys, s, op)
                        }
                        _ => self.rows(xs, ys, op),
                    })
                })
                .reduce(|| Ok(false), |a, b| Ok(a? | b?));
            self.pool.give(all);
            needs_rescale?
        };
        self.finish(x, y, op, needs_rescale, None)
    }

    /// `op` applied to each vector of x into y, serially, with the caller's scratch (never
    /// locks; allocates only on the slow path). On error the contents of `y` are unspecified.
    pub(crate) fn run_with_scratch<S: Entry>(
        self,
        x: &[S],
        y: &mut [S],
        scratch: &mut [C],
        op: Op,
    ) -> Result<()>
    where
        K: RowKernel<S>,
    {
        self.check_shape(x, y)?;
        let len = self.scratch_len_for::<S>(op);
        if scratch.len() < len {
            return Err(Error::LengthMismatch {
                expected: len,
                actual: scratch.len(),
            });
        }
        let needs_rescale = self.rows_with(x, y, scratch, op)?;
        self.finish(x, y, op, needs_rescale, Some(scratch))
    }

    /// A product without the shape checks (callers inside the crate have checked), serially
    /// with pooled scratch; errors only for a non-finite x or when the scratch cannot be
    /// allocated.
    pub(crate) fn run_unchecked<S: Entry>(self, x: &[S], y: &mut [S], op: Op) -> Result<()>
    where
        K: RowKernel<S>,
    {
        let needs_rescale = self.rows(x, y, op)?;
        self.finish(x, y, op, needs_rescale, None)
    }

    /// One vector with pooled scratch.
    fn pooled<S: Entry>(self, x: &[S], y: &mut [S], op: Op) -> Result<()>
    where
        K: RowKernel<S>,
    {
        self.check_len(x, y)?;
        let needs_rescale = self.rows(x, y, op)?;
        self.finish(x, y, op, needs_rescale, None)
    }

    /// x and y of length N.
    fn check_len<S>(&self, x: &[S], y: &[S]) -> Result<()> {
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
    /// and y of x's length; an empty x is an empty complex batch, but for real data
    /// [`Error::LengthMismatch`] (the real products refuse it).
    fn check_shape<S: Entry>(&self, x: &[S], y: &[S]) -> Result<()> {
        let n = self.n;
        if x.len() == n {
            return self.check_len(x, y);
        }
        if !x.len().is_multiple_of(n) {
            return Err(Error::BatchShape { n, len: x.len() });
        }
        if S::REAL && x.is_empty() {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: 0,
            });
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
    fn rows<S: Entry>(&self, x: &[S], y: &mut [S], op: Op) -> Result<bool>
    where
        K: RowKernel<S>,
    {
        let mut s = self.pool.take(self.scratch_len_for::<S>(op))?;
        let needs_rescale = self.rows_with(x, y, &mut s, op);
        self.pool.give(s);
        needs_rescale
    }

    /// Products of consecutive rows with the given scratch (≥ scratch_len_for(op)); whether
    /// some row needs the slow path.
    fn rows_with<S: Entry>(&self, x: &[S], y: &mut [S], s: &mut [C], op: Op) -> Result<bool>
    where
        K: RowKernel<S>,
    {
        let n = self.n;
        if x.len() == n {
            return Ok(needs_rescale(self.kernel.apply_row(x, y, s, op)?));
        }
        let mut any = false;
        for (xi, yi) in x.chunks_exact(n).zip(y.chunks_exact_mut(n)) {
            any |= needs_rescale(self.kernel.apply_row(xi, yi, s, op)?);
        }
        Ok(any)
    }

    /// After the kernels ran on every row of x into y: the scaling back by 2^exp of an
    /// operator with extreme entries, and the slow path of "Range" when some row
    /// `needs_rescale`: x is checked for non-finite entries ([`Error::NonFinite`] with the
    /// index), and each row whose largest part lies outside [2^−400, 2^400)
    /// ([`rescale_exponent`]) is recomputed on x·2^−t and scaled by 2^(exp+t). `scratch`: the
    /// caller's, or None for a pooled one.
    fn finish<S: Entry>(
        &self,
        x: &[S],
        y: &mut [S],
        op: Op,
        needs_rescale: bool,
        scratch: Option<&mut [C]>,
    ) -> Result<()>
    where
        K: RowKernel<S>,
    {
        if !needs_rescale {
            S::scale_pow2(y, self.exp);
            return Ok(());
        }
        if let Some(index) = x.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "x", index });
        }
        let n = self.n;
        let mut pooled: Option<Box<Vec<C>>> = None;
        let mut scaled: Vec<S> = Vec::new();
        let mut scratch = scratch;
        for (xi, yi) in x.chunks_exact(n).zip(y.chunks_exact_mut(n)) {
            match rescale_exponent(S::max_exponent(xi)) {
                Some(t) => {
                    if scaled.is_empty() {
                        scaled = try_with_capacity("the rescaled x", "", n)?;
                    }
                    scaled.clear();
                    scaled.extend_from_slice(xi);
                    S::scale_pow2(&mut scaled, -t);
                    let s: &mut [C] = match (scratch.as_deref_mut(), &mut pooled) {
                        (Some(s), _) => s,
                        (None, Some(b)) => b.as_mut_slice(),
                        (None, p @ None) => p
                            .insert(self.pool.take(self.scratch_len_for::<S>(op))?)
                            .as_mut_slice(),
                    };
                    self.kernel.apply_row(&scaled, yi, s, op)?;
                    // exp + t cannot overflow: both are exponents of doubles.
                    S::scale_pow2(yi, self.exp + t);
                }
                None => S::scale_pow2(yi, self.exp),
            }
        }
        if let Some(s) = pooled {
            self.pool.give(s);
        }
        Ok(())
    }
}
