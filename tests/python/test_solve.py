"""Issue 17 §1 from Python: ``solve``, ``inv()`` and ``** -k`` are backward stable for every λ
and every scale of the entries, exact under power-of-two scaling, and raise
``numpy.linalg.LinAlgError`` rather than return an unfinished iterate.

Backward error η = ‖Φx − b‖₂/(‖Φ‖₂‖x‖₂), with the residual in extended precision (the dense
product in numpy's long double; its error ≈ ε_ld·N‖Φ‖‖x‖ is 2000× below the bound) and ‖Φ‖₂
from numpy's SVD. The contract is η ≤ 3·N·ε (``lambdacirc.solve``'s ``BACKWARD_ERROR_C``).
Each case failed on the code before this change (NaN, a wrong answer, or η up to 4.5e-7).
"""

import numpy as np
import pytest

import lambdacirc as lc
from reference import dense

LC = lc.LambdaCirculant
EPS = np.finfo(float).eps
C_BACKWARD = 3.0


def eta(a, x, b):
    """Normwise backward error with the residual in long double (real and imaginary parts
    separately, since numpy has no complex long-double matmul in every build)."""
    ar, ai = a.real.astype(np.longdouble), a.imag.astype(np.longdouble)
    xr, xi = x.real.astype(np.longdouble), x.imag.astype(np.longdouble)
    rr = ar @ xr - ai @ xi - b.real
    ri = ar @ xi + ai @ xr - b.imag
    r = np.sqrt(np.sum(rr * rr + ri * ri))
    return float(r) / (np.linalg.norm(a, 2) * np.linalg.norm(x))


LAMBDAS = [0, 1e-12, 1e-8, 1e-4, 1e-2, 0.5, -1, 1, 1e2, 1e4, 1e8, 1e12, -1e9,
           1e6 * np.exp(0.3j), 1e10 * np.exp(-2j)]


@pytest.mark.parametrize("n", [17, 64, 97, 256])
@pytest.mark.parametrize("lam", LAMBDAS)
def test_sweep_backward_error(n, lam):
    rng = np.random.default_rng([17, n, LAMBDAS.index(lam)])
    m = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    m[0] += 3 * np.sqrt(n)
    b = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    a = dense(m, lam)
    kappa = np.linalg.cond(a)
    try:
        x = LC(m, lam=lam).solve(b)
    except np.linalg.LinAlgError:
        # Only allowed beyond the issue's κ < 1e13.
        assert kappa >= 1e13
        return
    e = eta(a, x, b)
    e_lu = eta(a, np.linalg.solve(a, b), b)
    assert e <= C_BACKWARD * n * EPS, (kappa, e, e_lu)


def test_large_negative_lambda_forward_error_like_lu():
    """N = 64, λ = −1e9 (κ ≈ 1e10): forward error 0.62 before, against LU's 4.8e-10. Both are
    backward stable now, so both forward errors are ≲ κ·3Nε; 100× LU's plus that covers it."""
    n, lam = 64, -1e9
    rng = np.random.default_rng(64)
    m = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    m[0] += 3 * np.sqrt(n)
    a = dense(m, lam)
    x0 = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    b = a @ x0
    x = LC(m, lam=lam).solve(b)
    x_lu = np.linalg.solve(a, b)
    fe = np.linalg.norm(x - x0) / np.linalg.norm(x0)
    fe_lu = np.linalg.norm(x_lu - x0) / np.linalg.norm(x0)
    # b = a @ x0 is itself rounded (relative ε): part of both forward errors.
    assert fe <= 100 * fe_lu + np.linalg.cond(a) * C_BACKWARD * n * EPS, (fe, fe_lu)


def test_issue_scale_cases():
    assert LC([1e155]).solve([1e155]).tolist() == [1.0]
    x = LC([1e-170]).solve([1.0])
    assert abs(x[0] / 1e170 - 1) <= 4 * EPS  # one division, rounded at most twice
    for s in [1e-160, 1e-170, 1e-300, 1e300]:
        r = LC([s]).inv().first_row[0]
        assert abs(r * s - 1) <= 4 * EPS, (s, r)
    op = LC([1e-300, 1, 0], 0)
    x = op.solve([1, 0, 0])
    assert abs(x[0] / 1e300 - 1) <= 4 * EPS and x[1] == 0 and x[2] == 0
    # The exact solution (−1e600 in the middle entry) overflows: an error, never NaN.
    with pytest.raises((OverflowError, ValueError, ArithmeticError)):
        op.solve([0, 0, 1])


@pytest.mark.parametrize("lam", [0, 1e-8, 0.5, 1, -1, 1j, 1e4, 1e8])
@pytest.mark.parametrize("s", [1e200, 1e-200])
def test_banded_scaled_1e200(lam, s):
    """NaN for every λ before. s·m rounds each entry once (relative ε), amplified by
    κ(Φ) ≤ 1e3 for this band: 1e3·N·ε is the tolerance."""
    n = 64
    m = np.zeros(n)
    m[[0, 1, 2, n - 1]] = [4, -1, 0.5, -1]
    b = np.random.default_rng(200).standard_normal(n)
    x0 = LC(m, lam=lam).solve(b)
    x = LC(m * s, lam=lam).solve(b)
    assert np.all(np.isfinite(x))
    assert np.linalg.norm(x * s - x0) <= 1e3 * n * EPS * np.linalg.norm(x0)


@pytest.mark.parametrize("lam", [0, 1e-8, 1, -1e9, 1e6 * np.exp(0.3j)])
@pytest.mark.parametrize("k", [-700, -300, -1, 1, 300, 700])
def test_power_of_two_scaling_is_exact(lam, k):
    n = 64
    rng = np.random.default_rng([2, k + 1000])
    m = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    m[0] += 3 * np.sqrt(n)
    b = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    s = 2.0 ** k
    op, ops = LC(m, lam=lam), LC(m * s, lam=lam)
    np.testing.assert_array_equal(ops.solve(b), op.solve(b) / s)
    np.testing.assert_array_equal(ops.inv().first_row, op.inv().first_row / s)
    if abs(k) <= 300:
        np.testing.assert_array_equal((ops ** -2).first_row, (op ** -2).first_row / s**2)


@pytest.mark.parametrize("lam", [0, 1e-4, 1, -1, 1e4, 1e8])
def test_inv_and_negative_power_against_numpy(lam):
    """Each row of inv() is one backward-stable solve: ‖inv − Φ⁻¹‖ ≤ κ·3Nε·‖Φ⁻¹‖ against
    numpy's inverse (itself within κ·Nε)."""
    n = 64
    rng = np.random.default_rng(7)
    m = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    m[0] += 3 * np.sqrt(n)
    a = dense(m, lam)
    kappa = np.linalg.cond(a)
    ref = np.linalg.inv(a)
    tol = 2 * kappa * C_BACKWARD * n * EPS
    inv = LC(m, lam=lam).inv().to_dense()
    assert np.linalg.norm(inv - ref) <= tol * np.linalg.norm(ref)
    p = (LC(m, lam=lam) ** -2).to_dense()
    assert np.linalg.norm(p - ref @ ref) <= 2 * tol * np.linalg.norm(ref @ ref)


@pytest.mark.parametrize("lam", [0, 1e-300])
def test_ill_conditioned_result_is_certified_or_raises(lam):
    """λ ≈ 0, m = (0.5, 1, 0, …), N = 600 > DENSE_FALLBACK_MAX: κ ≈ 2^600 and the
    preconditioned refinement stagnates at once. The result is either certified (η ≤ 3Nε,
    which for this κ says nothing about the forward error, as for LU) or LinAlgError —
    never the stagnated iterate (the old code returned one with η = 2.9e-7 here)."""
    n = 600
    m = np.zeros(n)
    m[:2] = [0.5, 1]
    b = np.random.default_rng(600).standard_normal(n)
    try:
        x = LC(m, lam=lam).solve(b)
    except np.linalg.LinAlgError as e:
        assert "did not converge" in str(e)
        return
    assert eta(dense(m, lam), x, b) <= C_BACKWARD * n * EPS
