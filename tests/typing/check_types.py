"""What the stubs promise, checked by mypy --strict and basedpyright (scripts/typecheck.sh):
each assert_type must hold, and nothing else may be reported. Not run by pytest."""

from typing import Any, Optional

import numpy as np
import numpy.typing as npt
from typing_extensions import assert_type

import lambdacirc as lc
from lambdacirc._typing import CArray, PArray

op = lc.LambdaCirculant([1, 2, 3], lam=-1)
x = np.array([1.0, 0.0, 0.0])
X = np.ones((3, 2))

# numpy's matmul on arrays, the algebra's product on operators
assert_type(op @ x, PArray)
assert_type(op @ X, PArray)
assert_type(op @ [1.0, 2.0, 3.0], PArray)
# ndarray @ op is typed by numpy's stubs (ndarray.__matmul__ is tried first), not by these:
# mypy 2.4 infers complex128 from op.__array__, mypy 2.5 Any. What the stubs promise is the
# reflected product itself.
assert_type(op.__rmatmul__(x), PArray)
assert_type(op @ op, lc.LambdaCirculant)
assert_type(op @ op @ x, PArray)

# the algebra
assert_type(op + op, lc.LambdaCirculant)
assert_type(op - op, lc.LambdaCirculant)
assert_type(2 * op, lc.LambdaCirculant)
assert_type(op * 2.5j, lc.LambdaCirculant)
assert_type(op / 2, lc.LambdaCirculant)
assert_type(-op, lc.LambdaCirculant)
assert_type(op**3, lc.LambdaCirculant)
assert_type(op.T, lc.LambdaCirculant)
assert_type(op.H.inv(), lc.LambdaCirculant)
assert_type(op.shape, tuple[int, int])
assert_type(op.is_real, bool)
assert_type(op.lam, complex)

# products, solves, arrays
assert_type(op.matvec(x), PArray)
assert_type(op.apply(np.ones((4, 3)), trans="H"), PArray)
assert_type(op.solve(x, singular="lstsq", rcond=1e-10), PArray)
assert_type(op.to_dense(), PArray)
assert_type(op.__array__(), PArray)
assert_type(op.__array__(np.float32), npt.NDArray[Any])

# dynamics
swarm = lc.presets.darboux(7, lam=1)
p0 = np.ones(7, dtype=complex)
a = lc.asymptotics(swarm, p0)
assert_type(a, lc.Asymptotics)
assert_type(a.arrival, Optional[lc.Asymptotics])
assert_type(a.gap, Optional[float])
assert_type(a.dominant_modes, list[int])
assert_type(lc.trajectory(swarm, p0, steps=10), CArray)
assert_type(lc.evolve(swarm, p0, 3, time="discrete"), CArray)
for p in lc.trajectory_iter(swarm, p0, 3):
    assert_type(p, CArray)
label, fit = lc.classify(p0)
assert_type(fit, dict[str, Any])

# nonlinear ParaDiag (a typed module of the package, not a stub)
nl = lc.paradiag.integrate_nonlinear(None, lambda t, u: -u, lambda t, u: -np.ones(3), x, 1.0,
                                     4, scheme="radau-iia", stages=2, windows=2)
assert_type(nl, lc.paradiag.NonlinearResult)
assert_type(nl.newton_iterations, int)
assert_type(nl.linear_iterations, tuple[int, ...])
