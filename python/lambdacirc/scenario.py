"""What a run is made of, from names: the operator of a preset (or of a custom first row) and
the random initial polygon that the command line, the figures and the phase map share.

Preset names are those of :mod:`lambdacirc.presets`: ``darboux``, ``centroid_gathering``,
``cyclic_pursuit``.
"""

from __future__ import annotations

import enum

import numpy as np

import lambdacirc as lc

from ._choices import choice

__all__ = ["PRESETS", "Preset", "make_operator", "preset_name", "random_polygon"]



class Preset(enum.Enum):
    """The presets by their :mod:`lambdacirc.presets` names."""

    DARBOUX = "darboux"
    CENTROID_GATHERING = "centroid_gathering"
    CYCLIC_PURSUIT = "cyclic_pursuit"


# The presets' names, in the order the command line lists them.
PRESETS = tuple(p.value for p in Preset)


def preset_name(name):
    """``name`` when it is one of :data:`PRESETS`; ValueError listing the accepted names
    otherwise."""
    return str(choice(Preset, name, "preset").value)


def make_operator(preset, n, lam=1.0, alpha=0.1, rotation=0.0, row=None):
    """The operator of a preset (see :data:`PRESETS`; ``alpha`` is used by centroid gathering,
    ``rotation`` by cyclic pursuit) or, when ``row`` is given, the λ-circulant with that first
    row (``preset`` is then ignored)."""
    if row is not None:
        return lc.LambdaCirculant(np.asarray(row, dtype=complex), lam=complex(lam))
    kind = choice(Preset, preset, "preset")
    if kind is Preset.DARBOUX:
        return lc.presets.darboux(n, complex(lam))
    if kind is Preset.CENTROID_GATHERING:
        return lc.presets.centroid_gathering(n, float(alpha), complex(lam))
    return lc.presets.cyclic_pursuit(n, complex(lam), float(rotation))


def random_polygon(n, seed):
    """The initial configuration used everywhere: p0 = x + i·y, x, y standard normal
    (``numpy.random.default_rng(seed)``, x drawn first, then y)."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n)
    y = rng.standard_normal(n)
    return x + 1j * y
