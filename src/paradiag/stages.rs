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

use super::transform::{TimeTransform, MAX_ROUNDOFF};
use super::{check_grid, grid_len};
use crate::alloc::{checked_len, try_filled};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, Schur};
use num_complex::Complex64 as C;
use rayon::prelude::*;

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

/// The per-mode factors of P_α⁻¹ for an s-stage system (see the module documentation).
#[derive(Clone, Debug)]
pub struct StageModes {
    stages: usize,
    transform: TimeTransform,
    /// Per mode k, W_k⁻¹G_M⁻¹ (s×s, row-major).
    left: Vec<C>,
    /// Per mode k, W_k (s×s, row-major).
    right: Vec<C>,
    /// Per mode k, λ_{k,0…s−1}.
    shifts: Vec<C>,
    condition: f64,
}

impl StageModes {
    /// The factors for N_t steps, s stages and the terms, with the α-circulant completion.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for s = 0, no term of either spatial kind, a stage matrix
    /// that is not s×s or a G_M singular at some mode, a nearly defective H_k
    /// (ε·cond(W_k) > [`MAX_ROUNDOFF`]); the errors of [`TimeTransform::new`] and
    /// [`TimeTransform::shifts`] (lengths, NaN/∞, α).
    pub fn new(n_t: usize, stages: usize, terms: &[StageTerm], alpha: C) -> Result<Self> {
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
        let ss = checked_len::<C>("the stage matrices", "", s, s)?;
        for (j, t) in terms.iter().enumerate() {
            if t.stage.len() != ss {
                return Err(Error::InvalidArgument(format!(
                    "stage matrix {j} has {} entries, expected {s}×{s}",
                    t.stage.len()
                )));
            }
            crate::error::check_finite("the stage matrices", &t.stage)?;
        }
        let transform = TimeTransform::new(n_t, alpha)?;
        let d: Vec<Vec<C>> = terms
            .iter()
            .map(|t| transform.shifts(&t.column))
            .collect::<Result<_>>()?;
        let per_mode = checked_len::<C>("the stage factors", "", n_t, ss)?;
        let mut left = try_filled("the stage factors", "", per_mode, C::new(0.0, 0.0))?;
        let mut right = try_filled("the stage factors", "", per_mode, C::new(0.0, 0.0))?;
        let mut shifts = try_filled("the stage shifts", "", n_t * s, C::new(0.0, 0.0))?;
        let mut condition: f64 = 1.0;
        for k in 0..n_t {
            let mut gm = DMatrix::<C>::zeros(s, s);
            let mut ga = DMatrix::<C>::zeros(s, s);
            for (t, dj) in terms.iter().zip(&d) {
                let g = if t.spatial == Spatial::Mass {
                    &mut gm
                } else {
                    &mut ga
                };
                *g += DMatrix::from_row_slice(s, s, &t.stage) * dj[k];
            }
            let gm_inv = gm.try_inverse().ok_or_else(|| {
                Error::InvalidArgument(format!(
                    "the mass stage matrix Σ d_j S_j is singular at time mode {k}"
                ))
            })?;
            let (w, lam) = eigen(&(&gm_inv * &ga)).ok_or_else(|| defective(k, f64::INFINITY))?;
            let w_inv = w
                .clone()
                .try_inverse()
                .ok_or_else(|| defective(k, f64::INFINITY))?;
            let cond = norm1(&w) * norm1(&w_inv);
            if !cond.is_finite() || f64::EPSILON * cond > MAX_ROUNDOFF {
                return Err(defective(k, cond));
            }
            condition = condition.max(cond);
            let l = w_inv * gm_inv;
            for i in 0..s {
                for j in 0..s {
                    left[k * ss + i * s + j] = l[(i, j)];
                    right[k * ss + i * s + j] = w[(i, j)];
                }
                shifts[k * s + i] = lam[i];
            }
        }
        Ok(StageModes {
            stages,
            transform,
            left,
            right,
            shifts,
            condition,
        })
    }

    /// N_t.
    pub fn n_t(&self) -> usize {
        self.transform.n_t()
    }

    /// s.
    pub fn stages(&self) -> usize {
        self.stages
    }

    /// The time transform (Γ, α).
    pub fn transform(&self) -> &TimeTransform {
        &self.transform
    }

    /// λ_{k,i} at index k·s + i: the shifted systems are M + λ_{k,i}A.
    pub fn shifts(&self) -> &[C] {
        &self.shifts
    }

    /// max_k cond₁(W_k): with [`TimeTransform::condition`] the amplification of rounding.
    pub fn condition(&self) -> f64 {
        self.condition
    }

    /// out = P_α⁻¹ r for r of shape (N_t, s, N_x), with the shifted solve of mode k, stage i
    /// supplied by the caller: `solve(k, i, y)` replaces y (length N_x) by (M + λ_{k,i}A)⁻¹y.
    ///
    /// # Errors
    /// As [`TimeTransform::to_modes`]; the caller's errors; [`Error::NonFinite`] when a
    /// shifted solve returns NaN/∞ (the index names the entry of the modes).
    pub fn apply_inverse_with<F>(&self, r: &[C], n_x: usize, out: &mut [C], solve: F) -> Result<()>
    where
        F: Fn(usize, usize, &mut [C]) -> Result<()> + Sync,
    {
        let s = self.stages;
        let width = checked_len::<C>("the stage layout", "", s, n_x)?;
        check_grid(self.n_t(), width, r.len(), out.len())?;
        if out.is_empty() {
            return Ok(());
        }
        self.transform.to_modes(r, width, out)?;
        let ss = s * s;
        let one = |(k, row): (usize, &mut [C])| -> Result<()> {
            let mut tmp = try_filled("a mode's stage values", "", width, C::new(0.0, 0.0))?;
            mix(&self.left[k * ss..(k + 1) * ss], row, &mut tmp, s, n_x);
            for (i, y) in tmp.chunks_mut(n_x).enumerate() {
                solve(k, i, y)?;
            }
            if let Some(i) = tmp
                .iter()
                .position(|z| !(z.re.is_finite() && z.im.is_finite()))
            {
                return Err(Error::NonFinite {
                    what: "the shifted solves' result",
                    index: k * width + i,
                });
            }
            mix(&self.right[k * ss..(k + 1) * ss], &tmp, row, s, n_x);
            Ok(())
        };
        if self.n_t() == 1 {
            out.chunks_mut(width).enumerate().try_for_each(one)?;
        } else {
            out.par_chunks_mut(width).enumerate().try_for_each(one)?;
        }
        debug_assert_eq!(Ok(out.len()), grid_len(self.n_t(), width));
        self.transform.inverse_in_place(out, width)
    }

    /// P_α⁻¹ r for diagonal M = diag(m), A = diag(a) (length N_x each; spatial operators
    /// already diagonalised): each shifted solve is a division.
    ///
    /// # Errors
    /// As [`apply_inverse_with`](Self::apply_inverse_with); [`Error::ShiftedSingular`]-style
    /// [`Error::InvalidArgument`] naming mode, stage and point where m + λa = 0.
    pub fn solve_diagonal(&self, r: &[C], m: &[C], a: &[C]) -> Result<Vec<C>> {
        if m.len() != a.len() {
            return Err(Error::LengthMismatch {
                expected: m.len(),
                actual: a.len(),
            });
        }
        crate::error::check_finite("the mass diagonal", m)?;
        crate::error::check_finite("the stiffness diagonal", a)?;
        let n_x = m.len();
        let mut out = try_filled("P_α⁻¹ r", "", r.len(), C::new(0.0, 0.0))?;
        let s = self.stages;
        self.apply_inverse_with(r, n_x, &mut out, |k, i, y| {
            let lam = self.shifts[k * s + i];
            for (x, ((yi, mi), ai)) in y.iter_mut().zip(m).zip(a).enumerate() {
                let den = mi + lam * ai;
                if den == C::new(0.0, 0.0) {
                    return Err(Error::InvalidArgument(format!(
                        "the shifted system M + λA is singular at time mode {k}, stage {i}, \
                         point {x} (λ = {lam})"
                    )));
                }
                *yi /= den;
            }
            Ok(())
        })?;
        Ok(out)
    }
}

/// dst[i, x] = Σ_j w[i, j]·src[j, x] for the s×N_x stage blocks of one mode.
fn mix(w: &[C], src: &[C], dst: &mut [C], s: usize, n_x: usize) {
    for i in 0..s {
        let d = &mut dst[i * n_x..(i + 1) * n_x];
        d.fill(C::new(0.0, 0.0));
        for j in 0..s {
            let wij = w[i * s + j];
            for (dx, sx) in d.iter_mut().zip(&src[j * n_x..(j + 1) * n_x]) {
                *dx += wij * sx;
            }
        }
    }
}

fn defective(k: usize, cond: f64) -> Error {
    Error::InvalidArgument(format!(
        "the stage matrix G_M⁻¹G_A of time mode {k} is not safely diagonalisable \
         (eigenvector condition number {cond:.3e})"
    ))
}

/// ‖X‖₁, the largest column sum.
fn norm1(x: &DMatrix<C>) -> f64 {
    x.column_iter()
        .map(|c| c.iter().map(|z| z.norm()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// H = W·diag(λ)·W⁻¹ from the complex Schur form H = Z T Zᴴ: the eigenvectors of the upper
/// triangular T by back-substitution (v_i = 1, v_j = 0 for j > i), mapped by Z and scaled
/// to unit 2-norm. None when the Schur iteration fails or two eigenvalues coincide.
fn eigen(h: &DMatrix<C>) -> Option<(DMatrix<C>, Vec<C>)> {
    let s = h.nrows();
    let (z, t) = Schur::try_new(h.clone(), f64::EPSILON, 10_000)?.unpack();
    let lam: Vec<C> = (0..s).map(|i| t[(i, i)]).collect();
    let scale = t
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut v = DMatrix::<C>::zeros(s, s);
    for i in 0..s {
        v[(i, i)] = C::new(1.0, 0.0);
        for j in (0..i).rev() {
            let sum: C = (j + 1..=i).map(|l| t[(j, l)] * v[(l, i)]).sum();
            let den = t[(j, j)] - lam[i];
            if den.norm() <= f64::EPSILON * scale {
                return None;
            }
            v[(j, i)] = -sum / den;
        }
    }
    let mut w = z * v;
    for mut col in w.column_iter_mut() {
        let n = col.norm();
        col /= C::new(n, 0.0);
    }
    Some((w, lam))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paradiag::collocation::{Family, Tableau};

    fn cr(x: f64) -> C {
        C::new(x, 0.0)
    }

    /// The collocation terms of the module documentation for a tableau and Δt.
    fn collocation_terms(t: &Tableau, n_t: usize, dt: f64) -> Vec<StageTerm> {
        let s = t.stages();
        let q: Vec<C> = t.q().iter().map(|&x| cr(dt * x)).collect();
        let q1b: Vec<C> = (0..s * s)
            .map(|ij| cr(dt * (t.q()[ij] - t.b()[ij % s])))
            .collect();
        let eye: Vec<C> = (0..s * s)
            .map(|ij| cr(f64::from(ij % (s + 1) == 0)))
            .collect();
        let mut e0 = vec![cr(0.0); n_t];
        e0[0] = cr(1.0);
        let mut e1 = vec![cr(0.0); n_t];
        if n_t > 1 {
            e1[1] = cr(-1.0);
        }
        vec![
            StageTerm {
                column: e0.clone(),
                stage: eye.clone(),
                spatial: Spatial::Mass,
            },
            StageTerm {
                column: e0,
                stage: q,
                spatial: Spatial::Stiffness,
            },
            StageTerm {
                column: e1.clone(),
                stage: eye,
                spatial: Spatial::Mass,
            },
            StageTerm {
                column: e1,
                stage: q1b,
                spatial: Spatial::Stiffness,
            },
        ]
    }

    /// Dense P_α = Σ_j C_j(α) ⊗ S_j ⊗ diag(m or a).
    fn dense(terms: &[StageTerm], s: usize, m: &[C], a: &[C], alpha: C) -> DMatrix<C> {
        let n_t = terms[0].column.len();
        let n_x = m.len();
        let n = n_t * s * n_x;
        let mut p = DMatrix::<C>::zeros(n, n);
        for t in terms {
            let diag = if t.spatial == Spatial::Mass { m } else { a };
            for r in 0..n_t {
                for c in 0..n_t {
                    let d = (r + n_t - c) % n_t;
                    let bc = t.column[d] * if r < c { alpha } else { cr(1.0) };
                    for i in 0..s {
                        for j in 0..s {
                            for x in 0..n_x {
                                p[((r * s + i) * n_x + x, (c * s + j) * n_x + x)] +=
                                    bc * t.stage[i * s + j] * diag[x];
                            }
                        }
                    }
                }
            }
        }
        p
    }

    // P_α⁻¹ against the dense inverse for Gauss, Radau IIA and Lobatto IIIC, s ≤ 4, real and
    // complex α: relative error ≤ 1e-12 (ε·cond(V)·cond(W)·cond(P) stays below 1e-13 at
    // these sizes: cond(V) ≤ 1e2, cond(W) ≤ 10, cond(P) ≤ 1e2).
    #[test]
    fn inverse_matches_dense() {
        let n_t = 5;
        let m: Vec<C> = [1.0, 1.3, 0.8].map(cr).to_vec();
        let a: Vec<C> = [4.0, 9.0, 20.0].map(cr).to_vec();
        for (family, s) in [
            (Family::Gauss, 1),
            (Family::Gauss, 2),
            (Family::Gauss, 3),
            (Family::RadauIIA, 2),
            (Family::RadauIIA, 4),
            (Family::LobattoIIIC, 3),
        ] {
            for alpha in [cr(1e-2), C::new(0.0, 0.3), cr(-0.5)] {
                let t = Tableau::new(family, s).unwrap();
                let terms = collocation_terms(&t, n_t, 0.1);
                let modes = StageModes::new(n_t, s, &terms, alpha).unwrap();
                let r: Vec<C> = (0..n_t * s * 3)
                    .map(|i| C::new((i as f64 * 0.7).sin(), (i as f64 * 1.3).cos()))
                    .collect();
                let y = modes.solve_diagonal(&r, &m, &a).unwrap();
                let p = dense(&terms, s, &m, &a, alpha);
                let want = p.lu().solve(&nalgebra::DVector::from_vec(r)).unwrap();
                let err = want
                    .iter()
                    .zip(&y)
                    .map(|(w, y)| (w - y).norm())
                    .fold(0.0, f64::max);
                let size = want.iter().map(|w| w.norm()).fold(0.0, f64::max);
                assert!(err <= 1e-12 * size, "{family:?} s={s} α={alpha}: {err:e}");
                assert!(
                    modes.condition() < 10.0,
                    "{family:?} s={s}: {}",
                    modes.condition()
                );
            }
        }
    }

    // For α → 0 P_α tends to K, so P_α⁻¹ of the all-at-once right-hand side is the
    // sequential collocation solution: u' = −M⁻¹Au with diagonal M, A, stepped by
    // (I ⊗ M + ΔtQ ⊗ A)Y_n = 1 ⊗ Mu_n, u_{n+1} = u_n − Δt·Σ_j b_j M⁻¹A Y_{n,j}.
    // P_α − K is α times the wrapped corner terms, so the difference is linear in α while α
    // stays above the round-off floor ε·cond(V) (≈ 1e-9 at α = 1e-8, N_t = 6): measured
    // 0.40·α for the three methods at α = 1e-4, 1e-6, 1e-8 (‖u‖ ≈ 1), so ≤ 0.5·α; a wrong
    // stage factor leaves an O(1) difference.
    #[test]
    fn small_alpha_gives_sequential_stepping() {
        let (n_t, dt) = (6, 0.05);
        let m: Vec<C> = [1.0, 2.0].map(cr).to_vec();
        let a: Vec<C> = [3.0, 50.0].map(cr).to_vec();
        let u0 = [cr(1.0), cr(-0.5)];
        for (family, s) in [
            (Family::Gauss, 3),
            (Family::RadauIIA, 3),
            (Family::LobattoIIIC, 2),
        ] {
            let t = Tableau::new(family, s).unwrap();
            // Sequential: per point x the s×s system (I·m + ΔtQ·a) y = 1·m·u.
            let mut want = Vec::new();
            let mut u = u0;
            for _ in 0..n_t {
                let mut step = vec![cr(0.0); s * 2];
                for x in 0..2 {
                    let mut k = DMatrix::<C>::zeros(s, s);
                    for i in 0..s {
                        for j in 0..s {
                            k[(i, j)] = cr(dt * t.q()[i * s + j]) * a[x]
                                + if i == j { m[x] } else { cr(0.0) };
                        }
                    }
                    let rhs = nalgebra::DVector::from_element(s, m[x] * u[x]);
                    let y = k.lu().solve(&rhs).unwrap();
                    let mut next = u[x];
                    for j in 0..s {
                        step[j * 2 + x] = y[j];
                        next -= cr(dt * t.b()[j]) * a[x] / m[x] * y[j];
                    }
                    u[x] = next;
                }
                want.extend(step);
            }
            // All-at-once: R_0 = 1 ⊗ M u0, the other steps 0.
            let mut r = vec![cr(0.0); n_t * s * 2];
            for i in 0..s {
                for x in 0..2 {
                    r[i * 2 + x] = m[x] * u0[x];
                }
            }
            let terms = collocation_terms(&t, n_t, dt);
            for alpha in [1e-4, 1e-6, 1e-8] {
                let modes = StageModes::new(n_t, s, &terms, cr(alpha)).unwrap();
                let y = modes.solve_diagonal(&r, &m, &a).unwrap();
                let err = want
                    .iter()
                    .zip(&y)
                    .map(|(w, y)| (w - y).norm())
                    .fold(0.0, f64::max);
                assert!(err <= 0.5 * alpha, "{family:?} s={s} α={alpha:e}: {err:e}");
            }
        }
    }

    // The table of the module documentation (the same figures as LAPACK's zgeev through
    // numpy): max_k cond₁(W_k) at N_t = 64 lies in [0.9s, 11) for s ≤ 5 (largest 10.3).
    #[test]
    fn eigenvector_conditions_as_documented() {
        for family in [Family::Gauss, Family::RadauIIA, Family::LobattoIIIC] {
            for s in family_min(family)..=5 {
                let t = Tableau::new(family, s).unwrap();
                for alpha in [1e-1, 1e-4, 1e-8] {
                    let terms = collocation_terms(&t, 64, 0.01);
                    let c = StageModes::new(64, s, &terms, cr(alpha))
                        .unwrap()
                        .condition();
                    let table = 0.9 * s as f64..11.0; // every entry lies in [0.9s, 11)
                    assert!(table.contains(&c), "{family:?} s={s} α={alpha:e}: {c}");
                }
            }
        }
    }

    fn family_min(f: Family) -> usize {
        if f == Family::LobattoIIIC {
            2
        } else {
            1
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let t = Tableau::new(Family::RadauIIA, 2).unwrap();
        let terms = collocation_terms(&t, 4, 0.1);
        assert!(StageModes::new(4, 0, &terms, cr(1e-3)).is_err());
        assert!(StageModes::new(4, 3, &terms, cr(1e-3)).is_err()); // 2×2 stage matrices
        assert!(StageModes::new(4, 2, &terms[..1], cr(1e-3)).is_err()); // no stiffness term
        let mut nan = terms.clone();
        nan[1].stage[0] = C::new(f64::NAN, 0.0);
        assert!(StageModes::new(4, 2, &nan, cr(1e-3)).is_err());
        let modes = StageModes::new(4, 2, &terms, cr(1e-3)).unwrap();
        let r = vec![cr(1.0); 4 * 2 * 3];
        assert!(modes
            .solve_diagonal(&r, &[cr(1.0); 3], &[cr(1.0); 2])
            .is_err());
        assert!(modes
            .solve_diagonal(&r[1..], &[cr(1.0); 3], &[cr(1.0); 3])
            .is_err());
        // A defective stage matrix (a Jordan block): refused with the mode named.
        let jordan = vec![
            StageTerm {
                column: vec![cr(1.0), cr(0.0)],
                stage: vec![cr(1.0), cr(0.0), cr(0.0), cr(1.0)],
                spatial: Spatial::Mass,
            },
            StageTerm {
                column: vec![cr(1.0), cr(0.0)],
                stage: vec![cr(1.0), cr(1.0), cr(0.0), cr(1.0)],
                spatial: Spatial::Stiffness,
            },
        ];
        let e = StageModes::new(2, 2, &jordan, cr(1e-3)).unwrap_err();
        assert!(e.to_string().contains("time mode 0"), "{e}");
    }
}
