"""The one ``scipy.sparse.linalg.LinearOperator`` adapter of the package (needs scipy).

``LambdaCirculant.aslinearoperator()``, ``Toeplitz.aslinearoperator()`` and
``lc.paradiag``'s ``Preconditioner.aslinearoperator()`` / ``AllAtOnce.aslinearoperator()``
all return a :class:`LinearOperatorAdapter`. It holds the operator and which of A, Aᵀ, Aᴴ or
conj(A) it stands for, so it pickles by reference to the operator (every operator pickles), and
``.H`` and ``.T`` are adapters of the same operator without wrapping. Every product is one
call of the operator's ``apply(x, axis=0, trans=…)`` (the columns of x; conj(A)x is
conj(A·conj(x))). Its dtype tells the truth: float64 when ``op.is_real`` (products with real x
are then float64), complex128 otherwise.

This module imports scipy when it is imported; the package itself does not import it, so
scipy stays optional.
"""

from __future__ import annotations

import enum
from typing import Any, Tuple

import numpy as np
from scipy.sparse.linalg import LinearOperator

from ._choices import choice

__all__ = ["Form", "LinearOperatorAdapter"]


class Form(enum.Enum):
    """Which matrix of the operator A an adapter applies."""

    N = "N"  # A
    T = "T"  # Aᵀ
    H = "H"  # Aᴴ
    CONJ = "conj"  # conj(A), the adjoint of Aᵀ


# The adjoint and the transpose of each form: (A)ᴴ = Aᴴ, (Aᵀ)ᴴ = conj(A), and so on.
_ADJOINT = {Form.N: Form.H, Form.H: Form.N, Form.T: Form.CONJ, Form.CONJ: Form.T}
_TRANSPOSE = {Form.N: Form.T, Form.T: Form.N, Form.H: Form.CONJ, Form.CONJ: Form.H}


class LinearOperatorAdapter(LinearOperator):  # type: ignore[misc]  # scipy has no types
    """An operator A (or Aᵀ, Aᴴ, conj(A): ``form`` "N", "T", "H", "conj") as a scipy
    LinearOperator of A's shape and dtype float64 for a real operator (``op.is_real``),
    complex128 otherwise.

    ``op`` needs ``shape``, ``is_real`` and ``apply(x, axis=0, trans="N"|"T"|"H")``. Products
    follow scipy's conventions: ``matvec`` takes (N,) or (N, 1), ``matmat`` and ``@`` take
    (N, K), and ``rmatvec``/``rmatmat`` apply the adjoint.
    """

    def __init__(self, op: Any, form: str = "N") -> None:
        self.op = op
        self.form: str = choice(Form, form, "form").value
        dtype = np.float64 if op.is_real else np.complex128
        super().__init__(dtype=np.dtype(dtype), shape=tuple(op.shape))

    def __reduce__(self) -> Tuple[Any, ...]:
        return (type(self), (self.op, self.form))

    def __repr__(self) -> str:
        return (f"<{self.shape[0]}x{self.shape[1]} {type(self).__name__} form={self.form!r} "
                f"of {self.op!r}>")

    def _apply(self, form: Form, x: Any) -> Any:
        # scipy hands over (N,), (N, 1) or (N, K); N is axis 0 of each.
        if form is Form.CONJ:
            return np.conj(self.op.apply(np.conj(x), axis=0))
        return self.op.apply(x, axis=0, trans=form.value)

    def _matvec(self, x: Any) -> Any:
        return self._apply(Form(self.form), x)

    def _rmatvec(self, x: Any) -> Any:
        return self._apply(_ADJOINT[Form(self.form)], x)

    def _matmat(self, X: Any) -> Any:
        return self._apply(Form(self.form), X)

    def _rmatmat(self, X: Any) -> Any:
        return self._apply(_ADJOINT[Form(self.form)], X)

    def _adjoint(self) -> "LinearOperatorAdapter":
        return LinearOperatorAdapter(self.op, _ADJOINT[Form(self.form)].value)

    def _transpose(self) -> "LinearOperatorAdapter":
        return LinearOperatorAdapter(self.op, _TRANSPOSE[Form(self.form)].value)
