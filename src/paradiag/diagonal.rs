//! P_α⁻¹ = (V ⊗ I)·blockdiag_k(Σ_j d_{j,k} A_j)⁻¹·(V⁻¹ ⊗ I): in one pass for diagonal A_j
//! ([`DiagonalPreconditioner`]), and with caller-supplied shifted solves for any A_j
//! ([`apply_inverse_with`]).

use super::passes;
use super::transform::TimeTransform;
use super::{check_columns, check_diagonals, check_grid, grid_len};
use crate::alloc::{checked_len, try_filled, try_with_capacity};
use crate::error::{Error, Result};
use num_complex::Complex64 as C;
use rayon::prelude::*;

/// |z| beyond which (or below whose reciprocal) |z|² may leave the normal range: the
/// denominators of a preconditioner with any such entry are divided by Smith's algorithm.
const SAFE_MAX: f64 = 1.0e150;

/// One mode's check: its first singular (index, value, tolerance), and whether any of its
/// denominators needs the overflow-safe division.
type RowCheck = (Option<(usize, C, f64)>, bool);

/// The ParaDiag preconditioner P_α = Σ_j C_j(α) ⊗ A_j for diagonal spatial blocks
/// A_j = diag(a_j) (spatial operators already diagonalised, e.g. by a DST or an FFT), and its
/// inverse in one pass over memory.
///
/// P_α⁻¹R = (V ⊗ I)·D⁻¹·(V⁻¹ ⊗ I)R with D[k, i] = Σ_j d_{j,k} a_j\[i\] (the shifts d_{j,k}
/// of [`TimeTransform::shifts`]); see [`crate::paradiag`] for the conventions. The
/// denominators are formed on the fly, so the preconditioner holds only the J×N_t shifts and
/// the J×N_x diagonals.
///
/// ```
/// use lambdacirc::paradiag::DiagonalPreconditioner;
/// use lambdacirc::Complex64 as C;
/// let c = |re: f64| C::new(re, 0.0);
/// // Backward Euler for u' = −u with Δt = 0.1 on N_x = 2 points, N_t = 3 steps:
/// // K = I ⊗ (1 + Δt)I + Σ ⊗ (−I).
/// let columns = vec![vec![c(1.0), c(0.0), c(0.0)], vec![c(0.0), c(1.0), c(0.0)]];
/// let diagonals = vec![vec![c(1.1), c(1.1)], vec![c(-1.0), c(-1.0)]];
/// let p = DiagonalPreconditioner::new(&columns, &diagonals, c(1e-6))?;
/// let r = vec![c(1.0); 6];
/// let y = p.solve(&r)?;
/// // For small α, P_α⁻¹ is nearly K⁻¹: y_0 = r_0/1.1, y_1 = (r_1 + y_0)/1.1.
/// assert!((y[0] - c(1.0 / 1.1)).norm() < 1e-5);
/// assert!((y[2] - c((1.0 + 1.0 / 1.1) / 1.1)).norm() < 1e-5);
/// # Ok::<(), lambdacirc::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct DiagonalPreconditioner {
    transform: TimeTransform,
    n_x: usize,
    j: usize,
    /// The columns c_j, J×N_t row-major.
    columns: Vec<C>,
    /// d_{j,k}, N_t×J row-major (mode k's coefficients together).
    shifts: Vec<C>,
    /// d_{j,k}, J×N_t row-major (the tile kernel runs along k).
    shifts_by_j: Vec<C>,
    /// The a_j, J×N_x row-major.
    diagonals: Vec<C>,
    /// Whether some denominator needs the overflow-safe division.
    extreme: bool,
}

impl DiagonalPreconditioner {
    /// The preconditioner for the columns c_j (each of length N_t) and the diagonals a_j
    /// (each of length N_x, one per column) with parameter α.
    ///
    /// Errors: [`Error::InvalidArgument`] for no columns, columns or diagonals of unequal
    /// lengths, a different number of diagonals than columns, non-finite entries, and the
    /// α of [`TimeTransform::new`]; [`Error::ShiftedSingular`] naming the mode k, the index i
    /// and mode k's shifts when some denominator Σ_j d_{j,k} a_j\[i\] is zero to within the
    /// rounding of its sum (|·| ≤ 2J·ε·Σ_j |d_{j,k} a_j\[i\]|, or below the smallest normal
    /// double); [`Error::Overflow`] when a shift does; [`Error::TooLarge`] when one
    /// (N_t, N_x) array cannot be allocated (checked before any work).
    pub fn new(columns: &[Vec<C>], diagonals: &[Vec<C>], alpha: C) -> Result<Self> {
        let n_t = check_columns(columns)?;
        let j = columns.len();
        let n_x = check_diagonals(diagonals, j)?;
        let transform = TimeTransform::new(n_t, alpha)?;
        // The preconditioner maps (N_t, N_x) arrays: one that cannot be allocated is refused
        // here, before the O(N_t·N_x·J) check of the denominators (which would run for
        // minutes on a grid no solve could ever use).
        drop(try_with_capacity::<C>(
            "the (N_t, N_x) array of the preconditioner",
            "P_α⁻¹ maps arrays of N_t·N_x complex values; reduce N_t or N_x",
            grid_len(n_t, n_x)?,
        )?);
        let jn = checked_len::<C>("the shift coefficients", "", j, n_t)?;
        let mut shifts_by_j = try_with_capacity("the shift coefficients", "", jn)?;
        let mut flat_columns = try_with_capacity("the columns", "", jn)?;
        for c in columns {
            shifts_by_j.extend(transform.shifts(c)?);
            flat_columns.extend_from_slice(c);
        }
        let mut shifts = try_filled("the shift coefficients", "", jn, C::new(0.0, 0.0))?;
        for (jj, d) in shifts_by_j.chunks(n_t).enumerate() {
            for (k, &v) in d.iter().enumerate() {
                shifts[k * j + jj] = v;
            }
        }
        let jx = checked_len::<C>("the diagonals", "", j, n_x)?;
        let mut flat = try_with_capacity("the diagonals", "", jx)?;
        for a in diagonals {
            flat.extend_from_slice(a);
        }
        let mut p = Self {
            transform,
            n_x,
            j,
            columns: flat_columns,
            shifts,
            shifts_by_j,
            diagonals: flat,
            extreme: false,
        };
        p.extreme = p.check_denominators()?;
        Ok(p)
    }

    /// Checks every denominator (see [`new`](Self::new)); whether any lies outside
    /// [1/[`SAFE_MAX`], `SAFE_MAX`].
    fn check_denominators(&self) -> Result<bool> {
        let (n_t, n_x, j) = (self.n_t(), self.n_x, self.j);
        let tol_factor = 2.0 * j as f64 * f64::EPSILON;
        // The first singular (k, i) in the order of k, then i, and whether any is extreme.
        let row = |k: usize| -> RowCheck {
            let d = &self.shifts[k * j..(k + 1) * j];
            let mut extreme = false;
            for i in 0..n_x {
                let (mut den, mut mag) = (C::new(0.0, 0.0), 0.0f64);
                for (jj, dj) in d.iter().enumerate() {
                    let t = dj * self.diagonals[jj * n_x + i];
                    den += t;
                    mag += t.norm();
                }
                let m = den.norm();
                if !(m > tol_factor * mag && m >= f64::MIN_POSITIVE) {
                    return (Some((i, den, tol_factor * mag)), extreme);
                }
                extreme |= !(1.0 / SAFE_MAX..=SAFE_MAX).contains(&m);
            }
            (None, extreme)
        };
        let results: Vec<RowCheck> = if n_t * n_x < 1 << 15 {
            (0..n_t).map(row).collect()
        } else {
            (0..n_t).into_par_iter().map(row).collect()
        };
        let mut extreme = false;
        for (k, (bad, ext)) in results.into_iter().enumerate() {
            if let Some((index, value, tolerance)) = bad {
                return Err(Error::ShiftedSingular {
                    mode: k,
                    index,
                    shifts: self.shifts[k * j..(k + 1) * j]
                        .iter()
                        .map(|z| (z.re, z.im))
                        .collect(),
                    value: (value.re, value.im),
                    tolerance,
                });
            }
            extreme |= ext;
        }
        Ok(extreme)
    }

    /// N_t.
    #[must_use]
    pub fn n_t(&self) -> usize {
        self.transform.n_t()
    }

    /// N_x.
    #[must_use]
    pub fn n_x(&self) -> usize {
        self.n_x
    }

    /// J, the number of terms B_j ⊗ A_j.
    #[must_use]
    pub fn terms(&self) -> usize {
        self.j
    }

    /// α.
    #[must_use]
    pub fn alpha(&self) -> C {
        self.transform.alpha()
    }

    /// The time transform (Γ, V, V⁻¹).
    #[must_use]
    pub fn transform(&self) -> &TimeTransform {
        &self.transform
    }

    /// The shift coefficients d_{j,k}, N_t×J row-major: entry k·J + j is d_{j,k}.
    #[must_use]
    pub fn shifts(&self) -> &[C] {
        &self.shifts
    }

    /// The columns c_j, J×N_t row-major.
    #[must_use]
    pub fn columns(&self) -> &[C] {
        &self.columns
    }

    /// The diagonals a_j, J×N_x row-major.
    #[must_use]
    pub fn diagonals(&self) -> &[C] {
        &self.diagonals
    }

    /// P_α⁻¹ r for the time-major (N_t, N_x) array r, allocating the result.
    ///
    /// Errors: as [`solve_into`](Self::solve_into), and [`Error::TooLarge`] when the result
    /// cannot be allocated.
    pub fn solve(&self, r: &[C]) -> Result<Vec<C>> {
        let len = grid_len(self.n_t(), self.n_x)?;
        let mut out = try_filled("the result", "", len, C::new(0.0, 0.0))?;
        self.solve_into(r, &mut out)?;
        Ok(out)
    }

    /// out = P_α⁻¹ r for the time-major (N_t, N_x) array r, in one pass over memory: tiles of
    /// spatial columns are gathered (times Γ), transformed along time, divided by the
    /// denominators, transformed back and scattered (times Γ⁻¹/N_t), on the rayon pool.
    /// Allocates nothing once each worker's scratch is warm.
    ///
    /// Errors: [`Error::InvalidArgument`] when r does not hold N_t·N_x values,
    /// [`Error::LengthMismatch`] when out does not, [`Error::NonFinite`] for NaN/∞ in r,
    /// [`Error::Overflow`] when the result overflows. On error `out` is unspecified.
    pub fn solve_into(&self, r: &[C], out: &mut [C]) -> Result<()> {
        let (n_t, n_x) = (self.n_t(), self.n_x);
        check_grid(n_t, n_x, r.len(), out.len())?;
        let t = &self.transform;
        let (fwd, bwd) = t.plans();
        let (g, ginv) = (t.gamma(), t.gamma_inv_scaled());
        let mut map = t.map(n_x, Some(g), Some(ginv), "r", "P_α⁻¹ r");
        // Scratch: the FFT's, then (for the overflow-safe division) one time vector of
        // denominators and the J values a_j[i].
        let fft_scratch = map.scratch;
        map.scratch += n_t + self.j;
        map.run(Some(r), out, |i0, tile, scratch| {
            let (fs, rest) = scratch.split_at_mut(fft_scratch);
            let (den, a) = rest.split_at_mut(n_t);
            for (b, v) in tile.vectors().enumerate() {
                fwd.process_with_scratch(v, fs);
                let i = i0 + b;
                if self.extreme {
                    self.denominators(i, den);
                    for (x, d) in v.iter_mut().zip(den.iter()) {
                        *x *= smith_reciprocal(*d);
                    }
                } else {
                    for (jj, aj) in a.iter_mut().enumerate() {
                        *aj = self.diagonals[jj * n_x + i];
                    }
                    passes::divide(v, &self.shifts_by_j, a);
                }
                bwd.process_with_scratch(v, fs);
            }
            Ok(true)
        })
    }

    /// den[k] = Σ_j d_{j,k} a_j\[i\], k = 0…N_t−1.
    #[inline]
    fn denominators(&self, i: usize, den: &mut [C]) {
        let (n_t, n_x) = (self.n_t(), self.n_x);
        let a0 = self.diagonals[i];
        for (d, s) in den.iter_mut().zip(&self.shifts_by_j[..n_t]) {
            *d = s * a0;
        }
        for jj in 1..self.j {
            let a = self.diagonals[jj * n_x + i];
            for (d, s) in den
                .iter_mut()
                .zip(&self.shifts_by_j[jj * n_t..(jj + 1) * n_t])
            {
                *d += s * a;
            }
        }
    }
}

/// 1/d by Smith's algorithm, which forms no |d|² (so it neither overflows nor underflows
/// where 1/d fits, as it does for every |d| ≥ the smallest normal double).
pub(super) fn smith_reciprocal(d: C) -> C {
    if d.re.abs() >= d.im.abs() {
        let r = d.im / d.re;
        let t = d.re + d.im * r;
        C::new(1.0 / t, -r / t)
    } else {
        let r = d.re / d.im;
        let t = d.re * r + d.im;
        C::new(r / t, -1.0 / t)
    }
}

/// out = P_α⁻¹ r for any spatial operators: the modes V⁻¹r are formed in `out` (row k of
/// the time-major (N_t, N_x) array is mode k), `solve(k, row)` replaces row k by the
/// solution x of the k-th shifted system (Σ_j d_{j,k} A_j) x = row (the d_{j,k} from
/// [`TimeTransform::shifts`]), the rows in parallel on the rayon pool, and V is applied in
/// place.
///
/// Errors: those of [`TimeTransform::to_modes`], the first error `solve` returns (in the
/// order the pool finishes them), [`Error::NonFinite`] (what = "the shifted solves' result",
/// index k·N_x + i) when a solve leaves a non-finite value, [`Error::Overflow`] when the
/// result overflows. On error `out` is unspecified.
pub fn apply_inverse_with<F>(
    transform: &TimeTransform,
    r: &[C],
    n_x: usize,
    out: &mut [C],
    solve: F,
) -> Result<()>
where
    F: Fn(usize, &mut [C]) -> Result<()> + Sync,
{
    let n_t = transform.n_t();
    check_grid(n_t, n_x, r.len(), out.len())?;
    if out.is_empty() {
        return Ok(());
    }
    transform.to_modes(r, n_x, out)?;
    let one = |(k, row): (usize, &mut [C])| -> Result<()> {
        solve(k, row)?;
        match row
            .iter()
            .position(|z| !(z.re.is_finite() && z.im.is_finite()))
        {
            Some(i) => Err(Error::NonFinite {
                what: "the shifted solves' result",
                index: k * n_x + i,
            }),
            None => Ok(()),
        }
    };
    if n_t == 1 {
        out.chunks_mut(n_x).enumerate().try_for_each(one)?;
    } else {
        out.par_chunks_mut(n_x).enumerate().try_for_each(one)?;
    }
    transform.inverse_in_place(out, n_x)
}
