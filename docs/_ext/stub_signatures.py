"""Signatures with their types as the sources write them.

* The classes and functions of the Rust extension ``lambdacirc._core`` carry their signatures
  as text (``__text_signature__``: names and real defaults, no types); their types are in
  ``lambdacirc/_core.pyi``. Each parameter's annotation and the return annotation of the
  stub's definition are added to the signature autodoc shows, keeping the run-time names,
  order and defaults (tests/python/test_typing.py checks that the two agree). An overloaded
  name keeps its untyped signature (one line cannot show several).
* The Python functions' annotations are shown as written (``npt.ArrayLike``, ``CArray``),
  not evaluated: evaluated, numpy's aliases would print as their whole expansion.
"""

from __future__ import annotations

import ast
import inspect
import pathlib
import sys
from typing import Any

from sphinx.application import Sphinx

CORE = "lambdacirc._core"


def stub_annotations(path: pathlib.Path) -> dict[str, tuple[dict[str, str], str | None]]:
    """qualified name -> ({parameter: annotation}, return annotation) of every function and
    method of the stub that is not overloaded; a class's entry is its ``__new__``'s."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: dict[str, tuple[dict[str, str], str | None]] = {}
    overloaded: set[str] = set()

    def visit(body: list[ast.stmt], prefix: str) -> None:
        for node in body:
            if isinstance(node, ast.ClassDef):
                visit(node.body, f"{node.name}.")
            elif isinstance(node, ast.FunctionDef):
                name = prefix + node.name
                if any(isinstance(d, ast.Name) and d.id == "overload"
                       for d in node.decorator_list):
                    overloaded.add(name)
                a = node.args
                params = {p.arg: ast.unparse(p.annotation)
                          for p in [*a.posonlyargs, *a.args, *a.kwonlyargs]
                          if p.annotation is not None}
                out[name] = (params, ast.unparse(node.returns) if node.returns else None)
                if node.name == "__new__":
                    out[prefix.rstrip(".")] = out[name]

    visit(tree.body, "")
    return {k: v for k, v in out.items() if k not in overloaded}


def typed(signature: str, params: dict[str, str]) -> str:
    """`signature` (a text signature such as ``(m, lam=1.0)``) with each parameter that
    `params` names annotated: ``(m: ArrayLike, lam: Number = 1.0)``."""
    (fn,) = ast.parse(f"def f{signature}: pass").body
    assert isinstance(fn, ast.FunctionDef)
    for p in [*fn.args.posonlyargs, *fn.args.args, *fn.args.kwonlyargs]:
        if p.arg in params:
            p.annotation = ast.parse(params[p.arg], mode="eval").body
    return "(" + ast.unparse(fn.args) + ")"


class _Written:
    """An annotation that prints as its source text (inspect would quote a string)."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


def as_written(obj: Any, drop_first: bool) -> tuple[str, str | None] | None:
    """The signature of a Python function with its annotations' source text (those of a
    module with ``from __future__ import annotations`` are strings), without the first
    parameter when `drop_first` (self); None when it has no string annotations."""
    try:
        sig = inspect.signature(obj, eval_str=False)
    except (TypeError, ValueError):
        return None
    params = list(sig.parameters.values())[1 if drop_first else 0:]
    anns = [p.annotation for p in params] + [sig.return_annotation]
    if not any(isinstance(a, str) for a in anns):
        return None

    def written(a: Any) -> Any:
        return _Written(a) if isinstance(a, str) else a

    text = str(sig.replace(parameters=[p.replace(annotation=written(p.annotation))
                                       for p in params],
                           return_annotation=inspect.Signature.empty))
    ret = sig.return_annotation
    return text, (None if ret is inspect.Signature.empty
                  else ret if isinstance(ret, str) else inspect.formatannotation(ret))


def _from_core(obj: Any) -> bool:
    owner = getattr(obj, "__objclass__", obj)
    return getattr(owner, "__module__", None) == CORE or getattr(obj, "__module__", None) == CORE


def setup(app: Sphinx) -> dict[str, Any]:
    import lambdacirc

    stubs = stub_annotations(pathlib.Path(lambdacirc.__file__).parent / "_core.pyi")

    def process(app: Sphinx, what: str, name: str, obj: Any, options: Any,
                signature: str | None, return_annotation: str | None) -> Any:
        if not signature or what not in ("class", "function", "method"):
            return None
        if not _from_core(obj):
            if what == "class":
                init = getattr(obj, "__init__", None)
                if not inspect.isfunction(init):
                    return None
                found = as_written(init, drop_first=True)
                return None if found is None else (found[0], None)
            if not inspect.isfunction(obj):
                return None
            # A method is its class's function: the first parameter is self (autodoc drops it
            # too), except for a staticmethod.
            owner = sys.modules.get(obj.__module__)
            static = False
            qual = obj.__qualname__.split(".")
            if what == "method" and len(qual) > 1 and owner is not None:
                cls: Any = owner
                for part in qual[:-1]:
                    cls = getattr(cls, part, None)
                static = isinstance(inspect.getattr_static(cls, qual[-1], None), staticmethod)
            return as_written(obj, drop_first=what == "method" and not static)
        # The stub's name: "LambdaCirculant.solve", "darboux" (whatever module re-exports it).
        key = getattr(obj, "__qualname__", None)
        if key not in stubs:
            return None
        params, returns = stubs[key]
        try:
            text = typed(signature, params)
        except SyntaxError:   # a signature autodoc has already rewritten beyond Python's
            return None
        return text, (None if what == "class" else returns)

    # Before numpydoc's handler (priority 500), whose answer would otherwise be the one used.
    app.connect("autodoc-process-signature", process, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
