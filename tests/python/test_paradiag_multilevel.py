"""lc.paradiag.Preconditioner with the spatial operators given as MultilevelCirculant (a
periodic space, every A_j diagonalised by the same multilevel FFT): P_α⁻¹ against the dense
inverse of Σ_j C_j(α) ⊗ A_j built from the definitions."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import lambdacirc as lc

pd = lc.paradiag


def circulant(c, alpha):
    """The α-circulant of first column c, α above the diagonal (the package's time convention)."""
    n = len(c)
    j, k = np.indices((n, n))
    return np.asarray(c)[(j - k) % n] * np.where(j < k, alpha, 1)


def problem(levels, lams, cplx):
    """Backward Euler for u' = −A u on a periodic grid: c_0 = (1, −1, 0, …)/dt with A_0 = I,
    c_1 = (1, 0, …) with A_1 the 5-point Laplacian as a multilevel λ-circulant."""
    n_t, dt = 6, 0.1
    c0 = np.zeros(n_t)
    c0[0], c0[1] = 1 / dt, -1 / dt
    c1 = np.zeros(n_t)
    c1[0] = 1.0
    delta = np.zeros(levels)
    delta[(0,) * len(levels)] = 1.0
    m = np.zeros(levels, complex if cplx else float)
    m[(0,) * len(levels)] = 4.0 + (0.5j if cplx else 0)
    for l in range(len(levels)):
        for s in (1, -1):
            i = [0] * len(levels)
            i[l] = s % levels[l]
            m[tuple(i)] += -1.0
    return [c0, c1], [lc.MultilevelCirculant(delta, lams), lc.MultilevelCirculant(m, lams)]


@pytest.mark.parametrize("levels,lams", [((3, 4), (1.0, 1.0)), ((5, 3), (-1.0, 1j)), ((2, 3, 4), (1.0, -1.0, 1.0))])
@pytest.mark.parametrize("alpha", [0.3, 1e-3, 0.1 + 0.4j])
@pytest.mark.parametrize("cplx", [False, True])
def test_solve_is_the_dense_inverse(levels, lams, alpha, cplx):
    cols, mats = problem(levels, lams, cplx)
    pc = pd.Preconditioner(cols, mats, alpha)
    assert pc.kind == "multilevel"
    n_x = int(np.prod(levels))
    P = sum(np.kron(circulant(c, alpha), a.to_dense()) for c, a in zip(cols, mats))
    rng = np.random.default_rng(2)
    r = rng.standard_normal((6, n_x))
    x = pc.solve(r)
    want = np.linalg.solve(P, r.ravel()).reshape(6, n_x)
    # 1e-12·max(1, 1/|α|) relative: the time transform's cond(V) and the spatial solves'
    # certified backward error, as the other spatial paths (test_paradiag.tol).
    assert np.abs(x - want).max() <= 1e-12 * max(1, 1 / abs(alpha)) * np.abs(want).max()
    # The dense path gives the same.
    ref = pd.Preconditioner(cols, [a.to_dense() for a in mats], alpha).solve(r)
    assert np.abs(x - ref).max() <= 1e-12 * max(1, 1 / abs(alpha)) * np.abs(want).max()
    # Pickled, it is rebuilt and solves the same.
    again = pickle.loads(pickle.dumps(pc))
    np.testing.assert_array_equal(again.solve(r), x)


def test_errors():
    cols, mats = problem((3, 4), (1.0, 1.0), False)
    with pytest.raises(ValueError, match="MultilevelCirculant of the same levels"):
        pd.Preconditioner(cols, [mats[0], lc.MultilevelCirculant(np.ones((4, 3)), (1, 1))], 0.3)
    with pytest.raises(ValueError, match="same levels and factors"):
        pd.Preconditioner(cols, [mats[0], lc.MultilevelCirculant(np.ones((3, 4)), (1, -1))], 0.3)
    with pytest.raises(ValueError, match="mixes|MultilevelCirculant"):
        pd.Preconditioner(cols, [np.eye(12), mats[1]], 0.3)
    # A singular shifted system is reported with its time mode: A_1 = Laplacian (singular
    # at the zero mode) and c_0 = 0, so every S_k = d_k·A_1 is singular.
    lap = lc.MultilevelCirculant(np.array([[4.0, -1, 0, -1], [-1, 0, 0, 0], [-1, 0, 0, 0]]), (1, 1))
    with pytest.raises(np.linalg.LinAlgError, match="time mode"):
        pd.Preconditioner([np.zeros(6), cols[1]], [mats[0], lap], 0.3)


@pytest.mark.parametrize("scale", [1.0, 2.0**-600, 2.0**500])
def test_paradiag_solve_with_a_periodic_space(scale):
    # lc.paradiag.solve (GMRES with P_α⁻¹) on K U = F with MultilevelCirculant A_j, F = K U
    # for a known U, the A_j scaled by 2^±: the true residual meets rtol and U is recovered
    # (K's condition here is below 100, so 1e-8 relative).
    cols, mats = problem((3, 4), (1.0, -1.0), False)
    mats = [m * scale for m in mats]
    K = pd.AllAtOnce(cols, mats)
    Kd = pd.AllAtOnce(cols, [m.to_dense() for m in mats])
    U = np.random.default_rng(0).standard_normal((6, 12))
    F = Kd @ U
    assert np.abs(K @ U - F).max() <= 1e-13 * np.abs(F).max()
    r = pd.solve(cols, mats, F, alpha=0.1)
    assert r.converged
    assert np.linalg.norm(F - Kd @ r.U) <= 1e-10 * np.linalg.norm(F) * 1.01
    assert np.abs(r.U - U).max() <= 1e-8
