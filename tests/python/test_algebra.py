"""The operator algebra: Φ_a @ Φ_b, Φ_a ± Φ_b, s·Φ, −Φ, Φ / s, Φ**k, ``inv()`` and
Φ**−k, the transpose ``op.T`` and adjoint ``op.H``, and their errors (mismatched λ or N,
non-integer or huge exponents, overflow, non-finite or too-large scalars).

Contract: results match the dense products / sums / powers / inverse of ``reference.dense``
to ``ALG_TOL`` = 1e-12 in relative Frobenius norm (the numpy references are accurate to
≲ N·ε·(a few) ≈ 1e-13 at N ≤ 100; inverses on κ ≤ 3 matrices from ``cases.wellcond_row``).
Transpose and adjoint: a few ulps per entry (8ε) and the products' ``PROD_TOL``. The backward
stability of ``inv()`` and ``** -k`` is in test_solve.py.
"""

import cmath
import math

import numpy as np
import pytest

from cases import EPS, LC, SINGULAR_CASES, all_lams, assert_msg, nonzero_lams, rng_for, wellcond_row
from reference import PROD_TOL, crandn, dense, relerr


# ---------------------------------------------------------------------------------------
# products, sums, scalars and powers against the dense matrices
# ---------------------------------------------------------------------------------------


# Contract: results match the dense products / inverse to ≤ 1e-12 in relative Frobenius norm.
# The numpy references (matmul, matrix_power, inv of a κ ≤ 3 matrix) are accurate to
# ≲ N·ε·(a few) ≈ 1e-13 at N ≤ 100.
ALG_TOL = 1e-12


def _check_alg(result, lam, want):
    assert isinstance(result, LC)
    assert result.lam == complex(lam)
    got = result.to_dense()
    err = relerr(got, want)
    assert err <= ALG_TOL, f"relative Frobenius error {err:.2e}"


@pytest.mark.parametrize("n", [1, 2, 7, 17, 64, 100])
@all_lams
def test_product_sum_difference(n, lam):
    rng = rng_for("alg", n, lam)
    ma, mb = crandn(rng, n), crandn(rng, n)
    a, b = LC(ma, lam=lam), LC(mb, lam=lam)
    da, db = dense(ma, lam), dense(mb, lam)
    _check_alg(a @ b, lam, da @ db)
    _check_alg(b @ a, lam, db @ da)  # λ-circulants of one algebra commute
    _check_alg(a + b, lam, da + db)
    _check_alg(a - b, lam, da - db)


@pytest.mark.parametrize("n", [17, 64])
@all_lams
def test_product_dominant_diagonal(n, lam):
    # Products of two "I + small coupling" operators (see test_products_dominant_diagonal).
    rng = rng_for("alg-dom", n, lam)
    ma, mb = wellcond_row(rng, n, lam), wellcond_row(rng, n, lam)
    _check_alg(LC(ma, lam=lam) @ LC(mb, lam=lam), lam, dense(ma, lam) @ dense(mb, lam))


@pytest.mark.parametrize("s", [2, -0.5, 1.5 - 2j, np.complex128(0.25j), np.float64(3.0)], ids=str)
@pytest.mark.parametrize("lam", [0.0, -1.0, 1e12 * cmath.exp(2j)], ids=["0", "-1", "1e12e^2i"])
def test_scalar_multiple_and_negation(s, lam):
    m = crandn(rng_for("scal", lam), 17)
    op, d = LC(m, lam=lam), dense(m, lam)
    _check_alg(op * s, lam, complex(s) * d)
    if not isinstance(s, np.generic):  # a numpy scalar on the left is numpy's business
        _check_alg(s * op, lam, complex(s) * d)
    _check_alg(-op, lam, -d)


@pytest.mark.parametrize("k", [0, 1, 2, 3, 5])
@pytest.mark.parametrize("n", [1, 7, 64, 100])
@all_lams
def test_positive_powers(k, n, lam):
    m = crandn(rng_for("pow", n, lam), n) / math.sqrt(n)
    op = LC(m, lam=lam)
    _check_alg(op**k, lam, np.linalg.matrix_power(dense(m, lam), k))


def test_power_accepts_numpy_integer():
    m = crandn(rng_for("npint"), 7)
    _check_alg(LC(m, lam=0.3) ** np.int64(3), 0.3, np.linalg.matrix_power(dense(m, 0.3), 3))


@pytest.mark.parametrize("n", [1, 7, 17, 64, 100])
@all_lams
def test_inverse_and_negative_powers(n, lam):
    rng = rng_for("inv", n, lam)
    m = wellcond_row(rng, n, lam)
    op = LC(m, lam=lam)
    dinv = np.linalg.inv(dense(m, lam))
    _check_alg(op.inv(), lam, dinv)
    _check_alg(op**-1, lam, dinv)
    _check_alg(op**-3, lam, np.linalg.matrix_power(dinv, 3))
    _check_alg(op.inv() @ op, lam, np.eye(n))


@pytest.mark.parametrize("case", range(len(SINGULAR_CASES)))
def test_inverse_of_singular_raises(case):
    m, lam = SINGULAR_CASES[case]
    op = LC(m, lam=lam)
    with pytest.raises(np.linalg.LinAlgError):
        op.inv()
    with pytest.raises(np.linalg.LinAlgError):
        op**-2


def test_division_by_a_tiny_scalar_is_exact_where_it_fits():
    # 1/1e-320 overflows, but m_k / 1e-320 fits: each entry is divided directly, so the
    # result is numpy's own quotient up to one rounding (1e-320 is subnormal, so the
    # quotient is 1.0000113e20, not 1e20).
    m = np.array([1e-300, -2e-300])
    q = LC(m) / 1e-320
    np.testing.assert_allclose(q.first_row, m / 1e-320, rtol=2.3e-16)
    with pytest.raises(ValueError, match=r"the operator divided by the scalar overflows"):
        LC([1.0, 2.0]) / 1e-320


# ---------------------------------------------------------------------------------------
# transpose and adjoint
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 7, 17, 64, 100])
@nonzero_lams
def test_transpose_and_adjoint(n, lam):
    rng = rng_for("TH", n, lam)
    m, x = crandn(rng, n), crandn(rng, n)
    op = LC(m, lam=lam)
    d = dense(m, lam)
    t, h = op.T, op.H
    assert isinstance(t, LC) and isinstance(h, LC)
    assert t.n == n and h.n == n
    # Φᵀ is stored as a (1/λ)-circulant with entries λ·m: each entry of its dense form is
    # within a few ulps of Φᵀ's.
    np.testing.assert_allclose(t.to_dense(), d.T, rtol=8 * EPS, atol=0)
    np.testing.assert_allclose(h.to_dense(), d.conj().T, rtol=8 * EPS, atol=0)
    assert relerr(t @ x, d.T @ x) <= PROD_TOL
    assert relerr(h @ x, d.conj().T @ x) <= PROD_TOL
    assert relerr(t.T.to_dense(), d) <= 8 * EPS


@pytest.mark.parametrize("attr, use", [("T", "tmatvec"), ("H", "rmatvec")])
def test_transpose_adjoint_lambda_zero_raises(attr, use):
    # Φᵀ of an upper-triangular Toeplitz matrix is lower-triangular: no λ-circulant; the
    # error names the product that works, and that product is right.
    m = np.array([1.0, 2.0, 3.0])
    op = LC(m, lam=0)
    with pytest.raises(ValueError, match=use):
        getattr(op, attr)
    x = np.array([1.0, -2.0, 0.5j])
    d = dense(m, 0)
    want = d.T @ x if attr == "T" else d.conj().T @ x
    assert relerr(getattr(op, use)(x), want) <= PROD_TOL


def test_transpose_overflow_raises():
    with pytest.raises(ValueError, match="overflows"):
        LC([1.0, 2.0], lam=1e-310).T


# ---------------------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("opname", ["matmul", "add", "sub"])
@pytest.mark.parametrize(
    "lam_a,lam_b", [(1.0, -1.0), (0.0, 1e-12), (1j, -1j), (2.0, 0.5)], ids=["1|-1", "0|1e-12", "1j|-1j", "2|0.5"]
)
def test_algebra_lambda_mismatch(opname, lam_a, lam_b):
    a, b = LC([1.0, 2.0, 3.0], lam=lam_a), LC([4.0, 5.0, 6.0], lam=lam_b)
    f = {"matmul": lambda: a @ b, "add": lambda: a + b, "sub": lambda: a - b}[opname]
    with pytest.raises(ValueError) as ei:
        f()
    assert_msg(ei, r"(?i)lam|λ")


@pytest.mark.parametrize("opname", ["matmul", "add", "sub"])
def test_algebra_size_mismatch(opname):
    a, b = LC(np.ones(7) + 1, lam=0.5), LC(np.ones(9) + 1, lam=0.5)
    f = {"matmul": lambda: a @ b, "add": lambda: a + b, "sub": lambda: a - b}[opname]
    with pytest.raises(ValueError) as ei:
        f()
    assert_msg(ei, r"\b7\b", r"\b9\b")


@pytest.mark.parametrize("k", [1.5, 2.0, 0.5j, "2", None, [2]], ids=repr)
def test_power_non_integer(k):
    op = LC([2.0, 1.0, 0.5], lam=0.3)
    with pytest.raises((TypeError, ValueError)) as ei:
        op**k
    if isinstance(k, float):
        assert_msg(ei, r"(?i)int")


@pytest.mark.parametrize(
    "make",
    [
        pytest.param(lambda: LC([1e200, 1e200], lam=1.0) ** 2, id="power"),
        pytest.param(lambda: LC([1e200, 1e200], lam=1.0) @ LC([1e200, 1e200], lam=1.0), id="product"),
        pytest.param(lambda: LC([1e300, 1.0], lam=1.0) * 1e300, id="scale"),
        pytest.param(lambda: LC([1.7e308, 1.0], lam=1.0) + LC([1.7e308, 1.0], lam=1.0), id="sum"),
    ],
)
def test_algebra_overflow_is_reported(make):
    # A result that overflows float64 must be an error, never an operator holding inf/NaN.
    with pytest.raises((ValueError, OverflowError, ArithmeticError)):
        make()


@pytest.mark.parametrize("s", [float("nan"), float("inf"), complex(0, float("nan"))], ids=repr)
def test_scalar_non_finite(s):
    op = LC([1.0, 2.0], lam=1.0)
    with pytest.raises(ValueError) as ei:
        op * s
    assert_msg(ei, r"(?i)nan|inf|finite")
    with pytest.raises(ValueError):
        s * op


def test_matmul_with_non_numeric_raises_typeerror():
    op = LC([1.0, 2.0], lam=1.0)
    with pytest.raises(TypeError):
        op @ "ab"
    with pytest.raises(TypeError):
        op @ None
    with pytest.raises(TypeError):
        op + 1.0
    with pytest.raises(TypeError):
        op * "x"


def test_scalar_too_large_for_a_double():
    with pytest.raises(OverflowError, match=r"s = 1000000000.*too large for a double"):
        LC([1.0, 2.0]) * 10**400
    with pytest.raises(OverflowError, match=r"too large for a double"):
        10**400 * LC([1.0, 2.0])


def test_power_exponent_named():
    op = LC([2.0, 1.0, 0.0])
    with pytest.raises(ValueError, match=r"exponent k = 1000000000000000000000000000000 does not fit"):
        op ** (10**30)
    with pytest.raises(ValueError, match=r"i64::MIN|out of range"):
        op ** -(2**63)
    # A huge exponent that fits: 63 squarings, then a result or a clear overflow error.
    with pytest.raises(ValueError, match=r"overflow"):
        op ** (2**62)
    assert np.all(np.isfinite((LC([0.5, 0.25, 0.0]) ** (2**62)).first_row))


def test_division_by_zero_is_named():
    with pytest.raises(ValueError, match=r"division of an operator by the scalar 0"):
        LC([1.0, 2.0]) / 0
