//! The endpoint-corrected trapezoid rule for symbols smooth on [−π, 0] and [0, π] (the
//! module docs of `symbol`, "Kinks at 0 and ±π: the endpoint-corrected rule").

use super::blocks::Twiddles;
use super::{C, LEVELS};
use std::f64::consts::PI;
use std::sync::OnceLock;

/// Below this |θ| the end weights β_j(θ) come from their Taylor series (degree
/// [`DEGREE`]), above it from the closed forms, whose 1/θ⁴ cancels catastrophically near
/// 0 (rounding ~ε·10/θ⁴: 6e-16 at θ = 1.0001). At the switch both are within 1.5e-16 of
/// the exact weights (mpmath), the series' truncation below 1e-17 there.
pub(super) const SERIES_BELOW: f64 = 1.5;

/// Pairs of Taylor coefficients of β_j (even, odd degree): the series has degree
/// [`DEGREE`] = 31.
const PAIRS: usize = 16;

/// The degree of the Taylor series of β_j.
const DEGREE: usize = 2 * PAIRS - 1;

/// A cubic's coefficients of θ⁰…θ³ as (re, im).
type Poly = [(f64, f64); 4];

/// θ⁴·β_j(θ) = Σ_m e^{imθ}·p_{jm}(θ): for each j the pairs (m, p_{jm}'s coefficients of
/// θ⁰…θ³ as (re, im)). β_j is the weight of f_j beyond the trapezoid's for the piecewise
/// cubic interpolant (module docs).
const P: [&[(i32, Poly)]; 4] = [
    &[
        (
            -2,
            [(-0.5, 0.0), (0.0, 0.0), (-1.0 / 12.0, 0.0), (0.0, 0.0)],
        ),
        (-1, [(2.0, 0.0), (0.0, 0.0), (1.0 / 3.0, 0.0), (0.0, 0.0)]),
        (0, [(-4.0, 0.0), (0.0, -2.0), (4.0 / 3.0, 0.0), (0.0, 1.0)]),
        (1, [(2.0, 0.0), (0.0, 0.0), (1.0 / 3.0, 0.0), (0.0, 0.0)]),
        (2, [(0.5, 0.0), (0.0, 0.0), (1.0 / 12.0, 0.0), (0.0, 0.0)]),
    ],
    &[
        (-1, [(-1.0, 0.0), (0.0, 0.0), (-1.0 / 6.0, 0.0), (0.0, 0.0)]),
        (0, [(7.0, 0.0), (0.0, 5.0), (-7.0 / 3.0, 0.0), (0.0, 0.0)]),
        (1, [(-6.0, 0.0), (0.0, 0.0), (-1.0, 0.0), (0.0, 0.0)]),
    ],
    &[
        (0, [(-4.0, 0.0), (0.0, -4.0), (4.0 / 3.0, 0.0), (0.0, 0.0)]),
        (1, [(4.0, 0.0), (0.0, 0.0), (2.0 / 3.0, 0.0), (0.0, 0.0)]),
    ],
    &[
        (0, [(1.0, 0.0), (0.0, 1.0), (-1.0 / 3.0, 0.0), (0.0, 0.0)]),
        (1, [(-1.0, 0.0), (0.0, 0.0), (-1.0 / 6.0, 0.0), (0.0, 0.0)]),
    ],
];

/// The main term's factor W(θ) = ∫ψ(s)e^{iθs} ds of the cubic interpolation kernel ψ:
/// (1 + θ²/6)·(sin(θ/2)/(θ/2))⁴ (= (6 + θ²)(3 − 4cos θ + cos 2θ)/(3θ⁴), written without
/// the cancellation; within 3e-16 of mpmath for |θ| ≤ π).
pub(super) fn main_weight(theta: f64) -> f64 {
    let x = 0.5 * theta;
    let sinc = if x == 0.0 { 1.0 } else { x.sin() / x };
    let s2 = sinc * sinc;
    (1.0 + theta * theta / 6.0) * s2 * s2
}

/// The Taylor coefficients of β_j, degree 0…[`DEGREE`]: the coefficient of θ^{d+4} in
/// Σ_m e^{imθ}p_{jm}(θ), Σ_{m,r} p_{jmr}·(im)^{d+4−r}/(d+4−r)!. Since β_j(−θ) =
/// conj(β_j(θ)), the even ones are real and the odd ones imaginary: kept as real numbers
/// (the real part for even d, the imaginary part for odd d).
fn series() -> &'static [[f64; DEGREE + 1]; 4] {
    static TABLE: OnceLock<[[f64; DEGREE + 1]; 4]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = [[0.0; DEGREE + 1]; 4];
        for (j, terms) in P.iter().enumerate() {
            for (d, c) in t[j].iter_mut().enumerate() {
                let mut sum = C::new(0.0, 0.0);
                for &(m, p) in terms.iter() {
                    for (r, &(re, im)) in p.iter().enumerate() {
                        let q = d + 4 - r;
                        // (im)^q / q!, term by term.
                        let mut x = C::new(1.0, 0.0);
                        for i in 1..=q {
                            x *= C::new(0.0, f64::from(m) / i as f64);
                        }
                        sum += C::new(re, im) * x;
                    }
                }
                *c = if d % 2 == 0 { sum.re } else { sum.im };
            }
        }
        t
    })
}

/// β_j(θ), j = 0…3: the weight of f_j (f_0 at the end of a piece, f_j j steps inside)
/// beyond the trapezoid's in ∫ I(s)e^{iθs} ds over a piece of unit steps, I the piecewise
/// cubic interpolant (cubic through the four nearest nodes, one-sided in the end
/// interval): that integral is W(θ)·Σ'_j f_j e^{ijθ} + Σ_{j<4} β_j(θ)f_j + the same at the
/// other end (module docs). β_j(−θ) = conj(β_j(θ)).
/// (The rule itself uses them folded with the samples: `Folded`.)
#[cfg(test)]
pub(super) fn end_weights(theta: f64) -> [C; 4] {
    let mut out = [C::new(0.0, 0.0); 4];
    if theta.abs() < SERIES_BELOW {
        let t2 = theta * theta;
        for (o, c) in out.iter_mut().zip(series()) {
            // β_j = A(θ²) + iθ·B(θ²), A from the even coefficients, B from the odd ones.
            let (mut a, mut b) = (0.0, 0.0);
            for pair in c.chunks_exact(2).rev() {
                a = a * t2 + pair[0];
                b = b * t2 + pair[1];
            }
            *o = C::new(a, theta * b);
        }
        return out;
    }
    let e1 = C::from_polar(1.0, theta);
    let e2 = e1 * e1;
    let powers = [e2.conj(), e1.conj(), C::new(1.0, 0.0), e1, e2];
    let t4 = theta.powi(4);
    for (o, terms) in out.iter_mut().zip(P) {
        let mut s = C::new(0.0, 0.0);
        for &(m, p) in terms {
            let poly = p.iter().rev().fold(C::new(0.0, 0.0), |acc, &(re, im)| {
                acc * theta + C::new(re, im)
            });
            s += powers[(m + 2) as usize] * poly;
        }
        *o = s / t4;
    }
    out
}

/// The samples next to the breakpoints that the corrections read: on the grids of
/// levels 0 and 1, f at 0, ±h, ±2h, ±3h and at ∓π ± jh, j = 0…3 (h the level's step).
pub(super) struct EndSamples {
    /// Points of the finest grid (symmetric indices 0…m).
    m: usize,
    /// (symmetric index, raw sample) as they arrive.
    kept: Vec<(usize, C)>,
}

/// f at the points j steps from the breakpoints on one level's grid, j = 0…3, scaled as
/// the trapezoid sums are.
pub(super) struct LevelEnds {
    /// f(jh).
    zero_right: [C; 4],
    /// f(−jh).
    zero_left: [C; 4],
    /// f(−π + jh).
    minus_pi: [C; 4],
    /// f(π − jh).
    plus_pi: [C; 4],
}

impl EndSamples {
    pub(super) fn new(m: usize) -> Self {
        EndSamples {
            m,
            kept: Vec::new(),
        }
    }

    /// Keeps, of one call's samples, those at the points the corrections of levels 0 and 1
    /// read (multiples of level 1's step within 3 level-0 steps of 0 and ±π; a scan of the
    /// call's indices).
    pub(super) fn record(&mut self, idx: &[usize], values: &[C]) {
        let stride = 1usize << (LEVELS - 1);
        let reach = 3usize << LEVELS;
        let (m, half) = (self.m, self.m / 2);
        for (&i, &v) in idx.iter().zip(values) {
            if i % stride == 0 && (i <= reach || i >= m - reach || i.abs_diff(half) <= reach) {
                self.kept.push((i, v));
            }
        }
    }

    fn get(&self, i: usize) -> C {
        // Every kept index arrives exactly once; a missing one would be a bug in the blocks.
        self.kept
            .iter()
            .find(|(j, _)| *j == i)
            .map_or(C::new(f64::NAN, f64::NAN), |(_, v)| *v)
    }

    /// The samples level l's corrections read, each scaled by `scale` (2^−shift).
    pub(super) fn level(&self, l: usize, scale: impl Fn(C) -> C) -> LevelEnds {
        let step = 1usize << (LEVELS - l);
        let (m, half) = (self.m, self.m / 2);
        let at = |i: usize| scale(self.get(i));
        LevelEnds {
            zero_right: std::array::from_fn(|j| at(half + j * step)),
            zero_left: std::array::from_fn(|j| at(half - j * step)),
            minus_pi: std::array::from_fn(|j| at(j * step)),
            plus_pi: std::array::from_fn(|j| at(m - j * step)),
        }
    }
}

/// The correction Σ_j [β_j(−θ)A_j + β_j(θ)B_j] of one level and one parity of k, the
/// samples folded into the weights' coefficients once (module docs): with A_j = f(jh) +
/// (−1)^k f(−π + jh) and B_j = f(−jh) + (−1)^k f(π − jh), β_j = a_j(θ²) + iθc_j(θ²) gives
/// U(θ²) + iθV(θ²), U = Σ_j a_j(A_j + B_j), V = Σ_j c_j(B_j − A_j) (the series), and the
/// closed forms give θ^{−4}Σ_m e^{imθ}R_m(θ), R_m = Σ_j p_{jm}B_j + conj(p_{j,−m})A_j.
struct Folded {
    u: [C; PAIRS],
    v: [C; PAIRS],
    /// R_m's coefficients of θ⁰…θ³, m = −2…2.
    r: [[C; 4]; 5],
}

impl Folded {
    fn new(a: [C; 4], b: [C; 4]) -> Self {
        let zero = C::new(0.0, 0.0);
        let (mut u, mut v) = ([zero; PAIRS], [zero; PAIRS]);
        for (j, c) in series().iter().enumerate() {
            for (i, pair) in c.chunks_exact(2).enumerate() {
                u[i] += (a[j] + b[j]) * pair[0];
                v[i] += (b[j] - a[j]) * pair[1];
            }
        }
        let mut r = [[zero; 4]; 5];
        for (j, terms) in P.iter().enumerate() {
            for &(m, p) in terms.iter() {
                for (deg, &(re, im)) in p.iter().enumerate() {
                    r[(m + 2) as usize][deg] += C::new(re, im) * b[j];
                    r[(2 - m) as usize][deg] += C::new(re, -im) * a[j];
                }
            }
        }
        Folded { u, v, r }
    }

    /// The correction at θ, e^{iθ} from `phase` (closed forms only).
    fn at(&self, theta: f64, phase: impl FnOnce() -> C) -> C {
        if theta.abs() < SERIES_BELOW {
            let t2 = theta * theta;
            let horner = |c: &[C]| {
                c.iter()
                    .rev()
                    .fold(C::new(0.0, 0.0), |acc, &c| acc * t2 + c)
            };
            return horner(&self.u) + C::new(0.0, theta) * horner(&self.v);
        }
        let e1 = phase();
        let e2 = e1 * e1;
        let powers = [e2.conj(), e1.conj(), C::new(1.0, 0.0), e1, e2];
        let mut s = C::new(0.0, 0.0);
        for (e, r) in powers.iter().zip(&self.r) {
            s += e * r
                .iter()
                .rev()
                .fold(C::new(0.0, 0.0), |acc, &c| acc * theta + c);
        }
        s / theta.powi(4)
    }
}

/// One level's corrections, for even and odd k.
struct LevelRule {
    m_l: usize,
    parity: [Folded; 2],
}

impl LevelRule {
    fn new(e: &LevelEnds, m_l: usize) -> Self {
        let fold = |sign: f64| {
            Folded::new(
                std::array::from_fn(|j| e.zero_right[j] + e.minus_pi[j] * sign),
                std::array::from_fn(|j| e.zero_left[j] + e.plus_pi[j] * sign),
            )
        };
        LevelRule {
            m_l,
            parity: [fold(1.0), fold(-1.0)],
        }
    }

    /// The corrected estimate of t_k on the grid of M = `m_l` intervals (module docs): from
    /// the trapezoid sum R(k), W(kh)·R(k) plus 1/M times Σ_j [β_j(−kh)f(jh) + β_j(kh)f(−jh)]
    /// and (−1)^k·Σ_j [β_j(−kh)f(−π + jh) + β_j(kh)f(π − jh)], h = 2π/M; `tw` the twiddles
    /// of the finest grid (of `finest` points), for e^{iθ}.
    fn corrected(&self, k: i64, trap: C, tw: &Twiddles, finest: usize) -> C {
        let theta = 2.0 * PI * k as f64 / self.m_l as f64;
        let c = self.parity[(k & 1) as usize].at(theta, || {
            // e^{iθ} = conj(e^{−2πi·k(M/M_l)/M}), the index taken mod M.
            let step = (k.unsigned_abs() as usize) * (finest / self.m_l) % finest;
            let w = tw.get(step);
            if k >= 0 {
                w.conj()
            } else {
                w
            }
        });
        trap * main_weight(theta) + c / self.m_l as f64
    }
}

/// The corrected estimates of levels 0 and 1 from their trapezoid sums (`coarse`, `fine`:
/// t_0…t_{n−1}, then t_{−1}…t_{−(n−1)} when complex) and the samples at the breakpoints
/// (scaled by 2^−shift): level 1's estimates and max_k of their difference from level 0's.
pub(super) fn estimates(
    coarse: &[C],
    fine: &[C],
    n: usize,
    m0: usize,
    ends: &EndSamples,
    shift: i32,
    tw: &Twiddles,
) -> crate::error::Result<(Vec<C>, f64)> {
    let scale = |z: C| {
        if shift == 0 {
            z
        } else {
            crate::pow2::scalbn_c(z, -shift)
        }
    };
    let e0 = LevelRule::new(&ends.level(0, scale), m0);
    let e1 = LevelRule::new(&ends.level(1, scale), 2 * m0);
    let mut out = crate::alloc::try_with_capacity("the symbol's quadrature", "", fine.len())?;
    let mut diff2 = 0.0f64;
    for (s, (&c, &f)) in coarse.iter().zip(fine).enumerate() {
        // Slot s < n holds t_s, slot s ≥ n holds t_{−(s−n+1)}.
        let k = if s < n {
            s as i64
        } else {
            -((s - n + 1) as i64)
        };
        let a = e0.corrected(k, c, tw, ends.m);
        let z = e1.corrected(k, f, tw, ends.m);
        // Squares (no hypot per k): the maximum is the same.
        diff2 = diff2.max((z - a).norm_sqr());
        out.push(z);
    }
    Ok((out, diff2.sqrt()))
}

/// The folded corrections equal Σ_j [β_j(−θ)A_j + β_j(θ)B_j] from [`end_weights`] (both
/// branches, both signs of θ; the closed forms' phase a few ε off moves them by ~ε·10/θ⁴).
#[cfg(test)]
pub(super) fn folded_matches_weights() -> f64 {
    let a: [C; 4] = std::array::from_fn(|j| C::new(1.0 + j as f64, 0.5 - j as f64));
    let b: [C; 4] = std::array::from_fn(|j| C::new(-0.3 * j as f64, 2.0 + j as f64));
    let f = Folded::new(a, b);
    let mut worst = 0.0f64;
    for theta in [1e-7, 0.4, -1.2, 1.499, 1.5, 2.3, -3.1] {
        let w = end_weights(theta);
        let direct: C = (0..4).map(|j| w[j].conj() * a[j] + w[j] * b[j]).sum();
        let folded = f.at(theta, || C::from_polar(1.0, theta));
        worst = worst.max((folded - direct).norm());
    }
    worst
}
