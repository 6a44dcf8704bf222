"""A numpy reference for the private ParaDiag bindings of lambdacirc._core (`_ParadiagTime`,
`_ParadiagDiagonal`, `_paradiag_time_products`, `_paradiag_apply_diagonal`: the same names
and semantics): a test reference, not product code.

Γ = diag(α^{n/N_t}) (principal root), F the unnormalised forward DFT along time:
to_modes = F Γ, from_modes = Γ⁻¹ F⁻¹, shifts d_{j,k} = (F Γ c_j)_k."""

import numpy as np


def _gamma(n_t, alpha):
    alpha = complex(alpha)
    n = np.arange(n_t)
    return np.abs(alpha) ** (n / n_t) * np.exp(1j * np.angle(alpha) * n / n_t)


class _ParadiagTime:
    def __init__(self, n_t, alpha):
        alpha = complex(alpha)
        if n_t < 1:
            raise ValueError("n_t must be at least 1")
        if alpha == 0 or not np.isfinite(alpha):
            raise ValueError(f"alpha must be finite and nonzero, got {alpha}")
        self.n_t = int(n_t)
        self.alpha = alpha
        self._g = _gamma(self.n_t, alpha)

    def __reduce__(self):
        return (_ParadiagTime, (self.n_t, self.alpha))

    def _r(self, r):
        r = np.asarray(r)
        flat = r.ndim == 1
        r2 = r.reshape(self.n_t, -1)
        return r2, flat

    def to_modes(self, r):
        r2, flat = self._r(r)
        out = np.fft.fft(self._g[:, None] * r2, axis=0)
        return out.ravel() if flat else out

    def from_modes(self, rhat):
        r2, flat = self._r(rhat)
        out = np.fft.ifft(r2, axis=0) / self._g[:, None]
        return out.ravel() if flat else out

    def shifts(self, columns):
        c = np.asarray(columns).reshape(-1, self.n_t)
        return np.fft.fft(self._g[None, :] * c, axis=1).T.copy()


class _ParadiagDiagonal:
    def __init__(self, columns, diagonals, alpha):
        c = np.asarray(columns, dtype=complex)
        a = np.asarray(diagonals, dtype=complex)
        if c.ndim != 2 or a.ndim != 2 or c.shape[0] != a.shape[0]:
            raise ValueError("columns (J, N_t) and diagonals (J, N_x) must have the same J")
        self._args = (c, a, complex(alpha))
        self._t = _ParadiagTime(c.shape[1], alpha)
        self.shifts = self._t.shifts(c)
        den = self.shifts @ a  # (N_t, N_x)
        bad = np.argwhere(~(np.abs(den) > 0))
        if bad.size:
            k, i = bad[0]
            raise np.linalg.LinAlgError(
                f"shifted system of mode k={k} is singular at index i={i} (shifts {self.shifts[k]})")
        self._den = den

    def __reduce__(self):
        return (_ParadiagDiagonal, self._args)

    def solve(self, r):
        r = np.asarray(r)
        return self._t.from_modes(self._t.to_modes(r) / self._den)


def _paradiag_time_products(columns, u):
    c = np.asarray(columns)
    u = np.asarray(u)
    n_t = c.shape[1]
    out = np.zeros((c.shape[0], n_t, u.shape[1]), dtype=complex)
    for j in range(c.shape[0]):
        b = np.zeros((n_t, n_t), dtype=complex)
        for n in range(n_t):
            b[n:, n] = c[j, : n_t - n]
        out[j] = b @ u
    return out


def _paradiag_apply_diagonal(columns, diagonals, u):
    p = _paradiag_time_products(columns, u)
    return np.einsum("jnx,jx->nx", p, np.asarray(diagonals))


def install():
    """Put these reference names into lambdacirc._core for any binding it lacks."""
    import lambdacirc._core as core

    for name in ("_ParadiagTime", "_ParadiagDiagonal", "_paradiag_time_products",
                 "_paradiag_apply_diagonal"):
        if not hasattr(core, name):
            setattr(core, name, globals()[name])
