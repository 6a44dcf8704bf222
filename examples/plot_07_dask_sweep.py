r"""
A parameter sweep on a Dask cluster
===================================

:func:`lambdacirc.sweep` computes the asymptotics of a preset at every λ of an array. On its
own it runs in Rust on all cores; given ``executor=`` (any ``concurrent.futures.Executor``)
it cuts the λ into chunks and submits them to that executor, so the same call runs on a
process pool or on a Dask cluster, with results equal bit for bit to the serial ones.

Here the cluster is a local one inside this process (one worker, one thread: enough to show
the mechanism at no cost); to use a real cluster, connect to its scheduler with
``distributed.Client("tcp://host:8786")`` instead of starting the local one. The sweep is
Darboux with N = 64 agents on the unit circle :math:`\lambda = e^{i\varphi}`, where the
closed form is simple: the dominant eigenvalue is :math:`\mu_0 = (1 + \gamma)/2` with
:math:`\gamma = e^{i\varphi/N}`, so the rate is :math:`\cos(\varphi/2N)` and the rotation
per step :math:`\varphi/2N`, and the next mode is l = ±1, so the gap — the ratio by which the
shape's error shrinks per step — is :math:`\cos((2\pi - |\varphi|)/2N)/\cos(\varphi/2N)`.
The example checks the cluster's results against the serial sweep and against that closed
form.
"""

# %%
# The sweep on the cluster
# ------------------------
import distributed
import matplotlib.pyplot as plt
import numpy as np

import lambdacirc as lc

N = 64
phi = np.linspace(-np.pi, np.pi, 4001)[1:]     # arg λ in (−π, π]
lams = np.exp(1j * phi)
lams[phi == 0] = 1.0              # exactly 1, where the swarm gathers

# in this process, one worker of one thread; the scheduler's web page on
# any free port (so that another cluster on this machine is no conflict)
cluster = distributed.LocalCluster(processes=False, n_workers=1,
                                   threads_per_worker=1,
                                   dashboard_address=":0")
with cluster, distributed.Client(cluster) as client:
    on_cluster = lc.sweep("darboux", lams, n=N,
                          executor=client.get_executor(),
                          chunksize=500)       # 8 tasks
assert cluster.status.name == "closed"
print(f"{len(lams)} values of λ in 8 chunks; fields: {', '.join(on_cluster)}")

# %%
# The same, bit for bit
# ---------------------
serial = lc.sweep("darboux", lams, n=N)
for key, value in serial.items():
    other = on_cluster[key]
    assert value.dtype == other.dtype, key
    assert value.tobytes() == other.tobytes(), key
print("the cluster's arrays are the serial sweep's, byte for byte")

# %%
# Against the closed form
# -----------------------
# Away from λ = 1 (where the swarm gathers at its centroid and its *arrival* is what has a
# shape) the dominant mode is l = 0: rate cos(φ/2N), rotation φ/2N, and a regular polygon,
# except at λ = −1, where modes 0 and 1 tie and the agents lie on an ellipse.
away = phi != 0
rate, rotation = on_cluster["rate"], on_cluster["rotation"]
assert np.allclose(rate[away], np.cos(phi[away] / (2 * N)), rtol=0, atol=1e-15)
assert np.allclose(rotation[away], phi[away] / (2 * N), rtol=0, atol=1e-15)
gap = np.cos((2 * np.pi - np.abs(phi)) / (2 * N)) / np.cos(phi / (2 * N))
single = away & (phi != np.pi)                 # at λ = −1 modes 0 and 1 tie
assert np.allclose(on_cluster["gap"][single], gap[single], rtol=0, atol=1e-15)
formation = on_cluster["formation"]
at_minus_one = phi == np.pi
assert formation[at_minus_one][0] == "ellipse"
assert set(formation[away & ~at_minus_one]) == {"regular_polygon"}
arrival = on_cluster["has_arrival"]
assert arrival[~away].all() and not arrival[away].any()
print("rate, rotation and gap as the closed form on the whole circle; "
      "regular polygons except at ±1")

# %%
# The plot
# --------
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
ax1.semilogy(phi[away], 1 - rate[away], label="sweep on the cluster")
every = phi[away][::200]
ax1.semilogy(every, 1 - np.cos(every / (2 * N)), "o", mfc="none",
             label="1 − cos(φ/2N)")
ax1.set_xlabel("φ = arg λ")
ax1.set_ylabel("1 − rate (how fast the polygon shrinks)")
ax1.legend()
settle = np.log(1e-8) / np.log(on_cluster["gap"][single])
ax2.semilogy(phi[single], settle)
ax2.set_xlabel("φ = arg λ")
ax2.set_ylabel("steps until the shape is within 1e-8")
ax2.set_title("log(1e-8) / log(gap): slowest where modes 0 and 1 nearly tie",
              fontsize=10)
fig.suptitle(f"Darboux, N = {N}, λ on the unit circle: {len(lams)} values "
             "on a Dask cluster")
fig.tight_layout()
