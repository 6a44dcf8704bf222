"""numpy semantics of ``@`` and the explicit batches.

``op @ x`` must equal ``op.to_dense() @ x`` for every shape numpy's matmul accepts: (N,) → Φx,
(N, K) → ΦX, (..., N, K) → Φ applied to each matrix of the stack; ``x @ op`` likewise for
(N,), (K, N), (..., K, N). ``op.apply(x, axis=, trans=)`` is the batch along one axis,
``matvec``/``rmatvec``/``tmatvec`` take one vector ((N,) or (N, 1)) as scipy's
LinearOperator, and ``solve`` follows numpy.linalg.solve.

Tolerance: the products' contract, ``reference.PROD_TOL`` = 1e-13 normwise relative to
the dense product (an FFT product's error is ≲ ε·√N·‖|Φ||x|‖, ≲ 1e-14 relative for the random
data here, 10× inside). Products that run the same kernel on the same vectors (a column
product against the row product of the transposed data) must agree bit for bit: the gather
copies values and the kernel does not depend on where a vector sits in the batch.
"""

import cmath

import numpy as np
import pytest

import lambdacirc as lc
from reference import PROD_TOL, crandn, dense, relerr

LC = lc.LambdaCirculant
LAMS = [1.0, -1.0, 0.0, 1e-8, 1e8, 0.5 * cmath.exp(0.7j)]
LAM_IDS = ["1", "-1", "0", "1e-8", "1e8", "0.5e^0.7i"]


def case(n, lam, seed=0):
    rng = np.random.default_rng([seed, n, int(abs(complex(lam)) * 1e3) % 1000])
    m = crandn(rng, n)
    return LC(m, lam=lam), dense(m, lam), rng


# ---------------------------------------------------------------------------------------
# op @ x == dense @ x
# ---------------------------------------------------------------------------------------

SHAPES = [(), (3,), (1,), (5,), (2, 3), (2, 1, 4), (0,), (2, 0)]


@pytest.mark.parametrize("lam", LAMS, ids=LAM_IDS)
@pytest.mark.parametrize("n", [1, 4, 7, 64, 100])
@pytest.mark.parametrize("extra", SHAPES, ids=str)
def test_matmul_equals_dense(n, lam, extra):
    # extra = () is x of shape (N,); otherwise x of shape (*extra[:-1], N, extra[-1]).
    op, a, rng = case(n, lam)
    shape = (n,) if extra == () else extra[:-1] + (n, extra[-1])
    x = crandn(rng, *shape)
    want = a @ x
    got = op @ x
    assert got.shape == want.shape and got.dtype == np.complex128
    assert relerr(got, want) <= PROD_TOL
    # The same vectors through the row batch, bit for bit.
    if x.ndim >= 2:
        rows = op.apply(np.ascontiguousarray(np.swapaxes(x, -1, -2)))
        np.testing.assert_array_equal(got, np.swapaxes(rows, -1, -2))


@pytest.mark.parametrize("lam", LAMS, ids=LAM_IDS)
@pytest.mark.parametrize("n", [1, 4, 7, 64, 100])
@pytest.mark.parametrize("extra", SHAPES, ids=str)
def test_rmatmul_equals_dense(n, lam, extra):
    op, a, rng = case(n, lam, 1)
    shape = (n,) if extra == () else extra + (n,)
    x = crandn(rng, *shape)
    want = x @ a
    got = x @ op
    assert got.shape == want.shape
    assert relerr(got, want) <= PROD_TOL


def test_square_matrix_is_not_mapped_by_rows():
    # The silent trap of the row convention: for X of shape (N, N) the old `op @ X` was
    # X·Φᵀ, a valid shape with the wrong answer.
    op, a, rng = case(7, -3 + 2j)
    x = crandn(rng, 7, 7)
    assert relerr(op @ x, a @ x) <= PROD_TOL
    assert relerr(op @ x, x @ a.T) > 0.1


@pytest.mark.parametrize(
    "shape", [(64, 5000), (3, 64, 1500), (2, 3, 64, 700)], ids=["2 blocks", "stack", "4-d"]
)
def test_large_column_products_cross_blocks(shape):
    # 320 000 and more points: several gather blocks of 2^18 points (a block that ends inside
    # a matrix of the stack), and the GIL released.
    op, a, rng = case(64, 1e-8, 2)
    x = crandn(rng, *shape)
    got = op @ x
    rows = op.apply(np.ascontiguousarray(np.swapaxes(x, -1, -2)))
    np.testing.assert_array_equal(got, np.swapaxes(rows, -1, -2))
    assert relerr(got, np.einsum("jk,...kl->...jl", a, x)) <= PROD_TOL


def test_long_vectors_one_per_block():
    # N above the block size: one vector per block.
    n = (1 << 18) + 3
    rng = np.random.default_rng(5)
    m = np.zeros(n, complex)
    m[:3] = [2.0, -1.0, 0.5j]  # banded: the dense reference is three shifted copies
    op = LC(m, lam=-1.0)
    x = crandn(rng, n, 2)
    want = 2.0 * x - np.roll(x, -1, axis=0) * np.where(np.arange(n) < n - 1, 1, -1)[:, None]
    want += 0.5j * np.roll(x, -2, axis=0) * np.where(np.arange(n) < n - 2, 1, -1)[:, None]
    assert relerr(op @ x, want) <= PROD_TOL


LAYOUTS = [
    pytest.param(lambda x: np.asfortranarray(x), id="fortran"),
    pytest.param(lambda x: np.repeat(x, 2, axis=-1)[..., ::2], id="strided"),
    pytest.param(lambda x: x.real.copy(), id="float64"),
    pytest.param(lambda x: np.round(5 * x.real).astype(np.int32), id="int32"),
    pytest.param(lambda x: x.astype(np.complex64), id="complex64"),
    pytest.param(lambda x: x.tolist(), id="list"),
]


@pytest.mark.parametrize("layout", LAYOUTS)
def test_matmul_layouts(layout):
    op, a, rng = case(17, 0.3j, 3)
    x = layout(crandn(rng, 17, 4))
    xc = np.asarray(x).astype(np.complex128)
    # Same values, same kernel: equal to the C-contiguous complex128 copy bit for bit.
    np.testing.assert_array_equal(op @ x, op @ np.ascontiguousarray(xc))
    assert relerr(op @ x, a @ xc) <= PROD_TOL


# ---------------------------------------------------------------------------------------
# errors, as numpy's
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "shape, pattern",
    [
        ((5,), r"matmul: x has length 5, but the operator has N = 4"),
        ((5, 3), r"matmul: x has 5 rows along axis -2 \(shape \(5, 3\)\), but the operator has N = 4"),
        ((3, 4, 5, 2), r"5 rows along axis -2 \(shape \(3, 4, 5, 2\)\).*N = 4"),
        ((), r"scalar"),
    ],
)
def test_matmul_shape_errors(shape, pattern):
    op = LC([4.0, 1.0, 0.0, 0.0])
    x = np.ones(shape)
    with pytest.raises(ValueError):  # numpy raises ValueError for the same shapes
        op.to_dense() @ x
    with pytest.raises(ValueError, match=pattern):
        op @ x


@pytest.mark.parametrize(
    "shape, pattern",
    [
        ((5,), r"x has 5 columns along its last axis \(shape \(5,\)\).*N = 4"),
        ((4, 5), r"5 columns along its last axis \(shape \(4, 5\)\).*N = 4"),
        ((), r"scalar"),
    ],
)
def test_rmatmul_shape_errors(shape, pattern):
    op = LC([4.0, 1.0, 0.0, 0.0])
    x = np.ones(shape)
    with pytest.raises(ValueError):
        x @ op.to_dense()
    with pytest.raises(ValueError, match=pattern):
        x @ op


def test_non_finite_in_a_column_is_reported_at_its_index():
    op, _, _ = case(7, 0.5, 4)
    x = np.ones((2, 7, 3), complex)
    x[1, 4, 2] = np.nan
    flat = np.ravel_multi_index((1, 4, 2), x.shape)
    with pytest.raises(ValueError, match=rf"at index {flat}\b"):
        op @ x
    with pytest.raises(ValueError, match=rf"at index {flat}\b"):
        op.apply(x, axis=1)


# ---------------------------------------------------------------------------------------
# apply: the explicit batch along any axis
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("trans", ["N", "T", "H"])
@pytest.mark.parametrize("axis", [0, 1, 2, -1, -2, -3])
def test_apply_along_each_axis(trans, axis):
    op, a, rng = case(6, -2 + 1j, 5)
    shape = [3, 4, 5]
    shape[axis] = 6
    x = crandn(rng, *shape)
    mat = {"N": a, "T": a.T, "H": a.conj().T}[trans]
    want = np.moveaxis(np.tensordot(mat, np.moveaxis(x, axis, 0), axes=1), 0, axis)
    got = op.apply(x, axis=axis, trans=trans)
    assert relerr(got, want) <= PROD_TOL


def test_rows_by_transpose_and_apply_agree():
    # Two ways of mapping a (B, N) swarm batch: op.apply(x) and x @ op.T (op.T is a
    # different stored operator, so rounding may differ: the product contract, not bits).
    op, a, rng = case(64, 1e4, 6)
    x = crandn(rng, 10, 64)
    assert relerr(op.apply(x), x @ a.T) <= PROD_TOL
    assert relerr(x @ op.T, x @ a.T) <= PROD_TOL
    # The dynamics map rows as well: one step of P(t+1) = ΦP(t) for each row.
    assert relerr(lc.evolve(op, x, 1), x @ a.T) <= PROD_TOL


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        ({"axis": 3}, r"axis 3 is out of bounds for x of 2 dimensions"),
        ({"axis": -3}, r"axis -3 is out of bounds"),
        ({"axis": 0}, r"length 2 along axis 0.*N = 5"),
        ({"trans": "C"}, r"trans must be one of 'N', 'T', 'H', got 'C'"),
    ],
)
def test_apply_argument_errors(kwargs, pattern):
    op = LC([3.0, 1.0, 0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=pattern):
        op.apply(np.ones((2, 5)), **kwargs)


# ---------------------------------------------------------------------------------------
# matvec, rmatvec, tmatvec: one vector, as scipy's LinearOperator
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("meth, f", [("matvec", lambda a: a), ("rmatvec", lambda a: a.conj().T), ("tmatvec", lambda a: a.T)])
def test_vector_methods_take_one_vector(meth, f):
    op, a, rng = case(7, 1j, 7)
    x = crandn(rng, 7)
    assert relerr(getattr(op, meth)(x), f(a) @ x) <= PROD_TOL
    col = getattr(op, meth)(x[:, None])
    assert col.shape == (7, 1)
    np.testing.assert_array_equal(col[:, 0], getattr(op, meth)(x))
    # A batch is refused, with the way to do it (op.apply), not mapped row by row.
    for shape in [(3, 7), (7, 3), (7, 7), (1, 7), (2, 7, 1)]:
        with pytest.raises(ValueError, match=rf"{meth} takes one vector.*op\.apply"):
            getattr(op, meth)(np.ones(shape))


# ---------------------------------------------------------------------------------------
# solve, as numpy.linalg.solve
# ---------------------------------------------------------------------------------------


def wellcond(n, lam, rng):
    m = crandn(rng, n) / (4 * n * max(1.0, abs(lam)))
    m[0] = 2.0
    return m


@pytest.mark.parametrize("lam", [1.0, -1j, 0.0, 1e4], ids=["1", "-1j", "0", "1e4"])
@pytest.mark.parametrize("shape", [(9,), (9, 3), (2, 9, 4), (9, 1)], ids=str)
def test_solve_follows_numpy_linalg_solve(lam, shape):
    # Strictly diagonally dominant (margin ≥ 1.5): κ ≤ 5, so the solve's forward error is a
    # few ε·κ; 1e-12 leaves room for both solvers' rounding.
    rng = np.random.default_rng(8)
    m = wellcond(9, lam, rng)
    op, a = LC(m, lam=lam), dense(m, lam)
    b = crandn(rng, *shape)
    x = op.solve(b)
    assert x.shape == shape
    assert relerr(x, np.linalg.solve(a, b)) <= 1e-12
    if len(shape) >= 2:
        np.testing.assert_array_equal(
            x, np.swapaxes(op.solve(np.ascontiguousarray(np.swapaxes(b, -1, -2)), axis=-1), -1, -2)
        )
    assert relerr(op.solve(op @ b), b) <= 1e-12


def test_solve_rows_need_axis():
    op = LC(wellcond(5, 1.0, np.random.default_rng(9)))
    b = np.ones((3, 5))
    with pytest.raises(ValueError, match=r"3 rows along axis -2.*axis=-1"):
        op.solve(b)
    assert op.solve(b, axis=-1).shape == (3, 5)


@pytest.mark.parametrize("lam", [1.0, -1j], ids=["1", "-1j"])
def test_matmul_of_a_transposed_row_batch(lam):
    # P.T of a C-ordered (K, N) batch is Fortran-ordered: mapped as the rows of P, bit for bit.
    op, a, rng = case(64, lam, 10)
    p = crandn(rng, 300, 64)
    got = op @ p.T
    np.testing.assert_array_equal(got, op.apply(p).T)
    assert relerr(got, a @ p.T) <= PROD_TOL
