"""The shape of a swarm as it approaches its limit: configurations moved to the limit and
rescaled to a fixed size, so that a formation shrinking onto a point (or growing without bound)
stays visible. This is the data of the third panel of :func:`lambdacirc.plot.three_panel`.

Two scalings: each configuration by its own RMS spread (:func:`normalised_deviation`), or all
of them by the rate ρ = |μ_dominant| of ``lc.asymptotics`` (:func:`rate_scaled`),
D(t) / ρ^(t−T), then by one common factor. The second shows the limiting shape as a fixed
curve even when several dominant modes of equal modulus beat (a tie such as Darboux or
centroid gathering at λ = −1), where the first wobbles.
"""

from __future__ import annotations

import numpy as np

__all__ = ["formation_order", "last_shapes", "normalised_deviation", "rate_scaled"]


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


def _rms_spread(d):
    """The RMS distance of the points of ``d`` (shape (N,)) from their centroid, without
    squaring tiny values (|d| ~ 1e-200 would underflow)."""
    c = d - d.mean()
    scale = float(np.max(np.abs(c))) if c.size else 0.0
    if not scale > 0:
        return 0.0
    return scale * float(np.sqrt(np.mean(np.abs(c / scale) ** 2)))


def rate_scaled(deviations, rate):
    """Consecutive deviations D(t) = P(t) − limit (shape (k, N), oldest first, one step apart)
    divided by ρ^(t−T) (T the last step, ρ = ``rate`` = |μ_dominant|), then all by the RMS
    spread of the last one, so that the last has unit spread.

    The dominant part of D(t) is Σ c_l μ_l^t v_l with every |μ_l| = ρ, so after the division it
    is Σ c_l e^{i t arg μ_l} v_l: its points stay on one fixed curve (an ellipse when two modes
    beat) while each agent moves along it, and its size no longer depends on t. Raises
    ValueError unless ``rate`` is finite and positive, or when a factor ρ^(T−t) leaves double
    precision (a rate far from 1 over many steps).
    """
    dev = np.asarray(deviations, dtype=complex)
    if dev.ndim == 1:
        dev = dev[None, :]
    rate = float(rate)
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"the rate must be finite and positive, got {rate!r}")
    steps_back = np.arange(dev.shape[0] - 1, -1, -1, dtype=float)  # T − t
    # ρ^(T−t) in logs: a rate far below 1 must not underflow to 0 before it multiplies
    logf = steps_back * np.log(rate)
    with np.errstate(over="ignore"):
        factor = np.exp(logf)
    if not np.all(np.isfinite(factor)) or not np.all(factor > 0):
        raise ValueError(f"rate {rate:g} over {dev.shape[0]} steps: the factor rate^(T−t) "
                         "leaves double precision; pass fewer steps")
    spread = _rms_spread(dev[-1])
    if not spread > 0:
        return dev * factor[:, None]
    return dev * (factor / spread)[:, None]


def last_shapes(traj, limit=None, last=5, deviations=None, rate=None):
    """The last configurations of a trajectory as shapes, shape (k, N), oldest first.

    The deviations D(t): without ``deviations``, the last ``k = min(last, T+1)`` rows of
    ``traj`` (shape (T+1, N)) minus ``limit``; with ``deviations`` (shape (k, N) or (N,)),
    those P(t) − limit, computed accurately elsewhere (e.g. by
    :func:`lambdacirc.evolve_modes`, because subtracting a fixed limit from the float64
    trajectory cancels catastrophically). They are rescaled by the ``rate``
    (:func:`rate_scaled`; consecutive steps) when it is given, else each by its own RMS spread
    (:func:`normalised_deviation`).
    """
    if deviations is not None:
        dev = np.asarray(deviations, dtype=complex)
        if dev.ndim == 1:
            dev = dev[None, :]
    else:
        z = np.asarray(traj)
        k = max(1, min(int(last), z.shape[0]))
        dev = z[-k:].astype(complex) - (0 if limit is None else np.asarray(limit))
    if rate is not None:
        return rate_scaled(dev, rate)
    return normalised_deviation(dev)


# Points whose centred spread across the principal axis is at most this fraction of the
# spread along it are taken as collinear by formation_order (a line, not a polygon): a width
# below a thousandth of the length is under a pixel in any figure of this package.
COLLINEAR_RTOL = 1e-3


# The formations (labels of lc.classify) that are curves with two ends, in index order: a
# spiral's agents are c·ζ^k about its centre, so their distance from it grows (or shrinks)
# with k, and index order runs along the arm.
SPIRALS = ("spiral", "elliptic_spiral")


def formation_order(points, formation=None):
    """The order in which to join ``points`` (one configuration (N,)) so that the formation
    they make is what a drawing shows: ``(order, closed)``, ``order`` a permutation of
    0…N−1 and ``closed`` whether the path returns to its start.

    ``formation`` (a label of ``lc.classify``, e.g. the predicted one of
    ``lc.asymptotics``) names the shape when it is known: a spiral (``"spiral"``,
    ``"elliptic_spiral"``) is followed along its arm (index order, open: closing it would draw a chord across the
    spiral); "collinear" along its line, open. Otherwise, and for every closed formation
    (ellipse, regular polygon, irregular), the points are taken by angle about their
    centroid: agents in index order can jump across an ellipse (its agents come in the order
    k·l mod N of the dominant modes), the polygon by angle never crosses itself. Points
    whose spread across their principal axis is at most 1e-3 of that along it
    (``COLLINEAR_RTOL``) are taken along their line whatever the label.
    """
    z = np.asarray(points, dtype=complex).ravel()
    if z.size < 3:
        return np.arange(z.size), z.size > 1
    if formation in SPIRALS:
        return np.arange(z.size), False
    c = z - z.mean()
    scale = float(np.max(np.abs(c)))
    if not scale > 0:
        return np.arange(z.size), True
    xy = np.column_stack((c.real, c.imag)) / scale
    _, sv, vt = np.linalg.svd(xy, full_matrices=False)
    if formation == "collinear" or sv[1] <= COLLINEAR_RTOL * sv[0]:
        along = xy @ vt[0]
        return np.argsort(along, kind="stable"), False
    return np.argsort(np.angle(c), kind="stable"), True
