//! Spectral products y = S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x)): two unnormalised DFTs of length L
//! in opposite directions around a multiplier w, with optional geometric scalings
//! S_in(n) = ρ_in^n and S_out(n) = ρ_out^n. Every FFT kernel of [`crate::operator`] is one or
//! two of these: Φ = D·C·D⁻¹ with ρ = γ^{∓1}; the circulant and skew-circulant parts of the
//! split; the zero-padded Toeplitz convolution, where x is shorter than L and y is truncated.
//! So the products Φx, Φᵀx, Φᴴx and every kernel share one implementation of the passes.
//!
//! The passes around the two rustfft plans are fused: S_in and the check of ‖x‖² into
//! the copy-in, w into one multiply, S_out into the copy-out (or the accumulation); all are
//! vectorised with AVX2/FMA, or AVX-512 where the CPU has it (see [`crate::pointwise`]). The
//! split kernel's two products share their input pass ([`SpectralProduct::apply_sum`]): one
//! read of x writes both the circulant part's copy and the skew part's S_in ⊙ x (at N = 2^16
//! the robust product went from 2.53× to 2.46× the rustfft pair, criterion, one run each).
//!
//! Four implementations, chosen once per length:
//!
//! * **radix-4** ([`Crt4`], L a power of two from [`CRT_MIN`] with a scaling, from
//!   [`crt_unscaled_min`] without): four products of length L/4 on tfhe-fft's unordered pairs,
//!   with the scalings and one radix-4 butterfly stage of each FFT fused into the input and
//!   output passes (see [`super::crt`]);
//! * **direct, unordered** (other powers of two ≥ [`unordered_min`](super::unordered_min)):
//!   tfhe-fft's unordered pair, whose forward transform leaves the spectrum permuted and whose
//!   inverse reads it back, with w stored permuted ([`Pair::Unordered`]). It skips the
//!   reordering an FFT in natural order needs, and its pair takes 0.68–0.91× rustfft's from
//!   2^9 to 2^20 on AVX2 and 0.64–0.87× from 2^6 to 2^8 on AVX-512 (see
//!   [`unordered_min_for`](super::unordered_min_for)), so it replaced the other two forms for
//!   powers of two (at 2^20 the λ = 1 product went from 1.06× to 0.81–0.82× the rustfft
//!   pair; criterion, one full run and one partial run);
//! * **direct, ordered**: rustfft plans of length L;
//! * **factored** ([`FourStep`]), for other L ≥ [`FACTOR_MIN`]: the four-step (Bailey)
//!   factorisation of each DFT into length-R and length-C rustfft transforms (L = R·C), with
//!   the transpose left out, because a product never needs the spectrum in natural order.

use super::crt::{crt_unscaled_min, Crt4, CRT_MIN};
use super::{plan, unordered, Unordered};
use crate::pointwise as pw;
use crate::spectrum;
use num_complex::Complex64 as C;
use rustfft::{Fft, FftDirection};
use std::f64::consts::PI;
use std::sync::Arc;

/// Smallest length for which products use the factored (four-step) form, if L is not a
/// power of two (powers of two take the unordered pair or the radix-4 form). The figures below
/// were measured on powers of two, before they moved to the unordered pair; the one
/// non-power-of-two length measured is 200704 (below), which the threshold still serves
/// (without AVX-512; see `operator::convolution_len_for`).
/// Measured on the
/// 2-core EPYC, both forms and a bare rustfft pair timed in one run of a standalone harness
/// (λ = 1 / λ = −1, ratio to the pair): at L = 2^16 the
/// two forms cost the same (1.14×/1.23× against 1.14×/1.26×), at 2^18 the factored one wins
/// (1.06×/1.14× against 1.12×/1.20×) and at 2^20 more so (1.05×/1.12× against 1.13×/1.22×):
/// its transforms stay in L1 while a length-L FFT streams through L3 or DRAM. (The operator's
/// criterion bench, separate run: 1.09×/1.17× at 2^20.) At 2^17, once the factored form's
/// scalings were vectorised, it won too (criterion, two runs each: λ = −1 3057–3078 µs against
/// 3300–3368 µs direct, λ = 1 2924–3065 against 3094–3161 µs; the zero-padded convolution of
/// N = 100003, length 200704, 5466–5504 against 5592–5633 µs); at 2^16 it still did not
/// (λ = 1 1315 against 1260 µs, λ = −1 1375 against 1364–1392 µs).
///
/// Splitting the algebra by the Chinese remainder theorem into four products of length L/4
/// (now [`Crt4`]) was first measured at 2^16 with rustfft, and not kept: the four
/// quarter-length pairs with their w passes took 1139 µs against 1175 µs for one full-length
/// pair, and the whole prototype 1.25–1.29× the pair against 1.25–1.28× for the operator's
/// λ = −1 product (standalone harness, one run). With tfhe-fft's unordered plans the quarter
/// pairs gain more (see [`CRT_MIN`]).
pub(crate) const FACTOR_MIN: usize = 1 << 17;

/// [`FACTOR_MIN`] for the two products of the split kernel ([`SpectralProduct::new_summed`]).
/// Measured at 2^17 (criterion, two runs each): factored, the products Φx with λ = ±1 took
/// 2910–3084 µs against 3038–3307 µs direct, but the split kernel 6524–6672 µs against
/// 6353–6546 µs, since the direct form reads x once for both products and the factored one
/// twice.
pub(crate) const SUM_FACTOR_MIN: usize = 1 << 18;

/// Columns per tile in the factored form's column passes, and the padding of the tile rows
/// (a row stride that is a multiple of 4 KiB would map a tile's rows to the same cache sets).
/// Measured at L = 2^16 for one tile round trip: 8 columns 131 µs, 16: 107 µs, 32: 98 µs
/// (64: 88 µs in a later harness, against 91 µs for 32); without the padding 32 columns take
/// 678 µs. In the product (criterion, two runs each, λ = −1): at L = 2^20 16 columns took
/// 41.3–41.8 ms, 32: 37.3–38.5 ms, 64: 36.1–36.5 ms; at 2^18 64 columns 7387–7395 µs against
/// 7531–7643 µs for 32; λ = 1 and the split kernel the same within the run-to-run spread.
/// 128 columns gained nothing more (2^20: 36.2–36.3 ms against 35.4–36.4 ms for 64; 2^18:
/// 7386–7459 µs against 7291–7294 µs).
const TILE: usize = 64;
const PAD: usize = 4;

/// Largest length for which a [`Scaling`] is one full table (it stays in L1/L2). Measured on
/// the 2-core EPYC: in isolation a pass with a full table at L = 2^16 is faster than with
/// two-level tables (62 against 92 µs, both interleaved; the split two-level table of
/// [`pw::Geometric`] takes 69 µs), but inside the λ = −1 product it was not (1.46 against
/// 1.44 ms: the extra tables compete with the FFT's data for L3), and from 2^18 on, where the
/// pass streams from DRAM, the two-level tables win in isolation too (371 against 445 µs).
const FULL_TABLE_MAX: usize = 4096;

/// A scaling s_k = γ^{σ·k} (k < N, σ = ±1, γ = λ^{1/N} the principal root, λ ≠ 0): D or D⁻¹.
/// Every entry is formed directly from ln|λ| and arg λ ([`spectrum::root_power_polar`], a
/// relative error of a few ε, no accumulation). The entries are kept as one table for
/// N ≤ [`FULL_TABLE_MAX`], and beyond as two-level tables s_k = hi[k / B]·lo[k mod B] (B a
/// power of two near √N, O(√N) memory) so that no N-long table is streamed from memory; both
/// are a [`pw::Geometric`] (one block or many).
#[derive(Clone)]
pub(crate) struct Scaling {
    ln_abs: f64,
    arg: f64,
    n: usize,
    sign: f64,
    table: pw::Geometric,
}

impl Scaling {
    /// s_k = γ^{sign·k} for the principal root γ of `lambda` (≠ 0) of order `n`.
    pub(crate) fn new(lambda: C, n: usize, sign: f64) -> Self {
        debug_assert!(lambda != C::new(0.0, 0.0));
        // One block (a full table) up to FULL_TABLE_MAX; beyond, 2048 ≤ B ≈ √N.
        let block = if n <= FULL_TABLE_MAX {
            n.next_power_of_two().max(4)
        } else {
            ((n as f64).sqrt() as usize).next_power_of_two().max(2048)
        };
        let (ln_abs, arg) = (lambda.norm().ln(), lambda.arg());
        let at = |m| from_log_polar(spectrum::root_power_polar(ln_abs, arg, n, sign, m));
        let lo: Vec<C> = (0..block).map(at).collect();
        let hi = (0..n.div_ceil(block)).map(|a| at(a * block)).collect();
        Self {
            ln_abs,
            arg,
            n,
            sign,
            table: pw::Geometric::new(hi, &lo),
        }
    }

    /// s_m in polar form (ln|s_m|, arg s_m).
    pub(super) fn polar(&self, m: usize) -> (f64, f64) {
        spectrum::root_power_polar(self.ln_abs, self.arg, self.n, self.sign, m)
    }

    /// s_m, formed directly.
    pub(super) fn at(&self, m: usize) -> C {
        from_log_polar(self.polar(m))
    }

    /// dst = s ⊙ src; Σ|src_k|².
    fn mul_to(&self, dst: &mut [C], src: &[C]) -> f64 {
        pw::tw_mul_to(dst, src, &self.table)
    }

    /// y = s ⊙ y.
    fn mul_assign(&self, y: &mut [C]) {
        pw::tw_mul_assign(y, &self.table)
    }

    /// y += s ⊙ t.
    fn mul_add(&self, y: &mut [C], t: &[C]) {
        pw::tw_mul_add(y, t, &self.table)
    }

    /// copy = src and dst = s ⊙ src in one pass; Σ|src_k|².
    fn copy_and_mul_to(&self, copy: &mut [C], dst: &mut [C], src: &[C]) -> f64 {
        pw::copy_and_tw_mul_to(copy, dst, src, &self.table)
    }
}

/// Where a product's result goes.
pub(crate) enum Dest<'a> {
    /// Into the work buffer itself (length L).
    Work,
    /// y = result[..y.len()].
    Store(&'a mut [C]),
    /// y += result[..y.len()].
    Add(&'a mut [C]),
}

/// e^{l + ia} from (l, a).
fn from_log_polar((l, a): (f64, f64)) -> C {
    C::from_polar(l.exp(), a)
}

/// One spectral product of length L (see the module docs).
#[derive(Clone)]
pub(crate) struct SpectralProduct {
    len: usize,
    imp: Impl,
}

#[derive(Clone)]
enum Impl {
    Direct(Direct),
    Factored(Box<FourStep>),
    Radix4(Box<Crt4>),
}

/// The direct form: two FFTs of length L around the w pass.
#[derive(Clone)]
struct Direct {
    /// w in the order of `ffts`' spectrum.
    w: Vec<C>,
    pre: Option<Box<Scaling>>,
    post: Option<Box<Scaling>>,
    ffts: Pair,
}

/// The two FFTs of a [`Direct`] product.
#[derive(Clone)]
enum Pair {
    /// rustfft plans in directions σ (`first`) and τ, spectrum in natural order.
    Ordered {
        first: Arc<dyn Fft<f64>>,
        second: Arc<dyn Fft<f64>>,
    },
    /// A tfhe-fft unordered plan (L a power of two ≥
    /// [`unordered_min`](super::unordered_min)): always the forward transform first, spectrum
    /// in the plan's permuted order; for σ = + this is F₊((Rw) ⊙ F₋x) with w reversed (see
    /// [`Unordered::spectrum_order`]).
    Unordered(Arc<Unordered>),
}

impl Pair {
    /// The pair for length `len` with F_σ in direction `first`, and w rearranged into the
    /// order of its spectrum.
    /// `u` is [`unordered`]`(len)`, looked up once by the caller.
    fn new(w: Vec<C>, first: FftDirection, u: Option<Arc<Unordered>>) -> (Self, Vec<C>) {
        let len = w.len();
        match u {
            Some(u) => {
                let wp = u.spectrum_order(first, |k| w[k]).collect();
                (Pair::Unordered(u), wp)
            }
            None => (
                Pair::Ordered {
                    first: plan(len, first),
                    second: plan(len, first.opposite_direction()),
                },
                w,
            ),
        }
    }

    fn scratch_len(&self) -> usize {
        match self {
            Pair::Ordered { first, second } => first
                .get_inplace_scratch_len()
                .max(second.get_inplace_scratch_len()),
            Pair::Unordered(u) => u.scratch_len(),
        }
    }

    /// work = F_τ(w ⊙ F_σ work).
    fn transform(&self, work: &mut [C], w: &[C], scratch: &mut [C]) {
        match self {
            Pair::Ordered { first, second } => {
                first.process_with_scratch(work, scratch);
                pw::mul_assign(work, w);
                second.process_with_scratch(work, scratch);
            }
            Pair::Unordered(u) => {
                u.fwd(work, scratch);
                pw::mul_assign(work, w);
                u.inv(work, scratch);
            }
        }
    }
}

impl SpectralProduct {
    /// y = S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x)) with F_σ in direction `first`, F_τ the other one
    /// (both unnormalised: fold 1/L into w), w in the natural order of F_σ's output.
    pub(crate) fn new(
        w: Vec<C>,
        first: FftDirection,
        pre: Option<Scaling>,
        post: Option<Scaling>,
    ) -> Self {
        Self::build(w, first, pre, post, FACTOR_MIN)
    }

    /// As [`new`](Self::new), for the two products of an [`apply_sum`](Self::apply_sum): they
    /// take the factored form only from [`SUM_FACTOR_MIN`], because only the direct form
    /// shares their input pass.
    pub(crate) fn new_summed(
        w: Vec<C>,
        first: FftDirection,
        pre: Option<Scaling>,
        post: Option<Scaling>,
    ) -> Self {
        Self::build(w, first, pre, post, SUM_FACTOR_MIN)
    }

    fn build(
        w: Vec<C>,
        first: FftDirection,
        pre: Option<Scaling>,
        post: Option<Scaling>,
        factor_min: usize,
    ) -> Self {
        let len = w.len();
        let crt_min = if pre.is_some() || post.is_some() {
            CRT_MIN
        } else {
            crt_unscaled_min()
        };
        let crt = (len >= crt_min)
            .then(|| Crt4::new(&w, first, pre.as_ref(), post.as_ref()))
            .flatten();
        if let Some(c) = crt {
            let imp = Impl::Radix4(Box::new(c));
            return Self { len, imp };
        }
        let u = unordered(len);
        let imp = match FourStep::factor(len) {
            Some(r) if len >= factor_min && u.is_none() => {
                Impl::Factored(Box::new(FourStep::new(r, &w, first, pre, post)))
            }
            _ => {
                let (ffts, w) = Pair::new(w, first, u);
                Impl::Direct(Direct {
                    w,
                    pre: pre.map(Box::new),
                    post: post.map(Box::new),
                    ffts,
                })
            }
        };
        Self { len, imp }
    }

    /// Length of the scratch [`apply`](Self::apply) needs.
    pub(crate) fn scratch_len(&self) -> usize {
        match &self.imp {
            Impl::Direct(d) => d.ffts.scratch_len(),
            Impl::Factored(f) => f.scratch_len(),
            Impl::Radix4(c) => c.scratch_len(),
        }
    }

    /// Whether the factored form is used.
    #[cfg(test)]
    pub(crate) fn is_factored(&self) -> bool {
        matches!(self.imp, Impl::Factored(_))
    }

    /// Whether the radix-4 form is used.
    #[cfg(test)]
    pub(crate) fn is_radix4(&self) -> bool {
        matches!(self.imp, Impl::Radix4(_))
    }

    /// Whether the direct form with an unordered pair is used.
    #[cfg(test)]
    pub(crate) fn is_unordered(&self) -> bool {
        matches!(
            self.imp,
            Impl::Direct(Direct {
                ffts: Pair::Unordered(_),
                ..
            })
        )
    }

    /// The product of `x` (length ≤ L, zero-padded) into `work` (length L) and then `dest`
    /// (length ≤ L for `Store`/`Add`). Returns a squared norm q of the input, accumulated
    /// alongside a pass the product makes anyway: ‖x‖² (the direct form, from its input
    /// pass) or ‖S_in ⊙ x‖² (the factored and radix-4 forms, from the spectrum's squared norm
    /// L·‖S_in ⊙ x‖² in their w pass, by Parseval). So q lies within the factors
    /// min|S_in|², max|S_in|² of ‖x‖², and it is ∞ or NaN when some x_k is non-finite.
    pub(crate) fn apply(&self, x: &[C], work: &mut [C], dest: Dest<'_>, scratch: &mut [C]) -> f64 {
        assert!(x.len() <= self.len && work.len() == self.len);
        match &self.imp {
            Impl::Factored(f) => f.apply(x, work, dest, scratch),
            Impl::Radix4(c) => c.apply(x, work, dest, scratch),
            Impl::Direct(d) => {
                let nx = x.len();
                let q = match &d.pre {
                    Some(s) => s.mul_to(&mut work[..nx], x),
                    None => pw::copy_to(&mut work[..nx], x),
                };
                work[nx..].fill(C::new(0.0, 0.0));
                d.transform(work, dest, scratch);
                q
            }
        }
    }

    /// y = a(x) + b(x) for two products of length N = x.len() = y.len() = t.len(), where `a`
    /// has no input scaling (the split kernel's circulant part and skew part): with the
    /// direct form, x is read once, by one pass that writes x into y and S_in ⊙ x into t.
    /// Returns `a`'s squared norm of x ([`apply`](Self::apply); ‖x‖², a has no scaling).
    pub(crate) fn apply_sum(
        a: &Self,
        b: &Self,
        x: &[C],
        y: &mut [C],
        t: &mut [C],
        scratch: &mut [C],
    ) -> f64 {
        let n = x.len();
        assert!(a.len == n && b.len == n && y.len() == n && t.len() == n);
        match (&a.imp, &b.imp) {
            (
                Impl::Direct(da @ Direct { pre: None, .. }),
                Impl::Direct(db @ Direct { pre: Some(s), .. }),
            ) => {
                let q = s.copy_and_mul_to(y, t, x);
                da.transform(y, Dest::Work, scratch);
                db.transform(t, Dest::Add(y), scratch);
                q
            }
            _ => {
                let q = a.apply(x, y, Dest::Work, scratch);
                b.apply(x, t, Dest::Add(y), scratch);
                q
            }
        }
    }
}

impl Direct {
    /// Everything after the input pass: `work` holds S_in ⊙ x, zero-padded.
    fn transform(&self, work: &mut [C], dest: Dest<'_>, scratch: &mut [C]) {
        self.ffts.transform(work, &self.w, scratch);
        match (dest, &self.post) {
            (Dest::Work, Some(s)) => s.mul_assign(work),
            (Dest::Work, None) => {}
            (Dest::Store(y), Some(s)) => {
                let ny = y.len();
                s.mul_to(y, &work[..ny]);
            }
            (Dest::Store(y), None) => {
                let ny = y.len();
                y.copy_from_slice(&work[..ny]);
            }
            (Dest::Add(y), Some(s)) => {
                let ny = y.len();
                s.mul_add(y, &work[..ny]);
            }
            (Dest::Add(y), None) => {
                let ny = y.len();
                y.iter_mut().zip(&work[..ny]).for_each(|(y, t)| *y += t);
            }
        }
    }
}

/// The factored form of a spectral product of length L = R·C.
///
/// Write n = C·n1 + n2 and k = k1 + R·k2 (n1, k1 < R; n2, k2 < C). With ω = e^{σ2πi/L},
///
/// ```text
/// ω^{nk} = e^{σ2πi n1k1/R} · ω^{n2k1} · e^{σ2πi n2k2/C}        (the L-th power terms drop)
/// ```
///
/// so F_σx is: length-R transforms down each column n2 (n1 → k1), the twiddle ω^{n2k1}, and
/// length-C transforms along each row k1 (n2 → k2); the result X(k1 + R·k2) sits at row k1,
/// column k2, i.e. transposed. The classic algorithm would now transpose; a product does not:
/// w is stored in the same layout, w'(k1·C + k2) = w(k1 + R·k2), and F_τ, which by the same
/// identity is row transforms (k2 → n2), the twiddle ω^{−n2k1}, and column transforms
/// (k1 → n1), reads that layout and ends in natural order. The scalings fold in too:
/// ρ^n = ρ^{C·n1}·ρ^{n2}, and ρ^{n2} is constant down a column, so it commutes with the
/// column transforms and joins the twiddle; ρ^{C·n1} is applied as a column is read (S_in)
/// or written (S_out). A product is then three passes over the data:
///
/// 1. tiles of [`TILE`] columns of x: scale by ρ_in^{C·n1} (vectorised, as each row of x is
///    written into a column of the tile), length-R transforms, store;
/// 2. each row k1 (in L1): twiddle ω^{n2k1}ρ_in^{n2}, length-C transform, w', length-C
///    transform back, twiddle ω^{−n2k1}ρ_out^{n2};
/// 3. tiles of columns: length-R transforms back, scale by ρ_out^{C·n1}, store y.
///
/// The twiddles of row k1 are the geometric sequence r^{n2}, r = ω^{k1}ρ, kept as per-row
/// two-level tables (r^{aB} and r^b, each entry formed directly from its exact angle
/// 2π·(k1·m mod L)/L), O(R·√C) memory in all. All butterflies are rustfft's.
#[derive(Clone)]
pub(crate) struct FourStep {
    r: usize,
    c: usize,
    /// [σ, τ] plans of length R (columns) and C (rows).
    col: [Arc<dyn Fft<f64>>; 2],
    row: [Arc<dyn Fft<f64>>; 2],
    /// w in the transposed layout.
    w: Vec<C>,
    /// ρ_in^{C·n1} and ρ_out^{C·n1}, n1 < R (None: ρ = 1).
    pre: Option<Vec<C>>,
    post: Option<Vec<C>>,
    /// Row twiddles r^{n2} of row k1, [σ side, τ side].
    tw: [Vec<pw::Geometric>; 2],
}

impl FourStep {
    /// The column length R: the largest divisor of L with R ≤ √L, if it is at least 16.
    fn factor(len: usize) -> Option<usize> {
        let mut r = (len as f64).sqrt() as usize;
        while r * r > len {
            r -= 1;
        }
        while r >= 16 {
            if len.is_multiple_of(r) {
                return Some(r);
            }
            r -= 1;
        }
        None
    }

    fn new(
        r: usize,
        w: &[C],
        first: FftDirection,
        pre: Option<Scaling>,
        post: Option<Scaling>,
    ) -> Self {
        let len = w.len();
        let c = len / r;
        let dirs = [first, first.opposite_direction()];
        let sign = |d: FftDirection| match d {
            FftDirection::Forward => -1.0,
            FftDirection::Inverse => 1.0,
        };
        let mut wp = vec![C::new(0.0, 0.0); len];
        for k1 in 0..r {
            for k2 in 0..c {
                wp[k1 * c + k2] = w[k1 + r * k2];
            }
        }
        let block = ((c as f64).sqrt() as usize).next_power_of_two().max(4);
        let nb = c.div_ceil(block);
        let mut tw = [Vec::with_capacity(r), Vec::with_capacity(r)];
        for (side, s) in [&pre, &post].into_iter().enumerate() {
            let sg = sign(dirs[side]);
            for k1 in 0..r {
                // r^m = ω^{k1·m}ρ^m = |ρ^m|·e^{i(±2π(k1·m mod L)/L + arg ρ^m)}
                let entry = |m: usize| {
                    let turns = ((k1 * m) % len) as f64 / len as f64;
                    let (l, a) = s.as_ref().map_or((0.0, 0.0), |s| s.polar(m));
                    C::from_polar(l.exp(), sg * 2.0 * PI * turns + a)
                };
                let lo: Vec<C> = (0..block).map(entry).collect();
                tw[side].push(pw::Geometric::new(
                    (0..nb).map(|a| entry(a * block)).collect(),
                    &lo,
                ));
            }
        }
        let column =
            |s: &Option<Scaling>| s.as_ref().map(|s| (0..r).map(|n1| s.at(c * n1)).collect());
        Self {
            r,
            c,
            col: dirs.map(|d| plan(r, d)),
            row: dirs.map(|d| plan(c, d)),
            w: wp,
            pre: column(&pre),
            post: column(&post),
            tw,
        }
    }

    fn scratch_len(&self) -> usize {
        let fft = self
            .col
            .iter()
            .chain(&self.row)
            .map(|p| p.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        (self.r + PAD) * TILE + fft
    }

    /// See [`SpectralProduct::apply`]. The squared norm is the spectrum's, taken in the w pass
    /// of pass 2 (in L1), divided by L. A non-finite x_k reaches every row after pass 1 (the
    /// column transforms spread it down its column, and ±∞/NaN never turn finite under + and
    /// ×), so it makes the sum non-finite.
    fn apply(&self, x: &[C], work: &mut [C], dest: Dest<'_>, scratch: &mut [C]) -> f64 {
        let (r, c, ld) = (self.r, self.c, self.r + PAD);
        assert!(work.len() == r * c && x.len() <= r * c && scratch.len() >= self.scratch_len());
        let (buf, fs) = scratch.split_at_mut(ld * TILE);
        let nx = x.len();

        // 1. Column tiles of x (zero beyond nx), scaled by ρ_in^{C·n1}, transformed.
        for c0 in (0..c).step_by(TILE) {
            let t = TILE.min(c - c0);
            for n1 in 0..r {
                let base = n1 * c + c0;
                let src = &x[base.min(nx)..(base + t).min(nx)];
                let p = self.pre.as_ref().map(|p| p[n1]);
                pw::to_strided(&mut buf[n1..], ld, src, p);
                (src.len()..t).for_each(|j| buf[j * ld + n1] = C::new(0.0, 0.0));
            }
            for j in 0..t {
                self.col[0].process_with_scratch(&mut buf[j * ld..j * ld + r], fs);
            }
            for k1 in 0..r {
                let row = &mut work[k1 * c + c0..k1 * c + c0 + t];
                pw::from_strided(row, &buf[k1..], ld, None, false);
            }
        }

        // 2. Rows: twiddle, transform, w', transform back, twiddle.
        let mut q = 0.0;
        for k1 in 0..r {
            let row = &mut work[k1 * c..(k1 + 1) * c];
            pw::tw_mul_assign(row, &self.tw[0][k1]);
            self.row[0].process_with_scratch(row, fs);
            q += pw::mul_assign(row, &self.w[k1 * c..(k1 + 1) * c]);
            self.row[1].process_with_scratch(row, fs);
            pw::tw_mul_assign(row, &self.tw[1][k1]);
        }

        // 3. Column tiles transformed back, scaled by ρ_out^{C·n1}, stored.
        let add = matches!(dest, Dest::Add(_));
        let ny = match &dest {
            Dest::Work => r * c,
            Dest::Store(y) | Dest::Add(y) => y.len(),
        };
        let mut dest = dest;
        for c0 in (0..c).step_by(TILE) {
            let t = TILE.min(c - c0);
            for k1 in 0..r {
                pw::to_strided(
                    &mut buf[k1..],
                    ld,
                    &work[k1 * c + c0..k1 * c + c0 + t],
                    None,
                );
            }
            for j in 0..t {
                self.col[1].process_with_scratch(&mut buf[j * ld..j * ld + r], fs);
            }
            for n1 in 0..r {
                let base = n1 * c + c0;
                if base >= ny {
                    break;
                }
                let m = t.min(ny - base);
                let out: &mut [C] = match &mut dest {
                    Dest::Work => &mut work[base..base + m],
                    Dest::Store(y) | Dest::Add(y) => &mut y[base..base + m],
                };
                let p = self.post.as_ref().map(|p| p[n1]);
                pw::from_strided(out, &buf[n1..], ld, p, add);
            }
        }
        q / (r * c) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::super::unordered_min;
    use super::*;
    use std::f64::consts::PI;

    /// (ln|ρ|, arg ρ) of ρ = γ^{sign}, γ = λ^{1/len} the principal root (ρ = 1 for no λ).
    fn geometric(lam: Option<C>, len: usize, sign: f64) -> (f64, f64) {
        lam.map_or((0.0, 0.0), |l| {
            (
                sign * l.norm().ln() / len as f64,
                sign * l.arg() / len as f64,
            )
        })
    }

    /// y = S_out ⊙ F_τ(w ⊙ F_σ(S_in ⊙ x)) by O(L²) sums.
    fn reference(
        x: &[C],
        w: &[C],
        first: FftDirection,
        pre: (f64, f64),
        post: (f64, f64),
    ) -> Vec<C> {
        let len = w.len();
        let s = |d: FftDirection| {
            if d == FftDirection::Forward {
                -1.0
            } else {
                1.0
            }
        };
        let dft = |v: &[C], sg: f64| -> Vec<C> {
            (0..len)
                .map(|k| {
                    v.iter()
                        .enumerate()
                        .map(|(n, z)| {
                            z * C::from_polar(
                                1.0,
                                sg * 2.0 * PI * ((n * k) % len) as f64 / len as f64,
                            )
                        })
                        .sum()
                })
                .collect()
        };
        let geo = |(l, a): (f64, f64), n: usize| C::from_polar((n as f64 * l).exp(), n as f64 * a);
        let xin: Vec<C> = (0..len)
            .map(|n| x.get(n).copied().unwrap_or_default() * geo(pre, n))
            .collect();
        let mid: Vec<C> = dft(&xin, s(first))
            .iter()
            .zip(w)
            .map(|(a, b)| a * b)
            .collect();
        dft(&mid, -s(first))
            .iter()
            .enumerate()
            .map(|(n, z)| z * geo(post, n))
            .collect()
    }

    fn vec(len: usize, seed: f64) -> Vec<C> {
        (0..len)
            .map(|k| {
                C::new(
                    (seed * k as f64 + 0.3).sin(),
                    (seed * 1.7 * k as f64 - 0.2).cos(),
                )
            })
            .collect()
    }

    fn rel(a: &[C], b: &[C]) -> f64 {
        let d: f64 = a.iter().zip(b).map(|(a, b)| (a - b).norm_sqr()).sum();
        let n: f64 = b.iter().map(|b| b.norm_sqr()).sum();
        (d / n).sqrt()
    }

    /// A product under test: x, work, destination, scratch → its squared norm of x.
    type Apply<'a> = Box<dyn Fn(&[C], &mut [C], Dest<'_>, &mut [C]) -> f64 + 'a>;

    /// One product form against the O(L²) sums, for both directions, without scalings and
    /// with D⁻¹ / D for λ = 1.5e^{0.7i} (κ(D) = 1.5), into every destination (Work only when
    /// x is not zero-padded). `build(w, first, pre, post)` returns the product and its scratch
    /// length. Tolerance 1e-13: the FFT error is a few ε·log₂L and the sums add ε·√L
    /// (L ≤ 4096 here).
    fn check_against_sums(
        len: usize,
        nx: usize,
        ny: usize,
        build: impl Fn(&[C], FftDirection, Option<Scaling>, Option<Scaling>) -> (Apply<'static>, usize),
    ) {
        let w = vec(len, 0.37);
        let x = vec(nx, 1.3);
        for first in [FftDirection::Forward, FftDirection::Inverse] {
            for lam in [None, Some(C::from_polar(1.5, 0.7))] {
                let scal = |sign: f64| lam.map(|l| Scaling::new(l, len, sign));
                let (pre, post) = (geometric(lam, len, -1.0), geometric(lam, len, 1.0));
                let want = reference(&x, &w, first, pre, post);
                let (apply, scratch_len) = build(&w, first, scal(-1.0), scal(1.0));
                let mut s = vec![C::default(); scratch_len];
                let mut work = vec![C::default(); len];
                let mut y = vec![C::new(1.0, -1.0); ny];
                // The squared norm: ‖x‖² (direct form) or ‖S_in ⊙ x‖², within
                // |S_in|² ∈ [1/2.25, 2.25] (|ρ| = 1.5^{1/L}, L ≥ 32: within 1.5^{±2}) of it.
                let q = apply(&x, &mut work, Dest::Store(&mut y), &mut s);
                let xx: f64 = x.iter().map(|z| z.norm_sqr()).sum();
                assert!(
                    q >= xx / 2.25 && q <= xx * 2.25,
                    "L={len}: {q} against {xx}"
                );
                let e = rel(&y, &want[..ny]);
                assert!(e < 1e-13, "store L={len} {first:?} {pre:?}: {e:e}");
                let mut z = y.clone();
                apply(&x, &mut work, Dest::Add(&mut z), &mut s);
                let twice: Vec<C> = want[..ny].iter().map(|v| v * 2.0).collect();
                assert!(rel(&z, &twice) < 1e-13, "add L={len} {first:?} {pre:?}");
                if nx == len {
                    apply(&x, &mut work, Dest::Work, &mut s);
                    assert!(rel(&work, &want) < 1e-13, "work L={len} {first:?} {pre:?}");
                }
            }
        }
    }

    /// The direct form, with rustfft's pair (L = 32, 90, and 64 without AVX-512) and tfhe-fft's
    /// unordered pair (L = 512, 1024, and 64 with AVX-512), with zero padding and truncation.
    #[test]
    fn direct_matches_the_sums() {
        for &(len, nx, ny) in &[
            (32, 32, 32),
            (64, 64, 64),
            (90, 50, 45),
            (512, 512, 512),
            (1024, 1000, 700),
        ] {
            check_against_sums(len, nx, ny, |w, first, pre, post| {
                let p = SpectralProduct::new(w.to_vec(), first, pre, post);
                assert!(!p.is_factored());
                assert_eq!(
                    p.is_unordered(),
                    len.is_power_of_two() && len >= unordered_min()
                );
                let sl = p.scratch_len();
                (Box::new(move |x, work, d, s| p.apply(x, work, d, s)), sl)
            });
        }
    }

    /// The factored form, for square and oblong factorisations (and a last tile narrower than
    /// TILE), with zero padding and truncation.
    #[test]
    fn factored_matches_the_sums() {
        for &(len, nx, ny) in &[
            (256, 256, 256),
            (288, 200, 150),
            (1024, 1024, 1024),
            (1200, 1199, 600),
        ] {
            let r = FourStep::factor(len).unwrap();
            check_against_sums(len, nx, ny, |w, first, pre, post| {
                let f = FourStep::new(r, w, first, pre, post);
                let sl = f.scratch_len();
                (Box::new(move |x, work, d, s| f.apply(x, work, d, s)), sl)
            });
        }
    }

    /// The radix-4 form at the smallest length it has on every CPU (L/4 = 512) and above, with
    /// zero padding and truncation (which go through its in-place passes).
    #[test]
    fn radix4_matches_the_sums() {
        for &(len, nx, ny) in &[(2048, 2048, 2048), (2048, 1500, 1999), (4096, 4096, 3000)] {
            check_against_sums(len, nx, ny, |w, first, pre, post| {
                let c = Crt4::new(w, first, pre.as_ref(), post.as_ref()).unwrap();
                let sl = c.scratch_len();
                (Box::new(move |x, work, d, s| c.apply(x, work, d, s)), sl)
            });
        }
    }

    /// Which form a power of two takes: radix-4 from CRT_MIN with a scaling, from
    /// crt_unscaled_min() without, the unordered pair below.
    #[test]
    fn radix4_thresholds() {
        let s = |len| Some(Scaling::new(C::new(-1.0, 0.0), len, -1.0));
        let p = |len, pre| SpectralProduct::new(vec(len, 0.1), FftDirection::Inverse, pre, None);
        assert!(p(CRT_MIN, s(CRT_MIN)).is_radix4());
        assert!(p(CRT_MIN / 2, s(CRT_MIN / 2)).is_unordered());
        let u = crt_unscaled_min();
        assert!(u == 1 << 16 || u == 1 << 17);
        assert!(p(u, None).is_radix4());
        assert!(p(u / 2, None).is_unordered());
    }

    #[test]
    fn factor_picks_the_largest_divisor_below_the_root() {
        assert_eq!(FourStep::factor(1 << 16), Some(256));
        assert_eq!(FourStep::factor(1 << 17), Some(256));
        assert_eq!(FourStep::factor(1200), Some(30));
        assert_eq!(FourStep::factor(2 * 4099), None);
        // Powers of two never take the factored form (see radix4_thresholds); other smooth
        // lengths take it from FACTOR_MIN (SUM_FACTOR_MIN).
        let p = |len| SpectralProduct::new(vec(len, 0.1), FftDirection::Forward, None, None);
        assert!(!p(FACTOR_MIN).is_factored() && !p(SUM_FACTOR_MIN).is_factored());
        assert!(p(3 << 16).is_factored());
        assert!(!p(3 << 15).is_factored() && !p(3 << 15).is_unordered());
        let q = |len| SpectralProduct::new_summed(vec(len, 0.1), FftDirection::Forward, None, None);
        assert!(q(5 << 16).is_factored());
        assert!(!q(3 << 16).is_factored());
    }

    /// A non-finite x_k is flagged wherever it sits (first, middle, last tile; padding).
    #[test]
    fn factored_flags_non_finite_input() {
        let len = 1200;
        let f = FourStep::new(30, &vec(len, 0.2), FftDirection::Inverse, None, None);
        let mut s = vec![C::default(); f.scratch_len()];
        let mut work = vec![C::default(); len];
        for at in [0, 777, 1198] {
            for bad in [f64::INFINITY, f64::NAN] {
                let mut x = vec(1199, 0.5);
                x[at] = C::new(0.0, bad);
                let q = f.apply(&x, &mut work, Dest::Work, &mut s);
                assert!(!q.is_finite(), "{at} {bad}");
            }
        }
    }
}
