"""``help()`` of the classes reads as documentation: the first screen (40 lines of
``pydoc.render_doc``) is the class docstring with the constructor's signature, not the
generic text CPython gives the operator slots ("Return self@value.")."""

import inspect
import pydoc

import pytest

import lambdacirc as lc

SCREEN = 40

# class, the constructor's signature, words of its description that must be on the screen
CLASSES = [
    (lc.LambdaCirculant, "LambdaCirculant(m, lam=1.0)",
     ["λ-circulant matrix", "Parameters", "Operators", "op @ x", "solve"]),
    (lc.Toeplitz, "Toeplitz(c, r=None)",
     ["Toeplitz matrix", "Parameters", "Operators", "T @ x", "solve"]),
    (lc.PlanarSystem, "PlanarSystem(x_op, y_op)",
     ["Planar real-linear dynamics", "Parameters", "x_op, y_op", "trajectory"]),
]


def _screen(cls):
    return pydoc.render_doc(cls, renderer=pydoc.plaintext).splitlines()[:SCREEN]


@pytest.mark.parametrize("cls,signature,words", CLASSES, ids=lambda v: getattr(v, "__name__", ""))
def test_first_screen_of_help_is_the_class_docstring(cls, signature, words):
    screen = "\n".join(_screen(cls))
    assert signature in screen, screen
    for w in words:
        assert w in screen, (w, screen)
    assert "Return self@value." not in screen and "Return self+value." not in screen
    # the docstring comes before any method: the first dunder (or pyo3's generic __new__,
    # "(*args, **kwargs)", at the end of a short page) after every word of it
    first_method = screen.find("Methods defined here")
    if first_method >= 0:
        assert all(screen.index(w) < first_method for w in words + [signature])
    assert "(*args, **kwargs)" not in screen[:first_method if first_method >= 0 else None]


@pytest.mark.parametrize("cls,signature,words", CLASSES, ids=lambda v: getattr(v, "__name__", ""))
def test_constructor_signature_is_introspectable(cls, signature, words):
    """inspect.signature of the class is the constructor's: from its ``__text_signature__``
    (pyo3, Python 3.10 and later) or, on 3.9, from lambdacirc._signatures."""
    import sys

    want = signature[len(cls.__name__):]
    if sys.version_info >= (3, 10):
        assert cls.__text_signature__ == want
    assert str(inspect.signature(cls)) == want


def test_results_classes_say_where_they_come_from():
    for cls, maker in [(lc.Asymptotics, "lambdacirc.asymptotics("),
                       (lc._core.TrajectoryIter, "lambdacirc.trajectory_iter(")]:
        doc = cls.__doc__
        assert maker in doc and len(doc.splitlines()) >= 4, cls


def test_python_3_9_signatures_are_the_classes_own():
    """lambdacirc._signatures gives the constructors their signatures where pyo3 cannot (an
    abi3 build on Python 3.9): its texts are the ones the classes report on later Pythons, and
    on 3.9 inspect.signature shows them."""
    import sys

    from lambdacirc import _core, _signatures

    for name, text in _signatures.TEXT_SIGNATURES.items():
        cls = getattr(_core, name)
        if sys.version_info >= (3, 10):
            assert cls.__text_signature__ == text, name
        assert str(inspect.signature(cls)) == text, name
        assert str(_signatures.signature_of(text)) == text
