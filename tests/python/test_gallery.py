"""The gallery's examples (examples/plot_*.py) run and each makes a figure: every example
asserts what it shows (a predicted formation against the simulation, iteration counts against
the guides' tables, closed forms), so running it is its test. Each runs in this process, as
sphinx-gallery runs it, with matplotlib's Agg backend; its figures are closed afterwards.
The Python blocks of the getting-started pages (docs/getting-started/*.md) run too, each
page's blocks in order in one namespace, as a reader would type them."""

import ast
import pathlib
import re
import runpy

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("plot_*.py"))
GETTING_STARTED = [ROOT / "docs" / "getting-started" / f"{name}.md"
                   for name in ("index", "swarm", "paradiag", "toeplitz")]

# The examples the gallery must hold (numbered: the gallery shows them in file-name order); a
# missing or renamed one fails test_the_gallery_is_complete.
EXPECTED = {
    "plot_01_darboux.py",
    "plot_02_centroid.py",
    "plot_03_phase_map.py",
    "plot_04_pursuit_polygon.py",
    "plot_05_paradiag_heat.py",
    "plot_06_toeplitz_pcg.py",
    "plot_07_dask_sweep.py",
}


def test_the_gallery_is_complete():
    missing = EXPECTED - {p.name for p in EXAMPLES}
    assert not missing, f"the gallery lacks {sorted(missing)}"


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_has_a_title_and_cells(path):
    # sphinx-gallery's format: the module docstring opens with the gallery title, underlined
    # with "=" to its length, and the code is cut into cells by "# %%" lines
    source = path.read_text(encoding="utf-8")
    lines = (ast.get_docstring(ast.parse(source), clean=True) or "").splitlines()
    assert len(lines) >= 3 and lines[0].strip(), f"{path.name} has no title"
    assert lines[1] == "=" * len(lines[0]), f"{path.name}: the title's underline"
    assert source.count("\n# %%") >= 2, f"{path.name} has no cells"


@pytest.fixture
def pyplot():
    """matplotlib's pyplot on the Agg backend, with no figure open before the test and none
    left after it."""
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.close("all")
    yield plt
    plt.close("all")


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs_and_draws(path, pyplot, capsys):
    if "dask" in path.name:
        pytest.importorskip("distributed", reason="dask.distributed is not installed")
    runpy.run_path(str(path), run_name="__main__")
    assert pyplot.get_fignums(), f"{path.name} made no figure"
    # each example states what it checked
    assert capsys.readouterr().out.strip(), f"{path.name} printed nothing"


@pytest.mark.parametrize("page", GETTING_STARTED, ids=lambda p: p.name)
def test_getting_started_code_runs(page, pyplot, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a page may save a figure
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), re.S)
    assert blocks, f"{page.name} has its examples"
    namespace = {}
    for code in blocks:
        exec(compile(code, str(page), "exec"), namespace)
