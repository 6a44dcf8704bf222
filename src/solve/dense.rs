//! Dense LU with partial pivoting, for small N and as the last backward-stable fallback.
//!
//! Written here rather than taken from nalgebra because nalgebra divides complex numbers
//! through |b|², which underflows for pivots below 2^−511 (the issue's
//! `[1e-300, 1, 0]`, λ = 0 gave NaN); every division here is [`cdiv`]. The pivot is the
//! largest max(|re|, |im|) of its column, a homogeneous choice, so the factorisation of
//! 2^k·A is 2^k times that of A bit for bit.

use crate::alloc::{checked_len, try_filled};
use crate::error::Result;
use crate::operator::LambdaCirculant;
use crate::scale::{cdiv, max_part};
use num_complex::Complex64;

type C = Complex64;

/// P·A = L·U of a λ-circulant's dense matrix, stored row-major in one N×N buffer.
pub(super) struct Lu {
    n: usize,
    a: Vec<C>,
    perm: Vec<usize>,
}

impl Lu {
    /// The factorisation, or `Ok(None)` if a pivot is exactly zero.
    pub(super) fn new(op: &LambdaCirculant) -> Result<Option<Self>> {
        let n = op.n();
        let len = checked_len::<C>("the dense LU fallback", "", n, n)?;
        let mut a = try_filled("the dense LU fallback", "", len, C::new(0.0, 0.0))?;
        let (row, lam) = (op.first_row(), op.lambda());
        for j in 0..n {
            for k in 0..n {
                let m = row[(k + n - j) % n];
                a[j * n + k] = if k >= j { m } else { lam * m };
            }
        }
        let mut perm: Vec<usize> = (0..n).collect();
        for c in 0..n {
            let p = (c..n)
                .max_by(|&i, &j| max_part(a[i * n + c]).total_cmp(&max_part(a[j * n + c])))
                .unwrap_or(c);
            if max_part(a[p * n + c]) == 0.0 {
                return Ok(None);
            }
            if p != c {
                for k in 0..n {
                    a.swap(p * n + k, c * n + k);
                }
                perm.swap(p, c);
            }
            let pivot = a[c * n + c];
            let (top, rest) = a.split_at_mut((c + 1) * n);
            let prow = &top[c * n..];
            for r in rest.chunks_exact_mut(n) {
                // Zero multipliers (all of them for λ = 0, where A is triangular) cost nothing.
                if r[c] == C::new(0.0, 0.0) {
                    continue;
                }
                let l = cdiv(r[c], pivot);
                r[c] = l;
                for k in c + 1..n {
                    r[k] -= l * prow[k];
                }
            }
        }
        Ok(Some(Self { n, a, perm }))
    }

    /// x = A⁻¹b.
    pub(super) fn solve(&self, b: &[C], x: &mut [C]) {
        let n = self.n;
        for (xi, &p) in x.iter_mut().zip(&self.perm) {
            *xi = b[p];
        }
        for i in 0..n {
            let s: C = (0..i).map(|k| self.a[i * n + k] * x[k]).sum();
            x[i] -= s;
        }
        for i in (0..n).rev() {
            let s: C = (i + 1..n).map(|k| self.a[i * n + k] * x[k]).sum();
            x[i] = cdiv(x[i] - s, self.a[i * n + i]);
        }
    }
}
