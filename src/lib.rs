//! # lambdacirc
//!
//! λ-factor circulant matrices in O(N log N), and the cyclic swarm dynamics they drive.
//!
//! A λ-circulant Φ has a first row m = (m_0, …, m_{N−1}); each later row is the previous one
//! shifted right, and the entries that wrap around below the diagonal are multiplied by λ:
//!
//! ```text
//!       ⎡ m_0      m_1      …  m_{N−1} ⎤
//!   Φ = ⎢ λm_{N−1} m_0      …  m_{N−2} ⎥      Φ[j,k] = m_{(k−j) mod N}·(λ if k < j else 1)
//!       ⎢   ⋮               ⋱     ⋮    ⎥
//!       ⎣ λm_1     λm_2     …  m_0     ⎦
//! ```
//!
//! With γ = λ^(1/N) (the principal root) and D = diag(1, γ, …, γ^{N−1}), Φ = D·Circ·D⁻¹ where
//! Circ is the circulant with first row m_k γ^k, so Φ is diagonalised by a scaled DFT and its
//! eigenvalues are μ_l = m(γ e^{−2πil/N}), l = 0…N−1 (see [`spectrum`]).
//!
//! * [`operator`]: the operator, its products Φx, Φᵀx, Φᴴx ([`Op`]; one vector or a batch),
//!   accurate for every λ including 0 and |λ| = 1e±12.
//! * [`linop`]: the operator and preconditioner traits every family implements and the
//!   Krylov solvers of [`solve`] ([`solve::cg`], [`solve::gmres`]) take.
//! * [`spectrum`]: γ, D, eigenvalues, dominant modes.
//! * [`solve`]: Φx = b, accurate for every λ, with singular/least-squares handling.
//! * [`algebra`]: products, sums, powers and inverses of λ-circulants (ℂ\[z\]/(z^N − λ)).
//! * [`dynamics`]: P(t+1) = ΦP(t) and dP/dt = ΦP(t): evolution to any t in O(N log N),
//!   streaming trajectories, modal coordinates, the asymptotic formation, beacons, planar
//!   (x/y) dynamics.
//! * [`multilevel`]: multilevel λ-circulants (one factor per level) and multilevel Toeplitz
//!   matrices of shape (n_1, …, n_d), C order: products on d-dimensional FFTs accurate for
//!   every λ_l, eigenvalues, certified solves, the algebra, PCG/GMRES with level-wise Strang
//!   and optimal preconditioners.
//! * [`paradiag`]: ParaDiag (all-at-once time-parallel solves): the scaled time FFT, the
//!   block α-circulant preconditioner P_α⁻¹ (one pass for diagonal spatial blocks) and K U.
//! * [`plans`]: the process-wide FFT plan cache, bounded by a byte budget (LRU).
//! * [`toeplitz`]: square Toeplitz matrices (scipy's convention), their O(N log N) products
//!   through a circulant + skew-circulant pair, `from_symbol`, and preconditioned solves.
//! * [`preconditioners`] (= [`toeplitz::preconditioners`]): Strang, T. Chan's optimal, Tyrtyshnikov's superoptimal and
//!   symbol-sampled λ-circulant preconditioners of Toeplitz matrices.
//! * [`presets`]: the paper's interactions (Darboux / cyclic pursuit, centroid gathering,
//!   rotated continuous pursuit) with their closed-form spectra; the paper's errata are in
//!   `docs/errata.md`.
//!
//! The Python bindings (module `lambdacirc._core`, behind the `python` feature) are a thin
//! layer over these modules.
//!
//! These pages are also part of the project's documentation site (`bash scripts/docs.sh`
//! builds it into `target/docs/html`, with this crate's pages in `rust/`): from there, the
//! [user guide, the Python API reference and the gallery](../../index.html) (the link
//! resolves in that site, not on docs.rs).
//!
//! ```
//! use lambdacirc::{Complex64, LambdaCirculant, Op};
//! // Generalised Darboux polygon evolution / discrete cyclic pursuit, N = 5, λ = i.
//! let half = Complex64::new(0.5, 0.0);
//! let zero = Complex64::new(0.0, 0.0);
//! let phi = LambdaCirculant::new(vec![half, half, zero, zero, zero], Complex64::i())?;
//! let p0: Vec<Complex64> = (0..5).map(|k| Complex64::new(k as f64, (k * k) as f64)).collect();
//! let p1 = phi.apply(&p0, Op::Plain)?;
//! // Agent 4 moves to the midpoint of itself and λ·P_0.
//! assert!((p1[4] - (p0[4] + Complex64::i() * p0[0]) * 0.5).norm() < 1e-14);
//! # Ok::<(), lambdacirc::Error>(())
//! ```

#![deny(missing_docs)]

pub mod algebra;
mod alloc;
mod direct;
pub mod dynamics;
pub mod error;
mod fft;
mod kernel;
pub mod multilevel;
pub use solve::linop;
pub mod operator;
pub mod paradiag;
mod pointwise;
mod pow2;
pub mod presets;
pub mod scalar;
mod scale;
mod simd;
pub mod solve;
pub mod spectrum;
pub mod toeplitz;

#[cfg(feature = "python")]
mod python;

pub use error::{Error, Result};
pub use fft::plans;
pub use num_complex::Complex64;
pub use operator::{LambdaCirculant, Method, Op};
pub use solve::{Singular, SolveOptions};
pub use toeplitz::preconditioners;

/// The README's Rust example, compiled and run as a doc test.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
