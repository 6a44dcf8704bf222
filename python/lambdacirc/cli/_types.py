"""The argparse ``type=`` converters of the command line: each checks one argument's value
(integers and finite numbers in range, complex numbers and rows, writable paths with a
supported extension, preset names), so a bad value is a usage error before any work."""

from __future__ import annotations

import argparse
import math
import os

from .._parse import parse_complex, parse_row

# The largest --res (grid points per axis) of phase-map.
MAX_PHASE_MAP_RES = 2000


def _int_type(low, name, high=None):
    """An argparse ``type=``: an integer in ``low..high`` (no upper bound when ``high`` is None)."""
    def conv(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if v < low or (high is not None and v > high):
            raise argparse.ArgumentTypeError(f"must be {name}, got {v}")
        return v

    conv.__name__ = name
    return conv


positive_int = _int_type(1, "a positive integer")
nonneg_int = _int_type(0, "a non-negative integer")
agents_int = _int_type(2, "an integer >= 2")  # a preset needs two agents
res_int = _int_type(1, f"an integer in 1..{MAX_PHASE_MAP_RES}", MAX_PHASE_MAP_RES)
# a GIF's frame delay is in hundredths of a second: 100 frames per second at most
fps_int = _int_type(1, "an integer in 1..100", 100)
# matplotlib cannot render text below a few dpi (FreeType: "invalid ppem value" at dpi ≤ 3)
dpi_int = _int_type(10, "an integer >= 10")


def _float_type(name, ok):
    """An argparse ``type=``: a finite float with ``ok(v)``."""
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not (math.isfinite(v) and ok(v)):
            raise argparse.ArgumentTypeError(f"must be {name}, got {text!r}")
        return v

    conv.__name__ = name
    return conv


finite_float = _float_type("a finite number", lambda v: True)
positive_float = _float_type("a positive finite number", lambda v: v > 0)
nonneg_float = _float_type("a non-negative finite number", lambda v: v >= 0)


def complex_arg(text):
    """An argparse ``type=``: :func:`parse_complex`."""
    try:
        return parse_complex(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def row_arg(text):
    """An argparse ``type=``: :func:`parse_row`."""
    try:
        return parse_row(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def check_writable_file(path):
    """Raise ArgumentTypeError unless ``path`` can be created or overwritten: not a directory,
    and its parent an existing, writable directory."""
    if os.path.isdir(path):
        raise argparse.ArgumentTypeError(f"{path!r} is a directory; give a file name")
    parent = os.path.dirname(path) or "."
    if not os.path.isdir(parent):
        why = "is not a directory" if os.path.lexists(parent) else "does not exist"
        raise argparse.ArgumentTypeError(f"cannot write {path!r}: {parent!r} {why}")
    if not os.access(parent, os.W_OK | os.X_OK) or (os.path.lexists(path)
                                                    and not os.access(path, os.W_OK)):
        raise argparse.ArgumentTypeError(f"cannot write {path!r}: permission denied")


def writable_file(text):
    """An argparse ``type=``: a file path that can be written (see ``check_writable_file``)."""
    check_writable_file(text)
    return text


def writable_dir(text):
    """An argparse ``type=``: a directory that exists and is writable, or can be created
    (``os.makedirs``): its nearest existing ancestor is a writable directory."""
    if os.path.isdir(text):
        if not os.access(text, os.W_OK | os.X_OK):
            raise argparse.ArgumentTypeError(f"cannot write into {text!r}: permission denied")
        return text
    if os.path.lexists(text):
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a directory")
    anc = os.path.dirname(os.path.abspath(text))
    while not os.path.lexists(anc):
        anc = os.path.dirname(anc)
    if not os.path.isdir(anc):
        raise argparse.ArgumentTypeError(f"cannot create {text!r}: {anc!r} is not a directory")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"cannot create {text!r} in {anc!r}: permission denied")
    return text


def have_matplotlib():
    import importlib.util

    return importlib.util.find_spec("matplotlib") is not None


def output_file(extensions, plot_extensions=(), allow_empty=False):
    """An argparse ``type=``: a writable file whose extension is one of ``extensions`` (a tuple
    of ".ext", or a callable returning it, evaluated when the argument is parsed); those in
    ``plot_extensions`` (or all when it is ``True``) need matplotlib. ``allow_empty``: "" means
    no file."""
    def conv(text):
        if allow_empty and text == "":
            return text
        exts = extensions() if callable(extensions) else extensions
        ext = os.path.splitext(text)[1].lower()
        if ext not in exts:
            raise argparse.ArgumentTypeError(
                f"unsupported extension {ext or '(none)'!r} in {text!r}; use " + " ".join(exts))
        if (plot_extensions is True or ext in plot_extensions) and not have_matplotlib():
            raise argparse.ArgumentTypeError(
                f"writing {text!r} needs matplotlib (pip install 'lambdacirc[plot]')")
        check_writable_file(text)
        return text

    conv.__name__ = "output file"
    return conv


def image_extensions():
    """The extensions matplotlib's savefig can write (e.g. .png .pdf .svg .jpg), or a default
    list when matplotlib is missing (the missing package is then reported)."""
    try:
        from matplotlib.backend_bases import FigureCanvasBase
    except ImportError:
        return (".png", ".svg", ".pdf")
    return tuple(sorted("." + e for e in FigureCanvasBase.get_supported_filetypes()))


SIMULATE_EXTENSIONS = (".png", ".svg", ".pdf", ".gif", ".csv", ".npz")


def preset_arg(allowed):
    """An argparse ``type=``: a preset among ``allowed`` (:data:`lambdacirc.scenario.PRESETS`
    names)."""
    def conv(text):
        if text not in allowed:
            raise argparse.ArgumentTypeError(
                f"invalid choice: {text!r} (choose from {', '.join(allowed)})")
        return text

    conv.__name__ = "preset"
    return conv
