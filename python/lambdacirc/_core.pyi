"""Type stubs for the Rust extension ``lambdacirc._core``.

Checked against the compiled module by ``python -m mypy.stubtest lambdacirc`` (run by
``scripts/typecheck.sh``); ``tests/python/test_typing.py`` checks that every parameter and
default here is the one ``inspect.signature`` reports at run time.
"""

from typing import Any, Literal, Optional, Sequence, overload, final

import numpy as np
import numpy.typing as npt

from ._result import SolveResult
from ._typing import ArrayLike, CArray, Convergence, FormationName, Number, PArray, TimeKind

__all__ = [
    "_thresholds",
    "_asymptotics_from_state",
    "_sweep",
    "_ParadiagTime",
    "_ParadiagDiagonal",
    "_paradiag_time_products",
    "_paradiag_apply_diagonal",
    "_collocation_tableau",
    "_StageModes",
    "_StageAllAtOnce",
    "MultilevelCirculant",
    "MultilevelToeplitz",
    "asymptotics",
    "classify",
    "Asymptotics",
    "beacon_trajectory",
    "evolve",
    "evolve_about_beacon",
    "evolve_modes",
    "from_modes",
    "is_similarity_invariant",
    "modes",
    "trajectory",
    "trajectory_iter",
    "TrajectoryIter",
    "LambdaCirculant",
    "PlanarSystem",
    "plan_cache_budget",
    "plan_cache_bytes",
    "set_plan_cache_budget",
    "centroid_gathering",
    "centroid_gathering_weights",
    "cyclic_pursuit",
    "darboux",
    "preset_eigenvalues",
]

def _thresholds() -> dict[str, float]:
    """The core's tuning thresholds (private; for tests that pick sizes on either side)."""

def _asymptotics_from_state(state: Any) -> "Asymptotics":
    """Rebuilds a pickled ``Asymptotics`` (private: the inverse of its ``__reduce__``)."""

@final
class LambdaCirculant:
    """The N×N λ-circulant Φ[j, k] = m[(k - j) % N] * (lam if k < j else 1):
    ``LambdaCirculant(m, lam=1.0)`` with first row m (see ``help(lambdacirc.LambdaCirculant)``)."""

    __array_ufunc__: None
    def __new__(cls, m: ArrayLike, lam: Number = 1.0) -> "LambdaCirculant": ...
    @staticmethod
    def from_first_column(c: ArrayLike, lam: Number = 1.0) -> "LambdaCirculant": ...
    @property
    def n(self) -> int: ...
    @property
    def shape(self) -> tuple[int, int]: ...
    @property
    def dtype(self) -> np.dtype[Any]:
        """float64 for a real operator (``is_real``), else complex128."""
    @property
    def lam(self) -> complex: ...
    @property
    def gamma(self) -> complex: ...
    @property
    def first_row(self) -> CArray: ...
    @property
    def first_column(self) -> CArray: ...
    @property
    def method(self) -> Literal["direct", "diagonal", "convolution"]: ...
    @property
    def scaling_condition(self) -> float: ...
    @property
    def is_real(self) -> bool:
        """Real first row and real λ: products with real x are float64 (real FFTs)."""
    @property
    def T(self) -> "LambdaCirculant": ...
    @property
    def H(self) -> "LambdaCirculant": ...
    def eigenvalues(self) -> CArray: ...
    def to_dense(self) -> PArray:
        """The dense matrix: float64 for a real operator, else complex128."""
    @overload
    def __array__(self, dtype: None = None, copy: Optional[bool] = None) -> PArray: ...
    @overload
    def __array__(self, dtype: npt.DTypeLike, copy: Optional[bool] = None) -> npt.NDArray[Any]: ...
    def matvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray:
        """Φx for one vector of shape (N,) or (N, 1) (scipy's convention); batches raise."""
    def rmatvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray:
        """Φᴴx for one vector of shape (N,) or (N, 1)."""
    def tmatvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray:
        """Φᵀx for one vector of shape (N,) or (N, 1)."""
    def apply(
        self,
        x: ArrayLike,
        *,
        axis: int = -1,
        trans: Literal["N", "T", "H"] = "N",
        out: Optional[PArray] = None,
    ) -> PArray:
        """Φ, Φᵀ or Φᴴ applied to every vector along ``axis`` (default: the rows of (B, N))."""
    def solve(
        self,
        b: ArrayLike,
        singular: Literal["raise", "lstsq"] = "raise",
        rcond: Optional[float] = None,
        *,
        axis: Optional[int] = None,
    ) -> PArray:
        """x with Φx = b as numpy.linalg.solve ((N,), or columns of (..., N, K)); or along ``axis``.

        ``rcond``: eigenvalues with |μ| ≤ rcond·max|μ| count as zero (numpy.linalg.lstsq's
        meaning; default N·ε). float64 for a real Φ and real b, else complex128."""
    def inv(self) -> "LambdaCirculant": ...
    def aslinearoperator(self) -> Any:
        """A picklable scipy.sparse.linalg.LinearOperator (lambdacirc._linop.LinearOperatorAdapter)."""
    # An operator is array-like too (``__array__``), so the first overload overlaps the second;
    # it wins, as at run time, where the algebra's product is taken before numpy's matmul.
    @overload
    def __matmul__(self, other: "LambdaCirculant", /) -> "LambdaCirculant":  # pyright: ignore[reportOverlappingOverload]
        """op @ other: the product operator Φ·Ψ (same N and λ; the algebra commutes)."""
    @overload
    def __matmul__(self, other: ArrayLike, /) -> PArray:
        """op @ x: Φx for x of shape (N,), ΦX for each matrix X of x of shape (..., N, K)."""
    def __rmatmul__(self, other: ArrayLike, /) -> PArray:
        """numpy's matmul: xᵀΦ for (N,), XΦ for (..., K, N)."""
    def __add__(self, other: "LambdaCirculant", /) -> "LambdaCirculant":
        """op + other: the sum, a λ-circulant of the same N and λ."""
    def __radd__(self, other: "LambdaCirculant", /) -> "LambdaCirculant": ...
    def __sub__(self, other: "LambdaCirculant", /) -> "LambdaCirculant":
        """op - other: the difference, a λ-circulant of the same N and λ."""
    def __rsub__(self, other: "LambdaCirculant", /) -> "LambdaCirculant": ...
    def __mul__(self, other: Number, /) -> "LambdaCirculant":
        """op * s: every entry times the scalar s."""
    def __rmul__(self, other: Number, /) -> "LambdaCirculant": ...
    def __truediv__(self, other: Number, /) -> "LambdaCirculant":
        """op / s: every entry divided by s (directly, so op / 1e-320 works)."""
    def __neg__(self) -> "LambdaCirculant":
        """-op: every entry negated."""
    def __pos__(self) -> "LambdaCirculant":
        """+op: the same operator."""
    def __pow__(self, k: int, modulo: None = None, /) -> "LambdaCirculant":
        """op ** k: Φ^k for an integer k (k < 0: of Φ⁻¹, LinAlgError if singular)."""
    def __reduce__(self) -> tuple[Any, tuple[CArray, complex]]: ...

@final
class Asymptotics:
    """Long-run description of a swarm (see ``lambdacirc.asymptotics``)."""

    @property
    def time(self) -> TimeKind: ...
    @property
    def dominant_modes(self) -> list[int]: ...
    @property
    def dominant_eigenvalues(self) -> CArray: ...
    @property
    def rate(self) -> float: ...
    @property
    def rotation(self) -> float: ...
    @property
    def next_modes(self) -> list[int]: ...
    @property
    def gap(self) -> Optional[float]: ...
    @property
    def convergence(self) -> Convergence: ...
    @property
    def formation(self) -> FormationName: ...
    @property
    def fit(self) -> dict[str, Any]: ...
    @property
    def configuration(self) -> CArray: ...
    @property
    def limit(self) -> Optional[CArray]: ...
    @property
    def arrival(self) -> Optional["Asymptotics"]: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[Any]]: ...

@final
class PlanarSystem:
    """x and y evolving under two real λ-circulants."""

    def __new__(cls, x_op: LambdaCirculant, y_op: LambdaCirculant) -> "PlanarSystem": ...
    def evolve(self, p0: ArrayLike, t: float, time: TimeKind = "discrete") -> CArray: ...
    def trajectory(
        self,
        p0: ArrayLike,
        steps: Optional[int] = None,
        times: Optional[Sequence[float]] = None,
        time: TimeKind = "discrete",
        dt: float = 1.0,
    ) -> CArray: ...
    def asymptotics(self, p0: ArrayLike, time: TimeKind = "discrete") -> dict[str, Any]: ...
    def __reduce__(self) -> tuple[Any, tuple[LambdaCirculant, LambdaCirculant]]: ...

@final
class TrajectoryIter:
    """P(0), P(dt), …, P(steps·dt), one (N,) array at a time (``trajectory_iter``)."""

    def __iter__(self) -> "TrajectoryIter": ...
    def __next__(self) -> CArray: ...

def evolve(op: LambdaCirculant, p0: ArrayLike, t: float, time: TimeKind = "discrete") -> CArray: ...
def evolve_modes(
    op: LambdaCirculant, p0: ArrayLike, t: float, keep: Sequence[int], time: TimeKind = "discrete"
) -> CArray: ...
def modes(op: LambdaCirculant, p: ArrayLike) -> CArray: ...
def from_modes(op: LambdaCirculant, pt: ArrayLike) -> CArray: ...
def trajectory(
    op: LambdaCirculant,
    p0: ArrayLike,
    steps: Optional[int] = None,
    times: Optional[Sequence[float]] = None,
    time: TimeKind = "discrete",
    dt: float = 1.0,
) -> CArray: ...
def trajectory_iter(
    op: LambdaCirculant, p0: ArrayLike, steps: int, time: TimeKind = "discrete", dt: float = 1.0
) -> TrajectoryIter: ...
def asymptotics(
    op: LambdaCirculant,
    p0: Optional[ArrayLike] = None,
    time: TimeKind = "discrete",
    tie_rtol: Optional[float] = None,
) -> Asymptotics:
    """The long-run formation (p0 before time; a str in p0's place is a TypeError)."""
def classify(points: ArrayLike, rtol: float = 1e-6) -> tuple[FormationName, dict[str, Any]]: ...
def is_similarity_invariant(op: LambdaCirculant, time: TimeKind = "discrete") -> bool: ...
def set_plan_cache_budget(bytes: int) -> None: ...
def plan_cache_bytes() -> int: ...
def plan_cache_budget() -> int: ...
def evolve_about_beacon(
    op: LambdaCirculant, p0: ArrayLike, beacon: complex, t: float, time: TimeKind = "discrete"
) -> CArray: ...
def beacon_trajectory(op: LambdaCirculant, p0: ArrayLike, path: ArrayLike) -> CArray: ...
def darboux(n: int, lam: Number = 1.0) -> LambdaCirculant: ...
def centroid_gathering(n: int, alpha: float, lam: Number = 1.0) -> LambdaCirculant: ...
def centroid_gathering_weights(n: int, alpha: Number, beta_f: Number, beta_b: Number) -> LambdaCirculant: ...
def cyclic_pursuit(n: int, lam: Number = 1.0, rotation: float = 0.0) -> LambdaCirculant: ...
def preset_eigenvalues(
    kind: Literal["darboux", "centroid_gathering", "cyclic_pursuit"],
    n: int,
    lam: Number = 1.0,
    alpha: float = 0.0,
    rotation: float = 0.0,
) -> CArray: ...
def _sweep(
    preset: str,
    lams: ArrayLike,
    n: int,
    alpha: Optional[float] = None,
    rotation: Optional[float] = None,
    time: Optional[TimeKind] = None,
    p0: Optional[ArrayLike] = None,
    offset: int = 0,
    parallel: bool = True,
) -> dict[str, npt.NDArray[Any]]:
    """One chunk of ``lambdacirc.sweep`` (private): codes and numbers per λ."""

# --- toeplitz ---
__all__ += [
    "Toeplitz",
    "_precond_strang",
    "_precond_optimal",
    "_precond_superoptimal",
    "_precond_from_symbol",
    "_precond_ml_strang",
    "_precond_ml_optimal",
    "_precond_ml_from_symbol",
]

@final
class MultilevelCirculant:
    """The d-level λ-circulant Φ[j, k] = m[(k − j) mod n]·Π_l (lams[l] if k_l < j_l else 1),
    multi-indices flattened in C order: ``MultilevelCirculant(m, lams)`` (see
    ``help(lambdacirc.MultilevelCirculant)``)."""

    __array_ufunc__: None
    def __new__(cls, m: ArrayLike, lams: Sequence[Number]) -> "MultilevelCirculant": ...
    @staticmethod
    def from_first_column(c: ArrayLike, lams: Sequence[Number]) -> "MultilevelCirculant": ...
    @property
    def n(self) -> int: ...
    @property
    def shape(self) -> tuple[int, int]: ...
    @property
    def levels(self) -> tuple[int, ...]: ...
    @property
    def lams(self) -> tuple[complex, ...]: ...
    @property
    def generator(self) -> CArray: ...
    @property
    def dtype(self) -> np.dtype[Any]:
        """float64 for a real operator (``is_real``), else complex128."""
    @property
    def is_real(self) -> bool: ...
    @property
    def T(self) -> "MultilevelCirculant": ...
    @property
    def H(self) -> "MultilevelCirculant": ...
    def eigenvalues(self) -> CArray:
        """Shape ``levels``, each level in the 1-D mode order."""
    def to_dense(self) -> PArray: ...
    @overload
    def __array__(self, dtype: None = None, copy: Optional[bool] = None) -> PArray: ...
    @overload
    def __array__(self, dtype: npt.DTypeLike, copy: Optional[bool] = None) -> npt.NDArray[Any]: ...
    def matvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray: ...
    def rmatvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray: ...
    def tmatvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray: ...
    def apply(
        self,
        x: ArrayLike,
        *,
        axis: int = -1,
        trans: Literal["N", "T", "H"] = "N",
        out: Optional[PArray] = None,
    ) -> PArray:
        """Along ``axis`` of x of shape (..., N), or on the grids of x of shape
        (..., n_1, ..., n_d); the result of x's shape."""
    def solve(self, b: ArrayLike) -> CArray:
        """x with Φx = b for b of shape (N,) or ``levels`` (the result of b's shape)."""
    def inv(self) -> "MultilevelCirculant": ...
    def aslinearoperator(self) -> Any: ...
    @overload
    def __matmul__(self, other: "MultilevelCirculant", /) -> "MultilevelCirculant":  # pyright: ignore[reportOverlappingOverload]
        """op @ other: the product operator (same levels and factors)."""
    @overload
    def __matmul__(self, other: ArrayLike, /) -> PArray: ...
    def __rmatmul__(self, other: ArrayLike, /) -> PArray: ...
    def __add__(self, other: "MultilevelCirculant", /) -> "MultilevelCirculant": ...
    def __radd__(self, other: "MultilevelCirculant", /) -> "MultilevelCirculant": ...
    def __sub__(self, other: "MultilevelCirculant", /) -> "MultilevelCirculant": ...
    def __rsub__(self, other: "MultilevelCirculant", /) -> "MultilevelCirculant": ...
    def __mul__(self, other: Number, /) -> "MultilevelCirculant": ...
    def __rmul__(self, other: Number, /) -> "MultilevelCirculant": ...
    def __neg__(self) -> "MultilevelCirculant": ...
    def __pow__(self, k: int, modulo: None = None, /) -> "MultilevelCirculant": ...
    def __rpow__(self, other: Any, modulo: None = None, /) -> Any: ...
    def __reduce__(self) -> tuple[Any, tuple[CArray, tuple[complex, ...]]]: ...

@final
class MultilevelToeplitz:
    """The d-level Toeplitz T[j, k] = t[k − j], t of shape (2n_1 − 1, …, 2n_d − 1) with offset
    d at index d + n − 1, multi-indices flattened in C order: ``MultilevelToeplitz(t, shape)``
    (see ``help(lambdacirc.MultilevelToeplitz)``)."""

    __array_ufunc__: None
    def __new__(cls, t: ArrayLike, shape: Sequence[int]) -> "MultilevelToeplitz": ...
    @staticmethod
    def from_symbol(f: Any, shape: Sequence[int]) -> "MultilevelToeplitz":
        """T_n(f): T[j, k] = f̂(j − k), f called once as f(theta_1, …, theta_d) on open grids."""
    @property
    def n(self) -> int: ...
    @property
    def shape(self) -> tuple[int, int]: ...
    @property
    def levels(self) -> tuple[int, ...]: ...
    @property
    def coefficients(self) -> CArray: ...
    @property
    def is_hermitian(self) -> bool: ...
    @property
    def dtype(self) -> np.dtype[Any]:
        """float64 for a real operator (``is_real``), else complex128."""
    @property
    def is_real(self) -> bool: ...
    @property
    def T(self) -> "MultilevelToeplitz": ...
    @property
    def H(self) -> "MultilevelToeplitz": ...
    def to_dense(self) -> PArray: ...
    @overload
    def __array__(self, dtype: None = None, copy: Optional[bool] = None) -> PArray: ...
    @overload
    def __array__(self, dtype: npt.DTypeLike, copy: Optional[bool] = None) -> npt.NDArray[Any]: ...
    def matvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray: ...
    def rmatvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray: ...
    def tmatvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray: ...
    def apply(
        self,
        x: ArrayLike,
        *,
        axis: int = -1,
        trans: Literal["N", "T", "H"] = "N",
        out: Optional[PArray] = None,
    ) -> PArray:
        """Along ``axis`` of x of shape (..., N), or on the grids of x of shape
        (..., n_1, ..., n_d); the result of x's shape."""
    def solve(
        self,
        b: ArrayLike,
        *,
        M: Any = None,
        preconditioner: Optional[Literal["strang", "optimal"] | MultilevelCirculant] = "strang",
        method: Literal["auto", "cg", "gmres"] = "auto",
        rtol: float = 1e-10,
        atol: float = 0.0,
        maxiter: Optional[int] = None,
        restart: int = 50,
        x0: Optional[ArrayLike] = None,
        check: bool = True,
        full_output: bool = False,
    ) -> Any: ...
    def aslinearoperator(self) -> Any: ...
    def __matmul__(self, other: ArrayLike, /) -> PArray: ...
    def __rmatmul__(self, other: ArrayLike, /) -> PArray: ...
    def __reduce__(self) -> tuple[Any, tuple[CArray, tuple[int, ...]]]: ...

@final
class Toeplitz:
    """Square Toeplitz T[j, k] = t[j - k]: ``Toeplitz(c, r=None)``, first column c, first row r
    (r[0] ignored; default conj(c)), as scipy.linalg.toeplitz (see ``help(lambdacirc.Toeplitz)``)."""

    __array_ufunc__: None
    def __new__(cls, c: ArrayLike, r: Optional[ArrayLike] = None) -> "Toeplitz": ...
    @staticmethod
    def from_symbol(f: Any, n: int, *, breakpoints: Optional[Sequence[float]] = None) -> "Toeplitz":
        """T_n(f), t_k = (1/2π)∫ f(θ) e^{-ikθ} dθ, f called a few times (level by level of
        an adaptive Romberg rule, on the new points only; kinks at 0 and ±π by the
        endpoint-corrected rule on the first two levels) on float64 arrays of θ.

        ``breakpoints``: points of (-π, π] where f is not smooth besides 0 and ±π; then
        composite Gauss–Legendre on each piece (n ≤ 4096) instead of the grid rule."""
    @property
    def n(self) -> int: ...
    @property
    def shape(self) -> tuple[int, int]: ...
    @property
    def dtype(self) -> np.dtype[Any]:
        """float64 for a real operator (``is_real``), else complex128."""
    @property
    def is_real(self) -> bool:
        """Real first column and row: products with real x (and solves of real b) are float64."""
    @property
    def first_column(self) -> CArray: ...
    @property
    def first_row(self) -> CArray: ...
    @property
    def T(self) -> "Toeplitz": ...
    @property
    def H(self) -> "Toeplitz": ...
    def to_dense(self) -> PArray:
        """The dense matrix: float64 for a real operator, else complex128."""
    @overload
    def __array__(self, dtype: None = None, copy: Optional[bool] = None) -> PArray: ...
    @overload
    def __array__(self, dtype: npt.DTypeLike, copy: Optional[bool] = None) -> npt.NDArray[Any]: ...
    def matvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray:
        """Tx for one vector of shape (N,) or (N, 1) (scipy's convention); batches raise."""
    def rmatvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray:
        """Tᴴx for one vector of shape (N,) or (N, 1)."""
    def tmatvec(self, x: ArrayLike, out: Optional[PArray] = None) -> PArray:
        """Tᵀx for one vector of shape (N,) or (N, 1)."""
    def apply(
        self,
        x: ArrayLike,
        *,
        axis: int = -1,
        trans: Literal["N", "T", "H"] = "N",
        out: Optional[PArray] = None,
    ) -> PArray:
        """T, Tᵀ or Tᴴ applied to every vector along ``axis``."""
    @overload
    def solve(
        self,
        b: ArrayLike,
        *,
        M: Any = None,
        preconditioner: Any = "strang",
        method: Literal["auto", "cg", "gmres", "triangular", "levinson"] = "auto",
        rtol: float = 1e-10,
        atol: float = 0.0,
        maxiter: Optional[int] = None,
        restart: int = 50,
        x0: Optional[ArrayLike] = None,
        check: bool = True,
        full_output: Literal[False] = False,
    ) -> PArray:
        """x with Tx = b (float64 for a real T and real b).

        Success iff the computed true residual ||b - Tx|| <= max(rtol*||b||, atol); else
        LinAlgError (check=True) or the unconverged x (check=False). maxiter: CG iterations,
        GMRES restart cycles (scipy's). M: an operator approximating T⁻¹ (scipy's);
        preconditioner: one approximating T (inverted); not both."""
    @overload
    def solve(
        self,
        b: ArrayLike,
        *,
        M: Any = None,
        preconditioner: Any = "strang",
        method: Literal["auto", "cg", "gmres", "triangular", "levinson"] = "auto",
        rtol: float = 1e-10,
        atol: float = 0.0,
        maxiter: Optional[int] = None,
        restart: int = 50,
        x0: Optional[ArrayLike] = None,
        check: bool = True,
        full_output: Literal[True],
    ) -> SolveResult:
        """As above, the result a ``lambdacirc.SolveResult``."""
    def aslinearoperator(self) -> Any:
        """A picklable scipy.sparse.linalg.LinearOperator (lambdacirc._linop.LinearOperatorAdapter)."""
    def __matmul__(self, other: ArrayLike, /) -> PArray:
        """T @ x: Tx for x of shape (N,), TX for each matrix X of x of shape (..., N, K)."""
    def __rmatmul__(self, other: ArrayLike, /) -> PArray:
        """x @ T: xᵀT for (N,), XT for (..., K, N)."""
    def __reduce__(self) -> tuple[Any, tuple[CArray, CArray]]: ...

def _precond_strang(t: Toeplitz, lam: Number = 1.0) -> LambdaCirculant: ...
def _precond_optimal(t: Toeplitz, lam: Number = 1.0) -> LambdaCirculant: ...
def _precond_superoptimal(t: Toeplitz) -> LambdaCirculant: ...
def _precond_from_symbol(f: Any, n: int, lam: Number) -> LambdaCirculant: ...
def _precond_ml_strang(t: MultilevelToeplitz, lam: Any) -> MultilevelCirculant: ...
def _precond_ml_optimal(t: MultilevelToeplitz, lam: Any) -> MultilevelCirculant: ...
def _precond_ml_from_symbol(f: Any, shape: Sequence[int], lam: Any) -> MultilevelCirculant: ...
# --- pdrust ---
@final
class _ParadiagTime:
    """The scaled time FFT of ParaDiag (private; ``lambdacirc.paradiag`` builds on it)."""

    def __new__(cls, n_t: int, alpha: Number) -> "_ParadiagTime": ...
    @property
    def n_t(self) -> int: ...
    @property
    def alpha(self) -> complex: ...
    @property
    def condition(self) -> float: ...
    def to_modes(self, r: ArrayLike) -> CArray: ...
    def from_modes(self, rhat: ArrayLike) -> CArray: ...
    def shifts(self, columns: ArrayLike) -> CArray: ...
    def __reduce__(self) -> tuple[Any, tuple[int, complex]]: ...

@final
class _ParadiagDiagonal:
    """P_α⁻¹ for diagonal spatial blocks in one pass (private; see ``lambdacirc.paradiag``)."""

    def __new__(cls, columns: ArrayLike, diagonals: ArrayLike, alpha: Number) -> "_ParadiagDiagonal": ...
    @property
    def n_t(self) -> int: ...
    @property
    def n_x(self) -> int: ...
    @property
    def alpha(self) -> complex: ...
    @property
    def condition(self) -> float: ...
    @property
    def shifts(self) -> CArray: ...
    @property
    def columns(self) -> CArray: ...
    @property
    def diagonals(self) -> CArray: ...
    def solve(self, r: ArrayLike, out: Optional[CArray] = None) -> CArray: ...
    def __reduce__(self) -> tuple[Any, tuple[CArray, CArray, complex]]: ...

def _paradiag_time_products(columns: ArrayLike, u: ArrayLike) -> CArray:
    """B_j U for each column c_j: shape (J,) + u.shape (private)."""
def _paradiag_apply_diagonal(columns: ArrayLike, diagonals: ArrayLike, u: ArrayLike) -> CArray:
    """K U = Σ_j (B_j ⊗ diag(a_j)) U, u time-major (private)."""
def _collocation_tableau(
    scheme: str, stages: int
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], int]:
    """(Q, b, c, order) of an implicit Runge–Kutta method (private)."""

@final
class _StageModes:
    """The per-mode factors of P_α⁻¹ for an s-stage all-at-once system (private; see
    ``lambdacirc.paradiag.integrate``)."""

    def __new__(
        cls, n_t: int, columns: ArrayLike, stage_matrices: ArrayLike, mass: Sequence[bool],
        alpha: Number
    ) -> "_StageModes": ...
    @property
    def n_t(self) -> int: ...
    @property
    def stages(self) -> int: ...
    @property
    def condition(self) -> float: ...
    @property
    def time_condition(self) -> float: ...
    @property
    def shifts(self) -> CArray: ...
    def to_modes(self, r: ArrayLike, n_x: int) -> CArray: ...
    def from_modes(self, y: ArrayLike, n_x: int) -> CArray: ...
    def solve_diagonal(self, r: ArrayLike, m: ArrayLike, a: ArrayLike) -> CArray: ...

@final
class _StageAllAtOnce:
    """K U for an s-stage all-at-once system with diagonal M, A (private)."""

    def __new__(
        cls, columns: ArrayLike, stage_matrices: ArrayLike, mass: Sequence[bool],
        m: ArrayLike, a: ArrayLike
    ) -> "_StageAllAtOnce": ...
    def apply(self, u: ArrayLike) -> CArray: ...
