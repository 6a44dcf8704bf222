//! The all-at-once operator K = Σ_j B_j ⊗ A_j for diagonal A_j, and the time products B_j U,
//! through the operator's λ = 0 products: B_j (lower-triangular Toeplitz with first column
//! c_j) is Φ(c_j, 0)ᵀ, the transpose of the upper-triangular Toeplitz 0-circulant with first
//! row c_j.

use super::tiles::Map;
use super::{check_columns, check_diagonals, check_grid, grid_len};
use crate::alloc::{checked_len, try_filled, try_with_capacity};
use crate::error::{Error, Result};
use crate::operator::{LambdaCirculant, Op};
use num_complex::Complex64 as C;

/// The products B_j of the columns: Φ(c_j, 0) (applied transposed).
pub(super) fn time_operators(columns: &[Vec<C>]) -> Result<Vec<LambdaCirculant>> {
    let mut ops = try_with_capacity("the time operators", "", columns.len())?;
    for c in columns {
        ops.push(LambdaCirculant::new(c.clone(), C::new(0.0, 0.0))?);
    }
    Ok(ops)
}

/// A tile map over (N_t, N_x) without scalings, whose kernel needs `vectors` time vectors
/// and `scratch` more.
fn plain_map(n_t: usize, n_x: usize, vectors: usize, scratch: usize) -> Map<'static> {
    Map {
        n_t,
        n_x,
        groups: 1,
        pre: None,
        post: None,
        vectors,
        scratch,
        input: "u",
        output: "the product",
    }
}

/// The all-at-once operator K = Σ_j B_j ⊗ diag(a_j) of a linear time-stepping scheme with
/// diagonal spatial blocks: B_j is the N_t×N_t lower-triangular Toeplitz matrix with first
/// column c_j, U is time-major (N_t, N_x) (see [`crate::paradiag`]), so
/// (K U)[n, i] = Σ_j a_j\[i\]·(B_j U[·, i])\[n\].
///
/// ```
/// use lambdacirc::paradiag::AllAtOnce;
/// use lambdacirc::Complex64 as C;
/// let c = |re: f64| C::new(re, 0.0);
/// // Backward Euler, N_t = 2, N_x = 1: K = [[1.1, 0], [−1, 1.1]].
/// let k = AllAtOnce::new(&[vec![c(1.0), c(0.0)], vec![c(0.0), c(1.0)]], &[vec![c(1.1)], vec![c(-1.0)]])?;
/// let y = k.apply(&[c(1.0), c(2.0)])?;
/// assert!((y[0] - c(1.1)).norm() < 1e-15 && (y[1] - c(1.2)).norm() < 1e-14);
/// # Ok::<(), lambdacirc::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct AllAtOnce {
    n_t: usize,
    n_x: usize,
    ops: Vec<LambdaCirculant>,
    /// The a_j, J×N_x row-major.
    diagonals: Vec<C>,
    scratch: usize,
}

impl AllAtOnce {
    /// K for the columns c_j (each of length N_t) and the diagonals a_j (each of length N_x,
    /// one per column).
    ///
    /// Errors: [`Error::InvalidArgument`] for no columns, unequal lengths, a different number
    /// of diagonals than columns, or non-finite entries.
    pub fn new(columns: &[Vec<C>], diagonals: &[Vec<C>]) -> Result<Self> {
        let n_t = check_columns(columns)?;
        let n_x = check_diagonals(diagonals, columns.len())?;
        let ops = time_operators(columns)?;
        let jx = checked_len::<C>("the diagonals", "", columns.len(), n_x)?;
        let mut flat = try_with_capacity("the diagonals", "", jx)?;
        for a in diagonals {
            flat.extend_from_slice(a);
        }
        let scratch = ops
            .iter()
            .map(|o| o.complex_scratch_len())
            .max()
            .unwrap_or(0);
        Ok(Self {
            n_t,
            n_x,
            ops,
            diagonals: flat,
            scratch,
        })
    }

    /// N_t.
    #[must_use]
    pub fn n_t(&self) -> usize {
        self.n_t
    }

    /// N_x.
    #[must_use]
    pub fn n_x(&self) -> usize {
        self.n_x
    }

    /// K u for the time-major (N_t, N_x) array u, allocating the result.
    ///
    /// Errors: as [`apply_into`](Self::apply_into), and [`Error::TooLarge`] when the result
    /// cannot be allocated.
    pub fn apply(&self, u: &[C]) -> Result<Vec<C>> {
        let len = grid_len(self.n_t, self.n_x)?;
        let mut out = try_filled("the product", "", len, C::new(0.0, 0.0))?;
        self.apply_into(u, &mut out)?;
        Ok(out)
    }

    /// out = K u, tiled over the spatial columns on the rayon pool.
    ///
    /// Errors: [`Error::InvalidArgument`] when u does not hold N_t·N_x values,
    /// [`Error::LengthMismatch`] when out does not, [`Error::NonFinite`] for NaN/∞ in u,
    /// [`Error::Overflow`] when the product overflows. On error `out` is unspecified.
    pub fn apply_into(&self, u: &[C], out: &mut [C]) -> Result<()> {
        let (n_t, n_x) = (self.n_t, self.n_x);
        check_grid(n_t, n_x, u.len(), out.len())?;
        plain_map(n_t, n_x, 2, self.scratch).run(Some(u), out, |i0, tile, scratch| {
            let (tmp, rest) = scratch.split_at_mut(n_t);
            let (acc, s) = rest.split_at_mut(n_t);
            for (b, v) in tile.vectors().enumerate() {
                for (j, op) in self.ops.iter().enumerate() {
                    op.apply_with_scratch(v, tmp, s, Op::Transpose)?;
                    let a = self.diagonals[j * n_x + i0 + b];
                    if j == 0 {
                        acc.iter_mut().zip(&*tmp).for_each(|(y, t)| *y = a * t);
                    } else {
                        acc.iter_mut().zip(&*tmp).for_each(|(y, t)| *y += a * t);
                    }
                }
                v.copy_from_slice(acc);
            }
            Ok(true)
        })
    }
}

/// The products B_j U for each column c_j, U time-major (N_t, N_x) with N_t the columns'
/// length: entry j of the result is B_j U, time-major (N_t, N_x). B_j is lower-triangular
/// Toeplitz with first column c_j (the λ = 0 products of the operator).
///
/// Errors: [`Error::InvalidArgument`] for no columns, columns of unequal lengths or with
/// non-finite entries, or u not holding N_t·n_x values; [`Error::NonFinite`] for NaN/∞ in u;
/// [`Error::TooLarge`] when the results cannot be allocated (checked before any is).
pub fn time_products(columns: &[Vec<C>], u: &[C], n_x: usize) -> Result<Vec<Vec<C>>> {
    let n_t = check_columns(columns)?;
    let len = grid_len(n_t, n_x)?;
    if u.len() != len {
        return Err(Error::InvalidArgument(format!(
            "paradiag: u has {} values, but a time-major (N_t, N_x) = ({n_t}, {n_x}) array has \
             {len}",
            u.len()
        )));
    }
    // All the results at once, so that an impossible request fails before any is made.
    checked_len::<C>("the time products", "", len, columns.len())?;
    let ops = time_operators(columns)?;
    let mut outs = try_with_capacity("the time products", "", columns.len())?;
    for _ in 0..columns.len() {
        outs.push(try_filled("the time products", "", len, C::new(0.0, 0.0))?);
    }
    for (op, out) in ops.iter().zip(outs.iter_mut()) {
        time_product_into(op, u, n_x, out)?;
    }
    Ok(outs)
}

/// out = (B ⊗ I) u for the time operator `op` (B = Φ(c, 0)ᵀ, from [`time_operators`]) and a
/// time-major u of shape (N_t, n_x): the product of one term, for callers that hold their
/// time operators (built once) and apply them repeatedly.
pub(super) fn time_product_into(
    op: &LambdaCirculant,
    u: &[C],
    n_x: usize,
    out: &mut [C],
) -> Result<()> {
    let n_t = op.n();
    plain_map(n_t, n_x, 1, op.complex_scratch_len()).run(Some(u), out, |_, tile, scratch| {
        let (tmp, s) = scratch.split_at_mut(n_t);
        for v in tile.vectors() {
            op.apply_with_scratch(v, tmp, s, Op::Transpose)?;
            v.copy_from_slice(tmp);
        }
        Ok(true)
    })
}
