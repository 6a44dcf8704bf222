"""The ``lambdacirc`` command-line tool (also ``python -m lambdacirc``).

Subcommands
-----------
figures    every figure of Oggier & Bruckstein's paper + summary.md / summary.json (prediction
           from the spectrum vs what the simulation shows); exit 1 if one case disagrees
simulate   one run of a preset or a custom first row; writes .png/.svg/.pdf (three panels),
           .gif (animation), .csv (step,agent,x,y) or .npz (t, positions)
spectrum   eigenvalues, dominant modes and the asymptotic summary (text or --json)
phase-map  limiting formation over a grid of complex λ, shaded by the rate

This module is the command line only: the arguments, their checks and the exit status. The
work is done by the library: :mod:`lambdacirc.figures` (the paper's experiment),
:mod:`lambdacirc.phase_map` (the grid), :mod:`lambdacirc.plot` (drawing) and the Rust core.
Positions are complex numbers x + iy. Plotting needs matplotlib
(``pip install lambdacirc[plot]``). Presets are named as in :mod:`lambdacirc.presets`
(``darboux``, ``centroid_gathering``, ``cyclic_pursuit``); ``centroid`` and ``pursuit`` still
work for one release, with a note on stderr.

Errors and exit status
----------------------
Every argument is checked by its argparse ``type=`` (integers and finite numbers in range,
``--lam``/``--row`` by :func:`parse_complex`, output paths writable with a supported extension),
and how the arguments combine is checked before any work (mutually exclusive options by
argparse); both are usage errors (exit 2, the message names the argument and its value). So is
a run whose arrays would not fit: the bytes it holds (trajectory, figure points, GIF frames,
operator) are computed from the arguments and compared with :func:`memory_budget` (physical
memory, or ``ulimit -v`` when smaller). A run whose positions leave the double range (the core
refuses the trajectory) is a usage error too, reported before anything is written, with the
steps that fit. ``main`` is the one place that reports errors raised during a run:

====  ===========================================================================
0     success
1     ``figures``: a spectral prediction disagrees with the simulation
2     usage error (argparse), decided before any work
3     I/O error while writing the results (disk full, permission): one line on stderr
4     out of memory during the run (``MemoryError``): one line on stderr
130   interrupted (Ctrl-C, SIGINT): ``lambdacirc: interrupted`` and no traceback
====  ===========================================================================

A progress bar (tqdm: elapsed and remaining time, as wide as the terminal less one column)
covers the computation and the drawing on stderr; when stderr is not a terminal, a plain line
at each tenth of a long run takes its place (:mod:`lambdacirc._progress`); ``--quiet`` silences
both. Every command that writes files ends with one line per file on stdout, e.g.
``wrote run.gif (1001 frames, 320x320)``, whatever stderr is.
"""

from __future__ import annotations

import argparse
import cmath
import csv
import json
import math
import os
import re
import sys

import numpy as np

import lambdacirc as lc

from . import _progress, figures, phase_map
from ._format import asymptotics_dict, bytes_text, complex_pair, complex_text, jsonable
from ._parse import LOG_MAX, parse_complex, parse_row, read_positions
from .scenario import PRESET_ALIASES, PRESETS, make_operator, preset_name, random_polygon

# ----------------------------------------------------------------------------------------------
# exit codes
# ----------------------------------------------------------------------------------------------

EXIT_OK = 0
EXIT_DISAGREE = 1  # figures: a spectral prediction disagrees with its simulation
EXIT_USAGE = 2  # argparse's code: a bad argument, decided before any work
EXIT_IO = 3  # an I/O error while writing the results (disk full, permission, ...)
EXIT_MEMORY = 4  # the run needed more memory than it could get (after the size checks passed)
EXIT_INTERRUPTED = 130  # Ctrl-C (SIGINT): 128 + 2, the shell's convention



def exit_codes_epilog(command=None):
    """The "exit status" table of ``command``'s help (of the whole program when None): only
    the codes that command can return (1 is figures' alone; spectrum writes no file)."""
    rows = [(EXIT_OK, "success")]
    if command in (None, "figures"):
        rows.append((EXIT_DISAGREE, ("figures: " if command is None else "")
                     + "a spectral prediction disagrees with the simulation"))
    rows.append((EXIT_USAGE, "usage error: a bad argument, or a run whose arrays would exceed "
                 "the physical memory (or ulimit -v when smaller); decided before any work"))
    rows.append((EXIT_IO, "I/O error while printing the results (e.g. stdout on a full disk)"
                 if command == "spectrum" else
                 "I/O error while writing the results (disk full, permission denied, ...)"))
    rows.append((EXIT_MEMORY, "out of memory during the run"))
    rows.append((EXIT_INTERRUPTED, "interrupted (Ctrl-C)"))
    return "exit status:\n" + "\n".join(f"  {code:<4} {text}" for code, text in rows)


# The whole program's table (``lambdacirc --help``).
EXIT_CODES_EPILOG = exit_codes_epilog()

# The largest --res (grid points per axis) of phase-map.
MAX_PHASE_MAP_RES = 2000

# ----------------------------------------------------------------------------------------------
# argument types
# ----------------------------------------------------------------------------------------------


class _Formatter(argparse.HelpFormatter):
    """argparse's formatter, but each line of a description/epilog is wrapped on its own, and
    an indented line ("  2    usage error: ...") wraps under its second column (so the
    exit-status table keeps its rows)."""

    def _fill_text(self, text, width, indent):
        import textwrap

        out = []
        for line in text.splitlines():
            col = re.match(r"\s+\S+\s+", line) if line[:1].isspace() else None
            out.append(textwrap.fill(line.strip(), width,
                                     initial_indent=indent + line[:len(line) - len(line.lstrip())],
                                     subsequent_indent=indent + " " * (col.end() if col else 0)))
        return "\n".join(out)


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


def _check_writable_file(path):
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
    """An argparse ``type=``: a file path that can be written (see ``_check_writable_file``)."""
    _check_writable_file(text)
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


def _have_matplotlib():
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
        if (plot_extensions is True or ext in plot_extensions) and not _have_matplotlib():
            raise argparse.ArgumentTypeError(
                f"writing {text!r} needs matplotlib (pip install 'lambdacirc[plot]')")
        _check_writable_file(text)
        return text

    conv.__name__ = "output file"
    return conv


def _image_extensions():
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
    names), or a deprecated alias of one (returned as given; :class:`PresetAction` resolves
    it)."""
    def conv(text):
        if PRESET_ALIASES.get(text, text) not in allowed:
            raise argparse.ArgumentTypeError(
                f"invalid choice: {text!r} (choose from {', '.join(allowed)})")
        return text

    conv.__name__ = "preset"
    return conv


class PresetAction(argparse.Action):
    """Store the :mod:`lambdacirc.presets` name of a ``--preset``; a deprecated short name
    (``centroid``, ``pursuit``) is stored as the name it stands for, with a note on stderr."""

    def __call__(self, parser, namespace, values, option_string=None):
        name = preset_name(values, warn=False)
        if name != values:
            _say(f"{option_string} {values} is deprecated; use {option_string} {name}")
        setattr(namespace, self.dest, name)


def _preset_option(p, allowed, default, help):
    """Add ``--preset`` with the choices ``allowed`` (aliases accepted); ``help`` follows the
    list of choices."""
    p.add_argument("--preset", type=preset_arg(allowed), action=PresetAction, default=default,
                   metavar="PRESET", help=", ".join(allowed[:-1]) + f" or {allowed[-1]}: " + help)


# ----------------------------------------------------------------------------------------------
# work sizes (argument checks: a run that would not fit is a usage error)
# ----------------------------------------------------------------------------------------------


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


def _check_size(parser, what, nbytes, hint):
    """``parser.error`` when ``nbytes`` (an int or inf) exceeds :func:`memory_budget`; the
    message says what needs the memory and ``hint`` what to do instead."""
    budget = memory_budget()
    if budget is None:
        budget = 2 ** 63  # unknown memory: still refuse what no machine can address
    if nbytes > budget:
        size = "more than 8 EiB" if not nbytes < 2.0 ** 63 else bytes_text(nbytes)
        parser.error(f"{what} needs {size}, more than this machine's memory "
                     f"({bytes_text(budget)}); {hint}")


def _raster_check(parser, figsize, dpi, what):
    """A raster image of ``figsize`` inches at ``dpi``: matplotlib's Agg renders at most
    65535 pixels per side, and holds 4 bytes per pixel."""
    w, h = (int(math.ceil(s * dpi)) for s in figsize)
    if max(w, h) > 65535:
        parser.error(f"--dpi {dpi}: {what} would be {w} x {h} pixels; matplotlib renders at most "
                     f"65535 per side, so use --dpi <= {int(65535 // max(figsize))}")
    _check_size(parser, f"--dpi {dpi}: {what} of {w} x {h} pixels", 4 * w * h, "use a smaller --dpi")


def _growth_hint(op, tm, p0):
    """Why and when the positions overflow double precision: the dominant eigenvalue (|μ| per
    step, or Re μ per unit time) and the largest |p0| give the time the run can last."""
    eig = np.asarray(op.eigenvalues())
    start = float(np.max(np.abs(p0))) if len(p0) else 0.0
    room = LOG_MAX - (math.log(start) if start > 0 else 0.0)
    if tm == "discrete":
        rho = float(np.max(np.abs(eig)))
        if rho > 1:
            return (f"the dominant |μ| is {rho:.4g} per step, so the positions leave the double "
                    f"range after about {room / math.log(rho):.3g} steps")
    else:
        rate = float(np.max(eig.real))
        if rate > 0:
            return (f"the dominant Re μ is {rate:.4g} per unit time, so the positions leave the "
                    f"double range after about t = {room / rate:.4g}")
    return "use a shorter run"


# ----------------------------------------------------------------------------------------------
# the parser
# ----------------------------------------------------------------------------------------------


def _add_operator_args(p, presets=PRESETS):
    source = p.add_mutually_exclusive_group()
    _preset_option(source, presets, None,
                   "the built-in interaction, named as in lambdacirc.presets (default: darboux "
                   "unless --row is given; centroid and pursuit are deprecated names)")
    source.add_argument("--row", type=row_arg, default=None,
                        help='custom first row, comma-separated, complex allowed: "0.5,0.5,0,0", '
                             '"1+2j,0,-1" (default: none, the preset\'s row)')
    p.add_argument("--lam", type=complex_arg, default="1",
                   help='the factor λ (complex: "-1", "i", "1+2j", "exp(1j*pi/4)/2"; '
                        'default: %(default)s)')
    p.add_argument("--alpha", type=finite_float, default=0.1,
                   help="α of centroid gathering (default: %(default)s)")
    p.add_argument("--rotation", type=finite_float, default=0.0,
                   help="rotation θ of cyclic pursuit in radians (default: %(default)s)")
    p.add_argument("--n", type=positive_int, default=None,
                   help="number of agents N (default: 7, or the length of --row/--positions)")
    p.add_argument("--time", choices=("discrete", "continuous"), default=None,
                   help="time model: discrete or continuous (default: continuous for "
                        "cyclic_pursuit, discrete otherwise)")
    start = p.add_mutually_exclusive_group()
    start.add_argument("--seed", type=nonneg_int, default=None,
                       help="seed of the random initial polygon (default: 0)")
    start.add_argument("--positions", default=None, metavar="CSV",
                       help="CSV file of initial positions, columns x,y (default: none, a "
                            "random polygon)")


def build_parser():
    """The argparse parser of the ``lambdacirc`` command. Every argument's value is checked by
    its ``type=`` (numbers finite and in range, output paths writable with a supported
    extension), so a bad value is a usage error (exit 2) before any work. Each subcommand's
    namespace carries ``handler`` (the function that runs it) and ``command_parser`` (its
    parser, for its usage errors)."""
    parser = argparse.ArgumentParser(
        prog="lambdacirc", formatter_class=_Formatter, epilog=EXIT_CODES_EPILOG,
        description="λ-factor circulant swarm dynamics: the paper's figures, simulations, spectra "
                    "and phase maps (Oggier & Bruckstein, 'On cyclic and nearly cyclic multiagent "
                    "interactions in the plane').")
    parser.add_argument("--version", action="version", version=f"lambdacirc {lc.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    def common(command):
        return dict(formatter_class=_Formatter, epilog=exit_codes_epilog(command))

    f = sub.add_parser("figures", help="all figures of the paper + summary.md/summary.json",
                       description="Regenerate every figure of the paper (N agents, random "
                                   "initial polygon) and check the spectral prediction against the "
                                   "simulation; exit 1 if a case disagrees.", **common("figures"))
    f.add_argument("--out", type=writable_dir, default="figures",
                   help="output directory, created if needed (default: %(default)s)")
    f.add_argument("--n", type=agents_int, default=7,
                   help="number of agents N (default: %(default)s)")
    f.add_argument("--seed", type=nonneg_int, default=0,
                   help="seed of the random initial polygon (default: %(default)s)")
    f.add_argument("--format", choices=("png", "svg", "pdf"), default="png",
                   help="file format of the figures: png, svg or pdf (default: %(default)s)")
    f.add_argument("--dpi", type=dpi_int, default=100,
                   help="resolution of png figures in dots per inch, at least 10 "
                        "(default: %(default)s)")
    f.add_argument("--alpha", type=finite_float, default=0.1,
                   help="α of the centroid-gathering cases (default: %(default)s)")
    f.add_argument("--quiet", action="store_true", help="no progress on stderr")
    f.set_defaults(handler=_cmd_figures, command_parser=f)

    s = sub.add_parser("simulate", help="simulate one run and write a figure, GIF, CSV or NPZ",
                       description="Simulate a preset or a custom first row. Output by extension "
                                   "of --out: .png/.svg/.pdf (three-panel figure), .gif (animation), "
                                   ".csv (step,agent,x,y), .npz (arrays t, positions).",
                       **common("simulate"))
    _add_operator_args(s)
    length = s.add_mutually_exclusive_group()
    length.add_argument("--steps", type=nonneg_int, default=None,
                        help="number of steps (default: 100)")
    length.add_argument("--t-end", type=nonneg_float, default=None,
                        help="continuous time: final time (default: none, --steps samples)")
    s.add_argument("--dt", type=positive_float, default=None,
                   help="continuous time: sampling step (default: 0.1; discrete time: 1)")
    s.add_argument("--out", type=output_file(SIMULATE_EXTENSIONS, (".png", ".svg", ".pdf", ".gif")),
                   default=None, help="output file (.png .svg .pdf .gif .csv .npz; default: "
                                      "none, a short text summary is printed)")
    s.add_argument("--fps", type=fps_int, default=20,
                   help="frames per second of a .gif, at most 100 (default: %(default)s)")
    s.add_argument("--last", type=positive_int, default=5,
                   help="last steps shown rescaled in panel 3 of a figure (default: %(default)s)")
    s.add_argument("--dpi", type=dpi_int, default=100,
                   help="resolution of a .png figure in dots per inch, at least 10 "
                        "(default: %(default)s; a .gif is 320 x 320 pixels)")
    s.add_argument("--quiet", action="store_true", help="no progress on stderr")
    s.set_defaults(handler=_cmd_simulate, command_parser=s)

    sp = sub.add_parser("spectrum", help="eigenvalues, dominant modes and asymptotics",
                        description="Eigenvalues, dominant modes and the asymptotic summary "
                                    "(lc.asymptotics; generic p0 unless --seed/--positions).",
                        **common("spectrum"))
    _add_operator_args(sp)
    sp.add_argument("--json", action="store_true", help="print JSON instead of text")
    sp.set_defaults(handler=_cmd_spectrum, command_parser=sp)

    pm = sub.add_parser("phase-map", help="limiting formation over a grid of complex λ",
                        description="Colour a grid of complex λ by the limiting formation of "
                                    "lc.asymptotics(op, time='discrete') (of the arrival when the "
                                    "limit is a fixed point), shaded by the rate. λ = 0 is skipped.",
                        **common("phase-map"))
    _preset_option(pm, ("darboux", "centroid_gathering"), "darboux",
                   "the interaction (default: %(default)s; centroid is a deprecated name)")
    pm.add_argument("--alpha", type=finite_float, default=0.1,
                    help="α of centroid gathering (default: %(default)s)")
    pm.add_argument("--n", type=agents_int, default=7,
                    help="number of agents N (default: %(default)s)")
    pm.add_argument("--re-min", type=finite_float, default=-1.5,
                    help="smallest Re λ of the grid (default: %(default)s)")
    pm.add_argument("--re-max", type=finite_float, default=1.5,
                    help="largest Re λ of the grid (default: %(default)s)")
    pm.add_argument("--im-min", type=finite_float, default=-1.5,
                    help="smallest Im λ of the grid (default: %(default)s)")
    pm.add_argument("--im-max", type=finite_float, default=1.5,
                    help="largest Im λ of the grid (default: %(default)s)")
    pm.add_argument("--res", type=res_int, default=121,
                    help=f"grid points per axis, at most {MAX_PHASE_MAP_RES} "
                         "(default: %(default)s)")
    pm.add_argument("--out", type=output_file(_image_extensions, True, allow_empty=True),
                    default="phase_map.png",
                    help='image file, any format matplotlib writes (default: %(default)s; '
                         '"" for none)')
    pm.add_argument("--json", type=writable_file, default=None, metavar="PATH",
                    help="also write the grid as JSON to PATH (default: none)")
    pm.add_argument("--dpi", type=dpi_int, default=100,
                    help="resolution of a raster image in dots per inch, at least 10 "
                         "(default: %(default)s)")
    pm.add_argument("--quiet", action="store_true", help="no progress on stderr")
    pm.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="compute the grid on the Dask cluster whose scheduler is at ADDRESS "
                         "(e.g. tcp://10.0.0.5:8786; needs lambdacirc[dask]; default: none, "
                         "computed in this process)")
    pm.set_defaults(handler=_cmd_phase_map, command_parser=pm)
    return parser


# ----------------------------------------------------------------------------------------------
# the commands
# ----------------------------------------------------------------------------------------------


def _operator_from_args(parser, args):
    """Check how the operator arguments combine; return (op, time, p0 or None, description)."""
    lam, row = args.lam, args.row
    p0 = None
    if args.positions is not None:
        try:
            p0 = read_positions(args.positions)
        except (OSError, ValueError) as exc:
            parser.error(f"bad --positions: {exc}")
    if row is not None:
        n = len(row)
        if args.n is not None and args.n != n:
            parser.error(f"--n {args.n} does not match the {n} entries of --row")
    elif p0 is not None:
        n = len(p0)
        if args.n is not None and args.n != n:
            parser.error(f"--n {args.n} does not match the {n} positions of --positions")
    else:
        n = 7 if args.n is None else args.n
    if p0 is not None and len(p0) != n:
        parser.error(f"--positions has {len(p0)} agents but the operator has N = {n}")
    preset = None if row is not None else (args.preset or "darboux")
    if preset is not None and n < 2:
        parser.error(f"--n must be at least 2 for the {preset} preset, got {n}")
    _check_size(parser, f"--n {n}: the operator", n * OPERATOR_BYTES_PER_AGENT, "use a smaller --n")
    try:
        op = make_operator(preset, n, lam=lam, alpha=args.alpha, rotation=args.rotation, row=row)
    except (ValueError, TypeError) as exc:
        parser.error(f"cannot build the operator: {exc}")
    tm = args.time or ("continuous" if preset == "cyclic_pursuit" else "discrete")
    if preset is not None:
        desc = {"darboux": "generalised Darboux",
                "centroid_gathering": f"centroid gathering α = {args.alpha:g}",
                "cyclic_pursuit": f"cyclic pursuit θ = {args.rotation:g}"}[preset]
    else:
        desc = "row (" + ", ".join(complex_text(z, 4) for z in row) + ")"
    desc += f", λ = {complex_text(lam, 4)}, N = {n}"
    return op, tm, p0, desc


def _interruptible(fn, *args, **kw):
    """``fn(*args, **kw)`` in a worker thread while the main thread waits: the core releases
    the GIL during long calls but does not poll for signals, so without this Ctrl-C would act
    only when the call returns. The result is the same call's; its exception is re-raised
    here."""
    import threading

    box = {}

    def work():
        try:
            box["value"] = fn(*args, **kw)
        except BaseException as exc:  # handed to the main thread, which reports it
            box["error"] = exc

    worker = threading.Thread(target=work, name="lambdacirc-work", daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(0.25)  # a signal interrupts the wait; KeyboardInterrupt leaves here
    if "error" in box:
        raise box["error"]
    return box["value"]


def _worker_alive():
    """Whether an :func:`_interruptible` worker is still running (after Ctrl-C)."""
    import threading

    return any(t.name == "lambdacirc-work" and t.is_alive() for t in threading.enumerate())


def _operator_args_text(args):
    """The operator arguments as given, e.g. "--preset centroid_gathering --alpha 1e+308
    --lam 1" (for messages about the run they define)."""
    if args.row is not None:
        parts = ["--row " + ",".join(complex_text(z, 6) for z in args.row)]
    else:
        preset = args.preset or "darboux"
        parts = [f"--preset {preset}"]
        if preset == "centroid_gathering":
            parts.append(f"--alpha {args.alpha:g}")
        if preset == "cyclic_pursuit":
            parts.append(f"--rotation {args.rotation:g}")
    parts.append(f"--lam {complex_text(args.lam, 6)}")
    return " ".join(parts)


def _simulate_plan(parser, args, tm, n):
    """Check how the simulate arguments combine and that the run fits in memory, before any
    work: return (steps, dt, ext)."""
    if tm == "discrete":
        if args.t_end is not None:
            parser.error("--t-end is for --time continuous; use --steps in discrete time")
        if args.dt is not None and args.dt != 1:
            parser.error("--dt is for --time continuous")
        steps = 100 if args.steps is None else args.steps
        dt = 1.0
        what = f"--steps {steps}"
        hint = "use fewer --steps"
    else:
        dt = 0.1 if args.dt is None else args.dt
        if args.t_end is not None:
            ratio = args.t_end / dt  # may be inf (t_end = 1e300, dt = 1e-10)
            steps = int(round(ratio)) if ratio < 2.0 ** 62 else math.inf
            what = f"--t-end {args.t_end:g} with --dt {dt:g} ({ratio:.4g} samples)"
            hint = "use a smaller --t-end or a larger --dt"
        else:
            steps = 100 if args.steps is None else args.steps
            what = f"--steps {steps}"
            hint = "use fewer --steps"
    ext = None if args.out is None else os.path.splitext(args.out)[1].lower()
    frames = steps + 1
    # the trajectory (16 B per agent and step) and its times (8 B per step), held at once
    nbytes = frames * (16 * n + 8)
    if ext in (".png", ".svg", ".pdf"):
        nbytes += frames * n * FIGURE_BYTES_PER_POINT
        if ext == ".png":
            from . import plot

            _raster_check(parser, plot.THREE_PANEL_FIGSIZE, args.dpi, "the figure")
    elif ext == ".gif":
        from . import plot

        nbytes += plot.animation_bytes(frames)
        hint += ", or write .csv/.npz (a GIF holds every frame in memory)"
    else:
        hint += ", or call lc.evolve(op, p0, t) in Python for the times you need"
    _check_size(parser, f"{what}: a run of {frames:.6g} configurations of N = {n}", nbytes, hint)
    return steps, dt, ext


def _cmd_simulate(parser, args):
    op, tm, p0, desc = _operator_from_args(parser, args)
    n = op.n
    if p0 is None:
        p0 = random_polygon(n, 0 if args.seed is None else args.seed)
    steps, dt, ext = _simulate_plan(parser, args, tm, n)

    t = np.arange(steps + 1) * dt
    # steps: the trajectory, the prediction, then the frames of a GIF or one for any other file
    total = 2 + (steps + 1 if ext == ".gif" else int(ext is not None))
    with _progress.bar(total, "simulate", quiet=args.quiet) as bar:
        bar.set_postfix_str("trajectory")
        try:
            traj = np.asarray(_interruptible(lc.trajectory, op, p0, steps=steps, time=tm, dt=dt))
        except (ValueError, OverflowError) as exc:  # the positions leave the double range
            what = f"--steps {steps}" if args.t_end is None else f"--t-end {args.t_end:g}"
            _progress.abandon(bar)
            parser.error(f"{what} with {_operator_args_text(args)}: {exc}; "
                         f"{_growth_hint(op, tm, p0)}")
        bar.update(1)
        bar.set_postfix_str("asymptotics")
        try:
            a = _interruptible(lc.asymptotics, op, p0=p0, time=tm)
        except ValueError:
            a = None  # λ = 0: no modal decomposition
        bar.update(1)
        if args.out is not None:
            _write_simulation(args, ext, op, p0, tm, t, dt, steps, desc, traj, a, bar)

    if args.out is not None:
        print(wrote_line(args.out, traj=traj))
    else:
        print(f"{desc}, {tm} time, {steps} steps" + (f" (dt = {dt:g})" if tm == "continuous" else ""))
        print("final positions:")
        for k, z in enumerate(traj[-1]):
            print(f"  {k}: {z.real: .6g} {z.imag: .6g}")
        if a is not None:
            form = a.arrival.formation if a.arrival is not None else a.formation
            print(f"predicted: dominant modes {list(a.dominant_modes)}, rate {a.rate:.6g}, "
                  f"{a.convergence}, formation {form}")
    return EXIT_OK


def _write_npz(path, **arrays):
    """``np.savez(path, **arrays)``'s archive (one uncompressed ``<name>.npy`` member per
    array; ``path`` taken as given, no ``.npz`` appended), written so that a failed write (a
    full disk) leaves no half-closed ZipFile behind: numpy's leaves one, whose ``__del__``
    retries the final write at interpreter exit, and on Python 3.9 prints that second error's
    traceback after the CLI's one-line message."""
    import zipfile

    from numpy.lib import format as npy_format

    with open(path, "wb") as fh:
        zf = zipfile.ZipFile(fh, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True)
        try:
            for name, arr in arrays.items():
                with zf.open(name + ".npy", "w", force_zip64=True) as member:
                    npy_format.write_array(member, np.asanyarray(arr), allow_pickle=False)
            zf.close()
        except BaseException:
            # The archive is abandoned: nothing more is written to it, now or at exit (a
            # ZipFile whose fp is None is closed), and the file is closed by the with.
            zf.fp = None
            raise


def _write_simulation(args, ext, op, p0, tm, t, dt, steps, desc, traj, a, bar):
    """Write a simulated run to ``args.out`` (its format from ``ext``), advancing ``bar``."""
    n = op.n
    if ext == ".csv":
        bar.set_postfix_str("writing")
        with open(args.out, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["step", "agent", "x", "y"])
            for s_, cfg in enumerate(traj):
                for k, z in enumerate(cfg):
                    w.writerow([s_, k, repr(float(z.real)), repr(float(z.imag))])
        bar.update(1)
    elif ext == ".npz":
        bar.set_postfix_str("writing")
        _write_npz(args.out, t=t, positions=traj)
        bar.update(1)
    elif ext == ".gif":
        from . import plot

        bar.set_postfix_str("animation")
        plot.animate(traj, args.out, fps=args.fps, progress_callback=lambda i, _n: bar.update(1))
    else:
        from . import plot
        from .shapes import last_shapes

        bar.set_postfix_str("drawing")
        limit, devs = None, None
        k = max(1, min(args.last, traj.shape[0]))
        if a is not None and a.limit is not None:
            limit = np.asarray(a.limit)
            keep = [l for l in range(n) if l not in set(a.dominant_modes)]
            devs = np.array([lc.evolve_modes(op, p0, float(tt) if tm == "continuous" else int(round(tt)),
                                             keep=keep, time=tm) for tt in t[-k:]])
        # Panel 3 divides by the dominant growth per sample (|μ| per step, or e^{Re μ·dt}),
        # as the figures do, so tied modes show their fixed limiting curve; the RMS spread of
        # each sample where that growth is 0 or not representable.
        rate, formation = None, None
        if a is not None:
            pred = a.arrival if a.arrival is not None else a
            formation = pred.formation
            rate = pred.rate if tm == "discrete" else math.exp(min(pred.rate * dt, 700.0))
        try:
            shapes = last_shapes(traj, limit=limit, last=k, deviations=devs, rate=rate)
        except ValueError:  # a growth of 0, or ρ^(T−t) outside the double range
            rate = None
            shapes = last_shapes(traj, limit=limit, last=k, deviations=devs)
        unit = "steps" if tm == "discrete" else f"samples, dt = {dt:g}"
        fig = plot.three_panel(traj, title=f"{desc}, {tm} time, {steps} {unit}", shapes=shapes,
                               reference="limit point" if limit is not None else "origin",
                               rate=rate, formation=formation)
        plot.save_figure(fig, args.out, dpi=args.dpi)
        bar.update(1)


def _image_size(path):
    """"WxH" in pixels of a raster image file, read back from the file written; None for a
    vector format (PDF, SVG, EPS: no pixels) or a file Pillow cannot read."""
    ext = os.path.splitext(path)[1].lower()
    if ext in (".pdf", ".svg", ".svgz", ".eps", ".ps", ".pgf"):
        return None
    try:
        from PIL import Image

        with Image.open(path) as im:
            return f"{im.width}x{im.height}"
    except (ImportError, OSError, ValueError):
        return None


def wrote_line(path, traj=None):
    """The line a command prints for a file it wrote: "wrote run.gif (1001 frames, 320x320)",
    "wrote run.png (1300x460)", "wrote run.csv (1001 steps x 7 agents)", read back from the
    file where it says (frames and pixels) and from ``traj`` (shape (T+1, N)) otherwise."""
    ext = os.path.splitext(path)[1].lower()
    what = []
    if ext == ".gif":
        from PIL import Image

        with Image.open(path) as im:
            what = [f"{im.n_frames} frame{'s' if im.n_frames != 1 else ''}",
                    f"{im.width}x{im.height}"]
    elif ext in (".csv", ".npz") and traj is not None:
        what = [f"{traj.shape[0]} configurations x {traj.shape[1]} agents"]
    else:
        size = _image_size(path)
        what = [size] if size else []
    return f"wrote {path}" + (f" ({', '.join(what)})" if what else "")


def _cmd_spectrum(parser, args):
    op, tm, p0, desc = _operator_from_args(parser, args)
    if p0 is None and args.seed is not None:
        p0 = random_polygon(op.n, args.seed)
    eig = np.asarray(_interruptible(op.eigenvalues))
    try:
        a = _interruptible(lc.asymptotics, op, p0=p0, time=tm)
    except ValueError as exc:
        a, err = None, str(exc)
    if args.json:
        out = {"operator": desc, "n": op.n, "lam": complex_pair(op.lam), "time": tm,
               "eigenvalues": [complex_pair(m) for m in eig],
               "asymptotics": None if a is None else asymptotics_dict(a)}
        if a is None:
            out["error"] = err
        print(json.dumps(jsonable(out), indent=1))
        return EXIT_OK
    print(f"{desc}, {tm} time")
    print(f"{'l':>3}  {'mu_l':>30}  {'|mu|':>10}  {'arg mu':>10}  {'Re mu':>10}")
    dom = set(a.dominant_modes) if a is not None else set()
    for l, m in enumerate(eig):
        mark = " *" if l in dom else ""
        print(f"{l:>3}  {complex_text(m, 8):>30}  {abs(m):10.6g}  {cmath.phase(m):10.6g}  "
              f"{m.real:10.6g}{mark}")
    if a is None:
        print(f"asymptotics: not available ({err})")
        return EXIT_OK

    def show(b, indent=""):
        rate_kind = "|μ| per step" if b.time == "discrete" else "Re μ per unit time"
        print(f"{indent}dominant modes: {list(b.dominant_modes)} (μ = "
              + ", ".join(complex_text(m, 6) for m in b.dominant_eigenvalues) + ")")
        print(f"{indent}next modes: {list(b.next_modes)}")
        print(f"{indent}rate: {b.rate:.8g} ({rate_kind}); rotation {b.rotation:.6g}; "
              f"gap: {'—' if b.gap is None else format(b.gap, '.6g')}")
        print(f"{indent}convergence: {b.convergence}; formation: {b.formation}")

    show(a)
    if a.limit is not None:
        lim = np.asarray(a.limit)
        if np.allclose(lim, lim[0]):
            print(f"fixed limit: every agent → {complex_text(lim[0], 8)}")
        else:
            print("fixed limit: " + ", ".join(complex_text(z, 6) for z in lim))
    if a.arrival is not None:
        print("arrival (P(t) − limit):")
        show(a.arrival, "  ")
    return EXIT_OK


def _cmd_phase_map(parser, args):
    from . import plot

    for ax in ("re", "im"):
        lo, hi = getattr(args, f"{ax}_min"), getattr(args, f"{ax}_max")
        if not lo < hi:
            parser.error(f"need --{ax}-min < --{ax}-max, got --{ax}-min {lo:g} --{ax}-max {hi:g}")
        if not math.isfinite(hi - lo):  # np.linspace would step by inf and give NaN
            parser.error(f"--{ax}-min {lo:g} --{ax}-max {hi:g}: the range's width overflows "
                         "double precision; use a narrower range")
    _check_size(parser, f"--n {args.n}: the operator", args.n * OPERATOR_BYTES_PER_AGENT,
                "use a smaller --n")
    if args.out and os.path.splitext(args.out)[1].lower() not in (".svg", ".svgz", ".pdf", ".eps",
                                                                    ".ps", ".pgf"):
        _raster_check(parser, plot.PHASE_MAP_FIGSIZE, args.dpi, "the phase map")
    # every λ of the grid lies in the rectangle: its corners (the largest |λ|) are tried first,
    # so an operator the core refuses there is a usage error before the grid is computed
    for x in (args.re_min, args.re_max):
        for y in (args.im_min, args.im_max):
            lam = complex(x, y)
            if lam == 0:
                continue
            try:
                lc.asymptotics(make_operator(args.preset, args.n, lam=lam, alpha=args.alpha),
                               time="discrete")
            except (ValueError, OverflowError) as exc:
                parser.error(f"at the corner λ = {complex_text(lam)} of the --re/--im range: {exc}")
    # the Dask client lives until the command ends (the process exits on an error)
    client = _dask_client(parser, args.scheduler) if args.scheduler is not None else None
    # steps: the grid's rows, then writing the JSON and drawing the image
    total = args.res + int(bool(args.json)) + int(bool(args.out))
    with _progress.bar(total, "phase map", quiet=args.quiet) as bar:
        data = phase_map.compute(args.preset, args.n, args.alpha, args.re_min, args.re_max,
                                 args.im_min, args.im_max, (args.res, args.res), progress=bar,
                                 executor=None if client is None else client.get_executor())
        if args.json:
            bar.set_postfix_str("writing JSON")
            with open(args.json, "w") as fh:
                json.dump(jsonable(data), fh)
            bar.update(1)
        if args.out:
            bar.set_postfix_str("drawing")
            plot.phase_map(data, args.out, dpi=args.dpi, shade=phase_map.shade(data["rate"]),
                           marks=figures.FIGURE_LAMBDAS)
            bar.update(1)
    if client is not None:
        client.close()
    if args.json:
        print(f"wrote {args.json} ({len(data['im'])}x{len(data['re'])} grid of λ)")
    if args.out:
        print(wrote_line(args.out))
    return EXIT_OK


def _dask_client(parser, address):
    """A Dask client connected to the scheduler at ``address``; a usage error when
    distributed is missing or the scheduler does not answer."""
    try:
        import distributed
    except ImportError:
        parser.error("--scheduler needs dask.distributed (pip install 'lambdacirc[dask]')")
    try:
        return distributed.Client(address, timeout=10)
    except (OSError, ValueError, TypeError) as exc:  # TimeoutError is an OSError
        parser.error(f"--scheduler {address}: cannot connect to a Dask scheduler there ({exc})")


def _cmd_figures(parser, args):
    from . import plot

    if not _have_matplotlib():
        parser.error("figures needs matplotlib (pip install 'lambdacirc[plot]')")
    # each case holds at most figures.MAX_STEPS + 1 configurations (check_case's max_steps)
    _check_size(parser, f"--n {args.n}: a case of up to {figures.MAX_STEPS} steps",
                (figures.MAX_STEPS + 1) * args.n * 16 + args.n * OPERATOR_BYTES_PER_AGENT,
                "use a smaller --n")
    if args.format == "png":
        _raster_check(parser, plot.THREE_PANEL_FIGSIZE, args.dpi, "each figure")
    cases = figures.paper_cases(args.alpha)
    # steps: each case's check, then each case's figure
    with _progress.bar(2 * len(cases), "figures", quiet=args.quiet) as bar:
        try:
            results = figures.compute(cases, n=args.n, seed=args.seed, progress=bar)
        except (ValueError, OverflowError) as exc:
            _progress.abandon(bar)
            parser.error(f"--alpha {args.alpha:g}, --n {args.n}: {exc}")
        rows = figures.write(args.out, results, n=args.n, seed=args.seed, fmt=args.format,
                             dpi=args.dpi, progress=bar)
    bad = [r["file"] for r in rows if not r["agree"]]
    size = _image_size(os.path.join(args.out, rows[0]["file"])) if rows else None
    print(f"wrote {len(rows)} figures ({args.format}" + (f", {size}" if size else "")
          + f"), summary.md and summary.json to {args.out}")
    if bad:
        print("prediction and simulation DISAGREE for: " + ", ".join(bad), file=sys.stderr)
        return EXIT_DISAGREE
    return EXIT_OK


# ----------------------------------------------------------------------------------------------
# reporting errors: the entry point
# ----------------------------------------------------------------------------------------------


def _say(msg):
    """One line on stderr, prefixed by the program's name; never raises."""
    try:
        sys.stderr.write(f"lambdacirc: {msg}\n")
        sys.stderr.flush()
    except (OSError, ValueError):
        pass


def _os_error_text(exc, args):
    """An ``OSError`` as one line, "x.csv: No space left on device"; without a file name in
    the error (a failed flush), the output files of the command are named instead."""
    what = exc.strerror or str(exc) or type(exc).__name__
    if exc.filename is not None:
        return f"{exc.filename}: {what}"
    outputs = [f"{opt} {v}" for opt, v in (("--out", getattr(args, "out", None)),
                                            ("--json", getattr(args, "json", None)))
               if isinstance(v, str) and v]
    return f"{what} (writing {', '.join(outputs)})" if outputs else what


def main(argv=None):
    """Entry point of the ``lambdacirc`` console script; returns the exit code (see
    :func:`exit_codes_epilog`): the one place where errors raised during a run are reported."""
    args = None
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return args.handler(args.command_parser, args)
    except KeyboardInterrupt:
        try:
            if sys.stderr.isatty():
                sys.stderr.write("\n")  # end a progress bar's line
        except (OSError, ValueError):
            pass
        _say("interrupted")
        if argv is None and _worker_alive():
            # A worker still inside the core cannot be joined, and one that returns while the
            # interpreter finalizes is ended mid-call: as a program, leave without finalizing.
            for stream in (sys.stdout, sys.stderr):
                try:
                    stream.flush()
                except (OSError, ValueError):
                    pass
            os._exit(EXIT_INTERRUPTED)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `lambdacirc spectrum --json | head`
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return EXIT_OK
    except OSError as exc:
        _say(f"I/O error: {_os_error_text(exc, args)}")
        return EXIT_IO
    except MemoryError as exc:
        _say(f"out of memory{': ' + str(exc) if str(exc) else ''}; try a smaller run")
        return EXIT_MEMORY


def __getattr__(name):
    """The names that moved out of this module, for one release (DeprecationWarning)."""
    from . import _cli_compat

    return _cli_compat.moved(name)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
