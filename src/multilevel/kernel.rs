//! The one product kernel of the multilevel operators: a d-dimensional cyclic convolution
//! that is, level by level, either a **scaled** cyclic transform of length n_l (the level's
//! λ_l-circulant structure diagonalised by D_l = diag(γ_l^k), γ_l = λ_l^(1/n_l)) or a
//! **padded** linear transform of length L_l ≥ 2n_l − 1 (the level's Toeplitz offsets
//! d_l ∈ (−n_l, n_l) held exactly, nothing scaled).
//!
//! # The formula (checked against the dense definition in numpy for all 2^d choices)
//! An operator A[j,k] = K(k − j) whose generator, on the scaled levels S, depends on
//! (k_l − j_l) mod n_l and carries the factor γ_l^{(k_l−j_l) mod n_l}, is
//!
//! ```text
//! A = D_S · Corr(K) · D_S⁻¹,   D_S = ⊗_{l∈S} diag(γ_l^{j_l}),
//! ```
//!
//! with Corr the correlation y_j = Σ_k K′(k − j)·x_k, cyclic on the levels of S and linear
//! on the others. It is computed as Y = F⁻¹(Ĥ ⊙ F(X)) on an array of shape (len_l), with
//! H\[e\] = K′(−e) (indices mod len_l) and X the input zero-padded on the padded levels:
//! with len_l ≥ 2n_l − 1 nothing aliases into the outputs 0 … n_l − 1.
//!
//! # Accuracy
//! The padded levels are unitary transforms of the exact generator, whatever λ_l (0, 1e-300,
//! 1e8): the error is a few ε·log₂L·‖Ĥ‖_∞‖x‖, as 1-D's convolution kernel. A scaled level
//! amplifies rounding errors by κ(D_l) = max(|λ_l|, 1/|λ_l|)^((n_l−1)/n_l), so the caller
//! scales a level only while the product of the chosen κ(D_l) stays ≤ a bound
//! (`KAPPA_SCALED` in `circulant.rs`).
//!
//! # Range
//! The kernel holds 2^−exp·A (exp chosen by the caller from the entries' exponents); an
//! input whose largest part lies outside [2^−400, 2^400) is scaled by a power of two in the
//! copy-in pass, and the product scaled back in the copy-out pass (each exact but for
//! overflow or the subnormals). x's range and finiteness are read as the copy-in reads it;
//! an input out of range is then transformed again, scaled (`copies.rs`).

use super::copies::{Copies, Scan};
use super::fftn::{Axes, Rows};
use super::shape::{check_batch, for_each_index, strides};
use crate::alloc::{checked_len, try_filled};
use crate::error::{Error, Result};
use crate::operator::Op;
use crate::scalar::{Pair, Scalar};
use num_complex::Complex64;

type C = Complex64;

/// One level of the kernel.
#[derive(Clone)]
pub(crate) struct Level {
    /// n_l.
    n: usize,
    /// The transform length: n_l (scaled) or L_l ≥ 2n_l − 1 (padded).
    len: usize,
    /// (γ^k, γ^−k), k < n_l, on a scaled level; `None` on a padded one.
    scaling: Option<(Vec<C>, Vec<C>)>,
    /// Whether every γ^±k is exactly 1 (λ = 1).
    unit: bool,
}

impl Level {
    /// A scaled level of size n for the factor λ ≠ 0.
    pub(crate) fn scaled(n: usize, lambda: C) -> Self {
        let d = crate::spectrum::root_powers(lambda, n, 1.0);
        let dinv = crate::spectrum::root_powers(lambda, n, -1.0);
        let one = C::new(1.0, 0.0);
        let unit = d.iter().chain(&dinv).all(|&z| z == one);
        Self {
            n,
            len: n,
            scaling: Some((d, dinv)),
            unit,
        }
    }

    /// A padded level of size n: transform length the smallest even 7-smooth L ≥ 2n − 1 (1 for
    /// n = 1, whose only offset is 0).
    pub(crate) fn padded(n: usize) -> Self {
        let len = if n == 1 {
            1
        } else {
            crate::fft::next_smooth(2 * n - 1)
        };
        Self {
            n,
            len,
            scaling: None,
            unit: false,
        }
    }

    /// Whether the level is scaled.
    pub(crate) fn is_scaled(&self) -> bool {
        self.scaling.is_some()
    }

    /// n_l.
    pub(super) fn n(&self) -> usize {
        self.n
    }

    /// (D_l, D_l⁻¹) = (γ^k, γ^−k), k < n_l, on a scaled level whose D_l is not the
    /// identity: the copies multiply by these alone (skipping a factor 1 changes no value,
    /// at most the sign of a zero).
    pub(super) fn tables(&self) -> Option<(&[C], &[C])> {
        match &self.scaling {
            Some((d, di)) if !self.unit => Some((&d[..], &di[..])),
            _ => None,
        }
    }
}

/// The product kernel (module docs).
#[derive(Clone)]
pub(crate) struct Kernel {
    shape: Vec<usize>,
    n: usize,
    levels: Vec<Level>,
    axes: Axes,
    /// F(H)/Π len_l, the array the transformed input is multiplied by.
    spec: Vec<C>,
    /// The kernel holds 2^−exp·A.
    exp: i32,
    /// Whether a level is padded (the transform array is larger than x).
    padded: bool,
}

impl Kernel {
    /// The transform array's length Π len_l, checked ([`Error::TooLarge`]).
    pub(crate) fn transform_len(levels: &[Level]) -> Result<usize> {
        let mut total = 1usize;
        for l in levels {
            total = checked_len::<C>("the multilevel product's transform array", "", total, l.len)?;
        }
        Ok(total)
    }

    /// The kernel of the operator with generator `entry(d)` (already scaled by 2^−exp): d_l in
    /// [0, n_l) on the scaled levels (the factor γ_l^{d_l} is the kernel's), in (−n_l, n_l) on
    /// the padded ones.
    pub(crate) fn new(levels: Vec<Level>, exp: i32, entry: impl Fn(&[isize]) -> C) -> Result<Self> {
        let total = Self::transform_len(&levels)?;
        let dims: Vec<usize> = levels.iter().map(|l| l.len).collect();
        let mut h = try_filled(
            "the multilevel product's kernel",
            "",
            total,
            C::new(0.0, 0.0),
        )?;
        let d = levels.len();
        let mut off = vec![0isize; d];
        for_each_index(&dims, |flat, e| {
            let mut factor = C::new(1.0, 0.0);
            for (l, lev) in levels.iter().enumerate() {
                let (n, len) = (lev.n as isize, lev.len as isize);
                let q = (len - e[l] as isize) % len;
                match &lev.scaling {
                    Some((g, _)) => {
                        off[l] = q;
                        factor *= g[q as usize];
                    }
                    None => {
                        let dl = if q < n { q } else { q - len };
                        if dl <= -n {
                            return;
                        }
                        off[l] = dl;
                    }
                }
            }
            h[flat] = entry(&off) * factor;
        });
        Self::from_array(levels, exp, h)
    }

    /// The kernel whose multiplier is F(H)/Π len_l for the array `h` = H.
    fn from_array(levels: Vec<Level>, exp: i32, mut h: Vec<C>) -> Result<Self> {
        let dims: Vec<usize> = levels.iter().map(|l| l.len).collect();
        let axes = Axes::new(&dims);
        axes.transform_once(&mut h, true)?;
        let scale = 1.0 / h.len() as f64;
        h.iter_mut().for_each(|z| *z *= scale);
        Self::with_spectrum(levels, exp, axes, h)
    }

    /// The kernel multiplying by `spec` (already divided by Π len_l) between the transforms.
    /// Unpadded, it is held in the layout of [`Axes::convolve`].
    fn with_spectrum(levels: Vec<Level>, exp: i32, axes: Axes, spec: Vec<C>) -> Result<Self> {
        let shape: Vec<usize> = levels.iter().map(|l| l.n).collect();
        let padded = levels.iter().any(|l| l.len != l.n);
        let spec = if padded {
            spec
        } else {
            axes.convolve_layout(&spec)?
        };
        Ok(Self {
            n: shape.iter().product(),
            padded,
            shape,
            levels,
            axes,
            spec,
            exp,
        })
    }

    /// The all-scaled kernel V·diag(w)·V⁻¹ with V = ⊗ D_l F_l the eigenvectors of the
    /// multilevel λ-circulants of factors `lambdas` (all ≠ 0) and `w` in their mode order
    /// (C order over the modes of each level, as `MultilevelCirculant::eigenvalues`).
    pub(crate) fn modal(shape: &[usize], lambdas: &[C], w: &[C]) -> Result<Self> {
        let levels: Vec<Level> = shape
            .iter()
            .zip(lambdas)
            .map(|(&n, &lam)| Level::scaled(n, lam))
            .collect();
        // V·diag(w)·V⁻¹x = D·F(w ⊙ F⁻¹(D⁻¹x)), and this kernel computes
        // D·F⁻¹(spec ⊙ F(D⁻¹x)), so spec[l] = w[−l mod n]/N (F⁻¹ = J·F/N per level).
        let n: usize = shape.iter().product();
        let mut spec = try_filled("the multilevel inverse's spectrum", "", n, C::new(0.0, 0.0))?;
        let st = strides(shape);
        let scale = 1.0 / n as f64;
        for_each_index(shape, |flat, l| {
            let src: usize = l
                .iter()
                .zip(shape)
                .zip(&st)
                .map(|((&li, &nl), &s)| ((nl - li) % nl) * s)
                .sum();
            spec[flat] = w[src] * scale;
        });
        let axes = Axes::new(shape);
        Self::with_spectrum(levels, 0, axes, spec)
    }

    /// The scratch one product needs: the FFTs' scratch, and the transform array when a
    /// level is padded (otherwise the product is transformed in y).
    pub(crate) fn scratch_len(&self) -> usize {
        if self.padded {
            self.spec.len() + self.axes.scratch_len()
        } else {
            self.axes.scratch_len()
        }
    }

    /// The levels.
    pub(crate) fn levels(&self) -> &[Level] {
        &self.levels
    }

    /// y = Ax, Aᵀx or Aᴴx (`op`) for x, y holding one or several vectors of length N back to
    /// back (lengths checked), with scratch ≥ [`scratch_len`](Self::scratch_len).
    pub(crate) fn apply(&self, x: &[C], y: &mut [C], scratch: &mut [C], op: Op) -> Result<()> {
        let n = self.n;
        check_batch(n, x.len(), y.len(), scratch.len(), self.scratch_len())?;
        let scratch = &mut scratch[..self.scratch_len()];
        for (i, (xi, yi)) in x.chunks_exact(n).zip(y.chunks_exact_mut(n)).enumerate() {
            // x is scanned as the first pass reads it; a vector out of range (scaled by a
            // power of two, exact) is transformed again, NaN/∞ reported by its index in x.
            let scan = Scan::new();
            self.product(xi, yi, scratch, op, 0, Some(&scan));
            let t = scan.exponent().map_err(|k| Error::NonFinite {
                what: "x",
                index: i * n + k,
            })?;
            if t != 0 {
                self.product(xi, yi, scratch, op, t, None);
            }
        }
        Ok(())
    }

    /// The scratch of [`apply_field`](Self::apply_field) on vectors of the field S.
    pub(crate) fn scratch_len_for<S: Scalar>(&self) -> usize {
        if S::REAL {
            self.real_scratch_len()
        } else {
            self.scratch_len()
        }
    }

    /// [`apply`](Self::apply) or, for S = f64, [`apply_real`](Self::apply_real) — the latter
    /// only for a real operator (`real`; else [`Error::InvalidArgument`] naming `what`, the
    /// operator's real data): the generic products of both multilevel types.
    pub(crate) fn apply_field<S: Scalar>(
        &self,
        x: &[S],
        y: &mut [S],
        scratch: &mut [C],
        op: Op,
        real: bool,
        what: &str,
    ) -> Result<()> {
        match S::split(x, y) {
            Pair::Complex(x, y) => self.apply(x, y, scratch, op),
            Pair::Real(..) if !real => Err(Error::InvalidArgument(format!(
                "real products need {what}; use complex vectors instead"
            ))),
            Pair::Real(x, y) => self.apply_real(x, y, scratch, op),
        }
    }

    /// The scratch of [`apply_real`](Self::apply_real): [`scratch_len`](Self::scratch_len)
    /// and 2N for the complex copies of x and y.
    pub(crate) fn real_scratch_len(&self) -> usize {
        self.scratch_len() + 2 * self.n
    }

    /// y = Ax or Aᵀx (`op`; [`Op::Adjoint`] is [`Op::Transpose`]) of a real A on real x, on
    /// the complex product (lengths checked as [`apply`](Self::apply), scratch ≥
    /// [`real_scratch_len`](Self::real_scratch_len)).
    pub(crate) fn apply_real(
        &self,
        x: &[f64],
        y: &mut [f64],
        scratch: &mut [C],
        op: Op,
    ) -> Result<()> {
        let n = self.n;
        check_batch(n, x.len(), y.len(), scratch.len(), self.real_scratch_len())?;
        let (xc, rest) = scratch.split_at_mut(n);
        let (yc, ks) = rest.split_at_mut(n);
        let op = if op == Op::Adjoint { Op::Transpose } else { op };
        for (xi, yi) in x.chunks_exact(n).zip(y.chunks_exact_mut(n)) {
            xc.iter_mut()
                .zip(xi)
                .for_each(|(c, r)| *c = C::new(*r, 0.0));
            self.apply(xc, yc, ks, op)?;
            yi.iter_mut().zip(yc.iter()).for_each(|(r, c)| *r = c.re);
        }
        Ok(())
    }

    /// One product (module docs) with x·2^−t, x's rows scanned into `scan` if given: copied
    /// in (reversed and conjugated for Aᵀ, Aᴴ: A is persymmetric, Aᵀ = JAJ), transformed,
    /// multiplied, transformed back, copied out. Unpadded, y is the transform array and
    /// the copies run in the first and last passes ([`Copies`]).
    fn product(
        &self,
        x: &[C],
        y: &mut [C],
        scratch: &mut [C],
        op: Op,
        t: i32,
        scan: Option<&Scan>,
    ) {
        let copies = Copies::new(&self.levels, x, op, (t, self.exp + t), scan);
        if !self.padded {
            let load = |r: usize, row: &mut [C]| copies.load(r, row);
            let store = |r: usize, row: &mut [C]| copies.store(r, row);
            let rows = Rows {
                load: Some(&load),
                store: Some(&store),
            };
            self.axes.convolve(y, &self.spec, scratch, rows);
            copies.finish(y);
            return;
        }
        let (work, fs) = scratch.split_at_mut(self.spec.len());
        // A padded grid (a Toeplitz embedding) needs its values outside x's zero.
        work.fill(C::new(0.0, 0.0));
        let dims: Vec<usize> = self.levels.iter().map(|l| l.len).collect();
        let wst = strides(&dims);
        let d = self.shape.len();
        let last = self.shape[d - 1];
        let outer_shape = &self.shape[..d - 1];
        let base = |idx: &[usize]| -> usize { idx.iter().zip(&wst).map(|(i, s)| i * s).sum() };
        let mut row = 0usize;
        each_row(outer_shape, |idx| {
            let b = base(idx);
            copies.load(row, &mut work[b..b + last]);
            row += 1;
        });
        // x fills the indices below n_l of every level, and y is read from them: the padded
        // levels' other rows are skipped (zero in, discarded out).
        self.axes.transform_pruned(work, true, fs, &self.shape);
        work.iter_mut().zip(&self.spec).for_each(|(w, s)| *w *= s);
        self.axes.transform_pruned(work, false, fs, &self.shape);
        let mut row = 0usize;
        each_row(outer_shape, |idx| {
            let b = base(idx);
            let out = &mut y[row * last..(row + 1) * last];
            out.copy_from_slice(&work[b..b + last]);
            copies.store(row, out);
            row += 1;
        });
        copies.finish(y);
    }
}

/// Calls `f(index)` for every multi-index of `outer` in C order (once, with the empty
/// index, for d = 1).
fn each_row(outer: &[usize], mut f: impl FnMut(&[usize])) {
    if outer.is_empty() {
        f(&[]);
    } else {
        for_each_index(outer, |_, idx| f(idx));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pow2::scalbn_c;

    fn vector(n: usize, a: f64, b: f64) -> Vec<C> {
        (0..n)
            .map(|k| C::new((k as f64 * a).sin(), (k as f64 * b).cos()))
            .collect()
    }

    /// An all-scaled kernel of `shape` with factors `lams` (built in the current pool: its
    /// passes split over that pool's threads).
    fn kernel(shape: &[usize], lams: &[C]) -> Kernel {
        let levels: Vec<Level> = shape
            .iter()
            .zip(lams)
            .map(|(&n, &l)| Level::scaled(n, l))
            .collect();
        let entry = |d: &[isize]| {
            let s: isize = d
                .iter()
                .enumerate()
                .map(|(l, &v)| v * (l as isize + 3))
                .sum();
            C::new((s as f64 * 0.29).cos(), (s as f64 * 0.17).sin())
        };
        Kernel::new(levels, 0, entry).unwrap()
    }

    /// Products of the unpadded kernel, whose copies run in the first and last FFT passes
    /// with y as the transform array, equal the separate copy loops around the full
    /// transforms (the padded route, forced) bit for bit: the same operations on the same
    /// values. Every op; scaled levels with factors ≠ 1 and = 1 (the plain copies); a batch
    /// whose second vector lies out of range (scaled by 2^−700, transformed again); an odd
    /// length (the middle value of the reversal); serial (built in a one-thread pool) and
    /// split over the pool.
    #[test]
    fn copies_in_the_passes_equal_the_separate_copies() {
        let (one, skew, rot) = (C::new(1.0, 0.0), C::new(-1.0, 0.0), C::from_polar(1.0, 0.3));
        let serial = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let cases: [(Vec<usize>, Vec<C>); 5] = [
            (vec![64, 600], vec![skew, rot]),
            (vec![64, 600], vec![one, one]),
            (vec![3, 5, 7], vec![rot, one, skew]),
            (vec![33, 1025], vec![one, rot]),
            (vec![1 << 15], vec![rot]),
        ];
        for (shape, lams) in cases {
            for split in [false, true] {
                let fused = if split {
                    kernel(&shape, &lams)
                } else {
                    serial.install(|| kernel(&shape, &lams))
                };
                let mut loops = fused.clone();
                loops.padded = true;
                // The spectrum back in C order (convolve_layout's inverse).
                let rest = fused.n / shape[0];
                let mut spec = fused.spec.clone();
                if shape[0] > 1 && rest > 1 {
                    for (k, v) in spec.iter_mut().enumerate() {
                        *v = fused.spec[(k % rest) * shape[0] + k / rest];
                    }
                }
                loops.spec = spec;
                let n = fused.n;
                let mut x = vector(2 * n, 0.37, 0.11);
                x[n..].iter_mut().for_each(|z| *z = scalbn_c(*z, 700));
                for op in [Op::Plain, Op::Transpose, Op::Adjoint] {
                    let mut got = vec![C::new(0.0, 0.0); 2 * n];
                    let mut s = vec![C::new(0.0, 0.0); fused.scratch_len()];
                    fused.apply(&x, &mut got, &mut s, op).unwrap();
                    let mut want = vec![C::new(0.0, 0.0); 2 * n];
                    let mut s = vec![C::new(0.0, 0.0); loops.scratch_len()];
                    loops.apply(&x, &mut want, &mut s, op).unwrap();
                    assert!(got == want, "{shape:?} {lams:?} {op:?} split {split}");
                    assert!(got.iter().all(|z| z.re.is_finite() && z.im.is_finite()));
                }
            }
        }
    }

    /// The first NaN/∞ of x is reported by its index in the batch, whichever worker's rows
    /// hold it: two in the second vector, in rows the two halves of the pass transform, and
    /// an ∞ later; reversed for Aᵀ (the rows read in the other order).
    #[test]
    fn first_non_finite_index_from_the_split_scan() {
        let k = kernel(&[256, 300], &[C::new(1.0, 0.0), C::new(-1.0, 0.0)]);
        let n = k.n;
        let mut x = vector(2 * n, 0.37, 0.11);
        let (first, second) = (n + 300 * 20 + 7, n + 300 * 200 + 1);
        x[first].im = f64::NAN;
        x[second].re = f64::NAN;
        x[second + 5].re = f64::INFINITY;
        let mut y = vec![C::new(0.0, 0.0); 2 * n];
        let mut s = vec![C::new(0.0, 0.0); k.scratch_len()];
        for op in [Op::Plain, Op::Transpose] {
            let e = k.apply(&x, &mut y, &mut s, op).unwrap_err();
            assert_eq!(
                e,
                Error::NonFinite {
                    what: "x",
                    index: first
                },
                "{op:?}"
            );
        }
    }

    /// A level with λ = 1 (D = I exactly) gives the copies no factor to multiply by; λ = −1,
    /// e^{0.3i} and a padded level as before (tables, tables, none).
    #[test]
    fn unit_levels_have_no_tables() {
        assert!(Level::scaled(1024, C::new(1.0, 0.0)).tables().is_none());
        assert!(Level::scaled(1024, C::new(-1.0, 0.0)).tables().is_some());
        assert!(Level::scaled(7, C::from_polar(1.0, 0.3)).tables().is_some());
        assert!(Level::padded(7).tables().is_none());
    }

    /// An unpadded kernel's scratch is the FFTs' alone (y is its transform array); a padded
    /// one's also holds the transform array.
    #[test]
    fn unpadded_products_need_no_transform_array() {
        let k = kernel(&[64, 40], &[C::new(1.0, 0.0); 2]);
        assert_eq!(k.scratch_len(), k.axes.scratch_len());
        let padded = Kernel::new(
            vec![Level::padded(64), Level::scaled(40, C::new(1.0, 0.0))],
            0,
            |_| C::new(1.0, 0.0),
        )
        .unwrap();
        assert_eq!(padded.spec.len(), 128 * 40);
        assert_eq!(padded.scratch_len(), 128 * 40 + padded.axes.scratch_len());
    }
}
