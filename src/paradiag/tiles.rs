//! The column-tile engine behind every map along time: a time-major (N_t, N_x) array is
//! processed in tiles of `width` contiguous spatial columns. Each tile is gathered into
//! `width` contiguous time vectors (scaled by a table `pre` on the way), handed to a kernel
//! that maps them in place (FFTs, divisions: contiguous passes over data in cache), and
//! scattered back (scaled by `post`, checked finite), so the input is read once and the
//! output written once (see `passes`). Tiles run on the rayon pool; each worker
//! keeps its scratch in a thread-local buffer that is reused across calls.

use super::passes::{gather, scatter, Span};
use crate::alloc::checked_len;
use crate::error::{Error, Result};
use num_complex::Complex64 as C;
use std::cell::Cell;

thread_local! {
    /// One worker's tile buffer and kernel scratch, kept between calls (taken while in use,
    /// so a nested call on the same thread allocates its own instead of sharing it).
    static WORK: Cell<Vec<C>> = const { Cell::new(Vec::new()) };
}

/// Maps of fewer points run on the calling thread: below this the hand-off to the pool costs
/// more than it saves.
const PARALLEL_MIN: usize = 1 << 15;

/// The bytes of one tile's time vectors: small enough that the tile, the kernel's scratch
/// and the FFT's twiddles stay in one core's L2 (512 KiB here) while the tile is
/// transformed, large enough that each row of the input is read in runs of 16–32 values.
const TILE_BYTES: usize = 256 << 10;

/// The number of columns per tile (of each of `groups` column groups) for N_t:
/// [`TILE_BYTES`] of time vectors, at least 4 (a cache line of each row is read whole) and at
/// most [`MAX_TILE_WIDTH`].
fn tile_width(n_t: usize, n_x: usize, groups: usize) -> usize {
    let w = TILE_BYTES / (std::mem::size_of::<C>() * n_t.max(1) * groups.max(1));
    w.clamp(4, MAX_TILE_WIDTH).min(n_x.max(1))
}

/// The most columns (of each group) a tile holds: 256, so that short time vectors still read
/// each row in runs of up to 4 KiB (N_t = 64 takes 256 columns; capped at 32, the rows' runs
/// of 512 B left the map of (64, 65536) at 1.75× its floor, against 1.29× with 256).
pub(super) const MAX_TILE_WIDTH: usize = 256;

/// What a map needs besides its kernel.
pub(super) struct Map<'a> {
    pub(super) n_t: usize,
    pub(super) n_x: usize,
    /// The rows hold `groups` blocks of n_x columns (row length groups·n_x: the stage
    /// layout (N_t, s, N_x) has s); a tile takes the same columns i0…i0+nb−1 of every block,
    /// its vectors ordered block by block (vector g·nb + b is column g·n_x + i0 + b). 1 for
    /// the plain (N_t, N_x) layout.
    pub(super) groups: usize,
    /// Scales time step n by `pre[n]` on the way in (in the gather).
    pub(super) pre: Option<&'a [C]>,
    /// Scales time step n by `post[n]` on the way out (in the scatter).
    pub(super) post: Option<&'a [C]>,
    /// How many extra time vectors (of N_t values) the kernel needs in its scratch.
    pub(super) vectors: usize,
    /// The kernel's further scratch (e.g. an FFT's).
    pub(super) scratch: usize,
    /// The input's name, for the error on a non-finite value.
    pub(super) input: &'static str,
    /// The result's name, for the error when it overflows.
    pub(super) output: &'static str,
}

/// A pointer to the output that tiles write through from several threads: each tile writes
/// only its own columns.
#[derive(Clone, Copy)]
struct Shared(*mut C);

// SAFETY: the tiles that share the pointer read and write disjoint sets of columns (see
// `run`), so no element is accessed by two threads.
unsafe impl Send for Shared {}
// SAFETY: as above.
unsafe impl Sync for Shared {}

impl Shared {
    /// The pointer (a method, so that closures capture the `Sync` wrapper, not the field).
    fn get(self) -> *mut C {
        self.0
    }
}

impl Map<'_> {
    /// `kernel(i0, tile, scratch)` over the tiles of `src` (or of `dst` itself, in place,
    /// when `src` is `None`) into `dst`: the [`Tile`] holds the time vectors of columns
    /// i0…i0+nb−1, the scratch `vectors` time vectors and then `scratch` values. The kernel
    /// maps the tile in place and returns whether every value it leaves is finite.
    ///
    /// Errors: the kernel's, [`Error::TooLarge`] when a worker's scratch cannot be
    /// allocated, [`Error::NonFinite`] (naming the input and the first non-finite index)
    /// when the result holds NaN/∞ because the input did, and [`Error::Overflow`] (naming
    /// the result) when it does from finite input. On error `dst` is unspecified.
    pub(super) fn run<F>(&self, src: Option<&[C]>, dst: &mut [C], kernel: F) -> Result<()>
    where
        F: Fn(usize, &mut Tile<'_>, &mut [C]) -> Result<bool> + Sync,
    {
        let (n_t, n_x, groups) = (self.n_t, self.n_x, self.groups.max(1));
        let row = checked_len::<C>("the (N_t, groups, N_x) array", "", groups, n_x)?;
        let len = checked_len::<C>("the (N_t, N_x) array", "", n_t, row)?;
        debug_assert!(dst.len() == len && src.is_none_or(|s| s.len() == len));
        if len == 0 {
            return Ok(());
        }
        let width = tile_width(n_t, n_x, groups);
        let ld = leading_dimension(n_t);
        let cap = checked_len::<C>("a tile", "", width * groups, ld)?;
        let extra = checked_len::<C>("a tile's scratch", "", self.vectors, n_t)?;
        let work_len = cap
            .checked_add(extra)
            .and_then(|l| l.checked_add(self.scratch))
            .ok_or(Error::TooLarge {
                what: "a tile's scratch",
                bytes: u128::MAX,
                hint: "",
            })?;
        let tiles = n_x.div_ceil(width);
        let out = Shared(dst.as_mut_ptr());
        let inp = src.map_or(out.get() as *const C, |s| s.as_ptr());
        let inp = Shared(inp as *mut C);
        let one = |t: usize| -> Result<bool> {
            with_work(work_len, |w| {
                let i0 = t * width;
                let nb = width.min(n_x - i0);
                let (buf, rest) = w.split_at_mut(cap);
                let mut tile = Tile {
                    data: &mut buf[..groups * nb * ld],
                    n_t,
                    ld,
                };
                // SAFETY: the tile's columns g·n_x + i0..i0+nb of every row (g < groups) lie
                // inside the input and the output (len = N_t·groups·n_x); no other tile reads
                // or writes these columns, and in place (inp == out) they are read whole
                // before they are written.
                let span = |g: usize| Span {
                    n_t,
                    n_x: row,
                    i0: g * n_x + i0,
                    nb,
                    ld,
                };
                for g in 0..groups {
                    let part = &mut tile.data[g * nb * ld..(g + 1) * nb * ld];
                    unsafe { gather(inp.get(), span(g), part, self.pre) };
                }
                let finite = kernel(i0, &mut tile, rest)?;
                let mut all = finite;
                for g in 0..groups {
                    let part = &tile.data[g * nb * ld..(g + 1) * nb * ld];
                    // SAFETY: as above.
                    all &= unsafe { scatter(part, out.get(), span(g), self.post) };
                }
                Ok(all)
            })
        };
        let finite = if len < PARALLEL_MIN || tiles == 1 || rayon::current_num_threads() == 1 {
            let mut all = true;
            for t in 0..tiles {
                all &= one(t)?;
            }
            all
        } else {
            use rayon::prelude::*;
            (0..tiles)
                .into_par_iter()
                .map(one)
                .try_reduce(|| true, |a, b| Ok(a & b))?
        };
        if finite {
            return Ok(());
        }
        if let Some(index) = src.and_then(|s| {
            s.iter()
                .position(|z| !(z.re.is_finite() && z.im.is_finite()))
        }) {
            return Err(Error::NonFinite {
                what: self.input,
                index,
            });
        }
        Err(Error::Overflow { what: self.output })
    }
}

/// The time vectors of one tile: vector b (column i0 + b) is `data[b·ld .. b·ld + N_t]`.
pub(super) struct Tile<'a> {
    data: &'a mut [C],
    n_t: usize,
    ld: usize,
}

impl Tile<'_> {
    /// The number of time vectors (groups·nb).
    pub(super) fn len(&self) -> usize {
        self.data.len() / self.ld
    }

    /// Time vector `v` (of N_t values).
    pub(super) fn vector(&mut self, v: usize) -> &mut [C] {
        &mut self.data[v * self.ld..v * self.ld + self.n_t]
    }

    /// The entry n of every time vector v is at `raw()[v·ld + n]` (ld = [`Self::ld`]).
    pub(super) fn raw(&mut self) -> &mut [C] {
        self.data
    }

    /// The distance between the time vectors.
    pub(super) fn ld(&self) -> usize {
        self.ld
    }

    /// The time vectors, one after the other.
    pub(super) fn vectors(&mut self) -> impl Iterator<Item = &mut [C]> {
        let n_t = self.n_t;
        self.data.chunks_mut(self.ld).map(move |v| &mut v[..n_t])
    }
}

/// The distance between a tile's time vectors: N_t rounded up to a cache line and one line
/// more, so that the vectors do not start at multiples of 4 KiB from each other (for N_t a
/// power of two they would, and the strided accesses of the gather and the scatter would
/// all fall into one set of the L1 cache).
fn leading_dimension(n_t: usize) -> usize {
    n_t.next_multiple_of(4) + 4
}

/// `f(scratch)` with this thread's buffer of at least `len` values (allocated fallibly, and
/// kept for the next call on this thread).
fn with_work<R>(len: usize, f: impl FnOnce(&mut [C]) -> Result<R>) -> Result<R> {
    let mut w = WORK.with(|c| c.take());
    if w.len() < len {
        w = crate::alloc::try_filled("a tile's scratch", "", len, C::new(0.0, 0.0))?;
    }
    let r = f(&mut w[..len]);
    WORK.with(|c| c.set(w));
    r
}
