//! Tyrtyshnikov's superoptimal circulant of a Toeplitz matrix in five FFTs of length N.
//!
//! # The rule
//! The circulant C minimising ‖I − C⁻¹T‖_F has the eigenvalues σ_l = ‖Tᴴw_l‖²/conj(δ_l),
//! δ_l = w_lᴴTw_l (T. Chan's eigenvalues), w_l the unit Fourier vectors (module docs of
//! [`super::preconditioners`]). T splits as T = A + B, A the circulant with first row a and
//! B the skew-circulant with first row b,
//!
//! ```text
//! a_0 = b_0 = t_0/2,   a_d = (t_{−d} + t_{N−d})/2,   b_d = (t_{−d} − t_{N−d})/2   (d ≥ 1)
//! ```
//!
//! (the split of T's own product kernel). w_l is an eigenvector of A and of Aᴴ (A w_l =
//! α_l w_l, Aᴴw_l = conj(α_l)w_l), so with β_l = w_lᴴBw_l and ρ_l = w_lᴴBBᴴw_l = ‖Bᴴw_l‖²,
//!
//! ```text
//! ‖Tᴴw_l‖² = |α_l|² + 2 Re(α_l conj(β_l)) + ρ_l = |δ_l|² + (ρ_l − |β_l|²),   δ_l = α_l + β_l,
//! ```
//!
//! and ρ_l − |β_l|² = ‖(I − w_lw_lᴴ)Bᴴw_l‖² ≥ 0 (so |σ_l| ≥ |δ_l|: the result is nonsingular
//! where T. Chan's circulant is). Each term is a T. Chan eigenvalue, the DFT of a weighted
//! first row: δ = DFT(m), m_d = ((N − d)·t_{−d} + d·t_{N−d})/N (T. Chan's row); of a
//! skew-circulant with first row r, w_lᴴ·Skew(r)·w_l = DFT((N − 2d)/N·r_d)_l. So β is
//! DFT((N − 2d)/N·b_d), and ρ the same of BBᴴ's first row, the skew-circulant with
//! eigenvalues |ν_k|², ν = DFT(γ^d b_d) B's eigenvalues (γ = e^{iπ/N}): that row is
//! γ^{−d}·IDFT(|ν|²)_d/N. In all: δ, β, ν, BBᴴ's row and ρ (five FFTs of length N), and the
//! result's first row m = IDFT(σ)/N (a sixth); the operator takes σ as its eigenvalues
//! ([`LambdaCirculant::with_eigenvalues`]), so no FFT goes into its construction. Checked in
//! numpy against the dense TTᴴ and the column FFTs Σ_k |DFT(conj(T e_k))_l|²: ≤ 8.1e-16
//! relative to max_l ‖Tᴴw_l‖² (N ≤ 4096, complex T, powers of two and not).
//!
//! Every FFT is the cached forward plan of length N (the inverse as conj∘FFT∘conj, the
//! conjugations fused into the passes beside it; a second plan of 2^20 points would not fit
//! the plan cache beside T's own).
//!
//! # Range
//! T's entries are scaled by 2^−e (e the exponent of the largest part; exact), so δ and σ
//! scale by 2^−e and ‖Tᴴw_l‖² by 4^−e; σ and m are scaled back at the end, an overflow there
//! an [`Error::InvalidArgument`].

use super::preconditioners::{check_nonsingular, entries_exponent};
use super::Toeplitz;
use crate::alloc::{try_filled, try_with_capacity};
use crate::error::{Error, Result};
use crate::fft::Scaling;
use crate::operator::LambdaCirculant;
use crate::pow2::{pow2, scalbn_c, scale_pow2};
use crate::scale::cdiv;
use num_complex::Complex64;
use rustfft::FftDirection;

type C = Complex64;

/// Tyrtyshnikov's superoptimal circulant of T (λ = 1; see the module docs), in O(N log N).
///
/// Errors: [`Error::Singular`] when T. Chan's circulant (whose eigenvalues are the
/// denominators) or the result is singular; [`Error::TooLarge`] when the buffers of length N
/// cannot be allocated; [`Error::InvalidArgument`] when the result overflows.
pub fn superoptimal(t: &Toeplitz) -> Result<LambdaCirculant> {
    let n = t.n();
    let (col, row) = (t.first_column(), t.first_row());
    let e = entries_exponent(t);
    // t_{−d} and t_{N−d} (d ≥ 1) scaled by 2^−e: one product by 2^−e where that is a
    // double (rounded once, as scalbn).
    let f = (-1022..=1023).contains(&-e).then(|| pow2(-e));
    let sc = |z: C| f.map_or_else(|| scalbn_c(z, -e), |f| z * f);
    let above = |d: usize| sc(row[d]);
    let below = |d: usize| sc(col[n - d]);
    let (nf, inv) = (n as f64, 1.0 / n as f64);
    let what = "the superoptimal preconditioner's buffers";
    let fwd = crate::fft::plan(n, FftDirection::Forward);
    let mut scratch = try_filled(what, "", fwd.get_inplace_scratch_len(), C::new(0.0, 0.0))?;
    let mut fft = |v: &mut [C]| fwd.process_with_scratch(v, &mut scratch);
    // δ: T. Chan's eigenvalues (the denominators).
    let mut delta = try_with_capacity(what, "", n)?;
    delta.push(above(0));
    delta.extend((1..n).map(|d| (above(d) * (nf - d as f64) + below(d) * d as f64) * inv));
    fft(&mut delta);
    check_nonsingular(&delta)?;
    // b and β = DFT((N − 2d)/N·b_d).
    let b = |d: usize| {
        if d == 0 {
            above(0) * 0.5
        } else {
            (above(d) - below(d)) * 0.5
        }
    };
    let weight = |d: usize| (nf - 2.0 * d as f64) * inv;
    let mut beta = try_with_capacity(what, "", n)?;
    beta.extend((0..n).map(|d| b(d) * weight(d)));
    fft(&mut beta);
    // ν = DFT(γ^d b_d), then BBᴴ's row γ^{−d}·IDFT(|ν|²)_d/N = conj(γ^d·DFT(|ν|²)_d)/N (|ν|²
    // is real), weighted and transformed: ρ.
    let gamma = Scaling::new(C::new(-1.0, 0.0), n, 1.0);
    let mut rho = try_with_capacity(what, "", n)?;
    rho.extend((0..n).map(b));
    gamma.mul_assign(&mut rho);
    fft(&mut rho);
    rho.iter_mut().for_each(|z| *z = C::new(z.norm_sqr(), 0.0));
    fft(&mut rho);
    gamma.mul_assign(&mut rho);
    for (d, z) in rho.iter_mut().enumerate() {
        *z = z.conj() * (weight(d) * inv);
    }
    fft(&mut rho);
    // σ_l = (|δ_l|² + max(ρ_l − |β_l|², 0))/conj(δ_l) into β; conj(σ) into ρ for the row
    // m = IDFT(σ)/N = conj(DFT(conj σ))/N. (ρ_l − |β_l|² ≥ 0 but for rounding.)
    for ((dl, bl), rl) in delta.iter().zip(beta.iter_mut()).zip(rho.iter_mut()) {
        let s = dl.norm_sqr() + (rl.re - bl.norm_sqr()).max(0.0);
        *bl = cdiv(C::new(s, 0.0), dl.conj());
        *rl = bl.conj();
    }
    drop(delta);
    fft(&mut rho);
    drop(scratch);
    let (mut sigma, mut m) = (beta, rho);
    m.iter_mut().for_each(|z| *z = z.conj() * inv);
    scale_pow2(&mut sigma, e);
    scale_pow2(&mut m, e);
    let finite = |v: &[C]| v.iter().all(|z| z.re.is_finite() && z.im.is_finite());
    if !(finite(&sigma) && finite(&m)) {
        return Err(Error::InvalidArgument(
            "the superoptimal preconditioner's eigenvalues overflow double precision \
             (T's entries are too close to f64::MAX for ‖T^H w‖²/(w^H T w))"
                .into(),
        ));
    }
    from_spectrum(m, sigma)
}

/// The circulant with first row `m` and eigenvalues `mu` (μ_l = DFT(m)_l, computed together
/// by the caller), built without transforming m again: [`Error::Singular`] when some
/// |μ_l| ≤ N·ε·max|μ|, else the errors of [`LambdaCirculant::with_eigenvalues`] (lengths
/// that differ, non-finite entries).
pub(crate) fn from_spectrum(m: Vec<C>, mu: Vec<C>) -> Result<LambdaCirculant> {
    let p = LambdaCirculant::with_eigenvalues(m, mu, C::new(1.0, 0.0))?;
    check_nonsingular(p.eigenvalues())?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::super::preconditioners::{optimal, tests::toeplitz};
    use super::*;

    fn frob(a: &nalgebra::DMatrix<C>) -> f64 {
        a.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
    }

    /// superoptimal: ‖I − C⁻¹T‖_F grows under perturbations of C's row.
    #[test]
    fn superoptimal_minimises() {
        let n = 9;
        let mut t = toeplitz(n, 3);
        // Diagonally dominant, so the circulants are far from singular.
        let mut c = t.first_column().to_vec();
        c[0] = C::new(4.0, 0.0);
        t = Toeplitz::new(c, t.first_row().to_vec()).unwrap();
        let td = t.to_dense().unwrap();
        let obj = |p: &LambdaCirculant| {
            let inv = p.to_dense().try_inverse().unwrap();
            frob(&(nalgebra::DMatrix::identity(n, n) - inv * &td))
        };
        let p = superoptimal(&t).unwrap();
        let base = obj(&p);
        for k in 0..12 {
            let mut row = p.first_row().to_vec();
            row[k % n] += C::from_polar(1e-5, 0.3 * k as f64);
            assert!(obj(&LambdaCirculant::new(row, C::new(1.0, 0.0)).unwrap()) > base);
        }
    }

    /// The superoptimal circulant by the O(N² log N) column FFTs (the reference):
    /// s_l = Σ_k |DFT(conj(column k of T))_l|², σ_l = (s_l/N)/conj(δ_l), δ T. Chan's
    /// eigenvalues.
    fn superoptimal_by_columns(t: &Toeplitz) -> LambdaCirculant {
        let n = t.n();
        let chan = optimal(t, C::new(1.0, 0.0)).unwrap();
        let fwd = crate::fft::plan(n, FftDirection::Forward);
        let mut s = vec![0.0f64; n];
        let mut buf = vec![C::new(0.0, 0.0); n];
        for k in 0..n {
            for (j, b) in buf.iter_mut().enumerate() {
                *b = if j >= k {
                    t.first_column()[j - k]
                } else {
                    t.first_row()[k - j]
                }
                .conj();
            }
            fwd.process(&mut buf);
            s.iter_mut().zip(&buf).for_each(|(a, b)| *a += b.norm_sqr());
        }
        let inv = 1.0 / n as f64;
        let mut m: Vec<C> = s
            .iter()
            .zip(chan.eigenvalues())
            .map(|(sl, dl)| C::new(sl * inv, 0.0) / dl.conj())
            .collect();
        crate::fft::plan(n, FftDirection::Inverse).process(&mut m);
        m.iter_mut().for_each(|z| *z *= inv);
        LambdaCirculant::new(m, C::new(1.0, 0.0)).unwrap()
    }

    /// The split formula gives the column-FFT result: random complex T with a dominant
    /// diagonal (so the circulants are well conditioned), N from 1 to 4096 (powers of two,
    /// odd, prime and not 7-smooth: 17, 1023 = 3·11·31), and T scaled by 2^±600 (the scaling
    /// is exact). Tolerance 1e-13 relative to max|m|: both compute ‖Tᴴw_l‖² to a few ε·log N
    /// relative to its maximum (8e-16 measured in numpy), and δ_l stays near t_0 = N (the
    /// dominant diagonal), so σ_l = ‖Tᴴw_l‖²/conj(δ_l) keeps that relative error (2.3e-16
    /// measured on the row). The eigenvalues the result holds (given, not recomputed from
    /// its row) against the reference's (its row's DFT), relative to their maximum: the same
    /// bound (6.1e-15 measured, the reference's FFT included).
    #[test]
    fn superoptimal_matches_the_column_ffts() {
        let mut seed = 7u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let max = |v: &[C]| v.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let dist = |a: &[C], b: &[C], s: f64| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x / s - y).norm())
                .fold(0.0, f64::max)
        };
        for n in [1usize, 2, 3, 5, 17, 64, 100, 1000, 1023, 4096] {
            let mut col: Vec<C> = (0..n).map(|_| C::new(rnd(), rnd())).collect();
            let mut row: Vec<C> = (0..n).map(|_| C::new(rnd(), rnd())).collect();
            col[0] = C::new(n as f64, 0.5);
            row[0] = col[0];
            let t = Toeplitz::new(col.clone(), row.clone()).unwrap();
            let want = superoptimal_by_columns(&t);
            let (big, mu_big) = (max(want.first_row()), max(want.eigenvalues()));
            // The reference squares the entries (overflow or underflow at 2^±600): the scaled
            // T against the unscaled reference scaled back.
            for scale in [1.0, 2f64.powi(600), 2f64.powi(-600)] {
                let sc = |v: &[C]| v.iter().map(|z| z * scale).collect::<Vec<C>>();
                let got = superoptimal(&Toeplitz::new(sc(&col), sc(&row)).unwrap()).unwrap();
                let e = dist(got.first_row(), want.first_row(), scale);
                assert!(e <= 1e-13 * big, "n={n} scale={scale:e} err={:e}", e / big);
                let e = dist(got.eigenvalues(), want.eigenvalues(), scale);
                assert!(
                    e <= 1e-13 * mu_big,
                    "n={n} eigenvalues err={:e}",
                    e / mu_big
                );
            }
        }
    }

    /// ‖Tᴴw_l‖² = |δ_l|² + ρ_l − |β_l|² against the dense TTᴴ: w_lᴴ(TTᴴ)w_l, w_l the unit
    /// Fourier vector, recovered from the result as σ_l·conj(δ_l) (δ from the dense
    /// w_lᴴTw_l), for even, odd, prime and not-7-smooth N. T has t_0 = N, so |δ_l| ≥ N/2 and
    /// the division by δ_l amplifies nothing. Tolerance 1e-13 relative to max_l ‖Tᴴw_l‖²: the
    /// rounding of the dense sums grows like N·ε for random signs (2.2e-14 at N = 97;
    /// 1.6e-15 measured).
    #[test]
    fn split_identity_matches_the_dense_gram() {
        for n in [2usize, 3, 7, 11, 13, 22, 97] {
            let t0 = toeplitz(n, 11 + n as u64);
            let mut c = t0.first_column().to_vec();
            let mut r = t0.first_row().to_vec();
            c[0] = C::new(n as f64, 0.3);
            r[0] = c[0];
            let t = Toeplitz::new(c, r).unwrap();
            let td = t.to_dense().unwrap();
            let g = &td * td.adjoint();
            let w = |l: usize| {
                nalgebra::DVector::from_fn(n, |j, _| {
                    C::from_polar(
                        1.0 / (n as f64).sqrt(),
                        -2.0 * std::f64::consts::PI * ((j * l) % n) as f64 / n as f64,
                    )
                })
            };
            let p = superoptimal(&t).unwrap();
            let dense: Vec<(f64, C)> = (0..n)
                .map(|l| {
                    let v = w(l);
                    let gram = (v.adjoint() * &g * &v)[(0, 0)].re;
                    (gram, (v.adjoint() * &td * &v)[(0, 0)])
                })
                .collect();
            let big = dense.iter().map(|d| d.0).fold(0.0, f64::max);
            for (l, (gram, delta)) in dense.iter().enumerate() {
                let got = (p.eigenvalues()[l] * delta.conj()).re;
                assert!(
                    (got - gram).abs() <= 1e-13 * big,
                    "n={n} l={l}: {got} against {gram}"
                );
            }
        }
    }

    #[test]
    fn singular_and_overflow() {
        // The all-ones T of any size: T. Chan's circulant is singular (rank one).
        let ones =
            Toeplitz::new(vec![C::new(1.0, 0.0); 5000], vec![C::new(1.0, 0.0); 5000]).unwrap();
        assert!(matches!(superoptimal(&ones), Err(Error::Singular { .. })));
        // N = 2, a = 1e300: T. Chan's row (a, (t_1 + t_{−1})/2) = (a, a(1 − 1e-10)), so
        // δ_1 = 1e-10·a (nonsingular) while ‖Tᴴw_1‖² = ‖(a − t_1, t_{−1} − a)‖²/2 ≈ a²/4:
        // σ_1 ≈ 2.5e309 overflows, an InvalidArgument (not ∞ in the operator, not NonFinite).
        let a = 1e300;
        let t = Toeplitz::new(
            vec![C::new(a, 0.0), C::new(0.5 * a, 0.0)],
            vec![C::new(a, 0.0), C::new(1.5 * a - 2e-10 * a, 0.0)],
        )
        .unwrap();
        assert!(
            matches!(superoptimal(&t), Err(Error::InvalidArgument(_))),
            "{:?}",
            superoptimal(&t).map(|p| p.eigenvalues().to_vec())
        );
    }

    /// from_spectrum: the operator holds the given eigenvalues and the row; its errors for a
    /// length mismatch, non-finite eigenvalues and a singular spectrum.
    #[test]
    fn from_spectrum_checks() {
        let n = 40;
        let mu: Vec<C> = (0..n)
            .map(|l| C::new(2.0 + (l as f64).cos(), (l as f64).sin()))
            .collect();
        let mut m = mu.clone();
        crate::fft::plan(n, FftDirection::Inverse).process(&mut m);
        m.iter_mut().for_each(|z| *z /= n as f64);
        let p = from_spectrum(m.clone(), mu.clone()).unwrap();
        assert_eq!(p.eigenvalues(), &mu[..]);
        assert_eq!(p.first_row(), &m[..]);
        // Its product is the circulant's (the kernel was built from the given spectrum).
        let q = LambdaCirculant::new(m.clone(), C::new(1.0, 0.0)).unwrap();
        let x: Vec<C> = (0..n).map(|k| C::new(k as f64, 1.0)).collect();
        let (y, z) = (
            p.apply(&x, crate::Op::Plain).unwrap(),
            q.apply(&x, crate::Op::Plain).unwrap(),
        );
        assert!(y.iter().zip(&z).all(|(a, b)| (a - b).norm() < 1e-12));
        assert!(matches!(
            from_spectrum(m[1..].to_vec(), mu.clone()),
            Err(Error::InvalidArgument(_))
        ));
        let mut bad = mu.clone();
        bad[3] = C::new(f64::NAN, 0.0);
        assert!(matches!(
            from_spectrum(m.clone(), bad),
            Err(Error::NonFinite { .. })
        ));
        let mut sing = mu;
        sing[5] = C::new(0.0, 0.0);
        assert!(matches!(
            from_spectrum(m, sing),
            Err(Error::Singular { mode: 5, .. })
        ));
    }
}
