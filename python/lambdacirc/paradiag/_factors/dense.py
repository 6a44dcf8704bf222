"""The dense path: S_k as a complex array, factorised once with ``scipy.linalg.lu_factor``."""

from __future__ import annotations

import warnings
from typing import Any, Optional, Sequence, Tuple

import numpy as np

from .._types import Array, ComplexArray, Solver
from ._base import ModeFactor, singular


class DenseFactor(ModeFactor):
    """LU factors with pivots of S_k = Σ_j d_{j,k}·A_j (A_j dense 2-D arrays)."""

    def __init__(self, k: int, coeffs: ComplexArray, lu: Tuple[Array, Array]) -> None:
        super().__init__(k, coeffs)
        self.lu = lu

    @classmethod
    def factorise(cls, mats: Sequence[Any], k: int, coeffs: ComplexArray,
                  solver: Optional[Solver]) -> "DenseFactor":
        from scipy.linalg import lu_factor

        s = np.zeros(mats[0].shape, dtype=np.complex128)
        for c, m in zip(coeffs, mats):
            s += complex(c) * m
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an exactly zero pivot is reported below instead
            lu, piv = lu_factor(s, check_finite=False)
        diag = np.abs(np.diag(lu))
        if not np.all(diag > 0):
            raise singular(k, coeffs, f"zero pivot {int(np.argmin(diag))} in its LU factors")
        return cls(k, coeffs, (lu, piv))

    def solve(self, rhs: ComplexArray) -> ComplexArray:
        from scipy.linalg import lu_solve

        return np.asarray(lu_solve(self.lu, rhs, check_finite=False), dtype=np.complex128)
