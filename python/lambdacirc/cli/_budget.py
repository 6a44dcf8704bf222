"""The memory budget of a run: the bytes the arguments imply are compared with the machine's
memory before any work, so a run that would not fit is a usage error (exit 2)."""

from __future__ import annotations

import math
import os

from .._format import bytes_text

def memory_budget():
    """The bytes a run may hold: the machine's physical memory, or the process's address-space
    limit (``ulimit -v``) when that is smaller. ``None`` where the platform reports neither."""
    budget = None
    try:
        budget = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        pass
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY and soft > 0:
            budget = soft if budget is None else min(budget, soft)
    except (ImportError, OSError, ValueError):
        pass
    return budget


# Bytes a run holds per agent besides its trajectory: the operator with its scratch and FFT
# plans (at most 32 complex per entry, tests/alloc) and the few N-vectors of the asymptotics.
OPERATOR_BYTES_PER_AGENT = 1024
# Bytes matplotlib holds per plotted point of a trajectory figure (its float copies, the
# Line2D path and the transformed path at draw time), with a margin.
FIGURE_BYTES_PER_POINT = 80


def check_size(parser, what, nbytes, hint):
    """``parser.error`` when ``nbytes`` (an int or inf) exceeds :func:`memory_budget`; the
    message says what needs the memory and ``hint`` what to do instead."""
    budget = memory_budget()
    if budget is None:
        budget = 2 ** 63  # unknown memory: still refuse what no machine can address
    if nbytes > budget:
        size = "more than 8 EiB" if not nbytes < 2.0 ** 63 else bytes_text(nbytes)
        parser.error(f"{what} needs {size}, more than this machine's memory "
                     f"({bytes_text(budget)}); {hint}")


def raster_check(parser, figsize, dpi, what):
    """A raster image of ``figsize`` inches at ``dpi``: matplotlib's Agg renders at most
    65535 pixels per side, and holds 4 bytes per pixel."""
    w, h = (int(math.ceil(s * dpi)) for s in figsize)
    if max(w, h) > 65535:
        parser.error(f"--dpi {dpi}: {what} would be {w} x {h} pixels; matplotlib renders at most "
                     f"65535 per side, so use --dpi <= {int(65535 // max(figsize))}")
    check_size(parser, f"--dpi {dpi}: {what} of {w} x {h} pixels", 4 * w * h, "use a smaller --dpi")
