"""The documentation site's Sphinx extensions (docs/_ext): plain_bars escapes the moduli
|x| of docstring prose and nothing else, stub_signatures types a text signature from the
stubs without changing its names, order or defaults."""

import ast
import inspect
import pathlib
import sys

import pytest

pytest.importorskip("sphinx")  # the docs extra
ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import plain_bars  # noqa: E402
import stub_signatures  # noqa: E402

import lambdacirc as lc  # noqa: E402


def test_bars_of_prose_are_escaped_not_those_of_literals():
    lines = ["|λ| < 1 and ``|x|`` here", "Example::", "", "    y = |b|", "", "after |c|"]
    assert plain_bars.escape(lines) == [
        r"\|λ\| < 1 and ``|x|`` here", "Example::", "", "    y = |b|", "", r"after \|c\|"]


def test_every_signature_of_the_stubs_is_typed_with_its_run_time_defaults():
    stubs = stub_signatures.stub_annotations(
        pathlib.Path(lc.__file__).parent / "_core.pyi")
    assert stubs["evolve"] == ({"op": "LambdaCirculant", "p0": "ArrayLike", "t": "float",
                                "time": "TimeKind"}, "CArray")
    assert stubs["LambdaCirculant"][0] == {"m": "ArrayLike", "lam": "Number"}
    assert "LambdaCirculant.__matmul__" not in stubs   # overloaded: left untyped
    assert (stub_signatures.typed("(op, p0, t, time='discrete')", stubs["evolve"][0])
            == "(op: LambdaCirculant, p0: ArrayLike, t: float, time: TimeKind='discrete')")
    # Every stubbed public function keeps its run-time parameters, in order, once typed.
    for name in ("evolve", "trajectory", "asymptotics", "classify", "modes"):
        text = inspect.signature(getattr(lc, name))
        (fn,) = ast.parse(f"def f{stub_signatures.typed(str(text), stubs[name][0])}: pass").body
        args = [*fn.args.posonlyargs, *fn.args.args, *fn.args.kwonlyargs]
        assert [a.arg for a in args] == list(text.parameters), name
        assert all(a.annotation is not None for a in args), name
        assert ([ast.unparse(d) for d in fn.args.defaults + fn.args.kw_defaults if d]
                == [repr(p.default) for p in text.parameters.values()
                    if p.default is not inspect.Parameter.empty]), name


def test_python_annotations_are_shown_as_written():
    text, returns = stub_signatures.as_written(lc.paradiag.AllAtOnce.apply, drop_first=True)
    assert text.startswith("(x: npt.ArrayLike, *, axis: int = 0")
    assert returns == "Array"
