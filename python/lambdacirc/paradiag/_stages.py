"""The all-at-once operator and the ParaDiag preconditioner of an s-stage method in the
three-factor form K = Σ_j B_j ⊗ S_j ⊗ A_j with A_j ∈ {M, A} (docs/paradiag.md, "Several
stages per step"). Arrays have the stage layout (N_t, s, N_x), flat index n·s·N_x + i·N_x + x.

Both take the terms as ``StageTerms`` (time columns, stage matrices, and which spatial
matrix each term carries) and the spatial pair (M, A), so that a caller may pass any A — a
Jacobian in a Newton step, say — with the same terms."""

from __future__ import annotations

import concurrent.futures as cf
from dataclasses import dataclass
from typing import Any, Optional, Tuple

import numpy as np

from .. import _core
from ._all_at_once import _apply_spatial
from ._args import _aligned, _Spatial
from ._distribute import ModeSolves, _Plan
from ._factors import FACTORS
from ._types import Array, ComplexArray, Solver


@dataclass(frozen=True)
class StageTerms:
    """K = Σ_j B_j ⊗ S_j ⊗ A_j: ``columns`` (J, N_t) the first columns c_j of the
    lower-triangular Toeplitz B_j, ``stages`` (J, s, s) the S_j, ``mass`` (J,) whether A_j is
    M (else A)."""

    columns: Array
    stages: Array
    mass: Tuple[bool, ...]

    @property
    def n_t(self) -> int:
        """N_t."""
        return int(self.columns.shape[1])

    @property
    def s(self) -> int:
        """The number of stages s."""
        return int(self.stages.shape[1])


def spatial_pair(M: Any, A: Any) -> _Spatial:
    """(M, A) checked and converted to one path (diagonal, dense or sparse); M None is the
    identity of A's kind."""
    if M is None:
        sp = _Spatial([A], 1)
        n = sp.n_x
        if sp.kind == "diagonal":
            M = np.ones(n)
        elif sp.kind == "dense":
            M = np.eye(n)
        else:
            import scipy.sparse as sps

            M = sps.identity(n, format="csc")
    return _Spatial([M, A], 2)


class StageAllAtOnce:
    """K U for U of shape (N_t, s, N_x): in the core for diagonal M, A (``_StageAllAtOnce``),
    otherwise the time products B_j U in the core, the s×s mixes and the spatial products
    here."""

    def __init__(self, terms: StageTerms, spatial: _Spatial) -> None:
        self.terms, self.spatial = terms, spatial
        self.n_t, self.s, self.n_x = terms.n_t, terms.s, spatial.n_x
        self.real = terms.columns.dtype.kind != "c" and spatial.real
        self._core: Any = None
        if spatial.kind == "diagonal":
            m, a = spatial.mats
            self._core = _core._StageAllAtOnce(terms.columns, terms.stages, list(terms.mass),
                                               m, a)

    @property
    def shape(self) -> Tuple[int, int]:
        """(N_t·s·N_x, N_t·s·N_x)."""
        n = self.n_t * self.s * self.n_x
        return (n, n)

    def matvec(self, u: Array) -> Array:
        """K u for u of shape (N_t, s, N_x) or flat; the same shape back (float64 for real
        data)."""
        uu = np.asarray(u)
        shape = uu.shape
        grid = uu.reshape(self.n_t, self.s, self.n_x)
        if self._core is not None:
            y = np.asarray(self._core.apply(_aligned(grid, np.complex128)))
        else:
            width = self.s * self.n_x
            bu = np.asarray(_core._paradiag_time_products(
                self.terms.columns, _aligned(grid.reshape(self.n_t, width))))
            y = np.zeros((self.n_t, self.s, self.n_x), dtype=np.complex128)
            m, a = self.spatial.mats
            for bj, sj, is_mass in zip(bu, self.terms.stages, self.terms.mass):
                mixed = np.einsum("il,nlx->nix", sj, bj.reshape(self.n_t, self.s, self.n_x))
                rows = _apply_spatial(m if is_mass else a, mixed.reshape(-1, self.n_x))
                y += rows.reshape(self.n_t, self.s, self.n_x)
        out: Array = np.ascontiguousarray(y.real) if self.real and uu.dtype.kind != "c" else y
        return out.reshape(shape)

    def aslinearoperator(self) -> Any:
        """K as a scipy LinearOperator on flat vectors."""
        from scipy.sparse.linalg import LinearOperator

        return LinearOperator(self.shape, matvec=lambda v: self.matvec(np.asarray(v).ravel()),
                              dtype=np.float64 if self.real else np.complex128)


class StagePreconditioner:
    """P_α⁻¹ of the stage system (E's α-circulant completion): the time transform and the
    s×s mixes of ``_core._StageModes`` around the N_t·s shifted solves M + λ_{k,i}A. With
    diagonal M, A (and no ``solver``) the whole P_α⁻¹ runs in the core; otherwise the shifted
    systems are factorised once by the path's class of :mod:`._factors` (splu, lu_factor, or
    ``solver(c, rhs)`` with c = (1, λ_{k,i}) solving (c_0·M + c_1·A) y = rhs), on
    ``executor`` in chunks as :class:`Preconditioner` does."""

    def __init__(self, terms: StageTerms, spatial: _Spatial, alpha: complex, *,
                 solver: Optional[Solver] = None, executor: Optional[cf.Executor] = None,
                 chunksize: Optional[int] = None) -> None:
        self.n_t, self.s, self.n_x = terms.n_t, terms.s, spatial.n_x
        self.alpha = alpha
        self.real = terms.columns.dtype.kind != "c" and spatial.real and alpha.imag == 0
        self._modes = _core._StageModes(self.n_t, terms.columns, terms.stages,
                                        list(terms.mass), alpha)
        self.kind = "solver" if solver is not None else spatial.kind
        self._diagonal: Optional[Tuple[Array, Array]] = None
        self._solves: Optional[ModeSolves] = None
        if self.kind == "diagonal":
            m, a = spatial.mats
            self._diagonal = (m, a)
            return
        lam = np.asarray(self._modes.shifts).ravel()
        coeffs = np.stack([np.ones_like(lam), lam], axis=1)
        rows = np.arange(lam.shape[0])
        # No conjugate pairing: the eigenvalue order of the two modes of a pair may differ.
        self._solves = ModeSolves(_Plan(FACTORS[self.kind], tuple(spatial.mats), solver),
                                  coeffs, rows, np.full(rows.shape[0], -1), executor, chunksize)

    @property
    def shifts(self) -> ComplexArray:
        """λ_{k,i}, shape (N_t, s): the shifted systems M + λ_{k,i}A."""
        return np.asarray(self._modes.shifts)

    @property
    def condition(self) -> float:
        """max_k cond₁(W_k) (the rounding amplification of the stage mixes)."""
        return float(self._modes.condition)

    @property
    def shape(self) -> Tuple[int, int]:
        """(N_t·s·N_x, N_t·s·N_x)."""
        n = self.n_t * self.s * self.n_x
        return (n, n)

    def solve(self, r: Array) -> Array:
        """P_α⁻¹ r for r of shape (N_t, s, N_x) or flat; the same shape back (float64 by the
        real rule)."""
        rr = np.asarray(r)
        shape = rr.shape
        grid = _aligned(rr.reshape(self.n_t, self.s, self.n_x), np.complex128)
        if self._diagonal is not None:
            y = np.asarray(self._modes.solve_diagonal(grid, *self._diagonal))
        else:
            assert self._solves is not None
            z = np.asarray(self._modes.to_modes(grid, self.n_x))
            w = self._solves.run(z.reshape(self.n_t * self.s, self.n_x), label="stage systems")
            assert w is not None
            y = np.asarray(self._modes.from_modes(w.reshape(z.shape), self.n_x))
        out: Array = np.ascontiguousarray(y.real) if self.real and rr.dtype.kind != "c" else y
        return out.reshape(shape)

    def aslinearoperator(self) -> Any:
        """P_α⁻¹ as a scipy LinearOperator on flat vectors (the ``M=`` of gmres)."""
        from scipy.sparse.linalg import LinearOperator

        return LinearOperator(self.shape, matvec=lambda v: self.solve(np.asarray(v).ravel()),
                              dtype=np.float64 if self.real else np.complex128)
