"""Numbers into text and JSON for the command line and the figures' summaries.

JSON has no complex numbers and no infinities: a complex number becomes ``[re, im]``, NaN
becomes ``null`` and ±inf the strings ``"inf"``/``"-inf"``, so every summary is strict JSON.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["asymptotics_dict", "bytes_text", "complex_pair", "complex_text", "jsonable"]


def complex_pair(z):
    """JSON form of a complex number: [re, im]."""
    z = complex(z)
    return [float(z.real), float(z.imag)]


def _part_text(x, digits):
    """A finite real ``x`` with ``digits`` significant digits ("%g"); -0.0 is "0"."""
    return "0" if x == 0 else f"{x:.{digits}g}"


def complex_text(z, digits=6):
    """A real or complex number as text with ``digits`` significant digits: the one number
    format of the command line and the figures.

    * A real value (or one whose imaginary part is negligible) reads as a real number: "0.5",
      "-1", "1.5e-17"; zero is "0" whatever its signs.
    * A part is negligible when it is at most 10^-digits of the modulus |z|: it does not show at
      this precision. Otherwise both parts are shown, "0.5+2i", "1.3877788e-17+8.3e-17i"
      (however small the modulus: the parts are compared with |z|, not with 1).
    * A unit coefficient of i is left out: "i", "-i", "0.5+i", "2-i".
    * Non-finite parts print as "nan", "inf", "-inf" ("inf+nani"); finite input never
      gives "nan" (|z| is computed without overflow).
    """
    z = complex(z)
    re_, im = z.real, z.imag
    if not (math.isfinite(re_) and math.isfinite(im)):
        return f"{re_:g}" if im == 0 else f"{re_:g}{'+' if not im < 0 else ''}{im:g}i"
    # |z| scaled by the larger part, so huge parts (1e308 + 1e308i) do not overflow to inf
    big = max(abs(re_), abs(im))
    if big == 0:
        return "0"
    small = 10.0 ** (-digits) * big * math.hypot(1.0, min(abs(re_), abs(im)) / big)
    show_re, show_im = abs(re_) > small, abs(im) > small
    if not show_im:
        return _part_text(re_, digits)
    coeff = _part_text(abs(im), digits)
    coeff = "" if coeff == "1" else coeff
    sign = "-" if im < 0 else "+"
    if not show_re:
        return f"{'-' if im < 0 else ''}{coeff}i"
    return f"{_part_text(re_, digits)}{sign}{coeff}i"


def jsonable(v):
    """``v`` with every complex, numpy scalar, array and non-finite float replaced by its
    JSON form (recursively through dicts, lists and tuples)."""
    if isinstance(v, complex):
        return complex_pair(v)
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.complexfloating):
        return complex_pair(v)
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, dict):
        return {k: jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return [jsonable(x) for x in v.tolist()]
    return v


def asymptotics_dict(a):
    """A JSON-friendly dict of a ``lambdacirc.Asymptotics`` object (recursively for arrival)."""
    d = {
        "time": a.time,
        "dominant_modes": list(a.dominant_modes),
        "dominant_eigenvalues": [complex_pair(m) for m in a.dominant_eigenvalues],
        "next_modes": list(a.next_modes),
        "rate": float(a.rate),
        "rotation": float(a.rotation),
        "gap": None if a.gap is None else float(a.gap),
        "convergence": a.convergence,
        "formation": a.formation,
        "fit": jsonable(dict(a.fit)),
        "configuration": [complex_pair(z) for z in np.asarray(a.configuration)],
        "limit": None if a.limit is None else [complex_pair(z) for z in np.asarray(a.limit)],
    }
    d["arrival"] = None if a.arrival is None else asymptotics_dict(a.arrival)
    return d


def bytes_text(b):
    """A byte count as text in binary units: "512 B", "1.5 GiB"."""
    b = float(b)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if b < 1024 or unit == "EiB":
            return f"{b:.0f} {unit}" if unit == "B" else f"{b:.1f} {unit}"
        b /= 1024
