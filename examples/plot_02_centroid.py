r"""
The paper's centroid-gathering evolutions
=========================================

Each agent moves towards a weighted centroid of the swarm: it keeps a fraction α of its own
position and takes :math:`\beta_F = (1 - \alpha)/(N - 1)` of every other agent's, except that
the agents "behind" it in the cyclic order are weighted by :math:`\lambda\beta_F`. The update
is :math:`P(t+1) = \Phi P(t)` with Φ the λ-circulant of first row
:math:`(\alpha, \beta_F, \dots, \beta_F)` (:func:`lambdacirc.presets.centroid_gathering`).

With λ = 1 every agent sees the true centroid, and the swarm shrinks onto it *keeping its
shape*; λ ≠ 1 breaks the symmetry and the swarm settles into a formation decided by the
spectrum. This example runs the paper's seven centroid cases (α = 0.1, N = 7) with
:func:`lambdacirc.figures.compute`, checks each prediction against the simulation, checks
that the λ = 1 swarm is an exactly shrinking copy of the initial polygon, and draws two of
the paper's figures.
"""

# %%
# Prediction against simulation
# -----------------------------
import numpy as np

import lambdacirc as lc
from lambdacirc import figures, plot

N, ALPHA = 7, 0.1
cases = [c for c in figures.paper_cases(alpha=ALPHA)
         if c["preset"] == "centroid_gathering"]
results = figures.compute(cases, n=N, seed=0)
for case, row, _ in results:
    pred, obs = row["predicted"], row["observed"]
    print(f"λ = {case['lam_text']:>14}: {pred['formation']:>15} at rate "
          f"{pred['compared_rate']:.6f} (observed {obs['formation']} at "
          f"{obs['rate']:.6f})")
    assert row["agree"], case["name"]

# %%
# The spectrum says why: the eigenvalues of the closed form
# :math:`\mu_l = \alpha - \beta_F + \beta_F(\lambda - 1)/(z_l - 1)`, in the order of
# :meth:`lambdacirc.LambdaCirculant.eigenvalues`, match those computed from the first row;
# the largest :math:`|\mu_l|` is the predicted rate.
for case, row, _ in results[1:]:
    op = lc.presets.centroid_gathering(N, ALPHA, case["lam"])
    mu = op.eigenvalues()
    closed = lc.presets.eigenvalues_closed_form(
        "centroid_gathering", N, case["lam"], alpha=ALPHA)
    assert np.allclose(mu, closed, rtol=0, atol=1e-14)
    assert abs(np.abs(mu).max() - row["predicted"]["compared_rate"]) <= 1e-15
print("the closed form holds, and max |μ_l| is the predicted rate")

# %%
# λ = 1: the shape is kept
# ------------------------
# :math:`\Phi = (\alpha - \beta_F) I + \beta_F \mathbf{1}\mathbf{1}^T`, so
# :math:`P(t) - c = (\alpha - \beta_F)^t (P(0) - c)` with c the centroid: every step is the
# initial polygon scaled by :math:`\alpha - \beta_F = -0.05` about the centroid. Computing
# P(t) − centroid from P(t) would cancel to nothing within a few steps; the deviation is
# exact from the modes instead (mode 0 is the centroid, so keep modes 1 … N−1).
p0 = results[0][2]["traj"][0]
op = lc.presets.centroid_gathering(N, ALPHA, 1.0)
beta = (1 - ALPHA) / (N - 1)
for t in (1, 10, 100):
    deviation = lc.evolve_modes(op, p0, t, keep=range(1, N))
    expected = (ALPHA - beta) ** t * (p0 - p0.mean())
    assert np.allclose(deviation, expected, rtol=1e-12, atol=0), t
print(f"P(t) − centroid = ({ALPHA - beta:g})^t (P(0) − centroid), "
      "t = 1, 10, 100")

case, row, extras = results[0]
fig = plot.three_panel(
    extras["traj"], title="Centroid gathering, α = 0.1, λ = 1, N = 7",
    shapes=extras["shapes"], reference=extras["reference"],
    formation=extras["formation"], rate=extras["rate"])

# %%
# λ = −1: an ellipse
# ------------------
# Two modes of equal modulus tie (l = 0 and l = 1), and their sum places the agents on an
# ellipse; the rescaled last steps (right) trace that fixed ellipse while the agents move
# along it.
case, row, extras = next(r for r in results if r[0]["lam_text"] == "-1")
assert row["predicted"]["dominant_modes"] == [0, 1]
assert row["observed"]["formation"] == "ellipse"
fig = plot.three_panel(
    extras["traj"], title="Centroid gathering, α = 0.1, λ = −1, N = 7",
    shapes=extras["shapes"], reference=extras["reference"],
    formation=extras["formation"], rate=extras["rate"])
