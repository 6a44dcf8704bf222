"""The paper's interactions (closed-form spectra in the docs and ``eigenvalues_closed_form``).

* ``darboux(n, lam)`` — discrete: m = (1/2, 1/2, 0, …, 0); μ_l = (1 + z_l)/2.
* ``centroid_gathering(n, alpha, lam)`` — discrete: m = (α, β_F, …, β_F) with
  β_F = (1−α)/(N−1) and λ = β_B/β_F; μ_l = α − β_F + β_F(λ−1)/(z_l − 1) (z_l ≠ 1).
* ``centroid_gathering_weights(n, alpha, beta_f, beta_b)`` — the same with free weights.
* ``cyclic_pursuit(n, lam=1, rotation=0.0)`` — continuous: dP_k/dt = e^{iθ}(P_{k+1} − P_k),
  λ on the wrap-around; μ_l = e^{iθ}(z_l − 1).

z_l = γ·exp(−2πil/N), γ the principal N-th root of λ.
"""

from __future__ import annotations

from typing import Literal

from ._core import centroid_gathering, centroid_gathering_weights, cyclic_pursuit, darboux
from ._core import preset_eigenvalues as _preset_eigenvalues
from ._typing import CArray, Number

__all__ = [
    "centroid_gathering",
    "centroid_gathering_weights",
    "cyclic_pursuit",
    "darboux",
    "eigenvalues_closed_form",
]


def eigenvalues_closed_form(
    kind: Literal["darboux", "centroid_gathering", "cyclic_pursuit"],
    n: int,
    lam: Number = 1.0,
    alpha: float = 0.0,
    rotation: float = 0.0,
) -> CArray:
    """Closed-form eigenvalues of a preset (``kind`` is "darboux", "centroid_gathering" or
    "cyclic_pursuit"), in the order of ``LambdaCirculant.eigenvalues()``."""
    return _preset_eigenvalues(kind, n, complex(lam), float(alpha), float(rotation))
