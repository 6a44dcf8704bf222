"""lambdacirc.paradiag.integrate_nonlinear: 1-D viscous Burgers and Allen–Cahn against
sequential stepping of the same scheme (each step solved by Newton with scipy), the outer
iteration counts as N_t grows, windows, executors, and the argument contract."""

import concurrent.futures as cf

import numpy as np
import pytest

sp = pytest.importorskip("scipy.sparse")
import scipy.sparse.linalg as spla  # noqa: E402

import lambdacirc as lc  # noqa: E402

pd = lc.paradiag

NX = 63
H = 1.0 / (NX + 1)
X = H * np.arange(1, NX + 1)
# Central differences with homogeneous Dirichlet values at x = 0, 1.
D2 = sp.diags([np.ones(NX - 1), -2.0 * np.ones(NX), np.ones(NX - 1)], [-1, 0, 1],
              format="csr") / H**2
D1 = sp.diags([-np.ones(NX - 1), np.ones(NX - 1)], [-1, 1], format="csr") / (2 * H)
NU = 0.02
EPS2 = 0.01


def burgers(t, u):
    return NU * (D2 @ u) - u * (D1 @ u)


def burgers_jac(t, u):
    # ν D2 − diag(D1 u) − diag(u) D1, assembled by its three diagonals.
    off = NU / H**2
    return sp.diags([off + u[1:] / (2 * H), -2 * off - D1 @ u, off - u[:-1] / (2 * H)],
                    [-1, 0, 1], format="csr")


def allen_cahn(t, u):
    return EPS2 * (D2 @ u) + u - u**3


def allen_cahn_jac(t, u):
    off = EPS2 / H**2
    return sp.diags([np.full(NX - 1, off), -2 * off + 1.0 - 3.0 * u**2, np.full(NX - 1, off)],
                    [-1, 0, 1], format="csr")


PROBLEMS = {
    "burgers": (burgers, burgers_jac, np.sin(np.pi * X), 1.0),
    "allen-cahn": (allen_cahn, allen_cahn_jac, 0.5 * np.sin(np.pi * X) + 0.3 * np.sin(3 * np.pi * X), 1.0),
}
SCHEMES = [("backward-euler", None), ("radau-iia", 2), ("radau-iia", 3), ("gauss", 2),
           ("lobatto-iiic", 3)]


def sequential(F, jac, u0, t_end, n, stages, scheme="radau-iia"):
    """The collocation method (Radau IIA with s = 1: backward Euler) step by step: each
    step's stage equations Y_i − u_n − Δt Σ_j Q_ij F(t_n + c_jΔt, Y_j) = 0 solved by Newton
    (sparse LU of the full stage Jacobian) until the Newton step is below 1e-12 relative;
    u_{n+1} = u_n + Δt Σ_j b_j F(t_n + c_jΔt, Y_j)."""
    tab = pd.tableau("radau-iia" if scheme == "backward-euler" else scheme, stages or 1)
    s = tab.b.shape[0]
    dt = t_end / n
    u = u0.copy()
    out = []
    for step in range(n):
        ts = dt * (step + tab.c)
        y = np.tile(u, (s, 1))
        for _ in range(50):
            fy = np.array([F(ts[j], y[j]) for j in range(s)])
            g = (y - u[None, :] - dt * tab.Q @ fy).ravel()
            jb = (sp.identity(s * NX) - dt * sp.bmat([[tab.Q[i, j] * jac(ts[j], y[j])
                                                       for j in range(s)] for i in range(s)])
                  ).tocsc()
            d = spla.spsolve(jb, -g).reshape(s, NX)
            y = y + d
            if np.linalg.norm(d) <= 1e-12 * np.linalg.norm(y):
                break
        else:
            raise AssertionError("the reference Newton did not converge")
        u = u + dt * tab.b @ np.array([F(ts[j], y[j]) for j in range(s)])
        out.append(u)
    return np.array(out)


@pytest.mark.parametrize("scheme,s", [("radau-iia", 1), ("radau-iia", 2), ("radau-iia", 3),
                                      ("gauss", 2)])
def test_the_residual_and_its_jacobian_are_the_dense_kronecker_forms(scheme, s):
    from lambdacirc.paradiag._nonlinear import _Window

    rng = np.random.default_rng(s)
    nx, nt, dt, t0 = 5, 4, 0.1, 0.3
    m = np.diag(1 + rng.random(nx))
    a = rng.random((nx, nx))

    def f(t, u):
        return -a @ u - u**3 + np.sin(t)

    def j(t, u):
        return -a - np.diag(3 * u**2)

    tab = pd.tableau(scheme, s)
    w = _Window(m, f, j, tab, t0, dt, nt, nx, 0)
    u0, y, v = rng.random(nx), rng.random((nt, s, nx)), rng.random((nt, s, nx))
    # R = ((I − E) ⊗ I_s ⊗ M)Y − Δt(I ⊗ Q ⊗ I)F + Δt(E ⊗ (Q − 1bᵀ) ⊗ I)F − e_0 ⊗ 1 ⊗ M u_0.
    e = np.eye(nt, k=-1)
    q1 = tab.Q - np.outer(np.ones(s), tab.b)
    fy = np.array([[f(t0 + (n + tab.c[i]) * dt, y[n, i]) for i in range(s)]
                   for n in range(nt)]).ravel()
    dense = (np.kron(np.eye(nt) - e, np.kron(np.eye(s), m)) @ y.ravel()
             - dt * np.kron(np.eye(nt), np.kron(tab.Q, np.eye(nx))) @ fy
             + dt * np.kron(e, np.kron(q1, np.eye(nx))) @ fy)
    dense[:s * nx] -= np.tile(m @ u0, s)
    r = w.residual(y, m @ u0, 0)
    # Round-off of O(1) entries: a few ulps.
    assert np.abs(r.ravel() - dense).max() <= 1e-14
    # The Jacobian's action against central differences of R (step 1e-6: error ~1e-10).
    jv = w.combine(w.mass(v), w.jacobians(y, 0).apply(v))
    fd = (w.residual(y + 1e-6 * v, m @ u0, 0) - w.residual(y - 1e-6 * v, m @ u0, 0)) / 2e-6
    assert np.abs(jv - fd).max() <= 1e-8 * np.abs(fd).max()


@pytest.mark.parametrize("name", PROBLEMS)
@pytest.mark.parametrize("scheme,stages", SCHEMES)
def test_all_at_once_agrees_with_sequential_stepping(name, scheme, stages):
    F, jac, u0, t_end = PROBLEMS[name]
    n = 32
    ref = sequential(F, jac, u0, t_end, n, stages, scheme)
    res = pd.integrate_nonlinear(None, F, jac, u0, t_end, n, scheme=scheme, stages=stages)
    assert res.converged and res.U.shape == (n, NX)
    # 1e-8: newton_rtol 1e-10 of the initial residual, amplified by the conditioning of the
    # all-at-once Jacobian (≲ N_t); the reference is converged to 1e-12.
    err = np.linalg.norm(res.U - ref) / np.linalg.norm(ref)
    assert err <= 1e-8, err
    assert res.residual <= 1e-10
    assert len(res.linear_iterations) == res.newton_iterations > 0


# N_t over a factor of 8 (16 … 128; the docs' table goes to 256). Radau IIA on Burgers is
# the slowest run (N_t·s Jacobians per outer iteration); its counts are in the docs' table.
@pytest.mark.parametrize("name,scheme,stages", [
    ("burgers", "backward-euler", None), ("allen-cahn", "backward-euler", None),
    ("allen-cahn", "radau-iia", 2)])
def test_outer_iterations_are_flat_in_n_t(name, scheme, stages):
    F, jac, u0, t_end = PROBLEMS[name]
    counts = []
    for n in (16, 32, 64, 128):
        res = pd.integrate_nonlinear(None, F, jac, u0, t_end, n, scheme=scheme, stages=stages)
        assert res.converged
        counts.append(res.newton_iterations)
        # P_α(J̄) keeps every inner solve short: measured at most 7 Arnoldi steps per outer
        # iteration at every N_t; without J̄ in P_α (the mass matrix alone) 45–167.
        assert max(res.linear_iterations) <= 10, res.linear_iterations
    assert max(counts) - min(counts) <= 2, counts


def test_windows_agree_with_one_window():
    F, jac, u0, t_end = PROBLEMS["burgers"]
    one = pd.integrate_nonlinear(None, F, jac, u0, t_end, 32, scheme="radau-iia", stages=2)
    two = pd.integrate_nonlinear(None, F, jac, u0, t_end, 32, scheme="radau-iia", stages=2,
                                 windows=2)
    assert two.converged and len(two.window_iterations) == 2
    assert sum(two.window_iterations) == two.newton_iterations
    # Both solve the same sequence of steps to newton_rtol = 1e-10 (see the test above).
    assert np.linalg.norm(two.U - one.U) <= 1e-8 * np.linalg.norm(one.U)
    # Uneven windows (sizes 11, 11, 10) step the same grid.
    three = pd.integrate_nonlinear(None, F, jac, u0, t_end, 32, windows=3)
    ref = sequential(F, jac, u0, t_end, 32, None)
    assert np.linalg.norm(three.U - ref) <= 1e-8 * np.linalg.norm(ref)
    assert np.allclose(three.t, t_end / 32 * np.arange(1, 33))


def test_the_initial_jacobian_average_converges_to_the_same_steps():
    F, jac, u0, t_end = PROBLEMS["allen-cahn"]
    ref = sequential(F, jac, u0, t_end, 32, 2)
    res = pd.integrate_nonlinear(None, F, jac, u0, t_end, 32, scheme="radau-iia", stages=2,
                                 jacobian_average="initial")
    assert np.linalg.norm(res.U - ref) <= 1e-8 * np.linalg.norm(ref)


def test_mass_matrix_and_diagonal_and_dense_jacobians():
    # M u' = F with M = diag(m): the same steps as u' = F/m (M⁻¹ applied by hand).
    m = 1.0 + X
    F, jac, u0, t_end = PROBLEMS["allen-cahn"]
    ref = sequential(lambda t, u: F(t, u) / m, lambda t, u: sp.diags(1 / m) @ jac(t, u),
                     u0, t_end, 16, None)
    for M in (m, np.diag(m), sp.diags(m)):
        res = pd.integrate_nonlinear(M, F, lambda t, u: jac(t, u).toarray(), u0, t_end, 16)
        assert np.linalg.norm(res.U - ref) <= 1e-8 * np.linalg.norm(ref)

    # A 1-D diagonal Jacobian: u' = u − u³ pointwise (the logistic-type ODE per point).
    def g(t, u):
        return u - u**3

    def gj(t, u):
        return 1 - 3 * u**2

    res = pd.integrate_nonlinear(None, g, gj, u0, 1.0, 16)
    ref = sequential(g, lambda t, u: sp.diags(gj(t, u)), u0, 1.0, 16, None)
    assert np.linalg.norm(res.U - ref) <= 1e-8 * np.linalg.norm(ref)


def test_a_local_dask_cluster_gives_the_serial_results(dask_client):
    F, jac, u0, t_end = PROBLEMS["allen-cahn"]
    ref = pd.integrate_nonlinear(None, F, jac, u0, t_end, 8, scheme="radau-iia", stages=2)
    par = pd.integrate_nonlinear(None, F, jac, u0, t_end, 8, scheme="radau-iia", stages=2,
                                 executor=dask_client.get_executor())
    assert np.array_equal(par.U, ref.U)


def test_an_executor_gives_the_serial_results():
    F, jac, u0, t_end = PROBLEMS["burgers"]
    ref = pd.integrate_nonlinear(None, F, jac, u0, t_end, 16, scheme="radau-iia", stages=2)
    with cf.ThreadPoolExecutor(2) as ex:
        par = pd.integrate_nonlinear(None, F, jac, u0, t_end, 16, scheme="radau-iia",
                                     stages=2, executor=ex)
    assert np.array_equal(par.U, ref.U)
    assert par.linear_iterations == ref.linear_iterations


# --- the contract --------------------------------------------------------------------------


def test_bad_arguments_name_the_argument():
    F, jac, u0, t_end = PROBLEMS["burgers"]
    cases = [
        (dict(u0=u0[:, None]), ValueError, "u0"),
        (dict(u0=np.zeros(0)), ValueError, "u0"),
        (dict(inner_rtol=np.nan), ValueError, "inner_rtol"),
        (dict(u0=np.full(NX, np.nan)), ValueError, "u0"),
        (dict(u0=u0 + 0j), TypeError, "u0"),
        (dict(n_steps=0), ValueError, "n_steps"),
        (dict(t_end=0.0), ValueError, "t_end"),
        (dict(scheme="bdf2"), ValueError, "scheme"),
        (dict(scheme="crank-nicolson"), ValueError, "scheme"),
        (dict(scheme="lobatto-iiic", stages=1), ValueError, "stages"),
        (dict(scheme="radau-iia"), ValueError, "stages"),
        (dict(windows=100), ValueError, "windows"),
        (dict(newton_rtol=-1.0), ValueError, "newton_rtol"),
        (dict(max_newton=0), ValueError, "max_newton"),
        (dict(jacobian_average="space"), ValueError, "jacobian_average"),
        (dict(alpha=0.0), ValueError, "alpha"),
        (dict(F=None), TypeError, "F"),
        (dict(M=np.ones(NX + 1)), ValueError, "M"),
        (dict(F=lambda t, u: u[:-1]), ValueError, "shape"),
        (dict(jacobian=lambda t, u: np.eye(NX + 1)), ValueError, "N_x × N_x"),
        (dict(jacobian=lambda t, u: sp.identity(NX - 1)), ValueError, "N_x × N_x"),
        (dict(F=lambda t, u: u + 0j), TypeError, "real"),
    ]
    for kw, err, word in cases:
        args = dict(M=None, F=F, jacobian=jac, u0=u0, t_end=t_end, n_steps=8)
        args.update(kw)
        with pytest.raises(err, match=word):
            pd.integrate_nonlinear(args.pop("M"), args.pop("F"), args.pop("jacobian"),
                                   args.pop("u0"), args.pop("t_end"), args.pop("n_steps"),
                                   **args)


def test_nan_from_f_or_the_jacobian_names_the_step_and_time():
    F, jac, u0, t_end = PROBLEMS["burgers"]

    def bad_f(t, u):
        return F(t, u) * (np.nan if t > 0.5 else 1.0)

    def bad_jac(t, u):
        return jac(t, u) * (np.inf if t > 0.75 else 1.0)

    with pytest.raises(ValueError, match=r"F\(t, u\).*NaN.*step 5 of window 1.*t = 0\.625"):
        pd.integrate_nonlinear(None, bad_f, jac, u0, t_end, 8)
    with pytest.raises(ValueError, match=r"jacobian.*NaN.*step 7 of window 1.*t = 0\.875"):
        pd.integrate_nonlinear(None, F, bad_jac, u0, t_end, 8)


def test_non_convergence_raises_or_is_flagged():
    F, jac, u0, t_end = PROBLEMS["burgers"]
    with pytest.raises(np.linalg.LinAlgError, match=r"window 1 of 2.*outer iteration 1"):
        pd.integrate_nonlinear(None, F, jac, u0, t_end, 16, windows=2, max_newton=1)
    res = pd.integrate_nonlinear(None, F, jac, u0, t_end, 16, windows=2, max_newton=1,
                                 check=False)
    assert not res.converged and res.residual > 1e-10
    assert res.window_iterations == (1, 1) and np.isfinite(res.U).all()


def test_divergence_is_a_linalg_error():
    # u' = u² from u0 = 1 blows up at t = 1: the all-at-once Newton over [0, 2] cannot
    # converge, and F overflows on its iterates or the iteration stalls.
    def f(t, u):
        return u * u

    def j(t, u):
        return 2 * u

    with pytest.raises(np.linalg.LinAlgError, match="window 1 of 1"):
        pd.integrate_nonlinear(None, f, j, np.ones(3), 2.0, 4, max_newton=30)
    res = pd.integrate_nonlinear(None, f, j, np.ones(3), 2.0, 4, max_newton=30, check=False)
    assert not res.converged

    # F finite at the initial guess only: NaN at the first Newton iterate is a divergence
    # (LinAlgError naming the window and iteration), not an argument error.
    def g(t, u):
        return np.where(u == 1.0, -u, np.nan)

    with pytest.raises(np.linalg.LinAlgError,
                       match=r"window 1 of 1.*outer iteration 1.*divergence.*F\(t, u\)"):
        pd.integrate_nonlinear(None, g, lambda t, u: -np.ones(3), np.ones(3), 1.0, 4)
    res = pd.integrate_nonlinear(None, g, lambda t, u: -np.ones(3), np.ones(3), 1.0, 4,
                                 check=False)
    assert not res.converged and res.residual == np.inf and res.window_iterations == (1,)


def test_a_steady_state_is_converged_at_once():
    F, jac, _, t_end = PROBLEMS["burgers"]
    res = pd.integrate_nonlinear(None, F, jac, np.zeros(NX), t_end, 8)
    assert res.converged and res.newton_iterations == 0 and not res.U.any()


def test_the_result_is_a_solve_result():
    F, jac, u0, t_end = PROBLEMS["allen-cahn"]
    res = pd.integrate_nonlinear(None, F, jac, u0, t_end, 8, scheme="radau-iia", stages=3)
    assert isinstance(res, lc.SolveResult) and res.U is res.x
    assert res.stages.shape == (8, 3, NX) and np.array_equal(res.stages[:, -1], res.U)
    assert res.method == "newton-gmres" and res.scheme == "radau-iia" and res.s == 3
    assert res.residuals[0] == 1.0 and res.residuals.shape == (res.newton_iterations + 1,)
