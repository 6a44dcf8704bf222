"""Type aliases of the stubs (``_core.pyi``), importable at run time so that annotations which
name them (``lambdacirc._typing.CArray``) resolve; not part of the public API."""

from typing import Literal, Union

import numpy as np
import numpy.typing as npt

__all__ = ["ArrayLike", "CArray", "Convergence", "FormationName", "Number", "TimeKind"]

#: Anything numpy converts to an array (lists, tuples, arrays, scalars).
ArrayLike = npt.ArrayLike
#: A complex128 array: what every product, solve and evolution returns.
CArray = npt.NDArray[np.complex128]
#: A Python or numpy number (λ, a scalar factor).
Number = Union[complex, float, int]
# The string choices below are unions of one-value Literals, the form type checkers give
# Literal["a", "b"]: so the run-time object is the Union that stubtest expects.

#: The time model of the dynamics.
TimeKind = Union[Literal["discrete"], Literal["continuous"]]
#: The long-run behaviour of ``Asymptotics.convergence``.
Convergence = Union[Literal["converges"], Literal["bounded"], Literal["diverges"]]
#: The formation labels of ``Asymptotics.formation`` and ``classify``.
FormationName = Union[
    Literal["point"],
    Literal["collinear"],
    Literal["regular_polygon"],
    Literal["ellipse"],
    Literal["spiral"],
    Literal["elliptic_spiral"],
    Literal["irregular"],
]
