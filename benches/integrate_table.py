#!/usr/bin/env python3
"""The measured tables of ``lc.paradiag.integrate`` in docs/paradiag.md: GMRES iterations
against α and N_t for every scheme, and the fitted convergence orders.

    python benches/integrate_table.py        # after `maturin develop --release`

Iterations: u_t = u_xx on (0, 1), the 3-point Laplacian with N_x = 127 (sparse), T = 1,
u0 = x(1 − x) (every eigenmode), f = 0, rtol 1e-10, default restart and maxiter.
Orders: the heat equation in its eigenbasis (A the N_x = 127 Laplacian's eigenvalues),
u0 = e_1 (sin πx), u(t) = e^{−λ_1 t}u0, the error max_n ‖U_n − u(t_n)‖_∞ at T = 1 for the
step counts of tests/python/test_integrate.py (α = 0.1, rtol 1e-14), and the slope of its
least-squares fit against Δt on log scales.
"""

import numpy as np
import scipy.sparse as sp

import lambdacirc as lc

SCHEMES = ([("backward-euler", None), ("crank-nicolson", None), ("bdf2", None)]
           + [("radau-iia", s) for s in range(1, 6)] + [("gauss", s) for s in range(1, 6)]
           + [("lobatto-iiic", s) for s in range(2, 6)])
ALPHAS = (1e-1, 1e-2, 1e-4, 1e-8)
STEPS = (16, 64, 256)
ORDER_STEPS = {
    ("radau-iia", 1): (64, 128, 256), ("radau-iia", 2): (16, 32, 64),
    ("radau-iia", 3): (16, 32, 64), ("radau-iia", 4): (8, 16, 32),
    ("radau-iia", 5): (8, 12, 16),
    ("gauss", 1): (32, 64, 128), ("gauss", 2): (16, 32, 64), ("gauss", 3): (12, 16, 24),
    ("gauss", 4): (8, 12, 16), ("gauss", 5): (6, 8, 12),
}


def iterations():
    nx = 127
    h = 1.0 / (nx + 1)
    x = np.arange(1, nx + 1) * h
    a = (sp.diags([-np.ones(nx - 1), 2 * np.ones(nx), -np.ones(nx - 1)], [-1, 0, 1])
         / h**2).tocsc()
    head = " | ".join(f"α = {al:g}, N_t = {n}" for al in ALPHAS for n in STEPS)
    print(f"| scheme | s | {head} |")
    print("|---|---|" + "---|" * (len(ALPHAS) * len(STEPS)))
    for scheme, s in SCHEMES:
        cells = []
        for al in ALPHAS:
            for n in STEPS:
                r = lc.paradiag.integrate(None, a, x * (1 - x), 1.0, n, scheme=scheme,
                                          stages=s, alpha=al, check=False)
                cells.append(str(r.iterations) + ("" if r.converged else "!"))
        print(f"| {scheme} | {s or 1} | " + " | ".join(cells) + " |")


def orders():
    nx = 127
    h = 1.0 / (nx + 1)
    lam = (2 - 2 * np.cos(np.pi * np.arange(1, nx + 1) * h)) / h**2
    u0 = np.eye(nx)[0]
    print("| scheme | s | expected order | steps | errors | fitted slope |")
    print("|---|---|---|---|---|---|")
    for (scheme, s), steps in sorted(ORDER_STEPS.items()):
        errs = []
        for n in steps:
            r = lc.paradiag.integrate(None, lam, u0, 1.0, n, scheme=scheme, stages=s,
                                      alpha=0.1, rtol=1e-14)
            exact = np.exp(-lam[0] * r.t)
            errs.append(max(np.abs(r.U[:, 0] - exact).max(), np.abs(r.U[:, 1:]).max()))
        slope = np.polyfit(np.log(1.0 / np.array(steps)), np.log(errs), 1)[0]
        want = 2 * s - 1 if scheme == "radau-iia" else 2 * s
        print(f"| {scheme} | {s} | {want} | {', '.join(map(str, steps))} | "
              f"{', '.join(f'{e:.2e}' for e in errs)} | {slope:.2f} |")


if __name__ == "__main__":
    iterations()
    print()
    orders()
