//! Shapes (n_1, …, n_d) of multilevel operators: their checks, sizes and C-order indices.

use crate::alloc::bytes_of;
use crate::error::{Error, Result};
use num_complex::Complex64;

/// N = n_1·…·n_d of a valid shape: [`Error::InvalidArgument`] for d = 0 or a level of size
/// 0 (naming the level), [`Error::TooLarge`] when the product overflows `usize` or N complex
/// values exceed `isize::MAX` bytes (checked arithmetic, nothing allocated).
pub(crate) fn checked_size(shape: &[usize], what: &'static str) -> Result<usize> {
    if shape.is_empty() {
        return Err(Error::InvalidArgument(format!(
            "{what}: the shape has no levels (d = 0); a multilevel operator needs d ≥ 1"
        )));
    }
    if let Some(l) = shape.iter().position(|&n| n == 0) {
        return Err(Error::InvalidArgument(format!(
            "{what}: level {l} of the shape {shape:?} has size 0; every level needs n_l ≥ 1"
        )));
    }
    let mut n: u128 = 1;
    for &s in shape {
        n = n.saturating_mul(s as u128);
    }
    if bytes_of::<Complex64>(n) > isize::MAX as u128 {
        return Err(Error::TooLarge {
            what,
            bytes: bytes_of::<Complex64>(n),
            hint: "",
        });
    }
    Ok(n as usize)
}

/// The C-order strides of `shape` (the last level contiguous, the first slowest).
pub(crate) fn strides(shape: &[usize]) -> Vec<usize> {
    let mut s = vec![1; shape.len()];
    for l in (0..shape.len().saturating_sub(1)).rev() {
        s[l] = s[l + 1] * shape[l + 1];
    }
    s
}

/// Calls `f(flat, index)` for every multi-index of `shape` in C order (flat = 0, 1, …).
pub(crate) fn for_each_index(shape: &[usize], mut f: impl FnMut(usize, &[usize])) {
    let d = shape.len();
    let mut idx = vec![0usize; d];
    let total: usize = shape.iter().product();
    for flat in 0..total {
        f(flat, &idx);
        for l in (0..d).rev() {
            idx[l] += 1;
            if idx[l] < shape[l] {
                break;
            }
            idx[l] = 0;
        }
    }
}

/// The length checks of a product on x (one vector of length n or several back to back),
/// y (x's length) and scratch (≥ `need`): [`Error::BatchShape`] or
/// [`Error::LengthMismatch`].
pub(crate) fn check_batch(n: usize, x: usize, y: usize, scratch: usize, need: usize) -> Result<()> {
    if x == 0 || !x.is_multiple_of(n) {
        return Err(Error::BatchShape { n, len: x });
    }
    for (expected, actual) in [(x, y), (need, scratch.min(need))] {
        if actual != expected {
            return Err(Error::LengthMismatch { expected, actual });
        }
    }
    Ok(())
}

/// [`Error::LengthMismatch`] unless b has length n, [`Error::NonFinite`] for NaN/∞ in it.
pub(crate) fn check_rhs(n: usize, b: &[Complex64]) -> Result<()> {
    if b.len() != n {
        return Err(Error::LengthMismatch {
            expected: n,
            actual: b.len(),
        });
    }
    crate::error::check_finite("b", b)
}
