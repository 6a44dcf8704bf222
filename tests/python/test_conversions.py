"""Sizes in the Python conversions (issue 17 §2) and the operator's argument messages (§8).

A huge array passed as m, x or a result shape must give MemoryError (or ValueError) naming
the size, never an abort or a PanicException; each such case runs in a subprocess, so that
an abort fails the test instead of killing the suite. The arrays cost no memory or disk: a
memmap of a sparse file, or a stride-0 view.
"""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import lambdacirc as lc

LC = lc.LambdaCirculant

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


# ---------------------------------------------------------------------------------------
# §8: messages that name the argument and its value
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("lam", [10**400, -(10**400), 10**309], ids=["1e400", "-1e400", "1e309"])
def test_lam_too_large_for_a_double(lam):
    for make in (lambda: LC([1.0, 2.0], lam), lambda: LC.from_first_column([1.0, 2.0], lam)):
        with pytest.raises(OverflowError, match=r"lam = -?1000000000.*too large for a double"):
            make()


def test_scalar_too_large_for_a_double():
    with pytest.raises(OverflowError, match=r"s = 1000000000.*too large for a double"):
        LC([1.0, 2.0]) * 10**400
    with pytest.raises(OverflowError, match=r"too large for a double"):
        10**400 * LC([1.0, 2.0])


def test_power_exponent_named():
    op = LC([2.0, 1.0, 0.0])
    with pytest.raises(ValueError, match=r"exponent k = 1000000000000000000000000000000 does not fit"):
        op ** (10**30)
    with pytest.raises(ValueError, match=r"i64::MIN|out of range"):
        op ** -(2**63)
    # A huge exponent that fits: 63 squarings, then a result or a clear overflow error.
    with pytest.raises(ValueError, match=r"overflow"):
        op ** (2**62)
    assert np.all(np.isfinite((LC([0.5, 0.25, 0.0]) ** (2**62)).first_row))


def test_repr_is_bounded():
    # 1000 entries at 17 significant digits made a 650-character repr; 6 significant digits
    # and at most 6 entries bound it (the longest numbers: negative, 3-digit exponents).
    z = -1.2345678901234567e-300 - 1.2345678901234567e300j
    op = LC(np.full(1000, z), lam=z)
    r = repr(op)
    assert len(r) <= 300, (len(r), r)
    assert r.count("-1.23457e-300-1.23457e+300j") == 7, r  # λ and 6 entries
    assert "n=1000" in r and "..." in r
    r = repr(LC([1.25, -2.5, 4.75], lam=complex(-1, -0.0)))
    assert r == "LambdaCirculant(n=3, lam=-1-0j, first_row=[1.25+0j, -2.5+0j, 4.75+0j])", r


def test_solve_argument_messages():
    op = LC([2.0, 1.0, 0.0])
    with pytest.raises(ValueError, match=r"singular must be 'raise' or 'lstsq', got \"foo\""):
        op.solve([1.0, 2.0, 3.0], singular="foo")
    for r, shown in ((-1.0, "-1"), (float("nan"), "NaN"), (float("inf"), "inf")):
        with pytest.raises(ValueError, match=rf"rtol must be finite and ≥ 0, got {shown}"):
            op.solve([1.0, 2.0, 3.0], rtol=r)
        # Also when b holds no vector (nothing reaches the solver).
        with pytest.raises(ValueError, match=r"rtol"):
            op.solve(np.empty((0, 3)), axis=-1, rtol=r)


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


def test_division_by_zero_is_named():
    with pytest.raises(ValueError, match=r"division of an operator by the scalar 0"):
        LC([1.0, 2.0]) / 0


def test_division_by_a_tiny_scalar_is_exact_where_it_fits():
    # 1/1e-320 overflows, but m_k / 1e-320 fits: each entry is divided directly, so the
    # result is numpy's own quotient up to one rounding (1e-320 is subnormal, so the
    # quotient is 1.0000113e20, not 1e20).
    m = np.array([1e-300, -2e-300])
    q = LC(m) / 1e-320
    np.testing.assert_allclose(q.first_row, m / 1e-320, rtol=2.3e-16)
    with pytest.raises(ValueError, match=r"the operator divided by the scalar overflows"):
        LC([1.0, 2.0]) / 1e-320
