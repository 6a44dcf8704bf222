"""Drawing planar swarms (needs matplotlib: ``pip install lambdacirc[plot]``).

Positions are complex numbers ``x + iy``; a configuration is a 1-D complex array of N agents, a
trajectory an array of shape (T+1, N) (row t = the configuration at step t), as returned by
:func:`lambdacirc.trajectory`. This module only draws: the data it shows is computed where it is
made (the rescaled shapes in :mod:`lambdacirc.shapes`, the phase-map grid and its shading in
:mod:`lambdacirc.phase_map`).

matplotlib is imported lazily inside each function, so ``import lambdacirc`` (and
``import lambdacirc.plot``) never needs it. The functions follow matplotlib conventions: pass an
existing ``ax`` to draw into it, or get a new figure; the axes / figure are returned.
"""

from __future__ import annotations

import os
import sys

import numpy as np

from . import shapes as _shapes

__all__ = [
    "FORMATION_COLOURS",
    "animate",
    "animation_bytes",
    "phase_map",
    "phase_map_codes",
    "plot_configuration",
    "plot_trajectory",
    "save_figure",
    "three_panel",
]


# Figure sizes in inches (pixels = inches × dpi); the CLI checks image sizes before it works.
THREE_PANEL_FIGSIZE = (10, 4.2)
ANIMATION_FIGSIZE = (4, 4)
ANIMATION_DPI = 80
PHASE_MAP_FIGSIZE = (7.2, 6)

# Font sizes in points. The figures are made to be printed at about their own width (a page's
# text width): axis labels at least as large as the tick labels, legends as the ticks.
TICK_PT = 8
LABEL_PT = 9
LEGEND_PT = 8
TITLE_PT = 9
SUPTITLE_PT = 10

# The colour of each formation label of lc.classify in the phase map, in the legend's order.
FORMATION_COLOURS = {
    "point": (0.55, 0.55, 0.55),
    "collinear": (0.12, 0.47, 0.71),
    "regular_polygon": (0.17, 0.63, 0.17),
    "ellipse": (1.00, 0.50, 0.05),
    "spiral": (0.58, 0.40, 0.74),
    "elliptic_spiral": (0.89, 0.47, 0.76),
    "irregular": (0.55, 0.34, 0.29),
}


def animation_bytes(frames, dpi=ANIMATION_DPI):
    """The bytes :func:`animate` holds for ``frames`` frames: Pillow's GIF writer keeps every
    frame until the file is written, a palette image (one byte per pixel) and what it derives
    from it to encode (measured: about 2 bytes per pixel and frame in all, 2001 frames of
    320 x 320 taking 397 MB more than 101); 3 bytes per pixel bound it, plus the RGBA rendering
    and the palette fitting of a few frames."""
    w, h = (int(round(s * dpi)) for s in ANIMATION_FIGSIZE)
    return frames * w * h * 3 + 16 * w * h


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
    _label_axes(ax)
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


# The axis labels: positions are x + iy (Re P, Im P); panel 3 shows them rescaled.
X_LABEL = "x = Re P"
Y_LABEL = "y = Im P"


def _label_axes(ax, x=X_LABEL, y=Y_LABEL):
    ax.set_xlabel(x, fontsize=LABEL_PT)
    ax.set_ylabel(y, fontsize=LABEL_PT)
    ax.tick_params(labelsize=TICK_PT)


def _marker_legend(ax, entries, **kw):
    """A legend of proxy artists ``(label, plot style dict)``: the markers mean the same for
    every agent, so they are shown once, in black, not once per agent colour."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], **{"color": "black", "linestyle": "none", **style}, label=label)
               for label, style in entries]
    return ax.legend(handles=handles, **{**_BELOW, **kw})


# Legends go under their panel, in one row: inside, "best" still covers the reference point
# or the shape (panel 3 is filled by the shape whatever its scaling).
_BELOW = dict(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, fontsize=LEGEND_PT,
              frameon=False, handlelength=1.5, columnspacing=1.2)


def three_panel(traj, title=None, limit=None, last=5, deviations=None, panel_titles=None,
                shapes=None, reference=None, rate=None, formation=None):
    """The paper-style three-panel figure of a trajectory (shape (T+1, N)).

    1. the initial configuration (red, closed polygon) and the first iteration (blue);
    2. the whole evolution (every agent's path; legend: start, end);
    3. ``shapes`` (shape (k, N), oldest first): the last configurations as rescaled shapes,
       made by :func:`lambdacirc.shapes.last_shapes`: the earlier ones as faint points, the
       last as the polygon through its agents in their order around the formation
       (:func:`lambdacirc.shapes.formation_order` of ``formation``, the label of the
       limiting shape when known), its agent 0 marked. Without ``shapes``,
       panel 3 shows ``last_shapes(traj, limit, last, deviations, rate)``: the last ``last``
       steps of P(t) − limit (``limit`` a number or N positions, default the origin; or the
       accurately computed ``deviations``), divided by ``rate**(t−T)`` and one common factor
       when ``rate`` (|μ_dominant| of ``lc.asymptotics``) is given, else each by its own RMS
       spread. Legend: the last step, the steps before, agent 0, the reference point.

    ``reference`` names what panel 3 is taken about in its title and legend ("origin", "limit
    point"); by default "limit point" when ``limit`` or ``deviations`` is given, else
    "origin". ``rate`` also names the scaling in panel 3's title and axis labels (pass it
    with ``shapes`` made with that rate). Panels 1 and 2 have their axes labelled x = Re P,
    y = Im P; panel 3 x = Re and y = Im of the rescaled deviation.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    z = _as_traj(traj)
    if shapes is None:
        shown = _shapes.last_shapes(z, limit=limit, last=last, deviations=deviations, rate=rate)
    else:
        shown = np.asarray(shapes, dtype=complex)
        if shown.ndim == 1:
            shown = shown[None, :]
    if reference is None:
        reference = "limit point" if deviations is not None or limit is not None else "origin"
    fig, axes = plt.subplots(1, 3, figsize=THREE_PANEL_FIGSIZE)
    names = panel_titles or ("initial (red) and first iteration (blue)", "evolution",
                             None)
    ax1, ax2, ax3 = axes
    plot_configuration(z[0], ax=ax1, color="tab:red", label="t = 0")
    if z.shape[0] > 1:
        plot_configuration(z[1], ax=ax1, color="tab:blue", label="t = 1")
    ax1.legend(**_BELOW)
    ax1.set_title(names[0], fontsize=TITLE_PT)

    steps = z.shape[0] - 1
    plot_trajectory(z, ax=ax2)
    ax2.set_title(names[1] + f" ({steps} steps)", fontsize=TITLE_PT)
    _marker_legend(ax2, [("start (t = 0)", dict(marker="o", mfc="none", markersize=4)),
                         (f"end (t = {steps})", dict(marker=".", markersize=5)),
                         ("path", dict(linestyle="-", linewidth=0.8, color="gray"))])

    k = shown.shape[0]
    # the earlier steps as faint points (they trace the formation's curve), the last one as
    # the polygon through its agents in their order around the formation
    for j, cfg in enumerate(shown[:-1]):
        ax3.plot(cfg.real, cfg.imag, "o", linestyle="none", color="tab:green",
                 alpha=0.2 + 0.4 * (j + 1) / k, markersize=3)
    if k:
        order, closed = _shapes.formation_order(shown[-1], formation)
        plot_configuration(shown[-1][order], ax=ax3, closed=closed, color="tab:green",
                           markersize=3.5, linewidth=1.2)
        ax3.plot(shown[-1, 0].real, shown[-1, 0].imag, "s", color="black", markersize=4)
    ax3.plot([0], [0], "k+", markersize=8)
    dev = "P(t) − L" if reference == "limit point" else "P(t)"
    if rate is None:
        scaled = f"({dev}) / s$_t$" if reference == "limit point" else f"{dev} / s$_t$"
        how = "s$_t$ = spread at step t"
    else:
        scaled = (f"({dev})" if reference == "limit point" else dev) + " / (ρ$^{t-T}$ s$_T$)"
        how = f"ρ = |μ$_{{dom}}$| = {float(rate):.6g}, s$_T$ = spread at T"
    ax3.set_title(names[2] or f"last {k} steps, rescaled\n{how}", fontsize=TITLE_PT)
    entries = [("last step", dict(marker="o", markersize=3.5, linestyle="-", linewidth=1.2,
                                  color="tab:green"))]
    if k > 1:
        entries.append((f"{k - 1} steps before", dict(marker="o", markersize=3,
                                                      color="tab:green", alpha=0.45)))
    entries += [("agent 0", dict(marker="s", markersize=4)),
                (reference, dict(marker="+", markersize=8))]
    _marker_legend(ax3, entries, ncol=2)
    _label_axes(ax1)
    _label_axes(ax2)
    _label_axes(ax3, f"x = Re[{scaled}]", f"y = Im[{scaled}]")
    for ax in axes:
        ax.grid(True, linewidth=0.3, alpha=0.5)
    if title:
        fig.suptitle(title, fontsize=SUPTITLE_PT)
    fig.tight_layout()
    return fig


def save_figure(fig, path, dpi=100):
    """Write ``fig`` to ``path`` (the format from its extension) and close it; returns
    ``path``."""
    plt = _pyplot()
    try:
        fig.savefig(path, dpi=dpi)
    finally:
        plt.close(fig)
    return path


def _gif_palette(rgb_frames):
    """A 256-colour palette image (Pillow "P") fitted to the colours of ``rgb_frames`` (a few
    RGB images of the animation side by side): the frames hold little more than the
    background, the grid, the text and two line colours with their anti-aliased blends."""
    from PIL import Image

    w = sum(im.width for im in rgb_frames)
    strip = Image.new("RGB", (w, max(im.height for im in rgb_frames)), "white")
    x = 0
    for im in rgb_frames:
        strip.paste(im, (x, 0))
        x += im.width
    return strip.quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)


def _animation_view(ax, z):
    """Fix ``ax`` to the extent of the whole trajectory ``z`` (a square, equal axes, a little
    margin), with a light grid and the axis labels: the view of every frame."""
    xr = (z.real.min(), z.real.max())
    yr = (z.imag.min(), z.imag.max())
    c = ((xr[0] + xr[1]) / 2, (yr[0] + yr[1]) / 2)
    h = max(xr[1] - xr[0], yr[1] - yr[0], 1e-300) * 0.55
    ax.set_xlim(c[0] - h, c[0] + h)
    ax.set_ylim(c[1] - h, c[1] + h)
    ax.set_aspect("equal")
    ax.grid(True, linewidth=0.3, alpha=0.5)
    _label_axes(ax)


def _step_text_drawer(label, renderer, height, dpi):
    """A function ``draw(image, text)`` that writes ``text`` where the matplotlib Text
    ``label`` is, in its font, size and colour, with Pillow: laying out and rendering a
    matplotlib text is most of a frame's time, Pillow's text a small part. None when Pillow
    cannot load matplotlib's font file (then the label is drawn by matplotlib)."""
    from matplotlib import colors, font_manager
    from PIL import ImageDraw, ImageFont

    try:
        font = ImageFont.truetype(font_manager.findfont(label.get_fontproperties()),
                                  size=max(1, round(label.get_fontsize() * dpi / 72)))
    except (OSError, ValueError):
        return None
    box = label.get_window_extent(renderer)
    anchor = ((box.x0 + box.x1) / 2, height - box.y0)  # Pillow's y grows downwards
    fill = tuple(round(255 * v) for v in colors.to_rgb(label.get_color()))

    def draw(image, text):
        ImageDraw.Draw(image).text(anchor, text, font=font, fill=fill, anchor="md")

    return draw


def animate(traj, path, fps=20, trail=10, dpi=ANIMATION_DPI, progress_callback=None):
    """Write an animated GIF of a trajectory (shape (T+1, N)).

    Each frame shows the configuration as a closed polygon plus a short trail (the previous
    ``trail`` positions of every agent) and the step number; the view is fixed to the extent
    of the whole trajectory. The axes, grid and labels are drawn once; each frame redraws only
    the polygon and the trails over that background (Agg blitting), Pillow the step number in
    the title's font; the frames go to Pillow as palette images (one palette fitted to the first, middle and last
    frames, no dithering), so a frame costs a few milliseconds whatever the number of steps.
    ``progress_callback(i, n)`` (optional) is called after each frame, as in
    ``matplotlib.animation.Animation.save``. The GIF is ``ANIMATION_FIGSIZE`` × ``dpi``
    pixels, ``1000 / fps`` ms per frame (GIF stores hundredths of a second, so 0 < fps ≤ 100),
    looping.

    Returns
    -------
    str
        ``path``.
    """
    if not (0 < fps <= 100 and dpi > 0):  # a GIF's delays are hundredths of a second
        raise ValueError(f"fps must be in (0, 100] (a GIF's frame delay is in hundredths of a "
                         f"second) and dpi positive, got fps = {fps}, dpi = {dpi}")
    _pyplot()  # the backend choice (Agg unless the user chose one); the figure is not pyplot's
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from PIL import Image

    z = _as_traj(traj)
    frames, n = z.shape
    fig = Figure(figsize=ANIMATION_FIGSIZE, dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    _animation_view(ax, z)
    label = ax.set_title("step 0")  # sizes the layout; the step number is drawn per frame
    fig.tight_layout()
    # the moving artists are "animated": left out of canvas.draw(), drawn per frame
    (poly,) = ax.plot([], [], "o-", color="tab:blue", markersize=4, animated=True)
    trails = LineCollection([], colors="tab:gray", linewidths=0.6, animated=True)
    ax.add_collection(trails, autolim=False)
    label.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    renderer = canvas.get_renderer()
    width, height = canvas.get_width_height()
    step_text = _step_text_drawer(label, renderer, height, dpi)

    def render(t):
        cfg = np.append(z[t], z[t][0])
        poly.set_data(cfg.real, cfg.imag)
        lo = max(0, t - trail)
        seg = z[lo : t + 1]
        trails.set_segments([np.column_stack((seg[:, k].real, seg[:, k].imag)) for k in range(n)])
        canvas.restore_region(background)
        trails.draw(renderer)
        poly.draw(renderer)
        if step_text is None:
            label.set_text(f"step {t}")
            label.draw(renderer)
        # a copy (convert): the buffer is reused by the next frame
        im = Image.frombuffer("RGBA", (width, height), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        im = im.convert("RGB")
        if step_text is not None:
            step_text(im, f"step {t}")
        return im

    palette = _gif_palette([render(t) for t in sorted({0, frames // 2, frames - 1})])
    images = []
    for t in range(frames):
        images.append(render(t).quantize(palette=palette, dither=Image.Dither.NONE))
        if progress_callback is not None:
            progress_callback(t, frames)
    images[0].save(str(path), format="GIF", save_all=True, append_images=images[1:],
                   duration=1000.0 / fps, loop=0)
    return str(path)


# The code of a grid point without a formation (λ = 0, or a label without a colour): black.
NO_FORMATION = len(FORMATION_COLOURS)


def phase_map_codes(labels):
    """The integer image :func:`phase_map` draws from a phase-map grid's ``labels`` (rows of
    formation names or None): each name's index in :data:`FORMATION_COLOURS`,
    ``len(FORMATION_COLOURS)`` for None or a name without a colour."""
    index = {name: k for k, name in enumerate(FORMATION_COLOURS)}
    return np.array([[index.get(lab, NO_FORMATION) for lab in row] for row in labels],
                    dtype=np.intp)


def phase_map(data, path=None, dpi=100, shade=None, marks=None, marks_label="paper's λ"):
    """Draw a phase-map grid (see :func:`lambdacirc.phase_map.compute`): each λ coloured by its
    formation (:data:`FORMATION_COLOURS`; black with a red × where λ = 0 was skipped), darker where
    ``shade`` (values in [0, 1], e.g. :func:`lambdacirc.phase_map.shade` of the rates; default
    all 1) is smaller; the unit circle, the contour main rate = 1 (dashed) and the λ values
    ``marks`` (stars, labelled ``marks_label``). The grid is one image of
    :func:`phase_map_codes` (``fig.axes[0].images[0].get_array()``) with the shading as its
    alpha over a black background.

    Writes the figure to ``path`` (and closes it) when given; returns the figure otherwise.
    """
    plt = _pyplot()
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    re, im = np.array(data["re"]), np.array(data["im"])
    brightness = np.ones((len(im), len(re))) if shade is None else np.asarray(shade, dtype=float)
    codes = phase_map_codes(data["labels"])
    # darker = faster (smaller rate): drawn as the image's alpha over a black axes background,
    # so each pixel is colour × (0.35 + 0.65 · brightness), the colour scaled towards black
    alpha = np.clip(0.35 + 0.65 * brightness, 0.0, 1.0)
    alpha = np.where(np.isfinite(alpha), alpha, 1.0)
    colours = list(FORMATION_COLOURS.values()) + [(0.0, 0.0, 0.0)]
    cmap = ListedColormap(colours, name="formations")
    norm = BoundaryNorm(np.arange(len(colours) + 1) - 0.5, len(colours))
    dx = (re[1] - re[0]) / 2 if len(re) > 1 else 0.5
    dy = (im[1] - im[0]) / 2 if len(im) > 1 else 0.5
    fig, ax = plt.subplots(figsize=PHASE_MAP_FIGSIZE)
    ax.set_facecolor("black")
    ax.imshow(codes, cmap=cmap, norm=norm, alpha=alpha, origin="lower",
              extent=(re[0] - dx, re[-1] + dx, im[0] - dy, im[-1] + dy),
              interpolation="nearest", aspect="equal")
    main = np.asarray(data["main_rate"], dtype=float)
    if len(re) > 2 and len(im) > 2 and np.isfinite(main).sum() > 4:
        mr = np.where(np.isfinite(main), main, 1.0)
        if mr.min() < 1 < mr.max():
            ax.contour(re, im, mr, levels=[1.0], colors="white", linewidths=0.8, linestyles="--")
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(th), np.sin(th), color="black", linewidth=1.0, label="|λ| = 1")
    if marks is not None and len(marks):
        pl = np.array(marks, dtype=complex)
        ax.plot(pl.real, pl.imag, "*", color="yellow", mec="black", markersize=11,
                label=marks_label)
    for x, y in data["skipped_lambda_zero"]:
        ax.plot([x], [y], "x", color="red", markersize=8, linestyle="none",
                label="λ = 0 (skipped)")
    ax.set_xlim(re[0] - dx, re[-1] + dx)
    ax.set_ylim(im[0] - dy, im[-1] + dy)
    order = list(FORMATION_COLOURS)
    present = sorted({l for row in data["labels"] for l in row if l is not None},
                     key=lambda l: order.index(l) if l in order else len(order))
    handles = [Patch(color=FORMATION_COLOURS.get(l, (0, 0, 0)), label=l) for l in present]
    # the drawn marks (unit circle, the paper's λ, the red × of λ = 0), once each
    h2, l2 = ax.get_legend_handles_labels()
    seen = {}
    for h, l in zip(h2, l2):
        seen.setdefault(l, h)
    ax.legend(handles=handles + list(seen.values()), loc="upper left", fontsize=LEGEND_PT,
              framealpha=0.85)
    _label_axes(ax, "Re λ", "Im λ")
    name = ("generalised Darboux" if data["preset"] == "darboux"
            else f"centroid gathering α = {data['alpha']:g}")
    ax.set_title(f"Limiting formation, {name}, N = {data['n']}\n"
                 "(arrival formation when the limit is a fixed point; brightness ∝ log rate, "
                 "dashed: rate = 1)", fontsize=TITLE_PT)
    fig.tight_layout()
    if path is None:
        return fig
    save_figure(fig, path, dpi=dpi)
    return path
