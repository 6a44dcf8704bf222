"""The all-at-once solve of K U = F: GMRES or the stationary iteration with the ParaDiag
preconditioner, on the problem scaled by powers of two, and its result."""

from __future__ import annotations

import concurrent.futures as cf
import enum
import math
import numbers
from dataclasses import dataclass
from typing import Any, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from .._choices import choice
from .._result import SolveResult, not_converged
from ._all_at_once import AllAtOnce
from ._args import _as_alpha, _as_rhs
from ._krylov import GMRES_MAXITER, GMRES_RESTART, gmres_cycles
from ._preconditioner import Preconditioner
from ._scaling import _exponent, _ldexp, _scaled_terms, _term_exponents
from ._types import Array, ComplexArray, Matrix, Solver

_EPS = float(np.finfo(np.float64).eps)
# The smallest |α| the balanced rule picks: accepted by the preconditioner for every N_t.
MIN_ALPHA = 1e-12


class Method(enum.Enum):
    """``solve``'s ``method``."""

    GMRES = "gmres"
    STATIONARY = "stationary"


class Adaptive(enum.Enum):
    """``solve``'s ``adaptive``: a fixed α, or a new α each step (True and "alpha" alike)."""

    OFF = False
    ON = True
    ALPHA = "alpha"


@dataclass(frozen=True)
class ParadiagResult(SolveResult):
    """The outcome of ``solve``: a :class:`lambdacirc.SolveResult` with ParaDiag's extras.

    ``x`` (also ``U``, the same array): the solution, (N_t, N_x). ``iterations``: GMRES inner iterations over all cycles
    (Arnoldi steps, one P_α⁻¹ and one K product each) or stationary steps. ``residuals``: the history, one
    entry per iteration: for GMRES scipy's estimate of the left-preconditioned residual
    ‖P_α⁻¹(F − K U_k)‖ divided by ‖F‖ (``callback_type="pr_norm"``); for the stationary
    iteration the true relative residual ‖F − K U_k‖/‖F‖ before step k. ``residual``: the
    final true relative residual ‖F − K U‖/‖F‖ (2-norm). ``alphas``: the α of every
    preconditioner application sequence (one entry for a fixed α; one per step when
    adaptive). ``converged``: whether the true residual is finite and met the request,
    ‖F − K U‖ ≤ max(rtol·‖F‖, atol) (for GMRES also scipy's info == 0).
    """

    alphas: Tuple[complex, ...] = ()

    @property
    def U(self) -> Array:
        """The solution, (N_t, N_x): the same array as ``x``."""
        return self.x


class _ScaledSolver:
    """A user's solver for the shifted systems of the problem scaled by ``_scaled_terms``:
    with c'_j = 2^−e_c[j] c_j the shift coefficients are d'_j = 2^−e_c[j] d_j and
    Σ_j d'_j A'_j = 2^−E Σ_j d_j A_j, so the scaled system's solution is 2^E times that of
    the user's system Σ_j d_j A_j y = r (module level, so that it pickles for processes)."""

    def __init__(self, solver: Solver, ec: Tuple[int, ...], big: int) -> None:
        self.solver, self.ec, self.big = solver, ec, big

    def __call__(self, d: ComplexArray, r: ComplexArray) -> ComplexArray:
        du = np.array([complex(_ldexp(np.asarray(x), e)) for x, e in zip(d, self.ec)])
        y = np.asarray(self.solver(du, r))
        return np.asarray(_ldexp(y.astype(np.complex128, copy=False), self.big))


def _balanced_alpha(alpha: complex, prev: complex, ratio: Optional[float], n_t: int,
                    tol_inner: float = 0.0) -> complex:
    """The α of the next step of the residual-correction iteration U ← U + P_α⁻¹(F − KU).

    Error model of one step with α (the form iterated here, where P_α⁻¹ acts on the residual,
    so its rounding is relative to the correction, not to ‖U‖): the error contracts by
    q(α) = ρ·|α| + γ/|α|, ρ|α| the α-circulant's contraction and γ/|α| the relative
    inexactness of P_α⁻¹ (γ = N_t·(3ε + tol_inner): the rounding of the time transforms
    and the tolerance of the inner solves, tol_inner = 0 for the direct factorisations,
    amplified by cond(V) ≈ 1/|α|). q is least at |α| = sqrt(γ/ρ). ρ is estimated from the
    step just made, ρ = (q_prev − γ/|α_prev|)/|α_prev| with q_prev = ‖r_k‖/‖r_{k−1}‖; when the
    ratio says nothing (the first step, q_prev within the rounding term, or q_prev ≥ 1/2: the
    iteration has reached the floor of the residual, where the model does not hold) α stays.
    The result is capped at the given |alpha|, kept ≥ 1e-12 (the α accepted for every N_t)
    and takes alpha's phase."""
    mag = abs(alpha)
    if ratio is None or not math.isfinite(ratio) or ratio >= 0.5:
        return prev
    gamma = n_t * (3 * _EPS + tol_inner)
    p = abs(prev)
    rho = (ratio - gamma / p) / p
    if rho <= 0:
        return prev
    return complex(alpha / mag * min(mag, max(MIN_ALPHA, math.sqrt(gamma / rho))))


class _Rescaled:
    """A user's Preconditioner (``M=``) of the given problem, applied to the problem scaled
    by ``_scaled_terms``: P'_α = 2^−E P_α (linear in the c_j), so P'_α⁻¹ = 2^E P_α⁻¹."""

    def __init__(self, pc: Preconditioner, big: int) -> None:
        self.pc, self.big = pc, big

    def solve(self, r: Array) -> Array:
        return np.asarray(_ldexp(np.asarray(self.pc.solve(r)), self.big))

    def aslinearoperator(self) -> Any:
        from scipy.sparse.linalg import LinearOperator

        base = self.pc.aslinearoperator()
        return LinearOperator(base.shape, dtype=base.dtype, matvec=lambda v: np.asarray(
            _ldexp(np.asarray(base.matvec(v)), self.big)))


def _given_preconditioner(m: object, alpha: Optional[complex], n_t: int, n_x: int,
                          terms: int) -> Preconditioner:
    """``M=`` checked: a Preconditioner of K's grid and number of terms, without ``alpha``."""
    if not isinstance(m, Preconditioner):
        raise TypeError("M must be a lambdacirc.paradiag.Preconditioner (built once, reused "
                        f"across solves), got {type(m).__name__}")
    if alpha is not None:
        raise ValueError("give alpha or M, not both: M is a built preconditioner with its "
                         f"own alpha ({m.alpha!r})")
    if (m.n_t, m.n_x) != (n_t, n_x) or m._columns.shape[0] != terms:
        raise ValueError(
            f"M is a preconditioner of N_t = {m.n_t}, N_x = {m.n_x} with "
            f"{m._columns.shape[0]} terms, but K has N_t = {n_t}, N_x = {n_x} with {terms} "
            "terms")
    return m


def solve(columns: Sequence[npt.ArrayLike], matrices: Sequence[Matrix], rhs: npt.ArrayLike, *,
          alpha: Optional[complex] = None, M: Optional[Preconditioner] = None,
          method: str = "gmres", rtol: float = 1e-10,
          atol: float = 0.0, maxiter: Optional[int] = None, restart: Optional[int] = None,
          x0: Optional[npt.ArrayLike] = None, adaptive: Union[bool, str] = False,
          check: bool = True, solver: Optional[Solver] = None,
          executor: Optional[cf.Executor] = None) -> ParadiagResult:
    """Solve K U = F, K = Σ_j B_j ⊗ A_j, all at once with the ParaDiag preconditioner P_α.

    B_j is the N_t × N_t lower-triangular Toeplitz matrix with first column c_j (the time
    coefficients of a time-stepping scheme), A_j an N_x × N_x spatial matrix; P_α replaces
    each B_j by its α-circulant completion (the column convention, α in the upper-right
    corner), which a scaled FFT along time diagonalises into N_t shifted spatial systems.

    Parameters
    ----------
    columns : sequence of array_like, each of shape (N_t,)
        The first columns c_j of the time matrices B_j.
    matrices : sequence of sparse matrices, 2-D arrays or 1-D arrays
        The spatial matrices A_j, N_x × N_x (scipy.sparse, dense, or a 1-D diagonal), one
        per column.
    rhs : array_like, shape (N_t, N_x) or (N_t·N_x,)
        F, time-major (row n the right side of step n).
    alpha : complex, optional
        The preconditioner's α, finite and nonzero (default 1e-4 when ``M`` is not given).
    M : Preconditioner, optional
        A built :class:`Preconditioner` of the same grid and number of terms, used instead
        of building one from ``alpha`` (its factorisations then serve many solves). As
        scipy's ``M`` it approximates K⁻¹: it is P_α⁻¹. Not with ``alpha``, ``adaptive``,
        ``solver`` or ``executor`` (a ValueError).
    method : {"gmres", "stationary"}, default "gmres"
        "gmres": scipy.sparse.linalg.gmres on K with M = P_α⁻¹ (left preconditioned; scipy
        stops its inner loop on the preconditioned residual, and the result is accepted on
        the true one). "stationary": U ← U + P_α⁻¹(F − KU).
    rtol, atol : float, default 1e-10 and 0.0
        The request ‖F − KU‖ ≤ max(rtol·‖F‖, atol) on the true residual of the returned U.
    maxiter : int, optional
        GMRES: at most ``maxiter`` cycles (default 10), each its own scipy call from the
        previous U; a cycle that ends on scipy's preconditioned estimate, or on a breakdown,
        without the true residual meeting the request is followed by the next. Stationary:
        at most ``maxiter`` steps (default 50).
    restart : int, optional
        GMRES: at most ``restart`` Arnoldi steps per cycle (default 20), as scipy's.
    x0 : array_like, optional
        The initial guess, of the shape of ``rhs`` (default 0).
    adaptive : bool or "alpha", default False
        True or "alpha" (stationary only): a new α each step, balancing the contraction ρ|α|
        of a step against the relative inexactness γ/|α| of P_α⁻¹ (γ = N_t·3ε): step 0
        takes ``alpha``, step k |α_k| = min(|alpha|, max(1e-12, sqrt(γ/ρ))) with
        ρ = (q − γ/|α_(k−1)|)/|α_(k−1)| from the observed q = ‖r_k‖/‖r_(k−1)‖ (α kept when
        q ≥ 1/2 or ρ ≤ 0), with alpha's phase; a step with a new α factorises its shifted
        systems again.
    check : bool, default True
        Raise when the solve did not converge; False returns the result with
        ``converged=False``.
    solver : callable, optional
        ``solver(d, rhs)`` → the solution y of (Σ_j d[j]·A_j) y = rhs for each shifted
        system (d complex, one coefficient per term, for the A_j as passed; rhs of shape
        (N_x,)), in place of the factorisations; passed to the :class:`Preconditioner`.
    executor : concurrent.futures.Executor, optional
        Where the shifted systems are solved; passed to the :class:`Preconditioner`.

    Returns
    -------
    ParadiagResult
        ``x`` (also ``U``): the solution, shape (N_t, N_x); ``converged``, ``iterations``,
        ``residual`` (the final true relative residual), ``residuals`` (the history),
        ``alphas`` and ``method``. float64 for real c_j, A_j, F, α (and x0, M), else
        complex128.

    Raises
    ------
    numpy.linalg.LinAlgError
        Not converged within ``maxiter`` (with ``check=True``; the message names the
        iterations and the residual reached), or a solution that underflows below the
        normal range.
    ValueError, TypeError
        A bad argument, named in the message; a solution that overflows double precision.

    Notes
    -----
    The problem is solved scaled by powers of two (exact): K by 2^−E with its largest term
    c_j·A_j about 1 and F by its own power, and U scaled back, so F and A_j anywhere in the
    double range are solved as at scale 1. ``residual`` is computed in the scaled problem (no
    overflow or underflow), and a NaN or infinite residual is never converged. A ``solver``
    is handed the shifted systems of the given problem (the scaling is undone around it).
    """
    how = choice(Method, method, "method")
    method = how.value
    adapt = choice(Adaptive, adaptive, "adaptive") is not Adaptive.OFF
    if adapt and how is not Method.STATIONARY:
        raise ValueError("adaptive alpha changes the preconditioner every step, which GMRES "
                         "does not allow: use method='stationary'")
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not isinstance(v, numbers.Real) or not math.isfinite(v) or v < 0:
            raise ValueError(f"{name} must be a finite number ≥ 0, got {v!r}")
    if maxiter is None:
        maxiter = GMRES_MAXITER if how is Method.GMRES else 50
    if isinstance(maxiter, bool) or not isinstance(maxiter, numbers.Integral) or maxiter < 1:
        raise ValueError(f"maxiter must be a positive integer, got {maxiter!r}")
    maxiter = int(maxiter)
    given = AllAtOnce(columns, matrices)
    n_t, n_x = given.n_t, given.n_x
    pc_given = None if M is None else _given_preconditioner(M, alpha, n_t, n_x,
                                                            given._columns.shape[0])
    if pc_given is not None and adapt:
        raise ValueError("adaptive alpha builds a new preconditioner every step; it cannot "
                         "reuse M")
    if pc_given is not None and (solver is not None or executor is not None):
        raise ValueError("solver and executor build a preconditioner; with M (built) give "
                         "them to its constructor instead")
    a0 = pc_given.alpha if pc_given is not None else _as_alpha(1e-4 if alpha is None else alpha)
    f_in, _ = _as_rhs(rhs, n_t, n_x, "rhs")
    u_in = None if x0 is None else _as_rhs(x0, n_t, n_x, "x0")[0]
    real = given.real and f_in.dtype.kind != "c" and a0.imag == 0 and \
        (pc_given is None or pc_given.is_real) and \
        (u_in is None or u_in.dtype.kind != "c")
    dtype = np.float64 if real else np.complex128
    # The problem is solved scaled by powers of two (exact): K' = 2^−E K (the largest term
    # about 1) and F' = 2^−e F, so that no norm, product or P_α⁻¹ over- or underflows for
    # any representable F, A_j and solution; K' U' = F' with U' = 2^(E − e) U, and every
    # residual is the same relative residual as the unscaled problem's. A user solver is
    # handed the shifted systems of the given problem (see _ScaledSolver).
    cols, mats, big = _scaled_terms(given._columns, given._spatial.original)
    if solver is not None:
        if not callable(solver):
            raise TypeError(f"solver must be callable, got {type(solver).__name__}")
        ec, _, _ = _term_exponents(given._columns, given._spatial.original)
        solver = _ScaledSolver(solver, tuple(ec), big)
    k_op = AllAtOnce(list(cols), mats)
    ef = _exponent(f_in)
    ef = 0 if ef is None else ef
    f = _ldexp(f_in, -ef)
    shift = big - ef  # U' = 2^shift·U
    u0 = None if u_in is None else _ldexp(u_in, shift)
    fnorm = float(np.linalg.norm(f))
    tol = max(rtol * fnorm, math.ldexp(atol, -ef))

    def finish(u: Array, its: int, hist: List[float], alphas: List[complex],
               ok: bool = True) -> ParadiagResult:
        us = np.asarray(u).astype(dtype, copy=False).reshape(n_t, n_x)
        if not np.isfinite(us).all():
            raise np.linalg.LinAlgError(f"ParaDiag {method} produced a non-finite iterate after {its} "
                             "iterations (the preconditioned iteration diverged); choose "
                             "another alpha or method")
        with np.errstate(over="ignore", under="ignore"):
            out = _ldexp(us, -shift)
        if not np.isfinite(out).all():
            raise ValueError(
                "the solution U of K U = F overflows double precision (its largest entry is "
                f"about 2^{_exponent(us) - shift}): it is not representable; scale F down")
        # The TRUE residual of the returned U (rounded into the subnormals or not), in the
        # scaled problem, where it neither overflows nor underflows.
        back = _ldexp(out, shift)
        res = float(np.linalg.norm(f - k_op.matvec(back)))
        rel = res / fnorm if fnorm > 0 else res
        # Success only on a finite true residual that met the request.
        converged = bool(ok and math.isfinite(res) and res <= tol)
        top = _exponent(us)
        if check and not converged and top is not None and top - shift < -1022:
            raise np.linalg.LinAlgError(
                f"the solution U of K U = F underflows double precision (its largest entry is "
                f"about 2^{top - shift}, below the normal range): it is not representable "
                f"(relative residual {rel:.3e} of the rounded U); scale F up")
        if check and not converged:
            raise not_converged(f"ParaDiag {method}", its, rel, rtol, atol, "alpha")
        return ParadiagResult(x=out, iterations=its, residuals=np.array(hist, dtype=np.float64),
                              residual=rel, alphas=tuple(alphas), converged=converged,
                              method=method)

    if fnorm == 0 and u0 is None:
        return finish(np.zeros((n_t, n_x), dtype=dtype), 0, [], [a0])

    if how is Method.GMRES:
        pc: Union[Preconditioner, _Rescaled] = (
            _Rescaled(pc_given, big) if pc_given is not None else
            Preconditioner(list(cols), mats, a0, solver=solver, executor=executor))
        rs = GMRES_RESTART if restart is None else restart
        if isinstance(rs, bool) or not isinstance(rs, numbers.Integral) or rs < 1:
            raise ValueError(f"restart must be a positive integer, got {restart!r}")
        x, hist, ok = gmres_cycles(
            k_op.aslinearoperator(), pc.aslinearoperator(), f.astype(dtype).ravel(),
            None if u0 is None else u0.astype(dtype).ravel(), rtol, math.ldexp(atol, -ef),
            int(rs), maxiter)
        return finish(x, len(hist), hist, [a0], ok)

    u = np.zeros((n_t, n_x), dtype=dtype) if u0 is None else u0.astype(dtype)
    hist = []
    alphas: List[complex] = []
    pc_fixed: Union[None, Preconditioner, _Rescaled] = (
        _Rescaled(pc_given, big) if pc_given is not None else
        None if adapt else Preconditioner(list(cols), mats, a0, solver=solver,
                                          executor=executor))
    its = 0
    pc_adapt: Optional[Preconditioner] = None
    while True:
        r = f - k_op.matvec(u)
        rn = float(np.linalg.norm(r))
        hist.append(rn / fnorm if fnorm > 0 else rn)
        if rn <= tol or its == maxiter or not math.isfinite(rn):
            break
        if pc_fixed is not None:
            pc = pc_fixed
            if not alphas:
                alphas.append(a0)
        else:
            ratio = hist[-1] / hist[-2] if len(hist) >= 2 and hist[-2] > 0 else None
            ak = a0 if not alphas else _balanced_alpha(a0, alphas[-1], ratio, n_t)
            alphas.append(ak)
            if pc_adapt is None or ak != pc_adapt.alpha:  # a new α: factorised again
                pc_adapt = Preconditioner(list(cols), mats, ak, solver=solver,
                                          executor=executor)
            pc = pc_adapt
        u = u + pc.solve(r)
        its += 1
    return finish(u, its, hist, alphas or [a0])
