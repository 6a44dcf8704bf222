//! The multilevel λ-circulant Φ: its construction, spectrum and products.

use super::kernel::{Kernel, Level};
use super::shape::{checked_size, for_each_index, strides};
use crate::alloc::{try_filled, try_with_capacity};
use crate::error::{check_finite, Error, Result};
use crate::operator::Op;
use crate::pow2::{ilogb, scalbn_c, scale_pow2};
use crate::scalar::Scalar;
use crate::spectrum::{root_powers, scaling_condition};
use nalgebra::DMatrix;
use num_complex::Complex64;

type C = Complex64;

/// The most a product of the scaled levels' κ(D_l) may reach: the scaled transform's
/// rounding errors grow like ε·Π κ(D_l), and up to 100 that stays below 1e-13 normwise
/// (1-D's `KAPPA_DIAGONAL`; measured in docs/multilevel.md). Other levels are padded.
pub(crate) const KAPPA_SCALED: f64 = 100.0;

/// Entries whose binary exponents lie in [−ENTRY_EXP, ENTRY_EXP) are used as they are;
/// otherwise the kernel and the spectrum are built from 2^−s·Φ (s the largest entry's
/// exponent), as 1-D's `KERNEL_EXP_MAX`.
const ENTRY_EXP: i32 = 256;

/// A d-level λ-circulant of shape (n_1, …, n_d) with one factor λ_l per level:
///
/// ```text
/// Φ[j, k] = m[(k_1 − j_1) mod n_1, …, (k_d − j_d) mod n_d] · Π_l (λ_l if k_l < j_l else 1)
/// ```
///
/// # Conventions
/// * Multi-indices j = (j_1, …, j_d) are flattened in **C order**: the first level varies
///   slowest, flat(j) = Σ_l j_l·Π_{i>l} n_i. Vectors, the generator m and the eigenvalue
///   array all use this order.
/// * **Row convention** on every level (as [`crate::LambdaCirculant`]): the first row of Φ
///   is m, and λ_l multiplies the entries that wrap around *below* the diagonal of level l
///   (k_l < j_l). For d = 1 this is `LambdaCirculant::new(m, λ)`; for a separable
///   m = a_1 ⊗ … ⊗ a_d it is the Kronecker product of the 1-D λ_l-circulants.
/// * λ_l = 1 is a circulant level, −1 a skew-circulant level, 0 an upper-triangular Toeplitz
///   level; any finite λ_l is allowed.
/// * Eigenvalues: Φ = V·diag(μ)·V⁻¹ with V = ⊗_l D_l F_l, D_l = diag(γ_l^k),
///   γ_l = λ_l^(1/n_l) the principal root; μ = F_d(m ⊙ Π_l γ_l^{k_l}), an (n_1, …, n_d)
///   array in C order whose index along each level is 1-D's mode order
///   (μ\[l\] = Σ_k m\[k\] Π_i (γ_i e^{−2πi·l_i/n_i})^{k_i}).
///
/// # Products and their accuracy
/// One d-dimensional FFT kernel (`kernel.rs`): a level with κ(D_l) small enough (the
/// product over such levels ≤ 100) is diagonalised by its scaled DFT of length n_l; every
/// other level (λ_l = 0, tiny, huge) is a zero-padded linear convolution of length
/// L_l ≥ 2n_l − 1 of the exact generator m·λ_l^{\[d_l<0\]}, which amplifies nothing. So
/// products are accurate normwise (a few ε·log₂N·‖Φ‖·‖x‖) for every λ_l; measured figures in
/// `docs/multilevel.md`. Φᵀ = JΦJ (J the reversal of the flat index; Φ is Toeplitz on every
/// level, hence persymmetric) and Φᴴ = J·conj(Φ·conj(Jx)) run on the same kernel.
#[derive(Clone)]
pub struct MultilevelCirculant {
    m: Vec<C>,
    shape: Vec<usize>,
    lambdas: Vec<C>,
    mu: Vec<C>,
    kernel: Kernel,
    real: bool,
}

impl std::fmt::Debug for MultilevelCirculant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MultilevelCirculant")
            .field("shape", &self.shape)
            .field("lambdas", &self.lambdas)
            .field("scaled_levels", &self.scaled_levels())
            .finish()
    }
}

/// The exponent s with Φ's largest entry below 2^s (an upper bound within a few bits, from
/// exponents only, so no λ·m is formed), or 0 when every entry lies in
/// [2^−ENTRY_EXP, 2^ENTRY_EXP).
fn scale_exponent(m: &[C], shape: &[usize], lambdas: &[C]) -> i32 {
    match entry_exponent(m, shape, lambdas) {
        Some(e) if !(-ENTRY_EXP..ENTRY_EXP).contains(&e) => e,
        _ => 0,
    }
}

/// An exponent s with Φ's largest entry below 2^s and above 2^(s−2−d) (from the exponents
/// of m and λ alone); `None` for m = 0.
pub(crate) fn entry_exponent(m: &[C], shape: &[usize], lambdas: &[C]) -> Option<i32> {
    let lam_exp: Vec<i32> = lambdas
        .iter()
        .map(|l| {
            let a = l.re.abs().max(l.im.abs());
            if a > 0.0 {
                (ilogb(a) + 1).max(0)
            } else {
                0
            }
        })
        .collect();
    let mut best: Option<i32> = None;
    for_each_index(shape, |flat, e| {
        let z = m[flat];
        let a = z.re.abs().max(z.im.abs());
        if a > 0.0 {
            let extra: i32 = e
                .iter()
                .zip(&lam_exp)
                .map(|(&el, &le)| if el > 0 { le } else { 0 })
                .sum();
            let v = ilogb(a) + 1 + extra;
            best = Some(best.map_or(v, |b: i32| b.max(v)));
        }
    });
    best
}

/// Which levels take the scaled transform: levels in increasing κ(D_l), each while the
/// product of the chosen κ stays ≤ [`KAPPA_SCALED`] (λ_l = 0 never: κ = ∞).
fn choose_levels(shape: &[usize], lambdas: &[C]) -> Vec<Level> {
    let kappa: Vec<f64> = shape
        .iter()
        .zip(lambdas)
        .map(|(&n, &l)| scaling_condition(l, n))
        .collect();
    let mut order: Vec<usize> = (0..shape.len()).collect();
    order.sort_by(|&a, &b| kappa[a].total_cmp(&kappa[b]));
    let mut scaled = vec![false; shape.len()];
    let mut prod = 1.0;
    for l in order {
        if prod * kappa[l] <= KAPPA_SCALED {
            prod *= kappa[l];
            scaled[l] = true;
        }
    }
    shape
        .iter()
        .zip(lambdas)
        .zip(scaled)
        .map(|((&n, &lam), s)| {
            if s {
                Level::scaled(n, lam)
            } else {
                Level::padded(n)
            }
        })
        .collect()
}

/// [`Error::InvalidArgument`] unless there is one factor per level.
fn check_lambdas(shape: &[usize], lambdas: &[C]) -> Result<()> {
    if lambdas.len() != shape.len() {
        return Err(Error::InvalidArgument(format!(
            "a multilevel operator of shape {shape:?} needs {} factors lambda (one per level), got {}",
            shape.len(),
            lambdas.len()
        )));
    }
    check_finite("lambdas", lambdas)
}

impl MultilevelCirculant {
    /// The multilevel λ-circulant with generator `m` (its first row; C order, length
    /// N = Π n_l), `shape` (n_1, …, n_d) and one factor per level in `lambdas` (type docs).
    ///
    /// Errors: [`Error::InvalidArgument`] for d = 0, a level of size 0, or a number of
    /// factors other than d; [`Error::LengthMismatch`] when m's length is not N;
    /// [`Error::NonFinite`] for NaN/∞ in m or λ; [`Error::TooLarge`] when N overflows or the
    /// kernel cannot be allocated (checked before it is).
    ///
    /// ```
    /// use lambdacirc::multilevel::MultilevelCirculant;
    /// use lambdacirc::{Complex64, Op};
    /// let c = |re: f64| Complex64::new(re, 0.0);
    /// // A 2×3 block circulant with circulant blocks (BCCB): λ = (1, 1).
    /// let m: Vec<Complex64> = (0..6).map(|k| c(k as f64)).collect();
    /// let phi = MultilevelCirculant::new(m.clone(), vec![2, 3], vec![c(1.0), c(1.0)])?;
    /// let mut e0 = vec![c(0.0); 6];
    /// e0[0] = c(1.0);
    /// let row = phi.apply(&e0, Op::Transpose)?; // Φᵀe_0: the first row, m
    /// assert!(row.iter().zip(&m).all(|(a, b)| (a - b).norm() < 1e-14));
    /// # Ok::<(), lambdacirc::Error>(())
    /// ```
    pub fn new(m: Vec<C>, shape: Vec<usize>, lambdas: Vec<C>) -> Result<Self> {
        let n = checked_size(&shape, "the multilevel operator")?;
        check_lambdas(&shape, &lambdas)?;
        if m.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: m.len(),
            });
        }
        check_finite("generator", &m)?;
        let exp = scale_exponent(&m, &shape, &lambdas);
        let mut ms = try_with_capacity::<C>("the scaled generator", "", n)?;
        ms.extend_from_slice(&m);
        scale_pow2(&mut ms, -exp);
        let levels = choose_levels(&shape, &lambdas);
        Kernel::transform_len(&levels)?;
        let st = strides(&shape);
        // Multiply the factors of modulus ≥ 1 first: the partial products then stay below
        // the (scaled) largest entry, so none overflows.
        let mut order: Vec<usize> = (0..shape.len()).collect();
        order.sort_by(|&a, &b| lambdas[b].norm().total_cmp(&lambdas[a].norm()));
        let entry = |d: &[isize]| -> C {
            let mut flat = 0;
            for (l, &dl) in d.iter().enumerate() {
                let i = if dl < 0 { dl + shape[l] as isize } else { dl };
                flat += i as usize * st[l];
            }
            let mut v = ms[flat];
            for &l in &order {
                if d[l] < 0 {
                    v *= lambdas[l];
                }
            }
            v
        };
        let kernel = Kernel::new(levels, exp, entry)?;
        let mu = eigenvalues(&ms, &shape, &lambdas, exp)?;
        let real = lambdas.iter().all(|l| l.im == 0.0) && m.iter().all(|z| z.im == 0.0);
        Ok(Self {
            m,
            shape,
            lambdas,
            mu,
            kernel,
            real,
        })
    }

    /// The operator Ψ of the *column* convention on every level: `c` is Ψ's first column and
    /// λ_l multiplies the entries that wrap around **above** the diagonal of level l,
    ///
    /// ```text
    /// Ψ[j, k] = c[(j − k) mod n] · Π_l (λ_l if j_l < k_l else 1)  =  Φ(c, λ)ᵀ,
    /// ```
    ///
    /// returned as the row-convention operator with factors 1/λ_l (as
    /// [`crate::LambdaCirculant::from_first_column`]).
    ///
    /// Errors: as [`new`](Self::new), and [`Error::InvalidArgument`] for a λ_l = 0 (Ψ is then
    /// lower triangular on that level and has no row-convention form; use `new(c, …)` with
    /// [`Op::Transpose`]) or a 1/λ_l that overflows.
    pub fn from_first_column(c: Vec<C>, shape: Vec<usize>, lambdas: Vec<C>) -> Result<Self> {
        Self::new(c, shape, lambdas)?.transpose()
    }

    /// The shape (n_1, …, n_d).
    #[must_use]
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// N = Π n_l.
    #[must_use]
    pub fn n(&self) -> usize {
        self.m.len()
    }

    /// The factors (λ_1, …, λ_d).
    #[must_use]
    pub fn lambdas(&self) -> &[C] {
        &self.lambdas
    }

    /// The generator m (the first row; C order).
    #[must_use]
    pub fn generator(&self) -> &[C] {
        &self.m
    }

    /// The eigenvalues μ as an (n_1, …, n_d) array in C order, 1-D's mode order along each
    /// level (type docs); accurate to a few ε·log₂N relative to max|μ| for every λ.
    #[must_use]
    pub fn eigenvalues(&self) -> &[C] {
        &self.mu
    }

    /// Which levels the products diagonalise by their scaled DFT (true) rather than pad
    /// (false); see the type docs.
    #[must_use]
    pub fn scaled_levels(&self) -> Vec<bool> {
        self.kernel.levels().iter().map(Level::is_scaled).collect()
    }

    /// Whether m and every λ_l are real (then the real-data products apply).
    #[must_use]
    pub fn is_real(&self) -> bool {
        self.real
    }

    /// The entry Φ[j, k] for flat indices j, k (< N).
    pub(crate) fn entry(&self, j: usize, k: usize) -> C {
        let mut rj = j;
        let mut rk = k;
        let mut flat = 0;
        let mut stride = 1;
        let mut f = C::new(1.0, 0.0);
        for l in (0..self.shape.len()).rev() {
            let n = self.shape[l];
            let (jl, kl) = (rj % n, rk % n);
            rj /= n;
            rk /= n;
            flat += ((kl + n - jl) % n) * stride;
            stride *= n;
            if kl < jl {
                f *= self.lambdas[l];
            }
        }
        self.m[flat] * f
    }

    /// The dense N×N matrix, or [`Error::TooLarge`] when its N² entries cannot be allocated
    /// (checked before anything is).
    pub fn try_to_dense(&self) -> Result<DMatrix<C>> {
        let n = self.n();
        crate::alloc::check_dense(n)?;
        Ok(DMatrix::from_fn(n, n, |j, k| self.entry(j, k)))
    }

    /// The scratch (complex entries) [`apply_with_scratch`](Self::apply_with_scratch) needs
    /// for every [`Op`] on vectors of the field S: for real x (S = f64) also 2N for the
    /// complex copies of x and y.
    #[must_use]
    pub fn scratch_len<S: Scalar>(&self) -> usize {
        self.kernel.scratch_len_for::<S>()
    }

    /// Φx, Φᵀx or Φᴴx (`op`) on complex or real vectors (S = [`Complex64`] or f64),
    /// allocating the result; x holds one vector of length N or several back to back (each
    /// mapped). Real x needs a real operator ([`is_real`](Self::is_real)); there
    /// [`Op::Adjoint`] is [`Op::Transpose`], and the product runs on the complex kernel (the
    /// complex products' accuracy).
    ///
    /// Errors: [`Error::InvalidArgument`] for real x on an operator that is not real,
    /// [`Error::BatchShape`] when x's length is not a positive multiple of N,
    /// [`Error::NonFinite`] with the index for NaN/∞ in x, [`Error::TooLarge`] when the
    /// result or the scratch cannot be allocated.
    pub fn apply<S: Scalar>(&self, x: &[S], op: Op) -> Result<Vec<S>> {
        let mut y = try_filled("the product", "", x.len(), S::ZERO)?;
        self.apply_into(x, &mut y, op)?;
        Ok(y)
    }

    /// As [`apply`](Self::apply) into `y` (of x's length), allocating the scratch; on error
    /// y is unspecified. Errors: as [`apply`](Self::apply), and [`Error::LengthMismatch`]
    /// when y's length is not x's.
    pub fn apply_into<S: Scalar>(&self, x: &[S], y: &mut [S], op: Op) -> Result<()> {
        let mut s = try_filled(
            "the product's scratch",
            "",
            self.scratch_len::<S>(),
            C::new(0.0, 0.0),
        )?;
        self.apply_with_scratch(x, y, &mut s, op)
    }

    /// As [`apply_into`](Self::apply_into) with caller-provided scratch of length ≥
    /// [`scratch_len::<S>`](Self::scratch_len) (allocates nothing). Errors: as
    /// [`apply_into`](Self::apply_into), and [`Error::LengthMismatch`] for short scratch.
    pub fn apply_with_scratch<S: Scalar>(
        &self,
        x: &[S],
        y: &mut [S],
        scratch: &mut [C],
        op: Op,
    ) -> Result<()> {
        self.kernel.apply_field(
            x,
            y,
            scratch,
            op,
            self.real,
            "a real multilevel operator (real generator and real lambdas)",
        )
    }
}

/// μ = F_d(2^−s·m ⊙ Π_l γ_l^{k_l})·2^s for the scaled generator `ms` = 2^−s·m.
fn eigenvalues(ms: &[C], shape: &[usize], lambdas: &[C], s: i32) -> Result<Vec<C>> {
    let n = ms.len();
    let g: Vec<Vec<C>> = shape
        .iter()
        .zip(lambdas)
        .map(|(&nl, &l)| root_powers(l, nl, 1.0))
        .collect();
    let mut buf = try_filled("the eigenvalues", "", n, C::new(0.0, 0.0))?;
    for_each_index(shape, |flat, k| {
        let mut v = ms[flat];
        for (l, &kl) in k.iter().enumerate() {
            v *= g[l][kl];
        }
        buf[flat] = v;
    });
    super::fftn::Axes::new(shape).transform_once(&mut buf, true)?;
    if s != 0 {
        buf.iter_mut().for_each(|z| *z = scalbn_c(*z, s));
    }
    Ok(buf)
}
