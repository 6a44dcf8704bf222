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
    polys = [ln for ln in fig.axes[2].lines if len(ln.get_data()[0]) == traj.shape[1] + 1]
    assert len(polys) == 4
    for ln in polys:
        x, y = ln.get_data()
        z = np.asarray(x[:-1]) + 1j * np.asarray(y[:-1])
        assert np.sqrt(np.mean(np.abs(z - z.mean()) ** 2)) == pytest.approx(1.0)
    fig.savefig(tmp_path / "f.png", dpi=40)
    assert (tmp_path / "f.png").stat().st_size > 1000
    plt.close(fig)


def test_three_panel_with_limit_and_deviations(traj):
    lim = traj[-1].mean()
    fig = lplot.three_panel(traj, limit=lim, last=2)
    polys = [ln for ln in fig.axes[2].lines if len(ln.get_data()[0]) == traj.shape[1] + 1]
    want = shapes.normalised_deviation(traj[-1], lim)
    x, y = polys[-1].get_data()
    assert np.allclose(np.asarray(x[:-1]) + 1j * np.asarray(y[:-1]), want)
    devs = 1e-200 * np.exp(2j * np.pi * np.arange(6) / 6)[None, :] * np.array([[1], [2], [3]])
    fig2 = lplot.three_panel(traj, deviations=devs)
    polys = [ln for ln in fig2.axes[2].lines if len(ln.get_data()[0]) == traj.shape[1] + 1]
    assert len(polys) == 3
    x, y = polys[0].get_data()
    assert np.allclose(np.abs(np.asarray(x[:-1]) + 1j * np.asarray(y[:-1])), 1.0)
    plt.close("all")


def test_three_panel_draws_given_shapes(traj):
    """With shapes (made where the data is, lambdacirc.shapes.last_shapes), panel 3 draws
    exactly those; the default is last_shapes of the trajectory."""
    given = shapes.last_shapes(traj, limit=traj[-1].mean(), last=3)
    fig = lplot.three_panel(traj, shapes=given, reference="limit point")
    polys = [ln for ln in fig.axes[2].lines if len(ln.get_data()[0]) == traj.shape[1] + 1]
    assert len(polys) == 3
    for ln, cfg in zip(polys, given):
        x, y = ln.get_data()
        assert np.array_equal(np.asarray(x[:-1]) + 1j * np.asarray(y[:-1]), cfg)
    assert "limit point" in fig.axes[2].get_title()
    plt.close("all")


def test_normalised_deviation():
    z = 3 + 2j + 5 * np.exp(2j * np.pi * np.arange(4) / 4)
    d = shapes.normalised_deviation(z, 3 + 2j)
    assert np.allclose(d, np.exp(2j * np.pi * np.arange(4) / 4))
    assert np.array_equal(shapes.normalised_deviation(np.zeros(3)), np.zeros(3))
    with pytest.warns(DeprecationWarning, match="lambdacirc.shapes"):
        assert lplot.normalised_deviation is shapes.normalised_deviation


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
    img = fig.axes[0].images[0].get_array()
    i, j = 0, 0
    want = np.array(lplot.FORMATION_COLOURS[data["labels"][i][j]]) * (0.35 + 0.65 * sh[i, j])
    assert np.allclose(img[i, j], want)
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
