"""Pickling of ``LambdaCirculant``, of its scipy LinearOperator and of the dynamics results.

``op.aslinearoperator()`` is a ``lambdacirc._linop.LinearOperatorAdapter``: it pickles by
reference to the operator, which pickles as its first row and λ, bit for bit (a −0.0
imaginary part of λ changes arg λ from π to −π, hence γ and every product). ``Asymptotics``
and ``PlanarSystem`` pickle field by field. Results can leave a worker process.

References: the original object (bit for bit: the bytes of λ and γ, the first row, products
and eigenvalues); the LinearOperator's products also against ``reference.dense`` to the
products' ``PROD_TOL`` = 1e-13, GMRES with it against numpy's solve to 1e-11.
"""

import cmath
import concurrent.futures
import math
import operator
import pickle
import struct
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np
import pytest

import lambdacirc as lc
from cases import rng_for
from reference import PROD_TOL, crandn, dense, relerr

spla = pytest.importorskip("scipy.sparse.linalg")
LC = lc.LambdaCirculant


def bits(z):
    z = complex(z)
    return struct.pack("<dd", z.real, z.imag)


# ---------------------------------------------------------------------------------------
# LambdaCirculant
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


LAMS = [
    complex(-1.0, -0.0),
    complex(-1.0, 0.0),
    complex(-2.5, -0.0),
    complex(0.0, -0.0),
    complex(-0.0, 0.0),
    5e-324,
    -1e308,
    cmath.exp(0.7j),
]


@pytest.mark.parametrize("protocol", range(2, pickle.HIGHEST_PROTOCOL + 1))
@pytest.mark.parametrize("lam", LAMS, ids=repr)
def test_operator_pickle_is_bit_exact(lam, protocol):
    m = np.array([1.0, -0.0, complex(0.0, -0.0), 2.5 - 1j, 1e-310])
    op = LC(m, lam=lam)
    assert bits(op.lam) == bits(lam)  # the constructor keeps the signs of zeros
    op2 = pickle.loads(pickle.dumps(op, protocol=protocol))
    assert bits(op2.lam) == bits(op.lam)
    assert bits(op2.gamma) == bits(op.gamma)
    assert op2.first_row.view(np.uint64).tolist() == op.first_row.view(np.uint64).tolist()
    np.testing.assert_array_equal(op2.eigenvalues(), op.eigenvalues())
    x = np.arange(5) + 1j
    np.testing.assert_array_equal(op2 @ x, op @ x)


def test_negative_zero_matters():
    # Why the bits matter: λ = −1 − 0j has arg −π, so γ is the conjugate of the γ of −1 + 0j.
    a, b = LC([1.0, 2.0, 3.0], complex(-1, -0.0)), LC([1.0, 2.0, 3.0], complex(-1, 0.0))
    assert a.gamma == b.gamma.conjugate() and a.gamma.imag < 0 < b.gamma.imag
    assert math.copysign(1, pickle.loads(pickle.dumps(a)).lam.imag) == -1


# ---------------------------------------------------------------------------------------
# its scipy LinearOperator
# ---------------------------------------------------------------------------------------


FORMS = {
    "N": lambda lo: lo,
    "H": lambda lo: lo.H,
    "T": lambda lo: lo.T,
    "conj": lambda lo: lo.T.H,
}
DENSE_FORMS = {"N": lambda a: a, "H": lambda a: a.conj().T, "T": lambda a: a.T, "conj": lambda a: a.conj()}


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("lam", [1.0, complex(-1, -0.0), 0.0, 1e8, 0.5j], ids=["1", "-1-0j", "0", "1e8", "0.5j"])
def test_linear_operator_round_trip(lam, form):
    rng = np.random.default_rng(3)
    m = rng.standard_normal(17) + 1j * rng.standard_normal(17)
    lo = FORMS[form](LC(m, lam=lam).aslinearoperator())
    assert isinstance(lo, spla.LinearOperator)
    assert type(lo).__name__ == "LinearOperatorAdapter" and lo.form == form
    lo2 = pickle.loads(pickle.dumps(lo))
    assert type(lo2) is type(lo) and lo2.shape == (17, 17) and lo2.dtype == np.complex128
    assert bits(lo2.op.lam) == bits(lam)
    a = DENSE_FORMS[form](dense(m, lam))
    x = rng.standard_normal(17) + 1j * rng.standard_normal(17)
    xs = rng.standard_normal((17, 3)) + 1j * rng.standard_normal((17, 3))
    for got in (lo, lo2):
        assert relerr(got.matvec(x), a @ x) <= PROD_TOL
        assert got.matvec(x[:, None]).shape == (17, 1)
        assert relerr(got.rmatvec(x), a.conj().T @ x) <= PROD_TOL
        assert relerr(got.matmat(xs), a @ xs) <= PROD_TOL
        assert relerr(got.rmatmat(xs), a.conj().T @ xs) <= PROD_TOL
        assert relerr(got @ xs, a @ xs) <= PROD_TOL
        assert relerr(got.H @ x, a.conj().T @ x) <= PROD_TOL
        assert relerr(got.T @ x, a.T @ x) <= PROD_TOL
    np.testing.assert_array_equal(lo2 @ xs, lo @ xs)


def test_gmres_with_the_unpickled_operator():
    # κ ≤ 3 (|m_0| = 2, the other row entries sum to ≤ 1/2): GMRES converges to 1e-13 in a
    # few dozen steps; forward error ≤ κ·1e-13 plus rounding.
    n = 100
    rng = np.random.default_rng(4)
    m = (rng.standard_normal(n) + 1j * rng.standard_normal(n)) / (4 * n)
    m[0] = 2.0
    lo = pickle.loads(pickle.dumps(LC(m, lam=-1j).aslinearoperator()))
    b = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    x, info = spla.gmres(lo, b, rtol=1e-13, atol=0.0, restart=n, maxiter=2)
    assert info == 0
    assert relerr(x, np.linalg.solve(dense(m, -1j), b)) <= 1e-11


# ---------------------------------------------------------------------------------------
# worker processes
# ---------------------------------------------------------------------------------------


def test_process_pool_round_trip():
    # Operators and LinearOperators go to a worker (a fresh interpreter: "spawn") and come
    # back; the products computed there are those of this process, bit for bit.
    rng = np.random.default_rng(5)
    op = LC(rng.standard_normal(64) + 1j * rng.standard_normal(64), lam=complex(-1, -0.0))
    lo = op.aslinearoperator()
    x = rng.standard_normal(64) + 1j * rng.standard_normal(64)
    with ProcessPoolExecutor(1, mp_context=get_context("spawn")) as ex:
        y_op = ex.submit(operator.matmul, op, x).result()
        y_lo = ex.submit(operator.matmul, lo, x).result()
        back_h = ex.submit(operator.attrgetter("H"), lo).result()
        back_op = ex.submit(operator.pos, op).result()
    np.testing.assert_array_equal(y_op, op @ x)
    np.testing.assert_array_equal(y_lo, lo @ x)
    np.testing.assert_array_equal(back_h @ x, lo.H @ x)
    assert bits(back_op.lam) == bits(op.lam)
    np.testing.assert_array_equal(back_op @ x, op @ x)


# ---------------------------------------------------------------------------------------
# dynamics results: Asymptotics and PlanarSystem
# ---------------------------------------------------------------------------------------


def _asymptotics_cases():
    rng = np.random.default_rng(3)
    p0 = rng.standard_normal(7) + 1j * rng.standard_normal(7)
    return [
        lc.asymptotics(lc.presets.darboux(7, 1), p0=p0, time="discrete"),  # with an arrival
        lc.asymptotics(lc.presets.darboux(7, -1)),
        lc.asymptotics(lc.presets.cyclic_pursuit(7, 1, math.pi / 7), p0=p0, time="continuous"),
        lc.asymptotics(lc.presets.cyclic_pursuit(7, 1, 0.6), time="continuous"),
    ]


def _same(a, b):
    assert a == b
    for name in ["time", "dominant_modes", "rate", "rotation", "next_modes", "gap", "convergence",
                 "formation", "fit"]:
        assert getattr(a, name) == getattr(b, name), name
    np.testing.assert_array_equal(a.configuration, b.configuration)
    np.testing.assert_array_equal(a.dominant_eigenvalues, b.dominant_eigenvalues)
    assert (a.limit is None) == (b.limit is None)
    if a.limit is not None:
        np.testing.assert_array_equal(a.limit, b.limit)
    assert (a.arrival is None) == (b.arrival is None)
    if a.arrival is not None:
        _same(a.arrival, b.arrival)


@pytest.mark.parametrize("protocol", range(2, pickle.HIGHEST_PROTOCOL + 1))
def test_asymptotics_pickle_roundtrip(protocol):
    for a in _asymptotics_cases():
        _same(pickle.loads(pickle.dumps(a, protocol=protocol)), a)


def test_asymptotics_equality():
    # Objects computed independently by the same calls are equal (not the same object);
    # different cases are unequal, and so are objects that differ in a single field.
    first, second = _asymptotics_cases(), _asymptotics_cases()
    for i, a in enumerate(first):
        for j, b in enumerate(second):
            assert a is not b
            assert (a == b) == (i == j) and (a != b) == (i != j), (i, j)
    a = first[0]
    assert (a == 3) is False
    # Scaling p0 by 2 leaves every label, number and the normalised configuration as they are
    # but doubles the limit: unequal.
    rng = np.random.default_rng(3)
    p0 = rng.standard_normal(7) + 1j * rng.standard_normal(7)  # the p0 of the first case
    rebuild, (state,) = a.__reduce__()
    (head, tail) = state
    b = lc.asymptotics(lc.presets.darboux(7, 1), p0=2 * p0)
    assert b.formation == a.formation and b.rate == a.rate and b.limit is not None
    np.testing.assert_allclose(b.limit, 2 * a.limit, rtol=1e-14)
    assert a != b
    # One field changed by one ulp in the pickled state: unequal; unchanged: equal.
    assert rebuild(state) == a and rebuild(state) is not a
    bumped = (head[:3] + (np.nextafter(head[3], 2.0),) + head[4:], tail)
    assert rebuild(bumped) != a
    moved = (head, (tail[0], tail[1], [z * 2 for z in tail[2]], tail[3]))
    assert rebuild(moved) != a


def test_planar_pickle_roundtrip():
    s = lc.PlanarSystem(lc.presets.darboux(6), lc.presets.centroid_gathering(6, 0.3))
    t = pickle.loads(pickle.dumps(s))
    assert isinstance(t, lc.PlanarSystem)
    p0 = np.arange(6) + 0.5j * np.arange(6) ** 2
    np.testing.assert_array_equal(t.evolve(p0, 9), s.evolve(p0, 9))
    assert t.asymptotics(p0)["formation"] == s.asymptotics(p0)["formation"]


def test_results_cross_process_boundaries():
    rng = np.random.default_rng(4)
    p0 = rng.standard_normal(7) + 1j * rng.standard_normal(7)
    op = lc.presets.darboux(7, 1)
    x, y = lc.presets.darboux(7), lc.presets.centroid_gathering(7, 0.3)
    with concurrent.futures.ProcessPoolExecutor(max_workers=1) as ex:
        a = ex.submit(lc.asymptotics, op, p0=p0, time="discrete").result(timeout=120)
        s = ex.submit(lc.PlanarSystem, x, y).result(timeout=120)
        e = ex.submit(operator.methodcaller("evolve", p0, 5), lc.PlanarSystem(x, y)).result(timeout=120)
    _same(a, lc.asymptotics(op, p0=p0, time="discrete"))
    np.testing.assert_array_equal(s.evolve(p0, 5), e)


def test_every_label_unpickles():
    # The unpickling reads the labels from the core's one list of formations and convergences
    # (Formation::ALL, Convergence::ALL): every label lc.sweep can report round-trips.
    from lambdacirc.sweep import CONVERGENCES, FORMATIONS

    a = _asymptotics_cases()[1]
    rebuild, (state,) = a.__reduce__()
    head, tail = state
    for conv in CONVERGENCES:
        for form in FORMATIONS:
            b = rebuild((head[:7] + (conv, form), tail))
            assert (b.convergence, b.formation) == (conv, form)
    for bad in [(head[:7] + ("nowhere", head[8]), tail), (head[:8] + ("blob",), tail)]:
        with pytest.raises(ValueError, match="not a pickled"):
            rebuild(bad)


# ---------------------------------------------------------------------------------------
# one adapter for every operator of the package
# ---------------------------------------------------------------------------------------


def test_one_adapter_names_its_operator_and_its_dtype():
    """LambdaCirculant, Toeplitz and ParaDiag's K and P_α⁻¹ all give the one adapter class; it
    names the operator it holds (a Toeplitz's is not called a LambdaCirculantOperator), its
    dtype is float64 exactly for a real operator, and it pickles as the same class."""
    import scipy.sparse as sp

    from lambdacirc._linop import LinearOperatorAdapter

    rng = np.random.default_rng(11)
    c, r = rng.standard_normal(6), rng.standard_normal(6)
    r[0] = c[0]
    cols = [np.array([1.0, -1, 0, 0]), np.array([0.5, 0, 0, 0])]
    mats = [sp.identity(3, format="csc") * 2.0, sp.identity(3, format="csc")]
    cases = [
        (LC(c, lam=1.0), True, "LambdaCirculant"),
        (LC(c + 1j * r, lam=1.0), False, "LambdaCirculant"),
        (lc.Toeplitz(c, r), True, "Toeplitz"),
        (lc.Toeplitz(c + 1j * r, r + 1j * c[0].imag), False, "Toeplitz"),
        (lc.paradiag.AllAtOnce(cols, mats), True, "AllAtOnce"),
        (lc.paradiag.Preconditioner(cols, mats, 0.1), True, "Preconditioner"),
        (lc.paradiag.Preconditioner(cols, mats, 0.1j), False, "Preconditioner"),
    ]
    for op, real, name in cases:
        lo = op.aslinearoperator()
        assert type(lo) is LinearOperatorAdapter, type(lo)
        assert lo.dtype == (np.float64 if real else np.complex128), (name, lo.dtype)
        assert f"of {name}(" in repr(lo) or f"of <{name} " in repr(lo), repr(lo)
        assert "LambdaCirculantOperator" not in repr(lo)
        back = pickle.loads(pickle.dumps(lo))
        assert type(back) is LinearOperatorAdapter and back.dtype == lo.dtype
        x = rng.standard_normal(lo.shape[1])
        assert np.array_equal(back @ x, lo @ x)
        assert np.array_equal(lo.matmat(np.stack([x, 2 * x], 1))[:, 1], lo @ (2 * x))


def test_adapter_form_and_paradiag_transpose_are_checked():
    """A bad form names the accepted ones; K and P_α⁻¹ have no transpose, which their adapter
    refuses with a ValueError instead of a wrong product."""
    import scipy.sparse as sp

    from lambdacirc._linop import LinearOperatorAdapter

    with pytest.raises(ValueError, match=r"form must be one of 'N', 'T', 'H', 'conj', got 'X'"):
        LinearOperatorAdapter(LC(np.ones(3), lam=1.0), "X")
    k = lc.paradiag.AllAtOnce([np.array([1.0, -1.0])], [sp.identity(2, format="csc")])
    with pytest.raises(ValueError, match="trans must be"):
        k.aslinearoperator().H @ np.ones(4)
