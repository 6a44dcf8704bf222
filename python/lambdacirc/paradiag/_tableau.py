"""The Butcher tableaus of the collocation-type implicit Runge–Kutta methods."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from .. import _core


class Tableau(NamedTuple):
    """An s-stage implicit Runge–Kutta method: ``Q`` (s, s), weights ``b`` (s,), nodes ``c``
    (s,) on [0, 1] (increasing) and its classical ``order``.

    One step of size Δt for u' = g(t, u): stage values U_i = u_n + Δt Σ_j Q_ij g(t_n + c_jΔt,
    U_j), then u_{n+1} = u_n + Δt Σ_j b_j g(t_n + c_jΔt, U_j)."""

    Q: npt.NDArray[np.float64]
    b: npt.NDArray[np.float64]
    c: npt.NDArray[np.float64]
    order: int


def tableau(scheme: str, stages: int) -> Tableau:
    """The tableau of ``scheme`` with ``stages`` stages.

    ``scheme``: ``"gauss"`` (Gauss–Legendre collocation, order 2s), ``"radau-iia"`` (order
    2s − 1, stiffly accurate, c_s = 1) or ``"lobatto-iiic"`` (order 2s − 2, s ≥ 2). Stages
    1 … 8. Nodes are the zeros of P_s(2t − 1), P_s − P_{s−1} and P_s − P_{s−2} (shifted
    Legendre polynomials); Q and b are the integrals of the nodes' Lagrange basis (for
    Lobatto IIIC: Q_i1 = b_1 and the conditions C(s − 1)). Every entry is within 2.5e-16 of
    its exact value.

    >>> import numpy as np, lambdacirc as lc
    >>> t = lc.paradiag.tableau("radau-iia", 2)  # Q = [[5, -1], [9, 3]]/12, b = [3, 1]/4
    >>> np.round(12 * t.Q, 14).tolist(), np.round(4 * t.b, 14).tolist(), t.c.tolist(), t.order
    ([[5.0, -1.0], [9.0, 3.0]], [3.0, 1.0], [0.3333333333333333, 1.0], 3)
    """
    if isinstance(stages, bool) or not isinstance(stages, (int, np.integer)):
        raise TypeError(f"stages must be an integer, got {type(stages).__name__}")
    if stages < 0:
        raise ValueError(f"stages must be at least 1, got {stages}")
    q, b, c, order = _core._collocation_tableau(scheme, int(stages))
    for a in (q, b, c):
        a.setflags(write=False)
    return Tableau(q, b, c, order)
