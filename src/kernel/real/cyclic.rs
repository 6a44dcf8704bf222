//! The real cyclic and negacyclic convolutions of the real kernels: the negacyclic one as the
//! complex i-circulant product of half the length on packed data, and the cyclic one by
//! realfft or, from `CRT_MIN`, by its CRT form (a cyclic and a negacyclic half).

use super::copy_in;
use crate::alloc::try_filled;
use crate::error::{Error, Result};
use crate::fft::real::{as_complex, join_out, split_in, split_in_place, RealConv, RealScale};
use crate::kernel::choice::{choose_method, preflight, Op};
use crate::kernel::circulant::{reciprocal, row_of_column, Circulant};
use num_complex::Complex64;

type C = Complex64;

const ZERO: C = C::new(0.0, 0.0);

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
    pub(crate) fn new(g: &[f64]) -> Result<Self> {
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
    pub(crate) fn scratch_len(&self) -> usize {
        2 * self.half
    }

    /// py = Ψ·px on the packed input px_p = x_p + i·x_{p+N/2} (its output packed alike);
    /// a non-finite input leaves a non-finite output (the caller reports it).
    pub(crate) fn apply_packed(&self, px: &[C], py: &mut [C]) -> Result<()> {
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
    pub(crate) fn apply(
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
    pub(crate) fn uses_crt(len: usize) -> bool {
        len >= CRT_MIN && len.is_multiple_of(4)
    }

    pub(crate) fn new(h: Vec<f64>) -> Result<Self> {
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

    pub(crate) fn len(&self) -> usize {
        match self {
            RealCyclic::Fft(c) => c.len,
            RealCyclic::Crt { nega, .. } => 4 * nega.half,
        }
    }

    /// Complex scratch besides the input (`work`) and output buffers: for the CRT form the
    /// negacyclic part's packed output (L/4 entries) or the half's scratch, whichever is longer.
    pub(crate) fn scratch_len(&self) -> usize {
        match self {
            RealCyclic::Fft(c) => c.scratch_len(),
            RealCyclic::Crt { half, nega } => half.scratch_len().max(nega.half),
        }
    }

    /// out = D·(h ⊛ (D⁻¹x)) with D = diag(`fwd`) and D⁻¹ = diag(`inv`) when given (else
    /// I), `work` (length L) as the buffer; returns Σ (D⁻¹x)_k². The copy-in and D⁻¹ are
    /// fused into the first butterfly of [`RealCyclic::Crt`], D into its last.
    pub(crate) fn apply_from(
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
    pub(crate) fn apply(&self, work: &mut [f64], out: &mut [f64], s: &mut [C]) -> Result<()> {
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

/// The two products of the CRT form: y⁺ = h⁺ ⊛ x⁺ from `lo` into `o0` (the half, which may
/// use all of `s`), then the negacyclic part on px (in `o1`) into the front of `s`.
pub(crate) fn crt_finish(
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
