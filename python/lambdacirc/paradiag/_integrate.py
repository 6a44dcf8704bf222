"""``integrate``: M u' + A u = f over n_steps steps of a time-stepping scheme, all steps at
once with the ParaDiag preconditioner. The pieces a scheme is made of — its terms, its right
side, the step values from the solution — are functions of (M, A), so that a nonlinear solver
can call them with a Jacobian in place of A."""

from __future__ import annotations

import concurrent.futures as cf
import enum
import math
import numbers
from dataclasses import dataclass, field
from typing import Any, Callable, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

from .._choices import choice
from .._executor import chunksize_arg
from .._result import not_converged
from ._all_at_once import _apply_spatial
from ._args import _as_alpha, _Spatial
from ._krylov import GMRES_MAXITER, GMRES_RESTART, gmres_cycles
from ._solve import Method, ParadiagResult, solve
from ._stages import StageAllAtOnce, StagePreconditioner, StageTerms, spatial_pair
from ._tableau import Tableau, tableau
from ._types import Array, Matrix, Solver

Forcing = Callable[[float], npt.ArrayLike]


class Scheme(enum.Enum):
    """``integrate``'s ``scheme``."""

    BACKWARD_EULER = "backward-euler"
    CRANK_NICOLSON = "crank-nicolson"
    BDF2 = "bdf2"
    RADAU_IIA = "radau-iia"
    GAUSS = "gauss"
    LOBATTO_IIIC = "lobatto-iiic"


# The stage counts accepted for each s-stage family.
STAGES = {Scheme.RADAU_IIA: range(1, 6), Scheme.GAUSS: range(1, 6),
          Scheme.LOBATTO_IIIC: range(2, 6)}


@dataclass(frozen=True)
class IntegrateResult(ParadiagResult):
    """The outcome of ``integrate``: a :class:`ParadiagResult` of the all-at-once system
    (``iterations``, ``residual``, ``residuals``, ``converged`` are those of its solve) whose
    ``x`` (also ``U``) holds the step values u(t_1) … u(t_N), shape (n_steps, N_x). ``t``: the
    times t_1 … t_N. ``stages``: the stage values Y_{n,i} (at t_{n−1} + c_iΔt) of the s-stage
    schemes, shape (n_steps, s, N_x), None for the one-stage schemes. ``scheme``, ``s``: the
    scheme's name and its number of stages."""

    t: Array = field(default_factory=lambda: np.zeros(0))
    stages: Optional[Array] = None
    scheme: str = ""
    s: int = 1


# -- the pieces of a scheme ---------------------------------------------------------------


def unit(n_t: int, k: int) -> Array:
    """The unit column e_k of length N_t (zero when k ≥ N_t)."""
    e = np.zeros(n_t)
    if k < n_t:
        e[k] = 1.0
    return e


def one_step_columns(scheme: Scheme, n_t: int, dt: float) -> Tuple[Array, Array]:
    """(c_M, c_A): K = B_M ⊗ M + B_A ⊗ A of a one-stage scheme over N_t steps.
    Backward Euler: (M + ΔtA)u_{n+1} − M u_n; Crank–Nicolson: (M + ΔtA/2)u_{n+1} −
    (M − ΔtA/2)u_n; BDF2: (3M/2 + ΔtA)u_{n+1} − 2M u_n + M u_{n−1}/2."""
    e0, e1, e2 = unit(n_t, 0), unit(n_t, 1), unit(n_t, 2)
    if scheme is Scheme.BACKWARD_EULER:
        return e0 - e1, dt * e0
    if scheme is Scheme.CRANK_NICOLSON:
        return e0 - e1, 0.5 * dt * (e0 + e1)
    assert scheme is Scheme.BDF2
    return 1.5 * e0 - 2.0 * e1 + 0.5 * e2, dt * e0


def stage_terms(t: Tableau, n_t: int, dt: float) -> StageTerms:
    """K = I ⊗ (I_s ⊗ M + Δt·Q ⊗ A) − E ⊗ (I_s ⊗ M + Δt·(Q − 1bᵀ) ⊗ A) of the tableau t."""
    s = t.b.shape[0]
    e0, e1 = unit(n_t, 0), unit(n_t, 1)
    q1 = t.Q - np.outer(np.ones(s), t.b)
    return StageTerms(columns=np.stack([e0, e0, -e1, -e1]),
                      stages=np.stack([np.eye(s), dt * t.Q, np.eye(s), dt * q1]),
                      mass=(True, False, True, False))


def stage_right_side(t: Tableau, dt: float, g: Optional[Array], mu0: Array,
                     n_t: int) -> Array:
    """The right side (N_t, s, N_x) of the stage system: Δt(Q ⊗ I)G_n − Δt((Q − 1bᵀ) ⊗ I)G_{n−1}
    (G_n the forcing at the stage times of step n, shape (N_t, s, N_x); None for f = 0) plus
    1 ⊗ M u_0 in step 0 (``mu0`` = M u_0)."""
    s = t.b.shape[0]
    n_x = mu0.shape[0]
    r = np.zeros((n_t, s, n_x), dtype=np.result_type(mu0, np.float64 if g is None else g))
    if g is not None:
        q1 = t.Q - np.outer(np.ones(s), t.b)
        r += dt * np.einsum("ij,njx->nix", t.Q, g)
        r[1:] -= dt * np.einsum("ij,njx->nix", q1, g[:-1])
    r[0] += mu0[None, :]
    return r


def stage_steps(t: Tableau, y: Array, u0: Array) -> Array:
    """u_{n+1} = R(∞)·u_n + (bᵀQ⁻¹ ⊗ I)Y_n (R(∞) = 1 − bᵀQ⁻¹1), shape (N_t, N_x), from the
    stages y (N_t, s, N_x). For a stiffly accurate method (b the last row of Q: Radau IIA,
    Lobatto IIIC) bᵀQ⁻¹ = e_sᵀ exactly and u_{n+1} is the last stage itself."""
    s = t.b.shape[0]
    if np.array_equal(t.Q[-1], t.b):
        return np.array(y[:, s - 1, :])
    w = np.linalg.solve(t.Q.T, t.b)
    r_inf = 1.0 - float(w.sum())
    out = np.empty((y.shape[0], y.shape[2]), dtype=np.result_type(y, u0))
    prev = u0
    for n in range(y.shape[0]):
        prev = r_inf * prev + np.tensordot(w, y[n], axes=1)
        out[n] = prev
    return out


# -- the arguments ------------------------------------------------------------------------


def _forcing(f: Optional[Forcing], times: Array, n_x: int) -> Optional[Array]:
    """f at ``times`` (any shape), shape times.shape + (N_x,); None for f None."""
    if f is None:
        return None
    if not callable(f):
        raise TypeError(f"f must be callable, f(t) → an array of shape (N_x,), or None, got "
                        f"{type(f).__name__}")
    flat = times.ravel()
    rows: List[Array] = []
    for tk in flat:
        v = np.asarray(f(float(tk)))
        if v.shape != (n_x,):
            raise ValueError(f"f(t) must return shape (N_x,) = ({n_x},), got {v.shape} at "
                             f"t = {float(tk)!r}")
        if v.dtype.kind not in "iufc":
            raise TypeError(f"f(t) must return numbers, got dtype {v.dtype} at "
                            f"t = {float(tk)!r}")
        if not np.isfinite(v).all():
            raise ValueError(f"f(t) returned NaN or infinite values at t = {float(tk)!r}")
        rows.append(v)
    dtype = np.complex128 if any(r.dtype.kind == "c" for r in rows) else np.float64
    return np.stack(rows).astype(dtype).reshape(times.shape + (n_x,))


def _positive_int(v: Any, name: str) -> int:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(v).__name__}")
    if v < 1:
        raise ValueError(f"{name} must be a positive integer, got {v}")
    return int(v)


def _scheme_stages(scheme: Scheme, stages: Any) -> int:
    if scheme not in STAGES:
        if stages is not None and stages != 1:
            raise ValueError(f"stages: the scheme {scheme.value!r} has one stage, got "
                             f"{stages!r}")
        return 1
    allowed = STAGES[scheme]
    if stages is None:
        raise ValueError(f"stages must be given for {scheme.value!r}: one of "
                         f"{allowed.start} … {allowed.stop - 1}")
    s = _positive_int(stages, "stages")
    if s not in allowed:
        raise ValueError(f"stages must be in {allowed.start} … {allowed.stop - 1} for "
                         f"{scheme.value!r}, got {s}")
    return s


# -- integrate ----------------------------------------------------------------------------


def integrate(M: Optional[Matrix], A: Matrix, u0: npt.ArrayLike, t_end: float, n_steps: int,
              *, f: Optional[Forcing] = None, scheme: str = "backward-euler",
              stages: Optional[int] = None, t0: float = 0.0, alpha: complex = 1e-4,
              method: str = "gmres", rtol: float = 1e-10, atol: float = 0.0,
              maxiter: Optional[int] = None, restart: Optional[int] = None,
              check: bool = True, solver: Optional[Solver] = None,
              executor: Optional[cf.Executor] = None,
              chunksize: Optional[int] = None) -> IntegrateResult:
    """Integrate M u' + A u = f(t), u(t0) = u0, all time steps at once (ParaDiag).

    The n_steps steps of Δt = (t_end − t0)/n_steps of ``scheme`` form one linear system
    K U = F, solved by GMRES (or the stationary iteration) preconditioned by P_α, the system
    with the time shift E replaced by its α-circulant completion: a scaled FFT along time
    leaves independent shifted spatial systems, one per time mode (and stage). The
    formulas, the accuracy and the iteration counts are in the ParaDiag guide.

    Parameters
    ----------
    M : sparse matrix, 2-D array, 1-D array or None
        The mass matrix, N_x × N_x: scipy.sparse, dense, or a 1-D diagonal (an operator
        already diagonalised). None is the identity.
    A : sparse matrix, 2-D array or 1-D array
        The stiffness matrix, N_x × N_x, in the same forms as ``M``.
    u0 : array_like, shape (N_x,)
        The initial value u(t0), finite.
    t_end : float
        The final time, greater than ``t0``.
    n_steps : int
        The number of time steps N_t ≥ 1.
    f : callable, optional
        The forcing f(t) → array of shape (N_x,); None (the default) is f = 0. It is called
        at the times the scheme needs: the step ends t_0 … t_N for the one-stage schemes
        (Crank–Nicolson averages each step's two), the stage times t_n + c_iΔt for the
        collocation schemes.
    scheme : str, default "backward-euler"
        "backward-euler", "crank-nicolson", "bdf2" (its first step one backward-Euler step,
        eliminated before the all-at-once solve), "radau-iia" (stages 1–5), "gauss" (1–5) or
        "lobatto-iiic" (2–5).
    stages : int, optional
        The number of stages s of "radau-iia", "gauss" and "lobatto-iiic" (required for
        them, not given for the others).
    t0 : float, default 0.0
        The initial time.
    alpha : complex, default 1e-4
        The preconditioner's α, finite and nonzero (P_α⁻¹K = I + O(|α|), while the time
        transform's round-off grows like ε/|α|: small but not too small).
    method : {"gmres", "stationary"}, default "gmres"
        GMRES on K with M = P_α⁻¹, or the stationary iteration U ← U + P_α⁻¹(F − KU).
    rtol, atol : float, default 1e-10 and 0.0
        The request ‖F − KU‖ ≤ max(rtol·‖F‖, atol) on the true residual.
    maxiter, restart : int, optional
        As for :func:`solve` (GMRES: at most ``maxiter`` cycles, default 10, of at most
        ``restart`` Arnoldi steps, default 20; stationary: at most ``maxiter`` steps,
        default 50).
    check : bool, default True
        Raise when the solve did not converge; False returns the unconverged result.
    solver : callable, optional
        ``solver(c, rhs)`` → the solution y of (c[0]·M + c[1]·A) y = rhs for each shifted
        system (c complex of shape (2,), rhs of shape (N_x,)), used in place of the
        factorisations.
    executor : concurrent.futures.Executor, optional
        Where the shifted systems are solved (a thread or process pool, a Dask client's
        executor); None solves them in this process.
    chunksize : int, optional
        The stage systems per chunk on the executor for the s-stage schemes (the one-stage
        schemes use the preconditioner's default).

    Returns
    -------
    IntegrateResult
        ``U`` of shape (n_steps, N_x), row n the value u(t_(n+1)); ``t`` (the times
        t_1 … t_N); ``stages`` (n_steps, s, N_x) for the s-stage schemes, else None; the
        solve's ``iterations``, ``residual`` (the true relative residual) and
        ``converged``. float64 for real M, A, u0, f and α, else complex128.

    Raises
    ------
    numpy.linalg.LinAlgError
        The solve did not converge within ``maxiter`` (with ``check=True``); the message
        names the iterations and the residual reached.
    ValueError, TypeError
        A bad argument, named in the message (shapes, a non-finite value, t_end ≤ t0, an
        unknown scheme or a stage count it does not have).

    See Also
    --------
    solve : the all-at-once solve of a system given by its terms.
    integrate_nonlinear : the same schemes for M u' = F(t, u).
    """
    sch = choice(Scheme, scheme, "scheme")
    s = _scheme_stages(sch, stages)
    how = choice(Method, method, "method")
    n_t = _positive_int(n_steps, "n_steps")
    for name, v in (("t_end", t_end), ("t0", t0)):
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise TypeError(f"{name} must be a real number, got {type(v).__name__}")
        if not math.isfinite(v):
            raise ValueError(f"{name} must be finite, got {v!r}")
    if not t_end > t0:
        raise ValueError(f"t_end must be greater than t0 = {t0!r}, got {t_end!r}")
    dt = (float(t_end) - float(t0)) / n_t
    a0 = _as_alpha(alpha)
    if solver is not None and not callable(solver):
        raise TypeError(f"solver must be callable, got {type(solver).__name__}")
    chunksize = chunksize_arg(chunksize)
    spatial = spatial_pair(M, A)
    n_x = spatial.n_x
    u_init = np.asarray(u0)
    if u_init.ndim != 1 or u_init.shape[0] != n_x:
        raise ValueError(f"u0 must have shape (N_x,) = ({n_x},), got {u_init.shape}")
    if u_init.dtype.kind not in "iufc":
        raise TypeError(f"u0 must hold numbers, got dtype {u_init.dtype}")
    if not np.isfinite(u_init).all():
        raise ValueError("u0 must be finite (it has NaN or infinite entries)")
    u_init = u_init.astype(np.complex128 if u_init.dtype.kind == "c" else np.float64)
    m_op, a_op = spatial.original
    times = float(t0) + dt * np.arange(1, n_t + 1)

    def run(columns: List[Array], rhs: Array) -> ParadiagResult:
        """K U = F of a one-stage scheme, K = B_M ⊗ M + B_A ⊗ A, through ``solve``."""
        return solve(columns, [m_op, a_op], rhs, alpha=a0, method=how.value, rtol=rtol,
                     atol=atol, maxiter=maxiter, restart=restart, check=check,
                     solver=solver, executor=executor)

    def mul(op: Any, v: Array) -> Array:
        return np.asarray(_apply_spatial(op, v[None, :].astype(np.complex128))[0])

    def cast(v: Array) -> Array:
        return v.real.copy() if real else v

    real_data = spatial.real and u_init.dtype.kind != "c" and a0.imag == 0
    if sch in STAGES:
        tab = tableau(sch.value, s)
        g = _forcing(f, float(t0) + dt * (np.arange(n_t)[:, None] + tab.c[None, :]), n_x)
        real = real_data and (g is None or g.dtype.kind != "c")
        rhs = stage_right_side(tab, dt, g, cast(mul(m_op, u_init)), n_t)
        terms = stage_terms(tab, n_t, dt)
        res = _solve_stages(terms, spatial, rhs, a0, how, rtol, atol, maxiter, restart, check,
                            solver, executor, chunksize)
        y = res.x
        u = stage_steps(tab, y, u_init)
        return IntegrateResult(x=u, converged=res.converged, iterations=res.iterations,
                               residual=res.residual, residuals=res.residuals,
                               method=res.method, alphas=res.alphas, t=times, stages=y,
                               scheme=sch.value, s=s)
    # The one-stage schemes: K = B_M ⊗ M + B_A ⊗ A through lambdacirc.paradiag.solve.
    fa = _forcing(f, np.concatenate([[float(t0)], times]), n_x)
    real = real_data and (fa is None or fa.dtype.kind != "c")
    zeros = np.zeros((n_t, n_x))
    rhs1: Array
    if sch is Scheme.BACKWARD_EULER:
        rhs1 = zeros if fa is None else dt * fa[1:]
        rhs1 = rhs1 + 0j
        rhs1[0] += mul(m_op, u_init)
        first: List[Array] = []
        n_sys = n_t
    elif sch is Scheme.CRANK_NICOLSON:
        rhs1 = (zeros if fa is None else 0.5 * dt * (fa[1:] + fa[:-1])) + 0j
        rhs1[0] += mul(m_op, u_init) - 0.5 * dt * mul(a_op, u_init)
        first = []
        n_sys = n_t
    else:
        # BDF2: u_1 by one backward-Euler step (an N_t = 1 all-at-once solve, exact: P_α = K),
        # then the Toeplitz system of steps 2 … N with u_0, u_1 on the right side.
        be = np.zeros((1, n_x), dtype=np.complex128)
        be[0] = mul(m_op, u_init) + (0 if fa is None else dt * fa[1])
        r1 = run([np.ones(1), np.full(1, dt)], cast(be))
        u1 = np.asarray(r1.x)[0]
        first = [u1]
        n_sys = n_t - 1
        if n_sys == 0:
            return _one_stage_result([r1], np.asarray(r1.x), times, sch, real)
        rhs1 = (np.zeros((n_sys, n_x)) if fa is None else dt * fa[2:]) + 0j
        rhs1[0] += 2.0 * mul(m_op, u1) - 0.5 * mul(m_op, u_init)
        if n_sys > 1:
            rhs1[1] += -0.5 * mul(m_op, u1)
    cm, ca = one_step_columns(sch, n_sys, dt)
    res1 = run([cm, ca], cast(rhs1))
    u = np.asarray(res1.x)
    if first:
        u = np.concatenate([np.asarray(first)[:, :].astype(u.dtype), u])
        return _one_stage_result([r1, res1], u, times, sch, real)
    return _one_stage_result([res1], u, times, sch, real)


def _one_stage_result(parts: List[ParadiagResult], u: Array, times: Array, sch: Scheme,
                      real: bool) -> IntegrateResult:
    """The result of a one-stage scheme from its solves (BDF2: the first step's and the rest's;
    iterations add up, the residual and history are those of the last, converged is all)."""
    last = parts[-1]
    its = sum(int(p.iterations) for p in parts)
    out = np.ascontiguousarray(u.real) if real else u.astype(np.complex128, copy=False)
    return IntegrateResult(x=out, converged=all(p.converged for p in parts), iterations=its,
                           residual=last.residual, residuals=last.residuals,
                           method=last.method, alphas=last.alphas, t=times, stages=None,
                           scheme=sch.value, s=1)


def _solve_stages(terms: StageTerms, spatial: _Spatial, rhs: Array, alpha: complex,
                  how: Method, rtol: float, atol: float, maxiter: Optional[int],
                  restart: Optional[int], check: bool, solver: Optional[Solver],
                  executor: Optional[cf.Executor],
                  chunksize: Optional[int]) -> ParadiagResult:
    """K Y = F of an s-stage scheme (``x`` of the result: Y, shape (N_t, s, N_x))."""
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not isinstance(v, numbers.Real) or not math.isfinite(v) or v < 0:
            raise ValueError(f"{name} must be a finite number ≥ 0, got {v!r}")
    cycles = _positive_int(GMRES_MAXITER if maxiter is None and how is Method.GMRES else
                           50 if maxiter is None else maxiter, "maxiter")
    rs = _positive_int(GMRES_RESTART if restart is None else restart, "restart")
    k_op = StageAllAtOnce(terms, spatial)
    pc = StagePreconditioner(terms, spatial, alpha, solver=solver, executor=executor,
                             chunksize=chunksize)
    real = k_op.real and pc.real and rhs.dtype.kind != "c"
    f = (rhs.real if real else rhs).ravel()
    fnorm = float(np.linalg.norm(f))
    tol = max(rtol * fnorm, atol)
    hist: List[float] = []
    ok = True
    its = 0
    if fnorm == 0:
        x = np.zeros_like(f)
    elif how is Method.GMRES:
        x, hist, ok = gmres_cycles(k_op.aslinearoperator(), pc.aslinearoperator(), f, None,
                                   rtol, atol, rs, cycles)
        its = len(hist)
    else:
        x = np.zeros_like(f)
        while True:  # U ← U + P_α⁻¹(F − K U), residuals[k] before step k
            r = f - k_op.matvec(x)
            rn = float(np.linalg.norm(r))
            hist.append(rn / fnorm)
            if rn <= tol or its == cycles or not math.isfinite(rn):
                break
            x = x + pc.solve(r)
            its += 1
    if not np.isfinite(x).all():
        raise np.linalg.LinAlgError(
            f"ParaDiag {how.value} produced a non-finite iterate after {its} iterations "
            "(the preconditioned iteration diverged); choose another alpha or method")
    # Success only on the TRUE residual of the returned stages.
    res = float(np.linalg.norm(f - k_op.matvec(x)))
    rel = res / fnorm if fnorm > 0 else res
    converged = bool(ok and math.isfinite(res) and res <= tol)
    if check and not converged:
        raise not_converged(f"ParaDiag {how.value}", its, rel, rtol, atol, "alpha")
    y = np.asarray(x).reshape(terms.n_t, terms.s, spatial.n_x)
    return ParadiagResult(x=y, converged=converged, iterations=its,
                          residuals=np.array(hist, dtype=np.float64), residual=rel,
                          alphas=(alpha,), method=how.value)
