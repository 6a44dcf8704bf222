"""Tests of the ``lambdacirc`` command-line tool (python/lambdacirc/cli/) and of the library
modules it runs: lambdacirc.figures (the paper's experiment), lambdacirc.phase_map,
lambdacirc.scenario and the progress bar."""

import argparse
import contextlib
import io
import json
import re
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
from lambdacirc import plot as lplot  # noqa: E402
from lambdacirc._parse import parse_complex, parse_row  # noqa: E402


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


# what `lambdacirc figures` printed, by output directory
_FIGURES_STDOUT = {}


@pytest.fixture(scope="module")
def figures_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = run(["figures", "--out", out, "--quiet"])
    _FIGURES_STDOUT[out] = stdout.getvalue()
    return out, code


def test_figures_exit_code_and_files(figures_dir):
    out, code = figures_dir
    assert code == 0
    # the final line names the files and their size, read back from one of them
    from PIL import Image

    with Image.open(out / "darboux_lambda_1.png") as im:
        size = f"{im.width}x{im.height}"
    assert _FIGURES_STDOUT[out].strip().splitlines()[-1] == (
        f"wrote 14 figures (png, {size}), summary.md and summary.json to {out}")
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
    traj = lc.trajectory(lc.presets.darboux(5, 1j), scenario.random_polygon(5, 3), steps=12)
    z = rows[:, 2] + 1j * rows[:, 3]
    assert np.array_equal(z.reshape(13, 5), traj)
    assert np.array_equal(rows[:, 0].reshape(13, 5), np.repeat(np.arange(13), 5).reshape(13, 5))


def test_simulate_npz_matches_trajectory(tmp_path):
    out = tmp_path / "run.npz"
    assert run(["simulate", "--preset", "centroid_gathering", "--alpha", 0.2,
                "--lam", "exp(1j*pi/4)/2", "--steps", 40, "--seed", 5, "--out", out]) == 0
    d = np.load(out)
    op = lc.presets.centroid_gathering(7, 0.2, np.exp(1j * np.pi / 4) / 2)
    want = lc.trajectory(op, scenario.random_polygon(7, 5), steps=40)
    assert np.array_equal(d["positions"], want)
    assert np.array_equal(d["t"], np.arange(41))


def test_simulate_continuous_pursuit_npz(tmp_path):
    out = tmp_path / "p.npz"
    assert run(["simulate", "--preset", "cyclic_pursuit", "--rotation", 0.3, "--t-end", 2.0,
                "--dt", 0.25, "--out", out]) == 0
    d = np.load(out)
    op = lc.presets.cyclic_pursuit(7, 1, 0.3)
    want = lc.trajectory(op, scenario.random_polygon(7, 0), steps=8, time="continuous", dt=0.25)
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


def _last_line(capsys):
    return capsys.readouterr().out.strip().splitlines()[-1]


def test_writing_commands_end_with_what_they_wrote(tmp_path, capsys):
    """simulate and phase-map end with one "wrote FILE (...)" line per file on stdout, with
    the frame count and the pixels the file holds, also with --quiet and off a terminal
    (capsys: stderr is not a terminal)."""
    from PIL import Image

    gif = tmp_path / "run.gif"
    assert run(["simulate", "--preset", "centroid_gathering", "--lam", 0.5, "--steps", 4,
                "--out", gif, "--quiet"]) == 0
    with Image.open(gif) as im:
        frames, size = im.n_frames, im.size
        durations = []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
    w, h = (round(s * lplot.ANIMATION_DPI) for s in lplot.ANIMATION_FIGSIZE)
    assert frames == 5 and size == (w, h)
    assert set(durations) == {50}  # --fps 20
    assert _last_line(capsys) == f"wrote {gif} (5 frames, {w}x{h})"

    png = tmp_path / "run.png"
    assert run(["simulate", "--steps", 5, "--dpi", 50, "--out", png]) == 0
    with Image.open(png) as im:
        size = im.size
    assert size == tuple(round(s * 50) for s in lplot.THREE_PANEL_FIGSIZE)
    assert _last_line(capsys) == f"wrote {png} ({size[0]}x{size[1]})"

    for ext in ("csv", "npz"):
        out = tmp_path / f"run.{ext}"
        assert run(["simulate", "--n", 5, "--steps", 9, "--out", out]) == 0
        assert _last_line(capsys) == f"wrote {out} (10 configurations x 5 agents)"
    svg = tmp_path / "run.svg"
    assert run(["simulate", "--steps", 3, "--out", svg]) == 0
    assert _last_line(capsys) == f"wrote {svg}"

    pm, js = tmp_path / "pm.png", tmp_path / "pm.json"
    assert run(["phase-map", "--res", 3, "--dpi", 40, "--out", pm, "--json", js]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    with Image.open(pm) as im:
        size = im.size
    assert size == tuple(round(s * 40) for s in lplot.PHASE_MAP_FIGSIZE)
    assert lines == [f"wrote {js} (3x3 grid of λ)", f"wrote {pm} ({size[0]}x{size[1]})"]
    assert len(json.loads(js.read_text())["labels"]) == 3


def test_progress_lines_off_a_terminal(monkeypatch):
    """Off a terminal the progress is plain lines: one when a tenth of the work is passed and
    LINE_INTERVAL seconds have gone by since the last (a fake clock here), none otherwise,
    never a carriage return."""
    now = [0.0]
    monkeypatch.setattr(_progress, "_clock", lambda: now[0])
    s = io.StringIO()
    with _progress.bar(40, "simulate", file=s) as bar:
        bar.set_postfix_str("animation")
        for _ in range(40):
            now[0] += 0.25  # 10 s in all: a line every 2 s, at 20 %, 40 %, ...
            bar.update(1)
    lines = s.getvalue().splitlines()
    assert "\r" not in s.getvalue()
    assert [ln.split(":")[1].split()[0] for ln in lines] == ["20%", "40%", "60%", "80%", "100%"]
    assert lines[0] == "simulate: 20% (8/40) 2 s elapsed, about 8 s left, animation"
    # a fast run says nothing; --quiet nothing at all
    s = io.StringIO()
    with _progress.bar(100, "simulate", file=s) as bar:
        bar.update(100)
    assert s.getvalue() == ""
    s = io.StringIO()
    with _progress.bar(100, "simulate", file=s, quiet=True) as bar:
        now[0] += 100.0
        bar.update(100)
    assert s.getvalue() == ""


def _subcommands():
    parser = cli.build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return parser, sub.choices


def test_every_option_has_help_and_its_default():
    """Every option of every subcommand has help text; every option that takes a value says
    its default (the value itself where there is one, argparse's %(default)s)."""
    _, commands = _subcommands()
    assert set(commands) == {"figures", "simulate", "spectrum", "phase-map"}
    for name, p in commands.items():
        text = " ".join(p.format_help().split())
        for action in p._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            opt = "/".join(action.option_strings)
            assert action.help and len(action.help.split()) >= 2, (name, opt)
            if action.nargs == 0:  # a flag: off unless given
                continue
            assert "default" in action.help, (name, opt, action.help)
            if action.default is not None:
                shown = "" if action.default == "" else str(action.default)
                assert f"default: {shown}" in text, (name, opt, shown)


def _exit_rows(help_text):
    table = help_text.split("exit status:")[1]
    return {int(ln.split()[0]): ln for ln in table.strip().splitlines() if ln[:3].strip().isdigit()}


def test_each_command_lists_only_its_exit_codes():
    """Exit 1 (a disagreeing prediction) is figures' alone; spectrum writes no file, so its
    exit 3 is about printing."""
    parser, commands = _subcommands()
    for name, p in commands.items():
        rows = _exit_rows(p.format_help())
        assert (1 in rows) == (name == "figures"), name
        assert "disagree" not in " ".join(rows.values()) or name == "figures", name
        assert {0, 2, 3, 4, 130} <= set(rows), name
    assert "printing" in _exit_rows(commands["spectrum"].format_help())[3]
    assert "writing" in _exit_rows(commands["simulate"].format_help())[3]
    top = _exit_rows(parser.format_help())
    assert "figures" in top[1]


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
    ["simulate", "--preset", "cyclic_pursuit", "--dt", "0"],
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
    assert parse_complex("1") == 1
    assert parse_complex("-1") == -1
    assert parse_complex("i") == 1j
    assert parse_complex("-i") == -1j
    assert parse_complex("1+2j") == 1 + 2j
    assert parse_complex("1+2i") == 1 + 2j
    assert parse_complex("0.5i") == 0.5j
    assert parse_complex("exp(1j*pi/4)/2") == pytest.approx(np.exp(1j * np.pi / 4) / 2)
    assert parse_complex("polar(0.5, 5*pi/4)") == pytest.approx(0.5 * np.exp(1.25j * np.pi))
    for bad in ("", "x", "__import__('os')", "1/0", "exp(1000)"):
        with pytest.raises(ValueError):
            parse_complex(bad)
    assert np.array_equal(parse_row("0.5, 0.5,0"), [0.5, 0.5, 0])


class _Tty(io.StringIO):
    def isatty(self):
        return True


def _bar_lines(text):
    return [ln for ln in re.split(r"[\r\n]+", text) if ln]


def test_progress_bar_silent_when_quiet_or_fast():
    s = io.StringIO()
    with _progress.bar(10, "work", file=s) as bar:  # off a terminal and under LINE_INTERVAL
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


def test_preset_takes_only_the_presets_names(tmp_path, capsys):
    """--preset takes lambdacirc.presets' names only: the short names centroid and pursuit are
    usage errors listing the accepted names, and scenario.make_operator refuses them."""
    out = tmp_path / "r.npz"
    assert run(["simulate", "--preset", "centroid_gathering", "--steps", 5, "--out", out]) == 0
    assert capsys.readouterr().err == ""
    for argv in (["simulate", "--preset", "centroid", "--steps", 5],
                 ["spectrum", "--preset", "pursuit"],
                 ["phase-map", "--preset", "centroid", "--res", 2, "--out", ""]):
        assert run(argv) == 2
        err = capsys.readouterr().err
        assert f"invalid choice: {argv[2]!r}" in err and "centroid_gathering" in err, err
    with pytest.raises(ValueError, match="preset must be one of 'darboux', 'centroid_gathering', 'cyclic_pursuit', got 'pursuit'"):
        scenario.make_operator("pursuit", 5)


def test_moved_names_are_not_in_cli():
    """The library's names live in their own modules only; lambdacirc.cli has the command line's
    entry points."""
    for old in ("paper_cases", "check_case", "figures_numerics", "FORMATIONS", "FIGURES_MAX_STEPS",
                "run_figures", "phase_map_data", "plot_phase_map", "parse_complex",
                "no_such_name"):
        with pytest.raises(AttributeError):
            getattr(cli, old)
    assert callable(cli.main) and callable(cli.build_parser)
