"""Independent references shared by the pytest files: the dense λ-circulant built from its
definition, complex Gaussian data and the normwise relative error."""

import functools

import numpy as np


def crandn(rng, *shape):
    """Complex standard normal samples of the given shape."""
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


@functools.lru_cache(maxsize=16)
def _index(n):
    j = np.arange(n)[:, None]
    k = np.arange(n)[None, :]
    return (k - j) % n, k < j


def dense(m, lam):
    """The dense λ-circulant: Φ[j, k] = m[(k − j) % N], times λ when k < j."""
    m = np.asarray(m, dtype=np.complex128)
    idx, lower = _index(m.shape[0])
    a = m[idx]
    a[lower] *= complex(lam)
    return a


def relerr(a, b):
    """Normwise (Frobenius over all entries) relative error of a with respect to b (the
    absolute error when b = 0)."""
    a = np.asarray(a, dtype=np.complex128)
    b = np.asarray(b, dtype=np.complex128)
    assert a.shape == b.shape, (a.shape, b.shape)
    nb = np.linalg.norm(b)
    d = np.linalg.norm(a - b)
    return d / nb if nb > 0 else d
