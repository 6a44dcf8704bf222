"""The arguments of ``lambdacirc.paradiag``, checked and converted: α, the first columns c_j,
the spatial operators A_j (classified by path) and the right-hand sides."""

from __future__ import annotations

import math
import numbers
from typing import Any, Callable, List, Optional, Tuple, cast

import numpy as np

from ._types import Array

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
    arrays and diagonals), "sparse" (any scipy.sparse; the others converted to sparse) or
    "multilevel" (all MultilevelCirculant of the same levels and factors)."""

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
        from .._core import MultilevelCirculant

        for j, m in enumerate(matrices):
            if isinstance(m, MultilevelCirculant):
                # A periodic space: all A_j must share the levels and factors (one V).
                first = matrices[0]
                if not (isinstance(first, MultilevelCirculant) and m.levels == first.levels
                        and m.lams == first.lams):
                    raise ValueError(
                        f"matrices[{j}] is a MultilevelCirculant: every A_j must then be a "
                        "MultilevelCirculant of the same levels and factors (one "
                        "diagonalisation for all)")
                kinds.append("multilevel")
                size = m.n
            elif sp.issparse(m):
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
        if "multilevel" in kinds:
            if not all(k == "multilevel" for k in kinds):
                raise ValueError("matrices mixes MultilevelCirculant with other operators: give "
                                 "every A_j as a MultilevelCirculant of the same levels, or none")
            self.kind = "multilevel"
        elif all(k == "diagonal" for k in kinds):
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
    if hasattr(m, "is_real") and hasattr(m, "levels"):  # a MultilevelCirculant
        return bool(m.is_real)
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


def _check_out(out: Any, shape: Tuple[int, ...], dtype: Any, r: Array) -> Array:
    """``out`` checked as the result array of P_α⁻¹ (the dtype and shape of the result,
    C-contiguous, aligned, writeable, not overlapping R): TypeError for a non-array or another
    dtype, ValueError for the rest, before any work."""
    dt = np.dtype(dtype)
    if not isinstance(out, np.ndarray) or out.dtype != dt:
        got = (f"dtype {out.dtype}" if isinstance(out, np.ndarray) else type(out).__name__)
        raise TypeError(f"out must be a numpy array of dtype {dt} and shape {shape} (the "
                        f"result's), got {got}")
    if out.shape != shape:
        raise ValueError(f"out has shape {out.shape}, but the result has shape {shape}")
    if not out.flags.c_contiguous:
        raise ValueError(f"out must be C-contiguous, got an array of shape {out.shape} with "
                         f"strides {out.strides}")
    if not out.flags.aligned:
        raise ValueError(f"out must be aligned for {dt}; pass an array numpy allocated, e.g. "
                         "np.empty_like(r)")
    if not out.flags.writeable:
        raise ValueError("out must be writeable")
    if np.may_share_memory(out, r):
        raise ValueError("out shares memory with the input R")
    return out


def _aligned(a: Array, dtype: Any = None) -> Array:
    # Dask's zero-copy deserialisation can give misaligned buffers, which the core refuses.
    return np.require(a, dtype=dtype, requirements=["C", "A"])


def _apply_along(fn: Callable[[Array], Array], x: Any, axis: int, trans: str, n: int,
                 what: str) -> Array:
    """``fn`` (a map of flat vectors of length ``n``) applied to every vector along ``axis``
    of x, the results in their places: the ``apply`` of K and P_α⁻¹, which the LinearOperator
    adapter calls. ``trans`` must be "N"."""
    if trans != "N":
        raise ValueError(f"trans must be 'N' ({what} only; its transpose and adjoint are not "
                         f"provided), got {trans!r}")
    a = np.asarray(x)
    if a.ndim == 0:
        raise ValueError(f"x must have at least one dimension of length {n}, got a scalar")
    v = np.moveaxis(a, axis, -1)
    if v.shape[-1] != n:
        raise ValueError(f"x has length {v.shape[-1]} along axis {axis}, expected N_t·N_x = {n}")
    rows = v.reshape(-1, n)
    if rows.shape[0] == 0:
        return np.moveaxis(np.empty(v.shape, dtype=np.result_type(v.dtype, np.float64)), -1,
                           axis)
    out = np.stack([fn(np.ascontiguousarray(r)) for r in rows])
    return np.moveaxis(out.reshape(v.shape), -1, axis)
