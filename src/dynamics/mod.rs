//! Swarm dynamics driven by a λ-circulant: P(t+1) = ΦP(t) (discrete) or dP/dt = ΦP(t)
//! (continuous), P ∈ ℂ^N the agents' positions.
//!
//! # Modes (the paper's §4, with its typos corrected — see `docs/errata.md`)
//! Φ = T·diag(μ)·T⁻¹ with T = D·F, D = diag(γ^k), F the unitary DFT F\[k,l\] = e^{−2πikl/N}/√N.
//! The modal coordinates are
//!
//! ```text
//! P̃ = T⁻¹P = F*·D⁻¹·P,     P̃_l = (1/√N) Σ_k e^{+2πikl/N} γ^{−k} P_k,     P = T·P̃,
//! ```
//!
//! so P_k = (1/√N) Σ_l P̃_l (z_l)^k with z_l = γe^{−2πil/N}: mode l is the geometric
//! configuration k ↦ z_l^k and evolves as P̃_l(t) = μ_l^t P̃_l(0) (discrete) or
//! e^{μ_l t} P̃_l(0) (continuous). See [`modes`] and [`from_modes`].
//!
//! # Routes
//! [`evolve_discrete`] and [`evolve_continuous`] cost O(N log N) whatever t is:
//! * **modal** (λ ≠ 0 with κ(D) ≤ 10³ or |λ| > 1): P(t) = T·diag(μ^t)·T⁻¹·P(0), with μ^t
//!   formed as |μ|^t·e^{it·arg μ}; for |t| > 10³ (discrete) or |t|·max|μ| > 10³ (continuous)
//!   the modes that matter have μ^t (or e^{tμ}) recomputed in double-double, so the t·ε
//!   error of a double-precision μ does not appear (module `precise`);
//! * **algebra** (λ = 0, where Φ has no eigenbasis, and |λ| < 1 with κ(D) > 10³, where T is
//!   ill-conditioned; see [`route`] for the reason of the split): Φ^t by
//!   repeated squaring of the first row in ℂ\[z\]/(z^N − λ), and
//!   exp(tΦ) by scaling and squaring with a Taylor series (for |λ| > 1 applied to Φᵀ, the
//!   (1/λ)-circulant whose first row holds the large entries), each product being the accurate
//!   λ-circulant product of [`crate::algebra`]; then one accurate product with P(0).
//!
//! [`Route`] and [`route`] tell which one an operator takes.
//!
//! # Restricted and sampled evolution
//! [`evolve_modes`] is P(t) restricted to chosen modes (the same multipliers as
//! [`evolve_discrete`]/[`evolve_continuous`]); [`evolve_with`] applies any function of Φ
//! through its modes. [`Trajectory`] streams P(0), P(dt), …; [`trajectory_batch`] holds every
//! step of a batch of configurations, [`trajectory_at`] and [`trajectory_at_batch`] the
//! configurations at given times.

mod asymptotics;
mod beacon;
mod evolve;
mod formation;
mod planar;
mod precise;
mod sweep;
mod trajectory;

pub use asymptotics::{
    asymptotics, is_similarity_invariant, tie_tolerance, Asymptotics, Convergence, TIE_C,
};
pub use beacon::{beacon_trajectory, evolve_about_beacon, BeaconTrajectory};
#[cfg(feature = "python")]
pub(crate) use evolve::KAPPA_MODAL;
pub use evolve::{
    evolve_continuous, evolve_continuous_batch, evolve_discrete, evolve_discrete_batch,
    evolve_modes, evolve_with, expm, from_modes, modes, route, ModalBasis, Route,
};
pub use formation::{classify, Formation, FormationFit};
pub use planar::PlanarSystem;
pub use sweep::{
    convergence_code, formation_code, sweep, sweep_point, Sweep, SweepError, SweepPoint,
    SweepPreset, SweepSummary, CONVERGENCES, FORMATIONS,
};
pub use trajectory::{trajectory_at, trajectory_at_batch, trajectory_batch, Trajectory};

/// Discrete (P(t+1) = ΦP(t)) or continuous (dP/dt = ΦP(t)) time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Time {
    /// P(t+1) = ΦP(t), integer t.
    Discrete,
    /// dP/dt = ΦP(t), real t.
    Continuous,
}
