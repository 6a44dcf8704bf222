"""Plotting helpers for planar swarm trajectories (needs matplotlib: ``pip install lambdacirc[plot]``).

Positions are complex numbers ``x + iy``; a configuration is a 1-D complex array of N agents, a
trajectory an array of shape (T+1, N) (row t = the configuration at step t), as returned by
:func:`lambdacirc.trajectory`.

matplotlib is imported lazily inside each function, so ``import lambdacirc`` (and
``import lambdacirc.plot``) never needs it. The functions follow matplotlib conventions: pass an
existing ``ax`` to draw into it, or get a new figure; the axes / figure are returned.
"""

from __future__ import annotations

import os
import sys

import numpy as np

__all__ = [
    "animate",
    "animation_bytes",
    "normalised_deviation",
    "plot_configuration",
    "plot_trajectory",
    "three_panel",
]


# Figure sizes in inches (pixels = inches × dpi); the CLI checks image sizes before it works.
THREE_PANEL_FIGSIZE = (13, 4.6)
ANIMATION_FIGSIZE = (4, 4)
ANIMATION_DPI = 80


def animation_bytes(frames, dpi=ANIMATION_DPI):
    """The bytes :func:`animate` holds for ``frames`` frames: matplotlib's PillowWriter keeps
    every frame as an image until the GIF is written; 6 bytes per pixel bound the measured
    5.1 (a 3-byte RGB frame and what its 4-byte RGBA rendering leaves allocated)."""
    w, h = (int(round(s * dpi)) for s in ANIMATION_FIGSIZE)
    return frames * w * h * 6


def _pyplot():
    import matplotlib

    # Never try to open a window from the library: fall back to Agg unless the user already
    # chose an interactive backend via pyplot.
    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _new_ax(ax):
    if ax is not None:
        return ax
    plt = _pyplot()
    _, ax = plt.subplots(figsize=(5, 5))
    return ax


def _as_config(points):
    z = np.asarray(points)
    if z.ndim != 1:
        raise ValueError(f"a configuration must be a 1-D array of N positions, got shape {z.shape}")
    return z.astype(complex)


def _as_traj(traj):
    z = np.asarray(traj)
    if z.ndim != 2:
        raise ValueError(f"a trajectory must have shape (T+1, N), got {z.shape}")
    return z.astype(complex)


def plot_configuration(points, ax=None, closed=True, **kw):
    """Draw one configuration (complex 1-D array) as a polygon through the agents in index order.

    Parameters
    ----------
    points : array_like of complex, shape (N,)
        Agent positions x + iy.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; a new figure is created if omitted.
    closed : bool
        Join the last agent back to the first (the cyclic interaction order).
    **kw
        Passed to ``ax.plot`` (e.g. ``color``, ``marker``, ``label``, ``alpha``); defaults are
        ``marker="o"`` and ``markersize=4``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _new_ax(ax)
    z = _as_config(points)
    if closed and z.size > 1:
        z = np.append(z, z[0])
    kw.setdefault("marker", "o")
    kw.setdefault("markersize", 4)
    ax.plot(z.real, z.imag, **kw)
    ax.set_aspect("equal", adjustable="datalim")
    return ax


def plot_trajectory(traj, ax=None, **kw):
    """Draw every agent's path of a trajectory of shape (T+1, N).

    Each agent gets its own colour (``tab10`` cycle); its start is marked with a circle and its
    final position with a dot. Extra keywords go to ``ax.plot`` for the paths.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _new_ax(ax)
    z = _as_traj(traj)
    kw.setdefault("linewidth", 0.8)
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    for k in range(z.shape[1]):
        c = cmap(k % 10)
        ax.plot(z[:, k].real, z[:, k].imag, color=c, **kw)
        ax.plot(z[0, k].real, z[0, k].imag, "o", color=c, markersize=4, mfc="none")
        ax.plot(z[-1, k].real, z[-1, k].imag, ".", color=c, markersize=5)
    ax.set_aspect("equal", adjustable="datalim")
    return ax


def normalised_deviation(points, limit=None):
    """``(points − limit) / spread`` with spread the RMS distance of ``points − limit`` from its
    own centroid (so a formation shrinking onto ``limit`` keeps a visible, fixed size).

    ``limit`` is a complex number or an array of N positions (default 0). Returns the points
    unchanged if the spread is zero.
    """
    d = np.asarray(points, dtype=complex) - (0 if limit is None else np.asarray(limit))
    c = d - d.mean(axis=-1, keepdims=True)
    # scale first so that tiny configurations (|d| ~ 1e-200) do not underflow when squared
    scale = np.max(np.abs(c), axis=-1, keepdims=True)
    safe = np.where(scale > 0, scale, 1.0)
    spread = scale * np.sqrt(np.mean(np.abs(c / safe) ** 2, axis=-1, keepdims=True))
    return np.where(spread > 0, d / np.where(spread > 0, spread, 1.0), d)


def three_panel(traj, title=None, limit=None, last=5, deviations=None, panel_titles=None):
    """The paper-style three-panel figure of a trajectory (shape (T+1, N)).

    1. the initial configuration (red, closed polygon) and the first iteration (blue);
    2. the whole evolution (every agent's path);
    3. the last ``last`` configurations rescaled so the limiting formation is visible: for each
       step, ``(P(t) − limit) / RMS spread`` (see :func:`normalised_deviation`), newest darkest.
       ``limit`` is the limit point (a number or N positions; default 0, the origin).

    ``deviations`` (optional, shape (k, N)) replaces ``P(t) − limit`` in panel 3 by accurately
    computed deviations (e.g. from :func:`lambdacirc.evolve_modes`), for cases where subtracting
    a fixed limit from the float64 trajectory cancels catastrophically.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    z = _as_traj(traj)
    fig, axes = plt.subplots(1, 3, figsize=THREE_PANEL_FIGSIZE)
    names = panel_titles or ("initial (red) and first iteration (blue)", "evolution",
                             None)
    ax1, ax2, ax3 = axes
    plot_configuration(z[0], ax=ax1, color="tab:red", label="t = 0")
    if z.shape[0] > 1:
        plot_configuration(z[1], ax=ax1, color="tab:blue", label="t = 1")
    ax1.legend(loc="best", fontsize=8)
    ax1.set_title(names[0], fontsize=9)

    plot_trajectory(z, ax=ax2)
    ax2.set_title(names[1] + f" ({z.shape[0] - 1} steps)", fontsize=9)

    if deviations is not None:
        dev = np.asarray(deviations, dtype=complex)
        if dev.ndim == 1:
            dev = dev[None, :]
        shown = normalised_deviation(dev)
        k = dev.shape[0]
    else:
        k = max(1, min(int(last), z.shape[0]))
        shown = normalised_deviation(z[-k:], limit)
    for j, cfg in enumerate(shown):
        a = 0.25 + 0.75 * (j + 1) / k
        plot_configuration(cfg, ax=ax3, color="tab:green", alpha=a, markersize=3, linewidth=1)
        ax3.plot(cfg[0].real, cfg[0].imag, "s", color="black", alpha=a, markersize=3)
    ax3.plot([0], [0], "k+", markersize=8)
    lim_txt = "limit point" if deviations is not None or limit is not None else "origin"
    ax3.set_title(names[2] or f"last {k} steps: (P(t) − {lim_txt}) / RMS spread", fontsize=9)
    for ax in axes:
        ax.grid(True, linewidth=0.3, alpha=0.5)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig


def animate(traj, path, fps=20, trail=10, dpi=ANIMATION_DPI, progress_callback=None):
    """Write an animated GIF of a trajectory (shape (T+1, N)) with matplotlib's PillowWriter.

    Each frame shows the configuration as a closed polygon plus a short trail (the previous
    ``trail`` positions of every agent); the view is fixed to the extent of the whole trajectory.
    ``progress_callback(i, n)`` (optional) is called after each frame, as in
    ``matplotlib.animation.Animation.save``.

    Returns
    -------
    str
        ``path``.
    """
    if not (fps > 0 and dpi > 0):  # PillowWriter divides by fps only after every frame
        raise ValueError(f"fps and dpi must be positive, got fps = {fps}, dpi = {dpi}")
    plt = _pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter

    z = _as_traj(traj)
    fig, ax = plt.subplots(figsize=ANIMATION_FIGSIZE)
    xr = (z.real.min(), z.real.max())
    yr = (z.imag.min(), z.imag.max())
    c = ((xr[0] + xr[1]) / 2, (yr[0] + yr[1]) / 2)
    h = max(xr[1] - xr[0], yr[1] - yr[0], 1e-300) * 0.55
    ax.set_xlim(c[0] - h, c[0] + h)
    ax.set_ylim(c[1] - h, c[1] + h)
    ax.set_aspect("equal")
    ax.grid(True, linewidth=0.3, alpha=0.5)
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
    anim.save(str(path), writer=PillowWriter(fps=fps), dpi=dpi, progress_callback=progress_callback)
    plt.close(fig)
    return str(path)
