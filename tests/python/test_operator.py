"""Tests of the Python API of the λ-circulant operator, ``lambdacirc.LambdaCirculant``.

Convention under test (row convention): for first row m = (m_0, …, m_{N−1}) and factor λ,

    Φ[j, k] = m_{(k−j) mod N}        for k ≥ j
    Φ[j, k] = λ · m_{(k−j) mod N}    for k < j,

γ = principal λ^(1/N) (arg λ ∈ (−π, π]) and μ_l = Σ_k m_k γ^k e^{−2πikl/N}, l = 0…N−1.

All references are computed here, independently of the package: a dense numpy matrix
(``dense``), a direct mpmath product at 40 digits (``mp_apply``), and the eigenvalue formula
evaluated with mpmath (``mp_eigenvalues``; for N > 64 the powers and twiddles come from
mpmath and the O(N²) sum is done in 80-bit long double, ``ld_eigenvalues``, cross-checked
against the mpmath version in ``test_reference_eigenvalue_evaluators_agree``).

Tolerances (normwise relative errors unless stated otherwise) are the contracts of the
issue; each is explained where it is used. Every random input comes from a numpy Generator
with a fixed seed.
"""

import cmath
import functools
import math
import pickle
import re
import threading
import zlib
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse.linalg as spla
from mpmath import mp
from scipy.optimize import linear_sum_assignment

import lambdacirc as lc
from reference import crandn, dense, relerr

LC = lc.LambdaCirculant
SEED = 20240613
EPS = np.finfo(np.float64).eps

# ---------------------------------------------------------------------------------------
# parameter sets
# ---------------------------------------------------------------------------------------

LAMBDAS = [
    ("0", 0.0),
    ("1", 1.0),
    ("-1", -1.0),
    ("1j", 1j),
    ("-1j", -1j),
    ("e^0.7i", cmath.exp(0.7j)),
    ("0.5e^ipi/4", 0.5 * cmath.exp(1j * math.pi / 4)),
    ("0.1", 0.1),
    ("-3+2j", -3 + 2j),
    ("1e-12", 1e-12),
    ("-1e-12", -1e-12),
    ("1e-8", 1e-8),
    ("-1e-8", -1e-8),
    ("1e-4", 1e-4),
    ("1e4", 1e4),
    ("1e8", 1e8),
    ("1e12", 1e12),
    ("-1e12", -1e12),
    ("1e12e^2i", 1e12 * cmath.exp(2j)),
]
LAM_IDS = [i for i, _ in LAMBDAS]
LAM_VALUES = [v for _, v in LAMBDAS]
NONZERO = [(i, v) for i, v in LAMBDAS if v != 0]
UNIT = [(i, v) for i, v in LAMBDAS if abs(abs(v) - 1.0) < 1e-15]

SIZES = [1, 2, 3, 7, 16, 17, 64, 100, 127, 257, 1000]
SMALL_SIZES = [1, 2, 3, 7, 16, 17, 64, 100]

all_lams = pytest.mark.parametrize("lam", LAM_VALUES, ids=LAM_IDS)
nonzero_lams = pytest.mark.parametrize(
    "lam", [v for _, v in NONZERO], ids=[i for i, _ in NONZERO]
)
unit_lams = pytest.mark.parametrize("lam", [v for _, v in UNIT], ids=[i for i, _ in UNIT])

KINDS = ["matmul", "matvec", "rmatvec", "rmatmul"]


# ---------------------------------------------------------------------------------------
# references and helpers
# ---------------------------------------------------------------------------------------


def rng_for(*key):
    """A fixed-seed Generator, different for every parameter combination."""
    return np.random.default_rng([SEED, zlib.crc32(repr(key).encode())])


def dense_apply(a, kind, x):
    """Reference of each product kind with the dense matrix a, acting on the vectors along
    x's last axis (x of shape (N,) or (..., N))."""
    if kind in ("matmul", "matvec"):
        return x @ a.T  # Φx
    if kind == "rmatvec":
        return x @ a.conj()  # Φᴴx
    if kind == "rmatmul":
        return x @ a  # xᵀΦ = Φᵀx
    raise AssertionError(kind)


def apply(op, kind, x):
    """Each product kind on the vectors along x's last axis. One vector goes to ``op @ x``,
    ``op.matvec``, ``op.rmatvec`` and ``x @ op``; a batch (..., N) of rows goes to
    ``op @`` its columns (the stack of transposes, numpy's matmul), to ``op.apply`` for
    matvec (trans="N") and rmatvec (trans="H"), and to ``x @ op`` (rows already)."""
    batch = np.ndim(x) >= 2
    if kind == "matmul":
        return np.swapaxes(op @ np.swapaxes(x, -1, -2), -1, -2) if batch else op @ x
    if kind == "matvec":
        return op.apply(x) if batch else op.matvec(x)
    if kind == "rmatvec":
        return op.apply(x, trans="H") if batch else op.rmatvec(x)
    if kind == "rmatmul":
        return x @ op
    raise AssertionError(kind)


def principal_root(lam, n):
    if lam == 0:
        return 0j
    return abs(lam) ** (1.0 / n) * cmath.exp(1j * cmath.phase(lam) / n)


def _mpc(z):
    z = complex(z)
    return mp.mpc(z.real, z.imag)


def mp_apply(m, lam, x, kind):
    """Φx, Φᴴx or Φᵀx by the direct sum in mpmath at 40 digits (exact for our purposes)."""
    n = len(m)
    with mp.workdps(40):
        mm = [_mpc(v) for v in m]
        lm = _mpc(lam)
        a = [[mm[(k - j) % n] * (lm if k < j else 1) for k in range(n)] for j in range(n)]
        if kind == "rmatmul":
            a = [[a[k][j] for k in range(n)] for j in range(n)]
        elif kind == "rmatvec":
            a = [[mp.conj(a[k][j]) for k in range(n)] for j in range(n)]
        xs = [_mpc(v) for v in x]
        return np.array([complex(mp.fdot(row, xs)) for row in a])


def _mp_root_powers_and_twiddles(lam, n):
    """γ^k (k = 0…N−1, each directly from |λ| and arg λ) and e^{−2πij/N} in mpmath."""
    lm = _mpc(lam)
    if lm == 0:
        g = [mp.mpc(1)] + [mp.mpc(0)] * (n - 1)
    else:
        r = abs(lm) ** (mp.mpf(1) / n)
        th = mp.arg(lm) / n  # mp.arg ∈ (−π, π]: the principal root
        g = [r**k * mp.expj(k * th) for k in range(n)]
    w = [mp.expj(-2 * mp.pi * j / n) for j in range(n)]
    return g, w


def mp_eigenvalues(m, lam):
    """μ_l = Σ_k m_k γ^k e^{−2πikl/N} evaluated in mpmath (mp.dps = 40)."""
    n = len(m)
    with mp.workdps(40):
        g, w = _mp_root_powers_and_twiddles(lam, n)
        c = [_mpc(m[k]) * g[k] for k in range(n)]
        return np.array(
            [complex(mp.fdot(c, [w[(k * l) % n] for k in range(n)])) for l in range(n)]
        )


def _to_clongdouble(vals):
    """mpmath complex numbers → clongdouble, via a two-double split (exact to ~1e-32)."""
    out = np.empty(len(vals), dtype=np.clongdouble)
    re_hi = np.array([float(v.real) for v in vals])
    re_lo = np.array([float(v.real - h) for v, h in zip(vals, re_hi)])
    im_hi = np.array([float(v.imag) for v in vals])
    im_lo = np.array([float(v.imag - h) for v, h in zip(vals, im_hi)])
    out.real = re_hi.astype(np.longdouble) + re_lo.astype(np.longdouble)
    out.imag = im_hi.astype(np.longdouble) + im_lo.astype(np.longdouble)
    return out


@functools.lru_cache(maxsize=4)
def _ld_root_powers_and_twiddles(lam, n):
    with mp.workdps(40):
        g, w = _mp_root_powers_and_twiddles(lam, n)
        return _to_clongdouble(g), _to_clongdouble(w)


def ld_eigenvalues(m, lam, modes=None):
    """The same formula with γ^k and twiddles from mpmath (40 digits) and the direct O(N²)
    sum in 80-bit long double (unit roundoff 5e-20: the reference error is ≲ N·1e-19
    relative to max|μ|, far below the 1e-13 contract)."""
    n = len(m)
    g, w = _ld_root_powers_and_twiddles(lam, n)
    c = np.asarray(m, dtype=np.complex128).astype(np.clongdouble) * g
    ls = np.arange(n) if modes is None else np.asarray(modes)
    idx = (ls[:, None] * np.arange(n)[None, :]) % n
    return (w[idx] @ c).astype(np.complex128)


def ref_eigenvalues(m, lam):
    return mp_eigenvalues(m, lam) if len(m) <= 64 else ld_eigenvalues(m, lam)


def wellcond_row(rng, n, lam):
    """A first row whose Φ is strictly diagonally dominant with margin ≥ 1 for this λ:
    |m_0| = 2, and every other entry is scaled so that it and λ times it are at most 1/N
    in modulus (row sums of off-diagonal moduli < 1). Hence κ_∞(Φ) ≤ 3·1/(2−1) = 3."""
    s = max(1.0, abs(lam))
    r = np.sqrt(rng.uniform(0, 1, n)) * np.exp(2j * np.pi * rng.uniform(0, 1, n))
    m = r / (n * s)
    m[0] = 2.0 * np.exp(2j * np.pi * rng.uniform())
    return m


def row_from_eigenvalues(mu, lam):
    """The first row whose λ-circulant has eigenvalues μ (inverse of the formula)."""
    n = len(mu)
    c = np.fft.ifft(mu)  # μ_l = Σ c_k e^{−2πikl/N}
    k = np.arange(n)
    ginv = np.exp(-k * (math.log(abs(lam)) + 1j * cmath.phase(lam)) / n)
    return c * ginv


def assert_msg(excinfo, *patterns):
    msg = str(excinfo.value)
    for p in patterns:
        assert re.search(p, msg), f"message {msg!r} does not match {p!r}"


# ---------------------------------------------------------------------------------------
# self-checks of the references (they must be right for the other tests to mean anything)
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


def test_reference_mp_apply_matches_dense():
    rng = rng_for("refmp")
    m, x, lam = crandn(rng, 7), crandn(rng, 7), -3 + 2j
    a = dense(m, lam)
    for kind in KINDS:
        assert relerr(mp_apply(m, lam, x, kind), dense_apply(a, kind, x)) < 1e-14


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


@pytest.mark.parametrize(
    "lam_in", [2, 2.0, 2 + 0j, np.float64(2.0), np.complex128(2.0), np.int64(2), np.float32(2)]
)
def test_lambda_number_types(lam_in):
    op = LC([1.0, 2.0, 3.0], lam=lam_in)
    assert op.lam == 2.0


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


@pytest.mark.parametrize(
    "conv",
    [
        pytest.param(lambda m: m.real.tolist(), id="float-list"),
        pytest.param(lambda m: tuple(m.real), id="tuple"),
        pytest.param(lambda m: np.round(10 * m.real).astype(np.int64), id="int64"),
        pytest.param(lambda m: np.round(10 * m.real).astype(np.int32).tolist(), id="int-list"),
        pytest.param(lambda m: m.real.astype(np.float32), id="float32"),
        pytest.param(lambda m: m.astype(np.complex64), id="complex64"),
        pytest.param(lambda m: np.repeat(m, 2)[::2], id="strided"),
        pytest.param(lambda m: m[::-1].copy()[::-1], id="negative-stride"),
        pytest.param(lambda m: m.astype(">c16"), id="big-endian"),
    ],
)
def test_first_row_input_types(conv):
    # Any numeric 1-D array-like is read as the complex128 array with the same values.
    m = crandn(rng_for("m-types"), 17)
    given = conv(m)
    want = np.asarray(given).astype(np.complex128)
    op = LC(given, lam=-0.3 + 0.4j)
    np.testing.assert_array_equal(op.first_row, want)
    ref = LC(np.ascontiguousarray(want), lam=-0.3 + 0.4j)
    x = crandn(rng_for("m-types-x"), 17)
    np.testing.assert_array_equal(op @ x, ref @ x)


@pytest.mark.parametrize("n", [1, 2, 5, 16, 17])
@all_lams
def test_to_dense(n, lam):
    m = crandn(rng_for("dense", n, lam), n)
    d = LC(m, lam=lam).to_dense()
    assert isinstance(d, np.ndarray) and d.shape == (n, n) and d.dtype == np.complex128
    # Entries are m_k or one rounded product λ·m_k: at most ~1 ulp each.
    np.testing.assert_allclose(d, dense(m, lam), rtol=4 * EPS, atol=0)


# ---------------------------------------------------------------------------------------
# products
# ---------------------------------------------------------------------------------------

# Contract: normwise relative error ≤ 1e-13 against an exact reference. The numpy dense
# product is used as the reference here: its own error is ≲ ε·√N·‖|Φ||x|‖, which for random
# data stays ≲ 1e-14 relative to ‖y‖ at N ≤ 1000 (also for |λ| = 1e±12, where one of the
# triangles dominates both ‖Φ‖ and ‖y‖), i.e. 10× inside the tolerance. The extreme cases are
# re-checked against a 40-digit mpmath product in test_products_against_mpmath.
PROD_TOL = 1e-13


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
# batching (of vectors along the last axis; see `apply`)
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


# ---------------------------------------------------------------------------------------
# input layouts and dtypes of x (results must be those of the complex128 copy)
# ---------------------------------------------------------------------------------------

X_VARIANTS = [
    pytest.param(lambda x: np.repeat(x, 2, axis=-1)[..., ::2], id="strided"),
    pytest.param(lambda x: x[..., ::-1].copy()[..., ::-1], id="negative-stride"),
    pytest.param(lambda x: np.asfortranarray(x), id="fortran"),
    pytest.param(lambda x: np.ascontiguousarray(np.swapaxes(x, 0, -1)).swapaxes(0, -1), id="transposed-view"),
    pytest.param(lambda x: x.real.copy(), id="float64"),
    pytest.param(lambda x: x.real.astype(np.float32), id="float32"),
    pytest.param(lambda x: x.astype(np.complex64), id="complex64"),
    pytest.param(lambda x: np.round(10 * x.real).astype(np.int64), id="int64"),
    pytest.param(lambda x: np.round(10 * x.real).astype(np.int32), id="int32"),
    pytest.param(lambda x: x.real > 0, id="bool"),
    pytest.param(lambda x: x.astype(">c16"), id="big-endian"),
    pytest.param(lambda x: np.require(x, requirements="C").copy().view(), id="view"),
]


def _readonly(x):
    x = x.copy()
    x.flags.writeable = False
    return x


X_VARIANTS.append(pytest.param(_readonly, id="read-only"))


@pytest.mark.parametrize("kind", KINDS + ["solve"])
@pytest.mark.parametrize("variant", X_VARIANTS)
@pytest.mark.parametrize("shape", [(64,), (3, 64)], ids=["1d", "2d"])
def test_x_layouts_and_dtypes(kind, variant, shape):
    rng = rng_for("layout", kind, shape)
    op = LC(wellcond_row(rng, 64, 1e4), lam=1e4)
    x = variant(crandn(rng, *shape))
    xc = np.ascontiguousarray(np.asarray(x).astype(np.complex128))
    f = lambda v: _xcall(op, kind, v)  # noqa: E731
    y, yc = f(x), f(xc)
    assert y.shape == yc.shape and y.dtype == np.complex128
    # Identical values go through the identical kernel: agreement to rounding.
    assert relerr(y, yc) <= 2 * EPS


@pytest.mark.parametrize("kind", KINDS + ["solve"])
def test_inputs_are_not_modified_and_outputs_are_fresh(kind):
    rng = rng_for("nomod", kind)
    op = LC(wellcond_row(rng, 100, -1j), lam=-1j)
    for shape in [(100,), (2, 100), (64, 100)]:  # (64, 100) is large enough to drop the GIL
        x = crandn(rng, *shape)
        keep = x.copy()
        f = lambda v: _xcall(op, kind, v)  # noqa: E731
        y1 = f(x)
        np.testing.assert_array_equal(x, keep)
        assert not np.shares_memory(y1, x)
        y1_keep = y1.copy()
        y2 = f(x)
        assert not np.shares_memory(y1, y2)
        y2[...] = 0
        np.testing.assert_array_equal(y1, y1_keep)
        assert y1.flags.writeable


# ---------------------------------------------------------------------------------------
# eigenvalues
# ---------------------------------------------------------------------------------------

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


# ---------------------------------------------------------------------------------------
# solve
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


def ref_solve(m, lam, b):
    """numpy.linalg.solve of the dense matrix; for N > 257 (a dense LU costs ~0.15 s at
    N = 1000) scipy's Levinson solver on the same Toeplitz matrix. Every leading principal
    submatrix of a wellcond_row matrix is strictly diagonally dominant too, so Levinson is
    accurate here (checked against the dense LU in test_reference_solvers_agree)."""
    n = len(m)
    if n <= 257:
        return np.linalg.solve(dense(m, lam), b)
    col = dense(m, lam)[:, 0]
    return scipy.linalg.solve_toeplitz((col, np.asarray(m, dtype=complex)), b)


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


def test_solve_lstsq_on_nonsingular_equals_solve():
    rng = rng_for("lstsq-ns")
    op = LC(wellcond_row(rng, 17, -1j), lam=-1j)
    b = crandn(rng, 17)
    assert relerr(op.solve(b, singular="lstsq"), op.solve(b)) <= 1e-14


SINGULAR_CASES = [
    (np.ones(7), 1.0),  # μ_l = 0 for l ≠ 0
    (np.r_[1.0, -1.0, np.zeros(5)], 1.0),  # 1 − z vanishes at z_0 = 1
    (np.r_[1.0, -1.0, np.zeros(15)], 1.0),
    (np.r_[cmath.exp(1j * math.pi / 5), -1.0, 0, 0, 0], -1.0),  # γ − z at z_0 = γ
    (np.r_[0.0, 1.0, 2.0], 0.0),  # λ = 0, m_0 = 0: nilpotent
    (np.zeros(4), 0.5j),
    (np.array([0.0]), 3.0),
]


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
        m, rtol = np.ones(n), None
    elif which == "one-minus-z":
        m, rtol = np.r_[1.0, -1.0, np.zeros(n - 2)] if n > 1 else np.zeros(1), None
    else:
        mu = crandn(rng, n)
        mu[rng.choice(n, size=min(2, n), replace=False)] = 0
        m, rtol = np.fft.ifft(mu), 1e-10  # computed zeros are ~1e-16: classify explicitly
    b = crandn(rng, n)
    x = LC(m, lam=1.0).solve(b, singular="lstsq", rtol=rtol)
    # scipy's c is the FIRST COLUMN of the circulant: (m_0, m_{N−1}, …, m_1).
    c = dense(m, 1.0)[:, 0]
    tol = None if rtol is None else rtol * np.max(np.abs(np.fft.fft(c)))
    ref = scipy.linalg.solve_circulant(c, b, singular="lstsq", tol=tol)
    # Both are the min-norm least-squares solution through a unitary DFT; its condition is
    # max|μ|/min_{μ≠0}|μ| (≤ ~1e3 for these data), hence 1e-12.
    assert relerr(x, ref) <= 1e-12


@pytest.mark.parametrize("n", [7, 16, 17, 64])
@unit_lams
def test_lstsq_unit_modulus_is_pseudoinverse(n, lam):
    # |λ| = 1: the eigenvector matrix D·F is unitary, so the modal least-squares solution is
    # the Moore–Penrose one, pinv(Φ) b. Singular modes are made exactly zero (up to rounding)
    # and classified with an explicit rtol = 1e-10.
    rng = rng_for("pinv", n, lam)
    mu = np.exp(2j * np.pi * rng.uniform(size=n)) * rng.uniform(1, 2, size=n)
    mu[[0, n // 2]] = 0
    m = row_from_eigenvalues(mu, lam)
    b = crandn(rng, n)
    x = LC(m, lam=lam).solve(b, singular="lstsq", rtol=1e-10)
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
    x = LC(m, lam=lam).solve(b, singular="lstsq", rtol=1e-10)
    g = principal_root(lam, n)
    z = g * np.exp(-2j * np.pi * np.arange(n) / n)
    t = z[None, :] ** np.arange(n)[:, None]  # column l is v_l = (z_l^k)_k
    mu_ref = ref_eigenvalues(m, lam)
    mu_plus = np.where(np.arange(n) == 1, 0, 1 / mu_ref)
    ref = t @ (mu_plus * np.linalg.solve(t, b))
    assert relerr(x, ref) <= 1e-10


def test_solve_rtol_controls_singularity():
    # min|μ|/max|μ| = 1e-9: regular under the default N·ε, singular under rtol = 1e-6.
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
        op.solve(b, rtol=1e-6)
    xl = op.solve(b, singular="lstsq", rtol=1e-6)
    c = dense(m, 1.0)[:, 0]
    ref = scipy.linalg.solve_circulant(c, b, singular="lstsq", tol=1e-6 * np.max(np.abs(mu)))
    assert relerr(xl, ref) <= 1e-12


@pytest.mark.parametrize("bad", ["foo", "LSTSQ", "", "ignore"])
def test_solve_invalid_singular_option(bad):
    op = LC([2.0, 1.0, 0.0], lam=1.0)
    with pytest.raises(ValueError) as ei:
        op.solve([1.0, 2.0, 3.0], singular=bad)
    assert_msg(ei, r"(?i)singular")


@pytest.mark.parametrize("rtol", [-1.0, float("nan"), float("inf")])
def test_solve_invalid_rtol(rtol):
    op = LC([2.0, 1.0, 0.0], lam=1.0)
    with pytest.raises(ValueError) as ei:
        op.solve([1.0, 2.0, 3.0], rtol=rtol)
    assert_msg(ei, r"(?i)rtol")


# ---------------------------------------------------------------------------------------
# algebra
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


# ---------------------------------------------------------------------------------------
# transpose, adjoint, column convention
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


@pytest.mark.parametrize(
    "c", [[], [1.0, float("nan")], np.ones((2, 2)), "abc", None], ids=["empty", "nan", "2d", "str", "None"]
)
def test_from_first_column_bad_input(c):
    with pytest.raises((ValueError, TypeError)):
        LC.from_first_column(c, 0.5)


# ---------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------

M_NAME = r"(?i)\bm\b|first row|row"
LAM_NAME = r"(?i)lam|λ"
FINITE = r"(?i)nan|inf|finite"


def test_empty_m():
    for m in ([], np.array([], dtype=complex), ()):
        with pytest.raises(ValueError) as ei:
            LC(m, lam=1.0)
        assert_msg(ei, r"(?i)empty|N ≥ 1|N >= 1|at least|length 0|zero length")


@pytest.mark.parametrize(
    "bad", [float("nan"), float("inf"), -float("inf"), complex(1, float("nan")), complex(float("inf"), 0)], ids=repr
)
@pytest.mark.parametrize("where", [0, 3, 6])
def test_non_finite_m(bad, where):
    m = np.arange(1.0, 8.0).astype(complex)
    m[where] = bad
    with pytest.raises(ValueError) as ei:
        LC(m, lam=0.5)
    assert_msg(ei, FINITE, M_NAME)


@pytest.mark.parametrize("shape", [(2, 3), (1, 4), (4, 1), (2, 2, 2)])
def test_m_not_one_dimensional(shape):
    with pytest.raises(ValueError) as ei:
        LC(np.ones(shape), lam=1.0)
    assert_msg(ei, r"(?i)1-?d|one-dimensional|dimension|ndim|shape")


@pytest.mark.parametrize("m", ["abc", "1 2 3", b"abc", None, [1, "a"], {"a": 1}, object()], ids=repr)
def test_non_numeric_m(m):
    with pytest.raises((TypeError, ValueError)) as ei:
        LC(m, lam=1.0)
    assert_msg(ei, M_NAME)


def test_scalar_m():
    with pytest.raises((ValueError, TypeError)):
        LC(3.0, lam=1.0)


@pytest.mark.parametrize(
    "lam", [float("nan"), float("inf"), complex(0, float("inf")), complex(float("nan"), 1)], ids=repr
)
def test_non_finite_lambda(lam):
    with pytest.raises(ValueError) as ei:
        LC([1.0, 2.0], lam=lam)
    assert_msg(ei, FINITE, LAM_NAME)


@pytest.mark.parametrize("lam", ["1", "abc", None, [1.0], b"1"], ids=repr)
def test_non_numeric_lambda(lam):
    with pytest.raises((TypeError, ValueError)) as ei:
        LC([1.0, 2.0], lam=lam)
    assert_msg(ei, LAM_NAME)


XKINDS = KINDS + ["solve"]


def _xcall(op, kind, x):
    """`apply`, and solve for the vectors along x's last axis."""
    if kind == "solve":
        return op.solve(x, axis=-1) if np.ndim(x) >= 2 else op.solve(x)
    return apply(op, kind, x)


@pytest.mark.parametrize("kind", XKINDS)
@pytest.mark.parametrize("shape", [(9,), (5,), (3, 9), (7, 3)], ids=str)
def test_x_wrong_length(kind, shape):
    op = LC(np.r_[4.0, np.ones(6)], lam=0.5)  # N = 7, invertible
    bad = shape[-1]
    with pytest.raises(ValueError) as ei:
        _xcall(op, kind, np.ones(shape))
    assert_msg(ei, rf"\b{bad}\b", r"\b7\b")


@pytest.mark.parametrize("kind", XKINDS)
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), complex(0, -float("inf"))], ids=repr)
@pytest.mark.parametrize("shape", [(7,), (2, 7), (64, 7)], ids=str)
def test_x_non_finite(kind, bad, shape):
    op = LC(np.r_[4.0, np.ones(6)], lam=0.5)
    x = np.ones(shape, dtype=complex)
    x.flat[-2] = bad
    with pytest.raises(ValueError) as ei:
        _xcall(op, kind, x)
    assert_msg(ei, FINITE)


@pytest.mark.parametrize("kind", ["matvec", "rmatvec", "solve", "matmul", "rmatmul"])
@pytest.mark.parametrize("x", ["abcdefg", None, b"abcdefg", 3.0], ids=repr)
def test_x_non_numeric_or_scalar(kind, x):
    op = LC(np.r_[4.0, np.ones(6)], lam=0.5)
    with pytest.raises((TypeError, ValueError)):
        _xcall(op, kind, x)


def test_x_list_of_strings():
    op = LC(np.r_[4.0, np.ones(6)], lam=0.5)
    with pytest.raises((TypeError, ValueError)):
        op @ list("abcdefg")


# ---------------------------------------------------------------------------------------
# pickle and repr
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("protocol", range(2, pickle.HIGHEST_PROTOCOL + 1))
@pytest.mark.parametrize("lam", [0.0, 1.0, -1e-12, 1e12 * cmath.exp(2j), 0.5j], ids=["0", "1", "-1e-12", "1e12e^2i", "0.5j"])
@pytest.mark.parametrize("n", [1, 7, 100])
def test_pickle_roundtrip(protocol, lam, n):
    rng = rng_for("pickle", n, lam)
    m, x = crandn(rng, n), crandn(rng, 2, n)
    op = LC(m, lam=lam)
    op2 = pickle.loads(pickle.dumps(op, protocol=protocol))
    assert type(op2) is type(op)
    assert op2.n == n and op2.lam == op.lam
    np.testing.assert_array_equal(op2.first_row, op.first_row)
    np.testing.assert_array_equal(op2.apply(x), op.apply(x))
    np.testing.assert_array_equal(op2 @ x.T, op @ x.T)
    np.testing.assert_array_equal(op2.apply(x, trans="H"), op.apply(x, trans="H"))
    np.testing.assert_array_equal(op2.eigenvalues(), op.eigenvalues())


def test_pickle_from_first_column_and_algebra_results():
    rng = rng_for("pickle2")
    a = LC.from_first_column(crandn(rng, 9), 2 - 1j)
    for op in (a, a @ a, a.inv(), a.T, -a):
        op2 = pickle.loads(pickle.dumps(op))
        np.testing.assert_array_equal(op2.to_dense(), op.to_dense())


def test_repr():
    op = LC([1.25, -2.5, 4.75], lam=0.5j)
    r = repr(op)
    assert "LambdaCirculant" in r
    assert re.search(r"\b3\b", r), r  # n
    assert "0.5" in r, r  # λ
    for v in ("1.25", "2.5", "4.75"):
        assert v in r, r


# ---------------------------------------------------------------------------------------
# thread safety
# ---------------------------------------------------------------------------------------

THREAD_CASES = [(16, 1j), (64, cmath.exp(0.7j)), (257, 1e-8), (1000, 1e12), (4096, -1.0)]


@pytest.mark.parametrize("n,lam", THREAD_CASES, ids=[f"n{n}" for n, _ in THREAD_CASES])
def test_thread_safety_bit_identical(n, lam):
    # One operator shared by 4 threads over 64 calls (mixed kinds, single and batched so that
    # some calls release the GIL) must give exactly the serial results.
    rng = rng_for("threads", n, lam)
    op = LC(wellcond_row(rng, n, lam), lam=lam)
    kinds = ["matmul", "rmatvec", "matvec", "solve"]  # (x @ op is covered elsewhere)
    jobs = []
    for i in range(64):
        x = crandn(rng, n) if i % 3 else crandn(rng, 4, n)
        jobs.append((kinds[i % 4], x))

    def run(job):
        return _xcall(op, *job)

    serial = [run(j) for j in jobs]
    with ThreadPoolExecutor(4) as ex:
        parallel = list(ex.map(run, jobs))
    again = [run(j) for j in jobs]
    for s, p, a in zip(serial, parallel, again):
        np.testing.assert_array_equal(p, s)
        np.testing.assert_array_equal(a, s)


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


def test_arrays_in_use_by_another_thread_raise_value_error():
    # Thread A writes y through out= with the GIL released (N = 2^16 ≥ the release
    # threshold) and reads x. Meanwhile this thread reads y (all of it, and 64 entries of it),
    # writes into y, and writes into x.
    # Each call that collides with A must raise ValueError (reading y raised pyo3's
    # PanicException, from an unwrap in rust-numpy's borrow check); a 1 ms product in A leaves
    # this thread hundreds of chances to collide, so every kind must collide at least once.
    n = 1 << 16
    rng = np.random.default_rng(13)
    op = LC(crandn(rng, n), lam=-1)
    x, y = crandn(rng, n), np.empty(n, complex)
    z = op.solve(x)  # op @ z ≈ x: a write into x that does not collide leaves x about as it was
    done = threading.Event()

    def writer():
        try:
            for _ in range(300):
                op.matvec(x, out=y)
        finally:
            done.set()

    small = LC(crandn(rng, 64), lam=-1)
    calls = {
        "read y": lambda: op @ y,
        # A small read holds the GIL throughout and would skip the borrow tracking, but not
        # while a call writes with the GIL released.
        "read part of y": lambda: small @ y[:64],
        "write y": lambda: op.matvec(x, out=y),
        "write x": lambda: op.matvec(z, out=x),
    }
    collided = dict.fromkeys(calls, 0)
    t = threading.Thread(target=writer)
    t.start()
    while not done.is_set():
        for what, call in calls.items():
            try:
                call()
            except ValueError as e:
                assert "another thread" in str(e), str(e)
                collided[what] += 1
    t.join()
    assert all(collided.values()), collided
    # Free again: the same call gives the serial result, bit for bit.
    op.matvec(x, out=y)
    assert np.array_equal(y, op @ x)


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

    assert (_core.DIRECT_MAX, _core.DIRECT_CONVOLUTION_MAX) == (16, 32)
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
