//! The product kernels of the λ-circulants and of the Toeplitz matrices, for complex and real
//! data: which kernel an operator of size N and factor λ takes and its product on one vector
//! (`choice.rs`; [`Method`], [`Op`]), the real-data kernels built on the real FFT engines of
//! `src/fft/real/` (`real/`), one batch driver generic over the field (`batch.rs`, with
//! the rescaling rule of `range.rs` and the scratch pool of `scratch.rs`), a λ-circulant's
//! kernels as one value (`circulant.rs`, what [`crate::LambdaCirculant`] and the real
//! skew-circulant parts hold) and a Toeplitz matrix's (`toeplitz.rs`).
//!
//! Dependencies: on `fft`, `direct`, `spectrum`, `scalar`, `alloc`, `pow2`, `error`; the
//! operator types (`operator`, `toeplitz`) sit above and are never named here.

mod batch;
mod choice;
mod circulant;
mod range;
mod real;
mod scratch;
mod toeplitz;

pub(crate) use batch::Batch;
pub(crate) use choice::{choose_method, preflight, DIRECT_MAX};
pub use choice::{Method, Op};
#[cfg(feature = "python")]
pub(crate) use choice::{DIRECT_CONVOLUTION_MAX, KAPPA_DIAGONAL};
pub(crate) use circulant::{reciprocal, row_of_column, Circulant};
pub(crate) use real::RealKernel;
pub(crate) use toeplitz::ToeplitzProducts;
