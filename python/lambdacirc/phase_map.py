"""The phase map: the limiting formation of a preset over a grid of complex λ.

For each λ = re + i·im of the grid, ``lc.asymptotics(op, time="discrete")`` of the preset's
operator gives the formation the swarm settles into (that of its *arrival*, P(t) − limit, when
the limit is a fixed point), the rate at which that formation is approached, the main rate and
the convergence, all computed by one :func:`lambdacirc.sweep` over the grid (on an executor
when given one: threads, processes, a Dask cluster). :func:`compute` makes the grid;
:func:`shade` turns its rates into the brightness :func:`lambdacirc.plot.phase_map` draws.

Example::

    from lambdacirc import phase_map, plot
    data = phase_map.compute("darboux", 7, 0.1, -1.5, 1.5, -1.5, 1.5, (61, 61), progress=True)
    plot.phase_map(data, "phase_map.png", shade=phase_map.shade(data["rate"]))
"""

from __future__ import annotations

import numpy as np

import lambdacirc as lc

from ._progress import stepping
from .scenario import preset_name

__all__ = ["FORMATIONS", "compute", "shade"]

# The formation labels of lc.classify, from the most to the least symmetric.
FORMATIONS = ("point", "collinear", "regular_polygon", "ellipse", "spiral", "elliptic_spiral", "irregular")


def compute(preset, n, alpha, re_min, re_max, im_min, im_max, res, progress=None, executor=None):
    """The phase-map grid of ``preset`` ("darboux" or "centroid_gathering", ``alpha`` used by
    the latter) with ``n`` agents over ``re_min..re_max`` × ``im_min..im_max``, ``res`` =
    (points along Re, points along Im), computed by one :func:`lambdacirc.sweep` over the
    whole grid (``executor``: passed to it, e.g. a Dask client's ``get_executor()``).

    Returns a dict (row i = the i-th Im value, column j = the j-th Re value): ``re``, ``im``
    (the axes, lists), ``labels`` (the formation, of the arrival when present; None at λ = 0,
    which has no modal decomposition), ``rate`` (the rate of that formation) and ``main_rate``
    (arrays, NaN at λ = 0), ``convergence`` (lists), ``skipped_lambda_zero`` ([re, im] of the
    λ = 0 points), and ``preset``, ``n``, ``alpha`` (None unless centroid gathering).
    ``progress``: None/False, no bar; True, a bar; or a tqdm bar to advance by one step per Im
    row (all rows at once, when the sweep returns)."""
    preset = preset_name(preset)
    res_re, res_im = res
    re = np.linspace(re_min, re_max, res_re)
    im = np.linspace(im_min, im_max, res_im)
    # λ = re[j] + i·im[i] at row i, column j, in row-major order (set part by part, so that
    # each λ is exactly complex(re[j], im[i]))
    lam = np.empty((res_im, res_re), dtype=complex)
    lam.real = re[None, :]
    lam.imag = im[:, None]
    with stepping(progress, res_im, "phase map") as bar:
        s = lc.sweep(preset, lam.ravel(), n=n, time="discrete", executor=executor,
                     alpha=alpha if preset == "centroid_gathering" else None)
        bar.update(res_im)
    shape = (res_im, res_re)
    defined = s["defined"].reshape(shape)
    arrival = s["has_arrival"].reshape(shape)
    labels = np.where(arrival, s["arrival_formation"].reshape(shape), s["formation"].reshape(shape))
    rate = np.where(arrival, s["arrival_rate"].reshape(shape), s["rate"].reshape(shape))
    main_rate = s["rate"].reshape(shape)
    conv = s["convergence"].reshape(shape)

    def listed(a):
        return [[str(v) if d else None for v, d in zip(row, drow)] for row, drow in zip(a, defined)]

    skipped = [[float(re[j]), float(im[i])] for i, j in zip(*np.nonzero(~defined))]
    return {"preset": preset, "n": n, "alpha": alpha if preset == "centroid_gathering" else None,
            "re": re.tolist(), "im": im.tolist(), "labels": listed(labels),
            "rate": rate, "main_rate": main_rate, "convergence": listed(conv),
            "skipped_lambda_zero": skipped}


def shade(rate):
    """The brightness of each grid point in [0, 1] from its rate: log rate scaled linearly
    between its 2nd and 98th percentiles over the finite rates (0 = fastest), so a few
    extreme points do not wash out the map; all 1 when there is no spread."""
    rate = np.asarray(rate, dtype=float)
    finite = np.isfinite(rate)
    if not finite.any():
        return np.ones_like(rate)
    lr = np.log(np.where(finite, np.maximum(rate, 1e-300), 1.0))
    lo, hi = np.percentile(lr[finite], [2, 98])
    return np.clip((lr - lo) / (hi - lo), 0, 1) if hi > lo else np.ones_like(lr)
