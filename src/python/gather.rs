//! A batch kernel along an inner axis: the vectors x[o, :, i] of x viewed as (outer, n,
//! inner) are copied in blocks into a contiguous batch, mapped, and copied back, through
//! tiled transposes and per-thread buffers that are kept for the next call.

use crate::error::Error;
use num_complex::Complex64;

type C = Complex64;

/// Entries per block of a product along an inner axis: the gather and the result buffer
/// each hold this many (2 MiB), enough that the batch kernel splits a block of short
/// vectors over four threads, and a bounded amount whatever the size of x.
pub(crate) const BLOCK_POINTS: usize = 1 << 17;

thread_local! {
    /// The gather and result buffers of the last product along an inner axis on this thread
    /// (at most 2·[`BLOCK_POINTS`] entries, 4 MiB), kept for the next: fresh buffers cost
    /// their page faults on every call.
    pub(crate) static GATHER: std::cell::Cell<Vec<C>> = const { std::cell::Cell::new(Vec::new()) };
}

/// This thread's [`GATHER`] buffer with at least `len` entries (grown fallibly).
pub(crate) fn take_gather(what: &'static str, len: usize) -> Result<Vec<C>, Error> {
    let mut v = GATHER.with(|g| g.take());
    if v.len() < len {
        v.clear();
        v.try_reserve_exact(len).map_err(|_| Error::TooLarge {
            what,
            bytes: crate::alloc::bytes_of::<C>(len as u128),
            hint: "",
        })?;
        v.resize(len, C::new(0.0, 0.0));
    }
    Ok(v)
}

/// The blocked gather, batch product and scatter of [`map_axis_out`]: x and y of shape
/// (outer, n, inner) (C order), `a` and `b` buffers of a whole number of vectors. Vector c
/// (c = o·inner + i) is x[o, :, i]; the vectors c0..c1 of a block are gathered into the rows
/// of `a`, reading runs of consecutive i (contiguous in x), mapped into `b` by `f`, and
/// scattered back in the same order. A non-finite entry reported by `f` at an index of the
/// batch is reported at its index in x.
pub(crate) fn strided<F>(
    xs: &[C],
    ys: &mut [C],
    n: usize,
    inner: usize,
    f: &F,
    a: &mut [C],
    b: &mut [C],
) -> Result<(), Error>
where
    F: Fn(&[C], &mut [C]) -> Result<(), Error>,
{
    let vectors = xs.len() / n;
    let per_block = a.len() / n;
    let mut c0 = 0;
    while c0 < vectors {
        let c1 = vectors.min(c0 + per_block);
        let rows = c1 - c0;
        runs(c0, c1, n, inner, |base, i0, i1, r0| {
            transpose(&xs[base + i0..], inner, &mut a[r0 * n..], n, n, i1 - i0);
        });
        f(&a[..rows * n], &mut b[..rows * n]).map_err(|e| match e {
            Error::NonFinite { what, index } => {
                let (c, j) = (c0 + index / n, index % n);
                Error::NonFinite {
                    what,
                    index: (c / inner) * n * inner + j * inner + c % inner,
                }
            }
            e => e,
        })?;
        runs(c0, c1, n, inner, |base, i0, i1, r0| {
            transpose(&b[r0 * n..], n, &mut ys[base + i0..], inner, i1 - i0, n);
        });
        c0 = c1;
    }
    Ok(())
}

/// dst[c·dst_stride + r] = src[r·src_stride + c] for r < rows, c < cols: a transpose in
/// tiles of 8 × 8. The tiles sweep the shorter dimension within the longer one, so the
/// entries in play (8 × the shorter dimension: 8 KiB for N = 64) stay in cache; within a
/// tile the inner loop runs along the side with the larger stride, so at most 8 lines of the
/// other side are in play (strides of a power of two times 4 KiB map them to one cache set);
/// an entry-by-entry copy is many times slower than the product it feeds.
fn transpose(
    src: &[C],
    src_stride: usize,
    dst: &mut [C],
    dst_stride: usize,
    rows: usize,
    cols: usize,
) {
    const TILE: usize = 8;
    let along_src = src_stride >= dst_stride;
    let mut tile = |r0: usize, c0: usize| {
        let (r1, c1) = ((r0 + TILE).min(rows), (c0 + TILE).min(cols));
        if along_src {
            for r in r0..r1 {
                let s = &src[r * src_stride + c0..r * src_stride + c1];
                for (c, &v) in (c0..c1).zip(s) {
                    dst[c * dst_stride + r] = v;
                }
            }
        } else {
            for c in c0..c1 {
                let d = &mut dst[c * dst_stride + r0..c * dst_stride + r1];
                for (r, v) in (r0..r1).zip(d) {
                    *v = src[r * src_stride + c];
                }
            }
        }
    };
    if cols >= rows {
        for c0 in (0..cols).step_by(TILE) {
            for r0 in (0..rows).step_by(TILE) {
                tile(r0, c0);
            }
        }
    } else {
        for r0 in (0..rows).step_by(TILE) {
            for c0 in (0..cols).step_by(TILE) {
                tile(r0, c0);
            }
        }
    }
}

/// Visits the vectors c0..c1 of [`strided`] as runs of consecutive i within one o:
/// `visit(offset of x[o, 0, 0], i0, i1, index of vector (o, i0) in the block)`.
fn runs(
    c0: usize,
    c1: usize,
    n: usize,
    inner: usize,
    mut visit: impl FnMut(usize, usize, usize, usize),
) {
    let mut c = c0;
    while c < c1 {
        let (o, i0) = (c / inner, c % inner);
        let i1 = inner.min(i0 + (c1 - c));
        visit(o * n * inner, i0, i1, c - c0);
        c += i1 - i0;
    }
}
