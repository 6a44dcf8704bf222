//! d-dimensional FFTs of C-order arrays: a 1-D rustfft plan along each axis (from the
//! crate's plan cache, `src/fft/plans.rs`), run with `process_with_scratch` on contiguous
//! rows. The last axis is contiguous; along another axis, blocks of [`BLOCK`] columns are
//! gathered into contiguous rows, transformed together and scattered back, so every pass
//! reads and writes runs of [`BLOCK`] adjacent values. Arrays of at least [`PARALLEL_MIN`]
//! values split each pass over the rayon pool (rows, or column blocks, in contiguous shares
//! per worker), each worker with its own region of the caller's scratch: the FFTs are
//! independent, so the result is bit-identical to the serial pass. A convolution
//! ([`Axes::convolve`]) also runs the caller's copy-in and copy-out of each row of the last
//! axis ([`Rows`]) in its first and last passes, so no part of a product is serial.

use super::columns::{gather, gather_raw, scatter, scatter_raw};
use crate::alloc::{try_filled, try_with_capacity};
use crate::error::Result;
use crate::fft::plan;
use num_complex::Complex64;
use rustfft::{Fft, FftDirection};
use std::sync::Arc;

type C = Complex64;

/// Columns gathered per pass along a strided axis (16 complex values: four cache lines).
const BLOCK: usize = 16;

/// Arrays of at least this many values run each pass on the rayon pool (2^15: below it the
/// hand-off costs more than a share of the pass).
pub(super) const PARALLEL_MIN: usize = 1 << 15;

/// The gather buffer of a pass of length `len` along the axis of stride `inner`: BLOCK
/// columns at most, none for the contiguous axis.
fn gather_len(len: usize, inner: usize) -> usize {
    if inner == 1 {
        0
    } else {
        BLOCK.min(inner) * len
    }
}

/// A function of a row of the contiguous last axis: its index (C order over the earlier
/// axes) and its values.
pub(crate) type RowFn<'a> = &'a (dyn Fn(usize, &mut [C]) + Sync);

/// What a convolution does with each row of the contiguous last axis besides its FFTs:
/// `load` fills it before its first FFT, `store` finishes it after its last inverse FFT,
/// each in the pass that already holds the row (on the worker that transforms it).
#[derive(Clone, Copy, Default)]
pub(crate) struct Rows<'a> {
    /// Fills row r (its values before are unspecified).
    pub(crate) load: Option<RowFn<'a>>,
    /// Finishes row r (its values are the convolution's).
    pub(crate) store: Option<RowFn<'a>>,
}

impl Rows<'_> {
    fn is_empty(&self) -> bool {
        self.load.is_none() && self.store.is_none()
    }
}

/// A pointer into the array shared by the workers of a strided pass, each of which touches
/// only its own columns.
#[derive(Clone, Copy)]
struct Shared(*mut C);
// SAFETY: the workers of `Pass::parallel` access disjoint columns (see there).
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

/// Forward and inverse plans along each axis of an array of shape `dims`.
#[derive(Clone)]
pub(crate) struct Axes {
    dims: Vec<usize>,
    fwd: Vec<Arc<dyn Fft<f64>>>,
    inv: Vec<Arc<dyn Fft<f64>>>,
    /// One worker's scratch.
    scratch: usize,
    /// Workers a pass splits over (1: serial).
    workers: usize,
}

impl Axes {
    /// The plans for `dims` (every entry ≥ 1).
    pub(crate) fn new(dims: &[usize]) -> Self {
        let fwd: Vec<_> = dims
            .iter()
            .map(|&n| plan(n, FftDirection::Forward))
            .collect();
        let inv: Vec<_> = dims
            .iter()
            .map(|&n| plan(n, FftDirection::Inverse))
            .collect();
        let fft_scratch = fwd
            .iter()
            .chain(&inv)
            .map(|p| p.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        // The gather buffer of a strided axis holds min(BLOCK, inner) of its columns; the
        // contiguous last axis is transformed in place and needs none (a single long axis
        // would otherwise reserve BLOCK times the array).
        let gather = (0..dims.len())
            .map(|a| gather_len(dims[a], dims[a + 1..].iter().product()))
            .max()
            .unwrap_or(0);
        let len: usize = dims.iter().product();
        let workers = if len >= PARALLEL_MIN {
            rayon::current_num_threads().max(1)
        } else {
            1
        };
        Self {
            dims: dims.to_vec(),
            fwd,
            inv,
            scratch: gather + fft_scratch,
            workers,
        }
    }

    /// The array's length Π dims.
    pub(crate) fn len(&self) -> usize {
        self.dims.iter().product()
    }

    /// The scratch [`transform`](Self::transform) needs (a region per worker).
    pub(crate) fn scratch_len(&self) -> usize {
        self.scratch * self.workers
    }

    /// The unnormalised d-dimensional DFT of `buf` (length [`len`](Self::len)) in place:
    /// forward (e^{−2πi jk/n} along each axis) or inverse (e^{+2πi jk/n}).
    pub(crate) fn transform(&self, buf: &mut [C], forward: bool, scratch: &mut [C]) {
        self.transform_pruned(buf, forward, scratch, &self.dims);
    }

    /// [`transform`](Self::transform) with its own scratch, allocated (checked) for this one
    /// call: for set-up code (spectra, first rows, quadrature sums), not for products, whose
    /// callers hold their scratch.
    ///
    /// Errors: [`crate::Error::TooLarge`] when the scratch cannot be allocated.
    pub(crate) fn transform_once(&self, buf: &mut [C], forward: bool) -> Result<()> {
        let mut scratch = try_filled("the FFT scratch", "", self.scratch_len(), C::new(0.0, 0.0))?;
        self.transform(buf, forward, &mut scratch);
        Ok(())
    }

    /// As [`transform`](Self::transform) where only the indices below `extent[l]` on every
    /// level matter: forward, the input is zero elsewhere (a zero-padded array), so the
    /// rows of a pass whose earlier levels lie outside the extent are zero and skipped;
    /// inverse, only the outputs inside the extent are read, so the levels are taken first
    /// to last and the rows whose earlier (already transformed) levels lie outside are
    /// skipped. The values inside the extent are those of the full transform; outside
    /// they are unspecified (inverse) or untouched zeros (forward).
    pub(crate) fn transform_pruned(
        &self,
        buf: &mut [C],
        forward: bool,
        scratch: &mut [C],
        extent: &[usize],
    ) {
        debug_assert_eq!(buf.len(), self.len());
        let plans = if forward { &self.fwd } else { &self.inv };
        let d = self.dims.len();
        let order: Vec<usize> = if forward {
            (0..d).rev().collect()
        } else {
            (0..d).collect()
        };
        for a in order {
            let rows = Rows::default();
            self.run_pass(a, plans[a].as_ref(), extent, None, rows, buf, scratch);
        }
    }

    /// The spectrum `spec` (C order, length [`len`](Self::len)) in the layout
    /// [`convolve`](Self::convolve) takes: axis 0 last (t[c·n_0 + r] = spec[r·rest + c],
    /// rest = len/n_0), so that the fused pass reads the values of its gathered columns
    /// contiguously. [`Error::TooLarge`](crate::Error::TooLarge) when the copy cannot be
    /// allocated.
    pub(crate) fn convolve_layout(&self, spec: &[C]) -> crate::Result<Vec<C>> {
        let n0 = self.dims[0];
        let rest = spec.len() / n0;
        let mut t = try_with_capacity::<C>("the product's spectrum", "", spec.len())?;
        t.extend((0..spec.len()).map(|k| spec[(k % n0) * rest + k / n0]));
        Ok(t)
    }

    /// buf ← IDFT(spec ⊙ DFT(buf)) (both unnormalised; `spec` of length
    /// [`len`](Self::len) in the layout of [`convolve_layout`](Self::convolve_layout)): the forward passes along the axes d−1 … 1, then along
    /// axis 0 the forward FFTs, the product and the inverse FFTs on the same gathered rows,
    /// then the inverse passes along 1 … d−1. The same operations in the same order as
    /// `transform`, a product and `transform` back (bit-identical), with one gather and
    /// scatter of the strided axis 0 instead of two and no separate pass for the product.
    /// `rows.load` fills each row of the last axis in the first pass (so buf's values before
    /// are then unspecified), `rows.store` finishes each in the last.
    pub(crate) fn convolve(&self, buf: &mut [C], spec: &[C], scratch: &mut [C], rows: Rows<'_>) {
        debug_assert!(buf.len() == self.len() && spec.len() == self.len());
        let (d, all) = (self.dims.len(), &self.dims[..]);
        // The first pass is along the last axis d − 1; the last is the inverse one along it,
        // or for d = 1 the fused pass itself.
        let first = Rows {
            load: rows.load,
            store: if d == 1 { rows.store } else { None },
        };
        let last = Rows {
            load: None,
            store: rows.store,
        };
        for a in (0..d).rev() {
            let then = (a == 0).then(|| Then {
                spec,
                inv: self.inv[0].as_ref(),
            });
            let hooks = if a == d - 1 { first } else { Rows::default() };
            self.run_pass(a, self.fwd[a].as_ref(), all, then, hooks, buf, scratch);
        }
        for a in 1..d {
            let hooks = if a == d - 1 { last } else { Rows::default() };
            self.run_pass(a, self.inv[a].as_ref(), all, None, hooks, buf, scratch);
        }
    }

    /// The pass of `fft` along axis a (the earlier levels' positions inside `extent`, then
    /// `then`; `rows` only along the last axis), on the rayon pool when the array is large
    /// enough (and the scratch has a region per worker).
    #[allow(clippy::too_many_arguments)]
    fn run_pass(
        &self,
        a: usize,
        fft: &dyn Fft<f64>,
        extent: &[usize],
        then: Option<Then<'_>>,
        rows: Rows<'_>,
        buf: &mut [C],
        scratch: &mut [C],
    ) {
        let pass = Pass {
            len: self.dims[a],
            inner: self.dims[a + 1..].iter().product(),
            fft,
            outer: &self.dims[..a],
            extent: &extent[..a],
            then,
            rows,
        };
        debug_assert!(rows.is_empty() || pass.inner == 1);
        if self.workers > 1 && scratch.len() >= self.scratch * self.workers {
            pass.parallel(buf, scratch, self.scratch, self.workers);
        } else {
            pass.run(buf, 0, buf.len() / (pass.len * pass.inner), scratch);
        }
    }
}

/// One pass of 1-D FFTs of length `len` along the axis whose stride is `inner`, for the
/// positions of the earlier levels (`outer`, C order) inside `extent` (the others skipped).
struct Pass<'a> {
    len: usize,
    inner: usize,
    fft: &'a dyn Fft<f64>,
    outer: &'a [usize],
    extent: &'a [usize],
    /// After the FFTs, the product with a spectrum and the inverse FFTs along the same axis,
    /// on the same gathered rows (see [`Axes::convolve`]).
    then: Option<Then<'a>>,
    /// Along the contiguous axis, the load before and the store after each row's FFTs.
    rows: Rows<'a>,
}

/// The second half of a fused pass: the spectrum (the whole array's, C order) and the
/// inverse plan of the axis.
#[derive(Clone, Copy)]
struct Then<'a> {
    spec: &'a [C],
    inv: &'a dyn Fft<f64>,
}

impl Pass<'_> {
    /// Whether block o (the position of the earlier levels, C order) lies inside the extent.
    fn active(&self, mut o: usize) -> bool {
        for (&dim, &ext) in self.outer.iter().zip(self.extent).rev() {
            if o % dim >= ext {
                return false;
            }
            o /= dim;
        }
        true
    }

    /// The pass over blocks `first..last` (each len·inner values; `buf` starts at block
    /// `first`), serially with `scratch`.
    fn run(&self, buf: &mut [C], first: usize, last: usize, scratch: &mut [C]) {
        let (len, inner) = (self.len, self.inner);
        if len == 1 && self.then.is_none() && self.rows.is_empty() {
            return;
        }
        let (tmp, fs) = scratch.split_at_mut(gather_len(len, inner));
        for (o, block) in (first..last).zip(buf.chunks_exact_mut(len * inner)) {
            if !self.active(o) {
                continue;
            }
            let base = o * len * inner;
            if inner == 1 {
                if let Some(load) = self.rows.load {
                    load(o, block);
                }
                self.fft.process_with_scratch(block, fs);
                self.finish(block, base, 0, fs);
                if let Some(store) = self.rows.store {
                    store(o, block);
                }
                continue;
            }
            let mut c0 = 0;
            while c0 < inner {
                let w = BLOCK.min(inner - c0);
                let tile = &mut tmp[..w * len];
                gather(block, tile, len, inner, c0);
                self.fft.process_with_scratch(tile, fs);
                self.finish(tile, base, c0, fs);
                scatter(tile, block, len, inner, c0);
                c0 += w;
            }
        }
    }

    /// The second half of a fused pass on gathered rows (tile[c·len + r] the value at row r,
    /// column c0 + c of the block at `base`): the product with the spectrum there (held
    /// axis 0 last, so column c0 + c's values are contiguous) and the inverse FFTs; nothing
    /// for a plain pass.
    fn finish(&self, tile: &mut [C], base: usize, c0: usize, fs: &mut [C]) {
        let Some(then) = self.then else {
            return;
        };
        let len = self.len;
        for (c, row) in tile.chunks_exact_mut(len).enumerate() {
            let spec = &then.spec[base + (c0 + c) * len..][..len];
            row.iter_mut().zip(spec).for_each(|(v, s)| *v *= s);
        }
        then.inv.process_with_scratch(tile, fs);
    }

    /// The pass split over `workers` tasks of the rayon pool, task i with region i (of
    /// `per` values) of `scratch`: along the contiguous axis each task a contiguous share
    /// of the blocks; along a strided one, when there are fewer blocks than workers, each
    /// task a contiguous share of the columns of every block, gathered and scattered as the
    /// serial pass does.
    fn parallel(&self, buf: &mut [C], scratch: &mut [C], per: usize, workers: usize) {
        let (len, inner) = (self.len, self.inner);
        if len == 1 && self.then.is_none() && self.rows.is_empty() {
            return;
        }
        let blocks = buf.len() / (len * inner);
        let regions = scratch[..per * workers].chunks_exact_mut(per);
        if blocks >= workers {
            let share = blocks.div_ceil(workers);
            rayon::scope(|s| {
                for (i, (part, region)) in
                    buf.chunks_mut(share * len * inner).zip(regions).enumerate()
                {
                    let first = i * share;
                    let last = (first + share).min(blocks);
                    s.spawn(move |_| self.run(part, first, last, region));
                }
            });
            return;
        }
        if inner == 1 {
            // Fewer rows than workers along the contiguous axis: nothing to split (a column
            // of one value per row would only copy each row out and back).
            self.run(buf, 0, blocks, &mut scratch[..per]);
            return;
        }
        let total = buf.len();
        let ptr = Shared(buf.as_mut_ptr());
        // Columns per task, a multiple of BLOCK so that the tasks' gathers stay aligned.
        let share = inner.div_ceil(workers).next_multiple_of(BLOCK);
        rayon::scope(|s| {
            for (i, region) in regions.enumerate() {
                let (c_lo, c_hi) = (i * share, ((i + 1) * share).min(inner));
                if c_lo >= c_hi {
                    break;
                }
                s.spawn(move |_| {
                    let p = ptr;
                    let (tmp, fs) = region.split_at_mut(gather_len(len, inner));
                    for o in 0..blocks {
                        if !self.active(o) {
                            continue;
                        }
                        let base = o * len * inner;
                        let mut c0 = c_lo;
                        while c0 < c_hi {
                            let w = BLOCK.min(c_hi - c0);
                            let tile = &mut tmp[..w * len];
                            // SAFETY: every value read and written is base + r·inner + c0 + c
                            // < total (c0 + c < inner, r < len, o < blocks); this task alone
                            // touches columns [c_lo, c_hi) of every block, and `buf` is
                            // borrowed mutably for the whole scope.
                            unsafe { gather_raw(p.0.add(base), tile, len, inner, c0) };
                            self.fft.process_with_scratch(tile, fs);
                            self.finish(tile, base, c0, fs);
                            // SAFETY: as for the gather.
                            unsafe { scatter_raw(tile, p.0.add(base), len, inner, c0) };
                            c0 += w;
                        }
                    }
                    debug_assert!(blocks * len * inner <= total);
                });
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::multilevel::shape::for_each_index;

    /// The d-dimensional transform against the defining sum, with a strided axis wider
    /// than one block (40 > BLOCK columns) and lengths 1 and a prime; forward then inverse
    /// is N times the identity. Tolerance: the sum's and the FFT's rounding, a few ε·N·‖x‖∞.
    #[test]
    fn parallel_passes_equal_the_serial_ones() {
        // Bit-identical: the same FFTs on the same data, in another order.
        for dims in [
            vec![256usize, 300],
            vec![5, 96, 80],
            vec![4096, 9],
            vec![1 << 15],
        ] {
            let n: usize = dims.iter().product();
            let x: Vec<C> = (0..n)
                .map(|k| C::new((k as f64 * 0.37).sin(), (k as f64 * 0.11).cos()))
                .collect();
            let axes = Axes::new(&dims);
            let mut par = x.clone();
            let mut s = vec![C::new(0.0, 0.0); axes.scratch_len()];
            axes.transform(&mut par, true, &mut s);
            let mut ser = x.clone();
            let mut s1 = vec![C::new(0.0, 0.0); axes.scratch];
            axes.transform(&mut ser, true, &mut s1);
            assert!(par == ser, "{dims:?}");
        }
    }

    /// The fused convolution equals the forward transform, the product and the inverse
    /// transform bit for bit (the same operations in the same order), serial and split over
    /// the pool: a strided axis wider than one block and not a multiple of the gathered
    /// rows (300 columns, 5 and 97 rows), a length-1 axis 0 (the product alone on that
    /// axis), one long axis (the contiguous case) and one of length 1.
    #[test]
    fn convolve_equals_transform_product_transform() {
        for dims in [
            vec![256usize, 300],
            vec![5, 96, 80],
            vec![97, 43],
            vec![1, 1 << 15],
            vec![4096, 9],
            vec![1 << 15],
            vec![1],
        ] {
            let n: usize = dims.iter().product();
            let x: Vec<C> = (0..n)
                .map(|k| C::new((k as f64 * 0.37).sin(), (k as f64 * 0.11).cos()))
                .collect();
            let spec: Vec<C> = (0..n)
                .map(|k| C::new((k as f64 * 0.23).cos(), (k as f64 * 0.71).sin()))
                .collect();
            let axes = Axes::new(&dims);
            for scratch_len in [axes.scratch_len(), axes.scratch] {
                let mut s = vec![C::new(0.0, 0.0); scratch_len];
                let mut want = x.clone();
                axes.transform(&mut want, true, &mut s);
                want.iter_mut().zip(&spec).for_each(|(w, v)| *w *= v);
                axes.transform(&mut want, false, &mut s);
                let mut got = x.clone();
                let layout = axes.convolve_layout(&spec).unwrap();
                axes.convolve(&mut got, &layout, &mut s, Rows::default());
                assert!(got == want, "{dims:?}, scratch {scratch_len}");
            }
        }
    }

    /// The pruned transforms agree with the full ones inside the extent: forward on
    /// zero-padded input bit for bit (the same FFTs on the same rows), inverse to rounding
    /// (the levels in the other order; 1e-13·N relative to |x| ≤ 1 scaled by N), serial and
    /// split.
    #[test]
    fn pruned_transforms_inside_the_extent() {
        for (dims, ext) in [
            (vec![64usize, 40], vec![30usize, 17]),
            (vec![8, 6, 1024], vec![3, 6, 500]),
            (vec![256, 256], vec![100, 256]),
        ] {
            let n: usize = dims.iter().product();
            let axes = Axes::new(&dims);
            let mut inside = Vec::new();
            for_each_index(&dims, |_, i| {
                inside.push(i.iter().zip(&ext).all(|(a, b)| a < b))
            });
            let x: Vec<C> = (0..n)
                .map(|k| {
                    let v = C::new((k as f64 * 0.37).sin(), (k as f64 * 0.11).cos());
                    if inside[k] {
                        v
                    } else {
                        C::new(0.0, 0.0)
                    }
                })
                .collect();
            for scratch_len in [axes.scratch_len(), axes.scratch] {
                let mut s = vec![C::new(0.0, 0.0); scratch_len];
                let (mut full, mut pruned) = (x.clone(), x.clone());
                axes.transform(&mut full, true, &mut s);
                axes.transform_pruned(&mut pruned, true, &mut s, &ext);
                assert!(full == pruned, "{dims:?} forward");
                let (mut full_i, mut pruned_i) = (full.clone(), full.clone());
                axes.transform(&mut full_i, false, &mut s);
                axes.transform_pruned(&mut pruned_i, false, &mut s, &ext);
                for k in 0..n {
                    if inside[k] {
                        assert!(
                            (full_i[k] - pruned_i[k]).norm() <= 1e-13 * n as f64,
                            "{dims:?} inverse {k}"
                        );
                    }
                }
            }
        }
    }

    /// The scratch holds one gather buffer of min(BLOCK, inner) columns of the widest
    /// strided pass and the FFT's own scratch: none for the contiguous axis, so a single
    /// long axis needs only its plan's scratch, not BLOCK times the array.
    #[test]
    fn scratch_is_the_gather_buffer_and_the_plans() {
        let plans = |n: usize| {
            let f = plan(n, FftDirection::Forward).get_inplace_scratch_len();
            f.max(plan(n, FftDirection::Inverse).get_inplace_scratch_len())
        };
        assert_eq!(Axes::new(&[1 << 20]).scratch, plans(1 << 20));
        assert_eq!(
            Axes::new(&[1 << 16, 3]).scratch,
            3 * (1 << 16) + plans(1 << 16).max(plans(3))
        );
        assert_eq!(
            Axes::new(&[7, 64, 40]).scratch,
            BLOCK * 64 + plans(64).max(plans(7)).max(plans(40))
        );
    }

    #[test]
    fn transform_is_the_dft() {
        for dims in [vec![3usize, 40], vec![2, 1, 7], vec![5, 4, 3], vec![11]] {
            let n: usize = dims.iter().product();
            let x: Vec<C> = (0..n)
                .map(|k| C::new((k as f64 * 0.37).sin(), (k as f64 * 0.11).cos()))
                .collect();
            let axes = Axes::new(&dims);
            let mut y = x.clone();
            let mut s = vec![C::new(0.0, 0.0); axes.scratch_len()];
            axes.transform(&mut y, true, &mut s);
            let mut idx = Vec::new();
            for_each_index(&dims, |_, i| idx.push(i.to_vec()));
            for (a, l) in idx.iter().enumerate() {
                let mut want = C::new(0.0, 0.0);
                for (b, k) in idx.iter().enumerate() {
                    let phase: f64 = (0..dims.len())
                        .map(|d| (l[d] * k[d]) as f64 / dims[d] as f64)
                        .sum();
                    want += x[b] * C::from_polar(1.0, -std::f64::consts::TAU * phase);
                }
                assert!((y[a] - want).norm() <= 1e-13 * n as f64, "{dims:?} {l:?}");
            }
            axes.transform(&mut y, false, &mut s);
            for (a, b) in y.iter().zip(&x) {
                assert!((a / n as f64 - b).norm() <= 1e-14, "{dims:?}");
            }
        }
    }
}
