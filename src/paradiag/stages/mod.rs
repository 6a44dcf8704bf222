//! P_α⁻¹ for all-at-once systems with s stages per time step (collocation and implicit
//! Runge–Kutta methods): the three-factor form K = Σ_j B_j ⊗ S_j ⊗ A_j with two spatial
//! matrices, A_j ∈ {M, A}.
//!
//! # Conventions
//! * **Layout.** U, R are arrays of shape (N_t, s, N_x), stored flat with U[n, i, x] at
//!   n·s·N_x + i·N_x + x (the ordering of B ⊗ S ⊗ A): step n holds its s stage vectors.
//! * Each term j has a time column c_j (B_j lower-triangular Toeplitz, C_j(α) its α-circulant
//!   completion, as in [`crate::paradiag`]), an s×s stage matrix S_j (row-major) and its
//!   spatial matrix, M ([`Spatial::Mass`]) or A ([`Spatial::Stiffness`]).
//!
//! # The factorisation
//! P_α = Σ_j C_j(α) ⊗ S_j ⊗ A_j. After the time transform V⁻¹ each mode k is the s·N_x block
//! G_M ⊗ M + G_A ⊗ A with G_M = Σ_{j: M} d_{j,k} S_j and G_A = Σ_{j: A} d_{j,k} S_j (d_{j,k}
//! the shifts of [`TimeTransform::shifts`]). With H_k = G_M⁻¹G_A = W_k Λ_k W_k⁻¹,
//!
//! (G_M ⊗ M + G_A ⊗ A)⁻¹ = (W_k ⊗ I)·blockdiag_i(M + λ_{k,i}A)⁻¹·(W_k⁻¹G_M⁻¹ ⊗ I),
//!
//! so one application costs the two transforms, two s×s mixes per spatial point and mode,
//! and N_t·s shifted solves M + λ_{k,i}A. For an s-stage collocation method with Q, b
//! (K = I ⊗ (I_s ⊗ M + Δt·Q ⊗ A) − E ⊗ (I_s ⊗ M + Δt·(Q − 1bᵀ) ⊗ A)) G_M = (1 − d_k)·I and
//! H_k = Δt·(Q − d_k(Q − 1bᵀ))/(1 − d_k), d_k = α^{1/N_t}·e^{−2πik/N_t}.
//!
//! # Accuracy
//! The eigenvector matrices W_k come from nalgebra's complex Schur form (eigenvectors of the
//! triangular factor by back-substitution). Rounding in P_α⁻¹ is amplified by about
//! cond(V)·max_k cond(W_k) ([`StageModes::condition`]); a method whose ε·max_k cond(W_k)
//! exceeds [`MAX_ROUNDOFF`] (a nearly defective H_k) is refused. For the collocation
//! methods W_k does not depend on Δt, and measured at N_t = 64, α ∈ {1e-1, 1e-4, 1e-8}
//! (max_k cond₁(W_k), columns of unit 2-norm):
//!
//! | s | Gauss | Radau IIA | Lobatto IIIC |
//! |---|-------|-----------|--------------|
//! | 1 | 1     | 1         | —            |
//! | 2 | 2.0–2.2 | 2.7–3.0 | 2.6–2.7      |
//! | 3 | 3.5   | 3.8       | 5.4          |
//! | 4 | 4.7–4.9 | 4.9–5.1 | 7.3–7.7      |
//! | 5 | 6.1   | 6.2       | 9.5–10.3     |

mod modes;
mod product;
#[cfg(test)]
mod tests;

pub use modes::StageModes;
pub use product::StageAllAtOnce;

use crate::error::{Error, Result};
use num_complex::Complex64 as C;
/// Which of the two spatial matrices a term carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spatial {
    /// M (the mass matrix; the identity for u' + Au = f).
    Mass,
    /// A (the stiffness matrix).
    Stiffness,
}

/// One term B_j ⊗ S_j ⊗ A_j: the time column c_j (length N_t), the stage matrix S_j (s×s,
/// row-major) and which spatial matrix it multiplies.
#[derive(Clone, Debug)]
pub struct StageTerm {
    /// c_j, the first column of the lower-triangular Toeplitz B_j.
    pub column: Vec<C>,
    /// S_j, row-major.
    pub stage: Vec<C>,
    /// A_j: M or A.
    pub spatial: Spatial,
}

/// Checks s ≥ 1, a term of each spatial kind, s×s finite stage matrices; returns s².
fn check_terms(stages: usize, terms: &[StageTerm]) -> Result<usize> {
    let s = stages;
    if s == 0 {
        return Err(Error::InvalidArgument("stages must be at least 1".into()));
    }
    for kind in [Spatial::Mass, Spatial::Stiffness] {
        if !terms.iter().any(|t| t.spatial == kind) {
            return Err(Error::InvalidArgument(format!(
                "the stage terms have no {kind:?} term"
            )));
        }
    }
    let ss = crate::alloc::checked_len::<C>("the stage matrices", "", s, s)?;
    for (j, t) in terms.iter().enumerate() {
        if t.stage.len() != ss {
            return Err(Error::InvalidArgument(format!(
                "stage matrix {j} has {} entries, expected {s}×{s}",
                t.stage.len()
            )));
        }
        crate::error::check_finite("the stage matrices", &t.stage)?;
    }
    Ok(ss)
}
