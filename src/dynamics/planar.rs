//! Planar real-linear dynamics (the paper's closing remark on Turing-like morphogenesis):
//! the x and y coordinates evolve under two *different* real λ-circulants Φx, Φy,
//!
//! ```text
//! X(t+1) = Φx X(t),  Y(t+1) = Φy Y(t)      (or dX/dt = Φx X, dY/dt = Φy Y),
//! ```
//!
//! which is real-linear but not complex-linear in P = X + iY. Each coordinate is evolved by
//! the routes of [`crate::dynamics`]; the asymptotic formation combines the dominant real
//! parts: if one coordinate's rate dominates, the other collapses relative to it and the
//! swarm flattens onto a line parallel to an axis.

use super::asymptotics::{tie_tolerance, SHAPE_RTOL};
use super::formation::{classify, Formation, FormationFit};
use super::{evolve_continuous, evolve_discrete, Time};
use crate::alloc::{checked_len, try_with_capacity};
use crate::error::{Error, Result};
use crate::operator::LambdaCirculant;
use num_complex::Complex64;

type C = Complex64;

/// What to do instead of asking for a trajectory too large to hold.
const HINT: &str = "evolve the system to the times you need one at a time (PlanarSystem::evolve)";

/// A pair of real λ-circulants acting on the x and y coordinates.
pub struct PlanarSystem {
    x: LambdaCirculant,
    y: LambdaCirculant,
}

fn is_real(op: &LambdaCirculant) -> bool {
    op.lambda().im == 0.0 && op.first_row().iter().all(|z| z.im == 0.0)
}

impl PlanarSystem {
    /// The system (Φx, Φy); both must be real (real first row and λ) and of one size.
    pub fn new(x: LambdaCirculant, y: LambdaCirculant) -> Result<Self> {
        if x.n() != y.n() {
            return Err(Error::SizeMismatch {
                left: x.n(),
                right: y.n(),
            });
        }
        if !is_real(&x) || !is_real(&y) {
            return Err(Error::InvalidArgument(
                "planar dynamics need real operators (real first rows and real lambda)".into(),
            ));
        }
        Ok(Self { x, y })
    }

    /// N.
    pub fn n(&self) -> usize {
        self.x.n()
    }

    /// The x operator.
    pub fn x_operator(&self) -> &LambdaCirculant {
        &self.x
    }

    /// The y operator.
    pub fn y_operator(&self) -> &LambdaCirculant {
        &self.y
    }

    fn split(p: &[C]) -> (Vec<C>, Vec<C>) {
        (
            p.iter().map(|z| C::new(z.re, 0.0)).collect(),
            p.iter().map(|z| C::new(z.im, 0.0)).collect(),
        )
    }

    /// P(t) for integer (discrete) or real (continuous) t.
    pub fn evolve(&self, p0: &[C], t: f64, time: Time) -> Result<Vec<C>> {
        if p0.len() != self.n() {
            return Err(Error::LengthMismatch {
                expected: self.n(),
                actual: p0.len(),
            });
        }
        let (x0, y0) = Self::split(p0);
        let (xt, yt) = match time {
            Time::Discrete => {
                if t.fract() != 0.0 || !t.is_finite() {
                    return Err(Error::InvalidArgument(format!(
                        "discrete time needs an integer t, got {t}"
                    )));
                }
                (
                    evolve_discrete(&self.x, &x0, t as i64)?,
                    evolve_discrete(&self.y, &y0, t as i64)?,
                )
            }
            Time::Continuous => (
                evolve_continuous(&self.x, &x0, t)?,
                evolve_continuous(&self.y, &y0, t)?,
            ),
        };
        Ok(xt
            .iter()
            .zip(&yt)
            .map(|(x, y)| C::new(x.re, y.re))
            .collect())
    }

    /// P at each time in `times` (row-major len(times)×N); [`Error::TooLarge`] when that does
    /// not fit in memory (checked before anything is computed).
    pub fn trajectory(&self, p0: &[C], times: &[f64], time: Time) -> Result<Vec<C>> {
        let len = checked_len::<C>("the planar trajectory", HINT, times.len(), self.n())?;
        let mut out = try_with_capacity::<C>("the planar trajectory", HINT, len)?;
        for &t in times {
            out.extend(self.evolve(p0, t, time)?);
        }
        Ok(out)
    }

    /// P at steps 0…`steps`: t = k (discrete; `dt` is not used) or t = k·dt (continuous), as
    /// [`trajectory`](Self::trajectory) at those times (row-major (steps + 1)×N).
    /// [`Error::TooLarge`] when that does not fit in memory, checked (and the memory found)
    /// before the times are listed, so an impossible request costs nothing.
    pub fn trajectory_steps(&self, p0: &[C], steps: usize, time: Time, dt: f64) -> Result<Vec<C>> {
        let n = self.n();
        let rows = steps.checked_add(1).ok_or(Error::TooLarge {
            what: "the planar trajectory",
            bytes: (steps as u128 + 1) * n as u128 * std::mem::size_of::<C>() as u128,
            hint: HINT,
        })?;
        let len = checked_len::<C>("the planar trajectory", HINT, rows, n)?;
        drop(try_with_capacity::<C>("the planar trajectory", HINT, len)?);
        let step = match time {
            Time::Discrete => 1.0,
            Time::Continuous => dt,
        };
        let times: Vec<f64> = (0..rows).map(|k| k as f64 * step).collect();
        self.trajectory(p0, &times, time)
    }

    /// The asymptotic formation: each coordinate's dominant part (real, from its real
    /// operator's modes) and growth rate; the slower coordinate vanishes relative to the
    /// faster one. Returns (formation, fit, rate_x, rate_y, normalised configuration).
    pub fn asymptotics(
        &self,
        p0: &[C],
        time: Time,
    ) -> Result<(Formation, FormationFit, f64, f64, Vec<C>)> {
        let (x0, y0) = Self::split(p0);
        let ax = super::asymptotics(&self.x, time, Some(&x0), None)?;
        let ay = super::asymptotics(&self.y, time, Some(&y0), None)?;
        // Limiting real parts: evolve each coordinate restricted to its dominant modes (a real
        // operator's dominant modes come in conjugate pairs, so the restriction is real).
        let xq = super::evolve_with(&self.x, &x0, |_| C::new(1.0, 0.0), Some(&ax.dominant_modes))?;
        let yq = super::evolve_with(&self.y, &y0, |_| C::new(1.0, 0.0), Some(&ay.dominant_modes))?;
        let (rx, ry) = (ax.rate, ay.rate);
        // The rates tie within the eigenvalues' error bound (as the modes of one operator).
        let big = |op: &LambdaCirculant| {
            op.eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max)
        };
        let tie = tie_tolerance(self.n()) * big(&self.x).max(big(&self.y)).max(f64::MIN_POSITIVE);
        let q: Vec<C> = if (rx - ry).abs() <= tie {
            xq.iter()
                .zip(&yq)
                .map(|(x, y)| C::new(x.re, y.re))
                .collect()
        } else if rx > ry {
            xq.iter().map(|x| C::new(x.re, 0.0)).collect()
        } else {
            yq.iter().map(|y| C::new(0.0, y.re)).collect()
        };
        let (f, fit) = classify(&q, SHAPE_RTOL)?;
        Ok((f, fit, rx, ry, q))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system() -> PlanarSystem {
        let x = LambdaCirculant::new(
            vec![C::new(0.5, 0.0), C::new(0.3, 0.0), C::new(0.2, 0.0)],
            C::new(0.9, 0.0),
        )
        .unwrap();
        let y = LambdaCirculant::new(
            vec![C::new(-1.0, 0.0), C::new(0.7, 0.0), C::new(0.1, 0.0)],
            C::new(-0.5, 0.0),
        )
        .unwrap();
        PlanarSystem::new(x, y).unwrap()
    }

    #[test]
    fn trajectory_steps_is_the_trajectory_at_k_dt() {
        let s = system();
        let p0 = [C::new(1.0, 2.0), C::new(-0.5, 0.25), C::new(3.0, -1.0)];
        for (time, dt, step) in [
            (Time::Discrete, 0.3, 1.0),
            (Time::Continuous, 0.3, 0.3),
            (Time::Continuous, -0.5, -0.5),
        ] {
            let got = s.trajectory_steps(&p0, 5, time, dt).unwrap();
            let times: Vec<f64> = (0..6).map(|k| k as f64 * step).collect();
            assert_eq!(got, s.trajectory(&p0, &times, time).unwrap());
        }
        assert_eq!(
            s.trajectory_steps(&p0, 0, Time::Discrete, 1.0).unwrap(),
            p0.to_vec()
        );
    }

    #[test]
    fn trajectory_steps_too_large_is_an_error_before_any_work() {
        let s = system();
        let p0 = [C::new(1.0, 0.0); 3];
        for steps in [usize::MAX, 1usize << 60] {
            match s.trajectory_steps(&p0, steps, Time::Discrete, 1.0) {
                Err(Error::TooLarge { what, bytes, hint }) => {
                    assert_eq!(what, "the planar trajectory");
                    assert_eq!(bytes, (steps as u128 + 1) * 3 * 16);
                    assert_eq!(hint, HINT);
                }
                other => panic!("{other:?}"),
            }
        }
    }
}
