//! The passes in plain Rust: the reference the vector tiers are tested against, and what runs
//! on CPUs without them. The entry points in [`crate::pointwise`] check the lengths first.

use super::{Powers, C};

/// y ⊙= w; Σ|y_k|² (before).
#[inline]
pub(super) fn mul_assign(y: &mut [C], w: &[C]) -> f64 {
    let mut acc = 0.0;
    for (y, w) in y.iter_mut().zip(w) {
        acc += y.norm_sqr();
        *y *= w;
    }
    acc
}

/// dst = src; Σ|src_k|².
#[inline]
pub(super) fn copy_to(dst: &mut [C], src: &[C]) -> f64 {
    dst.copy_from_slice(src);
    norm_sqr(src)
}

/// Σ|a_k|².
#[inline]
pub(super) fn norm_sqr(a: &[C]) -> f64 {
    a.iter().map(|a| a.norm_sqr()).sum()
}

/// dst_k = src_k·r^k; Σ|src_k|².
#[inline]
pub(super) fn mul_powers_to(dst: &mut [C], src: &[C], g: &Powers) -> f64 {
    let mut acc = 0.0;
    for (k, (d, s)) in dst.iter_mut().zip(src).enumerate() {
        acc += s.norm_sqr();
        *d = s * g.at(k);
    }
    acc
}

/// copy = src and dst_k = src_k·r^k; Σ|src_k|².
#[inline]
pub(super) fn copy_and_mul_powers_to(copy: &mut [C], dst: &mut [C], src: &[C], g: &Powers) -> f64 {
    copy.copy_from_slice(src);
    mul_powers_to(dst, src, g)
}

/// y_k ·= r^k.
#[inline]
pub(super) fn mul_powers_assign(y: &mut [C], g: &Powers) {
    for (k, y) in y.iter_mut().enumerate() {
        *y *= g.at(k);
    }
}

/// y_k += t_k·r^k.
#[inline]
pub(super) fn mul_powers_add(y: &mut [C], t: &[C], g: &Powers) {
    for (k, (y, t)) in y.iter_mut().zip(t).enumerate() {
        *y += t * g.at(k);
    }
}

/// dst\[j·stride\] = p·src\[j\] (p = None: a copy).
#[inline]
pub(super) fn to_strided(dst: &mut [C], stride: usize, src: &[C], p: Option<C>) {
    assert!(src.is_empty() || (src.len() - 1) * stride < dst.len());
    match p {
        Some(p) => (0..src.len()).for_each(|j| dst[j * stride] = p * src[j]),
        None => {
            let d = dst.as_mut_ptr();
            // SAFETY: j·stride < dst.len() for j < src.len(), checked above.
            src.iter()
                .enumerate()
                .for_each(|(j, v)| unsafe { *d.add(j * stride) = *v });
        }
    }
}

/// dst\[j\] (+)= p·src\[j·stride\] (p = None: ·1).
#[inline]
pub(super) fn from_strided(dst: &mut [C], src: &[C], stride: usize, p: Option<C>, add: bool) {
    assert!(dst.is_empty() || (dst.len() - 1) * stride < src.len());
    match p {
        Some(p) if add => (0..dst.len()).for_each(|j| dst[j] += p * src[j * stride]),
        Some(p) => (0..dst.len()).for_each(|j| dst[j] = p * src[j * stride]),
        None => {
            let s = src.as_ptr();
            // SAFETY: j·stride < src.len() for j < dst.len(), checked above.
            let at = |j: usize| unsafe { *s.add(j * stride) };
            if add {
                dst.iter_mut().enumerate().for_each(|(j, d)| *d += at(j));
            } else {
                dst.iter_mut().enumerate().for_each(|(j, d)| *d = at(j));
            }
        }
    }
}
