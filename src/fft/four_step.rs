//! The four-step form of a spectral product, for long lengths that are not powers of two:
//! the four-step (Bailey) factorisation of each DFT into length-R and length-C rustfft
//! transforms (L = R·C), with the transpose left out, because a product never needs the
//! spectrum in natural order. Its transforms stay in L1 while a length-L FFT streams through
//! L3 or DRAM.

use super::form::{Dest, Form};
use super::parallel::{self, Shared, PARALLEL_MIN};
use super::plans::plan;
use super::scaling::Scaling;
use crate::pointwise::{self, Powers};
use num_complex::Complex64 as C;
use rayon::prelude::*;
use rustfft::{Fft, FftDirection};
use std::f64::consts::PI;
use std::sync::Arc;

/// Columns per tile in the four-step form's column passes, and the padding of the tile rows
/// (a row stride that is a multiple of 4 KiB would map a tile's rows to the same cache sets).
/// Wider tiles make fewer strided passes; beyond 64 columns they gained nothing.
const TILE: usize = 64;
const PAD: usize = 4;

/// Scratch regions of a product from [`PARALLEL_MIN`]: the groups its passes split into (a
/// fixed number, so the scratch length does not depend on the pool).
const REGIONS: usize = 4;

/// The four-step form of a spectral product of length L = R·C.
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
///
/// From [`PARALLEL_MIN`] each pass splits into [`REGIONS`] contiguous groups of tiles (rows
/// in pass 2), each group on the rayon pool with its own region of the scratch (tile buffer
/// and FFT scratch); the tiles write disjoint columns and the rows are disjoint, and the
/// rows' squared norms are kept per row and added in row order, so the result is
/// bit-identical to the serial one (see `super::parallel`).
#[derive(Clone)]
pub(super) struct FourStep {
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
    tw: [Vec<Powers>; 2],
}

impl FourStep {
    /// The column length R: the largest divisor of L with R ≤ √L, if it is at least 16.
    pub(super) fn factor(len: usize) -> Option<usize> {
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

    /// The four-step form with column length `r` (from [`factor`](Self::factor)) of the
    /// product with multiplier `w` (natural order of F_σ's output, F_σ in direction `first`).
    pub(super) fn new(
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
                tw[side].push(Powers::new(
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
}

impl FourStep {
    /// Scratch of one region: a tile buffer and the FFTs' scratch.
    fn region_len(&self) -> usize {
        let fft = self
            .col
            .iter()
            .chain(&self.row)
            .map(|p| p.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        (self.r + PAD) * TILE + fft
    }

    /// Pass 1 for the tiles starting at columns `c0s`: columns of x (zero beyond its end),
    /// scaled by ρ_in^{C·n1}, transformed, into `work` (through `work`, R·C entries; each
    /// tile writes only its own columns).
    fn columns_in(&self, x: &[C], work: Shared<C>, c0s: std::ops::Range<usize>, region: &mut [C]) {
        let (r, c, ld) = (self.r, self.c, self.r + PAD);
        let (buf, fs) = region.split_at_mut(ld * TILE);
        let nx = x.len();
        for c0 in c0s.step_by(TILE) {
            let t = TILE.min(c - c0);
            for n1 in 0..r {
                let base = n1 * c + c0;
                let src = &x[base.min(nx)..(base + t).min(nx)];
                let p = self.pre.as_ref().map(|p| p[n1]);
                pointwise::to_strided(&mut buf[n1..], ld, src, p);
                (src.len()..t).for_each(|j| buf[j * ld + n1] = C::new(0.0, 0.0));
            }
            for j in 0..t {
                self.col[0].process_with_scratch(&mut buf[j * ld..j * ld + r], fs);
            }
            for k1 in 0..r {
                // SAFETY: `work` holds R·C entries; this tile's columns c0..c0 + t of row k1
                // are written by this call only (tiles of concurrent calls are disjoint).
                let row = unsafe { std::slice::from_raw_parts_mut(work.get().add(k1 * c + c0), t) };
                pointwise::from_strided(row, &buf[k1..], ld, None, false);
            }
        }
    }

    /// Pass 2 for rows `k1s` of `work` (their entries only): twiddle, transform, w',
    /// transform back, twiddle; row k1's share of the squared norm into `norms[k1 − start]`.
    fn rows(&self, work: &mut [C], k1s: std::ops::Range<usize>, norms: &mut [f64], fs: &mut [C]) {
        let c = self.c;
        for ((k1, row), q) in k1s.zip(work.chunks_exact_mut(c)).zip(norms) {
            pointwise::mul_powers_assign(row, &self.tw[0][k1]);
            self.row[0].process_with_scratch(row, fs);
            *q = pointwise::mul_assign(row, &self.w[k1 * c..(k1 + 1) * c]);
            self.row[1].process_with_scratch(row, fs);
            pointwise::mul_powers_assign(row, &self.tw[1][k1]);
        }
    }

    /// Pass 3 for the tiles starting at columns `c0s`: columns of `work` transformed back,
    /// scaled by ρ_out^{C·n1}, stored (or added) into the first `ny` entries of `out` (which
    /// may be `work` itself: each tile reads and writes only its own columns).
    fn columns_out(
        &self,
        work: Shared<C>,
        out: Shared<C>,
        ny: usize,
        add: bool,
        c0s: std::ops::Range<usize>,
        region: &mut [C],
    ) {
        let (r, c, ld) = (self.r, self.c, self.r + PAD);
        let (buf, fs) = region.split_at_mut(ld * TILE);
        for c0 in c0s.step_by(TILE) {
            let t = TILE.min(c - c0);
            for k1 in 0..r {
                // SAFETY: as in `columns_in`: this tile's columns of row k1, read before this
                // call writes them (below), by no other call.
                let row = unsafe { std::slice::from_raw_parts(work.get().add(k1 * c + c0), t) };
                pointwise::to_strided(&mut buf[k1..], ld, row, None);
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
                // SAFETY: `out` holds ny entries; base + m ≤ ny, and these are this tile's
                // columns of row n1, written by this call only.
                let y = unsafe { std::slice::from_raw_parts_mut(out.get().add(base), m) };
                let p = self.post.as_ref().map(|p| p[n1]);
                pointwise::from_strided(y, &buf[n1..], ld, p, add);
            }
        }
    }
}

impl Form for FourStep {
    /// One region (tile buffer and FFT scratch); from [`PARALLEL_MIN`], [`REGIONS`] of them
    /// and room for the R squared norms of the rows.
    fn scratch_len(&self) -> usize {
        if self.r * self.c >= PARALLEL_MIN {
            REGIONS * self.region_len() + self.r.div_ceil(2)
        } else {
            self.region_len()
        }
    }

    /// See [`Form::apply`]. The squared norm is the spectrum's, taken in the w pass
    /// of pass 2 (in L1), divided by L. A non-finite x_k reaches every row after pass 1 (the
    /// column transforms spread it down its column, and ±∞/NaN never turn finite under + and
    /// ×), so it makes the sum non-finite.
    fn apply(&self, x: &[C], work: &mut [C], dest: Dest<'_>, scratch: &mut [C]) -> f64 {
        let (r, c) = (self.r, self.c);
        assert!(work.len() == r * c && x.len() <= r * c && scratch.len() >= self.scratch_len());
        let (add, ny) = match &dest {
            Dest::Work => (false, r * c),
            Dest::Store(y) => (false, y.len()),
            Dest::Add(y) => (true, y.len()),
        };
        assert!(ny <= r * c);
        let mut dest = dest;
        let w = Shared(work.as_mut_ptr());
        let out = match &mut dest {
            Dest::Work => w,
            Dest::Store(y) | Dest::Add(y) => Shared(y.as_mut_ptr()),
        };
        if !parallel::splits(r * c) {
            let region = &mut scratch[..self.region_len()];
            self.columns_in(x, w, 0..c, region);
            // SAFETY: as in the split product below.
            let all = unsafe { std::slice::from_raw_parts_mut(w.get(), r * c) };
            let mut q = 0.0;
            let fs = &mut region[(r + PAD) * TILE..];
            for (k1, row) in all.chunks_exact_mut(c).enumerate() {
                let mut qk = [0.0];
                self.rows(row, k1..k1 + 1, &mut qk, fs);
                q += qk[0];
            }
            self.columns_out(w, out, ny, add, 0..c, region);
            return q / (r * c) as f64;
        }
        let len = self.region_len();
        let (regions, norms) = scratch.split_at_mut(REGIONS * len);
        let norms: &mut [f64] = &mut bytemuck::cast_slice_mut(norms)[..r];
        // Groups of whole tiles (columns) and of rows, one per region.
        let tiles = c.div_ceil(TILE);
        let cols = |g: usize| {
            let per = tiles.div_ceil(REGIONS) * TILE;
            (g * per).min(c)..((g + 1) * per).min(c)
        };
        let per_row = r.div_ceil(REGIONS);
        let q = parallel::on_pool(|| {
            regions
                .par_chunks_exact_mut(len)
                .enumerate()
                .for_each(|(g, region)| self.columns_in(x, w, cols(g), region));
            let fs_at = (r + PAD) * TILE;
            // SAFETY: no other reference to `work` is used while `rows` holds this one (the
            // column passes before and after have returned).
            let all = unsafe { std::slice::from_raw_parts_mut(w.get(), r * c) };
            all.par_chunks_mut(per_row * c)
                .zip(norms.par_chunks_mut(per_row))
                .zip(regions.par_chunks_exact_mut(len))
                .enumerate()
                .for_each(|(g, ((rows, qs), region))| {
                    let k0 = g * per_row;
                    self.rows(rows, k0..k0 + qs.len(), qs, &mut region[fs_at..]);
                });
            regions
                .par_chunks_exact_mut(len)
                .enumerate()
                .for_each(|(g, region)| self.columns_out(w, out, ny, add, cols(g), region));
            // In row order whichever threads computed them: the same bits as serially.
            let mut q = 0.0;
            for v in norms.iter() {
                q += v;
            }
            q
        });
        q / (r * c) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::super::reference::{check_against_sums, vec};
    use super::*;

    /// The four-step form, for square and oblong factorisations (and a last tile narrower than
    /// TILE), with zero padding and truncation.
    #[test]
    fn four_step_matches_the_sums() {
        for &(len, nx, ny) in &[
            (256, 256, 256),
            (288, 200, 150),
            (1024, 1024, 1024),
            (1200, 1199, 600),
        ] {
            let r = FourStep::factor(len).unwrap();
            check_against_sums(len, nx, ny, |w, first, pre, post| {
                Box::new(FourStep::new(r, w, first, pre, post))
            });
        }
    }

    #[test]
    fn factor_picks_the_largest_divisor_below_the_root() {
        assert_eq!(FourStep::factor(1 << 16), Some(256));
        assert_eq!(FourStep::factor(1 << 17), Some(256));
        assert_eq!(FourStep::factor(1200), Some(30));
        assert_eq!(FourStep::factor(2 * 4099), None);
    }

    /// A non-finite x_k is flagged wherever it sits (first, middle, last tile; padding).
    #[test]
    fn four_step_flags_non_finite_input() {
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

    /// The split product (groups of tiles and rows on a pool of two threads) against the
    /// serial one (a pool of one): the same bits for every destination, with zero padding,
    /// truncation and both scalings, and the same squared norm.
    #[test]
    fn split_products_are_bit_identical_to_serial() {
        let len = 3 * PARALLEL_MIN;
        let r = FourStep::factor(len).unwrap();
        let (one, two) = (parallel::pool(1), parallel::pool(2));
        let rho = C::from_polar(1.1, 0.4);
        let f = FourStep::new(
            r,
            &vec(len, 0.2),
            FftDirection::Forward,
            Some(Scaling::new(rho, len, -1.0)),
            Some(Scaling::new(rho, len, 1.0)),
        );
        let mut s = vec![C::default(); f.scratch_len()];
        for (nx, ny) in [(len, len), (len - 7, len - 1000)] {
            let x = vec(nx, 0.5);
            let y0 = vec(ny, 1.7);
            let mut run = |pool: &rayon::ThreadPool, dest: usize| {
                let mut work = vec![C::default(); len];
                let mut y = y0.clone();
                let d = match dest {
                    0 => Dest::Work,
                    1 => Dest::Store(&mut y),
                    _ => Dest::Add(&mut y),
                };
                let q = pool.install(|| f.apply(&x, &mut work, d, &mut s));
                (q, work, y)
            };
            for dest in 0..3 {
                let a = run(&one, dest);
                let b = run(&two, dest);
                assert!(a == b, "{nx} {ny} {dest}");
            }
        }
    }
}
