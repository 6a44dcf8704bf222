//! Collocation Runge–Kutta tableaus: Gauss, Radau IIA and Lobatto IIIC.
//!
//! An s-stage method with coefficient matrix Q (s×s), weights b and nodes c advances
//! u' = g(t, u) over one step of size Δt by the stage values
//! U_i = u_n + Δt·Σ_j Q_ij·g(t_n + c_jΔt, U_j) and u_{n+1} = u_n + Δt·Σ_j b_j·g(t_n + c_jΔt, U_j).
//!
//! # Conventions
//! * Nodes on [0, 1], increasing. Q is stored row-major: `q[i * s + j]` = Q_ij.
//! * **Gauss** (order 2s): c the zeros of the shifted Legendre polynomial P_s(2t − 1).
//! * **Radau IIA** (order 2s − 1, stiffly accurate, c_s = 1): c the zeros of
//!   P_s(2t − 1) − P_{s−1}(2t − 1).
//! * **Lobatto IIIC** (order 2s − 2, s ≥ 2, stiffly accurate, c_1 = 0, c_s = 1): c the zeros
//!   of P_s(2t − 1) − P_{s−2}(2t − 1), b the Lobatto weights, Q_i1 = b_1 and the simplifying
//!   conditions C(s − 1) (Hairer & Wanner, *Solving ODEs II*, §IV.5).
//!
//! For Gauss and Radau IIA, Q and b are the integrals of the Lagrange basis of the nodes,
//! Q_ij = ∫₀^{c_i} ℓ_j, b_j = ∫₀¹ ℓ_j (collocation), computed by an s-point Gauss–Legendre
//! rule (exact for the degree s − 1 of ℓ_j) with ℓ_j in product form — not through a
//! Vandermonde inverse, whose condition number grows like 10^s.
//!
//! # Accuracy
//! Nodes: the eigenvalues of the Jacobi matrix of the weight (Golub–Welsch, nalgebra's
//! symmetric eigensolver), polished by Newton steps on the three-term recurrence. Measured
//! against 40-digit values (mpmath: the zeros by `findroot`, the integrals by `quad`), every
//! node, weight and entry of Q for s ≤ [`MAX_STAGES`] is within 2.5e-16 (1.1 ε) of its exact
//! value; the tests check the published tables for s ≤ 3 and the order conditions B(p), C(q)
//! up to s = [`MAX_STAGES`].

use crate::error::{Error, Result};
use nalgebra::{DMatrix, SymmetricEigen};

/// The largest number of stages [`Tableau::new`] builds (beyond it the order conditions
/// stop holding to ~1e-13 in double precision).
pub const MAX_STAGES: usize = 8;

/// A family of collocation-type Runge–Kutta methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Family {
    /// Gauss–Legendre collocation: order 2s, A-stable, |R(∞)| = 1.
    Gauss,
    /// Radau IIA collocation: order 2s − 1, L-stable, stiffly accurate.
    RadauIIA,
    /// Lobatto IIIC (not collocation, s ≥ 2): order 2s − 2, L-stable, stiffly accurate.
    LobattoIIIC,
}

impl Family {
    /// The classical order of the s-stage method.
    pub fn order(self, stages: usize) -> usize {
        match self {
            Family::Gauss => 2 * stages,
            Family::RadauIIA => 2 * stages - 1,
            Family::LobattoIIIC => 2 * stages - 2,
        }
    }

    fn min_stages(self) -> usize {
        match self {
            Family::LobattoIIIC => 2,
            _ => 1,
        }
    }
}

/// A Butcher tableau (Q, b, c) of an implicit Runge–Kutta method.
#[derive(Clone, Debug, PartialEq)]
pub struct Tableau {
    family: Family,
    stages: usize,
    q: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
}

impl Tableau {
    /// The s-stage method of `family`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] unless 1 ≤ s ≤ [`MAX_STAGES`] (2 ≤ s for Lobatto IIIC).
    pub fn new(family: Family, stages: usize) -> Result<Self> {
        if stages < family.min_stages() || stages > MAX_STAGES {
            return Err(Error::InvalidArgument(format!(
                "{family:?} needs {} ≤ stages ≤ {MAX_STAGES}, got {stages}",
                family.min_stages()
            )));
        }
        let c = nodes(family, stages);
        let (q, b) = match family {
            Family::Gauss | Family::RadauIIA => collocation_weights(&c),
            Family::LobattoIIIC => lobatto_iiic(&c),
        };
        Ok(Tableau {
            family,
            stages,
            q,
            b,
            c,
        })
    }

    /// The family.
    pub fn family(&self) -> Family {
        self.family
    }

    /// The number of stages s.
    pub fn stages(&self) -> usize {
        self.stages
    }

    /// Q, row-major (`q()[i * s + j]` = Q_ij).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// The weights b.
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// The nodes c on [0, 1], increasing.
    pub fn c(&self) -> &[f64] {
        &self.c
    }

    /// R(∞) = 1 − bᵀQ⁻¹1, the stability function at infinity: (−1)^s for Gauss, 0 for the
    /// stiffly accurate families (where it is exactly 0 by construction).
    pub fn r_infinity(&self) -> f64 {
        match self.family {
            Family::RadauIIA | Family::LobattoIIIC => 0.0,
            Family::Gauss => {
                if self.stages.is_multiple_of(2) {
                    1.0
                } else {
                    -1.0
                }
            }
        }
    }
}

/// Legendre P_n(x) and its derivative by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    let (mut d0, mut d1) = (0.0, 1.0);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 1..n {
        let kf = k as f64;
        let p2 = ((2.0 * kf + 1.0) * x * p1 - kf * p0) / (kf + 1.0);
        // P'_{k+1} = P'_{k−1} + (2k + 1)·P_k.
        let d2 = d0 + (2.0 * kf + 1.0) * p1;
        (p0, p1, d0, d1) = (p1, p2, d1, d2);
    }
    (p1, d1)
}

/// The zeros in (−1, 1) of the monic Jacobi polynomial of degree m for the weight
/// (1 − x)^a (1 + x)^b (a, b ∈ {0, 1}): eigenvalues of its Jacobi matrix, increasing.
fn jacobi_zeros(m: usize, a: f64, b: f64) -> Vec<f64> {
    if m == 0 {
        return Vec::new();
    }
    let mut j = DMatrix::<f64>::zeros(m, m);
    for k in 0..m {
        let kf = k as f64;
        let s = 2.0 * kf + a + b;
        j[(k, k)] = if a == b {
            0.0
        } else {
            (b * b - a * a) / (s * (s + 2.0))
        };
        if k + 1 < m {
            let k1 = kf + 1.0;
            let s1 = 2.0 * k1 + a + b;
            let beta =
                4.0 * k1 * (k1 + a) * (k1 + b) * (k1 + a + b) / (s1 * s1 * (s1 + 1.0) * (s1 - 1.0));
            j[(k, k + 1)] = beta.sqrt();
            j[(k + 1, k)] = beta.sqrt();
        }
    }
    let mut z: Vec<f64> = SymmetricEigen::new(j).eigenvalues.iter().copied().collect();
    z.sort_by(f64::total_cmp);
    z
}

/// Newton steps on f(x) = P_s(x) − w·P_{s−d}(x) from x (the zero is simple).
fn polish(x: f64, s: usize, d: usize) -> f64 {
    let mut x = x;
    for _ in 0..3 {
        let (p, dp) = legendre(s, x);
        let (f, df) = if d == 0 {
            (p, dp)
        } else {
            let (r, dr) = legendre(s - d, x);
            (p - r, dp - dr)
        };
        if df == 0.0 {
            break;
        }
        let step = f / df;
        x -= step;
        if step.abs() <= f64::EPSILON * x.abs().max(1e-300) {
            break;
        }
    }
    x
}

/// The nodes of the s-stage method on [0, 1], increasing.
fn nodes(family: Family, s: usize) -> Vec<f64> {
    // On [−1, 1]: Gauss the zeros of P_s (Jacobi weight 1); Radau IIA the zeros of
    // P_{s−1}^{(1,0)} and +1; Lobatto ±1 and the zeros of P_{s−2}^{(1,1)}.
    let x: Vec<f64> = match family {
        Family::Gauss => jacobi_zeros(s, 0.0, 0.0)
            .into_iter()
            .map(|x| polish(x, s, 0))
            .collect(),
        Family::RadauIIA => {
            let mut x: Vec<f64> = jacobi_zeros(s - 1, 1.0, 0.0)
                .into_iter()
                .map(|x| polish(x, s, 1))
                .collect();
            x.push(1.0);
            x
        }
        Family::LobattoIIIC => {
            let mut x = vec![-1.0];
            x.extend(
                jacobi_zeros(s - 2, 1.0, 1.0)
                    .into_iter()
                    .map(|x| polish(x, s, 2)),
            );
            x.push(1.0);
            x
        }
    };
    x.into_iter().map(|x| 0.5 * (x + 1.0)).collect()
}

/// ℓ_j(t) = Π_{k≠j} (t − c_k)/(c_j − c_k).
fn lagrange(c: &[f64], j: usize, t: f64) -> f64 {
    c.iter()
        .enumerate()
        .filter(|&(k, _)| k != j)
        .map(|(_, &ck)| (t - ck) / (c[j] - ck))
        .product()
}

/// The s-point Gauss–Legendre rule on [−1, 1]: nodes and weights w = 2/((1 − x²)·P'_s(x)²).
fn gauss_legendre(s: usize) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = jacobi_zeros(s, 0.0, 0.0)
        .into_iter()
        .map(|x| polish(x, s, 0))
        .collect();
    let w = x
        .iter()
        .map(|&x| {
            let (_, d) = legendre(s, x);
            2.0 / ((1.0 - x * x) * d * d)
        })
        .collect();
    (x, w)
}

/// ∫₀^upper of the Lagrange polynomial ℓ_j of `nodes`, by the rule (exact for degree < 2s).
fn integrate_lagrange(rule: &(Vec<f64>, Vec<f64>), nodes: &[f64], j: usize, upper: f64) -> f64 {
    let (x, w) = rule;
    0.5 * upper
        * x.iter()
            .zip(w)
            .map(|(&xm, &wm)| wm * lagrange(nodes, j, 0.5 * upper * (xm + 1.0)))
            .sum::<f64>()
}

/// b_j = ∫₀¹ ℓ_j by the rule.
fn weights(rule: &(Vec<f64>, Vec<f64>), c: &[f64]) -> Vec<f64> {
    (0..c.len())
        .map(|j| integrate_lagrange(rule, c, j, 1.0))
        .collect()
}

/// Q_ij = ∫₀^{c_i} ℓ_j and b_j = ∫₀¹ ℓ_j by the s-point Gauss–Legendre rule.
fn collocation_weights(c: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let s = c.len();
    let rule = gauss_legendre(s);
    let mut q = vec![0.0; s * s];
    for i in 0..s {
        for j in 0..s {
            q[i * s + j] = integrate_lagrange(&rule, c, j, c[i]);
        }
    }
    (q, weights(&rule, c))
}

/// Lobatto IIIC: b the Lobatto weights, Q_i1 = b_1 and C(s − 1). Written in the Lagrange
/// basis L_m (m = 2 … s) of the nodes c_2 … c_s, which spans the degree ≤ s − 2 polynomials
/// C(s − 1) is about, the conditions read b_1·L_m(0) + Q_im = ∫₀^{c_i} L_m (c_1 = 0), so each
/// entry is an integral and a product, with no linear solve.
fn lobatto_iiic(c: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let s = c.len();
    let rule = gauss_legendre(s);
    let b = weights(&rule, c);
    let tail = &c[1..];
    let mut q = vec![0.0; s * s];
    for i in 0..s {
        q[i * s] = b[0];
        for m in 1..s {
            q[i * s + m] =
                integrate_lagrange(&rule, tail, m - 1, c[i]) - b[0] * lagrange(tail, m - 1, 0.0);
        }
    }
    (q, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    fn close(a: &[f64], b: &[f64], tol: f64) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= tol, "{a:?} vs {b:?}");
        }
    }

    // The published tables (Hairer & Wanner II, Tables IV.5.2, 5.6, 5.10): agreement to
    // 4ε, the error of forming the table's own irrational entries.
    #[test]
    fn published_tables() {
        let r6 = 6f64.sqrt();
        let t = Tableau::new(Family::RadauIIA, 3).unwrap();
        close(t.c(), &[(4.0 - r6) / 10.0, (4.0 + r6) / 10.0, 1.0], 4e-16);
        #[rustfmt::skip]
        let q = [
            (88.0 - 7.0 * r6) / 360.0, (296.0 - 169.0 * r6) / 1800.0, (-2.0 + 3.0 * r6) / 225.0,
            (296.0 + 169.0 * r6) / 1800.0, (88.0 + 7.0 * r6) / 360.0, (-2.0 - 3.0 * r6) / 225.0,
            (16.0 - r6) / 36.0, (16.0 + r6) / 36.0, 1.0 / 9.0,
        ];
        close(t.q(), &q, 4e-16);
        close(t.b(), &q[6..], 4e-16);

        let r15 = 15f64.sqrt();
        let t = Tableau::new(Family::Gauss, 3).unwrap();
        close(t.c(), &[0.5 - r15 / 10.0, 0.5, 0.5 + r15 / 10.0], 4e-16);
        #[rustfmt::skip]
        let q = [
            5.0 / 36.0, 2.0 / 9.0 - r15 / 15.0, 5.0 / 36.0 - r15 / 30.0,
            5.0 / 36.0 + r15 / 24.0, 2.0 / 9.0, 5.0 / 36.0 - r15 / 24.0,
            5.0 / 36.0 + r15 / 30.0, 2.0 / 9.0 + r15 / 15.0, 5.0 / 36.0,
        ];
        close(t.q(), &q, 4e-16);
        close(t.b(), &[5.0 / 18.0, 4.0 / 9.0, 5.0 / 18.0], 4e-16);

        let t = Tableau::new(Family::LobattoIIIC, 3).unwrap();
        close(t.c(), &[0.0, 0.5, 1.0], 0.0);
        #[rustfmt::skip]
        let q = [
            1.0 / 6.0, -1.0 / 3.0, 1.0 / 6.0,
            1.0 / 6.0, 5.0 / 12.0, -1.0 / 12.0,
            1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0,
        ];
        close(t.q(), &q, 4e-16);
        close(t.b(), &[1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0], 4e-16);

        let t = Tableau::new(Family::LobattoIIIC, 2).unwrap();
        close(t.q(), &[0.5, -0.5, 0.5, 0.5], 2e-16);
        let t = Tableau::new(Family::RadauIIA, 1).unwrap();
        close(t.q(), &[1.0], 0.0); // backward Euler
        let t = Tableau::new(Family::Gauss, 1).unwrap();
        close(t.q(), &[0.5], 0.0); // implicit midpoint
        close(t.c(), &[0.5], 0.0);
    }

    // B(p): Σ b_j c_j^{k−1} = 1/k for k ≤ p (the order); C(q): Σ_j Q_ij c_j^{k−1} = c_i^k/k
    // for k ≤ q (q = s for collocation, s − 1 for Lobatto IIIC). 1e-14 bounds the rounding of
    // sums of s ≤ 8 terms of size ≤ 1 formed from entries within a few ε.
    #[test]
    fn order_conditions() {
        for family in [Family::Gauss, Family::RadauIIA, Family::LobattoIIIC] {
            for s in family.min_stages()..=MAX_STAGES {
                let t = Tableau::new(family, s).unwrap();
                let (b, c, q) = (t.b(), t.c(), t.q());
                for k in 1..=family.order(s) {
                    let sum: f64 = b.iter().zip(c).map(|(b, c)| b * c.powi(k as i32 - 1)).sum();
                    assert!(
                        (sum - 1.0 / k as f64).abs() < 1e-14,
                        "{family:?} s={s} B({k})"
                    );
                }
                let cq = if family == Family::LobattoIIIC {
                    s - 1
                } else {
                    s
                };
                for i in 0..s {
                    for k in 1..=cq {
                        let sum: f64 = (0..s).map(|j| q[i * s + j] * c[j].powi(k as i32 - 1)).sum();
                        let want = c[i].powi(k as i32) / k as f64;
                        assert!(
                            (sum - want).abs() < 1e-14,
                            "{family:?} s={s} C({k}) row {i}"
                        );
                    }
                }
                // Stiffly accurate families: the last row of Q is b.
                if family != Family::Gauss {
                    close(&q[(s - 1) * s..], b, 1e-15);
                }
                assert!(c.windows(2).all(|w| w[0] < w[1]));
            }
        }
    }

    // R(∞) = 1 − bᵀQ⁻¹1 computed from the tableau agrees with the stated value.
    #[test]
    fn stability_at_infinity() {
        for family in [Family::Gauss, Family::RadauIIA, Family::LobattoIIIC] {
            for s in family.min_stages()..=5 {
                let t = Tableau::new(family, s).unwrap();
                let q = DMatrix::from_row_slice(s, s, t.q());
                let y = q.lu().solve(&DVector::from_element(s, 1.0)).unwrap();
                let r = 1.0 - t.b().iter().zip(y.iter()).map(|(b, y)| b * y).sum::<f64>();
                assert!((r - t.r_infinity()).abs() < 1e-12, "{family:?} s={s}: {r}");
            }
        }
    }

    #[test]
    fn stage_counts_out_of_range_are_errors() {
        for (family, s) in [
            (Family::Gauss, 0),
            (Family::RadauIIA, 0),
            (Family::LobattoIIIC, 1),
            (Family::Gauss, MAX_STAGES + 1),
        ] {
            let e = Tableau::new(family, s).unwrap_err();
            assert!(matches!(e, Error::InvalidArgument(_)), "{e}");
        }
    }
}
