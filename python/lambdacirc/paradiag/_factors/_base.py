"""What every solve of a shifted system S_k = Σ_j d_{j,k}·A_j (time mode k) has: how it is
made from the A_j and the mode's shift coefficients, how it is applied, and the error that
names a singular mode."""

from __future__ import annotations

from typing import Any, ClassVar, Optional, Sequence

import numpy as np

from .._types import ComplexArray, Solver


def _fmt(coeffs: ComplexArray) -> str:
    return "(" + ", ".join(f"{complex(c):.6g}" for c in coeffs) + ")"


def singular(k: int, coeffs: ComplexArray, why: str) -> np.linalg.LinAlgError:
    """The error of a singular shifted system: its mode ``k``, its shift coefficients and
    ``why``."""
    return np.linalg.LinAlgError(
        f"the shifted system of time mode k = {k}, Σ_j d_j,k·A_j with shift coefficients "
        f"d_k = {_fmt(coeffs)}, is singular ({why}); choose another alpha or check the A_j")


def checked(k: int, coeffs: ComplexArray, y: ComplexArray) -> ComplexArray:
    """``y``, the solution of mode ``k``; LinAlgError when it is not finite (a numerically
    singular system overflows instead of failing to factorise)."""
    if not np.all(np.isfinite(y)):
        raise singular(k, coeffs, "its solution overflows: it is numerically singular")
    return y


class ModeFactor:
    """The solve of one shifted system. Subclasses (one per path: sparse, dense, a user's
    solver) implement :meth:`factorise` and :meth:`solve`; instances pickle, as they cross
    process boundaries to an executor's workers."""

    #: whether :meth:`factorise` does work worth doing (and caching) before the first solve
    factorises: ClassVar[bool] = True
    #: whether, for real c_j, A_j and α, the system of a mode's conjugate partner may be solved
    #: with this one's factors conjugated (conj(S)⁻¹x = conj(S⁻¹ conj(x)))
    conjugate_pairs: ClassVar[bool] = True

    def __init__(self, k: int, coeffs: ComplexArray) -> None:
        self.k = k
        self.coeffs = coeffs

    @classmethod
    def factorise(cls, mats: Sequence[Any], k: int, coeffs: ComplexArray,
                  solver: Optional[Solver]) -> "ModeFactor":
        """The solve of S_k = Σ_j coeffs[j]·mats[j]; LinAlgError (see :func:`singular`) when it
        is singular."""
        raise NotImplementedError

    def solve(self, rhs: ComplexArray) -> ComplexArray:
        """S_k⁻¹ rhs for one transformed right-hand side, shape (N_x,), complex128."""
        raise NotImplementedError
