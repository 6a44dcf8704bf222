//! Tests of the sweeps over λ: the label-only shortcut and the summaries against the full classifier.

use super::*;
use crate::dynamics::asymptotics;

/// Equal, the numbers bit for bit.
fn same(a: &SweepSummary, b: &SweepSummary) -> bool {
    a.formation == b.formation
        && a.rate.to_bits() == b.rate.to_bits()
        && a.rotation.to_bits() == b.rotation.to_bits()
        && a.gap.map(f64::to_bits) == b.gap.map(f64::to_bits)
        && a.convergence == b.convergence
        && a.dominant_modes == b.dominant_modes
}

/// λ on and around every special place: the unit circle (regular polygons) and its
/// neighbourhood where ||γ| − 1| crosses the shape tolerance, the negative real axis
/// (ties), ±1, tiny and huge |λ|, and a spiral through the annulus as in the benchmark.
fn edge_lams(n: usize) -> Vec<C> {
    let mut v = Vec::new();
    for f in [0.0, 0.5, 0.99, 1.0, 1.01, 2.0] {
        for s in [1.0, -1.0] {
            let r = (1.0f64 + s * f * 1e-6).powi(n as i32);
            for arg in [0.0, 0.3, -2.0, std::f64::consts::PI] {
                v.push(C::from_polar(r, arg));
            }
        }
    }
    for x in [-3.0, -1.0, -0.5, -1e-9, 1e-9, 1.0, 1e-300, 1e300, -1e-300] {
        v.push(C::new(x, 0.0));
    }
    v.push(C::new(-1.0, 1e-17));
    v.push(C::new(-1.0, -1e-17));
    v.extend((0..200).map(|i| {
        let t = i as f64 / 199.0;
        C::from_polar(0.2 + 1.8 * t, 40.0 * std::f64::consts::PI * t)
    }));
    v
}

#[test]
fn the_shortcuts_give_the_asymptotics_at_the_edges() {
    for n in [2, 3, 4, 5, 8, 17, 64] {
        let p0: Vec<C> = (0..n)
            .map(|k| C::new((k as f64 * 1.3).sin(), (k as f64 * 0.7).cos()))
            .collect();
        let lams = edge_lams(n);
        let th = std::f64::consts::PI / n as f64;
        for preset in [
            SweepPreset::Darboux,
            SweepPreset::CentroidGathering { alpha: 0.1 },
            SweepPreset::CentroidGathering {
                alpha: 1.0 / n as f64,
            },
            SweepPreset::CyclicPursuit { rotation: 0.3 },
            SweepPreset::CyclicPursuit { rotation: th },
            SweepPreset::CyclicPursuit { rotation: 0.0 },
        ] {
            for time in [Time::Discrete, Time::Continuous] {
                for p in [None, Some(&p0[..])] {
                    let spec = Sweep {
                        preset,
                        n,
                        time,
                        p0: p,
                    };
                    let got = sweep(&spec, &lams, false);
                    let want: Vec<_> = lams
                        .iter()
                        .map(|&lam| {
                            let op = preset.operator(n, lam).unwrap();
                            asymptotics(&op, time, p, None)
                        })
                        .collect();
                    let Ok(got) = got else {
                        // Then some λ fails in the reference too, the first at that index.
                        let e = got.unwrap_err();
                        let i = e.index.unwrap();
                        assert!(want[..i].iter().all(|w| w.is_ok()));
                        assert_eq!(want[i].as_ref().unwrap_err(), &e.source);
                        continue;
                    };
                    for ((lam, g), w) in lams.iter().zip(&got).zip(&want) {
                        let w = SweepPoint::of(w.as_ref().unwrap());
                        let g = g.as_ref().unwrap();
                        let ok = same(&g.main, &w.main)
                            && match (&g.arrival, &w.arrival) {
                                (None, None) => true,
                                (Some(a), Some(b)) => same(a, b),
                                _ => false,
                            };
                        assert!(
                            ok,
                            "{preset:?} n={n} {time:?} p0={} λ={lam}: {g:?} vs {w:?}",
                            p.is_some()
                        );
                    }
                }
            }
        }
    }
}

fn grid() -> Vec<C> {
    let mut v = Vec::new();
    for i in -6..=6 {
        for j in -6..=6 {
            v.push(C::new(i as f64 * 0.25, j as f64 * 0.25));
        }
    }
    v.extend([
        C::new(1.0, 0.0),
        C::new(-1.0, 0.0),
        C::new(1e-8, 0.0),
        C::new(30.0, -7.0),
    ]);
    v
}

fn presets() -> [SweepPreset; 3] {
    [
        SweepPreset::Darboux,
        SweepPreset::CentroidGathering { alpha: 0.1 },
        SweepPreset::CyclicPursuit { rotation: 0.3 },
    ]
}

#[test]
fn bit_identical_to_the_per_lambda_asymptotics_serial_and_parallel() {
    let lams = grid();
    let p0: Vec<C> = (0..9)
        .map(|k| C::new((k as f64 * 1.3).sin(), (k as f64 * 0.7).cos()))
        .collect();
    for preset in presets() {
        for p in [None, Some(&p0[..])] {
            let spec = Sweep {
                preset,
                n: 9,
                time: preset.natural_time(),
                p0: p,
            };
            let par = sweep(&spec, &lams, true).unwrap();
            let ser = sweep(&spec, &lams, false).unwrap();
            assert_eq!(par, ser);
            for (lam, got) in lams.iter().zip(&par) {
                if *lam == C::new(0.0, 0.0) {
                    assert!(got.is_none());
                    continue;
                }
                let op = preset.operator(9, *lam).unwrap();
                let a = asymptotics(&op, spec.time, p, None).unwrap();
                let got = got.as_ref().unwrap();
                assert_eq!(got.main.rate.to_bits(), a.rate.to_bits());
                assert_eq!(got.main.rotation.to_bits(), a.rotation.to_bits());
                assert_eq!(got.main.formation, a.formation);
                assert_eq!(got.main.dominant_modes, a.dominant_modes);
                assert_eq!(got.arrival.is_some(), a.arrival.is_some());
                if let (Some(g), Some(b)) = (&got.arrival, &a.arrival) {
                    assert_eq!(g.rate.to_bits(), b.rate.to_bits());
                    assert_eq!(g.formation, b.formation);
                }
            }
        }
    }
}

#[test]
fn lambda_zero_is_a_marker_and_errors_name_the_index() {
    let spec = Sweep {
        preset: SweepPreset::Darboux,
        n: 5,
        time: Time::Discrete,
        p0: None,
    };
    let r = sweep(&spec, &[C::new(1.0, 0.0), C::new(0.0, 0.0)], true).unwrap();
    assert!(r[0].is_some() && r[1].is_none());
    let e = sweep(
        &spec,
        &[C::new(1.0, 0.0), C::new(2.0, 0.0), C::new(f64::NAN, 0.0)],
        true,
    )
    .unwrap_err();
    assert_eq!(e.index, Some(2));
    assert!(e.to_string().contains("lams[2]"), "{e}");
    assert!(sweep(&spec, &[], true).unwrap().is_empty());
    // λ-independent arguments: no index.
    for bad in [
        Sweep { n: 1, ..spec },
        Sweep {
            preset: SweepPreset::CentroidGathering {
                alpha: f64::INFINITY,
            },
            ..spec
        },
        Sweep {
            p0: Some(&[C::new(1.0, 0.0); 3]),
            ..spec
        },
        Sweep {
            p0: Some(&[C::new(0.0, 0.0); 5]),
            ..spec
        },
    ] {
        let e = sweep(&bad, &[C::new(1.0, 0.0)], true).unwrap_err();
        assert_eq!(e.index, None, "{e}");
    }
}

#[test]
fn an_error_at_one_lambda_names_the_first_failing_index() {
    // p0 = (0, 0, 0, 5e-324) passes the λ-independent checks, but its modal amplitudes
    // γ^{−3}·5e-324/2 underflow to zero at λ = 1, not where γ is tiny (λ = 1e-300).
    let p0 = [
        C::new(0.0, 0.0),
        C::new(0.0, 0.0),
        C::new(0.0, 0.0),
        C::new(5e-324, 0.0),
    ];
    let spec = Sweep {
        preset: SweepPreset::Darboux,
        n: 4,
        time: Time::Discrete,
        p0: Some(&p0),
    };
    let lams = [C::new(1e-300, 0.0), C::new(1.0, 0.0), C::new(1.0, 0.0)];
    assert!(sweep_point(&spec, lams[0]).is_ok());
    for parallel in [true, false] {
        let e = sweep(&spec, &lams, parallel).unwrap_err();
        assert_eq!(e.index, Some(1), "{e}");
        assert!(
            e.to_string()
                .starts_with("at lams[1] = 1+0j: p0 is all zeros"),
            "{e}"
        );
    }
}
