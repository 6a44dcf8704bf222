"""The one result type of every iterative solve (``Toeplitz.solve(..., full_output=True)``,
``lambdacirc.paradiag.solve``) and the one non-convergence error."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Union

import numpy as np
import numpy.typing as npt

__all__ = ["SolveResult", "not_converged"]


@dataclass(frozen=True)
class SolveResult:
    """What an iterative solve returned and did.

    ``x``: the solution (float64 for a real operator and real data, else complex128).
    ``converged``: whether the TRUE residual, computed on the returned x, is finite and met
    the request ‖b − Ax‖ ≤ max(rtol·‖b‖, atol). ``iterations``: the iterations made (CG
    steps, GMRES Arnoldi steps over all restart cycles, stationary steps; 0 for a direct
    method). ``residual``: the final true relative residual ‖b − Ax‖/‖b‖ (2-norm).
    ``residuals``: the history the family records (float64, possibly empty: the Toeplitz
    solves record none). ``method``: the method that ran.

    For several right-hand sides at once (a Toeplitz b of shape (N, K)) ``iterations`` and
    ``residual`` are arrays of shape (K,), one entry per column, and ``converged`` is True
    only when every column converged.
    """

    x: npt.NDArray[Any]
    converged: bool
    iterations: Union[int, npt.NDArray[np.int64]]
    residual: Union[float, npt.NDArray[np.float64]]
    residuals: npt.NDArray[np.float64]
    method: str


def not_converged(what: str, iterations: int, residual: float, rtol: float, atol: float,
                  other: str) -> np.linalg.LinAlgError:
    """The one error of a solve that did not converge (``check=True``): it names the
    iterations and the true relative residual reached, and how to get the unconverged
    result; ``other`` is what else to try ("preconditioner", "alpha")."""
    return np.linalg.LinAlgError(
        f"{what} did not converge in {iterations} iterations: relative residual "
        f"{residual:.3e} > rtol {rtol:.3e} (atol {atol:.3e}); raise maxiter, choose another "
        f"{other}, or pass check=False for the unconverged result")
