"""``integrate_nonlinear``: M u' = F(t, u) over n_steps steps of backward Euler or a collocation
method (Radau IIA, Gauss, Lobatto IIIC),
all steps of a window at once, by Newton–GMRES on the all-at-once nonlinear residual,
preconditioned by the ParaDiag P_α of the time-averaged Jacobian J̄ (ParaDiag II).

The residual, in the stage layout (N_t, s, N_x) of ``_stages`` (backward Euler is Radau IIA
with s = 1), is integrate's K Y − F with the A terms replaced by −Δt·F of the stage values:
  R_n = (I_s ⊗ M)Y_n − Δt(Q ⊗ I)F(Y_n) − [(I_s ⊗ M)Y_{n−1} − Δt((Q − 1bᵀ) ⊗ I)F(Y_{n−1})],
with 1_s ⊗ M u_0 in place of the bracket for n = 0. Its Jacobian is integrate's K with the
per-stage Jacobians ∂F/∂u(Y_{n,j}) in place of −A; the preconditioner is integrate's P_α with
A = −J̄."""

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
from .._result import SolveResult
from ._args import _as_alpha
from ._integrate import Scheme, _positive_int, _scheme_stages, stage_steps, stage_terms
from ._krylov import GMRES_MAXITER, GMRES_RESTART, gmres_cycles
from ._stages import StagePreconditioner, spatial_pair
from ._tableau import Tableau, tableau
from ._types import Array, Matrix

RightSide = Callable[[float, Array], npt.ArrayLike]
JacobianFn = Callable[[float, Array], Any]

# The schemes of integrate_nonlinear (backward Euler runs as the one-stage Radau IIA).
SCHEMES = (Scheme.BACKWARD_EULER, Scheme.RADAU_IIA, Scheme.GAUSS, Scheme.LOBATTO_IIIC)
# The inner GMRES's relative tolerance when inner_rtol is None. Measured on the docs' Burgers
# and Allen–Cahn runs: one outer iteration (N_t·s Jacobians and factorisations) fewer than
# 1e-2, and 8 (Burgers) or 3 (Allen–Cahn) Arnoldi steps fewer than 1e-6 at the same outer
# count (docs/paradiag.md, "Nonlinear problems").
INNER_RTOL = 1e-4


class JacobianAverage(enum.Enum):
    """``integrate_nonlinear``'s ``jacobian_average``."""

    TIME = "time"
    INITIAL = "initial"


@dataclass(frozen=True)
class NonlinearResult(SolveResult):
    """The outcome of ``integrate_nonlinear``: a :class:`lambdacirc.SolveResult` whose ``x``
    (also ``U``) holds u(t_1) … u(t_N), shape (n_steps, N_x). ``iterations`` (also
    ``newton_iterations``): the outer Newton iterations over all windows.
    ``linear_iterations``: the inner GMRES Arnoldi steps of each outer iteration, in order
    over the windows. ``residuals``: the outer relative residuals ‖R(Y_k)‖/‖R(Y_0)‖ of every
    window (k = 0, 1, …), concatenated; ``window_iterations``: the outer iterations of each
    window (to split them). ``residual``: the largest final relative residual of a window.
    ``converged``: every window's TRUE nonlinear residual met newton_rtol. ``t``: the times
    t_1 … t_N; ``stages``: the stage values (n_steps, s, N_x) (s = 1 for backward Euler)."""

    t: Array = field(default_factory=lambda: np.zeros(0))
    stages: Optional[Array] = None
    linear_iterations: Tuple[int, ...] = ()
    window_iterations: Tuple[int, ...] = ()
    scheme: str = ""
    s: int = 1

    @property
    def U(self) -> Array:
        """u(t_1) … u(t_N), (n_steps, N_x): the same array as ``x``."""
        return self.x

    @property
    def newton_iterations(self) -> int:
        """The outer iterations over all windows (``iterations``)."""
        return int(self.iterations)


# -- the per-stage Jacobians ----------------------------------------------------------------


class _Jacobians:
    """∂F/∂u at every stage value of a window: the block-diagonal product (∂F/∂u)_{n,j}·V_{n,j}
    and the average J̄ = (1/(N_t·s))·Σ_{n,j} ∂F/∂u(Y_{n,j}). All 1-D → diagonals; any sparse →
    one sparse block diagonal; otherwise dense blocks."""

    def __init__(self, mats: List[Any], n_t: int, s: int, n_x: int) -> None:
        import scipy.sparse as sps

        self.shape = (n_t, s, n_x)
        self.diag: Optional[Array] = None
        self.dense: Optional[Array] = None
        self.sparse: Any = None
        if all(getattr(m, "ndim", 2) == 1 and not sps.issparse(m) for m in mats):
            self.diag = np.stack(mats).reshape(n_t, s, n_x)
            self.mean: Any = self.diag.reshape(-1, n_x).mean(axis=0)
        elif any(sps.issparse(m) for m in mats):
            # Both from the blocks' COO triplets: the block diagonal (block p at rows and
            # columns p·N_x …) and the sum (duplicates added by the CSC construction).
            coo = [sps.coo_matrix(sps.diags(m) if getattr(m, "ndim", 2) == 1
                                  and not sps.issparse(m) else m) for m in mats]
            data = np.concatenate([c.data for c in coo])
            row = np.concatenate([c.row for c in coo])
            col = np.concatenate([c.col for c in coo])
            shift = np.repeat(np.arange(len(coo)) * n_x, [c.nnz for c in coo])
            big = len(coo) * n_x
            self.sparse = sps.csr_matrix((data, (row + shift, col + shift)), shape=(big, big))
            self.mean = sps.csc_matrix((data / len(coo), (row, col)), shape=(n_x, n_x))
        else:
            self.dense = np.stack([np.diag(m) if m.ndim == 1 else m for m in mats])
            self.mean = self.dense.mean(axis=0)

    def apply(self, v: Array) -> Array:
        """(∂F/∂u)_{n,j} V_{n,j} for V of shape (N_t, s, N_x)."""
        if self.diag is not None:
            return np.asarray(self.diag * v)
        if self.dense is not None:
            out: Array = np.einsum("pxy,py->px", self.dense, v.reshape(-1, self.shape[2]))
            return out.reshape(self.shape)
        return np.asarray(self.sparse @ v.ravel()).reshape(self.shape)


def _check_jacobian(j: Any, n_x: int, where: str) -> Any:
    """A jacobian(t, u) value checked: 1-D (N_x,), dense or sparse N_x × N_x, real, finite."""
    import scipy.sparse as sps

    if sps.issparse(j):
        if j.shape != (n_x, n_x):
            raise ValueError(f"jacobian(t, u) must be N_x × N_x = {n_x} × {n_x}, got shape "
                             f"{j.shape} {where}")
        data = np.asarray(j.tocsr().data)
    else:
        j = np.asarray(j)
        if j.shape not in ((n_x,), (n_x, n_x)):
            raise ValueError(f"jacobian(t, u) must be N_x × N_x = {n_x} × {n_x} (or a 1-D "
                             f"diagonal of length {n_x}), got shape {j.shape} {where}")
        data = j
    if data.dtype.kind not in "iuf":
        raise TypeError(f"jacobian(t, u) must be real (integrate_nonlinear solves real "
                        f"problems), got dtype {data.dtype} {where}")
    if not np.isfinite(data).all():
        raise ValueError(f"jacobian(t, u) returned NaN or infinite values {where}")
    return j.astype(np.float64)


# -- one window ---------------------------------------------------------------------------


class _Diverged(Exception):
    """F or the Jacobian was not finite at an outer iterate after the first."""


@dataclass
class _Window:
    """The all-at-once nonlinear system of one window: N_t steps from (t_start, u_start)."""

    m_op: Any
    f: RightSide
    jac: JacobianFn
    tab: Tableau
    t_start: float
    dt: float
    n_t: int
    n_x: int
    index: int

    def __post_init__(self) -> None:
        s = self.tab.b.shape[0]
        self.s = s
        self.q1 = self.tab.Q - np.outer(np.ones(s), self.tab.b)
        self.times = self.t_start + self.dt * (np.arange(self.n_t)[:, None]
                                               + self.tab.c[None, :])

    def where(self, n: int, i: int, k: int) -> str:
        return (f"at step {n + 1} of window {self.index + 1}, stage {i + 1}, "
                f"t = {float(self.times[n, i])!r} (outer iteration {k})")

    def mass(self, y: Array) -> Array:
        """(I ⊗ M) Y row by row."""
        m = self.m_op
        rows = y.reshape(-1, self.n_x)
        if getattr(m, "ndim", 2) == 1:
            out = rows * m[None, :]
        elif isinstance(m, np.ndarray):
            out = rows @ m.T
        else:
            out = np.asarray((m @ rows.T).T)
        return np.asarray(out, dtype=np.float64).reshape(y.shape)

    def rhs_values(self, y: Array, k: int) -> Array:
        """F at every stage value, (N_t, s, N_x)."""
        out = np.empty_like(y)
        for n in range(self.n_t):
            for i in range(self.s):
                v = np.asarray(self.f(float(self.times[n, i]), y[n, i].copy()))
                if v.shape != (self.n_x,):
                    raise ValueError(f"F(t, u) must return shape (N_x,) = ({self.n_x},), got "
                                     f"{v.shape} {self.where(n, i, k)}")
                if v.dtype.kind not in "iuf":
                    raise TypeError(f"F(t, u) must return real numbers (integrate_nonlinear "
                                    f"solves real problems), got dtype {v.dtype} "
                                    f"{self.where(n, i, k)}")
                if not np.isfinite(v).all():
                    if k > 0:
                        raise _Diverged(f"F(t, u) is not finite {self.where(n, i, k)}")
                    raise ValueError(f"F(t, u) returned NaN or infinite values "
                                     f"{self.where(n, i, k)}")
                out[n, i] = v
        return out

    def jacobians(self, y: Array, k: int) -> _Jacobians:
        mats: List[Any] = []
        for n in range(self.n_t):
            for i in range(self.s):
                try:
                    mats.append(_check_jacobian(self.jac(float(self.times[n, i]),
                                                         y[n, i].copy()),
                                                self.n_x, self.where(n, i, k)))
                except ValueError as e:
                    if k > 0 and "NaN" in str(e):
                        raise _Diverged(str(e)) from None
                    raise
        return _Jacobians(mats, self.n_t, self.s, self.n_x)

    def combine(self, my: Array, fy: Array) -> Array:
        """(I⊗I⊗M)Y − Δt(I⊗Q⊗I)F − E⊗[(I⊗M)Y − Δt((Q − 1bᵀ)⊗I)F] from MY and F (or their
        linearisations): the scheme's time coupling, shared by R and its Jacobian."""
        r: Array = my - self.dt * np.einsum("ij,njx->nix", self.tab.Q, fy)
        r[1:] -= my[:-1] - self.dt * np.einsum("ij,njx->nix", self.q1, fy[:-1])
        return r

    def residual(self, y: Array, mu0: Array, k: int) -> Array:
        r = self.combine(self.mass(y), self.rhs_values(y, k))
        r[0] -= mu0[None, :]
        return r


def _solve_window(w: _Window, u_start: Array, alpha: complex, newton_rtol: float,
                  max_newton: int, inner_rtol: float, average: JacobianAverage,
                  executor: Optional[cf.Executor]
                  ) -> Tuple[Array, bool, List[float], List[int], str]:
    """Newton–GMRES on one window from Y_0 = u_start at every stage: (Y, converged, relative
    residual history, inner iterations per outer step, why it stopped)."""
    from scipy.sparse.linalg import LinearOperator

    shape = (w.n_t, w.s, w.n_x)
    size = w.n_t * w.s * w.n_x
    y = np.broadcast_to(u_start, shape).astype(np.float64)
    mu0 = w.mass(u_start[None, :])[0]
    terms = stage_terms(w.tab, w.n_t, w.dt)
    r = w.residual(y, mu0, 0)
    r0 = float(np.linalg.norm(r))
    hist = [1.0 if r0 > 0 else 0.0]
    inner: List[int] = []
    tol = newton_rtol * r0
    pc: Optional[StagePreconditioner] = None
    k = 0
    try:
        while True:
            rn = float(np.linalg.norm(r))
            if not math.isfinite(rn):
                return y, False, hist, inner, f"a non-finite residual at outer iteration {k}"
            if rn <= tol:
                return y, True, hist, inner, ""
            if k == max_newton:
                return y, False, hist, inner, f"max_newton = {max_newton} reached"
            jac = w.jacobians(y, k)
            if pc is None or average is JacobianAverage.TIME:
                # P_α of integrate's K with A = −J̄ (integrate takes M u' + A u).
                jbar = jac.mean if average is JacobianAverage.TIME else _check_jacobian(
                    w.jac(w.t_start, u_start.copy()), w.n_x,
                    f"at t = {w.t_start!r} (window {w.index + 1})")
                pc = StagePreconditioner(terms, spatial_pair(w.m_op, -jbar), alpha,
                                         executor=executor)

            def jmv(v: Array, jac: _Jacobians = jac) -> Array:
                vv = np.asarray(v).reshape(shape)
                return w.combine(w.mass(vv), jac.apply(vv)).ravel()

            j_lin = LinearOperator((size, size), matvec=jmv, dtype=np.float64)
            delta, its, _ = gmres_cycles(j_lin, pc.aslinearoperator(), -r.ravel(), None,
                                         inner_rtol, 0.0, GMRES_RESTART, GMRES_MAXITER)
            inner.append(len(its))
            if not np.isfinite(delta).all():
                return y, False, hist, inner, (f"a non-finite Newton step at outer iteration "
                                               f"{k + 1}")
            y = y + np.asarray(delta).reshape(shape)
            k += 1
            r = w.residual(y, mu0, k)
            hist.append(float(np.linalg.norm(r)) / r0)
    except _Diverged as e:
        if len(hist) == k:  # the residual of iterate k was not finite: recorded as ∞
            hist.append(math.inf)
        return y, False, hist, inner, f"divergence: {e}"


# -- integrate_nonlinear ------------------------------------------------------------------


def _real(v: Any, name: str, lo: float = 0.0) -> float:
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(v).__name__}")
    if not math.isfinite(v) or v < lo:
        raise ValueError(f"{name} must be a finite number ≥ {lo}, got {v!r}")
    return float(v)


def integrate_nonlinear(M: Optional[Matrix], F: RightSide, jacobian: JacobianFn,
                        u0: npt.ArrayLike, t_end: float, n_steps: int, *,
                        scheme: str = "backward-euler", stages: Optional[int] = None,
                        t0: float = 0.0, alpha: complex = 1e-4, newton_rtol: float = 1e-10,
                        max_newton: int = 50, inner_rtol: Optional[float] = None,
                        jacobian_average: str = "time", windows: int = 1,
                        executor: Optional[cf.Executor] = None,
                        check: bool = True) -> NonlinearResult:
    """Integrate M u' = F(t, u), u(t0) = u0, all steps of each window at once (ParaDiag II).

    Each window's all-at-once nonlinear residual R(Y) (the ParaDiag guide, "Nonlinear
    problems") is solved by Newton–GMRES: the exact Jacobian's action (from ``jacobian`` at
    every stage value) in GMRES, preconditioned by P_α(J̄), :func:`integrate`'s ParaDiag
    preconditioner with A = −J̄ for an averaged Jacobian J̄. The initial guess is the window's
    starting value at every step and stage; the step values are
    u_(n+1) = R(∞)u_n + (bᵀQ⁻¹ ⊗ I)Y_n (the last stage for the stiffly accurate Radau IIA and
    Lobatto IIIC).

    Parameters
    ----------
    M : sparse matrix, 2-D array, 1-D array or None
        The mass matrix, N_x × N_x (scipy.sparse, dense, or a 1-D diagonal); None is the
        identity.
    F : callable
        ``F(t, u)`` → the right side, an array of shape (N_x,) (real problems only).
    jacobian : callable
        ``jacobian(t, u)`` → ∂F/∂u at (t, u): N_x × N_x, sparse, dense or a 1-D diagonal.
    u0 : array_like, shape (N_x,)
        The initial value u(t0), real and finite.
    t_end : float
        The final time, greater than ``t0``.
    n_steps : int
        The number of time steps N_t ≥ 1, of Δt = (t_end − t0)/n_steps.
    scheme : str, default "backward-euler"
        "backward-euler", "radau-iia" or "gauss" (``stages`` 1–5) or "lobatto-iiic" (2–5).
    stages : int, optional
        The number of stages s of the collocation schemes (required for them).
    t0 : float, default 0.0
        The initial time.
    alpha : float, default 1e-4
        The preconditioner's α (real, nonzero), as for :func:`integrate`.
    newton_rtol : float, default 1e-10
        Converged when the true residual ‖R(Y_k)‖ ≤ newton_rtol·‖R(Y_0)‖ (2-norm, relative
        to the initial guess's residual), in every window.
    max_newton : int, default 50
        The most outer (Newton) iterations per window.
    inner_rtol : float, optional
        The inner GMRES's relative tolerance (None: 1e-4).
    jacobian_average : {"time", "initial"}, default "time"
        "time": J̄ = (1/(N_t·s))·Σ ∂F/∂u over the window's steps and stages at the current
        iterate (rebuilt every outer iteration); "initial": J̄ = ∂F/∂u(t_w, u_w) at the
        window's start (built once per window).
    windows : int, default 1
        The n_steps split into this many consecutive windows (sizes differing by at most
        one), each started from the previous window's last value.
    executor : concurrent.futures.Executor, optional
        Where the shifted systems are solved, as for :func:`integrate`.
    check : bool, default True
        Raise when a window did not converge; False returns the result with
        ``converged=False`` (later windows start from the unconverged value).

    Returns
    -------
    NonlinearResult
        ``U`` (also ``x``) of shape (n_steps, N_x), row n the value u(t_(n+1)); ``t``;
        ``stages`` (n_steps, s, N_x); the outer ``iterations`` over all windows, the inner
        ``linear_iterations``, the outer ``residuals`` of every window and
        ``window_iterations`` (to split them), ``residual`` (the largest final relative
        residual of a window) and ``converged``.

    Raises
    ------
    numpy.linalg.LinAlgError
        A window did not converge within ``max_newton`` (or diverged), with ``check=True``;
        the message names the window and the outer iteration.
    ValueError, TypeError
        A bad argument, named in the message.
    """
    sch = choice(Scheme, scheme, "scheme")
    if sch not in SCHEMES:
        raise ValueError(f"scheme must be one of {[x.value for x in SCHEMES]} for "
                         f"integrate_nonlinear, got {scheme!r}")
    s = _scheme_stages(sch, stages)
    avg = choice(JacobianAverage, jacobian_average, "jacobian_average")
    n_t = _positive_int(n_steps, "n_steps")
    n_win = _positive_int(windows, "windows")
    if n_win > n_t:
        raise ValueError(f"windows must be at most n_steps = {n_t}, got {n_win}")
    max_it = _positive_int(max_newton, "max_newton")
    t_a = _real(t0, "t0", -math.inf)
    t_b = _real(t_end, "t_end", -math.inf)
    if not t_b > t_a:
        raise ValueError(f"t_end must be greater than t0 = {t0!r}, got {t_end!r}")
    rtol = _real(newton_rtol, "newton_rtol")
    irtol = INNER_RTOL if inner_rtol is None else _real(inner_rtol, "inner_rtol")
    a0 = _as_alpha(alpha)
    if a0.imag != 0:
        raise ValueError(f"alpha must be real for integrate_nonlinear, got {alpha!r}")
    for name, fn in (("F", F), ("jacobian", jacobian)):
        if not callable(fn):
            raise TypeError(f"{name} must be callable, {name}(t, u), got {type(fn).__name__}")
    u_init = np.asarray(u0)
    if u_init.ndim != 1 or u_init.shape[0] == 0:
        raise ValueError(f"u0 must be 1-D (N_x,) with N_x ≥ 1, got shape {u_init.shape}")
    n_x = u_init.shape[0]
    if u_init.dtype.kind not in "iuf":
        raise TypeError(f"u0 must hold real numbers, got dtype {u_init.dtype}")
    if not np.isfinite(u_init).all():
        raise ValueError("u0 must be finite (it has NaN or infinite entries)")
    u_init = u_init.astype(np.float64)
    m_shape = None if M is None else tuple(getattr(M, "shape", np.shape(M)))
    if m_shape is not None and m_shape not in ((n_x,), (n_x, n_x)):
        raise ValueError(f"M must be N_x × N_x = {n_x} × {n_x} (or a 1-D diagonal of length "
                         f"{n_x}) or None, got shape {m_shape}")
    # M checked and converted through the pair (M, a zero diagonal of N_x).
    pair = spatial_pair(M, np.zeros(n_x))
    if not pair.real:
        raise TypeError("M must be real for integrate_nonlinear")
    m_op = pair.original[0]
    tab = tableau("radau-iia" if sch is Scheme.BACKWARD_EULER else sch.value, s)
    dt = (t_b - t_a) / n_t
    sizes = [len(c) for c in np.array_split(np.arange(n_t), n_win)]
    ys: List[Array] = []
    hist_all: List[float] = []
    inner_all: List[int] = []
    counts: List[int] = []
    finals: List[float] = []
    ok_all = True
    u_start = u_init
    done = 0
    for wi, nw in enumerate(sizes):
        win = _Window(m_op, F, jacobian, tab, t_a + dt * done, dt, nw, n_x, wi)
        y, ok, hist, inner, why = _solve_window(win, u_start, a0, rtol, max_it, irtol, avg,
                                                executor)
        if not ok and check:
            raise np.linalg.LinAlgError(
                f"integrate_nonlinear: window {wi + 1} of {n_win} (steps {done + 1}–"
                f"{done + nw}) did not converge after outer iteration {len(hist) - 1} "
                f"({why}): relative residual {hist[-1]:.3e}, newton_rtol {rtol:.3e}; use "
                "more windows (shorter windows), more steps, raise max_newton, or pass "
                "check=False for the unconverged result")
        ok_all = ok_all and ok
        ys.append(y)
        hist_all.extend(hist)
        inner_all.extend(inner)
        counts.append(len(hist) - 1)
        finals.append(hist[-1])
        u_start = stage_steps(tab, y, u_start)[-1]
        done += nw
    stages_all = np.concatenate(ys)
    u = stage_steps(tab, stages_all, u_init)
    return NonlinearResult(x=u, converged=ok_all, iterations=sum(counts),
                           residual=max(finals), residuals=np.array(hist_all),
                           method="newton-gmres", t=t_a + dt * np.arange(1, n_t + 1),
                           stages=stages_all, linear_iterations=tuple(inner_all),
                           window_iterations=tuple(counts), scheme=sch.value, s=s)
