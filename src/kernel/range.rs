//! When a product must be recomputed on a rescaled input ("Range" in the module docs of
//! [`crate::operator`]): the squared norm a kernel returns is read against two nested ranges,
//! so that every x whose largest part lies outside [2^−400, 2^400) is caught, at the cost of
//! one comparison per product.

use crate::pow2::pow2;

/// Inputs whose largest part has an exponent in [−X_EXP_SAFE, X_EXP_SAFE) are used as they
/// are (see the module docs, "Range").
const X_EXP_SAFE: i32 = 400;

/// Below this squared norm returned by a kernel's input check, the product takes the slow
/// path (see the module docs). A kernel returns q within [κ⁻², κ²]·‖x‖² (κ² < 2^14), and an
/// x whose parts are all below 2^−400 has ‖x‖² < 2N·2^−800 < 2^−757 for N < 2^42, so
/// q < 2^−743 < 2^−740: every such x is caught, and any x with ‖x‖ ≥ 2^−363 is not.
const NORM_SQR_MIN: f64 = pow2(-740);

/// At or above this squared norm the product takes the slow path: an x with a part of at
/// least 2^400 has ‖x‖² ≥ 2^800, so q ≥ 2^786 > 2^780 (and q is ∞ or NaN for a non-finite
/// or overflowing x).
const NORM_SQR_MAX: f64 = pow2(780);

/// Whether a kernel's squared norm q of x sends the product to the slow path (x may need
/// rescaling, or holds a non-finite entry).
#[inline(always)]
pub(crate) fn needs_rescale(q: f64) -> bool {
    // NaN is outside every range.
    !(NORM_SQR_MIN..NORM_SQR_MAX).contains(&q)
}

/// The exponent t by which a vector whose largest part has exponent `max_exp` is rescaled
/// (x·2^−t) on the slow path, or None when it is used as it is.
#[inline]
pub(crate) fn rescale_exponent(max_exp: Option<i32>) -> Option<i32> {
    max_exp.filter(|t| !(-X_EXP_SAFE..X_EXP_SAFE).contains(t))
}
