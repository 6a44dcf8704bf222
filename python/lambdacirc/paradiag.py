"""ParaDiag: all-at-once time-parallel solves with block α-circulant preconditioners.

A linear time-stepping scheme over N_t steps for a spatial system of size N_x is one system
K U = F with K = Σ_j B_j ⊗ A_j. Each B_j is the N_t×N_t lower-triangular Toeplitz matrix with
first column c_j (``columns[j]``), each A_j an N_x×N_x spatial operator (``matrices[j]``).

Conventions (docs/paradiag.md has them at length):

* Layout: U, F are time-major, shape (N_t, N_x): U[n, :] is step n; flat vectors are
  U.ravel() (C order, index n·N_x + i), the ordering of B ⊗ A. So (K U)[n] = Σ_j Σ_m
  B_j[n, m] A_j U[m], i.e. K U = Σ_j B_j U A_jᵀ as arrays.
* The preconditioner P_α = Σ_j C_j(α) ⊗ A_j replaces each B_j by its α-circulant completion
  in the COLUMN convention: C_j(α)[n, m] = c_j[(n − m) mod N_t]·(α if n < m else 1), α in the
  upper-right corner (``LambdaCirculant.from_first_column(c_j, α)``).
* Γ = diag(α^{n/N_t}), n = 0…N_t−1, principal root; F the unnormalised forward DFT along time
  (e^{−2πikn/N_t}). C_j(α) = Γ⁻¹F⁻¹ diag(d_j) F Γ with d_{j,k} = (F Γ c_j)_k, mode order
  k = 0…N_t−1 (``shifts[k, j]``). V = Γ⁻¹F⁻¹ (with the 1/N_t), V⁻¹ = F Γ (unnormalised).
* P_α⁻¹ R = V · blockdiag_k(S_k)⁻¹ · V⁻¹ R, S_k = Σ_j d_{j,k} A_j (the shifted systems).
* Real rule: when every c_j, every A_j, α and the right-hand side are real, P_α⁻¹R, K U and the
  solutions are real (P_α is a real matrix) and are returned as float64 (the imaginary
  round-off of the complex transforms is dropped); otherwise complex128.

The time transforms and the diagonal case run in the Rust core (``lambdacirc._core``); sparse
systems are factorised with scipy's ``splu``, dense ones with ``scipy.linalg.lu_factor``.
This module needs scipy.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import numbers
import threading
import uuid
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union, cast

import numpy as np
import numpy.typing as npt

from . import _core
from ._executor import chunksize_arg, gather, submit, workers

__all__ = ["AllAtOnce", "ParadiagResult", "Preconditioner", "solve"]

ComplexArray = npt.NDArray[np.complex128]
Array = npt.NDArray[Any]
# A user solver: solver(shift_coefficients (J,) complex, rhs (N_x,) complex) -> (N_x,).
Solver = Callable[[ComplexArray, ComplexArray], npt.ArrayLike]
Matrix = Any  # a scipy.sparse matrix/array, a dense 2-D array or a 1-D diagonal

# With an executor and no chunksize: this many chunks per worker (uneven chunks balance out,
# per-task overhead stays small).
CHUNKS_PER_WORKER = 2
# Worker processes keep the factorisations of this many preconditioners (least recently used
# dropped first), so that later solves of the same preconditioner reuse them.
WORKER_CACHE_SIZE = 4
_EPS = float(np.finfo(np.float64).eps)


# ---------------------------------------------------------------------------------------------
# Argument checks


def _as_alpha(alpha: Any) -> complex:
    if isinstance(alpha, (bool, np.bool_)) or not isinstance(alpha, numbers.Number):
        raise TypeError(f"alpha must be a real or complex number, got {type(alpha).__name__}")
    a: complex = complex(cast(Any, alpha))
    if not (math.isfinite(a.real) and math.isfinite(a.imag)):
        raise ValueError(f"alpha must be finite, got {alpha!r}")
    if a == 0:
        raise ValueError("alpha must be nonzero: the α-circulant with α = 0 is not "
                         "diagonalisable (use AllAtOnce for the λ = 0 products)")
    return a


def _numeric(x: Array, what: str) -> Array:
    if x.dtype.kind not in "iufc":
        raise TypeError(f"{what} must be real or complex numbers, got dtype {x.dtype}")
    if x.dtype.kind in "iu":
        x = x.astype(np.float64)
    if x.dtype.kind == "f" and x.dtype != np.float64:
        x = x.astype(np.float64)
    if x.dtype.kind == "c" and x.dtype != np.complex128:
        x = x.astype(np.complex128)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{what} must be finite (it has NaN or infinite entries)")
    return x


def _as_columns(columns: Any) -> Array:
    if isinstance(columns, np.ndarray) and columns.ndim == 2:
        cols = list(columns)
    elif isinstance(columns, (list, tuple)):
        cols = list(columns)
    else:
        raise TypeError("columns must be a list of 1-D arrays (the first columns c_j), got "
                        f"{type(columns).__name__}")
    if not cols:
        raise ValueError("columns must hold at least one first column c_j")
    arrs = []
    for j, c in enumerate(cols):
        a = np.asarray(c)
        if a.ndim != 1:
            raise ValueError(f"columns[{j}] must be 1-D (a first column), got shape {a.shape}")
        arrs.append(_numeric(a, f"columns[{j}]"))
    n_t = arrs[0].shape[0]
    if n_t < 1:
        raise ValueError("the columns must have length N_t ≥ 1")
    for j, a in enumerate(arrs):
        if a.shape[0] != n_t:
            raise ValueError(f"columns[{j}] has length {a.shape[0]}, columns[0] has {n_t}: "
                             "every first column must have length N_t")
    dtype = np.complex128 if any(a.dtype.kind == "c" for a in arrs) else np.float64
    return np.ascontiguousarray(np.stack(arrs).astype(dtype))


def _sparse() -> Any:
    import scipy.sparse as sp

    return sp


class _Spatial:
    """The spatial operators A_j, classified: ``kind`` "diagonal" (all 1-D), "dense" (2-D
    arrays and diagonals) or "sparse" (any scipy.sparse; the others converted to sparse)."""

    def __init__(self, matrices: Any, n_blocks: int) -> None:
        if not isinstance(matrices, (list, tuple)):
            raise TypeError("matrices must be a list of spatial operators A_j, got "
                            f"{type(matrices).__name__}")
        if len(matrices) != n_blocks:
            raise ValueError(f"got {n_blocks} columns but {len(matrices)} matrices: "
                             "there must be one spatial operator A_j per column c_j")
        sp = _sparse()
        kinds: List[str] = []
        mats: List[Any] = []
        n_x: Optional[int] = None
        for j, m in enumerate(matrices):
            if sp.issparse(m):
                if m.ndim != 2 or m.shape[0] != m.shape[1]:
                    raise ValueError(f"matrices[{j}] must be square, got shape {m.shape}")
                m = sp.csc_matrix(m)
                m.sum_duplicates()
                m = sp.csc_matrix((_numeric(np.asarray(m.data), f"matrices[{j}]"),
                                   m.indices, m.indptr), shape=m.shape)
                kinds.append("sparse")
                size = m.shape[0]
            else:
                a = np.asarray(m)
                if a.ndim == 1:
                    kinds.append("diagonal")
                elif a.ndim == 2:
                    if a.shape[0] != a.shape[1]:
                        raise ValueError(f"matrices[{j}] must be square, got shape {a.shape}")
                    kinds.append("dense")
                else:
                    raise ValueError(f"matrices[{j}] must be a sparse matrix, a 2-D array or "
                                     f"a 1-D diagonal, got an array of shape {a.shape}")
                m = np.ascontiguousarray(_numeric(a, f"matrices[{j}]"))
                size = m.shape[0]
            if n_x is None:
                n_x = size
            elif size != n_x:
                raise ValueError(f"matrices[{j}] has size {size}, matrices[0] has {n_x}: every "
                                 "spatial operator must be N_x × N_x (or a diagonal of length "
                                 "N_x)")
            mats.append(m)
        assert n_x is not None
        if n_x < 1:
            raise ValueError("the spatial operators must have size N_x ≥ 1")
        self.n_x: int = n_x
        self.original: List[Any] = mats
        if all(k == "diagonal" for k in kinds):
            self.kind = "diagonal"
        elif "sparse" in kinds:
            self.kind = "sparse"
        else:
            self.kind = "dense"
        self.real = all(_real_matrix(m) for m in mats)
        # The operators in the form of their path.
        self.mats: List[Any] = [_convert(m, self.kind) for m in mats]


def _real_matrix(m: Any) -> bool:
    sp = _sparse()
    return bool((m.data if sp.issparse(m) else m).dtype.kind != "c")


def _convert(m: Any, kind: str) -> Any:
    sp = _sparse()
    if kind == "sparse":
        if sp.issparse(m):
            return m
        if m.ndim == 1:
            return sp.diags(m, format="csc")
        return sp.csc_matrix(m)
    if kind == "dense" and m.ndim == 1:
        return np.diag(m)
    return m


def _as_rhs(r: Any, n_t: int, n_x: int, what: str = "R") -> Tuple[Array, bool]:
    """R as a (N_t, N_x) float64/complex128 array and whether it came flat."""
    a = np.asarray(r)
    if a.ndim == 1 and a.shape[0] == n_t * n_x:
        flat = True
    elif a.ndim == 2 and a.shape == (n_t, n_x):
        flat = False
    else:
        raise ValueError(f"{what} must have shape (N_t, N_x) = ({n_t}, {n_x}) or "
                         f"({n_t * n_x},) (time-major), got {a.shape}")
    return _numeric(a, what).reshape(n_t, n_x), flat


def _aligned(a: Array, dtype: Any = None) -> Array:
    # Dask's zero-copy deserialisation can give misaligned buffers, which the core refuses.
    return np.require(a, dtype=dtype, requirements=["C", "A"])


# ---------------------------------------------------------------------------------------------
# Exact power-of-two scaling (the rule of src/pow2.rs: v·2^e is exact unless it over- or
# underflows, so a problem scaled by powers of two has the same solution, scaled back)


def _max_part(m: Any) -> float:
    """max(|re|, |im|) over the entries of an array or a sparse matrix (0 for none)."""
    a = np.asarray(m.data if _sparse().issparse(m) else m)
    if a.size == 0:
        return 0.0
    return float(max(np.max(np.abs(a.real)), np.max(np.abs(a.imag)) if a.dtype.kind == "c"
                     else 0.0))


def _exponent(m: Any) -> Optional[int]:
    """⌊log₂ max(|re|, |im|)⌋ over the entries (None when all are zero)."""
    v = _max_part(m)
    return None if v == 0 else math.frexp(v)[1] - 1


def _ldexp(m: Any, e: int) -> Any:
    """m·2^e, each part rounded once (exact unless it over- or underflows; a part that
    overflows is ±inf and never turns the other into NaN). Sparse matrices keep their
    pattern."""
    if e == 0:
        return m
    if _sparse().issparse(m):
        out = m.copy()
        out.data = _ldexp(np.asarray(m.data), e)
        return out
    a = np.asarray(m)
    with np.errstate(over="ignore", under="ignore"):
        if a.dtype.kind == "c":
            return _complex(np.ldexp(a.real, e), np.ldexp(a.imag, e))
        return np.ldexp(a.astype(np.float64, copy=False), e)


def _complex(re: Array, im: Array) -> ComplexArray:
    out = np.empty(re.shape, dtype=np.complex128)
    out.real, out.imag = re, im
    return out


def _term_exponents(columns: Array, mats: Sequence[Any]) -> Tuple[List[int], List[int], int]:
    """The exponents of the c_j and A_j (0 for a zero term) and E = max_j of their sums:
    scaling c_j by 2^−e_c[j] and A_j by 2^(e_c[j] − E) scales K = Σ_j B_j ⊗ A_j by 2^−E
    exactly, the largest term then of magnitude about 1."""
    ec, ea, sums = [], [], []
    for c, m in zip(columns, mats):
        x, y = _exponent(c), _exponent(m)
        ec.append(0 if x is None else x)
        ea.append(0 if y is None else y)
        if x is not None and y is not None:
            sums.append(x + y)
    return ec, ea, (max(sums) if sums else 0)


def _scaled_terms(columns: Array, mats: Sequence[Any]) -> Tuple[Array, List[Any], int]:
    """(c', A', E) with c'_j = 2^−e_c[j]·c_j and A'_j = 2^(e_c[j] − E)·A_j, so that
    Σ_j B'_j ⊗ A'_j = 2^−E·K exactly (terms below 2^−1000 of the largest may underflow)."""
    ec, _, big = _term_exponents(columns, mats)
    cols = np.stack([_ldexp(c, -e) for c, e in zip(columns, ec)])
    return cols, [_ldexp(m, e - big) for m, e in zip(mats, ec)], big


# ---------------------------------------------------------------------------------------------
# Shifted systems: building, factorising, solving (module level, so they pickle for processes)


def _fmt(coeffs: ComplexArray) -> str:
    return "(" + ", ".join(f"{complex(c):.6g}" for c in coeffs) + ")"


def _singular(k: int, coeffs: ComplexArray, why: str) -> np.linalg.LinAlgError:
    return np.linalg.LinAlgError(
        f"the shifted system of time mode k = {k}, Σ_j d_j,k·A_j with shift coefficients "
        f"d_k = {_fmt(coeffs)}, is singular ({why}); choose another alpha or check the A_j")


def _system(kind: str, mats: Sequence[Any], coeffs: ComplexArray) -> Any:
    if kind == "sparse":
        s = mats[0] * complex(coeffs[0])
        for c, m in zip(coeffs[1:], mats[1:]):
            s = s + m * complex(c)
        return _sparse().csc_matrix(s, dtype=np.complex128)
    s = np.zeros(mats[0].shape, dtype=np.complex128)
    for c, m in zip(coeffs, mats):
        s += complex(c) * m
    return s


def _factorise(kind: str, mats: Sequence[Any], k: int, coeffs: ComplexArray) -> Any:
    s = _system(kind, mats, coeffs)
    if kind == "sparse":
        from scipy.sparse.linalg import splu

        try:
            return splu(s)
        except RuntimeError as e:  # SuperLU: "Factor is exactly singular"
            raise _singular(k, coeffs, str(e)) from None
    import warnings

    from scipy.linalg import lu_factor

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an exactly zero pivot is reported below instead
        lu, piv = lu_factor(s, check_finite=False)
    diag = np.abs(np.diag(lu))
    if not np.all(diag > 0):
        raise _singular(k, coeffs, f"zero pivot {int(np.argmin(diag))} in its LU factors")
    return (lu, piv)


def _apply_factor(kind: str, factor: Any, rhs: ComplexArray) -> ComplexArray:
    if kind == "sparse":
        return np.asarray(factor.solve(rhs), dtype=np.complex128)
    from scipy.linalg import lu_solve

    return np.asarray(lu_solve(factor, rhs, check_finite=False), dtype=np.complex128)


def _checked(k: int, coeffs: ComplexArray, y: ComplexArray) -> ComplexArray:
    if not np.all(np.isfinite(y)):
        raise _singular(k, coeffs, "its solution overflows: it is numerically singular")
    return y


@dataclass(frozen=True)
class _Plan:
    """What a chunk needs: the path, the operators, and for every representative mode r its
    shift coefficients and its conjugate partner (−1 for none): for real A_j, c_j and α, the
    system of mode partner(r) is the complex conjugate of that of r."""

    kind: str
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
        if plan.kind == "solver":
            if rhat is None or y is None:
                continue
            assert plan.solver is not None
            r = rhat[irep[i]]
            out = np.asarray(plan.solver(coeffs[i].copy(), r.copy()))
            if out.shape != r.shape:
                raise ValueError(f"solver returned shape {out.shape} for mode k = {k}, expected "
                                 f"{r.shape}")
            y[irep[i]] = _checked(k, coeffs[i], out.astype(np.complex128, copy=False))
            continue
        factor = cache.get(k) if cache is not None else None
        if factor is None:
            factor = _factorise(plan.kind, plan.mats, k, coeffs[i])
            if cache is not None:
                cache[k] = factor
        if rhat is None or y is None:
            continue
        y[irep[i]] = _apply_factor(plan.kind, factor, rhat[irep[i]])
        if partners[i] >= 0 and ipar is not None:
            if real_rhs:
                np.conjugate(y[irep[i]], out=y[ipar[i]])
            else:
                z = _apply_factor(plan.kind, factor, np.conj(rhat[ipar[i]]))
                np.conjugate(z, out=y[ipar[i]])
    if rhat is not None and y is not None and plan.kind != "solver":
        _check_rows(y, modes, partners, coeffs, irep, ipar)


def _check_rows(y: ComplexArray, modes: Array, partners: Array, coeffs: ComplexArray,
                irep: Array, ipar: Optional[Array]) -> None:
    """A numerically singular system overflows instead of failing to factorise: one pass over
    the solutions, and on a non-finite value the first mode (and its shifts) that has one."""
    if np.isfinite(y).all():
        return
    for i, k in enumerate(modes):
        _checked(int(k), coeffs[i], y[irep[i]])
        if partners[i] >= 0 and ipar is not None:
            _checked(int(partners[i]), np.conj(coeffs[i]), y[ipar[i]])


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


# ---------------------------------------------------------------------------------------------
# The preconditioner


def _rebuild(columns: Array, matrices: List[Any], alpha: complex,
             solver: Optional[Solver]) -> "Preconditioner":
    return Preconditioner(list(columns), matrices, alpha, solver=solver)


class Preconditioner:
    """P_α⁻¹ for K = Σ_j B_j ⊗ A_j: P_α = Σ_j C_j(α) ⊗ A_j (α-circulant completions, α in the
    upper-right corner), applied as P_α⁻¹R = V·blockdiag_k(Σ_j d_{j,k}A_j)⁻¹·V⁻¹R.

    ``columns``: the first columns c_j (1-D, length N_t each). ``matrices``: the A_j, each a
    scipy.sparse matrix/array, a dense 2-D array or a 1-D array (a diagonal, e.g. a spatial
    operator already diagonalised by a DST/FFT), all N_x. ``alpha``: a finite nonzero real or
    complex number with ε·cond(V) ≤ 1e-3, cond(V) = max(|α|, 1/|α|)^((N_t−1)/N_t) (about
    1e-12 ≤ |α| ≤ 1e12 for every N_t; the round-off floor of P_α⁻¹ is a small multiple of
    ε·cond(V), so beyond the bound its result would be meaningless): others raise ValueError
    stating α and cond(V). A grid whose (N_t, N_x) array cannot be allocated raises
    MemoryError before any work.

    Paths: all-diagonal A_j → the whole P_α⁻¹ in the Rust core in one pass over memory (the
    executor is not used). Any sparse A_j → the N_t shifted systems S_k = Σ_j d_{j,k}A_j
    (csc, complex) factorised once with ``scipy.sparse.linalg.splu`` at construction and
    reused; dense (2-D arrays and diagonals) → ``scipy.linalg.lu_factor`` per mode. The time
    transforms run in the core. With real c_j, A_j and α the system of mode k' = (−k) mod N_t
    (α > 0) or (1 − k) mod N_t (α < 0) is the complex conjugate of that of mode k, so only one
    system per conjugate pair is factorised (about half) and, for real R, solved.

    ``solver(shift_coefficients, rhs)``: overrides the factorisations; called once per mode k
    with the J coefficients d_{·,k} (complex, shape (J,)) and the transformed right-hand side
    (complex, (N_x,)); returns the solution of Σ_j d_{j,k}A_j y = rhs, shape (N_x,).

    ``executor``: any ``concurrent.futures.Executor`` (``ProcessPoolExecutor``,
    ``distributed.Client.get_executor()``): the factorisations and solves of the modes are
    submitted to it in chunks of ``chunksize`` representative modes (default: about two chunks
    per worker). The factorisations are made on the workers at construction (errors are raised
    then) and kept there in a small per-process cache; a chunk that lands on a worker without
    them factorises again. Results are identical to the serial path (same operations per mode).

    Singular shifted systems raise ``numpy.linalg.LinAlgError`` naming the mode k and its shift
    coefficients. A pickled preconditioner is rebuilt (factorised again) on loading, without
    its executor.
    """

    def __init__(self, columns: Sequence[npt.ArrayLike], matrices: Sequence[Matrix],
                 alpha: complex, *, solver: Optional[Solver] = None,
                 executor: Optional[cf.Executor] = None,
                 chunksize: Optional[int] = None) -> None:
        self._columns = _as_columns(columns)
        self._alpha = _as_alpha(alpha)
        self._spatial = _Spatial(matrices, self._columns.shape[0])
        if solver is not None and not callable(solver):
            raise TypeError(f"solver must be callable, got {type(solver).__name__}")
        if executor is not None and not callable(getattr(executor, "submit", None)):
            raise TypeError("executor must be a concurrent.futures.Executor (with submit), got "
                            f"{type(executor).__name__}")
        chunksize = chunksize_arg(chunksize)
        self._solver = solver
        self._executor = executor
        self.n_t: int = int(self._columns.shape[1])
        self.n_x: int = self._spatial.n_x
        self._time = _core._ParadiagTime(self.n_t, self._alpha)
        if solver is not None or self._spatial.kind != "diagonal":
            # P_α⁻¹ maps (N_t, N_x) arrays: refuse a grid that cannot be allocated before the
            # N_t factorisations (the diagonal path's core checks the same).
            try:
                np.empty((self.n_t, self.n_x), dtype=np.complex128)
            except MemoryError:
                raise MemoryError(
                    f"the (N_t, N_x) = ({self.n_t}, {self.n_x}) array of the preconditioner "
                    f"needs {16 * self.n_t * self.n_x} bytes, which cannot be allocated; reduce "
                    "N_t or N_x") from None
        self._shifts: ComplexArray = np.asarray(self._time.shifts(self._columns),
                                                dtype=np.complex128)
        self.real: bool = (self._columns.dtype.kind != "c" and self._spatial.real and
                           self._alpha.imag == 0)
        self._token = uuid.uuid4().hex
        self._factors: Dict[int, Any] = {}
        self._diagonal: Any = None
        if solver is not None:
            self.kind = "solver"
        else:
            self.kind = self._spatial.kind
        if self.kind == "diagonal":
            self._diagonal = _core._ParadiagDiagonal(
                self._columns, np.stack(self._spatial.mats), self._alpha)
            return
        self._plan = _Plan(self.kind, tuple(self._spatial.mats), solver)
        self._reps, self._partners = self._pairs()
        n_chunks = 1 if executor is None else CHUNKS_PER_WORKER * workers(executor)
        self._chunksize = int(chunksize) if chunksize is not None else \
            max(1, math.ceil(len(self._reps) / n_chunks))
        if self.kind != "solver":
            self._run(None)  # factorise now (singular systems are reported here)

    # -- structure --

    def _pairs(self) -> Tuple[Array, Array]:
        """Representative modes and their conjugate partners (−1: none). Pairs only for
        real c_j, A_j, α with the factorised paths: S_{p(k)} = conj(S_k) exactly in exact
        arithmetic, p(k) = −k (α > 0) or 1 − k (α < 0) mod N_t."""
        n = self.n_t
        if not self.real or self.kind == "solver":
            return np.arange(n), np.full(n, -1)
        shift = 0 if self._alpha.real > 0 else 1
        reps: List[int] = []
        partners: List[int] = []
        for k in range(n):
            p = (shift - k) % n
            if p == k:
                reps.append(k)
                partners.append(-1)
            elif k < p:
                reps.append(k)
                partners.append(p)
        return np.array(reps, dtype=np.int64), np.array(partners, dtype=np.int64)

    @property
    def alpha(self) -> complex:
        """α (as a complex number)."""
        return self._alpha

    @property
    def shape(self) -> Tuple[int, int]:
        """(N_t·N_x, N_t·N_x)."""
        n = self.n_t * self.n_x
        return (n, n)

    @property
    def shifts(self) -> ComplexArray:
        """d_{j,k} = (F Γ c_j)_k, the eigenvalues of C_j(α): shape (N_t, J), mode order k."""
        return self._shifts.copy()

    @property
    def factorised_modes(self) -> Array:
        """The modes whose shifted systems are factorised (the others are their conjugates);
        all modes for complex data, none on the diagonal and solver paths."""
        if self.kind in ("diagonal", "solver"):
            return np.zeros(0, dtype=np.int64)
        return self._reps.copy()

    # -- solving --

    def _run(self, rhat: Optional[ComplexArray], real_rhs: bool = False) -> Optional[ComplexArray]:
        reps, partners = self._reps, self._partners
        coeffs = self._shifts[reps]
        y = None if rhat is None else np.empty_like(rhat)
        if self._executor is None:
            # In place on the full arrays: no gathering or scattering of rows.
            _solve_rows(self._plan, self._factors, reps, partners, coeffs, rhat, reps,
                        partners, y, real_rhs)
            return y
        cs = self._chunksize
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
            return f"chunk {i} (time modes {[int(k) for k in reps[starts[i]:starts[i] + cs]]})"

        futures = submit(self._executor,
                         [(_remote_chunk, self._token, self._plan, reps[s:s + cs],
                           partners[s:s + cs], coeffs[s:s + cs], rows(s), real_rhs)
                          for s in starts], describe)
        parts = gather(futures, self._executor, None, describe)
        if rhat is None or y is None:
            return None
        for s, part in zip(starts, parts):
            r, pp = reps[s:s + cs], partners[s:s + cs]
            m = len(r)
            y[r] = part[:m]
            has = pp >= 0
            y[pp[has]] = np.conj(part[:m][has]) if real_rhs else part[m:][has]
        return y

    def solve(self, r: npt.ArrayLike) -> Array:
        """P_α⁻¹R for R of shape (N_t, N_x) or flat (N_t·N_x,) time-major; the same shape back.
        Real (float64) by the real rule, else complex128."""
        rr, flat = _as_rhs(r, self.n_t, self.n_x)
        real = self.real and rr.dtype.kind != "c"
        if self.kind == "diagonal":
            y = np.asarray(self._diagonal.solve(_aligned(rr)))
        else:
            rhat = np.asarray(self._time.to_modes(_aligned(rr)), dtype=np.complex128)
            yhat = self._run(rhat, real_rhs=real and self.kind != "solver")
            assert yhat is not None
            y = np.asarray(self._time.from_modes(yhat))
        out: Array = np.ascontiguousarray(y.real) if real else y.astype(np.complex128, copy=False)
        return out.ravel() if flat else out

    def aslinearoperator(self) -> Any:
        """A ``scipy.sparse.linalg.LinearOperator`` of shape (N_t·N_x, N_t·N_x) applying P_α⁻¹
        to flat time-major vectors (the ``M=`` of scipy's gmres); picklable."""
        return _PreconditionerOperator(self)

    def __reduce__(self) -> Tuple[Any, ...]:
        return (_rebuild, (self._columns, self._spatial.original, self._alpha, self._solver))

    def __repr__(self) -> str:
        return (f"<Preconditioner N_t={self.n_t} N_x={self.n_x} J={self._columns.shape[0]} "
                f"alpha={self._alpha} path={self.kind!r}>")


def _linear_operator_base() -> Any:
    from scipy.sparse.linalg import LinearOperator

    return LinearOperator


class _PreconditionerOperator(_linear_operator_base()):  # type: ignore[misc]
    """P_α⁻¹ of a Preconditioner as a scipy LinearOperator on flat time-major vectors."""

    def __init__(self, pc: Preconditioner) -> None:
        self.pc = pc
        dtype = np.float64 if pc.real else np.complex128
        super().__init__(dtype=np.dtype(dtype), shape=pc.shape)

    def __reduce__(self) -> Tuple[Any, ...]:
        return (type(self), (self.pc,))

    def _matvec(self, x: Array) -> Array:
        x = np.asarray(x)
        return self.pc.solve(x.reshape(-1)).reshape(x.shape)

    def _matmat(self, X: Array) -> Array:
        return np.stack([self.pc.solve(np.ascontiguousarray(X[:, i]))
                         for i in range(X.shape[1])], axis=1)


# ---------------------------------------------------------------------------------------------
# The all-at-once operator


def _apply_spatial(m: Any, t: ComplexArray) -> ComplexArray:
    """T A_jᵀ for T (N_t, N_x): A_j applied to every time step."""
    if getattr(m, "ndim", 2) == 1:
        return np.asarray(t * m[None, :], dtype=np.complex128)
    if isinstance(m, np.ndarray):
        return np.asarray(t @ m.T, dtype=np.complex128)
    return np.asarray((m @ t.T).T)


class AllAtOnce:
    """K = Σ_j B_j ⊗ A_j (B_j lower-triangular Toeplitz with first column c_j): ``K @ U`` for U
    of shape (N_t, N_x) or flat time-major (N_t·N_x,) (same shape back), ``matvec``, and
    ``aslinearoperator()``. The time products B_j U run in the core (λ = 0 products); with all
    A_j diagonal the whole product does. Real c_j, A_j and U give a float64 result."""

    def __init__(self, columns: Sequence[npt.ArrayLike], matrices: Sequence[Matrix]) -> None:
        self._columns = _as_columns(columns)
        self._spatial = _Spatial(matrices, self._columns.shape[0])
        self.n_t: int = int(self._columns.shape[1])
        self.n_x: int = self._spatial.n_x
        self.real: bool = self._columns.dtype.kind != "c" and self._spatial.real
        self._diagonals = (np.ascontiguousarray(np.stack(self._spatial.mats))
                           if self._spatial.kind == "diagonal" else None)

    @property
    def shape(self) -> Tuple[int, int]:
        """(N_t·N_x, N_t·N_x)."""
        n = self.n_t * self.n_x
        return (n, n)

    def matvec(self, u: npt.ArrayLike) -> Array:
        """K U, for U (N_t, N_x) or flat (N_t·N_x,); the same shape back."""
        uu, flat = _as_rhs(u, self.n_t, self.n_x, "U")
        uu = _aligned(uu)
        y: Optional[Array]
        with np.errstate(all="ignore"):
            try:
                y = self._product(self._columns, self._spatial.mats, self._diagonals, uu)
            except ValueError:
                # The core refuses a product that overflows (U was checked finite above).
                y = None
            if y is None or not np.isfinite(y).all():
                y = self._extreme_product(uu, y)
        real = self.real and uu.dtype.kind != "c"
        out: Array = np.ascontiguousarray(y.real) if real else y.astype(np.complex128, copy=False)
        return out.ravel() if flat else out

    @staticmethod
    def _product(columns: Array, mats: Sequence[Any], diagonals: Optional[Array],
                 uu: Array) -> Array:
        """Σ_j (B_j U) A_jᵀ as computed: in the core for diagonal A_j, else the core's time
        products and the spatial products here."""
        if diagonals is not None:
            return np.asarray(_core._paradiag_apply_diagonal(columns, diagonals, uu))
        t = np.asarray(_core._paradiag_time_products(columns, uu))
        y = _apply_spatial(mats[0], t[0])
        for m, tj in zip(mats[1:], t[1:]):
            y = y + _apply_spatial(m, tj)
        return np.asarray(y)

    def _extreme_product(self, uu: Array, y: Optional[Array]) -> Array:
        """K U where the plain product overflowed somewhere (from finite U): the rule of the
        λ-circulants, ±inf only in the parts whose exact value overflows, never NaN. The
        product of the scaled problem, (2^−E K)(2^−e U) with the largest term and entry
        about 1, cannot overflow; scaled back by 2^(E + e) part by part, it overflows exactly
        where the exact product does. Only the entries that were not finite are replaced
        (the finite ones had no overflow on their way and are kept bit for bit)."""
        cols, mats, big = _scaled_terms(self._columns, self._spatial.mats)
        eu = _exponent(uu)
        eu = 0 if eu is None else eu
        diags = None if self._diagonals is None else np.ascontiguousarray(np.stack(mats))
        ys = self._product(np.ascontiguousarray(cols), mats, diags, _aligned(_ldexp(uu, -eu)))
        back = _ldexp(ys, big + eu)
        if y is None:
            return np.asarray(back)
        y = np.array(y, dtype=back.dtype if back.dtype.kind == "c" else y.dtype)
        bad = ~np.isfinite(y)
        y[bad] = back[bad]
        return y

    def __matmul__(self, u: npt.ArrayLike) -> Array:
        return self.matvec(u)

    def aslinearoperator(self) -> Any:
        """K as a ``scipy.sparse.linalg.LinearOperator`` on flat time-major vectors."""
        return _AllAtOnceOperator(self)

    def __reduce__(self) -> Tuple[Any, ...]:
        return (AllAtOnce, (list(self._columns), self._spatial.original))

    def __repr__(self) -> str:
        return (f"<AllAtOnce N_t={self.n_t} N_x={self.n_x} J={self._columns.shape[0]} "
                f"path={self._spatial.kind!r}>")


class _AllAtOnceOperator(_linear_operator_base()):  # type: ignore[misc]
    """K of an AllAtOnce as a scipy LinearOperator on flat time-major vectors."""

    def __init__(self, k: AllAtOnce) -> None:
        self.k = k
        super().__init__(dtype=np.dtype(np.float64 if k.real else np.complex128), shape=k.shape)

    def __reduce__(self) -> Tuple[Any, ...]:
        return (type(self), (self.k,))

    def _matvec(self, x: Array) -> Array:
        x = np.asarray(x)
        return self.k.matvec(x.reshape(-1)).reshape(x.shape)

    def _matmat(self, X: Array) -> Array:
        return np.stack([self.k.matvec(np.ascontiguousarray(X[:, i]))
                         for i in range(X.shape[1])], axis=1)


# ---------------------------------------------------------------------------------------------
# The all-at-once solve


@dataclass(frozen=True)
class ParadiagResult:
    """The outcome of ``solve``.

    ``U``: the solution, (N_t, N_x). ``iterations``: GMRES inner iterations over all cycles
    (Arnoldi steps, one P_α⁻¹ and one K product each) or stationary steps. ``residuals``: the history, one
    entry per iteration: for GMRES scipy's estimate of the left-preconditioned residual
    ‖P_α⁻¹(F − K U_k)‖ divided by ‖F‖ (``callback_type="pr_norm"``); for the stationary
    iteration the true relative residual ‖F − K U_k‖/‖F‖ before step k. ``residual``: the
    final true relative residual ‖F − K U‖/‖F‖ (2-norm). ``alphas``: the α of every
    preconditioner application sequence (one entry for a fixed α; one per step when
    adaptive). ``converged``: whether the true residual is finite and met the request,
    ‖F − K U‖ ≤ max(rtol·‖F‖, atol) (for GMRES also scipy's info == 0).
    """

    U: Array
    iterations: int
    residuals: Array
    residual: float
    alphas: Tuple[complex, ...]
    converged: bool
    method: str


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


def _adaptive_alpha(alpha: complex, u_norm: float, step_norm: Optional[float],
                    prev: Optional[complex]) -> complex:
    """The error-balancing α of the next step. Model: a step with α that starts from an error
    e leaves |α|·e (contraction) plus ε‖U‖/|α| (round-off of V, cond V ≈ 1/|α|); the sum is
    least at |α| = sqrt(ε‖U‖/e). The current error e is the model's prediction for the step
    just made, |α_prev|·‖δ_prev‖ + ε‖U‖/|α_prev| (its correction δ_prev estimates the error it
    started from). Capped at the given |alpha|, with alpha's phase; the first step (no
    estimate: e = ‖U‖) takes |α| = sqrt(ε)."""
    mag = abs(alpha)
    if step_norm is None or prev is None or u_norm == 0:
        cand = math.sqrt(_EPS)
    else:
        p = abs(prev)
        err = p * step_norm + _EPS * u_norm / p
        cand = math.sqrt(_EPS * u_norm / err)
    return complex(alpha / mag * min(mag, cand))


def solve(columns: Sequence[npt.ArrayLike], matrices: Sequence[Matrix], rhs: npt.ArrayLike, *,
          alpha: complex = 1e-4, method: str = "gmres", rtol: float = 1e-10,
          atol: float = 0.0, maxiter: Optional[int] = None, restart: Optional[int] = None,
          x0: Optional[npt.ArrayLike] = None, adaptive: Union[bool, str] = False,
          check: bool = True, solver: Optional[Solver] = None,
          executor: Optional[cf.Executor] = None) -> ParadiagResult:
    """Solve K U = F, K = Σ_j B_j ⊗ A_j, all at once with the ParaDiag preconditioner P_α.

    ``method="gmres"``: scipy.sparse.linalg.gmres on K with M = P_α⁻¹ (left preconditioned;
    scipy stops its inner loop on the preconditioned residual and accepts on the true one,
    ‖F − KU‖ ≤ max(rtol·‖F‖, atol)); ``maxiter`` and ``restart`` are scipy's: at most
    ``maxiter`` cycles (default 10) of at most ``restart`` Arnoldi steps (default 20; a cycle
    also ends when scipy's preconditioned estimate meets the tolerance, and the next one starts
    if the true residual does not). ``method="stationary"``: U ← U +
    P_α⁻¹(F − K U) until ‖F − KU‖ ≤ max(rtol·‖F‖, atol) (default maxiter 50).

    ``adaptive=True`` (or ``"alpha"``, stationary only): a new α each step by error balancing
    (after Čaklović, Speck, Frank, CAMCoS 18:55, 2023): |α_k| = min(|alpha|,
    sqrt(ε‖U_k‖/e_k)) with e_k = |α_{k−1}|·‖δ_{k−1}‖ + ε‖U_k‖/|α_{k−1}| the predicted error
    (δ_{k−1} the previous correction; |α_0| = sqrt(ε)), alpha's phase; each step factorises
    its shifted systems again.

    Not converged within maxiter: ``numpy.linalg.LinAlgError`` (with the iteration count and
    the residual reached) unless ``check=False``, which returns the result with
    ``converged=False``. ``solver``/``executor`` go to the Preconditioner.

    Scaling: the problem is solved scaled by powers of two (exact), K by 2^−E with its largest
    term c_j·A_j about 1 and F by its own power, and U scaled back, so F and A_j anywhere in
    the double range are solved as at scale 1; ``residual`` is the true relative residual of
    the returned U, computed in the scaled problem (no overflow or underflow), and a NaN/inf
    residual is never converged. A solution outside the double range raises ValueError
    (overflow) or LinAlgError (underflow below the normal range; ``check=False`` returns it
    unconverged). A ``solver`` is called with the shift coefficients of the given columns and
    solves with its own A_j (the scaling is undone around it).
    """
    if method not in ("gmres", "stationary"):
        raise ValueError(f"method must be 'gmres' or 'stationary', got {method!r}")
    if adaptive not in (False, True, "alpha"):
        raise ValueError(f"adaptive must be False, True or 'alpha', got {adaptive!r}")
    if adaptive and method != "stationary":
        raise ValueError("adaptive alpha changes the preconditioner every step, which GMRES "
                         "does not allow: use method='stationary'")
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not isinstance(v, numbers.Real) or not math.isfinite(v) or v < 0:
            raise ValueError(f"{name} must be a finite number ≥ 0, got {v!r}")
    if maxiter is None:
        maxiter = 10 if method == "gmres" else 50
    if isinstance(maxiter, bool) or not isinstance(maxiter, numbers.Integral) or maxiter < 1:
        raise ValueError(f"maxiter must be a positive integer, got {maxiter!r}")
    maxiter = int(maxiter)
    a0 = _as_alpha(alpha)
    given = AllAtOnce(columns, matrices)
    n_t, n_x = given.n_t, given.n_x
    f_in, _ = _as_rhs(rhs, n_t, n_x, "rhs")
    u_in = None if x0 is None else _as_rhs(x0, n_t, n_x, "x0")[0]
    real = given.real and f_in.dtype.kind != "c" and a0.imag == 0 and \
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
            raise np.linalg.LinAlgError(
                f"ParaDiag {method} did not converge in {its} iterations: relative residual "
                f"{rel:.3e} > rtol {rtol:.3e} (atol {atol:.3e}); raise maxiter, choose another "
                "alpha, or pass check=False for the unconverged result")
        return ParadiagResult(U=out, iterations=its, residuals=np.array(hist, dtype=np.float64),
                              residual=rel, alphas=tuple(alphas), converged=converged,
                              method=method)

    if fnorm == 0 and u0 is None:
        return finish(np.zeros((n_t, n_x), dtype=dtype), 0, [], [a0])

    if method == "gmres":
        from scipy.sparse.linalg import gmres

        pc = Preconditioner(list(cols), mats, a0, solver=solver, executor=executor)
        hist: List[float] = []
        rs = 20 if restart is None else restart
        if isinstance(rs, bool) or not isinstance(rs, numbers.Integral) or rs < 1:
            raise ValueError(f"restart must be a positive integer, got {restart!r}")
        rs, outer = int(rs), maxiter
        x, info = gmres(k_op.aslinearoperator(), f.astype(dtype).ravel(),
                        x0=None if u0 is None else u0.astype(dtype).ravel(), rtol=rtol,
                        atol=math.ldexp(atol, -ef), restart=rs, maxiter=outer,
                        M=pc.aslinearoperator(), callback=lambda pr: hist.append(float(pr)),
                        callback_type="pr_norm")
        if info < 0:
            raise ValueError(f"scipy's gmres reported an illegal input (info={info})")
        return finish(np.asarray(x), len(hist), hist, [a0], info == 0)

    u = np.zeros((n_t, n_x), dtype=dtype) if u0 is None else u0.astype(dtype)
    hist = []
    alphas: List[complex] = []
    pc_fixed = None if adaptive else Preconditioner(list(cols), mats, a0, solver=solver,
                                                    executor=executor)
    step: Optional[float] = None
    its = 0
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
            ak = _adaptive_alpha(a0, float(np.linalg.norm(u)), step,
                                 alphas[-1] if alphas else None)
            alphas.append(ak)
            pc = Preconditioner(list(cols), mats, ak, solver=solver, executor=executor)
        d = pc.solve(r)
        step = float(np.linalg.norm(d))
        u = u + d
        its += 1
    return finish(u, its, hist, alphas or [a0])
