//! Multilevel λ-circulants and multilevel Toeplitz matrices: d-dimensional operators of shape
//! (n_1, …, n_d) whose products, spectra and solves run on d-dimensional FFTs.
//!
//! # Conventions (every type here)
//! * Vectors of length N = Π n_l are arrays of shape (n_1, …, n_d) flattened in **C order**:
//!   the first level varies slowest.
//! * [`MultilevelCirculant`]: Φ\[j,k\] = m\[(k − j) mod n\]·Π_l (λ_l if k_l < j_l else 1), the
//!   row convention of [`crate::LambdaCirculant`] on every level.
//! * [`MultilevelToeplitz`]: T\[j,k\] = t\[k − j\], t stored as an array of shape
//!   (2n_1 − 1, …, 2n_d − 1), offset d_l at index d_l + n_l − 1;
//!   [`MultilevelToeplitz::from_symbol`] gives T\[j,k\] = f̂(j − k) (`symbol`).
//! * [`preconditioners`]: the level-wise Strang and T. Chan optimal multilevel λ-circulants
//!   of a multilevel Toeplitz matrix.
//!
//! The formulas and measured accuracy are in `docs/multilevel.md`.

mod algebra;
mod circulant;
mod columns;
mod copies;
mod fftn;
mod kernel;
mod linop;
pub mod preconditioners;
mod shape;
mod solve;
mod symbol;
mod toeplitz;
mod toeplitz_solve;

pub use circulant::MultilevelCirculant;
pub use symbol::{MultilevelSymbolRule, GRID_BUDGET};
pub use toeplitz::MultilevelToeplitz;
pub use toeplitz_solve::{
    MultilevelMethod, MultilevelPreconditioner, MultilevelSolveInfo, MultilevelSolveOptions,
};
