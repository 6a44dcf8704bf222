//! The copy-in and copy-out of a multilevel product (`kernel.rs`), one row of the last level
//! at a time, so that the FFT passes run them on the worker that transforms the row: x·2^−t
//! scaled by D_S⁻¹ into the grid (scanning x for NaN/∞ and for its range on the way), the
//! product scaled by D_S·2^back out of it, and for Aᵀ, Aᴴ the final reversal (and
//! conjugation) of the result.

use super::fftn::PARALLEL_MIN;
use super::kernel::Level;
use crate::operator::Op;
use crate::pow2::{ilogb, scalbn_c};
use num_complex::Complex64;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

type C = Complex64;

const ONE: C = C::new(1.0, 0.0);

/// A scaled level's (D_l, D_l⁻¹) = (γ^k, γ^−k), k < n_l.
type Tables<'a> = (&'a [C], &'a [C]);

/// Inputs whose largest part has a binary exponent outside [−INPUT_EXP, INPUT_EXP) are scaled
/// into range first: inside it, no intermediate of a product (the entries held within
/// 2^±256, sums of ≤ 2^60 terms) comes near f64::MAX or the subnormals.
const INPUT_EXP: i32 = 400;

/// The rows of x (R rows of n_d values, C order) as one product reads them and of the
/// result as it writes them: row r of the grid holds x's row r, or for Aᵀ, Aᴴ (A
/// persymmetric: Aᵀ = JAJ) x's row R − 1 − r reversed and, for Aᴴ, conjugated.
pub(super) struct Copies<'a> {
    x: &'a [C],
    /// n_d.
    last: usize,
    /// R = N/n_d.
    rows: usize,
    /// For each level before the last: n_l, its stride in the row index, its (D_l, D_l⁻¹)
    /// when scaled.
    outer: Vec<(usize, usize, Option<Tables<'a>>)>,
    /// The last level's (D, D⁻¹) when scaled.
    last_tables: Option<Tables<'a>>,
    reverse: bool,
    conj: bool,
    /// x is scaled by 2^−t on the way in.
    t: i32,
    /// The result is scaled by 2^back on the way out.
    back: i32,
    /// Where the rows read are scanned, if anywhere.
    scan: Option<&'a Scan>,
}

impl<'a> Copies<'a> {
    /// The copies of one product of `op` on x with these levels (n_l, and D_l on the scaled
    /// ones): x·2^−t in, the result ·2^back out, x's rows scanned into `scan` if given.
    pub(super) fn new(
        levels: &'a [Level],
        x: &'a [C],
        op: Op,
        (t, back): (i32, i32),
        scan: Option<&'a Scan>,
    ) -> Self {
        let d = levels.len();
        let last = levels[d - 1].n();
        let mut outer = Vec::with_capacity(d - 1);
        let mut stride = 1;
        for lev in levels[..d - 1].iter().rev() {
            outer.push((lev.n(), stride, lev.tables()));
            stride *= lev.n();
        }
        // The factor of a row multiplies the levels' entries first to last.
        outer.reverse();
        Self {
            x,
            last,
            rows: x.len() / last,
            outer,
            last_tables: levels[d - 1].tables(),
            reverse: op != Op::Plain,
            conj: op == Op::Adjoint,
            t,
            back,
            scan,
        }
    }

    /// Π_{l<d} D_l\[i_l\] (or D_l⁻¹ when `inverse`) over the scaled levels before the last,
    /// i the multi-index of row r; products in level order.
    fn factor(&self, r: usize, inverse: bool) -> C {
        let mut f = ONE;
        for &(n, stride, tables) in &self.outer {
            if let Some((d, dinv)) = tables {
                let i = (r / stride) % n;
                f *= if inverse { dinv[i] } else { d[i] };
            }
        }
        f
    }

    /// Row r of the grid (`dst`, n_d values) from x: copied as it is when no reversal,
    /// conjugation, power of two or factor applies, else each value v·2^−t times
    /// (factor·D⁻¹\[k\]).
    pub(super) fn load(&self, r: usize, dst: &mut [C]) {
        let last = self.last;
        let src_row = if self.reverse { self.rows - 1 - r } else { r };
        let src = &self.x[src_row * last..(src_row + 1) * last];
        if let Some(scan) = self.scan {
            scan.row(src, src_row * last);
        }
        let f = self.factor(r, true);
        let dinv = self.last_tables.map(|t| t.1);
        if !self.reverse && self.t == 0 && dinv.is_none() && f == ONE {
            dst.copy_from_slice(src);
            return;
        }
        for (k, w) in dst.iter_mut().enumerate() {
            let mut v = if self.reverse {
                src[last - 1 - k]
            } else {
                src[k]
            };
            if self.conj {
                v = v.conj();
            }
            if self.t != 0 {
                v = scalbn_c(v, -self.t);
            }
            let mut g = f;
            if let Some(di) = dinv {
                g *= di[k];
            }
            *w = v * g;
        }
    }

    /// Row r of the result in place: each value w times (factor·D\[k\]), then ·2^back (the
    /// product alone when nothing is reversed and no factor applies).
    pub(super) fn store(&self, r: usize, row: &mut [C]) {
        let f = self.factor(r, false);
        let d = self.last_tables.map(|t| t.0);
        let back = self.back;
        if !self.reverse && d.is_none() && f == ONE {
            if back != 0 {
                row.iter_mut().for_each(|v| *v = scalbn_c(*v, back));
            }
            return;
        }
        for (k, w) in row.iter_mut().enumerate() {
            let mut g = f;
            if let Some(dl) = d {
                g *= dl[k];
            }
            let mut v = *w * g;
            if back != 0 {
                v = scalbn_c(v, back);
            }
            *w = v;
        }
    }

    /// The result of Aᵀ or Aᴴ from the rows stored: y reversed (and conjugated for Aᴴ) in
    /// place, on the rayon pool for long vectors; nothing for A.
    pub(super) fn finish(&self, y: &mut [C]) {
        if !self.reverse {
            return;
        }
        let conj = self.conj;
        let n = y.len();
        let (lo, rest) = y.split_at_mut(n / 2);
        let (mid, hi) = rest.split_at_mut(n % 2);
        let swap = |(a, b): (&mut C, &mut C)| {
            std::mem::swap(a, b);
            if conj {
                *a = a.conj();
                *b = b.conj();
            }
        };
        if n >= PARALLEL_MIN {
            lo.par_iter_mut()
                .zip(hi.par_iter_mut().rev())
                .with_min_len(1 << 12)
                .for_each(swap);
        } else {
            lo.iter_mut().zip(hi.iter_mut().rev()).for_each(swap);
        }
        if conj {
            mid.iter_mut().for_each(|z| *z = z.conj());
        }
    }
}

/// What the rows of x read by a product hold: the largest |re|, |im| of the finite rows and
/// the first index of a NaN/∞, gathered from the workers.
pub(super) struct Scan {
    /// The largest |re|, |im| as bits (for non-negative floats their order is the integers').
    big: AtomicU64,
    /// The first index of a NaN/∞ (usize::MAX: none).
    bad: AtomicUsize,
}

impl Scan {
    /// Nothing seen yet.
    pub(super) fn new() -> Self {
        Self {
            big: AtomicU64::new(0),
            bad: AtomicUsize::new(usize::MAX),
        }
    }

    /// The values of x from index `start` on.
    fn row(&self, src: &[C], start: usize) {
        // |v| as bits: the exponent field reaches 0x7ff (the largest values) only for NaN/∞,
        // so the row's maximum tells both; four lanes keep the integer maxima independent.
        const ABS: u64 = !(1 << 63);
        let mut m = [0u64; 4];
        let pairs = src.chunks_exact(2);
        let rest = pairs.remainder();
        for p in pairs {
            m[0] = m[0].max(p[0].re.to_bits() & ABS);
            m[1] = m[1].max(p[0].im.to_bits() & ABS);
            m[2] = m[2].max(p[1].re.to_bits() & ABS);
            m[3] = m[3].max(p[1].im.to_bits() & ABS);
        }
        for z in rest {
            m[0] = m[0].max(z.re.to_bits() & ABS);
            m[1] = m[1].max(z.im.to_bits() & ABS);
        }
        let top = m.into_iter().max().unwrap_or(0);
        if top < f64::INFINITY.to_bits() {
            self.big.fetch_max(top, Ordering::Relaxed);
        } else if let Some(i) = src
            .iter()
            .position(|z| !(z.re.is_finite() && z.im.is_finite()))
        {
            self.bad.fetch_min(start + i, Ordering::Relaxed);
        }
    }

    /// The power of two t by which x is scaled for the product (0 unless its largest part
    /// lies outside [2^−INPUT_EXP, 2^INPUT_EXP)), or the index of the first NaN/∞ seen.
    pub(super) fn exponent(&self) -> Result<i32, usize> {
        let bad = self.bad.load(Ordering::Relaxed);
        if bad != usize::MAX {
            return Err(bad);
        }
        let big = f64::from_bits(self.big.load(Ordering::Relaxed));
        if big == 0.0 {
            return Ok(0);
        }
        let e = ilogb(big);
        Ok(if (-INPUT_EXP..INPUT_EXP).contains(&e) {
            0
        } else {
            e
        })
    }
}
