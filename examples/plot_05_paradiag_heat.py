"""
ParaDiag: the heat equation, all time steps at once
===================================================

Backward Euler for u_t = u_xx on (0, 1) with zero boundary values, N_x = 127 interior
points and N_t = 64 steps of Δt = 1/64, is one linear system K U = F for all 64 steps
together, K = I ⊗ (I + ΔtA) − Σ ⊗ I (Σ the down-shift in time). ParaDiag preconditions it
with P_α, the same system with α in the upper-right corner of the time part: an
α-circulant, diagonalised by a scaled FFT along time, so P_α⁻¹ is 64 independent shifted
spatial solves. :func:`lambdacirc.paradiag.integrate` builds K and P_α from the scheme
and solves with GMRES.

The example checks the all-at-once solution against stepping one step after the other,
compares the GMRES iteration counts with the table of the ParaDiag guide, and shows how
the choice of α trades the preconditioner's accuracy (P_α → K as α → 0) against its
round-off (the time transform's condition number grows like 1/α).
"""

# %%
# The solve
# ---------
import matplotlib.pyplot as plt
import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

import lambdacirc as lc

n_x, n_t = 127, 64
h, dt = 1 / (n_x + 1), 1 / n_t
x = np.arange(1, n_x + 1) * h
ones = np.ones(n_x)
A = (sp.diags([-ones[1:], 2 * ones, -ones[1:]], [-1, 0, 1])
     / h**2).tocsc()                      # the 3-point −u_xx
u0 = x * (1 - x)

res = lc.paradiag.integrate(None, A, u0, 1.0, n_t, alpha=1e-4, rtol=1e-12)
print(f"{res.iterations} GMRES iterations, relative residual "
      f"{res.residual:.1e}, U of shape {res.U.shape} (row n: u(t_(n+1)))")

# %%
# Against sequential time stepping: (I + ΔtA) u_(n+1) = u_n, 64 sparse solves in a row.
# K is well conditioned (backward Euler damps), so a residual of 1e-12 leaves an error of
# the same order; the bound asserted, 1e-10, also covers the round-off floor of P_α, about
# 50·ε/α ≈ 1e-10 at α = 1e-4.
step = splu((sp.identity(n_x) + dt * A).tocsc())
U = np.empty((n_t, n_x))
u = u0
for n in range(n_t):
    U[n] = u = step.solve(u)
error = np.abs(res.U - U).max() / np.abs(U).max()
assert res.converged and error <= 1e-10
print(f"all at once against one step after the other: {error:.1e} "
      "(max norm, relative)")

fig, ax = plt.subplots(figsize=(6.4, 4))
for n in (0, 7, 15, 31, 63):
    ax.plot(x, res.U[n], label=f"t = {res.t[n]:.3f}")
ax.plot(x, u0, "k--", linewidth=0.8, label="t = 0")
ax.set_xlabel("x")
ax.set_ylabel("u(x, t)")
ax.set_title("Backward Euler, 64 steps solved at once (ParaDiag, α = 1e-4)")
ax.legend(fontsize=8)
fig.tight_layout()

# %%
# Iterations against α
# --------------------
# The GMRES iteration counts of the guide's table for this problem (backward Euler, N_t =
# 64, rtol 1e-10): 2 for α = 0.1 and 0.01, 3 for 1e-4 and 1e-8. The stationary iteration
# U ← U + P_α⁻¹(F − KU) shows why α is chosen small but not too small: its first step
# reduces the residual by a factor q(α) that falls like α (P_α⁻¹K = I + O(α)) until the
# round-off of the time transform, growing like ε/α, takes over.
alphas = 10.0 ** -np.arange(0, 13)
gmres_its, contraction = [], []
for alpha in alphas:
    g = lc.paradiag.integrate(None, A, u0, 1.0, n_t, alpha=alpha, rtol=1e-10)
    s = lc.paradiag.integrate(None, A, u0, 1.0, n_t, alpha=alpha, rtol=1e-10,
                              method="stationary")
    gmres_its.append(g.iterations)
    contraction.append(s.residuals[1] / s.residuals[0])
    print(f"α = {alpha:.0e}: GMRES {g.iterations} iterations, stationary "
          f"{s.iterations} steps, first-step contraction "
          f"{contraction[-1]:.1e}")
its = dict(zip(alphas, gmres_its))
guide_table = {1e-1: 2, 1e-2: 2, 1e-4: 3, 1e-8: 3}
assert all(its[a] == k for a, k in guide_table.items()), its
q = np.array(contraction)
rho = q[:4] / alphas[:4]          # q ≈ ρα while the round-off is negligible
assert np.ptp(rho) <= 0.01 * rho.mean()
best = alphas[np.argmin(q)]
assert q[alphas == 1e-5][0] < min(q[alphas == 1e-3][0], q[alphas == 1e-7][0])
print(f"q(α) = {rho.mean():.3e}·α for α ≥ 1e-3; smallest at α = {best:.0e}")

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
ax1.semilogx(alphas, gmres_its, "o-", label="GMRES iterations")
ax1.semilogx(list(guide_table), list(guide_table.values()), "s",
             mfc="none", markersize=10, color="tab:red",
             label="the guide's table")
ax1.set_ylim(0, 5)
ax1.set_xlabel("α")
ax1.set_ylabel("iterations to rtol 1e-10")
ax1.legend()
ax1.invert_xaxis()
ax2.loglog(alphas, q, "o-", label="measured ‖r₁‖ / ‖r₀‖")
ax2.loglog(alphas, rho.mean() * alphas, ":", color="gray",
           label=f"{rho.mean():.3g}·α")
ax2.loglog(alphas, q[-1] * alphas[-1] / alphas, "--", color="gray",
           label="∝ 1/α (round-off)")
ax2.set_ylim(1e-11, 1)
ax2.set_xlabel("α")
ax2.set_ylabel("stationary iteration, first step: ‖r₁‖ / ‖r₀‖")
ax2.legend()
ax2.invert_xaxis()
fig.suptitle("ParaDiag for the heat equation: the choice of α")
fig.tight_layout()
# sphinx_gallery_thumbnail_number = 2
