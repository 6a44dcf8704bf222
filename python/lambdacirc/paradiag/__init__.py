"""ParaDiag: all-at-once time-parallel solves with block α-circulant preconditioners.

A linear time-stepping scheme over N_t steps for a spatial system of size N_x is one system
K U = F with K = Σ_j B_j ⊗ A_j. Each B_j is the N_t×N_t lower-triangular Toeplitz matrix with
first column c_j (``columns[j]``), each A_j an N_x×N_x spatial operator (``matrices[j]``).

Conventions (docs/paradiag.md has them at length):

* Layout: U, F are time-major, shape (N_t, N_x): U[n, :] is step n; flat vectors are
  U.ravel() (C order, index n·N_x + i), the ordering of B ⊗ A. So (K U)[n] = Σ_j Σ_m
  B_j[n, m] A_j U[m], i.e. K U = Σ_j B_j U A_jᵀ as arrays.
* The preconditioner P_α = Σ_j C_j(α) ⊗ A_j replaces each B_j by its α-circulant completion
  in the COLUMN convention: C_j(α)[n, m] = c_j[(n − m) mod N_t]·(α if n < m else 1), α in the
  upper-right corner (``LambdaCirculant.from_first_column(c_j, α)``).
* Γ = diag(α^{n/N_t}), n = 0…N_t−1, principal root; F the unnormalised forward DFT along time
  (e^{−2πikn/N_t}). C_j(α) = Γ⁻¹F⁻¹ diag(d_j) F Γ with d_{j,k} = (F Γ c_j)_k, mode order
  k = 0…N_t−1 (``shifts[k, j]``). V = Γ⁻¹F⁻¹ (with the 1/N_t), V⁻¹ = F Γ (unnormalised).
* P_α⁻¹ R = V · blockdiag_k(S_k)⁻¹ · V⁻¹ R, S_k = Σ_j d_{j,k} A_j (the shifted systems).
* Real rule: when every c_j, every A_j, α and the right-hand side are real, P_α⁻¹R, K U and the
  solutions are real (P_α is a real matrix) and are returned as float64 (the imaginary
  round-off of the complex transforms is dropped); otherwise complex128.

The time transforms and the diagonal case run in the Rust core (``lambdacirc._core``); sparse
systems are factorised with scipy's ``splu``, dense ones with ``scipy.linalg.lu_factor``.
This package needs scipy.

Layout: the public API is here; ``_preconditioner`` (P_α⁻¹), ``_all_at_once`` (K),
``_solve`` (the solve and its result), ``_krylov`` (GMRES in cycles with the true-residual
acceptance), ``_integrate`` (``integrate``: the schemes' terms, right sides and step values),
``_nonlinear`` (``integrate_nonlinear``: Newton–GMRES on the all-at-once nonlinear residual),
``_stages`` (K and P_α⁻¹ of the s-stage form), ``_factors/`` (one class per path of the shifted
systems: sparse, dense, a user's solver), ``_distribute`` (the per-mode solves, serial or on an
executor), ``_args`` (argument checks), ``_scaling`` (exact power-of-two scaling), ``_tableau`` (the
implicit Runge–Kutta tableaus).
"""

from __future__ import annotations

from ._all_at_once import AllAtOnce
from ._integrate import IntegrateResult, integrate
from ._nonlinear import NonlinearResult, integrate_nonlinear
from ._preconditioner import Preconditioner
from ._solve import ParadiagResult, solve
from ._tableau import Tableau, tableau

__all__ = ["AllAtOnce", "IntegrateResult", "NonlinearResult", "ParadiagResult", "Preconditioner",
           "Tableau", "integrate", "integrate_nonlinear", "solve", "tableau"]

# Pickles and reprs name the public path, whichever module defines the class.
for _cls in (AllAtOnce, IntegrateResult, NonlinearResult, ParadiagResult, Preconditioner,
             Tableau):
    _cls.__module__ = __name__
del _cls
