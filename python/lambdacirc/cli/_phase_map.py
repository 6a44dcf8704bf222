"""``lambdacirc phase-map``: the limiting formation over a grid of complex λ, computed here or
on a Dask cluster, written as an image and/or JSON."""

from __future__ import annotations

import json
import math
import os

import lambdacirc as lc

from .. import _progress, figures, phase_map
from .._format import complex_text, jsonable
from ..scenario import make_operator
from ._budget import OPERATOR_BYTES_PER_AGENT, check_size, raster_check
from ._common import wrote_line
from ._exit import EXIT_OK

def run_phase_map(parser, args):
    from .. import plot

    for ax in ("re", "im"):
        lo, hi = getattr(args, f"{ax}_min"), getattr(args, f"{ax}_max")
        if not lo < hi:
            parser.error(f"need --{ax}-min < --{ax}-max, got --{ax}-min {lo:g} --{ax}-max {hi:g}")
        if not math.isfinite(hi - lo):  # np.linspace would step by inf and give NaN
            parser.error(f"--{ax}-min {lo:g} --{ax}-max {hi:g}: the range's width overflows "
                         "double precision; use a narrower range")
    check_size(parser, f"--n {args.n}: the operator", args.n * OPERATOR_BYTES_PER_AGENT,
                "use a smaller --n")
    if args.out and os.path.splitext(args.out)[1].lower() not in (".svg", ".svgz", ".pdf", ".eps",
                                                                    ".ps", ".pgf"):
        raster_check(parser, plot.PHASE_MAP_FIGSIZE, args.dpi, "the phase map")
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
    client = (_dask_client(parser, args.scheduler, args.connect_timeout)
              if args.scheduler is not None else None)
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


def _dask_client(parser, address, timeout):
    """A Dask client connected to the scheduler at ``address``; a usage error when
    distributed is missing or the scheduler does not answer within ``timeout`` seconds."""
    try:
        import distributed
    except ImportError:
        parser.error("--scheduler needs dask.distributed (pip install 'lambdacirc[dask]')")
    try:
        return distributed.Client(address, timeout=timeout)
    except (OSError, ValueError, TypeError) as exc:  # TimeoutError is an OSError
        parser.error(f"--scheduler {address}: cannot connect to a Dask scheduler there ({exc})")
