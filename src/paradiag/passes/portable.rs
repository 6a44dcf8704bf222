//! The portable forms of the passes (module docs of [`super`]).

use super::{Span, C};

/// [`super::divide`], one entry at a time (also the reference for the AVX2 form).
pub(super) fn divide(v: &mut [C], s: &[C], a: &[C]) {
    let n = v.len();
    for (k, x) in v.iter_mut().enumerate() {
        let mut den = s[k] * a[0];
        for (j, aj) in a.iter().enumerate().skip(1) {
            den += s[j * n + k] * aj;
        }
        let inv = 1.0 / (den.re * den.re + den.im * den.im);
        *x *= C::new(den.re * inv, -den.im * inv);
    }
}

/// [`super::mul_add`], one entry at a time.
pub(super) fn mul_add(acc: &mut [C], c: &[C], x: &[C]) {
    for ((a, c), x) in acc.iter_mut().zip(c).zip(x) {
        *a += c * x;
    }
}

/// [`super::gather`], one value at a time.
///
/// # Safety
/// As [`super::gather`].
pub(super) unsafe fn gather(src: *const C, s: Span, tile: &mut [C], pre: Option<&[C]>) {
    for n in 0..s.n_t {
        // SAFETY: row n's columns i0..i0+nb are in bounds and not written meanwhile.
        let row = unsafe { std::slice::from_raw_parts(src.add(n * s.n_x + s.i0), s.nb) };
        let g = pre.map_or(C::new(1.0, 0.0), |p| p[n]);
        for (b, &x) in row.iter().enumerate() {
            tile[b * s.ld + n] = if pre.is_some() { x * g } else { x };
        }
    }
}

/// [`super::scatter`], one value at a time.
///
/// # Safety
/// As [`super::scatter`].
pub(super) unsafe fn scatter(tile: &[C], dst: *mut C, s: Span, post: Option<&[C]>) -> bool {
    let mut acc = 0.0f64;
    for n in 0..s.n_t {
        // SAFETY: row n's columns i0..i0+nb are in bounds and touched by no other thread.
        let row = unsafe { std::slice::from_raw_parts_mut(dst.add(n * s.n_x + s.i0), s.nb) };
        let g = post.map_or(C::new(1.0, 0.0), |p| p[n]);
        for (b, y) in row.iter_mut().enumerate() {
            let v = tile[b * s.ld + n];
            let v = if post.is_some() { v * g } else { v };
            acc += v.re * 0.0 + v.im * 0.0;
            *y = v;
        }
    }
    acc == 0.0
}
