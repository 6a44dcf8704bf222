//! ParaDiag's range and errors: the overflow-safe division of extreme denominators, every
//! bad input named, and the α beyond the round-off bound refused (the dense references and
//! tolerances are those of `paradiag.rs`).

use crate::common::{Rng, C};
use crate::paradiag::{apply_p, c, diff, heat, log2, norm, EPS};
use lambdacirc::paradiag::{
    time_products, AllAtOnce, DiagonalPreconditioner, TimeTransform, MAX_ROUNDOFF,
};
use lambdacirc::Error;
use proptest::prelude::*;

/// Power-of-two scaling of the spatial blocks (2^−600, so |Σ_j d a|² underflows and the
/// overflow-safe division runs) scales the result exactly.
#[test]
fn extreme_denominators_take_the_safe_division() {
    let mut rng = Rng(29);
    let (nt, nx) = (8, 5);
    let (cols, diags) = heat(nt, nx, 0.3);
    let s = 2f64.powi(-600);
    let tiny: Vec<Vec<C>> = diags
        .iter()
        .map(|a| a.iter().map(|z| z * s).collect())
        .collect();
    let r = rng.vec(nt * nx);
    let rs: Vec<C> = r.iter().map(|z| z * s).collect();
    let p = DiagonalPreconditioner::new(&cols, &diags, c(0.1)).unwrap();
    let q = DiagonalPreconditioner::new(&cols, &tiny, c(0.1)).unwrap();
    let (y, ys) = (p.solve(&r).unwrap(), q.solve(&rs).unwrap());
    assert!(
        diff(&y, &ys) <= 4.0 * EPS * norm(&y),
        "{:e}",
        diff(&y, &ys) / norm(&y)
    );
}

#[test]
fn errors_name_the_problem() {
    let one = vec![c(1.0), c(0.0), c(0.0), c(0.0)];
    let minus_shift = vec![c(0.0), c(1.0), c(0.0), c(0.0)];
    let cols = vec![one.clone(), minus_shift.clone()];
    let diags = vec![vec![c(2.0), c(-1.0), c(3.0)], vec![c(1.0); 3]];
    // α = 0, non-finite α, N_t = 0.
    for alpha in [c(0.0), c(f64::NAN), C::new(1.0, f64::INFINITY)] {
        let e = TimeTransform::new(4, alpha).unwrap_err();
        assert!(
            matches!(e, Error::InvalidArgument(ref m) if m.contains("alpha")),
            "{e}"
        );
        assert!(DiagonalPreconditioner::new(&cols, &diags, alpha).is_err());
    }
    assert!(TimeTransform::new(0, c(0.1))
        .unwrap_err()
        .to_string()
        .contains("N_t = 0"));
    // A huge N_t is TooLarge before anything is allocated or planned.
    assert!(matches!(
        TimeTransform::new(1 << 58, c(0.1)),
        Err(Error::TooLarge { .. })
    ));
    let t = TimeTransform::new(4, c(0.1)).unwrap();
    let mut out = vec![c(0.0); 8];
    assert!(matches!(
        t.to_modes(&[c(0.0); 8], usize::MAX / 2, &mut out),
        Err(Error::TooLarge { .. })
    ));
    assert!(matches!(
        time_products(&cols, &[c(0.0); 8], usize::MAX / 2),
        Err(Error::TooLarge { .. })
    ));
    // Mismatched sizes.
    let e = t.to_modes(&[c(0.0); 7], 2, &mut out).unwrap_err();
    assert!(e.to_string().contains("has 7 values"), "{e}");
    let e = t.from_modes(&[c(0.0); 8], 2, &mut [c(0.0); 9]).unwrap_err();
    assert_eq!(
        e,
        Error::LengthMismatch {
            expected: 8,
            actual: 9
        }
    );
    assert_eq!(
        t.shifts(&[c(1.0); 3]).unwrap_err(),
        Error::LengthMismatch {
            expected: 4,
            actual: 3
        }
    );
    let e =
        DiagonalPreconditioner::new(&[one.clone(), vec![c(1.0); 3]], &diags, c(0.1)).unwrap_err();
    assert!(e.to_string().contains("columns[1] has length 3"), "{e}");
    let e = DiagonalPreconditioner::new(&cols, &diags[..1], c(0.1)).unwrap_err();
    assert!(e.to_string().contains("2 columns but 1 diagonals"), "{e}");
    let e = DiagonalPreconditioner::new(&cols, &[diags[0].clone(), vec![c(1.0); 2]], c(0.1))
        .unwrap_err();
    assert!(e.to_string().contains("diagonals[1] has length 2"), "{e}");
    let e = DiagonalPreconditioner::new(&[], &[], c(0.1)).unwrap_err();
    assert!(e.to_string().contains("no columns"), "{e}");
    let e = DiagonalPreconditioner::new(
        &cols,
        &[diags[0].clone(), vec![c(1.0), c(f64::NAN), c(1.0)]],
        c(0.1),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("diagonals[1] holds a non-finite value (NaN or inf) at index 1"),
        "{e}"
    );
    let e = AllAtOnce::new(&cols, &diags[..1]).unwrap_err();
    assert!(e.to_string().contains("2 columns but 1 diagonals"), "{e}");
    // Singular: with α = 1, mode 2 of the down-shift is d = ω² = −1, and a_0 = −1 + 1·1 … :
    // Σ_j d_{j,2} a_j[1] = 1·(−1) + (−1)·(1)? — the shift column c_1 = e_1 has d_{1,k} = ω^k,
    // so at k = 2: −1 + (−1)·1 = −2; at k = 0: −1 + 1 = 0 → mode 0, index 1.
    let e = DiagonalPreconditioner::new(&cols, &diags, c(1.0)).unwrap_err();
    match &e {
        Error::ShiftedSingular {
            mode,
            index,
            shifts,
            ..
        } => {
            assert_eq!((*mode, *index), (0, 1));
            assert_eq!(shifts.len(), 2);
        }
        _ => panic!("{e}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("time mode k = 0")
            && msg.contains("spatial index i = 1")
            && msg.contains("shift coefficients d_k = (1e0+0e0i, 1e0+0e0i)"),
        "{msg}"
    );
    // Mode 2 (d_{1,2} = ω² = −1) with a_0[2] = 1.
    let e = DiagonalPreconditioner::new(
        &cols,
        &[vec![c(2.0), c(3.0), c(1.0)], vec![c(1.0); 3]],
        c(1.0),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::ShiftedSingular {
                mode: 2,
                index: 2,
                ..
            }
        ),
        "{e}"
    );
    // Non-finite input, overflowing result.
    let p =
        DiagonalPreconditioner::new(&cols, &[vec![c(2.0); 3], vec![c(1.0); 3]], c(0.5)).unwrap();
    let mut r = vec![c(1.0); 12];
    r[5] = C::new(0.0, f64::INFINITY);
    assert_eq!(
        p.solve(&r).unwrap_err(),
        Error::NonFinite {
            what: "r",
            index: 5
        }
    );
    let tiny =
        DiagonalPreconditioner::new(&cols, &[vec![c(1e-300); 3], vec![c(1e-301); 3]], c(0.5))
            .unwrap();
    assert!(matches!(
        tiny.solve(&[c(1e300); 12]),
        Err(Error::Overflow { .. })
    ));
    let e = p.solve(&[c(1.0); 11]).unwrap_err();
    assert!(e.to_string().contains("has 11 values"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// P_α⁻¹(P_α u) = u at the floor for random sizes, α (modulus 1e-8…2, any argument) and
    /// well-conditioned shifted systems.
    #[test]
    fn prop_inverse_round_trip(
        nt in 1usize..40,
        nx in 1usize..24,
        lmag in -8.0f64..0.3,
        arg in -std::f64::consts::PI..std::f64::consts::PI,
        seed in 0u64..1000,
    ) {
        let alpha = C::from_polar(10f64.powf(lmag), arg);
        let (cols, diags) = heat(nt, nx, 0.5);
        let p = DiagonalPreconditioner::new(&cols, &diags, alpha).unwrap();
        let u = Rng(seed).vec(nt * nx);
        let pu = apply_p(&cols, &diags, alpha, &u, nx);
        let e = diff(&p.solve(&pu).unwrap(), &u) / norm(&u);
        let cond_d = 1.0 / (1.0 - alpha.norm().powf(1.0 / nt as f64)).abs().max(0.5 * 0.2 / (nx + 1) as f64);
        let tol = 8.0 * EPS * (1.0 + log2(nt) + nt as f64) * p.transform().condition() * cond_d.min(1e3);
        prop_assert!(e <= tol, "e = {:e} > {:e}", e, tol);
        // The modes round trip.
        let t = p.transform();
        let (mut m, mut back) = (vec![c(0.0); nt * nx], vec![c(0.0); nt * nx]);
        t.to_modes(&u, nx, &mut m).unwrap();
        t.from_modes(&m, nx, &mut back).unwrap();
        let e = diff(&back, &u) / norm(&u);
        prop_assert!(e <= 8.0 * EPS * (1.0 + log2(nt)) * t.condition());
    }
}

/// An α whose round-off floor ε·cond(V) exceeds MAX_ROUNDOFF is refused with a message that
/// states α and cond(V); at the bound's edges the preconditioner still inverts P_α to within
/// its floor (so the bound refuses only what would be meaningless). Without the bound,
/// α = 1e-300 and 1e300 would be accepted and P_α⁻¹ P_α u come back 1e170–1e224 times too
/// large.
#[test]
fn alphas_beyond_the_round_off_bound_are_refused() {
    let (cols, diags) = heat(16, 3, 0.5);
    for alpha in [c(1e-300), c(1e300), c(1e-14), c(-1e14), C::new(0.0, 1e-20)] {
        let e = TimeTransform::new(16, alpha).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(e, Error::InvalidArgument(_))
                && msg.contains("cond(V)")
                && msg.contains("alpha ="),
            "{msg}"
        );
        assert!(DiagonalPreconditioner::new(&cols, &diags, alpha).is_err());
    }
    // N_t = 1 has cond(V) = 1 for every α.
    assert!(TimeTransform::new(1, c(1e-300)).is_ok());
    // Inside the bound (ε·cond(V) ≈ 2.1e-4 and 2.1e-5), the round trip meets the floor.
    for alpha in [c(1e-12), c(1e11)] {
        let nt = 16;
        let p = DiagonalPreconditioner::new(&cols, &diags, alpha).unwrap();
        assert!(EPS * p.transform().condition() <= MAX_ROUNDOFF);
        let u = Rng(5).vec(nt * 3);
        let pu = apply_p(&cols, &diags, alpha, &u, 3);
        let e = diff(&p.solve(&pu).unwrap(), &u) / norm(&u);
        // The floor c·ε·cond(V) with the c of `modes_round_trip_at_the_round_off_floor`,
        // times the shifted systems' condition (below 10 for this heat problem).
        let tol = 80.0 * EPS * (1.0 + log2(nt)) * p.transform().condition();
        assert!(e <= tol && tol < 1.0, "α={alpha}: {e:e} > {tol:e}");
    }
}
