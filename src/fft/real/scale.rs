//! The real scaling D_r = diag(r^k) of the diagonal real kernels and its inverse, by
//! two-level tables per period.

use crate::alloc::try_filled;
use crate::error::Result;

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
    pub(crate) fwd_step: [f64; 4],
    /// r^{−jP}.
    pub(crate) inv_step: [f64; 4],
}

/// A two-level table t_p = hi[p / B]·lo[p mod B], p < the period.
#[derive(Clone)]
pub(crate) struct Table {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Table {
    /// The blocks of the period: (hi, lo[..len]) with len = B but for the last.
    pub(crate) fn blocks(&self, period: usize) -> impl Iterator<Item = (f64, &[f64])> {
        self.hi.iter().enumerate().map(move |(k, &h)| {
            let len = SCALE_BLOCK.min(period - k * SCALE_BLOCK);
            (h, &self.lo[..len])
        })
    }

    pub(crate) fn at(&self, p: usize) -> f64 {
        self.hi[p / SCALE_BLOCK] * self.lo[p % SCALE_BLOCK]
    }
}

impl RealScale {
    /// r^{±k} = exp(±k·ln|λ|/N) for the table entries k < B, k = pB and k = jP:
    /// |k·ln|λ|/N| ≤ |ln|λ|| ≤ 2·ln κ(D) ≤ 9.3 where the diagonal kernel is used, so each is
    /// within ~20ε of its value and each product of three within two roundings more (D, D⁻¹
    /// and the kernel use the same products, so that error enters the product only as a
    /// relative perturbation of Φ's entries of a few times that). `parts` ≤ 4 divides N.
    pub(crate) fn new(lambda: f64, n: usize, parts: usize) -> Result<Self> {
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
    pub(crate) fn fwd_at(&self, i: usize) -> f64 {
        let p = self.period;
        self.fwd.at(i % p) * self.fwd_step[i / p]
    }

    /// The blocks of r^{−p}, p < P.
    pub(crate) fn inv_blocks(&self) -> impl Iterator<Item = (f64, &[f64])> {
        self.inv.blocks(self.period)
    }

    /// The blocks of r^p, p < P.
    pub(crate) fn fwd_blocks(&self) -> impl Iterator<Item = (f64, &[f64])> {
        self.fwd.blocks(self.period)
    }
}
