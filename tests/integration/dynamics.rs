//! Dynamics against dense references (matrix powers, the matrix exponential, the explicit
//! beacon embedding), the presets' closed forms, and the paper's errata.
//!
//! Evolution tolerance: 1e-10 relative (the evolution contract). The references are dense
//! repeated squaring (discrete) and nalgebra's matrix exponential (continuous), both
//! accurate to ~1e-13 here; the intrinsic conditioning of Φ^t is t·ε in the dominant
//! eigenvalue, so t up to 1e6 fits the contract only when μ_dom is exact (|μ_dom| = 1 cases).

use crate::common::*;
use lambdacirc::dynamics::{self, Formation, Time};
use lambdacirc::presets;
use lambdacirc::{LambdaCirculant, Op};
use nalgebra::{DMatrix, DVector};

pub(crate) fn dense_power(a: &DMatrix<C>, t: u64) -> DMatrix<C> {
    let n = a.nrows();
    let mut r = DMatrix::<C>::identity(n, n);
    let mut b = a.clone();
    let mut e = t;
    while e > 0 {
        if e & 1 == 1 {
            r = &r * &b;
        }
        b = &b * &b;
        e >>= 1;
    }
    r
}

pub(crate) fn ops() -> Vec<LambdaCirculant> {
    let mut rng = Rng(5);
    let mut v = Vec::new();
    for lam in [
        C::new(1.0, 0.0),
        C::new(0.1, 0.0),
        C::new(-1.0, 0.0),
        C::i(),
        C::from_polar(0.5, 0.785),
        C::new(0.0, 0.0),
        C::new(1e-8, 0.0),
        C::new(1e6, 0.0),
    ] {
        v.push(presets::darboux(7, lam).unwrap());
        v.push(presets::centroid_gathering(7, 0.1, lam).unwrap());
        // A random contraction-ish row, scaled so that Φ^t stays representable.
        let row: Vec<C> = rng.vec(9).iter().map(|z| z * 0.2).collect();
        v.push(LambdaCirculant::new(row, lam).unwrap());
    }
    v
}

#[test]
fn discrete_evolution_matches_dense_powers() {
    let mut rng = Rng(9);
    for op in ops() {
        let p0 = rng.vec(op.n());
        let a = op.to_dense();
        for t in [1u64, 2, 7, 50, 333] {
            let want = dense_power(&a, t) * DVector::from_column_slice(&p0);
            let wn = norm(want.as_slice());
            if !(wn.is_finite() && wn > 1e-250 && wn < 1e250) {
                continue;
            }
            let got = dynamics::evolve_discrete(&op, &p0, t as i64).unwrap();
            let e = rel_err(&got, want.as_slice());
            assert!(
                e <= 1e-10,
                "λ={} t={t} route={:?} err={e:e}",
                op.lambda(),
                dynamics::route(&op)
            );
        }
    }
}

#[test]
fn large_t_costs_nothing_and_stays_exact() {
    // Darboux λ = 1: μ_0 = 1 exactly, the others decay; Φ^t p0 → centroid for t = 1e6.
    let op = presets::darboux(7, C::new(1.0, 0.0)).unwrap();
    let mut rng = Rng(1);
    let p0 = rng.vec(7);
    let got = dynamics::evolve_discrete(&op, &p0, 1_000_000).unwrap();
    let c = p0.iter().sum::<C>() / 7.0;
    let want = vec![c; 7];
    assert!(rel_err(&got, &want) <= 1e-12);
    // Bounded rotation, |μ| = 1 (λ = 1, m = e_1: Φ is the cyclic shift, Φ^7 = I). A
    // double-precision μ_l = e^{−2πil/7} carries ~t·1e-16 into μ^t (before the double-double
    // refinement this case failed a 1e-10 bound at t = 1e6 and passed 1e-9); here 1e-13.
    let shift = LambdaCirculant::new(
        (0..7)
            .map(|k| C::new(if k == 1 { 1.0 } else { 0.0 }, 0.0))
            .collect(),
        C::new(1.0, 0.0),
    )
    .unwrap();
    let want = dynamics::evolve_discrete(&shift, &p0, 3).unwrap();
    let t = 7 * 142_857 + 3; // = 1_000_002
    let got = dynamics::evolve_discrete(&shift, &p0, t).unwrap();
    assert!(
        rel_err(&got, &want) <= 1e-13,
        "t={t}: {:e}",
        rel_err(&got, &want)
    );
    // A rotating, non-root-of-unity spectrum on the unit circle: Φ = e^{i}·I + 0 (m = e^{i}e_0)
    // is trivial, so use a circulant with |μ_dom| = 1 exactly: m = (e^{0.3i}, 0, …) has
    // μ_l = e^{0.3i} for all l; Φ^t p0 = e^{0.3it} p0.
    let rot = LambdaCirculant::new(
        (0..7)
            .map(|k| {
                if k == 0 {
                    C::from_polar(1.0, 0.3)
                } else {
                    C::new(0.0, 0.0)
                }
            })
            .collect(),
        C::new(1.0, 0.0),
    )
    .unwrap();
    let got = dynamics::evolve_discrete(&rot, &p0, 1_000_000).unwrap();
    let z = C::from_polar(1.0, 0.3);
    // Reference: (e^{0.3i})^t by binary powering in double-double inside the test oracle,
    // i.e. the exact power of the *stored* double e^{0.3i}.
    let mut acc = (Dd(1.0, 0.0), Dd(0.0, 0.0));
    let mut base = (Dd(z.re, 0.0), Dd(z.im, 0.0));
    let mut e = 1_000_000u64;
    let cmul = |a: (Dd, Dd), b: (Dd, Dd)| {
        let re = Dd::default()
            .add_prod(a.0 .0, b.0 .0)
            .add_prod(a.0 .0, b.0 .1)
            .add_prod(a.0 .1, b.0 .0)
            .add_prod(-a.1 .0, b.1 .0)
            .add_prod(-a.1 .0, b.1 .1)
            .add_prod(-a.1 .1, b.1 .0);
        let im = Dd::default()
            .add_prod(a.0 .0, b.1 .0)
            .add_prod(a.0 .0, b.1 .1)
            .add_prod(a.0 .1, b.1 .0)
            .add_prod(a.1 .0, b.0 .0)
            .add_prod(a.1 .0, b.0 .1)
            .add_prod(a.1 .1, b.0 .0);
        (re, im)
    };
    while e > 0 {
        if e & 1 == 1 {
            acc = cmul(acc, base);
        }
        base = cmul(base, base);
        e >>= 1;
    }
    let zt = C::new(acc.0.value(), acc.1.value());
    let want: Vec<C> = p0.iter().map(|p| p * zt).collect();
    assert!(
        rel_err(&got, &want) <= 1e-12,
        "rotation t=1e6: {:e}",
        rel_err(&got, &want)
    );
    // Negative times invert.
    let back = dynamics::evolve_discrete(
        &shift,
        &dynamics::evolve_discrete(&shift, &p0, t).unwrap(),
        -t,
    )
    .unwrap();
    assert!(rel_err(&back, &p0) <= 1e-13);
}

#[test]
fn continuous_evolution_matches_expm() {
    let mut rng = Rng(13);
    for lam in [
        C::new(1.0, 0.0),
        C::new(-1.0, 0.0),
        C::i(),
        C::new(0.0, 0.0),
        C::new(1e-9, 0.0),
        C::new(0.3, 0.2),
        C::new(1e5, 0.0),
    ] {
        for op in [
            presets::cyclic_pursuit(7, lam, 0.2).unwrap(),
            LambdaCirculant::new(rng.vec(6), lam).unwrap(),
        ] {
            let p0 = rng.vec(op.n());
            for t in [0.1, 1.0, 3.7] {
                let a = op.to_dense() * C::new(t, 0.0);
                let want = a.exp() * DVector::from_column_slice(&p0);
                let wn = norm(want.as_slice());
                if !(wn.is_finite() && wn < 1e250 && wn > 1e-250) {
                    continue;
                }
                let got = dynamics::evolve_continuous(&op, &p0, t).unwrap();
                let e = rel_err(&got, want.as_slice());
                assert!(e <= 1e-10, "λ={lam} t={t} err={e:e}");
            }
        }
    }
}

#[test]
fn trajectory_streams_the_same_configurations() {
    let mut rng = Rng(2);
    for lam in [C::new(1.0, 0.0), C::i(), C::new(0.0, 0.0)] {
        let op = presets::darboux(8, lam).unwrap();
        let p0 = rng.vec(8);
        let traj: Vec<Vec<C>> = dynamics::Trajectory::discrete(&op, &p0, 150)
            .unwrap()
            .map(|r| r.unwrap())
            .collect();
        assert_eq!(traj.len(), 151);
        for (t, p) in traj.iter().enumerate().step_by(37) {
            let want = dynamics::evolve_discrete(&op, &p0, t as i64).unwrap();
            assert!(rel_err(p, &want) <= 1e-12, "λ={lam} t={t}");
        }
        let pc = presets::cyclic_pursuit(8, lam, 0.1).unwrap();
        let tr: Vec<Vec<C>> = dynamics::Trajectory::continuous(&pc, &p0, 70, 0.05)
            .unwrap()
            .map(|r| r.unwrap())
            .collect();
        let want = dynamics::evolve_continuous(&pc, &p0, 70.0 * 0.05).unwrap();
        assert!(rel_err(&tr[70], &want) <= 1e-11);
    }
}

#[test]
fn modes_round_trip_and_diagonalise() {
    let mut rng = Rng(4);
    let op = LambdaCirculant::new(rng.vec(10), C::new(0.4, -0.7)).unwrap();
    let p = rng.vec(10);
    let pt = dynamics::modes(&op, &p).unwrap();
    assert!(rel_err(&dynamics::from_modes(&op, &pt).unwrap(), &p) <= 1e-14);
    // P̃(ΦP) = μ ⊙ P̃(P).
    let q = dynamics::modes(&op, &op.apply(&p, Op::Plain).unwrap()).unwrap();
    let want: Vec<C> = pt
        .iter()
        .zip(op.eigenvalues())
        .map(|(a, m)| a * m)
        .collect();
    assert!(rel_err(&q, &want) <= 1e-13);
}

#[test]
fn modal_evolution_keeps_the_ellipse_where_iteration_drifts() {
    // λ = 1, N = 5 midpoint (Darboux) evolution, 300 steps: the deviation from the centroid is
    // ~cos(π/5)^300 ≈ 1e-28 of the centroid, far below rounding of P itself.
    let op = presets::darboux(5, C::new(1.0, 0.0)).unwrap();
    let mut rng = Rng(21);
    let p0 = rng.vec(5);
    let mut p = p0.clone();
    for _ in 0..300 {
        p = op.apply(&p, Op::Plain).unwrap();
    }
    let c = p0.iter().sum::<C>() / 5.0;
    let naive: Vec<C> = p.iter().map(|z| z - c).collect();
    let modal =
        dynamics::evolve_modes(&op, &p0, Time::Discrete, 300.0, Some(&[1, 2, 3, 4])).unwrap();
    assert_eq!(
        dynamics::classify(&modal, 1e-6).unwrap().0,
        Formation::Ellipse
    );
    assert_ne!(
        dynamics::classify(&naive, 1e-6).unwrap().0,
        Formation::Ellipse
    );
    // And the modal deviation is the tied pair 1, 4 only (|μ_1| = |μ_4| = cos(π/5)).
    let a = dynamics::asymptotics(&op, Time::Discrete, Some(&p0), None).unwrap();
    let arr = a.arrival.unwrap();
    assert_eq!(arr.dominant_modes, vec![1, 4]);
    assert!((arr.rate - (std::f64::consts::PI / 5.0).cos()).abs() < 1e-15);
}

#[test]
fn beacon_matches_the_dense_embedding() {
    let mut rng = Rng(8);
    let n = 6;
    let op = LambdaCirculant::new(
        rng.vec(n).iter().map(|z| z * 0.3).collect(),
        C::new(0.5, 0.5),
    )
    .unwrap();
    let p0 = rng.vec(n);
    let b = C::new(2.0, -1.0);
    let a = op.to_dense();
    let phi1 = &a * DVector::from_element(n, C::new(1.0, 0.0));
    // Discrete: [[Φ, (I−Φ)1], [0, 1]].
    let mut e = DMatrix::<C>::zeros(n + 1, n + 1);
    e.view_mut((0, 0), (n, n)).copy_from(&a);
    for j in 0..n {
        e[(j, n)] = C::new(1.0, 0.0) - phi1[j];
    }
    e[(n, n)] = C::new(1.0, 0.0);
    let mut v = DVector::from_element(n + 1, b);
    v.rows_mut(0, n).copy_from(&DVector::from_column_slice(&p0));
    let want = dense_power(&e, 9) * &v;
    let got = dynamics::evolve_about_beacon(&op, &p0, b, 9.0, Time::Discrete).unwrap();
    assert!(rel_err(&got, &want.as_slice()[..n]) <= 1e-12);
    assert!((want[n] - b).norm() < 1e-14);
    // Continuous: [[Φ, −Φ1], [0, 0]].
    let mut e = DMatrix::<C>::zeros(n + 1, n + 1);
    e.view_mut((0, 0), (n, n)).copy_from(&a);
    for j in 0..n {
        e[(j, n)] = -phi1[j];
    }
    let want = (e * C::new(1.3, 0.0)).exp() * &v;
    let got = dynamics::evolve_about_beacon(&op, &p0, b, 1.3, Time::Continuous).unwrap();
    assert!(rel_err(&got, &want.as_slice()[..n]) <= 1e-12);
    // The paper's alternative z = 1, s = −Φ1 (erratum E3) is not similarity invariant: its
    // augmented matrix does not map 1 to 1 (it maps the agents' entries to 0).
    let mut e_paper = DMatrix::<C>::zeros(n + 1, n + 1);
    e_paper.view_mut((0, 0), (n, n)).copy_from(&a);
    for j in 0..n {
        e_paper[(j, n)] = -phi1[j];
    }
    e_paper[(n, n)] = C::new(1.0, 0.0);
    let ones = DVector::from_element(n + 1, C::new(1.0, 0.0));
    let image = &e_paper * &ones;
    assert!((image - &ones).norm() > 1.0);
}

#[test]
fn moving_beacon_steers() {
    let op = presets::darboux(5, C::new(0.5, 0.0)).unwrap();
    let p0 = vec![C::new(0.0, 0.0); 5];
    let path: Vec<C> = (0..200).map(|t| C::new(t as f64 * 0.01, 0.0)).collect();
    let traj: Vec<Vec<C>> = dynamics::BeaconTrajectory::new(&op, &p0, &path)
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    assert_eq!(traj.len(), 201);
    // Step by step against the definition.
    let ones = vec![C::new(1.0, 0.0); 5];
    let g: Vec<C> = op
        .apply(&ones, Op::Plain)
        .unwrap()
        .iter()
        .map(|v| C::new(1.0, 0.0) - v)
        .collect();
    let mut p = p0.clone();
    for &b in &path {
        p = op
            .apply(&p, Op::Plain)
            .unwrap()
            .iter()
            .zip(&g)
            .map(|(a, g)| a + g * b)
            .collect();
    }
    assert!(rel_err(&traj[200], &p) <= 1e-13);
    // The swarm follows the beacon with a lag: its centroid ends near the last beacon point.
    let c = traj[200].iter().sum::<C>() / 5.0;
    assert!((c - path[199]).norm() < 0.2);
}

#[test]
fn preset_closed_forms_match_eigenvalues_and_dense() {
    for lam in [
        C::new(1.0, 0.0),
        C::new(0.1, 0.0),
        C::new(-1.0, 0.0),
        C::i(),
        -C::i(),
        C::from_polar(0.5, std::f64::consts::FRAC_PI_4),
        C::from_polar(0.5, 5.0 * std::f64::consts::FRAC_PI_4),
        C::new(2.0, 0.0),
    ] {
        for n in [5usize, 7, 8] {
            let close = |a: &[C], b: &[C]| {
                a.iter()
                    .zip(b)
                    .all(|(x, y)| (x - y).norm() <= 1e-14 * (1.0 + y.norm()))
            };
            let d = presets::darboux(n, lam).unwrap();
            assert!(close(
                d.eigenvalues(),
                &presets::darboux_eigenvalues(n, lam).unwrap()
            ));
            let g = presets::centroid_gathering(n, 0.1, lam).unwrap();
            let bf = C::new(0.9 / (n as f64 - 1.0), 0.0);
            assert!(close(
                g.eigenvalues(),
                &presets::centroid_gathering_eigenvalues(n, C::new(0.1, 0.0), bf, lam).unwrap()
            ));
            let p = presets::cyclic_pursuit(n, lam, 0.3).unwrap();
            assert!(close(
                p.eigenvalues(),
                &presets::cyclic_pursuit_eigenvalues(n, lam, 0.3).unwrap()
            ));
            // And each closed form is a spectrum of the dense matrix: det(Φ − μI) ≈ 0, checked
            // by Φv = μv for the mode vector v_k = z_l^k.
            for op in [&d, &g, &p] {
                let a = op.to_dense();
                let gamma = op.gamma();
                for l in 0..n {
                    let z = gamma
                        * C::from_polar(1.0, -2.0 * std::f64::consts::PI * l as f64 / n as f64);
                    let v = DVector::from_iterator(n, (0..n).map(|k| z.powi(k as i32)));
                    let r = &a * &v - &v * op.eigenvalues()[l];
                    assert!(r.norm() <= 1e-13 * v.norm() * (1.0 + a.norm()));
                }
            }
        }
    }
}
