"""lambdacirc.Toeplitz and lambdacirc.preconditioners against scipy.linalg (toeplitz,
matmul_toeplitz, solve_toeplitz) and numpy (dense products, the preconditioners' formulas)."""

import pickle

import numpy as np
import pytest
import scipy.linalg as sl

import lambdacirc as lc
from cases import theta4
from lambdacirc import preconditioners as pc

rng = np.random.default_rng(21)


def crand(*shape):
    return rng.normal(size=shape) + 1j * rng.normal(size=shape)


def rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


@pytest.mark.parametrize("n", [1, 2, 5, 16, 33, 100])
def test_dense_matches_scipy(n):
    c, r = crand(n), crand(n)
    np.testing.assert_array_equal(lc.Toeplitz(c, r).to_dense(), sl.toeplitz(c, r))
    # r omitted: r = conj(c), as scipy (and T[0, 0] = c[0]).
    np.testing.assert_array_equal(lc.Toeplitz(c).to_dense(), sl.toeplitz(c))
    np.testing.assert_array_equal(np.asarray(lc.Toeplitz(c, r)), sl.toeplitz(c, r))
    T = lc.Toeplitz(c, r)
    np.testing.assert_array_equal(T.first_column, c)
    assert T.first_row[0] == c[0] and np.all(T.first_row[1:] == r[1:])
    assert T.shape == (n, n)


@pytest.mark.parametrize("n", [1, 7, 64, 257])
def test_products_match_dense(n):
    c, r = crand(n), crand(n)
    T, D = lc.Toeplitz(c, r), sl.toeplitz(c, r)
    x, X, XX = crand(n), crand(n, 3), crand(2, n, 4)
    tol = 1e-14
    assert rel(T @ x, D @ x) < tol
    assert rel(T @ X, D @ X) < tol
    assert rel(T @ XX, D @ XX) < tol
    assert rel(x @ T, x @ D) < tol
    assert rel(X.T @ T, X.T @ D) < tol
    assert rel(T.matvec(x), D @ x) < tol
    assert rel(T.rmatvec(x), D.conj().T @ x) < tol
    assert rel(T.tmatvec(x), D.T @ x) < tol
    assert rel(T.apply(X.T, trans="H"), (D.conj().T @ X).T) < tol
    assert rel(T.T @ x, D.T @ x) < tol and rel(T.H @ x, D.conj().T @ x) < tol
    # A complex T on real x: complex128.
    xr = rng.normal(size=n)
    assert not T.is_real and (T @ xr).dtype == np.complex128


@pytest.mark.parametrize("n", [3000, 2**14 + 1])
@pytest.mark.parametrize("scale", [1.0, 1e150, 1e-150])
def test_large_products_match_matmul_toeplitz(n, scale):
    c, r, x = crand(n) * scale, crand(n) * scale, crand(n)
    got = lc.Toeplitz(c, r) @ x
    want = sl.matmul_toeplitz((c, r), x)
    # scipy's own FFT product carries ~1e-15·log n error: the two agree to 1e-13.
    assert rel(got / scale, want / scale) < 1e-13


def test_pickle_repr_linearoperator():
    from scipy.sparse.linalg import cg

    T = lc.Toeplitz.from_symbol(theta4, 64)
    T2 = pickle.loads(pickle.dumps(T))
    np.testing.assert_array_equal(T2.to_dense(), T.to_dense())
    assert repr(T).startswith("Toeplitz(n=64, first_column=[")
    L = T.aslinearoperator()
    x = crand(64)
    assert rel(L @ x, T @ x) < 1e-15
    assert rel(L.H @ x, T.rmatvec(x)) < 1e-15
    y, info = cg(L, np.ones(64), rtol=1e-10, maxiter=5000)
    assert info == 0
    L2 = pickle.loads(pickle.dumps(L))
    assert rel(L2 @ x, T @ x) < 1e-15


def test_errors():
    with pytest.raises(ValueError, match="empty"):
        lc.Toeplitz([])
    with pytest.raises(ValueError, match="square"):
        lc.Toeplitz([1, 2, 3], [1, 2])
    with pytest.raises(ValueError, match="non-finite"):
        lc.Toeplitz([1, np.nan, 3])
    with pytest.raises(ValueError, match="non-finite"):
        lc.Toeplitz([1, 2, 3], [1, 2, np.inf])
    # r[0] is ignored, as scipy does.
    assert lc.Toeplitz([1, 2], [np.nan, 5]).to_dense()[0, 0] == 1
    with pytest.raises(ValueError, match="1-D"):
        lc.Toeplitz(np.ones((2, 2)))
    with pytest.raises(TypeError):
        lc.Toeplitz("abc")
    T = lc.Toeplitz([2.0, 1.0, 0.0])
    for bad in [np.ones(4), np.ones((4, 2)), np.ones((2, 3))]:
        with pytest.raises(ValueError):
            T @ bad
    with pytest.raises(ValueError):
        np.ones(4) @ T
    with pytest.raises(ValueError):
        T @ np.float64(1.0)
    with pytest.raises(ValueError):
        T.matvec(np.ones((3, 2)))
    with pytest.raises(ValueError, match="non-finite"):
        T @ np.array([1, np.nan, 1])
    with pytest.raises(ValueError):
        T.solve(np.ones(4))
    with pytest.raises(ValueError):
        T.solve(np.ones(3), method="lu")
    with pytest.raises(ValueError):
        T.solve(np.ones(3), preconditioner="chan")
    with pytest.raises(TypeError):
        T.solve(np.ones(3), preconditioner=3)
    # Singular preconditioners: LinAlgError.
    Z = lc.Toeplitz(np.zeros(8))
    for f in (pc.strang, pc.optimal):
        with pytest.raises(np.linalg.LinAlgError, match="singular"):
            f(Z)
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        pc.from_symbol(lambda th: th**2, 16, 1)
    with pytest.raises(ValueError, match="lam"):
        pc.from_symbol(lambda th: th**2, 16, 2)
    with pytest.raises(ValueError, match="one value per point"):
        pc.from_symbol(lambda th: th[:3], 16, -1)
    with pytest.raises(TypeError, match="callable"):
        lc.Toeplitz.from_symbol(3, 16)
    with pytest.raises(ValueError, match="did not converge"):
        lc.Toeplitz.from_symbol(lambda th: (th >= 0).astype(float), 16)
    # The all-ones T (rank one): T. Chan's circulant, the denominators, is singular.
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        pc.superoptimal(lc.Toeplitz(np.ones(5000)))


def phi_dense(m, lam):
    n = len(m)
    j, k = np.indices((n, n))
    return m[(k - j) % n] * np.where(k < j, lam, 1)


@pytest.mark.parametrize("lam", [1, -1, np.exp(0.4j)])
def test_preconditioner_formulas(lam):
    n = 12
    c, r = crand(n), crand(n)
    r[0] = c[0]
    T = lc.Toeplitz(c, r)
    D = sl.toeplitz(c, r)
    # optimal: the least-squares λ-circulant (numpy's lstsq over the first row).
    B = np.stack([phi_dense(np.eye(n)[d], lam).ravel() for d in range(n)], 1)
    m = np.linalg.lstsq(B, D.ravel(), rcond=None)[0]
    np.testing.assert_allclose(pc.optimal(T, lam).first_row, m, atol=1e-13)
    assert pc.optimal(T, lam).lam == lam
    # strang: the central diagonals of T.
    S = pc.strang(T, lam).to_dense()
    mask = np.abs(np.subtract.outer(np.arange(n), np.arange(n))) < n / 2
    np.testing.assert_allclose(S[mask], D[mask], atol=1e-14)


@pytest.mark.parametrize("n", [1, 7, 256, 1009, 1500])
def test_superoptimal_against_dense(n):
    # σ_l = ‖Tᴴw_l‖²/conj(w_lᴴTw_l) for the unit Fourier vectors w_l = (z_l^j)/√N,
    # z_l = e^{−2πil/N} (the crate's convention), from the dense T by numpy's FFTs along
    # its columns; the circulant's first row is IDFT(σ). A dominant diagonal keeps
    # T. Chan's circulant well conditioned; 1e-12 relative to max|m|: both sides compute
    # s_l to ~ε·log N·max s.
    rng = np.random.default_rng(n)
    c = rng.normal(size=n) + 1j * rng.normal(size=n)
    r = rng.normal(size=n) + 1j * rng.normal(size=n)
    c[0] = r[0] = n + 0.5j
    D = sl.toeplitz(c, r)
    # ‖Tᴴw_l‖² = (1/N)·Σ_k |Σ_j conj(D_jk) e^{−2πijl/N}|² (column FFTs of conj(D)).
    num = np.sum(np.abs(np.fft.fft(D.conj(), axis=0)) ** 2, axis=1) / n
    # w_lᴴ D w_l = Σ_k ifft(D, axis=0)[l, k]·e^{−2πikl/N}.
    E = np.exp(-2j * np.pi * np.outer(np.arange(n), np.arange(n)) / n)
    den = np.sum(np.fft.ifft(D, axis=0) * E, axis=1)
    sigma = num / den.conj()
    want = np.fft.ifft(sigma)
    P = pc.superoptimal(lc.Toeplitz(c, r))
    got = P.first_row
    assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want))
    # The operator holds σ as computed (not its row's DFT again) and its products are the
    # dense circulant's: the same bound, relative to max|σ| and to ‖C‖·‖x‖.
    assert np.max(np.abs(P.eigenvalues() - sigma)) <= 1e-12 * np.max(np.abs(sigma))
    x = rng.normal(size=n) + 1j * rng.normal(size=n)
    Cd = sl.circulant(want).T  # the row convention: first row `want`
    y = Cd @ x
    assert np.linalg.norm(P @ x - y) <= 1e-12 * np.linalg.norm(Cd, 2) * np.linalg.norm(x)


def test_superoptimal_and_hpd():
    n = 10
    T = lc.Toeplitz.from_symbol(lambda th: 2 + np.cos(th) + np.abs(th), n)
    D = T.to_dense()
    C = pc.superoptimal(T)
    obj = lambda M: np.linalg.norm(np.eye(n) - np.linalg.solve(M, D))
    base = obj(C.to_dense())
    for _ in range(10):
        pert = lc.LambdaCirculant(C.first_row + 1e-5 * crand(n), 1)
        assert obj(pert.to_dense()) > base
    for P in [pc.strang(T), pc.optimal(T), pc.superoptimal(T), pc.optimal(T, -1)]:
        M = P.to_dense()
        np.testing.assert_allclose(M, M.conj().T, atol=1e-14)
        assert np.linalg.eigvalsh(M).min() > 0
    # from_symbol's eigenvalues are f on the λ-grid θ_l = (2πl − arg λ)/n.
    P = pc.from_symbol(lambda th: th**2, 16, -1)
    th = (2 * np.pi * np.arange(16) - np.pi) / 16
    th = np.where(th >= np.pi, th - 2 * np.pi, th)
    np.testing.assert_allclose(P.eigenvalues(), th**2, atol=1e-13)


def test_solves_match_scipy():
    n = 300
    T = lc.Toeplitz.from_symbol(theta4, n)
    c = T.first_column.real
    b = rng.normal(size=n)
    want = sl.solve_toeplitz(c, b)
    for prec in ["strang", "optimal", None, pc.from_symbol(theta4, n, -1)]:
        res = T.solve(b, preconditioner=prec, full_output=True)
        assert isinstance(res, lc.SolveResult)
        assert res.method == "cg" and res.converged and res.residual <= 1e-10
        x = res.x
        assert rel(x, want) < 1e-5  # κ ≈ 1e10: forward error ≤ κ·rtol
    x = T.solve(b, method="gmres")
    assert np.linalg.norm(T @ x - b) / np.linalg.norm(b) <= 1e-10
    x = T.solve(b, method="levinson")
    assert rel(x, want) < 1e-6
    # Columns of a 2-D b.
    B = rng.normal(size=(n, 2))
    res = T.solve(B, full_output=True)
    assert res.iterations.shape == (2,) and res.residual.shape == (2,) and res.converged
    assert rel(res.x[:, 1], sl.solve_toeplitz(c, B[:, 1])) < 1e-5
    # A non-Hermitian T: GMRES.
    cn, rn = crand(n) * 0.3 / n, crand(n) * 0.3 / n
    cn[0] = 2
    N = lc.Toeplitz(cn, rn)
    bn = crand(n)
    res = N.solve(bn, full_output=True)
    assert res.method == "gmres" and rel(res.x, sl.solve_toeplitz((cn, rn), bn)) < 1e-9


def test_triangular_and_failures():
    n = 40
    c = crand(n) * (0.5 / n)
    c[0] = 3
    L = lc.Toeplitz(c, np.zeros(n))
    b = crand(n)
    res = L.solve(b, full_output=True)
    assert res.method == "triangular" and res.iterations == 0
    assert rel(res.x, np.linalg.solve(sl.toeplitz(c, np.zeros(n)), b)) < 1e-12
    U = lc.Toeplitz(np.r_[c[0], np.zeros(n - 1)], c)
    assert rel(U.solve(b), np.linalg.solve(sl.toeplitz(np.r_[c[0], np.zeros(n - 1)], c), b)) < 1e-12
    with pytest.raises(np.linalg.LinAlgError):
        lc.Toeplitz(np.r_[0, c[1:]], np.zeros(n)).solve(b)
    T = lc.Toeplitz.from_symbol(theta4, 128)
    with pytest.raises(np.linalg.LinAlgError, match=r"did not converge in 3 iterations: relative residual"):
        T.solve(np.ones(128), preconditioner=None, maxiter=3)
    # full_output alone still raises: check is the one switch.
    with pytest.raises(np.linalg.LinAlgError, match="did not converge"):
        T.solve(np.ones(128), preconditioner=None, maxiter=3, full_output=True)
    res = T.solve(np.ones(128), preconditioner=None, maxiter=3, check=False, full_output=True)
    assert not res.converged and res.iterations == 3 and res.residual > 1e-10
    x = T.solve(np.ones(128), preconditioner=None, maxiter=3, check=False)
    assert np.array_equal(x, res.x)
    ind = lc.Toeplitz([1.0, 2.0])
    with pytest.raises(np.linalg.LinAlgError, match="positive definite"):
        ind.solve(np.ones(2), method="levinson")
    with pytest.raises(np.linalg.LinAlgError, match="positive definite"):
        ind.solve(np.array([1.0, -1.0]), method="cg", preconditioner=None)


def pcg_iterations(f, n, prec):
    T = lc.Toeplitz.from_symbol(f, n)
    if prec == "symbol":
        prec = pc.from_symbol(f, n, -1)
    res = T.solve(np.ones(n), preconditioner=prec, method="cg", rtol=1e-7, full_output=True)
    assert res.converged
    return res.iterations


def test_pcg_counts_are_bounded():
    # Strang and T. Chan for θ⁴ + 1 (a positive symbol): superlinear convergence, counts
    # bounded in n (R. Chan & Ng 1996); the symbol-sampled skew-circulant for θ² (a zero of
    # order 2 at 0, Potts–Steidl): bounded too.
    for prec in ["strang", "optimal"]:
        a, b = pcg_iterations(theta4, 256, prec), pcg_iterations(theta4, 1024, prec)
        assert b <= a + 2, (prec, a, b)
    a = pcg_iterations(lambda th: th**2, 256, "symbol")
    b = pcg_iterations(lambda th: th**2, 1024, "symbol")
    assert b <= a + 2, (a, b)


def test_small_and_edge_cases():
    # N = 1.
    T = lc.Toeplitz([2.0 + 1j])
    assert T.shape == (1, 1) and (T @ np.array([3.0]))[0] == 6 + 3j
    assert lc.Toeplitz.from_symbol(theta4, 1).first_column[0] == pytest.approx(np.pi**4 / 5 + 1, abs=1e-13)
    # x0: an exact start takes no iterations.
    T = lc.Toeplitz.from_symbol(theta4, 64)
    b = np.ones(64)
    x = T.solve(b)
    res = T.solve(b, x0=x, full_output=True)
    assert res.iterations == 0 and res.converged
    with pytest.raises(ValueError):
        T.solve(b, x0=np.ones(3))
    # GMRES that runs out of iterations reports it (or raises); maxiter counts restart
    # cycles (scipy's), so 2 cycles of 1 step are 2 Arnoldi steps.
    res = T.solve(b, method="gmres", preconditioner=None, maxiter=2, restart=1, check=False,
                  full_output=True)
    assert not res.converged and res.iterations == 2
    with pytest.raises(np.linalg.LinAlgError):
        T.solve(b, method="gmres", preconditioner=None, maxiter=2, restart=1)
    # A LambdaCirculant preconditioner of the wrong size.
    with pytest.raises(ValueError, match="size"):
        T.solve(b, preconditioner=lc.LambdaCirculant(np.ones(8), 1))
    # rtol must be positive.
    with pytest.raises(ValueError, match="rtol"):
        T.solve(b, rtol=0.0)


# --- treal: the real-data path (real T, real x → float64; the λ-circulant products' rules) ---


def rrand(*shape):
    return rng.normal(size=shape)


@pytest.mark.parametrize("n", [1, 2, 7, 64, 100, 257, 4096])
def test_real_products_match_dense(n):
    c, r = rrand(n), rrand(n)
    T, D = lc.Toeplitz(c, r), sl.toeplitz(c, r)
    assert T.is_real
    x, X, XX, R = rrand(n), rrand(n, 3), rrand(2, n, 4), rrand(5, n)
    # The dense float64 product carries ~n·ε‖D‖‖x‖ itself.
    tol = 1e-14 + 4 * n * np.finfo(float).eps
    for got, want in [
        (T @ x, D @ x),
        (T @ X, D @ X),
        (T @ XX, D @ XX),
        (x @ T, x @ D),
        (R @ T, R @ D),
        (T.matvec(x), D @ x),
        (T.rmatvec(x), D.T @ x),
        (T.tmatvec(x), D.T @ x),
        (T.matvec(x[:, None]), D @ x[:, None]),
        (T.apply(R), R @ D.T),
        (T.apply(R, trans="H"), R @ D),
        (T.apply(X, axis=0, trans="T"), D.T @ X),
        (T.apply(XX, axis=1), np.einsum("jk,bkc->bjc", D, XX)),
        (T @ np.asfortranarray(X), D @ X),
        (T @ X[:, ::2], D @ X[:, ::2]),
    ]:
        assert got.dtype == np.float64 and got.shape == want.shape
        assert rel(got, want) <= tol, (n, rel(got, want))
    # The complex path on the same data: complex128, the same values.
    yc = T @ x.astype(np.complex128)
    assert yc.dtype == np.complex128 and rel(T @ x, yc.real) <= 2 * tol


@pytest.mark.parametrize("dtype", [np.float64, np.float32, np.int64, np.int32, np.uint8, bool])
def test_real_input_dtypes_give_float64(dtype):
    T = lc.Toeplitz([1.0, 2.0, 3.0, 4.0], [0.0, -1.0, 5.0, 0.5])
    D = sl.toeplitz([1.0, 2.0, 3.0, 4.0], [0.0, -1.0, 5.0, 0.5])
    x = np.array([1, 0, 1, 1]).astype(dtype)
    for got, want in [(T @ x, D @ x.astype(float)), (x @ T, x.astype(float) @ D),
                      (T.apply(x), D @ x.astype(float)), (T.rmatvec(x), D.T @ x.astype(float))]:
        assert got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14)
    assert (T @ [1, 0, 1, 1]).dtype == np.float64
    assert (T @ [1.0, 0.0, 1.0, 1.0]).dtype == np.float64


def test_real_complex_data_stays_complex():
    x = np.array([1.0, 2.0, 3.0])
    # A complex T (an entry of c, or of r[1:]): complex128 even for real x.
    assert (lc.Toeplitz([1.0, 2.0j, 3.0], [1.0, 0.0, 0.0]) @ x).dtype == np.complex128
    Tc = lc.Toeplitz([1.0, 2.0, 3.0], [1.0, 0.0, 1j])
    assert not Tc.is_real and (x @ Tc).dtype == np.complex128
    # r omitted: r = conj(c), real for real c.
    assert lc.Toeplitz([2.0, 1.0, 0.5]).is_real
    # r[0] is ignored, so a complex r[0] leaves T real.
    assert lc.Toeplitz([1.0, 2.0, 3.0], [5j, 1.0, 1.0]).is_real
    # A real T, complex x (even with zero imaginary parts): complex128.
    T = lc.Toeplitz([1.0, 2.0, 3.0], [1.0, -1.0, 0.5])
    assert T.is_real
    assert (T @ x.astype(complex)).dtype == np.complex128
    assert (T @ [1.0, 2.0j, 3.0]).dtype == np.complex128
    assert T.apply(x.astype(np.complex64)).dtype == np.complex128
    assert T.matvec(x.astype(complex)).dtype == np.complex128
    # The dtype tells the truth: a real T's dense matrix is float64 (its entries exactly).
    assert T.to_dense().dtype == np.float64 and T.dtype == np.float64


def test_real_errors():
    T = lc.Toeplitz(rrand(4), rrand(4))
    with pytest.raises(ValueError, match="N = 4"):
        T @ np.ones(5)
    with pytest.raises(ValueError, match="axis -2"):
        T @ np.ones((5, 3))
    with pytest.raises(ValueError, match="last axis"):
        np.ones((3, 5)) @ T
    with pytest.raises(ValueError, match="scalar"):
        T @ np.float64(1.0)
    with pytest.raises(ValueError, match="matvec"):
        T.matvec(np.ones((4, 2)))
    with pytest.raises(ValueError):
        T @ np.array([1.0, np.nan, 0.0, 0.0])
    with pytest.raises(ValueError):
        T.apply(np.ones((3, 4)), axis=2)


@pytest.mark.parametrize("scale", [1e150, 1e-150])
def test_real_extreme_entries(scale):
    n = 3000
    c, r, x = rrand(n) * scale, rrand(n) * scale, rrand(n)
    y = lc.Toeplitz(c, r) @ x
    assert y.dtype == np.float64
    assert rel(y / scale, sl.matmul_toeplitz((c, r), x) / scale) < 1e-13
    # The two halves overflow where T's product does not: no NaN, the right values.
    c = np.zeros(8)
    c[0], c[-1] = 1.0, 1.5e308
    x = np.zeros(8)
    x[0], x[1] = 1.0, 4.0
    y = lc.Toeplitz(c, np.zeros(8)) @ x
    assert not np.isnan(y).any() and y[-1] == pytest.approx(1.5e308, rel=1e-15)


def test_real_linearoperator_and_solve():
    from scipy.sparse.linalg import cg

    n = 300
    c = 1.0 / (1.0 + np.arange(n)) ** 2
    c[0] = 2.0
    T = lc.Toeplitz(c)
    assert T.is_real
    L = T.aslinearoperator()
    assert L.dtype == np.float64
    x = rrand(n)
    assert (L @ x).dtype == np.float64 and rel(L @ x, sl.toeplitz(c) @ x) < 1e-14
    assert (L.H @ x).dtype == np.float64
    b = rrand(n)
    y, info = cg(L, b, rtol=1e-12, maxiter=1000)
    assert info == 0 and y.dtype == np.float64
    want = sl.solve_toeplitz(c, b)
    for method in ["cg", "gmres", "levinson"]:
        inf = T.solve(b, method=method, check=False, full_output=True)
        xs = inf.x
        assert xs.dtype == np.float64 and rel(xs, want) < 1e-9, method
        assert np.linalg.norm(T @ xs - b) <= max(1.01 * inf.residual, 1e-12) * np.linalg.norm(b)
    X = T.solve(np.stack([b, 2 * b], axis=1))
    assert X.dtype == np.float64 and X.shape == (n, 2) and rel(X[:, 1], 2 * want) < 1e-9
    # Integer b is real; complex b, or a complex T, keep complex128.
    assert T.solve(np.ones(n, dtype=int)).dtype == np.float64
    assert T.solve(b.astype(complex)).dtype == np.complex128
    Tc = lc.Toeplitz(c.astype(complex) + 1e-3j * np.r_[0, np.ones(n - 1)])
    assert Tc.solve(b, method="gmres").dtype == np.complex128
    # Triangular (exact) solves of a real T give float64 too.
    Lt = lc.Toeplitz(c, np.zeros(n))
    assert Lt.solve(b).dtype == np.float64
    assert rel(Lt.solve(b), np.linalg.solve(sl.toeplitz(c, np.zeros(n)), b)) < 1e-12


# --- the real-arithmetic solve ---

@pytest.mark.parametrize("n", [1, 2, 17, 300])
def test_real_solve_matches_solve_toeplitz(n):
    T = lc.Toeplitz.from_symbol(lambda th: th**4 + 1, n)
    assert T.is_real and np.all(T.first_column.imag == 0)
    c = T.first_column.real
    b = rng.normal(size=n)
    want = sl.solve_toeplitz(c, b)
    for prec in ["strang", "optimal", None]:
        info = T.solve(b, preconditioner=prec, check=False, full_output=True)
        x = info.x
        assert x.dtype == np.float64 and info.method == ("triangular" if n == 1 else "cg")
        assert info.converged
        # κ(T) ≤ 1e10 at n = 300: forward error ≤ κ·rtol (rtol 1e-10).
        assert rel(x, want) < 1e-5, prec
        # The same solve in complex arithmetic (complex b) agrees to the same accuracy.
        xc = T.solve(b.astype(complex), preconditioner=prec)
        assert xc.dtype == np.complex128 and rel(x, xc) < 1e-5
    # A well-conditioned real nonsymmetric T: GMRES, to 1e-9 (κ < 10, rtol 1e-10).
    cn, rn = rng.normal(size=n) * 0.3 / n, rng.normal(size=n) * 0.3 / n
    cn[0] = 2.0
    N = lc.Toeplitz(cn, rn)
    info = N.solve(b, check=False, full_output=True)
    x = info.x
    assert x.dtype == np.float64
    assert rel(x, sl.solve_toeplitz((cn, rn), b)) < 1e-9
    if n > 1:
        assert info.method == "gmres"
    # Real T and b give float64 whatever x0 (a complex x0: the complex solve's real part).
    assert T.solve(b, x0=np.zeros(n)).dtype == np.float64
    assert T.solve(b, x0=np.zeros(n) + 0j).dtype == np.float64
    x1 = T.solve(b, x0=np.full(n, 1j))
    assert x1.dtype == np.float64 and rel(x1, want) < 1e-5


def test_real_solve_errors_surface():
    T = lc.Toeplitz.from_symbol(theta4, 128)
    b = np.ones(128)
    with pytest.raises(np.linalg.LinAlgError, match="did not converge"):
        T.solve(b, preconditioner=None, maxiter=3)
    info = T.solve(b, preconditioner=None, maxiter=3, check=False, full_output=True)
    x = info.x
    assert x.dtype == np.float64 and not info.converged and info.iterations == 3
    ind = lc.Toeplitz([1.0, 2.0])
    assert ind.is_real
    with pytest.raises(np.linalg.LinAlgError, match="positive definite"):
        ind.solve(np.ones(2), method="levinson")
    with pytest.raises(np.linalg.LinAlgError, match="positive definite"):
        ind.solve(np.array([1.0, -1.0]), method="cg", preconditioner=None)
    with pytest.raises(ValueError, match="non-finite|NaN|finite"):
        T.solve(np.r_[np.nan, np.ones(127)])
    with pytest.raises(ValueError):
        T.solve(np.ones(5))
    # A complex preconditioner on real data: the complex solve, its real part (float64).
    P = lc.LambdaCirculant(pc.strang(T).first_row, np.exp(0.25j))
    x = T.solve(b, preconditioner=P, method="gmres")
    assert x.dtype == np.float64 and rel(x, T.solve(b)) < 1e-5


def test_real_solve_of_strided_and_fortran_b():
    n = 64
    T = lc.Toeplitz.from_symbol(lambda th: 2 + np.cos(th) + np.abs(th), n)
    big = rng.normal(size=2 * n)
    x = T.solve(big[::2])
    assert x.dtype == np.float64
    np.testing.assert_array_equal(x, T.solve(big[::2].copy()))
    B = np.asfortranarray(rng.normal(size=(n, 3)))
    X = T.solve(B)
    assert X.dtype == np.float64 and X.shape == (n, 3)
    for j in range(3):
        np.testing.assert_array_equal(X[:, j], T.solve(B[:, j].copy()))
    assert rel(X, np.linalg.solve(T.to_dense().real, B)) < 1e-9


@pytest.mark.parametrize("st,sb", [(1e150, 1e-150), (1e-150, 1e150), (1e-300, 1.0)])
def test_solve_at_extreme_scales(st, sb):
    # CG's inner products scale like ‖b‖²/‖T‖: the solve normalises b (they underflowed, a
    # false LinAlgError "not positive definite", before). κ(T) < 5, rtol 1e-12.
    n = 80
    T = lc.Toeplitz.from_symbol(lambda th: 2 + np.cos(th) + np.abs(th), n)
    b = rng.normal(size=n)
    x = T.solve(b, rtol=1e-12)
    Ts = lc.Toeplitz(T.first_column * st)
    for bb in (b * sb, (b * sb).astype(complex)):
        for method in ("cg", "gmres"):
            xs = Ts.solve(bb, rtol=1e-12, method=method)
            assert rel(xs * (st / sb), x) < 1e-10, (method, bb.dtype)
