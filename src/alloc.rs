//! Checked sizes and fallible allocation: every buffer whose length a caller controls is sized
//! with checked arithmetic and reserved with `try_reserve_exact` before it is filled, so an
//! impossible request is an [`Error::TooLarge`] instead of an abort or a panic.

use crate::error::{Error, Result};

/// The bytes of `count` values of `T`, exactly (u128 cannot overflow for a usize count).
pub(crate) fn bytes_of<T>(count: u128) -> u128 {
    count.saturating_mul(std::mem::size_of::<T>() as u128)
}

/// `a · b` as a length, or [`Error::TooLarge`] for `what` (sized as `a · b` values of `T`) when
/// it overflows `usize` or its bytes exceed `isize::MAX` (the most any allocation can hold).
pub(crate) fn checked_len<T>(
    what: &'static str,
    hint: &'static str,
    a: usize,
    b: usize,
) -> Result<usize> {
    let count = a as u128 * b as u128;
    let bytes = bytes_of::<T>(count);
    if bytes > isize::MAX as u128 {
        return Err(Error::TooLarge { what, bytes, hint });
    }
    Ok(count as usize)
}

/// An empty vector with room for exactly `len` values of `T`, or [`Error::TooLarge`] when the
/// allocator refuses (checked before anything is written).
pub(crate) fn try_with_capacity<T>(
    what: &'static str,
    hint: &'static str,
    len: usize,
) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| Error::TooLarge {
        what,
        bytes: bytes_of::<T>(len as u128),
        hint,
    })?;
    Ok(v)
}

/// A vector of `len` copies of `value`, allocated fallibly ([`try_with_capacity`]).
pub(crate) fn try_filled<T: Clone>(
    what: &'static str,
    hint: &'static str,
    len: usize,
    value: T,
) -> Result<Vec<T>> {
    let mut v = try_with_capacity(what, hint, len)?;
    v.resize(len, value);
    Ok(v)
}

/// [`Error::TooLarge`] unless the n² complex entries of a dense n×n matrix can be allocated
/// (reserved and released; for the `try_to_dense` of operators, as DMatrix allocates
/// infallibly).
pub(crate) fn check_dense(n: usize) -> Result<()> {
    let hint = "apply the operator instead";
    let len = checked_len::<num_complex::Complex64>("the dense matrix", hint, n, n)?;
    drop(try_with_capacity::<num_complex::Complex64>(
        "the dense matrix",
        hint,
        len,
    )?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64 as C;

    #[test]
    fn overflowing_lengths_are_too_large() {
        let e = checked_len::<C>("the trajectory", "", usize::MAX, 2).unwrap_err();
        assert_eq!(
            e,
            Error::TooLarge {
                what: "the trajectory",
                bytes: usize::MAX as u128 * 2 * 16,
                hint: ""
            }
        );
        assert_eq!(checked_len::<C>("x", "", 3, 5), Ok(15));
        // 2^59 complex values are 2^63 bytes > isize::MAX.
        assert!(checked_len::<C>("x", "", 1 << 59, 1).is_err());
    }

    #[test]
    fn refused_allocations_are_errors() {
        // 2^62 bytes: no allocator grants it, and the request is refused before any write.
        let e = try_filled::<u8>("the buffer", "stream it", 1 << 62, 0).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("the buffer needs 4611686018427387904 bytes (4.0 EiB)"),
            "{msg}"
        );
        assert!(msg.ends_with("; stream it"), "{msg}");
        assert_eq!(try_filled("v", "", 4, 1u8).unwrap(), vec![1u8; 4]);
    }
}
