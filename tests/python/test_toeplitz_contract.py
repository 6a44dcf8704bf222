"""The Toeplitz solves and the λ-circulant preconditioners keep the contract: a correct
result or a clear error, never success with a wrong answer, an abort or a hang.

* triangular solves of growing solutions (x_k = a^k): accurate (forward error against the
  exact a^k) or OverflowError-class ValueError where the solution overflows;
* Levinson on ill-conditioned HPD matrices: the true residual meets rtol, or LinAlgError
  (``check=False``: converged False);
* every solver at scales 1e±300 of T and of b: the right answer to its rtol or an error;
* strang/optimal at extreme λ against the formula evaluated in mpmath;
* from_symbol's allocations (subprocess under an address-space limit), a stagnating GMRES
  (subprocess with a timeout), and symbol values near the top of the range.
"""

import subprocess
import sys

import mpmath
import numpy as np
import pytest

import lambdacirc as lc


def lower(c, n):
    col = np.zeros(n, dtype=complex)
    col[: len(c)] = c
    return lc.Toeplitz(col, np.zeros(n))


# ---------------------------------------------------------------- triangular solves


@pytest.mark.parametrize("a,n", [(1.3, 100), (2.0, 60), (1.05, 2000), (-1.7, 90)])
def test_triangular_growing_solution_is_accurate(a, n):
    # T = lower-triangular with column (1, -a, 0, ...), b = e_0: x_k = a^k exactly. The
    # substitution's forward error is cond(T, x)·ε-sized (~k·ε after k steps), so 1e-12
    # relative per component; the old λ = 0 FFT solve had 1.1e-5 at (1.3, 100) and 1.0 at
    # (2, 60), both reported converged.
    b = np.zeros(n)
    b[0] = 1
    want = a ** np.arange(n)
    for T, rhs, flip in [
        (lower([1, -a], n), b, False),
        (lc.Toeplitz(np.r_[1.0, np.zeros(n - 1)], np.r_[1.0, -a, np.zeros(n - 2)]), b[::-1].copy(), True),
    ]:
        info = T.solve(rhs, check=False, full_output=True)
        x = info.x
        if flip:
            x = x[::-1]
        assert info.method == "triangular"
        assert info.converged and info.residual <= 1e-10
        assert np.max(np.abs(x - want) / np.abs(want)) < 1e-12


def test_triangular_overflowing_solution_is_an_error():
    # x_k = 2^k for k < 1100 passes 1e308 at k = 1024: the old solve returned a finite x
    # (max 3e16) as converged.
    n = 1100
    with pytest.raises(ValueError, match="overflows"):
        lower([1, -2], n).solve(np.r_[1.0, np.zeros(n - 1)])
    with pytest.raises(ValueError, match="overflows"):
        lower([1, -2], n).solve(np.r_[1.0, np.zeros(n - 1)], full_output=True)


def test_triangular_large_dense_checks_its_residual():
    # N·nnz above the substitution's budget: the λ = 0 solve, refined, with its true
    # residual (numpy's dense product, whose own error is ~N·ε‖T‖‖x‖ ≈ 1e-12 here) checked.
    rng = np.random.default_rng(1)
    n = 12000
    c = rng.standard_normal(n) / (1.0 + np.arange(n)) ** 2
    c[0] = 4.0
    T = lc.Toeplitz(c, np.zeros(n))
    b = rng.standard_normal(n)
    info = T.solve(b, check=False, full_output=True)
    x = info.x
    assert info.method == "triangular" and info.converged
    r = b - np.convolve(c, x)[:n]
    assert np.linalg.norm(r) <= 1e-10 * np.linalg.norm(b)
    # A growing solution on this path cannot meet rtol: LinAlgError, never converged.
    c2 = np.zeros(n)
    c2[0], c2[1] = 1.0, -1.3
    c2[2:] = 1e-300  # nonzero, so the column is full and the budget is exceeded
    with pytest.raises((np.linalg.LinAlgError, ValueError)):
        lc.Toeplitz(c2, np.zeros(n)).solve(np.r_[1.0, np.zeros(n - 1)])


# ---------------------------------------------------------------- Levinson


@pytest.mark.parametrize("eps", [1e-2, 1e-4, 1e-6, 1e-8, 1e-10])
def test_levinson_meets_rtol_or_raises(eps):
    # T_n(θ⁴ + eps), κ from ~1e4 to ~1e10. The old solve returned the recursion's x with
    # residual 2.5e-7 (eps = 1e-8) as converged.
    n = 500
    T = lc.Toeplitz.from_symbol(lambda th: th**4 + eps, n)
    A = T.to_dense().real
    b = np.ones(n)
    info = T.solve(b, method="levinson", check=False, full_output=True)
    x = info.x
    # numpy's dense residual carries ~N·ε‖A‖‖x‖; the solver's is the accurate product.
    r = np.linalg.norm(b - A @ x) / np.linalg.norm(b)
    noise = n * np.finfo(float).eps * np.linalg.norm(A, 2) * np.linalg.norm(x) / np.linalg.norm(b)
    if info.converged:
        assert info.residual <= 1e-10
        assert r <= 1e-10 + noise
    else:
        assert info.residual > 1e-10
        with pytest.raises(np.linalg.LinAlgError):
            T.solve(b, method="levinson")
    if eps >= 1e-4:
        # Well enough conditioned for refinement: it must succeed.
        assert info.converged


# ---------------------------------------------------------------- scales


def systems(n):
    rng = np.random.default_rng(n)
    # Lower triangular, HPD (Levinson/CG) and nonsymmetric (GMRES), all well conditioned.
    lo = np.r_[3.0, rng.standard_normal(n - 1) / (1 + np.arange(1, n)) ** 2]
    h = np.r_[4.0, 0.5 * rng.standard_normal(n - 1) / (1 + np.arange(1, n)) ** 2]
    g_c = np.r_[3.0, rng.standard_normal(n - 1) / (1 + np.arange(1, n)) ** 2]
    g_r = np.r_[3.0, rng.standard_normal(n - 1) / (1 + np.arange(1, n)) ** 2]
    return [
        ("triangular", lo, np.zeros(n)),
        ("levinson", h, h),
        ("cg", h, h),
        ("gmres", g_c, g_r),
    ]


@pytest.mark.parametrize("st", [1e-300, 1e-150, 1.0, 1e150, 1e300])
@pytest.mark.parametrize("sb", [1e-300, 1e-150, 1.0, 1e150, 1e300])
def test_every_solver_at_extreme_scales(st, sb):
    # T·st and b·sb: x = x_1·sb/st, representable when sb/st lies in 1e±300 (else an error
    # is the right answer too). Success means the residual the solver reports meets rtol AND
    # x agrees with the unscaled solution scaled (κ ≤ ~10 here, so 1e-8 relative).
    n = 64
    rng = np.random.default_rng(7)
    b1 = rng.standard_normal(n)
    for method, c, r in systems(n):
        T1 = lc.Toeplitz(c, r)
        x1 = T1.solve(b1, method=method)
        T = lc.Toeplitz(c * st, r * st)
        try:
            info = T.solve(b1 * sb, method=method, check=False, full_output=True)
            x = info.x
        except (ValueError, np.linalg.LinAlgError):
            assert not (1e-290 < sb / st < 1e290), (method, st, sb)
            continue
        if not info.converged:
            assert not info.residual <= 1e-10, (method, st, sb, info)
            continue
        assert np.isfinite(info.residual) and info.residual <= 1e-10
        want = x1 * (sb / st)
        if 1e-290 < sb / st < 1e290:
            err = np.linalg.norm((x - want) / (sb / st)) / np.linalg.norm(x1)
            assert err < 1e-8, (method, st, sb, err)


# ---------------------------------------------------------------- GMRES stagnation

STAGNATION = r"""
import numpy as np, lambdacirc as lc
n = 20000
# The cyclic shift Z (a circulant, as a Toeplitz): restarted GMRES(50) without a
# preconditioner makes no progress at all on Z x = e_0 (x = e_{n-1}).
c = np.zeros(n); c[1] = 1.0
r = np.zeros(n); r[n - 1] = 1.0
T = lc.Toeplitz(c, r)
b = np.zeros(n); b[0] = 1.0
info = T.solve(b, method="gmres", preconditioner=None, check=False, full_output=True)
x = info.x
assert not info.converged, info
try:
    T.solve(b, method="gmres", preconditioner=None)
    raise SystemExit("no error")
except np.linalg.LinAlgError:
    pass
print("ok", info.iterations)
"""


def test_gmres_stagnation_returns():
    # The old default budget (10N + 100 = 200 100 Krylov steps of length 20 000) did not
    # return within 30 s; the stagnation test stops after five cycles without progress.
    p = subprocess.run([sys.executable, "-c", STAGNATION], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.startswith("ok")


# ---------------------------------------------------------------- from_symbol: memory

ALLOC = r"""
import resource, sys
import numpy as np, lambdacirc as lc
n = int(sys.argv[1]); which = sys.argv[2]; headroom = int(sys.argv[3]) << 20
# The limit is the interpreter's own address space (numpy and lambdacirc imported) plus the
# headroom, so that the allocations of the call itself are what meets it.
size = int(open("/proc/self/status").read().split("VmSize:")[1].split()[0]) * 1024
resource.setrlimit(resource.RLIMIT_AS, (size + headroom, size + headroom))
try:
    if which == "toeplitz":
        lc.Toeplitz.from_symbol(lambda th: np.cos(th) + 2, n)
    else:
        lc.preconditioners.from_symbol(lambda th: np.cos(th) + 2, n, 1.0)
    print("ok")
except MemoryError as e:
    print("MemoryError", e)
"""


@pytest.mark.parametrize(
    "n, headroom_mib",
    # n = 2^23 needs more than 1 GiB (its grids, the operator's tables and FFT plans), so
    # either headroom runs out in a different allocation; n = 2^40's grid is 8.8e12 bytes.
    [(2**23, 64), (2**23, 1024), (2**40, 4096)],
)
@pytest.mark.parametrize("which", ["toeplitz", "preconditioner"])
def test_from_symbol_too_large_is_memory_error(n, headroom_mib, which):
    # A subprocess: a failed allocation that is not checked aborts the process.
    p = subprocess.run(
        [sys.executable, "-c", ALLOC, str(n), which, str(headroom_mib)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.startswith("MemoryError"), p.stdout
    if n == 2**40:
        assert "bytes" in p.stdout


def test_from_symbol_near_the_top_of_the_range():
    # f = 2e304·(1 + cos θ)·(2 + cos θ): t_0 = 2e304·2.5, t_1 = 2e304·1.5, t_2 = 2e304·0.25,
    # the rest 0. The samples' FFT sums overflowed (refused as a non-finite first column).
    T = lc.Toeplitz.from_symbol(lambda th: 2e304 * (1 + np.cos(th)) * (2 + np.cos(th)), 8)
    want = 2e304 * np.array([2.5, 1.5, 0.25, 0, 0, 0, 0, 0])
    assert np.all(np.abs(T.first_column - want) <= 1e-13 * 2e304 * 2.5)
    # Samples up to 1.28e308 (the coefficients are bounded by max|f|, so they fit).
    T = lc.Toeplitz.from_symbol(lambda th: 1.7e308 * (0.5 + 0.25 * np.cos(th)), 4)
    want = 1.7e308 * np.array([0.5, 0.125, 0, 0])
    assert np.all(np.abs(T.first_column - want) <= 1e-13 * 1.7e308)


# ---------------------------------------------------------------- preconditioners at extreme λ

mpmath.mp.dps = 40


def ref_rows(T, lam):
    """strang's and optimal's first rows by the formulas, in mpmath."""
    n = T.n
    c = [mpmath.mpc(complex(z)) for z in T.first_column]
    r = [mpmath.mpc(complex(z)) for z in T.first_row]
    L = mpmath.mpc(lam)
    s, o, ob = [], [], []
    for d in range(n):
        if 2 * d < n:
            s.append(r[d])
        elif 2 * d > n:
            s.append(c[n - d] / L)
        else:
            s.append((r[d] + c[n - d] / L) / 2)
        if d == 0:
            o.append(r[0])
            ob.append(abs(r[0]))
        else:
            a, bb = n - d, d
            den = a + bb * abs(L) ** 2
            o.append((r[d] * a + mpmath.conj(L) * c[n - d] * bb) / den)
            ob.append((a * abs(r[d]) + bb * abs(L) * abs(c[n - d])) / den)
    return s, o, ob


@pytest.mark.parametrize(
    "lam", [1e-160, 3e-162, 1e-300, 1e155, 1e200, 1e200j, -3e250 + 1e250j, 1.0, -1.0, 0.5 + 0.5j]
)
def test_strang_and_optimal_at_extreme_lambda(lam):
    # Each entry is a few roundings of the formula: 1e-14 relative to its terms' sizes. Forming
    # |λ|² (0 or ∞ beyond 2^±537) would give 9e-2 relative error at λ = 3e-162 and 0 for
    # entries of size ~1 in λ·m_d at λ = 1e200.
    rng = np.random.default_rng(3)
    n = 9
    T = lc.Toeplitz(rng.standard_normal(n) + 1j * rng.standard_normal(n), rng.standard_normal(n) + 1j * rng.standard_normal(n))
    s_ref, o_ref, o_bound = ref_rows(T, lam)
    try:
        S = lc.preconditioners.strang(T, lam)
    except ValueError as e:
        # Only where an entry t/λ overflows, and the message names λ.
        assert max(abs(complex(z)) for z in s_ref) > 1.7e308
        assert "lambda" in str(e)
    except np.linalg.LinAlgError:
        pass  # singular to the preconditioners' tolerance (tiny or huge rows)
    else:
        for got, want in zip(S.first_row, s_ref):
            assert abs(mpmath.mpc(complex(got)) - want) <= 1e-14 * abs(want) + 1e-300
    try:
        O = lc.preconditioners.optimal(T, lam)
    except np.linalg.LinAlgError:
        return
    for got, want, bound in zip(O.first_row, o_ref, o_bound):
        assert abs(mpmath.mpc(complex(got)) - want) <= 1e-14 * bound + 1e-300


# ---------------------------------------------------------------- from_symbol: breakpoints


def abs_kink_coefficients(n, beta):
    """t_k of |θ − β| on [−π, π]: (F(π) + F(−π) − 2F(β))/(2π), F = e^{−ikθ}(i(θ−β)/k + 1/k²)."""
    k = np.arange(1, n)
    F = lambda th: np.exp(-1j * k * th) * (1j * (th - beta) / k + 1 / k**2)
    t0 = ((np.pi - beta) ** 2 + (np.pi + beta) ** 2) / (4 * np.pi)
    return np.r_[t0, (F(np.pi) + F(-np.pi) - 2 * F(beta)) / (2 * np.pi)]


@pytest.mark.parametrize("n", [1, 40, 1000])
def test_breakpoints_make_off_grid_kinks_accurate(n):
    # Without breakpoints the grid rule is 1.9e-9 off (1.1e-9 relative); with the kink named
    # the piecewise rule is at rounding: 1e-13 absolute (max|t| ≈ 1.7; the sums over ~50·n
    # nodes round like √nodes·ε).
    f = lambda th: np.abs(th - 1.0)
    want = abs_kink_coefficients(n, 1.0)
    T = lc.Toeplitz.from_symbol(f, n, breakpoints=[1.0])
    assert np.max(np.abs(T.first_column - want)) < 1e-13
    assert np.array_equal(T.first_row, np.conj(T.first_column))
    if n == 40:
        old = lc.Toeplitz.from_symbol(f, n)
        assert np.max(np.abs(old.first_column - want)) > 1e-10


def test_breakpoints_errors_and_smooth_agreement():
    # A kink not named: the estimate (P against 2P panels) exceeds 1e-10·max|t|.
    with pytest.raises(ValueError, match="did not converge"):
        lc.Toeplitz.from_symbol(lambda th: np.abs(th - 1.0), 64, breakpoints=[2.0])
    for bad in [[np.nan], [-np.pi], [4.0]]:
        with pytest.raises(ValueError, match="breakpoints"):
            lc.Toeplitz.from_symbol(lambda th: th**2, 8, breakpoints=bad)
    with pytest.raises(ValueError, match="4096"):
        lc.Toeplitz.from_symbol(lambda th: th**2, 5000, breakpoints=[1.0])
    # A smooth symbol: both rules agree to rounding (1e-13, the grid rule's own tolerance).
    g = lambda th: th**4 + 1 + np.sin(th)
    a = lc.Toeplitz.from_symbol(g, 200)
    b = lc.Toeplitz.from_symbol(g, 200, breakpoints=[0.3, -2.0])
    assert np.max(np.abs(a.first_column - b.first_column)) < 1e-13
    assert np.max(np.abs(a.first_row - b.first_row)) < 1e-13
