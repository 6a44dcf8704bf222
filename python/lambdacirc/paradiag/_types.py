"""The type aliases of ``lambdacirc.paradiag``'s signatures."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import numpy.typing as npt

ComplexArray = npt.NDArray[np.complex128]
Array = npt.NDArray[Any]
# solver(shift_coefficients, rhs) -> the solution of Σ_j d_j·A_j y = rhs
Solver = Callable[[ComplexArray, ComplexArray], npt.ArrayLike]
Matrix = Any  # a scipy.sparse matrix/array, a dense 2-D array or a 1-D diagonal
