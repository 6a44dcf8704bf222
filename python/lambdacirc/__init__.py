"""lambdacirc: λ-factor circulant matrices and cyclic swarm dynamics in O(N log N).

A λ-circulant Φ has first row ``m``; each later row is the previous one shifted right, and
entries that wrap around below the diagonal are multiplied by ``lam``::

    Φ[j, k] = m[(k - j) % N] * (lam if k < j else 1)

With γ = lam**(1/N) (principal root) the eigenvalues are
``μ_l = Σ_k m_k γ^k exp(-2πi k l / N)``, l = 0…N-1. Every computation runs in the Rust core
(``lambdacirc._core``); this package only converts arguments and reports errors.
"""

from ._core import LambdaCirculant

__all__ = ["LambdaCirculant"]
__version__ = "0.1.0"
