//! The column gathers and scatters of the strided FFT passes (`fftn.rs`): a block of
//! columns of a C-order block copied into contiguous rows and back, several rows per access
//! so that each access moves adjacent values of a column.

use num_complex::Complex64;

type C = Complex64;

/// Rows gathered or scattered together: each access of the tile then moves four
/// consecutive values of a column (a cache line), not one.
const ROWS: usize = 4;

/// The columns c0 … c0 + w − 1 (w = tile.len()/len) of a block of `len` rows of `inner`
/// values into `tile`, column after column (tile[c·len + r] = block[r·inner + c0 + c]).
pub(super) fn gather(block: &[C], tile: &mut [C], len: usize, inner: usize, c0: usize) {
    let w = tile.len() / len;
    assert!(w * len == tile.len() && c0 + w <= inner && block.len() >= len * inner);
    // SAFETY: the reads stay below len·inner ≤ block.len() (asserted).
    unsafe { gather_raw(block.as_ptr(), tile, len, inner, c0) }
}

/// The inverse of [`gather`]: the tile's columns back into the block.
pub(super) fn scatter(tile: &[C], block: &mut [C], len: usize, inner: usize, c0: usize) {
    let w = tile.len() / len;
    assert!(w * len == tile.len() && c0 + w <= inner && block.len() >= len * inner);
    // SAFETY: the writes stay below len·inner ≤ block.len() (asserted).
    unsafe { scatter_raw(tile, block.as_mut_ptr(), len, inner, c0) }
}

/// [`gather`] from a block at `src`, `ROWS` rows at a time.
///
/// # Safety
/// src + r·inner + c0 + c must be valid for reads for r < len and c < tile.len()/len, and
/// not written meanwhile.
pub(super) unsafe fn gather_raw(
    src: *const C,
    tile: &mut [C],
    len: usize,
    inner: usize,
    c0: usize,
) {
    let w = tile.len() / len;
    let full = len - len % ROWS;
    for r in (0..full).step_by(ROWS) {
        for c in 0..w {
            let at = src.add(r * inner + c0 + c);
            let t = &mut tile[c * len + r..c * len + r + ROWS];
            for (i, v) in t.iter_mut().enumerate() {
                *v = *at.add(i * inner);
            }
        }
    }
    for r in full..len {
        for c in 0..w {
            tile[c * len + r] = *src.add(r * inner + c0 + c);
        }
    }
}

/// [`scatter`] into a block at `dst`, `ROWS` rows at a time.
///
/// # Safety
/// dst + r·inner + c0 + c must be valid for writes for r < len and c < tile.len()/len, and
/// not accessed otherwise meanwhile.
pub(super) unsafe fn scatter_raw(tile: &[C], dst: *mut C, len: usize, inner: usize, c0: usize) {
    let w = tile.len() / len;
    let full = len - len % ROWS;
    for r in (0..full).step_by(ROWS) {
        for c in 0..w {
            let at = dst.add(r * inner + c0 + c);
            let t = &tile[c * len + r..c * len + r + ROWS];
            for (i, v) in t.iter().enumerate() {
                *at.add(i * inner) = *v;
            }
        }
    }
    for r in full..len {
        for c in 0..w {
            *dst.add(r * inner + c0 + c) = tile[c * len + r];
        }
    }
}
