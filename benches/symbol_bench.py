"""Toeplitz.from_symbol: time, peak memory and accuracy for the five symbols of the PCG table
and the analytic 2 + cos θ, each in its own subprocess (peak RSS by resource.getrusage, so
one measurement cannot inherit another's heap). Accuracy: max_k |t_k − exact| against the
closed forms (checked against scipy.integrate.quad), relative to max|t_k|; the number of
calls of f and the points it was evaluated on.

    python benches/symbol_bench.py [--n 1048576] [--reps 3] [--python OTHER_PYTHON ...]

--python (repeatable) adds interpreters with another build of lambdacirc installed: the
subprocesses of all of them run interleaved (rep by rep), one row per interpreter, so the
builds are compared in the same run on the same load.
"""

import argparse
import json
import subprocess
import sys

CHILD = r"""
import json, resource, sys, time
import numpy as np
import lambdacirc as lc

pi = np.pi
SYMBOLS = {
    "θ⁴+1": lambda th: th**4 + 1,
    "|θ|³+0.01": lambda th: np.abs(th) ** 3 + 0.01,
    "2+cos θ+|θ|": lambda th: 2 + np.cos(th) + np.abs(th),
    "θ²": lambda th: th**2,
    "1−cos θ": lambda th: 1 - np.cos(th),
    "2+cos θ": lambda th: 2 + np.cos(th),
}


def exact(name, n):
    k = np.arange(n, dtype=float)
    s = (-1.0) ** k
    kk = np.where(k == 0, 1.0, k)
    if name == "θ⁴+1":
        t = s * (4 * pi**2 / kk**2 - 24 / kk**4)
        t[0] = pi**4 / 5 + 1
    elif name == "|θ|³+0.01":
        t = (3 * pi**2 * s / kk**2 + 6 * (1 - s) / kk**4) / pi
        t[0] = pi**3 / 4 + 0.01
    elif name == "2+cos θ+|θ|":
        t = 0.5 * (k == 1) + (s - 1) / (pi * kk**2)
        t[0] = 2 + pi / 2
    elif name == "θ²":
        t = 2 * s / kk**2
        t[0] = pi**2 / 3
    elif name == "1−cos θ":
        t = -0.5 * (k == 1)
        t[0] = 1.0
    else:
        t = 0.5 * (k == 1)
        t[0] = 2.0
    return t


name, n = sys.argv[1], int(sys.argv[2])
f = SYMBOLS[name]
calls = []


def counted(th):
    calls.append(th.size)
    return f(th)


base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
T = lc.Toeplitz.from_symbol(counted, n)
dt = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
want = exact(name, n)
c = T.first_column
err = float(np.max(np.abs(c - want)) / np.max(np.abs(want)))
print(json.dumps({"time": dt, "peak_mib": peak / 1024, "base_mib": base / 1024,
                  "err": err, "calls": len(calls), "points": int(sum(calls)),
                  "real": bool(T.is_real)}))
"""

NAMES = ["θ⁴+1", "|θ|³+0.01", "2+cos θ+|θ|", "θ²", "1−cos θ", "2+cos θ"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=2**20)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--python", action="append", default=[],
                    help="another interpreter to compare (repeatable)")
    args = ap.parse_args()
    pythons = [sys.executable] + args.python
    print(f"Toeplitz.from_symbol, n = {args.n}: the minimum time of {args.reps} subprocesses, "
          "the peak RSS of the process (its RSS after importing numpy and lambdacirc in "
          "parentheses)\n")
    print("| f | python | time (s) | peak RSS (MiB) | max error / max|t| | calls of f | points "
          "| real |")
    print("|---|---|---|---|---|---|---|---|")
    for name in NAMES:
        runs = {py: [] for py in pythons}
        for _ in range(args.reps):
            for py in pythons:
                p = subprocess.run([py, "-c", CHILD, name, str(args.n)],
                                   capture_output=True, text=True, check=True)
                runs[py].append(json.loads(p.stdout))
        for py in pythons:
            r = min(runs[py], key=lambda r: r["time"])
            peak = max(r["peak_mib"] for r in runs[py])
            print(f"| {name} | {py} | {r['time']:.3f} | {peak:.0f} ({r['base_mib']:.0f}) "
                  f"| {r['err']:.1e} | {r['calls']} | {r['points']} | {r['real']} |")


if __name__ == "__main__":
    main()
