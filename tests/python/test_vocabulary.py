"""One vocabulary across the families: one result type (``lc.SolveResult``) and one switch
for non-convergence (``check``), ``rtol``/``atol`` as residual targets, scipy's ``maxiter``,
``restart`` and ``M=``, the λ-circulant solve's cutoff ``rcond``, string options checked as
enums, and the one result-dtype rule (a real operator with real data gives float64, anything
else complex128) for every product and solve of both operator classes.

References: dense numpy (``np.linalg.solve``, ``np.linalg.inv``) and scipy's LinearOperator.
Tolerances: the Toeplitz systems here are well conditioned (κ < 10), so solutions agree with
the dense ones to a small multiple of rtol; products to 1e-13 relative (a few roundings of
the FFT kernels at N ≤ 64)."""

import dataclasses

import numpy as np
import pytest

sp = pytest.importorskip("scipy.sparse")
import scipy.sparse.linalg as spl  # noqa: E402

import lambdacirc as lc  # noqa: E402

rng = np.random.default_rng(2028)
N = 48


def rel(a, b):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(np.asarray(b))


def hpd_toeplitz(n=N):
    # T_n(θ⁴ + 1): real symmetric positive definite, PCG with Strang converges in a few steps.
    return lc.Toeplitz.from_symbol(lambda th: th**4 + 1, n)


def nonsymmetric_toeplitz(n=N, cplx=False):
    c = 0.3 * rng.standard_normal(n) / n
    r = 0.3 * rng.standard_normal(n) / n
    if cplx:
        c = c + 0.3j * rng.standard_normal(n) / n
    c[0] = r[0] = 2.0
    return lc.Toeplitz(c, r)


# ---------------------------------------------------------------- one result type


def test_toeplitz_full_output_is_a_solve_result():
    T = hpd_toeplitz()
    b = rng.standard_normal(N)
    res = T.solve(b, full_output=True)
    assert type(res) is lc.SolveResult and dataclasses.is_dataclass(res)
    assert res.converged and res.method == "cg" and res.iterations > 0
    # residual is the TRUE relative residual of the returned x.
    true = np.linalg.norm(b - T.to_dense() @ res.x) / np.linalg.norm(b)
    assert res.residual <= 1e-10 and abs(res.residual - true) <= 1e-12
    assert res.residuals.dtype == np.float64
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.converged = False  # type: ignore[misc]
    # The plain return is the same x, bit for bit.
    assert np.array_equal(T.solve(b), res.x)


def test_toeplitz_columns_report_per_column():
    T = nonsymmetric_toeplitz()
    B = rng.standard_normal((N, 3))
    res = T.solve(B, full_output=True)
    assert res.x.shape == (N, 3) and res.converged and res.method == "gmres"
    assert res.iterations.shape == (3,) and res.residual.shape == (3,)
    for j in range(3):
        one = T.solve(B[:, j], full_output=True)
        assert np.array_equal(one.x, res.x[:, j]) and one.iterations == res.iterations[j]


def test_paradiag_result_is_a_solve_result_with_u_the_same_array():
    cols = [np.r_[1.0, np.zeros(7)], np.r_[0.0, -1.0, np.zeros(6)]]
    mats = [np.full(5, 1.5), np.ones(5)]
    f = rng.standard_normal((8, 5))
    res = lc.paradiag.solve(cols, mats, f)
    assert isinstance(res, lc.SolveResult) and isinstance(res, lc.paradiag.ParadiagResult)
    assert res.U is res.x and res.converged and res.alphas == (1e-4,)
    assert res.residual <= 1e-10


# ---------------------------------------------------------------- check, rtol, atol


def test_check_false_returns_the_unconverged_result_everywhere():
    T = hpd_toeplitz(128)
    b = np.ones(128)
    with pytest.raises(np.linalg.LinAlgError, match=r"did not converge in 2 iterations: relative residual \d"):
        T.solve(b, preconditioner=None, maxiter=2)
    res = T.solve(b, preconditioner=None, maxiter=2, check=False, full_output=True)
    assert not res.converged and res.iterations == 2 and res.residual > 1e-10
    cols = [np.r_[1.0, np.zeros(7)], np.r_[0.0, -1.0, np.zeros(6)]]
    mats = [np.full(5, 1.5), np.ones(5)]
    f = rng.standard_normal((8, 5))
    with pytest.raises(np.linalg.LinAlgError, match=r"did not converge in 1 iterations: relative residual \d"):
        lc.paradiag.solve(cols, mats, f, alpha=0.5, method="stationary", maxiter=1)
    pres = lc.paradiag.solve(cols, mats, f, alpha=0.5, method="stationary", maxiter=1, check=False)
    assert not pres.converged and pres.iterations == 1


def test_atol_is_an_absolute_residual_target():
    T = nonsymmetric_toeplitz()
    b = rng.standard_normal(N)
    nb = np.linalg.norm(b)
    # rtol out of reach, atol = 1e-6·‖b‖: success iff ‖b − Tx‖ ≤ max(rtol·‖b‖, atol).
    res = T.solve(b, preconditioner=None, rtol=1e-300, atol=1e-6 * nb, full_output=True)
    assert res.converged and np.linalg.norm(b - T @ res.x) <= 1e-6 * nb
    assert res.residual > 1e-300
    # atol ≥ ‖b‖: x0 = 0 already meets it.
    res = T.solve(b, rtol=1e-12, atol=nb, full_output=True)
    assert res.converged and res.iterations == 0
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="atol must be finite and ≥ 0"):
            T.solve(b, atol=bad)


def test_gmres_maxiter_counts_restart_cycles_as_scipy():
    T = nonsymmetric_toeplitz(64)
    b = np.ones(64)
    # rtol out of reach: the solve runs its whole budget, maxiter cycles of restart steps.
    res = T.solve(b, method="gmres", preconditioner=None, rtol=1e-300, maxiter=3, restart=4,
                  check=False, full_output=True)
    assert res.iterations == 12 and not res.converged
    # CG: maxiter is iterations.
    res = hpd_toeplitz(128).solve(np.ones(128), preconditioner=None, rtol=1e-300, maxiter=5,
                                  check=False, full_output=True)
    assert res.iterations == 5


# ---------------------------------------------------------------- M= and preconditioner=


@pytest.mark.parametrize("form", ["lambdacirculant", "dense", "linearoperator"])
def test_m_is_an_approximate_inverse_as_in_scipy(form):
    T = hpd_toeplitz()
    b = rng.standard_normal(N)
    P = lc.preconditioners.strang(T)          # M ≈ T, the convenient form inverts it
    # P⁻¹ of the real P is real; the algebra's inverse leaves rounding in its imaginary parts.
    Pinv = lc.LambdaCirculant(P.inv().first_row.real, 1.0)
    M = {"lambdacirculant": Pinv, "dense": np.linalg.inv(P.to_dense()),
         "linearoperator": spl.LinearOperator((N, N), matvec=Pinv.matvec, dtype=np.float64)}[form]
    ref = T.solve(b, preconditioner=P, full_output=True)
    res = T.solve(b, M=M, full_output=True)
    assert res.converged and res.method == "cg" and res.x.dtype == np.float64
    # The same preconditioned iteration up to rounding: the same count (±1).
    assert abs(res.iterations - ref.iterations) <= 1
    assert rel(res.x, np.linalg.solve(T.to_dense(), b)) <= 1e-9
    # Without any preconditioner it takes visibly more steps.
    assert T.solve(b, preconditioner=None, full_output=True).iterations > res.iterations + 3


def test_m_with_gmres_and_complex_data():
    T = nonsymmetric_toeplitz(cplx=True)
    b = rng.standard_normal(N) + 1j * rng.standard_normal(N)
    M = np.linalg.inv(T.to_dense() + 0.05 * np.eye(N))  # a close approximate inverse
    res = T.solve(b, M=M, full_output=True)
    assert res.converged and res.method == "gmres" and res.x.dtype == np.complex128
    assert res.iterations <= 8
    assert rel(res.x, np.linalg.solve(T.to_dense(), b)) <= 1e-9


def test_m_bad_inputs():
    T = hpd_toeplitz()
    b = np.ones(N)
    with pytest.raises(ValueError, match="not both"):
        T.solve(b, M=np.eye(N), preconditioner="strang")
    with pytest.raises(ValueError, match=r"M has shape \(3, 3\), but T has N = 48"):
        T.solve(b, M=np.eye(3))
    with pytest.raises(TypeError, match="aslinearoperator"):
        T.solve(b, M="strang")
    nan = spl.LinearOperator((N, N), matvec=lambda v: np.full(N, np.nan), dtype=np.float64)
    with pytest.raises(ValueError, match="M's matvec"):
        T.solve(b, M=nan)
    def boom(v):
        raise RuntimeError("boom")

    with pytest.raises(ValueError, match="M's matvec failed: RuntimeError: boom"):
        T.solve(b, M=spl.LinearOperator((N, N), matvec=boom, dtype=np.float64))
    # A large solve releases the GIL; M's matvec takes it back (N ≥ 4096).
    big = hpd_toeplitz(4096)
    Pi = lc.LambdaCirculant(lc.preconditioners.strang(big).inv().first_row.real, 1.0)
    res = big.solve(np.ones(4096), M=spl.LinearOperator((4096, 4096), matvec=Pi.matvec,
                                                          dtype=np.float64), full_output=True)
    assert res.converged and res.iterations < 20
    short = spl.LinearOperator((N, N), matvec=lambda v: np.ones(3), dtype=np.float64)
    with pytest.raises(ValueError, match="M's matvec"):
        T.solve(b, M=short)
    # The string form's choices are listed.
    with pytest.raises(ValueError, match=r"preconditioner must be one of 'strang', 'optimal', got 'chan'"):
        T.solve(b, preconditioner="chan")
    with pytest.raises(ValueError, match=r"method must be one of 'auto', 'cg', 'gmres', 'triangular', 'levinson', got 'bicg'"):
        T.solve(b, method="bicg")


def test_paradiag_m_reuses_a_built_preconditioner():
    cols = [np.r_[1.0, 0.5, np.zeros(6)], np.r_[0.0, -1.0, np.zeros(6)]]
    a0 = 4 * np.eye(5) + 0.3 * rng.standard_normal((5, 5))
    mats = [sp.csr_matrix(a0), sp.identity(5, format="csc")]
    f = rng.standard_normal((8, 5))
    pc = lc.paradiag.Preconditioner(cols, mats, 1e-3)
    built = lc.paradiag.solve(cols, mats, f, alpha=1e-3)
    for method in ("gmres", "stationary"):
        res = lc.paradiag.solve(cols, mats, f, M=pc, method=method)
        assert res.converged and res.alphas == (pc.alpha,)
        assert rel(res.x, built.x) <= 1e-9
    with pytest.raises(ValueError, match="alpha or M, not both"):
        lc.paradiag.solve(cols, mats, f, M=pc, alpha=1e-3)
    with pytest.raises(ValueError, match="N_t = 8, N_x = 5 with 2 terms, but K has N_t = 4"):
        lc.paradiag.solve([c[:4] for c in cols], mats, f[:4], M=pc)
    with pytest.raises(ValueError, match="with 2 terms, but K has N_t = 8, N_x = 5 with 1 terms"):
        lc.paradiag.solve(cols[:1], mats[:1], f, M=pc)
    with pytest.raises(TypeError, match="M must be a lambdacirc.paradiag.Preconditioner"):
        lc.paradiag.solve(cols, mats, f, M=np.eye(40))
    with pytest.raises(ValueError, match="adaptive"):
        lc.paradiag.solve(cols, mats, f, M=pc, method="stationary", adaptive=True)


# ---------------------------------------------------------------- rcond


def test_lambda_circulant_cutoff_is_rcond():
    # Eigenvalues 1 and 1e-8 (twice each pair): rcond = 1e-6 drops the small ones (lstsq),
    # the default N·ε keeps them.
    n = 8
    mu = np.ones(n)
    mu[3] = mu[5] = 1e-8
    op = lc.LambdaCirculant(np.fft.ifft(mu).real, 1.0)
    b = rng.standard_normal(n)
    full = op.solve(b)
    cut = op.solve(b, singular="lstsq", rcond=1e-6)
    assert rel(op.to_dense() @ full, b) <= 1e-8
    assert np.linalg.norm(cut) < 1e-3 * np.linalg.norm(full)
    with pytest.raises(np.linalg.LinAlgError):
        op.solve(b, rcond=1e-6)


# ---------------------------------------------------------------- the dtype rule

OPS = {
    "lambdacirculant": lambda cplx: lc.LambdaCirculant(
        rng.standard_normal(16) + (1j * rng.standard_normal(16) if cplx else 0) + 8 * np.eye(16)[0],
        -1.0),
    "toeplitz": lambda cplx: nonsymmetric_toeplitz(16, cplx),
}


@pytest.mark.parametrize("kind", sorted(OPS))
@pytest.mark.parametrize("op_complex", [False, True])
@pytest.mark.parametrize("data_complex", [False, True])
def test_one_result_dtype_rule(kind, op_complex, data_complex):
    op = OPS[kind](op_complex)
    n = op.n
    assert op.is_real == (not op_complex)
    want_op = np.complex128 if op_complex else np.float64
    assert op.dtype == want_op and op.to_dense().dtype == want_op and np.asarray(op).dtype == want_op
    assert op.aslinearoperator().dtype == want_op
    x = rng.standard_normal(n) + (1j * rng.standard_normal(n) if data_complex else 0)
    X = rng.standard_normal((n, 3)) + (1j * rng.standard_normal((n, 3)) if data_complex else 0)
    want = np.complex128 if (op_complex or data_complex) else np.float64
    D = op.to_dense()
    results = {
        "op @ x": (op @ x, D @ x),
        "x @ op": (x @ op, x @ D),
        "op @ X": (op @ X, D @ X),
        "apply": (op.apply(X.T), X.T @ D.T),
        "apply T": (op.apply(X.T, trans="T"), X.T @ D),
        "matvec": (op.matvec(x), D @ x),
        "rmatvec": (op.rmatvec(x), D.conj().T @ x),
        "tmatvec": (op.tmatvec(x), D.T @ x),
        "solve": (op.solve(x), np.linalg.solve(D, x)),
        "solve X": (op.solve(X), np.linalg.solve(D, X)),
    }
    for name, (got, ref) in results.items():
        assert got.dtype == want, (name, got.dtype)
        # Products: a few roundings of the FFT kernels; solves: κ(D) < 10 times rtol 1e-10.
        assert rel(got, ref) <= (1e-9 if name.startswith("solve") else 1e-13), name


def test_toeplitz_matvec_takes_out_as_the_lambda_circulant():
    # The shared products: out= on every class.
    T = nonsymmetric_toeplitz(16)
    x = rng.standard_normal(16)
    out = np.empty(16)
    assert T.matvec(x, out=out) is out and np.array_equal(out, T @ x)
    out = np.empty((2, 16), dtype=complex)
    X = rng.standard_normal((2, 16)) + 0j
    assert T.apply(X, out=out) is out and np.array_equal(out, T.apply(X))
