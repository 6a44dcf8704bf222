//! d-dimensional FFTs of C-order arrays: a 1-D rustfft plan along each axis (from the
//! crate's plan cache, `src/fft/plans.rs`), run with `process_with_scratch` on contiguous
//! rows. The last axis is contiguous; along another axis, blocks of [`BLOCK`] columns are
//! gathered into contiguous rows, transformed together and scattered back, so every pass
//! reads and writes runs of [`BLOCK`] adjacent values.

use crate::fft::plan;
use num_complex::Complex64;
use rustfft::{Fft, FftDirection};
use std::sync::Arc;

type C = Complex64;

/// Columns gathered per pass along a strided axis (16 complex values: four cache lines).
const BLOCK: usize = 16;

/// Forward and inverse plans along each axis of an array of shape `dims`.
#[derive(Clone)]
pub(crate) struct Axes {
    dims: Vec<usize>,
    fwd: Vec<Arc<dyn Fft<f64>>>,
    inv: Vec<Arc<dyn Fft<f64>>>,
    scratch: usize,
}

impl Axes {
    /// The plans for `dims` (every entry ≥ 1).
    pub(crate) fn new(dims: &[usize]) -> Self {
        let fwd: Vec<_> = dims
            .iter()
            .map(|&n| plan(n, FftDirection::Forward))
            .collect();
        let inv: Vec<_> = dims
            .iter()
            .map(|&n| plan(n, FftDirection::Inverse))
            .collect();
        let fft_scratch = fwd
            .iter()
            .chain(&inv)
            .map(|p| p.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        let longest = dims.iter().copied().max().unwrap_or(1);
        Self {
            dims: dims.to_vec(),
            fwd,
            inv,
            scratch: BLOCK * longest + fft_scratch,
        }
    }

    /// The array's length Π dims.
    pub(crate) fn len(&self) -> usize {
        self.dims.iter().product()
    }

    /// The scratch [`transform`](Self::transform) needs.
    pub(crate) fn scratch_len(&self) -> usize {
        self.scratch
    }

    /// The unnormalised d-dimensional DFT of `buf` (length [`len`](Self::len)) in place:
    /// forward (e^{−2πi jk/n} along each axis) or inverse (e^{+2πi jk/n}).
    pub(crate) fn transform(&self, buf: &mut [C], forward: bool, scratch: &mut [C]) {
        debug_assert_eq!(buf.len(), self.len());
        let plans = if forward { &self.fwd } else { &self.inv };
        let mut inner = 1;
        for a in (0..self.dims.len()).rev() {
            along_axis(buf, self.dims[a], inner, plans[a].as_ref(), scratch);
            inner *= self.dims[a];
        }
    }
}

/// The FFT `fft` of length `len` along the axis whose stride is `inner` (the product of the
/// later dimensions), for every position of the other axes.
fn along_axis(buf: &mut [C], len: usize, inner: usize, fft: &dyn Fft<f64>, scratch: &mut [C]) {
    if len == 1 {
        return;
    }
    let (tmp, fs) = scratch.split_at_mut(BLOCK * len);
    if inner == 1 {
        fft.process_with_scratch(buf, fs);
        return;
    }
    for block in buf.chunks_exact_mut(len * inner) {
        let mut c0 = 0;
        while c0 < inner {
            let w = BLOCK.min(inner - c0);
            for r in 0..len {
                let row = &block[r * inner + c0..r * inner + c0 + w];
                for (c, v) in row.iter().enumerate() {
                    tmp[c * len + r] = *v;
                }
            }
            fft.process_with_scratch(&mut tmp[..w * len], fs);
            for r in 0..len {
                let row = &mut block[r * inner + c0..r * inner + c0 + w];
                for (c, v) in row.iter_mut().enumerate() {
                    *v = tmp[c * len + r];
                }
            }
            c0 += w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::multilevel::shape::for_each_index;

    /// The d-dimensional transform against the defining sum, with a strided axis wider
    /// than one block (40 > BLOCK columns) and lengths 1 and a prime; forward then inverse
    /// is N times the identity. Tolerance: the sum's and the FFT's rounding, a few ε·N·‖x‖∞.
    #[test]
    fn transform_is_the_dft() {
        for dims in [vec![3usize, 40], vec![2, 1, 7], vec![5, 4, 3], vec![11]] {
            let n: usize = dims.iter().product();
            let x: Vec<C> = (0..n)
                .map(|k| C::new((k as f64 * 0.37).sin(), (k as f64 * 0.11).cos()))
                .collect();
            let axes = Axes::new(&dims);
            let mut y = x.clone();
            let mut s = vec![C::new(0.0, 0.0); axes.scratch_len()];
            axes.transform(&mut y, true, &mut s);
            let mut idx = Vec::new();
            for_each_index(&dims, |_, i| idx.push(i.to_vec()));
            for (a, l) in idx.iter().enumerate() {
                let mut want = C::new(0.0, 0.0);
                for (b, k) in idx.iter().enumerate() {
                    let phase: f64 = (0..dims.len())
                        .map(|d| (l[d] * k[d]) as f64 / dims[d] as f64)
                        .sum();
                    want += x[b] * C::from_polar(1.0, -std::f64::consts::TAU * phase);
                }
                assert!((y[a] - want).norm() <= 1e-13 * n as f64, "{dims:?} {l:?}");
            }
            axes.transform(&mut y, false, &mut s);
            for (a, b) in y.iter().zip(&x) {
                assert!((a / n as f64 - b).norm() <= 1e-14, "{dims:?}");
            }
        }
    }
}
