"""The quantities ``scripts/compare_outputs.py`` dumps: each one small function (``@quantity``)
that calls lambdacirc's public API on fixed inputs and returns a dict of arrays, with the
relative tolerance its arrays are compared at and why. When a keyword or a result type
changes, only that function changes."""

from __future__ import annotations

import inspect
from typing import Any, Callable, Dict, List, Tuple

import numpy as np

# name -> (function, tolerance, why that tolerance)
QUANTITIES: Dict[str, Tuple[Callable[[], Dict[str, Any]], float, str]] = {}

# Tolerances (the largest difference max|new - old| / max|old| accepted, per array):
# FFT products, spectra and direct solves change by round-off only when the kernels' order of
# operations changes (a real FFT in place of a complex one): a few ulps times log2 N.
ROUNDOFF = 1e-12
# Iterative solves stop at a true relative residual of 1e-10 on matrices of condition <= 1e2:
# two accepted solutions may differ by up to about cond * rtol.
ITERATIVE = 1e-7
# Trajectories and their analyses over up to a few hundred steps: round-off amplified by the
# step count.
DYNAMICS = 1e-10


def quantity(tol: float = 0.0, why: str = "bit-identical expected") -> Callable[..., Any]:
    """Register a quantity: a function returning {name: value}; ``tol`` is the relative
    tolerance of every float array it returns (integers, booleans and strings must be equal)."""

    def register(f: Callable[[], Dict[str, Any]]) -> Callable[[], Dict[str, Any]]:
        QUANTITIES[f.__name__] = (f, tol, why)
        return f

    return register


def _rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)


def _crandn(rng: np.random.Generator, *shape: int) -> np.ndarray:
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def _call(f: Callable[..., Any], *args: Any, **kw: Any) -> Any:
    """f(*args, **kw), or its error as a string (stored, so that an error appearing or going
    away shows in the comparison)."""
    try:
        return f(*args, **kw)
    except Exception as exc:  # noqa: BLE001 - any error is a stored outcome
        return _error(exc)


def _kw(func: Any, new: str, old: str) -> str:
    """The keyword ``func`` takes: ``new`` if its signature has it, else ``old`` (so one dump
    function serves both sides of a renamed keyword)."""
    try:
        params = inspect.signature(func).parameters
    except (TypeError, ValueError):
        return old
    return new if new in params else old


def _solve_result(res: Any) -> Dict[str, Any]:
    """A solve's outcome as {x, iterations, residual, converged, ...}: from ``(x, info)``, a
    result object with attributes, or a bare array."""
    if isinstance(res, tuple) and len(res) == 2 and isinstance(res[1], dict):
        x, info = res
        out = {"x": x}
        out.update(info)
        return out
    if isinstance(res, np.ndarray):
        return {"x": res}
    out = {}
    for name in ("x", "U", "iterations", "residual", "residuals", "converged", "method",
                 "alphas"):
        if hasattr(res, name):
            out["x" if name == "U" else name] = getattr(res, name)
    return out


# ------------------------------------------------------------------------ λ-circulant

# λ values: the fast paths (1, −1), the zero and tiny corners, a large one, a complex one.
LAMS = [1.0, 0.0, 1e-300, 1e8, -1.0, 1j, -0.75 + 0.5j]
# sizes: tiny (direct), small power of two, awkward composite, prime, large power of two
SIZES = [7, 64, 1000, 4099, 65536]


def _op(n: int, lam: complex, real: bool, seed: int) -> Any:
    import lambdacirc as lc

    rng = _rng(seed)
    m = rng.standard_normal(n) if real else _crandn(rng, n)
    return lc.LambdaCirculant(m, lam=lam)


def _cases() -> Any:
    """(n, λ, real, key) over SIZES × LAMS, real data only with a real λ."""
    for n in SIZES:
        for lam in LAMS:
            for real in (False, True):
                if not (real and isinstance(lam, complex)):
                    yield n, lam, real, f"n={n}/lam={lam}/{'real' if real else 'complex'}"


@quantity(ROUNDOFF, "FFT products: round-off only")
def lc_products() -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for n, lam, real, key in _cases():
        op = _op(n, lam, real, seed=n)
        rng = _rng(n + 1)
        x = rng.standard_normal(n) if real else _crandn(rng, n)
        out[f"{key}/method"] = op.method
        out[f"{key}/matvec"] = op.matvec(x)
        out[f"{key}/rmatvec"] = op.rmatvec(x)
        out[f"{key}/tmatvec"] = op.tmatvec(x)
        if n <= 4099:
            X = rng.standard_normal((n, 3)) if real else _crandn(rng, n, 3)
            out[f"{key}/matmul_columns"] = op @ X
            out[f"{key}/rmatmul"] = x @ op
            P = X.T.copy()
            for trans in ("N", "T", "H"):
                out[f"{key}/apply_{trans}"] = op.apply(P, trans=trans)
            out[f"{key}/apply_axis0"] = op.apply(X, axis=0)
    return out


@quantity(ROUNDOFF, "eigenvalues by one FFT: round-off only")
def lc_eigenvalues() -> Dict[str, Any]:
    out = {}
    for n in SIZES:
        for lam in LAMS:
            out[f"n={n}/lam={lam}"] = _op(n, lam, False, seed=n).eigenvalues()
            if not isinstance(lam, complex):
                out[f"n={n}/lam={lam}/real"] = _op(n, lam, True, seed=n).eigenvalues()
    return out


def _lc_solve(op: Any, b: Any, **kw: Any) -> Any:
    return op.solve(b, **kw)


def _lc_lstsq(op: Any, b: Any, cutoff: float) -> Any:
    # the singularity cutoff: ``rcond`` where it has that name, else ``rtol``
    name = _kw(op.solve, "rcond", "rtol")
    return op.solve(b, singular="lstsq", **{name: cutoff})


@quantity(ROUNDOFF, "direct FFT solves of well-conditioned operators: round-off only")
def lc_solves() -> Dict[str, Any]:
    import lambdacirc as lc

    out: Dict[str, Any] = {}
    for n, lam, real, key in _cases():
        rng = _rng(n + 2)
        # diagonally dominant: the solve is well conditioned
        m = rng.standard_normal(n) if real else _crandn(rng, n)
        m[0] += 2 * n ** 0.5 + 4
        op = lc.LambdaCirculant(m, lam=lam)
        b = rng.standard_normal(n) if real else _crandn(rng, n)
        out[f"{key}/solve"] = _call(_lc_solve, op, b)
        if n <= 4099:
            B = rng.standard_normal((n, 2)) if real else _crandn(rng, n, 2)
            out[f"{key}/solve_columns"] = _call(_lc_solve, op, B)
            out[f"{key}/solve_axis"] = _call(_lc_solve, op, B.T.copy(), axis=-1)
    # a singular operator (the all-ones circulant: one nonzero eigenvalue) by least squares
    for n in (8, 1000):
        op = lc.LambdaCirculant(np.ones(n), lam=1.0)
        b = _crandn(_rng(n + 3), n)
        out[f"singular/n={n}/lstsq"] = _call(_lc_lstsq, op, b, 1e-12)
        out[f"singular/n={n}/raise"] = _call(_lc_solve, op, b)
    return out


@quantity(ROUNDOFF, "powers and inverses by the spectrum: round-off only")
def lc_powers_algebra() -> Dict[str, Any]:
    import lambdacirc as lc

    out: Dict[str, Any] = {}
    for n in (7, 64, 1000):
        for lam in (1.0, -1.0, 1j, -0.75 + 0.5j, 1e-300):
            rng = _rng(n + 4)
            m = _crandn(rng, n)
            m[0] += 2 * n ** 0.5
            op = lc.LambdaCirculant(m, lam=lam)
            op2 = lc.LambdaCirculant(_crandn(rng, n), lam=lam)
            key = f"n={n}/lam={lam}"
            for k in (0, 1, 2, 5, -1, -3):
                out[f"{key}/pow{k}"] = _call(lambda: (op ** k).first_row)
            out[f"{key}/inv"] = _call(lambda: op.inv().first_row)
            out[f"{key}/matmul_ops"] = (op @ op2).first_row
            out[f"{key}/add"] = (op + op2).first_row
            out[f"{key}/sub"] = (op - op2).first_row
            out[f"{key}/scale"] = (op * (0.5 - 2j)).first_row
            out[f"{key}/div"] = (op / 3.0).first_row
            out[f"{key}/T"] = _call(lambda: op.T.first_row)
            out[f"{key}/H"] = _call(lambda: op.H.first_row)
            out[f"{key}/first_column"] = op.first_column
            out[f"{key}/gamma"] = op.gamma
            out[f"{key}/scaling_condition"] = op.scaling_condition
            if n <= 64:
                out[f"{key}/to_dense"] = op.to_dense()
    return out


# ------------------------------------------------------------------------ dynamics


def _p0(n: int, seed: int) -> np.ndarray:
    return _crandn(_rng(seed), n)


def _asym(a: Any) -> Dict[str, Any]:
    """An Asymptotics (or a dict of its fields) flattened."""
    out: Dict[str, Any] = {}
    fields = ("time", "dominant_modes", "dominant_eigenvalues", "rate", "rotation",
              "next_modes", "gap", "convergence", "formation", "fit", "configuration",
              "limit")
    for f in fields:
        v = a.get(f) if isinstance(a, dict) else getattr(a, f, None)
        out[f] = v
    arrival = a.get("arrival") if isinstance(a, dict) else getattr(a, "arrival", None)
    if arrival is not None:
        for k, v in _asym(arrival).items():
            out[f"arrival/{k}"] = v
    return out


@quantity(DYNAMICS, "modal evolution over up to 200 steps: amplified round-off")
def dynamics() -> Dict[str, Any]:
    import lambdacirc as lc

    out: Dict[str, Any] = {}
    ops = {
        "darboux7": lc.presets.darboux(7, 1.0),
        "darboux7_i": lc.presets.darboux(7, 1j),
        "darboux64_m1": lc.presets.darboux(64, -1.0),
        "centroid9": lc.presets.centroid_gathering(9, 0.1, 0.5),
        "pursuit12": lc.presets.cyclic_pursuit(12, 1.0, 0.3),
        "random1000": _op(1000, -0.75 + 0.5j, False, seed=5) / 40.0,
    }
    for name, op in ops.items():
        n = op.n
        p0 = _p0(n, n)
        P0 = np.stack([p0, _p0(n, n + 1)])
        out[f"{name}/evolve_d"] = lc.evolve(op, p0, 17, time="discrete")
        out[f"{name}/evolve_c"] = lc.evolve(op, p0, 2.5, time="continuous")
        out[f"{name}/evolve_batch"] = lc.evolve(op, P0, 5, time="discrete")
        out[f"{name}/evolve_modes"] = lc.evolve_modes(op, p0, 9, keep=[0, 1], time="discrete")
        md = lc.modes(op, p0)
        out[f"{name}/modes"] = md
        out[f"{name}/from_modes"] = lc.from_modes(op, md)
        out[f"{name}/trajectory_steps"] = lc.trajectory(op, p0, steps=30, time="discrete")
        out[f"{name}/trajectory_times"] = lc.trajectory(op, p0, times=[0.0, 0.5, 3.0],
                                                        time="continuous")
        out[f"{name}/trajectory_dt"] = lc.trajectory(op, p0, steps=10, time="continuous",
                                                     dt=0.25)
        out[f"{name}/trajectory_iter"] = np.array(list(lc.trajectory_iter(op, p0, 12)))
        for time in ("discrete", "continuous"):
            for k, v in _asym(lc.asymptotics(op, p0=p0, time=time)).items():
                out[f"{name}/asymptotics_{time}/{k}"] = v
            out[f"{name}/similarity_invariant_{time}"] = lc.is_similarity_invariant(op, time=time)
        out[f"{name}/beacon"] = lc.evolve_about_beacon(op, p0, 0.5 - 0.25j, 7, time="discrete")
        path = np.linspace(0, 1, 6) * (1 + 1j)
        out[f"{name}/beacon_trajectory"] = lc.beacon_trajectory(op, p0, path)
    sysm = lc.PlanarSystem(lc.presets.darboux(8, 0.5), lc.presets.darboux(8, -0.5))
    p0 = _p0(8, 8)
    out["planar/evolve"] = sysm.evolve(p0, 11)
    out["planar/trajectory"] = sysm.trajectory(p0, steps=15)
    for k, v in _asym(sysm.asymptotics(p0)).items():
        out[f"planar/asymptotics/{k}"] = v
    return out


@quantity(DYNAMICS, "shape analysis of trajectories")
def shapes_and_classify() -> Dict[str, Any]:
    import lambdacirc as lc
    from lambdacirc import shapes

    out: Dict[str, Any] = {}
    n = 9
    theta = 2 * np.pi * np.arange(n) / n
    pts = {"circle": np.exp(1j * theta), "star": np.exp(2j * theta),
           "line": np.linspace(-1, 1, n) + 0j, "point": np.full(n, 0.5 + 0.5j),
           "random": _p0(n, 3)}
    for name, p in pts.items():
        label, fit = lc.classify(p)
        out[f"classify/{name}/label"] = label
        for k, v in fit.items():
            out[f"classify/{name}/fit/{k}"] = v
    op = lc.presets.darboux(n, 1j)
    traj = np.asarray(lc.trajectory(op, _p0(n, 4), steps=40))
    out["normalised_deviation"] = shapes.normalised_deviation(traj[-1])
    out["last_shapes"] = shapes.last_shapes(traj, last=5)
    out["last_shapes_rate"] = shapes.last_shapes(traj, last=5, rate=0.9)
    _flatten("formation_order", shapes.formation_order(traj[-1]), out)
    return out


@quantity(ROUNDOFF, "closed-form preset rows and spectra")
def presets() -> Dict[str, Any]:
    import lambdacirc as lc

    out: Dict[str, Any] = {}
    for n in (5, 7, 64):
        for lam in (1.0, 0.5, -1.0, 1j):
            out[f"darboux/n={n}/lam={lam}"] = lc.presets.darboux(n, lam).first_row
            out[f"centroid/n={n}/lam={lam}"] = lc.presets.centroid_gathering(n, 0.1, lam).first_row
            out[f"pursuit/n={n}/lam={lam}"] = lc.presets.cyclic_pursuit(n, lam, 0.2).first_row
            for kind, kw in (("darboux", {}), ("centroid_gathering", {"alpha": 0.1}),
                             ("cyclic_pursuit", {"rotation": 0.2})):
                out[f"closed_form/{kind}/n={n}/lam={lam}"] = \
                    lc.presets.eigenvalues_closed_form(kind, n, lam, **kw)
        out[f"weights/n={n}"] = lc.presets.centroid_gathering_weights(n, 0.2, 0.3, 0.4).first_row
    return out


@quantity(ROUNDOFF, "sweep rates from the spectrum: round-off only; labels must be equal")
def sweep_rows() -> Dict[str, Any]:
    import lambdacirc as lc

    out: Dict[str, Any] = {}
    re, im = np.meshgrid(np.linspace(-1.2, 1.2, 9), np.linspace(-1.2, 1.2, 7))
    lams = (re + 1j * im).ravel()
    for preset, kw in (("darboux", {}), ("centroid_gathering", {"alpha": 0.1}),
                       ("cyclic_pursuit", {"rotation": 0.3})):
        for time in ("discrete", "continuous"):
            s = lc.sweep(preset, lams, n=8, time=time, **kw)
            for k, v in s.items():
                out[f"{preset}/{time}/{k}"] = v
    return out


# ------------------------------------------------------------------------ Toeplitz


def _toeplitz(n: int, real: bool, seed: int) -> Any:
    import lambdacirc as lc

    rng = _rng(seed)
    # decaying diagonals: well conditioned, and the preconditioners cluster the spectrum
    k = np.arange(n)
    decay = 1.0 / (1.0 + k) ** 2
    if real:
        c = rng.standard_normal(n) * decay
        r = rng.standard_normal(n) * decay
    else:
        c = _crandn(rng, n) * decay
        r = _crandn(rng, n) * decay
    c[0] = r[0] = 3.0
    return lc.Toeplitz(c, r)


@quantity(ROUNDOFF, "Toeplitz products by embedding FFTs: round-off only")
def toeplitz_products() -> Dict[str, Any]:
    import lambdacirc as lc

    out: Dict[str, Any] = {}
    for n in (5, 64, 1000, 4099):
        for real in (False, True):
            T = _toeplitz(n, real, seed=n)
            rng = _rng(n + 1)
            x = rng.standard_normal(n) if real else _crandn(rng, n)
            X = rng.standard_normal((n, 2)) if real else _crandn(rng, n, 2)
            key = f"n={n}/{'real' if real else 'complex'}"
            out[f"{key}/matvec"] = T.matvec(x)
            out[f"{key}/rmatvec"] = T.rmatvec(x)
            out[f"{key}/tmatvec"] = T.tmatvec(x)
            out[f"{key}/matmul"] = T @ X
            out[f"{key}/rmatmul"] = x @ T
            for trans in ("N", "T", "H"):
                out[f"{key}/apply_{trans}"] = T.apply(X.T.copy(), trans=trans)
    f = lambda th: 2.0 + np.cos(th) + 0.5 * np.abs(th)  # noqa: E731
    out["from_symbol/grid"] = lc.Toeplitz.from_symbol(f, 64).first_column
    out["from_symbol/breakpoints"] = lc.Toeplitz.from_symbol(f, 64, breakpoints=[0.0]).first_row
    return out


def _toeplitz_solve(T: Any, b: Any, **kw: Any) -> Dict[str, Any]:
    try:
        return _solve_result(T.solve(b, full_output=True, **kw))
    except Exception as exc:  # noqa: BLE001 - stored
        return {"error": _error(exc)}


@quantity(ITERATIVE, "iterative solves stop at rtol = 1e-10 (condition <= 1e2)")
def toeplitz_solves() -> Dict[str, Any]:
    import lambdacirc as lc

    out: Dict[str, Any] = {}
    for n in (64, 1000):
        for real in (False, True):
            T = _toeplitz(n, real, seed=n + 10)
            rng = _rng(n + 11)
            b = rng.standard_normal(n) if real else _crandn(rng, n)
            key = f"n={n}/{'real' if real else 'complex'}"
            precs = {"strang": "strang", "optimal": "optimal", "none": None,
                     "superoptimal": lc.preconditioners.superoptimal(T),
                     "strang_lam_m1": lc.preconditioners.strang(T, -1.0)}
            for method in ("auto", "cg", "gmres", "levinson"):
                for pname, prec in precs.items():
                    if method == "levinson" and pname != "strang":
                        continue
                    for restart in ((5, 50) if method == "gmres" else (50,)):
                        res = _toeplitz_solve(T, b, method=method, preconditioner=prec,
                                              rtol=1e-10, restart=restart)
                        for k, v in res.items():
                            out[f"{key}/{method}/{pname}/restart={restart}/{k}"] = v
            out[f"{key}/plain"] = T.solve(b)
            # triangular: the lower triangle of T
            L = lc.Toeplitz(T.first_column, np.r_[T.first_column[0], np.zeros(n - 1)])
            for k, v in _toeplitz_solve(L, b, method="triangular").items():
                out[f"{key}/triangular/{k}"] = v
    # Hermitian positive definite: CG's home
    n = 500
    c = 1.0 / (1.0 + np.arange(n)) ** 2 * np.exp(0.3j * np.arange(n))
    c[0] = 3.0
    T = lc.Toeplitz(c)
    b = _crandn(_rng(12), n)
    for k, v in _toeplitz_solve(T, b, method="cg", preconditioner="strang", rtol=1e-12).items():
        out[f"hpd/cg/{k}"] = v
    return out


@quantity(ROUNDOFF, "preconditioner first rows: sums and FFTs, round-off only")
def toeplitz_preconditioners() -> Dict[str, Any]:
    import lambdacirc as lc

    out: Dict[str, Any] = {}
    for n in (7, 64, 1000):
        for real in (False, True):
            T = _toeplitz(n, real, seed=n + 20)
            key = f"n={n}/{'real' if real else 'complex'}"
            for lam in (1.0, -1.0, 1j, 1e-8):
                out[f"{key}/strang/lam={lam}"] = lc.preconditioners.strang(T, lam).first_row
                out[f"{key}/optimal/lam={lam}"] = lc.preconditioners.optimal(T, lam).first_row
            out[f"{key}/superoptimal"] = lc.preconditioners.superoptimal(T).first_row
    f = lambda th: 2.0 + np.cos(th) + 0.25 * np.sin(2 * th)  # noqa: E731
    for lam in (1.0, -1.0):
        out[f"from_symbol/lam={lam}"] = lc.preconditioners.from_symbol(f, 64, lam).first_row
    return out


# ------------------------------------------------------------------------ ParaDiag


def _heat(n_x: int, n_t: int, kind: str) -> Tuple[List[Any], List[Any], np.ndarray]:
    """Backward Euler for u' = A u, A the 1-D Laplacian: (I/dt − A) u_n − u_{n−1}/dt = f_n."""
    dt = 0.01
    h = 1.0 / (n_x + 1)
    main = -2.0 * np.ones(n_x) / h ** 2
    off = np.ones(n_x - 1) / h ** 2
    A = np.diag(main) + np.diag(off, 1) + np.diag(off, -1)
    eye = np.eye(n_x)
    c0 = np.zeros(n_t)
    c0[0], c0[1] = 1.0 / dt, -1.0 / dt
    c1 = np.zeros(n_t)
    c1[0] = 1.0
    mats: List[Any] = [eye, -A]
    if kind == "sparse":
        import scipy.sparse as sp

        mats = [sp.csc_matrix(m) for m in mats]
    f = np.sin(np.pi * np.outer(np.arange(1, n_t + 1) * dt, np.arange(1, n_x + 1) * h))
    return [c0, c1], mats, f


@quantity(ITERATIVE, "ParaDiag solves stop at rtol = 1e-10; P_α⁻¹ itself round-off only")
def paradiag() -> Dict[str, Any]:
    import lambdacirc as lc

    pd = lc.paradiag
    out: Dict[str, Any] = {}
    for kind in ("dense", "sparse"):
        cols, mats, f = _heat(16, 32, kind)
        K = pd.AllAtOnce(cols, mats)
        out[f"{kind}/K_matvec"] = K.matvec(f.ravel())
        out[f"{kind}/K_matmul"] = K @ f
        for alpha in (1e-4, 1e-2, -1e-3):
            P = pd.Preconditioner(cols, mats, alpha)
            out[f"{kind}/alpha={alpha}/shifts"] = P.shifts
            out[f"{kind}/alpha={alpha}/P_solve"] = P.solve(f)
            out[f"{kind}/alpha={alpha}/P_solve_complex"] = P.solve(f * (1 + 0.5j))
        for method, adaptive in (("gmres", False), ("stationary", False), ("stationary", True)):
            res = _call(pd.solve, cols, mats, f, alpha=1e-3, method=method,
                        adaptive=adaptive, rtol=1e-10)
            fields = {"error": res} if isinstance(res, str) else _solve_result(res)
            for k, v in fields.items():
                out[f"{kind}/solve/{method}/adaptive={adaptive}/{k}"] = v
    # the diagonal path: every A_j diagonal (a 1-D array of its diagonal)
    n_x, n_t = 20, 16
    cols, _, f = _heat(n_x, n_t, "dense")
    lam = -np.linspace(1.0, 50.0, n_x)
    mats = [np.ones(n_x), -lam]
    try:
        P = pd.Preconditioner(cols, mats, 1e-3)
        out["diagonal/P_solve"] = P.solve(f)
    except Exception as exc:  # the diagonal form may not be accepted as 1-D arrays
        out["diagonal/P_solve"] = _error(exc)
    t = lc._core._ParadiagTime(n_t, 1e-3)
    r = _crandn(_rng(30), n_t, n_x)
    out["time/to_modes"] = t.to_modes(r)
    out["time/from_modes"] = t.from_modes(r)
    out["time/shifts"] = t.shifts(np.array(cols))
    out["time/condition"] = t.condition
    return out


# ------------------------------------------------------------------------ figures


def _flatten(prefix: str, v: Any, out: Dict[str, Any]) -> None:
    """Nested dicts and lists of scalars as one key per leaf (lists of numbers as arrays)."""
    if isinstance(v, dict):
        for k, w in v.items():
            _flatten(f"{prefix}/{k}", w, out)
    elif isinstance(v, (list, tuple)) and v and not all(
            isinstance(w, (int, float, complex, np.number)) and not isinstance(w, bool)
            for w in v):
        for i, w in enumerate(v):
            _flatten(f"{prefix}/{i}", w, out)
    else:
        out[prefix] = v


@quantity(DYNAMICS, "the paper's trajectories over up to a few hundred steps")
def figures() -> Dict[str, Any]:
    from lambdacirc import figures as fig

    out: Dict[str, Any] = {}
    for case, row, extras in fig.compute():
        name = case["name"]
        _flatten(f"{name}/row", row, out)
        for k, v in extras.items():
            _flatten(f"{name}/{k}", v, out)
    return out


@quantity(ROUNDOFF, "phase map: the sweep rows on a grid; labels must be equal")
def phase_map() -> Dict[str, Any]:
    from lambdacirc import phase_map as pm

    out: Dict[str, Any] = {}
    for preset in ("darboux", "centroid_gathering"):
        d = pm.compute(preset, 7, 0.1, -1.5, 1.5, -1.5, 1.5, (11, 9))
        _flatten(preset, d, out)
    return out


# ------------------------------------------------------------------------ dump / compare
