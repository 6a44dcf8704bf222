"""Self-checks of the references in reference.py (they must be right for the other tests to
mean anything).

- The eigenvalue formula (``mp_eigenvalues``) against the dense matrix's eigenpairs
  Φ v_l = μ_l v_l, v_l = (z_l^k)_k: 1e-13 normwise.
- The long-double evaluator (``ld_eigenvalues``, used for N > 64) against the mpmath one:
  1e-16 relative to max|μ|.
- The 40-digit direct product (``mp_apply``) against ``dense_apply``: 1e-14 normwise.
- scipy's Levinson solver (``ref_solve`` for N > 257) against the dense LU: 1e-14 normwise.
"""

import cmath
import math

import numpy as np
import pytest
import scipy.linalg

from cases import KINDS, rng_for, wellcond_row
from reference import crandn, dense, dense_apply, ld_eigenvalues, mp_apply, mp_eigenvalues, principal_root, relerr


# ---------------------------------------------------------------------------------------
# eigenvalues
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("lam", [0.5 * cmath.exp(1j * math.pi / 4), 1j, -3 + 2j, 1.0])
def test_reference_formula_matches_dense_eigenpairs(lam):
    # Φ v_l = μ_l v_l with v_l = (z_l^k)_k, z_l = γ e^{−2πil/N}: validates the convention
    # of the reference formula against the dense reference matrix.
    n = 7
    rng = rng_for("refeig", lam)
    m = crandn(rng, n)
    a = dense(m, lam)
    mu = mp_eigenvalues(m, lam)
    g = principal_root(lam, n)
    for l in range(n):
        z = g * cmath.exp(-2j * math.pi * l / n)
        v = z ** np.arange(n)
        assert relerr(a @ v, mu[l] * v) < 1e-13


@pytest.mark.parametrize("lam", [1e12 * cmath.exp(2j), -1e-12, 1j, 0.0])
def test_reference_eigenvalue_evaluators_agree(lam):
    # The long-double evaluator used for N > 64 against the mpmath one.
    m = crandn(rng_for("refld", lam), 64)
    a, b = mp_eigenvalues(m, lam), ld_eigenvalues(m, lam)
    assert np.max(np.abs(a - b)) <= 1e-16 * np.max(np.abs(a))


# ---------------------------------------------------------------------------------------
# products
# ---------------------------------------------------------------------------------------


def test_reference_mp_apply_matches_dense():
    rng = rng_for("refmp")
    m, x, lam = crandn(rng, 7), crandn(rng, 7), -3 + 2j
    a = dense(m, lam)
    for kind in KINDS:
        assert relerr(mp_apply(m, lam, x, kind), dense_apply(a, kind, x)) < 1e-14


# ---------------------------------------------------------------------------------------
# solve
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("lam", [0.0, 1.0, 1e12, -1e-12, -3 + 2j, 1e-4], ids=["0", "1", "1e12", "-1e-12", "-3+2j", "1e-4"])
@pytest.mark.parametrize("n", [257])
def test_reference_solvers_agree(n, lam):
    rng = rng_for("refsolve", lam)
    m, b = wellcond_row(rng, n, lam), crandn(rng, n)
    col = dense(m, lam)[:, 0]
    lev = scipy.linalg.solve_toeplitz((col, m), b)
    assert relerr(lev, np.linalg.solve(dense(m, lam), b)) <= 1e-14


def test_reference_solvers_agree_n1000():
    test_reference_solvers_agree(1000, 1e12 * cmath.exp(2j))
