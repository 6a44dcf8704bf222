"""The argparse parser of the ``lambdacirc`` command: its subcommands and their arguments,
each subcommand's namespace carrying the function that runs it."""

from __future__ import annotations

import argparse
import re

import lambdacirc as lc

from ..scenario import PRESETS
from . import _figures, _phase_map, _simulate, _spectrum
from ._exit import EXIT_CODES_EPILOG, exit_codes_epilog
from ._types import (
    MAX_PHASE_MAP_RES,
    SIMULATE_EXTENSIONS,
    agents_int,
    complex_arg,
    dpi_int,
    finite_float,
    fps_int,
    image_extensions,
    nonneg_float,
    nonneg_int,
    output_file,
    positive_float,
    positive_int,
    preset_arg,
    res_int,
    row_arg,
    writable_dir,
    writable_file,
)

class Formatter(argparse.HelpFormatter):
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


def _preset_option(p, allowed, default, help):
    """Add ``--preset`` with the choices ``allowed``; ``help`` follows the
    list of choices."""
    p.add_argument("--preset", type=preset_arg(allowed), default=default,
                   metavar="PRESET", help=", ".join(allowed[:-1]) + f" or {allowed[-1]}: " + help)


def _add_operator_args(p, presets=PRESETS):
    source = p.add_mutually_exclusive_group()
    _preset_option(source, presets, None,
                   "the built-in interaction, named as in lambdacirc.presets (default: darboux "
                   "unless --row is given)")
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
        prog="lambdacirc", formatter_class=Formatter, epilog=EXIT_CODES_EPILOG,
        description="λ-factor circulant swarm dynamics: the paper's figures, simulations, spectra "
                    "and phase maps (Oggier & Bruckstein, 'On cyclic and nearly cyclic multiagent "
                    "interactions in the plane').")
    parser.add_argument("--version", action="version", version=f"lambdacirc {lc.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    def common(command):
        return dict(formatter_class=Formatter, epilog=exit_codes_epilog(command))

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
    f.set_defaults(handler=_figures.run_figures, command_parser=f)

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
    s.set_defaults(handler=_simulate.run_simulate, command_parser=s)

    sp = sub.add_parser("spectrum", help="eigenvalues, dominant modes and asymptotics",
                        description="Eigenvalues, dominant modes and the asymptotic summary "
                                    "(lc.asymptotics; generic p0 unless --seed/--positions).",
                        **common("spectrum"))
    _add_operator_args(sp)
    sp.add_argument("--json", action="store_true", help="print JSON instead of text")
    sp.set_defaults(handler=_spectrum.run_spectrum, command_parser=sp)

    pm = sub.add_parser("phase-map", help="limiting formation over a grid of complex λ",
                        description="Colour a grid of complex λ by the limiting formation of "
                                    "lc.asymptotics(op, time='discrete') (of the arrival when the "
                                    "limit is a fixed point), shaded by the rate. λ = 0 is skipped.",
                        **common("phase-map"))
    _preset_option(pm, ("darboux", "centroid_gathering"), "darboux",
                   "the interaction (default: %(default)s)")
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
    pm.add_argument("--out", type=output_file(image_extensions, True, allow_empty=True),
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
    pm.add_argument("--connect-timeout", type=positive_float, default=10.0, metavar="SECONDS",
                    help="how long to wait for the --scheduler to answer before the usage "
                         "error (default: %(default)s)")
    pm.set_defaults(handler=_phase_map.run_phase_map, command_parser=pm)
    return parser
