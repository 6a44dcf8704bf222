"""The eigenvalues μ_l = Σ_k m_k γ^k e^{−2πikl/N} (``op.eigenvalues()``).

Contract: max_l |μ_l − μ_l^ref| ≤ ``EIG_TOL`` = 1e-13 · max|μ^ref|, with μ^ref the formula
evaluated in mpmath (``reference.mp_eigenvalues``, N ≤ 64) or with a long-double sum
(``reference.ld_eigenvalues``; at N = 1000 on 160 modes). For |λ| = 1 (Φ normal) also against
LAPACK's eigenvalues of the dense matrix, matched by an optimal assignment, to 1e-12·max|μ|.
λ = 0: every μ_l is m_0, to 4ε.
"""

import cmath

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from cases import EPS, LC, SIZES, all_lams, rng_for, unit_lams
from reference import _ld_root_powers_and_twiddles, crandn, dense, ld_eigenvalues, ref_eigenvalues

# Contract: max_l |μ_l − μ_l^ref| ≤ 1e-13 · max|μ^ref|, with μ^ref the formula in mpmath. The
# formula is a DFT of m_k γ^k, accurate to a few ε·log N relative to max|μ| for every λ; a
# dense eigensolver is NOT a valid reference when |λ| ≠ 1 (Φ is then non-normal and its
# computed eigenvalues can be wrong by ~ε·κ(eigenvectors) ≫ 1e-13).
EIG_TOL = 1e-13


@pytest.mark.parametrize("n", SIZES)
@all_lams
def test_eigenvalues_formula(n, lam):
    rng = rng_for("eig", n, lam)
    m = crandn(rng, n)
    mu = LC(m, lam=lam).eigenvalues()
    assert isinstance(mu, np.ndarray) and mu.shape == (n,) and mu.dtype == np.complex128
    if n <= 257:
        ref = ref_eigenvalues(m, lam)
        err = np.max(np.abs(mu - ref)) / np.max(np.abs(ref))
    else:
        # N = 1000: the full O(N²) reference is costly; check 160 modes (the ends, the
        # middle and random ones). max|μ| is taken from a float64 FFT of m_k γ^k, which is
        # accurate to ~1e-15 relative — plenty for a normalisation.
        modes = np.unique(np.r_[0, 1, 2, n // 2, n - 2, n - 1, rng.choice(n, 154, replace=False)])
        ref = ld_eigenvalues(m, lam, modes)
        g = _ld_root_powers_and_twiddles(lam, n)[0].astype(np.complex128)
        scale = np.max(np.abs(np.fft.fft(m * g)))
        err = np.max(np.abs(mu[modes] - ref)) / scale
    assert err <= EIG_TOL, f"max error / max|μ| = {err:.2e}"


@pytest.mark.parametrize("n", [7, 64, 100])
def test_eigenvalues_lambda_zero_are_m0(n):
    m = crandn(rng_for("eig0", n), n)
    mu = LC(m, lam=0).eigenvalues()
    np.testing.assert_allclose(mu, np.full(n, m[0]), rtol=4 * EPS, atol=0)


@pytest.mark.parametrize("n", [1, 2, 3, 7, 16, 17, 64, 100, 127])
@unit_lams
def test_eigenvalues_unit_modulus_vs_eigvals(n, lam):
    # |λ| = 1: Φ = D C D⁻¹ with D unitary, so Φ is normal and LAPACK's eigenvalues are
    # accurate to ~N·ε·‖Φ‖₂ = N·ε·max|μ| (≤ 6e-14 at N = 257); 1e-12 leaves margin. The sets
    # are matched by an optimal assignment (robust to ordering and near-ties).
    m = crandn(rng_for("eigvals", n, lam), n)
    mu = LC(m, lam=lam).eigenvalues()
    ev = np.linalg.eigvals(dense(m, lam))
    cost = np.abs(mu[:, None] - ev[None, :])
    r, c = linear_sum_assignment(cost)
    assert np.max(cost[r, c]) <= 1e-12 * np.max(np.abs(ev))


@pytest.mark.parametrize("n,lam", [(257, 1.0), (257, cmath.exp(0.7j))])
def test_eigenvalues_unit_modulus_vs_eigvals_large(n, lam):
    test_eigenvalues_unit_modulus_vs_eigvals(n, lam)
