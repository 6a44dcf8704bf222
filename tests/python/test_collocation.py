"""The implicit Runge–Kutta tableaus against 40-digit values (mpmath) and published tables."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

import lambdacirc as lc

FAMILIES = {"gauss": 1, "radau-iia": 1, "lobatto-iiic": 2}


def exact_tableau(scheme: str, s: int, approx_c: np.ndarray):
    """Nodes by findroot from the computed ones, Q and b as exact integrals of the Lagrange
    basis (its coefficients in 40-digit arithmetic)."""
    with mp.workdps(40):
        P = mp.legendre
        f = {
            "gauss": lambda x: P(s, x),
            "radau-iia": lambda x: P(s, x) - P(s - 1, x),
            "lobatto-iiic": lambda x: P(s, x) - P(s - 2, x),
        }[scheme]
        xs = [mp.mpf(2 * c - 1) for c in approx_c]
        c = [(x if abs(x) == 1 else mp.findroot(f, x)) for x in xs]
        c = [(x + 1) / 2 for x in c]

        def lag(nodes, j, t):
            r = mp.mpf(1)
            for k, ck in enumerate(nodes):
                if k != j:
                    r *= (t - ck) / (nodes[j] - ck)
            return r

        def integral(nodes, j, upper):
            # ∫₀^upper of the Lagrange polynomial, exactly from its coefficients.
            coef = [mp.mpf(1)]  # increasing powers
            for k, ck in enumerate(nodes):
                if k != j:
                    d = nodes[j] - ck
                    coef = [(a - ck * b) / d for a, b in zip([mp.mpf(0)] + coef, coef + [mp.mpf(0)])]
            return sum(a * upper ** (n + 1) / (n + 1) for n, a in enumerate(coef))

        b = [integral(c, j, 1) for j in range(s)]
        if scheme == "lobatto-iiic":
            tail = c[1:]
            q = [[b[0]] + [integral(tail, m, c[i]) - b[0] * lag(tail, m, 0) for m in range(s - 1)]
                 for i in range(s)]
        else:
            q = [[integral(c, j, c[i]) for j in range(s)] for i in range(s)]
        return (np.array([[float(x) for x in r] for r in q]), np.array([float(x) for x in b]),
                np.array([float(x) for x in c]))


@pytest.mark.parametrize("scheme, s", [(f, s) for f, low in FAMILIES.items() for s in range(low, 9)])
def test_entries_match_40_digit_values(scheme, s):
    t = lc.paradiag.tableau(scheme, s)
    q, b, c = exact_tableau(scheme, s, t.c)
    # 2.5e-16: the measured worst entry over all families and s ≤ 8 is 2.43e-16 (1.1 ε); the
    # entries are at most 1 in size, so this is about one rounding of each.
    for got, want in ((t.Q, q), (t.b, b), (t.c, c)):
        assert np.abs(got - want).max() <= 2.5e-16
    assert t.order == {"gauss": 2 * s, "radau-iia": 2 * s - 1, "lobatto-iiic": 2 * s - 2}[scheme]
    assert t.Q.shape == (s, s) and t.b.shape == (s,) and t.c.shape == (s,)
    assert not t.Q.flags.writeable


def test_published_radau_iia_3():
    # Hairer & Wanner II, Table IV.5.6.
    r6 = np.sqrt(6.0)
    t = lc.paradiag.tableau("radau-iia", 3)
    q = np.array([[(88 - 7 * r6) / 360, (296 - 169 * r6) / 1800, (-2 + 3 * r6) / 225],
                  [(296 + 169 * r6) / 1800, (88 + 7 * r6) / 360, (-2 - 3 * r6) / 225],
                  [(16 - r6) / 36, (16 + r6) / 36, 1 / 9]])
    np.testing.assert_allclose(t.Q, q, rtol=0, atol=4e-16)
    np.testing.assert_allclose(t.c, [(4 - r6) / 10, (4 + r6) / 10, 1.0], rtol=0, atol=4e-16)


@pytest.mark.parametrize("scheme, s", [("gauss", 0), ("radau-iia", 9), ("lobatto-iiic", 1),
                                        ("gauss", -1)])
def test_stage_count_out_of_range(scheme, s):
    with pytest.raises(ValueError, match="stages"):
        lc.paradiag.tableau(scheme, s)


def test_bad_arguments():
    with pytest.raises(ValueError, match="'gauss', 'radau-iia', 'lobatto-iiic'"):
        lc.paradiag.tableau("radau", 3)
    with pytest.raises(TypeError):
        lc.paradiag.tableau("gauss", 2.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        lc.paradiag.tableau("gauss", True)
    with pytest.raises(ValueError, match="scheme must be one of"):
        lc.paradiag.tableau(3, 2)  # type: ignore[arg-type]


def test_docstring_example_runs():
    import doctest

    from lambdacirc.paradiag import _tableau

    result = doctest.testmod(_tableau, raise_on_error=False)
    assert result.attempted == 3 and result.failed == 0
