#!/usr/bin/env python3
"""The s-stage ParaDiag preconditioner against backward Euler's: one P_α⁻¹ with diagonal
M = I, A = diag(λ) (the 1-D Dirichlet Laplacian's eigenvalues), at the same N_t·N_x.

    python benches/stages_bench.py           # after `maturin develop --release`

Backward Euler: ``Preconditioner([e_0 − e_1, Δt·e_0], [1, λ], α).solve(R)``, R of shape
(N_t, N_x) (the one-pass core kernel). The s-stage Radau IIA and Gauss methods: the
preconditioner of ``integrate`` (``_stages.StagePreconditioner``, all of it in the core:
``_StageModes.solve_diagonal``) on R of shape (N_t, s, N_x), s times the unknowns. Its work
per application is s times backward Euler's time transforms plus two s×s mixes per point and
mode, so the target is a ratio ≤ s + 1. R is random complex, α = 1e-4, Δt = 1/N_t. Each
round times every variant once, back to back; the ratio is the median over ROUNDS rounds of
the per-round ratios (the machine's speed drifts between rounds). Before timing, each stage
preconditioner is checked against the dense inverse of P_α on a small grid.

Environment: BENCH_ROUNDS (7), BENCH_SIZE ("256x4096"), BENCH_STAGES ("1,2,3,4,5").
"""

import os
import statistics
import time

import numpy as np

import lambdacirc as lc
from lambdacirc.paradiag._integrate import stage_terms
from lambdacirc.paradiag._stages import StagePreconditioner, spatial_pair

ROUNDS = int(os.environ.get("BENCH_ROUNDS", "7"))
NT, NX = (int(v) for v in os.environ.get("BENCH_SIZE", "256x4096").split("x"))
STAGES = [int(s) for s in os.environ.get("BENCH_STAGES", "1,2,3,4,5").split(",")]
ALPHA = 1e-4


def eigenvalues(nx):
    h = 1.0 / (nx + 1)
    return 4.0 / h**2 * np.sin(np.pi * np.arange(1, nx + 1) * h / 2) ** 2


def stage_pc(scheme, s, nt, lam):
    terms = stage_terms(lc.paradiag.tableau(scheme, s), nt, 1.0 / nt)
    return terms, StagePreconditioner(terms, spatial_pair(None, lam), ALPHA)


def check(scheme, s):
    """P_α⁻¹ r against the dense P_α = Σ_j C_j(α) ⊗ S_j ⊗ A_j on N_t = 6, N_x = 5."""
    nt, nx = 6, 5
    lam = eigenvalues(nx)
    terms, pc = stage_pc(scheme, s, nt, lam)
    p = np.zeros((nt * s * nx,) * 2, dtype=complex)
    for c, st, mass in zip(terms.columns, terms.stages, terms.mass):
        circ = lc.LambdaCirculant.from_first_column(c, ALPHA).to_dense()
        p += np.kron(np.kron(circ, st), np.eye(nx) if mass else np.diag(lam))
    r = np.random.default_rng(s).standard_normal(nt * s * nx)
    err = np.linalg.norm(pc.solve(r) - np.linalg.solve(p, r)) / np.linalg.norm(
        np.linalg.solve(p, r))
    # the floor ε·cond(V)·cond(W) with cond(V) ≤ 1/α, cond(W) ≤ 11 (docs/paradiag.md)
    assert err <= 100 * 2.2e-16 / ALPHA * 11, (scheme, s, err)


def timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main():
    lam = eigenvalues(NX)
    dt = 1.0 / NT
    e0, e1 = np.eye(NT)[0], np.eye(NT)[1]
    be = lc.paradiag.Preconditioner([e0 - e1, dt * e0], [np.ones(NX), lam], ALPHA)
    rng = np.random.default_rng(0)
    r1 = rng.standard_normal((NT, NX)) + 1j * rng.standard_normal((NT, NX))
    rows = []
    for scheme in ("radau-iia", "gauss"):
        for s in STAGES:
            check(scheme, s)
            _, pc = stage_pc(scheme, s, NT, lam)
            rs = rng.standard_normal((NT, s, NX)) + 1j * rng.standard_normal((NT, s, NX))
            be.solve(r1), pc.solve(rs)  # warm-up (plans, pools)
            ratios, t_be, t_s = [], [], []
            for _ in range(ROUNDS):
                a = timed(lambda: be.solve(r1))
                b = timed(lambda: pc.solve(rs))
                t_be.append(a)
                t_s.append(b)
                ratios.append(b / a)
            rows.append((scheme, s, statistics.median(t_be), statistics.median(t_s),
                         statistics.median(ratios)))
    print(f"one P_α⁻¹, diagonal M = I and A, (N_t, N_x) = ({NT}, {NX}), α = {ALPHA:g}, "
          f"{ROUNDS} rounds")
    print("| scheme | s | backward Euler | s-stage | ratio | target s + 1 |")
    print("|---|---|---|---|---|---|")
    for scheme, s, a, b, q in rows:
        print(f"| {scheme} | {s} | {1e3 * a:.1f} ms | {1e3 * b:.1f} ms | {q:.2f}× | "
              f"{s + 1} |")


if __name__ == "__main__":
    main()
