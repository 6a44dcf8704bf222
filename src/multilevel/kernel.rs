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
//! overflow or the subnormals).

use super::fftn::Axes;
use super::shape::{check_batch, for_each_index, strides};
use crate::alloc::{checked_len, try_filled};
use crate::error::{Error, Result};
use crate::operator::Op;
use crate::pow2::{ilogb, scalbn_c};
use crate::scalar::{Pair, Scalar};
use num_complex::Complex64;

type C = Complex64;

/// Inputs whose largest part has a binary exponent outside [−INPUT_EXP, INPUT_EXP) are scaled
/// into range first: inside it, no intermediate of a product (the entries held within
/// 2^±256, sums of ≤ 2^60 terms) comes near f64::MAX or the subnormals.
const INPUT_EXP: i32 = 400;

/// One level of the kernel.
#[derive(Clone)]
pub(crate) struct Level {
    /// n_l.
    n: usize,
    /// The transform length: n_l (scaled) or L_l ≥ 2n_l − 1 (padded).
    len: usize,
    /// (γ^k, γ^−k), k < n_l, on a scaled level; `None` on a padded one.
    scaling: Option<(Vec<C>, Vec<C>)>,
}

impl Level {
    /// A scaled level of size n for the factor λ ≠ 0.
    pub(crate) fn scaled(n: usize, lambda: C) -> Self {
        let d = crate::spectrum::root_powers(lambda, n, 1.0);
        let dinv = crate::spectrum::root_powers(lambda, n, -1.0);
        Self {
            n,
            len: n,
            scaling: Some((d, dinv)),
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
        }
    }

    /// Whether the level is scaled.
    pub(crate) fn is_scaled(&self) -> bool {
        self.scaling.is_some()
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
        let mut s = try_filled("the FFT scratch", "", axes.scratch_len(), C::new(0.0, 0.0))?;
        axes.transform(&mut h, true, &mut s);
        let scale = 1.0 / h.len() as f64;
        h.iter_mut().for_each(|z| *z *= scale);
        Ok(Self::with_spectrum(levels, exp, axes, h))
    }

    /// The kernel multiplying by `spec` (already divided by Π len_l) between the transforms.
    fn with_spectrum(levels: Vec<Level>, exp: i32, axes: Axes, spec: Vec<C>) -> Self {
        let shape: Vec<usize> = levels.iter().map(|l| l.n).collect();
        Self {
            n: shape.iter().product(),
            shape,
            levels,
            axes,
            spec,
            exp,
        }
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
        Ok(Self::with_spectrum(levels, 0, axes, spec))
    }

    /// The scratch one product needs (the transform array and the FFTs' scratch).
    pub(crate) fn scratch_len(&self) -> usize {
        self.spec.len() + self.axes.scratch_len()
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
        let input_exp = input_exponent(x)?;
        let (work, fs) = scratch[..self.scratch_len()].split_at_mut(self.spec.len());
        for (xi, yi) in x.chunks_exact(n).zip(y.chunks_exact_mut(n)) {
            // Each vector of a batch gets the batch's scaling (exact; only extreme inputs).
            self.apply_one(xi, yi, work, fs, op, input_exp);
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

    /// One product (module docs): x·2^−t copied in (reversed and conjugated for Aᵀ, Aᴴ:
    /// A is persymmetric, Aᵀ = JAJ), transformed, multiplied, transformed back, copied out.
    fn apply_one(&self, x: &[C], y: &mut [C], work: &mut [C], fs: &mut [C], op: Op, t: i32) {
        let n = self.n;
        let reverse = op != Op::Plain;
        let conj = op == Op::Adjoint;
        let dims: Vec<usize> = self.levels.iter().map(|l| l.len).collect();
        // The rows below fill every value of an unpadded grid; a padded one (a Toeplitz
        // embedding) needs its other values zero.
        if dims != self.shape {
            work.fill(C::new(0.0, 0.0));
        }
        // x's rows as they are (no reversal, conjugation, power of two or factor): copied.
        let plain_in = !reverse && !conj && t == 0;
        let wst = strides(&dims);
        let d = self.shape.len();
        let last = self.shape[d - 1];
        let outer_shape = &self.shape[..d - 1];
        let last_dinv = self.levels[d - 1].scaling.as_ref().map(|s| &s.1);
        let mut row = 0usize;
        each_row(outer_shape, |idx| {
            let base: usize = idx.iter().zip(&wst).map(|(i, s)| i * s).sum();
            let mut f = C::new(1.0, 0.0);
            for (l, &i) in idx.iter().enumerate() {
                if let Some((_, dinv)) = &self.levels[l].scaling {
                    f *= dinv[i];
                }
            }
            let dst = &mut work[base..base + last];
            if plain_in && last_dinv.is_none() && f == C::new(1.0, 0.0) {
                dst.copy_from_slice(&x[row * last..(row + 1) * last]);
                row += 1;
                return;
            }
            for (k, w) in dst.iter_mut().enumerate() {
                let flat = row * last + k;
                let mut v = if reverse { x[n - 1 - flat] } else { x[flat] };
                if conj {
                    v = v.conj();
                }
                if t != 0 {
                    v = scalbn_c(v, -t);
                }
                let mut g = f;
                if let Some(di) = last_dinv {
                    g *= di[k];
                }
                *w = v * g;
            }
            row += 1;
        });
        // x fills the indices below n_l of every level, and y is read from them: the padded
        // levels' other rows are skipped (zero in, discarded out).
        if dims == self.shape {
            // Unpadded: the product fused into the last forward pass (bit-identical).
            self.axes.convolve(work, &self.spec, fs);
        } else {
            self.axes.transform_pruned(work, true, fs, &self.shape);
            work.iter_mut().zip(&self.spec).for_each(|(w, s)| *w *= s);
            self.axes.transform_pruned(work, false, fs, &self.shape);
        }
        let back = self.exp + t;
        let plain_out = !reverse && !conj;
        let last_d = self.levels[d - 1].scaling.as_ref().map(|s| &s.0);
        let mut row = 0usize;
        each_row(outer_shape, |idx| {
            let base: usize = idx.iter().zip(&wst).map(|(i, s)| i * s).sum();
            let mut f = C::new(1.0, 0.0);
            for (l, &i) in idx.iter().enumerate() {
                if let Some((dl, _)) = &self.levels[l].scaling {
                    f *= dl[i];
                }
            }
            let src = &work[base..base + last];
            if plain_out && last_d.is_none() && f == C::new(1.0, 0.0) {
                let out = &mut y[row * last..(row + 1) * last];
                if back == 0 {
                    out.copy_from_slice(src);
                } else {
                    out.iter_mut()
                        .zip(src)
                        .for_each(|(v, w)| *v = scalbn_c(*w, back));
                }
                row += 1;
                return;
            }
            for (k, w) in src.iter().enumerate() {
                let mut g = f;
                if let Some(dl) = last_d {
                    g *= dl[k];
                }
                let mut v = *w * g;
                if back != 0 {
                    v = scalbn_c(v, back);
                }
                if conj {
                    v = v.conj();
                }
                let flat = row * last + k;
                if reverse {
                    y[n - 1 - flat] = v;
                } else {
                    y[flat] = v;
                }
            }
            row += 1;
        });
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

/// The power of two t by which x is scaled for a product (0 unless its largest part lies
/// outside [2^−INPUT_EXP, 2^INPUT_EXP)); [`Error::NonFinite`] with the index of the first
/// NaN/∞.
fn input_exponent(x: &[C]) -> Result<i32> {
    let mut big = 0.0f64;
    for (i, z) in x.iter().enumerate() {
        if !(z.re.is_finite() && z.im.is_finite()) {
            return Err(Error::NonFinite {
                what: "x",
                index: i,
            });
        }
        big = big.max(z.re.abs()).max(z.im.abs());
    }
    if big == 0.0 {
        return Ok(0);
    }
    let e = ilogb(big);
    Ok(if (-INPUT_EXP..INPUT_EXP).contains(&e) {
        0
    } else {
        e
    })
}
