//! P_α⁻¹ and K of the stage form against dense references.

use super::*;
use crate::paradiag::collocation::{Family, Tableau};
use nalgebra::DMatrix;

/// max_i |want_i − got_i| and max_i |want_i|.
fn max_error(want: &[C], got: &[C]) -> (f64, f64) {
    let err = want
        .iter()
        .zip(got)
        .map(|(w, y)| (w - y).norm())
        .fold(0.0, f64::max);
    (err, want.iter().map(|w| w.norm()).fold(0.0, f64::max))
}

fn cr(x: f64) -> C {
    C::new(x, 0.0)
}

/// The collocation terms of the module documentation for a tableau and Δt.
fn collocation_terms(t: &Tableau, n_t: usize, dt: f64) -> Vec<StageTerm> {
    let s = t.stages();
    let q: Vec<C> = t.q().iter().map(|&x| cr(dt * x)).collect();
    let q1b: Vec<C> = (0..s * s)
        .map(|ij| cr(dt * (t.q()[ij] - t.b()[ij % s])))
        .collect();
    let eye: Vec<C> = (0..s * s)
        .map(|ij| cr(f64::from(ij % (s + 1) == 0)))
        .collect();
    let mut e0 = vec![cr(0.0); n_t];
    e0[0] = cr(1.0);
    let mut e1 = vec![cr(0.0); n_t];
    if n_t > 1 {
        e1[1] = cr(-1.0);
    }
    vec![
        StageTerm {
            column: e0.clone(),
            stage: eye.clone(),
            spatial: Spatial::Mass,
        },
        StageTerm {
            column: e0,
            stage: q,
            spatial: Spatial::Stiffness,
        },
        StageTerm {
            column: e1.clone(),
            stage: eye,
            spatial: Spatial::Mass,
        },
        StageTerm {
            column: e1,
            stage: q1b,
            spatial: Spatial::Stiffness,
        },
    ]
}

/// Dense P_α = Σ_j C_j(α) ⊗ S_j ⊗ diag(m or a).
fn dense(terms: &[StageTerm], s: usize, m: &[C], a: &[C], alpha: C) -> DMatrix<C> {
    let n_t = terms[0].column.len();
    let n_x = m.len();
    let n = n_t * s * n_x;
    let mut p = DMatrix::<C>::zeros(n, n);
    for t in terms {
        let diag = if t.spatial == Spatial::Mass { m } else { a };
        for r in 0..n_t {
            for c in 0..n_t {
                let d = (r + n_t - c) % n_t;
                let bc = t.column[d] * if r < c { alpha } else { cr(1.0) };
                for i in 0..s {
                    for j in 0..s {
                        for x in 0..n_x {
                            p[((r * s + i) * n_x + x, (c * s + j) * n_x + x)] +=
                                bc * t.stage[i * s + j] * diag[x];
                        }
                    }
                }
            }
        }
    }
    p
}

// P_α⁻¹ against the dense inverse for Gauss, Radau IIA and Lobatto IIIC, s ≤ 4, real and
// complex α: relative error ≤ 1e-12 (ε·cond(V)·cond(W)·cond(P) stays below 1e-13 at
// these sizes: cond(V) ≤ 1e2, cond(W) ≤ 10, cond(P) ≤ 1e2).
#[test]
fn inverse_matches_dense() {
    let n_t = 5;
    let m: Vec<C> = [1.0, 1.3, 0.8].map(cr).to_vec();
    let a: Vec<C> = [4.0, 9.0, 20.0].map(cr).to_vec();
    for (family, s) in [
        (Family::Gauss, 1),
        (Family::Gauss, 2),
        (Family::Gauss, 3),
        (Family::RadauIIA, 2),
        (Family::RadauIIA, 4),
        (Family::LobattoIIIC, 3),
    ] {
        for alpha in [cr(1e-2), C::new(0.0, 0.3), cr(-0.5)] {
            let t = Tableau::new(family, s).unwrap();
            let terms = collocation_terms(&t, n_t, 0.1);
            let modes = StageModes::new(n_t, s, &terms, alpha).unwrap();
            let r: Vec<C> = (0..n_t * s * 3)
                .map(|i| C::new((i as f64 * 0.7).sin(), (i as f64 * 1.3).cos()))
                .collect();
            let y = modes.solve_diagonal(&r, &m, &a).unwrap();
            let p = dense(&terms, s, &m, &a, alpha);
            let want = p.lu().solve(&nalgebra::DVector::from_vec(r)).unwrap();
            let (err, size) = max_error(want.as_slice(), &y);
            assert!(err <= 1e-12 * size, "{family:?} s={s} α={alpha}: {err:e}");
            assert!(
                modes.condition() < 10.0,
                "{family:?} s={s}: {}",
                modes.condition()
            );
        }
    }
}

// For α → 0 P_α tends to K, so P_α⁻¹ of the all-at-once right-hand side is the
// sequential collocation solution: u' = −M⁻¹Au with diagonal M, A, stepped by
// (I ⊗ M + ΔtQ ⊗ A)Y_n = 1 ⊗ Mu_n, u_{n+1} = u_n − Δt·Σ_j b_j M⁻¹A Y_{n,j}.
// P_α − K is α times the wrapped corner terms, so the difference is linear in α while α
// stays above the round-off floor ε·cond(V) (≈ 1e-9 at α = 1e-8, N_t = 6): measured
// 0.40·α for the three methods at α = 1e-4, 1e-6, 1e-8 (‖u‖ ≈ 1), so ≤ 0.5·α; a wrong
// stage factor leaves an O(1) difference.
#[test]
fn small_alpha_gives_sequential_stepping() {
    let (n_t, dt) = (6, 0.05);
    let m: Vec<C> = [1.0, 2.0].map(cr).to_vec();
    let a: Vec<C> = [3.0, 50.0].map(cr).to_vec();
    let u0 = [cr(1.0), cr(-0.5)];
    for (family, s) in [
        (Family::Gauss, 3),
        (Family::RadauIIA, 3),
        (Family::LobattoIIIC, 2),
    ] {
        let t = Tableau::new(family, s).unwrap();
        // Sequential: per point x the s×s system (I·m + ΔtQ·a) y = 1·m·u.
        let mut want = Vec::new();
        let mut u = u0;
        for _ in 0..n_t {
            let mut step = vec![cr(0.0); s * 2];
            for x in 0..2 {
                let mut k = DMatrix::<C>::zeros(s, s);
                for i in 0..s {
                    for j in 0..s {
                        k[(i, j)] =
                            cr(dt * t.q()[i * s + j]) * a[x] + if i == j { m[x] } else { cr(0.0) };
                    }
                }
                let rhs = nalgebra::DVector::from_element(s, m[x] * u[x]);
                let y = k.lu().solve(&rhs).unwrap();
                let mut next = u[x];
                for j in 0..s {
                    step[j * 2 + x] = y[j];
                    next -= cr(dt * t.b()[j]) * a[x] / m[x] * y[j];
                }
                u[x] = next;
            }
            want.extend(step);
        }
        // All-at-once: R_0 = 1 ⊗ M u0, the other steps 0.
        let mut r = vec![cr(0.0); n_t * s * 2];
        for i in 0..s {
            for x in 0..2 {
                r[i * 2 + x] = m[x] * u0[x];
            }
        }
        let terms = collocation_terms(&t, n_t, dt);
        for alpha in [1e-4, 1e-6, 1e-8] {
            let modes = StageModes::new(n_t, s, &terms, cr(alpha)).unwrap();
            let y = modes.solve_diagonal(&r, &m, &a).unwrap();
            let (err, _) = max_error(&want, &y);
            assert!(err <= 0.5 * alpha, "{family:?} s={s} α={alpha:e}: {err:e}");
        }
    }
}

// The table of the module documentation (the same figures as LAPACK's zgeev through
// numpy): max_k cond₁(W_k) at N_t = 64 lies in [0.9s, 11) for s ≤ 5 (largest 10.3).
#[test]
fn eigenvector_conditions_as_documented() {
    for family in [Family::Gauss, Family::RadauIIA, Family::LobattoIIIC] {
        for s in family_min(family)..=5 {
            let t = Tableau::new(family, s).unwrap();
            for alpha in [1e-1, 1e-4, 1e-8] {
                let terms = collocation_terms(&t, 64, 0.01);
                let c = StageModes::new(64, s, &terms, cr(alpha))
                    .unwrap()
                    .condition();
                let table = 0.9 * s as f64..11.0; // every entry lies in [0.9s, 11)
                assert!(table.contains(&c), "{family:?} s={s} α={alpha:e}: {c}");
            }
        }
    }
}

fn family_min(f: Family) -> usize {
    if f == Family::LobattoIIIC {
        2
    } else {
        1
    }
}

#[test]
fn bad_inputs_are_errors() {
    let t = Tableau::new(Family::RadauIIA, 2).unwrap();
    let terms = collocation_terms(&t, 4, 0.1);
    assert!(StageModes::new(4, 0, &terms, cr(1e-3)).is_err());
    assert!(StageModes::new(4, 3, &terms, cr(1e-3)).is_err()); // 2×2 stage matrices
    assert!(StageModes::new(4, 2, &terms[..1], cr(1e-3)).is_err()); // no stiffness term
    let mut nan = terms.clone();
    nan[1].stage[0] = C::new(f64::NAN, 0.0);
    assert!(StageModes::new(4, 2, &nan, cr(1e-3)).is_err());
    let modes = StageModes::new(4, 2, &terms, cr(1e-3)).unwrap();
    let r = vec![cr(1.0); 4 * 2 * 3];
    assert!(modes
        .solve_diagonal(&r, &[cr(1.0); 3], &[cr(1.0); 2])
        .is_err());
    assert!(modes
        .solve_diagonal(&r[1..], &[cr(1.0); 3], &[cr(1.0); 3])
        .is_err());
    // A defective stage matrix (a Jordan block): refused with the mode named.
    let jordan = vec![
        StageTerm {
            column: vec![cr(1.0), cr(0.0)],
            stage: vec![cr(1.0), cr(0.0), cr(0.0), cr(1.0)],
            spatial: Spatial::Mass,
        },
        StageTerm {
            column: vec![cr(1.0), cr(0.0)],
            stage: vec![cr(1.0), cr(1.0), cr(0.0), cr(1.0)],
            spatial: Spatial::Stiffness,
        },
    ];
    let e = StageModes::new(2, 2, &jordan, cr(1e-3)).unwrap_err();
    assert!(e.to_string().contains("time mode 0"), "{e}");
}

// K U against the dense K (the α = 0 completion of the dense P_α): relative error ≤ 1e-14,
// a few ε per term (J = 4 terms of s ≤ 3 stage entries, each product formed once; the time
// products are FFT-based, error ≈ ε·log₂(2N_t)).
#[test]
fn product_matches_dense() {
    let n_t = 7;
    let m: Vec<C> = [1.0, 0.5].map(cr).to_vec();
    let a: Vec<C> = [2.0, 30.0].map(cr).to_vec();
    for (family, s) in [
        (Family::Gauss, 2),
        (Family::RadauIIA, 3),
        (Family::LobattoIIIC, 3),
    ] {
        let t = Tableau::new(family, s).unwrap();
        let terms = collocation_terms(&t, n_t, 0.2);
        let k = StageAllAtOnce::new(s, &terms, &m, &a).unwrap();
        let u: Vec<C> = (0..k.size())
            .map(|i| C::new((i as f64 * 0.37).cos(), (i as f64 * 0.11).sin()))
            .collect();
        let y = k.apply(&u).unwrap();
        let want = dense(&terms, s, &m, &a, cr(0.0)) * nalgebra::DVector::from_vec(u);
        let (err, size) = max_error(want.as_slice(), &y);
        assert!(err <= 1e-14 * size, "{family:?} s={s}: {err:e}");
    }
    let t = Tableau::new(Family::Gauss, 2).unwrap();
    let terms = collocation_terms(&t, n_t, 0.2);
    assert!(StageAllAtOnce::new(2, &terms, &m, &a[..1]).is_err());
    let k = StageAllAtOnce::new(2, &terms, &m, &a).unwrap();
    assert!(k.apply(&[cr(1.0); 3]).is_err());
    let mut bad = vec![cr(1.0); k.size()];
    bad[3] = C::new(f64::INFINITY, 0.0);
    assert!(k.apply(&bad).is_err());
}

// The tiled one-pass solve_diagonal (tiles of up to 32 points with all their stages) against
// the generic path (the two halves around caller-made divisions) on grids of several tiles
// and a ragged last tile: the same operations in another order, so equal to within the
// rounding of P_α⁻¹, ε·cond(V)·cond(W) (measured up to 5.4e-13 relative for Lobatto IIIC
// s = 5, N_t = 64, α = 1e-3, where that floor is 2e-12; bound 10× it); a wrong stage or
// point offset in a tile gives O(1).
#[test]
fn tiled_diagonal_solve_matches_the_generic_path() {
    for (family, s) in [
        (Family::RadauIIA, 1),
        (Family::Gauss, 2),
        (Family::LobattoIIIC, 5),
    ] {
        for (n_t, n_x) in [(8, 70), (64, 33), (1, 5)] {
            let t = Tableau::new(family, s).unwrap();
            let terms = collocation_terms(&t, n_t, 0.05);
            let modes = StageModes::new(n_t, s, &terms, cr(1e-3)).unwrap();
            let m: Vec<C> = (0..n_x).map(|x| cr(1.0 + 0.1 * (x as f64).cos())).collect();
            let a: Vec<C> = (0..n_x).map(|x| C::new(1.0 + x as f64, 0.2)).collect();
            let r: Vec<C> = (0..n_t * s * n_x)
                .map(|i| C::new((i as f64 * 0.37).sin(), (i as f64 * 0.11).cos()))
                .collect();
            let got = modes.solve_diagonal(&r, &m, &a).unwrap();
            let mut want = vec![cr(0.0); r.len()];
            let lam = modes.shifts().to_vec();
            modes
                .apply_inverse_with(&r, n_x, &mut want, |k, i, y| {
                    for ((v, mi), ai) in y.iter_mut().zip(&m).zip(&a) {
                        *v /= mi + lam[k * s + i] * ai;
                    }
                    Ok(())
                })
                .unwrap();
            let (err, size) = max_error(&want, &got);
            let floor = f64::EPSILON * modes.transform().condition() * modes.condition();
            assert!(
                err <= 10.0 * floor * size,
                "{family:?} s={s} ({n_t}, {n_x}): {err:e}"
            );
        }
    }
    // a singular shifted system is named: M + λA = 0 at point 0 for a = −m/λ_{0,0}
    let t = Tableau::new(Family::Gauss, 2).unwrap();
    let terms = collocation_terms(&t, 4, 0.1);
    let modes = StageModes::new(4, 2, &terms, cr(1e-2)).unwrap();
    let lam = modes.shifts()[0];
    let m = vec![cr(1.0); 3];
    let a = vec![-cr(1.0) / lam, cr(1.0), cr(1.0)];
    let err = modes
        .solve_diagonal(&vec![cr(1.0); 4 * 2 * 3], &m, &a)
        .unwrap_err();
    assert!(
        matches!(
            err,
            Error::ShiftedSingular {
                mode: 0,
                index: 0,
                ..
            }
        ),
        "{err}"
    );
}
