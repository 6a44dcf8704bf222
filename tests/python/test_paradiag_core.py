"""The private ParaDiag bindings of ``lambdacirc._core`` against numpy: the scaled
time FFT, the one-pass P_α⁻¹ for diagonal spatial blocks, B_j U and K U, pickling and errors.

Reference: Γ = diag(α^{n/N_t}) (principal root), d = fft(Γ c_j) along time, and
P_α⁻¹R = Γ⁻¹·ifft(fft(Γ·R, axis=0) / den, axis=0) with den = d @ diagonals; tolerances are
a few ε·log₂N_t relative to the data times cond(V) = max(|α|, 1/|α|)^{(N_t−1)/N_t}.
"""

import pickle

import numpy as np
import pytest

from lambdacirc import _core

EPS = np.finfo(float).eps


def gamma(alpha, nt):
    n = np.arange(nt)
    return np.exp(n / nt * (np.log(abs(alpha)) + 1j * np.angle(alpha)))


def heat(nt, nx, dt=0.1):
    c0 = np.zeros(nt)
    c0[0] = 1.0
    c1 = np.zeros(nt)
    if nt > 1:
        c1[1] = -1.0
    lam = 4.0 * np.arange(1, nx + 1) / (nx + 1)
    return np.array([c0, c1]), np.array([1.0 + dt * lam, np.ones(nx)])


def reference_solve(cols, diags, alpha, r):
    nt = cols.shape[1]
    g = gamma(alpha, nt)
    d = np.fft.fft(g[:, None] * cols.T, axis=0)
    den = d @ diags
    return np.fft.ifft(np.fft.fft(g[:, None] * r, axis=0) / den, axis=0) / g[:, None], d


def lower_toeplitz(c):
    n = len(c)
    return np.array([[c[i - j] if i >= j else 0.0 for j in range(n)] for i in range(n)])


@pytest.mark.parametrize("nt", [1, 2, 3, 7, 16, 17, 64])
@pytest.mark.parametrize("alpha", [0.1, -0.3, 0.5j, 0.2 - 0.1j, 1e-8, 1.0])
def test_solve_matches_the_numpy_three_liner(nt, alpha):
    rng = np.random.default_rng(nt)
    nx = 37
    cols, diags = heat(nt, nx)
    r = rng.standard_normal((nt, nx)) + 1j * rng.standard_normal((nt, nx))
    want, d = reference_solve(cols, diags, alpha, r)
    p = _core._ParadiagDiagonal(cols, diags, alpha)
    cond = max(abs(alpha), 1 / abs(alpha)) ** ((nt - 1) / nt)
    tol = 16 * EPS * (1 + np.log2(nt)) * cond * 10  # both sides round; den ≥ 0.1-ish
    got = p.solve(r)
    assert got.shape == (nt, nx) and got.dtype == np.complex128
    assert np.linalg.norm(got - want) <= tol * np.linalg.norm(want)
    assert np.array_equal(p.solve(r.ravel()), got.ravel())
    np.testing.assert_allclose(p.shifts, d, rtol=0, atol=8 * EPS * (1 + np.log2(nt)) * abs(d).max())
    assert p.shifts.shape == (nt, 2)
    # Real input is converted; any layout is read.
    assert np.allclose(p.solve(r.real), reference_solve(cols, diags, alpha, r.real)[0], atol=tol * 10)
    assert np.array_equal(p.solve(np.asfortranarray(r)), got)


def test_time_transform():
    rng = np.random.default_rng(1)
    nt, nx, alpha = 12, 5, -0.05 + 0.02j
    t = _core._ParadiagTime(nt, alpha)
    assert (t.n_t, t.alpha) == (nt, alpha)
    assert t.condition == pytest.approx(abs(alpha) ** (-(nt - 1) / nt))
    r = rng.standard_normal((nt, nx)) + 1j * rng.standard_normal((nt, nx))
    g = gamma(alpha, nt)
    m = t.to_modes(r)
    np.testing.assert_allclose(m, np.fft.fft(g[:, None] * r, axis=0), atol=1e-13)
    np.testing.assert_allclose(t.from_modes(m), r, atol=1e-13 * t.condition)
    np.testing.assert_allclose(t.from_modes(r[:, 1]), np.fft.ifft(r[:, 1]) / g, atol=1e-13 * t.condition)
    cols = rng.standard_normal((3, nt))
    np.testing.assert_allclose(t.shifts(cols), np.fft.fft(g[:, None] * cols.T, axis=0), atol=1e-14)
    t2 = pickle.loads(pickle.dumps(t))
    assert (t2.n_t, t2.alpha) == (nt, alpha)
    assert np.array_equal(t2.to_modes(r), m)


def test_products():
    rng = np.random.default_rng(2)
    nt, nx = 9, 6
    cols = rng.standard_normal((3, nt)) + 1j * rng.standard_normal((3, nt))
    diags = rng.standard_normal((3, nx))
    u = rng.standard_normal((nt, nx))
    bs = [lower_toeplitz(c) for c in cols]
    tp = _core._paradiag_time_products(cols, u)
    assert tp.shape == (3, nt, nx)
    for j in range(3):
        np.testing.assert_allclose(tp[j], bs[j] @ u, atol=1e-13)
    assert _core._paradiag_time_products(cols, u[:, 0]).shape == (3, nt)
    k = sum(np.kron(b, np.diag(a)) for b, a in zip(bs, diags))
    ku = _core._paradiag_apply_diagonal(cols, diags, u)
    np.testing.assert_allclose(ku, (k @ u.ravel()).reshape(nt, nx), atol=1e-13)
    np.testing.assert_allclose(_core._paradiag_apply_diagonal(cols, diags, u.ravel()), ku.ravel(), atol=0)


def test_pickle_and_large_parallel_solve():
    rng = np.random.default_rng(3)
    nt, nx, alpha = 64, 3000, 0.01
    cols, diags = heat(nt, nx)
    p = _core._ParadiagDiagonal(cols, diags, alpha)
    q = pickle.loads(pickle.dumps(p))
    r = rng.standard_normal((nt, nx)) + 1j * rng.standard_normal((nt, nx))
    assert np.array_equal(q.solve(r), p.solve(r))
    assert (q.n_t, q.n_x, q.alpha) == (nt, nx, alpha)
    np.testing.assert_array_equal(q.columns, cols)
    np.testing.assert_array_equal(q.diagonals, diags)
    want, _ = reference_solve(cols, diags, alpha, r)
    assert np.linalg.norm(p.solve(r) - want) <= 1e-12 * np.linalg.norm(want)


def test_errors():
    cols, diags = heat(4, 3)
    with pytest.raises(ValueError, match="alpha = 0"):
        _core._ParadiagDiagonal(cols, diags, 0)
    with pytest.raises(ValueError, match="not finite"):
        _core._ParadiagTime(4, complex("nan"))
    with pytest.raises(TypeError, match="alpha must be a number"):
        _core._ParadiagTime(4, None)
    with pytest.raises(ValueError, match="2 columns but 1 diagonals"):
        _core._ParadiagDiagonal(cols, diags[:1], 0.1)
    with pytest.raises(ValueError, match="2-D"):
        _core._ParadiagDiagonal(cols[0], diags, 0.1)
    p = _core._ParadiagDiagonal(cols, diags, 0.1)
    with pytest.raises(ValueError, match=r"shape \(N_t, N_x\) = \(4, 3\)"):
        p.solve(np.ones((4, 2)))
    with pytest.raises(ValueError, match="non-finite"):
        p.solve(np.full((4, 3), np.inf))
    # α = 1 and A_0 = I, A_1 = −I: mode 0 of the shifted systems is 1 − 1 = 0.
    with pytest.raises(np.linalg.LinAlgError, match=r"time mode k = 0 is singular at spatial index i = 0"):
        _core._ParadiagDiagonal(cols, np.ones((2, 3)), 1.0)
    with pytest.raises(MemoryError):
        _core._ParadiagTime(1 << 58, 0.1)


def test_solve_into_out_is_the_allocating_solve_bit_for_bit():
    rng = np.random.default_rng(3)
    nt, nx = 64, 600  # 38 400 points: the parallel tiled path
    cols, diags = heat(nt, nx)
    p = _core._ParadiagDiagonal(cols, diags, 1e-4)
    r = rng.standard_normal((nt, nx)) + 1j * rng.standard_normal((nt, nx))
    want = p.solve(r)
    out = np.full((nt, nx), np.nan + 0j)
    got = p.solve(r, out=out)
    assert got is out and np.array_equal(out, want)
    # Reused: every entry is overwritten again, whatever out held.
    out[...] = 7.0
    assert np.array_equal(p.solve(r, out), want)
    flat = np.empty(nt * nx, dtype=np.complex128)
    assert np.array_equal(p.solve(r.ravel(), out=flat), want.ravel())
    assert p.solve(r, out=None).shape == (nt, nx)


def test_solve_out_errors():
    nt, nx = 8, 5
    cols, diags = heat(nt, nx)
    p = _core._ParadiagDiagonal(cols, diags, 0.1)
    r = np.ones((nt, nx), dtype=np.complex128)
    cases = [
        (TypeError, "complex128", [[0j] * nx] * nt),  # not an array
        (TypeError, "complex128", np.empty((nt, nx))),  # float64
        (TypeError, "complex128", np.empty((nt, nx), dtype=np.complex64)),
        (ValueError, "shape", np.empty((nt, nx + 1), dtype=np.complex128)),
        (ValueError, "shape", np.empty(nt * nx, dtype=np.complex128)),  # r is 2-D
        (ValueError, "C-contiguous", np.empty((nx, nt), dtype=np.complex128).T),
        (ValueError, "C-contiguous", np.empty((nt, 2 * nx), dtype=np.complex128)[:, ::2]),
        (ValueError, "shares memory", r),
    ]
    ro = np.empty((nt, nx), dtype=np.complex128)
    ro.flags.writeable = False
    cases.append((ValueError, "writeable", ro))
    raw = np.zeros(16 * nt * nx + 4, dtype=np.uint8)
    cases.append((ValueError, "aligned", raw[4:].view(np.complex128).reshape(nt, nx)))
    for err, words, out in cases:
        with pytest.raises(err, match=words):
            p.solve(r, out=out)
