"""``op.solve(b)`` (one vector and batches along an axis), its singular options
(``singular="raise"`` / ``"lstsq"``, the cutoff ``rcond``) and argument errors, and the backward stability
of ``solve``, ``inv()`` and ``** -k`` for every λ and every scale of the entries. The numpy-style shapes of ``solve`` are in test_matmul.py, ``inv()`` and ``** -k`` as
algebra in test_algebra.py.

References and tolerances:

- Well-conditioned Φ (``cases.wellcond_row``, κ ≤ 3): normwise relative error ≤ ``SOLVE_TOL``
  = 1e-12 against ``reference.ref_solve`` (numpy's LU; scipy's Levinson solver for N > 257)
  or an mpmath LU at 40 digits.
- Singular Φ (``cases.SINGULAR_CASES``): LinAlgError; the least-squares solution against
  scipy's ``solve_circulant`` (λ = 1) and ``pinv`` (|λ| = 1) to 1e-12, against the modal
  formula with a dense eigenvector matrix (|λ| ≠ 1) to 1e-10.
- Backward error η = ‖Φx − b‖₂/(‖Φ‖₂‖x‖₂), with the residual in extended precision (the
  dense product in numpy's long double; its error ≈ ε_ld·N‖Φ‖‖x‖ is 2000× below the bound)
  and ‖Φ‖₂ from numpy's SVD. The contract is η ≤ 3·N·ε (``lambdacirc.solve``'s
  ``BACKWARD_ERROR_C``). Each of those cases is one that an unscaled, unrefined solve gets wrong
  (NaN, a wrong answer, or η up to 4.5e-7). Power-of-two scaling is exact (bit for bit).
"""

import cmath
import math

import numpy as np
import pytest
import scipy.linalg
from mpmath import mp

import lambdacirc as lc
from cases import SINGULAR_CASES, SIZES, all_lams, assert_msg, rng_for, unit_lams, wellcond_row
from reference import (
    _mpc,
    crandn,
    dense,
    principal_root,
    ref_eigenvalues,
    ref_solve,
    relerr,
    row_from_eigenvalues,
)

LC = lc.LambdaCirculant
EPS = np.finfo(float).eps


# ---------------------------------------------------------------------------------------
# well-conditioned systems
# ---------------------------------------------------------------------------------------


# Contract: for well-conditioned Φ (κ ≤ 3 here, see wellcond_row) the normwise relative
# error is ≤ 1e-12. numpy.linalg.solve (backward-stable LU) is accurate to ~κ·N·ε ≲ 1e-13 on
# these matrices, so it is a valid reference.
SOLVE_TOL = 1e-12


@pytest.mark.parametrize("n", SIZES)
@all_lams
def test_solve_well_conditioned(n, lam):
    rng = rng_for("solve", n, lam)
    m = wellcond_row(rng, n, lam)
    b = crandn(rng, n)
    x = LC(m, lam=lam).solve(b)
    assert isinstance(x, np.ndarray) and x.shape == (n,) and x.dtype == np.complex128
    err = relerr(x, ref_solve(m, lam, b))
    assert err <= SOLVE_TOL, f"normwise relative error {err:.2e}"


@pytest.mark.parametrize("lam", [0.0, 1.0, -1j, 1e-12, 1e12], ids=["0", "1", "-1j", "1e-12", "1e12"])
@pytest.mark.parametrize("n", [1, 7, 64, 100])
def test_batched_solve(lam, n):
    rng = rng_for("bsolve", n, lam)
    op = LC(wellcond_row(rng, n, lam), lam=lam)
    b = crandn(rng, 3, 4, n)
    x = op.solve(b, axis=-1)
    assert x.shape == (3, 4, n) and x.dtype == np.complex128
    for i in range(3):
        for j in range(4):
            assert relerr(x[i, j], op.solve(b[i, j])) <= 4 * EPS
    ref = ref_solve(op.first_row, lam, b.reshape(-1, n).T).T.reshape(b.shape)
    assert relerr(x, ref) <= SOLVE_TOL


@pytest.mark.parametrize("n,lam", [(7, 1e-12), (7, 1e12), (7, 0.0), (31, 1e12), (31, -1e-12), (31, 0.0)])
def test_solve_against_mpmath(n, lam):
    # Same contract, exact reference: mpmath LU at 40 digits.
    rng = rng_for("mpsolve", n, lam)
    m = wellcond_row(rng, n, lam)
    b = crandn(rng, n)
    x = LC(m, lam=lam).solve(b)
    with mp.workdps(40):
        a = mp.matrix([[_mpc(v) for v in row] for row in dense(m, lam)])
        ref = mp.lu_solve(a, mp.matrix([_mpc(v) for v in b]))
        ref = np.array([complex(ref[i]) for i in range(n)])
    assert relerr(x, ref) <= SOLVE_TOL


def test_solve_lambda_zero_upper_triangular():
    # λ = 0: upper triangular Toeplitz; back substitution by hand.
    m = np.array([2.0, 1.0, 0.5])
    b = np.array([1.0, 1.0, 1.0])
    x = LC(m, lam=0).solve(b)
    want = np.linalg.solve(np.triu(dense(m, 0)), b)
    np.testing.assert_allclose(x, want, rtol=1e-15, atol=1e-15)


# ---------------------------------------------------------------------------------------
# singular systems: LinAlgError or the least-squares solution
# ---------------------------------------------------------------------------------------


def test_solve_lstsq_on_nonsingular_equals_solve():
    rng = rng_for("lstsq-ns")
    op = LC(wellcond_row(rng, 17, -1j), lam=-1j)
    b = crandn(rng, 17)
    assert relerr(op.solve(b, singular="lstsq"), op.solve(b)) <= 1e-14


@pytest.mark.parametrize("case", range(len(SINGULAR_CASES)))
def test_singular_solve_raises_linalgerror(case):
    m, lam = SINGULAR_CASES[case]
    op = LC(m, lam=lam)
    b = np.ones(len(m))
    with pytest.raises(np.linalg.LinAlgError) as ei:
        op.solve(b)
    assert_msg(ei, r"(?i)singular")
    with pytest.raises(np.linalg.LinAlgError):
        op.solve(b, singular="raise")


def test_singular_lstsq_lambda_zero_is_an_error():
    # Nilpotent with no modal decomposition: must refuse (ValueError or its LinAlgError
    # subclass), never return garbage.
    with pytest.raises(ValueError):
        LC([0.0, 1.0, 2.0], lam=0).solve([1.0, 1.0, 1.0], singular="lstsq")


@pytest.mark.parametrize("n", [1, 4, 7, 16, 17, 64, 100, 127])
@pytest.mark.parametrize("which", ["ones", "one-minus-z", "random-2-zero-modes"])
def test_lstsq_matches_scipy_solve_circulant(n, which):
    rng = rng_for("scipy-lstsq", n, which)
    if which == "ones":
        m, rcond = np.ones(n), None
    elif which == "one-minus-z":
        m, rcond = np.r_[1.0, -1.0, np.zeros(n - 2)] if n > 1 else np.zeros(1), None
    else:
        mu = crandn(rng, n)
        mu[rng.choice(n, size=min(2, n), replace=False)] = 0
        m, rcond = np.fft.ifft(mu), 1e-10  # computed zeros are ~1e-16: classify explicitly
    b = crandn(rng, n)
    x = LC(m, lam=1.0).solve(b, singular="lstsq", rcond=rcond)
    # scipy's c is the FIRST COLUMN of the circulant: (m_0, m_{N−1}, …, m_1).
    c = dense(m, 1.0)[:, 0]
    tol = None if rcond is None else rcond * np.max(np.abs(np.fft.fft(c)))
    ref = scipy.linalg.solve_circulant(c, b, singular="lstsq", tol=tol)
    # Both are the min-norm least-squares solution through a unitary DFT; its condition is
    # max|μ|/min_{μ≠0}|μ| (≤ ~1e3 for these data), hence 1e-12.
    assert relerr(x, ref) <= 1e-12


@pytest.mark.parametrize("n", [7, 16, 17, 64])
@unit_lams
def test_lstsq_unit_modulus_is_pseudoinverse(n, lam):
    # |λ| = 1: the eigenvector matrix D·F is unitary, so the modal least-squares solution is
    # the Moore–Penrose one, pinv(Φ) b. Singular modes are made exactly zero (up to rounding)
    # and classified with an explicit rcond = 1e-10.
    rng = rng_for("pinv", n, lam)
    mu = np.exp(2j * np.pi * rng.uniform(size=n)) * rng.uniform(1, 2, size=n)
    mu[[0, n // 2]] = 0
    m = row_from_eigenvalues(mu, lam)
    b = crandn(rng, n)
    x = LC(m, lam=lam).solve(b, singular="lstsq", rcond=1e-10)
    ref = np.linalg.pinv(dense(m, lam), rcond=1e-10) @ b
    assert relerr(x, ref) <= 1e-12


@pytest.mark.parametrize("n", [7, 17])
@pytest.mark.parametrize("lam", [0.5 * cmath.exp(1j * math.pi / 4), -3 + 2j, 1e4], ids=["0.5e^ipi/4", "-3+2j", "1e4"])
def test_lstsq_non_unit_modulus_is_modal(n, lam):
    # |λ| ≠ 1 (documented in the core): x = T diag(μ⁺) T⁻¹ b with T = [z_l^k] the eigenvector
    # matrix, μ⁺ = 1/μ on regular modes and 0 on singular ones. T has condition ~κ(D) ≤ 1e4
    # here, so the dense reference is good to ~1e-12; tolerance 1e-10.
    rng = rng_for("modal", n, lam)
    mu = np.exp(2j * np.pi * rng.uniform(size=n)) * rng.uniform(1, 2, size=n)
    mu[1] = 0
    m = row_from_eigenvalues(mu, lam)
    b = crandn(rng, n)
    x = LC(m, lam=lam).solve(b, singular="lstsq", rcond=1e-10)
    g = principal_root(lam, n)
    z = g * np.exp(-2j * np.pi * np.arange(n) / n)
    t = z[None, :] ** np.arange(n)[:, None]  # column l is v_l = (z_l^k)_k
    mu_ref = ref_eigenvalues(m, lam)
    mu_plus = np.where(np.arange(n) == 1, 0, 1 / mu_ref)
    ref = t @ (mu_plus * np.linalg.solve(t, b))
    assert relerr(x, ref) <= 1e-10


def test_solve_rcond_controls_singularity():
    # min|μ|/max|μ| = 1e-9: regular under the default N·ε, singular under rcond = 1e-6.
    n = 16
    rng = rng_for("rtol")
    mu = np.exp(2j * np.pi * rng.uniform(size=n)) * rng.uniform(1, 2, size=n)
    mu[3] = 1e-9 * np.max(np.abs(mu))
    m = np.fft.ifft(mu)
    op = LC(m, lam=1.0)
    b = crandn(rng, n)
    x = op.solve(b)
    # κ = 1e9 (normal matrix): forward error ≲ κ·ε ≈ 1e-7 relative.
    assert relerr(x, np.linalg.solve(dense(m, 1.0), b)) <= 1e-6
    with pytest.raises(np.linalg.LinAlgError):
        op.solve(b, rcond=1e-6)
    xl = op.solve(b, singular="lstsq", rcond=1e-6)
    c = dense(m, 1.0)[:, 0]
    ref = scipy.linalg.solve_circulant(c, b, singular="lstsq", tol=1e-6 * np.max(np.abs(mu)))
    assert relerr(xl, ref) <= 1e-12


# ---------------------------------------------------------------------------------------
# argument errors
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", ["foo", "LSTSQ", "", "ignore"])
def test_solve_invalid_singular_option(bad):
    op = LC([2.0, 1.0, 0.0], lam=1.0)
    with pytest.raises(ValueError) as ei:
        op.solve([1.0, 2.0, 3.0], singular=bad)
    assert_msg(ei, r"(?i)singular")


@pytest.mark.parametrize("rcond", [-1.0, float("nan"), float("inf")])
def test_solve_invalid_rcond(rcond):
    op = LC([2.0, 1.0, 0.0], lam=1.0)
    with pytest.raises(ValueError) as ei:
        op.solve([1.0, 2.0, 3.0], rcond=rcond)
    assert_msg(ei, r"(?i)rcond")


def test_solve_rtol_is_not_the_cutoff():
    # The singularity cutoff is rcond (numpy.linalg.lstsq's name); rtol is the residual target
    # of the iterative solves and not a parameter of this direct solve.
    with pytest.raises(TypeError, match="rtol"):
        LC([2.0, 1.0, 0.0]).solve([1.0, 2.0, 3.0], rtol=1e-6)  # type: ignore[call-arg]


def test_solve_argument_messages():
    op = LC([2.0, 1.0, 0.0])
    with pytest.raises(ValueError, match=r"singular must be one of 'raise', 'lstsq', got 'foo'"):
        op.solve([1.0, 2.0, 3.0], singular="foo")
    for r, shown in ((-1.0, "-1"), (float("nan"), "NaN"), (float("inf"), "inf")):
        with pytest.raises(ValueError, match=rf"rcond must be finite and ≥ 0, got {shown}"):
            op.solve([1.0, 2.0, 3.0], rcond=r)
        # Also when b holds no vector (nothing reaches the solver).
        with pytest.raises(ValueError, match=r"rcond"):
            op.solve(np.empty((0, 3)), axis=-1, rcond=r)


# ---------------------------------------------------------------------------------------
# backward stability at every λ and scale
# ---------------------------------------------------------------------------------------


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
        # Only allowed beyond the contract's κ < 1e13.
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


def test_solves_at_the_edges_of_the_exponent_range():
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
    never the stagnated iterate (which has η = 2.9e-7 here)."""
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


@pytest.mark.parametrize("lam", [0, 1e-8, -1, 1j, 1e8])
def test_solve_at_every_scale_of_matrix_and_right_hand_side(lam):
    """Φ and b each scaled by 2^k, k from −990 to 990: wherever the answer 2^(kb−kT)·x is a
    normal double, solve returns exactly 2^(kb−kT) times the unscaled solution (power-of-two
    scaling is exact, and the solve is homogeneous in both); where it exceeds the double
    range, an error names the overflow."""
    n = 64
    rng = np.random.default_rng(64)
    m = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    m[0] += 3 * np.sqrt(n)
    b = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    x = LC(m, lam=lam).solve(b)
    top = np.max(np.abs(x))
    for kt in (-990, -500, 0, 500, 990):
        for kb in (-990, -500, 0, 500, 990):
            k = kb - kt
            got_op = LC(m * 2.0**kt, lam=lam)
            if top * 2.0**min(k, 1023) >= np.finfo(float).max or k > 1023:
                with pytest.raises((OverflowError, ValueError, ArithmeticError), match="overflow"):
                    got_op.solve(b * 2.0**kb)
                continue
            if k < -1000:
                continue  # the answer is subnormal or 0: bits are lost by rounding, not by the solve
            got = got_op.solve(b * 2.0**kb)
            want = x * 2.0**k
            assert np.array_equal(got, want), (kt, kb)
