"""lambdacirc: λ-factor circulant matrices and cyclic swarm dynamics in O(N log N).

A λ-circulant Φ has first row ``m``; each later row is the previous one shifted right, and
entries that wrap around below the diagonal are multiplied by ``lam``::

    Φ[j, k] = m[(k - j) % N] * (lam if k < j else 1)

Conventions
-----------
* γ = lam**(1/N) is the principal root, |λ|^(1/N)·exp(i·arg(λ)/N), arg λ ∈ (−π, π].
* Mode l = 0…N−1 is the configuration k ↦ z_l**k with z_l = γ·exp(−2πil/N); its eigenvalue
  is μ_l = Σ_k m_k z_l**k (the order of ``LambdaCirculant.eigenvalues()``).
* Modal coordinates (``modes``): P̃ = F* D⁻¹ P with D = diag(γ**k) and the unitary DFT
  F[k, l] = exp(−2πikl/N)/√N; ``from_modes`` inverts it.
* Arrays are numpy, and ``@`` is numpy's matmul: ``op @ x`` equals ``op.to_dense() @ x`` for
  x of shape (N,) (Φx), (N, K) (ΦX: Φ maps the columns) and (..., N, K) (each matrix of the
  stack); ``x @ op`` is xᵀΦ for (N,) and XΦ for (..., K, N). ``solve`` follows
  ``numpy.linalg.solve`` likewise (columns). ``matvec``, ``rmatvec`` (Φᴴ) and ``tmatvec``
  (Φᵀ) take one vector, (N,) or (N, 1), as scipy's LinearOperator, and refuse batches.
* A swarm batch of B configurations is a (B, N) array of rows. Map it with
  ``op.apply(P)`` (Φ along the last axis, the fast layout; ``trans="T"``/``"H"`` for Φᵀ, Φᴴ;
  ``axis=`` for any other axis; ``out=`` to reuse an array), or ``P @ op.T``; not
  ``op @ P``, which maps columns. The dynamics (``evolve``, ``trajectory``, ``modes``, …)
  take (B, N) batches of rows as well.
* ``op.aslinearoperator()`` is a ``scipy.sparse.linalg.LinearOperator`` (needs scipy; the
  package does not import scipy otherwise). Operators and LinearOperators pickle (λ and the
  first row bit for bit), so they and their results can cross process boundaries.
* Threads: products of at least 4096 points release the GIL, so one operator can serve a
  ``ThreadPoolExecutor`` (results are bit-identical to serial calls). While such a call runs,
  the array it writes (its ``out=``) cannot be another call's input or ``out=``, and the
  arrays it reads cannot be another call's ``out=``: those calls raise ``ValueError``.

Every computation runs in the Rust core (``lambdacirc._core``); this package only converts
arguments and reports errors.
"""

from typing import TYPE_CHECKING

from . import preconditioners, presets
from .sweep import sweep
from ._result import SolveResult
from ._core import Toeplitz
from ._core import (
    Asymptotics,
    LambdaCirculant,
    MultilevelCirculant,
    MultilevelToeplitz,
    PlanarSystem,
    TrajectoryIter,
    asymptotics,
    beacon_trajectory,
    classify,
    evolve,
    evolve_about_beacon,
    evolve_modes,
    from_modes,
    is_similarity_invariant,
    modes,
    plan_cache_budget,
    plan_cache_bytes,
    set_plan_cache_budget,
    trajectory,
    trajectory_iter,
)
from . import _core, _signatures

_signatures.install(_core)

__all__ = [
    "Asymptotics",
    "LambdaCirculant",
    "MultilevelCirculant",
    "MultilevelToeplitz",
    "PlanarSystem",
    "asymptotics",
    "beacon_trajectory",
    "classify",
    "evolve",
    "evolve_about_beacon",
    "evolve_modes",
    "from_modes",
    "is_similarity_invariant",
    "modes",
    "paradiag",
    "plan_cache_budget",
    "plan_cache_bytes",
    "preconditioners",
    "presets",
    "set_plan_cache_budget",
    "SolveResult",
    "sweep",
    "Toeplitz",
    "trajectory",
    "trajectory_iter",
    "TrajectoryIter",
]


def _installed_version() -> str:
    """The installed distribution's version (Cargo.toml's, which maturin writes into the
    package metadata); "0+unknown" when there is no metadata, as when the package is
    imported from a source tree that was never installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("lambdacirc")
    except PackageNotFoundError:
        return "0+unknown"


__version__ = _installed_version()


if TYPE_CHECKING:
    from . import paradiag as paradiag


def __getattr__(name: str) -> object:
    """``lc.paradiag`` imported on first use: it needs scipy, which ``import lambdacirc``
    does not import."""
    if name == "paradiag":
        import importlib

        return importlib.import_module(".paradiag", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
