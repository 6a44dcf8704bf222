//! The table of powers r^k the scaling passes multiply by, in a two-level form of
//! O(√len) memory and the storage order the vector passes read.

use num_complex::Complex64 as C;

/// The two-level table of a geometric sequence r^k (k < hi.len()·B, B = 2^shift a power of
/// two ≥ 4): r^k = hi\[k >> shift\]·lo\[k mod B\], with hi\[a\] = r^{a·B} and lo\[b\] = r^b
/// formed directly by the caller (no recurrence), O(hi.len() + B) memory.
///
/// lo is stored split into real and imaginary parts, each group of four in the order 0, 2, 1, 3:
/// the order in which the AVX passes hold four complex values in two registers after one
/// in-lane unpack (re of (0, 2, 1, 3) and im of (0, 2, 1, 3)), so a product with the table needs
/// no shuffle of the table and two per four values of the data, against three per two with
/// interleaved tables.
#[derive(Clone)]
pub(crate) struct Powers {
    /// hi\[a\] = r^{a·B}, hi\[0\] = 1.
    pub(crate) hi: Vec<C>,
    /// Re lo\[b\] = Re r^b, at `slot(b)`.
    pub(crate) lo_re: Vec<f64>,
    /// Im lo\[b\] = Im r^b, at `slot(b)`.
    pub(crate) lo_im: Vec<f64>,
    /// log₂ B.
    pub(crate) shift: u32,
}

/// Where lo\[j\] is stored: groups of four in the order 0, 2, 1, 3.
#[inline(always)]
fn slot(j: usize) -> usize {
    (j & !3) | ((j & 1) << 1) | ((j >> 1) & 1)
}

impl Powers {
    /// From hi\[a\] = r^{a·B} and lo\[b\] = r^b (B = lo.len()). hi\[0\] = r⁰ = 1 is
    /// required (a single-block table is applied as lo alone).
    pub(crate) fn new(hi: Vec<C>, lo: &[C]) -> Self {
        let b = lo.len();
        assert!(b.is_power_of_two() && b >= 4 && !hi.is_empty());
        debug_assert!(hi[0] == C::new(1.0, 0.0));
        let (mut lo_re, mut lo_im) = (vec![0.0; b], vec![0.0; b]);
        for (j, l) in lo.iter().enumerate() {
            lo_re[slot(j)] = l.re;
            lo_im[slot(j)] = l.im;
        }
        Self {
            hi,
            lo_re,
            lo_im,
            shift: b.trailing_zeros(),
        }
    }

    /// How many entries the table covers (hi.len()·B).
    pub(crate) fn len(&self) -> usize {
        self.hi.len() << self.shift
    }

    /// lo\[j\].
    #[inline(always)]
    pub(super) fn lo(&self, j: usize) -> C {
        C::new(self.lo_re[slot(j)], self.lo_im[slot(j)])
    }

    /// r^k = hi\[k >> shift\]·lo\[k mod B\], as the passes form it.
    #[inline(always)]
    pub(crate) fn at(&self, k: usize) -> C {
        let l = self.lo(k & ((1 << self.shift) - 1));
        if self.hi.len() == 1 {
            l
        } else {
            self.hi[k >> self.shift] * l
        }
    }
}
