"""The solves of the shifted systems S_k = Σ_j d_{j,k}·A_j, one class per path (the
preconditioner's ``kind``): ``sparse`` (splu), ``dense`` (lu_factor) and ``solver`` (the
user's callable), ``multilevel`` (MultilevelCirculant A_j: FFT solves). The ``diagonal`` path has no per-mode solve: the Rust core applies the
whole P_α⁻¹ in one pass."""

from __future__ import annotations

from typing import Dict, Type

from ._base import ModeFactor, checked, singular
from .dense import DenseFactor
from .multilevel import MultilevelFactor
from .solver import SolverFactor
from .sparse import SparseFactor

__all__ = ["FACTORS", "DenseFactor", "ModeFactor", "MultilevelFactor", "SolverFactor",
           "SparseFactor", "checked", "singular"]

# The factor class of each per-mode path, by the preconditioner's kind.
FACTORS: Dict[str, Type[ModeFactor]] = {
    "sparse": SparseFactor,
    "dense": DenseFactor,
    "solver": SolverFactor,
    "multilevel": MultilevelFactor,
}
