"""the asymptotics signature (p0 before time; the old order is a TypeError), the tuning
thresholds out of the public namespace, and the results the bindings now take from the core
(trajectories of batches, planar trajectories by steps, the centroid-gathering spectrum)."""

import warnings

import numpy as np
import pytest

import lambdacirc as lc
from lambdacirc import _core


def _same(a, b):
    assert a == b
    assert repr(a) == repr(b)


@pytest.fixture
def darboux_case():
    op = lc.presets.darboux(7, 1)
    p0 = np.exp(2j * np.pi * np.arange(7) / 7) + 0.3 * np.arange(7)
    return op, p0


def test_asymptotics_takes_p0_before_time(darboux_case):
    op, p0 = darboux_case
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a = lc.asymptotics(op, p0)
        _same(a, lc.asymptotics(op, p0, "discrete"))
        _same(a, lc.asymptotics(op, p0=p0, time="discrete"))
        _same(lc.asymptotics(op), lc.asymptotics(op, None, "discrete"))
        c = lc.asymptotics(lc.presets.cyclic_pursuit(7, 1, 0.2), p0, "continuous")
        assert c.time == "continuous"
        _same(c, lc.asymptotics(lc.presets.cyclic_pursuit(7, 1, 0.2), p0=p0, time="continuous"))
        t = lc.asymptotics(op, p0, tie_rtol=1e-3)
        assert t.time == "discrete"
    assert "p0=None, time='discrete'" in lc.asymptotics.__text_signature__


def test_time_in_p0s_place_is_a_type_error(darboux_case):
    # p0 comes before time (as in evolve); the old order is an error, not a second form.
    op, p0 = darboux_case
    with pytest.raises(TypeError, match=r"p0 must be an array of positions, got the str 'discrete'"):
        lc.asymptotics(op, "discrete", p0)
    with pytest.raises(TypeError, match=r"asymptotics\(op, time='continuous'\)"):
        lc.asymptotics(op, "continuous")
    with pytest.raises(ValueError, match="time must be"):
        lc.asymptotics(op, p0, "sideways")
    with pytest.raises(TypeError, match="time must be"):
        lc.asymptotics(op, p0, 3)
    with pytest.raises(TypeError, match="op must be"):
        lc.asymptotics(None, p0)


def test_tuning_thresholds_are_not_public():
    for name in ("DIRECT_MAX", "DIRECT_CONVOLUTION_MAX", "KAPPA_DIAGONAL", "KAPPA_MODAL"):
        assert not hasattr(_core, name)
        assert not hasattr(lc, name)
    assert set(_core._thresholds()) == {
        "DIRECT_MAX",
        "DIRECT_CONVOLUTION_MAX",
        "KAPPA_DIAGONAL",
        "KAPPA_MODAL",
    }


def test_batch_trajectory_rows_are_each_rows_trajectory():
    op = lc.LambdaCirculant([0.5, 0.25, 0.1, 0.15], lam=0.8 + 0.1j)
    rng = np.random.default_rng(3)
    p = rng.standard_normal((3, 4)) + 1j * rng.standard_normal((3, 4))
    for kw in ({}, {"time": "continuous", "dt": 0.3}):
        tr = lc.trajectory(op, p, steps=5, **kw)
        assert tr.shape == (6, 3, 4)
        for i in range(3):
            assert np.array_equal(tr[:, i], lc.trajectory(op, p[i], steps=5, **kw))
    times = [0, 2, 5]
    at = lc.trajectory(op, p, times=times)
    assert at.shape == (3, 3, 4)
    for k, t in enumerate(times):
        assert np.array_equal(at[k], lc.evolve(op, p, t))
    assert lc.trajectory(op, np.zeros((0, 4)), steps=3).shape == (4, 0, 4)


def test_planar_trajectory_by_steps_is_at_the_times_k_dt():
    s = lc.PlanarSystem(lc.presets.darboux(5), lc.presets.centroid_gathering(5, 0.3))
    p0 = np.arange(5) + 1j * np.arange(5) ** 2
    assert np.array_equal(s.trajectory(p0, steps=4), s.trajectory(p0, times=[0, 1, 2, 3, 4]))
    got = s.trajectory(p0, steps=3, time="continuous", dt=0.5)
    assert np.array_equal(got, s.trajectory(p0, times=[0, 0.5, 1.0, 1.5], time="continuous"))
    with pytest.raises(MemoryError, match="the planar trajectory needs .*PlanarSystem.evolve"):
        s.trajectory(p0, steps=2**64 - 1)
    with pytest.raises(ValueError, match="exactly one"):
        s.trajectory(p0)


def test_centroid_gathering_closed_form_spectrum():
    for n, alpha, lam in [(7, 0.1, 1.0), (12, -0.4, 0.5 + 0.5j)]:
        got = lc.presets.eigenvalues_closed_form("centroid_gathering", n, lam=lam, alpha=alpha)
        mu = lc.presets.centroid_gathering(n, alpha, lam).eigenvalues()
        assert np.max(np.abs(got - mu)) <= 1e-13 * max(1.0, np.max(np.abs(mu)))
    with pytest.raises(ValueError, match="n ≥ 2"):
        lc.presets.eigenvalues_closed_form("centroid_gathering", 1, alpha=0.5)
