"""What the commands share: the operator their arguments define, calls that Ctrl-C can
interrupt, and the line each prints for a file it wrote."""

from __future__ import annotations

import os

from .._format import complex_text
from .._parse import read_positions
from ..scenario import make_operator
from ._budget import OPERATOR_BYTES_PER_AGENT, check_size

def operator_from_args(parser, args):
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
    check_size(parser, f"--n {n}: the operator", n * OPERATOR_BYTES_PER_AGENT, "use a smaller --n")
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


def interruptible(fn, *args, **kw):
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


def worker_alive():
    """Whether an :func:`interruptible` worker is still running (after Ctrl-C)."""
    import threading

    return any(t.name == "lambdacirc-work" and t.is_alive() for t in threading.enumerate())


def operator_args_text(args):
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


def image_size(path):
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
        size = image_size(path)
        what = [size] if size else []
    return f"wrote {path}" + (f" ({', '.join(what)})" if what else "")
