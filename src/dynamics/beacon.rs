//! A beacon: a stationary or moving reference agent.
//!
//! # Stationary beacon (proof)
//! The paper embeds Φ in an (N+1)×(N+1) matrix with a fixed extra agent B. The embedding
//! that makes the augmented evolution similarity invariant (see `docs/errata.md`, E3) is
//!
//! ```text
//! discrete:   Φ̂ = [[Φ, (I−Φ)1], [0, 1]]       continuous:   Φ̂ = [[Φ, −Φ1], [0, 0]].
//! ```
//!
//! Discrete: P(t+1) = ΦP(t) + (I−Φ)1·B, so P(t+1) − B1 = Φ(P(t) − B1): the swarm evolves by
//! Φ about B, P(t) = B1 + Φ^t(P(0) − B1). Continuous: dP/dt = ΦP − Φ1·B = Φ(P − B1) and
//! dB/dt = 0, so d(P − B1)/dt = Φ(P − B1) and P(t) = B1 + exp(tΦ)(P(0) − B1). Both are
//! tested against the explicit dense (N+1)-agent embedding.
//!
//! # Moving beacon (discrete time)
//! P(t+1) = ΦP(t) + (I − Φ)1·B(t) for a given path B(0…T−1): the swarm is steered by B.
//! [`BeaconTrajectory`] produces P(0…T), each step one accurate product.

use super::{evolve_continuous, evolve_discrete, Time};
use crate::alloc::{checked_len, try_with_capacity};
use crate::error::{check_finite, Error, Result};
use crate::operator::LambdaCirculant;
use num_complex::Complex64;

type C = Complex64;

/// P(t) = B1 + Φ^t(P(0) − B1) (discrete, `t` integral) or B1 + exp(tΦ)(P(0) − B1)
/// (continuous): the swarm evolving about the stationary beacon `b`.
pub fn evolve_about_beacon(
    op: &LambdaCirculant,
    p0: &[C],
    b: C,
    t: f64,
    time: Time,
) -> Result<Vec<C>> {
    check_finite("beacon", &[b])?;
    check_finite("p0", p0)?;
    let shifted: Vec<C> = p0.iter().map(|p| p - b).collect();
    let mut out = match time {
        Time::Discrete => {
            if t.fract() != 0.0 || !t.is_finite() {
                return Err(Error::InvalidArgument(format!(
                    "discrete time needs an integer t, got {t}"
                )));
            }
            evolve_discrete(op, &shifted, t as i64)?
        }
        Time::Continuous => evolve_continuous(op, &shifted, t)?,
    };
    out.iter_mut().for_each(|p| *p += b);
    Ok(out)
}

/// What to do instead of asking for a beacon trajectory too large to hold.
const HINT: &str = "steer the swarm along shorter pieces of the path, each started from the last \
                    configuration of the one before";

/// Every configuration of [`BeaconTrajectory`]`::new(op, p0, path)`, P(0…T), as one
/// row-major (T + 1)×N buffer; [`Error::TooLarge`] (checked before any step is computed) when
/// it does not fit in memory, and the errors of [`BeaconTrajectory`].
pub fn beacon_trajectory(op: &LambdaCirculant, p0: &[C], path: &[C]) -> Result<Vec<C>> {
    let tr = BeaconTrajectory::new(op, p0, path)?;
    let len = checked_len::<C>("the beacon trajectory", HINT, tr.len(), op.n())?;
    let mut out = try_with_capacity("the beacon trajectory", HINT, len)?;
    for s in tr {
        out.extend(s?);
    }
    Ok(out)
}

/// P(0), …, P(T) for P(t+1) = ΦP(t) + (I − Φ)1·B(t), the beacon path B(0…T−1) given.
pub struct BeaconTrajectory<'a> {
    op: &'a LambdaCirculant,
    g: Vec<C>,
    path: &'a [C],
    cur: Vec<C>,
    k: usize,
}

impl<'a> BeaconTrajectory<'a> {
    /// A trajectory steered by `path` (length T gives T steps).
    pub fn new(op: &'a LambdaCirculant, p0: &[C], path: &'a [C]) -> Result<Self> {
        if p0.len() != op.n() {
            return Err(Error::LengthMismatch {
                expected: op.n(),
                actual: p0.len(),
            });
        }
        check_finite("p0", p0)?;
        check_finite("beacon path", path)?;
        let ones = vec![C::new(1.0, 0.0); op.n()];
        let phi1 = op.apply(&ones, crate::Op::Plain)?;
        let g = phi1.iter().map(|v| C::new(1.0, 0.0) - v).collect();
        Ok(Self {
            op,
            g,
            path,
            cur: p0.to_vec(),
            k: 0,
        })
    }
}

impl BeaconTrajectory<'_> {
    /// The number of configurations produced in all, T + 1.
    pub fn len(&self) -> usize {
        self.path.len() + 1
    }

    /// Never: a trajectory holds at least P(0).
    pub fn is_empty(&self) -> bool {
        false
    }
}

impl Iterator for BeaconTrajectory<'_> {
    type Item = Result<Vec<C>>;

    /// The next configuration; an [`Error::InvalidArgument`] naming the step at which the
    /// trajectory leaves double precision (after which the iterator is exhausted).
    fn next(&mut self) -> Option<Self::Item> {
        if self.k > self.path.len() {
            return None;
        }
        if self.k > 0 {
            let b = self.path[self.k - 1];
            match self.op.apply(&self.cur, crate::Op::Plain) {
                Ok(mut next) => {
                    next.iter_mut().zip(&self.g).for_each(|(p, g)| *p += g * b);
                    if let Some(i) = next
                        .iter()
                        .position(|z| !(z.re.is_finite() && z.im.is_finite()))
                    {
                        let k = self.k;
                        self.k = self.path.len() + 1;
                        return Some(Err(Error::InvalidArgument(format!(
                            "the beacon trajectory overflows double precision at step {k}: P({k}) \
                             has a non-finite entry at index {i} (P({}) was finite)",
                            k - 1
                        ))));
                    }
                    self.cur = next;
                }
                Err(e) => return Some(Err(e)),
            }
        }
        self.k += 1;
        Some(Ok(self.cur.clone()))
    }
}
