//! The packing passes of the CRT form of a real cyclic convolution of length L = 4q
//! (z^L − 1 = (z^{L/2} − 1)(z^{L/2} + 1)): the split of x into its cyclic half x⁺ and its
//! negacyclic half x⁻ (packed as complex entries for the half-length complex product), and
//! the join of the two results, each in one pass and with the real scaling D where given.

use super::scale::RealScale;
use num_complex::Complex64;

type C = Complex64;

/// The four quarters of a slice of length 4q.
fn quarters(v: &[f64], q: usize) -> [&[f64]; 4] {
    let (a, r) = v.split_at(q);
    let (b, r) = r.split_at(q);
    let (c, d) = r.split_at(q);
    [a, b, c, &d[..q]]
}

/// With m = L/2 = 2q: x⁺ = x_lo + x_hi into `lo` (length m) and x⁻ = x_lo − x_hi packed as
/// the negacyclic part's complex input px_p = x⁻_p + i·x⁻_{p+q} (p < q), in one pass over x,
/// with D⁻¹ when `scale` is given (x_{p+jq}·(r^{−p}·r^{−jq})); returns Σ (D⁻¹x)_i².
pub(crate) fn split_in(
    x: &[f64],
    lo: &mut [f64],
    px: &mut [C],
    q: usize,
    scale: Option<&RealScale>,
) -> f64 {
    // Quarters of x: 0 = [0, q), 1 = [q, m), 2 = [m, m + q), 3 = [m + q, L).
    let [x0, x1, x2, x3] = quarters(x, q);
    let (l0, l1) = lo.split_at_mut(q);
    let mut sq = 0.0;
    let mut step = |a: f64, b: f64, c: f64, d: f64, lo0: &mut f64, lo1: &mut f64, z: &mut C| {
        sq += a * a + b * b + c * c + d * d;
        *lo0 = a + b;
        *lo1 = c + d;
        *z = C::new(a - b, c - d);
    };
    let outs = l0.iter_mut().zip(l1.iter_mut()).zip(px[..q].iter_mut());
    let ins = x0.iter().zip(x1).zip(x2).zip(x3);
    match scale {
        None => {
            for (((lo0, lo1), z), (((&a, &c), &b), &d)) in outs.zip(ins) {
                step(a, b, c, d, lo0, lo1, z);
            }
        }
        Some(sc) => {
            let [_, s1, s2, s3] = sc.inv_step;
            // The block's low table first in each zip, so that it ends the block before
            // an element of x is taken.
            let mut both = outs.zip(ins);
            for (h, lo) in sc.inv_blocks() {
                for (&l, (((lo0, lo1), z), (((&a, &c), &b), &d))) in lo.iter().zip(both.by_ref()) {
                    let i = h * l;
                    step(a * i, b * (i * s2), c * (i * s1), d * (i * s3), lo0, lo1, z);
                }
            }
        }
    }
    sq
}

/// [`split_in`] of `work` into its own low half (each step reads its four entries before it
/// writes the low ones) and px, unscaled.
pub(crate) fn split_in_place(work: &mut [f64], px: &mut [C], q: usize) {
    let (lo, hi) = work.split_at_mut(2 * q);
    let (l0, l1) = lo.split_at_mut(q);
    let (h0, h1) = hi.split_at(q);
    for ((((a, c), &b), &d), z) in l0
        .iter_mut()
        .zip(l1.iter_mut())
        .zip(h0)
        .zip(&h1[..q])
        .zip(&mut px[..q])
    {
        let (u, v) = (*a, *c);
        *a = u + b;
        *c = v + d;
        *z = C::new(u - b, v - d);
    }
}

/// out_lo = y⁺ + y⁻, out_hi = y⁺ − y⁻ with y⁺ in out's low half and y⁻ packed in py
/// (y⁻_p = Re py_p, y⁻_{p+q} = Im py_p), with D when `scale` is given
/// (y_{p+jq}·(r^p·r^{jq})).
pub(crate) fn join_out(out: &mut [f64], py: &[C], q: usize, scale: Option<&RealScale>) {
    let (lo, hi) = out.split_at_mut(2 * q);
    let (o0, o1) = lo.split_at_mut(q);
    let (o2, o3) = hi.split_at_mut(q);
    let quads = o0
        .iter_mut()
        .zip(o1.iter_mut())
        .zip(o2.iter_mut())
        .zip(o3.iter_mut());
    match scale {
        None => {
            for ((((a, c), b), d), z) in quads.zip(&py[..q]) {
                let (u, v) = (*a, *c);
                *a = u + z.re;
                *b = u - z.re;
                *c = v + z.im;
                *d = v - z.im;
            }
        }
        Some(sc) => {
            let [_, s1, s2, s3] = sc.fwd_step;
            let mut all = quads.zip(&py[..q]);
            for (h, lo) in sc.fwd_blocks() {
                for (&l, ((((a, c), b), d), z)) in lo.iter().zip(all.by_ref()) {
                    let f = h * l;
                    let (u, v) = (*a, *c);
                    *a = (u + z.re) * f;
                    *b = (u - z.re) * (f * s2);
                    *c = (v + z.im) * (f * s1);
                    *d = (v - z.im) * (f * s3);
                }
            }
        }
    }
}
