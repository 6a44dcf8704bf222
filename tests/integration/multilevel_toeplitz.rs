//! Multilevel Toeplitz matrices against dense references, their level-wise Strang and
//! optimal preconditioners against their defining properties, and PCG/GMRES on 2-D
//! problems (true residuals recomputed here from the stencil).
//!
//! Tolerances: products normwise 1e-13·‖T‖₂‖x‖ (the dense reference errs by ≤ N·ε); the
//! optimality conditions relative to Σ|t| with 1e-13 (sums of ≤ 2^d·N products); the
//! preconditioners' 1-D cases against the crate's 1-D functions with 1e-14 relative (a few
//! roundings of the same formula).

use crate::common::*;
use crate::multilevel::dense as circulant_dense;
use lambdacirc::multilevel::{
    preconditioners, MultilevelCirculant, MultilevelMethod, MultilevelPreconditioner,
    MultilevelSolveOptions, MultilevelToeplitz,
};
use lambdacirc::toeplitz::Toeplitz;
use lambdacirc::{Error, Op};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn unflat(mut f: usize, shape: &[usize]) -> Vec<usize> {
    let mut idx = vec![0; shape.len()];
    for l in (0..shape.len()).rev() {
        idx[l] = f % shape[l];
        f /= shape[l];
    }
    idx
}

/// t[d] from the storage (offset d_l at index d_l + n_l − 1).
fn coef(t: &[C], shape: &[usize], d: &[isize]) -> C {
    let mut flat = 0;
    for l in 0..shape.len() {
        flat = flat * (2 * shape[l] - 1) + (d[l] + shape[l] as isize - 1) as usize;
    }
    t[flat]
}

fn dense(t: &[C], shape: &[usize]) -> DMatrix<C> {
    let n: usize = shape.iter().product();
    DMatrix::from_fn(n, n, |j, k| {
        let (jj, kk) = (unflat(j, shape), unflat(k, shape));
        let d: Vec<isize> = (0..shape.len())
            .map(|l| kk[l] as isize - jj[l] as isize)
            .collect();
        coef(t, shape, &d)
    })
}

fn coef_len(shape: &[usize]) -> usize {
    shape.iter().map(|n| 2 * n - 1).product()
}

fn op_dense(a: &DMatrix<C>, op: Op) -> DMatrix<C> {
    match op {
        Op::Plain => a.clone(),
        Op::Transpose => a.transpose(),
        Op::Adjoint => a.adjoint(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(120))]

    /// Tx, Tᵀx, Tᴴx against the dense matrix.
    #[test]
    fn products_match_dense(
        shape in prop_oneof![
            (1usize..5, 1usize..5).prop_map(|(a, b)| vec![a, b]),
            Just(vec![2, 3, 4]),
            (1usize..30).prop_map(|a| vec![a]),
            (5usize..13, 3usize..9).prop_map(|(a, b)| vec![a, b]),
        ],
        seed in any::<u64>(),
    ) {
        let n: usize = shape.iter().product();
        let t = Rng(seed).vec(coef_len(&shape));
        let op = MultilevelToeplitz::new(t.clone(), shape.clone()).unwrap();
        let a = dense(&t, &shape);
        let nrm = a.clone().svd(false, false).singular_values.max();
        let x = Rng(seed ^ 1).vec(n);
        for o in [Op::Plain, Op::Transpose, Op::Adjoint] {
            let y = op.apply(&x, o).unwrap();
            let want = op_dense(&a, o) * DVector::from_column_slice(&x);
            let err = (DVector::from_column_slice(&y) - want).norm() / (nrm * norm(&x));
            prop_assert!(err <= 1e-13, "{shape:?} {o:?}: {err:e}");
        }
        prop_assert_eq!(op.try_to_dense().unwrap(), a);
    }
}

/// d = 1 is the crate's Toeplitz (T[j,k] = t[k − j]: first row t[0..], first column
/// t[0], t[−1], …); a multilevel λ-circulant is the Toeplitz matrix of its offsets.
#[test]
fn one_level_and_circulants() {
    let n = 13;
    let t = Rng(3).vec(2 * n - 1);
    let row: Vec<C> = t[n - 1..].to_vec();
    let col: Vec<C> = (0..n).map(|j| t[n - 1 - j]).collect();
    let one = Toeplitz::new(col, row).unwrap();
    let ml = MultilevelToeplitz::new(t, vec![n]).unwrap();
    let x = Rng(4).vec(n);
    for o in [Op::Plain, Op::Transpose, Op::Adjoint] {
        let (a, b) = (ml.apply(&x, o).unwrap(), one.apply(&x, o).unwrap());
        assert!(
            norm(&a.iter().zip(&b).map(|(a, b)| a - b).collect::<Vec<_>>()) <= 1e-14 * norm(&b)
        );
    }
    let shape = vec![3usize, 4];
    let lams = vec![C::new(0.0, 0.0), C::new(1e8, 0.0)];
    let m = Rng(5).vec(12);
    let phi = MultilevelCirculant::new(m.clone(), shape.clone(), lams.clone()).unwrap();
    let mut t = vec![C::new(0.0, 0.0); coef_len(&shape)];
    for (i, ti) in t.iter_mut().enumerate() {
        let (d0, d1) = (i as isize / 7 - 2, i as isize % 7 - 3);
        let e = (d0.rem_euclid(3) * 4 + d1.rem_euclid(4)) as usize;
        let mut v = m[e];
        if d0 < 0 {
            v *= lams[0];
        }
        if d1 < 0 {
            v *= lams[1];
        }
        *ti = v;
    }
    let tp = MultilevelToeplitz::new(t, shape.clone()).unwrap();
    assert_eq!(tp.try_to_dense().unwrap(), phi.try_to_dense().unwrap());
    let x = Rng(6).vec(12);
    let (a, b) = (
        tp.apply(&x, Op::Plain).unwrap(),
        phi.apply(&x, Op::Plain).unwrap(),
    );
    let scale = norm(&b);
    assert!(norm(&a.iter().zip(&b).map(|(a, b)| a - b).collect::<Vec<_>>()) <= 1e-13 * scale);
}

/// The optimal preconditioner satisfies the normal equations of min ‖Φ(m, λ) − T‖_F: for
/// every generator entry e, Σ over the entries it fills of conj(w)·(Φ − T) = 0; for d = 1
/// it is the crate's 1-D optimal λ-circulant.
#[test]
fn optimal_is_frobenius_nearest() {
    let shape = vec![4usize, 5];
    let t = Rng(8).vec(coef_len(&shape));
    let tp = MultilevelToeplitz::new(t.clone(), shape.clone()).unwrap();
    let td = dense(&t, &shape);
    let scale: f64 = t.iter().map(|z| z.norm()).sum::<f64>() * 20.0;
    for lams in [
        vec![C::new(1.0, 0.0), C::new(1.0, 0.0)],
        vec![C::new(0.0, 0.0), C::new(-1.0, 0.0)],
        vec![C::new(0.3, 0.4), C::new(2.5, -1.0)],
    ] {
        let p = preconditioners::optimal(&tp, &lams).unwrap();
        let pd = circulant_dense(p.generator(), &shape, &lams);
        let mut grad = vec![C::new(0.0, 0.0); 20];
        for j in 0..20 {
            for k in 0..20 {
                let (jj, kk) = (unflat(j, &shape), unflat(k, &shape));
                let mut w = C::new(1.0, 0.0);
                let mut e = 0;
                for l in 0..2 {
                    e = e * shape[l] + (kk[l] + shape[l] - jj[l]) % shape[l];
                    if kk[l] < jj[l] {
                        w *= lams[l];
                    }
                }
                grad[e] += w.conj() * (pd[(j, k)] - td[(j, k)]);
            }
        }
        let worst = grad.iter().map(|g| g.norm()).fold(0.0, f64::max);
        assert!(worst <= 1e-13 * scale, "{lams:?}: {worst:e}");
    }
    // d = 1 against the 1-D function (1-D's convention T[j,k] = t_{j−k}).
    let n = 9;
    let t = Rng(9).vec(2 * n - 1);
    let one = Toeplitz::new((0..n).map(|j| t[n - 1 - j]).collect(), t[n - 1..].to_vec()).unwrap();
    let tp = MultilevelToeplitz::new(t, vec![n]).unwrap();
    for lam in [C::new(1.0, 0.0), C::new(0.0, 0.0), C::new(0.5, -3.0)] {
        let a = preconditioners::optimal(&tp, &[lam]).unwrap();
        let b = lambdacirc::preconditioners::optimal(&one, lam).unwrap();
        for (x, y) in a.generator().iter().zip(b.first_row()) {
            assert!((x - y).norm() <= 1e-14 * y.norm().max(1e-300), "{lam}");
        }
        if lam != C::new(0.0, 0.0) {
            let a = preconditioners::strang(&tp, &[lam]).unwrap();
            let b = lambdacirc::preconditioners::strang(&one, lam).unwrap();
            for (x, y) in a.generator().iter().zip(b.first_row()) {
                assert!((x - y).norm() <= 1e-14 * y.norm(), "strang {lam}");
            }
        }
    }
}

/// Strang copies T's central offsets (every 2|d_l| < n_l) exactly.
#[test]
fn strang_copies_central_offsets() {
    let shape = vec![5usize, 6, 3];
    let t = Rng(10).vec(coef_len(&shape));
    let tp = MultilevelToeplitz::new(t.clone(), shape.clone()).unwrap();
    let lams = vec![C::new(1.0, 0.0), C::new(-1.0, 0.0), C::new(0.0, 2.0)];
    let p = preconditioners::strang(&tp, &lams).unwrap();
    let pd = circulant_dense(p.generator(), &shape, &lams);
    let td = dense(&t, &shape);
    let mut checked = 0;
    for j in 0..90 {
        for k in 0..90 {
            let (jj, kk) = (unflat(j, &shape), unflat(k, &shape));
            if (0..3).all(|l| 2 * (kk[l] as isize - jj[l] as isize).unsigned_abs() < shape[l]) {
                assert!(
                    (pd[(j, k)] - td[(j, k)]).norm() <= 1e-15 * td[(j, k)].norm(),
                    "{j} {k}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 90);
}

/// The 5-point stencil: (T x)[j] = a·x[j] − Σ neighbours (zero outside the grid), with the
/// given couplings (west, east, south, north).
fn stencil(x: &[C], n: usize, a: f64, c: [f64; 4]) -> Vec<C> {
    let mut y = vec![C::new(0.0, 0.0); n * n];
    for i in 0..n {
        for j in 0..n {
            let mut v = x[i * n + j] * a;
            if j > 0 {
                v += x[i * n + j - 1] * c[0];
            }
            if j + 1 < n {
                v += x[i * n + j + 1] * c[1];
            }
            if i > 0 {
                v += x[(i - 1) * n + j] * c[2];
            }
            if i + 1 < n {
                v += x[(i + 1) * n + j] * c[3];
            }
            y[i * n + j] = v;
        }
    }
    y
}

/// The BTTB of the 5-point stencil: t[0,0] = a, t[0,−1] = c_w, t[0,1] = c_e, t[−1,0] = c_s,
/// t[1,0] = c_n (T[j,k] = t[k − j]).
fn stencil_toeplitz(n: usize, a: f64, c: [f64; 4]) -> MultilevelToeplitz {
    let w = 2 * n - 1;
    let mut t = vec![C::new(0.0, 0.0); w * w];
    let at = |d0: isize, d1: isize| {
        ((d0 + n as isize - 1) as usize) * w + (d1 + n as isize - 1) as usize
    };
    t[at(0, 0)] = C::new(a, 0.0);
    t[at(0, -1)] = C::new(c[0], 0.0);
    t[at(0, 1)] = C::new(c[1], 0.0);
    t[at(-1, 0)] = C::new(c[2], 0.0);
    t[at(1, 0)] = C::new(c[3], 0.0);
    MultilevelToeplitz::new(t, vec![n, n]).unwrap()
}

/// PCG on the 2-D Laplacian + 0.01 (symbol 4 − 2cos θ_1 − 2cos θ_2 + 0.01) with the
/// level-wise Strang and optimal BCCB preconditioners and none; GMRES on a convection–
/// diffusion stencil. Converged only with the true residual (the stencil's, computed here)
/// ≤ rtol; the iteration counts are printed for docs/multilevel.md.
#[test]
fn krylov_solves_on_2d_problems() {
    let rtol = 1e-10;
    for n in [16usize, 32, 64] {
        let lap = [-1.0; 4];
        let t = stencil_toeplitz(n, 4.01, lap);
        assert!(t.is_hermitian());
        let b = Rng(n as u64).vec(n * n);
        let mut line = format!("n = {n}:");
        for (name, p) in [
            ("none", MultilevelPreconditioner::None),
            ("strang", MultilevelPreconditioner::Strang),
            ("optimal", MultilevelPreconditioner::Optimal),
        ] {
            let opts = MultilevelSolveOptions {
                preconditioner: p,
                rtol,
                ..Default::default()
            };
            let (x, info) = t.solve_info(&b, &opts).unwrap();
            assert_eq!(info.method, MultilevelMethod::Cg);
            assert!(info.converged, "{name} n = {n}: {info:?}");
            let r: Vec<C> = stencil(&x, n, 4.01, lap)
                .iter()
                .zip(&b)
                .map(|(a, b)| b - a)
                .collect();
            let res = norm(&r) / norm(&b);
            assert!(res <= rtol, "{name} n = {n}: true residual {res:e}");
            line += &format!(" {name} {}", info.iterations);
        }
        // Convection–diffusion: not Hermitian, GMRES with the optimal BCCB.
        let cd = [-1.3, -0.7, -1.2, -0.8];
        let t = stencil_toeplitz(n, 4.01, cd);
        let opts = MultilevelSolveOptions {
            preconditioner: MultilevelPreconditioner::Optimal,
            rtol,
            ..Default::default()
        };
        let (x, info) = t.solve_info(&b, &opts).unwrap();
        assert_eq!(info.method, MultilevelMethod::Gmres);
        assert!(info.converged, "gmres n = {n}: {info:?}");
        let r: Vec<C> = stencil(&x, n, 4.01, cd)
            .iter()
            .zip(&b)
            .map(|(a, b)| b - a)
            .collect();
        assert!(norm(&r) / norm(&b) <= rtol);
        line += &format!("; GMRES (optimal) {}", info.iterations);
        println!("multilevel PCG iterations, 2-D Laplacian + 0.01, {line}");
    }
}

/// Bad inputs are clear errors.
#[test]
fn bad_inputs_are_errors() {
    let c1 = C::new(1.0, 0.0);
    let e = MultilevelToeplitz::new(vec![c1; 14], vec![2, 3]).unwrap_err();
    assert_eq!(
        e,
        Error::LengthMismatch {
            expected: 15,
            actual: 14
        }
    );
    assert!(matches!(
        MultilevelToeplitz::new(vec![c1; 1], vec![]),
        Err(Error::InvalidArgument(_))
    ));
    assert!(matches!(
        MultilevelToeplitz::new(vec![], vec![3, 0]),
        Err(Error::InvalidArgument(_))
    ));
    assert!(matches!(
        MultilevelToeplitz::new(vec![c1], vec![usize::MAX / 2, 4]),
        Err(Error::TooLarge { .. })
    ));
    let mut t = vec![c1; 15];
    t[3] = C::new(f64::NAN, 0.0);
    assert_eq!(
        MultilevelToeplitz::new(t, vec![2, 3]).unwrap_err(),
        Error::NonFinite {
            what: "coefficients",
            index: 3
        }
    );
    let tp = stencil_toeplitz(4, 4.01, [-1.0; 4]);
    assert!(matches!(
        preconditioners::strang(&tp, &[c1, C::new(0.0, 0.0)]),
        Err(Error::InvalidArgument(_))
    ));
    assert!(matches!(
        preconditioners::optimal(&tp, &[c1]),
        Err(Error::InvalidArgument(_))
    ));
    let b = vec![c1; 16];
    let bad = MultilevelSolveOptions {
        rtol: 0.0,
        ..Default::default()
    };
    assert!(matches!(tp.solve(&b, &bad), Err(Error::InvalidArgument(_))));
    let other = MultilevelCirculant::identity(vec![2, 8], vec![c1, c1]).unwrap();
    let given = MultilevelSolveOptions {
        preconditioner: MultilevelPreconditioner::Given(Box::new(other)),
        ..Default::default()
    };
    let e = tp.solve(&b, &given).unwrap_err();
    assert!(e.to_string().contains("shape [2, 8]"), "{e}");
    assert!(matches!(
        tp.solve(&b[..3], &Default::default()),
        Err(Error::LengthMismatch { .. })
    ));
    // A solve that cannot reach rtol in its iterations is an error, never a silent iterate.
    let few = MultilevelSolveOptions {
        preconditioner: MultilevelPreconditioner::None,
        maxiter: Some(2),
        ..Default::default()
    };
    assert!(matches!(
        tp.solve(&b, &few),
        Err(Error::NotConverged { .. })
    ));
}

/// Tᵀ and Tᴴ as multilevel Toeplitz matrices are the dense transpose and adjoint exactly
/// (the coefficient array reversed, conjugated).
#[test]
fn transpose_and_adjoint_operators() {
    for shape in [vec![3usize, 5], vec![2, 3, 4], vec![7]] {
        let t = Rng(11).vec(coef_len(&shape));
        let op = MultilevelToeplitz::new(t.clone(), shape.clone()).unwrap();
        let a = dense(&t, &shape);
        assert_eq!(
            op.transpose().unwrap().try_to_dense().unwrap(),
            a.transpose()
        );
        assert_eq!(op.adjoint().unwrap().try_to_dense().unwrap(), a.adjoint());
    }
}

/// The symbol preconditioner's eigenvalues are the given values (mode order per level, as
/// `eigenvalues()`), for |λ_l| = 1 mixed across levels; 1e-13 relative to max|μ| (one
/// FFT pair and the phases' rounding). Wrong factor counts, |λ| ≠ 1 and zero eigenvalues
/// are errors.
#[test]
fn symbol_preconditioner_has_the_given_eigenvalues() {
    let i = C::new(0.0, 1.0);
    for (shape, lams) in [
        (vec![4usize, 7], vec![C::new(1.0, 0.0), C::new(-1.0, 0.0)]),
        (
            vec![3, 2, 5],
            vec![i, C::from_polar(1.0, 0.3), C::new(1.0, 0.0)],
        ),
    ] {
        let n: usize = shape.iter().product();
        let mu: Vec<C> = Rng(5).vec(n).iter().map(|z| z + C::new(3.0, 0.0)).collect();
        let c = preconditioners::from_symbol(mu.clone(), &shape, &lams).unwrap();
        let big = mu.iter().map(|z| z.norm()).fold(0.0, f64::max);
        for (a, b) in c.eigenvalues().iter().zip(&mu) {
            assert!((a - b).norm() <= 1e-13 * big, "{shape:?}: {a} vs {b}");
        }
        let grids = preconditioners::lambda_grids(&shape, &lams).unwrap();
        assert_eq!(grids.len(), shape.len());
        assert!(grids.iter().zip(&shape).all(|(g, &n)| g.len() == n));
    }
    let one = C::new(1.0, 0.0);
    assert!(matches!(
        preconditioners::from_symbol(vec![one; 6], &[2, 3], &[one]),
        Err(Error::InvalidArgument(_))
    ));
    assert!(matches!(
        preconditioners::lambda_grids(&[2, 3], &[one, one * 2.0]),
        Err(Error::InvalidArgument(_))
    ));
    let mut mu = vec![one; 6];
    mu[2] = C::new(0.0, 0.0);
    assert!(matches!(
        preconditioners::from_symbol(mu, &[2, 3], &[one, one]),
        Err(Error::Singular { .. })
    ));
}

/// scipy's M (an approximate inverse, applied as is): the optimal circulant's inverse given
/// as an operator takes the same iterations (±1) as the optimal preconditioner itself, and
/// an M of another size is an error.
#[test]
fn approximate_inverse_preconditioner() {
    let t = stencil_toeplitz(12, 4.01, [-1.0, -1.0, -1.0, -1.0]);
    let n = t.n();
    let b: Vec<C> = Rng(3).vec(n);
    let ones = vec![C::new(1.0, 0.0); 2];
    let p = preconditioners::optimal(&t, &ones).unwrap();
    let inv = std::sync::Arc::new(p.inverse().unwrap());
    let run = |pre| {
        let opts = MultilevelSolveOptions {
            method: MultilevelMethod::Cg,
            preconditioner: pre,
            ..Default::default()
        };
        t.solve_info(&b, &opts).unwrap().1
    };
    let a = run(MultilevelPreconditioner::Optimal);
    let m = run(MultilevelPreconditioner::Inverse(inv));
    assert!(a.converged && m.converged);
    assert!(a.iterations.abs_diff(m.iterations) <= 1, "{a:?} {m:?}");
    let small = MultilevelCirculant::new(vec![C::new(1.0, 0.0); 4], vec![2, 2], ones).unwrap();
    let opts = MultilevelSolveOptions {
        preconditioner: MultilevelPreconditioner::Inverse(std::sync::Arc::new(small)),
        ..Default::default()
    };
    assert!(matches!(
        t.solve_info(&b, &opts),
        Err(Error::InvalidArgument(_))
    ));
}
