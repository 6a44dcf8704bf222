"""The real-data products: a real operator (real first row, real λ) on real x
returns float64 by real FFTs; complex x or a complex operator gives complex128 as before.

Values against numpy's dense product of the real matrix (in float64: its error is about
N·ε·‖Φ‖‖x‖, so the tolerance is 1e-13 normwise, the crate's contract, plus that), and against
the complex path on the same data.
"""

import numpy as np
import pytest
import scipy.linalg

import lambdacirc as lc

RNG = np.random.default_rng(21)
LAMS = [1.0, -1.0, 0.5, 3.0, -7.0, 0.0, 1e-12, 1e12, -1e12, 1e-6]
SIZES = [1, 2, 5, 16, 17, 33, 64, 100, 128, 135, 257, 300, 4096]


def dense(m, lam):
    """The real λ-circulant as a real matrix: reference.dense's Toeplitz form built in float64
    (the same entries: the real parts of its complex products are these real products), so
    the N = 4096 cases build 128 MiB instead of a complex matrix and its copy."""
    m = np.asarray(m, dtype=np.float64)
    return scipy.linalg.toeplitz(np.concatenate((m[:1], lam * m[:0:-1])), m)


def err(got, want):
    w = np.linalg.norm(want)
    return np.linalg.norm(got - want) / (w if w > 0 else 1.0)


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("lam", LAMS)
def test_values_and_dtype(n, lam):
    m = RNG.standard_normal(n)
    x = RNG.standard_normal(n)
    op = lc.LambdaCirculant(m, lam=lam)
    assert op.is_real
    d = dense(m, lam)
    tol = 1e-13 + 4 * n * np.finfo(float).eps
    for got, want in [
        (op @ x, d @ x),
        (x @ op, x @ d),
        (op.matvec(x), d @ x),
        (op.rmatvec(x), d.T @ x),
        (op.tmatvec(x), d.T @ x),
        (op.apply(x, trans="H"), d.T @ x),
    ]:
        assert got.dtype == np.float64 and got.shape == (n,)
        assert err(got, want) <= tol, (n, lam, err(got, want))
    # The complex path on the same data: complex128, the same values.
    yc = op @ x.astype(np.complex128)
    assert yc.dtype == np.complex128
    assert err(op @ x, yc.real) <= 2e-13 + tol
    assert np.all(yc.imag == 0) or np.linalg.norm(yc.imag) <= tol * np.linalg.norm(yc)


@pytest.mark.parametrize("dtype", [np.float64, np.float32, np.int64, np.int32, np.uint8, bool])
def test_real_input_dtypes_give_float64(dtype):
    op = lc.LambdaCirculant([1.0, 2.0, 3.0, 4.0], lam=-2.0)
    x = np.array([1, 0, 1, 1]).astype(dtype)
    y = op @ x
    assert y.dtype == np.float64
    np.testing.assert_allclose(y, dense(np.array([1.0, 2, 3, 4]), -2.0) @ x.astype(float), rtol=1e-14, atol=1e-14)
    # Lists of Python numbers too.
    assert (op @ [1, 0, 1, 1]).dtype == np.float64
    assert (op @ [1.0, 0.0, 1.0, 1.0]).dtype == np.float64


def test_complex_data_stays_complex():
    x = np.array([1.0, 2.0, 3.0])
    # A complex operator: complex128 even for real x.
    op = lc.LambdaCirculant([1.0, 2.0j, 3.0], lam=1.0)
    assert not op.is_real
    assert (op @ x).dtype == np.complex128
    # A complex λ.
    op = lc.LambdaCirculant([1.0, 2.0, 3.0], lam=1j)
    assert not op.is_real and (op @ x).dtype == np.complex128
    # A real operator, complex x (even with zero imaginary parts): complex128.
    op = lc.LambdaCirculant([1.0, 2.0, 3.0], lam=2.0)
    assert op.is_real
    assert (op @ x.astype(complex)).dtype == np.complex128
    assert (op @ [1.0, 2.0j, 3.0]).dtype == np.complex128
    assert op.apply(x.astype(np.complex64)).dtype == np.complex128
    # Solves and the algebra are unchanged.
    assert op.solve(x.astype(complex)).dtype == np.complex128
    assert (op @ op).is_real


@pytest.mark.parametrize("lam", [1.0, -1.0, 1e-6, 0.0])
def test_batches_and_axes(lam):
    n = 64
    m = RNG.standard_normal(n)
    op = lc.LambdaCirculant(m, lam=lam)
    d = dense(m, lam)
    X = RNG.standard_normal((3, n, 5))
    y = op @ X
    assert y.dtype == np.float64 and y.shape == (3, n, 5)
    np.testing.assert_allclose(y, np.einsum("jk,bkc->bjc", d, X), atol=1e-12)
    R = RNG.standard_normal((4, n))
    np.testing.assert_allclose(op.apply(R), R @ d.T, atol=1e-12)
    np.testing.assert_allclose(R @ op, R @ d, atol=1e-12)
    Y = op.apply(X, axis=1, trans="T")
    np.testing.assert_allclose(Y, np.einsum("kj,bkc->bjc", d, X), atol=1e-12)
    # A Fortran-ordered matrix and a strided view read the same values.
    F = np.asfortranarray(RNG.standard_normal((n, 7)))
    np.testing.assert_allclose(op @ F, d @ F, atol=1e-12)
    np.testing.assert_allclose(op @ F[:, ::2], d @ F[:, ::2], atol=1e-12)


def test_out_rules():
    n = 40
    m = RNG.standard_normal(n)
    op = lc.LambdaCirculant(m, lam=-1.0)
    x = RNG.standard_normal((3, n))
    # A float64 out takes the real result.
    out = np.empty((3, n))
    r = op.apply(x, out=out)
    assert r is out
    np.testing.assert_allclose(out, x @ dense(m, -1.0).T, atol=1e-12)
    out1 = np.empty(n)
    assert op.matvec(x[0], out=out1) is out1
    # A complex128 out keeps the complex product (as before).
    outc = np.empty((3, n), dtype=np.complex128)
    assert op.apply(x, out=outc) is outc
    np.testing.assert_allclose(outc.real, out, atol=1e-12)
    # Wrong shape or dtype: clear errors.
    with pytest.raises(ValueError, match=r"out has shape \(3, 39\)"):
        op.apply(x, out=np.empty((3, n - 1)))
    with pytest.raises(TypeError, match="complex128"):
        op.apply(x, out=np.empty((3, n), dtype=np.float32))
    # A complex operator with a float64 out: the complex path's error.
    opc = lc.LambdaCirculant(m + 1j, lam=-1.0)
    with pytest.raises(TypeError, match="complex128"):
        opc.apply(x, out=np.empty((3, n)))


def test_errors():
    op = lc.LambdaCirculant([1.0, 2.0, 3.0], lam=0.5)
    with pytest.raises(ValueError, match="N = 3"):
        op @ np.ones(4)
    with pytest.raises(ValueError, match="N = 3"):
        np.ones((2, 4)) @ op
    with pytest.raises(ValueError, match="scalar"):
        op @ np.float64(2.0)
    with pytest.raises(ValueError, match=r"x\[1\]|index 1|NaN|non-finite"):
        op @ np.array([1.0, np.nan, 2.0])
    with pytest.raises(ValueError, match="matvec takes one vector"):
        op.matvec(np.ones((3, 2)))
    with pytest.raises(ValueError, match="axis"):
        op.apply(np.ones((3, 2)), axis=1)


def test_extreme_values():
    n = 128
    m = RNG.standard_normal(n) * 1e150
    x = RNG.standard_normal(n) * 1e-150
    for lam in [1.0, -1.0, 1e-12, 1e12]:
        op = lc.LambdaCirculant(m, lam=lam)
        y = op @ x
        want = (dense(m / 1e150, lam) @ (x * 1e150))
        assert y.dtype == np.float64
        assert err(y, want) <= 1e-13, lam
        assert np.all(np.isfinite(op @ (x * 1e-150)))


def test_linear_operator():
    pytest.importorskip("scipy")
    from scipy.sparse.linalg import cg

    n = 64
    m = np.zeros(n)
    m[0], m[1], m[-1] = 4.0, -1.0, -1.0
    op = lc.LambdaCirculant(m, lam=1.0)
    lo = op.aslinearoperator()
    assert lo.dtype == np.float64
    x = RNG.standard_normal(n)
    assert lo.matvec(x).dtype == np.float64
    assert lo.rmatvec(x).dtype == np.float64
    assert (lo @ RNG.standard_normal((n, 3))).dtype == np.float64
    assert lo.matvec(x.astype(complex)).dtype == np.complex128
    sol, info = cg(lo, x, rtol=1e-12)
    assert info == 0 and sol.dtype == np.float64
    np.testing.assert_allclose(dense(m, 1.0) @ sol, x, atol=1e-9)
    assert lc.LambdaCirculant(m + 0j, lam=1j).aslinearoperator().dtype == np.complex128
