"""Dynamics from Python: against dense matrix powers, scipy.linalg.expm, closed forms, and
closed forms of the presets' eigenvalues. Tolerance for evolution: 1e-10 relative (the
evolution contract); the dense references are accurate to ~1e-13 for these sizes and times."""

import numpy as np
import pytest
import scipy.linalg

import lambdacirc as lc
from mpmath import mp
from reference import relerr as rel

LAMS = [1, 0.1, -1, 1j, -1j, np.exp(1j * np.pi / 4) / 2, np.exp(1j * (np.pi / 4 + np.pi)) / 2, 0, 1e-9, 1e6]


@pytest.fixture
def p0():
    rng = np.random.default_rng(3)
    return rng.standard_normal(7) + 1j * rng.standard_normal(7)


def _mp_power_apply(dense, p0, t):
    """Φ^t p0 by repeated squaring in mpmath at 40 digits (an exponent range without
    overflow), for the cases whose float64 matrix power over/underflows on the way."""
    with mp.workdps(40):
        a = mp.matrix([[mp.mpc(z.real, z.imag) for z in row] for row in dense])
        v = mp.matrix([mp.mpc(z.real, z.imag) for z in p0])
        return a**t * v


@pytest.mark.parametrize("lam", LAMS)
@pytest.mark.parametrize("t", [1, 5, 64, 300])
def test_discrete_matches_matrix_power(lam, t, p0):
    for op in (lc.presets.darboux(7, lam), lc.presets.centroid_gathering(7, 0.1, lam)):
        dense = op.to_dense()
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):
            want = np.linalg.matrix_power(dense, t) @ p0
            size = np.linalg.norm(want)
        if 1e-250 < size < 1e250:
            assert rel(lc.evolve(op, p0, t), want) <= 1e-10
            continue
        # numpy's power over/underflows: the exact value decides. Beyond the double range
        # evolve must say so; within it, it must give the value.
        exact = _mp_power_apply(dense, p0, t)
        norm = mp.norm(exact)
        if norm > mp.mpf("1e300"):
            with pytest.raises((ValueError, OverflowError), match="overflow"):
                lc.evolve(op, p0, t)
        else:
            # compared at 2^−e times their size (exact scaling), as ‖·‖² would overflow
            scale = 2.0 ** -int(mp.floor(mp.log(norm, 2)))
            want = np.array([complex(z * scale) for z in exact])
            assert rel(lc.evolve(op, p0, t) * scale, want) <= 1e-10


@pytest.mark.parametrize("lam", LAMS)
@pytest.mark.parametrize("t", [0.1, 1.0, 4.0])
def test_continuous_matches_expm(lam, t, p0):
    op = lc.presets.cyclic_pursuit(7, lam, rotation=0.3)
    want = scipy.linalg.expm(t * op.to_dense()) @ p0
    if not (1e-250 < np.linalg.norm(want) < 1e250):
        pytest.skip("not representable")
    assert rel(lc.evolve(op, p0, t, time="continuous"), want) <= 1e-10


def test_batched_evolve_and_trajectory(p0):
    op = lc.presets.darboux(7, 1j)
    batch = np.stack([p0, 2 * p0, p0.conj()])
    out = lc.evolve(op, batch, 17)
    for i in range(3):
        assert np.allclose(out[i], lc.evolve(op, batch[i], 17), rtol=0, atol=1e-14)
    tr = lc.trajectory(op, batch, steps=10)
    assert tr.shape == (11, 3, 7)
    assert np.allclose(tr[10, 1], lc.evolve(op, batch[1], 10), atol=1e-13)
    ts = lc.trajectory(op, p0, times=[0, 3, 1000])
    assert ts.shape == (3, 7)
    assert np.allclose(ts[2], lc.evolve(op, p0, 1000), atol=1e-13)


def test_modes_round_trip(p0):
    op = lc.LambdaCirculant(np.arange(7) + 1j, lam=0.3 - 0.2j)
    pt = lc.modes(op, p0)
    assert np.allclose(lc.from_modes(op, pt), p0, atol=1e-13)
    # The paper's definition P̃ = F* D⁻¹ P with the unitary F.
    n = 7
    g = op.gamma
    F = np.exp(-2j * np.pi * np.outer(range(n), range(n)) / n) / np.sqrt(n)
    want = F.conj().T @ (p0 / g ** np.arange(n))
    assert np.allclose(pt, want, atol=1e-13)


@pytest.mark.parametrize("kind,kw", [("darboux", {}), ("centroid_gathering", {"alpha": 0.1}), ("cyclic_pursuit", {"rotation": 0.4})])
@pytest.mark.parametrize("lam", [1, 0.1, -1, 1j, 0.5 * np.exp(1j * np.pi / 4), 3.0])
def test_closed_forms(kind, kw, lam):
    make = {"darboux": lambda: lc.presets.darboux(7, lam),
            "centroid_gathering": lambda: lc.presets.centroid_gathering(7, kw["alpha"], lam),
            "cyclic_pursuit": lambda: lc.presets.cyclic_pursuit(7, lam, kw["rotation"])}[kind]
    op = make()
    closed = lc.presets.eigenvalues_closed_form(kind, 7, lam, **kw)
    assert np.allclose(closed, op.eigenvalues(), rtol=0, atol=1e-14)
    # Each closed-form μ_l is an eigenvalue of the dense matrix with eigenvector z_l^k.
    z = op.gamma * np.exp(-2j * np.pi * np.arange(7) / 7)
    for l in range(7):
        v = z[l] ** np.arange(7)
        assert np.linalg.norm(op.to_dense() @ v - closed[l] * v) <= 1e-13 * np.linalg.norm(v)


def test_paper_cases_formations(p0):
    cases = {1: "point", 0.1: "collinear", -1: "ellipse", 1j: "regular_polygon",
             np.exp(1j * np.pi / 4) / 2: "spiral"}
    for lam, f in cases.items():
        a = lc.asymptotics(lc.presets.darboux(7, lam), p0=p0, time="discrete")
        assert a.formation == f, (lam, a)
    a = lc.asymptotics(lc.presets.darboux(7, -1), p0=p0, time="discrete")
    assert a.dominant_modes == [0, 1]  # the tie the paper misses (erratum E12)
    a = lc.asymptotics(lc.presets.darboux(7, 1), p0=p0, time="discrete")
    assert a.arrival.formation == "ellipse" and a.arrival.dominant_modes == [1, 6]
    assert np.allclose(a.limit, np.full(7, p0.mean()), atol=1e-14)


def test_beacon_embedding(p0):
    op = lc.presets.darboux(7, 0.5)
    b = 1 - 2j
    n = 7
    A = op.to_dense()
    E = np.zeros((n + 1, n + 1), complex)
    E[:n, :n] = A
    E[:n, n] = 1 - A.sum(axis=1)
    E[n, n] = 1
    want = np.linalg.matrix_power(E, 12) @ np.r_[p0, b]
    assert rel(lc.evolve_about_beacon(op, p0, b, 12), want[:n]) <= 1e-12


@pytest.mark.parametrize("bad,exc", [
    (dict(t=1.5), ValueError),
    (dict(t="3"), TypeError),
    (dict(t=None), TypeError),
    (dict(time="sideways"), ValueError),
])
def test_bad_evolve_arguments(bad, exc, p0):
    op = lc.presets.darboux(7, 1)
    kw = dict(t=3, time="discrete") | bad
    with pytest.raises(exc):
        lc.evolve(op, p0, kw["t"], time=kw["time"])


def test_bad_inputs_raise(p0):
    op = lc.presets.darboux(7, 1)
    with pytest.raises(ValueError):
        lc.evolve(op, p0[:5], 3)
    with pytest.raises(ValueError):
        lc.evolve(op, np.r_[p0[:6], np.nan], 3)
    sing = lc.presets.darboux(7, -1)  # μ_4 = (1 + z_4)/2 = 0 since z_4 = −1
    assert np.min(np.abs(sing.eigenvalues())) < 1e-14
    with pytest.raises(ValueError):
        lc.evolve(sing, p0, -2)
    with pytest.raises(ValueError):
        lc.asymptotics(lc.presets.darboux(7, 0), time="discrete")
    with pytest.raises(ValueError):
        lc.trajectory(op, p0)
    with pytest.raises(ValueError):
        lc.trajectory(op, p0, steps=-1)


def test_planar_system(p0):
    x = lc.presets.darboux(7, 1)
    y = lc.presets.centroid_gathering(7, 0.3, 1)
    sys = lc.PlanarSystem(x, y)
    got = sys.evolve(p0, 6)
    want = (np.linalg.matrix_power(x.to_dense(), 6) @ p0.real).real + 1j * (np.linalg.matrix_power(y.to_dense(), 6) @ p0.imag).real
    assert np.allclose(got, want, atol=1e-13)
    assert sys.trajectory(p0, steps=4).shape == (5, 7)
    with pytest.raises(ValueError):
        lc.PlanarSystem(lc.presets.darboux(7, 1j), y)
