//! Real-data products: Φx, Φᵀx for a real operator (real first row and real λ) and real x,
//! with real FFTs ([`realfft`], and rustfft of half the length for skew-circulants), the
//! result real.
//!
//! # Kernels
//! The operator's [`Method`] is kept (so the accuracy argument of each complex kernel holds
//! here too); each has a real form:
//!
//! * [`Method::Direct`]: the O(N²) sum in real arithmetic.
//! * [`Method::Diagonal`], λ > 0: γ = λ^(1/N) is real, D = diag(γ^k) real, and
//!   Φ = D·Circ(c)·D⁻¹ with the real circulant c_k = m_k γ^k: a cyclic convolution of length N
//!   (one real FFT each way, realfft).
//! * [`Method::Diagonal`], λ < 0, N even: with r = |λ|^(1/N) and D_r = diag(r^k),
//!   Φ = D_r·Skew(s)·D_r⁻¹ with the real skew-circulant s_k = m_k r^k: a negacyclic
//!   convolution, which the odd frequencies e^{−iπ(2q+1)/N} diagonalise. For real data of even
//!   length those are one complex FFT of length N/2: with z_p = (x_p − i·x_{p+N/2})·e^{−iπp/N},
//!   FFT_{N/2}(z)_p = X_{2p} = Σ_k x_k e^{−iπk(2p+1)/N}, and the other half is its conjugate
//!   (X_{N−1−q} = conj(X_q)); the inverse undoes the same map (y_p = Re v_p,
//!   y_{p+N/2} = −Im v_p).
//! * [`Method::Convolution`], 7-smooth even N: Φ = Circ(a) + Skew(b) with the complex kernel's
//!   real parts a, b (nothing amplified), the two products above without D.
//! * Every other case (the zero-padded convolution of N not 7-smooth, and odd N where the
//!   complex kernel is the diagonal one for λ < 0 or the split): the whole Toeplitz symbol as
//!   one real cyclic convolution of the complex kernel's length L (with its corner
//!   correction for an aliased power of two), whose accuracy does not depend on λ.
//!
//! Each convolution's multiplier is the real FFT of its kernel (h with y = h ⊛ x: h_0 = c_0,
//! h_i = c_{N−i} for a row-convention circulant c; g_0 = s_0, g_i = −s_{N−i} for a
//! skew-circulant s), divided by the length, computed once from the (scaled) first row.
//!
//! # Accuracy and range
//! As the complex products (module docs of [`crate::operator`]): the same kernel choice, D_r
//! real with κ(D_r) = κ(D) ≤ 100 where it is used, unitary twiddles otherwise; the kernel is
//! built from 2^−exp·Φ and inputs outside [2^−400, 2^400) are rescaled, caught by the squared
//! norm of the (scaled) input accumulated in the copy-in pass ([`super::range`]).

use super::choice::{choose_method, preflight};
use super::choice::{convolution_len, Method, Op};
use super::circulant::{reciprocal, row_of_column, Circulant};
use crate::alloc::try_filled;
use crate::error::{Error, Result};
use crate::fft::{is_smooth, real_plans, RealPlans};
use num_complex::Complex64;

type C = Complex64;

const ZERO: C = C::new(0.0, 0.0);

/// A real cyclic convolution y = h ⊛ x of length L by realfft (one forward and one inverse
/// real FFT around the multiplier rfft(h)/L).
#[derive(Clone)]
pub(crate) struct RealConv {
    len: usize,
    plans: RealPlans,
    /// rfft(h)/L: L/2 + 1 entries.
    w: Vec<C>,
    fwd_scratch: usize,
    inv_scratch: usize,
}

impl RealConv {
    /// The convolution with kernel `h` (consumed as the FFT's input).
    fn new(mut h: Vec<f64>) -> Result<Self> {
        let len = h.len();
        let plans = real_plans(len);
        let fwd_scratch = plans.fwd.get_scratch_len();
        let inv_scratch = plans.inv.get_scratch_len();
        let mut w = try_filled("the real convolution kernel", "", len / 2 + 1, ZERO)?;
        let mut s = try_filled("the real FFT's scratch", "", fwd_scratch, ZERO)?;
        let r = plans.fwd.process_with_scratch(&mut h, &mut w, &mut s);
        debug_assert!(r.is_ok(), "{r:?}");
        let lf = len as f64;
        w.iter_mut().for_each(|z| *z /= lf);
        Ok(Self {
            len,
            plans,
            w,
            fwd_scratch,
            inv_scratch,
        })
    }

    /// Complex scratch besides the real work buffer: the half spectrum and the FFTs' scratch.
    fn scratch_len(&self) -> usize {
        self.len / 2 + 1 + self.fwd_scratch.max(self.inv_scratch)
    }

    /// out = h ⊛ work, both of length L; `work` is destroyed.
    fn apply(&self, work: &mut [f64], out: &mut [f64], s: &mut [C]) {
        let spec = self.forward(work, s);
        let (spec, fs) = spec;
        let r = self
            .plans
            .inv
            .process_with_scratch(spec, out, &mut fs[..self.inv_scratch]);
        debug_assert!(r.is_ok(), "{r:?}");
    }

    /// The half spectrum of `work` times w (in the front of `s`), and the rest of `s`.
    fn forward<'s>(&self, work: &mut [f64], s: &'s mut [C]) -> (&'s mut [C], &'s mut [C]) {
        let h = self.len / 2 + 1;
        let (spec, fs) = s.split_at_mut(h);
        let r = self
            .plans
            .fwd
            .process_with_scratch(work, spec, &mut fs[..self.fwd_scratch]);
        debug_assert!(r.is_ok(), "{r:?}");
        spec.iter_mut().zip(&self.w).for_each(|(a, b)| *a *= b);
        // The inverse reads X_0 (and X_{L/2} for even L) as real, which they are but for
        // the rounding of a non-finite input (caught afterwards).
        spec[0].im = 0.0;
        if self.len.is_multiple_of(2) {
            spec[h - 1].im = 0.0;
        }
        (spec, fs)
    }
}

/// A real negacyclic convolution y = g ⊛₋ x of even length N (y(z) = g(z)·x(z) mod z^N + 1),
/// as the complex product mod z^{N/2} − i of the packed X_p = x_p + i·x_{p+N/2} (module
/// docs): the column-convention i-circulant Ψ(G, i) of size N/2 with G_p = g_p + i·g_{p+N/2},
/// an operator of the crate (κ(D) = 1, so its diagonal kernel and its tuned forms apply).
#[derive(Clone)]
pub(crate) struct RealNega {
    half: usize,
    op: Box<Circulant>,
}

impl RealNega {
    fn new(g: &[f64]) -> Result<Self> {
        let half = g.len() / 2;
        let mut packed = try_filled("the packed kernel", "", half, ZERO)?;
        for (p, z) in packed.iter_mut().enumerate() {
            *z = C::new(g[p], g[p + half]);
        }
        // The column-convention i-circulant is the row-convention (1/i)-circulant with the
        // first row of `row_of_column` (as `LambdaCirculant::from_first_column`).
        let i = C::new(0.0, 1.0);
        let inv = reciprocal(i);
        let row = row_of_column(&packed, i)?;
        let method = choose_method(half, inv);
        preflight(half, method)?;
        let (op, _) = Circulant::new(&row, inv, method)?;
        Ok(Self {
            half,
            op: Box::new(op),
        })
    }

    /// Complex scratch: the packed input and output.
    fn scratch_len(&self) -> usize {
        2 * self.half
    }

    /// py = Ψ·px on the packed input px_p = x_p + i·x_{p+N/2} (its output packed alike);
    /// a non-finite input leaves a non-finite output (the caller reports it).
    fn apply_packed(&self, px: &[C], py: &mut [C]) -> Result<()> {
        match self.op.batch().run(px, py, Op::Plain) {
            // The outer product reports it, with x's own index.
            Err(Error::NonFinite { .. }) => {
                py.fill(C::new(f64::NAN, 0.0));
                Ok(())
            }
            r => r,
        }
    }

    /// y (= or +=) D·(g ⊛₋ (D⁻¹x)), D = diag(d) when `scale` is (D⁻¹, D), else I; returns
    /// Σ (D⁻¹x)_k², or NaN when x holds a non-finite entry.
    fn apply(
        &self,
        x: &[f64],
        y: &mut [f64],
        add: bool,
        scale: Option<&RealScale>,
        s: &mut [C],
    ) -> Result<f64> {
        let m = self.half;
        let (px, rest) = s.split_at_mut(m);
        let py = &mut rest[..m];
        let (x0, x1) = x.split_at(m);
        let mut q = 0.0;
        match scale {
            None => {
                for ((z, &a), &b) in px.iter_mut().zip(x0).zip(x1) {
                    q += a * a + b * b;
                    *z = C::new(a, b);
                }
            }
            Some(sc) => {
                // D⁻¹ by period m: r^{−p} and r^{−(p+m)} = r^{−p}·r^{−m}.
                let s1 = sc.inv_step[1];
                let mut all = px.iter_mut().zip(x0).zip(x1);
                for (h, lo) in sc.inv_blocks() {
                    for (&l, ((z, &u), &v)) in lo.iter().zip(all.by_ref()) {
                        let i = h * l;
                        let (a, b) = (u * i, v * (i * s1));
                        q += a * a + b * b;
                        *z = C::new(a, b);
                    }
                }
            }
        }
        match self.op.batch().run(px, py, Op::Plain) {
            Ok(()) => {}
            // The outer product reports it, with x's own index.
            Err(Error::NonFinite { .. }) => return Ok(f64::NAN),
            Err(e) => return Err(e),
        }
        let (y0, y1) = y.split_at_mut(m);
        match (scale, add) {
            (None, false) => {
                for ((z, a), b) in py.iter().zip(y0).zip(y1) {
                    *a = z.re;
                    *b = z.im;
                }
            }
            (None, true) => {
                for ((z, a), b) in py.iter().zip(y0).zip(y1) {
                    *a += z.re;
                    *b += z.im;
                }
            }
            (Some(sc), _) => {
                let s1 = sc.fwd_step[1];
                let mut all = py.iter().zip(y0).zip(y1);
                for (h, lo) in sc.fwd_blocks() {
                    for (&l, ((z, y0), y1)) in lo.iter().zip(all.by_ref()) {
                        let d = h * l;
                        let (a, b) = (z.re * d, z.im * (d * s1));
                        if add {
                            *y0 += a;
                            *y1 += b;
                        } else {
                            *y0 = a;
                            *y1 = b;
                        }
                    }
                }
            }
        }
        Ok(q)
    }
}

/// Lengths from which a real cyclic convolution of a length divisible by 4 is split by the
/// Chinese remainder theorem (z^L − 1 = (z^{L/2} − 1)(z^{L/2} + 1)) into a cyclic one of half
/// the length and a negacyclic one ([`RealNega`], on the crate's tuned complex products);
/// below it realfft's transform of the whole length is used.
const CRT_MIN: usize = 4096;

/// A real cyclic convolution y = h ⊛ x of length L.
#[derive(Clone)]
pub(crate) enum RealCyclic {
    /// realfft's transforms of length L.
    Fft(RealConv),
    /// With M = L/2, x⁺ = x_lo + x_hi, x⁻ = x_lo − x_hi: y⁺ = h⁺ ⊛ x⁺ (cyclic, length M),
    /// y⁻ = h⁻ ⊛₋ x⁻ (negacyclic), h^± = (h_lo ± h_hi)/2, and y_lo = y⁺ + y⁻,
    /// y_hi = y⁺ − y⁻ (orthogonal butterflies up to the factor 2: nothing amplified).
    Crt {
        half: Box<RealCyclic>,
        nega: RealNega,
    },
}

impl RealCyclic {
    /// Whether a convolution of length `len` takes the CRT form.
    fn uses_crt(len: usize) -> bool {
        len >= CRT_MIN && len.is_multiple_of(4)
    }

    fn new(h: Vec<f64>) -> Result<Self> {
        let len = h.len();
        if !Self::uses_crt(len) {
            return Ok(RealCyclic::Fft(RealConv::new(h)?));
        }
        let m = len / 2;
        let plus: Vec<f64> = (0..m).map(|p| (h[p] + h[p + m]) * 0.5).collect();
        let minus: Vec<f64> = (0..m).map(|p| (h[p] - h[p + m]) * 0.5).collect();
        Ok(RealCyclic::Crt {
            half: Box::new(RealCyclic::new(plus)?),
            nega: RealNega::new(&minus)?,
        })
    }

    fn len(&self) -> usize {
        match self {
            RealCyclic::Fft(c) => c.len,
            RealCyclic::Crt { nega, .. } => 4 * nega.half,
        }
    }

    /// Complex scratch besides the input (`work`) and output buffers: for the CRT form the
    /// negacyclic part's packed output (L/4 entries) or the half's scratch, whichever is longer.
    fn scratch_len(&self) -> usize {
        match self {
            RealCyclic::Fft(c) => c.scratch_len(),
            RealCyclic::Crt { half, nega } => half.scratch_len().max(nega.half),
        }
    }

    /// out = D·(h ⊛ (D⁻¹x)) with D = diag(`fwd`) and D⁻¹ = diag(`inv`) when given (else
    /// I), `work` (length L) as the buffer; returns Σ (D⁻¹x)_k². The copy-in and D⁻¹ are
    /// fused into the first butterfly of [`RealCyclic::Crt`], D into its last.
    fn apply_from(
        &self,
        x: &[f64],
        scale: Option<&RealScale>,
        work: &mut [f64],
        out: &mut [f64],
        s: &mut [C],
    ) -> Result<f64> {
        let RealCyclic::Crt { half, nega } = self else {
            let q = copy_in(x, work, scale);
            self.apply(work, out, s)?;
            if let Some(sc) = scale {
                let mut all = out.iter_mut();
                for (h, lo) in sc.fwd_blocks() {
                    for (&l, y) in lo.iter().zip(all.by_ref()) {
                        *y *= h * l;
                    }
                }
            }
            return Ok(q);
        };
        let q = nega.half;
        let (lo, _) = work.split_at_mut(2 * q);
        let (o0, o1) = out.split_at_mut(2 * q);
        let px = as_complex(o1);
        let sq = split_in(x, lo, px, q, scale);
        crt_finish(half, nega, lo, o0, o1, s)?;
        join_out(out, &s[..q], q, scale);
        Ok(sq)
    }

    /// out = h ⊛ work, both of length L; `work` is destroyed (a non-finite input gives a
    /// non-finite output, which the caller reports from its own pass over x).
    fn apply(&self, work: &mut [f64], out: &mut [f64], s: &mut [C]) -> Result<()> {
        match self {
            RealCyclic::Fft(c) => {
                c.apply(work, out, s);
                Ok(())
            }
            RealCyclic::Crt { half, nega } => {
                let q = nega.half;
                let (o0, o1) = out.split_at_mut(2 * q);
                let px = as_complex(o1);
                // The input's high half is read before the low half is overwritten in
                // each step, so the butterfly runs in place on `work`.
                split_in_place(work, px, q);
                let (lo, _) = work.split_at_mut(2 * q);
                crt_finish(half, nega, lo, o0, o1, s)?;
                join_out(out, &s[..q], q, None);
                Ok(())
            }
        }
    }
}

/// The four quarters of a slice of length 4q.
fn quarters(v: &[f64], q: usize) -> [&[f64]; 4] {
    let (a, r) = v.split_at(q);
    let (b, r) = r.split_at(q);
    let (c, d) = r.split_at(q);
    [a, b, c, &d[..q]]
}

/// With m = L/2 = 2q: x⁺ = x_lo + x_hi into `lo` (length m) and x⁻ = x_lo − x_hi packed as
/// the negacyclic part's complex input px_p = x⁻_p + i·x⁻_{p+q} (p < q), in one pass over x,
/// with D⁻¹ when `scale` is given (x_{p+jq}·(r^{−p}·r^{−jq})); returns Σ (D⁻¹x)_i².
fn split_in(x: &[f64], lo: &mut [f64], px: &mut [C], q: usize, scale: Option<&RealScale>) -> f64 {
    // Quarters of x: 0 = [0, q), 1 = [q, m), 2 = [m, m + q), 3 = [m + q, L).
    let [x0, x1, x2, x3] = quarters(x, q);
    let (l0, l1) = lo.split_at_mut(q);
    let mut sq = 0.0;
    let mut step = |a: f64, b: f64, c: f64, d: f64, lo0: &mut f64, lo1: &mut f64, z: &mut C| {
        sq += a * a + b * b + c * c + d * d;
        *lo0 = a + b;
        *lo1 = c + d;
        *z = C::new(a - b, c - d);
    };
    let outs = l0.iter_mut().zip(l1.iter_mut()).zip(px[..q].iter_mut());
    let ins = x0.iter().zip(x1).zip(x2).zip(x3);
    match scale {
        None => {
            for (((lo0, lo1), z), (((&a, &c), &b), &d)) in outs.zip(ins) {
                step(a, b, c, d, lo0, lo1, z);
            }
        }
        Some(sc) => {
            let [_, s1, s2, s3] = sc.inv_step;
            // The block's low table first in each zip, so that it ends the block before
            // an element of x is taken.
            let mut both = outs.zip(ins);
            for (h, lo) in sc.inv_blocks() {
                for (&l, (((lo0, lo1), z), (((&a, &c), &b), &d))) in lo.iter().zip(both.by_ref()) {
                    let i = h * l;
                    step(a * i, b * (i * s2), c * (i * s1), d * (i * s3), lo0, lo1, z);
                }
            }
        }
    }
    sq
}

/// [`split_in`] of `work` into its own low half (each step reads its four entries before it
/// writes the low ones) and px, unscaled.
fn split_in_place(work: &mut [f64], px: &mut [C], q: usize) {
    let (lo, hi) = work.split_at_mut(2 * q);
    let (l0, l1) = lo.split_at_mut(q);
    let (h0, h1) = hi.split_at(q);
    for ((((a, c), &b), &d), z) in l0
        .iter_mut()
        .zip(l1.iter_mut())
        .zip(h0)
        .zip(&h1[..q])
        .zip(&mut px[..q])
    {
        let (u, v) = (*a, *c);
        *a = u + b;
        *c = v + d;
        *z = C::new(u - b, v - d);
    }
}

/// The two products of the CRT form: y⁺ = h⁺ ⊛ x⁺ from `lo` into `o0` (the half, which may
/// use all of `s`), then the negacyclic part on px (in `o1`) into the front of `s`.
fn crt_finish(
    half: &RealCyclic,
    nega: &RealNega,
    lo: &mut [f64],
    o0: &mut [f64],
    o1: &mut [f64],
    s: &mut [C],
) -> Result<()> {
    half.apply(lo, o0, s)?;
    let px = as_complex(o1);
    nega.apply_packed(px, &mut s[..nega.half])
}

/// out_lo = y⁺ + y⁻, out_hi = y⁺ − y⁻ with y⁺ in out's low half and y⁻ packed in py
/// (y⁻_p = Re py_p, y⁻_{p+q} = Im py_p), with D when `scale` is given
/// (y_{p+jq}·(r^p·r^{jq})).
fn join_out(out: &mut [f64], py: &[C], q: usize, scale: Option<&RealScale>) {
    let (lo, hi) = out.split_at_mut(2 * q);
    let (o0, o1) = lo.split_at_mut(q);
    let (o2, o3) = hi.split_at_mut(q);
    let quads = o0
        .iter_mut()
        .zip(o1.iter_mut())
        .zip(o2.iter_mut())
        .zip(o3.iter_mut());
    match scale {
        None => {
            for ((((a, c), b), d), z) in quads.zip(&py[..q]) {
                let (u, v) = (*a, *c);
                *a = u + z.re;
                *b = u - z.re;
                *c = v + z.im;
                *d = v - z.im;
            }
        }
        Some(sc) => {
            let [_, s1, s2, s3] = sc.fwd_step;
            let mut all = quads.zip(&py[..q]);
            for (h, lo) in sc.fwd_blocks() {
                for (&l, ((((a, c), b), d), z)) in lo.iter().zip(all.by_ref()) {
                    let f = h * l;
                    let (u, v) = (*a, *c);
                    *a = (u + z.re) * f;
                    *b = (u - z.re) * (f * s2);
                    *c = (v + z.im) * (f * s1);
                    *d = (v - z.im) * (f * s3);
                }
            }
        }
    }
}

/// Block length of the two-level tables of [`RealScale`]: a power of two, so the low table
/// (4 KiB) stays in L1 while the passes stream x.
const SCALE_BLOCK: usize = 512;

/// The real scaling D_r = diag(r^k) of the diagonal kernel, r = |λ|^(1/N), and its inverse,
/// by period P: r^i = r^{i mod P}·r^{⌊i/P⌋·P}, and within the period two-level tables
/// r^p = hi\[p / B\]·lo\[p mod B\] (B = [`SCALE_BLOCK`]), so that no N-long table is streamed
/// beside x. The passes that apply D read the parts of x that share i mod P together
/// (P = N/4 for the CRT butterflies, N/2 for the skew-circulant packing, N otherwise).
#[derive(Clone)]
pub(crate) struct RealScale {
    period: usize,
    /// r^p and r^{pB} for p < B and p < ⌈P/B⌉.
    fwd: Table,
    /// r^{−p} and r^{−pB}.
    inv: Table,
    /// r^{jP}, j < parts (≤ 4; 1 beyond).
    fwd_step: [f64; 4],
    /// r^{−jP}.
    inv_step: [f64; 4],
}

/// A two-level table t_p = hi[p / B]·lo[p mod B], p < the period.
#[derive(Clone)]
struct Table {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Table {
    /// The blocks of the period: (hi, lo[..len]) with len = B but for the last.
    fn blocks(&self, period: usize) -> impl Iterator<Item = (f64, &[f64])> {
        self.hi.iter().enumerate().map(move |(k, &h)| {
            let len = SCALE_BLOCK.min(period - k * SCALE_BLOCK);
            (h, &self.lo[..len])
        })
    }

    fn at(&self, p: usize) -> f64 {
        self.hi[p / SCALE_BLOCK] * self.lo[p % SCALE_BLOCK]
    }
}

impl RealScale {
    /// r^{±k} = exp(±k·ln|λ|/N) for the table entries k < B, k = pB and k = jP:
    /// |k·ln|λ|/N| ≤ |ln|λ|| ≤ 2·ln κ(D) ≤ 9.3 where the diagonal kernel is used, so each is
    /// within ~20ε of its value and each product of three within two roundings more (D, D⁻¹
    /// and the kernel use the same products, so that error enters the product only as a
    /// relative perturbation of Φ's entries of a few times that). `parts` ≤ 4 divides N.
    fn new(lambda: f64, n: usize, parts: usize) -> Result<Self> {
        debug_assert!(parts <= 4 && n.is_multiple_of(parts));
        let period = n / parts;
        let l = lambda.abs().ln() / n as f64;
        let pow = |sign: f64, k: usize| (sign * k as f64 * l).exp();
        let table = |sign: f64| -> Result<Table> {
            let mut lo = try_filled("the scaling D", "", SCALE_BLOCK.min(period), 0.0)?;
            lo.iter_mut()
                .enumerate()
                .for_each(|(k, v)| *v = pow(sign, k));
            let mut hi = try_filled("the scaling D", "", period.div_ceil(SCALE_BLOCK), 0.0)?;
            hi.iter_mut()
                .enumerate()
                .for_each(|(k, v)| *v = pow(sign, k * SCALE_BLOCK));
            Ok(Table { lo, hi })
        };
        let step = |sign: f64| -> [f64; 4] {
            std::array::from_fn(|j| {
                if j < parts {
                    pow(sign, j * period)
                } else {
                    1.0
                }
            })
        };
        Ok(Self {
            period,
            fwd: table(1.0)?,
            inv: table(-1.0)?,
            fwd_step: step(1.0),
            inv_step: step(-1.0),
        })
    }

    /// r^i.
    fn fwd_at(&self, i: usize) -> f64 {
        let p = self.period;
        self.fwd.at(i % p) * self.fwd_step[i / p]
    }

    /// The blocks of r^{−p}, p < P.
    fn inv_blocks(&self) -> impl Iterator<Item = (f64, &[f64])> {
        self.inv.blocks(self.period)
    }

    /// The blocks of r^p, p < P.
    fn fwd_blocks(&self) -> impl Iterator<Item = (f64, &[f64])> {
        self.fwd.blocks(self.period)
    }
}

/// The real kernel of a real operator (see the module docs), holding 2^−exp·Φ.
#[derive(Clone)]
pub(crate) enum RealKernel {
    /// The O(N²) sum: t[d + N − 1] = Φ[j, j + d], d ∈ (−N, N).
    Direct(Vec<f64>),
    /// Φ = D·Circ·D⁻¹ (λ > 0; D = I for λ = 1).
    Circ {
        conv: RealCyclic,
        scale: Option<RealScale>,
    },
    /// Φ = D_r·Skew·D_r⁻¹ (λ < 0, N even; D_r = I for λ = −1).
    Skew {
        nega: RealNega,
        scale: Option<RealScale>,
    },
    /// Φ = Circ(a) + Skew(b) (N even).
    Split { circ: RealCyclic, nega: RealNega },
    /// The whole symbol as one cyclic convolution of length L ≥ N, with the corner of an
    /// aliased L (as the complex [`Method::Convolution`] kernel).
    Conv { conv: RealCyclic, corner: Vec<f64> },
}

/// The circulant kernel h of y = Circ(c)x (row convention): h_0 = c_0, h_i = c_{N−i}.
fn circ_kernel(c: &[f64]) -> Result<Vec<f64>> {
    let n = c.len();
    let mut h = try_filled("the circulant kernel", "", n, 0.0)?;
    h[0] = c[0];
    for i in 1..n {
        h[i] = c[n - i];
    }
    Ok(h)
}

/// The negacyclic kernel g of y = Skew(s)x (row convention): g_0 = s_0, g_i = −s_{N−i}.
fn skew_kernel(s: &[f64]) -> Result<Vec<f64>> {
    let mut g = circ_kernel(s)?;
    g[1..].iter_mut().for_each(|v| *v = -*v);
    Ok(g)
}

impl RealKernel {
    /// The kernel for the (scaled) real first row `row` and real λ, where the complex
    /// operator uses `method`.
    pub(crate) fn new(row: &[f64], lambda: f64, method: Method) -> Result<Self> {
        let n = row.len();
        let even = n.is_multiple_of(2);
        Ok(match method {
            Method::Direct => RealKernel::direct(n, |e| row[e], |d| lambda * row[n - d])?,
            Method::Diagonal if lambda > 0.0 || (lambda < 0.0 && even) => {
                let unit = lambda.abs() == 1.0;
                // The period of the tables: the passes that apply D (module docs of RealScale).
                let parts = match (lambda > 0.0, RealCyclic::uses_crt(n)) {
                    (true, true) => 4,
                    (true, false) => 1,
                    (false, _) => 2,
                };
                let scale = if unit {
                    None
                } else {
                    Some(RealScale::new(lambda, n, parts)?)
                };
                let mut c = row.to_vec();
                if let Some(sc) = &scale {
                    c.iter_mut()
                        .enumerate()
                        .for_each(|(i, c)| *c *= sc.fwd_at(i));
                }
                if lambda > 0.0 {
                    RealKernel::Circ {
                        conv: RealCyclic::new(circ_kernel(&c)?)?,
                        scale,
                    }
                } else {
                    RealKernel::Skew {
                        nega: RealNega::new(&skew_kernel(&c)?)?,
                        scale,
                    }
                }
            }
            Method::Convolution if even && is_smooth(n) => {
                // As the complex split kernel: a_k, b_k = (1 ± λ)/2·m_k, a_0 = b_0 = m_0/2.
                let part = |f: f64| -> Vec<f64> {
                    let mut r: Vec<f64> = row.iter().map(|m| m * f).collect();
                    r[0] = row[0] * 0.5;
                    r
                };
                RealKernel::split(&part((1.0 + lambda) * 0.5), &part((1.0 - lambda) * 0.5))?
            }
            _ => RealKernel::conv(n, |e| row[e], |d| lambda * row[n - d])?,
        })
    }

    /// The direct sum of the N×N real Toeplitz matrix with entries `above(e)` at offset
    /// e = k − j ≥ 0 (e < N) and `below(d)` at d = j − k ≥ 1 (d < N).
    pub(crate) fn direct(
        n: usize,
        above: impl Fn(usize) -> f64,
        below: impl Fn(usize) -> f64,
    ) -> Result<Self> {
        let mut t = try_filled("the direct sum's taps", "", 2 * n - 1, 0.0)?;
        for e in 0..n {
            t[e + n - 1] = above(e);
        }
        for d in 1..n {
            t[n - 1 - d] = below(d);
        }
        Ok(RealKernel::Direct(t))
    }

    /// Circ(a) + Skew(b) for the real first rows `a` (circulant) and `b` (skew-circulant) of
    /// one even length N.
    pub(crate) fn split(a: &[f64], b: &[f64]) -> Result<Self> {
        Ok(RealKernel::Split {
            circ: RealCyclic::new(circ_kernel(a)?)?,
            nega: RealNega::new(&skew_kernel(b)?)?,
        })
    }

    /// The whole symbol of the N×N real Toeplitz matrix (entries as [`direct`](Self::direct))
    /// as one cyclic convolution of the complex kernel's length L ≥ N, with the corner of an
    /// aliased L.
    pub(crate) fn conv(
        n: usize,
        above: impl Fn(usize) -> f64,
        below: impl Fn(usize) -> f64,
    ) -> Result<Self> {
        let len = convolution_len(n).max(n);
        let mut h = try_filled("the convolution kernel", "", len, 0.0)?;
        h[0] = above(0);
        // Above first, then below: where they share an index, below wins (the corner
        // corrects the rest, as in the complex kernel).
        for d in 1..n {
            h[len - d] = above(d);
        }
        for (d, v) in h.iter_mut().enumerate().take(n).skip(1) {
            *v = below(d);
        }
        let corner = if len >= 2 * n - 1 {
            Vec::new()
        } else {
            (len + 1 - n..n)
                .map(|d| above(d) - below(len - d))
                .collect()
        };
        Ok(RealKernel::Conv {
            conv: RealCyclic::new(h)?,
            corner,
        })
    }

    /// Complex scratch entries the product of one vector with `op` needs (real buffers are
    /// carved out of it, two reals per entry).
    pub(crate) fn scratch_len_for(&self, n: usize, op: Op) -> usize {
        let reals = |k: usize| k.div_ceil(2);
        let plain = match self {
            RealKernel::Direct(_) => return 0,
            RealKernel::Circ { conv, .. } => reals(n) + conv.scratch_len(),
            RealKernel::Skew { nega, .. } => nega.scratch_len(),
            RealKernel::Split { circ, nega } => {
                reals(n) + circ.scratch_len().max(nega.scratch_len())
            }
            RealKernel::Conv { conv, .. } => 2 * reals(conv.len()) + conv.scratch_len(),
        };
        match op {
            Op::Plain => plain,
            _ => reals(n) + plain,
        }
    }

    /// The product of one vector (x, y of length N) with `op`; returns the squared norm of
    /// the (scaled) input, for `needs_rescale` of `range.rs` (NaN for a non-finite x).
    pub(crate) fn apply(&self, x: &[f64], y: &mut [f64], s: &mut [C], op: Op) -> Result<f64> {
        let n = x.len();
        if let RealKernel::Direct(t) = self {
            return Ok(direct(t, x, y, op != Op::Plain));
        }
        if op == Op::Plain {
            return self.apply_plain(x, y, s);
        }
        // Φᵀ = JΦJ (J the reversal); Φᴴ = Φᵀ for a real Φ.
        let (xr, rest) = s.split_at_mut(n.div_ceil(2));
        let xr = &mut as_real(xr)[..n];
        xr.iter_mut().zip(x.iter().rev()).for_each(|(d, v)| *d = *v);
        let q = self.apply_plain(xr, y, rest)?;
        y.reverse();
        Ok(q)
    }

    fn apply_plain(&self, x: &[f64], y: &mut [f64], s: &mut [C]) -> Result<f64> {
        let n = x.len();
        match self {
            RealKernel::Direct(_) => unreachable!("handled in apply"),
            RealKernel::Circ { conv, scale } => {
                let (w, s) = s.split_at_mut(n.div_ceil(2));
                let w = &mut as_real(w)[..n];
                conv.apply_from(x, scale.as_ref(), w, y, s)
            }
            RealKernel::Skew { nega, scale } => nega.apply(x, y, false, scale.as_ref(), s),
            RealKernel::Split { circ, nega } => {
                let (w, s) = s.split_at_mut(n.div_ceil(2));
                let w = &mut as_real(w)[..n];
                let q = circ.apply_from(x, None, w, y, s)?;
                nega.apply(x, y, true, None, s)?;
                Ok(q)
            }
            RealKernel::Conv { conv, corner } => {
                let len = conv.len();
                let (w, s) = s.split_at_mut(len.div_ceil(2));
                let w = &mut as_real(w)[..len];
                let (o, s) = s.split_at_mut(len.div_ceil(2));
                let o = &mut as_real(o)[..len];
                let q = copy_in(x, &mut w[..n], None);
                w[n..].iter_mut().for_each(|v| *v = 0.0);
                conv.apply(w, o, s)?;
                y.copy_from_slice(&o[..n]);
                let off = len + 1 - n;
                for (j, yj) in y.iter_mut().take(corner.len()).enumerate() {
                    *yj += corner[..corner.len() - j]
                        .iter()
                        .zip(&x[j + off..])
                        .map(|(c, x)| c * x)
                        .sum::<f64>();
                }
                Ok(q)
            }
        }
    }
}

/// w = D⁻¹x (D of period N, or I); returns Σ w_k².
fn copy_in(x: &[f64], w: &mut [f64], scale: Option<&RealScale>) -> f64 {
    let mut q = 0.0;
    match scale {
        None => {
            for (w, &v) in w.iter_mut().zip(x) {
                q += v * v;
                *w = v;
            }
        }
        Some(sc) => {
            let mut all = w.iter_mut().zip(x);
            for (h, lo) in sc.inv_blocks() {
                for (&l, (w, &v)) in lo.iter().zip(all.by_ref()) {
                    let v = v * (h * l);
                    q += v * v;
                    *w = v;
                }
            }
        }
    }
    q
}

/// y = Φx (or Φᵀx) by the O(N²) sum on the taps t[d + N − 1] = Φ[j, j + d]; returns ‖x‖².
fn direct(t: &[f64], x: &[f64], y: &mut [f64], transpose: bool) -> f64 {
    let n = x.len();
    for (j, yj) in y.iter_mut().enumerate() {
        // Φ[j, k] = t[k − j + N − 1]; Φᵀ[j, k] = Φ[k, j] = t[j − k + N − 1].
        *yj = if transpose {
            t[j..j + n]
                .iter()
                .rev()
                .zip(x)
                .map(|(a, b)| a * b)
                .sum::<f64>()
        } else {
            t[n - 1 - j..2 * n - 1 - j]
                .iter()
                .zip(x)
                .map(|(a, b)| a * b)
                .sum::<f64>()
        };
    }
    x.iter().map(|v| v * v).sum()
}

/// The reals of a complex buffer (two per entry).
fn as_real(s: &mut [C]) -> &mut [f64] {
    bytemuck::cast_slice_mut(s)
}

/// A real buffer of even length as complex entries (re, im pairs).
fn as_complex(s: &mut [f64]) -> &mut [C] {
    bytemuck::cast_slice_mut(s)
}
