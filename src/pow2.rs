//! Exact power-of-two arithmetic: binary exponents, and scaling by 2^k rounded once. A
//! scaling by a power of two is exact unless it overflows or lands in the subnormals, so the
//! operator, the spectrum, the solver and the classifier use these to keep extreme data in
//! range without changing any result.

use num_complex::Complex64 as C;

/// 2^e for −1022 ≤ e ≤ 1023 (a normal power of two; exact).
pub(crate) const fn pow2(e: i32) -> f64 {
    assert!(e >= -1022 && e <= 1023);
    f64::from_bits(((1023 + e) as u64) << 52)
}

/// ⌊log₂|v|⌋ for finite v ≠ 0 (subnormals included), from the bits.
pub(crate) fn ilogb(v: f64) -> i32 {
    let bits = v.to_bits() & !(1u64 << 63);
    let e = (bits >> 52) as i32;
    if e == 0 {
        // Subnormal: 2^(p − 1074) for the top set bit p of the mantissa.
        (63 - bits.leading_zeros() as i32) - 1074
    } else {
        e - 1023
    }
}

/// v·2^n rounded once (the scaling of C's `scalbn`): exact unless the result overflows (±∞)
/// or is subnormal. For |n| beyond one power of two it multiplies in steps that stay exact
/// (toward the subnormal range keeping 53 bits in hand, so that only the last step rounds).
pub(crate) fn scalbn(v: f64, mut n: i32) -> f64 {
    let mut y = v;
    if n > 1023 {
        y *= pow2(1023);
        n -= 1023;
        if n > 1023 {
            y *= pow2(1023);
            n = (n - 1023).min(1023);
        }
    } else if n < -1022 {
        let down = pow2(-1022) * pow2(53);
        y *= down;
        n += 1022 - 53;
        if n < -1022 {
            y *= down;
            n = (n + 1022 - 53).max(-1022);
        }
    }
    y * pow2(n)
}

/// v_k ·= 2^e for every k, each part rounded once ([`scalbn`]); nothing for e = 0. Parts are
/// scaled separately, so a part that overflows is ±∞ and never turns the other into NaN.
pub(crate) fn scale_pow2(v: &mut [C], e: i32) {
    if e == 0 {
    } else if (-1022..=1023).contains(&e) {
        let f = pow2(e);
        v.iter_mut().for_each(|z| *z = C::new(z.re * f, z.im * f));
    } else {
        v.iter_mut()
            .for_each(|z| *z = C::new(scalbn(z.re, e), scalbn(z.im, e)));
    }
}

/// ⌊log₂ max_k max(|re v_k|, |im v_k|)⌋, `None` when every v_k is 0 (v finite).
pub(crate) fn max_exponent(v: &[C]) -> Option<i32> {
    let m = v
        .iter()
        .fold(0.0f64, |m, z| m.max(z.re.abs()).max(z.im.abs()));
    (m > 0.0).then(|| ilogb(m))
}

/// The exponent ⌊log₂|v|⌋ of a finite nonzero v ([`ilogb`]); `None` for 0 and non-finite v.
pub(crate) fn exponent(v: f64) -> Option<i32> {
    (v != 0.0 && v.is_finite()).then(|| ilogb(v))
}

/// z·2^n, each part rounded once ([`scalbn`]).
pub(crate) fn scalbn_c(z: C, n: i32) -> C {
    C::new(scalbn(z.re, n), scalbn(z.im, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ilogb, exponent, scalbn and max_exponent against their definitions, subnormals and the extremes
    /// of the exponent range included.
    #[test]
    fn powers_of_two() {
        for (v, e) in [(1.0, 0), (1.5, 0), (0.75, -1), (-8.0, 3), (f64::MAX, 1023)] {
            assert_eq!(ilogb(v), e, "{v}");
        }
        assert_eq!(ilogb(f64::MIN_POSITIVE), -1022);
        assert_eq!(ilogb(5e-324), -1074);
        assert_eq!(ilogb(3.0 * 5e-324), -1073);
        assert_eq!(exponent(0.0), None);
        assert_eq!(exponent(f64::NAN), None);
        assert_eq!(exponent(-0.75), Some(-1));
        assert_eq!(scalbn(1.0, 1023), f64::MAX / (2.0 - f64::EPSILON));
        assert_eq!(scalbn(1.0, 1024), f64::INFINITY);
        assert_eq!(scalbn(-3.0, 2000), f64::NEG_INFINITY);
        assert_eq!(scalbn(1.0, -1074), 5e-324);
        assert_eq!(scalbn(1.0, -1075), 0.0);
        // Rounded once into the subnormals: 1.5·2^-1074 is a tie, to even 2^-1073; exact
        // both ways where the result is normal.
        assert_eq!(scalbn(1.5, -1074), 1e-323);
        assert_eq!(scalbn(scalbn(0.3, 1000), -1000), 0.3);
        assert_eq!(scalbn(f64::MIN_POSITIVE, 2000), pow2(978));
        assert_eq!(scalbn(pow2(1000), -2000), pow2(-1000));
        assert_eq!(scalbn(scalbn(0.3, -900), 900), 0.3);
        let mut v = vec![C::new(1e308, -3.0), C::new(0.0, 1e-300)];
        scale_pow2(&mut v, 10);
        assert_eq!(v[0], C::new(f64::INFINITY, -3072.0));
        assert_eq!(max_exponent(&[C::new(0.0, 0.0)]), None);
        assert_eq!(
            max_exponent(&[C::new(0.5, -4.0), C::new(3.0, 0.0)]),
            Some(2)
        );
    }
}
