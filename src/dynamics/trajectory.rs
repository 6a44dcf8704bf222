//! Trajectories: every step 0…T as a streaming iterator, or the configuration at given times.

use super::evolve::{expm, multipliers, route, ModalBasis, Mult, Route};
use super::{evolve_continuous, evolve_discrete, Time};
use crate::alloc::{checked_len, try_filled, try_with_capacity};
use crate::error::{check_finite, Error, Result};
use crate::operator::LambdaCirculant;
use num_complex::Complex64;

type C = Complex64;

/// Steps between re-anchoring the modal multipliers: every `REANCHOR` steps the running
/// product μ^t is recomputed directly (in double-double for large t), so rounding does not
/// accumulate over long trajectories.
const REANCHOR: usize = 64;

enum State {
    Modal {
        op: Box<LambdaCirculant>,
        basis: Box<ModalBasis>,
        p0t: Vec<C>,
        step: Vec<C>,
        cur: Vec<C>,
        scratch: Vec<C>,
        continuous_dt: Option<f64>,
    },
    Product {
        op: Box<LambdaCirculant>,
        cur: Vec<C>,
    },
}

/// The configurations P(0), P(dt), …, P(T·dt), produced one at a time (T·N need not fit in
/// memory). On the modal route a step costs one length-N FFT and two O(N) passes (the
/// multipliers μ or e^{μ·dt} are applied to the modal coordinates, which are mapped back);
/// on the algebra route a step is one accurate product with Φ (discrete) or exp(dt·Φ).
pub struct Trajectory {
    state: State,
    /// The index of the next configuration; `None` once the trajectory is exhausted (after
    /// P(steps) or an error), so that no count can overflow even for steps = usize::MAX.
    k: Option<usize>,
    steps: usize,
}

impl Trajectory {
    /// Discrete steps 0…`steps` of P(t+1) = ΦP(t).
    pub fn discrete(op: &LambdaCirculant, p0: &[C], steps: usize) -> Result<Self> {
        Self::build(op, p0, steps, None)
    }

    /// Continuous-time samples at t = 0, dt, …, steps·dt of dP/dt = ΦP.
    pub fn continuous(op: &LambdaCirculant, p0: &[C], steps: usize, dt: f64) -> Result<Self> {
        if !dt.is_finite() {
            return Err(Error::NonFinite {
                what: "dt",
                index: 0,
            });
        }
        Self::build(op, p0, steps, Some(dt))
    }

    fn build(op: &LambdaCirculant, p0: &[C], steps: usize, dt: Option<f64>) -> Result<Self> {
        if p0.len() != op.n() {
            return Err(Error::LengthMismatch {
                expected: op.n(),
                actual: p0.len(),
            });
        }
        check_finite("p0", p0)?;
        let state = match route(op) {
            Route::Modal => {
                let basis = Box::new(op.modal_basis()?.clone());
                let mut scratch = vec![C::new(0.0, 0.0); basis.scratch_len()];
                let mut p0t = vec![C::new(0.0, 0.0); op.n()];
                basis.to_modes(p0, &mut p0t, &mut scratch);
                let step = basis
                    .eigenvalues()
                    .iter()
                    .map(|&m| match dt {
                        None => m,
                        Some(dt) => (m * dt).exp(),
                    })
                    .collect();
                State::Modal {
                    op: Box::new(op.clone()),
                    cur: p0t.clone(),
                    p0t,
                    step,
                    basis,
                    scratch,
                    continuous_dt: dt,
                }
            }
            Route::Algebra => {
                let step_op = match dt {
                    None => op.clone(),
                    Some(dt) => expm(op, dt)?,
                };
                State::Product {
                    op: Box::new(step_op),
                    cur: p0.to_vec(),
                }
            }
        };
        Ok(Self {
            state,
            k: Some(0),
            steps,
        })
    }

    /// Writes the next configuration into `out` (length N) and returns `true`, or returns
    /// `false` when the trajectory is exhausted. Allocation-free.
    pub fn next_into(&mut self, out: &mut [C]) -> Result<bool> {
        let Some(k) = self.k else {
            return Ok(false);
        };
        let n = match &self.state {
            State::Modal { cur, .. } | State::Product { cur, .. } => cur.len(),
        };
        if out.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: out.len(),
            });
        }
        match &mut self.state {
            State::Modal {
                op,
                basis,
                p0t,
                step,
                cur,
                scratch,
                continuous_dt,
            } => {
                if k > 0 {
                    if k.is_multiple_of(REANCHOR) {
                        let m = multipliers(
                            op,
                            match continuous_dt {
                                None => Mult::Power(k as i64),
                                Some(dt) => Mult::Exp(*dt * k as f64),
                            },
                        );
                        cur.iter_mut()
                            .zip(p0t.iter().zip(&m))
                            .for_each(|(c, (p, m))| *c = p * m);
                    } else {
                        cur.iter_mut().zip(step.iter()).for_each(|(c, s)| *c *= s);
                    }
                }
                basis.from_modes(cur, out, scratch);
            }
            State::Product { op, cur } => {
                if k > 0 {
                    op.apply_into(cur, out, crate::Op::Plain)?;
                    cur.copy_from_slice(out);
                } else {
                    out.copy_from_slice(cur);
                }
            }
        }
        self.k = (k < self.steps).then_some(k + 1);
        if out.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            self.k = None;
            return Err(Error::Overflow {
                what: "the trajectory",
            });
        }
        Ok(true)
    }
}

impl Iterator for Trajectory {
    type Item = Result<Vec<C>>;

    fn next(&mut self) -> Option<Self::Item> {
        let n = match &self.state {
            State::Modal { cur, .. } | State::Product { cur, .. } => cur.len(),
        };
        let mut out = vec![C::new(0.0, 0.0); n];
        match self.next_into(&mut out) {
            Ok(true) => Some(Ok(out)),
            Ok(false) => None,
            Err(e) => {
                self.k = None;
                Some(Err(e))
            }
        }
    }
}

/// What to do instead of asking for a trajectory too large to hold.
const HINT: &str = "iterate over the steps with lambdacirc::dynamics::Trajectory, or evolve to \
                    the times you need one at a time (evolve_discrete, evolve_continuous)";

/// The configurations at the given times (integers in discrete time), each computed
/// independently in O(N log N); returns a row-major (len(times))×N buffer, or
/// [`Error::TooLarge`] (checked before anything is computed) when it does not fit in memory.
pub fn trajectory_at(op: &LambdaCirculant, p0: &[C], times: &[f64], time: Time) -> Result<Vec<C>> {
    let len = checked_len::<C>("the trajectory", HINT, times.len(), op.n())?;
    let mut out = try_with_capacity::<C>("the trajectory", HINT, len)?;
    for (i, &t) in times.iter().enumerate() {
        out.extend(configuration_at(op, p0, i, t, time)?);
    }
    Ok(out)
}

/// [`trajectory_at`] for each of the B configurations of `p0` (B×N, row-major): a row-major
/// (len(times))×B×N buffer, P_i(times\[k\]) at index (k·B + i)·N. [`Error::BatchShape`] when
/// the length of `p0` is not a multiple of N; [`Error::TooLarge`] (checked before anything
/// is computed) when the result does not fit in memory.
pub fn trajectory_at_batch(
    op: &LambdaCirculant,
    p0: &[C],
    times: &[f64],
    time: Time,
) -> Result<Vec<C>> {
    let n = op.n();
    if !p0.len().is_multiple_of(n) {
        return Err(Error::BatchShape { n, len: p0.len() });
    }
    let len = checked_len::<C>("the trajectory", HINT, times.len(), p0.len())?;
    let mut out = try_with_capacity("the trajectory", HINT, len)?;
    for (k, &t) in times.iter().enumerate() {
        for pi in p0.chunks_exact(n) {
            out.extend(configuration_at(op, pi, k, t, time)?);
        }
    }
    Ok(out)
}

/// The configurations at steps 0…`steps` of each of the B configurations of `p0` (B×N,
/// row-major): P(k) (discrete; `dt` is not used) or P(k·dt) (continuous), as a row-major
/// (steps + 1)×B×N buffer, P_i(k) at index (k·B + i)·N, each row streamed by a
/// [`Trajectory`]. [`Error::BatchShape`] when the length of `p0` is not a multiple of N;
/// [`Error::TooLarge`] (checked before any step is computed, also when steps + 1 overflows)
/// when the result does not fit in memory.
pub fn trajectory_batch(
    op: &LambdaCirculant,
    p0: &[C],
    steps: usize,
    time: Time,
    dt: f64,
) -> Result<Vec<C>> {
    let n = op.n();
    if !p0.len().is_multiple_of(n) {
        return Err(Error::BatchShape { n, len: p0.len() });
    }
    let b = p0.len() / n;
    let rows = steps.checked_add(1).ok_or(Error::TooLarge {
        what: "the trajectory",
        bytes: (steps as u128 + 1) * p0.len() as u128 * std::mem::size_of::<C>() as u128,
        hint: HINT,
    })?;
    let len = checked_len::<C>("the trajectory", HINT, rows, p0.len())?;
    let mut out = try_filled("the trajectory", HINT, len, C::new(0.0, 0.0))?;
    // Each step is written straight into its (k, i) slot.
    for (i, pi) in p0.chunks_exact(n).enumerate() {
        let mut tr = match time {
            Time::Discrete => Trajectory::discrete(op, pi, steps)?,
            Time::Continuous => Trajectory::continuous(op, pi, steps, dt)?,
        };
        for k in 0..rows {
            let at = (k * b + i) * n;
            tr.next_into(&mut out[at..at + n])?;
        }
    }
    Ok(out)
}

/// P(t) for `times[i]` = `t` (named by its index in error messages): Φ^t·p0 for an integer t
/// (discrete) or exp(tΦ)·p0 (continuous).
fn configuration_at(
    op: &LambdaCirculant,
    p0: &[C],
    i: usize,
    t: f64,
    time: Time,
) -> Result<Vec<C>> {
    if !t.is_finite() {
        return Err(Error::NonFinite {
            what: "times",
            index: i,
        });
    }
    match time {
        Time::Discrete => {
            if t.fract() != 0.0 || t.abs() > 9.0e15 {
                return Err(Error::InvalidArgument(format!(
                    "discrete time needs integer times, got times[{i}] = {t}"
                )));
            }
            evolve_discrete(op, p0, t as i64)
        }
        Time::Continuous => evolve_continuous(op, p0, t),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn row(n: usize, seed: u64) -> Vec<C> {
        // A fixed, irrational-looking row and start (no RNG crate needed).
        (0..n)
            .map(|k| {
                let x = (seed as f64 + 1.0) * 0.754_877_666 + k as f64 * 0.569_840_29;
                C::new((x * 7.1).sin() * 0.5, (x * 3.3).cos() * 0.5)
            })
            .collect()
    }

    fn rel_err(a: &[C], b: &[C]) -> f64 {
        let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_sqr()).sum();
        let s: f64 = b.iter().map(|y| y.norm_sqr()).sum();
        (d / s.max(f64::MIN_POSITIVE)).sqrt()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

        /// Row (k, i) of the batch is the i-th configuration's P(k), as [`Trajectory`] streams
        /// it (bit for bit) and as evolution to t = k gives it (the evolution contract, 1e-10).
        #[test]
        fn trajectory_batch_is_each_configurations_trajectory(
            n in 1usize..20, b in 0usize..4, steps in 0usize..12, seed in 0u64..1000,
            lam_re in -2.0f64..2.0, continuous in any::<bool>(),
        ) {
            let op = LambdaCirculant::new(row(n, seed), C::new(lam_re, 0.3)).unwrap();
            let p0 = row(n * b, seed + 1);
            let (time, dt) = if continuous { (Time::Continuous, 0.25) } else { (Time::Discrete, 7.0) };
            let out = trajectory_batch(&op, &p0, steps, time, dt).unwrap();
            prop_assert_eq!(out.len(), (steps + 1) * b * n);
            for (i, pi) in p0.chunks_exact(n.max(1)).enumerate() {
                let mut tr = match time {
                    Time::Discrete => Trajectory::discrete(&op, pi, steps).unwrap(),
                    Time::Continuous => Trajectory::continuous(&op, pi, steps, dt).unwrap(),
                };
                for k in 0..=steps {
                    let got = &out[(k * b + i) * n..(k * b + i + 1) * n];
                    prop_assert_eq!(got, &tr.next().unwrap().unwrap()[..]);
                    let want = match time {
                        Time::Discrete => evolve_discrete(&op, pi, k as i64).unwrap(),
                        Time::Continuous => evolve_continuous(&op, pi, k as f64 * dt).unwrap(),
                    };
                    prop_assert!(rel_err(got, &want) <= 1e-10);
                }
            }
            // The times form gives the same configurations (each evolved independently).
            let times: Vec<f64> = (0..=steps).map(|k| match time {
                Time::Discrete => k as f64,
                Time::Continuous => k as f64 * dt,
            }).collect();
            let at = trajectory_at_batch(&op, &p0, &times, time).unwrap();
            prop_assert_eq!(at.len(), out.len());
            for (k, &t) in times.iter().enumerate() {
                for (i, pi) in p0.chunks_exact(n).enumerate() {
                    let got = &at[(k * b + i) * n..(k * b + i + 1) * n];
                    prop_assert_eq!(got, &configuration_at(&op, pi, k, t, time).unwrap()[..]);
                }
            }
        }
    }

    #[test]
    fn batch_errors() {
        let op = LambdaCirculant::new(row(4, 0), C::new(1.0, 0.0)).unwrap();
        let p0 = row(6, 1);
        assert!(matches!(
            trajectory_batch(&op, &p0, 3, Time::Discrete, 1.0),
            Err(Error::BatchShape { n: 4, len: 6 })
        ));
        assert!(matches!(
            trajectory_at_batch(&op, &p0, &[0.0], Time::Discrete),
            Err(Error::BatchShape { n: 4, len: 6 })
        ));
        // steps + 1 overflowing, and a result beyond memory: TooLarge before any step.
        let p0 = row(8, 1);
        for steps in [usize::MAX, usize::MAX / 4] {
            match trajectory_batch(&op, &p0, steps, Time::Discrete, 1.0) {
                Err(Error::TooLarge { what, bytes, .. }) => {
                    assert_eq!(what, "the trajectory");
                    assert_eq!(bytes, (steps as u128 + 1) * 8 * 16);
                }
                other => panic!("{other:?}"),
            }
        }
        // Non-integral discrete times name their index.
        let e = trajectory_at_batch(&op, &p0[..4], &[0.0, 1.5], Time::Discrete).unwrap_err();
        assert!(e.to_string().contains("times[1] = 1.5"), "{e}");
    }
}
