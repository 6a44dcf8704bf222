//! The direct sums in plain Rust: the reference the AVX2 kernel is tested against, and what
//! runs on CPUs without it.

use num_complex::Complex64 as C;

/// `Taps::sums` (`re`, `im` the taps, N = x.len()) for the rows j < N only, in
/// the same order as the kernel; separate multiplies and adds, since `mul_add` is a slow
/// library call on CPUs without FMA.
pub(super) fn sums(re: &[f64], im: &[f64], x: &[C], rev: bool, conj: bool, z: &mut [C]) {
    let n = x.len();
    let sign = if conj { -1.0 } else { 1.0 };
    for (j, zj) in z.iter_mut().enumerate().take(n) {
        let (mut sr, mut si) = (0.0f64, 0.0f64);
        for k in 0..n {
            let v = if rev { x[n - 1 - k] } else { x[k] };
            let (xr, xi) = (v.re, sign * v.im);
            let i = j + n - 1 - k;
            let (tr, ti) = (re[i], im[i]);
            sr += tr * xr - ti * xi;
            si += tr * xi + ti * xr;
        }
        *zj = C::new(sr, sign * si);
    }
}
