"""Tests of the ``lambdacirc`` command-line tool (python/lambdacirc/cli.py) and of the library
modules it runs: lambdacirc.figures (the paper's experiment), lambdacirc.phase_map,
lambdacirc.scenario and the progress bar."""

import io
import json
import re
import warnings
import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")
os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402

import lambdacirc as lc  # noqa: E402
from lambdacirc import _progress, cli, figures, phase_map, scenario  # noqa: E402


def run(argv):
    """Call cli.main and return its exit code (SystemExit codes included)."""
    try:
        return cli.main([str(a) for a in argv])
    except SystemExit as exc:
        return exc.code


def _not_blank_png(path):
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 50 and img.shape[1] > 50
    rgb = img[..., :3]
    assert not np.all(rgb >= 0.999), f"{path} is all white"
    q = (rgb[::2, ::2].reshape(-1, 3) * 255).astype(np.uint32)
    distinct = np.unique(q[:, 0] << 16 | q[:, 1] << 8 | q[:, 2])
    assert len(distinct) > 20, f"{path} has only {len(distinct)} colours"


# ------------------------------------------------------------------------------ figures


@pytest.fixture(scope="module")
def figures_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    code = run(["figures", "--out", out, "--quiet"])
    return out, code


def test_figures_exit_code_and_files(figures_dir):
    out, code = figures_dir
    assert code == 0
    names = [c["name"] + ".png" for c in figures.paper_cases()]
    assert len(names) == 14 and len(set(names)) == 14
    assert "darboux_lambda_1.png" in names
    assert "centroid_alpha0.1_lambda_0.5.png" in names
    for name in names:
        path = out / name
        assert path.exists(), name
        assert path.stat().st_size > 10_000
        _not_blank_png(path)


def test_figures_summary_rows_agree(figures_dir):
    out, _ = figures_dir
    data = json.loads((out / "summary.json").read_text())
    rows = data["rows"]
    assert len(rows) == 14
    assert all(r["agree"] for r in rows), [r["file"] for r in rows if not r["agree"]]
    by_file = {r["file"]: r for r in rows}
    # λ = 1: fixed limit (the centroid), the arrival is what is compared
    d1 = by_file["darboux_lambda_1.png"]
    assert d1["predicted"]["fixed_limit"]
    assert d1["predicted"]["formation_of_limit"] == "point"
    assert d1["predicted"]["arrival"]["dominant_modes"] == [1, 6]
    assert d1["predicted"]["formation"] == "ellipse" == d1["observed"]["formation"]
    p0 = np.array([complex(*z) for z in data["meta"]["p0"]])
    assert np.allclose(complex(*d1["predicted"]["limit_point"]), p0.mean())
    c1 = by_file["centroid_alpha0.1_lambda_1.png"]
    assert c1["predicted"]["arrival"]["rate"] == pytest.approx(0.05)
    assert "evolve_modes" in c1["observed"]["deviation_method"]
    # the slow case is simulated further than the figure's 100 iterations
    slow = by_file["darboux_lambda_0.5e_i1.25pi.png"]
    assert slow["iterations"] == 100 and slow["observed"]["steps"] > 100
    assert slow["predicted"]["gap"] ** slow["observed"]["steps"] < 1e-8
    assert slow["observed"]["at_paper_iterations"]["fraction_outside_dominant_modes"] > 0.01
    assert by_file["centroid_alpha0.1_lambda_0.5.png"]["iterations"] == 1000
    for r in rows:
        o, p = r["observed"], r["predicted"]
        assert o["rate"] == pytest.approx(p["compared_rate"], rel=1e-3)
        assert o["formation"] == p["formation"]
    md = (out / "summary.md").read_text()
    assert md.count(".png |") == 14
    assert "14/14 cases agree" in md


def test_figures_prediction_matches_library(figures_dir):
    out, _ = figures_dir
    data = json.loads((out / "summary.json").read_text())
    p0 = np.array([complex(*z) for z in data["meta"]["p0"]])
    assert np.allclose(p0, scenario.random_polygon(7, 0))
    for case, row in zip(figures.paper_cases(), data["rows"]):
        assert row["preset"] == case["preset"] in scenario.PRESETS
        op = scenario.make_operator(case["preset"], 7, lam=case["lam"], alpha=case["alpha"] or 0.0)
        a = lc.asymptotics(op, p0=p0, time="discrete")
        assert row["predicted"]["dominant_modes"] == list(a.dominant_modes)
        want = a.arrival.formation if a.arrival is not None else a.formation
        assert row["predicted"]["formation"] == want


def _one_case(alpha=0.1):
    return [dict(preset="centroid_gathering", lam=1j, lam_text="i", lam_tex="i", alpha=alpha,
                 iterations=20, name="only")]


def test_figures_exit_1_on_disagreement(tmp_path, monkeypatch):
    real = figures.check_case

    def broken(*args, **kw):
        row, ex = real(*args, **kw)
        row["agree"] = False
        return row, ex

    monkeypatch.setattr(figures, "check_case", broken)
    monkeypatch.setattr(figures, "paper_cases", _one_case)
    assert run(["figures", "--out", tmp_path, "--quiet"]) == 1
    assert (tmp_path / "only.png").exists()


def test_figures_library_run(tmp_path):
    """lambdacirc.figures.run is the figures command as a function: the same rows and files
    (here for one case), and compute + write are its two halves."""
    rows = figures.run(tmp_path / "a", cases=_one_case(), fmt="svg")
    assert [r["file"] for r in rows] == ["only.svg"] and rows[0]["agree"]
    assert (tmp_path / "a" / "only.svg").exists()
    assert "1/1 cases agree" in (tmp_path / "a" / "summary.md").read_text()
    results = figures.compute(_one_case(), n=7, seed=0)
    (case, row, extras), = results
    assert row["predicted"] == rows[0]["predicted"] and case["name"] == "only"
    assert extras["shapes"].shape == (5, 7) and extras["reference"] == "origin"
    rows2 = figures.write(tmp_path / "b", results, fmt="svg")
    assert rows2[0]["observed"] == rows[0]["observed"]
    md = figures.summary_markdown(rows2, {"n": 7, "seed": 0})
    assert md.count("only.svg |") == 1


# ------------------------------------------------------------------------------ simulate


def test_simulate_csv(tmp_path):
    out = tmp_path / "run.csv"
    assert run(["simulate", "--preset", "darboux", "--lam", "i", "--n", 5, "--steps", 12,
                "--seed", 3, "--out", out]) == 0
    lines = out.read_text().strip().splitlines()
    assert lines[0] == "step,agent,x,y"
    assert len(lines) - 1 == (12 + 1) * 5
    rows = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    traj = lc.trajectory(lc.presets.darboux(5, 1j), cli.random_polygon(5, 3), steps=12)
    z = rows[:, 2] + 1j * rows[:, 3]
    assert np.array_equal(z.reshape(13, 5), traj)
    assert np.array_equal(rows[:, 0].reshape(13, 5), np.repeat(np.arange(13), 5).reshape(13, 5))


def test_simulate_npz_matches_trajectory(tmp_path):
    out = tmp_path / "run.npz"
    assert run(["simulate", "--preset", "centroid_gathering", "--alpha", 0.2,
                "--lam", "exp(1j*pi/4)/2", "--steps", 40, "--seed", 5, "--out", out]) == 0
    d = np.load(out)
    op = lc.presets.centroid_gathering(7, 0.2, np.exp(1j * np.pi / 4) / 2)
    want = lc.trajectory(op, cli.random_polygon(7, 5), steps=40)
    assert np.array_equal(d["positions"], want)
    assert np.array_equal(d["t"], np.arange(41))


def test_simulate_continuous_pursuit_npz(tmp_path):
    out = tmp_path / "p.npz"
    assert run(["simulate", "--preset", "cyclic_pursuit", "--rotation", 0.3, "--t-end", 2.0,
                "--dt", 0.25, "--out", out]) == 0
    d = np.load(out)
    op = lc.presets.cyclic_pursuit(7, 1, 0.3)
    want = lc.trajectory(op, cli.random_polygon(7, 0), steps=8, time="continuous", dt=0.25)
    assert np.allclose(d["t"], np.arange(9) * 0.25)
    assert np.array_equal(d["positions"], want)


def test_simulate_custom_row_and_positions(tmp_path):
    pos = tmp_path / "p0.csv"
    pos.write_text("x,y\n0,0\n1,0\n1,1\n0,1\n")
    out = tmp_path / "r.npz"
    assert run(["simulate", "--row", "0.5,0.25+0.1j,0,0.25-0.1j", "--lam", "-1",
                "--positions", pos, "--steps", 6, "--out", out]) == 0
    op = lc.LambdaCirculant([0.5, 0.25 + 0.1j, 0, 0.25 - 0.1j], lam=-1)
    want = lc.trajectory(op, np.array([0, 1, 1 + 1j, 1j]), steps=6)
    assert np.allclose(np.load(out)["positions"], want)


def test_simulate_png_and_gif(tmp_path):
    png = tmp_path / "run.png"
    gif = tmp_path / "run.gif"
    assert run(["simulate", "--preset", "centroid_gathering", "--lam", 1, "--steps", 30,
                "--out", png]) == 0
    _not_blank_png(png)
    assert run(["simulate", "--preset", "darboux", "--lam", "-1", "--steps", 15, "--fps", 10,
                "--out", gif, "--quiet"]) == 0
    from PIL import Image

    with Image.open(gif) as im:
        assert im.format == "GIF"
        assert im.n_frames == 16


def test_simulate_text_output(capsys):
    assert run(["simulate", "--preset", "darboux", "--lam", "-1", "--steps", 3]) == 0
    out = capsys.readouterr().out
    assert "final positions" in out and "ellipse" in out


# ------------------------------------------------------------------------------ spectrum


def test_spectrum_json(capsys):
    assert run(["spectrum", "--preset", "darboux", "--lam", "1", "--seed", 0, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    op = lc.presets.darboux(7, 1)
    eig = np.array([complex(*z) for z in d["eigenvalues"]])
    assert np.allclose(eig, op.eigenvalues())
    a = lc.asymptotics(op, p0=scenario.random_polygon(7, 0), time="discrete")
    assert d["asymptotics"]["dominant_modes"] == list(a.dominant_modes)
    assert d["asymptotics"]["arrival"]["formation"] == a.arrival.formation == "ellipse"


def test_spectrum_text(capsys):
    assert run(["spectrum", "--preset", "cyclic_pursuit", "--rotation", "0.2"]) == 0
    out = capsys.readouterr().out
    assert "continuous" in out and "dominant modes" in out and "arrival" in out
    assert run(["spectrum", "--preset", "darboux", "--lam", "0"]) == 0  # λ = 0: no modes
    assert "not available" in capsys.readouterr().out


# ------------------------------------------------------------------------------ phase map


def test_phase_map_matches_asymptotics(tmp_path):
    png, js = tmp_path / "pm.png", tmp_path / "pm.json"
    assert run(["phase-map", "--preset", "centroid_gathering", "--alpha", 0.1, "--res", 5,
                "--re-min", -1, "--re-max", 1, "--im-min", -1, "--im-max", 1,
                "--out", png, "--json", js, "--quiet"]) == 0
    _not_blank_png(png)
    d = json.loads(js.read_text())
    assert len(d["im"]) == 5 and len(d["re"]) == 5
    n_zero = 0
    for i, y in enumerate(d["im"]):
        for j, x in enumerate(d["re"]):
            lam = complex(x, y)
            if lam == 0:
                assert d["labels"][i][j] is None
                n_zero += 1
                continue
            a = lc.asymptotics(lc.presets.centroid_gathering(7, 0.1, lam), time="discrete")
            want = a.arrival.formation if a.arrival is not None else a.formation
            assert d["labels"][i][j] == want, (lam, d["labels"][i][j], want)
            rate = a.arrival.rate if a.arrival is not None else a.rate
            assert d["rate"][i][j] == pytest.approx(rate)
    assert n_zero == 1 and d["skipped_lambda_zero"] == [[0.0, 0.0]]


def test_phase_map_darboux_labels(tmp_path):
    js = tmp_path / "d.json"
    assert run(["phase-map", "--res", 4, "--out", "", "--json", js, "--quiet"]) == 0
    d = json.loads(js.read_text())
    flat = [lab for row in d["labels"] for lab in row]
    assert all(lab in phase_map.FORMATIONS for lab in flat)


# ------------------------------------------------------------------------------ errors, help


@pytest.mark.parametrize("argv", [
    ["simulate", "--n", "0"],
    ["simulate", "--preset", "nope"],
    ["simulate", "--row", "1,x,2"],
    ["simulate", "--row", "0.5,,0.5"],
    ["simulate", "--lam", "abc"],
    ["simulate", "--steps", "-3"],
    ["simulate", "--row", "0.5,0.5", "--n", "3"],
    ["simulate", "--row", "0.5,0.5", "--preset", "darboux"],
    ["simulate", "--out", "x.txt"],
    ["simulate", "--preset", "pursuit", "--dt", "0"],
    ["simulate", "--positions", "/nonexistent/p.csv"],
    ["figures", "--n", "0"],
    ["figures", "--format", "jpg"],
    ["phase-map", "--preset", "pursuit"],
    ["phase-map", "--preset", "cyclic_pursuit"],
    ["simulate", "--seed", "1", "--positions", "p.csv"],
    ["simulate", "--steps", "5", "--t-end", "1"],
    ["phase-map", "--res", "0"],
    ["spectrum", "--n", "-2"],
    ["nosuchcommand"],
    [],
])
def test_bad_arguments_exit_2(argv, capsys):
    assert run(argv) == 2
    err = capsys.readouterr().err
    assert "usage:" in err and "error:" in err


def test_module_help_and_console_errors():
    r = subprocess.run([sys.executable, "-m", "lambdacirc", "--help"], capture_output=True, text=True)
    assert r.returncode == 0
    for cmd in ("figures", "simulate", "spectrum", "phase-map"):
        assert cmd in r.stdout
    r = subprocess.run([sys.executable, "-m", "lambdacirc", "simulate", "--n", "0"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--n" in r.stderr


# ------------------------------------------------------------------------------ helpers


def test_parse_complex():
    assert cli.parse_complex("1") == 1
    assert cli.parse_complex("-1") == -1
    assert cli.parse_complex("i") == 1j
    assert cli.parse_complex("-i") == -1j
    assert cli.parse_complex("1+2j") == 1 + 2j
    assert cli.parse_complex("1+2i") == 1 + 2j
    assert cli.parse_complex("0.5i") == 0.5j
    assert cli.parse_complex("exp(1j*pi/4)/2") == pytest.approx(np.exp(1j * np.pi / 4) / 2)
    assert cli.parse_complex("polar(0.5, 5*pi/4)") == pytest.approx(0.5 * np.exp(1.25j * np.pi))
    for bad in ("", "x", "__import__('os')", "1/0", "exp(1000)"):
        with pytest.raises(ValueError):
            cli.parse_complex(bad)
    assert np.array_equal(cli.parse_row("0.5, 0.5,0"), [0.5, 0.5, 0])


class _Tty(io.StringIO):
    def isatty(self):
        return True


def _bar_lines(text):
    return [ln for ln in re.split(r"[\r\n]+", text) if ln]


def test_progress_bar_silent_unless_tty():
    s = io.StringIO()
    with _progress.bar(10, "work", file=s) as bar:
        for _ in range(10):
            bar.update()
    assert s.getvalue() == ""
    q = _Tty()
    with _progress.bar(3, "work", file=q, quiet=True) as bar:
        bar.update(3)
    assert q.getvalue() == ""


def test_progress_bar_eta_and_width():
    """On a terminal the bar shows the step under way, the count and elapsed<remaining, and
    every redraw fits 80 columns less one (a file without a size counts as 80), even with a
    long item name."""
    t = _Tty()
    with _progress.bar(3, "work", file=t) as bar:
        bar.set_postfix_str("x" * 200)
        bar.update(3)
    text = t.getvalue()
    assert "work" in text and "3/3" in text and text.endswith("\n")
    assert re.search(r"\[\d\d:\d\d<\d\d:\d\d\]", text), text
    assert all(len(ln) <= 79 for ln in _bar_lines(text)), _bar_lines(text)


def test_progress_covers_drawing(tmp_path, monkeypatch):
    """phase-map's bar counts the grid's rows and then the drawing step."""
    t = _Tty()
    monkeypatch.setattr(sys, "stderr", t)
    assert run(["phase-map", "--res", 3, "--out", tmp_path / "pm.png"]) == 0
    lines = _bar_lines(t.getvalue())
    assert any("drawing" in ln for ln in lines) and "4/4" in lines[-1], lines
    t2 = _Tty()
    monkeypatch.setattr(sys, "stderr", t2)
    assert run(["phase-map", "--res", 3, "--out", tmp_path / "pm.png", "--quiet"]) == 0
    assert t2.getvalue() == ""


# ------------------------------------------------------------------------------ names


def test_preset_api_names_and_deprecated_aliases(tmp_path, capsys):
    """--preset takes lambdacirc.presets' names; centroid and pursuit still work, with a note
    on stderr, and give the same run."""
    new, old = tmp_path / "new.npz", tmp_path / "old.npz"
    assert run(["simulate", "--preset", "centroid_gathering", "--steps", 5, "--out", new]) == 0
    assert capsys.readouterr().err == ""
    assert run(["simulate", "--preset", "centroid", "--steps", 5, "--out", old]) == 0
    err = capsys.readouterr().err
    assert "deprecated" in err and "centroid_gathering" in err
    assert np.array_equal(np.load(new)["positions"], np.load(old)["positions"])
    assert run(["spectrum", "--preset", "pursuit"]) == 0
    cap = capsys.readouterr()
    assert "cyclic_pursuit" in cap.err and "continuous time" in cap.out
    js = tmp_path / "pm.json"
    assert run(["phase-map", "--preset", "centroid", "--res", 2, "--out", "", "--json", js]) == 0
    assert json.loads(js.read_text())["preset"] == "centroid_gathering"
    with pytest.warns(DeprecationWarning):
        scenario.make_operator("pursuit", 5)


def test_moved_names_are_deprecated_aliases():
    """The names that left cli.py still resolve from it for one release."""
    for old, new in [("paper_cases", figures.paper_cases), ("check_case", figures.check_case),
                     ("figures_numerics", figures.compute), ("FORMATIONS", phase_map.FORMATIONS),
                     ("FIGURES_MAX_STEPS", figures.MAX_STEPS)]:
        with pytest.warns(DeprecationWarning, match=old):
            assert getattr(cli, old) is new or getattr(cli, old) == new
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cli.parse_complex("i") == 1j  # used by the CLI itself: no warning
    with pytest.raises(AttributeError):
        cli.no_such_name
