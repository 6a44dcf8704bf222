"""The per-mode solves of the shifted systems, serially or in chunks on an executor's
workers (module level, so that they pickle for processes): which modes a chunk holds, the
factorisations kept in each worker process, and the check of the solutions."""

from __future__ import annotations

import concurrent.futures as cf
import math
import threading
import uuid
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple, Type

import numpy as np

from .._executor import gather, submit, workers

from ._args import _aligned
from ._factors import ModeFactor, checked
from ._types import Array, ComplexArray, Solver

# With an executor and no chunksize: this many chunks per worker (uneven chunks balance out,
# per-task overhead stays small).
CHUNKS_PER_WORKER = 2
# Worker processes keep the factorisations of this many preconditioners (least recently used
# dropped first), so that later solves of the same preconditioner reuse them.
WORKER_CACHE_SIZE = 4


@dataclass(frozen=True)
class _Plan:
    """What a chunk needs: the path, the operators, and for every representative mode r its
    shift coefficients and its conjugate partner (−1 for none): for real A_j, c_j and α, the
    system of mode partner(r) is the complex conjugate of that of r. ``factor`` is the class
    of the path's per-mode solves (see :mod:`._factors`)."""

    factor: Type[ModeFactor]
    mats: Tuple[Any, ...]
    solver: Optional[Solver]


def _solve_rows(plan: _Plan, cache: Optional[Dict[int, Any]], modes: Array, partners: Array,
                coeffs: ComplexArray, rhat: Optional[ComplexArray], irep: Array,
                ipar: Optional[Array], y: Optional[ComplexArray], real_rhs: bool) -> None:
    """Factorise (or take from ``cache``) the systems of ``modes`` and, with ``rhat``, solve
    into ``y``: mode modes[i] reads row irep[i] of ``rhat`` and writes row irep[i] of ``y``;
    its partner partners[i] (if ≥ 0) row ipar[i], solved with the conjugate factors,
    conj(S)⁻¹x = conj(S⁻¹ conj(x)). With ``real_rhs`` the partner's solution is the conjugate
    of the representative's (the transformed right-hand side of a real R is
    conjugate-symmetric), so it is not solved; with ``ipar`` None the partners are left to the
    caller."""
    for i, k in enumerate(modes):
        k = int(k)
        if rhat is None or y is None:
            if not plan.factor.factorises:
                continue  # nothing to prepare ahead of the solves
        factor = cache.get(k) if cache is not None else None
        if factor is None:
            factor = plan.factor.factorise(plan.mats, k, coeffs[i], plan.solver)
            if cache is not None and plan.factor.factorises:
                cache[k] = factor
        if rhat is None or y is None:
            continue
        y[irep[i]] = factor.solve(rhat[irep[i]])
        if partners[i] >= 0 and ipar is not None:
            if real_rhs:
                np.conjugate(y[irep[i]], out=y[ipar[i]])
            else:
                z = factor.solve(np.conj(rhat[ipar[i]]))
                np.conjugate(z, out=y[ipar[i]])
    if rhat is not None and y is not None:
        _check_rows(y, modes, partners, coeffs, irep, ipar)


def _check_rows(y: ComplexArray, modes: Array, partners: Array, coeffs: ComplexArray,
                irep: Array, ipar: Optional[Array]) -> None:
    """A numerically singular system overflows instead of failing to factorise: one pass over
    the solutions, and on a non-finite value the first mode (and its shifts) that has one."""
    if np.isfinite(y).all():
        return
    for i, k in enumerate(modes):
        checked(int(k), coeffs[i], y[irep[i]])
        if partners[i] >= 0 and ipar is not None:
            checked(int(partners[i]), np.conj(coeffs[i]), y[ipar[i]])


_WORKER_CACHE: "OrderedDict[str, Dict[int, Any]]" = OrderedDict()
_WORKER_LOCK = threading.Lock()


def _worker_cache(token: str) -> Dict[int, Any]:
    with _WORKER_LOCK:
        cache = _WORKER_CACHE.get(token)
        if cache is None:
            cache = {}
            _WORKER_CACHE[token] = cache
            while len(_WORKER_CACHE) > WORKER_CACHE_SIZE:
                _WORKER_CACHE.popitem(last=False)
        else:
            _WORKER_CACHE.move_to_end(token)
        return cache


def _remote_chunk(token: str, plan: _Plan, modes: Array, partners: Array,
                  coeffs: ComplexArray, rhat: Optional[ComplexArray],
                  real_rhs: bool) -> Optional[ComplexArray]:
    """A chunk on a worker. ``rhat`` holds the rows of ``modes`` and then (unless
    ``real_rhs``) those of ``partners``, compacted; the solutions come back in the same rows.
    The factorisations are kept in the worker's process-wide cache under the preconditioner's
    token (shared by the worker's threads; two threads racing for one factorisation both make
    it, with the same result)."""
    m = len(modes)
    irep = np.arange(m)
    ipar = None if real_rhs else m + irep  # real: the caller conjugates
    y = None if rhat is None else np.empty_like(_aligned(rhat))
    _solve_rows(plan, _worker_cache(token), modes, partners, coeffs,
                None if rhat is None else _aligned(rhat), irep, ipar, y, real_rhs)
    return y


class ModeSolves:
    """The solves of a list of shifted systems, row r being Σ_j coeffs[r, j]·mats[j] (the
    time modes of ``Preconditioner``, the N_t·s stage systems M + λ_{k,i}A of the stage
    schemes): factorised once, at construction (errors are raised then), and applied to the
    rows of a transformed right-hand side, serially in place or in chunks of ``chunksize``
    representative rows on ``executor`` (default: :data:`CHUNKS_PER_WORKER` chunks per
    worker). ``reps`` are the rows solved, ``partners[i]`` (−1: none) the row whose system
    is the conjugate of that of reps[i] (see :func:`_solve_rows`)."""

    def __init__(self, plan: _Plan, coeffs: ComplexArray, reps: Array, partners: Array,
                 executor: Optional[cf.Executor], chunksize: Optional[int]) -> None:
        self.plan, self.reps, self.partners = plan, reps, partners
        self.coeffs = coeffs[reps]
        self.executor = executor
        self.token = uuid.uuid4().hex
        self.factors: Dict[int, Any] = {}
        n_chunks = 1 if executor is None else CHUNKS_PER_WORKER * workers(executor)
        self.chunksize = int(chunksize) if chunksize is not None else \
            max(1, math.ceil(len(reps) / n_chunks))
        if plan.factor.factorises:
            self.run(None)  # factorise now (singular systems are reported here)

    def run(self, rhat: Optional[ComplexArray], real_rhs: bool = False,
            label: str = "time modes") -> Optional[ComplexArray]:
        """The solutions of every row of ``rhat`` (None: only factorise); ``real_rhs``: rhat
        is the transform of a real right-hand side (conjugate-symmetric rows); ``label``
        names the rows in the errors of a chunk."""
        reps, partners, coeffs = self.reps, self.partners, self.coeffs
        y = None if rhat is None else np.empty_like(rhat)
        if self.executor is None:
            # In place on the full arrays: no gathering or scattering of rows.
            _solve_rows(self.plan, self.factors, reps, partners, coeffs, rhat, reps,
                        partners, y, real_rhs)
            return y
        cs = self.chunksize
        starts = range(0, len(reps), cs)

        def rows(s: int) -> Optional[ComplexArray]:
            if rhat is None:
                return None
            sl = slice(s, s + cs)
            if real_rhs:
                return rhat[reps[sl]]
            pp = partners[sl]
            return np.concatenate([rhat[reps[sl]], rhat[np.where(pp >= 0, pp, 0)]])

        def describe(i: int) -> str:
            return f"chunk {i} ({label} {[int(k) for k in reps[starts[i]:starts[i] + cs]]})"

        futures = submit(self.executor,
                         [(_remote_chunk, self.token, self.plan, reps[s:s + cs],
                           partners[s:s + cs], coeffs[s:s + cs], rows(s), real_rhs)
                          for s in starts], describe)
        parts = gather(futures, self.executor, None, describe)
        if rhat is None or y is None:
            return None
        for s, part in zip(starts, parts):
            r, pp = reps[s:s + cs], partners[s:s + cs]
            m = len(r)
            y[r] = part[:m]
            has = pp >= 0
            y[pp[has]] = np.conj(part[:m][has]) if real_rhs else part[m:][has]
        return y
