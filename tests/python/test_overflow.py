"""Products: no NaN from finite input (overflow gives ±inf, huge entries and
extreme scales stay accurate), and the messages of from_first_column with a tiny λ.

References: numpy's dense product where it is exact enough, or the O(1) problem scaled by
powers of two (exact), compared normwise with the products' contract, 1e-13 relative to
‖Φx‖ (the table in docs/contract.md; measured ~1e-15).
"""

import numpy as np
import pytest

import lambdacirc as lc
from reference import PROD_TOL as TOL


def no_nan(a):
    return not np.isnan(a.real).any() and not np.isnan(a.imag).any()


@pytest.mark.parametrize("n", [8, 64, 97, 1000])
def test_overflowing_products_are_infinite(n):
    # An unscaled kernel gives all NaN; numpy's dense product is +inf in every component
    # (64e308).
    y = lc.LambdaCirculant(np.full(n, 1e308)) @ np.ones(n)
    assert no_nan(y)
    assert np.all(y.real == np.inf)
    # lam = 1e308 overflowed while the kernel was built: rows j >= 1 sum lam*m_d >= 1e308.
    y = lc.LambdaCirculant(np.arange(float(n)), 1e308) @ np.ones(n)
    assert no_nan(y)
    assert np.isfinite(y[0]) and np.all(y[1:].real == np.inf)


@pytest.mark.parametrize("n", [8, 64, 97, 1000])
@pytest.mark.parametrize("lam", [1.0, -1.0, 1e-8, 1e8, 0.3 + 0.4j])
# 2^(a+b)·|λ|·N·|m||x| < 2^1000 for |λ| ≤ 1e8 (2^27): the exact results fit.
@pytest.mark.parametrize("a,b", [(960, 0), (0, 960), (-1000, 960), (960, -1060), (-1060, 1000)])
def test_extreme_scales_are_accurate(n, lam, a, b):
    rng = np.random.default_rng(n)
    m = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    x = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    ms, xs = np.ldexp(m.real, a) + 1j * np.ldexp(m.imag, a), np.ldexp(x.real, b) + 1j * np.ldexp(x.imag, b)
    # The operator as stored (rounded once into the subnormals) and its O(1) image, exactly.
    m1 = np.ldexp(ms.real, -a) + 1j * np.ldexp(ms.imag, -a)
    x1 = np.ldexp(xs.real, -b) + 1j * np.ldexp(xs.imag, -b)
    want = lc.LambdaCirculant(m1, lam).to_dense() @ x1
    got = lc.LambdaCirculant(ms, lam) @ xs
    assert no_nan(got)
    got1 = np.ldexp(got.real, -(a + b)) + 1j * np.ldexp(got.imag, -(a + b))
    # Dense reference error ≤ N·ε·‖Φ‖‖x‖ ≈ 1e-13 relative at N = 1000 with |λ| = 1e8 rows:
    # allow that on top of the products' own 1e-13.
    assert np.linalg.norm(got1 - want) <= 2 * TOL * max(1.0, n / 100) * np.linalg.norm(want)


def test_eigenvalues_of_huge_entries():
    mu = lc.LambdaCirculant(np.full(64, 1e308)).eigenvalues()
    assert no_nan(mu)
    assert mu[0].real == np.inf and np.all(np.isfinite(mu[1:]))


def test_from_first_column_with_tiny_lambda():
    with pytest.raises(ValueError, match="1/lambda overflows"):
        lc.LambdaCirculant.from_first_column([1, 2], 1e-320)
    psi = lc.LambdaCirculant.from_first_column([1, 2], 1e-200)
    assert psi.lam == pytest.approx(1e200, rel=1e-15)
    assert np.allclose(psi.first_column, [1, 2], rtol=1e-15, atol=0)
