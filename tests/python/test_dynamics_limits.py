"""For the dynamics and presets: sizes that cannot be allocated raise MemoryError (never
an abort or a PanicException), ties at scale, stationary modes sharing the dominant set with
moving ones, the paper's figure cases, and messages that name the problem. (The GIL
released during long analyses is in test_threads.py, pickling in test_pickle.py.)

Every case that could abort the interpreter (an unchecked allocation) runs in a subprocess,
so that an abort fails its test instead of killing the suite.
"""

import json
import math
import subprocess
import sys
import textwrap

import mpmath
import numpy as np
import pytest

import lambdacirc as lc
from reference import ld_eigenvalues, mp_eigenvalues

EPS = np.finfo(float).eps
# The tie tolerance's constant (lambdacirc::dynamics::TIE_C): ties within
# TIE_C·ε·max(1, log₂N)·max|μ|.
TIE_C = 4.0


def run_isolated(code):
    """Run `code` (which binds the expression to test as `f`) in a fresh interpreter; return
    (exception type name, message) of what calling f() raised, or ("ok", repr)."""
    prog = textwrap.dedent(
        """
        import json, math, sys
        import numpy as np
        import lambdacirc as lc
        {code}
        try:
            r = f()
            out = ["ok", repr(type(r))]
        except BaseException as e:
            out = [type(e).__name__, str(e)]
        print(json.dumps(out))
        """
    ).format(code=textwrap.dedent(code))
    res = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, f"the interpreter died (exit {res.returncode}): {res.stderr[-2000:]}"
    return tuple(json.loads(res.stdout.strip().splitlines()[-1]))


# ---------------------------------------------------------------------------------------------
# sizes and counts


TiB16 = "17592186044416 bytes (16.0 TiB)"


@pytest.mark.parametrize(
    "call",
    [
        "lc.presets.darboux(2**40)",
        "lc.presets.centroid_gathering(2**40, 0.1)",
        "lc.presets.centroid_gathering_weights(2**40, 0.1, 0.2, 0.3)",
        "lc.presets.cyclic_pursuit(2**40)",
    ],
)
def test_presets_of_huge_n_raise_memory_error(call):
    # 2^40 complex entries are 16 TiB: an unchecked allocation aborts ("memory allocation
    # failed").
    kind, msg = run_isolated(f"f = lambda: {call}")
    assert kind == "MemoryError", msg
    assert msg.startswith(f"the first row needs {TiB16}, more than can be allocated"), msg


@pytest.mark.parametrize("kind", ["darboux", "centroid_gathering", "cyclic_pursuit"])
def test_closed_forms_of_huge_n_raise_memory_error(kind):
    got, msg = run_isolated(f"f = lambda: lc.presets.eigenvalues_closed_form({kind!r}, 2**40)")
    assert got == "MemoryError", msg
    assert msg.startswith(f"the spectrum needs {TiB16}"), msg


def test_trajectory_of_a_billion_steps_raises_memory_error():
    # (10^9 + 1)·7 complex values = 112 GB: an unchecked allocation aborts.
    got, msg = run_isolated(
        """
        op = lc.presets.darboux(7, 1)
        f = lambda: lc.trajectory(op, np.ones(7), steps=10**9)
        """
    )
    assert got == "MemoryError", msg
    nbytes = (10**9 + 1) * 7 * 16
    assert msg.startswith(f"the trajectory needs {nbytes} bytes (104.3 GiB)"), msg
    assert "lc.evolve(op, p0, t)" in msg, msg


@pytest.mark.parametrize("steps", ["2**62", "2**63 - 1", "2**64", "10**30"])
def test_trajectory_with_overflowing_size_raises_memory_error(steps):
    # (s+1)·B·N overflowed a usize: PanicException ("range end index 16 out of range").
    got, msg = run_isolated(
        f"""
        op = lc.presets.darboux(8)
        f = lambda: lc.trajectory(op, np.ones(8), steps={steps})
        """
    )
    assert got == "MemoryError", msg
    # Beyond 64 bits the count itself is named ("steps = … needs a trajectory larger …").
    assert "needs" in msg and "trajectory" in msg and "lc.evolve(op, p0, t)" in msg, msg


def test_batched_trajectory_with_overflowing_size_raises_memory_error():
    got, msg = run_isolated(
        """
        op = lc.presets.darboux(8)
        f = lambda: lc.trajectory(op, np.ones((3, 8)), steps=2**61)
        """
    )
    assert got == "MemoryError", msg
    assert msg.startswith(f"the trajectory needs {(2**61 + 1) * 3 * 8 * 16} bytes"), msg


def test_trajectory_at_ten_million_times_raises_memory_error():
    # 10^7 times × N = 4096 = 655 GB.
    got, msg = run_isolated(
        """
        op = lc.presets.darboux(4096)
        f = lambda: lc.trajectory(op, np.ones(4096), times=range(10**7))
        """
    )
    assert got == "MemoryError", msg
    assert msg.startswith(f"the trajectory needs {10**7 * 4096 * 16} bytes"), msg


def test_beacon_trajectory_of_a_long_path_raises_memory_error():
    # (10^5 + 1) configurations of N = 2^20: 1.7 TB.
    got, msg = run_isolated(
        """
        n = 2**20
        op = lc.presets.darboux(n)
        f = lambda: lc.beacon_trajectory(op, np.ones(n), np.zeros(10**5))
        """
    )
    assert got == "MemoryError", msg
    assert msg.startswith(f"the beacon trajectory needs {(10**5 + 1) * 2**20 * 16} bytes"), msg


def test_planar_trajectory_of_a_billion_steps_raises_memory_error():
    got, msg = run_isolated(
        """
        s = lc.PlanarSystem(lc.presets.darboux(7), lc.presets.centroid_gathering(7, 0.3))
        f = lambda: s.trajectory(np.ones(7), steps=10**9)
        """
    )
    assert got == "MemoryError", msg
    assert msg.startswith(f"the planar trajectory needs {(10**9 + 1) * 7 * 16} bytes"), msg
    assert "PlanarSystem.evolve(p0, t)" in msg, msg


def test_trajectory_iter_streams_any_number_of_steps():
    # The streaming alternative the MemoryError names: O(N) memory for 2^62 steps.
    op = lc.presets.darboux(8)
    p0 = np.arange(8) + 1j
    it = lc.trajectory_iter(op, p0, 2**62)
    first = [next(it) for _ in range(4)]
    np.testing.assert_allclose(np.array(first), lc.trajectory(op, p0, steps=3), rtol=0, atol=1e-13)
    assert len(list(lc.trajectory_iter(op, p0, 2))) == 3
    got = list(lc.trajectory_iter(op, p0, 3, time="continuous", dt=0.5))
    np.testing.assert_allclose(got[3], lc.evolve(op, p0, 1.5, time="continuous"), rtol=0, atol=1e-13)
    for bad, exc in [(-1, ValueError), (1.5, TypeError), (2**64, ValueError)]:
        with pytest.raises(exc, match="steps"):
            lc.trajectory_iter(op, p0, bad)
    # Overflow ends the iterator with an error naming the trajectory.
    it = lc.trajectory_iter(lc.presets.darboux(8, 1e300), 1e10 * np.arange(1, 9), 10)
    next(it)
    with pytest.raises(ValueError, match="the trajectory overflows"):
        next(it)
    with pytest.raises(StopIteration):
        next(it)


def test_small_trajectories_still_work():
    op = lc.presets.darboux(7, 1)
    p0 = np.arange(7) + 1j
    tr = lc.trajectory(op, p0, steps=5)
    assert tr.shape == (6, 7)
    np.testing.assert_allclose(tr[5], lc.evolve(op, p0, 5), rtol=0, atol=1e-13)
    tr = lc.trajectory(op, np.stack([p0, 2 * p0]), times=[0, 3])
    assert tr.shape == (2, 2, 7)
    np.testing.assert_allclose(tr[1, 1], lc.evolve(op, 2 * p0, 3), rtol=0, atol=1e-13)
    s = lc.PlanarSystem(op, lc.presets.centroid_gathering(7, 0.3))
    assert s.trajectory(p0, steps=3).shape == (4, 7)


# ---------------------------------------------------------------------------------------------
# ties at scale


@pytest.mark.parametrize("n", [7, 100, 1000, 10**4, 10**5])
def test_darboux_converges_to_the_centroid_at_every_n(n):
    # |μ_1| = cos(π/N) = 1 − 4.9e-10 at N = 1e5 was inside the old fixed 1e-9, which reported
    # modes [0, 1, 99999], "bounded" and no arrival.
    a = lc.asymptotics(lc.presets.darboux(n, 1))
    assert a.dominant_modes == [0]
    assert a.convergence == "converges"
    assert a.formation == "point"
    assert a.arrival is not None
    assert a.arrival.dominant_modes == [1, n - 1]
    # An ellipse; with the generic amplitudes nearly a circle for large N (either label).
    assert a.arrival.formation in ("ellipse", "regular_polygon")
    assert a.arrival.convergence == "converges"
    assert abs(a.arrival.rate - math.cos(math.pi / n)) < 1e-13


def test_darboux_limit_is_the_centroid_at_scale():
    n = 10**5
    p0 = np.random.default_rng(5).standard_normal(n) * (1 + 0.5j)
    a = lc.asymptotics(lc.presets.darboux(n, 1), p0=p0, time="discrete")
    np.testing.assert_allclose(a.limit, np.full(n, p0.mean()), rtol=0, atol=1e-12)


@pytest.mark.parametrize("n", [7, 64, 1000])
def test_tie_tolerance_bounds_the_eigenvalue_error(n):
    # The tie tolerance TIE_C·ε·log₂N·max|μ| must exceed the eigenvalues' actual error,
    # else an exact tie could be split; the worst measured in the Rust docs' sweep was
    # 0.7·ε·log₂N·max|μ|. References: mpmath at 40 digits for N ≤ 64, else the long-double
    # sum of reference.py (error ≲ N·u·Σ_k|m_k||γ|^k, u = 5.4e-20: at most a tenth of the
    # bound checked, at N = 1000 and |λ| = 1e6).
    rng = np.random.default_rng(n)
    ops = [
        lc.presets.darboux(n, -1),
        lc.presets.centroid_gathering(n, 0.1, 1),
        lc.presets.cyclic_pursuit(n, 1, math.pi / n),
        lc.LambdaCirculant(rng.standard_normal(n) + 1j * rng.standard_normal(n), 1),
        lc.LambdaCirculant(rng.standard_normal(n), 1e6),
        lc.LambdaCirculant(rng.standard_normal(n), 0.5 + 0.3j),
    ]
    ls = np.arange(n) if n <= 64 else rng.choice(n, 40, replace=False)
    for op in ops:
        mu = op.eigenvalues()
        if n <= 64:
            ref = mp_eigenvalues(op.first_row, op.lam)[ls]
        else:
            ref = ld_eigenvalues(op.first_row, op.lam, modes=ls)
        err = np.abs(mu[ls] - ref).max()
        bound = TIE_C * EPS * max(1.0, math.log2(n)) * np.abs(mu).max()
        assert err <= bound / 2, (op, err / bound)


README_CASES = [
    # (preset, λ, dominant modes, formation, arrival modes, arrival formation)
    ("darboux", 1, [0], "point", [1, 6], "ellipse"),
    ("darboux", 0.1, [0], "collinear", None, None),
    ("darboux", -1, [0, 1], "ellipse", None, None),
    ("darboux", 1j, [0], "regular_polygon", None, None),
    ("darboux", -1j, [0], "regular_polygon", None, None),
    ("darboux", np.exp(1j * np.pi / 4) / 2, [0], "spiral", None, None),
    ("darboux", np.exp(5j * np.pi / 4) / 2, [0], "spiral", None, None),
    ("centroid", 1, [0], "point", [1, 2, 3, 4, 5, 6], "irregular"),
    ("centroid", 0.5, [0], "collinear", None, None),
    ("centroid", -1, [0, 1], "ellipse", None, None),
    ("centroid", 1j, [0], "regular_polygon", None, None),
    ("centroid", -1j, [0], "regular_polygon", None, None),
    ("centroid", np.exp(1j * np.pi / 4) / 2, [0], "spiral", None, None),
    ("centroid", np.exp(5j * np.pi / 4) / 2, [0], "spiral", None, None),
]


@pytest.mark.parametrize("case", README_CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_the_papers_figure_cases_keep_their_predictions(case):
    # The README table (N = 7, seed 0, as `lambdacirc figures`).
    kind, lam, modes, formation, arr_modes, arr_formation = case
    op = lc.presets.darboux(7, lam) if kind == "darboux" else lc.presets.centroid_gathering(7, 0.1, lam)
    rng = np.random.default_rng(0)
    x = rng.standard_normal(7)
    p0 = x + 1j * rng.standard_normal(7)
    a = lc.asymptotics(op, p0=p0, time="discrete")
    assert a.dominant_modes == modes
    assert a.formation == formation
    if arr_modes is None:
        assert a.arrival is None
    else:
        assert a.arrival.dominant_modes == arr_modes
        assert a.arrival.formation == arr_formation


@pytest.mark.parametrize("n", [5, 7, 12])
def test_critical_pursuit_reports_the_rotation_about_the_centroid(n):
    # θ = π/N: μ_0 = 0 and μ_1 = −2i·sin(π/N) share Re μ = 0; the old report said rotation = 0.
    theta = math.pi / n
    op = lc.presets.cyclic_pursuit(n, 1, rotation=theta)
    p0 = np.random.default_rng(n).standard_normal(n) + 1j * np.random.default_rng(n + 1).standard_normal(n)
    a = lc.asymptotics(op, p0=p0, time="continuous")
    w = -2 * math.sin(theta)
    assert a.dominant_modes == [0, 1]
    assert a.convergence == "bounded"
    assert abs(a.rotation - w) < 1e-14
    np.testing.assert_allclose(a.limit, np.full(n, p0.mean()), rtol=0, atol=1e-14)
    arr = a.arrival
    assert arr.dominant_modes == [1] and arr.formation == "regular_polygon"
    assert arr.convergence == "bounded"
    assert abs(arr.rotation - w) < 1e-14 and abs(arr.rate) < 1e-14
    # Simulated: at T = 200 the other modes are down by e^{−gap·T} ≤ 3e-23 (gap ≥ 0.26 for
    # N ≤ 12), so P(T + 1) − c = e^{iw}(P(T) − c) to evolve's 1e-10.
    tr = lc.trajectory(op, p0, times=[200.0, 201.0], time="continuous")
    c = p0.mean()
    d0, d1 = tr[0] - c, tr[1] - c
    np.testing.assert_allclose(d1, np.exp(1j * w) * d0, rtol=0, atol=1e-10 * np.abs(d0).max())
    assert np.abs(d0).max() > 0.1 * np.abs(p0 - c).max() / n  # the polygon did not collapse


# ---------------------------------------------------------------------------------------------
# messages


def test_beacon_overflow_names_the_step():
    op = lc.presets.darboux(7, 1e300)
    with pytest.raises(ValueError, match=r"^the beacon trajectory overflows double precision at step 1: "):
        lc.beacon_trajectory(op, 1e10 * np.arange(1, 8), np.zeros(5))


@pytest.mark.parametrize("rtol", [-1.0, float("nan"), float("inf"), -0.5])
def test_classify_rejects_bad_rtol(rtol):
    with pytest.raises(ValueError, match=r"^rtol must be finite and ≥ 0, got"):
        lc.classify(np.exp(2j * np.pi * np.arange(6) / 6), rtol=rtol)


SHAPES = [
    (np.exp(2j * np.pi * np.arange(6) / 6), "regular_polygon"),
    (np.cos(0.9 * np.arange(7)) + 0.3j * np.sin(0.9 * np.arange(7)), "ellipse"),
    (0.8 ** np.arange(7) * np.exp(0.7j * np.arange(7)), "spiral"),
    (np.arange(6) * (1 + 0.5j), "collinear"),
    (np.full(5, 0.25 - 0.5j), "point"),
    (np.array([1, 3j, -2 + 0.5j, -1j, 2 + 2j]), "irregular"),
]


@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: s[1])
@pytest.mark.parametrize("scale", [1.0, 1e300, 1e-300, 1e-305, 2.0**1000, 2.0**-1000])
def test_classify_is_scale_invariant(shape, scale):
    q, want = shape
    assert lc.classify(q * scale)[0] == want


@pytest.mark.parametrize("scale", [1.5e308, 1e308, 1e-320, 2e-323])
def test_classify_at_the_ends_of_the_range(scale):
    # (±s, ±s) corners: an unscaled |z| overflows at 1.5e308 and the answer would be "point".
    sq = np.array([1 + 1j, -1 + 1j, -1 - 1j, 1 - 1j]) * scale
    assert lc.classify(sq)[0] == "regular_polygon"
    assert lc.classify(np.array([0, 1, 2, 3]) * (1 + 1j) * (scale / 4))[0] == "collinear"


@pytest.mark.parametrize(
    "preset, kw",
    [
        ("darboux", dict(lam=float("nan"))),
        ("darboux", dict(lam=complex(0, float("inf")))),
        ("centroid_gathering", dict(lam=float("nan"), alpha=0.1)),
        ("centroid_gathering", dict(alpha=float("nan"))),
        ("cyclic_pursuit", dict(rotation=float("nan"))),
        ("cyclic_pursuit", dict(lam=float("inf"))),
    ],
)
def test_closed_forms_raise_what_the_presets_raise(preset, kw):
    with pytest.raises(ValueError) as want:
        getattr(lc.presets, preset)(5, **kw)
    with pytest.raises(ValueError) as got:
        lc.presets.eigenvalues_closed_form(preset, 5, **kw)
    assert str(got.value) == str(want.value)
    assert "holds a non-finite value" in str(got.value)


def test_closed_forms_need_two_agents_as_the_presets_do():
    for kind in ["darboux", "centroid_gathering", "cyclic_pursuit"]:
        with pytest.raises(ValueError) as want:
            getattr(lc.presets, kind)(1, **({"alpha": 0.1} if kind == "centroid_gathering" else {}))
        with pytest.raises(ValueError) as got:
            lc.presets.eigenvalues_closed_form(kind, 1)
        assert str(got.value) == str(want.value)


def test_asymptotics_repr_is_python_style():
    a = lc.asymptotics(lc.presets.darboux(7, 1))
    r = repr(a)
    assert "Some(" not in r and '"' not in r, r
    assert r.startswith("Asymptotics(time='discrete', dominant_modes=[0], rate=1.0, rotation=0.0, gap=")
    assert f"gap={a.gap!r}" in r
    assert "convergence='converges', formation='point', arrival=Asymptotics(time='discrete'" in r
    assert repr(lc.asymptotics(lc.presets.darboux(7, 0.1))).endswith("arrival=None)")
