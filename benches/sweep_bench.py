#!/usr/bin/env python3
"""Sweep benchmark: ``lc.sweep`` against a Python loop over ``lc.asymptotics``, and on a
2-worker local Dask cluster.

    python benches/sweep_bench.py            # after `maturin develop --release`

The λ are COUNT points (default 10,000) of Darboux at N (default 64) on a spiral through the
annulus 0.2 ≤ |λ| ≤ 2 (every formation of the phase map occurs). Each round times, in turn:

* ``loop``: ``for lam in lams: lc.asymptotics(lc.presets.darboux(N, lam))``, the scalar
  fields read as the sweep reports them (the baseline);
* ``sweep``: ``lc.sweep("darboux", lams, n=N)`` (chunks on rayon's threads in this process);
* ``core, 1 thread``: the sweep's core call on the calling thread only (no rayon), which
  shows how much of the loop's time is Python's and how much the per-λ analysis itself;
* ``dask``: the same with ``executor=client.get_executor()`` of a
  ``distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True)``, default
  chunks (4 per worker), if distributed is installed.

The CPU column (``time.process_time``, all threads of this process) shows the work itself
when the machine is shared: wall-time ratios can only reach the cores actually free.
Ratios are taken within each round (the machine's speed drifts between rounds) and their
median over ROUNDS rounds is printed: loop/sweep (target ≥ 5) and dask/sweep (target ≤ 3).
The results of the three paths are checked equal before timing.

Environment: BENCH_COUNT (10000), BENCH_N (64), BENCH_ROUNDS (5).
"""

import os
import statistics
import time

import numpy as np

import lambdacirc as lc
from lambdacirc import _core

COUNT = int(os.environ.get("BENCH_COUNT", "10000"))
N = int(os.environ.get("BENCH_N", "64"))
ROUNDS = int(os.environ.get("BENCH_ROUNDS", "5"))


def lambdas(count):
    t = np.linspace(0, 1, count)
    return (0.2 + 1.8 * t) * np.exp(1j * 40 * np.pi * t)


def loop(lams):
    rate = np.empty(len(lams))
    formation = []
    for i, lam in enumerate(lams):
        a = lc.asymptotics(lc.presets.darboux(N, lam))
        rate[i] = a.rate
        formation.append(a.formation)
    return rate, formation


def timed(f):
    """(wall time, this process's CPU time over all its threads, result) of f()."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = f()
    return time.perf_counter() - t0, time.process_time() - c0, out


def main():
    lams = lambdas(COUNT)
    client = cluster = None
    try:
        import distributed

        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
        client = distributed.Client(cluster)
    except ImportError:
        print("distributed is not installed: the Dask column is skipped")
    paths = {
        "loop": lambda: loop(lams),
        "sweep": lambda: lc.sweep("darboux", lams, n=N),
        # the same core calls on this thread alone: the loop's cost without its Python part
        "core, 1 thread": lambda: _core._sweep("darboux", lams, N, parallel=False),
    }
    if client is not None:
        paths["dask"] = lambda: lc.sweep("darboux", lams, n=N, executor=client.get_executor())
    # Check (and warm up: plans, worker imports) before timing.
    ref = paths["sweep"]()
    rate, formation = paths["loop"]()
    assert np.array_equal(ref["rate"], rate) and list(ref["formation"]) == formation
    if client is not None:
        got = paths["dask"]()
        assert all(np.array_equal(ref[k], got[k], equal_nan=ref[k].dtype.kind in "fc")
                   for k in ref)
    times = {k: [] for k in paths}
    cpu = {k: [] for k in paths}
    for _ in range(ROUNDS):
        for k, f in paths.items():
            wall, c, _ = timed(f)
            times[k].append(wall)
            cpu[k].append(c)
    print(f"{COUNT} λ, Darboux, N = {N}, {ROUNDS} interleaved rounds, {os.cpu_count()} CPUs\n")
    print("| path | median wall time | per λ | CPU per λ (this process) |")
    print("|---|---|---|---|")
    for k, ts in times.items():
        m = statistics.median(ts)
        c = statistics.median(cpu[k]) / COUNT * 1e6
        print(f"| {k} | {m * 1e3:.1f} ms | {m / COUNT * 1e6:.2f} µs | "
              + ("(in the workers)" if k == "dask" else f"{c:.2f} µs") + " |")
    speedup = statistics.median(lo / sw for lo, sw in zip(times["loop"], times["sweep"]))
    print(f"\nloop / sweep (median of per-round ratios): {speedup:.1f}× (target ≥ 5×)")
    if client is not None:
        slow = statistics.median(d / sw for d, sw in zip(times["dask"], times["sweep"]))
        print(f"dask / sweep (median of per-round ratios): {slow:.2f}× (target ≤ 3×)")
    one = statistics.median(lo / c for lo, c in zip(times["loop"], times["core, 1 thread"]))
    print(f"loop / core on 1 thread: {one:.2f}× (the loop's Python overhead)")
    if client is not None:
        client.close()
        cluster.close()


if __name__ == "__main__":
    main()
