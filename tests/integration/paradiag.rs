//! `lambdacirc::paradiag` against dense references (nalgebra): the shifts are the eigenvalues
//! of the α-circulant C(α) = `from_first_column(c, α)`, V⁻¹ and V are inverse maps with the
//! round-off floor c·ε·cond(V), P_α⁻¹ solves the dense Σ_j C_j(α) ⊗ A_j, K u is the dense
//! Σ_j B_j ⊗ A_j times u; and the errors.
//!
//! Tolerances. Every map is a few FFTs of length N_t around diagonal scalings, so its error is
//! about ε·log₂N_t relative to the data, amplified at most by cond(V) = cond(Γ) (the
//! transforms' only ill-conditioned factor). The bounds are c·ε·(1 + log₂N_t)·cond(V) with
//! c = 8 (a margin over the textbook ε·log₂N_t growth of an FFT's error), and for the products
//! with the dense matrices also ε·N (the dense reference's own summation error).

use crate::common::{Rng, C};
use lambdacirc::paradiag::{
    apply_inverse_with, time_products, AllAtOnce, DiagonalPreconditioner, TimeTransform,
};
use lambdacirc::{Error, LambdaCirculant};
use nalgebra::DMatrix;

pub(crate) const EPS: f64 = f64::EPSILON;

pub(crate) fn c(re: f64) -> C {
    C::new(re, 0.0)
}

/// The α values tested: real, negative, complex, tiny.
pub(crate) fn alphas() -> Vec<C> {
    vec![
        c(0.1),
        c(-0.3),
        c(-1.0),
        C::new(0.0, 0.5),
        C::new(0.3, -0.2),
        C::new(2.0, 1.0),
        c(1e-8),
        C::new(-1e-8, 1e-9),
        c(1.0),
    ]
}

/// The N_t tested: 1, 2, 3, odd, prime, powers of two.
pub(crate) const NTS: [usize; 12] = [1, 2, 3, 4, 5, 7, 9, 13, 16, 17, 32, 64];

/// The dense column-convention α-circulant: C[m, n] = c_{(m−n) mod N}·(α if m < n).
pub(crate) fn alpha_circ(col: &[C], alpha: C) -> DMatrix<C> {
    let n = col.len();
    DMatrix::from_fn(n, n, |m, k| {
        let v = col[(m + n - k) % n];
        if m < k {
            alpha * v
        } else {
            v
        }
    })
}

/// The dense lower-triangular Toeplitz B with first column c.
pub(crate) fn lower_toeplitz(col: &[C]) -> DMatrix<C> {
    let n = col.len();
    DMatrix::from_fn(n, n, |m, k| if m >= k { col[m - k] } else { c(0.0) })
}

/// Σ_j T_j ⊗ A_j (dense), the ordering of a time-major flat vector (n·N_x + i).
pub(crate) fn kron_sum(ts: &[DMatrix<C>], as_: &[DMatrix<C>]) -> DMatrix<C> {
    let (nt, nx) = (ts[0].nrows(), as_[0].nrows());
    let mut k = DMatrix::zeros(nt * nx, nt * nx);
    for (t, a) in ts.iter().zip(as_) {
        k += t.kronecker(a);
    }
    k
}

pub(crate) fn diag(a: &[C]) -> DMatrix<C> {
    DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(a))
}

pub(crate) fn norm(v: &[C]) -> f64 {
    v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

pub(crate) fn diff(a: &[C], b: &[C]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm_sqr())
        .sum::<f64>()
        .sqrt()
}

pub(crate) fn matvec(m: &DMatrix<C>, x: &[C]) -> Vec<C> {
    (m * nalgebra::DVector::from_column_slice(x))
        .as_slice()
        .to_vec()
}

/// P_α u without forming P: column i is Σ_j a_j[i]·C_j(α)·u[·, i].
pub(crate) fn apply_p(cols: &[Vec<C>], diags: &[Vec<C>], alpha: C, u: &[C], nx: usize) -> Vec<C> {
    let nt = cols[0].len();
    let mut y = vec![c(0.0); nt * nx];
    for (col, a) in cols.iter().zip(diags) {
        let cm = alpha_circ(col, alpha);
        for i in 0..nx {
            let ui: Vec<C> = (0..nt).map(|n| u[n * nx + i]).collect();
            let v = matvec(&cm, &ui);
            for n in 0..nt {
                y[n * nx + i] += a[i] * v[n];
            }
        }
    }
    y
}

/// Backward Euler for the heat equation with spatial eigenvalues λ_i ∈ [0, 4] and Δt:
/// K = I ⊗ (I + Δt·Λ) + Σ ⊗ (−I); its shifted systems are well conditioned for |α| ≤ 1
/// (|1 + Δtλ_i − α^{1/N_t}ω^k| ≥ Δtλ_i + 1 − |α|^{1/N_t}, and λ_0 > 0).
pub(crate) fn heat(nt: usize, nx: usize, dt: f64) -> (Vec<Vec<C>>, Vec<Vec<C>>) {
    let mut c0 = vec![c(0.0); nt];
    c0[0] = c(1.0);
    let mut c1 = vec![c(0.0); nt];
    if nt > 1 {
        c1[1] = c(1.0);
    }
    let a0 = (0..nx)
        .map(|i| c(1.0 + dt * 4.0 * ((i + 1) as f64 / (nx + 1) as f64)))
        .collect();
    (vec![c0, c1], vec![a0, vec![c(-1.0); nx]])
}

pub(crate) fn log2(n: usize) -> f64 {
    (n as f64).log2()
}

/// The shifts are the eigenvalues of C(α): C(α)·v_k = d_k·v_k for the columns v_k of
/// V = Γ⁻¹F⁻¹, and μ_l of `from_first_column(c, α)` is d_{(N−l) mod N}.
#[test]
fn shifts_are_the_eigenvalues_of_the_alpha_circulant() {
    let mut rng = Rng(7);
    for &nt in &NTS {
        for alpha in alphas() {
            let col = rng.vec(nt);
            let t = TimeTransform::new(nt, alpha).unwrap();
            let d = t.shifts(&col).unwrap();
            let dmax = d.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let op = LambdaCirculant::from_first_column(col.clone(), alpha).unwrap();
            let mu = op.eigenvalues();
            for l in 0..nt {
                let e = (mu[l] - d[(nt - l) % nt]).norm();
                // Both are FFTs of data of size ≤ max|d|.
                assert!(
                    e <= 8.0 * EPS * (1.0 + log2(nt)) * dmax,
                    "nt={nt} α={alpha} l={l}: μ_l={} d={} e={e:e}",
                    mu[l],
                    d[(nt - l) % nt]
                );
            }
            // Eigenvector residual against the dense matrix: v_k[n] = α^{−n/N}·e^{2πikn/N}.
            let cm = alpha_circ(&col, alpha);
            let g = t.gamma();
            let cnorm = cm.norm();
            for (k, &dk) in d.iter().enumerate() {
                let v: Vec<C> = (0..nt)
                    .map(|n| {
                        let w = C::from_polar(
                            1.0,
                            2.0 * std::f64::consts::PI * ((k * n) % nt) as f64 / nt as f64,
                        );
                        w / g[n]
                    })
                    .collect();
                let cv = matvec(&cm, &v);
                let dv: Vec<C> = v.iter().map(|x| x * dk).collect();
                let e = diff(&cv, &dv);
                let tol = 8.0 * EPS * (nt as f64 + log2(nt) + 1.0) * (cnorm + dmax) * norm(&v);
                assert!(e <= tol, "nt={nt} α={alpha} k={k}: {e:e} > {tol:e}");
            }
        }
    }
}

/// For well-conditioned C(α) (|α| = 1 or moderate), the shifts match nalgebra's dense
/// eigenvalues as a set (greedy matching).
#[test]
fn shifts_match_dense_eigenvalues() {
    let mut rng = Rng(11);
    for &nt in &[1usize, 2, 3, 5, 8, 13] {
        for alpha in [c(1.0), c(-1.0), C::new(0.0, 1.0), c(0.5), C::new(-0.4, 0.3)] {
            let col = rng.vec(nt);
            let d = TimeTransform::new(nt, alpha).unwrap().shifts(&col).unwrap();
            let ev = alpha_circ(&col, alpha).schur().eigenvalues().unwrap();
            let mut left: Vec<C> = ev.iter().cloned().collect();
            for dk in &d {
                let (pos, e) = left
                    .iter()
                    .enumerate()
                    .map(|(p, z)| (p, (z - dk).norm()))
                    .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
                // The dense eigen-solver's error for this mildly non-normal matrix.
                assert!(e < 1e-10, "nt={nt} α={alpha}: {dk} unmatched ({e:e})");
                left.remove(pos);
            }
        }
    }
}

/// V·V⁻¹ = I with the round-off floor c·ε·cond(V): cond(V) = max(|α|,1/|α|)^{(N−1)/N}.
#[test]
fn modes_round_trip_at_the_round_off_floor() {
    let mut rng = Rng(3);
    for &nt in &NTS {
        for alpha in alphas() {
            for nx in [1usize, 3, 37] {
                let t = TimeTransform::new(nt, alpha).unwrap();
                let u = rng.vec(nt * nx);
                let mut m = vec![c(0.0); nt * nx];
                let mut back = vec![c(0.0); nt * nx];
                t.to_modes(&u, nx, &mut m).unwrap();
                t.from_modes(&m, nx, &mut back).unwrap();
                let cond = t.condition();
                let expect =
                    (alpha.norm().max(1.0 / alpha.norm())).powf((nt as f64 - 1.0) / nt as f64);
                assert!((cond - expect).abs() <= 1e-12 * expect);
                let e = diff(&back, &u) / norm(&u);
                let tol = 8.0 * EPS * (1.0 + log2(nt)) * cond;
                assert!(e <= tol, "nt={nt} nx={nx} α={alpha}: {e:e} > {tol:e}");
                // The modes are F·Γ along time, column by column.
                for i in [0, nx - 1] {
                    let col: Vec<C> = (0..nt).map(|n| u[n * nx + i]).collect();
                    let want = t.shifts(&col).unwrap();
                    let got: Vec<C> = (0..nt).map(|k| m[k * nx + i]).collect();
                    assert!(
                        diff(&got, &want) <= 4.0 * EPS * (1.0 + log2(nt)) * norm(&want) + 1e-300
                    );
                }
            }
        }
    }
}

/// P_α⁻¹ solves the dense Σ_j C_j(α) ⊗ diag(a_j): backward error ‖P y − r‖/(‖P‖‖y‖) at
/// the floor, and against nalgebra's LU of the dense Kronecker sum.
#[test]
fn diagonal_preconditioner_solves_the_dense_kronecker_sum() {
    let mut rng = Rng(5);
    for &nt in &[1usize, 2, 3, 5, 7, 8, 13] {
        for alpha in alphas() {
            for nx in [1usize, 2, 5] {
                let j = 1 + (nt + nx) % 3;
                let cols: Vec<Vec<C>> = (0..j).map(|_| rng.vec(nt)).collect();
                let mut diags: Vec<Vec<C>> = (0..j).map(|_| rng.vec(nx)).collect();
                // Keep the shifted systems away from singular: a dominant identity term.
                for z in diags[0].iter_mut() {
                    *z += c(4.0 * j as f64);
                }
                let mut cols = cols;
                cols[0] = (0..nt)
                    .map(|n| if n == 0 { c(1.0) } else { cols[0][n] * 0.1 })
                    .collect();
                let p = DiagonalPreconditioner::new(&cols, &diags, alpha).unwrap();
                let r = rng.vec(nt * nx);
                let y = p.solve(&r).unwrap();
                let ts: Vec<_> = cols.iter().map(|cc| alpha_circ(cc, alpha)).collect();
                let as_: Vec<_> = diags.iter().map(|a| diag(a)).collect();
                let pd = kron_sum(&ts, &as_);
                let res = diff(&matvec(&pd, &y), &r);
                let tol =
                    8.0 * EPS * (1.0 + log2(nt) + (nt * nx) as f64) * p.transform().condition();
                assert!(
                    res <= tol * pd.norm() * norm(&y),
                    "nt={nt} nx={nx} α={alpha}: backward error {:e} > {tol:e}",
                    res / (pd.norm() * norm(&y))
                );
                // Shifts: N_t×J row-major.
                for (jj, cc) in cols.iter().enumerate() {
                    let d = p.transform().shifts(cc).unwrap();
                    for (k, &dk) in d.iter().enumerate() {
                        assert_eq!(p.shifts()[k * j + jj], dk);
                    }
                }
            }
        }
    }
}

/// P_α⁻¹ P_α u = u to c·ε·cond(V) for well-conditioned shifted systems, across N_t, α and
/// N_x large enough for the parallel tiles (N_t·N_x ≥ 2^15) and N_x not a multiple of a tile.
#[test]
fn inverse_of_p_at_the_round_off_floor() {
    let mut rng = Rng(9);
    for &(nt, nx) in &[
        (1usize, 1usize),
        (2, 7),
        (3, 1000),
        (16, 2049),
        (17, 100),
        (64, 513),
        (256, 130),
    ] {
        for alpha in alphas() {
            let (cols, diags) = heat(nt, nx, 0.05);
            let p = DiagonalPreconditioner::new(&cols, &diags, alpha).unwrap();
            let u = rng.vec(nt * nx);
            let pu = apply_p(&cols, &diags, alpha, &u, nx);
            let back = p.solve(&pu).unwrap();
            let e = diff(&back, &u) / norm(&u);
            // ‖P‖ ≤ 2.2 + |α| and ‖D⁻¹‖ ≤ 1/(1.2·0.05·…) for this family: a few units, within c.
            let cond_d = if alpha.norm() >= 1.0 {
                1.0 / (0.2 / (nx + 1) as f64)
            } else {
                1.0 / (1.0 - alpha.norm().powf(1.0 / nt as f64)).max(0.2 / (nx + 1) as f64)
            };
            let tol = 8.0
                * EPS
                * (1.0 + log2(nt) + nt as f64)
                * p.transform().condition()
                * cond_d.min(1e3);
            assert!(e <= tol, "nt={nt} nx={nx} α={alpha}: {e:e} > {tol:e}");
        }
    }
}

/// The round-off floor ε/α, stated and measured: for α = 1e-8 and N_t = 64 the error of
/// P_α⁻¹P_α u is at most 8·ε·(1 + log₂N_t)/|α|^{(N−1)/N} (about 1e-7 here) — and, to show the
/// bound is not vacuous, the same at α = 0.1 is below 1e-13.
#[test]
fn round_off_floor_is_eps_over_alpha() {
    let mut rng = Rng(13);
    let (nt, nx) = (64, 33);
    let (cols, diags) = heat(nt, nx, 0.1);
    for (alpha, cap) in [(c(1e-8), 1e-6), (c(0.1), 1e-13)] {
        let p = DiagonalPreconditioner::new(&cols, &diags, alpha).unwrap();
        let u = rng.vec(nt * nx);
        let pu = apply_p(&cols, &diags, alpha, &u, nx);
        let e = diff(&p.solve(&pu).unwrap(), &u) / norm(&u);
        let floor = 8.0 * EPS * (1.0 + log2(nt)) * p.transform().condition();
        assert!(
            e <= floor.min(cap),
            "α={alpha}: {e:e} > floor {floor:e} / cap {cap:e}"
        );
    }
}

/// P_α → K as α → 0: the preconditioner at α = 1e-8 inverts K to about 1e-7.
#[test]
fn small_alpha_inverts_k() {
    let mut rng = Rng(17);
    let (nt, nx) = (32, 20);
    let (cols, diags) = heat(nt, nx, 0.1);
    let k = AllAtOnce::new(&cols, &diags).unwrap();
    let p = DiagonalPreconditioner::new(&cols, &diags, c(1e-8)).unwrap();
    let u = rng.vec(nt * nx);
    let ku = k.apply(&u).unwrap();
    let e = diff(&p.solve(&ku).unwrap(), &u) / norm(&u);
    assert!(e < 1e-6, "{e:e}");
}

/// K u and B_j U against the dense Σ_j B_j ⊗ diag(a_j).
#[test]
fn all_at_once_matches_the_dense_kronecker_sum() {
    let mut rng = Rng(19);
    for &nt in &[1usize, 2, 3, 5, 8, 13, 16, 17, 64] {
        for nx in [1usize, 3, 40] {
            let j = 1 + nt % 3;
            let cols: Vec<Vec<C>> = (0..j).map(|_| rng.vec(nt)).collect();
            let diags: Vec<Vec<C>> = (0..j).map(|_| rng.vec(nx)).collect();
            let u = rng.vec(nt * nx);
            let bs: Vec<_> = cols.iter().map(|cc| lower_toeplitz(cc)).collect();
            let as_: Vec<_> = diags.iter().map(|a| diag(a)).collect();
            let kd = kron_sum(&bs, &as_);
            let want = matvec(&kd, &u);
            let got = AllAtOnce::new(&cols, &diags).unwrap().apply(&u).unwrap();
            let tol = 8.0 * EPS * (nt as f64 + log2(nt) + 1.0) * kd.norm() * norm(&u);
            assert!(diff(&got, &want) <= tol, "nt={nt} nx={nx}");
            let prods = time_products(&cols, &u, nx).unwrap();
            assert_eq!(prods.len(), j);
            for (b, pr) in bs.iter().zip(&prods) {
                let want = matvec(&b.kronecker(&DMatrix::<C>::identity(nx, nx)), &u);
                let tol = 8.0 * EPS * (nt as f64 + 1.0) * b.norm() * norm(&u);
                assert!(diff(pr, &want) <= tol, "nt={nt} nx={nx}");
            }
        }
    }
}

/// apply_inverse_with with the diagonal solves is the one-pass preconditioner; with a dense
/// tridiagonal A it solves the dense Kronecker sum.
#[test]
fn apply_inverse_with_general_spatial_solves() {
    let mut rng = Rng(23);
    let (nt, nx) = (9, 6);
    let alpha = C::new(0.05, 0.02);
    let (cols, diags) = heat(nt, nx, 0.2);
    let p = DiagonalPreconditioner::new(&cols, &diags, alpha).unwrap();
    let r = rng.vec(nt * nx);
    let t = p.transform();
    let mut out = vec![c(0.0); nt * nx];
    let (s, d) = (p.shifts(), p.diagonals());
    apply_inverse_with(t, &r, nx, &mut out, |k, row| {
        for (i, x) in row.iter_mut().enumerate() {
            *x /= s[2 * k] * d[i] + s[2 * k + 1] * d[nx + i];
        }
        Ok(())
    })
    .unwrap();
    let want = p.solve(&r).unwrap();
    assert!(diff(&out, &want) <= 1e-13 * norm(&want));

    // A_0 = I + Δt·L (L the 1-D Dirichlet Laplacian stencil (−1, 2, −1)), A_1 = −I.
    let lap = DMatrix::from_fn(nx, nx, |a, b| match a.abs_diff(b) {
        0 => c(1.0 + 0.4),
        1 => c(-0.2),
        _ => c(0.0),
    });
    let a1 = -DMatrix::<C>::identity(nx, nx);
    let shifts: Vec<Vec<C>> = cols.iter().map(|cc| t.shifts(cc).unwrap()).collect();
    apply_inverse_with(t, &r, nx, &mut out, |k, row| {
        let m = &lap * shifts[0][k] + &a1 * shifts[1][k];
        let x = m
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(row))
            .unwrap();
        row.copy_from_slice(x.as_slice());
        Ok(())
    })
    .unwrap();
    let ts: Vec<_> = cols.iter().map(|cc| alpha_circ(cc, alpha)).collect();
    let pd = kron_sum(&ts, &[lap, a1]);
    let res = diff(&matvec(&pd, &out), &r);
    assert!(res <= 1e-12 * pd.norm() * norm(&out), "{res:e}");

    // A solve's error is returned; a non-finite solve result is named.
    let e = apply_inverse_with(t, &r, nx, &mut out, |k, _| {
        if k == 3 {
            Err(Error::InvalidArgument("solve 3 failed".into()))
        } else {
            Ok(())
        }
    })
    .unwrap_err();
    assert_eq!(e, Error::InvalidArgument("solve 3 failed".into()));
    let e = apply_inverse_with(t, &r, nx, &mut out, |k, row| {
        if k == 2 {
            row[4] = C::new(f64::NAN, 0.0);
        }
        Ok(())
    })
    .unwrap_err();
    assert_eq!(
        e,
        Error::NonFinite {
            what: "the shifted solves' result",
            index: 2 * nx + 4
        }
    );
}
