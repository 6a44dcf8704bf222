"""``lambdacirc simulate``: one run of a preset or a custom first row, written as a figure,
an animation, CSV or NPZ, or summarised as text."""

from __future__ import annotations

import csv
import math
import os

import numpy as np

import lambdacirc as lc

from .. import _progress
from .._parse import LOG_MAX
from ..scenario import random_polygon
from ._budget import FIGURE_BYTES_PER_POINT, check_size, raster_check
from ._common import interruptible, operator_args_text, operator_from_args, wrote_line
from ._exit import EXIT_OK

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
            from .. import plot

            raster_check(parser, plot.THREE_PANEL_FIGSIZE, args.dpi, "the figure")
    elif ext == ".gif":
        from .. import plot

        nbytes += plot.animation_bytes(frames)
        hint += ", or write .csv/.npz (a GIF holds every frame in memory)"
    else:
        hint += ", or call lc.evolve(op, p0, t) in Python for the times you need"
    check_size(parser, f"{what}: a run of {frames:.6g} configurations of N = {n}", nbytes, hint)
    return steps, dt, ext


def run_simulate(parser, args):
    op, tm, p0, desc = operator_from_args(parser, args)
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
            traj = np.asarray(interruptible(lc.trajectory, op, p0, steps=steps, time=tm, dt=dt))
        except (ValueError, OverflowError) as exc:  # the positions leave the double range
            what = f"--steps {steps}" if args.t_end is None else f"--t-end {args.t_end:g}"
            _progress.abandon(bar)
            parser.error(f"{what} with {operator_args_text(args)}: {exc}; "
                         f"{_growth_hint(op, tm, p0)}")
        bar.update(1)
        bar.set_postfix_str("asymptotics")
        try:
            a = interruptible(lc.asymptotics, op, p0=p0, time=tm)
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


def write_npz(path, **arrays):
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
        write_npz(args.out, t=t, positions=traj)
        bar.update(1)
    elif ext == ".gif":
        from .. import plot

        bar.set_postfix_str("animation")
        plot.animate(traj, args.out, fps=args.fps, progress_callback=lambda i, _n: bar.update(1))
    else:
        from .. import plot
        from ..shapes import last_shapes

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
