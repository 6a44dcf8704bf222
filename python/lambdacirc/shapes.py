"""The shape of a swarm as it approaches its limit: configurations moved to the limit and
rescaled to a fixed size, so that a formation shrinking onto a point (or growing without bound)
stays visible. This is the data of the third panel of :func:`lambdacirc.plot.three_panel`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["last_shapes", "normalised_deviation"]


def normalised_deviation(points, limit=None):
    """``(points − limit) / spread`` with spread the RMS distance of ``points − limit`` from its
    own centroid (so a formation shrinking onto ``limit`` keeps a visible, fixed size).

    ``points`` is one configuration (N,) or several (..., N), each rescaled on its own.
    ``limit`` is a complex number or an array of N positions (default 0). Returns the points
    unchanged if the spread is zero.
    """
    d = np.asarray(points, dtype=complex) - (0 if limit is None else np.asarray(limit))
    c = d - d.mean(axis=-1, keepdims=True)
    # scale first so that tiny configurations (|d| ~ 1e-200) do not underflow when squared
    scale = np.max(np.abs(c), axis=-1, keepdims=True)
    safe = np.where(scale > 0, scale, 1.0)
    spread = scale * np.sqrt(np.mean(np.abs(c / safe) ** 2, axis=-1, keepdims=True))
    return np.where(spread > 0, d / np.where(spread > 0, spread, 1.0), d)


def last_shapes(traj, limit=None, last=5, deviations=None):
    """The last configurations of a trajectory as shapes, shape (k, N), oldest first.

    Without ``deviations``: the last ``k = min(last, T+1)`` rows of ``traj`` (shape (T+1, N))
    through :func:`normalised_deviation` about ``limit``. With ``deviations`` (shape (k, N) or
    (N,)): those deviations P(t) − limit, computed accurately elsewhere (e.g. by
    :func:`lambdacirc.evolve_modes`, because subtracting a fixed limit from the float64
    trajectory cancels catastrophically), rescaled the same way.
    """
    if deviations is not None:
        dev = np.asarray(deviations, dtype=complex)
        if dev.ndim == 1:
            dev = dev[None, :]
        return normalised_deviation(dev)
    z = np.asarray(traj)
    k = max(1, min(int(last), z.shape[0]))
    return normalised_deviation(z[-k:].astype(complex), limit)
