//! Multilevel λ-circulants and multilevel Toeplitz matrices: d-dimensional operators of shape
//! (n_1, …, n_d) whose products, spectra and solves run on d-dimensional FFTs.
//!
//! # Conventions (every type here)
//! * Vectors of length N = Π n_l are arrays of shape (n_1, …, n_d) flattened in **C order**:
//!   the first level varies slowest.
//! * [`MultilevelCirculant`]: Φ\[j,k\] = m\[(k − j) mod n\]·Π_l (λ_l if k_l < j_l else 1), the
//!   row convention of [`crate::LambdaCirculant`] on every level.
//!
//! The formulas and measured accuracy are in `docs/multilevel.md`.

mod algebra;
mod circulant;
mod fftn;
mod kernel;
mod linop;
mod shape;
mod solve;

pub use circulant::MultilevelCirculant;
