r"""
A pursuit polygon
=================

Six agents in continuous-time cyclic pursuit: each one heads for the next, its velocity
turned by a fixed angle θ, :math:`dP_k/dt = e^{i\theta}(P_{k+1} - P_k)`
(:func:`lambdacirc.presets.cyclic_pursuit`). The eigenvalues are
:math:`\mu_l = e^{i\theta}(z_l - 1)`, and
in continuous time the mode with the largest real part wins.

Without a turn (θ = 0) the agents meet at their centroid. Turned by exactly θ = π/N, mode
l = 1 has :math:`\mu_1 = -2i\sin(\pi/N)`, on the imaginary axis: the swarm settles into a regular
hexagon of fixed size that turns about the centroid forever. A larger turn makes it spiral
outwards. The example checks the predicted eigenvalue, the three verdicts of
:func:`lambdacirc.asymptotics`, and the hexagon's radius and angular speed on the simulated
trajectory.
"""

# %%
# Three turning angles
# --------------------
import matplotlib.pyplot as plt
import numpy as np

import lambdacirc as lc
from lambdacirc import plot

N = 6
rng = np.random.default_rng(3)
p0 = rng.standard_normal(N) + 1j * rng.standard_normal(N)
angles = {"θ = 0": 0.0, "θ = π/N": np.pi / N, "θ = 1.2π/N": 1.2 * np.pi / N}
expected = {"θ = 0": ("point", "converges"),
            "θ = π/N": ("regular_polygon", "bounded"),
            "θ = 1.2π/N": ("regular_polygon", "diverges")}
for name, theta in angles.items():
    op = lc.presets.cyclic_pursuit(N, 1.0, theta)
    a = lc.asymptotics(op, p0, time="continuous")
    print(f"{name:>11}: {a.formation}, {a.convergence}, dominant modes "
          f"{a.dominant_modes}, growth rate {a.rate:+.3g}")
    assert (a.formation, a.convergence) == expected[name], name

# %%
# The hexagon that turns forever
# ------------------------------
# At θ = π/N the centroid (mode 0, :math:`\mu_0 = 0`) stays put and mode 1 has
# :math:`|e^{\mu_1 t}| = 1`, so after the other modes have died out (they decay at least like
# :math:`e^{-0.87 t}` here) every
# agent is at the mode-1 radius from the centroid and the hexagon turns at angular speed
# :math:`|\mu_1| = 2\sin(\pi/6) = 1`.
theta = np.pi / N
op = lc.presets.cyclic_pursuit(N, 1.0, theta)
mu1 = op.eigenvalues()[1]
assert abs(mu1 - (-2j * np.sin(np.pi / N))) <= 1e-15
dt, steps = 0.05, 400                       # t = 0 … 20
traj = lc.trajectory(op, p0, steps=steps, time="continuous", dt=dt)
centroid = p0.mean()
assert np.allclose(traj.mean(axis=1), centroid, rtol=0, atol=1e-13)
# the mode-1 part of P(0): every agent at the same distance from 0
radius = np.abs(lc.evolve_modes(op, p0, 0.0, keep=[1], time="continuous"))
offset = traj[-1] - centroid
# what is left of the other modes at t = 20: e^{−0.87·20} ≈ 3e-8
assert np.allclose(np.abs(offset), radius[0], rtol=1e-6)
turn = np.angle((traj[-1] - centroid) / (traj[-2] - centroid))
assert np.allclose(turn, mu1.imag * dt, rtol=1e-6)
label, _ = lc.classify(offset)
assert label == "regular_polygon"
print(f"at t = 20 every agent is {radius[0]:.6f} from the centroid, turning "
      f"{turn.mean() / dt:+.6f} rad per unit time: a {label}")

# %%
# The three evolutions
# --------------------
fig, axes = plt.subplots(1, 3, figsize=(12, 4.2))
for ax, (name, theta) in zip(axes, angles.items()):
    t_end = 20.0 if theta <= np.pi / N else 8.0
    op = lc.presets.cyclic_pursuit(N, 1.0, theta)
    path = lc.trajectory(op, p0, steps=400, time="continuous",
                         dt=t_end / 400)
    plot.plot_trajectory(path, ax=ax)
    plot.plot_configuration(path[-1], ax=ax, color="black", linewidth=1.0,
                            markersize=3)
    ax.set_title(f"{name}, t = 0 … {t_end:g}", fontsize=10)
    ax.set_xlabel("x = Re P")
    ax.set_ylabel("y = Im P")
fig.tight_layout()
