"""``lambdacirc figures``: every figure of the paper with its summary, exit 1 when a spectral
prediction disagrees with its simulation."""

from __future__ import annotations

import os
import sys

from .. import _progress, figures
from ._budget import OPERATOR_BYTES_PER_AGENT, check_size, raster_check
from ._common import image_size
from ._exit import EXIT_DISAGREE, EXIT_OK
from ._types import have_matplotlib

def run_figures(parser, args):
    from .. import plot

    if not have_matplotlib():
        parser.error("figures needs matplotlib (pip install 'lambdacirc[plot]')")
    # each case holds at most figures.MAX_STEPS + 1 configurations (check_case's max_steps)
    check_size(parser, f"--n {args.n}: a case of up to {figures.MAX_STEPS} steps",
                (figures.MAX_STEPS + 1) * args.n * 16 + args.n * OPERATOR_BYTES_PER_AGENT,
                "use a smaller --n")
    if args.format == "png":
        raster_check(parser, plot.THREE_PANEL_FIGSIZE, args.dpi, "each figure")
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
    size = image_size(os.path.join(args.out, rows[0]["file"])) if rows else None
    print(f"wrote {len(rows)} figures ({args.format}" + (f", {size}" if size else "")
          + f"), summary.md and summary.json to {args.out}")
    if bad:
        print("prediction and simulation DISAGREE for: " + ", ".join(bad), file=sys.stderr)
        return EXIT_DISAGREE
    return EXIT_OK
