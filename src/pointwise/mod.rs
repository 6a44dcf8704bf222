//! Pointwise passes over complex vectors: the O(N) work of a product around its FFTs, each
//! in a portable form and, on x86_64, vectorised forms.
//!
//! # The passes
//! With ⊙ the elementwise product and r^k the entries of a table of [`Powers`]:
//! - [`mul_assign`]`(y, w)`: y ⊙= w (the product with the spectrum w);
//! - [`copy_to`]`(dst, src)`: dst = src;
//! - [`norm_sqr`]`(a)`: Σ|a_k|²;
//! - [`mul_powers_to`]`(dst, src, g)`: dst_k = src_k·r^k (a scaling D or D⁻¹, a twist);
//! - [`copy_and_mul_powers_to`]`(copy, dst, src, g)`: copy = src and dst_k = src_k·r^k in one
//!   pass;
//! - [`mul_powers_assign`]`(y, g)`: y_k ·= r^k;
//! - [`mul_powers_add`]`(y, t, g)`: y_k += t_k·r^k;
//! - [`to_strided`]`(dst, stride, src, p)`: dst\[j·stride\] = p·src\[j\], a row into a column
//!   of a tile;
//! - [`from_strided`]`(dst, src, stride, p, add)`: dst\[j\] (+)= p·src\[j·stride\], a column
//!   into a row.
//!
//! The checked passes (the first five) return the squared norm Σ|a_k|² of their input a (one
//! FMA per register, accumulated alongside the pass): it is ∞ or NaN when some a_k is
//! non-finite, and it tells the operator whether a product may have overflowed or
//! underflowed (it rescales x then). The vector and portable loops sum in different orders,
//! so these sums agree to rounding only.
//!
//! # Tiers
//! Each [`Tier`] is one module with the same nine functions, of the same names and
//! signatures as the passes above: [`portable`] (plain Rust, safe), `avx2` (AVX2 + FMA, two
//! complex values per register) and `avx512` (AVX-512F, four per register, for the passes
//! around the FFTs; its other functions are AVX2's). The vector functions are `unsafe`: the
//! caller guarantees the tier's instructions and the lengths, which each pass here checks
//! before it dispatches, as one `match` on [`tier()`] per call (not per element). The AVX-512
//! passes do the AVX2 passes' operations in the same order, so they give their results bit
//! for bit wherever those run their vector loops; the AVX2 passes round with FMA, so they
//! agree with the portable ones to a few ulps.
//!
//! The tier is the best the CPU has, unless the environment variable
//! `LAMBDACIRC_SIMD=portable|avx2|avx512` caps it (read once, at the first pass; a tier
//! above the CPU's means its best, an unknown value is ignored). It governs these passes, the
//! direct product's kernel ([`crate::direct`]) and the radix-4 passes of the FFT forms; the
//! FFT libraries choose their own kernels. Unit tests force a tier per thread with
//! `with_tier` and compare every tier the CPU has (`available_tiers`).

use num_complex::Complex64 as C;

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod portable;
mod powers;
#[cfg(test)]
pub(crate) mod tests;

use crate::simd::{tier, Tier};
pub(crate) use powers::Powers;

/// `$f(args…)` of the module of the thread's [`tier()`].
macro_rules! on_tier {
    ($f:ident($($a:expr),*)) => {
        match tier() {
            // SAFETY: `tier` returns a vector tier only where the CPU has its instructions
            // (AVX-512F with AVX2 and FMA, or AVX2 and FMA); the caller checked the lengths.
            #[cfg(target_arch = "x86_64")]
            Tier::Avx512 => unsafe { avx512::$f($($a),*) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Tier::Avx2 => unsafe { avx2::$f($($a),*) },
            _ => portable::$f($($a),*),
        }
    };
}

/// y ⊙= w; Σ|y_k|² (before).
pub(crate) fn mul_assign(y: &mut [C], w: &[C]) -> f64 {
    assert!(w.len() >= y.len());
    on_tier!(mul_assign(y, w))
}

/// dst = src; Σ|src_k|².
pub(crate) fn copy_to(dst: &mut [C], src: &[C]) -> f64 {
    assert!(dst.len() == src.len());
    on_tier!(copy_to(dst, src))
}

/// Σ|a_k|².
pub(crate) fn norm_sqr(a: &[C]) -> f64 {
    on_tier!(norm_sqr(a))
}

/// dst_k = src_k·r^k for the table `g`; Σ|src_k|².
pub(crate) fn mul_powers_to(dst: &mut [C], src: &[C], g: &Powers) -> f64 {
    assert!(src.len() == dst.len() && g.len() >= dst.len());
    on_tier!(mul_powers_to(dst, src, g))
}

/// copy = src and dst_k = src_k·r^k in one pass; Σ|src_k|².
pub(crate) fn copy_and_mul_powers_to(copy: &mut [C], dst: &mut [C], src: &[C], g: &Powers) -> f64 {
    assert!(src.len() == dst.len() && copy.len() == src.len() && g.len() >= dst.len());
    on_tier!(copy_and_mul_powers_to(copy, dst, src, g))
}

/// y_k ·= r^k.
pub(crate) fn mul_powers_assign(y: &mut [C], g: &Powers) {
    assert!(g.len() >= y.len());
    on_tier!(mul_powers_assign(y, g))
}

/// y_k += t_k·r^k.
pub(crate) fn mul_powers_add(y: &mut [C], t: &[C], g: &Powers) {
    assert!(t.len() == y.len() && g.len() >= y.len());
    on_tier!(mul_powers_add(y, t, g))
}

/// dst\[j·stride\] = p·src\[j\] for j < src.len() (p = None: a plain copy): a row written
/// into a column of a tile.
pub(crate) fn to_strided(dst: &mut [C], stride: usize, src: &[C], p: Option<C>) {
    assert!(src.is_empty() || (src.len() - 1) * stride < dst.len());
    on_tier!(to_strided(dst, stride, src, p))
}

/// dst\[j\] = p·src\[j·stride\] for j < dst.len(), or dst\[j\] += p·src\[j·stride\] if `add`
/// (p = None: ·1): a column of a tile written into a row.
pub(crate) fn from_strided(dst: &mut [C], src: &[C], stride: usize, p: Option<C>, add: bool) {
    assert!(dst.is_empty() || (dst.len() - 1) * stride < src.len());
    on_tier!(from_strided(dst, src, stride, p, add))
}
