"""The phase map: the limiting formation of a preset over a grid of complex λ.

For each λ = re + i·im of the grid, ``lc.asymptotics(op, time="discrete")`` of the preset's
operator gives the formation the swarm settles into (that of its *arrival*, P(t) − limit, when
the limit is a fixed point), the rate at which that formation is approached, the main rate and
the convergence. :func:`compute` makes the grid; :func:`shade` turns its rates into the
brightness :func:`lambdacirc.plot.phase_map` draws.

Example::

    from lambdacirc import phase_map, plot
    data = phase_map.compute("darboux", 7, 0.1, -1.5, 1.5, -1.5, 1.5, (61, 61), progress=True)
    plot.phase_map(data, "phase_map.png", shade=phase_map.shade(data["rate"]))
"""

from __future__ import annotations

import numpy as np

import lambdacirc as lc

from ._progress import stepping
from .scenario import make_operator, preset_name

__all__ = ["FORMATIONS", "compute", "shade"]

# The formation labels of lc.classify, from the most to the least symmetric.
FORMATIONS = ("point", "collinear", "regular_polygon", "ellipse", "spiral", "elliptic_spiral", "irregular")


def compute(preset, n, alpha, re_min, re_max, im_min, im_max, res, progress=None):
    """The phase-map grid of ``preset`` ("darboux" or "centroid_gathering", ``alpha`` used by
    the latter) with ``n`` agents over ``re_min..re_max`` × ``im_min..im_max``, ``res`` =
    (points along Re, points along Im).

    Returns a dict (row i = the i-th Im value, column j = the j-th Re value): ``re``, ``im``
    (the axes, lists), ``labels`` (the formation, of the arrival when present; None at λ = 0,
    which has no modal decomposition), ``rate`` (the rate of that formation) and ``main_rate``
    (arrays, NaN at λ = 0), ``convergence`` (lists), ``skipped_lambda_zero`` ([re, im] of the
    λ = 0 points), and ``preset``, ``n``, ``alpha`` (None unless centroid gathering).
    ``progress``: None/False, no bar; True, a bar; or a tqdm bar to advance by one step per Im
    row."""
    preset = preset_name(preset)
    res_re, res_im = res
    re = np.linspace(re_min, re_max, res_re)
    im = np.linspace(im_min, im_max, res_im)
    labels = [[None] * res_re for _ in range(res_im)]
    rate = np.full((res_im, res_re), np.nan)
    main_rate = np.full((res_im, res_re), np.nan)
    conv = [[None] * res_re for _ in range(res_im)]
    skipped = []
    with stepping(progress, res_im, "phase map") as bar:
        for i, y in enumerate(im):
            for j, x in enumerate(re):
                lam = complex(x, y)
                if lam == 0:
                    skipped.append([float(x), float(y)])
                    continue
                op = make_operator(preset, n, lam=lam, alpha=alpha)
                a = lc.asymptotics(op, time="discrete")
                pred = a.arrival if a.arrival is not None else a
                labels[i][j] = pred.formation
                rate[i, j] = pred.rate
                main_rate[i, j] = a.rate
                conv[i][j] = a.convergence
            bar.update(1)
    return {"preset": preset, "n": n, "alpha": alpha if preset == "centroid_gathering" else None,
            "re": re.tolist(), "im": im.tolist(), "labels": labels,
            "rate": rate, "main_rate": main_rate, "convergence": conv, "skipped_lambda_zero": skipped}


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
