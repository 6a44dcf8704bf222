"""The multilevel path: spatial operators A_j given as ``lambdacirc.MultilevelCirculant`` of
the same levels and factors (a periodic space: one diagonalisation V for all of them), so
S_k = Σ_j d_{j,k}·A_j is the multilevel λ-circulant of the same V, formed in the algebra and
solved by its certified FFT solve (no matrix is ever formed)."""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

from .._types import ComplexArray, Solver
from ._base import ModeFactor, singular


class MultilevelFactor(ModeFactor):
    """S_k = Σ_j d_{j,k}·A_j as a MultilevelCirculant (A_j MultilevelCirculant, one V)."""

    def __init__(self, k: int, coeffs: ComplexArray, s: Any) -> None:
        super().__init__(k, coeffs)
        self.s = s

    @classmethod
    def factorise(cls, mats: Sequence[Any], k: int, coeffs: ComplexArray,
                  solver: Optional[Solver]) -> "MultilevelFactor":
        s = mats[0] * complex(coeffs[0])
        for c, m in zip(coeffs[1:], mats[1:]):
            s = s + m * complex(c)
        try:
            s.inv()  # the certified singularity check of the multilevel solve
        except np.linalg.LinAlgError as e:
            raise singular(k, coeffs, str(e)) from None
        return cls(k, coeffs, s)

    def solve(self, rhs: ComplexArray) -> ComplexArray:
        try:
            return np.asarray(self.s.solve(rhs), dtype=np.complex128)
        except np.linalg.LinAlgError as e:
            raise singular(self.k, self.coeffs, str(e)) from None
