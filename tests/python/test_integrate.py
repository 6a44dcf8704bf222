"""lc.paradiag.integrate: every scheme against sequential stepping with a step-by-step
reference written here, the convergence orders of Radau IIA and Gauss, the GMRES iteration
counts of the 1-D heat equation, executors, and the argument contract."""

import concurrent.futures as cf
import multiprocessing

import numpy as np
import pytest

sp = pytest.importorskip("scipy.sparse")
import lambdacirc as lc  # noqa: E402

pd = lc.paradiag

ONE_STAGE = [("backward-euler", None), ("crank-nicolson", None), ("bdf2", None)]
STAGE = ([("radau-iia", s) for s in range(1, 6)] + [("gauss", s) for s in range(1, 6)]
         + [("lobatto-iiic", s) for s in range(2, 6)])
SCHEMES = ONE_STAGE + STAGE


# --- the sequential reference ----------------------------------------------------------------


def reference(scheme, stages, M, A, u0, t_end, n, f):
    """Sequential stepping of M u' + A u = f with dense solves: one step after the other, from
    each scheme's defining equations (not from the all-at-once formulas)."""
    M, A = np.asarray(M, dtype=float), np.asarray(A, dtype=float)
    dt = t_end / n
    nx = u0.shape[0]
    g = (lambda t: np.zeros(nx)) if f is None else f
    out, u, prev = [], u0.astype(float), None
    for k in range(n):
        t0, t1 = k * dt, (k + 1) * dt
        if scheme == "backward-euler" or (scheme == "bdf2" and k == 0):
            new = np.linalg.solve(M + dt * A, M @ u + dt * g(t1))
        elif scheme == "crank-nicolson":
            new = np.linalg.solve(M + dt / 2 * A,
                                  (M - dt / 2 * A) @ u + dt / 2 * (g(t0) + g(t1)))
        elif scheme == "bdf2":
            new = np.linalg.solve(1.5 * M + dt * A, 2 * M @ u - 0.5 * M @ prev + dt * g(t1))
        else:
            # the Runge–Kutta step for u' = M⁻¹(f − Au): M Y_i = M u + Δt Σ_j Q_ij (g_j − A Y_j),
            # then M u_{n+1} = M u + Δt Σ_j b_j (g_j − A Y_j)
            tab = pd.tableau(scheme, stages)
            s = stages
            gs = np.concatenate([g(t0 + c * dt) for c in tab.c])
            lhs = np.kron(np.eye(s), M) + dt * np.kron(tab.Q, A)
            rhs = np.kron(np.ones(s), M @ u) + dt * np.kron(tab.Q, np.eye(nx)) @ gs
            y = np.linalg.solve(lhs, rhs).reshape(s, nx)
            k_s = gs.reshape(s, nx) - y @ A.T
            new = np.linalg.solve(M, M @ u + dt * (tab.b @ k_s))
        prev, u = u, new
        out.append(u)
    return np.array(out)


def laplacian(nx):
    h = 1.0 / (nx + 1)
    return sp.diags([-np.ones(nx - 1), 2 * np.ones(nx), -np.ones(nx - 1)], [-1, 0, 1]) / h**2


def operators(kind, nx, mass):
    """(M, A) of the 1-D heat equation in the form ``kind``; M ≠ I when ``mass``
    (M = I + 0.3·diag(r)); the diagonal kind is an operator already diagonalised."""
    rng = np.random.default_rng(nx)
    a = laplacian(nx)
    m = sp.identity(nx) + 0.3 * sp.diags(rng.random(nx)) if mass else None
    if kind == "sparse":
        return m, a.tocsc()
    if kind == "dense":
        return (None if m is None else m.toarray()), a.toarray()
    lam = np.sort(np.linalg.eigvalsh(a.toarray()))
    return (1 + 0.3 * rng.random(nx) if mass else None), lam


def forcing(nx):
    x = np.arange(1, nx + 1) / (nx + 1)
    return lambda t: np.cos(3 * t) * np.sin(2 * np.pi * x) + t**2 * x


@pytest.mark.parametrize("kind", ["sparse", "dense", "diagonal"])
@pytest.mark.parametrize("with_f", [False, True])
@pytest.mark.parametrize("scheme,stages", SCHEMES)
def test_all_at_once_agrees_with_sequential_stepping(scheme, stages, kind, with_f):
    nx, n, t_end = 12, 10, 0.5
    M, A = operators(kind, nx, mass=with_f)  # M ≠ I in every case with f
    u0 = np.sin(np.pi * np.arange(1, nx + 1) / (nx + 1)) + 0.2
    f = forcing(nx) if with_f else None
    res = pd.integrate(M, A, u0, t_end, n, f=f, scheme=scheme, stages=stages, rtol=1e-12)
    dense = (lambda X: np.eye(nx) if X is None else (np.diag(X) if np.ndim(X) == 1 else
                                                     X.toarray() if sp.issparse(X) else X))
    ref = reference(scheme, stages, dense(M), dense(A), u0, t_end, n, f)
    assert res.converged and res.U.shape == (n, nx) and res.U.dtype == np.float64
    np.testing.assert_allclose(res.t, np.arange(1, n + 1) * t_end / n, rtol=1e-15)
    # Tolerance: the all-at-once residual is ≤ 1e-12·‖F‖ and K⁻¹ of these dissipative
    # schemes is bounded by about N_t steps, so the solve contributes ≤ 1e-11; the round-off
    # floor of P_α⁻¹ is about 50·ε/α·cond(W) = 1.1e-10·10 at α = 1e-4 (docs/paradiag.md).
    # A dropped or wrong term of the right side (the (Q − 1bᵀ) part, the average of f, BDF2's
    # u_1) changes U by O(Δt) = 0.05.
    assert np.abs(res.U - ref).max() <= 2e-9 * np.abs(ref).max()
    if stages is None:
        assert res.stages is None and res.s == 1
    else:
        assert res.stages.shape == (n, stages, nx) and res.s == stages


def test_the_stage_values_are_the_stages_of_each_step():
    """Radau IIA: the last stage of every step is u_{n+1} (c_s = 1); the stage values
    satisfy the first step's stage equations (I ⊗ M + Δt·Q ⊗ A)Y_0 = 1 ⊗ M u_0."""
    nx, n, dt = 8, 6, 0.1
    A = laplacian(nx).toarray()
    u0 = np.linspace(1, 2, nx)
    res = pd.integrate(None, A, u0, n * dt, n, scheme="radau-iia", stages=3, rtol=1e-13)
    q = pd.tableau("radau-iia", 3).Q
    assert np.array_equal(res.stages[:, -1], res.U)
    y0 = res.stages[0].ravel()
    lhs = np.eye(3 * nx) + dt * np.kron(q, A)
    np.testing.assert_allclose(lhs @ y0, np.kron(np.ones(3), u0), rtol=0, atol=1e-10)


# --- order -------------------------------------------------------------------------------------

# Step counts where the error at T = 1 is in the asymptotic range and 1e4 or more times the
# round-off floor of the solve at α = 0.1 (measured below 1e-14 here).
ORDER_STEPS = {
    ("radau-iia", 1): (64, 128, 256), ("radau-iia", 2): (16, 32, 64),
    ("radau-iia", 3): (16, 32, 64), ("radau-iia", 4): (8, 16, 32),
    ("radau-iia", 5): (8, 12, 16),
    ("gauss", 1): (32, 64, 128), ("gauss", 2): (16, 32, 64), ("gauss", 3): (12, 16, 24),
    ("gauss", 4): (8, 12, 16), ("gauss", 5): (6, 8, 12),
}


@pytest.mark.parametrize("scheme,stages", sorted(ORDER_STEPS))
def test_convergence_order(scheme, stages):
    """The heat equation in its eigenbasis (A the eigenvalues of the N_x = 127 Laplacian),
    u0 = sin πx (the first eigenvector, unit coefficient), u(t) = e^{−λ_1 t}: the fitted slope
    of max_n |U_n − u(t_n)| against Δt is 2s − 1 (Radau IIA) or 2s (Gauss) within 0.3."""
    nx = 127
    h = 1.0 / (nx + 1)
    lam = (2 - 2 * np.cos(np.pi * np.arange(1, nx + 1) * h)) / h**2
    u0 = np.zeros(nx)
    u0[0] = 1.0
    errs, dts = [], []
    for n in ORDER_STEPS[(scheme, stages)]:
        res = pd.integrate(None, lam, u0, 1.0, n, scheme=scheme, stages=stages, alpha=0.1,
                           rtol=1e-14)
        exact = np.exp(-lam[0] * res.t)
        errs.append(max(np.abs(res.U[:, 0] - exact).max(), np.abs(res.U[:, 1:]).max()))
        dts.append(1.0 / n)
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    order = 2 * stages - 1 if scheme == "radau-iia" else 2 * stages
    assert abs(slope - order) <= 0.3, (slope, errs)


# --- GMRES iterations -------------------------------------------------------------------------


@pytest.mark.parametrize("scheme,stages", ONE_STAGE + [(k, s) for k in ("radau-iia", "gauss")
                                                       for s in (1, 2, 3)])
def test_gmres_iterations_for_the_heat_equation(scheme, stages):
    """u_t = u_xx on (0, 1), N_x = 127 (sparse), N_t = 64, T = 1, u0 = x(1 − x) (every
    eigenmode), α = 1e-4, rtol 1e-10: at most 4 GMRES iterations (measured 2–4; BDF2's count
    includes the one of its first step)."""
    nx = 127
    x = np.arange(1, nx + 1) / (nx + 1)
    res = pd.integrate(None, laplacian(nx).tocsc(), x * (1 - x), 1.0, 64, scheme=scheme,
                       stages=stages, alpha=1e-4)
    assert res.converged and 1 <= res.iterations <= 4


def test_a_small_alpha_at_rtol_1e12_converges_in_a_second_cycle():
    """rtol = 1e-12 with α ≤ 1e-2 (N_t = 64): one GMRES cycle ends on scipy's preconditioned
    estimate while the true residual is still above the request (the rounding of P_α⁻¹,
    about ε/α); the default maxiter (10 cycles) runs the next cycle from the current U and
    finishes, where maxiter=1 (one cycle) does not."""
    nx, n = 127, 64
    A = laplacian(nx).tocsc()
    x = np.arange(1, nx + 1) / (nx + 1)
    for alpha in (1e-2, 1e-4, 1e-6):
        one = pd.integrate(None, A, x * (1 - x), 1.0, n, alpha=alpha, rtol=1e-12, maxiter=1,
                           check=False)
        assert not one.converged and one.residual > 1e-12
        res = pd.integrate(None, A, x * (1 - x), 1.0, n, alpha=alpha, rtol=1e-12)
        assert res.converged and res.residual <= 1e-12 and res.iterations > one.iterations


# --- executors and solvers --------------------------------------------------------------------


def _spawn_pool():
    return cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn"))


def test_an_executor_gives_the_serial_results():
    nx, n = 15, 8
    A = laplacian(nx).tocsc()
    u0 = np.linspace(0, 1, nx)
    f = None
    runs = [("backward-euler", None), ("bdf2", None), ("gauss", 2), ("radau-iia", 3)]
    serial = [pd.integrate(None, A, u0, 0.4, n, f=f, scheme=k, stages=s) for k, s in runs]
    with _spawn_pool() as ex:
        for (k, s), ref in zip(runs, serial):
            par = pd.integrate(None, A, u0, 0.4, n, f=f, scheme=k, stages=s, executor=ex,
                               chunksize=3)
            assert np.array_equal(par.U, ref.U) and par.iterations == ref.iterations
    with cf.ThreadPoolExecutor(3) as ex:
        par = pd.integrate(None, A.toarray(), u0, 0.4, n, scheme="lobatto-iiic", stages=3,
                           executor=ex)
        ref = pd.integrate(None, A.toarray(), u0, 0.4, n, scheme="lobatto-iiic", stages=3)
        assert np.array_equal(par.U, ref.U)


def test_a_local_dask_cluster_gives_the_serial_results(dask_client):
    nx, n = 15, 8
    A = laplacian(nx).tocsc()
    u0 = np.linspace(0, 1, nx)
    ref = pd.integrate(None, A, u0, 0.4, n, scheme="gauss", stages=3)
    par = pd.integrate(None, A, u0, 0.4, n, scheme="gauss", stages=3,
                       executor=dask_client.get_executor())
    assert np.array_equal(par.U, ref.U)


def test_a_user_solver_gets_the_coefficients_of_M_and_A():
    """solver(c, rhs) solves (c_0·M + c_1·A) y = rhs: with a dense solve it gives the splu
    results (to rounding), for a one-stage and an s-stage scheme."""
    nx, n = 10, 6
    A = laplacian(nx).tocsc()
    M = sp.identity(nx, format="csc") * 2.0
    dense_m, dense_a = M.toarray(), A.toarray()
    seen = []

    def solver(c, rhs):
        seen.append(c.shape)
        return np.linalg.solve(c[0] * dense_m + c[1] * dense_a, rhs)

    u0 = np.ones(nx)
    for k, s in [("crank-nicolson", None), ("gauss", 2)]:
        a = pd.integrate(M, A, u0, 0.3, n, scheme=k, stages=s, solver=solver)
        b = pd.integrate(M, A, u0, 0.3, n, scheme=k, stages=s)
        # Both solves meet rtol 1e-10 on the all-at-once residual; their U differ by at most
        # about N_t·1e-10 relative. A solver given (c_1, c_0), or the shifts of the wrong
        # mode, gives a different U at O(1).
        assert np.abs(a.U - b.U).max() <= 1e-9 * np.abs(b.U).max()
    assert seen and set(seen) == {(2,)}


# --- the contract ----------------------------------------------------------------------------


def test_bad_arguments_name_the_argument():
    nx = 6
    A = laplacian(nx).tocsc()
    u0 = np.ones(nx)
    cases = [
        (dict(u0=np.ones(nx + 1)), ValueError, "u0"),
        (dict(u0=np.ones((nx, 1))), ValueError, "u0"),
        (dict(u0=np.array([np.nan] * nx)), ValueError, "u0"),
        (dict(scheme="rk4"), ValueError, "scheme"),
        (dict(scheme="gauss"), ValueError, "stages"),
        (dict(scheme="gauss", stages=6), ValueError, "stages"),
        (dict(scheme="lobatto-iiic", stages=1), ValueError, "stages"),
        (dict(scheme="radau-iia", stages=0), ValueError, "stages"),
        (dict(scheme="radau-iia", stages=2.0), TypeError, "stages"),
        (dict(scheme="bdf2", stages=2), ValueError, "stages"),
        (dict(n_steps=0), ValueError, "n_steps"),
        (dict(n_steps=2.5), TypeError, "n_steps"),
        (dict(t_end=-1.0), ValueError, "t_end"),
        (dict(t_end=float("nan")), ValueError, "t_end"),
        (dict(t_end="1"), TypeError, "t_end"),
        (dict(f=lambda t: np.full(nx, np.nan)), ValueError, "f"),
        (dict(f=lambda t: np.ones(nx + 1)), ValueError, "f"),
        (dict(f=3.0), TypeError, "f"),
        (dict(f=lambda t: np.full(nx, np.nan), scheme="gauss", stages=2), ValueError, "f"),
        (dict(alpha=0), ValueError, "alpha"),
        (dict(method="cg"), ValueError, "method"),
        (dict(solver=3), TypeError, "solver"),
        (dict(M=np.eye(nx + 1)), ValueError, "matrices"),
        (dict(A=np.ones((nx, nx + 1))), ValueError, "square"),
    ]
    for kw, exc, word in cases:
        args = dict(M=None, A=A, u0=u0, t_end=1.0, n_steps=4)
        args.update(kw)
        with pytest.raises(exc, match=word):
            pd.integrate(args.pop("M"), args.pop("A"), args.pop("u0"), args.pop("t_end"),
                         args.pop("n_steps"), **args)


@pytest.mark.parametrize("scheme,stages", [("backward-euler", None), ("gauss", 3)])
def test_non_convergence_raises_or_is_flagged(scheme, stages):
    nx = 31
    A = laplacian(nx).tocsc()
    u0 = np.arange(nx, dtype=float)
    kw = dict(scheme=scheme, stages=stages, alpha=0.9, rtol=1e-14, maxiter=1, restart=1)
    with pytest.raises(np.linalg.LinAlgError, match="did not converge"):
        pd.integrate(None, A, u0, 1.0, 32, **kw)
    res = pd.integrate(None, A, u0, 1.0, 32, check=False, **kw)
    assert not res.converged and res.residual > 1e-14 and res.U.shape == (32, nx)


def test_the_result_is_a_solve_result():
    A = laplacian(5).tocsc()
    res = pd.integrate(None, A, np.ones(5), 1.0, 4, scheme="gauss", stages=2)
    assert isinstance(res, lc.SolveResult) and isinstance(res, pd.ParadiagResult)
    assert isinstance(res, pd.IntegrateResult) and res.x is res.U and res.scheme == "gauss"


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("scheme,stages", [("bdf2", None), ("crank-nicolson", None),
                                           ("gauss", 2), ("lobatto-iiic", 3)])
def test_a_few_steps(scheme, stages, n):
    """N_t = 1, 2, 3 (BDF2: only its first step; its first step and one BDF2 step; …)
    against the sequential reference, to the tolerance of the main test."""
    nx = 7
    M, A = operators("dense", nx, mass=True)
    u0 = np.linspace(-1, 1, nx)
    f = forcing(nx)
    res = pd.integrate(M, A, u0, 0.3, n, f=f, scheme=scheme, stages=stages, rtol=1e-12)
    ref = reference(scheme, stages, M, A, u0, 0.3, n, f)
    assert res.U.shape == (n, nx)
    assert np.abs(res.U - ref).max() <= 2e-9 * np.abs(ref).max()


def test_a_singular_stage_system_is_a_linalg_error_naming_the_mode():
    """Diagonal M, A with M + λ_{0,0}A = 0 at point 0: the core's division check raises
    numpy.linalg.LinAlgError naming time mode 0 and the shift coefficients (1, λ)."""
    from lambdacirc.paradiag._integrate import stage_terms

    n, dt = 4, 0.25
    terms = stage_terms(pd.tableau("gauss", 2), n, dt)
    modes = lc._core._StageModes(n, terms.columns, terms.stages, list(terms.mass), 1e-4)
    lam = complex(modes.shifts[0, 0])
    a = np.array([-1 / lam, 1.0, 2.0])
    with pytest.raises(np.linalg.LinAlgError, match="time mode k = 0 is singular"):
        pd.integrate(np.ones(3), a, np.ones(3), n * dt, n, scheme="gauss", stages=2)
