//! The real FFT engines of the real-data products, beside the complex forms of `src/fft/`:
//! the real cyclic convolution by realfft (`conv.rs`), the packing passes of its CRT form
//! (`crt.rs`) and the real scaling tables D_r (`scale.rs`); the kernels that combine them
//! are in `src/kernel/real/`.

mod conv;
mod crt;
mod scale;

pub(crate) use conv::RealConv;
pub(crate) use crt::{join_out, split_in, split_in_place};
pub(crate) use scale::RealScale;

use num_complex::Complex64;

type C = Complex64;

/// The reals of a complex buffer (two per entry).
pub(crate) fn as_real(s: &mut [C]) -> &mut [f64] {
    bytemuck::cast_slice_mut(s)
}

/// A real buffer of even length as complex entries (re, im pairs).
pub(crate) fn as_complex(s: &mut [f64]) -> &mut [C] {
    bytemuck::cast_slice_mut(s)
}
