r"""
The paper's Darboux evolutions
==============================

Seven agents in the plane each move to the midpoint between themselves and the next agent,
and the last agent's neighbour is the first one multiplied by λ: P(t+1) = Φ P(t) with Φ the
λ-circulant of first row (1/2, 1/2, 0, …, 0) (generalised Darboux, or discrete cyclic
pursuit). Its eigenvalues are :math:`\mu_l = (1 + z_l)/2` with :math:`z_l = \gamma e^{-2\pi i l/N}`
and :math:`\gamma = \lambda^{1/N}` the principal root, and the mode of largest :math:`|\mu_l|`
decides the shape the swarm settles into.

This example runs the seven Darboux cases of the paper's figures with the functions behind
``lambdacirc figures``: :func:`lambdacirc.figures.compute` predicts each case's formation
from the spectrum and measures it on the simulated trajectory. It checks that prediction
and simulation agree for every λ, and that the predicted rate is the closed form
:math:`|\mu_0|`.
"""

# %%
# The seven cases
# ---------------
# :func:`lambdacirc.figures.paper_cases` lists the paper's 14 runs; the first seven are the
# Darboux ones (λ = 1, 0.1, −1, ±i, :math:`e^{i\pi/4}/2` and :math:`e^{i5\pi/4}/2`), 100
# iterations each from one random polygon of N = 7 agents.
import matplotlib.pyplot as plt
import numpy as np

from lambdacirc import figures, plot
from lambdacirc.shapes import formation_order

N = 7
cases = [c for c in figures.paper_cases() if c["preset"] == "darboux"]
results = figures.compute(cases, n=N, seed=0)

print(f"{'λ':>14} {'predicted':>15} {'observed':>15} {'rate |μ|':>9} agree")
for case, row, _ in results:
    pred, obs = row["predicted"], row["observed"]
    print(f"{case['lam_text']:>14} {pred['formation']:>15} "
          f"{obs['formation']:>15} {pred['compared_rate']:9.6f} "
          f"{row['agree']}")
    assert row["agree"], case["name"]

# %%
# The rate from the closed form
# -----------------------------
# Away from λ = 1 the dominant mode is l = 0, whose eigenvalue is :math:`(1 + \gamma)/2` with
# the principal root :math:`\gamma = \lambda^{1/7}` (arg λ in (−π, π]); at λ = −1 modes 0 and 1
# tie. The rate the simulation measured is :math:`|\mu_0|` to rounding.
for case, row, _ in results[1:]:
    gamma = case["lam"] ** (1 / N)  # Python's power is the principal root
    closed_form = abs(1 + gamma) / 2
    predicted, observed = row["predicted"], row["observed"]
    assert abs(predicted["compared_rate"] - closed_form) <= 1e-14
    assert abs(observed["rate"] - closed_form) <= 1e-3 * closed_form
print("the rate of every λ ≠ 1 is |1 + λ^(1/7)|/2")

# %%
# λ = i: a regular polygon
# ------------------------
# The figure of the paper (and of ``lambdacirc figures``): the initial polygon and the first
# step, the whole evolution, and the last steps rescaled by the rate :math:`|\mu_0|^t`, which shows
# the limiting shape — here a regular polygon traced as an arc, because the single dominant
# mode :math:`k \mapsto z_0^k` places the agents on a circle, one angle apart.
case, row, extras = next(r for r in results if r[0]["lam_text"] == "i")
fig = plot.three_panel(
    extras["traj"], title="Generalised Darboux, λ = i, N = 7",
    shapes=extras["shapes"], reference=extras["reference"],
    formation=extras["formation"], rate=extras["rate"])
assert row["observed"]["formation"] == "regular_polygon"

# %%
# Every λ at a glance
# -------------------
# The last step of each case, rescaled: the shape the swarm keeps (for λ = 1, the shape of
# its arrival at the centroid, P(t) − limit).
fig, axes = plt.subplots(2, 4, figsize=(10, 5.6))
axes[-1, -1].set_axis_off()               # seven cases, eight places
for ax, (case, row, extras) in zip(axes.flat, results):
    last = extras["shapes"][-1]
    order, closed = formation_order(last, extras["formation"])
    plot.plot_configuration(last[order], ax=ax, closed=closed,
                            color="tab:green")
    ax.plot(last[0].real, last[0].imag, "s", color="black", markersize=4)
    shape = row["predicted"]["formation"].replace("_", " ")
    ax.set_title(rf"$\lambda = {case['lam_tex']}$" + f"\n{shape}", fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
fig.tight_layout()
# sphinx_gallery_thumbnail_number = 2
