//! ParaDiag: all-at-once time-parallel solves with block α-circulant preconditioners.
//!
//! A linear time-stepping scheme over N_t steps for a spatial system of size N_x is one
//! system K U = F with K = Σ_j B_j ⊗ A_j: each B_j is an N_t×N_t lower-triangular Toeplitz
//! matrix given by its first column c_j, each A_j an N_x×N_x spatial matrix. ParaDiag
//! preconditions K by P_α = Σ_j C_j(α) ⊗ A_j, where C_j(α) is the α-circulant completion of
//! B_j; all C_j(α) share one eigenvector matrix, so P_α⁻¹ is a scaled FFT along time, N_t
//! independent shifted spatial solves and the inverse transform.
//!
//! # Conventions
//! * **Layout.** U, R are time-major arrays of shape (N_t, N_x), stored flat with U[n, i] at
//!   index n·N_x + i (the ordering of B ⊗ A). Every slice argument of this module is laid out
//!   so; "column i" is the time series U[·, i].
//! * **C_j(α)** is the *column-convention* α-circulant with first column c_j: α multiplies
//!   the entries above the diagonal (α in the upper-right corner),
//!   C_j(α)[m, n] = c_{(m−n) mod N_t}·(α if m < n else 1). It is
//!   [`LambdaCirculant::from_first_column(c_j, α)`](crate::LambdaCirculant::from_first_column);
//!   for α → 0 it tends to B_j.
//! * **Γ** = diag(α^{n/N_t}), n = 0…N_t−1, with the principal root (arg α ∈ (−π, π]); each
//!   power is formed directly from ln|α| and arg α (a relative error of a few ε whatever n).
//! * **F** is the unnormalised forward DFT along time, F[k, n] = e^{−2πikn/N_t} (rustfft's
//!   forward sign).
//! * **Factorisation.** C_j(α) = Γ⁻¹ F⁻¹ diag(d_j) F Γ with d_{j,k} = (F Γ c_j)_k, mode order
//!   k = 0…N_t−1. So V = Γ⁻¹F⁻¹ is the common eigenvector matrix and
//!   * `to_modes` = V⁻¹ = F Γ (no normalisation),
//!   * `from_modes` = V = Γ⁻¹ F⁻¹ (it includes the 1/N_t),
//!   * P_α⁻¹ R = V · blockdiag_k(Σ_j d_{j,k} A_j)⁻¹ · V⁻¹ R, i.e. the k-th row of the modes
//!     V⁻¹R is the right-hand side of the k-th shifted system (Σ_j d_{j,k} A_j) x = r̂_k.
//! * **Relation to the operator's spectrum.** The d_{j,k} are the eigenvalues of C_j(α) in
//!   a different order from the operator's: with μ = `from_first_column(c_j, α).eigenvalues()`
//!   (the paper's order of the row-convention (1/α)-circulant it returns),
//!   μ_l = d_{j,(N_t − l) mod N_t} (tested for real, negative and complex α).
//!
//! # Accuracy
//! cond(V) = cond(Γ) = max(|α|, 1/|α|)^{(N_t−1)/N_t} (the crate's
//! [`scaling_condition`](crate::spectrum::scaling_condition)), about 1/|α| for |α| < 1 and
//! large N_t. The transforms are backward stable, so P_α⁻¹ P_α u reproduces u to about
//! c·ε·cond(V) relative to ‖u‖ (the round-off floor ε/α of ParaDiag; tested with c = 8·log₂N_t
//! in `tests/integration/paradiag.rs`), whatever the size of the shifted systems' own condition numbers.
//! An α with ε·cond(V) > [`MAX_ROUNDOFF`] = 1e-3 is refused (about |α| < 2.3e-13 or
//! |α| > 4.5e12 for large N_t): there the floor would leave no correct digit.
//!
//! # Parts
//! * [`TimeTransform`]: Γ, the scaled FFT along time (`to_modes`, `from_modes`) and the shift
//!   coefficients of a column (`shifts`).
//! * [`DiagonalPreconditioner`]: P_α⁻¹ for diagonal A_j (spatial operators already
//!   diagonalised, e.g. by a DST), in one pass over memory.
//! * [`apply_inverse_with`]: P_α⁻¹ for any spatial operators, with the k-th shifted solve
//!   supplied by the caller.
//! * [`AllAtOnce`] and [`time_products`]: K U for diagonal A_j, and the products B_j U (the
//!   λ = 0 lower-triangular Toeplitz products of the operator).
//! * [`StageModes`] and [`StageAllAtOnce`]: P_α⁻¹ and K for s stages per step (collocation
//!   and implicit Runge–Kutta methods, K = Σ_j B_j ⊗ S_j ⊗ A_j with A_j ∈ {M, A}); the
//!   tableaus of [`collocation`].
//!
//! # Performance
//! Every map along time runs over tiles of a few contiguous spatial columns: the tile is
//! gathered into contiguous time vectors (scaled by Γ on the way), transformed by one rustfft
//! call for all of them, divided by the denominators Σ_j d_{j,k} a_j\[i\] (formed on the fly,
//! J being small), transformed back and scattered (scaled by Γ⁻¹/N_t on the way), so that R
//! is read once and the result written once; the tiles run on the rayon pool, each worker
//! with its own scratch.

mod all_at_once;
pub mod collocation;
mod diagonal;
mod linop;
mod passes;
mod stages;
mod tiles;
mod transform;

pub use all_at_once::{time_products, AllAtOnce};
pub use diagonal::{apply_inverse_with, DiagonalPreconditioner};
pub use stages::{Spatial, StageAllAtOnce, StageModes, StageTerm};
pub use transform::{TimeTransform, MAX_ROUNDOFF};

use crate::error::{Error, Result};
use num_complex::Complex64 as C;

/// The columns c_j as one (J, N_t) table: checks that there is at least one, that all have
/// one length N_t ≥ 1 and that they are finite.
fn check_columns(columns: &[Vec<C>]) -> Result<usize> {
    let Some(first) = columns.first() else {
        return Err(Error::InvalidArgument(
            "paradiag: no columns given (K = Σ_j B_j ⊗ A_j needs at least one term)".into(),
        ));
    };
    let n_t = first.len();
    if n_t == 0 {
        return Err(Error::InvalidArgument(
            "paradiag: columns[0] is empty (N_t must be ≥ 1)".into(),
        ));
    }
    for (j, c) in columns.iter().enumerate() {
        if c.len() != n_t {
            return Err(Error::InvalidArgument(format!(
                "paradiag: columns[{j}] has length {}, but columns[0] has length N_t = {n_t}",
                c.len()
            )));
        }
        finite(c, "columns", j)?;
    }
    Ok(n_t)
}

/// The diagonals a_j: one per column, all of one length N_x ≥ 1, finite.
fn check_diagonals(diagonals: &[Vec<C>], n_cols: usize) -> Result<usize> {
    if diagonals.len() != n_cols {
        return Err(Error::InvalidArgument(format!(
            "paradiag: {} columns but {} diagonals (one spatial operator A_j per column c_j)",
            n_cols,
            diagonals.len()
        )));
    }
    let n_x = diagonals[0].len();
    if n_x == 0 {
        return Err(Error::InvalidArgument(
            "paradiag: diagonals[0] is empty (N_x must be ≥ 1)".into(),
        ));
    }
    for (j, a) in diagonals.iter().enumerate() {
        if a.len() != n_x {
            return Err(Error::InvalidArgument(format!(
                "paradiag: diagonals[{j}] has length {}, but diagonals[0] has length N_x = {n_x}",
                a.len()
            )));
        }
        finite(a, "diagonals", j)?;
    }
    Ok(n_x)
}

/// `Err(InvalidArgument)` naming `what[j]` and the index of its first non-finite entry.
fn finite(v: &[C], what: &str, j: usize) -> Result<()> {
    match v
        .iter()
        .position(|z| !(z.re.is_finite() && z.im.is_finite()))
    {
        Some(n) => Err(Error::InvalidArgument(format!(
            "paradiag: {what}[{j}] holds a non-finite value (NaN or inf) at index {n}"
        ))),
        None => Ok(()),
    }
}

/// The length N_t·N_x of a time-major array, or [`Error::TooLarge`].
fn grid_len(n_t: usize, n_x: usize) -> Result<usize> {
    crate::alloc::checked_len::<C>("the (N_t, N_x) array", "", n_t, n_x)
}

/// Checks that `r` and `out` both hold N_t·N_x values.
fn check_grid(n_t: usize, n_x: usize, r: usize, out: usize) -> Result<()> {
    let len = grid_len(n_t, n_x)?;
    if r != len {
        return Err(Error::InvalidArgument(format!(
            "paradiag: the input has {r} values, but a time-major (N_t, N_x) = ({n_t}, {n_x}) \
             array has {len}"
        )));
    }
    if out != len {
        return Err(Error::LengthMismatch {
            expected: len,
            actual: out,
        });
    }
    Ok(())
}
