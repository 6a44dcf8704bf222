"""Toeplitz.from_symbol: the adaptive rule against closed forms, the number of points it
evaluates, and the exact real/Hermitian structure of real and even symbols."""

import numpy as np
import pytest

import lambdacirc as lc
from cases import theta4


def test_from_symbol_closed_forms():
    n = 200
    k = np.arange(1, n)
    t = lc.Toeplitz.from_symbol(theta4, n).first_column
    assert abs(t[0] - (np.pi**4 / 5 + 1)) < 1e-13
    assert np.max(np.abs(t[1:] - (-1.0) ** k * (4 * np.pi**2 / k**2 - 24 / k**4))) < 1e-13
    t = lc.Toeplitz.from_symbol(lambda th: th**2, n).first_column
    assert np.max(np.abs(t[1:] - 2 * (-1.0) ** k / k**2)) < 1e-13
    t = lc.Toeplitz.from_symbol(np.abs, n).first_column
    assert np.max(np.abs(t[1:] - ((-1.0) ** k - 1) / (np.pi * k**2))) < 1e-13
    # Called on float64 arrays, at most once per Romberg level (n small: a level is one
    # call), on the points of the levels reached only.
    calls = []

    def f(th):
        calls.append((th.dtype, th.size))
        return th**2

    lc.Toeplitz.from_symbol(f, 10)
    assert all(d == np.float64 for d, _ in calls) and 2 <= len(calls) <= 5


@pytest.mark.parametrize("n", [10, 5000, 2**18])
def test_from_symbol_analytic_symbol_stops_at_the_first_level(n):
    # 2 + cos θ: the trapezoid rule on the coarsest grid (M_0 = the power of two ≥
    # max(4n, 1024), 2n beyond 2^16) is exact to rounding, so the rule stops after one
    # refinement: f on the M_0 + 1 points of level 0 and the M_0 new ones of level 1 (two
    # FFTs of length M_0), against 16·M_0 + 1 points on one call before.
    m0 = max(n * (2 if n > 2**16 else 4), 1024)
    m0 = 1 << (m0 - 1).bit_length()
    sizes = []

    def f(th):
        sizes.append(th.size)
        return 2 + np.cos(th)

    T = lc.Toeplitz.from_symbol(f, n)
    assert sum(sizes) == 2 * m0 + 1
    want = np.zeros(n)
    want[0] = 2.0
    want[1:2] = 0.5
    # The FFT sums' rounding, ~ε·log M·max|f| (3e-16 measured).
    assert np.max(np.abs(T.first_column - want)) < 1e-14
    assert T.is_real


def _kinked_exact(name, n):
    # Closed forms (by parts; checked against mpmath): θ⁴ + 1: π⁴/5 + 1,
    # (−1)^k(4π²/k² − 24/k⁴); |θ|³ + 0.01: π³/4 + 0.01, (3π²(−1)^k/k² + 6(1 − (−1)^k)/k⁴)/π;
    # 2 + cos θ + |θ|: 2 + π/2, [k = 1]/2 + ((−1)^k − 1)/(πk²); θ²: π²/3, 2(−1)^k/k².
    k = np.arange(n, dtype=float)
    s = (-1.0) ** k
    kk = np.where(k == 0, 1.0, k)
    pi = np.pi
    t = {
        "theta4": s * (4 * pi**2 / kk**2 - 24 / kk**4),
        "abs3": (3 * pi**2 * s / kk**2 + 6 * (1 - s) / kk**4) / pi,
        "cos_abs": 0.5 * (k == 1) + (s - 1) / (pi * kk**2),
        "sq": 2 * s / kk**2,
    }[name]
    t[0] = {"theta4": pi**4 / 5 + 1, "abs3": pi**3 / 4 + 0.01, "cos_abs": 2 + pi / 2,
            "sq": pi**2 / 3}[name]
    return t


KINKED = {
    "theta4": theta4,
    "abs3": lambda th: np.abs(th) ** 3 + 0.01,
    "cos_abs": lambda th: 2 + np.cos(th) + np.abs(th),
    "sq": lambda th: th**2,
}


@pytest.mark.parametrize("name", sorted(KINKED))
@pytest.mark.parametrize("n", [4096, 2**17])
def test_from_symbol_kinks_at_zero_and_pi_stop_at_the_first_level(name, n):
    # Kinks at 0 or ±π: the endpoint-corrected rule (the piecewise cubic interpolant on
    # [−π, 0] and [0, π]) on the grids of levels 0 and 1, so f on 2·M_0 + 1 points as for
    # an analytic symbol (Romberg needed levels 3–4: 8·M_0 + 1 or 16·M_0 + 1 points).
    # Tolerance 1e-15·max|t| (the rule's TARGET; measured ≤ 1.7e-16·max|t|), every k.
    m0 = max(n * (2 if n > 2**16 else 4), 1024)
    m0 = 1 << (m0 - 1).bit_length()
    sizes = []

    def f(th):
        sizes.append(th.size)
        return KINKED[name](th)

    T = lc.Toeplitz.from_symbol(f, n)
    assert sum(sizes) == 2 * m0 + 1
    want = _kinked_exact(name, n)
    assert np.max(np.abs(T.first_column - want)) <= 1e-15 * np.max(np.abs(want))
    assert T.is_real


EVEN_SYMBOLS = [
    theta4,
    lambda th: np.abs(th) ** 3 + 0.01,
    lambda th: 2 + np.cos(th) + np.abs(th),
    lambda th: th**2,
    lambda th: 1 - np.cos(th),
]


@pytest.mark.parametrize("f", EVEN_SYMBOLS)
def test_from_symbol_of_even_symbols_is_real(f):
    n = 200
    T = lc.Toeplitz.from_symbol(f, n)
    assert T.is_real
    # Imaginary parts exactly 0 and t_{-k} = t_k exactly (cosine sums), not merely small.
    assert np.all(T.first_column.imag == 0) and np.all(T.first_row.imag == 0)
    assert not np.signbit(T.first_column.imag).any() and not np.signbit(T.first_row.imag).any()
    np.testing.assert_array_equal(T.first_column, T.first_row)
    # The coefficients against scipy.integrate.quad of (1/π)∫_0^π f(θ)cos(kθ)dθ, k < 6.
    from scipy.integrate import quad

    for k in range(6):
        want = quad(lambda th: f(th) * np.cos(k * th), 0, np.pi, epsabs=1e-13, limit=200)[0] / np.pi
        assert abs(T.first_column[k].real - want) < 1e-12, k
    # Real data takes the real path: T @ x is float64.
    assert (T @ np.ones(n)).dtype == np.float64


def test_from_symbol_real_but_not_even_is_hermitian():
    n = 100
    T = lc.Toeplitz.from_symbol(lambda th: th + th**2, n)
    assert not T.is_real
    np.testing.assert_array_equal(T.first_row, np.conj(T.first_column))
    k = np.arange(1, n)
    want = 2 * (-1.0) ** k / k**2 + 1j * (-1.0) ** k / k
    assert np.max(np.abs(T.first_column[1:] - want)) < 1e-13


class _SymbolFailure(Exception):
    pass


@pytest.mark.parametrize("build", [
    lambda f: lc.Toeplitz.from_symbol(lambda th: f(th ** 2 + 1.0), 64),
    lambda f: lc.MultilevelToeplitz.from_symbol(lambda a, b: f(a ** 2 + b ** 2 + 0.01), (8, 8)),
])
def test_the_symbols_own_exception_is_raised_as_is(build):
    # f is called level by level; an exception at its second call (inside the quadrature,
    # after a level was computed) reaches the caller unchanged, not as a ValueError.
    calls = []

    def f(v):
        calls.append(v.size)
        if len(calls) == 2:
            raise _SymbolFailure("at the second call")
        return v

    with pytest.raises(_SymbolFailure, match="at the second call"):
        build(f)
    assert len(calls) == 2
