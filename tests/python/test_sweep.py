"""lc.sweep: the per-λ asymptotics of a preset, bit for bit, on every path (serial chunks,
threads, processes, a local Dask cluster), its markers and errors, and the phase map and the
command line on top of it.

Every comparison is exact (==, NaN equal to NaN): each λ is computed by the same calls as the
per-λ lc.asymptotics, so any difference is a bug, not rounding."""

import concurrent.futures as cf
import json
import multiprocessing
import re
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import lambdacirc as lc
from lambdacirc import _executor, phase_map

N = 9
# Real, complex, tiny and large λ, the tie cases ±1, and λ = 0 (twice, one of them −0).
LAMS = np.concatenate([
    (np.linspace(-1.5, 1.5, 7)[None, :] + 1j * np.linspace(-1.5, 1.5, 5)[:, None]).ravel(),
    [1, -1, 0, complex(-0.0, 0.0), 1e-6, 40 - 3j, 0.3j],
])
PRESETS = [("darboux", {}), ("centroid_gathering", {"alpha": 0.1}),
           ("cyclic_pursuit", {"rotation": 0.3}), ("cyclic_pursuit", {})]
P0 = np.exp(1j * np.arange(N) * 1.3) + 0.2 * np.arange(N)


def _operator(preset, lam, kw):
    if preset == "darboux":
        return lc.presets.darboux(N, lam)
    if preset == "centroid_gathering":
        return lc.presets.centroid_gathering(N, kw["alpha"], lam)
    return lc.presets.cyclic_pursuit(N, lam, kw.get("rotation", 0.0))


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].dtype == b[k].dtype, k
        assert np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind in "fc"), k


def _check_side(s, i, prefix, a):
    assert s[prefix + "formation"][i] == a.formation
    assert s[prefix + "convergence"][i] == a.convergence
    assert s[prefix + "rate"][i] == a.rate
    assert s[prefix + "rotation"][i] == a.rotation
    gap = s[prefix + "gap"][i]
    assert (np.isnan(gap) and a.gap is None) or gap == a.gap
    modes = s[prefix + "dominant_modes"][i]
    assert tuple(modes[modes >= 0]) == tuple(a.dominant_modes)
    assert (modes[len(a.dominant_modes):] == -1).all()


def _check_undefined(s, i, prefix):
    assert s[prefix + "formation"][i] == "" and s[prefix + "convergence"][i] == ""
    for f in ("rate", "rotation", "gap"):
        assert np.isnan(s[prefix + f][i])
    assert (s[prefix + "dominant_modes"][i] == -1).all()


@pytest.mark.parametrize("preset,kw", PRESETS)
@pytest.mark.parametrize("with_p0", [False, True])
def test_sweep_is_the_per_lambda_asymptotics_bit_for_bit(preset, kw, with_p0):
    p0 = P0 if with_p0 else None
    s = lc.sweep(preset, LAMS, n=N, p0=p0, **kw)
    time = "continuous" if preset == "cyclic_pursuit" else "discrete"
    assert np.array_equal(s["lam"], LAMS)
    for key, v in s.items():
        assert v.shape[0] == len(LAMS), key
    assert s["formation"].dtype.kind == "U" and s["dominant_modes"].dtype == np.int64
    for i, lam in enumerate(LAMS):
        if lam == 0:
            assert not s["defined"][i] and not s["has_arrival"][i]
            _check_undefined(s, i, "")
            _check_undefined(s, i, "arrival_")
            continue
        a = lc.asymptotics(_operator(preset, lam, kw), p0=p0, time=time)
        assert s["defined"][i]
        _check_side(s, i, "", a)
        assert s["has_arrival"][i] == (a.arrival is not None)
        if a.arrival is not None:
            _check_side(s, i, "arrival_", a.arrival)
        else:
            _check_undefined(s, i, "arrival_")


def test_the_time_can_be_chosen():
    s = lc.sweep("darboux", LAMS, n=N, time="continuous")
    i = 3
    a = lc.asymptotics(lc.presets.darboux(N, LAMS[i]), time="continuous")
    _check_side(s, i, "", a)


def test_lambda_zero_only_and_empty():
    s = lc.sweep("darboux", [0, 0], n=N)
    assert not s["defined"].any() and list(s["formation"]) == ["", ""]
    assert s["dominant_modes"].shape == (2, 0)
    e = lc.sweep("darboux", [], n=N)
    assert all(v.shape[0] == 0 for v in e.values())
    assert e["lam"].dtype == complex and e["formation"].dtype.kind == "U"


@pytest.mark.parametrize("chunksize", [1, 4, 7, 1000])
def test_chunks_give_the_same_results(chunksize):
    ref = lc.sweep("centroid_gathering", LAMS, n=N, alpha=0.1)
    with cf.ThreadPoolExecutor(3) as ex:
        got = lc.sweep("centroid_gathering", LAMS, n=N, alpha=0.1, executor=ex,
                       chunksize=chunksize)
    _same(ref, got)


def test_threads_processes_and_dask_give_the_serial_results():
    lams = np.concatenate([LAMS, np.exp(1j * np.linspace(0, 6, 50)) * 1.2])
    ref = lc.sweep("darboux", lams, n=N, p0=P0)
    with cf.ThreadPoolExecutor(2) as ex:
        _same(ref, lc.sweep("darboux", lams, n=N, p0=P0, executor=ex))
    # spawn: the workers start afresh and import lambdacirc (no fork of rayon's threads)
    with cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as ex:
        _same(ref, lc.sweep("darboux", lams, n=N, p0=P0, executor=ex, chunksize=9))


def test_a_local_dask_cluster_gives_the_serial_results(dask_client):
    lams = np.concatenate([LAMS, np.exp(1j * np.linspace(0, 6, 50)) * 1.2])
    for preset, kw in PRESETS:
        ref = lc.sweep(preset, lams, n=N, **kw)
        got = lc.sweep(preset, lams, n=N, executor=dask_client.get_executor(), **kw)
        _same(ref, got)
    # an error in a worker reaches the caller, with the λ's index in the whole sweep
    bad = lams.copy()
    bad[40] = np.nan
    with pytest.raises(ValueError, match=r"lams\[40\]"):
        lc.sweep("darboux", bad, n=N, executor=dask_client.get_executor(), chunksize=8)


def test_errors_name_the_lambda_index():
    lams = np.array([1, 2, 3, 4, 5, np.nan, 7, np.inf], dtype=complex)
    for ex in (None, cf.ThreadPoolExecutor(2)):
        with pytest.raises(ValueError, match=r"at lams\[5\]: lambda must be finite"):
            lc.sweep("darboux", lams, n=N, executor=ex, chunksize=2)
        with pytest.raises(ValueError, match=r"lams\[1\]"):
            lc.sweep("darboux", [1, complex(1, np.inf)], n=N, executor=ex)
        if ex is not None:
            ex.shutdown()


@pytest.mark.parametrize("kwargs,exc,match", [
    (dict(n=1), ValueError, "n ≥ 2"),
    (dict(n=0), ValueError, "n ≥ 2"),
    (dict(n=-3), OverflowError, "negative"),
    (dict(n=10**15), MemoryError, "the first row needs"),
    (dict(n=N, p0=np.ones(3)), ValueError, "length"),
    (dict(n=N, p0=np.zeros(N)), ValueError, "all zeros"),
    (dict(n=N, p0=np.full(N, np.nan)), ValueError, "non-finite"),
    (dict(n=N, alpha=0.2), ValueError, "alpha is not a parameter"),
    (dict(n=N, rotation=0.2), ValueError, "rotation is not a parameter"),
    (dict(n=N, time="sideways"), ValueError, "time"),
    (dict(n=N, chunksize=0), ValueError, "chunksize"),
    (dict(n=N, chunksize=True), TypeError, "chunksize"),
    (dict(n=N, chunksize=np.True_), TypeError, "chunksize"),
    (dict(n=N, chunksize=2.0), TypeError, "chunksize"),
    (dict(n=N, chunksize=np.float64(2)), TypeError, "chunksize"),
    (dict(n=N, chunksize="2"), TypeError, "chunksize"),
    (dict(n=N, chunksize=np.int64(0)), ValueError, "chunksize"),
    (dict(n=N, timeout=0), ValueError, "timeout"),
    (dict(n=N, timeout="1"), TypeError, "timeout"),
    (dict(n=N, executor=object()), TypeError, "executor"),
])
def test_bad_arguments(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        lc.sweep("darboux", [1, 2], **kwargs)


def test_bad_preset_and_lams():
    with pytest.raises(ValueError, match="unknown preset"):
        lc.sweep("spiral", [1], n=N)
    with pytest.raises(ValueError, match="needs alpha"):
        lc.sweep("centroid_gathering", [1], n=N)
    with pytest.raises(ValueError, match="1-D"):
        lc.sweep("darboux", np.ones((2, 2)), n=N)
    with pytest.raises(TypeError, match="lams"):
        lc.sweep("darboux", ["a"], n=N)
    with pytest.raises(ValueError, match="non-finite"):
        lc.sweep("centroid_gathering", [1], n=N, alpha=np.inf)


def _old_phase_map(preset, n, alpha, re_min, re_max, im_min, im_max, res):
    """The phase map's former per-λ loop over lc.asymptotics (the reference)."""
    res_re, res_im = res
    re = np.linspace(re_min, re_max, res_re)
    im = np.linspace(im_min, im_max, res_im)
    labels = [[None] * res_re for _ in range(res_im)]
    rate = np.full((res_im, res_re), np.nan)
    main_rate = np.full((res_im, res_re), np.nan)
    conv = [[None] * res_re for _ in range(res_im)]
    skipped = []
    for i, y in enumerate(im):
        for j, x in enumerate(re):
            lam = complex(x, y)
            if lam == 0:
                skipped.append([float(x), float(y)])
                continue
            op = (lc.presets.darboux(n, lam) if preset == "darboux"
                  else lc.presets.centroid_gathering(n, alpha, lam))
            a = lc.asymptotics(op, time="discrete")
            pred = a.arrival if a.arrival is not None else a
            labels[i][j] = pred.formation
            rate[i, j] = pred.rate
            main_rate[i, j] = a.rate
            conv[i][j] = a.convergence
    return {"preset": preset, "n": n, "alpha": alpha if preset == "centroid_gathering" else None,
            "re": re.tolist(), "im": im.tolist(), "labels": labels,
            "rate": rate, "main_rate": main_rate, "convergence": conv,
            "skipped_lambda_zero": skipped}


@pytest.mark.parametrize("preset", ["darboux", "centroid_gathering"])
def test_phase_map_is_the_former_loop(preset):
    args = (preset, 7, 0.1, -1.5, 1.5, -1.2, 1.2, (13, 11))
    new, old = phase_map.compute(*args), _old_phase_map(*args)
    assert new.keys() == old.keys()
    for k in new:
        if isinstance(new[k], np.ndarray):
            assert np.array_equal(new[k], old[k], equal_nan=True), k
        else:
            assert new[k] == old[k], k
    assert new["skipped_lambda_zero"] == [[0.0, 0.0]]


def _cli(*argv, timeout=300):
    return subprocess.run([sys.executable, "-m", "lambdacirc", *map(str, argv)],
                          capture_output=True, text=True, timeout=timeout)


def test_cli_phase_map_on_a_dask_scheduler(dask_client, tmp_path):
    grid = ["phase-map", "--n", 6, "--res", 9, "--out", "", "--quiet"]
    r = _cli(*grid, "--json", tmp_path / "serial.json")
    assert r.returncode == 0, r.stderr
    r = _cli(*grid, "--json", tmp_path / "dask.json", "--scheduler", dask_client.cluster.scheduler_address)
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "serial.json").read_text()) == \
        json.loads((tmp_path / "dask.json").read_text())


@pytest.mark.parametrize("address", ["nonsense-protocol://nowhere", "tcp://127.0.0.1:9"])
def test_cli_scheduler_that_does_not_answer_is_a_usage_error(address):
    pytest.importorskip("distributed", reason="dask.distributed is not installed")
    # One second is ample for a refused connection; the default wait is ten.
    r = _cli("phase-map", "--n", 5, "--res", 3, "--out", "", "--quiet", "--scheduler", address,
             "--connect-timeout", 1, timeout=120)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert f"--scheduler {address}: cannot connect" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("preset,kw", PRESETS[:3])
def test_n64_edges_are_the_per_lambda_asymptotics(preset, kw):
    # N = 64 (the benchmark's size), with λ where |γ| − 1 = |λ|^(1/N) − 1 lies on both sides
    # of the shape tolerance 1e-6 (regular polygon against spiral), on the negative real axis
    # (tied modes), at ±1 and tiny/huge |λ|: the sweep's shortcuts give the same labels and
    # numbers as lc.asymptotics.
    n = 64
    r = (1 + np.outer([-1, 1], [0, 0.5, 0.99, 1.0, 1.01, 2.0]).ravel() * 1e-6) ** n
    lams = np.concatenate([np.outer(r, np.exp(1j * np.array([0, 0.3, -2, np.pi]))).ravel(),
                           [-3, -1, -0.5, 1, 1e-9, -1e-9, 1e-300, 1e300, -1 + 1e-17j]])
    s = lc.sweep(preset, lams, n=n, **kw)
    time = "continuous" if preset == "cyclic_pursuit" else "discrete"
    for i, lam in enumerate(lams):
        if preset == "darboux":
            op = lc.presets.darboux(n, lam)
        elif preset == "centroid_gathering":
            op = lc.presets.centroid_gathering(n, kw["alpha"], lam)
        else:
            op = lc.presets.cyclic_pursuit(n, lam, kw["rotation"])
        a = lc.asymptotics(op, time=time)
        _check_side(s, i, "", a)
        assert s["has_arrival"][i] == (a.arrival is not None)
        if a.arrival is not None:
            _check_side(s, i, "arrival_", a.arrival)


# --- integral chunk sizes and failing executors ------------------------------------------------


@pytest.mark.parametrize("chunksize", [np.int64(3), np.int32(5), np.uint8(7)])
def test_any_integral_chunksize_is_accepted(chunksize):
    # numpy integers are integers: np.int64(3) is a valid chunksize.
    ref = lc.sweep("darboux", LAMS, n=N)
    with cf.ThreadPoolExecutor(2) as ex:
        _same(ref, lc.sweep("darboux", LAMS, n=N, executor=ex, chunksize=chunksize))
    _same(ref, lc.sweep("darboux", LAMS, n=N, chunksize=chunksize))


# Every executor failure below must surface within this many seconds (a hang fails the test
# instead of hanging the suite); the failures themselves come within a few seconds.
BOUND = 120


def bounded(f, timeout=BOUND):
    """f() on a daemon thread: its result, or the exception it raised; fails the test if it
    does not return within ``timeout`` seconds."""
    out = {}

    def run():
        try:
            out["value"] = f()
        except BaseException as e:  # noqa: BLE001 (handed to the test)
            out["error"] = e

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(timeout)
    assert not t.is_alive(), f"no result or error within {timeout} s: a hang"
    return out


def _local_cluster(processes, n_workers=1):
    distributed = pytest.importorskip(
        "distributed", reason="dask.distributed is not installed (the test extras install it)")
    cluster = distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1,
                                       processes=processes, dashboard_address=":0")
    return cluster, distributed.Client(cluster)


def test_a_cluster_whose_workers_all_retired_is_an_error_naming_the_chunk(monkeypatch):
    # Without the grace period the sweep would wait forever (the scheduler keeps tasks while
    # no worker exists).
    monkeypatch.setattr(_executor, "NO_WORKERS_GRACE", 1.0, raising=False)
    cluster, client = _local_cluster(processes=False)
    try:
        ex = client.get_executor()
        client.retire_workers(close_workers=True)
        deadline = time.monotonic() + 30
        while client.scheduler_info()["workers"] and time.monotonic() < deadline:
            time.sleep(0.05)
        out = bounded(lambda: lc.sweep("darboux", LAMS, n=N, executor=ex, chunksize=8))
        e = out.get("error")
        assert isinstance(e, _executor.ExecutorError), out
        assert re.search(r"chunk 0 \(lams\[0:8\]\).*no workers", str(e)), str(e)
    finally:
        client.close()
        cluster.close()


# In-process gates for tasks of an in-process cluster (looked up by name, so that the task
# function pickles by reference: distributed pickles tasks even without processes).
_GATES = {}


def _held(key, fn, *args):
    started, gate = _GATES[key]
    started.set()
    gate.wait()
    return fn(*args)


class _HeldExecutor:
    """A distributed executor whose tasks wait for the gate ``_GATES[key]`` before running
    (its client is the inner executor's, as lc.sweep looks at the cluster's workers)."""

    def __init__(self, inner, key):
        self.inner, self.key, self._max_workers = inner, key, 1
        self._client = inner._client

    def submit(self, fn, *args):
        return self.inner.submit(_held, self.key, fn, *args)


def test_workers_retired_mid_sweep_is_an_error_naming_the_chunk(monkeypatch):
    # The cluster scales to no workers while its single worker runs chunk 0 (which is then
    # cancelled), chunks 1… pending. Without the grace period the sweep would wait
    # forever.
    monkeypatch.setattr(_executor, "NO_WORKERS_GRACE", 1.0, raising=False)
    cluster, client = _local_cluster(processes=False)
    started, gate = threading.Event(), threading.Event()
    _GATES["retire"] = (started, gate)
    try:
        ex = _HeldExecutor(client.get_executor(), "retire")
        out = {}

        def run():
            out.update(bounded(lambda: lc.sweep("darboux", LAMS, n=N, executor=ex,
                                                chunksize=8)))

        t = threading.Thread(target=run, daemon=True)
        t.start()
        assert started.wait(BOUND)
        threading.Thread(target=lambda: cluster.scale(0),
                         daemon=True).start()
        time.sleep(0.5)
        gate.set()
        t.join(BOUND + 10)
        e = out.get("error")
        assert isinstance(e, _executor.ExecutorError), out
        assert re.search(r"chunk \d+ \(lams\[\d+:\d+\]\).*no workers", str(e)), str(e)
    finally:
        gate.set()
        _GATES.pop("retire", None)
        client.close()
        cluster.close()


@pytest.mark.parametrize("what", ["cluster", "client"])
def test_a_closed_cluster_is_an_error_naming_the_chunk(what):
    cluster, client = _local_cluster(processes=False)
    ex = client.get_executor()
    (cluster if what == "cluster" else client).close()
    try:
        out = bounded(lambda: lc.sweep("darboux", LAMS, n=N, executor=ex, chunksize=8))
        e = out.get("error")
        assert isinstance(e, _executor.ExecutorError) and "chunk 0 (lams[0:8])" in str(e), out
    finally:
        client.close()
        cluster.close()


def test_a_shut_down_pool_is_an_error_naming_the_chunk():
    ex = cf.ThreadPoolExecutor(2)
    ex.shutdown()
    out = bounded(lambda: lc.sweep("darboux", LAMS, n=N, executor=ex, chunksize=8))
    e = out.get("error")
    assert isinstance(e, _executor.ExecutorError) and "chunk 0 (lams[0:8])" in str(e), out


class _Gated:
    """An executor whose tasks wait for ``gate`` (a stuck cluster, in-process)."""

    def __init__(self, inner, gate):
        self.inner, self.gate, self._max_workers = inner, gate, 2

    def submit(self, fn, *args):
        def held():
            self.gate.wait()
            return fn(*args)
        return self.inner.submit(held)


def test_a_stalled_executor_is_an_error_after_the_timeout():
    gate = threading.Event()
    with cf.ThreadPoolExecutor(2) as pool:
        try:
            out = bounded(lambda: lc.sweep("darboux", LAMS, n=N, executor=_Gated(pool, gate),
                                           chunksize=8, timeout=0.5))
        finally:
            gate.set()
    e = out.get("error")
    assert isinstance(e, _executor.ExecutorError), out
    assert re.search(r"chunk 0 \(lams\[0:8\]\) did not finish within timeout = 0.5 s", str(e))


def test_a_task_raising_is_its_own_error_naming_the_lambda(dask_client):
    bad = LAMS.copy()
    bad[20] = complex(np.inf, 0)
    out = bounded(lambda: lc.sweep("darboux", bad, n=N, executor=dask_client.get_executor(),
                                   chunksize=4))
    assert isinstance(out.get("error"), ValueError) and "lams[20]" in str(out["error"]), out


class _Killing:
    """An executor that runs chunk ``victim`` in a task that kills its worker process: every
    time (``always``) or only the first time (a marker file records it), as a worker dying
    mid-sweep does. The task function is local, so it is pickled by value for the workers."""

    def __init__(self, inner, victim, marker, always):
        self.inner, self.victim, self.marker, self.always = inner, victim, marker, always
        self.count, self._max_workers = 0, 2

    def submit(self, fn, *args):
        i, self.count = self.count, self.count + 1
        if i != self.victim:
            return self.inner.submit(fn, *args)
        marker, always = str(self.marker), self.always

        def dying(*a):
            import os as _os
            if always or not _os.path.exists(marker):
                open(marker, "w").close()
                _os._exit(1)
            return fn(*a)
        return self.inner.submit(dying, *args)


def test_a_killed_worker_is_retried_and_gives_the_serial_results(tmp_path):
    ref = lc.sweep("darboux", LAMS, n=N)
    cluster, client = _local_cluster(processes=True, n_workers=2)
    try:
        ex = _Killing(client.get_executor(), 1, tmp_path / "killed", always=False)
        out = bounded(lambda: lc.sweep("darboux", LAMS, n=N, executor=ex, chunksize=8))
        assert "value" in out, out
        assert (tmp_path / "killed").exists()  # the worker did die
        _same(ref, out["value"])
    finally:
        client.close()
        cluster.close()


def test_a_task_that_kills_every_worker_is_an_error_naming_the_chunk(tmp_path):
    import dask
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster, client = _local_cluster(processes=True, n_workers=2)
        try:
            # Chunk 0: the error is that of the first failed chunk in chunk order, and the
            # chunks queued on a dying worker fail with it (no retries allowed here).
            ex = _Killing(client.get_executor(), 0, tmp_path / "killed", always=True)
            out = bounded(lambda: lc.sweep("darboux", LAMS, n=N, executor=ex, chunksize=8))
            e = out.get("error")
            assert isinstance(e, _executor.ExecutorError), out
            assert "chunk 0 (lams[0:8])" in str(e) and "KilledWorker" in str(e), str(e)
        finally:
            client.close()
            cluster.close()
