"""lc.MultilevelCirculant against a dense reference built from its definition (numpy)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import lambdacirc as lc

# λ classes of the accuracy contract, each level independently.
LAMS = [1.0, -1.0, 1j, 0.0, 1e-300, 1e8, 0.3 - 2.5j]


def dense(m: np.ndarray, lams) -> np.ndarray:
    """Φ[j, k] = m[(k − j) mod n]·Π_l (λ_l if k_l < j_l else 1), C order, from the definition."""
    shape = m.shape
    idx = np.array(list(np.ndindex(*shape)))
    n = len(idx)
    out = np.empty((n, n), complex)
    for a in range(n):
        for b in range(n):
            j, k = idx[a], idx[b]
            f = 1.0 + 0j
            for l, lam in enumerate(lams):
                if k[l] < j[l]:
                    f *= lam
            out[a, b] = m[tuple((k - j) % shape)] * f
    return out


def normwise(y, want, phi, x) -> float:
    return np.abs(y - want).max() / (np.linalg.norm(phi, 2) * np.abs(x).max())


@pytest.mark.parametrize("shape", [(3, 4), (2, 3, 2), (5,)])
@pytest.mark.parametrize("lam_a", LAMS)
@pytest.mark.parametrize("lam_b", [1.0, 1e-300, 1e8])
def test_products_match_dense(shape, lam_a, lam_b):
    rng = np.random.default_rng(len(shape))
    m = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    lams = ([lam_a, lam_b] + [0.5] * 3)[: len(shape)]
    op = lc.MultilevelCirculant(m, lams)
    phi = dense(m, lams)
    x = rng.standard_normal(phi.shape[0]) + 1j * rng.standard_normal(phi.shape[0])
    # 1e-13 normwise: the contract's bound (docs/contract.md; measured ≤ 3.5e-16 in Rust).
    assert normwise(op @ x, phi @ x, phi, x) <= 1e-13
    assert normwise(op.rmatvec(x), phi.conj().T @ x, phi, x) <= 1e-13
    assert normwise(op.tmatvec(x), phi.T @ x, phi, x) <= 1e-13
    assert normwise(x @ op, x @ phi, phi, x) <= 1e-13
    X = rng.standard_normal((phi.shape[0], 3))
    assert normwise(op @ X, phi @ X, phi, X) <= 1e-13
    # to_dense is the same matrix; entries exact (products of the generator and λ's).
    np.testing.assert_allclose(op.to_dense(), phi, rtol=1e-15, atol=0)
    assert op.levels == shape and op.n == phi.shape[0] and op.shape == phi.shape


def test_one_level_is_lambda_circulant():
    m = np.array([1.0, 2.0, -0.5, 3.0]) + 0.25j
    for lam in [1.0, -2.0, 0.0, 1e-12j]:
        a = lc.MultilevelCirculant(m, [lam]).to_dense()
        b = lc.LambdaCirculant(m, lam).to_dense()
        np.testing.assert_array_equal(a, b)


def test_separable_generator_is_kronecker():
    u, v = np.array([1.0, 2.0, 0.5]), np.array([3.0, -1.0])
    lams = [2.0, -0.5j]
    op = lc.MultilevelCirculant(np.outer(u, v), lams)
    kron = np.kron(lc.LambdaCirculant(u, lams[0]).to_dense(), lc.LambdaCirculant(v, lams[1]).to_dense())
    np.testing.assert_allclose(op.to_dense(), kron, rtol=1e-15, atol=1e-15)


def test_eigenvalues_solve_inverse_algebra():
    rng = np.random.default_rng(4)
    shape, lams = (4, 3), [1j, -2.0]
    m = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    m[0, 0] += 6.0  # diagonally dominant: κ(Φ) ≈ 10
    op = lc.MultilevelCirculant(m, lams)
    phi = dense(m, lams)
    mu = op.eigenvalues()
    assert mu.shape == shape
    # The eigenvalues are those of the dense matrix (as a set), to 1e-12 relative to max|μ|.
    ref = np.linalg.eigvals(phi)
    assert all(np.abs(ref - z).min() <= 1e-12 * np.abs(mu).max() for z in mu.ravel())
    b = rng.standard_normal(12) + 0j
    x = op.solve(b)
    assert x.shape == (12,)
    # Backward error ≤ 3Nε (the contract's certificate for the 1-D solve, per level here).
    assert np.linalg.norm(phi @ x - b) <= 3 * 12 * 2.2e-16 * np.linalg.norm(phi, 2) * np.linalg.norm(x)
    assert op.solve(b.reshape(shape)).shape == shape
    np.testing.assert_allclose(op.inv().to_dense() @ phi, np.eye(12), atol=1e-13)
    other = lc.MultilevelCirculant(rng.standard_normal(shape), lams)
    po = dense(other.generator, lams)
    np.testing.assert_allclose((op @ other).to_dense(), phi @ po, atol=1e-12 * np.abs(phi @ po).max())
    np.testing.assert_allclose((op + other).to_dense(), phi + po, atol=1e-14)
    np.testing.assert_allclose((op - other).to_dense(), phi - po, atol=1e-14)
    np.testing.assert_allclose((2.5 * op).to_dense(), 2.5 * phi, atol=1e-14)
    np.testing.assert_allclose((-op).to_dense(), -phi, atol=0)
    np.testing.assert_allclose((op ** 3).to_dense(), phi @ phi @ phi, rtol=0,
                               atol=1e-12 * np.abs(phi @ phi @ phi).max())
    np.testing.assert_allclose(op.T.to_dense(), phi.T, atol=1e-14)
    np.testing.assert_allclose(op.H.to_dense(), phi.conj().T, atol=1e-14)


def test_real_operator_dtypes_and_pickle():
    m = np.arange(6.0).reshape(2, 3) + 1.0
    op = lc.MultilevelCirculant(m, [1.0, -1.0])
    assert op.is_real and op.dtype == np.float64
    y = op @ np.ones(6)
    assert y.dtype == np.float64
    np.testing.assert_allclose(y, dense(m, [1.0, -1.0]).real @ np.ones(6), rtol=1e-14)
    assert (op @ np.ones(6, complex)).dtype == np.complex128
    assert op.to_dense().dtype == np.float64
    back = pickle.loads(pickle.dumps(op))
    np.testing.assert_array_equal(back.to_dense(), op.to_dense())
    assert back.levels == (2, 3) and back.lams == (1 + 0j, -1 + 0j)
    assert repr(op) == "MultilevelCirculant(levels=(2, 3), lams=(1+0j, -1+0j))"
    cop = lc.MultilevelCirculant(m, [1.0, 1j])
    assert not cop.is_real and cop.dtype == np.complex128


def test_bad_inputs():
    with pytest.raises(ValueError, match="one factor per level"):
        lc.MultilevelCirculant(np.ones((2, 3)), [1.0])
    with pytest.raises(ValueError, match="at least one axis"):
        lc.MultilevelCirculant(np.float64(1.0), [])
    with pytest.raises(TypeError, match="lams must be a sequence"):
        lc.MultilevelCirculant(np.ones((2, 3)), 1.0)
    with pytest.raises(ValueError):
        lc.MultilevelCirculant(np.ones((2, 0)), [1.0, 1.0])
    with pytest.raises(ValueError):
        lc.MultilevelCirculant(np.array([[1.0, np.nan]]), [1.0, 1.0])
    with pytest.raises((ValueError, OverflowError)):
        lc.MultilevelCirculant(np.ones((2, 2)), [1.0, float("inf")])
    op = lc.MultilevelCirculant(np.ones((2, 3)), [1.0, 1.0])
    with pytest.raises(ValueError):
        op @ np.ones(5)
    with pytest.raises(ValueError, match="b must have shape"):
        op.solve(np.ones(5))
    with pytest.raises(np.linalg.LinAlgError):
        op.solve(np.ones(6))  # the all-ones generator: every eigenvalue but one is 0
    with pytest.raises(ValueError):
        op @ lc.MultilevelCirculant(np.ones((3, 2)), [1.0, 1.0])  # other levels
    with pytest.raises(ValueError):
        op + lc.MultilevelCirculant(np.ones((2, 3)), [1.0, -1.0])  # other factors
    with pytest.raises(TypeError):
        op ** 1.5
    big = lc.MultilevelCirculant(np.ones((1, 2**20)), [1.0, 1.0])
    with pytest.raises(MemoryError):
        big.to_dense()


def test_docstring_example_runs():
    import doctest

    finder = doctest.DocTestFinder()
    tests = finder.find(lc.MultilevelCirculant, "MultilevelCirculant", globs={})
    runner = doctest.DocTestRunner()
    for t in tests:
        runner.run(t)
    assert runner.summarize(verbose=False).failed == 0
    assert sum(len(t.examples) for t in tests) == 4


def test_docs_example_runs():
    """The Python example of docs/multilevel.md, as written there."""
    import pathlib
    import re

    text = (pathlib.Path(__file__).parents[2] / "docs" / "multilevel.md").read_text()
    (code,) = [c for c in re.findall(r"```python\n(.*?)```", text, re.S) if "MultilevelCirculant(m," in c]
    scope: dict = {}
    exec(compile(code, "docs/multilevel.md", "exec"), scope)
    op, x = scope["op"], scope["x"]
    assert op.levels == (64, 64) and op.eigenvalues().shape == (64, 64)
    # The certified backward error 3Nε bounds the residual by 3Nε·‖Φ‖‖x‖ ≈ 1e-11·‖b‖ here
    # (max|μ|/min|μ| = 6.3, so ‖x‖ ≤ 6.3‖b‖/max|μ|·…); measured 1.4e-14 relative.
    assert np.linalg.norm(op @ x - 1.0) <= 1e-11 * np.sqrt(64 * 64)
