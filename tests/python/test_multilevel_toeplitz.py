"""lc.MultilevelToeplitz, its symbols and preconditioners, and lc.MultilevelCirculant.apply
on grid-shaped X, against dense references built from the definitions (numpy, mpmath)."""

from __future__ import annotations

import pickle

import mpmath
import numpy as np
import pytest

import lambdacirc as lc
from reference import dense_pcg
from test_multilevel import dense as circulant_dense

RNG = np.random.default_rng(7)


def toeplitz_dense(t: np.ndarray, shape) -> np.ndarray:
    """T[j, k] = t[k − j] (offset d at index d + n − 1), C order, from the definition."""
    idx = np.array(list(np.ndindex(*shape)))
    off = idx[None, :, :] - idx[:, None, :] + (np.array(shape) - 1)
    return t[tuple(off[..., l] for l in range(len(shape)))]


def coeffs(shape, real=False):
    cs = tuple(2 * n - 1 for n in shape)
    t = RNG.standard_normal(cs)
    return t if real else t + 1j * RNG.standard_normal(cs)


def normwise(y, want, a, x) -> float:
    return np.linalg.norm(y - want) / (np.linalg.norm(a, 2) * np.linalg.norm(x))


# Odd and non-7-smooth levels (11, 13), 2 and 3 levels.
SHAPES = [(3, 5), (11, 4), (2, 3, 13), (13, 1, 3)]


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("real", [False, True])
def test_products_transposes_adjoints(shape, real):
    # Tolerance 1e-13 normwise: the padded FFT pair's rounding, a few ε·log₂N.
    t = coeffs(shape, real)
    T = lc.MultilevelToeplitz(t, shape)
    D = toeplitz_dense(t, shape)
    n = D.shape[0]
    x = RNG.standard_normal(n) + 1j * RNG.standard_normal(n)
    X = RNG.standard_normal((n, 3))
    assert normwise(T @ x, D @ x, D, x) <= 1e-13
    assert normwise(T @ X, D @ X, D, X) <= 1e-13
    assert normwise(x @ T, x @ D, D, x) <= 1e-13
    assert normwise(T.T @ x, D.T @ x, D, x) <= 1e-13
    assert normwise(T.H @ x, D.conj().T @ x, D, x) <= 1e-13
    assert normwise(T.apply(x, trans="T"), D.T @ x, D, x) <= 1e-13
    assert normwise(T.apply(x, trans="H"), D.conj().T @ x, D, x) <= 1e-13
    assert normwise(T.rmatvec(x), D.conj().T @ x, D, x) <= 1e-13
    np.testing.assert_array_equal(T.to_dense(), D.real if real else D)
    # apply on grid-shaped X (batched over a leading axis): the flat product reshaped.
    G = RNG.standard_normal((2,) + tuple(shape))
    Y = T.apply(G)
    assert Y.shape == G.shape
    want = (D @ G.reshape(2, n).T).T.reshape(G.shape)
    assert normwise(Y, want, D, G) <= 1e-13
    assert T.is_real == real and T.dtype == (np.float64 if real else np.complex128)
    if real:
        assert (T @ X).dtype == np.float64


@pytest.mark.parametrize("lams", [(1.0, -1.0), (1j, 0.0), (1e-8, 1e8), (0.0, 1j, 1e8), (1e8, -1.0, 1e-8)])
def test_circulant_apply_on_grids(lams):
    # MultilevelCirculant.apply(X) for X of shape (..., n_1, ..., n_d), λ_l mixed across the
    # contract's classes; 1e-13 normwise as the flat products (the dense matrix's own
    # norm, which the large λ_l dominate).
    shape = (3, 5) if len(lams) == 2 else (2, 3, 7)
    m = RNG.standard_normal(shape) + 1j * RNG.standard_normal(shape)
    op = lc.MultilevelCirculant(m, lams)
    D = circulant_dense(m, lams)
    n = D.shape[0]
    G = RNG.standard_normal((4,) + shape) + 0j
    flat = G.reshape(4, n)
    for trans, A in (("N", D), ("T", D.T), ("H", D.conj().T)):
        Y = op.apply(G, trans=trans)
        assert Y.shape == G.shape
        assert normwise(Y.reshape(4, n), flat @ A.T, D, flat) <= 1e-13
    out = np.empty_like(G)
    assert op.apply(G, out=out) is out
    np.testing.assert_array_equal(out, op.apply(G))
    with pytest.raises(ValueError, match=r"\(\.\.\., N\).*levels"):
        op.apply(np.ones((4, 2, 2)))
    with pytest.raises(ValueError, match="out must have"):
        op.apply(G, out=np.empty((4, n), complex))


def test_pickle_repr_linearoperator():
    t = coeffs((3, 4))
    T = lc.MultilevelToeplitz(t, (3, 4))
    T2 = pickle.loads(pickle.dumps(T))
    np.testing.assert_array_equal(T2.coefficients, T.coefficients)
    assert T2.levels == (3, 4) and T.n == 12 and T.shape == (12, 12)
    assert repr(T) == "MultilevelToeplitz(levels=(3, 4), hermitian=False)"
    x = RNG.standard_normal(12)
    L = T.aslinearoperator()
    np.testing.assert_allclose(L.matvec(x), T @ x, rtol=0, atol=1e-13 * np.abs(t).sum())
    # d = 1: the 1-D Toeplitz with c = t[n-1::-1], r = t[n-1:].
    t1 = coeffs((6,))
    T1 = lc.MultilevelToeplitz(t1, (6,))
    ref = lc.Toeplitz(t1[5::-1], t1[5:])
    np.testing.assert_allclose(T1.to_dense(), ref.to_dense(), rtol=0, atol=0)


def spd(shape):
    """The 2-D Laplacian-like Hermitian positive definite T (4 − 2cos − 2cos + 0.01)."""
    cs = tuple(2 * n - 1 for n in shape)
    t = np.zeros(cs)
    c = tuple(n - 1 for n in shape)
    t[c] = 4.01
    for l in range(len(shape)):
        for s in (-1, 1):
            i = list(c)
            i[l] += s
            t[tuple(i)] = -1.0
    return t


@pytest.mark.parametrize("prec", ["strang", "optimal", None])
def test_solve_backward_error_and_result(prec):
    shape = (9, 7)
    t = spd(shape)
    T = lc.MultilevelToeplitz(t, shape)
    D = toeplitz_dense(t, shape)
    b = RNG.standard_normal(63)
    r = T.solve(b, preconditioner=prec, rtol=1e-12, full_output=True)
    assert isinstance(r, lc.SolveResult) and r.converged and r.method == "cg"
    assert r.x.dtype == np.float64
    # The true residual, recomputed here, meets rtol.
    assert np.linalg.norm(b - D @ r.x) <= 1e-12 * np.linalg.norm(b) * 1.01
    np.testing.assert_allclose(r.x, np.linalg.solve(D, b), rtol=0, atol=1e-9)
    # b of the levels' shape, (N, K) columns, GMRES on a non-Hermitian T, atol.
    xg = T.solve(b.reshape(shape))
    assert xg.shape == shape
    B = RNG.standard_normal((63, 2))
    R = T.solve(B, full_output=True)
    assert R.iterations.shape == (2,)
    tn = t + 0.3 * coeffs(shape)
    Tn = lc.MultilevelToeplitz(tn, shape)
    Dn = toeplitz_dense(tn, shape)
    rn = Tn.solve(b, method="gmres", preconditioner=prec, full_output=True)
    assert rn.method == "gmres" and rn.x.dtype == np.complex128
    assert np.linalg.norm(b - Dn @ rn.x) <= 1e-10 * np.linalg.norm(b) * 1.01
    ra = T.solve(b, atol=1e-3 * np.linalg.norm(b), rtol=1e-14, full_output=True)
    assert np.linalg.norm(b - D @ ra.x) <= 1e-3 * np.linalg.norm(b) * 1.01


def test_solve_with_M_and_given_preconditioner():
    shape = (8, 6)
    t = spd(shape)
    T = lc.MultilevelToeplitz(t, shape)
    P = lc.preconditioners.optimal(T)
    assert isinstance(P, lc.MultilevelCirculant) and P.levels == shape
    b = RNG.standard_normal(48)
    r1 = T.solve(b, preconditioner=P, full_output=True)
    r2 = T.solve(b, M=np.linalg.inv(P.to_dense()), full_output=True)
    r3 = T.solve(b, preconditioner="optimal", full_output=True)
    assert r1.iterations == r3.iterations
    assert abs(r1.iterations - r2.iterations) <= 1
    with pytest.raises(np.linalg.LinAlgError, match="multilevel"):
        T.solve(b, maxiter=1, preconditioner=None)
    r = T.solve(b, maxiter=1, preconditioner=None, check=False, full_output=True)
    assert not r.converged


def symbols():
    mu = 1e-2
    s = 0.5  # the blur's exp(−s θ²) per level; its Tikhonov symbol f² + μ
    return {
        "laplace": lambda a, b: 4 - 2 * np.cos(a) - 2 * np.cos(b) + 0.01,
        "square": lambda a, b: a**2 + b**2 + 0.01,
        "blur": lambda a, b: np.exp(-2 * s * (a**2 + b**2)) + mu,
    }


@pytest.mark.parametrize("name", ["laplace", "square", "blur"])
@pytest.mark.parametrize("prec", ["strang", "optimal"])
def test_pcg_iterations_match_dense_pcg(name, prec):
    # Iteration counts of the library's PCG against a textbook dense PCG with the same
    # preconditioner (its dense inverse): equal within ±1 (the stopping tests differ in
    # rounding only).
    n = 16
    T = lc.MultilevelToeplitz.from_symbol(symbols()[name], (n, n))
    P = getattr(lc.preconditioners, prec)(T)
    b = np.ones(n * n)
    r = T.solve(b, preconditioner=prec, rtol=1e-8, full_output=True)
    k = dense_pcg(T.to_dense(), np.linalg.inv(P.to_dense()), b, 1e-8)
    assert abs(r.iterations - k) <= 1, (r.iterations, k)


def gauss_1d(a: float, k: int) -> float:
    """(1/2π)∫_{−π}^{π} e^{−aθ²} cos kθ dθ by mpmath (50 digits)."""
    with mpmath.workdps(50):
        v = mpmath.quad(lambda x: mpmath.exp(-a * x * x) * mpmath.cos(k * x), [-mpmath.pi, 0, mpmath.pi])
        return float(v / (2 * mpmath.pi))


def test_from_symbol_calls_f_once_per_level():
    # The levels come one at a time, each grid twice as fine per level (M_{0,l} = 64 at
    # n_l = 16): the Laplacian's symbol (a trigonometric polynomial, exact on every grid)
    # stops at the first estimate, one call on the level-1 grid; θ_1² + θ_2² (kinks at ±π)
    # needs more levels and still meets its closed form.
    f = symbols()
    for name, want in [("laplace", [129]), ("square", [129, 257])]:
        calls = []

        def g(a, b, name=name, calls=calls):
            calls.append((a.shape[0], b.shape[1]))
            return f[name](a, b)

        T = lc.MultilevelToeplitz.from_symbol(g, (16, 16))
        assert [c[0] for c in calls[: len(want)]] == want, calls
        assert all(c[0] == c[1] for c in calls)
        if name == "laplace":
            assert len(calls) == 1
            assert T.coefficients[15, 15] == pytest.approx(4.01, abs=1e-13)
        else:
            assert 2 <= len(calls) <= 4, calls
            assert T.coefficients[15, 15] == pytest.approx(2 * np.pi**2 / 3 + 0.01, abs=1e-13 * 6.6)
            assert T.coefficients[16, 15] == pytest.approx(-2.0, abs=1e-13 * 6.6)


def test_from_symbol_coefficients():
    # ≤ 1e-13·max|t| against closed forms and an independent (mpmath) quadrature.
    shape = (6, 9)
    f = symbols()
    off = [np.arange(-(n - 1), n) for n in shape]
    T = lc.MultilevelToeplitz.from_symbol(f["laplace"], shape)
    want = np.zeros((11, 17))
    want[5, 8] = 4.01
    want[4, 8] = want[6, 8] = want[5, 7] = want[5, 9] = -1.0
    assert T.is_real and T.is_hermitian
    assert np.abs(T.coefficients - want).max() <= 1e-13 * 4.01
    T = lc.MultilevelToeplitz.from_symbol(f["square"], shape)
    want = np.zeros((11, 17))
    want[5, 8] = 2 * np.pi**2 / 3 + 0.01
    for l, o in enumerate(off):
        k = o[o != 0]
        v = 2 * (-1.0) ** k / k**2
        if l == 0:
            want[o != 0, 8] = v
        else:
            want[5, o != 0] = v
    assert np.abs(T.coefficients - want).max() <= 1e-13 * want.max()
    T = lc.MultilevelToeplitz.from_symbol(f["blur"], shape)
    g = [np.array([gauss_1d(1.0, int(abs(k))) for k in o]) for o in off]
    want = np.outer(g[0], g[1])
    want[5, 8] += 1e-2
    assert np.abs(T.coefficients - want).max() <= 1e-13 * np.abs(want).max()
    # The sign convention T[j, k] = f̂(j − k) of Toeplitz.from_symbol (d = 1).
    f1 = lambda th: np.exp(1j * th) + 0.5 * th**2  # noqa: E731
    T1 = lc.MultilevelToeplitz.from_symbol(f1, (5,))
    np.testing.assert_allclose(T1.to_dense(), lc.Toeplitz.from_symbol(f1, 5).to_dense(), rtol=0, atol=1e-13)


def test_symbol_preconditioner_is_strang_for_a_trig_polynomial():
    # The Strang circulant of T_n(f) for a trig polynomial of degree < n/2 has eigenvalues
    # exactly f on the λ = 1 grid: from_symbol must equal it (to rounding).
    f = symbols()["laplace"]
    T = lc.MultilevelToeplitz.from_symbol(f, (8, 6))
    S = lc.preconditioners.strang(T)
    F = lc.preconditioners.from_symbol(f, (8, 6), 1.0)
    assert np.abs(S.to_dense() - F.to_dense()).max() <= 1e-13 * 8
    Fm = lc.preconditioners.from_symbol(f, (8, 6), (-1.0, 1j))
    assert Fm.lams == (-1 + 0j, 1j)
    np.testing.assert_allclose(np.sort(Fm.eigenvalues().real.ravel()), np.sort(np.linalg.eigvals(Fm.to_dense()).real), atol=1e-12)


def test_level_wise_strang_formula():
    # Level-wise Strang with factors λ: m[e] sums t over the offsets e_l (e_l < n_l/2) or
    # e_l − n_l (weight 1/λ_l, e_l > n_l/2), checked on the dense T.
    shape = (5, 4)
    t = coeffs(shape)
    T = lc.MultilevelToeplitz(t, shape)
    lams = (-1.0, 2j)
    S = lc.preconditioners.strang(T, lams)
    m = np.zeros(shape, complex)
    for e in np.ndindex(*shape):
        terms = [[(e[l], 1.0)] if 2 * e[l] < shape[l] else [(e[l] - shape[l], 1 / lams[l])] if 2 * e[l] > shape[l] else [(e[l], 0.5), (e[l] - shape[l], 0.5 / lams[l])] for l in range(2)]
        m[e] = sum(w0 * w1 * t[d0 + 4, d1 + 3] for d0, w0 in terms[0] for d1, w1 in terms[1])
    np.testing.assert_allclose(S.generator, m, rtol=0, atol=1e-14 * np.abs(t).max())
    assert S.lams == (-1 + 0j, 2j)


def test_bad_inputs():
    t = coeffs((3, 4))
    with pytest.raises(ValueError, match=r"shape \(2n_1 - 1.*\(5, 7\).*\(5, 6\)"):
        lc.MultilevelToeplitz(t[:, :6], (3, 4))
    bad = t.copy()
    bad[1, 1] = np.nan
    with pytest.raises(ValueError, match="NaN|finite"):
        lc.MultilevelToeplitz(bad, (3, 4))
    with pytest.raises(ValueError, match=r"shape\[1\]"):
        lc.MultilevelToeplitz(t, (3, 0))
    with pytest.raises(TypeError, match="shape"):
        lc.MultilevelToeplitz(t, "34")
    with pytest.raises(TypeError, match="integer"):
        lc.MultilevelToeplitz(t, (3, 4.0))
    T = lc.MultilevelToeplitz(t, (3, 4))
    with pytest.raises(ValueError, match="12"):
        T @ np.ones(11)
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 4\)"):
        T.apply(np.ones((2, 5)))
    with pytest.raises(ValueError, match="b must have shape"):
        T.solve(np.ones(11))
    with pytest.raises(ValueError, match="not both"):
        T.solve(np.ones(12), M=np.eye(12), preconditioner="optimal")
    with pytest.raises(ValueError, match="method"):
        T.solve(np.ones(12), method="levinson")
    with pytest.raises(ValueError, match="rtol"):
        T.solve(np.ones(12), rtol=0.0)
    with pytest.raises(ValueError, match="atol"):
        T.solve(np.ones(12), atol=np.nan)
    with pytest.raises(ValueError, match="NaN|finite"):
        T.solve(np.array([np.nan] + [1.0] * 11))
    with pytest.raises(ValueError, match="shape"):
        T.solve(np.ones(12), preconditioner=lc.MultilevelCirculant(np.ones((4, 3)), (1, 1)))
    with pytest.raises(TypeError, match="preconditioner"):
        T.solve(np.ones(12), preconditioner=3)
    with pytest.raises(ValueError, match="M has shape"):
        T.solve(np.ones(12), M=np.eye(5))
    # Preconditioners: one factor per level.
    with pytest.raises(ValueError, match="one factor per level"):
        lc.preconditioners.strang(T, (1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="lambda_0 = 0"):
        lc.preconditioners.strang(T, (0.0, 1.0))
    with pytest.raises(ValueError, match=r"\|lambda_1\|"):
        lc.preconditioners.from_symbol(lambda a, b: a + b, (3, 4), (1.0, 2.0))
    # Symbols: callable, broadcastable, finite, smooth; sizes too large → MemoryError.
    with pytest.raises(TypeError, match="callable"):
        lc.MultilevelToeplitz.from_symbol(3.0, (3, 4))
    with pytest.raises(ValueError, match="broadcastable"):
        lc.MultilevelToeplitz.from_symbol(lambda a, b: np.ones(7), (3, 4))
    with pytest.raises(ValueError, match="NaN|finite"):
        lc.MultilevelToeplitz.from_symbol(lambda a, b: np.where(a > 3, np.nan, a + b), (3, 4))
    with pytest.raises(ValueError, match="did not converge"):
        lc.MultilevelToeplitz.from_symbol(lambda a, b: (a > 1.0) + 0 * b, (3, 4))
    with pytest.raises(MemoryError, match="bytes"):
        lc.MultilevelToeplitz.from_symbol(lambda a, b: a + b, (4096, 4096))
    with pytest.raises(MemoryError, match="bytes|GiB"):
        lc.MultilevelToeplitz(np.zeros((1, 2 * 200000 - 1)), (1, 200000)).to_dense()


def test_docs_deblurring_example_runs():
    """The deblurring example of docs/multilevel.md, as written there."""
    import pathlib
    import re

    text = (pathlib.Path(__file__).parents[2] / "docs" / "multilevel.md").read_text()
    (code,) = [c for c in re.findall(r"```python\n(.*?)```", text, re.S) if "Tikhonov" in c]
    scope: dict = {}
    exec(compile(code, "docs/multilevel.md", "exec"), scope)
    r, x, img, b, T, A = (scope[k] for k in ("r", "x", "img", "b", "T", "A"))
    assert r.converged and r.method == "cg" and x.dtype == np.float64
    # The true residual meets rtol (recomputed here), and the PCG count is the docs' (50).
    rhs = A.T @ b
    assert np.linalg.norm(rhs - T @ r.x) <= 1e-8 * np.linalg.norm(rhs) * 1.01
    assert r.iterations == 50
    # The restoration is closer to the image than the blurred data (docs: 0.23 → 0.14).
    e_b = np.linalg.norm(b.reshape(img.shape) - img) / np.linalg.norm(img)
    e_x = np.linalg.norm(x - img) / np.linalg.norm(img)
    assert e_x < 0.7 * e_b, (e_b, e_x)
