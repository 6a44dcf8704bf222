"""Independent references shared by the pytest files.

Nothing here calls lambdacirc: every reference is built from the definitions, so that a test
compares the package with something that cannot share its bugs.

- ``dense``: the dense λ-circulant from its definition, Φ[j, k] = m_{(k−j) mod N}, times λ
  when k < j; ``dense_apply``: its Φx, Φᴴx and Φᵀx (numpy, float64).
- ``mp_apply``: Φx, Φᴴx or Φᵀx by the direct sum in mpmath at 40 digits.
- ``mp_eigenvalues``: the eigenvalue formula μ_l = Σ_k m_k γ^k e^{−2πikl/N} (γ the principal
  λ^(1/N)) in mpmath at 40 digits; ``ld_eigenvalues``: the same with the powers and twiddles
  from mpmath and the O(N²) sum in 80-bit long double (for N > 64); ``ref_eigenvalues``
  chooses. ``row_from_eigenvalues`` inverts the formula.
- ``ref_solve``: numpy.linalg.solve of ``dense``, or scipy's Levinson solver for N > 257.
- ``dense_pcg``: textbook PCG on dense matrices (the iteration count).
- ``crandn``: complex Gaussian data; ``relerr``: the normwise relative error.
- ``PROD_TOL``: the products' contract, 1e-13 normwise relative to the exact product.

test_reference.py checks these references against each other.
"""

import cmath
import functools
import math

import numpy as np
import scipy.linalg
from mpmath import mp


def crandn(rng, *shape):
    """Complex standard normal samples of the given shape."""
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def dense(m, lam):
    """The dense λ-circulant: Φ[j, k] = m[(k − j) % N], times λ when k < j (a Toeplitz matrix
    with first row m and first column m_0, λ·m_{N−1}, …, λ·m_1)."""
    m = np.asarray(m, dtype=np.complex128)
    return scipy.linalg.toeplitz(np.concatenate((m[:1], complex(lam) * m[:0:-1])), m)


def relerr(a, b):
    """Normwise (Frobenius over all entries) relative error of a with respect to b (the
    absolute error when b = 0)."""
    a = np.asarray(a, dtype=np.complex128)
    b = np.asarray(b, dtype=np.complex128)
    assert a.shape == b.shape, (a.shape, b.shape)
    nb = np.linalg.norm(b)
    d = np.linalg.norm(a - b)
    return d / nb if nb > 0 else d


# ---------------------------------------------------------------------------------------
# the products' contract
# ---------------------------------------------------------------------------------------


# Contract: normwise relative error ≤ 1e-13 against an exact reference. The numpy dense
# product is used as the reference here: its own error is ≲ ε·√N·‖|Φ||x|‖, which for random
# data stays ≲ 1e-14 relative to ‖y‖ at N ≤ 1000 (also for |λ| = 1e±12, where one of the
# triangles dominates both ‖Φ‖ and ‖y‖), i.e. 10× inside the tolerance. The extreme cases are
# re-checked against a 40-digit mpmath product in test_products_against_mpmath.
PROD_TOL = 1e-13


# ---------------------------------------------------------------------------------------
# products
# ---------------------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------------------
# eigenvalues
# ---------------------------------------------------------------------------------------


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


def row_from_eigenvalues(mu, lam):
    """The first row whose λ-circulant has eigenvalues μ (inverse of the formula)."""
    n = len(mu)
    c = np.fft.ifft(mu)  # μ_l = Σ c_k e^{−2πikl/N}
    k = np.arange(n)
    ginv = np.exp(-k * (math.log(abs(lam)) + 1j * cmath.phase(lam)) / n)
    return c * ginv


# ---------------------------------------------------------------------------------------
# solve
# ---------------------------------------------------------------------------------------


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


def dense_pcg(A, Minv, b, rtol, maxiter=100000):
    """Textbook PCG on the dense A with the dense preconditioner inverse Minv, from x0 = 0,
    stopping when the recursive ‖r‖ ≤ rtol·‖b‖: the iteration count."""
    x = np.zeros_like(b)
    r = b.copy()
    z = Minv @ r
    p = z.copy()
    rz = np.vdot(r, z)
    nb = np.linalg.norm(b)
    for k in range(1, maxiter + 1):
        q = A @ p
        a = rz / np.vdot(p, q)
        x += a * p
        r -= a * q
        if np.linalg.norm(r) <= rtol * nb:
            return k
        z = Minv @ r
        rz_new = np.vdot(r, z)
        p = z + (rz_new / rz) * p
        rz = rz_new
    return maxiter
