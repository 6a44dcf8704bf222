"""The API reference of the documentation site (docs/api/*.rst) documents every public name
at the path it is imported from: each name of ``__all__`` of lambdacirc and of its public
modules has its autodoc directive, each public module its page section, and nothing names a
private path (lambdacirc._core.X) that readers do not import."""

import importlib
import pathlib
import re

import lambdacirc as lc

ROOT = pathlib.Path(__file__).resolve().parents[2]
API = ROOT / "docs" / "api"
MODULES = ["lambdacirc", "lambdacirc.paradiag", "lambdacirc.preconditioners",
           "lambdacirc.presets", "lambdacirc.plot", "lambdacirc.shapes", "lambdacirc.phase_map",
           "lambdacirc.figures", "lambdacirc.scenario"]
DIRECTIVE = re.compile(r"^\.\. (auto\w+|currentmodule|argparse)::\s*(\S*)", re.M)


def documented():
    """(kind, full name) of every directive of the API pages."""
    out = set()
    for page in sorted(API.glob("*.rst")):
        module = None
        for kind, name in DIRECTIVE.findall(page.read_text(encoding="utf-8")):
            if kind == "currentmodule":
                module = name
            elif kind == "automodule":
                out.add((kind, name))
            elif kind.startswith("auto"):
                out.add((kind, name if "." in name or module is None else f"{module}.{name}"))
    return out


def test_every_public_name_has_its_entry():
    names = {n for _, n in documented()}
    missing = []
    for mod_name in MODULES:
        mod = importlib.import_module(mod_name)
        for name in mod.__all__:
            obj = getattr(mod, name)
            if type(obj).__name__ == "module":
                if f"{mod_name}.{name}" not in names:
                    missing.append(f"{mod_name}.{name} (module)")
            elif f"{mod_name}.{name}" not in names:
                missing.append(f"{mod_name}.{name}")
    assert missing == []


def test_every_public_module_has_its_section_and_the_cli_its_parser():
    modules = {n for k, n in documented() if k == "automodule"}
    assert set(MODULES) | {"lambdacirc.cli"} <= modules
    text = (API / "cli.rst").read_text(encoding="utf-8")
    assert ":module: lambdacirc.cli._parser" in text and ":func: build_parser" in text


def test_no_entry_names_a_private_path():
    private = sorted(n for _, n in documented() if any(p.startswith("_") for p in n.split(".")))
    assert private == []


def test_the_checker_sees_a_missing_name(monkeypatch):
    # The first test fails when a public name has no entry.
    monkeypatch.setattr(lc, "__all__", [*lc.__all__, "a_new_function"])
    monkeypatch.setattr(lc, "a_new_function", len, raising=False)
    try:
        test_every_public_name_has_its_entry()
    except AssertionError as e:
        assert "lambdacirc.a_new_function" in str(e)
    else:
        raise AssertionError("a public name without an entry went unnoticed")
