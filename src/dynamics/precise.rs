//! Extended-precision eigenvalue powers for large times.
//!
//! On the modal route P(t) = T·diag(μ^t)·T⁻¹·P(0) the only error amplified by t is that of
//! the eigenvalues themselves: a relative error δ in μ becomes t·δ in μ^t (and t·|μ|·δ in
//! e^{tμ}). A double-precision μ carries δ ≈ 1e-16, so at t = 1e6 the result would be off by
//! ~1e-10 even though the data are exact. For large t the modes that matter (those whose
//! μ^t is within 1e-18 of the largest) are therefore recomputed in double-double arithmetic
//! (~32 digits):
//!
//! 1. γ = λ^(1/N) and the root of unity e^{−2πil/N} are refined by two Newton steps on
//!    z^N = λ and z^N = 1 from their double values (each step doubles the digits);
//! 2. μ_l = m(z_l) by the compensated Horner scheme with z_l = γ·e^{−2πil/N};
//! 3. μ_l^t by binary powering, or e^{tμ_l} = e^{t·Re μ}·cis(t·Im μ mod 2π), the reduction by
//!    2π done in double-double.
//!
//! The result is rounded to double, so P(t) is as accurate as for small t.

use num_complex::Complex64;

type C = Complex64;

#[derive(Clone, Copy, Debug)]
struct Dd(f64, f64);

fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    Dd(s, (a - (s - bb)) + (b - bb))
}

impl Dd {
    fn from(a: f64) -> Dd {
        Dd(a, 0.0)
    }
    fn add(self, b: Dd) -> Dd {
        let s = two_sum(self.0, b.0);
        let t = two_sum(self.1, b.1);
        let s = two_sum(s.0, s.1 + t.0);
        two_sum(s.0, s.1 + t.1)
    }
    fn neg(self) -> Dd {
        Dd(-self.0, -self.1)
    }
    fn mul(self, b: Dd) -> Dd {
        let p = self.0 * b.0;
        let e = self.0.mul_add(b.0, -p);
        two_sum(p, e + (self.0 * b.1 + self.1 * b.0))
    }
    fn div(self, b: Dd) -> Dd {
        let q1 = self.0 / b.0;
        let r = self.add(b.mul(Dd::from(q1)).neg());
        let q2 = r.0 / b.0;
        let r = r.add(b.mul(Dd::from(q2)).neg());
        let q3 = r.0 / b.0;
        two_sum(q1, q2).add(Dd::from(q3))
    }
    fn value(self) -> f64 {
        self.0 + self.1
    }
}

#[derive(Clone, Copy, Debug)]
struct Cd(Dd, Dd);

impl Cd {
    fn from(z: C) -> Cd {
        Cd(Dd::from(z.re), Dd::from(z.im))
    }
    fn one() -> Cd {
        Cd(Dd::from(1.0), Dd::from(0.0))
    }
    #[cfg(test)]
    fn add(self, b: Cd) -> Cd {
        Cd(self.0.add(b.0), self.1.add(b.1))
    }
    fn sub(self, b: Cd) -> Cd {
        Cd(self.0.add(b.0.neg()), self.1.add(b.1.neg()))
    }
    fn mul(self, b: Cd) -> Cd {
        Cd(
            self.0.mul(b.0).add(self.1.mul(b.1).neg()),
            self.0.mul(b.1).add(self.1.mul(b.0)),
        )
    }
    fn div(self, b: Cd) -> Cd {
        let d = b.0.mul(b.0).add(b.1.mul(b.1));
        let num = self.mul(Cd(b.0, b.1.neg()));
        Cd(num.0.div(d), num.1.div(d))
    }
    fn scale(self, s: f64) -> Cd {
        Cd(self.0.mul(Dd::from(s)), self.1.mul(Dd::from(s)))
    }
    fn powu(self, mut e: u64) -> Cd {
        let mut r = Cd::one();
        let mut b = self;
        while e > 0 {
            if e & 1 == 1 {
                r = r.mul(b);
            }
            e >>= 1;
            if e > 0 {
                b = b.mul(b);
            }
        }
        r
    }
    fn to_c(self) -> C {
        C::new(self.0.value(), self.1.value())
    }
}

/// Two Newton steps on z^N = target from z0.
fn newton_root(z0: C, target: Cd, n: usize) -> Cd {
    let mut z = Cd::from(z0);
    for _ in 0..2 {
        let zn1 = z.powu(n as u64 - 1);
        let f = zn1.mul(z).sub(target);
        let df = zn1.scale(n as f64);
        z = z.sub(f.div(df));
    }
    z
}

/// μ_l in double-double for the λ-circulant (row, λ ≠ 0).
fn eigenvalue(row: &[C], lambda: C, l: usize) -> Cd {
    let n = row.len();
    if n == 1 {
        return Cd::from(row[0]);
    }
    let g = newton_root(
        crate::spectrum::principal_root(lambda, n),
        Cd::from(lambda),
        n,
    );
    let w0 = C::from_polar(1.0, -2.0 * std::f64::consts::PI * l as f64 / n as f64);
    let w = if l == 0 {
        Cd::one()
    } else {
        newton_root(w0, Cd::one(), n)
    };
    let z = g.mul(w);
    comp_horner(row, z)
}

/// Σ_k row_k z^k by the compensated Horner scheme (Graillat–Langlois–Louvet): the running
/// value in double plus its exactly-computed rounding errors accumulated in a second double,
/// which gives the accuracy of double-double Horner at about a third of its cost.
fn comp_horner(row: &[C], z: Cd) -> Cd {
    let n = row.len();
    let zh = C::new(z.0 .0, z.1 .0);
    let zl = C::new(z.0 .1, z.1 .1);
    let mut acc = row[n - 1];
    let mut err = C::new(0.0, 0.0);
    for k in (0..n - 1).rev() {
        let a = acc;
        // a·zh = p + ep exactly (error-free transformation of the complex product).
        let (p1, q1) = two_prod(a.re, zh.re);
        let (p2, q2) = two_prod(a.im, zh.im);
        let (p3, q3) = two_prod(a.re, zh.im);
        let (p4, q4) = two_prod(a.im, zh.re);
        let re = two_sum(p1, -p2);
        let im = two_sum(p3, p4);
        let ep = C::new(re.1 + q1 - q2, im.1 + q3 + q4);
        // + m_k, again error-free.
        let sr = two_sum(re.0, row[k].re);
        let si = two_sum(im.0, row[k].im);
        acc = C::new(sr.0, si.0);
        let es = C::new(sr.1, si.1);
        err = err * zh + a * zl + ep + es;
    }
    Cd(two_sum(acc.re, err.re), two_sum(acc.im, err.im))
}

fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// μ_l^t for integer t, μ_l recomputed in double-double.
pub(crate) fn power(row: &[C], lambda: C, l: usize, t: i64) -> C {
    let mu = eigenvalue(row, lambda, l);
    let base = if t < 0 { Cd::one().div(mu) } else { mu };
    base.powu(t.unsigned_abs()).to_c()
}

/// e^{tμ_l} for real t, μ_l recomputed in double-double.
pub(crate) fn exp(row: &[C], lambda: C, l: usize, t: f64) -> C {
    let mu = eigenvalue(row, lambda, l);
    let a = mu.0.mul(Dd::from(t));
    let th = mu.1.mul(Dd::from(t));
    // θ mod 2π in double-double: 2π = TAU_HI + TAU_LO.
    const TAU_HI: f64 = std::f64::consts::TAU;
    const TAU_LO: f64 = 2.449_293_598_294_706_4e-16;
    let k = (th.0 / TAU_HI).round();
    let red = th.add(Dd::from(k).mul(Dd(TAU_HI, TAU_LO)).neg());
    let modulus = a.0.exp() * (1.0 + a.1);
    let phase = C::from_polar(1.0, red.0) * C::new(1.0, red.1);
    phase * modulus
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_are_refined() {
        let n = 7;
        let w = newton_root(
            C::from_polar(1.0, -2.0 * std::f64::consts::PI * 3.0 / 7.0),
            Cd::one(),
            n,
        );
        let r = w.powu(7).sub(Cd::one());
        assert!(r.0.value().abs() < 1e-30 && r.1.value().abs() < 1e-30);
    }

    #[test]
    fn compensated_horner_matches_double_double() {
        let row: Vec<C> = (0..300)
            .map(|k| C::new((k as f64 * 0.37).sin(), (k as f64 * 1.1).cos()))
            .collect();
        let z = newton_root(
            C::from_polar(1.0, -2.0 * std::f64::consts::PI * 7.0 / 300.0),
            Cd::one(),
            300,
        );
        let mut dd = Cd::from(row[299]);
        for k in (0..299).rev() {
            dd = dd.mul(z).add(Cd::from(row[k]));
        }
        let ch = comp_horner(&row, z);
        let d = ch.sub(dd);
        assert!(d.0.value().abs() + d.1.value().abs() < 1e-28 * (1.0 + dd.to_c().norm()));
    }

    #[test]
    fn shift_power_is_exact() {
        // m = e_1, λ = 1: μ_l = e^{−2πil/7}; μ_l^(7q+3) = μ_l^3 exactly.
        let row: Vec<C> = (0..7)
            .map(|k| C::new(if k == 1 { 1.0 } else { 0.0 }, 0.0))
            .collect();
        for l in 0..7 {
            let p = power(&row, C::new(1.0, 0.0), l, 7 * 142_857 + 3);
            let want = C::from_polar(
                1.0,
                -2.0 * std::f64::consts::PI * ((3 * l) % 7) as f64 / 7.0,
            );
            assert!(
                (p - want).norm() < 1e-15,
                "l={l} err={:e}",
                (p - want).norm()
            );
        }
    }
}
