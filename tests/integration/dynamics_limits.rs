//! For the dynamics and presets: sizes that cannot be allocated are errors (never an
//! abort or a panic), ties at scale, stationary modes sharing the dominant set with moving
//! ones, scale-invariant classification, and messages that name the problem.

use lambdacirc::dynamics::{self, Convergence, Formation, Time, Trajectory};
use lambdacirc::{presets, Complex64 as C, Error};
use std::f64::consts::PI;

fn too_large(e: Error) -> (&'static str, u128) {
    match e {
        Error::TooLarge { what, bytes, .. } => (what, bytes),
        other => panic!("expected TooLarge, got {other:?}"),
    }
}

/// A deterministic start configuration with every mode excited.
fn start(n: usize) -> Vec<C> {
    (0..n)
        .map(|k| {
            C::new(
                (1.3 * k as f64).cos() + 0.1 * k as f64,
                (0.7 * k as f64 + 0.2).sin(),
            )
        })
        .collect()
}

#[test]
fn presets_of_impossible_sizes_are_too_large() {
    // 2^59 complex values are 2^63 bytes > isize::MAX: refused before the allocator is asked,
    // whatever the machine (a plain vec![..; n] would abort the process).
    let one = C::new(1.0, 0.0);
    let n = 1usize << 59;
    for e in [
        presets::darboux(n, one).unwrap_err(),
        presets::centroid_gathering(n, 0.1, one).unwrap_err(),
        presets::centroid_gathering_weights(n, one, one, one).unwrap_err(),
        presets::cyclic_pursuit(n, one, 0.0).unwrap_err(),
    ] {
        assert_eq!(too_large(e), ("the first row", 1u128 << 63));
    }
    for e in [
        presets::darboux_eigenvalues(usize::MAX / 2, one).unwrap_err(),
        presets::centroid_gathering_eigenvalues(usize::MAX / 2, one, one, one).unwrap_err(),
        presets::cyclic_pursuit_eigenvalues(usize::MAX / 2, one, 0.0).unwrap_err(),
    ] {
        assert_eq!(
            too_large(e),
            ("the spectrum", (usize::MAX / 2) as u128 * 16)
        );
    }
}

#[test]
fn closed_forms_reject_what_the_presets_reject() {
    let nan = C::new(f64::NAN, 0.0);
    let one = C::new(1.0, 0.0);
    assert_eq!(
        presets::darboux_eigenvalues(5, nan).unwrap_err(),
        presets::darboux(5, nan).unwrap_err()
    );
    assert_eq!(
        presets::cyclic_pursuit_eigenvalues(5, one, f64::NAN).unwrap_err(),
        presets::cyclic_pursuit(5, one, f64::NAN).unwrap_err()
    );
    assert_eq!(
        presets::cyclic_pursuit_eigenvalues(5, nan, 0.0).unwrap_err(),
        presets::cyclic_pursuit(5, nan, 0.0).unwrap_err()
    );
    assert_eq!(
        presets::centroid_gathering_eigenvalues(5, nan, one, one).unwrap_err(),
        presets::centroid_gathering(5, f64::NAN, one).unwrap_err()
    );
    assert_eq!(
        presets::centroid_gathering_eigenvalues(5, one, one, nan).unwrap_err(),
        presets::centroid_gathering(5, 1.0, nan).unwrap_err()
    );
    assert_eq!(
        presets::darboux_eigenvalues(1, one).unwrap_err(),
        presets::darboux(1, one).unwrap_err()
    );
}

#[test]
fn trajectories_of_any_length_stream() {
    // steps = usize::MAX / 2 and usize::MAX: the iterator holds one configuration, its
    // counter cannot overflow, and it ends only when asked to.
    let op = presets::darboux(8, C::new(1.0, 0.0)).unwrap();
    let p0 = start(8);
    for steps in [usize::MAX / 2, usize::MAX] {
        let mut tr = Trajectory::discrete(&op, &p0, steps).unwrap();
        let mut out = vec![C::new(0.0, 0.0); 8];
        for _ in 0..3 {
            assert!(tr.next_into(&mut out).unwrap());
        }
        let want = dynamics::evolve_discrete(&op, &p0, 2).unwrap();
        assert!(out.iter().zip(&want).all(|(a, b)| (a - b).norm() < 1e-14));
    }
    // steps = 0 gives P(0) only; an error ends the iterator (it must not restart at step 0
    // when `steps + 1` wraps).
    let mut tr = Trajectory::discrete(&op, &p0, 0).unwrap();
    assert!(tr.next().is_some() && tr.next().is_none());
    let big = presets::darboux(8, C::new(1e300, 0.0)).unwrap();
    let huge: Vec<C> = (0..8)
        .map(|k| C::new(1e10 * (k as f64 + 1.0), 0.0))
        .collect();
    let mut tr = Trajectory::discrete(&big, &huge, usize::MAX).unwrap();
    assert!(tr.next().unwrap().is_ok());
    assert!(tr.next().unwrap().is_err());
    assert!(tr.next().is_none());
}

#[test]
fn trajectory_at_checks_its_size_first() {
    let op = presets::darboux(7, C::new(1.0, 0.0)).unwrap();
    let p0 = start(7);
    let times = [0.0, 1.0, 5.0];
    let got = dynamics::trajectory_at(&op, &p0, &times, Time::Discrete).unwrap();
    assert_eq!(got.len(), 21);
    let want = dynamics::evolve_discrete(&op, &p0, 5).unwrap();
    assert!(got[14..]
        .iter()
        .zip(&want)
        .all(|(a, b)| (a - b).norm() < 1e-14));
    let e = dynamics::trajectory_at(&op, &p0, &[0.5], Time::Discrete).unwrap_err();
    assert!(e.to_string().contains("times[0] = 0.5"), "{e}");
}

#[test]
fn beacon_overflow_names_the_step() {
    // Φ = darboux(7, 1e300): the wrapped entry is 5e299, so P(1) overflows from P(0) ~ 1e10.
    let op = presets::darboux(7, C::new(1e300, 0.0)).unwrap();
    let p0: Vec<C> = (0..7)
        .map(|k| C::new(1e10 * (k as f64 + 1.0), 0.0))
        .collect();
    let path = vec![C::new(0.0, 0.0); 5];
    let mut tr = dynamics::BeaconTrajectory::new(&op, &p0, &path).unwrap();
    assert_eq!(tr.len(), 6);
    assert!(tr.next().unwrap().is_ok());
    let msg = tr.next().unwrap().unwrap_err().to_string();
    assert!(
        msg.starts_with("the beacon trajectory overflows double precision at step 1"),
        "{msg}"
    );
    assert!(tr.next().is_none());
}

#[test]
fn tie_tolerance_is_the_eigenvalue_error_bound() {
    assert_eq!(dynamics::TIE_C, 4.0);
    assert_eq!(dynamics::tie_tolerance(1), 4.0 * f64::EPSILON);
    assert_eq!(dynamics::tie_tolerance(1 << 16), 64.0 * f64::EPSILON);
    // Darboux λ = 1: |μ_1| = cos(π/N) is 1 − 4.9e-10 below |μ_0| = 1 at N = 1e5, which a
    // fixed 1e-9 merged; the bound (4ε·log₂N = 1.5e-14 there) separates them at every N.
    for n in [7usize, 100, 1000, 10_000, 100_000] {
        let op = presets::darboux(n, C::new(1.0, 0.0)).unwrap();
        let a = dynamics::asymptotics(&op, Time::Discrete, None, None).unwrap();
        assert_eq!(a.dominant_modes, vec![0], "N = {n}");
        assert_eq!(a.convergence, Convergence::Converges, "N = {n}");
        assert_eq!(a.formation, Formation::Point, "N = {n}");
        let arr = a.arrival.as_ref().expect("an arrival");
        assert_eq!(arr.dominant_modes, vec![1, n - 1], "N = {n}");
        // Modes 1 and N−1 make an ellipse; with the generic amplitudes (1.37 and ≈ 0.37·N)
        // it is within SHAPE_RTOL = 1e-6 of a circle from N ≈ 1e4 on, so either label.
        assert!(
            matches!(
                arr.formation,
                Formation::Ellipse | Formation::RegularPolygon
            ),
            "N = {n}: {:?}",
            arr.formation
        );
        assert_eq!(arr.convergence, Convergence::Converges, "N = {n}");
        // cos(π/N) to 1e-13 relative (the eigenvalues' accuracy).
        assert!((arr.rate - (PI / n as f64).cos()).abs() < 1e-13, "N = {n}");
        assert_eq!(a.limit.as_ref().unwrap().len(), n);
    }
    // With p0 the limit is the centroid.
    let n = 100_000;
    let op = presets::darboux(n, C::new(1.0, 0.0)).unwrap();
    let p0 = start(n);
    let a = dynamics::asymptotics(&op, Time::Discrete, Some(&p0), None).unwrap();
    let c = p0.iter().sum::<C>() / n as f64;
    assert!(a
        .limit
        .unwrap()
        .iter()
        .all(|z| (z - c).norm() < 1e-12 * (1.0 + c.norm())));
    // Exact ties stay ties: Darboux λ = −1 (modes 0, 1) and centroid gathering at λ = 1
    // (modes 1 … N−1 after the centroid), at N = 7 and 1e4.
    for n in [7usize, 10_000] {
        let op = presets::darboux(n, C::new(-1.0, 0.0)).unwrap();
        let a = dynamics::asymptotics(&op, Time::Discrete, None, None).unwrap();
        assert_eq!(a.dominant_modes, vec![0, 1], "N = {n}");
        let op = presets::centroid_gathering(n, 0.1, C::new(1.0, 0.0)).unwrap();
        let a = dynamics::asymptotics(&op, Time::Discrete, None, None).unwrap();
        assert_eq!(a.dominant_modes, vec![0]);
        assert_eq!(
            a.arrival.unwrap().dominant_modes,
            (1..n).collect::<Vec<_>>(),
            "N = {n}"
        );
    }
}

#[test]
fn critical_pursuit_reports_its_rotation() {
    // Continuous cyclic pursuit at θ = π/N: μ_0 = 0 (the centroid stays) and
    // μ_1 = −2i·sin(π/N) (the polygon turns about it); both have Re μ = 0.
    for n in [5usize, 7, 12] {
        let theta = PI / n as f64;
        let op = presets::cyclic_pursuit(n, C::new(1.0, 0.0), theta).unwrap();
        let p0 = start(n);
        let a = dynamics::asymptotics(&op, Time::Continuous, Some(&p0), None).unwrap();
        let w = -2.0 * theta.sin();
        assert_eq!(a.dominant_modes, vec![0, 1], "N = {n}");
        assert_eq!(a.convergence, Convergence::Bounded);
        // Was 0 (the rotation of μ_0); 1e-14: Im μ_1 from the FFT to a few ε.
        assert!((a.rotation - w).abs() < 1e-14, "N = {n}: {}", a.rotation);
        let c = p0.iter().sum::<C>() / n as f64;
        let limit = a.limit.as_ref().expect("the fixed centroid");
        assert!(limit.iter().all(|z| (z - c).norm() < 1e-14));
        let arr = a.arrival.as_ref().expect("the motion about the centroid");
        assert_eq!(arr.dominant_modes, vec![1]);
        assert_eq!(arr.formation, Formation::RegularPolygon);
        assert_eq!(arr.convergence, Convergence::Bounded);
        assert!(arr.rate.abs() < 1e-14 && (arr.rotation - w).abs() < 1e-14);
        // The simulated trajectory: at T = 200 the other modes have decayed by e^{−gap·T}
        // (gap = cos(π/N) − cos(3π/N) ≥ 0.26 for N ≤ 12, so ≤ 3e-23 of the start), and
        // P(T + 1) − c = e^{i·w}(P(T) − c) to 1e-10 (evolve's tested contract).
        let (t0, t1) = (
            dynamics::evolve_continuous(&op, &p0, 200.0).unwrap(),
            dynamics::evolve_continuous(&op, &p0, 201.0).unwrap(),
        );
        let turn = C::from_polar(1.0, w);
        let scale = t0.iter().map(|z| (z - c).norm()).fold(0.0, f64::max);
        for k in 0..n {
            let want = turn * (t0[k] - c) + c;
            assert!((t1[k] - want).norm() < 1e-10 * scale, "N = {n}, k = {k}");
        }
    }
}

fn polygon(n: usize) -> Vec<C> {
    (0..n)
        .map(|k| C::from_polar(1.0, 2.0 * PI * k as f64 / n as f64))
        .collect()
}

#[test]
fn classify_is_scale_invariant() {
    let shapes: Vec<(Vec<C>, Formation)> = vec![
        (polygon(6), Formation::RegularPolygon),
        (
            (0..7)
                .map(|k| C::new((0.9 * k as f64).cos(), 0.3 * (0.9 * k as f64).sin()))
                .collect(),
            Formation::Ellipse,
        ),
        (
            (0..7)
                .map(|k| C::from_polar(0.8f64.powi(k), 0.7 * k as f64))
                .collect(),
            Formation::Spiral,
        ),
        (
            (0..6).map(|k| C::new(k as f64, 0.5 * k as f64)).collect(),
            Formation::Collinear,
        ),
        (vec![C::new(0.25, -0.5); 5], Formation::Point),
        (
            vec![
                C::new(1.0, 0.0),
                C::new(0.0, 3.0),
                C::new(-2.0, 0.5),
                C::new(0.0, -1.0),
                C::new(2.0, 2.0),
            ],
            Formation::Irregular,
        ),
    ];
    for (q, want) in &shapes {
        let (f1, fit1) = dynamics::classify(q, 1e-6).unwrap();
        assert_eq!(f1, *want);
        // Powers of two are exact at every scale, subnormal ones included (q·2^−1060 keeps
        // 14 bits of q's coordinates only where they are below 2^−1022 … hence the dyadic
        // shapes below): same label and the same fit, scaled.
        for k in [-1000, -600, 600, 1000, 1020] {
            let s = 2f64.powi(k);
            let qs: Vec<C> = q.iter().map(|z| z * s).collect();
            let (fk, fitk) = dynamics::classify(&qs, 1e-6).unwrap();
            assert_eq!(fk, *want, "2^{k}");
            assert_eq!(fitk.ratio, fit1.ratio, "2^{k}");
            assert_eq!(fitk.spread, fit1.spread * s, "2^{k}");
        }
        // Decimal scales (1e±300 round every coordinate once): same label.
        for s in [1e300, 1e-300, 1e-300 * 1e-5] {
            let qs: Vec<C> = q.iter().map(|z| z * s).collect();
            assert_eq!(
                dynamics::classify(&qs, 1e-6).unwrap().0,
                *want,
                "scale {s:e}"
            );
        }
    }
    // Coordinates whose modulus overflows: a square of corners (±1.5e308, ±1.5e308) was a
    // "point" (|z| = inf); subnormal dyadic squares are exact.
    let corners = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)];
    for s in [1.5e308, 1e-320, 5e-324 * 4.0] {
        let q: Vec<C> = corners.iter().map(|&(x, y)| C::new(x * s, y * s)).collect();
        let (f, fit) = dynamics::classify(&q, 1e-6).unwrap();
        assert_eq!(f, Formation::RegularPolygon, "scale {s:e}");
        assert!(fit.spread.is_finite() || s > 1e308);
    }
}

#[test]
fn classify_rejects_bad_arguments() {
    let q = polygon(5);
    for rtol in [-1.0, f64::NAN, f64::INFINITY] {
        let e = dynamics::classify(&q, rtol).unwrap_err();
        assert!(
            e.to_string().starts_with("rtol must be finite and ≥ 0"),
            "{e}"
        );
    }
    let mut bad = q.clone();
    bad[3] = C::new(f64::INFINITY, 0.0);
    assert_eq!(
        dynamics::classify(&bad, 1e-6).unwrap_err(),
        Error::NonFinite {
            what: "points",
            index: 3
        }
    );
    assert_eq!(dynamics::classify(&[], 1e-6).unwrap_err(), Error::Empty);
}

#[test]
fn asymptotics_of_huge_configurations_are_finite() {
    // p0 at 1e300: the normalised configuration and the fit stay finite (unscaled squared
    // sums would overflow).
    let op = presets::darboux(7, C::new(-1.0, 0.0)).unwrap();
    let p0: Vec<C> = start(7).iter().map(|z| z * 1e300).collect();
    let a = dynamics::asymptotics(&op, Time::Discrete, Some(&p0), None).unwrap();
    assert_eq!(a.formation, Formation::Ellipse);
    assert!(a
        .configuration
        .iter()
        .all(|z| z.re.is_finite() && z.im.is_finite()));
    let b = dynamics::asymptotics(&op, Time::Discrete, Some(&start(7)), None).unwrap();
    for (x, y) in a.configuration.iter().zip(&b.configuration) {
        assert!((x - y).norm() < 1e-12);
    }
}

#[test]
fn planar_trajectory_checks_its_size() {
    let x = presets::darboux(6, C::new(1.0, 0.0)).unwrap();
    let y = presets::centroid_gathering(6, 0.3, C::new(1.0, 0.0)).unwrap();
    let sys = dynamics::PlanarSystem::new(x, y).unwrap();
    let r = sys
        .trajectory(&start(6), &[0.0, 2.0], Time::Discrete)
        .unwrap();
    assert_eq!(r.len(), 12);
}
