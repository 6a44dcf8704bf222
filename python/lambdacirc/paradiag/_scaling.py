"""Exact power-of-two scaling (the rule of src/pow2.rs: v·2^e is exact unless it over- or
underflows, so a problem scaled by powers of two has the same solution, scaled back)."""

from __future__ import annotations

import math
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from ._args import _sparse
from ._types import Array, ComplexArray

def _is_multilevel(m: Any) -> bool:
    from .._core import MultilevelCirculant

    return isinstance(m, MultilevelCirculant)


def _max_part(m: Any) -> float:
    """max(|re|, |im|) over the entries of an array or a sparse matrix (0 for none); of a
    MultilevelCirculant's generator (its entries without the factors: a scale, not a bound)."""
    if _is_multilevel(m):
        m = m.generator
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
    if _is_multilevel(m):
        # Its generator scaled (the algebra's product by the power of two, exact).
        return m * math.ldexp(1.0, e)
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
