"""The inputs of the operator: how m, λ, x and out are converted, and every class of bad
input. A valid input of any numeric dtype, layout or array-like type gives the result of its
C-contiguous complex128 copy (to 2ε, the same kernel on the same values) and is never
modified; a bad one (empty, non-finite, wrong shape or length, non-numeric, out of range for
a double, a wrong ``out``) raises ValueError or TypeError whose message names the argument
and the problem. Sizes that cannot be allocated raise MemoryError naming the
size, never an abort or a PanicException: each such case runs in a subprocess, so that an
abort fails the test instead of killing the suite; the arrays cost no memory or disk (a
memmap of a sparse file, or a stride-0 view).

Errors of the algebra are in test_algebra.py, of solve's options in test_solve.py, of ``@``'s
shapes in test_matmul.py.
"""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from cases import EPS, KINDS, LC, XKINDS, _xcall, assert_msg, rng_for, wellcond_row
from reference import crandn, relerr


# ---------------------------------------------------------------------------------------
# m and λ: accepted types
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "lam_in", [2, 2.0, 2 + 0j, np.float64(2.0), np.complex128(2.0), np.int64(2), np.float32(2)]
)
def test_lambda_number_types(lam_in):
    op = LC([1.0, 2.0, 3.0], lam=lam_in)
    assert op.lam == 2.0


@pytest.mark.parametrize(
    "conv",
    [
        pytest.param(lambda m: m.real.tolist(), id="float-list"),
        pytest.param(lambda m: tuple(m.real), id="tuple"),
        pytest.param(lambda m: np.round(10 * m.real).astype(np.int64), id="int64"),
        pytest.param(lambda m: np.round(10 * m.real).astype(np.int32).tolist(), id="int-list"),
        pytest.param(lambda m: m.real.astype(np.float32), id="float32"),
        pytest.param(lambda m: m.astype(np.complex64), id="complex64"),
        pytest.param(lambda m: np.repeat(m, 2)[::2], id="strided"),
        pytest.param(lambda m: m[::-1].copy()[::-1], id="negative-stride"),
        pytest.param(lambda m: m.astype(">c16"), id="big-endian"),
    ],
)
def test_first_row_input_types(conv):
    # Any numeric 1-D array-like is read as the complex128 array with the same values.
    m = crandn(rng_for("m-types"), 17)
    given = conv(m)
    want = np.asarray(given).astype(np.complex128)
    op = LC(given, lam=-0.3 + 0.4j)
    np.testing.assert_array_equal(op.first_row, want)
    ref = LC(np.ascontiguousarray(want), lam=-0.3 + 0.4j)
    x = crandn(rng_for("m-types-x"), 17)
    np.testing.assert_array_equal(op @ x, ref @ x)


# ---------------------------------------------------------------------------------------
# x: layouts and dtypes (results must be those of the complex128 copy)
# ---------------------------------------------------------------------------------------


def _readonly(x):
    x = x.copy()
    x.flags.writeable = False
    return x


def _offset_view(x):
    """A C-contiguous complex128 view that starts one entry into its base."""
    buf = np.empty(x.size + 1, dtype=np.complex128)
    buf[1:] = x.ravel()
    return buf[1:].reshape(x.shape)


def misaligned(x):
    """x's values in a C-contiguous complex128 array whose data address is not a multiple of
    8, as Dask's zero-copy deserialisation can make them (np.frombuffer of a bytearray)."""
    buf = bytearray(x.nbytes + 16)
    addr = np.frombuffer(buf, dtype=np.uint8).ctypes.data
    off = (4 - addr) % 8
    y = np.frombuffer(buf, dtype=np.complex128, count=x.size, offset=off).reshape(x.shape)
    y[...] = x
    return y


def _base_offset(v):
    return v.__array_interface__["data"][0] - v.base.__array_interface__["data"][0]


# (id, the variant of x, what makes it that variant, the shapes it exists for). A 1-D array
# cannot be Fortran-ordered without being C-ordered, or a transposed view, so those two are
# 2-D only.
_X_VARIANTS = [
    ("strided", lambda x: np.repeat(x, 2, axis=-1)[..., ::2],
     lambda v: not v.flags.c_contiguous, (1, 2)),
    ("negative-stride", lambda x: x[..., ::-1].copy()[..., ::-1],
     lambda v: v.strides[-1] < 0, (1, 2)),
    ("fortran", np.asfortranarray,
     lambda v: v.flags.f_contiguous and not v.flags.c_contiguous, (2,)),
    ("transposed-view", lambda x: np.ascontiguousarray(np.swapaxes(x, 0, -1)).swapaxes(0, -1),
     lambda v: v.base is not None and not v.flags.c_contiguous, (2,)),
    ("float64", lambda x: x.real.copy(), lambda v: v.dtype == np.float64, (1, 2)),
    ("float32", lambda x: x.real.astype(np.float32), lambda v: v.dtype == np.float32, (1, 2)),
    ("complex64", lambda x: x.astype(np.complex64), lambda v: v.dtype == np.complex64, (1, 2)),
    ("int64", lambda x: np.round(10 * x.real).astype(np.int64),
     lambda v: v.dtype == np.int64, (1, 2)),
    ("int32", lambda x: np.round(10 * x.real).astype(np.int32),
     lambda v: v.dtype == np.int32, (1, 2)),
    ("bool", lambda x: x.real > 0, lambda v: v.dtype == np.bool_, (1, 2)),
    ("big-endian", lambda x: x.astype(">c16"),
     lambda v: v.dtype.kind == "c" and v.dtype.byteorder == ">", (1, 2)),
    ("view", _offset_view,
     lambda v: v.dtype == np.complex128 and v.flags.c_contiguous and v.base is not None
     and _base_offset(v) > 0, (1, 2)),
    ("read-only", _readonly, lambda v: not v.flags.writeable, (1, 2)),
    ("misaligned", misaligned,
     lambda v: v.dtype == np.complex128 and v.flags.c_contiguous and not v.flags.aligned,
     (1, 2)),
]
_SHAPES = {1: (64,), 2: (3, 64)}
X_VARIANTS = [pytest.param(make, check, _SHAPES[d], id=f"{name}-{d}d")
              for name, make, check, dims in _X_VARIANTS for d in dims]


@pytest.mark.parametrize("kind", KINDS + ["solve"])
@pytest.mark.parametrize("variant,check,shape", X_VARIANTS)
def test_x_layouts_and_dtypes(kind, variant, check, shape):
    rng = rng_for("layout", kind, shape)
    op = LC(wellcond_row(rng, 64, 1e4), lam=1e4)
    x = variant(crandn(rng, *shape))
    # The input really is what the ID says (not, e.g., a C-contiguous complex128 array).
    assert check(x)
    xc = np.ascontiguousarray(np.asarray(x).astype(np.complex128))
    assert xc.flags.aligned and not np.shares_memory(x, xc)
    f = lambda v: _xcall(op, kind, v)  # noqa: E731
    y, yc = f(x), f(xc)
    assert y.shape == yc.shape and y.dtype == np.complex128
    # Identical values go through the identical kernel: agreement to rounding.
    assert relerr(y, yc) <= 2 * EPS


@pytest.mark.parametrize("kind", KINDS + ["solve"])
def test_inputs_are_not_modified_and_outputs_are_fresh(kind):
    rng = rng_for("nomod", kind)
    op = LC(wellcond_row(rng, 100, -1j), lam=-1j)
    for shape in [(100,), (2, 100), (64, 100)]:  # (64, 100) is large enough to drop the GIL
        x = crandn(rng, *shape)
        keep = x.copy()
        f = lambda v: _xcall(op, kind, v)  # noqa: E731
        y1 = f(x)
        np.testing.assert_array_equal(x, keep)
        assert not np.shares_memory(y1, x)
        y1_keep = y1.copy()
        y2 = f(x)
        assert not np.shares_memory(y1, y2)
        y2[...] = 0
        np.testing.assert_array_equal(y1, y1_keep)
        assert y1.flags.writeable


# ---------------------------------------------------------------------------------------
# bad m and λ
# ---------------------------------------------------------------------------------------


M_NAME = r"(?i)\bm\b|first row|row"
LAM_NAME = r"(?i)lam|λ"
FINITE = r"(?i)nan|inf|finite"


def test_empty_m():
    for m in ([], np.array([], dtype=complex), ()):
        with pytest.raises(ValueError) as ei:
            LC(m, lam=1.0)
        assert_msg(ei, r"(?i)empty|N ≥ 1|N >= 1|at least|length 0|zero length")


@pytest.mark.parametrize(
    "bad", [float("nan"), float("inf"), -float("inf"), complex(1, float("nan")), complex(float("inf"), 0)], ids=repr
)
@pytest.mark.parametrize("where", [0, 3, 6])
def test_non_finite_m(bad, where):
    m = np.arange(1.0, 8.0).astype(complex)
    m[where] = bad
    with pytest.raises(ValueError) as ei:
        LC(m, lam=0.5)
    assert_msg(ei, FINITE, M_NAME)


@pytest.mark.parametrize("shape", [(2, 3), (1, 4), (4, 1), (2, 2, 2)])
def test_m_not_one_dimensional(shape):
    with pytest.raises(ValueError) as ei:
        LC(np.ones(shape), lam=1.0)
    assert_msg(ei, r"(?i)1-?d|one-dimensional|dimension|ndim|shape")


@pytest.mark.parametrize("m", ["abc", "1 2 3", b"abc", None, [1, "a"], {"a": 1}, object()], ids=repr)
def test_non_numeric_m(m):
    with pytest.raises((TypeError, ValueError)) as ei:
        LC(m, lam=1.0)
    assert_msg(ei, M_NAME)


def test_scalar_m():
    with pytest.raises((ValueError, TypeError)):
        LC(3.0, lam=1.0)


@pytest.mark.parametrize(
    "lam", [float("nan"), float("inf"), complex(0, float("inf")), complex(float("nan"), 1)], ids=repr
)
def test_non_finite_lambda(lam):
    with pytest.raises(ValueError) as ei:
        LC([1.0, 2.0], lam=lam)
    assert_msg(ei, FINITE, LAM_NAME)


@pytest.mark.parametrize("lam", ["1", "abc", None, [1.0], b"1"], ids=repr)
def test_non_numeric_lambda(lam):
    with pytest.raises((TypeError, ValueError)) as ei:
        LC([1.0, 2.0], lam=lam)
    assert_msg(ei, LAM_NAME)


@pytest.mark.parametrize("lam", [10**400, -(10**400), 10**309], ids=["1e400", "-1e400", "1e309"])
def test_lam_too_large_for_a_double(lam):
    for make in (lambda: LC([1.0, 2.0], lam), lambda: LC.from_first_column([1.0, 2.0], lam)):
        with pytest.raises(OverflowError, match=r"lam = -?1000000000.*too large for a double"):
            make()


@pytest.mark.parametrize(
    "c", [[], [1.0, float("nan")], np.ones((2, 2)), "abc", None], ids=["empty", "nan", "2d", "str", "None"]
)
def test_from_first_column_bad_input(c):
    with pytest.raises((ValueError, TypeError)):
        LC.from_first_column(c, 0.5)


# ---------------------------------------------------------------------------------------
# bad x and out
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", XKINDS)
@pytest.mark.parametrize("shape", [(9,), (5,), (3, 9), (7, 3)], ids=str)
def test_x_wrong_length(kind, shape):
    op = LC(np.r_[4.0, np.ones(6)], lam=0.5)  # N = 7, invertible
    bad = shape[-1]
    with pytest.raises(ValueError) as ei:
        _xcall(op, kind, np.ones(shape))
    assert_msg(ei, rf"\b{bad}\b", r"\b7\b")


@pytest.mark.parametrize("kind", XKINDS)
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), complex(0, -float("inf"))], ids=repr)
@pytest.mark.parametrize("shape", [(7,), (2, 7), (64, 7)], ids=str)
def test_x_non_finite(kind, bad, shape):
    op = LC(np.r_[4.0, np.ones(6)], lam=0.5)
    x = np.ones(shape, dtype=complex)
    x.flat[-2] = bad
    with pytest.raises(ValueError) as ei:
        _xcall(op, kind, x)
    assert_msg(ei, FINITE)


@pytest.mark.parametrize("kind", ["matvec", "rmatvec", "solve", "matmul", "rmatmul"])
@pytest.mark.parametrize("x", ["abcdefg", None, b"abcdefg", 3.0], ids=repr)
def test_x_non_numeric_or_scalar(kind, x):
    op = LC(np.r_[4.0, np.ones(6)], lam=0.5)
    with pytest.raises((TypeError, ValueError)):
        _xcall(op, kind, x)


def test_x_list_of_strings():
    op = LC(np.r_[4.0, np.ones(6)], lam=0.5)
    with pytest.raises((TypeError, ValueError)):
        op @ list("abcdefg")


def test_out_messages():
    op = LC(np.arange(1.0, 5.0))
    x = np.ones((2, 4), complex)
    with pytest.raises(TypeError, match=r"complex128 and shape \(2, 4\), got an array of dtype float64 and shape \(2, 4\)"):
        op.apply(x, out=np.empty((2, 4)))
    with pytest.raises(TypeError, match=r"got list"):
        op.apply(x, out=[0] * 8)
    with pytest.raises(ValueError, match=r"out has shape \(4, 2\), but the result has shape \(2, 4\)"):
        op.apply(x, out=np.empty((4, 2), complex))
    with pytest.raises(ValueError, match=r"C-contiguous.*strides \(16, 32\)"):
        op.apply(x, out=np.empty((4, 2), complex).T)
    with pytest.raises(ValueError, match=r"out shares memory with the input x"):
        op.apply(x, out=x)


# ---------------------------------------------------------------------------------------
# sizes that cannot be allocated, each in a subprocess
# ---------------------------------------------------------------------------------------


# 2^38 complex128 entries: 4 TiB, more than any test machine can allocate.
HUGE = 1 << 38


def run_isolated(code, tmp_path):
    """Runs `code` in a fresh interpreter; returns its stdout (it must exit 0)."""
    prelude = textwrap.dedent(
        f"""
        import numpy as np, lambdacirc as lc
        HUGE = {HUGE}
        def sparse(shape, dtype=np.complex128):
            path = {str(tmp_path)!r} + "/sparse.bin"
            return np.memmap(path, dtype=dtype, mode="w+", shape=shape)
        def report(f):
            try:
                f()
            except BaseException as e:
                print(type(e).__name__, "|", e)
            else:
                print("no error")
        """
    )
    p = subprocess.run(
        [sys.executable, "-c", prelude + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, f"exit {p.returncode}; stderr: {p.stderr[-2000:]}"
    return p.stdout.strip()


@pytest.mark.parametrize(
    "code, size",
    [
        # m: the copy into the operator's first row.
        ("report(lambda: lc.LambdaCirculant(sparse((HUGE,))))", "4398046511104 bytes"),
        # x @ op with x of shape (2^32, 64): the result array.
        ("op = lc.LambdaCirculant(np.arange(1.0, 65.0))\nreport(lambda: sparse((HUGE >> 6, 64)) @ op)", "4.00 TiB"),
        ("op = lc.LambdaCirculant(np.arange(1.0, 65.0))\nreport(lambda: op.apply(sparse((HUGE >> 6, 64))))", "4.00 TiB"),
        # op @ x with x of shape (64, 2^32): the result of the column product.
        ("op = lc.LambdaCirculant(np.arange(1.0, 65.0))\nreport(lambda: op @ sparse((64, HUGE >> 6)))", "4.00 TiB"),
        # A stride-0 view of a huge virtual shape: numpy's conversion to C order.
        (
            "op = lc.LambdaCirculant(np.arange(1.0, 65.0))\n"
            "x = np.lib.stride_tricks.as_strided(np.ones(1), shape=(HUGE >> 6, 64), strides=(0, 0))\n"
            "report(lambda: x @ op)",
            "TiB",
        ),
        # The dense matrix of N = 2^20: 2^40 entries.
        ("report(lambda: lc.LambdaCirculant(np.ones(1 << 20)).to_dense())", "16.0 TiB"),
        # float64 m: numpy's conversion to complex128.
        ("report(lambda: lc.LambdaCirculant(sparse((HUGE,), np.float64)))", "TiB"),
    ],
    ids=["m", "x@op", "apply", "op@x", "stride-0", "to_dense", "float m"],
)
def test_huge_sizes_raise_memory_error(code, size, tmp_path):
    out = run_isolated(code, tmp_path)
    assert out.startswith("MemoryError |"), out
    assert size in out, out


def test_out_of_a_huge_shape_is_checked_before_work(tmp_path):
    # out of the wrong (huge) shape is refused by its shape, naming both.
    out = run_isolated(
        "op = lc.LambdaCirculant(np.arange(1.0, 65.0))\n"
        "report(lambda: op.apply(np.ones((2, 64)), out=sparse((HUGE >> 6, 64))))",
        tmp_path,
    )
    assert out.startswith("ValueError |") and "(4294967296, 64)" in out and "(2, 64)" in out, out


def test_misaligned_inputs_are_copied_not_refused():
    # A complex128 array on a misaligned buffer (Dask's zero-copy deserialisation makes them)
    # cannot be borrowed: it is copied, and every call gives the aligned copy's result (it
    # was a TypeError "not contiguous or is misaligned" before).
    import lambdacirc as lc

    rng = rng_for("misaligned")
    n = 12
    m, x, p0 = (crandn(rng, n) for _ in range(3))
    mm, xm, pm = misaligned(m), misaligned(x), misaligned(p0)
    assert not (mm.flags.aligned or xm.flags.aligned or pm.flags.aligned)
    ref = LC(m, lam=0.7 - 0.2j)
    op = LC(mm, lam=0.7 - 0.2j)
    np.testing.assert_array_equal(op.first_row, ref.first_row)
    np.testing.assert_array_equal(op @ xm, ref @ x)
    np.testing.assert_array_equal(xm @ op, x @ ref)
    np.testing.assert_array_equal(op.apply(xm, trans="T"), ref.apply(x, trans="T"))
    np.testing.assert_array_equal(op.solve(xm), ref.solve(x))
    np.testing.assert_array_equal(lc.evolve(ref, pm, 5), lc.evolve(ref, p0, 5))
    np.testing.assert_array_equal(lc.modes(ref, pm), lc.modes(ref, p0))
    np.testing.assert_array_equal(lc.from_modes(ref, pm), lc.from_modes(ref, p0))
    assert lc.asymptotics(ref, p0=pm) == lc.asymptotics(ref, p0=p0)
    assert lc.classify(pm) == lc.classify(p0)
    # 2-D batches and the sweep's λ and p0 (the chunks' arrays on a Dask worker).
    xb = crandn(rng, 3, n)
    np.testing.assert_array_equal(op @ misaligned(xb).T, ref @ xb.T)
    lams = crandn(rng, 9)
    got = lc.sweep("darboux", misaligned(lams), n=n, p0=pm)
    want = lc.sweep("darboux", lams, n=n, p0=p0)
    for k in want:
        assert np.array_equal(got[k], want[k], equal_nan=want[k].dtype.kind in "fc"), k


def test_misaligned_out_is_a_clear_error():
    op = LC(crandn(rng_for("misaligned-out"), 8), lam=2.0)
    x = crandn(rng_for("misaligned-out-x"), 8)
    out = misaligned(np.zeros(8, dtype=complex))
    with pytest.raises(ValueError) as e:
        op.apply(x, out=out)
    assert_msg(e, r"out", r"aligned")
