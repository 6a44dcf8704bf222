"""Tests of lambdacirc.plot (Agg backend) and of the shapes it draws (lambdacirc.shapes)."""

import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")
os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import lambdacirc as lc  # noqa: E402
from lambdacirc import phase_map  # noqa: E402
from lambdacirc import plot as lplot  # noqa: E402
from lambdacirc import shapes  # noqa: E402


def _panel3_shapes(ax, n):
    """The configurations panel 3 draws, oldest first: the earlier steps' points (lines of n
    points without a line style), then the last step's polygon (n + 1 points, closed) or
    path (n points joined, for a line), its points in the order drawn."""
    dots = [ln for ln in ax.lines if len(ln.get_xdata()) == n and ln.get_linestyle() == "None"
            and ln.get_marker() == "o"]
    polys = [ln for ln in ax.lines if len(ln.get_xdata()) == n + 1
             or (len(ln.get_xdata()) == n and ln.get_linestyle() != "None")]
    assert len(polys) == 1
    out = [np.asarray(ln.get_xdata()) + 1j * np.asarray(ln.get_ydata()) for ln in dots]
    x, y = polys[0].get_data()
    if len(x) == n + 1:
        assert x[0] == x[-1] and y[0] == y[-1]
        x, y = x[:-1], y[:-1]
    return out + [np.asarray(x) + 1j * np.asarray(y)]


def _same_shapes(drawn, given):
    """``drawn`` (from _panel3_shapes) is ``given``: the earlier ones as they are, the last
    in its formation order."""
    assert len(drawn) == len(given)
    for d, g in zip(drawn[:-1], given[:-1]):
        assert np.array_equal(d, g)
    assert np.array_equal(drawn[-1], given[-1][shapes.formation_order(given[-1])[0]])


@pytest.fixture
def traj():
    rng = np.random.default_rng(1)
    p0 = rng.standard_normal(6) + 1j * rng.standard_normal(6)
    return lc.trajectory(lc.presets.darboux(6, 1j), p0, steps=25)


def test_import_does_not_need_matplotlib():
    code = ("import sys, lambdacirc, lambdacirc.plot, lambdacirc.cli, lambdacirc.figures, "
            "lambdacirc.phase_map, lambdacirc.shapes; print('matplotlib' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "False"


def test_plot_configuration_closed_and_open():
    pts = np.exp(2j * np.pi * np.arange(5) / 5)
    ax = lplot.plot_configuration(pts, color="red")
    assert isinstance(ax, Axes)
    (line,) = ax.lines
    x, y = line.get_data()
    assert len(x) == 6 and x[0] == x[-1] and y[0] == y[-1]
    assert np.allclose(x[:5] + 1j * np.asarray(y[:5]), pts)
    fig, ax2 = plt.subplots()
    assert lplot.plot_configuration(pts, ax=ax2, closed=False) is ax2
    assert len(ax2.lines[0].get_data()[0]) == 5
    with pytest.raises(ValueError):
        lplot.plot_configuration(np.zeros((2, 3)))
    plt.close("all")


def test_plot_trajectory(traj):
    fig, ax = plt.subplots()
    assert lplot.plot_trajectory(traj, ax=ax) is ax
    paths = [ln for ln in ax.lines if len(ln.get_data()[0]) == traj.shape[0]]
    assert len(paths) == traj.shape[1]
    for k, ln in enumerate(paths):
        x, y = ln.get_data()
        assert np.allclose(np.asarray(x) + 1j * np.asarray(y), traj[:, k])
    with pytest.raises(ValueError):
        lplot.plot_trajectory(traj[0])
    plt.close("all")


def test_three_panel(traj, tmp_path):
    fig = lplot.three_panel(traj, title="test title", last=4)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 3
    assert fig._suptitle.get_text() == "test title"
    # panel 1: initial + first iteration, closed polygons
    a1 = fig.axes[0]
    x0, y0 = a1.lines[0].get_data()
    assert np.allclose(np.asarray(x0[:-1]) + 1j * np.asarray(y0[:-1]), traj[0])
    # panel 3: 4 rescaled configurations, each with unit RMS spread
    drawn = _panel3_shapes(fig.axes[2], traj.shape[1])
    assert len(drawn) == 4
    for z in drawn:
        assert np.sqrt(np.mean(np.abs(z - z.mean()) ** 2)) == pytest.approx(1.0)
    fig.savefig(tmp_path / "f.png", dpi=40)
    assert (tmp_path / "f.png").stat().st_size > 1000
    plt.close(fig)


def test_three_panel_with_limit_and_deviations(traj):
    lim = traj[-1].mean()
    fig = lplot.three_panel(traj, limit=lim, last=2)
    want = shapes.normalised_deviation(traj[-1], lim)
    assert np.allclose(_panel3_shapes(fig.axes[2], traj.shape[1])[-1],
                       want[shapes.formation_order(want)[0]])
    devs = 1e-200 * np.exp(2j * np.pi * np.arange(6) / 6)[None, :] * np.array([[1], [2], [3]])
    fig2 = lplot.three_panel(traj, deviations=devs)
    drawn = _panel3_shapes(fig2.axes[2], traj.shape[1])
    assert len(drawn) == 3
    assert np.allclose(np.abs(drawn[0]), 1.0)
    plt.close("all")


def test_three_panel_draws_given_shapes(traj):
    """With shapes (made where the data is, lambdacirc.shapes.last_shapes), panel 3 draws
    exactly those; the default is last_shapes of the trajectory."""
    given = shapes.last_shapes(traj, limit=traj[-1].mean(), last=3)
    fig = lplot.three_panel(traj, shapes=given, reference="limit point")
    _same_shapes(_panel3_shapes(fig.axes[2], traj.shape[1]), given)
    assert "P(t) − L" in fig.axes[2].get_xlabel()
    plt.close("all")


def test_normalised_deviation():
    z = 3 + 2j + 5 * np.exp(2j * np.pi * np.arange(4) / 4)
    d = shapes.normalised_deviation(z, 3 + 2j)
    assert np.allclose(d, np.exp(2j * np.pi * np.arange(4) / 4))
    assert np.array_equal(shapes.normalised_deviation(np.zeros(3)), np.zeros(3))
    assert not hasattr(lplot, "normalised_deviation")  # it lives in lambdacirc.shapes only


def test_last_shapes():
    traj = np.arange(12, dtype=complex).reshape(4, 3) * (1 + 1j)
    assert np.array_equal(shapes.last_shapes(traj, last=2),
                          shapes.normalised_deviation(traj[-2:]))
    assert shapes.last_shapes(traj, last=10).shape == (4, 3)
    devs = np.array([1, -1, 0], dtype=complex)
    assert shapes.last_shapes(traj, deviations=devs).shape == (1, 3)


def test_phase_map_drawing(tmp_path):
    """plot.phase_map draws the grid phase_map.compute makes, shaded by phase_map.shade."""
    data = phase_map.compute("darboux", 5, 0.1, -1, 1, -1, 1, (5, 4))
    assert len(data["labels"]) == 4 and len(data["labels"][0]) == 5
    sh = phase_map.shade(data["rate"])
    assert sh.shape == (4, 5) and np.all((sh >= 0) & (sh <= 1))
    fig = lplot.phase_map(data, shade=sh, marks=[0.5, 1j])
    assert isinstance(fig, Figure)
    image = fig.axes[0].images[0]
    i, j = 0, 0
    want = np.array(lplot.FORMATION_COLOURS[data["labels"][i][j]]) * (0.35 + 0.65 * sh[i, j])
    rgba = image.to_rgba(image.get_array())[i, j]
    assert np.allclose(rgba[:3] * image.get_alpha()[i, j], want)  # over the black background
    plt.close(fig)
    path = tmp_path / "pm.png"
    assert lplot.phase_map(data, path, dpi=40) == path and path.stat().st_size > 1000
    assert np.array_equal(phase_map.shade(np.full((2, 2), np.nan)), np.ones((2, 2)))


def test_animate(traj, tmp_path):
    calls = []
    path = tmp_path / "a.gif"
    ret = lplot.animate(traj[:8], path, fps=5, progress_callback=lambda i, n: calls.append(i))
    assert ret == str(path)
    from PIL import Image

    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 8
    assert len(calls) == 8


def test_public_functions_have_docstrings():
    for mod in (lplot, shapes, phase_map):
        for name in mod.__all__:
            obj = getattr(mod, name)
            if callable(obj):
                assert obj.__doc__, name


# --- axis labels and marker legends ------------------------------------------------------


def _legend_markers(ax):
    leg = ax.get_legend()
    # legend_handles from matplotlib 3.7, legendHandles before (the floor is 3.6)
    handles = getattr(leg, "legend_handles", None) or leg.legendHandles
    return [h.get_marker() for h in handles]


def _legend_texts(ax):
    leg = ax.get_legend()
    assert leg is not None, ax.get_title()
    return [t.get_text() for t in leg.get_texts()]


def test_three_panel_axes_are_labelled(traj):
    fig = lplot.three_panel(traj, last=3)
    for ax in fig.axes:
        assert ax.get_xlabel().startswith("x") and ax.get_ylabel().startswith("y"), ax.get_title()
    assert fig.axes[0].get_xlabel() == "x = Re P" and fig.axes[0].get_ylabel() == "y = Im P"
    assert "/ s$_t$" in fig.axes[2].get_xlabel() and "spread at step t" in fig.axes[2].get_title()
    fig2 = lplot.three_panel(traj, last=3, rate=0.9)
    assert "ρ$^{t-T}$ s$_T$" in fig2.axes[2].get_xlabel()
    assert "ρ = |μ$_{dom}$| = 0.9" in fig2.axes[2].get_title()
    assert lplot.plot_configuration(traj[0]).get_xlabel() == "x = Re P"
    assert lplot.plot_trajectory(traj).get_ylabel() == "y = Im P"
    plt.close("all")


def test_three_panel_marker_legends(traj):
    """Panel 2's legend names the start and end markers of plot_trajectory (open circle,
    dot), panel 3's the shape, agent 0's square and the reference point's cross; the proxy
    markers are the ones drawn."""
    fig = lplot.three_panel(traj, last=3, reference="limit point", limit=traj[-1].mean())
    assert _legend_texts(fig.axes[0]) == ["t = 0", "t = 1"]
    assert _legend_texts(fig.axes[1]) == ["start (t = 0)", f"end (t = {traj.shape[0] - 1})",
                                          "path"]
    markers = _legend_markers(fig.axes[1])
    assert markers[:2] == ["o", "."]
    drawn = {ln.get_marker() for ln in fig.axes[1].lines if len(ln.get_xdata()) == 1}
    assert drawn == {"o", "."}
    texts = _legend_texts(fig.axes[2])
    assert texts == ["last step", "2 steps before", "agent 0", "limit point"]
    markers = _legend_markers(fig.axes[2])
    assert markers == ["o", "o", "s", "+"]
    assert _legend_texts(lplot.three_panel(traj, last=1).axes[2]) == ["last step", "agent 0",
                                                                      "origin"]
    plt.close("all")


# --- panel 3 of the tie cases: scaled by the rate -----------------------------------------

TIE_CASES = [("darboux", 0.0), ("centroid_gathering", 0.1)]


def _tie_case(preset, alpha):
    """The figures' data of the tie case λ = −1 (lambdacirc figures' defaults: N = 7,
    seed 0, 100 iterations): the case's check and its extras."""
    from lambdacirc import figures
    from lambdacirc.scenario import make_operator, random_polygon

    op = make_operator(preset, 7, lam=-1.0, alpha=alpha)
    p0 = random_polygon(7, 0)
    a = lc.asymptotics(op, p0=p0, time="discrete")
    row, ex = figures.check_case(op, p0, 100)
    return a, row, ex


def _rms_about(points, centre=0.0):
    return np.sqrt(np.mean(np.abs(np.asarray(points) - centre) ** 2, axis=-1))


def _conic_residual(points):
    """The smallest singular value over the largest of the design matrix of a general conic
    a x² + b xy + c y² + d x + e y + f = 0 through ``points``: 0 when they all lie on one
    conic."""
    z = np.ravel(points)
    x, y = z.real, z.imag
    m = np.column_stack([x * x, x * y, y * y, x, y, np.ones_like(x)])
    sv = np.linalg.svd(m, compute_uv=False)
    return sv[-1] / sv[0]


@pytest.mark.parametrize("preset,alpha", TIE_CASES)
def test_tie_case_panel3_is_stationary(preset, alpha):
    """λ = −1: two dominant modes of equal modulus ρ (conjugate eigenvalues) beat. Divided by
    ρ^t, the last steps lie on one fixed ellipse Σ c_l e^{±iθt} v_l and, the two modes being
    orthogonal (λ-twisted Fourier vectors with |λ| = 1), their RMS distance from the limit is
    the same at every step; divided each by its own spread, neither holds.

    Tolerances: what is left outside the dominant modes after 100 steps is gap^100 relative
    (checked < 1e-8 below), so both quantities are exact up to ~1e-8; 1e-6 leaves a margin of
    100, while the old scaling is off by more than 1e-2 in each (measured: the RMS ratio
    ~0.5–0.9, the conic residual ~1e-2)."""
    a, row, ex = _tie_case(preset, alpha)
    assert len(a.dominant_modes) == 2 and a.arrival is None
    mus = np.asarray(a.dominant_eigenvalues)
    assert abs(abs(mus[0]) - abs(mus[1])) < 1e-12 and abs(mus[0] - mus[0].conjugate()) > 1e-3
    assert a.gap ** 100 < 1e-8
    new = ex["shapes"]
    assert new.shape == (5, 7)
    assert ex["rate"] == pytest.approx(abs(mus[0]), rel=1e-12)
    rms = _rms_about(new)
    assert np.ptp(rms) / rms.mean() < 1e-6
    assert _conic_residual(new) < 1e-6
    # the same five steps, each by its own RMS spread (the old panel 3): visibly not fixed
    old = shapes.last_shapes(ex["traj"], last=5)
    rms_old = _rms_about(old)
    assert np.ptp(rms_old) / rms_old.mean() > 1e-2
    assert _conic_residual(old) > 1e-3
    # the last scaled step has unit spread about its centroid, as the RMS scaling's
    assert _rms_about(new[-1], new[-1].mean()) == pytest.approx(1.0)
    # what panel 3 draws is these shapes
    fig = lplot.three_panel(ex["traj"], shapes=new, reference=ex["reference"], rate=ex["rate"])
    _same_shapes(_panel3_shapes(fig.axes[2], 7), new)
    plt.close(fig)


def test_rate_scaled():
    """rate_scaled divides consecutive steps by rate^(t−T) and all by the last's spread."""
    mu = 0.8 * np.exp(0.3j)
    v = np.exp(2j * np.pi * np.arange(5) / 5) + 0.5
    devs = np.array([mu ** t * v for t in range(10, 14)]) * 1e-200  # tiny: no underflow
    got = shapes.rate_scaled(devs, abs(mu))
    want = np.array([np.exp(0.3j * t) * v for t in range(10, 14)])
    want /= _rms_about(want[-1], want[-1].mean())
    assert np.allclose(got, want, rtol=1e-12, atol=1e-12)
    assert np.array_equal(shapes.last_shapes(None, deviations=devs, rate=abs(mu)), got)
    traj = np.vstack([np.zeros((2, 5)), devs + 3.0])
    assert np.allclose(shapes.last_shapes(traj + 0j, limit=3.0, last=4, rate=abs(mu)),
                       shapes.rate_scaled(traj[-4:] - 3.0, abs(mu)))
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="rate"):
            shapes.rate_scaled(devs, bad)
    with pytest.raises(ValueError, match="double precision"):
        shapes.rate_scaled(np.ones((3, 4)), 1e-300)
    assert np.array_equal(shapes.rate_scaled(np.zeros((2, 3)), 0.5), np.zeros((2, 3)))


# --- the phase map: one image of the labels -----------------------------------------------


def test_phase_map_image_is_the_label_array():
    """The AxesImage holds, per pixel, the index of that grid point's label in
    FORMATION_COLOURS (black's index where λ = 0 was skipped), with the grid's orientation
    (row i = the i-th Im value, drawn with origin at the bottom)."""
    data = phase_map.compute("darboux", 5, 0.1, -1, 1, -1, 1, (9, 7))
    assert any(l is None for row in data["labels"] for l in row)  # λ = 0 is on this grid
    names = list(lplot.FORMATION_COLOURS)
    want = np.array([[len(names) if l is None else names.index(l) for l in row]
                     for row in data["labels"]])
    assert len(np.unique(want)) >= 3
    fig = lplot.phase_map(data, shade=phase_map.shade(data["rate"]))
    (image,) = fig.axes[0].images
    assert image.origin == "lower"
    assert np.array_equal(np.asarray(image.get_array()), want)
    # and every code is drawn in its label's colour (black for no label)
    rgba = image.to_rgba(want)
    for k, name in enumerate(names):
        if (want == k).any():
            assert np.allclose(rgba[want == k][:, :3], lplot.FORMATION_COLOURS[name])
    assert np.allclose(rgba[want == len(names)][:, :3], 0.0)
    plt.close(fig)


def test_phase_map_keeps_the_look():
    """Rendered, each grid cell has the colour of the formula
    colour × (0.35 + 0.65 · shade), black for λ = 0, to 3/255: Agg rounds the colour and the
    alpha to 8 bits and truncates their product (three roundings of up to 1/255 each; measured
    up to 1.95/255), where the former RGB image was rounded once. A blend over any other
    background than black (white: + (1 − alpha)) is off by far more. The lines and the legend are removed first so the cell centres are unobstructed."""
    data = phase_map.compute("darboux", 5, 0.1, -1, 1, -1, 1, (5, 5))
    sh = phase_map.shade(data["rate"])
    assert np.ptp(sh) > 0.5
    fig = lplot.phase_map(data, shade=sh, dpi=100)
    ax = fig.axes[0]
    for art in list(ax.lines) + list(ax.collections):
        art.remove()
    ax.get_legend().remove()
    fig.canvas.draw()
    buf = np.asarray(fig.canvas.buffer_rgba())[..., :3] / 255.0
    h = buf.shape[0]
    for i, y in enumerate(data["im"]):
        for j, x in enumerate(data["re"]):
            lab = data["labels"][i][j]
            want = (np.zeros(3) if lab is None else
                    np.array(lplot.FORMATION_COLOURS[lab]) * (0.35 + 0.65 * sh[i, j]))
            px, py = ax.transData.transform((x, y))
            got = buf[int(round(h - py)), int(round(px))]
            assert np.allclose(got, want, atol=3 / 255), (i, j, lab)
    plt.close(fig)


def test_phase_map_codes():
    names = list(lplot.FORMATION_COLOURS)
    got = lplot.phase_map_codes([["point", None], ["irregular", "no such label"]])
    assert got.dtype.kind == "i"
    assert got.tolist() == [[0, lplot.NO_FORMATION], [names.index("irregular"),
                                                      lplot.NO_FORMATION]]


# --- panel 3 joins the agents around the formation ------------------------------------------


def _crossings(z, closed=True):
    """The number of pairs of non-adjacent edges of the closed polygon z[0], z[1], …, z[0]
    (the open path z[0], …, z[-1] when not ``closed``) that cross (0 for a simple one)."""
    n = len(z)
    pts = [(p.real, p.imag) for p in z]

    def orient(a, b, c):
        return np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))

    count = 0
    edges = n if closed else n - 1
    for i in range(edges):
        for j in range(i + 2, edges):
            if i == 0 and j == n - 1:
                continue  # adjacent through the closing edge
            a, b, c, d = pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]
            if orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0:
                count += 1
    return count


def test_formation_order():
    """An ellipse visited in the order 3k mod 7 (a dominant mode's order) is a star in index
    order and a simple polygon in formation order; collinear points go along their line,
    open."""
    th = 2 * np.pi * ((3 * np.arange(7)) % 7) / 7
    ell = 2.0 * np.cos(th) + 0.5j * np.sin(th) + (1 + 1j)
    assert _crossings(ell) > 0
    order, closed = shapes.formation_order(ell)
    assert closed and sorted(order) == list(range(7))
    assert _crossings(ell[order]) == 0
    line = (1 + 2j) * np.array([0.3, -1.0, 2.0, 0.0, 1.0]) + 5
    order, closed = shapes.formation_order(line)
    assert not closed and np.all(np.diff((line[order] - 5) / (1 + 2j)).real > 0)
    assert shapes.formation_order(np.zeros(4))[1]  # a point: any order
    # a spiral c·ζ^k: along its arm (index order), open; labelled collinear: along the line
    arm = 0.9 ** np.arange(7) * np.exp(0.7j * np.arange(7))
    assert list(shapes.formation_order(arm, "spiral")[0]) == list(range(7))
    assert not shapes.formation_order(arm, "elliptic_spiral")[1]
    assert shapes.formation_order(arm)[1]  # unlabelled: by angle, closed
    near = line + 1e-6j * np.array([1, -1, 1, -1, 1])
    assert not shapes.formation_order(near, "collinear")[1]
    assert list(shapes.formation_order(np.array([1, 2j]))[0]) == [0, 1]


@pytest.mark.parametrize("preset,lam", [("darboux", 1), ("darboux", 0.1), ("darboux", -1),
                                        ("darboux", np.exp(1j * np.pi / 4) / 2),
                                        ("centroid_gathering", 1), ("centroid_gathering", 1j),
                                        ("centroid_gathering", np.exp(1j * np.pi / 4) / 2)])
def test_figures_panel3_is_a_simple_polygon_with_one_agent_0(preset, lam):
    """The figures' panel 3 (N = 7, seed 0): the last step is drawn as a simple polygon (no
    chord across the formation; in index order Darboux λ = 0.1 and centroid gathering λ = 1
    cross themselves), or as an open path along a line or along a spiral's arm (closed, it
    would cut across the spiral); agent 0 is marked once, on it; the title names the scaling
    as the axis labels do (no "P(t) − 0")."""
    from lambdacirc import figures
    from lambdacirc.scenario import make_operator, random_polygon

    op = make_operator(preset, 7, lam=complex(lam), alpha=0.1)
    _, ex = figures.check_case(op, random_polygon(7, 0), 100)
    fig = lplot.three_panel(ex["traj"], shapes=ex["shapes"], reference=ex["reference"],
                            rate=ex["rate"], formation=ex["formation"])
    ax = fig.axes[2]
    drawn = _panel3_shapes(ax, 7)
    is_open = len([ln for ln in ax.lines if len(ln.get_xdata()) == 8]) == 0
    assert is_open == (ex["formation"] in ("collinear", "spiral"))
    assert len(drawn) == 5 and _crossings(drawn[-1], closed=not is_open) == 0, (preset, lam)
    if ex["formation"] == "spiral":  # along the arm: index order, the distance to the
        assert np.array_equal(drawn[-1], ex["shapes"][-1])  # centre monotone in k
    squares = [ln for ln in ax.lines if ln.get_marker() == "s"]
    assert len(squares) == 1
    assert squares[0].get_xdata()[0] == ex["shapes"][-1, 0].real
    title, xlabel = ax.get_title(), ax.get_xlabel()
    assert "− 0" not in title and "− 0" not in xlabel
    dev = "P(t) − L" if ex["reference"] == "limit point" else "P(t)"
    assert dev in xlabel and "ρ$^{t-T}$ s$_T$" in xlabel and "s$_T$" in title
    assert (ex["reference"] == "limit point") == (lam == 1)
    if preset == "darboux" and lam in (0.1,) or preset == "centroid_gathering" and lam == 1:
        assert _crossings(ex["shapes"][-1]) > 0  # what index order draws
    plt.close(fig)


def test_figure_labels_are_not_smaller_than_ticks(traj):
    fig = lplot.three_panel(traj, title="t", rate=0.9)
    for ax in fig.axes:
        tick = ax.xaxis.get_major_ticks()[0].label1.get_fontsize()
        assert ax.xaxis.label.get_fontsize() >= tick and ax.yaxis.label.get_fontsize() >= tick
        assert ax.get_legend().get_texts()[0].get_fontsize() >= tick
    data = phase_map.compute("darboux", 5, 0.1, -1, 1, -1, 1, (3, 3))
    fig2 = lplot.phase_map(data)
    ax = fig2.axes[0]
    tick = ax.xaxis.get_major_ticks()[0].label1.get_fontsize()
    assert ax.xaxis.label.get_fontsize() >= tick
    assert ax.get_legend().get_texts()[0].get_fontsize() >= tick
    plt.close("all")


def test_phase_map_legend_shows_the_marks_drawn():
    """λ = 0 is drawn as a red ×, and the legend's entry for it is that marker (not a patch
    of another colour); each entry once."""
    data = phase_map.compute("darboux", 5, 0.1, -1, 1, -1, 1, (3, 3))
    assert data["skipped_lambda_zero"]
    fig = lplot.phase_map(data, marks=[0.5, 1j])
    leg = fig.axes[0].get_legend()
    texts = [t.get_text() for t in leg.get_texts()]
    handles = getattr(leg, "legend_handles", None) or leg.legendHandles
    h = handles[texts.index("λ = 0 (skipped)")]
    assert h.get_marker() == "x" and matplotlib.colors.same_color(h.get_color(), "red")
    drawn = [ln for ln in fig.axes[0].lines if ln.get_marker() == "x"]
    assert len(drawn) == 1 and matplotlib.colors.same_color(drawn[0].get_color(), "red")
    assert len(texts) == len(set(texts)) and "paper's λ" in texts and "|λ| = 1" in texts
    plt.close(fig)
