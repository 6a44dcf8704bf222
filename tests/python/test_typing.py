"""The stubs against the runtime, and the numpy fit.

* Every public callable of ``lambdacirc._core`` has a stub, and ``inspect.signature`` (what
  ``help()`` prints) reports the stub's parameter names, kinds and defaults: the stub file is
  parsed with ``ast``, so a default that drifts on either side fails here.
* ``np.asarray(op)`` / ``np.array(op, dtype=...)`` give the dense matrix (numpy's
  ``__array__`` protocol, with its ``copy`` keyword), with the same size guard as
  ``to_dense``.
* ``repr(Asymptotics)`` is a Python repr: ``None`` and floats, no Rust ``Some(...)``.
"""

import ast
import inspect
import math
import pathlib
import pydoc
import warnings

import numpy as np
import pytest

import lambdacirc as lc
from lambdacirc import _core

STUB = pathlib.Path(_core.__file__).with_name("_core.pyi")
# Slot wrappers that CPython creates for the number and comparison protocols: their runtime
# signatures are CPython's own ``(self, value, /)``, not the binding's.
SLOTS = {
    "__add__", "__radd__", "__sub__", "__rsub__", "__mul__", "__rmul__", "__truediv__",
    "__rtruediv__", "__matmul__", "__rmatmul__", "__neg__", "__pos__", "__pow__", "__rpow__",
    "__eq__", "__ne__", "__lt__", "__le__", "__gt__", "__ge__", "__iter__", "__next__",
    "__repr__", "__hash__",
}


def _stub_tree():
    return ast.parse(STUB.read_text(encoding="utf-8"))


def _is_overload(fn):
    return any(isinstance(d, ast.Name) and d.id == "overload" for d in fn.decorator_list)


def _is_property(fn):
    return any(isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list)


def _stub_params(fn, drop_first):
    """[(name, kind, default)] of a stub function; default is inspect.Parameter.empty or the
    literal value."""
    a = fn.args
    out = []
    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    for i, (arg, d) in enumerate(zip(positional, defaults)):
        if drop_first and i == 0:
            continue
        kind = "POSITIONAL_ONLY" if arg in a.posonlyargs else "POSITIONAL_OR_KEYWORD"
        out.append((arg.arg, kind, inspect.Parameter.empty if d is None else ast.literal_eval(d)))
    for arg, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((arg.arg, "KEYWORD_ONLY",
                    inspect.Parameter.empty if d is None else ast.literal_eval(d)))
    return out


def _runtime_params(obj):
    sig = inspect.signature(obj)
    return [(p.name, p.kind.name, p.default) for p in sig.parameters.values()]


def _same_default(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return type(a) is type(b) and a == b or (a is b)


def _stub_callables():
    """(qualified name, runtime object, stub FunctionDef, drop_first) for every stub function
    and method that is not a property, an overload or a protocol slot."""
    items = []
    for node in _stub_tree().body:
        if isinstance(node, ast.FunctionDef) and not _is_overload(node):
            items.append((node.name, getattr(_core, node.name), node, False))
        elif isinstance(node, ast.ClassDef):
            cls = getattr(_core, node.name)
            for fn in node.body:
                if not isinstance(fn, ast.FunctionDef) or _is_property(fn) or _is_overload(fn):
                    continue
                if fn.name in SLOTS:
                    continue
                is_static = any(isinstance(d, ast.Name) and d.id == "staticmethod"
                                for d in fn.decorator_list)
                obj = cls if fn.name == "__new__" else getattr(cls, fn.name)
                items.append((f"{node.name}.{fn.name}", obj, fn, not is_static))
    return items


CALLABLES = _stub_callables()


@pytest.mark.parametrize("name,obj,fn,drop_first", CALLABLES, ids=[c[0] for c in CALLABLES])
def test_runtime_signature_is_the_stubs(name, obj, fn, drop_first):
    runtime = _runtime_params(obj)
    if name.endswith(".__new__") or not drop_first:
        stub = _stub_params(fn, drop_first=name.endswith(".__new__"))
    else:
        stub = _stub_params(fn, drop_first=True)
        # inspect.signature of a method looked up on the class includes self.
        assert runtime and runtime[0][0] == "self", runtime
        runtime = runtime[1:]
    assert [p[:2] for p in runtime] == [p[:2] for p in stub], name
    for (pname, _, rd), (_, _, sd) in zip(runtime, stub):
        assert _same_default(rd, sd), f"{name}: {pname} defaults to {rd!r} at run time, {sd!r} in the stub"


def test_overloaded_methods_have_runtime_signatures():
    """The overloaded __array__ takes numpy 2's keywords (dtype=None, copy=None)."""
    params = _runtime_params(_core.LambdaCirculant.__array__)
    assert params == [
        ("self", "POSITIONAL_ONLY", inspect.Parameter.empty),
        ("dtype", "POSITIONAL_OR_KEYWORD", None),
        ("copy", "POSITIONAL_OR_KEYWORD", None),
    ]


def test_every_public_callable_has_a_stub():
    stubbed = {node.name for node in _stub_tree().body
               if isinstance(node, (ast.FunctionDef, ast.ClassDef))}
    public = {n for n in dir(_core) if not n.startswith("__") and callable(getattr(_core, n))}
    assert public - stubbed == set()
    assert stubbed - public == set()
    # The core's callables need a stub; the package's own Python functions and classes
    # (lc.sweep, lc.SolveResult) carry their annotations, which scripts/typecheck.sh checks
    # with mypy --strict.
    for name in lc.__all__:
        obj = getattr(lc, name)
        if callable(obj) and not inspect.isfunction(obj) and obj.__module__ == "lambdacirc._core":
            assert name in stubbed, name
    for name in lc.presets.__all__:
        assert name in stubbed or name == "eigenvalues_closed_form", name


def test_help_shows_the_real_defaults():
    cases = {
        lc.LambdaCirculant: "(m, lam=1.0)",
        lc.presets.darboux: "(n, lam=1.0)",
        lc.presets.cyclic_pursuit: "(n, lam=1.0, rotation=0.0)",
        lc.asymptotics: "(op, p0=None, time='discrete', tie_rtol=None)",
        lc.LambdaCirculant.from_first_column: "(c, lam=1.0)",
    }
    for obj, sig in cases.items():
        assert str(inspect.signature(obj)) == sig
        assert sig.strip("()") in pydoc.render_doc(obj), obj
        assert "..." not in str(inspect.signature(obj))


def test_no_ellipsis_default_anywhere():
    for name, obj, _, _ in CALLABLES:
        for p in inspect.signature(obj).parameters.values():
            assert p.default is not Ellipsis, f"{name}: {p.name}=..."


def test_classes_cannot_be_subclassed_as_the_stub_says():
    final = [node.name for node in _stub_tree().body if isinstance(node, ast.ClassDef)
             and any(isinstance(d, ast.Name) and d.id == "final" for d in node.decorator_list)]
    assert sorted(final) == ["Asymptotics", "LambdaCirculant", "MultilevelCirculant",
                             "MultilevelToeplitz",
                             "PlanarSystem", "Toeplitz", "TrajectoryIter", "_ParadiagDiagonal",
                             "_ParadiagTime", "_StageAllAtOnce", "_StageModes"]
    for name in final:
        with pytest.raises(TypeError):
            type("Sub", (getattr(_core, name),), {})


# --- numpy's __array__ protocol -------------------------------------------------------------

@pytest.fixture
def op():
    return lc.LambdaCirculant([1.0, 2.0 - 1j, 3.0], lam=-0.5 + 0.25j)


def test_asarray_is_the_dense_matrix(op):
    a = np.asarray(op)
    assert a.dtype == np.complex128 and a.shape == (3, 3)
    np.testing.assert_array_equal(a, op.to_dense())
    np.testing.assert_array_equal(np.array(op), op.to_dense())
    # a fresh array each time, owned by numpy (writing it leaves the operator alone)
    a[0, 0] = 99
    np.testing.assert_array_equal(op.first_row, [1.0, 2.0 - 1j, 3.0])


def test_array_with_a_dtype(op):
    np.testing.assert_array_equal(np.array(op, dtype=np.complex64), op.to_dense().astype(np.complex64))
    assert np.array(op, dtype=np.complex64).dtype == np.complex64
    real = lc.LambdaCirculant([1.0, 2.0, 3.0], lam=2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpy's ComplexWarning: the zero imaginary parts go
        r = np.asarray(real, dtype=np.float64)
    assert r.dtype == np.float64
    np.testing.assert_array_equal(r, real.to_dense().real)
    # complex → real drops the imaginary part with numpy's own ComplexWarning
    with pytest.warns(np.exceptions.ComplexWarning if hasattr(np, "exceptions") else Warning):
        np.asarray(op, dtype=np.float64)


def test_array_copy_semantics(op):
    # copy=True and the default make the (always new) dense matrix
    np.testing.assert_array_equal(op.__array__(copy=True), op.to_dense())
    np.testing.assert_array_equal(op.__array__(), op.to_dense())
    # copy=False: numpy 2's "never copy" cannot be honoured, there is no array to share
    with pytest.raises(ValueError, match="copy=False"):
        op.__array__(copy=False)
    if np.lib.NumpyVersion(np.__version__) >= "2.0.0":
        with pytest.raises(ValueError):
            np.asarray(op, copy=False)
        with pytest.raises(ValueError):
            np.array(op, copy=False)


def test_array_size_guard():
    # 2**17 points: the dense matrix needs 256 GiB, refused before numpy writes anything.
    big = lc.LambdaCirculant(np.ones(1 << 17))
    with pytest.raises(MemoryError, match=r"256\.? ?GiB"):
        np.asarray(big)
    with pytest.raises(MemoryError):
        big.to_dense()


def test_array_bad_arguments(op):
    with pytest.raises(TypeError):
        np.asarray(op, dtype="not a dtype")
    with pytest.raises(TypeError):
        op.__array__(copy="yes")


def test_numpy_functions_see_the_matrix(op):
    d = op.to_dense()
    np.testing.assert_allclose(np.linalg.det(op), np.linalg.det(d), rtol=1e-12)
    assert np.asarray([op, op]).shape == (2, 3, 3)


# --- Asymptotics.__repr__ ------------------------------------------------------------------

def _asymptotics_cases():
    p0 = np.exp(2j * np.pi * np.arange(7) / 7) + 0.3 * np.arange(7)
    return [
        lc.asymptotics(lc.presets.darboux(7, 1), p0),                       # arrival, gap
        lc.asymptotics(lc.presets.cyclic_pursuit(6, 1, 0.3), p0[:6], "continuous"),
        lc.asymptotics(lc.LambdaCirculant([1.0]), [1.0]),                    # gap None
        lc.asymptotics(lc.presets.darboux(7, -1)),
    ]


@pytest.mark.parametrize("a", _asymptotics_cases())
def test_asymptotics_repr_is_python(a):
    r = repr(a)
    assert "Some(" not in r and "None)" not in r.replace("=None)", "")
    assert r.startswith("Asymptotics(") and r.endswith(")")
    # every field is the repr of its Python value, evaluable back to that value
    call = ast.parse(r, mode="eval").body
    assert isinstance(call, ast.Call) and call.func.id == "Asymptotics"
    fields = {k.arg: k.value for k in call.keywords}
    assert list(fields) == ["time", "dominant_modes", "rate", "rotation", "gap", "convergence",
                            "formation", "arrival"]
    for name in ("time", "dominant_modes", "rate", "rotation", "gap", "convergence", "formation"):
        value = ast.literal_eval(fields[name])
        expected = getattr(a, name)
        if isinstance(expected, float) and math.isnan(expected):
            assert math.isnan(value)
        else:
            assert value == expected and type(value) is type(expected), name
    if a.arrival is None:
        assert ast.literal_eval(fields["arrival"]) is None
    else:
        assert ast.unparse(fields["arrival"]) == repr(a.arrival)


def test_asymptotics_repr_floats_round_trip():
    a = _asymptotics_cases()[0]
    call = ast.parse(repr(a), mode="eval").body
    fields = {k.arg: k.value for k in call.keywords}
    assert ast.literal_eval(fields["rate"]) == a.rate  # repr(float): shortest round-trip form
    assert a.gap is not None and ast.literal_eval(fields["gap"]) == a.gap
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        repr(a)
