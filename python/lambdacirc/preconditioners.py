"""λ-circulant preconditioners of Toeplitz matrices (``lc.preconditioners``).

Every function returns a :class:`lambdacirc.LambdaCirculant` (row convention
``Φ[j, k] = m[(k - j) % N] * (lam if k < j else 1)``) approximating ``T[j, k] = t[j - k]``;
pass it to ``T.solve(b, preconditioner=...)``. Formulas (see docs/toeplitz.md):

* ``strang(T, lam=1)``: central diagonals copied, ``m_d = t_{-d}`` (d < N/2),
  ``t_{N-d}/lam`` (d > N/2), their mean for d = N/2.
* ``optimal(T, lam=1)``: the Frobenius-nearest λ-circulant,
  ``m_d = ((N-d) t_{-d} + d conj(lam) t_{N-d}) / ((N-d) + d |lam|^2)`` (T. Chan's for lam = 1).
* ``superoptimal(T)``: Tyrtyshnikov's circulant minimising ``||I - C^{-1} T||_F``
  (O(N log N): from T. Chan's circulants of T and of T Tᴴ, the latter by FFT correlations
  of T's coefficients).
* ``from_symbol(f, n, lam)``: eigenvalues ``f(θ_l)`` on the λ-grid
  ``θ_l = (2πl - arg lam)/n`` (in [-π, π)), |lam| = 1; lam = -1 avoids θ = 0.

A :class:`lambdacirc.MultilevelToeplitz` gets the multilevel λ-circulant of the same rule on
every level (a :class:`lambdacirc.MultilevelCirculant`; ``lam`` one number for every level
or a sequence of d): ``strang``/``optimal`` level by level (docs/multilevel.md), and
``from_symbol(f, shape, lam)`` for a tuple ``shape``: eigenvalues ``f(θ_1, …, θ_d)`` on the
levels' λ-grids, f called once with level l's angles along axis l (open grids).

A singular result raises ``numpy.linalg.LinAlgError``. ``strang`` and ``optimal`` are accurate
for any finite lam (T is scaled by a power of two, t/lam is divided without forming |lam|²,
and optimal's |lam|² is scaled by 4^-k); an entry that overflows raises ValueError naming lam.
"""

from __future__ import annotations

from typing import Any, Sequence, Union, cast

from . import _core
from ._core import LambdaCirculant, MultilevelToeplitz, Toeplitz

__all__ = ["from_symbol", "optimal", "strang", "superoptimal"]


def strang(T: Any, lam: Any = 1.0) -> Any:
    """The Strang-type λ-circulant of ``T`` (lam ≠ 0); level-wise for a MultilevelToeplitz.

    T's central diagonals copied: ``m_d = t_{-d}`` for d < N/2, ``t_{N-d}/lam`` for d > N/2,
    their mean for d = N/2.

    Parameters
    ----------
    T : Toeplitz or MultilevelToeplitz
        The matrix to precondition.
    lam : complex or sequence of complex
        λ ≠ 0 (for a MultilevelToeplitz one number for every level, or one per level).

    Returns
    -------
    LambdaCirculant or MultilevelCirculant
        For ``M=`` of :meth:`lambdacirc.Toeplitz.solve`.
    """
    if isinstance(T, MultilevelToeplitz):
        return _core._precond_ml_strang(T, lam)
    return _core._precond_strang(T, lam)


def optimal(T: Any, lam: Any = 1.0) -> Any:
    """The Frobenius-optimal λ-circulant of ``T`` (T. Chan's circulant for lam = 1);
    level-wise for a MultilevelToeplitz.

    The λ-circulant nearest T in the Frobenius norm:
    ``m_d = ((N-d) t_{-d} + d conj(lam) t_{N-d}) / ((N-d) + d |lam|^2)``.

    Parameters
    ----------
    T : Toeplitz or MultilevelToeplitz
        The matrix to precondition.
    lam : complex or sequence of complex
        λ, any finite value (for a MultilevelToeplitz one number or one per level).

    Returns
    -------
    LambdaCirculant or MultilevelCirculant
        For ``M=`` of :meth:`lambdacirc.Toeplitz.solve`.
    """
    if isinstance(T, MultilevelToeplitz):
        return _core._precond_ml_optimal(T, lam)
    return _core._precond_optimal(T, lam)


def superoptimal(T: Toeplitz) -> LambdaCirculant:
    """Tyrtyshnikov's superoptimal circulant of ``T`` (O(N log N), any N).

    The circulant C minimising ``||I - C^{-1} T||_F``, from T. Chan's circulants of T and of
    T Tᴴ (the latter from T's split into a circulant and a skew-circulant part, by FFTs of
    length N).

    Parameters
    ----------
    T : Toeplitz
        The matrix to precondition.

    Returns
    -------
    LambdaCirculant
        A circulant (λ = 1), for ``M=`` of :meth:`lambdacirc.Toeplitz.solve`.
    """
    return _core._precond_superoptimal(T)


def from_symbol(f: Any, n: Union[int, Sequence[int]], lam: Any) -> Any:
    """The λ-circulant whose eigenvalues are ``f`` on the λ-grid (``f`` called once on a
    float64 array of the n angles, returning n values); for a sequence ``n`` = (n_1, …, n_d)
    the MultilevelCirculant with eigenvalues ``f(θ_1, …, θ_d)`` on the levels' λ-grids.

    The λ-grid is ``θ_l = (2πl - arg lam)/n`` in [-π, π), l = 0…n−1, in the order of
    :meth:`lambdacirc.LambdaCirculant.eigenvalues`; lam = -1 avoids θ = 0 (where a symbol
    of an ill-conditioned T typically vanishes).

    Parameters
    ----------
    f : callable
        The symbol: ``f(theta)`` for one level; ``f(theta_1, …, theta_d)`` with level l's
        angles along axis l (open grids) for several.
    n : int or sequence of int
        The size n, or the levels' sizes (n_1, …, n_d).
    lam : complex or sequence of complex
        λ with |lam| = 1 (one number for every level, or one per level).

    Returns
    -------
    LambdaCirculant or MultilevelCirculant
    """
    if hasattr(n, "__len__"):
        return _core._precond_ml_from_symbol(f, cast(Sequence[int], n), lam)
    return _core._precond_from_symbol(f, n, lam)
