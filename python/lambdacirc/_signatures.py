"""The constructors' signatures of the extension's classes on Python 3.9.

pyo3 gives a class the signature of its ``#[new]`` (``#[pyo3(text_signature = ...)]``, read by
``inspect.signature`` and ``help()`` from the class's ``__text_signature__``) only from Python
3.10 in an abi3 build: before 3.10 the limited API would leave the signature's text in
``__doc__``. On 3.9 :func:`install` sets each class's ``__signature__`` from the same text
instead, so ``help(lambdacirc.LambdaCirculant)`` starts with ``LambdaCirculant(m, lam=1.0)``
there too. tests/python/test_docstrings.py checks the texts against ``__text_signature__``.
"""

from __future__ import annotations

import sys
from types import ModuleType

# The constructor of each class, as its ``#[pyo3(text_signature)]`` in src/python/ says.
TEXT_SIGNATURES = {
    "LambdaCirculant": "(m, lam=1.0)",
    "PlanarSystem": "(x_op, y_op)",
    "Toeplitz": "(c, r=None)",
    "_ParadiagDiagonal": "(columns, diagonals, alpha)",
    "_ParadiagTime": "(n_t, alpha)",
}


def signature_of(text: str) -> object:
    """The ``inspect.Signature`` of a text signature such as ``"(m, lam=1.0)"`` (positional
    or keyword parameters with literal defaults)."""
    import ast
    import inspect

    (fn,) = ast.parse(f"def f{text}: pass").body
    assert isinstance(fn, ast.FunctionDef)
    args = fn.args.args
    defaults = [None] * (len(args) - len(fn.args.defaults)) + list(fn.args.defaults)
    return inspect.Signature([
        inspect.Parameter(a.arg, inspect.Parameter.POSITIONAL_OR_KEYWORD,
                          default=inspect.Parameter.empty if d is None else ast.literal_eval(d))
        for a, d in zip(args, defaults)])


def install(core: ModuleType) -> None:
    """On Python before 3.10, set ``__signature__`` of each class of ``core`` (the extension
    module) in :data:`TEXT_SIGNATURES` that has no ``__text_signature__``; nothing on later
    Pythons."""
    if sys.version_info >= (3, 10):
        return
    for name, text in TEXT_SIGNATURES.items():
        cls = getattr(core, name)
        if getattr(cls, "__text_signature__", None) is None:
            cls.__signature__ = signature_of(text)
