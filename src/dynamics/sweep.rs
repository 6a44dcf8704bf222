//! Parameter sweeps: the asymptotics of a preset over many values of λ, in parallel.
//!
//! [`sweep`] builds the preset's operator at each λ and runs [`asymptotics`] on it, keeping
//! the scalar part of the answer ([`SweepPoint`]: formation, rate, rotation, gap,
//! convergence, dominant modes, and the same for the arrival). Each λ is computed by exactly
//! the calls a per-λ loop makes, so the results are bit-identical to it whatever the number of
//! threads or the way the λ are split into chunks.
//!
//! λ = 0 has no eigenbasis (Φ is triangular Toeplitz), so it has no asymptotics: its point is
//! `None`, a marker, not an error for the whole sweep. Every other failure is a
//! [`SweepError`] naming the λ index (non-finite λ, or an error of the operator or the
//! analysis at that λ); arguments that do not depend on λ (n, α, rotation, p0) are checked
//! once, before any λ, and their errors carry no index.

use super::asymptotics::{asymptotics, Asymptotics, Convergence};
use super::formation::Formation;
use super::Time;
use crate::alloc::try_with_capacity;
use crate::error::{check_finite, Error, Result};
use crate::operator::LambdaCirculant;
use crate::presets;
use num_complex::Complex64;
use rayon::prelude::*;
use std::fmt;

type C = Complex64;

/// Every formation label, in the order of their codes ([`formation_code`]).
pub const FORMATIONS: [Formation; 7] = [
    Formation::Point,
    Formation::Collinear,
    Formation::RegularPolygon,
    Formation::Ellipse,
    Formation::Spiral,
    Formation::EllipticSpiral,
    Formation::Irregular,
];

/// Every convergence label, in the order of their codes ([`convergence_code`]).
pub const CONVERGENCES: [Convergence; 3] = [
    Convergence::Converges,
    Convergence::Bounded,
    Convergence::Diverges,
];

/// The index of `f` in [`FORMATIONS`].
pub fn formation_code(f: Formation) -> u8 {
    FORMATIONS.iter().position(|&g| g == f).unwrap_or(0) as u8
}

/// The index of `c` in [`CONVERGENCES`].
pub fn convergence_code(c: Convergence) -> u8 {
    CONVERGENCES.iter().position(|&g| g == c).unwrap_or(0) as u8
}

/// The interaction swept over λ, with its parameters that do not depend on λ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SweepPreset {
    /// [`presets::darboux`].
    Darboux,
    /// [`presets::centroid_gathering`] with this α.
    CentroidGathering {
        /// The self weight α.
        alpha: f64,
    },
    /// [`presets::cyclic_pursuit`] with this rotation θ.
    CyclicPursuit {
        /// The rotation θ.
        rotation: f64,
    },
}

impl SweepPreset {
    /// The preset's operator with `n` agents at `lam` (the preset function's errors).
    pub fn operator(&self, n: usize, lam: C) -> Result<LambdaCirculant> {
        match *self {
            SweepPreset::Darboux => presets::darboux(n, lam),
            SweepPreset::CentroidGathering { alpha } => presets::centroid_gathering(n, alpha, lam),
            SweepPreset::CyclicPursuit { rotation } => presets::cyclic_pursuit(n, lam, rotation),
        }
    }

    /// The preset's own time: discrete for Darboux and centroid gathering, continuous for
    /// cyclic pursuit.
    pub fn natural_time(&self) -> Time {
        match self {
            SweepPreset::CyclicPursuit { .. } => Time::Continuous,
            _ => Time::Discrete,
        }
    }
}

/// What a sweep computes at every λ.
#[derive(Debug, Clone, Copy)]
pub struct Sweep<'a> {
    /// The interaction.
    pub preset: SweepPreset,
    /// The number of agents N (≥ 2).
    pub n: usize,
    /// Discrete or continuous time.
    pub time: Time,
    /// The start configuration (length N), or `None` for the generic amplitudes of
    /// [`asymptotics`].
    pub p0: Option<&'a [C]>,
}

/// The scalar fields of an [`Asymptotics`] (its configuration and limit left out).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSummary {
    /// [`Asymptotics::formation`].
    pub formation: Formation,
    /// [`Asymptotics::rate`].
    pub rate: f64,
    /// [`Asymptotics::rotation`].
    pub rotation: f64,
    /// [`Asymptotics::gap`].
    pub gap: Option<f64>,
    /// [`Asymptotics::convergence`].
    pub convergence: Convergence,
    /// [`Asymptotics::dominant_modes`].
    pub dominant_modes: Vec<usize>,
}

impl SweepSummary {
    /// The scalar fields of `a` (not of its arrival).
    pub fn of(a: &Asymptotics) -> Self {
        SweepSummary {
            formation: a.formation,
            rate: a.rate,
            rotation: a.rotation,
            gap: a.gap,
            convergence: a.convergence,
            dominant_modes: a.dominant_modes.clone(),
        }
    }
}

/// The result of a sweep at one λ ≠ 0.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// The asymptotics' own fields.
    pub main: SweepSummary,
    /// Those of its arrival ([`Asymptotics::arrival`]), when there is one.
    pub arrival: Option<SweepSummary>,
}

impl SweepPoint {
    /// The point of the asymptotics `a`.
    pub fn of(a: &Asymptotics) -> Self {
        SweepPoint {
            main: SweepSummary::of(a),
            arrival: a.arrival.as_deref().map(SweepSummary::of),
        }
    }
}

/// An error of a sweep: `index` and `lambda` say at which λ, when it depends on λ.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepError {
    /// The index of the λ in the swept slice, or `None` for an argument that does not depend
    /// on λ.
    pub index: Option<usize>,
    /// That λ.
    pub lambda: Option<C>,
    /// The error itself.
    pub source: Error,
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.index, self.lambda) {
            (Some(i), Some(l)) => write!(f, "at lams[{i}] = {}{:+}j: {}", l.re, l.im, self.source),
            (Some(i), None) => write!(f, "at lams[{i}]: {}", self.source),
            _ => write!(f, "{}", self.source),
        }
    }
}

impl std::error::Error for SweepError {}

impl From<Error> for SweepError {
    fn from(source: Error) -> Self {
        SweepError {
            index: None,
            lambda: None,
            source,
        }
    }
}

/// The sweep's point at one λ: `None` at λ = 0 (no eigenbasis), else the summary of
/// [`asymptotics`] of the preset's operator, with no tie tolerance given.
pub fn sweep_point(spec: &Sweep<'_>, lam: C) -> Result<Option<SweepPoint>> {
    if lam == C::new(0.0, 0.0) {
        return Ok(None);
    }
    let op = spec.preset.operator(spec.n, lam)?;
    let a = asymptotics(&op, spec.time, spec.p0, None)?;
    Ok(Some(SweepPoint::of(&a)))
}

/// The arguments that do not depend on λ: n ≥ 2, finite α or rotation, p0 of length n, finite
/// and not all zero (checked by building the operator at λ = 1, so with the preset's own
/// messages).
fn check_spec(spec: &Sweep<'_>) -> Result<()> {
    spec.preset.operator(spec.n, C::new(1.0, 0.0))?;
    if let Some(p) = spec.p0 {
        if p.len() != spec.n {
            return Err(Error::LengthMismatch {
                expected: spec.n,
                actual: p.len(),
            });
        }
        check_finite("p0", p)?;
        if p.iter().all(|z| *z == C::new(0.0, 0.0)) {
            return Err(Error::InvalidArgument(
                "p0 is all zeros: no mode is excited".into(),
            ));
        }
    }
    Ok(())
}

/// The sweep's point at every λ of `lams`, in order (see the module docs): on rayon's threads
/// when `parallel`, else on the calling thread; the results are the same either way. The
/// first error by index is returned (all λ are checked for finiteness before any work).
pub fn sweep(
    spec: &Sweep<'_>,
    lams: &[C],
    parallel: bool,
) -> std::result::Result<Vec<Option<SweepPoint>>, SweepError> {
    check_spec(spec)?;
    if let Err(Error::NonFinite { index, .. }) = check_finite("lambda", lams) {
        return Err(SweepError {
            index: Some(index),
            lambda: None,
            source: Error::InvalidArgument(format!(
                "lambda must be finite, got {}{:+}j",
                lams[index].re, lams[index].im
            )),
        });
    }
    let mut results: Vec<Result<Option<SweepPoint>>> =
        try_with_capacity("the sweep's results", "sweep fewer λ at a time", lams.len())?;
    if parallel {
        results.par_extend(lams.par_iter().map(|&lam| sweep_point(spec, lam)));
    } else {
        results.extend(lams.iter().map(|&lam| sweep_point(spec, lam)));
    }
    let mut out = try_with_capacity("the sweep's results", "sweep fewer λ at a time", lams.len())?;
    for (i, r) in results.into_iter().enumerate() {
        match r {
            Ok(p) => out.push(p),
            Err(source) => {
                return Err(SweepError {
                    index: Some(i),
                    lambda: Some(lams[i]),
                    source,
                })
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
