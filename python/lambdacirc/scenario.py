"""What a run is made of, from names: the operator of a preset (or of a custom first row) and
the random initial polygon that the command line, the figures and the phase map share.

Preset names are those of :mod:`lambdacirc.presets`: ``darboux``, ``centroid_gathering``,
``cyclic_pursuit``.
"""

from __future__ import annotations

import numpy as np

import lambdacirc as lc

__all__ = ["PRESETS", "make_operator", "preset_name", "random_polygon"]

# The presets by their lambdacirc.presets names, in the order the command line lists them.
PRESETS = ("darboux", "centroid_gathering", "cyclic_pursuit")


def preset_name(name):
    """``name`` when it is one of :data:`PRESETS`; ValueError naming the accepted names
    otherwise."""
    if name in PRESETS:
        return name
    raise ValueError(f"unknown preset {name!r} (expected one of {', '.join(PRESETS)})")


def make_operator(preset, n, lam=1.0, alpha=0.1, rotation=0.0, row=None):
    """The operator of a preset (see :data:`PRESETS`; ``alpha`` is used by centroid gathering,
    ``rotation`` by cyclic pursuit) or, when ``row`` is given, the λ-circulant with that first
    row (``preset`` is then ignored)."""
    if row is not None:
        return lc.LambdaCirculant(np.asarray(row, dtype=complex), lam=complex(lam))
    preset = preset_name(preset)
    if preset == "darboux":
        return lc.presets.darboux(n, complex(lam))
    if preset == "centroid_gathering":
        return lc.presets.centroid_gathering(n, float(alpha), complex(lam))
    return lc.presets.cyclic_pursuit(n, complex(lam), float(rotation))


def random_polygon(n, seed):
    """The initial configuration used everywhere: p0 = x + i·y, x, y standard normal
    (``numpy.random.default_rng(seed)``, x drawn first, then y)."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n)
    y = rng.standard_normal(n)
    return x + 1j * y
