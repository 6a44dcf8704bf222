"""lc.paradiag: P_α⁻¹, K and the all-at-once solves against dense numpy references, the 2-D wave
table of the ParaDiag authors, sequential time stepping, pickling, executors and errors.

Dense references: P_α = Σ_j C_j(α) ⊗ A_j and K = Σ_j B_j ⊗ A_j built entry by entry
(C_j(α)[n, m] = c_j[(n − m) mod N_t]·(α if n < m else 1), B_j its lower triangle), solved with
numpy.linalg.solve. Tolerances: the transforms V, V⁻¹ have condition number about 1/|α|, so
P_α⁻¹ is accurate to a small multiple of ε·cond(S_k)/|α|; the test problems have
well-conditioned shifted systems, and 1e-12·max(1, 1/|α|) leaves a margin of 10-100 over what
is measured."""

import concurrent.futures as cf
import multiprocessing
import pathlib
import pickle
import re

import numpy as np
import pytest

sp = pytest.importorskip("scipy.sparse")
import scipy.fft  # noqa: E402
import scipy.sparse.linalg as spl  # noqa: E402

import lambdacirc as lc  # noqa: E402

pd = lc.paradiag
ROOT = pathlib.Path(__file__).resolve().parents[2]
EPS = np.finfo(float).eps
ALPHAS = [0.3, -0.2, 0.1 + 0.4j, 1e-6, -1e-3j]


# --- dense references ----------------------------------------------------------------------


def circulant(c, alpha):
    n = len(c)
    j, k = np.indices((n, n))
    return np.asarray(c)[(j - k) % n] * np.where(j < k, alpha, 1)


def toeplitz_lower(c):
    n = len(c)
    j, k = np.indices((n, n))
    return np.where(j >= k, np.asarray(c)[(j - k) % n], 0)


def dense(m):
    if sp.issparse(m):
        return m.toarray()
    m = np.asarray(m)
    return np.diag(m) if m.ndim == 1 else m


def p_dense(cols, mats, alpha):
    return sum(np.kron(circulant(c, alpha), dense(a)) for c, a in zip(cols, mats))


def k_dense(cols, mats):
    return sum(np.kron(toeplitz_lower(c), dense(a)) for c, a in zip(cols, mats))


def problem(kind, n_t=7, n_x=5, cplx=False, seed=0):
    """Two blocks: B_0 = a banded lower Toeplitz, B_1 = −Σ; A_0 diagonally dominant, A_1 = I
    (so every shifted system is well conditioned)."""
    rng = np.random.default_rng(seed)
    c0 = np.zeros(n_t)
    c0[:3] = [2.0, 0.5, 0.25][:n_t]
    c1 = np.zeros(n_t)
    c1[1:2] = -1.0
    a0 = rng.standard_normal((n_x, n_x)) * 0.3 + 4 * np.eye(n_x)
    a1 = np.eye(n_x)
    if cplx:
        c0 = c0 + 0.3j * np.roll(c0, 1) * (np.arange(n_t) > 0)
        a0 = a0 + 0.2j * rng.standard_normal((n_x, n_x))
    if kind == "diagonal":
        mats = [np.diag(a0).copy(), np.ones(n_x)]
    elif kind == "sparse":
        mats = [sp.csr_matrix(a0), sp.identity(n_x, format="csc")]
    elif kind == "mixed":
        mats = [sp.csr_matrix(a0), np.ones(n_x)]
    else:
        mats = [a0, np.ones(n_x)]  # a dense and a diagonal: the dense path
    return [c0, c1], mats


def tol(alpha):
    return 1e-12 * max(1.0, 1.0 / abs(alpha))


# --- P_α⁻¹, shifts, K ------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["diagonal", "dense", "sparse", "mixed"])
@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("cplx", [False, True])
def test_solve_is_the_dense_inverse(kind, alpha, cplx):
    cols, mats = problem(kind, cplx=cplx)
    pc = pd.Preconditioner(cols, mats, alpha)
    rng = np.random.default_rng(1)
    r = rng.standard_normal((7, 5))
    ref = np.linalg.solve(p_dense(cols, mats, alpha), r.ravel()).reshape(7, 5)
    got = pc.solve(r)
    assert got.shape == (7, 5)
    assert np.abs(got - ref).max() <= tol(alpha) * np.abs(ref).max()
    real = not cplx and complex(alpha).imag == 0
    assert got.dtype == (np.float64 if real else np.complex128)
    # flat in, flat out; complex R gives complex out
    assert np.array_equal(pc.solve(r.ravel()), got.ravel())
    rc = r + 1j * rng.standard_normal((7, 5))
    refc = np.linalg.solve(p_dense(cols, mats, alpha), rc.ravel()).reshape(7, 5)
    gotc = pc.solve(rc)
    assert gotc.dtype == np.complex128
    assert np.abs(gotc - refc).max() <= tol(alpha) * np.abs(refc).max()


@pytest.mark.parametrize("kind", ["diagonal", "dense", "sparse"])
@pytest.mark.parametrize("cplx", [False, True])
def test_solve_into_out_is_solve(kind, cplx):
    cols, mats = problem(kind, cplx=cplx)
    pc = pd.Preconditioner(cols, mats, 0.1)
    rng = np.random.default_rng(2)
    for r in (rng.standard_normal((7, 5)),
              rng.standard_normal((7, 5)) + 1j * rng.standard_normal((7, 5)), ):
        want = pc.solve(r)
        out = np.full_like(want, np.nan)
        assert pc.solve(r, out=out) is out
        assert np.array_equal(out, want)
        flat = np.empty(35, dtype=want.dtype)
        assert np.array_equal(pc.solve(r.ravel(), out=flat), want.ravel())


def test_solve_out_errors_are_named():
    cols, mats = problem("diagonal")
    pc = pd.Preconditioner(cols, mats, 0.1)
    r = np.ones((7, 5))  # real data: the result is float64
    rc = r + 0j
    ro = np.empty((7, 5))
    ro.flags.writeable = False
    raw = np.zeros(8 * 35 + 4, dtype=np.uint8)
    cases = [
        (TypeError, "float64", r, [[0.0] * 5] * 7),
        (TypeError, "float64", r, np.empty((7, 5), dtype=np.complex128)),
        (TypeError, "complex128", rc, np.empty((7, 5))),
        (ValueError, "shape", r, np.empty((5, 7))),
        (ValueError, "shape", r, np.empty(35)),
        (ValueError, "C-contiguous", r, np.empty((5, 7)).T),
        (ValueError, "writeable", r, ro),
        (ValueError, "aligned", r, raw[4:].view(np.float64).reshape(7, 5)),
        (ValueError, "shares memory", rc, rc),
    ]
    for err, words, rhs, out in cases:
        with pytest.raises(err, match=words):
            pc.solve(rhs, out=out)


@pytest.mark.parametrize("alpha", ALPHAS)
def test_the_reference_completion_is_the_packages_column_convention(alpha):
    # C_j(α) (α in the upper-right corner) = LambdaCirculant.from_first_column(c_j, α)
    c = np.array([2.0, 0.5, 0.25, -1.0, 0.0, 0.3, 1.0])
    op = lc.LambdaCirculant.from_first_column(c, alpha)
    assert np.abs(op.to_dense() - circulant(c, alpha)).max() <= 1e-15 * np.abs(c).sum()


@pytest.mark.parametrize("alpha", ALPHAS)
def test_shifts_are_the_eigenvalues_of_the_alpha_circulants(alpha):
    cols, mats = problem("dense", n_t=8)
    d = pd.Preconditioner(cols, mats, alpha).shifts
    assert d.shape == (8, 2)
    g = complex(alpha) ** (1 / 8)  # principal root
    z = g * np.exp(-2j * np.pi * np.arange(8) / 8)
    for j, c in enumerate(cols):
        expect = np.polyval(c[::-1], z)  # Σ_n c_n z_k^n
        assert np.abs(d[:, j] - expect).max() <= 1e-13 * np.abs(expect).max()
        # numpy's eigenvalues: accurate to about ε·cond(V)·‖C‖ with cond(V) ≈ 1/|α|
        ev = np.linalg.eigvals(circulant(c, alpha))
        bound = 20 * EPS * np.abs(c).sum() / min(1.0, abs(alpha))
        gap = np.abs(ev[:, None] - d[None, :, j]).min(axis=1)  # each eigenvalue's nearest shift
        assert gap.max() <= bound


@pytest.mark.parametrize("n_t,alpha,expect", [(8, 0.3, 5), (8, -0.3, 4), (9, 0.3, 5),
                                             (9, -0.3, 5), (8, 0.3j, 8), (1, 0.3, 1),
                                             (1, -0.3, 1), (2, 0.3, 2), (2, -0.3, 1),
                                             (3, -0.3, 2)])
def test_only_one_system_per_conjugate_pair_is_factorised(n_t, alpha, expect):
    cols, mats = problem("sparse", n_t=n_t)
    pc = pd.Preconditioner(cols, mats, alpha)
    assert len(pc.factorised_modes) == expect
    d = pc.shifts
    if complex(alpha).imag == 0:
        shift = 0 if alpha > 0 else 1
        partner = (shift - np.arange(n_t)) % n_t
        assert np.abs(d[partner] - d.conj()).max() <= 1e-14 * np.abs(d).max()
    r = np.random.default_rng(2).standard_normal((n_t, 5))
    ref = np.linalg.solve(p_dense(cols, mats, alpha), r.ravel()).reshape(n_t, 5)
    assert np.abs(pc.solve(r) - ref).max() <= tol(alpha) * np.abs(ref).max()


def test_a_user_solver_overrides_the_factorisations():
    cols, mats = problem("dense", cplx=True)
    a = [dense(m) for m in mats]
    calls = []

    def solver(d, rhs):
        calls.append(d.shape)
        return np.linalg.solve(d[0] * a[0] + d[1] * a[1], rhs)

    pc = pd.Preconditioner(cols, mats, 0.2, solver=solver)
    r = np.random.default_rng(3).standard_normal((7, 5))
    ref = pd.Preconditioner(cols, mats, 0.2).solve(r)
    assert np.abs(pc.solve(r) - ref).max() <= 1e-13 * np.abs(ref).max()
    assert calls == [(2,)] * 7
    bad = pd.Preconditioner(cols, mats, 0.2, solver=lambda d, rhs: rhs[:-1])
    with pytest.raises(ValueError, match="solver returned shape"):
        bad.solve(r)


@pytest.mark.parametrize("kind", ["diagonal", "dense", "sparse"])
@pytest.mark.parametrize("cplx", [False, True])
def test_all_at_once_is_the_dense_k(kind, cplx):
    cols, mats = problem(kind, cplx=cplx)
    k = pd.AllAtOnce(cols, mats)
    u = np.random.default_rng(4).standard_normal((7, 5))
    ref = (k_dense(cols, mats) @ u.ravel()).reshape(7, 5)
    got = k @ u
    assert got.dtype == (np.complex128 if cplx else np.float64)
    assert np.abs(got - ref).max() <= 1e-13 * np.abs(ref).max()
    assert np.array_equal(k @ u.ravel(), got.ravel())
    op = k.aslinearoperator()
    assert op.shape == (35, 35)
    assert np.abs(op @ u.ravel() - ref.ravel()).max() <= 1e-13 * np.abs(ref).max()
    assert np.abs(op.matmat(np.stack([u.ravel()] * 2, 1))[:, 1] - ref.ravel()).max() <= \
        1e-13 * np.abs(ref).max()


def test_the_linear_operator_is_p_inverse_on_flat_vectors():
    cols, mats = problem("sparse")
    pc = pd.Preconditioner(cols, mats, 0.1)
    m = pc.aslinearoperator()
    assert m.shape == (35, 35) and m.dtype == np.float64
    x = np.random.default_rng(5).standard_normal(35)
    assert np.array_equal(m @ x, pc.solve(x))
    assert np.array_equal(m.matmat(x[:, None])[:, 0], pc.solve(x))


# --- the authors' 2-D wave table ---------------------------------------------------------------

WAVE_TABLE = {8: 8.41e-2, 16: 2.66e-2, 32: 7.17e-3, 64: 1.86e-3}


def wave2d(nx, sparse_blocks=False, alpha=0.1):
    """The setup of ParaDIAG_V2_GMRES_LinearWave_2D.m (wushulin/ParaDIAG; docs/paradiag.md):
    K = (A_0 ⊗ D_x − B_0 ⊗ 2I)/Δt², D_x = I − (Δt²/2)L; returns (max_n e_n, iterations, U)."""
    T, m, dx = 2.0, nx - 1, 1.0 / nx
    nt = nx + 1
    dt = T / nt
    x = np.arange(1, nx) * dx
    s = (np.sin(np.pi * x)[:, None] * np.sin(np.pi * x)[None, :]).ravel()
    t = np.arange(nt + 1) * dt
    f = (1 + 2 * np.pi ** 2) * np.exp(t)[:, None] * s[None, :]
    l1 = sp.diags([np.ones(m - 1), -2 * np.ones(m), np.ones(m - 1)], [-1, 0, 1]) / dx ** 2
    lap = sp.kronsum(l1, l1).tocsc()
    u0, u1 = s, s
    rhs = f[:nt].copy()  # row n (0-based) is f(t_n) for unknown U_{n+1}
    rhs[0] = 0.5 * f[0] + u1 / dt + u0 / dt ** 2
    rhs[1] = f[1] - u0 / dt ** 2 + 0.5 * (lap @ u0)
    c0 = np.zeros(nt)
    c0[[0, 2]] = 1 / dt ** 2
    c1 = np.zeros(nt)
    c1[1] = 1 / dt ** 2
    if sparse_blocks:
        dxm = (sp.identity(m * m) - dt ** 2 / 2 * lap).tocsc()
        res = pd.solve([c0, c1], [dxm, -2 * sp.identity(m * m, format="csc")], rhs, alpha=alpha,
                       rtol=1e-10, restart=20, maxiter=1)
        u = res.U
    else:
        # The user's side: the 2-D DST-I diagonalises the 5-point Laplacian; the preconditioner
        # only sees the diagonals.
        lam1 = -(4 / dx ** 2) * np.sin(np.pi * np.arange(1, nx) / (2 * nx)) ** 2
        lam = (lam1[:, None] + lam1[None, :]).ravel()

        def dst(v):
            return scipy.fft.dstn(v.reshape(-1, m, m), type=1, axes=(1, 2),
                                  norm="ortho").reshape(v.shape)

        res = pd.solve([c0, c1], [1 - dt ** 2 / 2 * lam, -2 * np.ones(m * m)], dst(rhs),
                       alpha=alpha, rtol=1e-10, restart=20, maxiter=1)
        u = dst(res.U)
    exact = np.exp(t[1:])[:, None] * s[None, :]
    err = np.sqrt(dx ** 2 * np.sum((u - exact) ** 2, axis=1)).max()  # e_0 = 0
    return err, res.iterations, u


@pytest.mark.parametrize("nx", sorted(WAVE_TABLE))
def test_the_authors_wave_table(nx):
    err, its, _ = wave2d(nx)
    assert f"{err:.2e}" == f"{WAVE_TABLE[nx]:.2e}"
    assert abs(its - 3) <= 1


@pytest.mark.parametrize("nx", [8, 16, 32])
def test_the_wave_problem_with_sparse_blocks_agrees(nx):
    err_d, its_d, u_d = wave2d(nx)
    err_s, its_s, u_s = wave2d(nx, sparse_blocks=True)
    assert its_s == its_d
    assert np.abs(u_s - u_d).max() <= 1e-8 * np.abs(u_d).max()
    assert f"{err_s:.2e}" == f"{WAVE_TABLE[nx]:.2e}"


# --- against sequential time stepping ----------------------------------------------------------


def heat(nx=31, nt=32, dt=0.02):
    """Backward Euler for u_t = u_xx: (I + Δt A) U_n − U_{n−1} = F_n, K = I⊗(I+ΔtA) + Σ⊗(−I)."""
    dx = 1 / (nx + 1)
    a = (sp.diags([-np.ones(nx - 1), 2 * np.ones(nx), -np.ones(nx - 1)], [-1, 0, 1])
         / dx ** 2).tocsc()
    m0 = (sp.identity(nx) + dt * a).tocsc()
    c0 = np.zeros(nt)
    c0[0] = 1
    c1 = np.zeros(nt)
    c1[1] = -1
    x = np.arange(1, nx + 1) * dx
    f = dt * np.cos(np.arange(nt))[:, None] * x[None, :]
    f[0] += np.sin(np.pi * x) + 0.3 * np.sin(3 * np.pi * x)
    u = np.zeros((nt, nx))
    lu = spl.splu(m0)
    prev = np.zeros(nx)
    for n in range(nt):
        u[n] = prev = lu.solve(f[n] + prev)
    return [c0, c1], [m0, sp.identity(nx, format="csc")], f, u


@pytest.mark.parametrize("alpha", [1e-1, 1e-4, 1e-8, -1e-4, 1e-4j, 3e-5 * (1 + 1j), -0.1])
@pytest.mark.parametrize("method", ["gmres", "stationary"])
def test_all_at_once_agrees_with_time_stepping_to_eps_over_alpha(alpha, method):
    cols, mats, f, u_seq = heat()
    # rtol below the round-off floor: both methods run into it; check=False takes the result.
    res = pd.solve(cols, mats, f, alpha=alpha, method=method, rtol=1e-15,
                   maxiter=30 if method == "stationary" else 3, check=False)
    err = np.abs(res.U - u_seq).max() / np.abs(u_seq).max()
    assert err <= 50 * EPS / abs(alpha)
    assert res.U.dtype == (np.float64 if complex(alpha).imag == 0 else np.complex128)


def test_gmres_converges_in_two_iterations_as_alpha_goes_to_zero():
    cols, mats, f, _ = heat()
    its = {a: pd.solve(cols, mats, f, alpha=a, rtol=1e-8).iterations for a in (1e-8, 1e-1)}
    assert its[1e-8] <= 2 < its[1e-1]


def test_adaptive_alpha_balances_round_off_and_contraction():
    """The rule of the residual-correction form: step 0 takes the given α; step k takes
    |α_k| = sqrt(γ/ρ) with γ = N_t·3ε and ρ = (q − γ/|α_{k−1}|)/|α_{k−1}| from the observed
    contraction q = ‖r_k‖/‖r_{k−1}‖ (α kept when q ≥ 1/2), capped at the given |α|."""
    cols, mats, f, u_seq = heat()
    n_t = len(cols[0])
    res = pd.solve(cols, mats, f, method="stationary", adaptive=True, alpha=0.1, rtol=1e-13)
    fixed = pd.solve(cols, mats, f, method="stationary", alpha=0.1, rtol=1e-13)
    assert res.converged and res.residual <= 1e-13
    a = np.abs(res.alphas)
    assert len(a) == res.iterations and a[0] == 0.1 and a.max() <= 0.1
    gamma = n_t * 3 * EPS
    for k in range(1, len(a)):
        q = res.residuals[k] / res.residuals[k - 1]
        rho = (q - gamma / a[k - 1]) / a[k - 1]
        want = a[k - 1] if q >= 0.5 or rho <= 0 else min(0.1, max(1e-12, np.sqrt(gamma / rho)))
        assert abs(a[k] - want) <= 1e-12 * want
    # the balanced α is far below the given one (measured 1.8e-6 after the first step)
    assert a[1] < 1e-4
    assert res.iterations < fixed.iterations
    assert np.abs(res.U - u_seq).max() <= 1e-12 * np.abs(u_seq).max()
    assert len(res.residuals) == res.iterations + 1
    with pytest.raises(ValueError, match="stationary"):
        pd.solve(cols, mats, f, adaptive=True)


def test_no_silent_failure_when_not_converged():
    cols, mats, f, _ = heat()
    with pytest.raises(np.linalg.LinAlgError, match="did not converge in 1 iterations"):
        pd.solve(cols, mats, f, alpha=0.5, method="stationary", maxiter=1)
    with pytest.raises(np.linalg.LinAlgError, match="did not converge"):
        pd.solve(cols, mats, f, alpha=0.5, maxiter=1, restart=1)
    res = pd.solve(cols, mats, f, alpha=0.5, maxiter=1, restart=1, check=False)
    assert not res.converged and res.iterations == 1 and res.residual > 1e-10
    res = pd.solve(cols, mats, f, alpha=1e-4, x0=np.zeros_like(f))
    assert res.converged and res.residual <= 1e-10 and res.method == "gmres"
    zero = pd.solve(cols, mats, np.zeros_like(f))
    assert zero.converged and not zero.U.any()


# --- pickling and executors --------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["diagonal", "dense", "sparse"])
def test_pickling(kind):
    cols, mats = problem(kind, cplx=True)
    pc = pd.Preconditioner(cols, mats, -0.3)
    r = np.random.default_rng(6).standard_normal((7, 5))
    back = pickle.loads(pickle.dumps(pc))
    assert np.array_equal(back.solve(r), pc.solve(r))
    assert np.array_equal(back.shifts, pc.shifts)
    op = pickle.loads(pickle.dumps(pc.aslinearoperator()))
    assert np.array_equal(op @ r.ravel(), pc.solve(r.ravel()))
    k = pd.AllAtOnce(cols, mats)
    assert np.array_equal(pickle.loads(pickle.dumps(k)) @ r, k @ r)


def test_a_thread_pool_gives_the_serial_results():
    cols, mats = problem("sparse", n_t=9, cplx=True)
    r = np.random.default_rng(11).standard_normal((9, 5))
    serial = pd.Preconditioner(cols, mats, 0.3).solve(r)
    with cf.ThreadPoolExecutor(3) as ex:
        pc = pd.Preconditioner(cols, mats, 0.3, executor=ex, chunksize=2)
        assert np.array_equal(pc.solve(r), serial)
        assert np.array_equal(pc.solve(r), serial)


def _spawn_pool():
    return cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn"))


def test_process_pool_gives_the_serial_results():
    cols, mats = problem("sparse", n_t=9, cplx=False)
    r = np.random.default_rng(7).standard_normal((9, 5))
    rc = r + 1j * np.random.default_rng(8).standard_normal((9, 5))
    pc = pd.Preconditioner(cols, mats, 0.1)
    dcols, dmats = problem("dense", n_t=9, cplx=True)
    dpc = pd.Preconditioner(dcols, dmats, 0.1j)
    with _spawn_pool() as ex:
        par = pd.Preconditioner(cols, mats, 0.1, executor=ex, chunksize=2)
        assert np.array_equal(par.solve(r), pc.solve(r))
        assert np.array_equal(par.solve(rc), pc.solve(rc))
        dpar = pd.Preconditioner(dcols, dmats, 0.1j, executor=ex, chunksize=3)
        assert np.array_equal(dpar.solve(rc), dpc.solve(rc))
        # the preconditioner itself crosses the process boundary
        assert np.array_equal(ex.submit(pc.solve, r).result(), pc.solve(r))
        # a singular mode found on a worker names it
        with pytest.raises(np.linalg.LinAlgError, match="mode k = 0"):
            pd.Preconditioner(*singular("sparse"), 1.0, executor=ex, chunksize=1)


def test_a_local_dask_cluster_gives_the_serial_results(dask_client):
    cols, mats = problem("sparse", n_t=9, cplx=True)
    r = np.random.default_rng(9).standard_normal((9, 5))
    serial = pd.Preconditioner(cols, mats, -0.2).solve(r)
    pc = pd.Preconditioner(cols, mats, -0.2, executor=dask_client.get_executor())
    assert np.array_equal(pc.solve(r), serial)
    assert np.array_equal(pc.solve(r), serial)  # again: the workers' cached factors
    cols_h, mats_h, f, _ = heat(nx=15, nt=16)
    a = pd.solve(cols_h, mats_h, f, alpha=1e-3)
    b = pd.solve(cols_h, mats_h, f, alpha=1e-3, executor=dask_client.get_executor())
    assert np.array_equal(a.U, b.U) and a.iterations == b.iterations


# --- errors -------------------------------------------------------------------------------------


def singular(kind):
    """B_0 = I, B_1 = Σ, A_0 = I, A_1 = −I: with α = 1, d_{1,0} = 1 and S_0 = 0."""
    n_t, n_x = 6, 4
    c0 = np.eye(n_t)[0]
    c1 = np.eye(n_t)[1]
    if kind == "sparse":
        mats = [sp.identity(n_x, format="csc"), -sp.identity(n_x, format="csc")]
    elif kind == "dense":
        mats = [np.eye(n_x), -np.eye(n_x)]
    else:
        mats = [np.ones(n_x), -np.ones(n_x)]
    return [c0, c1], mats


@pytest.mark.parametrize("kind", ["diagonal", "dense", "sparse"])
def test_singular_shifted_systems_name_the_mode_and_its_shifts(kind):
    with pytest.raises(np.linalg.LinAlgError) as e:
        pd.Preconditioner(*singular(kind), 1.0)
    msg = str(e.value)
    assert re.search(r"k\s*=\s*0", msg), msg
    assert "1" in msg
    pd.Preconditioner(*singular(kind), 0.5)  # another α: regular


@pytest.mark.parametrize("kind", ["dense", "sparse"])
def test_a_numerically_singular_system_is_named_not_returned_as_inf(kind):
    # S_k = 1e-310·I factorises (nonzero pivots) but its solutions overflow.
    tiny = 1e-310 * (sp.identity(3, format="csc") if kind == "sparse" else np.eye(3))
    pc = pd.Preconditioner([np.eye(4)[0]], [tiny], 0.5)
    with pytest.raises(np.linalg.LinAlgError, match="mode k = 0.*overflows"):
        pc.solve(np.ones((4, 3)))
    with pytest.raises(np.linalg.LinAlgError, match="mode k = 0.*overflows"):
        pc.solve(np.ones((4, 3)) * 1j)


def test_argument_errors():
    cols, mats = problem("sparse")
    for bad in (0, 0.0, 0j):
        with pytest.raises(ValueError, match="alpha must be nonzero"):
            pd.Preconditioner(cols, mats, bad)
    for bad in (np.nan, np.inf, complex(1, np.inf)):
        with pytest.raises(ValueError, match="alpha must be finite"):
            pd.Preconditioner(cols, mats, bad)
    for bad in (True, "0.1", None):
        with pytest.raises(TypeError, match="alpha"):
            pd.Preconditioner(cols, mats, bad)
    with pytest.raises(ValueError, match="one spatial operator A_j per column"):
        pd.Preconditioner(cols, mats[:1], 0.1)
    with pytest.raises(ValueError, match=r"columns\[1\] has length 6"):
        pd.Preconditioner([cols[0], cols[1][:6]], mats, 0.1)
    with pytest.raises(ValueError, match=r"matrices\[1\] has size 4"):
        pd.Preconditioner(cols, [mats[0], sp.identity(4)], 0.1)
    with pytest.raises(ValueError, match="square"):
        pd.Preconditioner(cols, [mats[0], np.ones((5, 4))], 0.1)
    with pytest.raises(ValueError, match="1-D"):
        pd.Preconditioner([np.ones((7, 1)), cols[1]], mats, 0.1)
    with pytest.raises(ValueError, match="finite"):
        pd.Preconditioner([cols[0] * np.nan, cols[1]], mats, 0.1)
    with pytest.raises(ValueError, match="finite"):
        pd.Preconditioner(cols, [mats[0], np.full(5, np.inf)], 0.1)
    with pytest.raises(TypeError, match="real or complex"):
        pd.Preconditioner([np.array(["a"] * 7), cols[1]], mats, 0.1)
    with pytest.raises(TypeError, match="list"):
        pd.Preconditioner(cols, mats[0], 0.1)
    with pytest.raises(TypeError, match="executor"):
        pd.Preconditioner(cols, mats, 0.1, executor=object())
    pc = pd.Preconditioner(cols, mats, 0.1)
    for shape in [(5, 7), (34,), (7, 5, 1)]:
        with pytest.raises(ValueError, match=r"shape \(N_t, N_x\) = \(7, 5\)"):
            pc.solve(np.ones(shape))
    with pytest.raises(ValueError, match="finite"):
        pc.solve(np.full((7, 5), np.nan))
    k = pd.AllAtOnce(cols, mats)
    with pytest.raises(ValueError, match="shape"):
        k @ np.ones((5, 7))
    with pytest.raises(ValueError, match=r"method must be one of 'gmres', 'stationary', got 'cg'"):
        pd.solve(cols, mats, np.ones((7, 5)), method="cg")
    with pytest.raises(ValueError, match=r"adaptive must be one of False, True, 'alpha', got 'a'"):
        pd.solve(cols, mats, np.ones((7, 5)), method="stationary", adaptive="a")
    with pytest.raises(ValueError, match="adaptive alpha .* use method='stationary'"):
        pd.solve(cols, mats, np.ones((7, 5)), adaptive="alpha")
    with pytest.raises(ValueError, match="maxiter"):
        pd.solve(cols, mats, np.ones((7, 5)), maxiter=0)
    with pytest.raises(ValueError, match="rtol"):
        pd.solve(cols, mats, np.ones((7, 5)), rtol=-1)


# --- the bindings against the numpy reference, and the docs page -------------------------------


def test_the_core_bindings_match_the_numpy_reference():
    import paradiag_standin as ref

    from lambdacirc import _core

    cols, mats = problem("diagonal", cplx=True)
    c = np.stack(cols)
    a = np.stack(mats).astype(complex)
    u = np.random.default_rng(10).standard_normal((7, 5)) + 0j
    for alpha in ALPHAS:
        t, tr = _core._ParadiagTime(7, alpha), ref._ParadiagTime(7, alpha)
        assert np.allclose(t.to_modes(u), tr.to_modes(u), rtol=0, atol=1e-13 / min(1, abs(alpha)))
        assert np.allclose(t.from_modes(u), tr.from_modes(u), rtol=0,
                           atol=1e-13 / min(1, abs(alpha)))
        assert np.allclose(t.shifts(c), tr.shifts(c), rtol=0, atol=1e-13)
    assert np.allclose(_core._paradiag_time_products(c, u), ref._paradiag_time_products(c, u),
                       rtol=0, atol=1e-13)
    assert np.allclose(_core._paradiag_apply_diagonal(c, a, u),
                       ref._paradiag_apply_diagonal(c, a, u), rtol=0, atol=1e-12)


def test_the_docs_page_examples_run():
    text = (ROOT / "docs" / "paradiag.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "docs/paradiag.md has Python examples"
    for code in blocks:
        exec(compile(code, "docs/paradiag.md", "exec"), {})


@pytest.mark.parametrize("n_t", [1, 2, 8, 64])
@pytest.mark.parametrize("alpha", [1e-8, 1e-4, 0.1, -1e-4, 1e-4j, 3e-5 * (1 + 1j), 10.0])
def test_cond_v_is_max_alpha_inverse_alpha_to_the_power_n_minus_1_over_n(n_t, alpha):
    """cond₂(V) of V = Γ⁻¹F⁻¹ (the dense matrix) is max(|α|, 1/|α|)^((N_t−1)/N_t) exactly
    (F/√N_t is unitary, so cond(V) = cond(Γ) = the ratio of the extreme |α|^{n/N_t}), not
    1/|α|: e.g. 8.66e3 at α = 1e-4, N_t = 64. The dense condition number is accurate to
    about ε·cond(V)² relative, 1e-9 at cond(V) = 7.5e7."""
    n = np.arange(n_t)
    g = abs(alpha) ** (n / n_t) * np.exp(1j * np.angle(alpha) * n / n_t)
    v = np.diag(1 / g) @ np.linalg.inv(np.fft.fft(np.eye(n_t)))
    want = max(abs(alpha), 1 / abs(alpha)) ** ((n_t - 1) / n_t)
    assert abs(np.linalg.cond(v) / want - 1) <= 1e-8
    assert abs(lc._core._ParadiagTime(n_t, alpha).condition / want - 1) <= 1e-14
