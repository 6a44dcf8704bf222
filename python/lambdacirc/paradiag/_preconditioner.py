"""The preconditioner P_α⁻¹ of ParaDiag: the time transforms in the core, the per-mode
shifted systems by the path of the A_j (:mod:`._factors`), serially or on an executor
(:mod:`._distribute`)."""

from __future__ import annotations

import concurrent.futures as cf
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

from .. import _core
from .._executor import chunksize_arg
from ._args import (_aligned, _apply_along, _as_alpha, _as_columns, _as_rhs, _check_out,
                    _Spatial)
from ._distribute import ModeSolves, _Plan
from ._factors import FACTORS
from ._types import Array, ComplexArray, Matrix, Solver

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
        self._plan = _Plan(FACTORS[self.kind], tuple(self._spatial.mats), solver)
        self._reps, self._partners = self._pairs()
        self._solves = ModeSolves(self._plan, self._shifts, self._reps, self._partners,
                                  executor, chunksize)
        self._factors = self._solves.factors

    # -- structure --

    def _pairs(self) -> Tuple[Array, Array]:
        """Representative modes and their conjugate partners (−1: none). Pairs only for
        real c_j, A_j, α with the factorised paths: S_{p(k)} = conj(S_k) exactly in exact
        arithmetic, p(k) = −k (α > 0) or 1 − k (α < 0) mod N_t."""
        n = self.n_t
        if not self.real or not self._plan.factor.conjugate_pairs:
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

    def solve(self, r: npt.ArrayLike, *, out: Optional[Array] = None) -> Array:
        """P_α⁻¹R for R of shape (N_t, N_x) or flat (N_t·N_x,) time-major; the same shape back.
        Real (float64) by the real rule, else complex128.

        ``out``: the array to write the result into (and return), of the result's shape and
        dtype, C-contiguous, writeable and not overlapping R, so that an iteration reuses one
        result array instead of allocating (and page-faulting in) a new one per application;
        TypeError for a non-array or another dtype, ValueError for the rest. On the diagonal
        path with a complex result the core writes into it directly."""
        rr, flat = _as_rhs(r, self.n_t, self.n_x)
        real = self.real and rr.dtype.kind != "c"
        if out is not None:
            shape = (self.n_t * self.n_x,) if flat else (self.n_t, self.n_x)
            out = _check_out(out, shape, np.float64 if real else np.complex128, rr)
        if self.kind == "diagonal":
            if out is not None and not real:
                self._diagonal.solve(_aligned(rr), out.reshape(self.n_t, self.n_x))
                return out
            y = np.asarray(self._diagonal.solve(_aligned(rr)))
        else:
            rhat = np.asarray(self._time.to_modes(_aligned(rr)), dtype=np.complex128)
            yhat = self._solves.run(rhat, real_rhs=real and self._plan.factor.conjugate_pairs)
            assert yhat is not None
            y = np.asarray(self._time.from_modes(yhat))
        if out is not None:
            out.reshape(self.n_t, self.n_x)[...] = y.real if real else y
            return out
        res: Array = np.ascontiguousarray(y.real) if real else y.astype(np.complex128, copy=False)
        return res.ravel() if flat else res

    @property
    def is_real(self) -> bool:
        """``real``, by the name ``LambdaCirculant`` and ``Toeplitz`` give it (the
        LinearOperator adapter reads it)."""
        return self.real

    def apply(self, x: npt.ArrayLike, *, axis: int = 0, trans: str = "N") -> Array:
        """P_α⁻¹ applied to every flat time-major vector (length N_t·N_x) along ``axis`` of x
        (default: the columns of (N_t·N_x, K)); ``trans`` "N" only (P_α⁻ᵀ is not provided)."""
        return _apply_along(self.solve, x, axis, trans, self.shape[0], "P_α⁻¹")

    def aslinearoperator(self) -> Any:
        """A ``scipy.sparse.linalg.LinearOperator`` of shape (N_t·N_x, N_t·N_x) applying P_α⁻¹
        to flat time-major vectors (the ``M=`` of scipy's gmres; a
        ``lambdacirc._linop.LinearOperatorAdapter``, float64 when ``real``); picklable."""
        from .._linop import LinearOperatorAdapter

        return LinearOperatorAdapter(self)

    def __reduce__(self) -> Tuple[Any, ...]:
        return (_rebuild, (self._columns, self._spatial.original, self._alpha, self._solver))

    def __repr__(self) -> str:
        return (f"<Preconditioner N_t={self.n_t} N_x={self.n_x} J={self._columns.shape[0]} "
                f"alpha={self._alpha} path={self.kind!r}>")
