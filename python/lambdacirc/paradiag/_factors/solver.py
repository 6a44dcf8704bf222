"""The user's path: ``solver(shift_coefficients, rhs)`` called for each mode and right-hand
side; nothing is factorised ahead, and no conjugate symmetry is assumed of it."""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

from .._types import ComplexArray, Solver
from ._base import ModeFactor, checked


class SolverFactor(ModeFactor):
    """S_k⁻¹ by the user's ``solver``, called with copies of the mode's shift coefficients and
    of the right-hand side; its result must have the right-hand side's shape and be finite."""

    factorises = False
    conjugate_pairs = False

    def __init__(self, k: int, coeffs: ComplexArray, solver: Solver) -> None:
        super().__init__(k, coeffs)
        self.solver = solver

    @classmethod
    def factorise(cls, mats: Sequence[Any], k: int, coeffs: ComplexArray,
                  solver: Optional[Solver]) -> "SolverFactor":
        assert solver is not None
        return cls(k, coeffs, solver)

    def solve(self, rhs: ComplexArray) -> ComplexArray:
        out = np.asarray(self.solver(self.coeffs.copy(), rhs.copy()))
        if out.shape != rhs.shape:
            raise ValueError(f"solver returned shape {out.shape} for mode k = {self.k}, "
                             f"expected {rhs.shape}")
        return checked(self.k, self.coeffs, out.astype(np.complex128, copy=False))
