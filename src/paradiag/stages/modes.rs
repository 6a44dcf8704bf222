//! The per-mode factors W_k, Λ_k of P_α⁻¹ and its application (see [`super`]).

use super::super::diagonal::smith_reciprocal;
use super::super::passes;
use super::super::transform::{TimeTransform, MAX_ROUNDOFF};
use super::super::{check_grid, grid_len};
use super::{check_terms, Spatial, StageTerm};
use crate::alloc::{checked_len, try_filled};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, Schur};
use num_complex::Complex64 as C;
use rayon::prelude::*;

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
    /// W_k⁻¹G_M⁻¹ entry (i, j) of every mode together: [(i·s + j)·N_t + k] (the diagonal
    /// kernel runs along k).
    left_by_k: Vec<C>,
    /// W_k entry (i, j) of every mode together, as `left_by_k`.
    right_by_k: Vec<C>,
    /// λ_{k,i} at [i·N_t + k].
    shifts_by_k: Vec<C>,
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
        let ss = check_terms(s, terms)?;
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
        // The same tables with k innermost (each entry copied, no arithmetic).
        let by_k = |t: &[C], m: usize| -> Result<Vec<C>> {
            let mut v = try_filled("the stage factors", "", t.len(), C::new(0.0, 0.0))?;
            for k in 0..n_t {
                for e in 0..m {
                    v[e * n_t + k] = t[k * m + e];
                }
            }
            Ok(v)
        };
        Ok(StageModes {
            stages,
            left_by_k: by_k(&left, ss)?,
            right_by_k: by_k(&right, ss)?,
            shifts_by_k: by_k(&shifts, s)?,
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

    /// out = (blockdiag_k W_k⁻¹G_M⁻¹ ⊗ I)·V⁻¹r for r of shape (N_t, s, N_x): the right-hand
    /// sides of the N_t·s shifted systems M + λ_{k,i}A, at out[k, i, :] (the first half of
    /// P_α⁻¹, for callers that make the shifted solves themselves).
    ///
    /// # Errors
    /// As [`TimeTransform::to_modes`]; [`Error::InvalidArgument`] for lengths that are not
    /// N_t·s·N_x.
    pub fn to_stage_modes(&self, r: &[C], n_x: usize, out: &mut [C]) -> Result<()> {
        let width = checked_len::<C>("the stage layout", "", self.stages, n_x)?;
        check_grid(self.n_t(), width, r.len(), out.len())?;
        if out.is_empty() {
            return Ok(());
        }
        self.transform.to_modes(r, width, out)?;
        self.mix_modes(&self.left, out, n_x)
    }

    /// y ← V·(blockdiag_k W_k ⊗ I)·y in place for y of shape (N_t, s, N_x) holding the
    /// solutions of the shifted systems (the second half of P_α⁻¹).
    ///
    /// # Errors
    /// [`Error::NonFinite`] when y has NaN/∞ (a shifted solve failed; the index names the
    /// entry); [`Error::InvalidArgument`] for a length that is not N_t·s·N_x.
    pub fn from_stage_modes(&self, y: &mut [C], n_x: usize) -> Result<()> {
        let width = checked_len::<C>("the stage layout", "", self.stages, n_x)?;
        check_grid(self.n_t(), width, y.len(), y.len())?;
        if y.is_empty() {
            return Ok(());
        }
        if let Some(i) = y
            .iter()
            .position(|z| !(z.re.is_finite() && z.im.is_finite()))
        {
            return Err(Error::NonFinite {
                what: "the shifted solves' result",
                index: i,
            });
        }
        self.mix_modes(&self.right, y, n_x)?;
        debug_assert_eq!(Ok(y.len()), grid_len(self.n_t(), width));
        self.transform.inverse_in_place(y, width)
    }

    /// Each mode's (s, N_x) block of `data` replaced by w_k·block (w per mode s×s,
    /// row-major), with one stage buffer per worker (not per mode).
    fn mix_modes(&self, w: &[C], data: &mut [C], n_x: usize) -> Result<()> {
        let s = self.stages;
        let (ss, width) = (s * s, s * n_x);
        let one = |tmp: &mut Vec<C>, (k, row): (usize, &mut [C])| -> Result<()> {
            if tmp.len() != width {
                *tmp = try_filled("a mode's stage values", "", width, C::new(0.0, 0.0))?;
            }
            mix(&w[k * ss..(k + 1) * ss], row, tmp, s, n_x);
            row.copy_from_slice(tmp);
            Ok(())
        };
        if self.n_t() == 1 {
            let mut tmp = Vec::new();
            data.chunks_mut(width)
                .enumerate()
                .try_for_each(|item| one(&mut tmp, item))
        } else {
            data.par_chunks_mut(width)
                .enumerate()
                .try_for_each_init(Vec::new, one)
        }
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
        self.to_stage_modes(r, n_x, out)?;
        if out.is_empty() {
            return Ok(());
        }
        let width = self.stages * n_x; // checked by to_stage_modes
        let one = |(k, row): (usize, &mut [C])| -> Result<()> {
            for (i, y) in row.chunks_mut(n_x).enumerate() {
                solve(k, i, y)?;
            }
            Ok(())
        };
        if self.n_t() == 1 {
            out.chunks_mut(width).enumerate().try_for_each(one)?;
        } else {
            out.par_chunks_mut(width).enumerate().try_for_each(one)?;
        }
        self.from_stage_modes(out, n_x)
    }

    /// P_α⁻¹ r for diagonal M = diag(m), A = diag(a) (length N_x each; spatial operators
    /// already diagonalised): each shifted solve is a division.
    ///
    /// # Errors
    /// As [`apply_inverse_with`](Self::apply_inverse_with); [`Error::ShiftedSingular`] naming
    /// the mode k, the point and the shift coefficients (1, λ_{k,i}) where m + λa vanishes to
    /// within the rounding of its sum.
    pub fn solve_diagonal(&self, r: &[C], m: &[C], a: &[C]) -> Result<Vec<C>> {
        let mut out = try_filled("P_α⁻¹ r", "", r.len(), C::new(0.0, 0.0))?;
        self.solve_diagonal_into(r, m, a, &mut out)?;
        Ok(out)
    }

    /// [`solve_diagonal`](Self::solve_diagonal) into `out` (of r's length).
    ///
    /// # Errors
    /// As [`solve_diagonal`](Self::solve_diagonal); [`Error::LengthMismatch`] when `out`
    /// is not of r's length.
    pub fn solve_diagonal_into(&self, r: &[C], m: &[C], a: &[C], out: &mut [C]) -> Result<()> {
        if m.len() != a.len() {
            return Err(Error::LengthMismatch {
                expected: m.len(),
                actual: a.len(),
            });
        }
        crate::error::check_finite("the mass diagonal", m)?;
        crate::error::check_finite("the stiffness diagonal", a)?;
        let n_x = m.len();
        let s = self.stages;
        let n_t = self.n_t();
        let width = checked_len::<C>("the stage layout", "", s, n_x)?;
        check_grid(n_t, width, r.len(), out.len())?;
        // One pass over memory: tiles of spatial points with all s stages (the tile engine's
        // column groups), transformed along time, mixed, divided and mixed per (mode, point)
        // in cache, transformed back.
        let t = &self.transform;
        let (fwd, bwd) = t.plans();
        let mut map = t.map(
            n_x,
            Some(t.gamma()),
            Some(t.gamma_inv_scaled()),
            "r",
            "P_α⁻¹ r",
        );
        map.groups = s;
        let fft_scratch = map.scratch;
        // The mixed stage values of one point over one block of modes.
        map.scratch += s * MODE_BLOCK;
        // |λ_{k,i}|, for the singularity tolerance 4ε(|m| + |λ||a|) of each division.
        let lam_abs: Vec<f64> = self.shifts_by_k.iter().map(|l| l.norm()).collect();
        map.run(Some(r), out, |i0, tile, scratch| {
            let (fs, rest) = scratch.split_at_mut(fft_scratch);
            let vectors = tile.len();
            for v in 0..vectors {
                fwd.process_with_scratch(tile.vector(v), fs);
            }
            let (nb, ld) = (vectors / s, tile.ld());
            let w = &mut rest[..s * MODE_BLOCK];
            let data = tile.raw();
            // Blocks of modes, point by point: the mixes and divisions run along k over
            // contiguous runs of the time vectors (vector i·nb + b is stage i of point b) and
            // of the k-innermost tables, the block's coefficients staying in L1.
            for k0 in (0..n_t).step_by(MODE_BLOCK) {
                let kl = MODE_BLOCK.min(n_t - k0);
                for b in 0..nb {
                    let (mx, ax) = (m[i0 + b], a[i0 + b]);
                    let (lm, la) = (l1(mx), l1(ax));
                    for i in 0..s {
                        let wi = &mut w[i * MODE_BLOCK..i * MODE_BLOCK + kl];
                        wi.fill(C::new(0.0, 0.0));
                        for j in 0..s {
                            let c = &self.left_by_k[(i * s + j) * n_t + k0..][..kl];
                            let x = &data[(j * nb + b) * ld + k0..][..kl];
                            passes::mul_add(wi, c, x);
                        }
                        let lam = &self.shifts_by_k[i * n_t + k0..][..kl];
                        let ln = &lam_abs[i * n_t + k0..][..kl];
                        for (t, ((wk, l), labs)) in wi.iter_mut().zip(lam).zip(ln).enumerate() {
                            let den = mx + l * ax;
                            // Zero to within the rounding of its sum (the one-stage diagonal
                            // path's rule; a larger quotient would be rounding), with the
                            // 1-norms |re| + |im| of m and a (within √2 of their moduli).
                            let tolerance = 4.0 * f64::EPSILON * (lm + labs * la);
                            if den.re.abs().max(den.im.abs()) <= tolerance {
                                let found = (k0 + t, i, b, den, tolerance);
                                return Err(self.first_singular(m, a, i0, nb, found));
                            }
                            // Smith's algorithm: no |den|² that could over- or underflow.
                            *wk *= smith_reciprocal(den);
                        }
                    }
                    for i in 0..s {
                        let x = &mut data[(i * nb + b) * ld + k0..][..kl];
                        x.fill(C::new(0.0, 0.0));
                        for j in 0..s {
                            let c = &self.right_by_k[(i * s + j) * n_t + k0..][..kl];
                            let wj = &w[j * MODE_BLOCK..j * MODE_BLOCK + kl];
                            passes::mul_add(x, c, wj);
                        }
                    }
                }
            }
            for v in 0..vectors {
                bwd.process_with_scratch(tile.vector(v), fs);
            }
            Ok(true)
        })
    }

    /// The error for the first singular m + λ_{k,i}a of points i0…i0+nb−1 in the order of
    /// k, then i, then the point (the order the error names whatever order found it);
    /// `found` (the mode, stage, point, value and tolerance the kernel met) if the scan finds
    /// none.
    fn first_singular(
        &self,
        m: &[C],
        a: &[C],
        i0: usize,
        nb: usize,
        found: (usize, usize, usize, C, f64),
    ) -> Error {
        let s = self.stages;
        for k in 0..self.n_t() {
            for i in 0..s {
                let lam = self.shifts[k * s + i];
                let ln = lam.norm();
                for b in 0..nb {
                    let (mx, ax) = (m[i0 + b], a[i0 + b]);
                    let den = mx + lam * ax;
                    let tolerance = 4.0 * f64::EPSILON * (l1(mx) + ln * l1(ax));
                    if den.re.abs().max(den.im.abs()) <= tolerance {
                        return Error::ShiftedSingular {
                            mode: k,
                            index: i0 + b,
                            shifts: vec![(1.0, 0.0), (lam.re, lam.im)],
                            value: (den.re, den.im),
                            tolerance,
                        };
                    }
                }
            }
        }
        let (k, i, b, den, tolerance) = found;
        let lam = self.shifts[k * s + i];
        Error::ShiftedSingular {
            mode: k,
            index: i0 + b,
            shifts: vec![(1.0, 0.0), (lam.re, lam.im)],
            value: (den.re, den.im),
            tolerance,
        }
    }
}

/// The modes per block of the diagonal kernel: the block's s²·2 coefficients of each
/// (i, j) and one point's s stage values stay in L1.
const MODE_BLOCK: usize = 32;

/// |re| + |im|.
fn l1(z: C) -> f64 {
    z.re.abs() + z.im.abs()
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
