//! Shared references for the integration tests: a dense nalgebra matrix and an
//! extended-precision (double-double, error-free transformations) direct product.
#![allow(dead_code)]

use lambdacirc::{Complex64, LambdaCirculant};

pub type C = Complex64;

/// Deterministic pseudo-random numbers (SplitMix64) so failures are reproducible.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [−1, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    pub fn complex(&mut self) -> C {
        C::new(self.unit(), self.unit())
    }
    pub fn vec(&mut self, n: usize) -> Vec<C> {
        (0..n).map(|_| self.complex()).collect()
    }
    /// Uniform on the grid 2^−16·ℤ ∩ [−1, 1] in each part: data whose products
    /// [`apply_component_exact`] sums without rounding.
    pub fn grid(&mut self) -> f64 {
        ((self.next_u64() % ((2 << 16) + 1)) as i64 - (1 << 16)) as f64 / GRID
    }
    pub fn grid_vec(&mut self, n: usize) -> Vec<C> {
        (0..n).map(|_| C::new(self.grid(), self.grid())).collect()
    }
}

/// The spacing of [`Rng::grid`]'s values is 1/GRID.
const GRID: f64 = (1u64 << 16) as f64;

/// A double-double real: hi + lo with |lo| ≤ ulp(hi)/2.
#[derive(Clone, Copy, Default)]
pub struct Dd(pub f64, pub f64);

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

impl Dd {
    pub fn add_f(self, b: f64) -> Dd {
        let (s, e) = two_sum(self.0, b);
        let (s, e2) = two_sum(s, e + self.1);
        Dd(s, e2)
    }
    pub fn add_prod(self, a: f64, b: f64) -> Dd {
        let (p, pe) = two_prod(a, b);
        self.add_f(p).add_f(pe)
    }
    pub fn value(self) -> f64 {
        self.0 + self.1
    }
}

/// Σ_k a_k b_k with complex a, b as double-doubles, computed as if in twice the working
/// precision: Ogita, Rump and Oishi's Dot2 (SIAM J. Sci. Comput. 26, 2005, Alg. 5.3), error
/// ≤ ε|s| + γ_n²·Σ|a_k b_k| per real part (ε = 2^−53, γ_n = nε/(1 − nε); ~1e-21 relative
/// even at N = 2^18). Each product's error term (two_prod) and each sum's (two_sum) go to a
/// plain running correction, so the dependent chain per term is one two_sum, not a
/// double-double addition: the reference costs a third of the time.
pub fn dot_dd(a: impl Iterator<Item = C>, b: impl Iterator<Item = C>) -> (Dd, Dd) {
    // [re·re, −im·im, re·im, im·re]: four independent (sum, correction) chains.
    let mut s = [0.0f64; 4];
    let mut c = [0.0f64; 4];
    for (x, y) in a.zip(b) {
        for (l, (u, v)) in [(x.re, y.re), (-x.im, y.im), (x.re, y.im), (x.im, y.re)]
            .into_iter()
            .enumerate()
        {
            let (p, pe) = two_prod(u, v);
            let (t, te) = two_sum(s[l], p);
            s[l] = t;
            c[l] += te + pe;
        }
    }
    let part = |i: usize, j: usize| Dd(s[i], 0.0).add_f(s[j]).add_f(c[i]).add_f(c[j]);
    (part(0, 1), part(2, 3))
}

/// (Φx)_j to about 1e-21 relative accuracy (the bound of `dot_dd`, far inside the 1e-13
/// contract): both partial sums by `dot_dd`, and λ·(lower sum) formed in double-double.
pub fn apply_component_dd(row: &[C], lam: C, x: &[C], j: usize) -> C {
    let n = row.len();
    let (ur, ui) = dot_dd((j..n).map(|k| row[k - j]), (j..n).map(|k| x[k]));
    let (lr, li) = dot_dd((0..j).map(|k| row[n + k - j]), (0..j).map(|k| x[k]));
    // λ·(lr + i li) with each double-double component: (a+ib)(c+id).
    let mul = |d: Dd, s: f64| Dd::default().add_prod(d.0, s).add_prod(d.1, s);
    let re = ur
        .add_f(mul(lr, lam.re).value())
        .add_f(-mul(li, lam.im).value());
    let im = ui
        .add_f(mul(lr, lam.im).value())
        .add_f(mul(li, lam.re).value());
    C::new(re.value(), im.value())
}

/// (Φx)_j for row and x on [`Rng::grid`]'s grid and N ≤ 2^20, rounded once from the exact
/// value: every product of two parts is a multiple of 2^−32 of size ≤ 1, every partial sum a
/// multiple of 2^−32 of size ≤ 2N ≤ 2^21, so all of them are exact in double precision (53
/// bits) in any order; only λ·(lower sum) + (upper sum) is formed in double-double. Five
/// times cheaper than [`apply_component_dd`], for the sampled products at N up to 2^18.
pub fn apply_component_exact(row: &[C], lam: C, x: &[C], j: usize) -> C {
    let n = row.len();
    assert!(n <= 1 << 20, "the exact sums need N ≤ 2^20 (N = {n})");
    let sum = |a: &[C], b: &[C]| -> C {
        debug_assert!(a.iter().chain(b).all(|z| (z.re * GRID).fract() == 0.0
            && (z.im * GRID).fract() == 0.0
            && z.re.abs() <= 1.0
            && z.im.abs() <= 1.0));
        // Exact, so the four chains may run side by side (no order changes a value).
        let (mut rr, mut ii, mut ri, mut ir) = (0.0, 0.0, 0.0, 0.0);
        for (u, v) in a.iter().zip(b) {
            rr += u.re * v.re;
            ii += u.im * v.im;
            ri += u.re * v.im;
            ir += u.im * v.re;
        }
        C::new(rr - ii, ri + ir)
    };
    let upper = sum(&row[..n - j], &x[j..]);
    let lower = sum(&row[n - j..], &x[..j]);
    let re = Dd(upper.re, 0.0)
        .add_prod(lower.re, lam.re)
        .add_prod(-lower.im, lam.im);
    let im = Dd(upper.im, 0.0)
        .add_prod(lower.re, lam.im)
        .add_prod(lower.im, lam.re);
    C::new(re.value(), im.value())
}

/// [`apply_component_exact`] at the given components.
pub fn apply_exact(row: &[C], lam: C, x: &[C], idx: &[usize]) -> Vec<C> {
    idx.iter()
        .map(|&j| apply_component_exact(row, lam, x, j))
        .collect()
}

/// The extended-precision product at the given components (all of them when `idx` is None).
pub fn apply_dd(row: &[C], lam: C, x: &[C], idx: &[usize]) -> Vec<C> {
    idx.iter()
        .map(|&j| apply_component_dd(row, lam, x, j))
        .collect()
}

pub fn norm(v: &[C]) -> f64 {
    v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

/// Normwise relative error ‖got − want‖/‖want‖ on the components `idx` (all when N is
/// small). For sampled components this estimates the full normwise error by scaling the
/// sampled error energy by N/|idx| and comparing with the full ‖want‖.
pub fn rel_err_sampled(got: &[C], want_idx: &[C], idx: &[usize], want_norm: f64) -> f64 {
    let n = got.len() as f64;
    let e: f64 = idx
        .iter()
        .zip(want_idx)
        .map(|(&j, w)| (got[j] - w).norm_sqr())
        .sum();
    (e * n / idx.len() as f64).sqrt() / want_norm
}

pub fn rel_err(got: &[C], want: &[C]) -> f64 {
    let e: f64 = got.iter().zip(want).map(|(a, b)| (a - b).norm_sqr()).sum();
    e.sqrt() / norm(want)
}

/// The dense product as a reference of double precision (error ≤ N·ε‖Φ‖‖x‖).
pub fn dense_apply(op: &LambdaCirculant, x: &[C]) -> Vec<C> {
    let a = op.to_dense();
    let v = nalgebra::DVector::from_column_slice(x);
    (a * v).as_slice().to_vec()
}

/// The λ values every accuracy test sweeps: 0, tiny, huge, negative, unit-modulus, complex.
pub fn lambdas() -> Vec<C> {
    let mut v = vec![
        C::new(0.0, 0.0),
        C::new(1.0, 0.0),
        C::new(-1.0, 0.0),
        C::new(0.0, 1.0),
        C::new(0.0, -1.0),
        C::from_polar(1.0, 0.7),
        C::from_polar(0.5, std::f64::consts::FRAC_PI_4),
        C::new(0.1, 0.0),
        C::new(-3.0, 2.0),
    ];
    for e in [-12, -8, -4, -2, 2, 4, 8, 12] {
        v.push(C::new(10f64.powi(e), 0.0));
        v.push(C::from_polar(10f64.powi(e), 2.0));
        v.push(C::new(-(10f64.powi(e)), 0.0));
    }
    v
}
