"""GMRES in restart cycles with the acceptance on the true residual after every cycle: the
Krylov driver of ``solve`` and ``integrate``."""

from __future__ import annotations

from typing import Any, List, Optional, Tuple

import numpy as np

from ._types import Array

# scipy's defaults kept by ``solve`` and ``integrate``: cycles and Arnoldi steps per cycle.
GMRES_MAXITER = 10
GMRES_RESTART = 20


def gmres_cycles(k_lin: Any, m_lin: Any, f: Array, x0: Optional[Array], rtol: float,
                 atol: float, restart: int, maxiter: int) -> Tuple[Array, List[float], bool]:
    """(x, history, accepted) of at most ``maxiter`` cycles of scipy's gmres (left
    preconditioned, M = ``m_lin``), each of at most ``restart`` Arnoldi steps, each started
    from the previous cycle's x.

    Every cycle is its own scipy call (``maxiter=1``), so a cycle that ends before it met the
    request is followed by another one, whatever ended it: scipy's preconditioned estimate
    reaching rtol·‖M f‖ while the true residual ‖f − Kx‖ does not (rounding of P_α⁻¹ with a
    small α), or a breakdown (an invariant Krylov space, which P_α⁻¹K ≈ I for α → 0 finds
    in two steps), after which scipy itself stops with info > 0 however many cycles remain.
    ``accepted``: scipy's info == 0 on the last cycle (its true residual met max(rtol·‖f‖,
    atol)); the caller recomputes the true residual of the x it returns. ``history``: scipy's
    ``pr_norm`` values of every Arnoldi step (its length is the number of steps)."""
    from scipy.sparse.linalg import gmres

    hist: List[float] = []
    x = x0
    info = 1
    for _ in range(maxiter):
        xs, info = gmres(k_lin, f, x0=x, rtol=rtol, atol=atol, restart=restart, maxiter=1,
                         M=m_lin, callback=lambda pr: hist.append(float(pr)),
                         callback_type="pr_norm")
        if info < 0:
            raise ValueError(f"scipy's gmres reported an illegal input (info={info})")
        x = np.asarray(xs)
        if info == 0 or not np.isfinite(x).all():
            break
    assert x is not None
    return x, hist, info == 0
