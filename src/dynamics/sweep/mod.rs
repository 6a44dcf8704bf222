//! Parameter sweeps: the asymptotics of a preset over many values of λ, in parallel.
//!
//! [`sweep`] gives, at each λ, the scalar part ([`SweepPoint`]: formation, rate, rotation,
//! gap, convergence, dominant modes, and the same for the arrival) of [`asymptotics`] of the
//! preset's operator, bit for bit, whatever the number of threads or the way the λ are split
//! into chunks. It does less than building the operator and calling [`asymptotics`]:
//! * the first row (which does not depend on λ for these presets), the generic amplitudes and
//!   the FFT plans are made once per sweep, and each thread reuses its buffers;
//! * at each λ only the spectrum and the modal scaling D are computed, by the same functions
//!   as the operator's (the product kernel is not built: only its memory check is made, so
//!   the errors are the same), and D⁻¹ only with `p0`;
//! * the numbers are those of the same shared code ([`super::asymptotics`]'s dominance), and
//!   the formation is [`classify`]'s label by [`super::formation`]'s `label`, which makes
//!   only the fits that the tests need and decides the first one without the SVD when its
//!   outcome is certain; the normalised configuration and the limit, which a sweep does not
//!   return, are not formed.
//!
//! [`classify`]: super::classify
//!
//! λ = 0 has no eigenbasis (Φ is triangular Toeplitz), so it has no asymptotics: its point is
//! `None`, a marker, not an error for the whole sweep. Every other failure is a
//! [`SweepError`] naming the λ index (non-finite λ, or an error of the operator or the
//! analysis at that λ); arguments that do not depend on λ (n, α, rotation, p0) are checked
//! once, before any λ, and their errors carry no index.

use super::asymptotics::{
    arrival_modes, dominance, excited_modes, generic_amplitude, spectral_scale, tie_tolerance,
    Asymptotics, Convergence, Dominance, SHAPE_RTOL,
};
use super::formation::{label, Formation, LabelScratch};
use super::Time;
use crate::alloc::try_with_capacity;
use crate::error::{check_finite, Error, Result};
use crate::operator::{construction_check, LambdaCirculant};
use crate::presets;
use crate::spectrum::{analyse, eigenvalues_into, root_powers_into, synthesise};
use num_complex::Complex64;
use rayon::prelude::*;
use rustfft::{Fft, FftDirection};
use std::fmt;
use std::sync::Arc;

type C = Complex64;

/// Every formation label, in the order of their codes ([`formation_code`]): [`Formation::ALL`].
pub const FORMATIONS: [Formation; 7] = Formation::ALL;

/// Every convergence label, in the order of their codes ([`convergence_code`]):
/// [`Convergence::ALL`].
pub const CONVERGENCES: [Convergence; 3] = Convergence::ALL;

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
    /// [`asymptotics`](super::asymptotics()).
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
/// [`asymptotics`](super::asymptotics()) of the preset's operator, with no tie tolerance given (bit for bit; see
/// the module docs). The arguments that do not depend on λ are checked as by [`sweep`].
pub fn sweep_point(spec: &Sweep<'_>, lam: C) -> Result<Option<SweepPoint>> {
    let prepared = Prepared::new(spec)?;
    check_finite("lambda", &[lam])?;
    prepared.point(&mut Buffers::default(), lam)
}

/// What every λ of a sweep shares: the first row, the generic amplitudes (without p0), the
/// FFT plans, the tie tolerance.
struct Prepared<'a> {
    n: usize,
    time: Time,
    p0: Option<&'a [C]>,
    row: Vec<C>,
    generic: Vec<C>,
    /// The excited modes of `generic` (they do not depend on λ).
    generic_excited: Vec<usize>,
    fwd: Arc<dyn Fft<f64>>,
    bwd: Arc<dyn Fft<f64>>,
    tie: f64,
}

/// One thread's buffers (every one overwritten before it is read).
#[derive(Default)]
struct Buffers {
    /// γ^k = D, also the spectrum's powers.
    g: Vec<C>,
    /// γ^{−k} = D⁻¹ (with p0 only).
    dinv: Vec<C>,
    mu: Vec<C>,
    norms: Vec<f64>,
    /// The modal amplitudes of p0.
    amps: Vec<C>,
    /// A synthesised configuration.
    q: Vec<C>,
    scratch: Vec<C>,
    label: LabelScratch,
}

impl<'a> Prepared<'a> {
    /// Checks the λ-independent arguments ([`check_spec`]) and makes the shared parts.
    fn new(spec: &Sweep<'a>) -> Result<Self> {
        let row = check_spec(spec)?;
        let n = spec.n;
        let (generic, generic_excited) = if spec.p0.is_none() {
            let amps: Vec<C> = (0..n).map(generic_amplitude).collect();
            let excited = excited_modes(&amps)?;
            (amps, excited)
        } else {
            (Vec::new(), Vec::new())
        };
        Ok(Prepared {
            n,
            time: spec.time,
            p0: spec.p0,
            row,
            generic,
            generic_excited,
            fwd: crate::fft::plan(n, FftDirection::Forward),
            bwd: crate::fft::plan(n, FftDirection::Inverse),
            tie: tie_tolerance(n),
        })
    }

    /// The point at a finite λ: what `LambdaCirculant::new`, `modal_basis` and
    /// [`asymptotics`] compute, in the same order with the same functions, less what the point
    /// does not hold.
    fn point(&self, b: &mut Buffers, lam: C) -> Result<Option<SweepPoint>> {
        if lam == C::new(0.0, 0.0) {
            return Ok(None);
        }
        let n = self.n;
        construction_check(n, lam)?;
        root_powers_into(lam, n, 1.0, &mut b.g);
        eigenvalues_into(&self.row, lam, &b.g, &mut b.mu, &mut b.scratch);
        let fft_scratch = self
            .fwd
            .get_inplace_scratch_len()
            .max(self.bwd.get_inplace_scratch_len());
        b.scratch.resize(fft_scratch, C::new(0.0, 0.0));
        // The amplitudes of p0 are taken out of the buffers while the analysis uses them.
        let mut own = std::mem::take(&mut b.amps);
        let done = match self.p0 {
            Some(p) => {
                root_powers_into(lam, n, -1.0, &mut b.dinv);
                own.resize(n, C::new(0.0, 0.0));
                analyse(&*self.bwd, &b.dinv, p, &mut own, &mut b.scratch);
                excited_modes(&own).and_then(|excited| self.analyse_point(b, &own, excited))
            }
            None => self.analyse_point(b, &self.generic, self.generic_excited.clone()),
        };
        b.amps = own;
        let (main, arrival) = done?;
        Ok(Some(SweepPoint { main, arrival }))
    }

    /// The summaries from the amplitudes `amps` and their excited modes, the spectrum being
    /// in the buffers.
    fn analyse_point(
        &self,
        b: &mut Buffers,
        amps: &[C],
        excited: Vec<usize>,
    ) -> Result<(SweepSummary, Option<SweepSummary>)> {
        b.norms.clear();
        b.norms.extend(b.mu.iter().map(|z| z.norm()));
        let ctx = Context {
            fwd: &*self.fwd,
            time: self.time,
            tie: self.tie,
            amps,
            scale: spectral_scale(&b.norms),
        };
        ctx.summarise(b, excited)
    }
}

/// The λ-dependent inputs of a point's analysis besides the buffers.
struct Context<'c> {
    fwd: &'c dyn Fft<f64>,
    time: Time,
    tie: f64,
    amps: &'c [C],
    scale: f64,
}

impl Context<'_> {
    /// The summary of the modes `excited` and of its arrival, as [`asymptotics`]'s
    /// `describe` forms them (the arrival's own arrival too, so that a sweep fails where
    /// [`asymptotics`] does, but only its label's errors are kept).
    fn summarise(
        &self,
        b: &mut Buffers,
        excited: Vec<usize>,
    ) -> Result<(SweepSummary, Option<SweepSummary>)> {
        let Dominance {
            dominant,
            next_modes: _,
            gap,
            rate,
            rotation,
            convergence,
            fixed,
        } = dominance(&b.mu, &b.norms, self.scale, self.time, &excited, self.tie);
        let formation = self.label_of(b, &dominant)?;
        let arrival = if fixed.is_empty() {
            None
        } else {
            let others = arrival_modes(&excited, &fixed);
            if others.is_empty() {
                None
            } else {
                Some(self.summarise(b, others)?.0)
            }
        };
        let main = SweepSummary {
            formation,
            rate,
            rotation,
            gap,
            convergence,
            dominant_modes: dominant,
        };
        Ok((main, arrival))
    }

    /// The formation of the configuration Σ_{l ∈ keep} P̃_l·(z_l^k)_k / √N.
    fn label_of(&self, b: &mut Buffers, keep: &[usize]) -> Result<Formation> {
        b.q.clear();
        b.q.resize(self.amps.len(), C::new(0.0, 0.0));
        for &l in keep {
            b.q[l] = self.amps[l];
        }
        synthesise(self.fwd, &b.g, &mut b.q, &mut b.scratch);
        label(&b.q, SHAPE_RTOL, &mut b.label)
    }
}

/// The arguments that do not depend on λ: n ≥ 2, finite α or rotation, p0 of length n, finite
/// and not all zero (checked by building the operator at λ = 1, so with the preset's own
/// messages); returns the preset's first row, which does not depend on λ.
fn check_spec(spec: &Sweep<'_>) -> Result<Vec<C>> {
    let row = spec
        .preset
        .operator(spec.n, C::new(1.0, 0.0))?
        .first_row()
        .to_vec();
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
    Ok(row)
}

/// The sweep's point at every λ of `lams`, in order (see the module docs): on rayon's threads
/// when `parallel`, else on the calling thread; the results are the same either way. The
/// first error by index is returned (all λ are checked for finiteness before any work).
pub fn sweep(
    spec: &Sweep<'_>,
    lams: &[C],
    parallel: bool,
) -> std::result::Result<Vec<Option<SweepPoint>>, SweepError> {
    let prepared = Prepared::new(spec)?;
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
        results.par_extend(
            lams.par_iter()
                .map_init(Buffers::default, |b, &lam| prepared.point(b, lam)),
        );
    } else {
        let mut b = Buffers::default();
        results.extend(lams.iter().map(|&lam| prepared.point(&mut b, lam)));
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
mod tests;
