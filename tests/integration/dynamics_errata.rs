//! The paper's errata, checked numerically, and the dynamics' invariances: similarity,
//! the pursuit regimes, planar dynamics, the scale-free classifier, exact rotations at large
//! t and the elliptic spiral of tied modes (tolerances as in `dynamics.rs`).

use crate::common::*;
use lambdacirc::dynamics::{self, Formation, Time};
use lambdacirc::presets;
use lambdacirc::{LambdaCirculant, Op};
use nalgebra::{DMatrix, DVector};

#[test]
fn erratum_centroid_gathering_general_lambda() {
    // E18: the paper's μ_l = α − β_F + β_F(λe^{−iπl} − 1)/(λ^{1/N}e^{iπl/N} − 1) is wrong for
    // l ≠ 0; the correct form is α − β_F + β_F(λ − 1)/(z_l − 1).
    let (n, alpha, lam) = (7usize, 0.1, C::new(0.5, 0.0));
    let bf = (1.0 - alpha) / (n as f64 - 1.0);
    let op = presets::centroid_gathering(n, alpha, lam).unwrap();
    let g = op.gamma();
    let l = 2;
    let paper = alpha - bf
        + bf * (lam * C::from_polar(1.0, -std::f64::consts::PI * l as f64) - 1.0)
            / (g * C::from_polar(1.0, std::f64::consts::PI * l as f64 / n as f64) - 1.0);
    assert!((paper - op.eigenvalues()[l]).norm() > 1e-2);
    let fixed =
        presets::centroid_gathering_eigenvalues(n, C::new(alpha, 0.0), C::new(bf, 0.0), lam)
            .unwrap();
    assert!((fixed[l] - op.eigenvalues()[l]).norm() < 1e-15);
}

#[test]
fn erratum_centroid_coefficient_and_exact_contraction() {
    // E14/E16: with β_F = β_B = (1−α)/(N−1), P(t+1) = ρP(t) + (1−ρ)c with ρ = (Nα−1)/(N−1)
    // (the paper writes 1 − (Nα−1)/(α−1)), and P(t) − c = ρ^t(P(0) − c) exactly.
    let (n, alpha) = (7usize, 0.1);
    let op = presets::centroid_gathering(n, alpha, C::new(1.0, 0.0)).unwrap();
    let mut rng = Rng(6);
    let p0 = rng.vec(n);
    let c = p0.iter().sum::<C>() / n as f64;
    let rho = (n as f64 * alpha - 1.0) / (n as f64 - 1.0);
    let p1 = op.apply(&p0, Op::Plain).unwrap();
    for k in 0..n {
        assert!((p1[k] - (p0[k] * rho + c * (1.0 - rho))).norm() < 1e-15);
    }
    let paper = 1.0 - (n as f64 * alpha - 1.0) / (alpha - 1.0);
    assert!((paper - (1.0 - rho)).abs() > 0.2);
    let p5 = dynamics::evolve_discrete(&op, &p0, 5).unwrap();
    for k in 0..n {
        assert!((p5[k] - c - (p0[k] - c) * rho.powi(5)).norm() < 1e-14);
    }
}

#[test]
fn erratum_darboux_negative_lambda_ties() {
    // E12: the paper's "μ_0 is the dominant eigenvalue" hides an exact tie |μ_0| = |μ_1| for
    // real λ < 0 (its own λ = −1 figure).
    let op = presets::darboux(7, C::new(-1.0, 0.0)).unwrap();
    let a = dynamics::asymptotics(&op, Time::Discrete, None, None).unwrap();
    assert_eq!(a.dominant_modes, vec![0, 1]);
    assert_eq!(a.formation, Formation::Ellipse);
    // λ = i: a single dominant mode with |z| = 1: points on a circle.
    let a = dynamics::asymptotics(
        &presets::darboux(7, C::i()).unwrap(),
        Time::Discrete,
        None,
        None,
    )
    .unwrap();
    assert_eq!(a.dominant_modes, vec![0]);
    assert_eq!(a.formation, Formation::RegularPolygon);
    // λ = 0.1: collinear; λ = e^{iπ/4}/2: spiral.
    let a = dynamics::asymptotics(
        &presets::darboux(7, C::new(0.1, 0.0)).unwrap(),
        Time::Discrete,
        None,
        None,
    )
    .unwrap();
    assert_eq!(a.formation, Formation::Collinear);
    let a = dynamics::asymptotics(
        &presets::darboux(7, C::from_polar(0.5, std::f64::consts::FRAC_PI_4)).unwrap(),
        Time::Discrete,
        None,
        None,
    )
    .unwrap();
    assert_eq!(a.formation, Formation::Spiral);
}

#[test]
fn erratum_transform_inverse_exponent() {
    // E6: the paper's T⁻¹ = F*·diag(1, γ^{−1}, …, γ^{N−1}) (last entry with the wrong sign of
    // the exponent) is not the inverse of T = D·F; diag(γ^{−k}) is.
    let n = 5;
    let op = presets::darboux(n, C::new(0.5, 0.0)).unwrap();
    let g = op.gamma();
    let f = DMatrix::from_fn(n, n, |k, l| {
        C::from_polar(
            1.0 / (n as f64).sqrt(),
            -2.0 * std::f64::consts::PI * (k * l) as f64 / n as f64,
        )
    });
    let d = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            g.powi(i as i32)
        } else {
            C::new(0.0, 0.0)
        }
    });
    let t = &d * &f;
    let mut paper_diag: Vec<C> = (0..n).map(|k| g.powi(-(k as i32))).collect();
    paper_diag[n - 1] = g.powi(n as i32 - 1);
    let tinv_paper = f.adjoint() * DMatrix::from_diagonal(&DVector::from_vec(paper_diag));
    let tinv = f.adjoint()
        * DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                g.powi(-(i as i32))
            } else {
                C::new(0.0, 0.0)
            }
        });
    let id = DMatrix::<C>::identity(n, n);
    assert!((&tinv * &t - &id).norm() < 1e-14);
    assert!((&tinv_paper * &t - &id).norm() > 1e-2);
}

#[test]
fn similarity_invariance() {
    assert!(dynamics::is_similarity_invariant(
        &presets::darboux(6, C::new(1.0, 0.0)).unwrap(),
        Time::Discrete
    ));
    assert!(!dynamics::is_similarity_invariant(
        &presets::darboux(6, C::new(0.5, 0.0)).unwrap(),
        Time::Discrete
    ));
    assert!(dynamics::is_similarity_invariant(
        &presets::cyclic_pursuit(6, C::new(1.0, 0.0), 0.4).unwrap(),
        Time::Continuous
    ));
    assert!(!dynamics::is_similarity_invariant(
        &presets::cyclic_pursuit(6, C::i(), 0.0).unwrap(),
        Time::Continuous
    ));
}

#[test]
fn pursuit_regimes() {
    // λ = 1: converge for |θ| < π/N, circle at θ = π/N, diverge beyond.
    let n = 7;
    let pi = std::f64::consts::PI;
    let a = dynamics::asymptotics(
        &presets::cyclic_pursuit(n, C::new(1.0, 0.0), 0.2).unwrap(),
        Time::Continuous,
        None,
        None,
    )
    .unwrap();
    assert_eq!(a.formation, Formation::Point);
    assert_eq!(a.arrival.as_ref().unwrap().dominant_modes.len(), 1);
    let a = dynamics::asymptotics(
        &presets::cyclic_pursuit(n, C::new(1.0, 0.0), 0.6).unwrap(),
        Time::Continuous,
        None,
        None,
    )
    .unwrap();
    assert_eq!(a.convergence, dynamics::Convergence::Diverges);
    assert_eq!(a.formation, Formation::RegularPolygon);
    // At θ = π/N exactly, modes 0 and N−1... the circling mode has Re μ = 0 (ties with μ_0 = 0).
    let a = dynamics::asymptotics(
        &presets::cyclic_pursuit(n, C::new(1.0, 0.0), pi / n as f64).unwrap(),
        Time::Continuous,
        None,
        None,
    )
    .unwrap();
    assert_eq!(a.convergence, dynamics::Convergence::Bounded);
    assert!(a.rate.abs() < 1e-12);
}

#[test]
fn planar_dynamics() {
    let x = presets::darboux(6, C::new(1.0, 0.0)).unwrap();
    let y = presets::centroid_gathering(6, 0.3, C::new(1.0, 0.0)).unwrap();
    let sys = dynamics::PlanarSystem::new(x.clone(), y.clone()).unwrap();
    let mut rng = Rng(12);
    let p0 = rng.vec(6);
    let got = sys.evolve(&p0, 4.0, Time::Discrete).unwrap();
    let xs: Vec<C> = p0.iter().map(|z| C::new(z.re, 0.0)).collect();
    let ys: Vec<C> = p0.iter().map(|z| C::new(z.im, 0.0)).collect();
    let (xt, yt) = (
        dynamics::evolve_discrete(&x, &xs, 4).unwrap(),
        dynamics::evolve_discrete(&y, &ys, 4).unwrap(),
    );
    for k in 0..6 {
        assert!((got[k] - C::new(xt[k].re, yt[k].re)).norm() < 1e-14);
    }
    assert!(dynamics::PlanarSystem::new(presets::darboux(6, C::i()).unwrap(), y).is_err());
}

#[test]
fn classify_is_scale_free() {
    // Collinear points at 1e-200 and 1e200 scale stay collinear (no underflow in the sums).
    let q: Vec<C> = (0..7).map(|k| C::new(1.0, 2.0) * 0.7f64.powi(k)).collect();
    for s in [1e-200, 1.0, 1e200] {
        let qs: Vec<C> = q.iter().map(|z| z * s).collect();
        assert_eq!(
            dynamics::classify(&qs, 1e-6).unwrap().0,
            Formation::Collinear,
            "scale {s}"
        );
    }
}

#[test]
fn continuous_large_t_rotation_is_exact() {
    // Φ = 0.25i·I with a pursuit-like non-trivial row added that keeps μ_0 = 0.25i dominant:
    // here simply m = (0.25i, 0, …): exp(tΦ)p0 = e^{0.25it}p0, and at t = 1e6 the angle is
    // exactly 250000 (libm's cos/sin reduce such arguments exactly). A double μ would give
    // ~t·ε ≈ 1e-10; the double-double refinement keeps it at rounding level.
    let n = 9;
    let mut row = vec![C::new(0.0, 0.0); n];
    row[0] = C::new(0.0, 0.25);
    let op = LambdaCirculant::new(row, C::new(1.0, 0.0)).unwrap();
    let mut rng = Rng(31);
    let p0 = rng.vec(n);
    let got = dynamics::evolve_continuous(&op, &p0, 1e6).unwrap();
    let z = C::from_polar(1.0, 250_000.0);
    let want: Vec<C> = p0.iter().map(|p| p * z).collect();
    assert!(rel_err(&got, &want) <= 1e-13, "{:e}", rel_err(&got, &want));
}

#[test]
fn elliptic_spiral_for_tied_modes_off_the_unit_circle() {
    // Darboux with real λ < 0, λ ≠ −1: modes 0 and 1 tie (z = |λ|^{1/N}e^{±iπ/N}), so the
    // limit is ρ^k(A cos kθ + B sin kθ), an affine image of a logarithmic spiral.
    let a = dynamics::asymptotics(
        &presets::darboux(7, C::new(-0.5, 0.0)).unwrap(),
        Time::Discrete,
        None,
        None,
    )
    .unwrap();
    assert_eq!(a.dominant_modes, vec![0, 1]);
    assert_eq!(a.formation, Formation::EllipticSpiral);
    let (s, q) = a.fit.spiral_recurrence.unwrap();
    let rho2 = 0.5f64.powf(2.0 / 7.0);
    assert!(
        (q - rho2).abs() < 1e-12
            && (s - 2.0 * rho2.sqrt() * (std::f64::consts::PI / 7.0).cos()).abs() < 1e-12
    );
    // A synthetic one with an unrelated centre, and an ellipse (ρ = 1) stays an ellipse.
    let (ca, cb, c0) = (C::new(1.0, 0.3), C::new(-0.2, 0.7), C::new(5.0, -2.0));
    let q1: Vec<C> = (0..9)
        .map(|k| c0 + (ca * (0.9 * k as f64).cos() + cb * (0.9 * k as f64).sin()) * 0.8f64.powi(k))
        .collect();
    assert_eq!(
        dynamics::classify(&q1, 1e-6).unwrap().0,
        Formation::EllipticSpiral
    );
    let q2: Vec<C> = (0..9)
        .map(|k| c0 + ca * (0.9 * k as f64).cos() + cb * (0.9 * k as f64).sin())
        .collect();
    assert_eq!(dynamics::classify(&q2, 1e-6).unwrap().0, Formation::Ellipse);
    // Random points are irregular.
    let mut rng = Rng(77);
    assert_eq!(
        dynamics::classify(&rng.vec(9), 1e-6).unwrap().0,
        Formation::Irregular
    );
}
