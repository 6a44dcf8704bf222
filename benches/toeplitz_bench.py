"""Toeplitz speed, same-run ratios (interleaved repetitions, the minimum of each):

* T @ x (lc.Toeplitz: circulant + skew-circulant pair) against scipy.linalg.matmul_toeplitz,
  the λ = 1 product of the same n (lc.LambdaCirculant), and the 2N-embedding alternative
  (one λ = 1 product of size 2N on the zero-padded x), at n = 2^16 and 2^20, complex and
  real data (real T and real x: float64 through the real-FFT path of both parts, against the
  real λ = 1 product and, in the last column, T on the same x as complex128);
* a Strang-preconditioned CG solve of T_n(θ⁴+1), n = 2^16, residual ≤ 1e-10, against
  scipy.linalg.solve_toeplitz (Levinson, O(n²)) measured at n = 4096 and extrapolated as n².

    python benches/toeplitz_bench.py [--reps 7]
"""

import argparse
import time

import numpy as np
import scipy.linalg as sl

import lambdacirc as lc


def timeit(f, reps):
    f()
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return ts


def interleaved(fns, reps):
    """Each function once per round, `reps` rounds: the minimum over rounds in seconds (the
    machine is shared, so the minimum is the least disturbed figure)."""
    for f in fns.values():
        f()
    ts = {k: [] for k in fns}
    for _ in range(reps):
        for k, f in fns.items():
            t = time.perf_counter()
            f()
            ts[k].append(time.perf_counter() - t)
    return {k: float(np.min(v)) for k, v in ts.items()}


def products(n, real, reps, rng):
    if real:
        c, r, x = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    else:
        c = rng.normal(size=n) + 1j * rng.normal(size=n)
        r = rng.normal(size=n) + 1j * rng.normal(size=n)
        x = rng.normal(size=n) + 1j * rng.normal(size=n)
    r[0] = c[0]
    T = lc.Toeplitz(c, r)
    P = lc.LambdaCirculant(c, 1.0)
    # The 2N embedding: circulant of size 2N with first row (r_0..r_{n-1}, 0, c_{n-1}..c_1).
    E = lc.LambdaCirculant(np.concatenate([r, [0], c[:0:-1]]), 1.0)
    xp = np.concatenate([x, np.zeros(n)])
    y = T @ x
    assert y.dtype == (np.float64 if real else np.complex128)
    assert np.linalg.norm(y - sl.matmul_toeplitz((c, r), x)) <= 1e-12 * np.linalg.norm(y)
    assert np.linalg.norm((E @ xp)[:n] - y) <= 1e-12 * np.linalg.norm(y)
    fns = {
        "toeplitz": lambda: T @ x,
        "lambda1": lambda: P @ x,
        "embed2n": lambda: (E @ np.concatenate([x, np.zeros(n)]))[:n],
        "scipy": lambda: sl.matmul_toeplitz((c, r), x),
    }
    if real:
        xc = x.astype(np.complex128)
        fns["complex_path"] = lambda: T @ xc
    return interleaved(fns, reps)


def solve(reps):
    n = 2**16
    t0 = time.perf_counter()
    T = lc.Toeplitz.from_symbol(lambda th: th**4 + 1, n)
    build = time.perf_counter() - t0
    b = np.ones(n)
    info = T.solve(b, preconditioner="strang", method="cg", rtol=1e-10, full_output=True)
    x = info.x
    res = np.linalg.norm(T @ x - b) / np.linalg.norm(b)
    assert res <= 1e-10, res
    ours = float(np.min(timeit(lambda: T.solve(b, preconditioner="strang", method="cg", rtol=1e-10), reps)))
    m = 4096
    c = T.first_column.real[:m]
    ts = float(np.min(timeit(lambda: sl.solve_toeplitz(c, np.ones(m)), reps)))
    return build, ours, info.iterations, res, m, ts, ts * (n / m) ** 2


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=15)
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    print("| n | data | T @ x (ms) | λ = 1 product (ms) | 2N embedding (ms) | matmul_toeplitz (ms) | scipy / T@x | T@x / λ=1 | complex path on real x (ms) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in (2**16, 2**20):
        for real in (False, True):
            t = products(n, real, a.reps if n < 2**20 else max(3, a.reps // 2), rng)
            print(
                f"| 2^{n.bit_length() - 1} | {'real' if real else 'complex'} | {t['toeplitz'] * 1e3:.2f} | "
                f"{t['lambda1'] * 1e3:.2f} | {t['embed2n'] * 1e3:.2f} | {t['scipy'] * 1e3:.1f} | "
                f"{t['scipy'] / t['toeplitz']:.1f} | {t['toeplitz'] / t['lambda1']:.2f} | "
                + (f"{t['complex_path'] * 1e3:.2f} |" if real else "– |")
            )
    build, ours, its, res, m, ts, ext = solve(max(3, a.reps // 2))
    print()
    print(f"T_n(θ⁴+1), n = 2^16: from_symbol {build * 1e3:.0f} ms; strang PCG solve {ours * 1e3:.1f} ms "
          f"({its} iterations, residual {res:.1e}); solve_toeplitz at n = {m}: {ts * 1e3:.1f} ms, "
          f"extrapolated to 2^16 as n²: {ext:.2f} s; ratio {ext / ours:.0f}×")


if __name__ == "__main__":
    main()
