"""lc.paradiag keeps the contract at the edges of double precision: the solves at F and A_j
scaled by 1e±300 (the problem is scaled by powers of two, the reported residual is the true
one), K @ U near the overflow threshold (±inf only where the exact product overflows, never
NaN), the α range of P_α⁻¹ (cond(V) bounded), and a grid too large to allocate (MemoryError
before any work, in a subprocess with a timeout).

References: the dense K = Σ_j B_j ⊗ A_j of test_paradiag.py, solved with numpy at scale 1;
the exact K U in mpmath. Tolerances: a relative residual ρ bounds the relative error of U by
cond₂(K)·ρ (computed from the dense K), which is what the solution comparisons assert."""

import math
import os
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

sp = pytest.importorskip("scipy.sparse")
mpmath = pytest.importorskip("mpmath")

import lambdacirc as lc  # noqa: E402
from test_paradiag import dense, k_dense  # noqa: E402  (the dense references)

pd = lc.paradiag
EPS = np.finfo(float).eps
NT, NX = 8, 5


def heat(kind):
    """Backward Euler for u' = Δu on NX points, NT steps: K = I ⊗ (I − Δt·L) + Σ ⊗ (−I),
    Σ the shift; A_0 = I − Δt·L as a diagonal (a DST-diagonalised L) or sparse tridiagonal."""
    dt = 0.1
    cols = [np.eye(NT)[0], -np.eye(NT)[1]]
    if kind == "diagonal":
        lam = -4 * np.sin(np.pi * np.arange(1, NX + 1) / (2 * (NX + 1))) ** 2
        mats = [1 - dt * lam, np.ones(NX)]
    else:
        lap = sp.diags([np.ones(NX - 1), -2 * np.ones(NX), np.ones(NX - 1)], [-1, 0, 1])
        mats = [sp.identity(NX) - dt * lap, sp.identity(NX)]
    return cols, mats


def scaled(mats, s):
    return [m * s for m in mats]


F = np.random.default_rng(7).standard_normal((NT, NX))
RTOL = 1e-10
METHODS = [("gmres", False), ("stationary", False), ("stationary", True)]


def check_solution(cols, mats, f, res, u_scale):
    """The result's U is u_scale times the solution of the unscaled problem to within
    cond(K)·(the reported residual), and the reported residual is the true one (recomputed
    here in the normal range, from U/u_scale)."""
    k = k_dense(cols, mats)
    f1 = f.ravel()
    u_ref = np.linalg.solve(k, f1)
    assert res.converged and math.isfinite(res.residual) and res.residual <= RTOL
    assert np.isfinite(res.U).all()
    u1 = (res.U / u_scale).ravel()
    true = np.linalg.norm(f1 - k @ u1) / np.linalg.norm(f1)
    # The reported residual against the recomputed one: they differ by the rounding of the
    # two products (a few ε relative to ‖K‖‖U‖/‖F‖ ≤ cond(K)) and of U/u_scale.
    cond = np.linalg.cond(k)
    assert abs(true - res.residual) <= 16 * EPS * cond, (true, res.residual)
    err = np.linalg.norm(u1 - u_ref) / np.linalg.norm(u_ref)
    assert err <= cond * (true + 16 * EPS), (err, cond, true)


@pytest.mark.parametrize("method,adaptive", METHODS)
@pytest.mark.parametrize("kind", ["diagonal", "sparse"])
@pytest.mark.parametrize("scale", [1e160, 1e300, 1e-170, 1e-300])
def test_solve_with_rhs_at_extreme_scales(method, adaptive, kind, scale):
    # Without the power-of-two scaling: U = 0 with converged=True and residual NaN (‖F‖
    # overflows) or 0 (‖F‖ underflows to zero).
    cols, mats = heat(kind)
    res = pd.solve(cols, mats, F * scale, method=method, adaptive=adaptive, rtol=RTOL,
                   alpha=1e-4)
    check_solution(cols, mats, F, res, scale)


@pytest.mark.parametrize("method,adaptive", METHODS)
@pytest.mark.parametrize("kind", ["diagonal", "sparse"])
@pytest.mark.parametrize("scale", [1e160, 1e300, 1e-170, 1e-300])
def test_solve_with_blocks_at_extreme_scales(method, adaptive, kind, scale):
    # Without the power-of-two scaling: GMRES with A_j ~ 1e300 refuses with "U must be
    # finite" (an argument the caller never passed), and with A_j ~ 1e-300 returns U = 0
    # unconverged.
    cols, mats = heat(kind)
    res = pd.solve(cols, scaled(mats, scale), F, method=method, adaptive=adaptive, rtol=RTOL,
                   alpha=1e-4)
    check_solution(cols, mats, F, res, 1 / scale)


@pytest.mark.parametrize("method", ["gmres", "stationary"])
def test_solve_with_blocks_and_rhs_scaled_together(method):
    cols, mats = heat("sparse")
    # Both huge: U is of order 1.
    res = pd.solve(cols, scaled(mats, 1e300), F * 1e300, method=method, rtol=RTOL)
    check_solution(cols, mats, F, res, 1.0)
    # Columns scaled too: c_j·A_j ~ 1e500 overflows unless each factor is scaled.
    res = pd.solve([c * 1e250 for c in cols], scaled(mats, 1e250), F * 1e300, method=method,
                   rtol=RTOL)
    check_solution(cols, mats, F, res, 1e300 / 1e250 / 1e250)


@pytest.mark.parametrize("method", ["gmres", "stationary"])
def test_unrepresentable_solutions_are_clear_errors(method):
    cols, mats = heat("diagonal")
    # U ~ 1e600: overflows.
    with pytest.raises(ValueError, match="overflows double precision"):
        pd.solve(cols, scaled(mats, 1e-300), F * 1e300, method=method)
    # U ~ 1e-600: underflows to zero, so its true residual is 1: not converged, said so.
    with pytest.raises(np.linalg.LinAlgError, match="underflows"):
        pd.solve(cols, scaled(mats, 1e300), F * 1e-300, method=method)
    r = pd.solve(cols, scaled(mats, 1e300), F * 1e-300, method=method, check=False)
    assert not r.converged and r.residual == pytest.approx(1.0)


def test_a_user_solver_sees_its_own_blocks():
    # With solver=, only F is scaled: the solver's shift coefficients are those of the
    # given columns, so it solves with its own A_j.
    cols, mats = heat("diagonal")
    big = scaled(mats, 1e300)

    def solver(d, r):
        return r / (d[0] * big[0] + d[1] * big[1])

    res = pd.solve(cols, big, F * 1e100, solver=solver, rtol=RTOL)
    check_solution(cols, mats, F, res, 1e100 / 1e300)


# --- K U near the overflow threshold --------------------------------------------------------


def exact_product(cols, mats, u):
    """K U in mpmath (60 digits), rounded to doubles: ±inf where the exact value overflows."""
    mpmath.mp.dps = 60
    k = k_dense(cols, mats).astype(complex)
    uf = u.ravel().astype(complex)
    out = np.empty(uf.shape, dtype=complex)
    mag = np.empty(uf.shape)
    for i in range(len(uf)):
        acc = mpmath.mpc(0)
        s = mpmath.mpf(0)
        for j in range(len(uf)):
            if k[i, j] != 0 and uf[j] != 0:
                t = mpmath.mpc(k[i, j]) * mpmath.mpc(uf[j])
                acc += t
                s += abs(t)
        out[i] = complex(float(acc.real), float(acc.imag))
        mag[i] = float(s)
    return out.reshape(u.shape), mag.reshape(u.shape)


def _forms(a):
    return {"diagonal": a, "dense": np.diag(a), "sparse": sp.diags(a)}


@pytest.mark.parametrize("kind", ["diagonal", "dense", "sparse"])
@pytest.mark.parametrize("case", ["complex_cancel", "one_row_overflows", "mixed"])
def test_products_near_overflow_are_inf_only_where_the_exact_value_overflows(kind, case):
    # The traps: a plain complex product gives NaN here (inf − inf where the exact real part
    # is 0), and a path that gives up would refuse with "the product overflows".
    nt, nx = 4, 3
    if case == "complex_cancel":
        cols = [np.eye(nt)[0], np.eye(nt)[1]]
        a = [np.full(nx, 1.5 + 1.5j), np.ones(nx)]
        u = np.full((nt, nx), 1e308 + 1e308j)
    elif case == "one_row_overflows":
        cols = [1.5 * np.eye(nt)[0], -np.eye(nt)[1]]
        a = [np.ones(nx), np.ones(nx)]
        u = np.full((nt, nx), 1.5e308)
    else:
        cols = [np.eye(nt)[0], np.eye(nt)[1]]
        a = [np.array([1.5, 1.0, -1.0]), np.array([1.5, 1.0, 1.0])]
        u = np.full((nt, nx), 1e308)
        u[:, 1] = 1.0
    mats = [_forms(x)[kind] for x in a]
    got = pd.AllAtOnce(cols, mats) @ u
    want, mag = exact_product(cols, mats, u)
    assert not np.isnan(got).any()
    assert not np.isfinite(want).all()  # each case overflows somewhere, and not everywhere
    assert np.isfinite(np.r_[want.real.ravel(), want.imag.ravel()]).any()
    for part in (np.real, np.imag):
        g, w = part(got), part(want)
        inf = ~np.isfinite(w)
        np.testing.assert_array_equal(g[inf], w[inf])
        # Finite parts: the rounding of J products and sums, a few ε of Σ|terms|.
        assert np.all(np.abs(g[~inf] - w[~inf]) <= 8 * EPS * mag[~inf]), (g, w)


def test_products_in_range_are_unchanged():
    cols, mats = heat("sparse")
    k = pd.AllAtOnce(cols, mats)
    np.testing.assert_allclose(k @ F, (k_dense(cols, mats) @ F.ravel()).reshape(NT, NX),
                               rtol=0, atol=8 * EPS * np.abs(F).max())


# --- the α range of P_α⁻¹ ---------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["diagonal", "sparse"])
@pytest.mark.parametrize("alpha", [1e-300, 1e300, 1e-16, -3e15, 1e-20j])
def test_alphas_whose_round_off_floor_is_meaningless_are_refused(kind, alpha):
    # Without the bound, α = 1e-300 and 1e300 would be accepted and P_α⁻¹ come back
    # 1e170–1e224 times too large. cond(V) = max(|α|, 1/|α|)^((N_t−1)/N_t) > 1e-3/ε ≈ 4.5e12
    # for each of these.
    cols, mats = heat(kind)
    cond = max(abs(alpha), 1 / abs(alpha)) ** ((NT - 1) / NT)
    assert EPS * cond > 1e-3
    with pytest.raises(ValueError, match=r"cond\(V\).*exceeds 1e-3") as e:
        pd.Preconditioner(cols, mats, alpha)
    msg = str(e.value)
    stated = float(re.search(r"\(N_t-1\)/N_t\) = ([0-9.e+-]+)", msg).group(1))
    assert stated == pytest.approx(cond, rel=1e-3) and "alpha =" in msg
    with pytest.raises(ValueError, match=r"cond\(V\)"):
        pd.solve(cols, mats, F, alpha=alpha)


@pytest.mark.parametrize("alpha", [0, 0.0j, float("nan"), float("inf"), complex(1, float("inf"))])
def test_zero_and_non_finite_alphas_are_refused(alpha):
    cols, mats = heat("diagonal")
    with pytest.raises(ValueError, match="alpha"):
        pd.Preconditioner(cols, mats, alpha)


@pytest.mark.parametrize("alpha", [1e-12, 1e12, -1e-12j])
def test_alphas_at_the_edge_of_the_range_still_invert_p(alpha):
    # Inside the bound P_α⁻¹ P_α u = u to within the round-off floor c·ε·cond(V)·cond(S)
    # (c = 8(1 + log₂N_t) as in tests/integration/paradiag.rs; the heat problem's shifted systems have
    # cond(S) < 10).
    cols, mats = heat("diagonal")
    p = pd.Preconditioner(cols, mats, alpha)
    jj, kk = np.indices((NT, NT))
    circ = [np.asarray(c)[(jj - kk) % NT] * np.where(jj < kk, alpha, 1) for c in cols]
    pden = sum(np.kron(c, dense(a)) for c, a in zip(circ, mats))
    u = np.random.default_rng(1).standard_normal(NT * NX)
    back = p.solve((pden @ u).reshape(NT, NX)).ravel()
    cond = max(abs(alpha), 1 / abs(alpha)) ** ((NT - 1) / NT)
    tol = 80 * EPS * (1 + math.log2(NT)) * cond
    assert np.linalg.norm(back - u) / np.linalg.norm(u) <= tol < 1


# --- sizes that cannot be allocated -----------------------------------------------------------

AS_LIMIT = 16 << 30


def _limit_memory():
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (AS_LIMIT, AS_LIMIT))


@pytest.mark.parametrize("path", ["core", "diagonal", "sparse"])
def test_a_grid_too_large_to_allocate_is_a_memory_error_before_any_work(path):
    # (N_t, N_x) = (2^17, 2^17): 2^34 points, 256 GiB per array. Checked late, the diagonal
    # constructor would run its O(N_t·N_x) check of the denominators (minutes), the sparse
    # path begin 2^17 factorisations. Each case runs in a subprocess with a 16 GiB address-space
    # limit and a timeout (a hang fails the test).
    code = textwrap.dedent(f"""
        import numpy as np, lambdacirc as lc, scipy.sparse as sp
        n = 1 << 17
        cols = [np.eye(1, n, 0)[0], -np.eye(1, n, 1)[0]]
        path = {path!r}
        try:
            if path == "core":
                lc._core._ParadiagDiagonal(np.stack(cols), np.ones((2, n)) * [[2.0], [1.0]], 0.1)
            elif path == "diagonal":
                lc.paradiag.Preconditioner(cols, [np.full(n, 2.0), np.ones(n)], 0.1)
            else:
                lc.paradiag.Preconditioner(cols, [2 * sp.identity(n), sp.identity(n)], 0.1)
        except MemoryError as e:
            print("MemoryError:", e)
        else:
            print("no error")
    """)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", RAYON_NUM_THREADS="2")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60, env=env, preexec_fn=_limit_memory)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("MemoryError:"), r.stdout + r.stderr
    assert "(N_t, N_x)" in r.stdout


# --- the executor path's arguments and failures -----------------------------------------------


def test_preconditioner_chunksize_is_any_integral_and_bool_or_float_is_a_type_error():
    import concurrent.futures as cf

    cols, mats = heat("sparse")
    ref = pd.Preconditioner(cols, mats, 0.1).solve(F)
    with cf.ThreadPoolExecutor(2) as ex:
        got = pd.Preconditioner(cols, mats, 0.1, executor=ex, chunksize=np.int64(2)).solve(F)
        np.testing.assert_array_equal(got, ref)  # the same operations per mode
        for bad in (True, 1.5, np.float64(2)):
            with pytest.raises(TypeError, match="chunksize"):
                pd.Preconditioner(cols, mats, 0.1, executor=ex, chunksize=bad)
        with pytest.raises(ValueError, match="chunksize"):
            pd.Preconditioner(cols, mats, 0.1, executor=ex, chunksize=np.int64(0))


def test_preconditioner_on_a_shut_down_pool_is_an_error_naming_the_chunk():
    import concurrent.futures as cf

    from lambdacirc._executor import ExecutorError

    cols, mats = heat("sparse")
    ex = cf.ThreadPoolExecutor(2)
    ex.shutdown()
    with pytest.raises(ExecutorError, match=r"chunk 0 \(time modes \[0, 1\]\) could not be "
                                            r"submitted"):
        pd.Preconditioner(cols, mats, 0.1, executor=ex, chunksize=2)
