//! Exact power-of-two scaling and norms that neither overflow nor underflow.
//!
//! Every function here is *homogeneous*: scaling its input by a power of two scales its output
//! by the same power (or leaves it unchanged), bit for bit, as long as nothing under- or
//! overflows. The solver is built from these and from products that are homogeneous too, which
//! is what makes solve(2^k·Φ, b) = 2^−k·solve(Φ, b) exact.

use crate::pow2::{exponent, scalbn, scalbn_c};
use num_complex::Complex64;

type C = Complex64;

/// max(|re|, |im|) of z.
pub(crate) fn max_part(z: C) -> f64 {
    z.re.abs().max(z.im.abs())
}

/// The largest |re|, |im| over v.
pub(crate) fn max_abs(v: &[C]) -> f64 {
    v.iter().fold(0.0, |a, z| a.max(max_part(*z)))
}

/// |z| as max·√(1 + (min/max)²): homogeneous by construction (min/max is exact under a
/// power-of-two scaling), and it cannot overflow before |z| does.
pub(crate) fn cabs(z: C) -> f64 {
    let (a, b) = (z.re.abs(), z.im.abs());
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    if hi == 0.0 {
        return 0.0;
    }
    let q = lo / hi;
    hi * (1.0 + q * q).sqrt()
}

/// a/b without forming |b|² of the raw b (which under- or overflows for |b| outside
/// 2^±511): b is first scaled by a power of two to 1 ≤ max(|re|, |im|) < 2.
pub(crate) fn cdiv(a: C, b: C) -> C {
    // Inside 2^±500 the plain (a·b̄)/|b|² neither over- nor underflows, and it is the
    // scaled form below bit for bit (the scalings are exact), so homogeneity is kept.
    let (mb, ma) = (max_part(b), max_part(a));
    if (2f64.powi(-500)..=2f64.powi(500)).contains(&mb) && ma <= 2f64.powi(500) {
        return a / b;
    }
    let Some(e) = exponent(mb) else {
        return a / b;
    };
    let bs = scalbn_c(b, -e);
    let d = bs.norm_sqr();
    let q = a * bs.conj();
    // |q| ≤ 2|a|·|b_s| may overflow where a/b does not: then divide first.
    let q = if q.re.is_finite() && q.im.is_finite() {
        q / d
    } else {
        (a / d) * bs.conj()
    };
    scalbn_c(q, -e)
}

/// ‖v‖₂. One pass when Σ|v_k|² lies safely inside the normal range (then the squares that
/// underflow are below 2^−900 of the sum and do not matter); otherwise v is scaled by the
/// power of two of its largest part first.
pub(crate) fn norm2(v: &[C]) -> f64 {
    let s: f64 = v.iter().map(|z| z.re * z.re + z.im * z.im).sum();
    if (2f64.powi(-900)..=2f64.powi(900)).contains(&s) {
        return s.sqrt();
    }
    let a = max_abs(v);
    let Some(e) = exponent(a) else {
        // All zero, or a non-finite entry.
        return if a == 0.0 { 0.0 } else { f64::NAN };
    };
    let s: f64 = v
        .iter()
        .map(|z| {
            let w = scalbn_c(*z, -e);
            w.re * w.re + w.im * w.im
        })
        .sum();
    scalbn(s.sqrt(), e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponents_and_scalbn_as_the_solver_uses_them() {
        for &v in &[
            1.0,
            1.5,
            2.0,
            3.0,
            1e-300,
            1e300,
            5e-324,
            2.2e-308,
            f64::MAX,
        ] {
            let e = exponent(v).unwrap();
            let m = scalbn(v, -e);
            assert!((1.0..2.0).contains(&m), "{v}: {e} {m}");
            assert_eq!(scalbn(m, e), v);
        }
        assert_eq!(exponent(0.0), None);
        assert_eq!(scalbn(1.0, 2000), f64::INFINITY);
        assert_eq!(
            scalbn(f64::MAX, -2000),
            scalbn(scalbn(f64::MAX, -1000), -1000)
        );
    }

    #[test]
    fn norms_and_division_at_extreme_scales() {
        for &s in &[1e-320, 1e-300, 1e-170, 1.0, 1e160, 1e300] {
            let v = [C::new(3.0 * s, 0.0), C::new(0.0, 4.0 * s)];
            let n = norm2(&v);
            assert!(
                (n / (5.0 * s) - 1.0).abs() < 1e-15 || s < 1e-307,
                "{s}: {n}"
            );
            let q = cdiv(C::new(s, s), C::new(s, 0.0));
            assert!((q - C::new(1.0, 1.0)).norm() < 1e-15, "{s}: {q}");
            assert!((cabs(C::new(3.0 * s, 4.0 * s)) / (5.0 * s) - 1.0).abs() < 1e-15 || s < 1e-307);
        }
        // Homogeneity, bit for bit.
        let v = [C::new(0.3, -1.7), C::new(2.5, 0.1), C::new(-0.7, 0.9)];
        for k in [-1000, -600, -3, 1, 7, 600, 1000] {
            let w: Vec<C> = v.iter().map(|z| scalbn_c(*z, k)).collect();
            assert_eq!(norm2(&w), scalbn(norm2(&v), k), "k = {k}");
        }
    }
}
