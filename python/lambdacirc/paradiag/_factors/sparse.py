"""The sparse path: S_k as a complex csc matrix, factorised once with
``scipy.sparse.linalg.splu``."""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

from .._types import ComplexArray, Solver
from ._base import ModeFactor, singular


class SparseFactor(ModeFactor):
    """SuperLU factors of S_k = Σ_j d_{j,k}·A_j (A_j scipy.sparse, csc)."""

    def __init__(self, k: int, coeffs: ComplexArray, lu: Any) -> None:
        super().__init__(k, coeffs)
        self.lu = lu

    @classmethod
    def factorise(cls, mats: Sequence[Any], k: int, coeffs: ComplexArray,
                  solver: Optional[Solver]) -> "SparseFactor":
        import scipy.sparse as sp
        from scipy.sparse.linalg import splu

        s = mats[0] * complex(coeffs[0])
        for c, m in zip(coeffs[1:], mats[1:]):
            s = s + m * complex(c)
        try:
            return cls(k, coeffs, splu(sp.csc_matrix(s, dtype=np.complex128)))
        except RuntimeError as e:  # SuperLU: "Factor is exactly singular"
            raise singular(k, coeffs, str(e)) from None

    def solve(self, rhs: ComplexArray) -> ComplexArray:
        return np.asarray(self.lu.solve(rhs), dtype=np.complex128)
