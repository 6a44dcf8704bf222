r"""
The λ-plane phase map
=====================

Which formation does a Darboux swarm of N = 7 agents settle into, for every complex λ?
:func:`lambdacirc.phase_map.compute` answers on a grid of λ with one
:func:`lambdacirc.sweep` (the asymptotics of every λ computed in Rust, in parallel), and
:func:`lambdacirc.plot.phase_map` draws it, as ``lambdacirc phase-map`` does. Each point is
coloured by its limiting formation (that of the *arrival* at a fixed limit, for λ = 1),
darker where the formation is approached faster; the dashed curve is where the main rate
crosses 1 (outside it the swarm grows without bound), the stars are the λ of the paper's
figures.

The example checks the grid three ways: the main rate at every point against the closed
form :math:`\max_l |1 + z_l|/2`, a sample of points against :func:`lambdacirc.asymptotics` one λ at
a time, and the formations along the real axis and the unit circle against what the
spectrum predicts there.
"""

# %%
# The grid
# --------
# 61 × 61 values of λ in [−1.5, 1.5]²: a few milliseconds.
import numpy as np

import lambdacirc as lc
from lambdacirc import figures, phase_map, plot

N = 7
data = phase_map.compute("darboux", N, 0.1, -1.5, 1.5, -1.5, 1.5, (61, 61))
re, im = np.array(data["re"]), np.array(data["im"])
lam = re[None, :] + 1j * im[:, None]  # row i is im[i], column j is re[j]
labels = np.array(data["labels"], dtype=object)
named = labels[labels != None].astype(str)  # noqa: E711 (None at λ = 0)
values, counts = np.unique(named, return_counts=True)
print(dict(zip(values.tolist(), counts.tolist())))

# %%
# The main rate against its closed form
# -------------------------------------
# The eigenvalues of the Darboux operator are :math:`\mu_l = (1 + z_l)/2` with
# :math:`z_l = \gamma e^{-2\pi i l/N}` and :math:`\gamma = \lambda^{1/N}` the principal root, so
# the main rate is :math:`\max_l |1 + z_l|/2`.
# numpy's power is the principal root too
gamma = np.where(lam != 0, lam, 1) ** (1 / N)
z = gamma[..., None] * np.exp(-2j * np.pi * np.arange(N) / N)
closed = np.abs(1 + z).max(axis=-1) / 2
main = np.asarray(data["main_rate"])
defined = lam != 0
assert np.allclose(main[defined], closed[defined], rtol=1e-14, atol=0)
print(f"main rate = max_l |1 + z_l|/2 at all {defined.sum()} λ ≠ 0")

# %%
# The grid against one λ at a time
# --------------------------------
# The sweep gives, bit for bit, what :func:`lambdacirc.asymptotics` gives for each λ.
rng = np.random.default_rng(1)
for i, j in rng.integers(0, 61, size=(40, 2)):
    if lam[i, j] == 0:
        continue
    a = lc.asymptotics(lc.presets.darboux(N, lam[i, j]), time="discrete")
    shown = a.arrival if a.arrival is not None else a
    assert labels[i, j] == shown.formation, lam[i, j]
print("40 sampled grid points agree with lc.asymptotics")

# %%
# Where the formations lie
# ------------------------
# On the positive real axis the dominant mode is real: the agents line up (collinear),
# except at λ = 1, where the swarm gathers at its centroid and arrives as an ellipse. On the
# negative real axis two modes tie: an ellipse that spirals in or out (an ellipse exactly at
# λ = −1, where it keeps its size). The grid points on the unit circle (±i, ±0.6 ± 0.8i,
# ±0.8 ± 0.6i: on it to rounding) give a regular polygon, the dominant mode having
# :math:`|z_0| = 1`; everywhere else one complex mode dominates: a spiral.
row0 = labels[np.argmin(np.abs(im)), :]
for x, label in zip(re, row0):
    expected = (None if x == 0 else "ellipse" if abs(x) == 1 else
                "collinear" if x > 0 else "elliptic_spiral")
    assert label == expected, (x, label)
off_axis = lam.imag != 0
on_circle = off_axis & (np.abs(np.abs(lam) - 1) <= 1e-15)
assert on_circle.sum() == 10 and set(labels[on_circle]) == {"regular_polygon"}
assert set(labels[off_axis & ~on_circle]) == {"spiral"}
print(f"real axis, unit circle ({on_circle.sum()} grid points) and the "
      "rest: as predicted")

# %%
# The map
# -------
fig = plot.phase_map(data, shade=phase_map.shade(data["rate"]),
                     marks=figures.FIGURE_LAMBDAS)
