"""The ``lambdacirc`` command-line tool (also ``python -m lambdacirc``).

Subcommands
-----------
=========  ===========================================================================
figures    every figure of Oggier & Bruckstein's paper + summary.md / summary.json (prediction
           from the spectrum vs what the simulation shows); exit 1 if one case disagrees
simulate   one run of a preset or a custom first row; writes .png/.svg/.pdf (three panels),
           .gif (animation), .csv (step,agent,x,y) or .npz (t, positions)
spectrum   eigenvalues, dominant modes and the asymptotic summary (text or --json)
phase-map  limiting formation over a grid of complex λ, shaded by the rate
=========  ===========================================================================

This package is the command line only, one job per module: the argument types (``_types``),
the memory budget (``_budget``), the parser (``_parser``), the exit status (``_exit``), what
the commands share (``_common``) and one module per command; ``main`` is here. The
work is done by the library: :mod:`lambdacirc.figures` (the paper's experiment),
:mod:`lambdacirc.phase_map` (the grid), :mod:`lambdacirc.plot` (drawing) and the Rust core.
Positions are complex numbers x + iy. Plotting needs matplotlib
(``pip install lambdacirc[plot]``). Presets are named as in :mod:`lambdacirc.presets`
(``darboux``, ``centroid_gathering``, ``cyclic_pursuit``).

Errors and exit status
----------------------
Every argument is checked by its argparse ``type=`` (integers and finite numbers in range,
``--lam``/``--row`` by ``lambdacirc._parse.parse_complex``, output paths writable with a supported extension),
and how the arguments combine is checked before any work (mutually exclusive options by
argparse); both are usage errors (exit 2, the message names the argument and its value). So is
a run whose arrays would not fit: the bytes it holds (trajectory, figure points, GIF frames,
operator) are computed from the arguments and compared with ``lambdacirc.cli._budget.memory_budget`` (physical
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
at each tenth of a long run takes its place (``lambdacirc._progress``); ``--quiet`` silences
both. Every command that writes files ends with one line per file on stdout, e.g.
``wrote run.gif (1001 frames, 320x320)``, whatever stderr is.
"""

from __future__ import annotations

import os
import sys

from ._common import worker_alive
from ._exit import (
    EXIT_DISAGREE,
    EXIT_INTERRUPTED,
    EXIT_IO,
    EXIT_MEMORY,
    EXIT_OK,
    EXIT_USAGE,
    exit_codes_epilog,
    say,
)
from ._parser import build_parser

__all__ = [
    "EXIT_DISAGREE",
    "EXIT_INTERRUPTED",
    "EXIT_IO",
    "EXIT_MEMORY",
    "EXIT_OK",
    "EXIT_USAGE",
    "build_parser",
    "exit_codes_epilog",
    "main",
]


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
        say("interrupted")
        if argv is None and worker_alive():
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
        say(f"I/O error: {_os_error_text(exc, args)}")
        return EXIT_IO
    except MemoryError as exc:
        say(f"out of memory{': ' + str(exc) if str(exc) else ''}; try a smaller run")
        return EXIT_MEMORY
