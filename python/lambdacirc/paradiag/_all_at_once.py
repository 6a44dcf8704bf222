"""The all-at-once operator K = Σ_j B_j ⊗ A_j: its products, in the core where it can, and
their overflow rule."""

from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

from .. import _core
from ._args import _aligned, _apply_along, _as_columns, _as_rhs, _Spatial
from ._scaling import _exponent, _ldexp, _scaled_terms
from ._types import Array, ComplexArray, Matrix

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

    @property
    def is_real(self) -> bool:
        """``real``, by the name ``LambdaCirculant`` and ``Toeplitz`` give it (the
        LinearOperator adapter reads it)."""
        return self.real

    def apply(self, x: npt.ArrayLike, *, axis: int = 0, trans: str = "N") -> Array:
        """K applied to every flat time-major vector (length N_t·N_x) along ``axis`` of x
        (default: the columns of (N_t·N_x, K)); ``trans`` "N" only (Kᵀ is not provided)."""
        return _apply_along(self.matvec, x, axis, trans, self.shape[0], "K")

    def aslinearoperator(self) -> Any:
        """K as a ``scipy.sparse.linalg.LinearOperator`` on flat time-major vectors (a
        ``lambdacirc._linop.LinearOperatorAdapter``, float64 when ``real``); picklable."""
        from .._linop import LinearOperatorAdapter

        return LinearOperatorAdapter(self)

    def __reduce__(self) -> Tuple[Any, ...]:
        return (AllAtOnce, (list(self._columns), self._spatial.original))

    def __repr__(self) -> str:
        return (f"<AllAtOnce N_t={self.n_t} N_x={self.n_x} J={self._columns.shape[0]} "
                f"path={self._spatial.kind!r}>")
