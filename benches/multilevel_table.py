"""PCG iteration counts for 2-level Toeplitz T_n(f) (BTTB) with the level-wise Strang and
T. Chan optimal BCCB preconditioners, n_1 = n_2 = n, b = ones, x0 = 0, rtol = 1e-8, printed
as a markdown table for docs/multilevel.md. Where the dense matrix fits (N ≤ --dense-max),
each count is also checked against a textbook dense numpy PCG with the same
preconditioner (its dense inverse); the script fails if they differ by more than 1.

Symbols: 4 − 2cos θ_1 − 2cos θ_2 + 0.01 (the 5-point Laplacian + 0.01), θ_1² + θ_2² + 0.01,
and the Tikhonov-regularised Gaussian blur f·f̄ + μ with f = e^{−(θ_1² + θ_2²)/2} (σ = 1
pixel), μ = 0.01. The coefficients: closed forms for the first two, the product of the 1-D
coefficients (lc.Toeplitz.from_symbol of e^{−θ²}) plus μ for the third (separable), since
MultilevelToeplitz.from_symbol's tensor grid is limited to 2^24 points (n ≤ 64 at full
accuracy); for n ≤ 64 the script checks they equal from_symbol's to 1e-12.

    python benches/multilevel_table.py [--nmax 512] [--dense-max 1024]
"""

import argparse
import os
import sys
import time

import numpy as np

import lambdacirc as lc

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "python"))
from reference import dense_pcg  # noqa: E402

MU = 1e-2
RTOL = 1e-8


def laplace(n):
    t = np.zeros((2 * n - 1, 2 * n - 1))
    c = n - 1
    t[c, c] = 4.01
    t[c - 1, c] = t[c + 1, c] = t[c, c - 1] = t[c, c + 1] = -1.0
    return t


def square(n):
    k = np.arange(-(n - 1), n)
    with np.errstate(divide="ignore"):
        v = np.where(k == 0, 0.0, 2.0 * (-1.0) ** np.abs(k) / k.astype(float) ** 2)
    t = np.zeros((2 * n - 1, 2 * n - 1))
    t[n - 1, :] += v
    t[:, n - 1] += v
    t[n - 1, n - 1] = 2 * np.pi**2 / 3 + 0.01
    return t


def blur(n):
    g = lc.Toeplitz.from_symbol(lambda th: np.exp(-(th**2)), n).first_column.real
    g = np.concatenate([g[:0:-1], g])
    t = np.outer(g, g)
    t[n - 1, n - 1] += MU
    return t


SYMBOLS = {
    "4 − 2cos θ₁ − 2cos θ₂ + 0.01": (laplace, lambda a, b: 4 - 2 * np.cos(a) - 2 * np.cos(b) + 0.01),
    "θ₁² + θ₂² + 0.01": (square, lambda a, b: a**2 + b**2 + 0.01),
    "blur e^{−|θ|²} + 0.01": (blur, lambda a, b: np.exp(-(a**2 + b**2)) + MU),
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nmax", type=int, default=512)
    ap.add_argument("--dense-max", type=int, default=1024)
    args = ap.parse_args()
    sizes = [n for n in (16, 32, 64, 128, 256, 512) if n <= args.nmax]
    rows = {}
    checked = 0
    for name, (coef, f) in SYMBOLS.items():
        for n in sizes:
            t = coef(n)
            T = lc.MultilevelToeplitz(t, (n, n))
            if n <= 64:
                ref = lc.MultilevelToeplitz.from_symbol(f, (n, n)).coefficients.real
                assert np.abs(ref - t).max() <= 1e-12 * np.abs(t).max(), (name, n)
            b = np.ones(n * n)
            for prec in ("strang", "optimal"):
                t0 = time.perf_counter()
                r = T.solve(b, preconditioner=prec, method="cg", rtol=RTOL, full_output=True)
                dt = time.perf_counter() - t0
                assert r.converged
                its = r.iterations
                if n * n <= args.dense_max:
                    P = getattr(lc.preconditioners, prec)(T)
                    k = dense_pcg(T.to_dense(), np.linalg.inv(P.to_dense()), b, RTOL)
                    assert abs(k - its) <= 1, (name, n, prec, its, k)
                    checked += 1
                rows.setdefault(name, {}).setdefault(n, {})[prec] = (its, dt)
    print("| symbol | preconditioner | " + " | ".join(f"n = {n}" for n in sizes) + " |")
    print("|---|---|" + "---|" * len(sizes))
    for name, by_n in rows.items():
        for prec in ("strang", "optimal"):
            cells = [str(by_n[n][prec][0]) for n in sizes]
            print(f"| {name} | {prec} | " + " | ".join(cells) + " |")
    print()
    print(f"dense PCG checks (±1): {checked}; seconds at n = {sizes[-1]}: " + ", ".join(
        f"{name} {prec} {rows[name][sizes[-1]][prec][1]:.2f}" for name in rows for prec in ("strang", "optimal")
    ))


if __name__ == "__main__":
    main()
