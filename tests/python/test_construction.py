"""Construction and attributes of ``lambdacirc.LambdaCirculant``: ``LambdaCirculant(m, lam)``
and its attributes (n, shape, dtype, lam, gamma, first_row), ``to_dense``, the operator owning
its data, the column convention ``LambdaCirculant.from_first_column``, and ``repr``.

References: ``reference.dense`` (the definition; entries exact or one rounded product λ·m_k,
so a few ulps per entry: 4ε–8ε), γ in mpmath at 40 digits (8ε), Ψ = Φ(c, λ)ᵀ built entrywise
(``_psi_reference``), and the products' contract ``PROD_TOL`` = 1e-13 normwise for Ψ's
products. Conversions of the inputs and bad input are in test_inputs.py.
"""

import cmath
import math
import re

import numpy as np
import pytest
from mpmath import mp

from cases import EPS, KINDS, LC, all_lams, apply, nonzero_lams, rng_for
from reference import PROD_TOL, _mpc, crandn, dense, dense_apply, relerr


# ---------------------------------------------------------------------------------------
# construction and attributes
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 7, 17, 100])
@all_lams
def test_attributes(n, lam):
    m = crandn(rng_for("attr", n, lam), n)
    op = LC(m, lam=lam)
    assert op.n == n and isinstance(op.n, int)
    assert op.shape == (n, n)
    assert op.dtype == np.complex128
    assert op.lam == complex(lam)
    fr = op.first_row
    assert isinstance(fr, np.ndarray) and fr.dtype == np.complex128 and fr.shape == (n,)
    np.testing.assert_array_equal(fr, m)
    # γ: the principal root. |λ|^(1/N) and the phase each carry a few ulps.
    g = op.gamma
    with mp.workdps(40):
        if lam == 0:
            ref = 0j
        else:
            lm = _mpc(lam)
            ref = complex(abs(lm) ** (mp.mpf(1) / n) * mp.expj(mp.arg(lm) / n))
    assert abs(complex(g) - ref) <= 8 * EPS * abs(ref)


@pytest.mark.parametrize("n", [1, 3, 8])
def test_gamma_of_minus_one_is_principal(n):
    # λ = −1: γ = e^{iπ/N} (not e^{−iπ/N}, not −1 for odd N).
    op = LC(np.ones(n), lam=-1.0)
    assert abs(op.gamma - cmath.exp(1j * math.pi / n)) < 4 * EPS


def test_default_lambda_is_one():
    m = [1.0, 2.0, 3.0]
    op = LC(m)
    assert op.lam == 1.0
    np.testing.assert_allclose(op.to_dense(), dense(m, 1.0), rtol=0, atol=0)


def test_state_is_not_shared_with_inputs_or_outputs():
    # The operator owns its data: mutating the input row or a returned first_row must not
    # change it ("zero-copy not observable").
    m = np.array([1.0, 2.0, 3.0, 4.0], dtype=np.complex128)
    op = LC(m, lam=0.5j)
    m[:] = 99
    np.testing.assert_array_equal(op.first_row, [1, 2, 3, 4])
    fr = op.first_row
    fr[:] = -7
    np.testing.assert_array_equal(op.first_row, [1, 2, 3, 4])
    np.testing.assert_allclose(op.to_dense(), dense([1, 2, 3, 4], 0.5j), rtol=1e-15, atol=0)


@pytest.mark.parametrize("n", [1, 2, 5, 16, 17])
@all_lams
def test_to_dense(n, lam):
    m = crandn(rng_for("dense", n, lam), n)
    d = LC(m, lam=lam).to_dense()
    assert isinstance(d, np.ndarray) and d.shape == (n, n) and d.dtype == np.complex128
    # Entries are m_k or one rounded product λ·m_k: at most ~1 ulp each.
    np.testing.assert_allclose(d, dense(m, lam), rtol=4 * EPS, atol=0)


# ---------------------------------------------------------------------------------------
# the column convention: from_first_column
# ---------------------------------------------------------------------------------------


def _psi_reference(c, lam):
    """Ψ[j,k] = c_{(j−k) mod N} (j ≥ k), λ·c_{(j−k) mod N} (j < k), built entrywise."""
    n = len(c)
    j, k = np.arange(n)[:, None], np.arange(n)[None, :]
    want = np.where(j < k, complex(lam) * c[(j - k) % n], c[(j - k) % n])
    np.testing.assert_allclose(want, dense(c, lam).T, rtol=4 * EPS, atol=0)  # i.e. Φ(c, λ)ᵀ
    return want


@pytest.mark.parametrize("n", [1, 2, 7, 17, 64, 100])
@nonzero_lams
def test_from_first_column_dense(n, lam):
    c = crandn(rng_for("fcol", n, lam), n)
    psi = LC.from_first_column(c, lam)
    assert isinstance(psi, LC) and psi.n == n
    want = _psi_reference(c, lam)
    got = psi.to_dense()
    # Stored as a (1/λ)-circulant with entries λ·c: a few ulps per entry.
    np.testing.assert_allclose(got, want, rtol=8 * EPS, atol=0)
    np.testing.assert_allclose(got[:, 0], c, rtol=8 * EPS, atol=0)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n", [1, 2, 7, 17, 64, 100])
@nonzero_lams
def test_from_first_column_products(kind, n, lam):
    # The 1e-13 product contract for Ψ. (For small λ, Ψ's row-convention form has a large
    # factor 1/λ and a dominant m_0 = c_0: the case of test_products_dominant_diagonal.)
    rng = rng_for("fcol-prod", n, lam)
    c, x = crandn(rng, n), crandn(rng, n)
    psi = LC.from_first_column(c, lam)
    err = relerr(apply(psi, kind, x), dense_apply(_psi_reference(c, lam), kind, x))
    assert err <= PROD_TOL, f"normwise relative error {err:.2e}"


def test_from_first_column_small_example():
    psi = LC.from_first_column([1.0, 2.0, 3.0], 0.5)
    np.testing.assert_allclose(
        psi.to_dense(), [[1.0, 1.5, 1.0], [2.0, 1.0, 1.5], [3.0, 2.0, 1.0]], rtol=1e-15, atol=0
    )


def test_from_first_column_lambda_zero_raises():
    with pytest.raises(ValueError):
        LC.from_first_column([1.0, 2.0, 3.0], 0)


# ---------------------------------------------------------------------------------------
# repr
# ---------------------------------------------------------------------------------------


def test_repr():
    op = LC([1.25, -2.5, 4.75], lam=0.5j)
    r = repr(op)
    assert "LambdaCirculant" in r
    assert re.search(r"\b3\b", r), r  # n
    assert "0.5" in r, r  # λ
    for v in ("1.25", "2.5", "4.75"):
        assert v in r, r


def test_repr_is_bounded():
    # 1000 entries at 17 significant digits made a 650-character repr; 6 significant digits
    # and at most 6 entries bound it (the longest numbers: negative, 3-digit exponents).
    z = -1.2345678901234567e-300 - 1.2345678901234567e300j
    op = LC(np.full(1000, z), lam=z)
    r = repr(op)
    assert len(r) <= 300, (len(r), r)
    assert r.count("-1.23457e-300-1.23457e+300j") == 7, r  # λ and 6 entries
    assert "n=1000" in r and "..." in r
    r = repr(LC([1.25, -2.5, 4.75], lam=complex(-1, -0.0)))
    assert r == "LambdaCirculant(n=3, lam=-1-0j, first_row=[1.25+0j, -2.5+0j, 4.75+0j])", r
