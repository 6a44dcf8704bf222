"""PCG iteration counts for T_n(f) (b = ones, x0 = 0, relative residual 1e-7), printed as a
markdown table: f = θ⁴+1, |θ|³+0.01, 2+cos θ+|θ| with no preconditioner, Strang and
T. Chan (optimal) circulants; f = θ², 1−cos θ with no preconditioner and the symbol-sampled
skew-circulant from_symbol(f, n, lam=-1).

    python benches/toeplitz_table.py [--nmax 1024]
"""

import argparse

import numpy as np

import lambdacirc as lc
from lambdacirc import preconditioners as pc

SYMBOLS = {
    "θ⁴+1": (lambda th: th**4 + 1, ["none", "strang", "optimal"]),
    "|θ|³+0.01": (lambda th: np.abs(th) ** 3 + 0.01, ["none", "strang", "optimal"]),
    "2+cos θ+|θ|": (lambda th: 2 + np.cos(th) + np.abs(th), ["none", "strang", "optimal"]),
    "θ²": (lambda th: th**2, ["none", "symbol(λ=−1)"]),
    "1−cos θ": (lambda th: 1 - np.cos(th), ["none", "symbol(λ=−1)"]),
}


def count(f, n, prec):
    T = lc.Toeplitz.from_symbol(f, n)
    p = {"none": None, "strang": "strang", "optimal": "optimal"}.get(prec)
    if prec.startswith("symbol"):
        p = pc.from_symbol(f, n, -1)
    maxiter = 20 * n + 100
    res = T.solve(
        np.ones(n), preconditioner=p, method="cg", rtol=1e-7, maxiter=maxiter, check=False,
        full_output=True,
    )
    return str(res.iterations) if res.converged else f">{maxiter}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nmax", type=int, default=1024)
    a = ap.parse_args()
    ns = [n for n in (32, 64, 128, 256, 512, 1024, 2048, 4096) if n <= a.nmax]
    cols = [(name, p) for name, (_, ps) in SYMBOLS.items() for p in ps]
    print("| n | " + " | ".join(f"{name} {p}" for name, p in cols) + " |")
    print("|---|" + "---|" * len(cols))
    for n in ns:
        row = [count(SYMBOLS[name][0], n, p) for name, p in cols]
        print(f"| {n} | " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
