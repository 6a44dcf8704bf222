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

mod cyclic;

use super::choice::{convolution_len, Method, Op};
use crate::alloc::try_filled;
use crate::error::Result;
use crate::fft::is_smooth;
use crate::fft::real::{as_real, RealScale};
use cyclic::{RealCyclic, RealNega};
use num_complex::Complex64;

type C = Complex64;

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
pub(crate) fn copy_in(x: &[f64], w: &mut [f64], scale: Option<&RealScale>) -> f64 {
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
