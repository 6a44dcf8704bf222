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


def complex_text(z, digits=6):
    """A complex number as short text with ``digits`` significant digits: "0.5", "2i",
    "1+2i"; a part below 10^-(digits+3) of |z| is left out."""
    z = complex(z)
    if abs(z.imag) < 10 ** (-digits - 3) * max(1.0, abs(z)):
        return f"{z.real:.{digits}g}"
    if abs(z.real) < 10 ** (-digits - 3) * max(1.0, abs(z)):
        return f"{z.imag:.{digits}g}i"
    return f"{z.real:.{digits}g}{z.imag:+.{digits}g}i"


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
