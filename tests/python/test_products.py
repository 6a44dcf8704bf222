"""The products Φx, Φᴴx and Φᵀx (``op @ x``, ``op.matvec``, ``op.rmatvec``, ``x @ op``,
``op.apply``), one vector and batches, ``out=``, the scipy LinearOperator view, and the kernel
chosen for small N. numpy's ``@`` semantics for every shape are in test_matmul.py.

Contract: normwise relative error ≤ ``PROD_TOL`` = 1e-13 against an exact reference
(reference.py). The reference is the dense numpy product ``dense_apply`` (its own error is
10× inside the tolerance for these data), the 40-digit direct product ``mp_apply`` for the
extreme λ, or the exact column/row of Φ for unit vectors (there the bound is relative to
‖Φ‖₂‖e_k‖, the attainable one). Products that run the same kernel on the same values agree
to a few ulps (2ε–4ε) or bit for bit.
"""

import cmath
import functools

import numpy as np
import pytest
import scipy.sparse.linalg as spla

import lambdacirc as lc
from cases import EPS, KINDS, LC, SIZES, all_lams, apply, rng_for, wellcond_row
from reference import PROD_TOL, crandn, dense, dense_apply, mp_apply, relerr


# ---------------------------------------------------------------------------------------
# one vector, every λ and N
# ---------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=2)
def _product_case(family, n, lam):
    """(m, dense Φ) for one (N, λ), shared by the four product kinds (kind varies fastest)."""
    rng = rng_for("prod", family, n, lam)
    m = crandn(rng, n) if family == "random" else wellcond_row(rng, n, lam)
    return m, dense(m, lam)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n", SIZES)
@all_lams
def test_products(kind, n, lam):
    m, a = _product_case("random", n, lam)
    x = crandn(rng_for("prod-x", kind, n, lam), n)
    op = LC(m, lam=lam)
    y = apply(op, kind, x)
    assert isinstance(y, np.ndarray) and y.shape == (n,) and y.dtype == np.complex128
    assert np.all(np.isfinite(y))
    err = relerr(y, dense_apply(a, kind, x))
    assert err <= PROD_TOL, f"normwise relative error {err:.2e}"


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n", [2, 7, 17, 64, 100, 257, 1000])
@all_lams
def test_products_dominant_diagonal(kind, n, lam):
    # Same contract for a structured row: |m_0| = 2 dominates and every other entry, also
    # when multiplied by λ, is ≤ 1/N (wellcond_row). Then ‖Φ‖ ≈ 2 whatever λ is, so the
    # product's error must be ~ε‖Φ‖‖x‖, not ~ε·|λ|·‖m‖‖x‖. This is the shape of the usual
    # "I + small coupling" operators, e.g. ParaDiag α-circulants with small α, which in the
    # row convention are (1/α)-circulants with a dominant m_0.
    m, a = _product_case("dominant", n, lam)
    x = crandn(rng_for("prod-dom-x", kind, n, lam), n)
    err = relerr(apply(LC(m, lam=lam), kind, x), dense_apply(a, kind, x))
    assert err <= PROD_TOL, f"normwise relative error {err:.2e}"


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n", [17, 64, 100])
@pytest.mark.parametrize("lam", [0.0, 1.0, -1j, 1e-12, 1e4, 1e8, 1e12, -1e12], ids=["0", "1", "-1j", "1e-12", "1e4", "1e8", "1e12", "-1e12"])
def test_products_unit_vectors(kind, n, lam):
    # Φe_k, Φᴴe_k, e_kᵀΦ are a column or a row of Φ: the dense reference is exact here.
    # An FFT-based product is backward stable: its error is a few ε·‖Φ‖·‖x‖. For random x
    # that is ≈ ε‖y‖ (the contract tested above), but a unit vector can pick a column 1e12
    # times smaller than ‖Φ‖ (|λ| = 1e12: the unwrapped column e_{N-1} has no λ in it), so
    # here the 1e-13 bound is stated relative to ‖Φ‖₂‖e_k‖, the attainable normwise bound.
    rng = rng_for("unit", kind, n, lam)
    m = crandn(rng, n)
    op, a = LC(m, lam=lam), dense(m, lam)
    scale = np.linalg.norm(a, 2)
    for k in (0, 1, n - 1):
        e = np.zeros(n, dtype=complex)
        e[k] = 1
        want = dense_apply(a, kind, e)
        err = np.linalg.norm(apply(op, kind, e) - want) / scale
        assert err <= PROD_TOL, f"e_{k}: error relative to ‖Φ‖ {err:.2e}"


MP_CASES = (
    [(n, lam) for n in (7, 31) for lam in (0.0, 1e-12, 1e12)]
    + [(31, -1e12), (31, 1e12 * cmath.exp(2j)), (31, -1e-12), (64, 1e-12), (64, 1e12)]
    + [(64, 1e-4), (64, cmath.exp(0.7j)), (64, -1.0), (100, 1e8), (17, 0.0), (17, 1e12)]
)


@pytest.mark.parametrize("kind", ["matmul", "rmatvec", "rmatmul"])
@pytest.mark.parametrize("n,lam", MP_CASES, ids=[f"n{n}-lam{lam:.3g}" for n, lam in MP_CASES])
def test_products_against_mpmath(kind, n, lam):
    # Same 1e-13 contract against the exact (40-digit) direct product.
    rng = rng_for("mp", kind, n, lam)
    m, x = crandn(rng, n), crandn(rng, n)
    y = apply(LC(m, lam=lam), kind, x)
    err = relerr(y, mp_apply(m, lam, x, kind))
    assert err <= PROD_TOL, f"normwise relative error {err:.2e}"


@pytest.mark.parametrize("n", [1, 7, 64, 100])
@pytest.mark.parametrize("lam", [0.0, 1.0, 1e-12, -1e12, 1j], ids=["0", "1", "1e-12", "-1e12", "1j"])
def test_matvec_method_equals_matmul(n, lam):
    rng = rng_for("mv=mm", n, lam)
    op, x = LC(crandn(rng, n), lam=lam), crandn(rng, n)
    # Same operation, same kernel: agree to rounding.
    assert relerr(op.matvec(x), op @ x) <= 2 * EPS


@pytest.mark.parametrize("kind", KINDS)
def test_rmatmul_with_list_input(kind):
    # A Python list x: `x @ op` reaches op.__rmatmul__ directly.
    rng = rng_for("list", kind)
    m, x = crandn(rng, 7), crandn(rng, 7)
    y = apply(LC(m, lam=-1j), kind, x.tolist())
    assert relerr(y, dense_apply(dense(m, -1j), kind, x)) <= PROD_TOL


@pytest.mark.parametrize("kind", KINDS)
def test_real_operator_real_vector(kind):
    # Integer data with λ = −1: every product is an exact small integer vector.
    m = np.array([3, -1, 4, 1, -5, 9, 2])
    x = np.array([2, 7, -1, 8, 2, -8, 1])
    y = apply(LC(m, lam=-1), kind, x)
    np.testing.assert_allclose(y, dense_apply(dense(m, -1), kind, x), rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------
# batches (of vectors along the last axis; see cases.apply) and out=
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n", [1, 7, 17, 64, 100])
@pytest.mark.parametrize("lam", [0.0, 1.0, -1j, 1e-8, 1e12], ids=["0", "1", "-1j", "1e-8", "1e12"])
def test_batched_products(kind, n, lam):
    rng = rng_for("batch", kind, n, lam)
    m, x = crandn(rng, n), crandn(rng, 3, 4, n)
    op = LC(m, lam=lam)
    y = apply(op, kind, x)
    assert y.shape == (3, 4, n) and y.dtype == np.complex128
    # A batch runs the same kernel as single vectors: agreement to a few ulps (not asserted
    # bit-for-bit, in case a batched kernel orders its sums differently).
    for i in range(3):
        for j in range(4):
            assert relerr(y[i, j], apply(op, kind, x[i, j])) <= 4 * EPS
    assert relerr(y, dense_apply(dense(m, lam), kind, x)) <= PROD_TOL


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("shape", [(1, 7), (5, 7), (2, 1, 3, 7), (0, 7), (3, 0, 7)])
def test_batch_shapes(kind, shape):
    rng = rng_for("bshape", kind, shape)
    m, x = crandn(rng, 7), crandn(rng, *shape)
    y = apply(LC(m, lam=0.1), kind, x)
    assert y.shape == shape
    if x.size:
        assert relerr(y, dense_apply(dense(m, 0.1), kind, x)) <= PROD_TOL


def test_out_parameter_reuses_the_array():
    rng = np.random.default_rng(12)
    m = rng.standard_normal(64) + 1j * rng.standard_normal(64)
    op = LC(m, lam=-1)
    x = rng.standard_normal((3, 64)) + 0j
    for trans in ("N", "T", "H"):
        for axis, xx in ((-1, x), (0, x.T.copy())):  # rows, and columns (the gathered layout)
            out = np.empty_like(xx)
            got = op.apply(xx, axis=axis, trans=trans, out=out)
            assert got is out
            assert np.array_equal(out, op.apply(xx, axis=axis, trans=trans))
    for meth in ("matvec", "rmatvec", "tmatvec"):
        for xx in (x[0], x[0].reshape(64, 1)):
            out = np.empty_like(xx)
            assert getattr(op, meth)(xx, out=out) is out
            assert np.array_equal(out, getattr(op, meth)(xx))
    with pytest.raises(ValueError, match=r"\(3, 63\)"):
        op.apply(x, out=np.empty((3, 63), complex))
    with pytest.raises(ValueError, match="shares memory"):
        op.apply(x, out=x)  # shares memory with the input
    # Overlapping without being the same array, below and above the size that releases the
    # GIL (reads of small arrays skip rust-numpy's borrow tracking, so this check is ours).
    for n in (64, 1 << 12):
        buf = np.zeros(n + 1, complex)
        with pytest.raises(ValueError, match="shares memory"):
            LC(crandn(rng, n), lam=-1).matvec(buf[:n], out=buf[1:])
    with pytest.raises(TypeError, match="float64"):
        op.apply(x, out=np.empty((3, 64)))  # float64, not complex128
    with pytest.raises(ValueError, match="C-contiguous"):
        op.apply(x, out=np.empty((64, 3), complex).T)  # not C-contiguous


# ---------------------------------------------------------------------------------------
# scipy LinearOperator
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 7, 64, 100])
@pytest.mark.parametrize("lam", [0.0, 1.0, -1j, 1e-12, 1e8], ids=["0", "1", "-1j", "1e-12", "1e8"])
def test_aslinearoperator(n, lam):
    rng = rng_for("linop", n, lam)
    m = crandn(rng, n)
    d = dense(m, lam)
    lo = LC(m, lam=lam).aslinearoperator()
    assert isinstance(lo, spla.LinearOperator)
    assert lo.shape == (n, n) and lo.dtype == np.complex128
    x, xs = crandn(rng, n), crandn(rng, n, 3)
    assert relerr(lo.matvec(x), d @ x) <= PROD_TOL
    assert relerr(lo.rmatvec(x), d.conj().T @ x) <= PROD_TOL
    assert relerr(lo @ x, d @ x) <= PROD_TOL
    assert relerr(lo.H @ x, d.conj().T @ x) <= PROD_TOL
    assert relerr(lo.matmat(xs), d @ xs) <= PROD_TOL
    assert relerr(lo.rmatmat(xs), d.conj().T @ xs) <= PROD_TOL
    assert relerr(lo @ xs, d @ xs) <= PROD_TOL


@pytest.mark.parametrize("n", [7, 64])
def test_aslinearoperator_column_vector(n):
    # scipy's LinearOperator.matvec accepts (N,) and (N, 1) and hands the (N, 1) array to the
    # user matvec; the result must come back as (N, 1).
    rng = rng_for("linop-col", n)
    m, x = crandn(rng, n), crandn(rng, n, 1)
    lo = LC(m, lam=0.5j).aslinearoperator()
    y = lo.matvec(x)
    assert y.shape == (n, 1)
    assert relerr(y, dense(m, 0.5j) @ x) <= PROD_TOL
    y = lo.rmatvec(x)
    assert y.shape == (n, 1)
    assert relerr(y, dense(m, 0.5j).conj().T @ x) <= PROD_TOL


@pytest.mark.parametrize("lam", [1.0, -1j, 0.0, 1e12], ids=["1", "-1j", "0", "1e12"])
def test_gmres_with_linear_operator(lam):
    n = 100
    rng = rng_for("gmres", lam)
    m = wellcond_row(rng, n, lam)
    b = crandn(rng, n)
    lo = LC(m, lam=lam).aslinearoperator()
    # κ ≤ 3: unrestarted GMRES converges in a few dozen steps; the cap keeps a failing
    # operator from running for long.
    x, info = spla.gmres(lo, b, rtol=1e-13, atol=0.0, restart=n, maxiter=2)
    assert info == 0
    # Residual ≤ 1e-13‖b‖ and κ ≤ 3 ⇒ forward error ≤ 3e-13 (plus GMRES rounding).
    assert relerr(x, np.linalg.solve(dense(m, lam), b)) <= 1e-11


# ---------------------------------------------------------------------------------------
# the kernel chosen for small N (the cases straddle the private tuning thresholds
# DIRECT_MAX and DIRECT_CONVOLUTION_MAX, read from lambdacirc._core._thresholds())
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "n, lam, method",
    [
        (16, 1.0, "direct"),
        (16, 1e-8, "direct"),
        (31, 1.0, "direct"),  # not 7-smooth: the direct sum replaces the convolution
        (32, 1e-8, "direct"),  # κ(D) > 100: likewise
        (32, 1.0, "diagonal"),
        (33, 1.0, "convolution"),
        (64, 1e-8, "convolution"),
    ],
)
def test_method_selection_and_its_products(n, lam, method):
    from lambdacirc import _core

    t = _core._thresholds()
    assert (t["DIRECT_MAX"], t["DIRECT_CONVOLUTION_MAX"]) == (16, 32), "retuned: move the cases"
    rng = np.random.default_rng(n)
    m = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    op = lc.LambdaCirculant(m, lam=lam)
    assert op.method == method
    x = rng.standard_normal((3, n)) + 1j * rng.standard_normal((3, n))
    a = op.to_dense()
    # Sums of N ≤ 64 terms, each ≤ max|Φ|·|x|: 1e-13 relative to ‖Φ‖‖x‖ is the contract.
    pairs = [
        (op.apply(x), x @ a.T),
        (op.apply(x, trans="T"), x @ a),
        (op.apply(x, trans="H"), x @ a.conj()),
        (op @ x.T, a @ x.T),
        (x @ op, x @ a),
    ]
    for got, want in pairs:
        assert np.linalg.norm(got - want) <= 1e-13 * np.linalg.norm(a, 2) * np.linalg.norm(x)
