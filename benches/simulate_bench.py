#!/usr/bin/env python3
"""GIF benchmark: milliseconds per frame of ``lambdacirc.plot.animate`` (what
``lambdacirc simulate --out run.gif`` spends its time on), against the per-frame approach it
replaced, in the same run.

    python benches/simulate_bench.py        # after `maturin develop --release`

The trajectory is the README's: centroid gathering α = 0.1, λ = 0.5, N = 7, seed 0, STEPS
steps (default 1000, so STEPS + 1 frames). Each round times, in turn:

* ``animate``: ``plot.animate(traj, path)``: axes drawn once, each frame only its moving
  artists over the saved background (Agg blitting), frames quantised to one palette and
  written by Pillow; its parts are timed separately once (render, quantise, GIF encoding);
* ``old``: matplotlib's ``FuncAnimation(..., blit=False)`` saved with ``PillowWriter`` at the
  same size, the former ``animate``: every frame redraws the whole figure and is grabbed
  through ``savefig``. It is far slower, so it runs on the first OLD_FRAMES frames only
  (default 100) and is reported per frame.

The median over ROUNDS rounds is printed with the ratio old/animate (per frame). CPU time
(``time.process_time``) is shown beside the wall time: on a shared machine the wall time also
counts the other jobs. Target: ≤ 20 ms per frame at the default size (320 x 320).

Environment: BENCH_STEPS (1000), BENCH_OLD_FRAMES (100), BENCH_ROUNDS (3).
"""

import os
import statistics
import tempfile
import time

import numpy as np

os.environ.setdefault("MPLBACKEND", "Agg")

import lambdacirc as lc  # noqa: E402
from lambdacirc import plot  # noqa: E402
from lambdacirc.scenario import random_polygon  # noqa: E402

STEPS = int(os.environ.get("BENCH_STEPS", "1000"))
OLD_FRAMES = int(os.environ.get("BENCH_OLD_FRAMES", "100"))
ROUNDS = int(os.environ.get("BENCH_ROUNDS", "3"))


def old_animate(traj, path, fps=20, trail=10, dpi=plot.ANIMATION_DPI):
    """The former plot.animate: FuncAnimation + PillowWriter, the whole figure per frame."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    z = np.asarray(traj)
    fig, ax = plt.subplots(figsize=plot.ANIMATION_FIGSIZE)
    plot._animation_view(ax, z)
    (poly,) = ax.plot([], [], "o-", color="tab:blue", markersize=4)
    trails = [ax.plot([], [], "-", color="tab:gray", linewidth=0.6)[0] for _ in range(z.shape[1])]
    label = ax.set_title("")

    def frame(t):
        cfg = np.append(z[t], z[t][0])
        poly.set_data(cfg.real, cfg.imag)
        lo = max(0, t - trail)
        for k, ln in enumerate(trails):
            ln.set_data(z[lo : t + 1, k].real, z[lo : t + 1, k].imag)
        label.set_text(f"step {t}")
        return [poly, label, *trails]

    anim = FuncAnimation(fig, frame, frames=z.shape[0], blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps), dpi=dpi)
    plt.close(fig)


def timed(fn):
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def parts(traj, path):
    """One animate's time split into its stages, by wrapping the Pillow calls it makes."""
    from PIL import Image

    spent = {"quantise": 0.0, "GIF encoding": 0.0}
    quantize, save = Image.Image.quantize, Image.Image.save

    def clocked(fn, key):
        def wrapper(self, *a, **k):
            t = time.perf_counter()
            try:
                return fn(self, *a, **k)
            finally:
                spent[key] += time.perf_counter() - t

        return wrapper

    Image.Image.quantize = clocked(quantize, "quantise")
    Image.Image.save = clocked(save, "GIF encoding")
    try:
        total = timed(lambda: plot.animate(traj, path))[0]
    finally:
        Image.Image.quantize, Image.Image.save = quantize, save
    spent["drawing (the rest)"] = total - sum(spent.values())
    return total, spent


def main():
    op = lc.presets.centroid_gathering(7, 0.1, 0.5)
    traj = np.asarray(lc.trajectory(op, random_polygon(7, 0), steps=STEPS))
    frames = traj.shape[0]
    old_frames = min(OLD_FRAMES, frames)
    print(f"centroid gathering α = 0.1, λ = 0.5, N = 7: {frames} frames "
          f"(old approach: the first {old_frames}), {ROUNDS} rounds")
    new_ms, old_ms, new_cpu, old_cpu = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        new_path, old_path = os.path.join(tmp, "new.gif"), os.path.join(tmp, "old.gif")
        for r in range(ROUNDS):
            w, c = timed(lambda: plot.animate(traj, new_path))
            new_ms.append(1e3 * w / frames)
            new_cpu.append(1e3 * c / frames)
            w, c = timed(lambda: old_animate(traj[:old_frames], old_path))
            old_ms.append(1e3 * w / old_frames)
            old_cpu.append(1e3 * c / old_frames)
            print(f"  round {r + 1}: animate {new_ms[-1]:.2f} ms/frame, old {old_ms[-1]:.1f} "
                  f"ms/frame")
        from PIL import Image

        with Image.open(new_path) as im:
            assert im.n_frames == frames, (im.n_frames, frames)
            size = im.size
        total, spent = parts(traj, new_path)
    med = statistics.median
    print(f"\n{'':<10}{'wall ms/frame':>15}{'CPU ms/frame':>15}")
    print(f"{'animate':<10}{med(new_ms):>15.2f}{med(new_cpu):>15.2f}")
    print(f"{'old':<10}{med(old_ms):>15.1f}{med(old_cpu):>15.1f}")
    print(f"old / animate (median per round): "
          f"{med(o / n for o, n in zip(old_ms, new_ms)):.0f}x; GIF {size[0]}x{size[1]}")
    print(f"one animate, {total:.2f} s: " + ", ".join(
        f"{k} {1e3 * v / frames:.2f} ms/frame" for k, v in spent.items()))


if __name__ == "__main__":
    main()
