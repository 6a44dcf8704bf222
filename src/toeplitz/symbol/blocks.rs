//! The finest grid cut into blocks of bounded length, and the twiddles that add their
//! FFTs with their phases (the module docs of `symbol`, "Blocks: bounded memory").

use super::{coarsest, BLOCK, C, LEVELS};

/// The shape of the block decomposition: the finest grid's M points (periodic index
/// i = 0…M−1, θ = 2πi/M) are P blocks of L points, block p holding i = qP + p.
pub(super) struct Blocks {
    /// Points of the finest grid.
    pub(super) m: usize,
    /// Points per block.
    pub(super) len: usize,
    /// Blocks.
    pub(super) count: usize,
}

impl Blocks {
    pub(super) fn new(n: usize) -> Self {
        let m0 = coarsest(n);
        let len = m0.min(BLOCK.max(n.next_power_of_two()));
        let m = m0 << LEVELS;
        Blocks {
            m,
            len,
            count: m / len,
        }
    }

    /// The blocks new at level l (level 0: p ≡ 0 mod 2^LEVELS; level l ≥ 1: p an odd
    /// multiple of 2^(LEVELS − l)), each followed by its mirror P − p (θ → −θ maps block p
    /// onto block P − p, so evenness is checked pair by pair).
    pub(super) fn level(&self, l: usize) -> Vec<usize> {
        let (first, stride) = if l == 0 {
            (0, 1 << LEVELS)
        } else {
            (1 << (LEVELS - l), 2 << (LEVELS - l))
        };
        let mut out = Vec::new();
        let mut p = first;
        while p <= self.count / 2 {
            out.push(p);
            if p != 0 && 2 * p != self.count {
                out.push(self.count - p);
            }
            p += stride;
        }
        out
    }

    /// The symmetric-grid index j (θ_j = 2π(j − M/2)/M) of block p's point q; for block 0
    /// the extra point −π (j = 0) follows its L points, θ = ±π being their average.
    pub(super) fn indices(&self, p: usize, out: &mut Vec<usize>) {
        let half = self.m / 2;
        out.extend((0..self.len).map(|q| {
            let i = q * self.count + p;
            if i == half {
                self.m
            } else {
                (i + half) % self.m
            }
        }));
        if p == 0 {
            out.push(0);
        }
    }
}

/// e^{−2πi·m/M} for a power of two M from two tables of √M entries (one product: an error
/// of a few ε, whatever m).
pub(super) struct Twiddles {
    pub(super) shift: u32,
    pub(super) lo: Vec<C>,
    pub(super) hi: Vec<C>,
}

impl Twiddles {
    pub(super) fn new(m: usize) -> Self {
        let bits = m.trailing_zeros();
        let shift = bits / 2;
        let w = |k: usize| C::from_polar(1.0, -2.0 * std::f64::consts::PI * (k as f64 / m as f64));
        Twiddles {
            shift,
            lo: (0..1usize << shift).map(w).collect(),
            hi: (0..1usize << (bits - shift))
                .map(|k| w(k << shift))
                .collect(),
        }
    }

    pub(super) fn get(&self, k: usize) -> C {
        self.hi[k >> self.shift] * self.lo[k & ((1 << self.shift) - 1)]
    }
}
