"""
Toeplitz systems: PCG iterations against n
==========================================

The Toeplitz matrix T_n(f) of a symbol f has the Fourier coefficients of f on its diagonals
(:meth:`lambdacirc.Toeplitz.from_symbol`). Conjugate gradients on T_n(f) x = b needs more and
more iterations as n grows when f has a zero or a large spread, because the condition number
grows; a λ-circulant preconditioner (:mod:`lambdacirc.preconditioners`) clusters the spectrum
and keeps the count bounded in n.

This example reproduces the PCG iteration table of the Toeplitz guide — five symbols, b =
ones, x₀ = 0, relative residual 1e-7 — for its sizes n = 32 … 1024 (the whole table takes a
fraction of a second: every product and preconditioner solve is O(n log n)), checks every
count against the table, and plots it.
"""

# %%
# The table
# ---------
# "strang" and "optimal" (T. Chan's) are the circulants of
# :func:`lambdacirc.preconditioners.strang` and :func:`lambdacirc.preconditioners.optimal`;
# for θ² and 1 − cos θ, whose zero at θ = 0 makes every circulant singular, the
# skew-circulant (λ = −1) with the symbol's values on its grid,
# :func:`lambdacirc.preconditioners.from_symbol`, whose angles avoid θ = 0.
import matplotlib.pyplot as plt
import numpy as np

import lambdacirc as lc

SYMBOLS = {
    "θ⁴ + 1": lambda th: th**4 + 1,
    "|θ|³ + 0.01": lambda th: np.abs(th) ** 3 + 0.01,
    "2 + cos θ + |θ|": lambda th: 2 + np.cos(th) + np.abs(th),
    "θ²": lambda th: th**2,
    "1 − cos θ": lambda th: 1 - np.cos(th),
}
SIZES = [32, 64, 128, 256, 512, 1024]
# The guide's table (docs/toeplitz.md, "PCG iteration counts"), one row per size.
GUIDE = {
    ("θ⁴ + 1", "none"): [19, 36, 55, 66, 70, 71],
    ("θ⁴ + 1", "strang"): [5, 5, 5, 5, 5, 5],
    ("θ⁴ + 1", "optimal"): [7, 7, 6, 6, 6, 5],
    ("|θ|³ + 0.01", "none"): [20, 52, 131, 273, 394, 432],
    ("|θ|³ + 0.01", "strang"): [8, 6, 6, 6, 7, 6],
    ("|θ|³ + 0.01", "optimal"): [13, 15, 18, 15, 12, 10],
    ("2 + cos θ + |θ|", "none"): [6] * 6,
    ("2 + cos θ + |θ|", "strang"): [4] * 6,
    ("2 + cos θ + |θ|", "optimal"): [4] * 6,
    ("θ²", "none"): [16, 37, 82, 176, 371, 765],
    ("θ²", "skew-circulant"): [6, 6, 6, 6, 6, 7],
    ("1 − cos θ", "none"): [16, 32, 64, 128, 256, 512],
    ("1 − cos θ", "skew-circulant"): [2, 2, 2, 2, 3, 3],
}


def iterations(name, preconditioner, n):
    """CG iterations for T_n(f) x = ones to a relative residual of 1e-7."""
    f = SYMBOLS[name]
    T = lc.Toeplitz.from_symbol(f, n)
    if preconditioner == "skew-circulant":
        preconditioner = lc.preconditioners.from_symbol(f, n, -1)
    elif preconditioner == "none":
        preconditioner = None
    result = T.solve(np.ones(n), preconditioner=preconditioner, method="cg",
                     rtol=1e-7, maxiter=20 * n + 100, full_output=True)
    return result.iterations


counts = {key: [iterations(*key, n) for n in SIZES] for key in GUIDE}
print(f"{'symbol':>16} {'preconditioner':>15} "
      + "".join(f"{n:>6}" for n in SIZES))
for (name, prec), row in counts.items():
    print(f"{name:>16} {prec:>15} " + "".join(f"{k:>6}" for k in row))
    expected = GUIDE[name, prec]
    if prec == "none":
        # Hundreds of CG steps without a preconditioner: rounding, which
        # differs between the FFT kernels of different CPUs, changes the
        # Krylov basis and the count by a few.
        assert all(abs(k - e) <= max(1, e // 100)
                   for k, e in zip(row, expected)), row
    else:
        # A few steps, each cutting the residual by 10–50×: the count is exact for one
        # build on one kind of CPU (where the last step ends near the tolerance, as for
        # |θ|³ + 0.01 with Strang at n = 512, other rounding can move it by one: the
        # guide, "PCG iteration counts").
        assert row == expected, (name, prec, row)
print("every count is the guide's "
      "(the long unpreconditioned runs to within 1 %)")

# %%
# Bounded with a preconditioner, growing without: from n = 256 to 1024 no preconditioned
# count grows by more than 1, while CG alone on θ² and 1 − cos θ doubles with n (their
# condition numbers grow like n²).
for (name, prec), row in counts.items():
    if prec != "none":
        assert row[-1] <= row[3] + 1, (name, prec, row)
for name in ("θ²", "1 − cos θ"):
    row = counts[name, "none"]
    assert all(1.9 <= b / a <= 2.2 for a, b in zip(row[2:], row[3:])), row
print("preconditioned: bounded in n; "
      "unpreconditioned on θ², 1 − cos θ: doubling with n")

# %%
# The plot
# --------
fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
styles = {"none": "--", "strang": "-", "optimal": "-.", "skew-circulant": "-"}
colours = dict(zip(SYMBOLS, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
for (name, prec), row in counts.items():
    ax = axes[1] if name in ("θ²", "1 − cos θ") else axes[0]
    ax.loglog(SIZES, row, styles[prec], marker="o", markersize=4,
              color=colours[name], label=f"{name}, {prec}")
axes[0].set_title("positive symbols: circulant preconditioners")
axes[1].set_title("a zero at θ = 0: the symbol's skew-circulant")
for ax in axes:
    ax.set_xlabel("n")
    ax.set_xticks(SIZES, [str(n) for n in SIZES])
    ax.legend(fontsize=7, ncol=1)
    ax.grid(True, which="major", linewidth=0.3)
axes[0].set_ylabel("CG iterations to relative residual 1e-7")
fig.tight_layout()
