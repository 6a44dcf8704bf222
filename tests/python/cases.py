"""Shared test cases of the operator tests: the parameter sets (λ, N, product kinds), the
fixed-seed inputs, and the calls under test.

- ``LAMBDAS`` (``all_lams``, ``nonzero_lams``, ``unit_lams``): λ from 0 and 1e-12 to 1e12,
  on and off the unit circle; ``SIZES``: N from 1 to 1000, powers of two, primes and others.
- ``KINDS``: the four product kinds ``op @ x``, ``op.matvec``, ``op.rmatvec``, ``x @ op``;
  ``apply(op, kind, x)`` calls one of them on one vector or a batch (..., N) of rows;
  ``_xcall`` adds ``"solve"`` (``XKINDS``). The matching references are
  ``reference.dense_apply`` and ``reference.ref_solve``.
- ``rng_for(*key)``: a numpy Generator with a fixed seed, different for every parameter
  combination; ``wellcond_row``: a first row whose Φ has κ_∞ ≤ 3 for its λ.
- ``theta4``: the symbol θ⁴ + 1 of the Toeplitz tests (the PCG table's first row).
- ``SINGULAR_CASES``: exactly singular operators (for solve, inv and negative powers);
  ``assert_msg``: an error message matches every pattern.

Convention under test (row convention): for first row m = (m_0, …, m_{N−1}) and factor λ,

    Φ[j, k] = m_{(k−j) mod N}        for k ≥ j
    Φ[j, k] = λ · m_{(k−j) mod N}    for k < j,

γ = principal λ^(1/N) (arg λ ∈ (−π, π]) and μ_l = Σ_k m_k γ^k e^{−2πikl/N}, l = 0…N−1.
"""

import cmath
import math
import re
import zlib

import numpy as np
import pytest

import lambdacirc as lc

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
all_lams = pytest.mark.parametrize("lam", LAM_VALUES, ids=LAM_IDS)
nonzero_lams = pytest.mark.parametrize(
    "lam", [v for _, v in NONZERO], ids=[i for i, _ in NONZERO]
)
unit_lams = pytest.mark.parametrize("lam", [v for _, v in UNIT], ids=[i for i, _ in UNIT])
KINDS = ["matmul", "matvec", "rmatvec", "rmatmul"]
XKINDS = KINDS + ["solve"]


# ---------------------------------------------------------------------------------------
# fixed-seed inputs
# ---------------------------------------------------------------------------------------


def rng_for(*key):
    """A fixed-seed Generator, different for every parameter combination."""
    return np.random.default_rng([SEED, zlib.crc32(repr(key).encode())])


def wellcond_row(rng, n, lam):
    """A first row whose Φ is strictly diagonally dominant with margin ≥ 1 for this λ:
    |m_0| = 2, and every other entry is scaled so that it and λ times it are at most 1/N
    in modulus (row sums of off-diagonal moduli < 1). Hence κ_∞(Φ) ≤ 3·1/(2−1) = 3."""
    s = max(1.0, abs(lam))
    r = np.sqrt(rng.uniform(0, 1, n)) * np.exp(2j * np.pi * rng.uniform(0, 1, n))
    m = r / (n * s)
    m[0] = 2.0 * np.exp(2j * np.pi * rng.uniform())
    return m


SINGULAR_CASES = [
    (np.ones(7), 1.0),  # μ_l = 0 for l ≠ 0
    (np.r_[1.0, -1.0, np.zeros(5)], 1.0),  # 1 − z vanishes at z_0 = 1
    (np.r_[1.0, -1.0, np.zeros(15)], 1.0),
    (np.r_[cmath.exp(1j * math.pi / 5), -1.0, 0, 0, 0], -1.0),  # γ − z at z_0 = γ
    (np.r_[0.0, 1.0, 2.0], 0.0),  # λ = 0, m_0 = 0: nilpotent
    (np.zeros(4), 0.5j),
    (np.array([0.0]), 3.0),
]


# ---------------------------------------------------------------------------------------
# the calls under test
# ---------------------------------------------------------------------------------------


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


def _xcall(op, kind, x):
    """`apply`, and solve for the vectors along x's last axis."""
    if kind == "solve":
        return op.solve(x, axis=-1) if np.ndim(x) >= 2 else op.solve(x)
    return apply(op, kind, x)


def assert_msg(excinfo, *patterns):
    msg = str(excinfo.value)
    for p in patterns:
        assert re.search(p, msg), f"message {msg!r} does not match {p!r}"


def theta4(th):
    """The symbol θ⁴ + 1 (smooth on [−π, 0] and [0, π], kinked at ±π periodically)."""
    return th**4 + 1
